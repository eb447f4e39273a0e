"""Voronoi fiber networks: data model, generator, pools, orientation tensor.

The generator and the pools (scipy, netCDF) are imported on first use, so that a light import of the
package (the command line's defaults, ``netfem.network.defaults``) stays light.
"""

import importlib

from netfem.network.model import FACE_NAMES, Network, validate_network

_LAZY = {
    "NetworkPool": "netfem.network.pool",
    "generate_pool": "netfem.network.pool",
    "read_pool": "netfem.network.pool",
    "write_pool": "netfem.network.pool",
    "generate_voronoi_network": "netfem.network.voronoi",
}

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


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'netfem.network' has no attribute {name!r}")
