"""Helpers the tests import: file locations, the exact backend's ray growth, Dask clusters and
the fault tests' small builds, disks and killers."""
