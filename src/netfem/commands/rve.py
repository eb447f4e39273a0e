"""``netfem rve``: solve one network of a pool for a deformation gradient (the RVE probe).

    netfem rve --pool FILE --index K --F F11 F22 F33 [--steps N] [--uniaxial] [--no-rescue]
               [--bending-scale S] --json

Loads from the undeformed state in N equal increments of F (default 20), each
warm-started from the last, or with ``--uniaxial`` stretches to F11 with the
lateral stresses driven to zero (F22, F33 solved for), and prints the Cauchy
stress (Eq. 1) dimensionless (force unit A, RVE units) and in kPa, the
iterations and the residual. Every RVE solve gets the FE² material's rescue
(``netfem.rve.rescue.RescueOptions()``: external sub-steps for a failed solve, dense
saddle escapes) unless ``--no-rescue`` (the kernel's own attempts only). ``--bending-scale S`` adds
angular springs of stiffness S · EI/ℓ at the interior crosslinks (``netfem.rve.bending``; 0, the
default, is the paper's pin-jointed truss). Every fiber argument, the stretch and the step count are
bounded as the configuration's (netfem.limits). With ``--json`` a value that is not a finite number
(the Poisson ratios of ``--uniaxial --F 1``: 0/0) is printed as null and its path listed under
``non_finite_as_null`` (``netfem.commands._util.print_json``): ``NaN`` and ``Infinity`` are not JSON.
"""

from __future__ import annotations

import logging

import numpy as np

from netfem.commands._util import check_range, print_json

log = logging.getLogger("netfem.rve")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "rve", help="solve one pool network for a deformation gradient (stress, iterations)",
        description="Solve network K of a pool for F (3 numbers: diagonal; 9: row-major), loading from the "
                    "undeformed state in N equal increments of F, or for uniaxial stress with --uniaxial "
                    "(stretch F11, lateral stresses zero). Prints the Cauchy stress (Eq. 1) dimensionless "
                    "(force unit A) and in kPa.",
    )
    p.add_argument("--pool", required=True, help="network pool (netCDF, from `netfem pool`)")
    p.add_argument("--index", type=int, default=0, help="network index K in the pool (default 0)")
    p.add_argument("--F", type=float, nargs="+", required=True, metavar="F",
                   help="deformation gradient: 3 numbers (diagonal) or 9 (row-major); with --uniaxial "
                        "the stretch F11 (1 number, or 3 of which F22, F33 are ignored)")
    p.add_argument("--steps", type=int, default=20, help="equal load increments from F = I (default 20)")
    p.add_argument("--uniaxial", action="store_true", help="uniaxial stress: solve F22, F33 for σ22 = σ33 = 0")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--A", type=float, default=None,
                   help="fiber constant A, nN (default 340; at most netfem.limits.MAX_FIBER_A_NN)")
    p.add_argument("--B", type=float, default=None,
                   help="fiber nonlinearity B (default 2.5; at most netfem.limits.MAX_FIBER_B)")
    p.add_argument("--fiber-radius-nm", type=float, default=None,
                   help="fiber radius r_f, nm (default 100; at most netfem.limits.MAX_FIBER_RADIUS_NM)")
    p.add_argument("--fiber-volume-fraction", type=float, default=None,
                   help="fiber volume fraction φ (default 0.04; at most netfem.limits.MAX_FIBER_VOLUME_FRACTION)")
    p.add_argument("--bending-scale", type=float, default=0.0, metavar="S",
                   help="crosslink bending: angular springs of small-angle stiffness S · EI/ℓ (EI = A r_f²/4, "
                        "ℓ the mean rest length of the pair's fibers) between every pair of fibers at an interior "
                        "crosslink; 0 (default) is the paper's pin-jointed truss; at most "
                        "netfem.limits.MAX_BENDING_SCALE")
    p.add_argument("--threads", type=int, default=1, help="numba threads (default 1)")
    p.add_argument("--no-rescue", action="store_true",
                   help="no batch-level rescue (external sub-steps, dense saddle escapes) of failed or "
                        "saddle-point solves: the RVE kernel's own attempts only")
    p.set_defaults(func=run)


#: The bounded fiber arguments: (argument, RVEParams field, bound's name in netfem.limits, unit).
FIBER_ARGUMENTS = (("A", "A_nN", "MAX_FIBER_A_NN", "nN"), ("B", "B", "MAX_FIBER_B", ""),
                   ("fiber_radius_nm", "fiber_radius_nm", "MAX_FIBER_RADIUS_NM", "nm"),
                   ("fiber_volume_fraction", "fiber_volume_fraction", "MAX_FIBER_VOLUME_FRACTION", ""))


def _params(args):
    """The RVE parameters of the arguments, each bounded as the configuration's (netfem.limits)."""
    from netfem import limits
    from netfem.rve import RVEParams
    from netfem.rve.params import check_bending_scale

    kw = {"bending_scale": check_bending_scale(args.bending_scale, "--bending-scale")}
    for arg, key, bound, unit in FIBER_ARGUMENTS:
        v = getattr(args, arg)
        if v is not None:
            kw[key] = check_range(v, f"--{arg.replace('_', '-')}", getattr(limits, bound), bound, unit=unit)
    return RVEParams(**kw)


