"""Write generated documentation pages, touching a file only when its text changes.

Sphinx rebuilds a page whose source file is newer than its last build, so rewriting an
unchanged generated page on every run would rebuild the whole site each time.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterable
from pathlib import Path


def write_if_changed(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` (creating its folder) unless it already holds it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def remove_stale(folder: Path, keep: set[str]) -> None:
    """Remove the entries of ``folder`` whose names are not in ``keep``.

    A page generated for a command or an example that no longer exists would otherwise
    stay on the site.
    """
    for entry in folder.iterdir():
        if entry.name in keep:
            continue
        if entry.is_dir():
            shutil.rmtree(entry)
        else:
            entry.unlink()


def hidden_toctree(pages: Iterable[str]) -> list[str]:
    """The Markdown lines of a hidden table of contents of ``pages`` (sidebar only)."""
    return ["```{toctree}", ":hidden:", "", *pages, "```", ""]
