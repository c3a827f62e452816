"""The z-buffer scan and the shading of one view of a triangle soup.

Band by band of rows, each triangle crossing the band is cut into the spans of pixel
centres it covers on its rows, all triangles at once in numpy (no loop over triangles,
no pixel of a bounding box tested in vain), and the nearest surface wins each pixel;
the band's buffers are a few rows high, so they stay in the cache. Surfaces are
Lambert-shaded from a key and a weak fill light at the corners of each face, with
normals smoothed across faces (sharp creases, as on cubes and sponges, keep their face
normals), and the light interpolated across it; farther surfaces are slightly darkened
(depth cue), each particle's outline is inked where the visible particle changes, and
the image is supersampled 2× for smooth edges.
"""

from __future__ import annotations

import itertools

import numpy as np

CORE_COLOUR = (0.80, 0.40, 0.20)
"""Base RGB colour of the core (burnt orange)."""

COATING_COLOUR = (0.70, 0.70, 0.67)
"""Base RGB colour of the coating particles (ash grey); each particle's lightness varies
by a few per cent so that neighbours can be told apart."""

_AMBIENT = 0.30
_KEY_LIGHT = 0.62
_FILL_LIGHT = 0.18
_KEY_DIRECTION = (-0.45, 0.65, 0.62)  # (right, up, towards the viewer)
_DEPTH_CUE = 0.25
_OUTLINE = 0.42
_LIGHTNESS_SPREAD = 0.10
_SUPERSAMPLE = 2
_CREASE_DEG = 35.0
_CHUNK_CANDIDATES = 1 << 16
_EDGE_TOLERANCE = 1e-9
_BAND_ROWS = 32  # rows scanned and shaded at a time; a multiple of _SUPERSAMPLE


def view_basis(elevation: float, azimuth: float) -> np.ndarray:
    """Rows: screen right, screen up and the direction towards the viewer (world, z up).

    The angles follow matplotlib's 3-D convention: azimuth about +z from +x, elevation
    above the xy-plane.
    """
    el, az = np.radians(elevation), np.radians(azimuth)
    toward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.array([-np.sin(az), np.cos(az), 0.0])
    up = np.cross(toward, right)
    return np.stack([right, up, toward])


