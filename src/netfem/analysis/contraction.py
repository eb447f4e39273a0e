"""What a contracting-cell run measures: how far the cell's pull reaches, and how it aligns the matrix.

The cell is the eighth of a ball of radius a centred at the origin of the octant mesh (symmetry planes
x_i = 0), so every quantity is a function of the distance r = |X| from the cell centre (reference
configuration) and, for a Hookean matrix, of r alone (Lamé, :mod:`netfem.theory.lame`). Functions take
explicit arrays and return arrays; none reads a file.

* :func:`radial_displacement` -- u_r = u·X/|X| at every node, (n_nodes,) length units;
* :func:`axis_profiles` -- u_r(r) at the nodes on each axis x_1, x_2, x_3 (both other coordinates 0);
* :func:`direction_average` -- a per-point quantity averaged over directions in bins of r (geometric bins);
* :func:`decay_exponent` -- n of the least-squares fit u_r ∝ r⁻ⁿ (log-log) over a stated range of r, with
  its standard error; n = 2 for the linear-elastic far field of a point contraction;
* :func:`radial_component` -- e_r·T·e_r of a tensor per element centroid: the radial fiber alignment Ω_rr
  (Eq. (11)'s orientation tensor; 1/3 for an isotropic network, 1 for fibers all radial) or the radial
  matrix stress σ_rr.
"""

from __future__ import annotations

import numpy as np

#: A decay exponent is fitted over at least this ratio r_max / r_min: below it the log-log slope is local.
MIN_FIT_RATIO = 3.0


def _points(X, name: str = "X") -> np.ndarray:
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2 or X.shape[1] != 3:
        raise ValueError(f"{name} must be (n, 3) coordinates, got shape {X.shape}")
    return X


def radial_displacement(X, u) -> np.ndarray:
    """u_r = u·X/|X| at the points X: (n,) from X, u (n, 3); NaN at the origin, where no direction is defined."""
    X, u = _points(X), _points(u, "u")
    if X.shape != u.shape:
        raise ValueError(f"X {X.shape} and u {u.shape} must have the same shape")
    r = np.linalg.norm(X, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(r > 0, np.einsum("ij,ij->i", u, X) / r, np.nan)


def axis_profiles(X, u, atol: float = 1e-9) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """{axis 0, 1, 2: (r, u_r)} at the nodes on each coordinate axis (the other two coordinates within
    ``atol`` of 0), sorted by r, the origin left out: the profile along x_1 (the loading direction of the
    paper's stretch), x_2 and x_3."""
    X = _points(X)
    ur = radial_displacement(X, u)
    out = {}
    for axis in range(3):
        others = [j for j in range(3) if j != axis]
        on = np.all(np.abs(X[:, others]) <= atol, axis=1) & (X[:, axis] > atol)
        order = np.argsort(X[on, axis])
        out[axis] = (X[on, axis][order], ur[on][order])
    return out


def direction_average(r, values, edges) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean of ``values`` over the points whose r falls in each bin [edges[k], edges[k+1]):
    (bin centre (geometric mean of its edges), mean, count), bins without points left out."""
    r = np.asarray(r, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.float64)
    if r.shape != values.shape or r.ndim != 1:
        raise ValueError(f"r {r.shape} and values {values.shape} must be equal 1-D arrays")
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0) or edges[0] <= 0:
        raise ValueError("edges must be increasing positive radii, at least two")
    ok = np.isfinite(values)
    k = np.searchsorted(edges, r[ok], side="right") - 1
    inside = (k >= 0) & (k < edges.size - 1)
    count = np.bincount(k[inside], minlength=edges.size - 1)
    total = np.bincount(k[inside], weights=values[ok][inside], minlength=edges.size - 1)
    centre = np.sqrt(edges[:-1] * edges[1:])
    keep = count > 0
    return centre[keep], total[keep] / count[keep], count[keep]


def decay_exponent(r, u_r, r_min: float, r_max: float) -> tuple[float, float, int]:
    """(n, its standard error, points used) of the least-squares line ln|u_r| = c − n ln r over
    r_min ≤ r ≤ r_max. ``r_max / r_min`` must be at least :data:`MIN_FIT_RATIO`; at least three points with
    u_r ≠ 0 must fall in the range. The standard error is the regression's (points treated as independent:
    along one mesh line they are not, so it measures the fit, not a sampling error)."""
    r = np.asarray(r, dtype=np.float64)
    u_r = np.asarray(u_r, dtype=np.float64)
    if not (0 < r_min < r_max) or r_max / r_min < MIN_FIT_RATIO * (1 - 1e-12):
        raise ValueError(f"the fit range [{r_min:g}, {r_max:g}] must span a factor of at least {MIN_FIT_RATIO:g} in r")
    use = (r >= r_min) & (r <= r_max) & np.isfinite(u_r) & (u_r != 0)
    if use.sum() < 3:
        raise ValueError(f"{int(use.sum())} points with u_r != 0 in [{r_min:g}, {r_max:g}]: at least 3 are needed")
    x, y = np.log(r[use]), np.log(np.abs(u_r[use]))
    A = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = x.size - 2
    if dof > 0:
        resid = y - A @ coef
        cov = (resid @ resid / dof) * np.linalg.inv(A.T @ A)
        se = float(np.sqrt(cov[1, 1]))
    else:
        se = float("nan")
    return float(-coef[1]), se, int(x.size)


def radial_component(centroids, tensors) -> np.ndarray:
    """e_r·T·e_r with e_r = c/|c| at each centroid: (n,) from centroids (n, 3) and tensors (n, 3, 3)
    (e.g. Ω_rr from the orientation tensor, σ_rr from the Cauchy stress); NaN at the origin."""
    c = _points(centroids, "centroids")
    T = np.asarray(tensors, dtype=np.float64)
    if T.shape != (c.shape[0], 3, 3):
        raise ValueError(f"tensors must be ({c.shape[0]}, 3, 3), got {T.shape}")
    r = np.linalg.norm(c, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        e = c / r[:, None]
    out = np.einsum("ni,nij,nj->n", e, T, e)
    return np.where(r > 0, out, np.nan)
