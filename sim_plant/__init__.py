"""Simulated plants (single mass, two-link arm) with exact stiction, and the plant node."""
