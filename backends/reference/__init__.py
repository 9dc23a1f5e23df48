"""Embedded deterministic reference plants (no simulator needed)."""
