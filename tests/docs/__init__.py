"""Tests of the documentation site's page generators (docs/_ext)."""
