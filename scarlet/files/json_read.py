"""The JSON files scarlet writes and reads back, checksummed so that damage is found.

They are the placements, checkpoints, metrics and run records.

:func:`write_checked_json` writes a document with one more top-level entry,
``"checksum": "sha256:…"``, the SHA-256 of the document's canonical JSON text (sorted
keys, no spaces) without that entry. :func:`read_json` checks it when it is there, so
a file that was truncated, damaged on disk or edited by hand is refused with one line
instead of being used; files without a checksum (written by older versions, or by
hand) are read as they are.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

from scarlet.errors import DamagedFileError, ScarletError
from scarlet.files import atomic

CHECKSUM_KEY = "checksum"


def checksum(doc: dict[str, Any]) -> str:
    """``"sha256:<hex>"`` of ``doc``'s canonical JSON text (its own checksum left out)."""
    body = {key: value for key, value in doc.items() if key != CHECKSUM_KEY}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return "sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest()


def write_checked_json(
    path: str | os.PathLike[str], doc: dict[str, Any], *, allow_nan: bool = False
) -> None:
    """Write ``doc`` with its checksum as indented JSON, atomically.

    Parameters
    ----------
    path
        The file.
    doc
        A JSON object (its ``"checksum"`` entry, if any, is replaced).
    allow_nan
        Write NaN and infinities as Python's JSON does (``NaN``, ``Infinity``).
    """
    body = {key: value for key, value in doc.items() if key != CHECKSUM_KEY}
    text = json.dumps({**body, CHECKSUM_KEY: checksum(body)}, indent=2, allow_nan=allow_nan)
    atomic.write_text(path, text + "\n")


def read_json(path: str | Path, what: str = "the file", remedy: str = "") -> dict[str, Any]:
    """A JSON file holding an object, as a dict, its checksum checked and removed.

    Parameters
    ----------
    path
        The file.
    what
        What the file is, for messages (``"placements"``, ``"the checkpoint"``).
    remedy
        What to do about a damaged file, appended to the message.

    Raises
    ------
    DamagedFileError
        If the file is truncated or not JSON, or its checksum does not match.
    ScarletError
        Naming the file: missing, unreadable, or not a JSON object.
    """
    file = Path(path)
    then = f"; {remedy}" if remedy else ""
    try:
        doc = json.loads(file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScarletError(f"{file}: no such file ({what})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DamagedFileError(
            f"{file}: {what} is truncated or damaged (not valid JSON: {exc}){then}"
        ) from None
    except OSError as exc:
        raise ScarletError(f"{file}: cannot read {what} ({exc.strerror or exc})") from None
    if not isinstance(doc, dict):
        raise DamagedFileError(f"{file}: {what} is damaged (not a JSON object){then}")
    if CHECKSUM_KEY in doc:
        saved = doc.pop(CHECKSUM_KEY)
        if saved != checksum(doc):
            raise DamagedFileError(
                f"{file}: {what} is damaged or was edited after scarlet wrote it (its "
                f"checksum does not match){then}"
            )
    return doc
