"""The Python API examples (examples/*.py, shown in README.md § Python API) run and give physical answers.

Each example is run once as a script (``runpy``, in an empty temporary working directory: it needs no
file of the study's results and writes none) and its variables are checked against what mechanics
says, not against numbers it happened to print; then that it prints them.
"""

import contextlib
import io
import re
import runpy
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
#: README order of the examples' code blocks
ORDER = ("one_rve.py", "one_case.py")


def run_example(name, workdir):
    """Run examples/``name`` as ``__main__`` in ``workdir``: its variables, with what it printed as ``_stdout``."""
    out = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(out):
        mp.chdir(workdir)
        variables = runpy.run_path(str(EXAMPLES / name), run_name="__main__")
    assert not any(Path(workdir).iterdir()), f"examples/{name} wrote files"
    return {**variables, "_stdout": out.getvalue()}


@pytest.fixture(scope="module")
def rve(tmp_path_factory):
    return run_example("one_rve.py", tmp_path_factory.mktemp("one_rve"))


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    return run_example("one_case.py", tmp_path_factory.mktemp("one_case"))


# ----------------------------------------------------------------------------- one RVE
def test_rve_example_is_in_uniaxial_stress_at_ten_percent(rve):
    u = rve["result"]
    assert u.stretch[-1] == pytest.approx(1.10, rel=1e-15)
    s = u.sigma[-1, 0]  # dimensionless; solve_uniaxial's convergence test: |σ22|, |σ33| ≤ 1e-8 |σ11| + 1e-10
    assert max(abs(s[1, 1]), abs(s[2, 2])) <= 1e-8 * abs(s[0, 0]) + 1e-10
    assert u.n_negative_pivots[0] == 0  # a stable equilibrium, not a saddle


def test_rve_example_stress_is_tensile_and_stiffening(rve):
    u = rve["result"]
    sigma11 = rve["sigma11_kPa"]
    assert sigma11 == u.sigma_kPa[-1, 0, 0, 0] > 0.0  # stretched fibers pull: σ11 > 0
    # The fiber law, Eq. (3), stiffens exponentially with fiber stretch and the fibers align with the load,
    # so σ11(ε) is convex from σ11(0) = 0, which makes σ11(10 %) ≥ 2 σ11(5 %) (linear: exactly 2).
    assert u.stretch[10] == pytest.approx(1.05, rel=1e-15)
    assert sigma11 > 2.0 * u.sigma_kPa[10, 0, 0, 0]


def test_rve_example_contracts_laterally_more_than_an_incompressible_solid(rve):
    # A fiber network is not a continuum with a fixed volume: its fibers (φ = 4 % of the volume, no
    # interstitial phase modelled) rotate toward the stretch axis and draw the crosslinks in laterally, so
    # the network loses volume (J < 1): an apparent Poisson ratio above 0.5, the isotropic incompressible
    # value. Collagen gels, on which the fiber law is fitted, contract so, and the paper's network matrix
    # has ν* far above its continuum matrices' 0.3.
    u = rve["result"]
    lam = u.stretch[-1]
    nu12, nu13, nu = rve["nu12"], rve["nu13"], rve["nu"]
    assert nu == pytest.approx((nu12 + nu13) / 2, rel=1e-15)
    assert nu > 0.5
    # ν_i = -ln F_ii / ln λ (solve_uniaxial) ⇒ J = λ F22 F33 = λ^(1 - ν12 - ν13): ν > 0.5 ⇔ J < 1
    J = u.volume_ratio[-1, 0]
    assert J == pytest.approx(lam ** (1.0 - nu12 - nu13), rel=1e-12)
    assert J < 1.0


def test_rve_example_prints_what_it_computed(rve):
    assert f"sigma11 at 10 % stretch = {rve['sigma11_kPa']:.4g} kPa" in rve["_stdout"]
    assert f"Poisson ratio nu = {rve['nu']:.3f}" in rve["_stdout"]


