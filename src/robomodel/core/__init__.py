"""Foundations every layer may use: atomic file writes, the one JSON encoder and number
formatter, the package version. Imports nothing else of robomodel."""
