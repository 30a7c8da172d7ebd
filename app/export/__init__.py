"""Recordings in open formats: MCAP for Foxglove and PlotJuggler (app.export.mcap)."""
