"""The ``scarlet`` command line: :func:`scarlet.cli.main.main` and one module per command."""
