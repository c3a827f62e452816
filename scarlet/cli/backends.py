"""``scarlet backends``: the installed collision backends, their options and flags."""

from __future__ import annotations

import argparse


def configure_backends(p: argparse.ArgumentParser) -> None:
    """Arguments of ``scarlet backends`` (none)."""


def run_backends(args: argparse.Namespace) -> int:
    """Run ``scarlet backends``; return the exit status."""
    from scarlet.backend.registry import available_backends, get_backend

    for name in available_backends():
        cls = get_backend(name)
        doc = (cls.__doc__ or "").strip().splitlines()
        print(f"{name}: {doc[0] if doc else ''}")
        print(f"  options ([{name}] in the config, --set {name}.OPTION=VALUE):")
        for option in cls.option_table:
            print(f"    {option.summary()}")
        flags = ", ".join(f"{f.flag} ({'/'.join(f.commands)})" for f in cls.cli_flags())
        if flags:
            print(f"  flags: {flags}")
    return 0
