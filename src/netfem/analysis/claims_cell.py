"""Measures on the network cell for :mod:`netfem.analysis.claims`: the regions of the cell surface
(paper §3.2, Fig. 8) and the cases of the bulk-modulus sweep (beyond the paper: the Discussion's
moderately compressible cell).

Cell-surface regions (Fig. 8)
-----------------------------
The paper names region A "facing the 1-direction (i.e., direction of macroscopic stretch)" and
regions B and C "facing the transverse directions (i.e. regions under the Poisson effect)". Here a
cell-surface quad belongs to the region of the axis its reference outward unit normal n (at the quad
centre, ``cell_quad_normal``) is closest to: A where |n1| is the largest component, B where |n2| is,
C where |n3| is (ties go to the earlier region). On the eighth sphere of the mesh this splits the
surface into three congruent patches of a third of its area each — on the meshes of this study
exactly the three transfinite patches of the cell surface (the quads of one patch face one axis), so
the regions are the ones Fig. 8 shows. The paper treats B and C alike ("regions B and C"), so which
transverse direction is B does not change any criterion.

Region values are area-weighted means (``cell_quad_area``) of the run-averaged n·σ·n at the final step.

"Stress free" regions B and C
-----------------------------
The paper expects B and C to be stress free "since the transverse surfaces were stress free": a uniaxial
stress σ11 e1⊗e1 (σ22 = σ33 = 0, the homogeneous composite's). Its traction n·σ·n = σ11 n1² is not zero on
the oblique quads of B and C, though: on these meshes the area-weighted ⟨n1²⟩ is 0.70-0.72 on A and
0.14-0.15 on B and C, so B/A = 0.19-0.21 for that stress-free state. The lateral regions are therefore
judged by their *transverse traction*: the region mean minus the uniaxial share, X − A ⟨n1²⟩_X / ⟨n1²⟩_A
(the n·σ·n a uniaxial stress with the measured region-A mean puts on region X). For a uniform stress
diag(σ11, τ, τ) it is 0.79 τ on the coarse mesh: zero when the transverse stress is, positive when the
cell surface is pulled out, negative when it is pushed in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from netfem.analysis.dataset import network_cell_pairs, paper_cases

REGIONS = ("A", "B", "C")   # facing direction 1 (the stretch), 2, 3


def surface_regions(normals: np.ndarray) -> np.ndarray:
    """Region index (0 A, 1 B, 2 C) of each quad from its outward unit normals (n_quads, 3): the axis of
    the largest |n_i|; −1 where the normal is NaN (padding to a larger mesh)."""
    normals = np.asarray(normals, dtype=np.float64)
    ok = np.isfinite(normals).all(axis=1)
    out = np.full(normals.shape[0], -1, dtype=np.int64)
    out[ok] = np.argmax(np.abs(normals[ok]), axis=1)
    return out


def region_means(ds: xr.Dataset, case: str, with_pressure: bool = False) -> dict[str, float]:
    """{region: area-weighted mean of the run-averaged n·σ·n at the final step} (kPa) of ``case``: the
    network part (``cell_traction_network``), with ``with_pressure`` the cell's whole surface stress,
    network n·σ·n − p (Fig. 8, 'Network Stress-Pressure'). NaN for a region without a quad that has
    a traction in some run."""
    runs = ds["has_run"].sel(case=case).values
    t = ds["cell_traction_network"].sel(case=case).isel(step=-1).values[runs]
    if with_pressure:
        t = t + ds["cell_traction_pressure"].sel(case=case).isel(step=-1).values[runs]
    region = surface_regions(ds["cell_quad_normal"].sel(case=case).values)
    area = ds["cell_quad_area"].sel(case=case).values
    measured = np.isfinite(t).any(axis=0) & np.isfinite(area)
    t_mean = np.full(t.shape[1], np.nan)
    t_mean[measured] = np.nanmean(t[:, measured], axis=0)
    out = {}
    for k, name in enumerate(REGIONS):
        q = measured & (region == k)
        out[name] = float(np.sum(area[q] * t_mean[q]) / np.sum(area[q])) if q.any() else float("nan")
    return out


def region_n1_squared(ds: xr.Dataset, case: str) -> dict[str, float]:
    """{region: area-weighted mean of n1² over its quads}: the region mean of n·σ·n per unit σ11 of a
    uniaxial stress σ11 e1⊗e1 (geometry only). NaN for an empty region."""
    n = ds["cell_quad_normal"].sel(case=case).values
    area = ds["cell_quad_area"].sel(case=case).values
    region = surface_regions(n)
    out = {}
    for k, name in enumerate(REGIONS):
        q = (region == k) & np.isfinite(area)
        out[name] = float(np.sum(area[q] * n[q, 0] ** 2) / np.sum(area[q])) if q.any() else float("nan")
    return out


def transverse_traction(means: dict[str, float], n1_squared: dict[str, float]) -> dict[str, float]:
    """{B, C: region mean minus its uniaxial share A ⟨n1²⟩_X / ⟨n1²⟩_A} (module docstring): the traction the
    lateral regions carry beyond what a uniaxial stress with region A's mean would put on them."""
    s11 = means["A"] / n1_squared["A"]
    return {x: means[x] - s11 * n1_squared[x] for x in ("B", "C")}


