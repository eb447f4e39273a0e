"""netfem: multiscale finite elements with Voronoi fiber-network RVEs.

Reproduces Lai, Hadi, Tranquillo & Barocas, J. Biomech. Eng. 135 (2013):
cells as spherical inclusions in a fibrous extracellular matrix.
"""

__version__ = "0.1.0"
