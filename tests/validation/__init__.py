"""Tests of the validation suite (scarlet_validation)."""
