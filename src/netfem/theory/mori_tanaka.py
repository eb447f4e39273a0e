"""The Mori–Tanaka estimate of a matrix with aligned rigid spheroids, from Eshelby's tensor.

Notation. Second-order symmetric tensors and fourth-order tensors with minor symmetries are written in
**Mandel** notation: the order (11, 22, 33, 23, 13, 12), a strain as (ε11, ε22, ε33, √2 ε23, √2 ε13, √2 ε12)
and likewise a stress, so that a fourth-order tensor T becomes the 6×6 matrix

    T_M[i, j] = T_iijj (i, j ≤ 3),   T_M[i, j] = √2 T_ii(kl) (one shear index),   T_M[i, j] = 2 T_(kl)(mn),

and double contraction, composition and inversion of tensors are plain matrix products and inverses (the
Voigt matrix does not have this property; `mandel_to_voigt` converts a stiffness). Axis 0 is x1.

Eshelby's tensor (`eshelby_spheroid`). A spheroid with semi-axes a1 = α a along x1 and a2 = a3 = a, in an
infinite isotropic matrix of Poisson ratio ν; α > 1 prolate (needle-like), α < 1 oblate (disc-like). With the
shape function (Mura 1987, §11, the spheroid; Tandon & Weng 1984, Appendix)

    g = α / (α² − 1)^{3/2} [α (α² − 1)^{1/2} − arccosh α]          α > 1,
    g = α / (1 − α²)^{3/2} [arccos α − α (1 − α²)^{1/2}]          α < 1,

and D = α² − 1, the non-zero components are (Tandon & Weng 1984, Polym. Compos. 5, 327, Appendix)

    S1111 = 1/(2(1−ν)) {1 − 2ν + (3α² − 1)/D − [1 − 2ν + 3α²/D] g}
    S2222 = S3333 = 3/(8(1−ν)) α²/D + 1/(4(1−ν)) [1 − 2ν − 9/(4D)] g
    S2233 = S3322 = 1/(4(1−ν)) {α²/(2D) − [1 − 2ν + 3/(4D)] g}
    S2211 = S3311 = −1/(2(1−ν)) α²/D + 1/(4(1−ν)) {3α²/D − (1 − 2ν)} g
    S1122 = S1133 = −1/(2(1−ν)) [1 − 2ν + 1/D] + 1/(2(1−ν)) [1 − 2ν + 3/(2D)] g
    S2323 = S3232 = 1/(4(1−ν)) {α²/(2D) + [1 − 2ν − 3/(4D)] g}
    S1212 = S1313 = 1/(4(1−ν)) {1 − 2ν − (α² + 1)/D − ½ [1 − 2ν − 3(α² + 1)/D] g}

(with the minor symmetries S_ijkl = S_jikl = S_ijlk; S is not major-symmetric). Both branches of g are one
analytic function of D: with F(D) = arcsinh(√D)/√D = ₂F₁(½, ½; 3/2; −D) (= arccos α/√(1 − α²) for D < 0),
g = α (α − F)/D = 2/3 + 2D/15 − 8D²/105 + …, and every S component is analytic at D = 0 (the poles in 1/D
cancel, which loses ~ε/D² of round-off in the closed form). For |α − 1| < ``SERIES_BAND`` = 0.05 the
components are therefore evaluated from their Taylor series in D, S = (p(D) + ν q(D))/(1 − ν) with the
rational coefficients of `_SERIES` (18 terms, derived symbolically from the formulas above; truncation
< 1e-20 in the band; the closed form's round-off at the band edge, ~5e-14, is the size of the jump there).
At α = 1 the series gives the sphere (Eshelby 1957; Mura 1987, §11)

    S_ijkl = (5ν − 1)/(15(1 − ν)) δ_ij δ_kl + (4 − 5ν)/(15(1 − ν)) (δ_ik δ_jl + δ_il δ_jk).

Shape-independent identities (from Mura 1987, §11, S in the I-integrals and the identities I1 + I2 + I3 = 4π,
3 a_i² I_ii + Σ_{j≠i} a_j² I_ij = 3 I_i): S_iijj = (1 + ν)/(1 − ν); the row sums S_iikk = (1+ν) I_i/(4π(1−ν))
and column sums S_kkii = ν/(1 − ν) + (1 − 2ν)/(1 + ν) S_iikk; at ν = ½ the column sums are 1 (an
incompressible matrix passes the eigenstrain's dilatation on unchanged: S_kkij = δ_ij). Limits: α → ∞
(cylinder) S1111 → 0, S2222 → (5 − 4ν)/(8(1 − ν)); α → 0 (penny) S1111 → 1, S1122 → ν/(1 − ν).

Mori–Tanaka (Mori & Tanaka 1973, Acta Metall. 21, 571; Benveniste 1987, Mech. Mater. 6, 147). Inclusions of
stiffness C_i at volume fraction c in a matrix C_m, strain concentration of the single inclusion (Eshelby's
dilute tensor) A = [I + S C_m⁻¹ (C_i − C_m)]⁻¹, and

    C* = C_m + c (C_i − C_m) A [(1 − c) I + c A]⁻¹                          (`mori_tanaka`)

Rigid limit (`mori_tanaka_rigid`). (C_i − C_m) A = [(C_i − C_m)⁻¹ + S C_m⁻¹]⁻¹ → (S C_m⁻¹)⁻¹ = C_m S⁻¹ and
A → 0 as C_i⁻¹ → 0 (any way, not only C_i = λ C_m), so

    C* = C_m + c/(1 − c) C_m S⁻¹ = C_m + c/(1 − c) P⁻¹,     P = S C_m⁻¹ (Hill's polarization tensor),

symmetric because P is, transversely isotropic about x1, C* = C_m + c C_m S⁻¹ + O(c²) (the dilute estimate).
It is *not* C_m (I − c S)⁻¹. For the sphere, S = α_s J + β_s K (J, K the volumetric and deviatoric
projectors, α_s = (1 + ν)/(3(1 − ν)), β_s = 2(4 − 5ν)/(15(1 − ν))), so K* = K_m (1 + c/((1 − c) α_s)) and
G* = G_m (1 + c/((1 − c) β_s)): exactly the project's Hashin Eqs. (6)-(7) (`netfem.theory.hashin`), bulk *and*
shear. (For rigid inclusions these are the Hashin–Shtrikman *lower* bounds, whose reference medium is the
matrix; the upper bound is infinite. Hashin's composite-sphere assemblage gives the same K* exactly.)

Units: moduli in any one unit (kPa in the project), returned in it; S, c, α, ν dimensionless.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: |α − 1| below which Eshelby's tensor is evaluated from its Taylor series in D = α² − 1
SERIES_BAND = 0.05

_R2 = np.sqrt(2.0)

# Taylor coefficients in D = α² − 1 of (1 − ν) S_component = p(D) + ν q(D), k = 0..17, the floats of rationals
# derived (sympy) by substituting g = α(α − F(D))/D, F = Σ (−1)^n (2n)!/(4^n (n!)² (2n+1)) D^n into the
# closed forms of the module docstring; the 1/D poles cancel. Test: tests/test_mori_tanaka.py checks the
# series against the closed form on 0.05 ≤ |α − 1| ≤ 0.1 and against direct quadrature.
_SERIES = {
    "S1111": (
        np.array([0.4666666666666667, -0.1523809523809524, 0.0761904761904762, -0.046176046176046176,
                  0.03125763125763126, -0.022732822732822733, 0.01738392326627621, -0.013794530203198934,
                  0.01126084098220321, -0.009400354211230507, 0.00799030107954593, -0.006893593088235705,
                  0.006021989364435788, -0.005316527112914448, 0.0047365423369601445, -0.004253221690331558,
                  0.003845664820742048, -0.003498397428902465]),
        np.array([-0.3333333333333333, 0.13333333333333333, -0.0761904761904762, 0.050793650793650794,
                  -0.03694083694083694, 0.028416028416028416, -0.022732822732822733, 0.01872114813291284,
                  -0.015765177375084496, 0.013513009178643854, -0.011750442764038133, 0.010340389632353557,
                  -0.00919145745098094, 0.008240617025017395, -0.007443137958080227, 0.006766489052800207,
                  -0.006186504276845904, 0.005684895821966506]),
    ),
    "S2222": (
        np.array([0.4666666666666667, 0.0761904761904762, -0.047619047619047616, 0.03347763347763348,
                  -0.02521922521922522, 0.01989121989121989, -0.016213851507969154, 0.013548199306713238,
                  -0.011542362006758292, 0.009987876349432413, -0.008754079859208409, 0.0077552922242651685,
                  -0.00693321143931752, 0.006246919357674476, -0.005666934581720173, 0.005171530918925873,
                  -0.004744379969067635, 0.0043729967861280816]),
        np.array([-0.3333333333333333, -0.06666666666666667, 0.0380952380952381, -0.025396825396825397,
                  0.01847041847041847, -0.014208014208014208, 0.011366411366411366, -0.00936057406645642,
                  0.007882588687542248, -0.006756504589321927, 0.0058752213820190665, -0.005170194816176778,
                  0.00459572872549047, -0.004120308512508697, 0.0037215689790401135, -0.0033832445264001033,
                  0.003093252138422952, -0.002842447910983253]),
    ),
    "S2233": (
        np.array([-0.06666666666666667, -0.01904761904761905, 0.009523809523809525, -0.005772005772005772,
                  0.003907203907203907, -0.0028416028416028416, 0.002172990408284526, -0.0017243162753998668,
                  0.0014076051227754013, -0.0011750442764038133, 0.0009987876349432413, -0.0008616991360294631,
                  0.0007527486705544735, -0.000664565889114306, 0.0005920677921200181, -0.0005316527112914448,
                  0.000480708102592756, -0.00043729967861280813]),
        np.array([0.3333333333333333, 0.06666666666666667, -0.0380952380952381, 0.025396825396825397,
                  -0.01847041847041847, 0.014208014208014208, -0.011366411366411366, 0.00936057406645642,
                  -0.007882588687542248, 0.006756504589321927, -0.0058752213820190665, 0.005170194816176778,
                  -0.00459572872549047, 0.004120308512508697, -0.0037215689790401135, 0.0033832445264001033,
                  -0.003093252138422952, 0.002842447910983253]),
    ),
    "S2211": (
        np.array([-0.06666666666666667, 0.009523809523809525, 0.0, -0.002308802308802309, 0.0028416028416028416,
                  -0.0028416028416028416, 0.0026744497332732626, -0.0024633089648569526, 0.002252168196440642,
                  -0.0020563274837066734, 0.0018800708422461014, -0.0017233982720589263, 0.0015847340432725758,
                  -0.0014620449560514732, 0.0013532978105600412, -0.001256633681234324, 0.0011704197280519276,
                  -0.0010932491965320204]),
        np.array([0.3333333333333333, 0.06666666666666667, -0.0380952380952381, 0.025396825396825397,
                  -0.01847041847041847, 0.014208014208014208, -0.011366411366411366, 0.00936057406645642,
                  -0.007882588687542248, 0.006756504589321927, -0.0058752213820190665, 0.005170194816176778,
                  -0.00459572872549047, 0.004120308512508697, -0.0037215689790401135, 0.0033832445264001033,
                  -0.003093252138422952, 0.002842447910983253]),
    ),
    "S1122": (
        np.array([-0.06666666666666667, 0.009523809523809525, 0.0, -0.002308802308802309, 0.0028416028416028416,
                  -0.0028416028416028416, 0.0026744497332732626, -0.0024633089648569526, 0.002252168196440642,
                  -0.0020563274837066734, 0.0018800708422461014, -0.0017233982720589263, 0.0015847340432725758,
                  -0.0014620449560514732, 0.0013532978105600412, -0.001256633681234324, 0.0011704197280519276,
                  -0.0010932491965320204]),
        np.array([0.3333333333333333, -0.13333333333333333, 0.0761904761904762, -0.050793650793650794,
                  0.03694083694083694, -0.028416028416028416, 0.022732822732822733, -0.01872114813291284,
                  0.015765177375084496, -0.013513009178643854, 0.011750442764038133, -0.010340389632353557,
                  0.00919145745098094, -0.008240617025017395, 0.007443137958080227, -0.006766489052800207,
                  0.006186504276845904, -0.005684895821966506]),
    ),
    "S2323": (
        np.array([0.26666666666666666, 0.047619047619047616, -0.02857142857142857, 0.019624819624819625,
                  -0.014563214563214563, 0.011366411366411366, -0.00919342095812684, 0.007636257791056552,
                  -0.006474983564766846, 0.005581460312918113, -0.004876433747075825, 0.004308495680147316,
                  -0.0038429800549359965, 0.003455742623394391, -0.0031295011869200955, 0.0028515918151086586,
                  -0.0026125440358301956, 0.0024051482323704447]),
        np.array([-0.3333333333333333, -0.06666666666666667, 0.0380952380952381, -0.025396825396825397,
                  0.01847041847041847, -0.014208014208014208, 0.011366411366411366, -0.00936057406645642,
                  0.007882588687542248, -0.006756504589321927, 0.0058752213820190665, -0.005170194816176778,
                  0.00459572872549047, -0.004120308512508697, 0.0037215689790401135, -0.0033832445264001033,
                  0.003093252138422952, -0.002842447910983253]),
    ),
    "S1212": (
        np.array([0.26666666666666666, -0.023809523809523808, 0.01904761904761905, -0.015007215007215007,
                  0.012076812076812077, -0.009945609945609946, 0.008357655416478945, -0.007143595998085162,
                  0.006193462540211766, -0.005434579778367637, 0.004817681533255635, -0.004308495680147316,
                  0.003882598406017811, -0.003522199212305822, 0.003214082300080098, -0.0029482559444343756,
                  0.0027170457972634033, -0.002514473152023647]),
        np.array([-0.3333333333333333, 0.03333333333333333, -0.01904761904761905, 0.012698412698412698,
                  -0.009235209235209235, 0.007104007104007104, -0.005683205683205683, 0.00468028703322821,
                  -0.003941294343771124, 0.0033782522946609636, -0.0029376106910095332, 0.002585097408088389,
                  -0.002297864362745235, 0.0020601542562543487, -0.0018607844895200567, 0.0016916222632000516,
                  -0.001546626069211476, 0.0014212239554916265]),
    ),
}

_NAMES = ("S1111", "S2222", "S2233", "S2211", "S1122", "S2323", "S1212")


class EshelbyComponents(NamedTuple):
    """The independent components of Eshelby's tensor of a spheroid about x1 (tensor, not Mandel, values)."""

    S1111: float
    S2222: float
    S2233: float
    S2211: float
    S1122: float
    S2323: float
    S1212: float


