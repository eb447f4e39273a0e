"""Small accessors shared by the figure modules (study dataset + run files)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from netfem.analysis.dataset import run_file
from netfem.analysis.statistics import mean_ci


def cases_where(ds: xr.Dataset, **coords) -> list[str]:
    """Cases whose coordinates equal ``coords`` (floats compared exactly; use as found in the data)."""
    out = []
    for c in ds["case"].values:
        if all(ds[k].sel(case=c).item() == v for k, v in coords.items()):
            out.append(str(c))
    return out


def has_runs(ds: xr.Dataset, case: str) -> bool:
    return bool(ds["has_run"].sel(case=case).any())


def seeds_of(ds: xr.Dataset, case: str) -> list[int]:
    return [int(s) for s, ok in zip(ds["seed"].values, ds["has_run"].sel(case=case).values) if ok]


def final_values(ds: xr.Dataset, case: str, var: str) -> np.ndarray:
    """``var`` of ``case`` at the final step (if it has steps), one finite value per run (seed)."""
    ok = ds["has_run"].sel(case=case).values
    v = ds[var].sel(case=case)
    if "step" in v.dims:
        v = v.isel(step=-1)
    vals = v.values[ok]
    return vals[np.isfinite(vals)]


def final_mean_ci(ds: xr.Dataset, case: str, var: str) -> tuple[float, float, int]:
    """Mean over the runs of ``var`` at the final step, its 95 % CI half-width (0 for one run), n."""
    vals = final_values(ds, case, var)
    if vals.size >= 2:
        ci = mean_ci(vals)
        return ci.mean, ci.half_width, ci.n
    return (float(vals[0]), 0.0, 1) if vals.size else (np.nan, np.nan, 0)


def seed_mean(ds: xr.Dataset, case: str, var: str) -> np.ndarray:
    """``var`` of ``case`` averaged over its runs (NaN-aware), seed dimension dropped."""
    ok = ds["has_run"].sel(case=case).values
    with warnings.catch_warnings():
        # all-NaN entries are quantities a run does not have (the elements of a rigid cell carry no
        # material): NaN is the answer there, not a reason for "Mean of empty slice"
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(ds[var].sel(case=case).values[ok], axis=0)


def open_run(ds: xr.Dataset, results: str | Path, case: str) -> xr.Dataset:
    """The first run file of ``case`` (geometry, snapshots), checked to be the run the study holds
    (case, seed and spec against the study's configuration: ``dataset.check_run``); FileNotFoundError or
    ValueError naming the file otherwise."""
    import json

    from netfem.analysis.dataset import check_run
    from netfem.analysis.dataset import open_run as read_run_file

    seeds = seeds_of(ds, case)
    if not seeds:
        raise FileNotFoundError(f"case '{case}' has no run")
    path = run_file(Path(results), case, seeds[0])
    if not path.is_file():
        raise FileNotFoundError(f"run file of case '{case}' not found: {path}")
    run = read_run_file(path)
    if "config" in ds.attrs:  # a study written by aggregate_runs: the configuration its runs were made with
        check_run(run, path, json.loads(ds.attrs["config"]), case, seeds[0])
    _check_run_is_the_studys(ds, run, path, case, seeds[0])
    return run


def _check_run_is_the_studys(ds: xr.Dataset, run: xr.Dataset, path: Path, case: str, seed: int) -> None:
    """ValueError naming ``path`` when the run file is not the one the study was made from (its content hash
    against the study's ``inputs`` record; a reduced run file stands for the run it was reduced from)."""
    from netfem.analysis.dataset import REDUCED_FROM_ATTR
    from netfem.provenance import content_sha256
    from netfem.study.lineage import recorded_inputs

    expected = (recorded_inputs(ds.attrs, "the study") or {}).get(f"run:{case}/seed-{seed}")
    if expected is None:    # a study made before studies recorded their runs
        return
    actual = run.attrs.get(REDUCED_FROM_ATTR) or content_sha256(run)
    if actual != expected:
        raise ValueError(f"{path}: content sha256 {actual[:16]}… is not the {expected[:16]}… the study recorded for "
                         f"run {case}/seed-{seed}: the run changed after the study was made; remake the study "
                         "(snakemake -R aggregate) or restore the run")


def symmetry_face_polygons(run: xr.Dataset, axis: int = 2, deformed_step: int | None = -1):
    """Element faces lying on the plane x_axis = 0: (polygons (k,4,2) in the other two coordinates,
    element index (k,)). Coordinates are deformed by the run's displacement at ``deformed_step``."""
    X = run["reference_coordinates"].values
    if deformed_step is not None and "displacement" in run:
        X = X + run["displacement"].isel(step=deformed_step).values
    X0 = run["reference_coordinates"].values
    hexes = run["connectivity"].values
    faces = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])
    keep = [a for a in range(3) if a != axis]
    polys, elems = [], []
    for e, h in enumerate(hexes):
        for f in faces:
            nodes = h[f]
            if np.all(np.abs(X0[nodes, axis]) < 1e-12):
                polys.append(X[nodes][:, keep])
                elems.append(e)
    return np.array(polys), np.array(elems, dtype=np.int64)


#: Fig. 8's regions of the cell surface, by the direction a quad faces (paper §3.2: A faces the
#: stretch direction 1; B and C, under the Poisson effect, the transverse directions 2 and 3)
REGION_NAMES = ("A", "B", "C")


def quad_normals(corners: np.ndarray, centre=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Unit normals (k, 3) of quads given by their corners (k, 4, 3), pointing away from ``centre``
    (the cell centre: outward of the cell), from the cross product of the diagonals."""
    corners = np.asarray(corners, dtype=float)
    n = np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    outward = np.einsum("ki,ki->k", n, corners.mean(axis=1) - np.asarray(centre, dtype=float))
    return n * np.where(outward < 0, -1.0, 1.0)[:, None]


def cell_surface_regions(corners: np.ndarray) -> np.ndarray:
    """Region index per cell-surface quad (0 = A, 1 = B, 2 = C): the axis its reference outward unit
    normal n (at the quad centre) is closest to — A where |n1| is the largest component (facing the
    stretch direction 1), B where |n2| is, C where |n3| is; ties go to the earlier region. The rule
    the claims use for these regions; on the study's meshes the three regions are the three
    transfinite patches of the cell surface, a third of it each."""
    n = np.abs(quad_normals(corners))
    return np.argmax(n, axis=1)
