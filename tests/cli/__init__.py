"""Tests of the scarlet command line."""
