"""Uniaxial stress of single RVEs: stretch F11 imposed, F22 and F33 such that σ22 = σ33 = 0.

F = diag(λ, F22, F33). At equilibrium the RVE's stored energy W (per unit
reference volume) has ∂W/∂F = P = J σ F⁻ᵀ, so σ22 = σ33 = 0 is a stationary
point of W(F22, F33) at fixed λ: the lateral stretches are found by a damped
(modified) Newton *minimization* of W with the gradient (P22, P33) and its 2×2
Jacobian from the condensed tangent. At small strain that Jacobian is nearly
singular and the response has kinks (fibers switch between slack and taut;
det ~1e-5: docs/facts.md, "Recorded, not re-measured here"), where plain Newton on (σ22, σ33) fails or cycles, so:

* the step solves (H + shift I) Δ = -∇W with H shifted to positive definite
  plus a damping μ |H| adapted per RVE (÷4 after an accepted step, ×4 after a
  rejected one), and is capped at ``max_lateral_step``;
* a step is accepted only if W decreases (Armijo; where the decrease drowns in
  the round-off of W, if |∇W| decreases); a rejected step rolls that RVE's
  state back (equilibria depend on the path, so rejected trials leave no trace);
* each load step starts from the first-order prediction of the lateral
  stretches from the tangent at the last converged state, clamped to an
  apparent Poisson's ratio in [0, 3].

Apparent Poisson's ratio (README, "Python API"): ν_i = -ln F_ii / ln λ, i = 2, 3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from netfem.rve.batch import RVESolveError
from netfem.rve.params import RVEParams
from netfem.rve.prepare import PreparedNetworks
from netfem.rve.rescue import RescueOptions, solve_rve_batch_rescued
from netfem.rve.state import RVEBatchState


@dataclass(frozen=True)
class UniaxialResult:
    """Uniaxial-stress loading of n RVEs in ``steps`` increments of the stretch.

    Attributes
    ----------
    stretch : (steps+1,)          imposed λ = F11 at each step (λ[0] = 1)
    F : (steps+1, n, 3, 3)        diagonal deformation gradients
    sigma : (steps+1, n, 3, 3)    Cauchy stress, dimensionless
    stress_scale_kPa : (n,)       A / L² per RVE
    lateral_iterations : (steps, n)  lateral Newton iterations per step
    factorizations : (steps, n)   RVE factorizations per step (all lateral iterations)
    rve_iterations : (steps, n)   RVE Newton iterations per step
    lateral_residual : (steps, n) max(|σ22|, |σ33|) / |σ11| at the end of each step
    rve_residual : (n,)           relative RVE residual at the final state
    n_negative_pivots : (n,)      of the final state (0: a stable equilibrium)
    state : RVEBatchState
    """

    stretch: np.ndarray
    F: np.ndarray
    sigma: np.ndarray
    stress_scale_kPa: np.ndarray
    lateral_iterations: np.ndarray
    factorizations: np.ndarray
    rve_iterations: np.ndarray
    lateral_residual: np.ndarray
    rve_residual: np.ndarray
    n_negative_pivots: np.ndarray
    state: RVEBatchState

    @property
    def sigma_kPa(self) -> np.ndarray:
        return self.sigma * self.stress_scale_kPa[None, :, None, None]

    @property
    def poisson(self) -> np.ndarray:
        """(steps+1, n, 2) apparent Poisson's ratios -ln F_ii / ln λ for i = 2, 3 (NaN at λ = 1)."""
        lnl = np.log(self.stretch)[:, None, None]
        lat = np.stack([self.F[:, :, 1, 1], self.F[:, :, 2, 2]], axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(lnl != 0, -np.log(lat) / lnl, np.nan)

    @property
    def volume_ratio(self) -> np.ndarray:
        """(steps+1, n) J = det F."""
        return np.linalg.det(self.F)


def solve_uniaxial(prepared: PreparedNetworks, network_ids, stretch: float, steps: int = 20,
                   params: RVEParams | None = None, threads: int | None = None, lateral_rtol: float = 1e-8,
                   lateral_atol: float = 1e-10, max_lateral_iterations: int = 60, max_lateral_step: float = 0.02,
                   raise_on_failure: bool = True, rescue: RescueOptions | None = None) -> UniaxialResult:
    """Uniaxial stress in direction 1 for RVEs ``network_ids``, λ from 1 to ``stretch`` in ``steps`` steps.

    Converged when max(|σ22|, |σ33|) ≤ lateral_rtol · |σ11| + lateral_atol (dimensionless).
    Raises ``RVESolveError`` (naming the network, step and residual) if an RVE or the
    lateral iteration fails and ``raise_on_failure``. ``rescue``: the batch-level rescue of every
    RVE solve (``netfem.rve.rescue``, the FE² material's policy); None: the kernel's own attempts only.
    """
    params = params or RVEParams()
    ids = np.asarray(network_ids, dtype=np.int64).ravel()
    if not (np.isfinite(stretch) and stretch > 0):
        raise ValueError(f"stretch must be a positive number, got {stretch!r}")
    if not (isinstance(steps, (int, np.integer)) and steps >= 1):
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    n = ids.size
    state = RVEBatchState.create(prepared, ids)
    trial_backup = state.copy()
    lam_hist = 1.0 + (stretch - 1.0) * np.arange(steps + 1) / steps
    lat = np.ones((n, 2))
    Fh = [np.repeat(np.eye(3)[None], n, axis=0)]
    sh = [np.zeros((n, 3, 3))]
    lat_it = np.zeros((steps, n), dtype=np.int64)
    facts = np.zeros((steps, n), dtype=np.int64)
    rits = np.zeros((steps, n), dtype=np.int64)
    lres = np.zeros((steps, n))

    def solve(F):
        return solve_rve_batch_rescued(prepared, ids, F, state, params, rescue=rescue, threads=threads,
                                       label="uniaxial")[0]

    def make_F(lam, lat_):
        F = np.zeros((n, 3, 3))
        F[:, 0, 0] = lam
        F[:, 1, 1] = lat_[:, 0]
        F[:, 2, 2] = lat_[:, 1]
        return F

    # Tangent at the undeformed state, for the first prediction.
    res = solve(make_F(1.0, lat))
    for s in range(1, steps + 1):
        lam = lam_hist[s]
        dlam = lam - lam_hist[s - 1]
        # First-order prediction of the lateral stretches: J Δlat = -∂σ_lat/∂F11 Δλ.
        T = res.dsigma_dF
        J = np.stack([np.stack([T[:, 1, 1, 1, 1], T[:, 1, 1, 2, 2]], -1),
                      np.stack([T[:, 2, 2, 1, 1], T[:, 2, 2, 2, 2]], -1)], -2)
        b = -np.stack([T[:, 1, 1, 0, 0], T[:, 2, 2, 0, 0]], -1) * dlam
        with np.errstate(all="ignore"):
            pred = np.linalg.solve(J + 1e-12 * np.eye(2), b[..., None])[..., 0]
        # Clamp to apparent Poisson's ratios in [0, 3] (prediction is wild where J is near singular).
        nu_pred = np.where(np.isfinite(pred), -pred / (lat * dlam / lam_hist[s - 1]), 0.5)
        nu_pred = np.clip(np.nan_to_num(nu_pred, nan=0.5), 0.0, 3.0)
        lat = lat * (lam / lam_hist[s - 1]) ** (-nu_pred)
        mu = np.full(n, 1e-3)
        lat_prev = Fh[-1][:, 1:, 1:].diagonal(axis1=1, axis2=2).copy()
        trial_backup.copy_from(state)
        res = solve(make_F(lam, lat))
        facts[s - 1] += res.factorizations
        rits[s - 1] += res.iterations
        if not res.converged.all():
            # The predicted laterals were too far: start those RVEs from the last step's laterals.
            bad = ~res.converged
            lat[bad] = lat_prev[bad]
            state.copy_from(trial_backup, bad)
            res2 = solve(make_F(lam, lat))
            facts[s - 1] += res2.factorizations
            rits[s - 1] += res2.iterations
            res = _merge(res, res2, bad)
        _check(res, s, raise_on_failure)
        done = np.zeros(n, dtype=bool)
        for it in range(max_lateral_iterations + 1):
            r = np.stack([res.sigma[:, 1, 1], res.sigma[:, 2, 2]], -1)
            rn = np.abs(r).max(axis=1)
            tol = lateral_rtol * np.abs(res.sigma[:, 0, 0]) + lateral_atol
            done = rn <= tol
            lres[s - 1] = rn / np.maximum(np.abs(res.sigma[:, 0, 0]), 1e-300)
            if done.all() or it == max_lateral_iterations:
                break
            p, H = _lateral_gradient_hessian(res.F, res.sigma, res.dsigma_dF)
            # Modified Newton on W(F22, F33): shift the 2x2 Hessian to positive definite, damp.
            w, V = np.linalg.eigh(H)
            big = np.maximum(np.abs(w[:, 1]), 1e-300)
            shift = np.maximum(0.0, 1e-6 * big - w[:, 0]) + mu * big
            Hs = H + shift[:, None, None] * np.eye(2)
            step = -np.linalg.solve(Hs, p[..., None])[..., 0]
            size = np.abs(step).max(axis=1)
            step *= np.minimum(1.0, max_lateral_step / np.maximum(size, 1e-300))[:, None]
            step[done] = 0.0
            trial_backup.copy_from(state)
            lat_try = lat + step
            res_try = solve(make_F(lam, lat_try))
            facts[s - 1] += res_try.factorizations
            rits[s - 1] += res_try.iterations
            # An RVE that fails at a trial is a rejected trial (it kept its state; NaN never decreases).
            p_try, _ = _lateral_gradient_hessian(res_try.F, res_try.sigma, None)
            slope = np.einsum("ri,ri->r", p, step)
            dW = res_try.energy - res.energy
            # Energy decrease (Armijo), or, where energy differences drown in round-off of W,
            # a smaller lateral force.
            resolvable = np.abs(slope) > 1e-12 * np.abs(res.energy)
            decrease = np.where(resolvable, dW <= 1e-4 * slope,
                                np.abs(p_try).max(axis=1) < np.abs(p).max(axis=1))
            accept = decrease & ~done & res_try.converged & np.isfinite(res_try.energy)
            reject = ~accept & ~done
            lat_it[s - 1] += ~done
            mu = np.where(accept, np.maximum(mu / 4.0, 1e-12), np.where(reject, np.maximum(mu * 4.0, 1e-6), mu))
            lat = np.where(accept[:, None], lat_try, lat)
            # Rejected trials (and converged RVEs, re-solved at unchanged F) go back to their state.
            state.copy_from(trial_backup, ~accept)
            res = _merge(res, res_try, accept)
        if not done.all() and raise_on_failure:
            r = int(np.flatnonzero(~done)[0])
            raise RVESolveError(
                f"uniaxial: lateral stresses of network id {int(ids[r])} did not vanish at step {s} "
                f"(λ = {lam:.6g}): max(|σ22|, |σ33|)/|σ11| = {lres[s - 1, r]:.3e} after "
                f"{max_lateral_iterations} iterations, F22, F33 = {lat[r].tolist()}")
        Fh.append(make_F(lam, lat))
        sh.append(res.sigma.copy())
    return UniaxialResult(
        stretch=lam_hist, F=np.array(Fh), sigma=np.array(sh), stress_scale_kPa=res.stress_scale_kPa,
        lateral_iterations=lat_it, factorizations=facts, rve_iterations=rits, lateral_residual=lres,
        rve_residual=res.residual, n_negative_pivots=res.n_negative_pivots, state=state)


def _lateral_gradient_hessian(F, sigma, dsigma_dF):
    """∂W/∂(F22, F33) = (P22, P33), P = J σ F⁻ᵀ, and its 2x2 Jacobian, for diagonal F."""
    J = F[:, 0, 0] * F[:, 1, 1] * F[:, 2, 2]
    d = np.stack([F[:, 1, 1], F[:, 2, 2]], -1)
    sg = np.stack([sigma[:, 1, 1], sigma[:, 2, 2]], -1)
    p = J[:, None] * sg / d
    if dsigma_dF is None:
        return p, None
    T = dsigma_dF
    dsg = np.stack([np.stack([T[:, 1, 1, 1, 1], T[:, 1, 1, 2, 2]], -1),
                    np.stack([T[:, 2, 2, 1, 1], T[:, 2, 2, 2, 2]], -1)], -2)  # ∂σ_aa/∂F_bb
    # ∂P_aa/∂F_bb = (J/F_bb σ_aa + J ∂σ_aa/∂F_bb)/F_aa - δ_ab J σ_aa / F_aa²
    H = (J[:, None, None] / d[:, None, :] * sg[:, :, None] + J[:, None, None] * dsg) / d[:, :, None]
    H -= np.eye(2)[None] * (J[:, None] * sg / d ** 2)[:, :, None]
    return p, 0.5 * (H + np.swapaxes(H, 1, 2))


def _check(res, step, raise_on_failure):
    if raise_on_failure and not res.converged.all():
        try:
            res.check()
        except RVESolveError as err:
            raise RVESolveError(f"uniaxial step {step}: {err}") from None


def _merge(res, res_try, accept):
    """Per-RVE choice between two batch results (accepted trials replace the old)."""
    from dataclasses import fields, replace

    out = {}
    for f in fields(res):
        a = getattr(res, f.name)
        b = getattr(res_try, f.name)
        if isinstance(a, np.ndarray) and a.shape[:1] == accept.shape:
            m = accept.reshape((-1,) + (1,) * (a.ndim - 1))
            out[f.name] = np.where(m, b, a)
    return replace(res, **out)
