"""The choices of the ``[spheres]`` options that pick a rule of the packing or the search.

No imports: the ``[spheres]`` option table declares them without loading the packing or
the contact code.
"""

#: Where the packing's first sphere goes: the largest one at the centre of mass (ours), at
#: the first random interior point drawn (SCARLET-1.0's ``barycenterMode = 0``), or at the
#: mean of a random sample of the mesh's vertices (its ``barycenterMode = 1``).
FIRST_SPHERES = ("centre", "random", "vertex_mean")
#: Where the stepping search starts: 1.1 sizes before the body's bounding sphere meets the
#: aggregate (ours), or one size beyond where its centre line leaves the outermost sphere
#: (SCARLET-1.0 as coded).
STEPPING_STARTS = ("bounding_sphere", "ray_exit")
#: How its outward steps go: constant δ₂·size (ours), or growing m·δ₂·size (as coded).
OUTWARD_STEPS = ("constant", "growing")
#: Which sphere pairs the stepping search counts as overlapping: any that penetrate,
#: including a sphere lying inside another (ours), or only those whose surfaces cross
#: (SCARLET-1.0's ``countIntersections2020``: a sphere inside another does not count).
OVERLAP_TESTS = ("penetration", "surfaces_cross")
