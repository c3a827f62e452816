"""Faults, load and hostile input: full disks, damaged files, concurrent runs, lost Dask
workers and schedulers, random geometry and configs.
"""
