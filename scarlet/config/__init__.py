"""The config family: declared options, the build config and its report, presets,
per-shape backend options, dotted-key documents and the generated config reference."""
