"""The candidates of one cone and the engine's choice among them (specification §3).

A cone is N_r rays uniform on the cap of half-angle Ω about an axis, through an apex,
and N_o orientations per ray. All its candidates go to the backend in one batch
(``Scene.first_contacts``); the winner is the one that stops closest to a target point.
Once a candidate's stop is known, another can only win if it stops inside the ball about
the target through that stop, so the backend may ask for the travel at which each path
enters that ball (:class:`SelectionBound`): a body stopped before it is discarded, and the
backend may say so as soon as it knows, without refining the contact. The choice is
exactly the one without this shortcut. Particle–cluster growth (:mod:`scarlet.growth.driver`)
shoots particles this way; cluster–cluster growth shoots clusters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scarlet.backend.interface import Body, ContactQuery, Contacts, Scene
from scarlet.config.build_config import PlacementConfig
from scarlet.growth.sampling import cap_directions, rotations


def entry_travel(
    start: np.ndarray, ray: np.ndarray, target: np.ndarray, radius: float
) -> np.ndarray | float:
    """Travel along a path before it enters a ball, less a safety margin.

    Travel along ``start − s·ray`` (s ≥ 0) before the path enters the ball of
    ``radius`` about ``target``, less a safety margin against round-off.

    Every point of the path before it is farther than ``radius`` from the target;
    ``inf`` when the path never comes that close. ``start`` and ``ray`` may be (M, 3)
    rows (one path each): the result is then (M,).
    """
    offset = np.asarray(start) - target
    along = np.einsum("...i,...i->...", offset, ray)
    square = np.einsum("...i,...i->...", offset, offset)
    disc = along * along - (square - radius * radius)
    margin = 1e-6 * (np.sqrt(square) + radius)
    with np.errstate(invalid="ignore"):
        travel = np.where(disc < 0.0, np.inf, along - np.sqrt(disc) - margin)
    return float(travel) if travel.ndim == 0 else travel


class SelectionBound:
    """The engine's choice among the candidates of one cone, and its candidate bound.

    The winner is the candidate that stops closest to ``target`` (the first in order on
    a tie). Once some candidate's stop is known, another can only win if it stops inside
    the ball about the target through that stop: its bound is the travel at which its
    path enters that ball (:func:`entry_travel`), so that a candidate stopped before it
    is discarded without changing the choice.

    Parameters
    ----------
    starts, paths
        (M, 3) start points and unit inward rays; candidate i stops at
        ``starts[i] − travel·paths[i]``.
    target
        The point the selection measures distance from.
    """

    def __init__(self, starts: np.ndarray, paths: np.ndarray, target: np.ndarray) -> None:
        self.starts, self.paths, self.target = starts, paths, np.asarray(target, dtype=float)

    def distances(self, travel: np.ndarray) -> np.ndarray:
        """Distance from the target of each candidate's stop (``nan`` where unknown)."""
        stops = self.starts - travel[:, None] * self.paths
        with np.errstate(invalid="ignore"):
            return np.linalg.norm(stops - self.target, axis=1)

    def __call__(self, travel: np.ndarray) -> np.ndarray:
        """Per candidate, the travel below which it cannot win (the backend's bound)."""
        known = np.isfinite(travel)
        if not known.any():
            return np.zeros(len(travel))
        best = float(self.distances(np.where(known, travel, 0.0))[known].min())
        limit = entry_travel(self.starts, self.paths, self.target, best)
        return np.broadcast_to(np.asarray(limit, dtype=float), travel.shape)

    def winner(self, contacts: Contacts) -> int | None:
        """Index of the winning candidate, ``None`` if none touched."""
        eligible = np.array([p is not None for p in contacts.partners], dtype=bool)
        eligible &= np.isfinite(contacts.travel)
        if not eligible.any():
            return None
        distance = self.distances(np.where(eligible, contacts.travel, 0.0))
        distance[~eligible] = np.inf
        return int(np.argmin(distance))


@dataclass(frozen=True)
class Cone:
    """The candidates of one cone (specification §3): N_r rays within Ω, N_o turns each.

    Attributes
    ----------
    aperture_deg
        Half-angle Ω of the cap the rays are drawn on.
    n_rays, n_orientations
        N_r and N_o.
    orientation
        ``"uniform"`` on SO(3) or the paper's Z–X–Z angles (:func:`rotations`).
    """

    aperture_deg: float
    n_rays: int
    n_orientations: int
    orientation: str = "uniform"

    @classmethod
    def of(cls, placement: PlacementConfig) -> Cone:
        """The cone of a ``[placement]`` table."""
        return cls(
            placement.cone_aperture_deg,
            placement.n_rays,
            placement.n_orientations,
            placement.orientation,
        )


@dataclass(frozen=True)
class Landing:
    """Where the winning candidate of a cone stopped: its rotation, centre and partners."""

    rotation: np.ndarray
    position: np.ndarray
    partners: tuple[int, ...]
    #: Unit vector against the motion (from the aggregate towards the start).
    path: np.ndarray


def search_cone(
    scene: Scene,
    body: Body,
    scale: float,
    cone: Cone,
    rng: np.random.Generator,
    *,
    axis: np.ndarray,
    apex: np.ndarray,
    target: np.ndarray,
    reach: float,
    tolerance: float,
    reference: np.ndarray | None = None,
) -> tuple[Landing | None, int]:
    """Shoot the candidates of one cone at ``scene`` and keep the one closest to ``target``.

    Draws (from ``rng``, in this order) N_r rays uniform on the cap of half-angle Ω about
    ``axis`` and N_o orientations per ray; candidate (ray, turn) starts with its reference
    point at ``apex + reach·ray`` and moves back along the ray until it first touches
    (all of them in one :meth:`~scarlet.backend.interface.Scene.first_contacts` batch,
    with the :class:`SelectionBound` on the reference points). ``reach`` must put every
    start outside the scene's bodies.

    ``reference``: the body's reference point in its shape frame at scale 1
    (:meth:`Backend.reference_point <scarlet.backend.interface.Backend.reference_point>`);
    ``None`` for its centre of mass, the origin.

    Returns
    -------
    landing, misses
        The winner (``None`` if every candidate missed) and the number of misses.
    """
    rays = cap_directions(axis, cone.aperture_deg, cone.n_rays, rng)
    turns = rotations(cone.orientation, cone.n_orientations, rng, groups=len(rays))
    paths = np.repeat(rays, cone.n_orientations, axis=0)
    aims = apex + reach * paths
    starts = aims
    if reference is not None:
        starts = aims - scale * (turns @ np.asarray(reference, dtype=float))
    bound = SelectionBound(aims, paths, target)
    query = ContactQuery(body, scale, turns, starts, -paths, 2.0 * reach, tolerance)
    contacts = scene.first_contacts(query, bound)
    misses = int(np.isinf(contacts.travel).sum())
    best = bound.winner(contacts)
    if best is None:
        return None, misses
    position = starts[best] - contacts.travel[best] * paths[best]
    partners = contacts.partners[best] or ()
    return Landing(turns[best], position, partners, paths[best]), misses
