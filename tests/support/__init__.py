"""Helpers the tests import: file locations, exact-backend growth, a dask cluster, faults."""
