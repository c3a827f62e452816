"""Figures: the z-buffer renderer of aggregates and the 2-D charts."""
