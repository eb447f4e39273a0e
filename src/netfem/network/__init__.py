"""Voronoi fiber networks: data model, generator, pools, orientation tensor."""

from netfem.network.model import FACE_NAMES, Network, validate_network
from netfem.network.pool import NetworkPool, generate_pool, read_pool, write_pool
from netfem.network.voronoi import generate_voronoi_network

__all__ = [
    "FACE_NAMES",
    "Network",
    "NetworkPool",
    "generate_pool",
    "generate_voronoi_network",
    "read_pool",
    "validate_network",
    "write_pool",
]