class TransverseConstants(NamedTuple):
    """Engineering constants of a stiffness transversely isotropic about x1, in the unit of the stiffness.

    E1: Young's modulus along x1 (the spheroids' axis); E3 = E2: across. nu12 = nu13 = −ε2/ε1 under
    uniaxial stress along x1; nu31 = nu21 = −ε1/ε3 under stress along x3 (nu31/E3 = nu13/E1); nu32 = nu23 =
    −ε2/ε3 under stress along x3 (in the isotropic plane). G12 = G13: axial shear modulus; G23 = E3/(2(1 + nu23)).
    """

    E1: float
    E3: float
    nu12: float
    nu31: float
    nu32: float
    G12: float
    G23: float


def _g_series_coefficients(n_terms: int = 20) -> np.ndarray:
    """Coefficients of (α − F(D))/D in D: α = √(1 + D) = Σ C(½, n) Dⁿ, F = Σ (−1)ⁿ (2n)!/(4ⁿ (n!)² (2n + 1)) Dⁿ."""
    b = np.empty(n_terms + 1)
    f = np.empty(n_terms + 1)
    b[0] = f[0] = 1.0
    for n in range(1, n_terms + 1):
        b[n] = b[n - 1] * (0.5 - (n - 1)) / n                      # C(½, n)
        f[n] = -f[n - 1] * (2 * n - 1) ** 2 / (2 * n * (2 * n + 1))  # (−1)ⁿ (2n)!/(4ⁿ (n!)² (2n+1))
    return (b - f)[1:]


