"""Files on disk: atomic writes, JSON and TOML, the cache and the shipped examples.

Modules: :mod:`~scarlet.files.atomic` (write to a temporary file, then rename),
:mod:`~scarlet.files.json_read`, :mod:`~scarlet.files.toml_write`,
:mod:`~scarlet.files.cache` (the preprocessing cache) and :mod:`~scarlet.files.examples`.
"""
