"""Spotter: reference-free bipedal motor skills with learned assistive force curricula."""

__version__ = "0.1.0"
