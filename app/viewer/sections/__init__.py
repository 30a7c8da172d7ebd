"""The sections of the control panel, one module each."""
