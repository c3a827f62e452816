"""Helpers the tests import: file locations and the exact backend's ray growth."""
