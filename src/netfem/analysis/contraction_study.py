"""The contraction study (docs/contraction-study) as its analysis reads it: cases, seeds and each run's measures.

:class:`ContractionStudy` is the one accessor the findings (:mod:`netfem.analysis.contraction_findings`), the
statistics table and the figures (:mod:`netfem.analysis.figures.fig_contraction`) read: which case is which
(matrix, cell, loading, ε_c), which seeds ran, and per run the :class:`RunMeasures` of
:func:`run_measures`. The measures need the run files (nodal displacements and the full orientation tensor per
element, which the study dataset does not hold), so :meth:`ContractionStudy.from_study` opens them beside the
study, each checked to be the run the study recorded; a test builds the accessor from runs in memory.

Lengths are in units of the box edge (the mesh's, "1"), r/a in cell radii; Ω dimensionless; tractions kPa.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from netfem.analysis.contraction import decay_exponent, direction_average, radial_component, radial_displacement
from netfem.study.cases import CaseSpec, case_spec

#: The decay exponent's fit range in cell radii (docs/contraction-study: 1.5 a ≤ r ≤ 5 a) and its geometric bins:
#: eight, a factor 1.16 each, so that a far-field mesh's node layers (a factor 1.31 apart on the axes, spread
#: across directions by the box's corners) fill most bins and no bin straddles many layers.
FIT_RANGE = (1.5, 5.0)
FIT_BINS = 8
#: The two shells of the alignment's element means, in cell radii (docs/contraction-study, C4 and C5).
NEAR = (1.0, 2.0)
FAR = (4.0, 8.0)


@dataclass(frozen=True)
class RunMeasures:
    """What the findings read of one run, at its last step. NaN where the run's kind has no such quantity
    (Ω in a continuum, the traction of an active cell) or the measure failed (``note`` says why)."""

    cell_radius: float        # a: mean |X| of the nodes shared by cell and matrix elements (box edges)
    box_edge: float           # L: the largest reference coordinate (box edges: 1)
    n: float                  # decay exponent of the direction-averaged u_r over FIT_RANGE
    n_se: float               # its regression standard error
    n_points: int             # bins used by the fit
    omega_near: float         # element-mean Ω_rr of the matrix elements whose centroid is in NEAR
    omega_far: float          # the same over FAR
    traction_kPa: float       # mean radial traction of the matrix on a rigid cell (cell_traction_kPa)
    volume_ratio: float       # V/V0 of the cell (cell_volume_ratio)
    # the traction per unit contraction at SMALL_PAIR[1] over that at SMALL_PAIR[0], from steps of the run's own path
    # (NaN where the path has no step at either): 1 for a matrix linear at small contractions
    small_linearity: float = math.nan
    note: str = ""


#: The two small contractions whose tractions per unit contraction the linearity at small ε_c compares (0.5 % and
#: 1 %: steps 5 and 10 of the 2 % run's 20)
SMALL_PAIR = (0.005, 0.01)


def small_linearity(run: xr.Dataset) -> float:
    """(T(ε2)/ε2) / (T(ε1)/ε1) for (ε1, ε2) = SMALL_PAIR, T the matrix's radial traction on a rigid cell at the steps
    whose applied contraction is ε1 and ε2; NaN for a run without those steps or without a traction."""
    if "cell_traction_kPa" not in run or "applied_contraction" not in run:
        return math.nan
    eps = run["applied_contraction"].values
    steps = [np.flatnonzero(np.abs(eps - e) <= 1e-9 * e) for e in SMALL_PAIR]
    if any(k.size == 0 for k in steps):
        return math.nan
    t1, t2 = (float(run["cell_traction_kPa"].values[k[0]]) for k in steps)
    return (t2 / SMALL_PAIR[1]) / (t1 / SMALL_PAIR[0])


def _last(run: xr.Dataset, name: str) -> float:
    return float(run[name].values[-1]) if name in run else math.nan


def cell_radius(run: xr.Dataset) -> float:
    """a of the run's mesh: the mean distance from the origin of the nodes shared by a cell element and a matrix
    element (the cell surface). ValueError naming the run when it has no such node."""
    conn = run["connectivity"].values
    region = run["element_region"].values
    surface = np.intersect1d(conn[region == 1].ravel(), conn[region == 0].ravel())
    if surface.size == 0:
        raise ValueError(f"run {run.attrs.get('case', '?')}/seed-{run.attrs.get('seed', '?')}: no node is shared by "
                         "cell and matrix elements, so no cell radius")
    return float(np.linalg.norm(run["reference_coordinates"].values[surface], axis=1).mean())


def fit_edges(a: float) -> np.ndarray:
    """(FIT_BINS + 1,) geometric bin edges of the fit range for a cell of radius ``a``."""
    return a * np.geomspace(FIT_RANGE[0], FIT_RANGE[1], FIT_BINS + 1)


def radial_profile(run: xr.Dataset, edges) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(r, direction-averaged u_r, nodes per bin) of the run's last step in the bins ``edges`` (box edges), empty
    bins left out."""
    X = run["reference_coordinates"].values
    ur = radial_displacement(X, run["displacement"].values[-1])
    return direction_average(np.linalg.norm(X, axis=1), ur, edges)


