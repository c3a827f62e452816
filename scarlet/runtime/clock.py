"""The wall time of this process since it started, start-up and imports included.

A build's phases are timed from the moment it starts; what came before (the interpreter,
the imports, reading the config) is the process's own. The summary of ``scarlet build``
reports the whole: what a user waits for between pressing Enter and the prompt.
"""

from __future__ import annotations

import os
import time

#: When this module was first imported: the fallback origin where the system does not
#: tell when the process started (it is imported at the start of every command).
_IMPORTED = time.monotonic()


def _started_seconds_ago() -> float | None:
    """Seconds since the process started, from Linux's ``/proc`` (``None`` elsewhere)."""
    try:
        with open("/proc/self/stat", encoding="ascii") as stat:
            # Field 22 is the start time in clock ticks after boot; fields are counted
            # after the command name, which is in parentheses and may contain spaces.
            after_name = stat.read().rsplit(")", 1)[1].split()
        with open("/proc/uptime", encoding="ascii") as uptime:
            since_boot = float(uptime.read().split()[0])
        return since_boot - int(after_name[19]) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def process_wall_time() -> float:
    """Wall-clock seconds since this process started (to the clock tick, 10 ms).

    Where the system does not say when the process started, the seconds since this
    module was imported (which misses the interpreter's own start, a few tens of ms).
    """
    ago = _started_seconds_ago()
    return ago if ago is not None and ago >= 0.0 else time.monotonic() - _IMPORTED
