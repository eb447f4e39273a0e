"""Combine every run of a study into one xarray dataset (``results/study.nc``).

Dimensions
----------
case : str        every requested case (coordinates describe it: matrix, cell model, ...)
seed : int        pool seeds; a deterministic (continuum) case fills only the first seed
step : int        load steps 0..n_steps (0 = undeformed)
element : int     element index 0.., padded with NaN to the largest mesh of the study
cell_quad : int   cell-surface quad index 0.., padded with NaN to the largest cell surface
i : int           vector component 1, 2, 3 (x1, x2, x3)
snapshot : int    representative-RVE snapshot index 0.. (its strain: ``rve_snapshot_strain``)

Every dimension has a coordinate, every ``units`` is a UDUNITS-2 string (lengths and areas are in units of
the box edge, "1", said in ``comment``), and the global attributes follow CF-1.10 (``Conventions``,
``title``, ``history``, ``source``, ``references``; netfem.provenance) plus ``config`` (the validated
configuration as JSON), ``config_sha256`` (netfem.provenance.config_sha256) and the netfem version and
source revision of the aggregation. ``netfem_source_revision(case, seed)`` is the revision each run file
records ('' where there is no run): recorded and reported, never compared.

Each run file is checked before it is used: it must open as netCDF (a damaged one is named with what to
do), and its ``case``, ``seed`` and ``case_spec`` attributes must be the ones its path and the
configuration say (:func:`check_run`).

Run-level curves (``composite_stress_11``, ...) become ``(case, seed, step)``;
run-level scalars (``E_secant_kPa``, ...) ``(case, seed)``; element fields
(element-mean Cauchy σ11 and σ22, orientation tensor components) ``(case, seed, step,
element)``; cell-surface tractions ``(case, seed, step, cell_quad)``, with the quads' reference
outward unit normals ``(case, cell_quad, i)`` and areas ``(case, cell_quad)``. Per-Gauss-point
tensors stay in the run files (they would make the study file gigabytes); ``run_file(case, seed)``
names them.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np
import xarray as xr

from netfem.io import STUDY_FORMAT, note_input
from netfem.provenance import canonical_json, cf_global_attributes, config_sha256, content_sha256
from netfem.study import layout
from netfem.study.cases import CaseSpec, calibration_case, case_seeds, case_spec, mesh_spec
from netfem.study.lineage import INPUTS_ATTR, run_role

log = logging.getLogger(__name__)

#: Element-level fields copied into the study dataset: name in the study → how to get it from a run.
ELEMENT_FIELDS = {
    "element_stress_11": ("gauss_stress", "mean of the Gauss points' Cauchy σ11 per element"),
    "element_stress_22": ("gauss_stress", "mean of the Gauss points' Cauchy σ22 per element (§3.2, Fig. 9: "
                                          "the sign of the cell's σ22)"),
    "element_omega_11": ("element_omega", "orientation tensor Ω11 per element (Eq. 11)"),
    "element_omega_33": ("element_omega", "orientation tensor Ω33 per element (Eq. 11)"),
}


def _study_config(ds: xr.Dataset) -> dict | None:
    """The configuration a study was aggregated with (its ``config`` attribute), None for one without (a study
    built by hand)."""
    return json.loads(ds.attrs["config"]) if "config" in ds.attrs else None


def study_kind_of(ds: xr.Dataset) -> str:
    """The kind of the study ``ds`` (netfem.study.config.study_kind of its configuration): ``paper`` or
    ``contraction``; ``paper`` for a study without a recorded configuration (the paper's analysis is the
    one that reads a study's variables only)."""
    from netfem.study.config import study_kind

    config = _study_config(ds)
    return "paper" if config is None else study_kind(config)


def uniaxial_cases(ds: xr.Dataset) -> xr.Dataset:
    """The study without any case not stretched uniaxially (a contraction study's, which config validation keeps
    out of a paper study: dropped here too, so that no paper analysis ever reads one)."""
    config = _study_config(ds)
    if config is None:
        return ds
    loaded = [n for n, c in config.get("cases", {}).items() if c.get("loading", "uniaxial") != "uniaxial"]
    keep = ~np.isin(ds["case"].values.astype(str), loaded)
    return ds if keep.all() else ds.isel(case=np.flatnonzero(keep))


def paper_cases(ds: xr.Dataset) -> xr.Dataset:
    """The study's uniaxial cases (:func:`uniaxial_cases`) without the sweep-generated cases and the Eq. (5)-corrected
    ones (the paper ran neither; its figures, tests and claims use the rest)."""
    ds = uniaxial_cases(ds)
    keep = np.ones(ds.sizes["case"], dtype=bool)
    if "sweep" in ds.coords:
        keep &= ds["sweep"].values == ""
    if "eq5_correction" in ds.coords:
        keep &= ~ds["eq5_correction"].values.astype(bool)
    return ds if keep.all() else ds.isel(case=np.flatnonzero(keep))


def deformable_cell_mesh(ds: xr.Dataset) -> str | None:
    """The mesh of the network-cell study: the one most network-cell cases of ``ds`` use (the mesh-refinement
    case is the exception on the fine mesh); None without network-cell cases. Comparisons between cases
    (compressible vs incompressible, across stiffness ratios) are made on this mesh only."""
    meshes = [str(ds["mesh"].sel(case=c).item()) for c in ds["case"].values
              if ds["cell_model"].sel(case=c).item() == "network"]
    return max(dict.fromkeys(meshes), key=meshes.count) if meshes else None


def network_cell_pairs(ds: xr.Dataset, runs_only: bool = True) -> dict[float, dict[str, str]]:
    """{stiffness ratio: {pressure model: case}} of the network-cell cases on :func:`deformable_cell_mesh`
    (with ``runs_only``, those with at least one run): the pairs the compressible-vs-incompressible
    comparisons (Fig. 6-9) are made on."""
    mesh = deformable_cell_mesh(ds)
    out: dict[float, dict[str, str]] = {}
    for c in ds["case"].values:
        if ds["cell_model"].sel(case=c).item() != "network" or str(ds["mesh"].sel(case=c).item()) != mesh:
            continue
        if runs_only and not ds["has_run"].sel(case=c).any():
            continue
        out.setdefault(float(ds["stiffness_ratio"].sel(case=c)), {})[ds["pressure_model"].sel(case=c).item()] = str(c)
    return out


def run_file(results: Path, case: str, seed: int) -> Path:
    """The run file of ``case`` and ``seed`` in the results directory ``results`` (netfem.study.layout.run)."""
    return Path(results) / layout.run(case, seed)


def _case_coordinates(config: dict, cases: list[str]) -> dict[str, tuple]:
    specs = [case_spec(config, c) for c in cases]

    def fraction(s: CaseSpec) -> float:
        if s.cell == "none" or s.mesh is None:
            return 0.0
        return mesh_spec(config, s.mesh).cell_fraction

    return {
        "matrix": ("case", np.array([s.matrix for s in specs], dtype=object),
                   {"long_name": "matrix model"}),
        "cell_model": ("case", np.array([s.cell for s in specs], dtype=object),
                       {"long_name": "cell model (none, rigid, network)"}),
        "pressure_model": ("case", np.array([s.cell_pressure for s in specs], dtype=object),
                          {"long_name": "cytoplasmic pressure model of a network cell"}),
        "cell_fraction": ("case", np.array([fraction(s) for s in specs]),
                          {"long_name": "cell volume fraction", "units": "1"}),
        "stiffness_ratio": ("case", np.array([s.A_cell_nN / s.A_matrix_nN if s.cell == "network" else np.nan
                                              for s in specs]),
                            {"long_name": "A_cell / A_matrix", "units": "1"}),
        "mesh": ("case", np.array([s.mesh or "" for s in specs], dtype=object),
                 {"long_name": "mesh name ('' = constitutive law only)"}),
        "A_matrix_nN": ("case", np.array([s.A_matrix_nN if s.is_network else np.nan for s in specs]),
                        {"long_name": "fiber stiffness A of the matrix networks, Eq. (3)", "units": "nN"}),
        "A_cell_nN": ("case", np.array([s.A_cell_nN if s.cell == "network" else np.nan for s in specs]),
                      {"long_name": "fiber stiffness A of the cell networks, Eq. (3)", "units": "nN"}),
        "B": ("case", np.array([s.B if s.is_network else np.nan for s in specs]),
              {"long_name": "fiber nonlinearity B, Eq. (3)", "units": "1"}),
        "fiber_volume_fraction": ("case", np.array([s.fiber_volume_fraction if s.is_network and s.fiber_volume_fraction
                                                    is not None else np.nan for s in specs], dtype=np.float64),
                                  {"long_name": "fiber volume fraction of the RVE scaling (calibrated: from the "
                                                "runs, netfem.study.calibration)", "units": "1"}),
        "K_cell_kPa": ("case", np.array([s.K_cell_kPa if s.K_cell_kPa is not None else np.nan for s in specs]),
                       {"long_name": "cell bulk modulus (cell_pressure = bulk)", "units": "kPa"}),
        "eq5_correction": ("case", np.array([s.eq5_correction for s in specs], dtype=bool),
                           {"long_name": "Eq. (5) volume-averaging correction applied (beyond the paper)", "units": "1",
                            "flag_values": np.array([0, 1], dtype=np.int8), "flag_meanings": "off on"}),
        "eq5_macro_length_um": ("case", np.array([s.eq5_macro_length_um if s.eq5_correction else np.nan
                                                  for s in specs]),
                                {"long_name": "macroscopic unit length of the Eq. (5) body force (NaN: off)",
                                 "units": "um"}),
        "sweep": ("case", np.array([s.sweep for s in specs], dtype=object),
                  {"long_name": "parameter sweep that generated the case ('' = a case of the paper)"}),
    }


def cell_quad_geometry(reference_coordinates: np.ndarray, quads: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reference outward unit normals (n_quads, 3) and areas (n_quads,) of the cell-surface quads.

    With d1 = X2 − X0 and d2 = X3 − X1 the quad's diagonals, ½ d1 × d2 is its vector area (exact for a
    bilinear quad): its direction is the normal at the quad centre — the normal the run's tractions
    n·σ·n use, here in the reference configuration — out of the cell by the node order of
    ``cell_surface_quads``; its length is the area (exact for a planar quad)."""
    p = np.asarray(reference_coordinates, dtype=np.float64)[np.asarray(quads, dtype=np.int64)]
    a = 0.5 * np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
    area = np.linalg.norm(a, axis=1)
    return a / area[:, None], area


def _cell_quad_geometry(runs: dict, cases: list[str], n_quad: int) -> dict[str, tuple]:
    """``cell_quad_normal(case, cell_quad, i)`` and ``cell_quad_area(case, cell_quad)`` of the cases whose
    runs hold ``cell_surface_quads`` (every seed of a case: the same mesh), NaN-padded to ``n_quad``
    like the tractions; {} when no run has a cell surface (paper Fig. 8 regions)."""
    normal = np.full((len(cases), n_quad, 3), np.nan)
    area = np.full((len(cases), n_quad), np.nan)
    for (case, _), ds in runs.items():
        if "cell_surface_quads" in ds and "reference_coordinates" in ds:
            n, a = cell_quad_geometry(ds["reference_coordinates"].values, ds["cell_surface_quads"].values)
            normal[cases.index(case), :len(a)], area[cases.index(case), :len(a)] = n, a
    if not np.isfinite(area).any():
        return {}
    return {"cell_quad_normal": (("case", "cell_quad", "i"), normal, {
                "units": "1", "long_name": "outward unit normal of each cell-surface quad at its centre, "
                                          "reference configuration (NaN: padding)"}),
            "cell_quad_area": (("case", "cell_quad"), area, {
                "units": "1", "long_name": "area of each cell-surface quad, reference configuration (NaN: "
                                          "padding)", "comment": "in units of the box edge squared "
                                                                 "(box edge = 1)"})}


#: What to do about a run file that cannot be used, appended to every such message.
REMEDY = "delete it and rerun, or snakemake --rerun-incomplete"


def open_run(path: str | Path) -> xr.Dataset:
    """The run file at ``path``, loaded into memory.

    Raises FileNotFoundError naming a missing file and ValueError naming a damaged one (truncated by an
    interrupted copy, not netCDF, ...) with what to do, instead of the netCDF/HDF5 library's error."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"run file missing: {path}")
    note_input(path, "run file")
    try:
        return xr.load_dataset(path, engine="netcdf4")
    except Exception as err:  # netCDF4/HDF5 raise OSError, RuntimeError, KeyError, ... on damage
        detail = (str(err).splitlines() or [""])[0]
        raise ValueError(f"{path}: not a readable netCDF run file, damaged or incomplete "
                         f"({type(err).__name__}: {detail}); {REMEDY}") from None


def check_run(ds: xr.Dataset, path: str | Path, config: dict, case: str, seed: int) -> float | None:
    """Check that the run file ``path`` (loaded as ``ds``) is the run of ``case`` and ``seed`` that the
    validated ``config`` describes: its global attributes ``case``, ``seed`` and ``case_spec`` (the
    ``CaseSpec.to_json`` the run was made with) against the path and ``case_spec(config, case).to_json()``,
    and its step count.

    A calibrated case (the config's spec has ``fiber_volume_fraction`` None: netfem.study.calibration) is the
    one allowed difference: its run records the φ it was given (``run_to_files --fiber-scale``), which must be
    a finite number in (0, 1). Returns that φ (dimensionless; None for a case that is not calibrated); that
    it is the same for every seed is checked by the caller. Raises ValueError naming the file and what
    differs."""
    for key in ("case", "seed", "case_spec"):
        if key not in ds.attrs:
            raise ValueError(f"{path}: no global attribute '{key}', so not a netfem run file; {REMEDY}")
    if str(ds.attrs["case"]) != case:
        raise ValueError(f"{path} holds case '{ds.attrs['case']}', not '{case}' (a copied or renamed run file); "
                         f"{REMEDY}")
    try:
        held = int(ds.attrs["seed"])
    except (TypeError, ValueError):
        raise ValueError(f"{path}: global attribute seed = {ds.attrs['seed']!r} is not an integer; {REMEDY}") from None
    if held != seed:
        raise ValueError(f"{path} holds seed {held}, not {seed} (a copied or renamed run file); {REMEDY}")
    try:
        got = json.loads(ds.attrs["case_spec"])
    except (TypeError, ValueError) as err:
        raise ValueError(f"{path}: global attribute case_spec is not JSON ({err}); {REMEDY}") from None
    if not isinstance(got, dict):
        raise ValueError(f"{path}: global attribute case_spec is not a JSON object; {REMEDY}")
    spec = case_spec(config, case)
    expected = json.loads(spec.to_json())
    phi = None
    if spec.calibrated:
        phi = got.get("fiber_volume_fraction")
        if isinstance(phi, bool) or not isinstance(phi, (int, float)) or not (math.isfinite(phi) and 0 < phi < 1):
            raise ValueError(f"{path}: the calibrated fiber_volume_fraction of its case_spec is {phi!r}, not a "
                             f"finite number in (0, 1); {REMEDY}")
        expected["fiber_volume_fraction"] = phi
    missing = object()

    def show(d: dict, k: str) -> str:
        return json.dumps(d[k]) if k in d else "(absent)"

    differ = [f"{k} = {show(got, k)} in the file, {show(expected, k)} in the config"
              for k in sorted(set(got) | set(expected)) if got.get(k, missing) != expected.get(k, missing)]
    if differ:
        raise ValueError(f"{path} is not the run of case '{case}' that the config describes: its case_spec has "
                         f"{'; '.join(differ)} (a run of another configuration or netfem version); {REMEDY}")
    n_steps = int(config["loading"]["n_steps"])
    if ds.sizes.get("step") != n_steps + 1:
        raise ValueError(f"{path}: {ds.sizes.get('step')} steps, the config says {n_steps + 1}; {REMEDY}")
    return phi


#: the variables a run file of each kind of case holds (``netfem.study.output``), which the readers use: a run
#: without one of its kind's is damaged, never "a case without that output"
RUN_VARIABLES = {
    "uniaxial": ("applied_stretch", "engineering_strain", "composite_stress_11", "composite_poisson_ratio",
                 "E_secant_kPa", "E_tangent_kPa"),
    "contracting cell": ("cell_volume_ratio", "cell_radial_contraction"),
    "rigid contracting cell": ("applied_contraction", "cell_traction_kPa"),
    "active cell": ("applied_active_stress_kPa",),
    "meshed": ("reference_coordinates", "connectivity", "element_region", "displacement", "gauss_stress"),
    "network": ("element_omega",),
    "network cell": ("cell_volume_ratio", "cell_pressure", "cell_surface_quads", "cell_traction_network",
                     "cell_traction_pressure", "rve_fiber_stretch", "rve_node_position", "rve_fiber_nodes"),
    "stretched network cell": ("cell_dimension_ratio_1", "cell_dimension_ratio_3", "rve_snapshot_strain"),
}
#: curves finite from step 1 up to the last step the run reached, NaN only after it (a run that stopped); at
#: step 0, the undeformed state, ν* is 0/0 (NaN) and the others are finite (name -> finite at step 0)
_CURVES = {"applied_stretch": True, "engineering_strain": True, "composite_stress_11": True,
           "composite_poisson_ratio": False}
_CELL_CURVES = {"applied_contraction": True, "applied_active_stress_kPa": True, "cell_volume_ratio": True,
                "cell_radial_contraction": True, "cell_traction_kPa": True}


def _curves(spec: CaseSpec) -> dict[str, bool]:
    """The curves :func:`check_run_content` checks in a run of ``spec``."""
    if spec.loading == "uniaxial":
        return _CURVES
    return {k: v for k, v in _CELL_CURVES.items() if k in required_run_variables(spec)}


def required_run_variables(spec: CaseSpec) -> tuple[str, ...]:
    """The variables a run of ``spec`` holds (:data:`RUN_VARIABLES`)."""
    if spec.loading == "uniaxial":
        kinds = ["uniaxial"]
    else:
        kinds = ["contracting cell", "rigid contracting cell" if spec.cell == "rigid" else "active cell"]
    if spec.mesh is not None:
        kinds.append("meshed")
    if spec.is_network and spec.mesh is not None:
        kinds.append("network")
    if spec.cell == "network":
        kinds += ["network cell"] + (["stretched network cell"] if spec.loading == "uniaxial" else [])
    return tuple(v for k in kinds for v in RUN_VARIABLES[k])


def _first_bad(mask: np.ndarray) -> tuple[int, ...]:
    return tuple(int(i) for i in np.argwhere(mask)[0])


def check_run_content(ds: xr.Dataset, path: str | Path, spec: CaseSpec) -> None:
    """Check that the run file ``path`` (loaded as ``ds``) holds every variable of its kind of case, with a
    ``step`` dimension where it has one, finite curves up to the last step reached (NaN only after it), and
    finite stresses in every matrix element at the steps reached (the rigid cell's elements carry none).
    Raises ValueError naming the file, the variable and the first bad index."""
    missing = [v for v in required_run_variables(spec) if v not in ds]
    if missing:
        raise ValueError(f"{path}: no variable {', '.join(missing)} (a run of case '{spec.name}' holds it): "
                         f"damaged or edited; {REMEDY}")
    n = ds.sizes.get("step", 0)
    reached = n
    for name, at_zero in _curves(spec).items():
        v = ds[name]
        if v.dims != ("step",):
            raise ValueError(f"{path}: variable {name} has dimensions {v.dims}, not ('step',); {REMEDY}")
        ok = np.isfinite(v.values)
        if at_zero and not ok[0]:
            raise ValueError(f"{path}: variable {name} is not finite at step 0; {REMEDY}")
        ok[0] = True
        last = int(np.argmin(ok)) if not ok.all() else n      # first non-finite step
        if ok[last:].any():
            raise ValueError(f"{path}: variable {name} is not finite at step {last} but is again at step "
                             f"{last + int(np.argmax(ok[last:]))} (a hole, not a run that stopped); {REMEDY}")
        reached = min(reached, last)
    if "gauss_stress" in ds and "element_region" in ds:
        s = ds["gauss_stress"].transpose("step", "element", ...).values[:reached]
        matrix = ds["element_region"].values == 0
        bad = ~np.isfinite(s[:, matrix])
        if bad.any():
            step, element, *rest = _first_bad(bad)
            element = int(np.flatnonzero(matrix)[element])
            raise ValueError(f"{path}: variable gauss_stress is not finite at step {step}, matrix element {element} "
                             f"(index {tuple(rest)} within it); {REMEDY}")


def _run_volume_fractions(phis: dict, cases: list[str], from_config: np.ndarray,
                          calibration: Path | None = None) -> np.ndarray:
    """(case,) φ each case's runs used: the calibrated φ its runs recorded (``phis``: (case, seed) →
    (φ, path) from :func:`check_run`; a calibrated study's φ is known only to its runs), else the config's.

    The study has one calibrated φ: every calibrated run must hold the same, and the one of the calibration
    file ``calibration`` where it exists. Raises ValueError naming the file that differs."""
    phi = np.array(from_config, dtype=np.float64)
    first: tuple[float, Path] | None = None
    if calibration is not None and calibration.is_file():
        from netfem.study.calibration import read_fiber_scale

        first = (float(read_fiber_scale(calibration)["fiber_volume_fraction"]), calibration)
    for (case, seed), (value, path) in phis.items():
        if value is None:
            continue
        if first is None:
            first = (value, path)
        elif value != first[0]:
            raise ValueError(f"{path}: calibrated fiber volume fraction {value!r} differs from the "
                             f"{first[0]!r} of {first[1]}: the runs are not of one calibration (the study has "
                             f"one φ); {REMEDY}")
        phi[cases.index(case)] = value
    return phi


CONTENT_ATTR = "content_sha256"
#: a reduced study's record of the content hash of the study it was reduced from (netfem.analysis.reduced)
REDUCED_FROM_ATTR = "reduced_from_content_sha256"


def study_identity(ds: xr.Dataset) -> str:
    """Which study an analysis output was made from, for its footer or metadata: the study's content hash (of
    the whole study, for reduced data: claims made from either name the same study) and the netfem revision
    that aggregated it."""
    digest = ds.attrs.get(REDUCED_FROM_ATTR) or ds.attrs.get(CONTENT_ATTR) or "not recorded"
    revision = ds.attrs.get("netfem_source_revision", "unknown")
    return f"the study with content sha256 {digest} (aggregated by netfem source revision {revision})"


def write_study(ds: xr.Dataset, target: str | Path, encoding: dict | None = None) -> None:
    """Write the study dataset ``ds`` to ``target`` atomically, with the content hash of what a reader will decode
    from it (global attribute ``content_sha256``, :func:`netfem.provenance.content_sha256`), so that
    :func:`check_study_content` finds a study edited or damaged after it was written."""
    import netCDF4

    from netfem.io import atomic_path

    with atomic_path(target, suffix=".nc", kind="study") as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", encoding=encoding)
        with xr.open_dataset(tmp, engine="netcdf4") as back:
            digest = content_sha256(back.load())
        with netCDF4.Dataset(tmp, "a") as nc:
            nc.setncattr(CONTENT_ATTR, digest)


def check_study_content(ds: xr.Dataset, path: str | Path) -> None:
    """ValueError naming ``path`` when the study's data are not what was written (its ``content_sha256``); a
    warning naming it when it was written before studies carried the hash (nothing to vouch for it)."""
    recorded = ds.attrs.get(CONTENT_ATTR)
    if recorded is None:
        log.warning("%s: written before studies carried a content hash; its data cannot be checked (rebuild it "
                    "with `snakemake -R aggregate`, or `netfem aggregate`)", path)
        return
    actual = content_sha256(ds)
    if actual != recorded:
        raise ValueError(f"{path}: its data are not what was written (content_sha256 {recorded[:12]}… recorded, "
                         f"{actual[:12]}… now): edited or damaged; rebuild it with `snakemake -R aggregate` (or "
                         "`netfem aggregate`)")


def aggregate_runs(config: dict, cases: list[str], results: str | Path = "results",
                   command: str | None = None) -> xr.Dataset:
    """Read every run of ``cases`` × seeds of the validated ``config`` from ``results/runs/`` and combine them.

    ``command`` is what the dataset's ``history`` says made it (``netfem aggregate`` passes its command
    line); by default this function's call.

    Raises ``FileNotFoundError`` naming a missing run file and ``ValueError`` naming a damaged run file or
    one that is not the run its path and the config describe (:func:`check_run`).
    """
    seeds = list(config["seeds"])
    n_steps = int(config["loading"]["n_steps"])
    runs, phis = _read_runs(config, cases, results)
    shape_c = (len(cases), len(seeds), n_steps + 1)
    index = {key: (cases.index(key[0]), seeds.index(key[1])) for key in runs}
    data = _stacked_curves_and_scalars(runs, index, shape_c)
    n_elem = max((ds.sizes.get("element", 0) for ds in runs.values()), default=0)
    if n_elem:
        data.update(_element_fields(runs, index, shape_c, n_elem))
    n_quad = max((ds.sizes.get("cell_quad", 0) for ds in runs.values()), default=0)
    data.update(_cell_tractions(runs, index, shape_c, n_quad))
    data.update(_cell_quad_geometry(runs, cases, n_quad))
    n_snap = max((ds.sizes.get("snapshot", 0) for ds in runs.values() if "rve_fiber_stretch" in ds), default=0)
    if n_snap:
        data.update(_representative_rve(runs, index, shape_c, n_snap))
    data.update(_revisions(runs, index, shape_c))
    coords = _coordinates(config, cases, seeds, n_steps, phis, results, n_elem, n_quad, n_snap, data)
    out = xr.Dataset(data, coords=coords)
    for name, var in out.variables.items():
        if var.dtype.kind in "OU":   # strings as char arrays, not netCDF-4 strings (the CF checker reads only
            var.encoding["dtype"] = "S1"   # those); the decoded values are the same strings
    if command is None:
        command = f"netfem.analysis.dataset.aggregate_runs(results={str(results)!r}, cases={len(cases)})"
    out.attrs.update(cf_global_attributes("netfem study: every run of the configuration", command))
    out.attrs.update({
        "format": STUDY_FORMAT,
        "config": json.dumps(config, sort_keys=True),
        "config_sha256": config_sha256(config),
        INPUTS_ATTR: canonical_json({run_role(case, seed): content_sha256(ds)
                                     for (case, seed), ds in sorted(runs.items())}),
    })
    return out


def _read_runs(config, cases, results):
    """{(case, seed): run dataset} of every run of ``cases`` and {(case, seed): (its φ, path)}, each checked."""
    from netfem.study.lineage import HashCache, check_inputs, run_input_paths

    runs: dict[tuple[str, int], xr.Dataset] = {}
    phis: dict[tuple[str, int], tuple[float | None, Path]] = {}
    hashes = HashCache()   # each pool, mesh and the calibration hashed once
    unchecked = []
    calibration = Path(results) / layout.fiber_scale()
    if calibration_case(config) is not None and calibration.is_file():
        from netfem.study.calibration import check_calibration_current, read_fiber_scale

        check_calibration_current(read_fiber_scale(calibration), config, calibration)
    for case in cases:
        for seed in case_seeds(config, case):
            path = run_file(results, case, seed)
            if not path.is_file():
                raise FileNotFoundError(f"run file missing for case '{case}', seed {seed}: {path}")
            ds = open_run(path)
            phis[case, seed] = (check_run(ds, path, config, case, seed), path)
            check_run_content(ds, path, case_spec(config, case))
            if not check_inputs(path, ds.attrs, run_input_paths(config, case, seed, str(results)),
                                rebuild=f"snakemake --forcerun {path} (or netfem run)", hashes=hashes):
                unchecked.append(path)
            runs[case, seed] = ds
    if unchecked:
        log.warning("%d of %d run files record no content hashes of their inputs: `netfem provenance --record` "
                    "checks and records them", len(unchecked), len(runs))
    return runs, phis


def _stacked_curves_and_scalars(runs, index, shape_c):
    """Step curves (case, seed, step) and scalars (case, seed) present in any run, NaN where a run lacks
    them, and ``has_run``."""
    curve_vars, scalar_vars = {}, {}
    for ds in runs.values():
        for name, var in ds.data_vars.items():
            if var.dims == ("step",):
                curve_vars.setdefault(name, var.attrs)
            elif var.dims == ():
                scalar_vars.setdefault(name, var.attrs)
    data: dict[str, tuple] = {}
    for name, a in curve_vars.items():
        arr = np.full(shape_c, np.nan)
        for key, ds in runs.items():
            if name in ds:
                arr[index[key]] = ds[name].values
        data[name] = (("case", "seed", "step"), arr, dict(a))
    for name, a in scalar_vars.items():
        arr = np.full(shape_c[:2], np.nan)
        for key, ds in runs.items():
            if name in ds:
                arr[index[key]] = float(ds[name].values)
        data[name] = (("case", "seed"), arr, dict(a))
    has_run = np.zeros(shape_c[:2], dtype=bool)
    for key in runs:
        has_run[index[key]] = True
    data["has_run"] = (("case", "seed"), has_run, {"long_name": "a run exists for this case and seed"})
    return data


def _element_fields(runs, index, shape_c, n_elem):
    """Per-element fields (σ11, σ22, Ω11, Ω33 element means), regions, centroids, padded to ``n_elem``."""
    n_cases = shape_c[0]
    data: dict[str, tuple] = {}
    region = np.full((n_cases, n_elem), -1, dtype=np.int8)
    centroid = np.full((n_cases, n_elem, 3), np.nan)
    n_elements = np.zeros(n_cases, dtype=np.int64)
    fields = {k: np.full(shape_c + (n_elem,), np.nan) for k in ELEMENT_FIELDS}
    for key, ds in runs.items():
        ne = ds.sizes.get("element", 0)
        if not ne:
            continue
        ic, iz = index[key]
        n_elements[ic] = ne
        if "element_region" in ds:
            region[ic, :ne] = ds["element_region"].values
        if "reference_coordinates" in ds and "connectivity" in ds:   # every seed: the same mesh
            centroid[ic, :ne] = ds["reference_coordinates"].values[ds["connectivity"].values].mean(axis=1)
        if "gauss_stress" in ds:
            fields["element_stress_11"][ic, iz, :, :ne] = (
                ds["gauss_stress"].isel(i=0, j=0).mean("gauss_point").values
            )
            fields["element_stress_22"][ic, iz, :, :ne] = (
                ds["gauss_stress"].isel(i=1, j=1).mean("gauss_point").values
            )
        if "element_omega" in ds:
            fields["element_omega_11"][ic, iz, :, :ne] = ds["element_omega"].isel(i=0, j=0).values
            fields["element_omega_33"][ic, iz, :, :ne] = ds["element_omega"].isel(i=2, j=2).values
    data["n_elements"] = ("case", n_elements, {"long_name": "elements of the case's mesh"})
    data["element_region"] = (("case", "element"), region,
                              {"long_name": "element region (0 matrix, 1 cell, -1 padding)"})
    if np.isfinite(centroid).any():
        data["element_centroid"] = (("case", "element", "i"), centroid,
                                    {"long_name": "element centroid, reference configuration (mean of its "
                                                  "8 nodes)", "units": "1",
                                     "comment": "in units of the box edge (box edge = 1)"})
    for name, (_, long_name) in ELEMENT_FIELDS.items():
        if np.isfinite(fields[name]).any():
            units = "kPa" if "stress" in name else "1"
            data[name] = (("case", "seed", "step", "element"), fields[name],
                          {"long_name": long_name, "units": units})
    return data


def _cell_tractions(runs, index, shape_c, n_quad):
    """The cell-surface tractions (network part, pressure part) of the runs that have them."""
    data: dict[str, tuple] = {}
    for name in ("cell_traction_network", "cell_traction_pressure"):
        if not any(name in ds for ds in runs.values()):
            continue
        arr = np.full(shape_c + (n_quad,), np.nan)
        for key, ds in runs.items():
            if name in ds:
                arr[index[key] + (slice(None), slice(0, ds.sizes["cell_quad"]))] = ds[name].values
        data[name] = (("case", "seed", "step", "cell_quad"), arr, dict(next(
            ds[name].attrs for ds in runs.values() if name in ds)))
    return data


def _representative_rve(runs, index, shape_c, n_snap):
    """The representative RVE (paper Fig. 6a): its mean fiber stretch at each snapshot, and the strains where the
    runs have them (a stretched cell's; an active cell's snapshots are of its load steps, with no strain)."""
    lam = np.full(shape_c[:2] + (n_snap,), np.nan)
    strain = np.full(shape_c[:2] + (n_snap,), np.nan)
    for key, ds in runs.items():
        if "rve_fiber_stretch" in ds:
            k = ds.sizes["snapshot"]
            lam[index[key] + (slice(0, k),)] = ds["rve_fiber_stretch"].mean("rve_fiber").values
            if "rve_snapshot_strain" in ds:
                strain[index[key] + (slice(0, k),)] = ds["rve_snapshot_strain"].values
    out = {
        "rve_mean_fiber_stretch": (("case", "seed", "snapshot"), lam, {
            "units": "1", "long_name": "mean fiber stretch of the representative RVE (Gauss point 0 of the network "
                                       "element nearest the cell centre: a cell element where the cell is a network) "
                                       "at each snapshot"}),
    }
    if any("rve_snapshot_strain" in ds for ds in runs.values()):
        out["rve_snapshot_strain"] = (("case", "seed", "snapshot"), strain, {
            "units": "1", "long_name": "engineering strain of each representative-RVE snapshot"})
    return out


def _revisions(runs, index, shape_c):
    """The source revision that wrote each run (reported, never compared)."""
    revision = np.full(shape_c[:2], "", dtype=object)
    for key, ds in runs.items():
        revision[index[key]] = str(ds.attrs.get("netfem_source_revision", "unknown"))
    return {"netfem_source_revision": (("case", "seed"), revision, {
        "long_name": "netfem source revision that wrote the run ('' = no run; 'unknown' = not recorded)",
        "comment": "git commit of the code, '+modified' with uncommitted edits (netfem.provenance); recorded "
                   "to be reported, never compared"})}


def _coordinates(config, cases, seeds, n_steps, phis, results, n_elem, n_quad, n_snap, data):
    """The dataset's coordinates: case, seed, step, the case coordinates of the config (φ from the runs),
    and the element, cell_quad, snapshot and i axes where data use them."""
    coords = {"case": ("case", np.array(cases, dtype=object), {"long_name": "case name (key of the config's cases)"}),
              "seed": ("seed", np.array(seeds), {"long_name": "network pool seed", "units": "1"}),
              "step": ("step", np.arange(n_steps + 1), {"long_name": "load step (0 = undeformed)", "units": "1"})}
    coords.update(_case_coordinates(config, cases))
    coords["fiber_volume_fraction"] = ("case", _run_volume_fractions(phis, cases, coords["fiber_volume_fraction"][1],
                                                                     Path(results) / layout.fiber_scale()),
                                       coords["fiber_volume_fraction"][2])
    if n_elem:
        coords["element"] = ("element", np.arange(n_elem), {
            "long_name": "element index in the case's mesh (padded to the largest mesh)", "units": "1"})
    if n_quad:
        coords["cell_quad"] = ("cell_quad", np.arange(n_quad), {
            "long_name": "cell-surface quad index in the case's mesh (padded to the largest cell surface)",
            "units": "1"})
    if n_snap:
        coords["snapshot"] = ("snapshot", np.arange(n_snap), {
            "long_name": "representative-RVE snapshot index (its strain: rve_snapshot_strain)", "units": "1"})
    if any("i" in dims for dims, *_ in data.values()):
        coords["i"] = ("i", np.array([1, 2, 3]), {"long_name": "vector component (1, 2, 3 = x1, x2, x3)",
                                                   "units": "1"})
    return coords
