"""The output folder of a build: writing its files and knowing what it holds."""
