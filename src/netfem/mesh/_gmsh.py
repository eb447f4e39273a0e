"""A gmsh API session that never opens a GUI and always cleans up.

gmsh is a process-wide singleton. ``gmsh_session`` initialises it (without
signal handlers, so that it is safe inside worker processes: docs/facts.md,
"Software stack"), yields a fresh model, and finalises on exit -- also on error. If
the caller already holds an initialised gmsh, the session only adds and later
removes its own model and leaves the caller's state alone.
"""

from __future__ import annotations

import contextlib
import itertools
from typing import Iterator

import gmsh

_counter = itertools.count()


@contextlib.contextmanager
def gmsh_session(model_name: str = "netfem") -> Iterator[None]:
    """Context manager: an initialised gmsh with an empty current model."""
    owner = not gmsh.isInitialized()
    if owner:
        # No config files (a user's gmshrc must not change the mesh), no signal
        # handlers (interruptible=False), no GUI.
        gmsh.initialize(["netfem", "-nopopup"], readConfigFiles=False, interruptible=False)
    name = f"{model_name}-{next(_counter)}"
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.Verbosity", 1)
        # One thread: transfinite meshing is cheap and results must not depend on
        # scheduling (docs/architecture.md, "Reproducibility": bit for bit).
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.option.setNumber("Mesh.MaxNumThreads3D", 1)
        gmsh.model.add(name)
        gmsh.model.setCurrent(name)
        yield
    finally:
        try:
            if owner:
                gmsh.finalize()
            else:
                with contextlib.suppress(Exception):
                    gmsh.model.setCurrent(name)
                    gmsh.model.remove()
        except Exception:  # pragma: no cover - finalisation must not mask the real error
            pass
