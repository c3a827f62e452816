"""Errors raised for user mistakes.

Every error a user can cause (a bad file, a bad config field, a nonsense parameter)
is a :class:`ScarletError`. The command-line interface prints its message and exits
with a non-zero status, without a traceback.
"""

from __future__ import annotations


class ScarletError(Exception):
    """A problem with the user's input, explained in the message."""


class ConfigError(ScarletError):
    """A config field (or command-line override) has a bad value."""


class ShapeError(ScarletError):
    """A shape file cannot be used (unreadable, empty, open, degenerate)."""


class BackendError(ScarletError):
    """A collision backend is unknown or cannot be used."""


class DamagedFileError(ScarletError):
    """A file scarlet wrote is truncated, damaged or edited (its checksum does not match)."""


class ScarletWarning(UserWarning):
    """Something the user should know while the command goes on.

    For example a damaged run of a sweep being built again; ``scarlet`` prints it as one
    line, ``scarlet: warning: ...``.
    """


class ScarletDeprecationWarning(FutureWarning):
    """A config field or option the user gave has moved; it still works, for now.

    A :class:`FutureWarning`, so that Python shows it by default; ``scarlet`` prints it
    as one line, ``scarlet: warning: ...``.
    """


class FileWriteError(ScarletError, OSError):
    """A file could not be written: the disk is full, or its folder read-only or forbidden.

    The message names the file and, for a full disk, the space needed.

    Also an :class:`OSError` (with its ``errno``), so code that tolerates failed writes
    (the preprocessing cache) keeps doing so.
    """

    def __str__(self) -> str:
        return str(self.strerror)
