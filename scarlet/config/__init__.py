"""The config family: options, the build config, presets and the config reference.

Also the report of ``scarlet config``, per-shape backend options and dotted-key
documents.
"""
