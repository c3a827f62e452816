"""Reading the JSON files scarlet writes (placements, checkpoints, metrics, run records)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from scarlet.errors import ScarletError


def read_json(path: str | Path, what: str = "the file") -> dict[str, Any]:
    """A JSON file holding an object, as a dict.

    Parameters
    ----------
    path
        The file.
    what
        What the file is, for messages (``"placements"``, ``"the checkpoint"``).

    Raises
    ------
    ScarletError
        Naming the file: missing, unreadable, not JSON, or not a JSON object.
    """
    file = Path(path)
    try:
        doc = json.loads(file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScarletError(f"{file}: no such file ({what})") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ScarletError(f"{file}: cannot read {what} ({exc})") from None
    if not isinstance(doc, dict):
        raise ScarletError(f"{file}: not a JSON object ({what})")
    return doc
