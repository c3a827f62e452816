"""The scene of the sphere-composite backend: the aggregate's spheres and first contact.

A :class:`SphereScene` holds the placed bodies' spheres
(:class:`~scarlet_spheres.sphere_set.SphereSet`) and finds where a moving body first
touches them: by exact time of impact
(:mod:`scarlet_spheres.contact`, a whole cone of candidates at once through
:mod:`scarlet_spheres.batched`) or by the paper's stepping search.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from scarlet.backend.interface import CandidateBound, Contact, ContactQuery, Contacts, Scene
from scarlet_spheres.batched import batched_contacts
from scarlet_spheres.batched_stepping import SteppingRule, stepping_contacts
from scarlet_spheres.body import SphereBody, moving_spheres, placed_spheres
from scarlet_spheres.clusters import MovingSpheres
from scarlet_spheres.contact import analytic_contact, stepping_contact
from scarlet_spheres.impacts import transform_points
from scarlet_spheres.sphere_set import SphereSet

if TYPE_CHECKING:
    from scarlet.placements import Placement


class SphereScene(Scene):
    """Collision state of an aggregate of sphere composites.

    Parameters
    ----------
    contact
        ``"analytic"`` (exact time of impact) or ``"stepping"`` (the paper's search).
    step, fine_step
        δ and δ₂ of the stepping search, as fractions of the particle size.
    stepping_start, outward_steps, overlap_test
        Where the stepping search starts, how its outward steps go and which sphere
        pairs it counts as overlapping (:func:`scarlet_spheres.contact.stepping_contact`).
    """

    def __init__(
        self,
        contact: str = "analytic",
        step: float = 0.05,
        fine_step: float = 5e-4,
        stepping_start: str = "bounding_sphere",
        outward_steps: str = "constant",
        overlap_test: str = "penetration",
    ):
        self.contact = contact
        self.step = step
        self.fine_step = fine_step
        self.stepping_start = stepping_start
        self.outward_steps = outward_steps
        self.overlap_test = overlap_test
        self.spheres = SphereSet()

    def __len__(self) -> int:
        return len(self.spheres)

    def add(self, body: SphereBody, placement: Placement) -> int:
        """Fix ``body`` at ``placement``; return its scene index."""
        return self.spheres.add(*placed_spheres(body, placement), body.group_starts)

    def first_contact(self, query: ContactQuery, min_travel: float = 0.0) -> Contact | None:
        """Translate the query's body from its start along its direction until it touches.

        In ``"analytic"`` mode the final gap is in [0, ``tolerance``] (in practice a few
        units of round-off). In ``"stepping"`` mode it is below the last outward step
        (at most a few ``fine_step`` × size), the paper's resolution, and partners are the
        bodies within the larger of that and ``tolerance``. ``min_travel``: see
        :meth:`scarlet.backend.interface.Scene.first_contact` (used by the analytic mode).
        """
        body = query.body
        moving = moving_spheres(body, query.scale, query.rotation, query.start, query.direction)
        if self.contact == "analytic":
            return analytic_contact(
                self.spheres, moving, query.max_travel, query.tolerance, min_travel
            )
        size = body.shape.feret * query.scale
        result = stepping_contact(
            self.spheres,
            moving,
            query.max_travel,
            query.tolerance,
            size,
            self.step,
            self.fine_step,
            start=self.stepping_start,
            outward=self.outward_steps,
            line_point=transform_points(
                body.reference[None], query.scale, query.rotation, query.start
            )[0],
            overlap=self.overlap_test,
        )
        return None if result is None else result.contact

    def first_contacts(self, query: ContactQuery, bound: CandidateBound | None = None) -> Contacts:
        """First contacts of a batch of candidates.

        See :meth:`scarlet.backend.interface.Scene.first_contacts`. All at once
        (:func:`scarlet_spheres.batched.batched_contacts` in ``"analytic"`` mode,
        :func:`scarlet_spheres.batched_stepping.stepping_contacts` in ``"stepping"``
        mode), the same contacts as :meth:`first_contact` gives one by one; a single
        candidate (loose setups) goes to :meth:`first_contact`.
        """
        if len(query) == 1:
            return super().first_contacts(query, bound)
        if self.contact == "analytic":
            return batched_contacts(self.spheres, query, bound)
        rule = SteppingRule(
            self.step, self.fine_step, self.stepping_start, self.outward_steps, self.overlap_test
        )
        size = query.body.shape.feret * query.scale
        return stepping_contacts(self.spheres, query, rule, size, bound)

    def overlapping(
        self, body: SphereBody, placement: Placement, tolerance: float
    ) -> tuple[int, ...]:
        """Scene indices of the bodies that ``body`` at ``placement`` penetrates.

        Penetrating means by more than ``tolerance``; a sphere inside another counts.
        """
        centres, radii = placed_spheres(body, placement)
        moving = MovingSpheres(centres, radii, body.group_starts, np.array([1.0, 0.0, 0.0]))
        _, j, _ = self.spheres.close_pairs(moving, 0.0, -tolerance)
        return tuple(int(i) for i in np.unique(self.spheres.owner[j]))
