"""Voronoi fiber networks: data model, generator, pools, orientation tensor."""

from netfem.network.model import FACE_NAMES, Network, validate_network

__all__ = ["FACE_NAMES", "Network", "validate_network"]