_G_SERIES = _g_series_coefficients()


def shape_function(aspect: float) -> float:
    """Mura's / Tandon & Weng's g(α) of the module docstring (prolate arccosh, oblate arccos; 2/3 at α = 1).

    For |α − 1| < ``SERIES_BAND``: g = α Σ_{n≥1} (C(½, n) − f_n) D^{n−1} (D = α² − 1, 20 terms, truncation
    < 1e-20), = 2/3 + 2D/15 − 8D²/105 + …; the closed forms lose ~1e-16/D there to cancellation.
    """
    a = _check_aspect(aspect)
    D = a * a - 1.0
    if abs(a - 1.0) < SERIES_BAND:
        return float(a * np.polynomial.polynomial.polyval(D, _G_SERIES))
    return _g_closed(a)


def eshelby_components(aspect: float, nu: float) -> EshelbyComponents:
    """The seven independent components of Eshelby's tensor (module docstring; series for |α − 1| < 0.05).

    Parameters
    ----------
    aspect : float > 0 — α = a1/a2, the semi-axis along x1 over the equatorial one (1: sphere).
    nu : float in (−1, 0.5] — the matrix Poisson ratio (0.5 allowed: S is finite for an incompressible matrix).
    """
    a = _check_aspect(aspect)
    nu = float(nu)
    if not -1.0 < nu <= 0.5:
        raise ValueError(f"nu must lie in (-1, 0.5], got {nu}")
    return _series(a, nu) if abs(a - 1.0) < SERIES_BAND else _closed_form(a, nu)


