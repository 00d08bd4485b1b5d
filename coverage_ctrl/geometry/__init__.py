"""Regions, densities, quadrature, the bounded Voronoi partition and its derivatives.

Nothing here knows about time, agents' dynamics or controllers."""
