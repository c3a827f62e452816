"""Tests of the exact-geometry backend (scarlet_exact)."""
