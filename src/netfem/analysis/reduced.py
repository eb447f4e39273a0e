"""The reduced study data: what the claims, statistics and figures read, small enough to keep in the repository.

A finished study's ``study.nc`` holds every element field at every load step (hundreds of MB for the paper's
study), and its figures read geometry and snapshots from one run file per case. The analysis reads less:

* per-step composite curves and cell measures (every ``(case, seed, step)`` variable): kept whole;
* element fields (``(case, seed, step, element)``): the final step of every element (stress maps, the
  regions ahead of and above the cell, the cell's mean stresses) and every step of the cell's elements
  (Fig. 6b's ⟨Ω⟩ and the bulk-modulus figure's cell stress against strain); the rest is NaN, which the
  netCDF compression stores in almost no space;
* the first run file of each case, which the figures open for the mesh (reference coordinates,
  connectivity, element regions, cell-surface quads), the displacement at the final step (the deformed
  section of Figs. 2 and 5) and the representative RVE's snapshots (Fig. 6a); the Gauss-point stresses and
  the other steps' displacements are dropped.

Every value kept is bit for bit the study's, so claims and statistics made from the reduced data equal those
made from the study (a test checks this on the reduced workflow, and on the committed data of the paper study).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from netfem.analysis.dataset import CONTENT_ATTR, REDUCED_FROM_ATTR, write_study
from netfem.io import atomic_path, check_target
from netfem.provenance import content_sha256
from netfem.study import layout

#: the run-file variables the figures read (``figures._data.open_run`` callers); the rest is dropped
RUN_VARIABLES = ("reference_coordinates", "connectivity", "element_region", "displacement", "cell_surface_quads",
                 "cell_surface_element", "rve_node_position", "rve_fiber_stretch", "rve_fiber_nodes",
                 "rve_snapshot_step", "rve_snapshot_strain", "engineering_strain")

_COMPRESSION = {"zlib": True, "complevel": 6}


def reduce_study(ds: xr.Dataset) -> xr.Dataset:
    """The study with each element field reduced to its final step and its cell elements' every step (module
    docstring); every other variable and every attribute unchanged."""
    out = ds.copy()
    region = ds["element_region"].values if "element_region" in ds else None
    for name, var in ds.data_vars.items():
        if not {"step", "element"} <= set(var.dims):
            continue
        if region is None:
            raise ValueError(f"{name}: an element field, but the study has no element_region")
        v = var.transpose("case", "seed", "step", "element", ...)
        values = np.array(v.values, copy=True)
        keep = np.zeros(values.shape[:4], dtype=bool)
        keep[:, :, -1, :] = True
        keep |= (region == 1)[:, None, None, :]
        values[~keep] = np.nan
        out[name] = v.copy(data=values).transpose(*var.dims)
    out.attrs = {k: v for k, v in ds.attrs.items() if k != CONTENT_ATTR}     # the hash of the whole study's data
    if CONTENT_ATTR in ds.attrs:   # outputs made from the reduced data name the study they stand for
        out.attrs[REDUCED_FROM_ATTR] = ds.attrs.get(REDUCED_FROM_ATTR, ds.attrs[CONTENT_ATTR])
    out.attrs["reduced"] = ("element fields kept at the final step and, for cell elements, at every step "
                            "(netfem.analysis.reduced)")
    return out


def reduce_run(run: xr.Dataset) -> xr.Dataset:
    """The variables of one run file the figures read, the displacement at the final step only (NaN before)."""
    keep = [v for v in RUN_VARIABLES if v in run]
    out = run[keep].copy()
    if "displacement" in out and "step" in out["displacement"].dims:
        d = out["displacement"]
        values = np.full(d.shape, np.nan)
        axis = d.dims.index("step")
        index = [slice(None)] * d.ndim
        index[axis] = -1
        values[tuple(index)] = d.values[tuple(index)]
        out["displacement"] = d.copy(data=values)
    out.attrs = dict(run.attrs)
    # the figures check a run against the hash the study recorded for it: the reduced file stands for the whole
    out.attrs[REDUCED_FROM_ATTR] = run.attrs.get(REDUCED_FROM_ATTR) or content_sha256(run)
    return out


def _encoding(ds: xr.Dataset) -> dict:
    return {name: dict(_COMPRESSION) for name, v in ds.data_vars.items() if v.dtype.kind in "fiu"}


def reduced_data(study: Path, results: Path) -> dict[str, xr.Dataset]:
    """{path relative to the data folder: dataset} of the reduced data of the study file ``study`` whose run
    files are under ``results``: ``study.nc`` and the first run file of each case at its usual place (so that
    ``netfem figures --study DATA/study.nc --results DATA`` works). Reads everything, writes nothing."""
    with xr.open_dataset(study) as ds:
        ds.load()
    data = {layout.study(): reduce_study(ds)}
    for k, case in enumerate(ds["case"].values):
        seeds = ds["seed"].values[ds["has_run"].isel(case=k).values]
        if seeds.size == 0:
            continue
        rel = layout.run(str(case), int(seeds[0]))
        src = results / rel
        if not src.is_file():
            raise FileNotFoundError(f"run file of case '{case}' not found: {src}")
        with xr.open_dataset(src) as run:
            data[rel] = reduce_run(run.load())
    return data


def write_reduced_data(data: dict[str, xr.Dataset], out: Path) -> list[Path]:
    """Write :func:`reduced_data`'s datasets under the folder ``out``, each atomically, compressed."""
    written = []
    kinds = {rel: "study" if rel == layout.study() else "run" for rel in data}
    for rel in data:          # every file refused before any is written
        check_target(out / rel, kinds[rel])
    for rel, ds in data.items():
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        if kinds[rel] == "study":       # with the content hash of the reduced data, as aggregate writes a study
            write_study(ds, out / rel, encoding=_encoding(ds))
        else:
            with atomic_path(out / rel, kind=kinds[rel]) as tmp:
                ds.to_netcdf(tmp, encoding=_encoding(ds))
        written.append(out / rel)
    return written


def write_reduced(study: Path, results: Path, out: Path) -> list[Path]:
    """:func:`reduced_data` written into ``out`` (every input read before anything is written)."""
    return write_reduced_data(reduced_data(study, results), out)