# ----------------------------------------------------------------------------- one case
def test_case_example_linear_rigid_cell_lies_between_the_matrix_and_a_kinematic_bound(case):
    ds, spec, mesh = case["ds_linear"], case["linear"], case["mesh"]
    final = ds.isel(step=-1)
    eps = float(final.engineering_strain)
    assert eps == pytest.approx(0.10, rel=1e-12)
    sigma = float(final.composite_stress_11)
    G, nu = spec.G_m_kPa, spec.nu_m
    # Lower bound, exact for the hex8 solution too: its displacement field is zero in the cell, so it is
    # admissible for the cell-free problem on the same mesh with the same energy; the cell-free minimum
    # (uniform uniaxial stress, which hex8 represents exactly) is therefore no larger, and for a linear
    # problem under one prescribed displacement the minimum energy is ½ force × displacement
    # (Clapeyron). So the rigid cell can only stiffen the matrix: σ11* > E_m ε, E_m = 2 G (1 + ν).
    E_m = 2.0 * G * (1.0 + nu)
    assert sigma > E_m * eps
    # Upper bound of the continuum answer: the field u1 = δ max(0, x1 - a)/(1 - a), u2 = u3 = 0, with a the
    # cell's largest x1, is zero in the cell and meets Fig. 1b's conditions; its energy gives
    # σ11* ≤ M ε / (1 - a), M = 2 G (1 - ν)/(1 - 2ν) (uniaxial strain of the slab x1 > a). hex8 lies
    # above the continuum answer only by its discretization error (a few %: this 56-element mesh gives
    # E* 2.3 % above the study's 592-element cell10 mesh), far inside the factor ~2.6 of this bound.
    a = float(mesh.nodes[mesh.cell_nodes, 0].max())
    M = 2.0 * G * (1.0 - nu) / (1.0 - 2.0 * nu)
    assert sigma < M * eps / (1.0 - a)
    # Hooke's law: one linear problem per step, so the composite stress is proportional to the strain.
    strain = ds.engineering_strain.values[1:]
    np.testing.assert_allclose(ds.composite_stress_11.values[1:] / strain, sigma / eps, rtol=1e-9)


def test_case_example_network_matrix_is_tensile_stiffening_and_contracts_strongly(case):
    ds = case["ds_network"]
    assert case["network"].is_network and ds.attrs["case"] == "rigid_network_10"
    eps = ds.engineering_strain.values
    sigma = ds.composite_stress_11.values
    assert eps[-1] == pytest.approx(0.10, rel=1e-12) and eps[2] == pytest.approx(0.05, rel=1e-12)
    assert sigma[-1] > 0.0
    # stiffening fibers (Eq. 3) and alignment: a convex σ11(ε) from 0 (see the RVE test above)
    assert sigma[-1] > 2.0 * sigma[2]
    # the network matrix loses volume as a single RVE does (see above): ν* > 0.5
    assert float(ds.composite_poisson_ratio.values[-1]) > 0.5


def test_case_example_prints_what_it_computed(case):
    for ds in (case["ds_linear"], case["ds_network"]):
        final = ds.isel(step=-1)
        assert (f"{ds.attrs['case']}: strain 0.100, sigma11* = {float(final.composite_stress_11):.4g} kPa, "
                f"nu* = {float(final.composite_poisson_ratio):.3f}") in case["_stdout"]


# ----------------------------------------------------------------------------- README
def readme_python_api_blocks(text: str) -> list[str] | None:
    """The ```python blocks of the README's '## Python API' section (None: no such section)."""
    m = re.search(r"^## Python API[ \t]*\n(.*?)(?=^## |\Z)", text, flags=re.M | re.S)
    if m is None:
        return None
    return re.findall(r"^```python\n(.*?)^```", m.group(1), flags=re.M | re.S)


def test_readme_python_api_shows_the_example_files_verbatim():
    blocks = readme_python_api_blocks((ROOT / "README.md").read_text(encoding="utf-8"))
    if blocks is None:
        pytest.skip("README.md has no '## Python API' section yet (its code blocks are examples/one_rve.py "
                    "and examples/one_case.py)")
    files = [(EXAMPLES / name).read_text(encoding="utf-8") for name in ORDER]
    names = ", ".join(f"examples/{n}" for n in ORDER)
    assert blocks == files, f"README.md '## Python API' code blocks are not, in this order, {names}"
