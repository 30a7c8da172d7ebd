"""The live engine: the loop and its pacing, commands, state records, telemetry."""