def _series(a: float, nu: float) -> EshelbyComponents:
    """The Taylor series in D = α² − 1 of the components (to ~1e-15 for |α − 1| ≤ 0.1; used for |α − 1| < 0.05)."""
    D = a * a - 1.0
    pv = np.polynomial.polynomial.polyval
    return EshelbyComponents(*(float((pv(D, p) + nu * pv(D, q)) / (1.0 - nu))
                               for p, q in (_SERIES[n] for n in _NAMES)))


def _closed_form(a: float, nu: float) -> EshelbyComponents:
    """Tandon & Weng's closed forms (module docstring); round-off ~1e-16/D² near α = 1, so not used there."""
    D = a * a - 1.0
    g = _g_closed(a)
    a2, k = a * a, 1.0 - 2.0 * nu
    w = 1.0 / (1.0 - nu)
    vals = dict(
        S1111=w / 2 * (k + (3 * a2 - 1) / D - (k + 3 * a2 / D) * g),
        S2222=3 * w / 8 * a2 / D + w / 4 * (k - 9 / (4 * D)) * g,
        S2233=w / 4 * (a2 / (2 * D) - (k + 3 / (4 * D)) * g),
        S2211=-w / 2 * a2 / D + w / 4 * (3 * a2 / D - k) * g,
        S1122=-w / 2 * (k + 1 / D) + w / 2 * (k + 3 / (2 * D)) * g,
        S2323=w / 4 * (a2 / (2 * D) + (k - 3 / (4 * D)) * g),
        S1212=w / 4 * (k - (a2 + 1) / D - 0.5 * (k - 3 * (a2 + 1) / D) * g),
    )
    return EshelbyComponents(**{n: float(v) for n, v in vals.items()})


