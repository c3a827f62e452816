"""Tests of the print export (scarlet.printing)."""