def _check_load(F: np.ndarray | float, steps: int) -> None:
    """Refuse a load beyond the configuration's bounds: a stretch past ``MAX_FINAL_STRETCH`` (a displacement
    gradient entry past its strain, MAX_FINAL_STRETCH - 1), more than ``MAX_LOAD_STEPS`` steps."""
    from netfem.limits import MAX_FINAL_STRETCH, MAX_LOAD_STEPS

    check_range(steps, "--steps", MAX_LOAD_STEPS, "MAX_LOAD_STEPS", low=1, low_inclusive=True)
    if np.ndim(F) == 0:
        check_range(float(F), "--F (the uniaxial stretch F11)", MAX_FINAL_STRETCH, "MAX_FINAL_STRETCH")
        return
    gradient = np.abs(np.asarray(F) - np.eye(3))
    check_range(float(gradient.max()) if np.all(np.isfinite(gradient)) else float("nan"),
                "--F (largest |F_ij - δ_ij|)", MAX_FINAL_STRETCH - 1.0, "MAX_FINAL_STRETCH - 1", low_inclusive=True)


def _parse_F(values, uniaxial: bool) -> np.ndarray | float:
    if uniaxial:
        if len(values) not in (1, 3):
            raise ValueError(f"--uniaxial takes the stretch F11 (1 number, or 3), got {len(values)} numbers")
        return float(values[0])
    if len(values) == 3:
        return np.diag(values).astype(np.float64)
    if len(values) == 9:
        return np.asarray(values, dtype=np.float64).reshape(3, 3)
    raise ValueError(f"--F takes 3 numbers (diagonal) or 9 (row-major), got {len(values)}")


def run(args) -> int:
    from netfem.network.pool import read_pool
    from netfem.rve import (RescueOptions, RVESolveError, prepare_networks, rve_edge_nm, solve_deformation_path,
                            solve_uniaxial)

    params = _params(args)
    rescue = None if args.no_rescue else RescueOptions()
    F = _parse_F(args.F, args.uniaxial)
    _check_load(F, args.steps)
    pool = read_pool(args.pool)
    if not 0 <= args.index < len(pool):
        raise ValueError(f"--index {args.index} out of range: the pool has {len(pool)} networks")
    net = pool[args.index]
    prepared = prepare_networks([net], bending=params.bending_scale > 0)
    ids = np.array([0])
    out = {
        "pool": str(args.pool), "index": args.index, "steps": args.steps, "uniaxial": bool(args.uniaxial),
        "network": {"n_fibers": net.n_fibers, "n_nodes": net.n_nodes,
                    "n_interior": int(prepared.n_interior[0]), "total_length": net.total_length,
                    "rve_edge_um": float(rve_edge_nm(net.total_length, params.fiber_radius_nm,
                                                     params.fiber_volume_fraction)) / 1000.0},
        "params": {"A_nN": params.A_nN, "B": params.B, "fiber_radius_nm": params.fiber_radius_nm,
                   "fiber_volume_fraction": params.fiber_volume_fraction, "rtol": params.rtol,
                   "bending_scale": params.bending_scale},
        "rescue": rescue is not None,
    }
    try:
        if args.uniaxial:
            u = solve_uniaxial(prepared, ids, F, steps=args.steps, params=params, threads=args.threads,
                               rescue=rescue)
            sigma = u.sigma[-1, 0]
            Ffinal = u.F[-1, 0]
            out.update({
                "iterations": int(u.rve_iterations.sum()),
                "iterations_per_step": u.rve_iterations[:, 0].tolist(),
                "lateral_iterations_per_step": u.lateral_iterations[:, 0].tolist(),
                "factorizations": int(u.factorizations.sum()),
                "residual": float(u.rve_residual[0]),
                "lateral_residual": float(u.lateral_residual[-1, 0]),
                "poisson_ratio": u.poisson[-1, 0].tolist(),
                "volume_ratio": float(u.volume_ratio[-1, 0]),
                "n_negative_pivots": int(u.n_negative_pivots[0]),
                "status": "ok",
            })
            scale = float(u.stress_scale_kPa[0])
        else:
            p = solve_deformation_path(prepared, ids, F, steps=args.steps, params=params, threads=args.threads,
                                       rescue=rescue)
            r = p.final
            sigma = r.sigma[0]
            Ffinal = r.F[0]
            out.update({
                "iterations": int(p.iterations.sum()),
                "iterations_per_step": p.iterations[:, 0].tolist(),
                "factorizations": int(p.factorizations.sum()),
                "substeps_per_step": [int(s.substeps[0]) for s in p.steps],
                "residual": float(r.residual[0]),
                "n_negative_pivots": int(r.n_negative_pivots[0]),
                "status": {0: "ok", 1: "loose"}.get(int(max(s.status[0] for s in p.steps)), "failed"),
            })
            scale = float(r.stress_scale_kPa[0])
    except RVESolveError as err:
        log.error("network %d of %s: %s", args.index, args.pool, err)
        return 1
    out["F"] = Ffinal.tolist()
    out["stress_dimensionless"] = sigma.tolist()
    out["stress_kPa"] = (sigma * scale).tolist()
    out["stress_scale_kPa"] = scale
    if args.json:
        print_json(out)
    else:
        np.set_printoptions(precision=6, suppress=False)
        print(f"network {args.index} of {args.pool}: {net.n_fibers} fibers, {out['network']['n_interior']} "
              f"interior crosslinks, ℓ_tot = {net.total_length:.4g}, L = {out['network']['rve_edge_um']:.4g} µm")
        print(f"F =\n{np.asarray(Ffinal)}")
        print(f"Cauchy stress (dimensionless, force unit A) =\n{np.asarray(sigma)}")
        print(f"Cauchy stress (kPa) =\n{np.asarray(sigma) * scale}")
        print(f"Newton iterations {out['iterations']} ({args.steps} steps), factorizations "
              f"{out['factorizations']}, relative residual {out['residual']:.3e}")
        if args.uniaxial:
            print(f"apparent Poisson's ratios (2, 3): {out['poisson_ratio']}, J = {out['volume_ratio']:.6g}")
    return 0
