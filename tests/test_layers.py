"""The package's layers import only downward — entry (cli, commands) → analysis → study → fem → rve →
mesh | network → geometry | theory and the leaf helpers (docs/architecture.md) — checked by the
import-linter contract in pyproject.toml: a module that imports from a layer above its own breaks it."""

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_the_layer_contract_holds():
    lint = Path(sys.executable).with_name("lint-imports")
    proc = subprocess.run([str(lint)], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert "1 kept, 0 broken" in proc.stdout


def test_the_mesh_and_the_finite_elements_share_one_hex8():
    """One home for the element's geometry: the mesher's and the finite elements' faces, nodes and Gauss
    rule are the same objects (no copy that could drift)."""
    from netfem.fem import faces, hex8
    from netfem.geometry import hex8 as geometry
    from netfem.mesh import box, quality, topology

    assert box.HEX_FACES is topology.HEX_FACES is faces.HEX_FACES is hex8.HEX_FACES is geometry.HEX_FACES
    assert hex8.reference_gradients is geometry.reference_gradients is box.reference_gradients
    assert quality.NODE_XI is geometry.NODE_XI
