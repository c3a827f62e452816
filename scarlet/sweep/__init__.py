"""Parameter sweeps: the sweep file, run folders, the driver and the results table."""
