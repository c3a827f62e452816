"""Aggregate metrics (porosity, density, size, gyration, coordination, fractal fit) and
the porosity envelope they are measured in."""
