"""The z-buffer scan against a brute-force test of every pixel against every triangle."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from scarlet.plotting import raster


def brute_force(u, v, depth, faces, size):
    """Nearest front-facing triangle and its depth at every pixel centre, by testing all."""
    tu, tv, tz = u[faces], v[faces], depth[faces]
    area2 = (tu[:, 1] - tu[:, 0]) * (tv[:, 2] - tv[:, 0]) - (tu[:, 2] - tu[:, 0]) * (
        tv[:, 1] - tv[:, 0]
    )
    pv, pu = np.mgrid[0:size, 0:size] + 0.5
    pu, pv = pu.reshape(-1, 1), pv.reshape(-1, 1)

    # Barycentric weights by signed sub-areas (P, F), independent of the rasteriser's planes.
    def sub_area(a, b):
        return (tu[:, b] - pu) * (tv[:, a] - pv) - (tu[:, a] - pu) * (tv[:, b] - pv)

    w0, w1 = sub_area(1, 2) / -area2, sub_area(2, 0) / -area2
    w2 = 1.0 - w0 - w1
    inside = (w0 >= -1e-9) & (w1 >= -1e-9) & (w2 >= -1e-9) & (area2 < -1e-12)
    z = np.where(inside, w0 * tz[:, 0] + w1 * tz[:, 1] + w2 * tz[:, 2], -np.inf)
    nearest = z.argmax(axis=1)
    best = z[np.arange(len(z)), nearest]
    return best, np.where(np.isfinite(best), nearest, -1)


def scan_whole(u, v, depth, faces, size):
    """The whole raster in one band: nearest depth, index into ``faces`` (-1: empty), scan."""
    front = raster.FrontFaces(u, v, depth, faces, size)
    depth_buffer, seen = front.scan(0, size)
    return depth_buffer, np.where(seen >= 0, front.index[seen], -1), front, seen


def random_triangles(rng, n, size):
    """``n`` triangles of 1–12 pixels, some partly off the raster, random depths."""
    centres = rng.uniform(-2.0, size + 2.0, (n, 2))
    corners = centres[:, None, :] + rng.uniform(-6.0, 6.0, (n, 3, 2))
    u, v = corners[..., 0].reshape(-1), corners[..., 1].reshape(-1)
    depth = np.repeat(rng.uniform(0.0, 10.0, n), 3) + rng.uniform(-0.5, 0.5, 3 * n)
    return u, v, depth, np.arange(3 * n).reshape(n, 3)


@pytest.mark.parametrize("chunk", [1 << 16, 50])
def test_rasterise_matches_brute_force(monkeypatch, chunk):
    # Small chunks split the triangles into many ranges: the result must not change.
    monkeypatch.setattr(raster, "_CHUNK_CANDIDATES", chunk)
    rng = np.random.default_rng(7)
    size = 48
    u, v, depth, faces = random_triangles(rng, 400, size)
    depth_buffer, face_buffer, front, seen = scan_whole(u, v, depth, faces, size)
    best, nearest = brute_force(u, v, depth, faces, size)
    # About half the triangles face away (random winding) and are culled.
    assert 0 < (face_buffer >= 0).sum() < size * size
    assert np.array_equal(face_buffer, nearest)
    covered = nearest >= 0
    assert np.allclose(depth_buffer[covered], best[covered], rtol=0.0, atol=1e-9)
    assert np.isneginf(depth_buffer[~covered]).all()
    pixel = np.flatnonzero(covered)
    weights = raster.barycentric(front.planes[:6], seen[pixel], pixel, size)
    assert weights.shape == (covered.sum(), 3) and weights.dtype == np.float32
    assert np.allclose(weights.sum(axis=1), 1.0, atol=1e-6)
    # The weights reproduce the pixel centres from the triangle's corners.
    pu = (weights * u[faces[face_buffer[pixel]]]).sum(axis=1)
    assert np.allclose(pu, pixel % size + 0.5, atol=1e-4)


@pytest.mark.parametrize("band", [1, 7, 48])
def test_bands_of_rows_scan_as_the_whole_raster(band):
    rng = np.random.default_rng(11)
    size = 48
    u, v, depth, faces = random_triangles(rng, 400, size)
    depth_buffer, _, front, seen = scan_whole(u, v, depth, faces, size)
    parts = [front.scan(top, min(top + band, size)) for top in range(0, size, band)]
    assert np.array_equal(np.concatenate([d for d, _ in parts]), depth_buffer)
    assert np.array_equal(np.concatenate([s for _, s in parts]), seen)


def test_pixels_on_a_shared_edge_are_covered_once_or_twice_but_never_missed():
    # Two triangles of a square split along its diagonal, corners on pixel centres.
    u = np.array([0.5, 8.5, 8.5, 0.5])
    v = np.array([0.5, 0.5, 8.5, 8.5])
    faces = np.array([[0, 2, 1], [0, 3, 2]])
    _, face_buffer, _, _ = scan_whole(u, v, np.zeros(4), faces, 10)
    square = face_buffer.reshape(10, 10)[:9, :9]
    assert (square >= 0).all()
    # The diagonal's pixels go to the later triangle (ties: the later one wins).
    assert (np.diag(square) == 1).all()
    assert (face_buffer.reshape(10, 10)[9] == -1).all()


def test_to_view_is_the_product_with_the_basis():
    vertices = np.random.default_rng(3).normal(size=(50, 3))
    basis = raster.view_basis(25.0, -60.0)
    assert np.allclose(raster.to_view(vertices, basis), vertices @ basis.T, rtol=0, atol=1e-12)


@pytest.mark.parametrize("band_rows", [2, 6, 10_000])
def test_shading_does_not_depend_on_the_bands(monkeypatch, band_rows):
    # Two spheres, one partly behind the other, so that outlines cross band boundaries.
    vertices, faces, face_body = [], [], []
    for body, (centre, radius) in enumerate((((0.0, 0.0, 0.0), 1.0), ((0.9, 0.3, 0.8), 0.6))):
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=radius)
        faces.append(mesh.faces + sum(len(v) for v in vertices))
        vertices.append(mesh.vertices + centre)
        face_body.append(np.full(len(mesh.faces), body))
    vertices, faces, face_body = np.vstack(vertices), np.vstack(faces), np.concatenate(face_body)
    basis = raster.view_basis(25.0, -60.0)
    arguments = (
        raster.to_view(vertices, basis),
        faces,
        face_body,
        raster.corner_normals(vertices, faces),
        raster.body_colours(2, 1),
        basis,
        np.array([0.3, 0.2]),
        1.8,
        40,
    )
    reference = raster.shade_view(*arguments)
    monkeypatch.setattr(raster, "_BAND_ROWS", band_rows)
    banded = raster.shade_view(*arguments)
    assert np.array_equal(banded, reference)
    # Background white in the corner, outline pixels darker than any lit surface.
    assert reference.shape == (40, 40, 3)
    assert (reference[0, 0] == 1.0).all()
    assert reference.min() < 0.3


def test_corner_normals_keep_creases_sharp_and_smooth_the_rest():
    # A cube: every vertex is on a crease, so each corner takes its face's normal.
    cube = trimesh.creation.box()
    normals = raster.corner_normals(cube.vertices, cube.faces)
    assert normals.shape == (12, 3, 3) and normals.dtype == np.float32
    assert np.allclose(normals, cube.face_normals[:, None, :], atol=1e-6)
    # A sphere: no crease, each corner takes the smoothed normal, about the radius.
    ball = trimesh.creation.icosphere(subdivisions=3)
    normals = raster.corner_normals(ball.vertices, ball.faces)
    radial = (
        ball.vertices[ball.faces] / np.linalg.norm(ball.vertices[ball.faces], axis=2)[..., None]
    )
    assert np.allclose(np.linalg.norm(normals, axis=2), 1.0, atol=1e-6)
    assert np.degrees(np.arccos(np.clip((normals * radial).sum(axis=2), -1, 1))).max() < 1.0
