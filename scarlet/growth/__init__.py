"""Growing an aggregate: arrivals, directions, orientations, shooting and the driver.

The arrival plan of the coating particles, random directions and orientations,
shooting a body along a ray, and the placement driver.
"""
