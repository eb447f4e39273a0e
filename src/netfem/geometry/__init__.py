"""Geometry of the elements, shared by the mesher and the finite elements (the lowest layer)."""
