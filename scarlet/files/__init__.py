"""Files on disk: atomic writes, JSON reading, TOML writing, the preprocessing cache and
the shipped examples."""
