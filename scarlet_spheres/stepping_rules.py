"""The choices of the stepping search's start and outward steps.

No imports: the ``[spheres]`` option table declares them without loading the contact code.
"""

#: Where the stepping search starts: 1.1 sizes before the body's bounding sphere meets the
#: aggregate (ours), or one size beyond where its centre line leaves the outermost sphere
#: (SCARLET-1.0 as coded).
STEPPING_STARTS = ("bounding_sphere", "ray_exit")
#: How its outward steps go: constant δ₂·size (ours), or growing m·δ₂·size (as coded).
OUTWARD_STEPS = ("constant", "growing")
