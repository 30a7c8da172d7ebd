"""The web shell served at /: package data."""
