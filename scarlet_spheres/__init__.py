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

from typing import TYPE_CHECKING

from scarlet.runtime.lazy import lazy_exports

if TYPE_CHECKING:  # the names below, for type checkers and editors
    from scarlet_spheres.backend import SphereBackend
    from scarlet_spheres.body import SphereBody
    from scarlet_spheres.scene import SphereScene

#: Imported on first use: a module of this package (the backend's option declarations,
#: read by every config) must not load the whole backend.
_EXPORTS = {
    "SphereBackend": "scarlet_spheres.backend",
    "SphereBody": "scarlet_spheres.body",
    "SphereScene": "scarlet_spheres.scene",
}
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)

__all__ = ["SphereBackend", "SphereBody", "SphereScene"]