def element_omega_rr(run: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """(r of the centroid, Ω_rr) of every matrix element at the last step, finite ones only; empty arrays for a
    run without fibers."""
    if "element_omega" not in run:
        return np.empty(0), np.empty(0)
    X = run["reference_coordinates"].values
    c = X[run["connectivity"].values].mean(axis=1)
    omega = radial_component(c, run["element_omega"].transpose("step", "element", "i", "j").values[-1])
    keep = (run["element_region"].values == 0) & np.isfinite(omega)
    return np.linalg.norm(c[keep], axis=1), omega[keep]


def element_stress_rr(run: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """(r of the centroid, σ_rr in kPa) of every matrix element at the last step: the radial component at the
    centroid of the element's Gauss-point mean Cauchy stress, finite ones only."""
    X = run["reference_coordinates"].values
    c = X[run["connectivity"].values].mean(axis=1)
    sigma = run["gauss_stress"].transpose("step", "element", "gauss_point", "i", "j").values[-1].mean(axis=1)
    srr = radial_component(c, sigma)
    keep = (run["element_region"].values == 0) & np.isfinite(srr)
    return np.linalg.norm(c[keep], axis=1), srr[keep]


def _shell_mean(r: np.ndarray, values: np.ndarray, lo: float, hi: float) -> float:
    inside = (r >= lo) & (r <= hi)
    return float(values[inside].mean()) if inside.any() else math.nan


#: what every contraction run holds that the measures read (``dataset.RUN_VARIABLES``, "meshed")
MEASURED_VARIABLES = ("reference_coordinates", "displacement", "connectivity", "element_region", "cell_volume_ratio")


def run_measures(run: xr.Dataset) -> RunMeasures:
    """The :class:`RunMeasures` of one contraction run file (variables of ``dataset.RUN_VARIABLES``). ValueError
    naming the run and the variables it lacks (a constitutive-law or damaged run)."""
    missing = [v for v in MEASURED_VARIABLES if v not in run]
    if missing:
        raise ValueError(f"run {run.attrs.get('case', '?')}/seed-{run.attrs.get('seed', '?')}: no variable "
                         f"{', '.join(missing)}, which a contraction run's measures read")
    a = cell_radius(run)
    notes = []
    try:
        r, ur, _ = radial_profile(run, fit_edges(a))
        n, se, used = decay_exponent(r, ur, FIT_RANGE[0] * a, FIT_RANGE[1] * a)
    except ValueError as err:     # too few bins in the range (a coarse mesh), or no finite displacement
        n, se, used = math.nan, math.nan, 0
        notes.append(f"no decay exponent: {err}")
    r_e, om = element_omega_rr(run)
    near = _shell_mean(r_e, om, NEAR[0] * a, NEAR[1] * a) if om.size else math.nan
    far = _shell_mean(r_e, om, FAR[0] * a, FAR[1] * a) if om.size else math.nan
    if om.size and not (math.isfinite(near) and math.isfinite(far)):
        notes.append("no matrix element centroid in a shell of the alignment")
    return RunMeasures(cell_radius=a, box_edge=float(run["reference_coordinates"].values.max()), n=n, n_se=se,
                       n_points=used, omega_near=near, omega_far=far, traction_kPa=_last(run, "cell_traction_kPa"),
                       volume_ratio=_last(run, "cell_volume_ratio"), small_linearity=small_linearity(run),
                       note="; ".join(notes))


@dataclass
class ContractionStudy:
    """The cases (``specs``: name → CaseSpec, in the config's order) and runs ((case, seed) → run dataset, or a
    function that loads it) of a contraction study."""

    specs: dict[str, CaseSpec]
    runs: Mapping[tuple[str, int], xr.Dataset | Callable[[], xr.Dataset]]
    _measures: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_study(cls, ds: xr.Dataset, results: str | Path) -> "ContractionStudy":
        """The study dataset ``ds`` of ``netfem aggregate`` with its run files in ``results`` (opened when first
        read, each checked against the configuration and the study's record of it: FileNotFoundError or
        ValueError naming the file)."""
        if "config" not in ds.attrs:
            raise ValueError("the study dataset has no 'config' attribute (not made by netfem aggregate): its cases "
                             "are unknown")
        config = json.loads(ds.attrs["config"])
        cases = [str(c) for c in ds["case"].values]
        runs = {(case, int(seed)): (lambda case=case, seed=int(seed): _checked_run(ds, config, results, case, seed))
                for case in cases for seed, ok in zip(ds["seed"].values, ds["has_run"].sel(case=case).values) if ok}
        return cls({c: case_spec(config, c) for c in cases}, runs)

    def case(self, matrix: str, contraction: float | None = None, loading: str = "cell_contraction") -> str | None:
        """The first case of ``matrix`` under ``loading`` (at ε_c = ``contraction`` for a rigid cell's), else None."""
        for name, s in self.specs.items():
            if s.matrix == matrix and s.loading == loading and (
                    contraction is None or (s.contraction is not None and math.isclose(s.contraction, contraction))):
                return name
        return None

    def seeds(self, case: str) -> list[int]:
        return sorted(seed for c, seed in self.runs if c == case)

    def measures(self, case: str) -> dict[int, RunMeasures]:
        """{seed: RunMeasures} of ``case`` (each run read once)."""
        if case not in self._measures:
            out = {}
            for seed in self.seeds(case):
                run = self.runs[case, seed]
                out[seed] = run_measures(run() if callable(run) else run)
            self._measures[case] = out
        return self._measures[case]

    def run(self, case: str, seed: int) -> xr.Dataset:
        run = self.runs[case, seed]
        return run() if callable(run) else run


def _checked_run(ds: xr.Dataset, config: dict, results, case: str, seed: int) -> xr.Dataset:
    """The run file of ``case`` and ``seed``: the run the configuration describes (dataset.check_run) and the one
    the study was made from (its content hash against the study's inputs record)."""
    from netfem.analysis.dataset import check_run, open_run, run_file
    from netfem.provenance import content_sha256
    from netfem.study.lineage import recorded_inputs, run_role

    path = run_file(Path(results), case, seed)
    run = open_run(path)
    check_run(run, path, config, case, seed)
    expected = (recorded_inputs(ds.attrs, "the study") or {}).get(run_role(case, seed))
    if expected is not None and content_sha256(run) != expected:
        raise ValueError(f"{path}: not the run the study was made from (its content sha256 differs from the study's "
                         "record): remake the study (snakemake -R aggregate) or restore the run")
    return run


def summary_rows(study: ContractionStudy) -> list[dict]:
    """One row per case and seed: what the case is and its :class:`RunMeasures` (``netfem stats``'s table)."""
    rows = []
    for name, s in study.specs.items():
        for seed, m in study.measures(name).items():
            d = asdict(m)
            rows.append({"case": name, "matrix": s.matrix, "cell": s.cell, "loading": s.loading,
                         "contraction": s.contraction if s.contraction is not None else math.nan,
                         "active_stress_kPa": s.active_stress_kPa if s.active_stress_kPa is not None else math.nan,
                         "seed": seed, "cell_radius": d["cell_radius"], "n": d["n"], "n_se": d["n_se"],
                         "n_bins": d["n_points"], "omega_rr_near": d["omega_near"], "omega_rr_far": d["omega_far"],
                         "traction_kPa": d["traction_kPa"], "volume_ratio": d["volume_ratio"],
                         "small_linearity": d["small_linearity"], "note": d["note"]})
    return rows
