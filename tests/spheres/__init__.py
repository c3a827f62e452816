"""Tests of the sphere-composite backend (scarlet_spheres)."""
