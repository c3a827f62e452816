"""The installed distribution's version (``scarlet.__version__``).

Reading it costs importlib.metadata (about 40 ms), so ``scarlet`` imports this module
only when ``__version__`` is first asked for.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("scarlet-aggregates")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"