def to_view(vertices: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """(N, 3) vertices in the coordinates of a :func:`view_basis` (``vertices @ basis.T``).

    As three scaled columns summed, not a matrix product: a thin (N, 3) × (3, 3) product
    goes to the threaded BLAS, whose waiting threads cost CPU time on a busy machine.
    """
    return (
        vertices[:, 0:1] * basis[:, 0]
        + vertices[:, 1:2] * basis[:, 1]
        + vertices[:, 2:3] * basis[:, 2]
    )


class FrontFaces:
    """The front-facing triangles of one view, ready to be scanned band of rows by band.

    Each band is scanned into buffers of its own rows only, so that a picture is drawn
    with buffers a few rows high, which stay in the cache, instead of whole frames.

    Parameters
    ----------
    u, v
        Vertex positions in pixels (column to the right, row downwards).
    depth
        Vertex depth, larger = nearer the viewer.
    faces
        (F, 3) vertex indices, counter-clockwise seen from outside.
    size
        Raster width and height in pixels.

    Attributes
    ----------
    index
        (V,) indices into ``faces`` of the front-facing triangles that cover a pixel
        row and column of the raster; the scans number them by position in ``index``.
    planes
        (9, V) coefficients of the barycentric weights of corners 0 and 1 and of the
        depth, each as ``a·u + b·v + c`` (:func:`barycentric` uses the first six).
    """

    def __init__(
        self, u: np.ndarray, v: np.ndarray, depth: np.ndarray, faces: np.ndarray, size: int
    ) -> None:
        tu, tv, tz = u[faces], v[faces], depth[faces]
        u0, u1, u2 = tu.T
        v0, v1, v2 = tv.T
        area2 = (u1 - u0) * (v2 - v0) - (u2 - u0) * (v1 - v0)
        # (Element-wise minima of the corners: a reduction along rows of three is slower.)
        jmin = np.clip(np.ceil(np.minimum(np.minimum(u0, u1), u2) - 0.5), 0, size)
        jmax = np.clip(np.floor(np.maximum(np.maximum(u0, u1), u2) - 0.5), -1, size - 1)
        imin = np.clip(np.ceil(np.minimum(np.minimum(v0, v1), v2) - 0.5), 0, size)
        imax = np.clip(np.floor(np.maximum(np.maximum(v0, v1), v2) - 0.5), -1, size - 1)
        # The row axis points down, so a face wound counter-clockwise seen from the viewer
        # has a negative screen area: keep those (back faces of closed bodies are hidden).
        self.index = np.nonzero((area2 < -1e-12) & (jmax >= jmin) & (imax >= imin))[0]
        self.size = size
        front = self.index
        inv = 1.0 / area2[front]
        u0, u1, u2, v0, v1, v2 = (a[front] for a in (u0, u1, u2, v0, v1, v2))
        z0, z1, z2 = tz[front].T
        # Barycentric weights of corners 0 and 1, and the depth, as planes a·u + b·v + c.
        a0, b0, c0 = -(v2 - v1) * inv, (u2 - u1) * inv, ((v2 - v1) * u1 - (u2 - u1) * v1) * inv
        a1, b1, c1 = -(v0 - v2) * inv, (u0 - u2) * inv, ((v0 - v2) * u2 - (u0 - u2) * v2) * inv
        dz0, dz1 = z0 - z2, z1 - z2
        az, bz, cz = a0 * dz0 + a1 * dz1, b0 * dz0 + b1 * dz1, z2 + c0 * dz0 + c1 * dz1
        self.planes = np.stack([a0, b0, c0, a1, b1, c1, az, bz, cz])
        self._jmin, self._jmax = jmin[front].astype(np.int64), jmax[front].astype(np.int64)
        self._imin, self._imax = imin[front].astype(np.int64), imax[front].astype(np.int64)

    def scan(self, top: int, bottom: int) -> tuple[np.ndarray, np.ndarray]:
        """Z-buffer scan conversion of rows ``top … bottom - 1``.

        Returns
        -------
        depth, nearest
            Flat ((bottom - top) · size,) nearest depth (``-inf`` where empty) and the
            position in :attr:`index` of the triangle seen there (``-1`` where empty),
            row-major from row ``top``. Where two triangles are equally near, the later
            one in ``faces`` is seen.
        """
        size = self.size
        depth = np.full((bottom - top) * size, -np.inf)
        nearest = np.full((bottom - top) * size, -1, dtype=np.int32)
        # In the order of the faces, so that ties go the same way whatever the bands.
        crossing = np.flatnonzero((self._imin < bottom) & (self._imax >= top))
        if len(crossing) == 0:
            return depth, nearest
        first_row = np.maximum(self._imin[crossing], top)
        height = np.minimum(self._imax[crossing], bottom - 1) - first_row + 1
        width = self._jmax[crossing] - self._jmin[crossing] + 1
        for first, last in _chunks(height * width):
            chunk = crossing[first:last]
            pixel, owner, z = _covered_pixels(
                self.planes[:, chunk],
                self._jmin[chunk],
                self._jmax[chunk],
                first_row[first:last],
                height[first:last],
                size,
            )
            pixel -= top * size
            np.maximum.at(depth, pixel, z)
            wins = z >= depth[pixel]
            nearest[pixel[wins]] = chunk[owner[wins]]
        return depth, nearest


def barycentric(planes: np.ndarray, face: np.ndarray, pixel: np.ndarray, size: int) -> np.ndarray:
    """(n, 3) float32 weights of the corners of ``face`` at the centres of flat ``pixel``.

    ``planes`` are the first six rows of :attr:`FrontFaces.planes` and ``face`` positions
    in :attr:`FrontFaces.index`; the weights are clipped to [0, 1]
    (a pixel centre on an edge may lie a hair outside its triangle).
    """
    pu, pv = pixel % size + 0.5, pixel // size + 0.5
    a0, b0, c0, a1, b1, c1 = planes
    w0 = a0[face] * pu + b0[face] * pv + c0[face]
    w1 = a1[face] * pu + b1[face] * pv + c1[face]
    weights = np.empty((len(pixel), 3), dtype=np.float32)
    weights[:, 0], weights[:, 1], weights[:, 2] = w0, w1, 1.0 - w0 - w1
    return np.clip(weights, 0.0, 1.0, out=weights)


def _chunks(cost: np.ndarray) -> list[tuple[int, int]]:
    """Consecutive ranges of triangles, each starting within one budget of summed ``cost``.

    A range so costs at most the budget plus its last triangle's cost.
    """
    start = (np.cumsum(cost) - cost) // _CHUNK_CANDIDATES
    bounds = [0, *(np.flatnonzero(np.diff(start)) + 1).tolist(), len(cost)]
    return list(itertools.pairwise(bounds))


def _covered_pixels(
    planes: np.ndarray,
    jmin: np.ndarray,
    jmax: np.ndarray,
    imin: np.ndarray,
    height: np.ndarray,
    size: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat index, triangle and depth of every pixel centre the triangles cover.

    In order of triangle, then row-major; the triangle is an index into the given ones.

    ``planes`` holds the (9, T) coefficients of the barycentric weights of corners 0 and
    1 and of the depth as ``a·u + b·v + c``; each triangle is scanned over its rows
    ``imin …`` (``height`` of them) and within its columns ``jmin … jmax``.
    """
    n_rows = int(height.sum())
    row_start = np.cumsum(height) - height
    owner_row = np.repeat(np.arange(len(height)), height)
    a0, b0, c0, a1, b1, c1, az, bz, cz = np.repeat(planes, height, axis=1)
    row = np.repeat(imin - row_start, height) + np.arange(n_rows)
    pv = row + 0.5
    r0, r1 = b0 * pv + c0, b1 * pv + c1
    # Each weight a·u + r >= -tolerance along the row bounds u on one side (or the row
    # is all in or all out when a = 0); the span is what the three bounds leave.
    lower = np.repeat(jmin + 0.5, height)
    upper = np.repeat(jmax + 0.5, height)
    with np.errstate(divide="ignore", invalid="ignore"):
        for slope, offset in ((a0, r0), (a1, r1), (-(a0 + a1), 1.0 - (r0 + r1))):
            bound = (-_EDGE_TOLERANCE - offset) / slope
            lower = np.where(slope > 0, np.maximum(lower, bound), lower)
            upper = np.where(slope < 0, np.minimum(upper, bound), upper)
            upper[(slope == 0) & (offset < -_EDGE_TOLERANCE)] = -np.inf
    first = np.ceil(lower - 0.5)
    count = np.maximum(np.floor(upper - 0.5) - first + 1.0, 0.0).astype(np.int64)
    before = np.cumsum(count) - count
    step = np.arange(int(count.sum()))
    pixel = step + np.repeat(row * size + first.astype(np.int64) - before, count)
    pu = step + np.repeat(first + 0.5 - before, count)
    z = np.repeat(az, count) * pu + np.repeat(bz * pv + cz, count)
    return pixel, np.repeat(owner_row, count), z


def corner_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3, 3) unit normals at the corners of every face, for smooth shading.

    A corner takes the area-weighted mean normal of the faces around its vertex, unless
    that vertex lies on a crease (some face around it deviates from the mean by more
    than the crease angle): then the face's own normal, so that the edges of cubes,
    sponges and crystals stay sharp and their flat faces evenly lit.
    """
    # In float32, which the shading uses: half the memory traffic of float64.
    tri = vertices.astype(np.float32)[faces]
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area_normals = np.empty((len(faces), 3), dtype=np.float32)
    area_normals[:, 0] = e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1]
    area_normals[:, 1] = e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2]
    area_normals[:, 2] = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    face_normals = _unit(area_normals)
    corner_vertex = faces.reshape(-1)
    vertex_normals = np.empty((len(vertices), 3), dtype=np.float32)
    for k in range(3):
        vertex_normals[:, k] = np.bincount(
            corner_vertex, weights=np.repeat(area_normals[:, k], 3), minlength=len(vertices)
        )
    corners = _unit(vertex_normals)[faces]
    agreement = (corners * face_normals[:, None, :]).sum(axis=2).reshape(-1)
    least = np.ones(len(vertices), dtype=np.float32)
    np.minimum.at(least, corner_vertex, agreement)
    crease = (least < np.cos(np.radians(_CREASE_DEG)))[faces]
    corners[crease] = np.broadcast_to(face_normals[:, None, :], corners.shape)[crease]
    return corners


