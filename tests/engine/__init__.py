"""Tests of the engine (scarlet/): shapes, config, growth, metrics, output, plots, sweeps, fits."""
