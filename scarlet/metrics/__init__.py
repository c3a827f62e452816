"""Aggregate metrics and the porosity envelope they are measured in.

Porosity, density, size, gyration and coordination (:mod:`~scarlet.metrics.growth_metrics`),
the fractal fit (:mod:`~scarlet.metrics.fractal`) and the envelopes
(:mod:`~scarlet.metrics.envelope`).
"""
