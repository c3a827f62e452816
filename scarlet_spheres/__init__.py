"""Sphere-composite collision backend: the method of SCARLET-1.0, with exact contact.

Sphere-composite collision backend: the method of SCARLET-1.0 (Rossi & Bonadonna,
Geosci. Model Dev. 14, 4379–4400, 2021), with exact analytic contact.

Each shape is filled with non-overlapping spheres (:mod:`scarlet_spheres.packing`) into
a body (:mod:`scarlet_spheres.body`), and bodies touch when their spheres do: closed-form
pair geometry (:mod:`scarlet_spheres.impacts`), grouped clusters
(:mod:`scarlet_spheres.clusters`), the aggregate's spheres and their exact first impact
(:mod:`scarlet_spheres.sphere_set`), first contact by impact or by the paper's stepping
(:mod:`scarlet_spheres.contact`), a whole cone of candidates at once
(:mod:`scarlet_spheres.batched`, compiled in :mod:`scarlet_spheres.compiled`). The
backend itself, registered as ``spheres``, is :class:`scarlet_spheres.backend.SphereBackend`.
"""

from scarlet_spheres.backend import SphereBackend, SphereScene
from scarlet_spheres.body import SphereBody

__all__ = ["SphereBackend", "SphereBody", "SphereScene"]