def _dot(normals: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """(F, 3) dot products of (F, 3, 3) corner normals with one direction, in float32.

    As scaled components summed, not a matrix product (see :func:`to_view`).
    """
    d = np.asarray(direction, dtype=np.float32)
    return normals[..., 0] * d[0] + normals[..., 1] * d[1] + normals[..., 2] * d[2]


def _unit(vectors: np.ndarray) -> np.ndarray:
    """Rows scaled to unit length (zero rows stay zero), in their own precision."""
    norm = np.sqrt((vectors * vectors).sum(axis=1))
    return vectors / np.where(norm > 0, norm, 1.0)[:, None]


def body_colours(n_bodies: int, core_count: int) -> np.ndarray:
    """(B, 3) base colours: the core colour, then ash grey with a little lightness jitter."""
    jitter = np.random.default_rng(20210607).uniform(-1.0, 1.0, n_bodies)
    colours = np.asarray(COATING_COLOUR)[None, :] * (1.0 + _LIGHTNESS_SPREAD * jitter[:, None])
    colours[:core_count] = CORE_COLOUR
    return np.clip(colours, 0.0, 1.0).astype(np.float32)


def shade_view(
    screen: np.ndarray,
    faces: np.ndarray,
    face_body: np.ndarray,
    corner_normals: np.ndarray,
    colours: np.ndarray,
    basis: np.ndarray,
    centre: np.ndarray,
    half_width: float,
    resolution: int,
) -> np.ndarray:
    """Render one view to a (resolution, resolution, 3) RGB image in [0, 1] (white ground).

    ``screen`` holds the vertices in view coordinates (:func:`to_view`); the
    image spans ``centre ± half_width`` in the first two of them.
    """
    size = resolution * _SUPERSAMPLE
    scale = size / (2.0 * half_width)
    u = (screen[:, 0] - centre[0] + half_width) * scale
    v = (centre[1] + half_width - screen[:, 1]) * scale
    front = FrontFaces(u, v, screen[:, 2], faces, size)
    image = np.ones((resolution, resolution, 3), dtype=np.float32)
    if len(front.index) == 0:
        return image
    # Depth cue: surfaces darken from the nearest to the farthest corner of the faces
    # turned to the viewer (the visible surface spans nearly all of that depth: at the
    # silhouette the view sees the far side's rim).
    front_depth = screen[faces[front.index], 2]
    nearest = float(front_depth.max())
    span = nearest - float(front_depth.min())
    span = span if span > 0 else 1.0
    # Lambert light at every corner (its normal smoothed across the faces around it, or
    # the face's own on a crease: corner_normals), interpolated across the face. The
    # faces are a pixel or a few across; on the demo's picture this differs from the
    # light of the interpolated normal by a quarter of a grey level on average.
    normals = corner_normals[front.index]
    key = np.asarray(_KEY_DIRECTION) @ basis
    light = (
        _AMBIENT
        + _KEY_LIGHT * np.maximum(_dot(normals, key / np.linalg.norm(key)), 0.0)
        + _FILL_LIGHT * np.maximum(_dot(normals, basis[2]), 0.0)
    )
    # One row per front face: the light at its corners 0, 1, 2, then its colour.
    body_of = face_body[front.index]
    table = np.column_stack([light, colours[body_of]]).astype(np.float32)
    planes = front.planes[:6]

    # Band by band of rows, each scanned with the rows just above and below it (the
    # outline looks at them), so that every buffer stays small enough for the cache.
    for top in range(0, size, _BAND_ROWS):
        bottom = min(top + _BAND_ROWS, size)
        above, below = max(top - 1, 0), min(bottom + 1, size)
        depth, seen = front.scan(above, below)
        band = slice((top - above) * size, (bottom - above) * size)
        inside = np.flatnonzero(seen[band] >= 0)
        face = seen[band][inside]
        rows = table[face]
        w0, w1, w2 = barycentric(planes, face, inside + top * size, size).T
        shade = w0 * rows[:, 0] + w1 * rows[:, 1] + w2 * rows[:, 2]
        cue = 1.0 - _DEPTH_CUE * np.clip((nearest - depth[band][inside]) / span, 0.0, 1.0)
        pixels = np.ones(((bottom - top) * size, 3), dtype=np.float32)
        pixels[inside] = rows[:, 3:] * (shade * cue.astype(np.float32))[:, None]
        pixels = pixels.reshape(bottom - top, size, 3)
        body = np.where(seen >= 0, body_of[seen], -1).reshape(-1, size)
        outline = _outline(body, depth.reshape(-1, size))
        pixels[outline[top - above : bottom - above]] *= _OUTLINE
        image[top // _SUPERSAMPLE : bottom // _SUPERSAMPLE] = downsample(pixels, _SUPERSAMPLE)
    return image


def _outline(body: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """(rows, columns) mask of the outline pixels of a band of rows.

    Where the visible body changes between two neighbouring pixels the farther one is
    outline (background, body ``-1`` and depth ``-inf``, counts as farthest).
    """
    edge = np.zeros(body.shape, dtype=bool)
    for a, b in (
        ((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
        ((slice(None, -1), slice(None)), (slice(1, None), slice(None))),
    ):
        differs = body[a] != body[b]
        a_farther = depth[a] < depth[b]
        edge[a] |= differs & a_farther
        edge[b] |= differs & ~a_farther
    return edge


def downsample(image: np.ndarray, factor: int) -> np.ndarray:
    """Average each ``factor`` × ``factor`` block of pixels of an (H, W, 3) image.

    As the sum of the ``factor`` × ``factor`` strided sub-images: about five times faster than the
    mean of a reshaped view (one pass per sub-image instead of a reduction over two
    axes of a six-dimensional view), and equal to it to float32 rounding.
    """
    total = np.zeros_like(image[::factor, ::factor])
    for row in range(factor):
        for column in range(factor):
            total += image[row::factor, column::factor]
    return total * np.float32(1.0 / factor**2)