def eshelby_spheroid(aspect: float, nu: float) -> np.ndarray:
    """Eshelby's tensor S of a spheroid with its axis along x1, as a 6×6 Mandel matrix (ε_M = S_M ε*_M).

    S_M[:3, :3] = S_iijj (row i: the strain, column j: the eigenstrain), S_M[3, 3] = 2 S2323,
    S_M[4, 4] = S_M[5, 5] = 2 S1212; the normal–shear blocks vanish. See `eshelby_components`.
    """
    s = eshelby_components(aspect, nu)
    S = np.zeros((6, 6))
    S[0, 0] = s.S1111
    S[0, 1] = S[0, 2] = s.S1122
    S[1, 0] = S[2, 0] = s.S2211
    S[1, 1] = S[2, 2] = s.S2222
    S[1, 2] = S[2, 1] = s.S2233
    S[3, 3] = 2.0 * s.S2323
    S[4, 4] = S[5, 5] = 2.0 * s.S1212
    return S


def isotropic_stiffness(G: float, nu: float) -> np.ndarray:
    """Isotropic Hooke stiffness C = 3K J + 2G K as a Mandel matrix: λ_L + 2G, λ_L on the normal block, 2G shear."""
    if not G > 0:
        raise ValueError(f"G must be > 0, got {G}")
    if not -1.0 < nu < 0.5:
        raise ValueError(f"nu must lie in (-1, 0.5), got {nu}")
    lam = 2.0 * G * nu / (1.0 - 2.0 * nu)
    C = np.zeros((6, 6))
    C[:3, :3] = lam
    C[np.arange(3), np.arange(3)] += 2.0 * G
    C[np.arange(3, 6), np.arange(3, 6)] = 2.0 * G
    return C


