"""The ``scarlet`` command line.

``scarlet build``, ``scarlet inspect``, ``scarlet evaluate``, ``scarlet export``,
``scarlet backends`` and ``scarlet examples``. A user error prints one line,
``scarlet: error: ...``, and exits with status 2; an interrupted build exits with 130
after saving its checkpoint. Output piped into a reader that stops early
(``scarlet backends | head -1``) ends the command quietly with status 141, as a program
ended by SIGPIPE.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import tomllib
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from scarlet.backend.cli_flags import add_backend_flags, backend_flag_values
from scarlet.errors import ScarletDeprecationWarning, ScarletError

#: Registered subcommands: name -> (configure parser, run). Other modules add theirs.
Command = tuple[Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]]


def _parse_value(text: str) -> Any:
    """Parse a command-line value as TOML (numbers, lists, booleans), else a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _key_values(pairs: Sequence[str], flag: str) -> dict[str, Any]:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ScarletError(f"{flag} {pair!r}: use KEY=VALUE")
        out[key.strip()] = _parse_value(value.strip())
    return out


# ---------------------------------------------------------------------------- build
def _add_bond_flag(p: argparse.ArgumentParser) -> None:
    """``--bond``: ``[print] bond`` (build and export)."""
    from scarlet.config.build_config import PRINT

    option = PRINT["bond"]
    p.add_argument(
        "--bond", type=float, metavar="BOND",
        help=f"[print] bond: {option.doc} (a fraction of the smaller particle's length)",
    )  # fmt: skip


