"""Growing an aggregate: the arrival plan, random directions and orientations, shooting
a body along a ray, and the placement driver."""