def mori_tanaka(c, C_m: np.ndarray, C_i: np.ndarray, S: np.ndarray) -> np.ndarray:
    """General Mori–Tanaka stiffness C* = C_m + c (C_i − C_m) A [(1 − c) I + c A]⁻¹, A = [I + S C_m⁻¹(C_i − C_m)]⁻¹.

    Mandel 6×6 matrices; ``c`` a float or array in [0, 1) (the result has shape c.shape + (6, 6)).
    """
    c = _check_c(c)
    eye = np.eye(6)
    dC = C_i - C_m
    A = np.linalg.inv(eye + S @ np.linalg.solve(C_m, dC))
    cc = c[..., None, None]
    return C_m + cc * (dC @ A) @ np.linalg.inv((1.0 - cc) * eye + cc * A)


def mori_tanaka_rigid(c, aspect: float, G_m: float, nu_m: float) -> np.ndarray:
    """Mori–Tanaka stiffness of aligned rigid spheroids (axis x1): C* = C_m + c/(1 − c) C_m S⁻¹ (Mandel 6×6).

    Parameters
    ----------
    c : float or array in [0, 1) — inclusion (cell) volume fraction; the result has shape c.shape + (6, 6).
    aspect : float > 0 — α = a1/a2 of the spheroids (1: spheres, where this is Hashin's Eqs. 6-7).
    G_m : float > 0 — matrix shear modulus (e.g. kPa); the result is in its unit.
    nu_m : float in (−1, 0.5) — matrix Poisson ratio.
    """
    c = _check_c(c)
    C_m = isotropic_stiffness(G_m, nu_m)
    S = eshelby_spheroid(aspect, nu_m)
    # C_m S⁻¹ = (S C_m⁻¹)⁻¹ is symmetric; symmetrize away the round-off of the product
    Q = C_m @ np.linalg.inv(S)
    Q = 0.5 * (Q + Q.T)
    return C_m + (c / (1.0 - c))[..., None, None] * Q


def mandel_to_voigt(C: np.ndarray) -> np.ndarray:
    """A Mandel stiffness as the Voigt stiffness (σ = C_V (ε11, ε22, ε33, 2ε23, 2ε13, 2ε12)); same order."""
    w = np.array([1.0, 1.0, 1.0, 1 / _R2, 1 / _R2, 1 / _R2])
    return np.asarray(C) * w[:, None] * w[None, :]


def uniaxial_modulus(C: np.ndarray, axis: int) -> float:
    """Young's modulus under uniaxial stress along x_{axis+1}: 1 / (C⁻¹)[axis, axis] (Mandel or Voigt alike)."""
    return 1.0 / np.linalg.inv(np.asarray(C, dtype=np.float64))[..., axis, axis]


def poisson_ratio(C: np.ndarray, axis: int, lateral: int) -> float:
    """−ε_lateral/ε_axis under uniaxial stress along x_{axis+1}: −s[lateral, axis]/s[axis, axis], s = C⁻¹."""
    s = np.linalg.inv(np.asarray(C, dtype=np.float64))
    return -s[..., lateral, axis] / s[..., axis, axis]


def transverse_constants(C: np.ndarray) -> TransverseConstants:
    """Engineering constants of a Mandel stiffness transversely isotropic about x1 (see `TransverseConstants`).

    The FE box comparisons: stretching along x1 with the spheroids along x1 measures E1 and nu12; with the
    spheroids along x3 (stretch across them) it measures E3 = E2, and the lateral contractions nu32 (along the
    other transverse axis) and nu31 (along the spheroids' axis).
    """
    s = np.linalg.inv(np.asarray(C, dtype=np.float64))
    return TransverseConstants(
        E1=float(1.0 / s[0, 0]),
        E3=float(1.0 / s[2, 2]),
        nu12=float(-s[1, 0] / s[0, 0]),
        nu31=float(-s[0, 2] / s[2, 2]),
        nu32=float(-s[1, 2] / s[2, 2]),
        G12=float(1.0 / (2.0 * s[5, 5])),
        G23=float(1.0 / (2.0 * s[3, 3])),
    )


def _g_closed(a: float) -> float:
    D = a * a - 1.0
    if a > 1.0:
        return float(a / D**1.5 * (a * np.sqrt(D) - np.arccosh(a)))
    return float(a / (-D) ** 1.5 * (np.arccos(a) - a * np.sqrt(-D)))


def _check_aspect(aspect) -> float:
    a = float(aspect)
    if not (np.isfinite(a) and a > 0.0):
        raise ValueError(f"aspect must be a finite number > 0, got {aspect}")
    return a


def _check_c(c) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    if np.any(~((c >= 0.0) & (c < 1.0))):
        raise ValueError(f"c must lie in [0, 1), got {c}")
    return c