def _configure_build(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", nargs="?", help="build config (TOML); omit with --demo")
    p.add_argument("--demo", action="store_true", help="run the built-in demo (no files needed)")
    p.add_argument("--out", type=Path, help="output folder (default: scarlet-out)")
    p.add_argument("--backend", help="collision backend (placement.backend)")
    p.add_argument("--cone", type=float, help="cone half-angle Ω in degrees")
    p.add_argument("--rays", type=int, help="rays per cone N_r")
    p.add_argument("--orientations", type=int, help="orientations per ray N_o")
    p.add_argument("--seed", type=int, help="random seed")
    p.add_argument("--envelope", help="porosity envelope: auto, mesh, or a backend name")
    _add_bond_flag(p)
    add_backend_flags(p, "build")
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="override any config field, e.g. --set spheres.n_spheres=100 (repeatable)",
    )  # fmt: skip
    p.add_argument("--preset", help="defaults of a preset, e.g. scarlet-1.0 (the original study)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted build")
    p.add_argument(
        "--overwrite", "--fresh", action="store_true", help="start over in a used --out folder"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _build_overrides(args: argparse.Namespace) -> dict[str, Any]:
    flags = {
        "placement.backend": args.backend,
        "placement.cone_aperture_deg": args.cone,
        "placement.n_rays": args.rays,
        "placement.n_orientations": args.orientations,
        "placement.seed": args.seed,
        "placement.envelope": args.envelope,
        "print.bond": args.bond,
        **backend_flag_values(args),
    }
    overrides = {k: v for k, v in flags.items() if v is not None}
    overrides.update(_key_values(args.set, "--set"))
    return overrides


def _run_build(args: argparse.Namespace) -> int:
    from scarlet.config.build_config import load_config
    from scarlet.output.writing import build_to_folder

    if args.demo == bool(args.config):
        raise ScarletError("give a config file, or --demo for the built-in demo (not both)")
    config = load_config(None if args.demo else args.config, _build_overrides(args), args.preset)
    out = args.out or Path("scarlet-out")
    doc = build_to_folder(config, out, resume=args.resume, overwrite=args.overwrite)
    print(_summary_text(doc, out))
    return 0


def _summary_text(doc: dict[str, Any], out: Path) -> str:
    from scarlet.report_text import fractal_lines, length, phase_times, unit_of
    from scarlet.settling.text import settling_lines, shape_line

    unit = unit_of(doc)
    lines = [
        f"aggregate of {doc['n_particles']} particles "
        f"({doc['backend']} backend, seed {doc['seed']})",
        f"  porosity     {doc['porosity']:.4f}  ({doc['envelope']} envelope)",
        f"  size D_agg   {length(doc['size'], unit)}",
        f"  density      {doc['density']:.4g} kg/m³",
        f"  mass         {doc['mass']:.4g} kg",
        f"  coordination {doc['coordination_number']:.3f}",
        *fractal_lines(doc),
        *shape_line(doc.get("shape"), unit),
        *settling_lines(doc.get("settling")),
        f"  time         {doc['wall_time_s']:.1f} s in all: "
        + ", ".join(f"{phase} {seconds:.1f} s" for phase, seconds in phase_times(doc))
        + f" ({1e3 * doc['time_per_particle_s']:.1f} ms per particle placed)",
    ]
    printable = doc.get("printable")
    if isinstance(printable, dict) and "printable" in printable:
        verdict = (
            "printable"
            if printable["printable"]
            else "NOT printable: " + "; ".join(printable.get("reasons", []))
        )
        lines.append(f"  aggregate.stl {verdict}")
    lines.extend(f"  warning: {w}" for w in doc.get("warnings", []))
    lines.append(f"outputs in {out}/")
    return "\n".join(lines)


# -------------------------------------------------------------------------- inspect
def _configure_inspect(p: argparse.ArgumentParser) -> None:
    p.add_argument("shape", help="a mesh file or a built-in shape name")
    p.add_argument(
        "--param", action="append", default=[], metavar="KEY=VALUE",
        help="shape parameter, e.g. --param 'axes=[3, 2, 1]' or --param level=2",
    )  # fmt: skip
    p.add_argument("--repair", action="store_true", help="repair an open mesh if possible")
    p.add_argument(
        "--backend", action="append", default=None,
        help="also prepare the shape with this backend and report (default: spheres)",
    )  # fmt: skip
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="backend option, e.g. --set n_spheres=100",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print JSON")


def _run_inspect(args: argparse.Namespace) -> int:
    from scarlet.backend.registry import available_backends, get_backend
    from scarlet.placements import ShapeSpec
    from scarlet.shapes.shape import load_shape, shape_report

    params = _key_values(args.param, "--param")
    if args.repair:
        params["repair"] = True
    shape = load_shape(ShapeSpec.of(args.shape, params), Path.cwd())
    report: dict[str, Any] = dict(shape_report(shape))
    names = args.backend or [n for n in ("spheres",) if n in available_backends()]
    options = _key_values(args.set, "--set")
    for name in names:
        cls = get_backend(name)
        backend = cls({k: v for k, v in options.items() if k in cls.defaults})
        report[f"{name} backend"] = backend.describe(backend.prepare(shape))
    if args.json:
        print(json.dumps(report, indent=2, default=str))
    else:
        from scarlet.report_text import MESH_UNITS, with_units

        print(_format_report(with_units(report, MESH_UNITS)))
    return 0


def _format_report(report: dict[str, Any], indent: int = 0) -> str:
    lines = []
    for key, value in report.items():
        pad = " " * indent
        if isinstance(value, dict):
            lines.append(f"{pad}{key}:")
            lines.append(_format_report(value, indent + 2))
        elif isinstance(value, float):
            lines.append(f"{pad}{key:<22} {value:.6g}")
        else:
            lines.append(f"{pad}{key:<22} {value}")
    return "\n".join(lines)


# ------------------------------------------------------------------------- evaluate
def _configure_evaluate(p: argparse.ArgumentParser) -> None:
    p.add_argument("folder", type=Path, help="an output folder (or its placements.json)")
    p.add_argument(
        "--envelope", action="append", default=None,
        help="envelope(s) to evaluate: mesh, or a backend name (default: all)",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print JSON")


def _run_evaluate(args: argparse.Namespace) -> int:
    from scarlet.evaluate import evaluate_folder
    from scarlet.output.folder_state import read_metrics
    from scarlet.report_text import length, unit_of, volume
    from scarlet.settling.text import settling_lines, shape_line

    results = evaluate_folder(args.folder, args.envelope)
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        unit = unit_of(read_metrics(_folder_of(args.folder)) or {})
        for name, metrics in results.items():
            print(
                f"{name:>8} envelope: porosity {metrics['porosity']:.4f}, "
                f"V_ext {volume(metrics['volume_envelope'], unit)}, "
                f"D_agg {length(metrics['size'], unit)}, "
                f"density {metrics['density']:.4g} kg/m³"
            )
            print("\n".join([*shape_line(metrics.get("shape"), unit),
                             *settling_lines(metrics.get("settling"))]))  # fmt: skip
    return 0


def _folder_of(path: Path) -> Path:
    """The output folder of a folder or of its ``placements.json``."""
    return path if path.is_dir() else path.parent


# --------------------------------------------------------------------------- export
#: ``[print]`` fields that ``scarlet export`` takes as flags: field -> (dest, flag).
_PRINT_FLAGS = {
    "size_mm": ("print_size", "--print-size"),
    "min_feature_mm": ("min_feature", "--min-feature"),
    "bond": ("bond", "--bond"),
}


def _configure_export(p: argparse.ArgumentParser) -> None:
    p.add_argument("folder", type=Path, help="a saved output folder")
    p.add_argument(
        "--backend", default="exact", help="backend whose export to run (default: exact)"
    )
    p.add_argument(
        "--out", type=Path, help="folder for the exported files (default: FOLDER/export-BACKEND)"
    )
    add_backend_flags(p, "export")
    from scarlet.config.build_config import PRINT

    for field, (dest, flag) in _PRINT_FLAGS.items():
        option = PRINT[field]
        p.add_argument(
            flag, dest=dest, type=float, metavar="MM" if option.unit == "mm" else field.upper(),
            help=f"[print] {field}: {option.doc} (default: the saved value, else "
            f"{option.default:g})".replace("%", "%%"),
        )  # fmt: skip
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="backend option")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")


def _run_export(args: argparse.Namespace) -> int:
    from scarlet.evaluate import export_folder

    options = _key_values(args.set, "--set")
    for dotted, value in backend_flag_values(args).items():
        backend, _, option = dotted.partition(".")
        if backend != args.backend:
            raise ScarletError(f"{dotted} is an option of the {backend} backend, not of "
                               f"--backend {args.backend}")  # fmt: skip
        options[option] = value
    settings = {field: getattr(args, dest) for field, (dest, _) in _PRINT_FLAGS.items()}
    out = args.out or args.folder / f"export-{args.backend}"
    report = export_folder(
        args.folder,
        args.backend,
        options,
        out,
        {key: value for key, value in settings.items() if value is not None},
        {field: flag for field, (_, flag) in _PRINT_FLAGS.items()},
    )
    from scarlet.output.folder_state import read_metrics
    from scarlet.report_text import unit_of, with_units

    print(_format_report(with_units(report, unit_of(read_metrics(args.folder) or {}))))
    print(f"files in {out}/")
    return 0


# ------------------------------------------------------------------------- backends
def _configure_backends(p: argparse.ArgumentParser) -> None:
    pass


def _run_backends(args: argparse.Namespace) -> int:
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


def _delegate(module: str, configure: str, run: str) -> Command:
    """A command implemented in another module, imported only when it is used."""
    from importlib import import_module

    def configure_parser(p: argparse.ArgumentParser) -> None:
        getattr(import_module(module), configure)(p)

    def run_command(args: argparse.Namespace) -> int:
        return int(getattr(import_module(module), run)(args))

    return configure_parser, run_command


COMMANDS: dict[str, tuple[str, Command]] = {
    "build": ("grow an aggregate", (_configure_build, _run_build)),
    "inspect": ("facts about a shape", (_configure_inspect, _run_inspect)),
    "evaluate": (
        "metrics of a saved aggregate with any envelope",
        (_configure_evaluate, _run_evaluate),
    ),
    "export": (
        "a backend's export (e.g. printable STL) of a saved aggregate",
        (_configure_export, _run_export),
    ),
    "backends": ("list installed collision backends", (_configure_backends, _run_backends)),
    "settle": (
        "terminal settling velocity of a saved aggregate and of its print in a liquid",
        _delegate("scarlet.settling.command", "configure_settle_parser", "run_settle_command"),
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
        _delegate("scarlet.examples_files", "configure_examples_parser", "run_examples_command"),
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


def parser() -> argparse.ArgumentParser:
    """The argument parser of the ``scarlet`` command."""
    from scarlet import __version__

    top = argparse.ArgumentParser(
        prog="scarlet",
        description="Grow virtual aggregates by central collisions (SCARLET-1.0 in Python).",
    )
    top.add_argument("--version", action="version", version=f"scarlet {__version__}")
    sub = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (help_text, (configure, run)) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        configure(p)
        p.set_defaults(run=run)
    return top


_WITH_PROGRESS = ("build", "inspect", "evaluate", "export")


def _terminate(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _discard_stdout() -> None:
    """Point standard output at the null device after its reader has gone, so that
    Python's flush at exit does not raise BrokenPipeError again (the recipe of the
    Python documentation, "Note on SIGPIPE")."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


def _show_warning(message: Any, category: type[Warning], *args: Any, **kwargs: Any) -> None:
    """Print a deprecation of ours as one line; any other warning as Python would."""
    if issubclass(category, ScarletDeprecationWarning):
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
    from scarlet import progress

    args = parser().parse_args(argv)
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
    except KeyboardInterrupt:
        print("scarlet: interrupted (progress saved: rerun with --resume)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
