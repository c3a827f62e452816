"""Tests of the scarlet packages, one folder per package."""
