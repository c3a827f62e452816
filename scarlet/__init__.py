"""scarlet: virtual aggregates grown by central collisions of arbitrary shapes.

A Python re-implementation of SCARLET-1.0 (Rossi & Bonadonna, Geosci. Model Dev. 14,
4379–4400, 2021) with pluggable collision backends.

Typical use::

    import scarlet

    config = scarlet.load_config("build.toml", {"placement.seed": 3})
    result = scarlet.grow(config)
    print(result.metrics["porosity"])
    scarlet.write_outputs(result, "out/")
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("scarlet-aggregates")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

from scarlet.config.build_config import BuildConfig, load_config
from scarlet.errors import ConfigError, ScarletError, ShapeError
from scarlet.growth.driver import BuildResult, grow
from scarlet.output.writing import build_to_folder, write_outputs
from scarlet.placements import Aggregate, Placement, ShapeSpec

__all__ = [
    "Aggregate",
    "BuildConfig",
    "BuildResult",
    "ConfigError",
    "Placement",
    "ScarletError",
    "ShapeError",
    "ShapeSpec",
    "__version__",
    "build_to_folder",
    "grow",
    "load_config",
    "write_outputs",
]
