"""The ``scarlet`` command line: the parser, the table of subcommands and :func:`main`.

The file-and-folder commands are modules of this package (``build``, ``inspect_shape``,
``evaluate``, ``export``, ``backends``, ``examples``); ``config``, ``fit``, ``sweep``,
``validate`` and ``compare`` live with the subsystem they drive and are imported only
when they run. A user error prints one line, ``scarlet: error: ...``, and exits with
status 2; an interrupted build exits with 130 after saving its checkpoint. Output piped
into a reader that stops early (``scarlet backends | head -1``) ends the command quietly
with status 141, as a program ended by SIGPIPE.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from scarlet.cli.backends import configure_backends, run_backends
from scarlet.cli.build import configure_build, run_build
from scarlet.cli.evaluate import configure_evaluate, run_evaluate
from scarlet.cli.export import configure_export, run_export
from scarlet.cli.inspect_shape import configure_inspect, run_inspect
from scarlet.errors import ScarletDeprecationWarning, ScarletError, ScarletWarning

#: Registered subcommands: name -> (configure parser, run). Other modules add theirs.
Command = tuple[Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]]


def _delegate(module: str, configure: str, run: str) -> Command:
    """A command implemented in another module, imported only when it is used."""
    from importlib import import_module

    def configure_parser(p: argparse.ArgumentParser) -> None:
        getattr(import_module(module), configure)(p)

    def run_command(args: argparse.Namespace) -> int:
        return int(getattr(import_module(module), run)(args))

    return configure_parser, run_command


COMMANDS: dict[str, tuple[str, Command]] = {
    "build": ("grow an aggregate", (configure_build, run_build)),
    "inspect": ("facts about a shape", (configure_inspect, run_inspect)),
    "evaluate": (
        "metrics of a saved aggregate with any envelope",
        (configure_evaluate, run_evaluate),
    ),
    "export": (
        "a backend's export (e.g. printable STL) of a saved aggregate",
        (configure_export, run_export),
    ),
    "backends": ("list installed collision backends", (configure_backends, run_backends)),
    "settle": (
        "terminal settling velocity of a saved aggregate and of its print in a liquid",
        _delegate("scarlet.cli.settle", "configure_settle_parser", "run_settle_command"),
    ),
    "config": (
        "the resolved config and where each value came from",
        _delegate("scarlet.config.report", "configure_config_parser", "run_config_command"),
    ),
    "fit": (
        "search settings whose aggregates agree with an observed aggregate",
        _delegate("scarlet.fit.search", "configure_fit_parser", "run_fit_command"),
    ),
    "sweep": (
        "ensembles and parameter sweeps, on all cores or a Dask cluster",
        _delegate("scarlet.sweep.driver", "configure_sweep_parser", "run_sweep_command"),
    ),
    "examples": (
        "copy the example configs, shapes and size tables into a folder",
        _delegate("scarlet.cli.examples", "configure_examples_parser", "run_examples_command"),
    ),
    "validate": (
        "run the validation suite (both backends against analytic values)",
        _delegate("scarlet_validation.cli", "configure_validate_parser", "run_validate_command"),
    ),
    "compare": (
        "grow a config with both backends and compare them",
        _delegate("scarlet_validation.cli", "configure_compare_parser", "run_compare_command"),
    ),
}


class _VersionAction(argparse.Action):
    """``--version``: print ``scarlet <version>`` and exit.

    The version (read from the installed distribution's metadata) is looked up only
    when asked for.
    """

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, *args: Any, **kwargs: Any) -> None:
        from scarlet import __version__

        parser.exit(message=f"scarlet {__version__}\n")


def parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of the ``scarlet`` command.

    Parameters
    ----------
    command
        The subcommand about to run: only its options are declared, so that a command
        imports only the modules it uses (``scarlet --help`` and ``scarlet config`` stay
        quick); ``""`` declares none. ``None`` declares every subcommand's options (for
        documentation).
    """
    top = argparse.ArgumentParser(
        prog="scarlet",
        description="Grow virtual aggregates by central collisions (SCARLET-1.0 in Python).",
    )
    top.add_argument("--version", action=_VersionAction, help="show the version and exit")
    sub = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (help_text, (configure, run)) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if command is None or name == command:
            configure(p)
        p.set_defaults(run=run)
    return top


_WITH_PROGRESS = ("build", "inspect", "evaluate", "export")


def _terminate(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _discard_stdout() -> None:
    """Point standard output at the null device after its reader has gone.

    Python's flush at exit then does not raise BrokenPipeError again (the recipe of the
    Python documentation, "Note on SIGPIPE").
    """
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


def _show_warning(message: Any, category: type[Warning], *args: Any, **kwargs: Any) -> None:
    """Print a warning of ours as one line; any other warning as Python would."""
    if issubclass(category, ScarletDeprecationWarning | ScarletWarning):
        print(f"scarlet: warning: {message}", file=sys.stderr)
    else:
        _PYTHON_SHOWWARNING(message, category, *args, **kwargs)


_PYTHON_SHOWWARNING = warnings.showwarning


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``scarlet`` command; returns the exit status."""
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    from scarlet.runtime import progress

    arguments = sys.argv[1:] if argv is None else list(argv)
    # The top level takes no option with a value, so its first word is the subcommand.
    command = next((word for word in arguments if not word.startswith("-")), "")
    args = parser(command).parse_args(arguments)
    signal.signal(signal.SIGTERM, _terminate)
    # Sweeps and the validation report progress their own way (their builds run in
    # worker processes); the other long commands show a bar per phase on stderr.
    progress.enable(args.command in _WITH_PROGRESS and not getattr(args, "no_progress", False))
    try:
        status = int(args.run(args))
        # Output to a pipe is buffered: flush here, so that a closed pipe is caught below.
        sys.stdout.flush()
        return status
    except BrokenPipeError:
        _discard_stdout()
        return 128 + signal.SIGPIPE
    except ScarletError as exc:
        print(f"scarlet: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file the user named that the system refuses
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"scarlet: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("scarlet: interrupted (progress saved: rerun with --resume)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
