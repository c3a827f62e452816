"""Shape files: resolve their paths and read triangle meshes (STL, OBJ, PLY, OFF, GLB).

Reading is all it does with a file's content: every mesh of a multi-mesh file (an OBJ with several
objects, a GLB scene) is moved to its scene position and concatenated; merging,
cleaning and the closed-volume check are :mod:`scarlet.shapes.repair`'s job. Any failure of
the parser becomes a :class:`~scarlet.errors.ShapeError` that names the file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from scarlet.errors import ShapeError

if TYPE_CHECKING:
    from scarlet.placements import ShapeSpec

MESH_FORMATS = {".stl": "stl", ".obj": "obj", ".ply": "ply", ".off": "off", ".glb": "glb"}


def shape_path(spec: ShapeSpec, base_dir: Path | None = None) -> Path:
    """The file a non-built-in ``spec`` names (relative paths resolved against base_dir)."""
    path = Path(spec.name).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    return path.resolve()


def shape_file_stat(path: Path) -> os.stat_result:
    """The ``stat`` of a shape file (the one place a shape file's existence is checked).

    Raises
    ------
    ShapeError
        Naming the file if it does not exist (listing the built-in shape names, since a
        misspelt built-in looks like a file name) or cannot be read.
    """
    from scarlet.shapes.builtin import builtin_names

    try:
        return path.stat()
    except FileNotFoundError:
        raise ShapeError(
            f"{path}: no such shape file, and {path.name!r} is not a built-in shape "
            f"({', '.join(builtin_names())})"
        ) from None
    except OSError as exc:
        raise ShapeError(f"{path}: cannot read the shape file ({exc.strerror})") from None


def read_mesh_file(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Return the vertices (V, 3) and triangles (F, 3) of every mesh in ``path``.

    Vertices are returned as stored (no merging), in float64.

    Raises
    ------
    ShapeError
        If the file does not exist, is empty, has an unsupported extension, cannot be
        parsed, or holds no triangles.
    """
    file_type = MESH_FORMATS.get(path.suffix.lower())
    if file_type is None:
        supported = ", ".join(sorted(MESH_FORMATS))
        raise ShapeError(
            f"{path}: unsupported mesh format {path.suffix or '(no extension)'!r} "
            f"(supported: {supported})"
        )
    size = shape_file_stat(path).st_size
    if not path.is_file():
        raise ShapeError(f"{path}: is not a file")
    if size == 0:
        raise ShapeError(f"{path}: the file is empty")
    import trimesh  # here, not at the top: the config checks a shape file's existence only

    try:
        # NaN or infinite coordinates are reported by the mesh checks, not as warnings.
        with np.errstate(all="ignore"):
            scene = trimesh.load_scene(str(path), file_type=file_type, process=False)
            meshes = [g for g in scene.dump() if isinstance(g, trimesh.Trimesh)]
    except Exception as exc:  # any parser failure means the file is unreadable
        if isinstance(exc, ImportError):
            # trimesh guesses the text encoding of non-UTF-8 files with an optional module.
            reason = f"neither valid binary data nor UTF-8 text; {exc}"
        else:
            reason = str(exc) or type(exc).__name__
        raise ShapeError(
            f"{path}: cannot be read as {file_type.upper()} ({reason}); "
            "check that the file is complete and really is in that format"
        ) from None
    meshes = [m for m in meshes if len(m.faces)]
    if not meshes:
        raise ShapeError(
            f"{path}: no triangles found (the file holds only points or lines, "
            f"or is not really {file_type.upper()})"
        )
    offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
    vertices = np.concatenate([np.asarray(m.vertices, dtype=float) for m in meshes])
    faces = np.concatenate(
        [np.asarray(m.faces, dtype=np.int64) + off for m, off in zip(meshes, offsets, strict=True)]
    )
    return vertices, faces
