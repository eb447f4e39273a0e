"""``netfem pool-stats``: statistics and a figure of one or more network pools."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np

from netfem.commands._util import print_json
from netfem.study import layout

log = logging.getLogger("netfem.pool_stats")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "pool-stats", help="histograms and a JSON summary of network pools",
        description="Fibers per network, fiber length, interior connectivity and orientation tensor "
                    "(Eq. 11) of each pool, plus a 3-D picture of one network.",
    )
    p.add_argument("pools", nargs="+", metavar="POOL", help="pool files written by `netfem pool`")
    p.add_argument("--out", default=layout.under(layout.DEFAULT_RESULTS, layout.pool_stats("png")), help="figure (PNG)")
    p.add_argument("--json", default=None, help="summary file (default: the figure's path with .json)")
    p.add_argument("--network", type=int, default=0, help="index of the network drawn in 3-D (first pool)")
    p.set_defaults(func=run)


def run(args) -> int:
    from netfem.io import atomic_path, check_target
    from netfem.network.pool import read_pool
    from netfem.network.stats import pool_summary

    pools = {str(path): read_pool(path) for path in args.pools}
    first = next(iter(pools.values()))
    if not 0 <= args.network < len(first):
        raise ValueError(f"--network {args.network} is outside the first pool's 0..{len(first) - 1}")
    summary = {path: pool_summary(pool) for path, pool in pools.items()}
    out = Path(args.out)
    json_path = Path(args.json) if args.json else out.with_suffix(".json")
    for target in (out, json_path):      # both refused before either is written
        check_target(target)
    fig = _figure(pools, args.network)
    with atomic_path(out, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=150, format="png")
    with atomic_path(json_path, suffix=".json") as tmp:
        tmp.write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    log.info("wrote %s and %s", out, json_path)
    print_json(summary)
    return 0


def _figure(pools, k_draw):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from netfem.network.stats import interior_connectivity_histogram, pool_orientation_tensors

    fig = plt.figure(figsize=(15, 9), layout="constrained")
    axes = [fig.add_subplot(2, 3, i + 1) for i in range(5)]
    ax3d = fig.add_subplot(2, 3, 6, projection="3d")
    names = {path: Path(path).stem for path in pools}
    all_nf = np.concatenate([p.n_fibers for p in pools.values()])
    bins_nf = np.linspace(all_nf.min() - 0.5, all_nf.max() + 0.5, 21)
    bins_len = np.linspace(0.0, max(np.concatenate([n.fiber_length0 for p in pools.values() for n in p])), 41)
    hists = {path: interior_connectivity_histogram(p.networks) for path, p in pools.items()}
    degrees = sorted({d for h in hists.values() for d in h})
    width = 0.8 / len(pools)
    omegas = {path: pool_orientation_tensors(p) for path, p in pools.items()}
    om_all = np.concatenate(list(omegas.values()))
    iu = np.triu_indices(3, 1)
    diag_all = om_all[:, [0, 1, 2], [0, 1, 2]]
    bins_diag = np.linspace(diag_all.min(), diag_all.max(), 25)
    off_all = om_all[:, iu[0], iu[1]]
    bins_off = np.linspace(off_all.min(), off_all.max(), 25)
    for j, (path, pool) in enumerate(pools.items()):
        lbl = names[path]
        axes[0].hist(pool.n_fibers, bins=bins_nf, histtype="step", lw=1.5, label=lbl)
        lengths = np.concatenate([n.fiber_length0 for n in pool])
        axes[1].hist(lengths, bins=bins_len, histtype="step", lw=1.5, density=True, label=lbl)
        h = hists[path]
        total = sum(h.values())
        axes[2].bar(np.arange(len(degrees)) + (j - (len(pools) - 1) / 2) * width,
                    [h.get(d, 0) / total for d in degrees], width=width, label=lbl)
        omega = omegas[path]
        for c, (p, q) in enumerate([(0, 0), (1, 1), (2, 2)]):
            axes[3].hist(omega[:, p, q], bins=bins_diag, histtype="step", lw=1.2, color=f"C{c}",
                         ls=["-", "--", ":"][j % 3], label=f"Ω{p + 1}{q + 1} {lbl}")
        for c, (p, q) in enumerate([(0, 1), (0, 2), (1, 2)]):
            axes[4].hist(omega[:, p, q], bins=bins_off, histtype="step", lw=1.2, color=f"C{c + 3}",
                         ls=["-", "--", ":"][j % 3], label=f"Ω{p + 1}{q + 1} {lbl}")
    axes[0].set(xlabel="fibers per network", ylabel="networks", title="Fibers per network")
    axes[1].set(xlabel="fiber length (RVE edge = 1)", ylabel="density", title="Fiber length", yscale="log")
    axes[2].set(xlabel="connectivity", ylabel="fraction of interior crosslinks", yscale="log",
                title="Interior connectivity", xticks=np.arange(len(degrees)), xticklabels=[str(d) for d in degrees])
    axes[3].axvline(1 / 3, color="k", lw=0.8)
    axes[3].set(xlabel="Ω diagonal (Eq. 11)", ylabel="networks", title="Orientation tensor, diagonal (isotropic 1/3)")
    axes[4].axvline(0.0, color="k", lw=0.8)
    axes[4].set(xlabel="Ω off-diagonal (Eq. 11)", ylabel="networks", title="Orientation tensor, off-diagonal")
    for ax in axes[:3]:
        ax.legend(fontsize=7)
    for ax in axes[3:5]:
        ax.legend(fontsize=6, ncol=2)
    path0, pool0 = next(iter(pools.items()))
    net = pool0[k_draw]
    seg = net.node_xyz[net.fiber_nodes]
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    ax3d.add_collection3d(Line3DCollection(seg, colors="C0", linewidths=0.8))
    b = net.is_boundary
    ax3d.scatter(*net.node_xyz[b].T, s=6, c="C3", depthshade=False, label="boundary crosslinks")
    ax3d.scatter(*net.node_xyz[~b].T, s=3, c="k", depthshade=False, label="interior crosslinks")
    ax3d.set(xlim=(-0.5, 0.5), ylim=(-0.5, 0.5), zlim=(-0.5, 0.5), xlabel="x1", ylabel="x2", zlabel="x3",
             title=f"{names[path0]} network {k_draw}: {net.n_fibers} fibers")
    ax3d.set_box_aspect((1, 1, 1))
    ax3d.legend(fontsize=7, loc="upper left")
    return fig