# ----------------------------------------------------------------------------- the K_c sweep

#: Coordinates a bulk-modulus case shares with its compressible and incompressible limits.
_SAME = ("matrix", "cell_model", "A_matrix_nN", "A_cell_nN", "B", "fiber_volume_fraction", "cell_fraction", "mesh")


@dataclass(frozen=True)
class BulkSeries:
    """The equal-stiffness network cell from the compressible limit through bulk moduli K_c to the
    incompressible limit (Discussion: "a cell is likely to be 'moderately' compressible")."""

    compressible: str
    bulk: tuple[tuple[float, str], ...]   # (K_c in kPa, case), by increasing K_c
    incompressible: str

    @property
    def cases(self) -> list[str]:
        return [self.compressible] + [c for _, c in self.bulk] + [self.incompressible]


def _same(a, b) -> bool:
    if isinstance(a, (float, np.floating)) and isinstance(b, (float, np.floating)):
        return bool(a == b or (np.isnan(a) and np.isnan(b)))
    return bool(a == b)


def bulk_modulus_series(ds: xr.Dataset) -> BulkSeries | None:
    """The bulk-modulus series of the *full* study (sweep cases included, Eq. (5)-corrected ones not),
    found by coordinates, not names: the limits are the paper's equal-stiffness (A_cell = A_matrix)
    compressible and incompressible network cells on the deformable-cell mesh; the bulk cases every run
    ``cell_pressure: bulk`` case sharing their coordinates (matrix, cell model, A_matrix, A_cell, B,
    fiber volume fraction, cell fraction, mesh), one per K_c (a case of the paper before a sweep's).
    None when a limit has no run."""
    equal = {ratio: d for ratio, d in network_cell_pairs(paper_cases(ds)).items() if abs(ratio - 1.0) < 1e-9}
    d = next(iter(equal.values()), {})
    if "none" not in d or "incompressible" not in d:
        return None
    comp = d["none"]
    keys = [k for k in _SAME if k in ds.coords]
    n = ds.sizes["case"]
    eq5 = ds["eq5_correction"].values.astype(bool) if "eq5_correction" in ds.coords else np.zeros(n, bool)
    sweep = ds["sweep"].values if "sweep" in ds.coords else np.full(n, "", dtype=object)
    found: dict[float, str] = {}
    # paper cases first, so that a sweep case repeating one of their K_c does not replace it
    order = sorted(range(n), key=lambda i: sweep[i] != "")
    for i in order:
        c = str(ds["case"].values[i])
        if (eq5[i] or ds["pressure_model"].values[i] != "bulk" or not ds["has_run"].isel(case=i).any()
                or not all(_same(ds[k].values[i], ds[k].sel(case=comp).item()) for k in keys)):
            continue
        found.setdefault(float(ds["K_cell_kPa"].values[i]), c)
    return BulkSeries(comp, tuple(sorted(found.items())), d["incompressible"])


def common_seeds(ds: xr.Dataset, cases: list[str]) -> np.ndarray:
    """Mask over ``seed`` of the seeds every one of ``cases`` ran (common random numbers: the same
    networks in every case of a seed, so differences along the series are the physics)."""
    return np.logical_and.reduce([ds["has_run"].sel(case=c).values for c in cases])


def final_mean(ds: xr.Dataset, case: str, var: str, seeds: np.ndarray) -> float:
    """Mean over the ``seeds`` mask of ``var`` at the final step."""
    return float(np.mean(ds[var].sel(case=case).isel(step=-1).values[seeds]))
