"""Voronoi fiber networks clipped to the RVE cube [-0.5, 0.5]^3 (paper §2.2.1; docs/science.md, "Networks").

Recipe (each step says why):

1. **Seeds.** ``n_seeds = round(seed_density * (2 box_half)^3)`` points uniform in
   ``[-box_half, box_half]^3`` from ``numpy.random.default_rng(numpy.random.SeedSequence(seed))``;
   ``seed`` may be an int or a sequence of ints (pools use ``(pool_seed, k)``). The
   box is larger than the RVE so that the cells cut by the cube faces are ordinary
   interior cells of the tessellation, not cells of the outer hull.
2. **Tessellation.** ``scipy.spatial.Voronoi`` of the seeds plus 26 far "guard" points
   at ``8 box_half (i, j, k)``, i, j, k in {-1, 0, 1}. Any cube point is at most
   sqrt(3)(box_half + 0.5) from every seed but at least 8 box_half - 0.5 from a guard,
   so guards never change the tessellation inside the cube, while every real seed
   now lies strictly inside the convex hull: every Voronoi edge that can reach the
   cube is finite (no ray of the outer hull can cut the cube).
3. **Edges and clipping.** Edges are the sides of the Voronoi ridges (polygons);
   each is clipped to the cube (Liang–Barsky), including edges with both ends
   outside that cut through it (near cube edges and corners). Each face crossing
   becomes a boundary crosslink whose coordinate normal to its face is set to
   exactly ±0.5 (the other two are clamped into the cube against round-off).
4. **Merging.** Nodes closer than ``dup_tol`` (duplicate Voronoi vertices of nearly
   co-spherical seeds) are merged, and fibers shorter than ``short_fiber_tol`` are
   collapsed by merging their ends; repeated until no fiber is shorter. A merged
   node that contains a boundary crosslink stays on its face(s): it takes the mean
   of its boundary members and is snapped to every face they lie on (two faces:
   a cube edge; the node then carries the lower face index, as in
   ``netfem.network.model``). Self-loops are dropped and parallel fibers
   (a collapsed triangle) are kept once.
5. **Load-bearing part.** Only fibers in biconnected blocks that contain the
   boundary "ground" are kept (see ``_graph.load_bearing_fibers``): this removes
   dangling interior ends, clusters not connected to the boundary, clusters
   attached to it through a single boundary crosslink and loops hanging from a
   single interior crosslink — all parts that carry no force under affine boundary
   motion and only add zero-stiffness mechanisms to the RVE problem. Every
   interior crosslink left has at least two fibers.
6. **Numbering.** Interior crosslinks first, then boundary crosslinks (each group in
   generation order); fibers as (i, j) with i < j, sorted lexicographically.

Interior crosslinks of a Voronoi tessellation in general position have
connectivity 4 (paper §2.2.1). Other values are documented exceptions, all from
steps 4–5: collapsing a short fiber between two 4-nodes gives 6 (5 if they shared
a triangle, whose two remaining sides become parallel and are kept once; 3 when a
node loses a side of a collapsed triangle; 7-8 where several short fibers meet),
and step 5 can leave 2 or 3 where a neighbouring non-load-bearing part was
removed. Measured over 100 networks of seed 1: 99.2% have 4, every other value
below 0.6% (benchmarks/network_generation.py prints the histogram).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from scipy.spatial import Voronoi, cKDTree

from netfem.network._graph import load_bearing_fibers, union_find_labels
from netfem.network.model import HALF, INTERIOR, Network

# Seeds per unit volume: with box_half = 1 this is 168 seeds, giving about 350 fibers per network
# (351 ± 35, measured for this generator in benchmarks/network_generation.py). The defaults live in a
# leaf module so that the command line reads them without importing scipy.
from netfem.network.defaults import DEFAULT_BOX_HALF, DEFAULT_SEED_DENSITY, DEFAULT_SHORT_FIBER_TOL  # noqa: E402
DUPLICATE_TOL = 1e-10
_GUARD_FACTOR = 8.0


def _validate(seed, seed_density, box_half, short_fiber_tol):
    try:
        ss = np.random.SeedSequence(seed)
    except (TypeError, ValueError) as err:
        raise ValueError(f"seed must be a non-negative int or a sequence of them, got {seed!r}: {err}") from None
    if not (isinstance(seed_density, (int, float)) and math.isfinite(seed_density) and seed_density > 0):
        raise ValueError(f"seed_density must be a positive finite number, got {seed_density!r}")
    if not (isinstance(box_half, (int, float)) and math.isfinite(box_half) and box_half >= HALF):
        raise ValueError(f"box_half must be >= {HALF} (the seed box must contain the RVE cube), got {box_half!r}")
    if not (isinstance(short_fiber_tol, (int, float)) and 0 <= short_fiber_tol < 0.1):
        raise ValueError(f"short_fiber_tol must be in [0, 0.1), got {short_fiber_tol!r}")
    n_seeds = int(round(seed_density * (2.0 * box_half) ** 3))
    if n_seeds < 5:
        raise ValueError(f"seed_density {seed_density} gives only {n_seeds} seeds in the box; need at least 5")
    return ss, n_seeds


def generate_voronoi_network(
    seed: int | Sequence[int],
    seed_density: float = DEFAULT_SEED_DENSITY,
    box_half: float = DEFAULT_BOX_HALF,
    short_fiber_tol: float = DEFAULT_SHORT_FIBER_TOL,
) -> Network:
    """One Voronoi fiber network in the RVE cube, deterministic from ``seed``.

    Parameters
    ----------
    seed : int or sequence of int
        Entropy for ``numpy.random.SeedSequence``; the same seed gives identical arrays.
    seed_density : float
        Seeds per unit volume (dimensionless), uniform in the seed box.
    box_half : float
        Half edge of the seed box ``[-box_half, box_half]^3`` (>= 0.5).
    short_fiber_tol : float
        Fibers shorter than this (dimensionless) are collapsed into one crosslink.

    Returns
    -------
    Network
        Interior crosslinks first, then boundary crosslinks. See the module docstring.
    """
    return voronoi_network_with_report(seed, seed_density, box_half, short_fiber_tol)[0]


def voronoi_network_with_report(
    seed: int | Sequence[int],
    seed_density: float = DEFAULT_SEED_DENSITY,
    box_half: float = DEFAULT_BOX_HALF,
    short_fiber_tol: float = DEFAULT_SHORT_FIBER_TOL,
) -> tuple[Network, dict]:
    """As ``generate_voronoi_network``, also returning counts of what each step did."""
    ss, n_seeds = _validate(seed, seed_density, box_half, short_fiber_tol)
    rng = np.random.default_rng(ss)
    seeds = rng.uniform(-box_half, box_half, size=(n_seeds, 3))
    g = _GUARD_FACTOR * box_half
    guard = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)
                      if (i, j, k) != (0, 0, 0)], dtype=np.float64) * g
    vor = Voronoi(np.concatenate([seeds, guard]))
    edges = _voronoi_edges(vor.ridge_vertices)
    xyz, fibers, face, n_cut = _clip_edges(vor.vertices, edges, HALF)
    report = {"n_seeds": n_seeds, "n_edges_clipped": int(fibers.shape[0]), "n_face_crossings": n_cut}
    xyz, fibers, face, n_merged = _merge_short(xyz, fibers, face, short_fiber_tol)
    report["n_nodes_merged"] = n_merged
    keep = load_bearing_fibers(xyz.shape[0], fibers, face >= 0)
    report["n_fibers_not_load_bearing"] = int((~keep).sum())
    fibers = fibers[keep]
    xyz, fibers, face = _renumber(xyz, fibers, face)
    net = Network(xyz, fibers, face)
    report["n_fibers"] = net.n_fibers
    report["n_nodes"] = net.n_nodes
    report["n_boundary"] = int(net.is_boundary.sum())
    return net, report


def _voronoi_edges(ridge_vertices) -> np.ndarray:
    """Unique finite edges (i < j) of the Voronoi ridges (each ridge a vertex cycle)."""
    lens = np.fromiter((len(r) for r in ridge_vertices), dtype=np.int64, count=len(ridge_vertices))
    flat = np.fromiter((v for r in ridge_vertices for v in r), dtype=np.int64, count=int(lens.sum()))
    first = np.repeat(np.cumsum(lens) - lens, lens)
    pos = np.arange(flat.size) - first
    nxt = np.where(pos + 1 < np.repeat(lens, lens), np.arange(flat.size) + 1, first)
    e = np.stack([flat, flat[nxt]], axis=1)
    e = e[(e >= 0).all(axis=1)]  # -1 marks the vertex at infinity (guard cells only)
    e.sort(axis=1)
    return np.unique(e, axis=0)


def _clip_edges(vertices: np.ndarray, edges: np.ndarray, half: float):
    """Clip edges to [-half, half]^3 (Liang–Barsky); crossings become boundary nodes.

    Returns node_xyz (n, 3), fibers (m, 2), boundary_face (n,) int8, number of crossings.
    """
    p0 = vertices[edges[:, 0]]
    p1 = vertices[edges[:, 1]]
    # cheap reject: bounding box misses the cube
    near = (np.minimum(p0, p1) <= half).all(axis=1) & (np.maximum(p0, p1) >= -half).all(axis=1)
    edges, p0, p1 = edges[near], p0[near], p1[near]
    d = p1 - p0
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (-half - p0) / d
        tb = (half - p0) / d
    t_lo = np.minimum(ta, tb)
    t_hi = np.maximum(ta, tb)
    par = d == 0.0
    in_slab = np.abs(p0) <= half
    t_lo = np.where(par, np.where(in_slab, -np.inf, np.inf), t_lo)
    t_hi = np.where(par, np.where(in_slab, np.inf, -np.inf), t_hi)
    ax_in = np.argmax(t_lo, axis=1)
    ax_out = np.argmin(t_hi, axis=1)
    rows = np.arange(edges.shape[0])
    t_in = np.maximum(t_lo[rows, ax_in], 0.0)
    t_out = np.minimum(t_hi[rows, ax_out], 1.0)
    keep = t_in < t_out
    edges, p0, p1, d = edges[keep], p0[keep], p1[keep], d[keep]
    ax_in, ax_out, t_in, t_out = ax_in[keep], ax_out[keep], t_in[keep], t_out[keep]
    m = edges.shape[0]
    # t_in == 0 exactly iff p0 is inside the cube (the sign of -half - p0 is exact)
    cut0 = t_in > 0.0
    cut1 = t_out < 1.0
    inside_ids = np.unique(np.concatenate([edges[~cut0, 0], edges[~cut1, 1]]))
    n_in = inside_ids.size
    local = {int(v): i for i, v in enumerate(inside_ids)}

    def crossing(p_out, t, ax, ok):
        pts = p0[ok] + t[ok, None] * d[ok]
        a = ax[ok]
        side = np.where(p_out[ok, :][np.arange(a.size), a] < 0.0, -half, half)
        pts = np.clip(pts, -half, half)
        pts[np.arange(a.size), a] = side  # exactly on the face
        fc = (2 * a + (side > 0)).astype(np.int8)
        return pts, fc

    c0_xyz, c0_face = crossing(p0, t_in, ax_in, cut0)
    c1_xyz, c1_face = crossing(p1, t_out, ax_out, cut1)
    n0, n1 = c0_xyz.shape[0], c1_xyz.shape[0]
    xyz = np.concatenate([vertices[inside_ids], c0_xyz, c1_xyz])
    face = np.concatenate([np.full(n_in, INTERIOR, dtype=np.int8), c0_face, c1_face])
    fib = np.empty((m, 2), dtype=np.int64)
    fib[~cut0, 0] = [local[int(v)] for v in edges[~cut0, 0]]
    fib[cut0, 0] = n_in + np.arange(n0)
    fib[~cut1, 1] = [local[int(v)] for v in edges[~cut1, 1]]
    fib[cut1, 1] = n_in + n0 + np.arange(n1)
    return xyz, fib, face, n0 + n1


def _merge_short(xyz, fibers, face, tol):
    """Merge duplicate nodes and collapse fibers shorter than ``tol`` (step 4)."""
    n_start = xyz.shape[0]
    for _ in range(100):
        length = np.linalg.norm(xyz[fibers[:, 1]] - xyz[fibers[:, 0]], axis=1)
        pairs = [fibers[length < tol]]
        close = cKDTree(xyz).query_pairs(DUPLICATE_TOL, output_type="ndarray")
        if close.size:
            pairs.append(close.astype(np.int64))
        pairs = np.concatenate(pairs)
        if pairs.shape[0] == 0:
            break
        label = union_find_labels(xyz.shape[0], pairs)
        xyz, face = _merged_nodes(xyz, face, label)
        fibers = label[fibers]
        fibers = fibers[fibers[:, 0] != fibers[:, 1]]  # collapsed fibers
        fibers.sort(axis=1)
        fibers = np.unique(fibers, axis=0)  # parallel fibers of a collapsed triangle: keep one
    else:  # pragma: no cover - would need a pathological tolerance
        raise ValueError(f"short-fiber collapse did not terminate (short_fiber_tol={tol})")
    return xyz, fibers, face, n_start - xyz.shape[0]


def _merged_nodes(xyz, face, label):
    """Positions and faces of merged nodes; boundary members keep the node on their faces."""
    n = int(label.max()) + 1
    bnd = face >= 0
    cnt_b = np.bincount(label[bnd], minlength=n)
    cnt_a = np.bincount(label, minlength=n)
    new = np.zeros((n, 3))
    for k in range(3):
        sum_b = np.bincount(label[bnd], weights=xyz[bnd, k], minlength=n)
        sum_a = np.bincount(label, weights=xyz[:, k], minlength=n)
        new[:, k] = np.where(cnt_b > 0, sum_b / np.maximum(cnt_b, 1), sum_a / cnt_a)
    new_face = np.full(n, INTERIOR, dtype=np.int8)
    for i in np.flatnonzero(bnd):  # few boundary nodes: snap to each member's face
        f = int(face[i])
        j = label[i]
        new[j, f // 2] = HALF if f % 2 else -HALF
        if new_face[j] < 0 or f < new_face[j]:
            new_face[j] = f
    return new, new_face


def _renumber(xyz, fibers, face):
    """Drop unused nodes; interior nodes first, then boundary; fibers sorted (step 6)."""
    used = np.zeros(xyz.shape[0], dtype=bool)
    used[fibers.ravel()] = True
    interior = np.flatnonzero(used & (face < 0))
    boundary = np.flatnonzero(used & (face >= 0))
    order = np.concatenate([interior, boundary])
    new_id = -np.ones(xyz.shape[0], dtype=np.int64)
    new_id[order] = np.arange(order.size)
    fib = new_id[fibers]
    fib.sort(axis=1)
    fib = fib[np.lexsort((fib[:, 1], fib[:, 0]))]
    return xyz[order], fib, face[order]
