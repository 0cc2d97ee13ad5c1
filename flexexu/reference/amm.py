"""Assumed-modes (AMM) reference solver: clamped Euler–Bernoulli beam carrying a tip body.

Ghosal (2010), Lecture 2 (assumed modes, clamped–mass boundary conditions). A uniform beam (ρA, EI, length l) is clamped at s = 0 and carries at s = l a rigid
body whose mass matrix on the end's (deflection, slope) is ``[[Mp, MDp], [MDp, Jp]]``.
With ``M = Mp/(ρA l)``, ``J = Jp/(ρA l³)``, ``D = MDp/(ρA l²)`` the natural frequencies are
``ωi = βi² √(EI/ρA)/l²`` where βi are the positive roots of

    f(β) = (1 + cosh β cos β) − M β (cosh β sin β − sinh β cos β)
           − J β³ (cosh β sin β + sinh β cos β) + (M J − D²) β⁴ (1 − cosh β cos β)
           − 2 D β² sinh β sin β.

Dimensionless boundary conditions at η = s/l = 1 (shear and moment balance of the tip body,
ψ' = dψ/dη), used to derive f and checked by the tests::

    ψ'''(1) + β⁴ (M ψ(1) + D ψ'(1)) = 0,     ψ''(1) − β⁴ (D ψ(1) + J ψ'(1)) = 0.

Numerical design (why it is done this way)
------------------------------------------
* **Scaling.** f grows like cosh β; everything is evaluated as f/cosh β written with
  ``tanh β`` and ``sech β = 2e^{−β}/(1+e^{−2β})``, so nothing overflows (β up to 1e6 works),
  and with power series for β < 1 where ``1 − cosh β cos β`` and ``cosh β sin β − sinh β cos β``
  would otherwise cancel.
* **Root counting, not only sign changes.** Roots are isolated with the Wittrick–Williams
  count: the number of natural frequencies below β is ``J0(β) + s{K(β)}``, where J0 counts
  the clamped–clamped roots (``cos β cosh β = 1``) below β and ``s{K}`` is the number of
  negative eigenvalues of the 2×2 end dynamic stiffness ``K(β) = k_beam(β) − β⁴ [[M, D], [D, J]]``
  (note ``det K = β⁴ f/(1 − cosh β cos β)``). The count is exact up to rounding, so no root can
  be skipped or duplicated whatever the grid. Intervals holding one root are refined with
  Brent's method (:func:`flexexu.reference.bracket.brent_root`) on the scaled f (≈1e-13 relative).
* **Double roots.** They exist: a tip body with ``[[M, D], [D, J]] = k_beam(β*)/β*⁴`` makes β*
  a double root, and f only touches zero there (no sign change: a sign-change search loses both
  roots). ``k_beam(β)`` is positive semi-definite only for β ≤ β1(clamped–free) and in the
  exponentially thin gaps between the 2m-th clamped–clamped and the (2m+1)-th clamped–free
  roots, and there its off-diagonal entry is negative; hence double roots need **D < 0**
  (payload centre of mass inboard of the beam end). For D ≥ 0 all roots are simple. The
  counting method returns a double root twice (located through the zero of f', ≈1e-13).
* **Mode shapes.** The lecture's form ``cos βη − cosh βη + ν (sin βη − sinh βη)`` cancels two
  terms of size e^{βη}/2 to leave an O(1) result: it loses ~β/ln 10 digits (≈1e-3 absolute
  error at mode 10, garbage beyond mode 14), and the unscaled ν overflows to nan for β > 710.
  The shapes are therefore stored as ``a cos βη + b sin βη + p e^{β(η−1)} + q e^{−βη}``
  (every basis function bounded by 1 on [0, 1]); the clamp gives ``a = −(p e^{−β} + q)``,
  ``b = q − p e^{−β}`` and (p, q) is the null vector of the 2×2 tip-condition matrix taken from
  its larger row. ν = b/a is identical to the lecture's expression (the shear row); that
  expression, once scaled by 1/cosh β, is safe for D ≥ 0 (its denominator exceeds
  cos β + cosh β > 0) but can become 0/0 for D < 0, where the moment row is used instead.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from flexexu.errors import InputError, SolverError
from flexexu.reference.bracket import brent_root
from flexexu._checks import require_finite, require_int_at_least, require_nonnegative
from flexexu.beam import BeamProperties, TipBody
from flexexu.results import ModalResult

__all__ = [
    "ClampedMassModes",
    "amm_modes",
    "clamped_clamped_roots",
    "clamped_mass_roots",
    "frequency_function",
    "frequency_function_partials",
    "root_count_below",
]

_SERIES_LIMIT = 1.0  # below this |β| the trig–hyperbolic products come from power series
_SERIES_TERMS = 7    # x^{4k}/(4k)! with x < 1: k = 7 is below 1e-24


# --------------------------------------------------------------------------------------
# scaled trigonometric–hyperbolic products
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Products:
    """All products appearing in f, divided by cosh β (arrays shaped like β)."""

    chc: np.ndarray   # cosh β cos β
    shs: np.ndarray   # sinh β sin β
    pp: np.ndarray    # cosh β sin β + sinh β cos β
    pm: np.ndarray    # cosh β sin β − sinh β cos β
    om: np.ndarray    # 1 − cosh β cos β
    op: np.ndarray    # 1 + cosh β cos β
    tanh: np.ndarray  # tanh β (to differentiate the scaling)


def _sech(x: np.ndarray) -> np.ndarray:
    e = np.exp(-np.abs(x))
    return 2.0 * e / (1.0 + e * e)


def _products(beta: np.ndarray) -> _Products:
    b = np.asarray(beta, dtype=float)
    c, s, t, se = np.cos(b), np.sin(b), np.tanh(b), _sech(b)
    chc, shs, pp, pm = c, t * s, s + t * c, s - t * c
    om, op = se - c, se + c
    small = np.abs(b) < _SERIES_LIMIT
    if np.any(small):
        x = b[small] if b.ndim else b
        x4 = x**4
        # cos((1+i)x) and sin((1+i)x) series: cosh x cos x = Σ (−4)^k x^{4k}/(4k)!, etc.
        s_chc = np.zeros_like(x)
        s_om = np.zeros_like(x)
        s_shs = np.zeros_like(x)
        s_pp = np.zeros_like(x)
        s_pm = np.zeros_like(x)
        for k in range(_SERIES_TERMS, -1, -1):  # Horner-like, small terms first
            g = (-4.0) ** k
            x4k = x4**k
            s_chc = s_chc + g * x4k / math.factorial(4 * k)
            if k >= 1:
                s_om = s_om - g * x4k / math.factorial(4 * k)
            s_shs = s_shs + 2.0 * g * x4k * x * x / math.factorial(4 * k + 2)
            s_pp = s_pp + 2.0 * g * x4k * x / math.factorial(4 * k + 1)
            s_pm = s_pm + 4.0 * g * x4k * x**3 / math.factorial(4 * k + 3)
        sec = 1.0 / np.cosh(x)
        vals = (s_chc * sec, s_shs * sec, s_pp * sec, s_pm * sec, s_om * sec, (1.0 + s_chc) * sec)
        if b.ndim:
            arrs = [a.copy() for a in (chc, shs, pp, pm, om, op)]
            for a, v in zip(arrs, vals):
                a[small] = v
            chc, shs, pp, pm, om, op = arrs
        else:
            chc, shs, pp, pm, om, op = (np.asarray(v) for v in vals)
    return _Products(chc, shs, pp, pm, om, op, t)


def _terms(beta: np.ndarray, pr: _Products):
    """(P0..P4) and their β-derivatives, all divided by cosh β: f = P0 − M P1 − J P2
    + (MJ − D²) P3 − 2 D P4."""
    b = beta
    P = (pr.op, b * pr.pm, b**3 * pr.pp, b**4 * pr.om, b**2 * pr.shs)
    # d(chc) = −pm, d(shs) = pp, d(pp) = 2 chc, d(pm) = 2 shs, d(om) = pm, d(op) = −pm
    dP = (
        -pr.pm,
        pr.pm + 2.0 * b * pr.shs,
        3.0 * b**2 * pr.pp + 2.0 * b**3 * pr.chc,
        4.0 * b**3 * pr.om + b**4 * pr.pm,
        2.0 * b * pr.shs + b**2 * pr.pp,
    )
    return P, dP


def _combine(P, M: float, J: float, D: float):
    return P[0] - M * P[1] - J * P[2] + (M * J - D * D) * P[3] - 2.0 * D * P[4]


def _out(x: np.ndarray, like) -> np.ndarray:
    return x if np.ndim(like) else x[()]


def _finite_params(M, J, D) -> tuple[float, float, float]:
    return require_finite("M", M), require_finite("J", J), require_finite("D", D)


def frequency_function(beta, M: float = 0.0, J: float = 0.0, D: float = 0.0,
                       scaled: bool = False) -> np.ndarray:
    """Clamped–mass frequency function f(β; M, J, D) of Ghosal (2010), Lecture 2, vectorised over β.

    Parameters
    ----------
    beta : array_like
        Dimensionless frequency parameter(s) β = l (ρA ω²/EI)^{1/4}.
    M, J, D : float
        Dimensionless tip mass Mp/(ρA l), rotary inertia Jp/(ρA l³) and first moment
        MDp/(ρA l²). Any finite values are evaluated (no physical checks here).
    scaled : bool
        If True return f/cosh β (same roots, bounded growth, no overflow). The unscaled value
        overflows to ±inf for β > ~710.

    Returns
    -------
    numpy.ndarray
        f (or f/cosh β), shaped like ``beta`` (a numpy scalar for scalar input).
    """
    M, J, D = _finite_params(M, J, D)
    b = np.asarray(beta, dtype=float)
    P, _ = _terms(b, _products(b))
    g = _combine(P, M, J, D)
    if not scaled:
        with np.errstate(over="ignore"):
            g = g * np.cosh(b)
    return _out(np.asarray(g), beta)


def frequency_function_partials(beta, M: float = 0.0, J: float = 0.0, D: float = 0.0,
                                scaled: bool = False):
    """Analytic partial derivatives of f(β; M, J, D).

    Parameters
    ----------
    beta : array_like
        β value(s).
    M, J, D : float
        Dimensionless tip parameters (see :func:`frequency_function`).
    scaled : bool
        If True, the partials of g = f/cosh β (``dg/dβ = f_β/cosh β − tanh β · g``). At a root
        both versions give the same ratios f_M/f_β etc.

    Returns
    -------
    tuple of numpy.ndarray
        ``(df_dbeta, df_dM, df_dJ, df_dD)``, each shaped like ``beta``.
    """
    M, J, D = _finite_params(M, J, D)
    b = np.asarray(beta, dtype=float)
    pr = _products(b)
    P, dP = _terms(b, pr)
    g = _combine(P, M, J, D)
    g_b = _combine(dP, M, J, D)
    g_M = -P[1] + J * P[3]
    g_J = -P[2] + M * P[3]
    g_D = -2.0 * D * P[3] - 2.0 * P[4]
    if scaled:
        g_b = g_b - pr.tanh * g
        out = (g_b, g_M, g_J, g_D)
    else:
        with np.errstate(over="ignore"):
            ch = np.cosh(b)
            out = tuple(x * ch for x in (g_b, g_M, g_J, g_D))
    return tuple(_out(np.asarray(x), beta) for x in out)


# --------------------------------------------------------------------------------------
# root counting (Wittrick–Williams) and root finding
# --------------------------------------------------------------------------------------
def _validate_tip(M, J, D) -> tuple[float, float, float]:
    M = require_nonnegative("M", M)
    J = require_nonnegative("J", J)
    D = require_finite("D", D)
    if D * D > M * J * (1.0 + 1e-12):
        raise InputError(
            f"D = {D!r}: the dimensionless tip mass matrix [[M, D], [D, J]] = [[{M}, {D}], "
            f"[{D}, {J}]] is not positive semi-definite (need D² <= M·J)"
        )
    return M, J, D


def root_count_below(beta, M: float = 0.0, J: float = 0.0, D: float = 0.0) -> np.ndarray:
    """Number of roots of f (natural frequencies) strictly below β — Wittrick–Williams count.

    ``N(β) = J0(β) + s{K(β)}``: J0 = clamped–clamped roots below β, s = negative eigenvalues
    of the end dynamic stiffness ``K = k_beam(β) − β⁴ [[M, D], [D, J]]`` (dimensionless,
    rotation scaled by l). Exact up to rounding within ~1e-15 relative of a root.

    Parameters
    ----------
    beta : array_like
        β >= 0.
    M, J, D : float
        Dimensionless tip parameters; must form a positive semi-definite tip (ValueError).

    Returns
    -------
    numpy.ndarray of int
        Counts shaped like ``beta``.
    """
    M, J, D = _validate_tip(M, J, D)
    b = np.atleast_1d(np.asarray(beta, dtype=float))
    if np.any(b < 0) or not np.all(np.isfinite(b)):
        raise InputError("beta must be finite and >= 0")
    pr = _products(b)
    P, _ = _terms(b, pr)
    g = _combine(P, M, J, D)
    om = pr.om
    k = np.floor(b / math.pi).astype(np.int64)
    sign_k = np.where(k % 2 == 0, 1.0, -1.0)
    j0 = np.where(k == 0, 0, k - 1 + (np.sign(om) == sign_k))
    # om·K entries (scaled by 1/cosh): trace(K) = (K̃11 + K̃22)/om; det(K) ∝ g·om
    tr_t = b**3 * pr.pp - b**4 * M * om + b * pr.pm - b**4 * J * om
    with np.errstate(divide="ignore", invalid="ignore"):
        trace = tr_t / om
    det_sign = g * om
    s = np.where(det_sign < 0, 1, np.where(trace > 0, 0, 2))
    n = np.where(b == 0, 0, j0 + s).astype(np.int64)
    return n.reshape(np.shape(beta)) if np.ndim(beta) else n[0]


def clamped_clamped_roots(count: int) -> np.ndarray:
    """First ``count`` positive roots of cos β cosh β = 1 (clamped–clamped beam), one in
    each interval [kπ, (k+1)π], k >= 1 (4.730041, 7.853205, ...)."""
    count = require_int_at_least("count", count, 1)
    h = lambda x: float(_sech(np.asarray(x)) - math.cos(x))
    return np.array([brent_root(h, k * math.pi, (k + 1) * math.pi, xtol=1e-15, rtol=1e-15)
                     for k in range(1, count + 1)])


def _scaled_f_scalar(M, J, D):
    def f(x: float) -> float:
        return float(frequency_function(x, M, J, D, scaled=True))
    return f


def _scaled_fb_scalar(M, J, D):
    def fb(x: float) -> float:
        return float(frequency_function_partials(x, M, J, D, scaled=True)[0])
    return fb


def clamped_mass_roots(count: int, M: float = 0.0, J: float = 0.0, D: float = 0.0,
                       xtol: float = 1e-14, grid_per_pi: int = 8) -> np.ndarray:
    """First ``count`` positive roots β1 <= β2 <= ... of the clamped–mass frequency equation.

    Every root is isolated by the Wittrick–Williams count (:func:`root_count_below`) on a grid
    of ``grid_per_pi`` points per π, refined by bisection of the count where an interval holds
    more than one root, then solved by Brent's method on f/cosh β. A double root (possible only
    for D < 0, see the module notes) is returned twice, located at the zero of f' (two roots
    closer than ~1e-7 relative, which rounding of f cannot separate, are treated the same).

    Parameters
    ----------
    count : int
        Number of roots, >= 1.
    M, J : float
        Dimensionless tip mass and rotary inertia (>= 0).
    D : float
        Dimensionless first moment, any sign with D² <= M J.
    xtol : float
        Absolute tolerance of Brent's method (the relative tolerance is 4 eps).
    grid_per_pi : int
        Initial grid density (affects speed only, never the result).

    Returns
    -------
    numpy.ndarray
        Roots, non-decreasing, shape (count,).

    Raises
    ------
    ValueError
        count < 1, M or J negative or not finite, or D² > M J (names the parameter).
    """
    count = require_int_at_least("count", count, 1)
    M, J, D = _validate_tip(M, J, D)
    grid_per_pi = require_int_at_least("grid_per_pi", grid_per_pi, 1)
    f = _scaled_f_scalar(M, J, D)
    fb = _scaled_fb_scalar(M, J, D)
    nb = lambda x: int(root_count_below(x, M, J, D))

    # Rayleigh: an added (PSD) tip mass lowers every frequency, so β_count <= the clamped-free
    # root, which is below (count − 1/2)π + 0.31.
    hi = (count - 0.5) * math.pi + 0.5
    for _ in range(64):  # never needed in exact arithmetic; a guard against a broken count
        if nb(hi) >= count:
            break
        hi += math.pi
    else:  # pragma: no cover
        raise SolverError(f"root count below β = {hi} stays below {count} (M={M}, J={J}, D={D})")
    n = max(16, int(grid_per_pi * hi / math.pi) + 2)
    grid = np.linspace(0.0, hi, n)
    counts = np.asarray(root_count_below(grid, M, J, D))

    roots: list[float] = []

    def solve(a: float, b: float, na: int, nbv: int) -> None:
        m = nbv - na
        if m <= 0 or len(roots) >= count:
            return
        width = b - a
        if m == 1:
            fa, fbv = f(a), f(b)
            if fa == 0.0:
                roots.append(a)
                return
            if fbv == 0.0:
                roots.append(b)
                return
            if fa * fbv < 0.0:
                roots.append(brent_root(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps,
                                    maxiter=500))
                return
        if width <= 1e-9 * max(b, 1.0):
            # cluster of m roots narrower than f's rounding resolution near a multiple root:
            # a double root is a simple zero of f'
            w = 1e-6 * max(b, 1.0)
            lo, up = max(a - w, 0.0), b + w
            x = 0.5 * (a + b)
            if fb(lo) * fb(up) < 0.0:
                x = brent_root(fb, lo, up, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=500)
            roots.extend([x] * m)
            return
        mid = 0.5 * (a + b)
        nm = nb(mid)
        solve(a, mid, na, nm)
        solve(mid, b, nm, nbv)

    for i in range(n - 1):
        if len(roots) >= count:
            break
        solve(float(grid[i]), float(grid[i + 1]), int(counts[i]), int(counts[i + 1]))
    if len(roots) < count:  # pragma: no cover - would mean the count is inconsistent
        raise SolverError(f"found {len(roots)} of {count} roots for M={M}, J={J}, D={D}")
    return _merge_double_roots(np.array(sorted(roots[:count])), M, J, D, xtol)


def _merge_double_roots(r: np.ndarray, M: float, J: float, D: float, xtol: float) -> np.ndarray:
    """Replace a pair of roots closer than f's rounding can separate by the zero of f'.

    Near a double root β*, f ≈ C (β − β*)² is known only to rounding ε·S (S: size of its
    terms), so a bracketing solver places the two roots anywhere within ≈ √(ε S / C) ≈ 1e-9 of β*. The
    zero of f' is a simple root and well conditioned; if |f| there is at rounding level the
    pair is numerically a double root and both copies are set to it (multiplicity is at most
    two: K(β) is 2×2).
    """
    f = _scaled_f_scalar(M, J, D)
    fb = _scaled_fb_scalar(M, J, D)
    eps = np.finfo(float).eps
    for i in range(len(r) - 1):
        gap = r[i + 1] - r[i]
        if gap >= 1e-7 * max(r[i], 1.0):
            continue
        w = 4.0 * max(gap, 1e-9 * max(r[i], 1.0))
        lo, up = max(r[i] - w, 0.0), r[i + 1] + w
        if fb(lo) * fb(up) >= 0.0:
            continue
        x = brent_root(fb, lo, up, xtol=xtol, rtol=4 * eps, maxiter=500)
        b = np.asarray(x)
        P, _ = _terms(b, _products(b))
        if abs(f(x)) <= 8 * eps * float(_relative_scale(P, M, J, D)):
            r[i] = r[i + 1] = x
    return r


# --------------------------------------------------------------------------------------
# mode shapes
# --------------------------------------------------------------------------------------
def _shape_coefficients(beta: np.ndarray, M: float, J: float, D: float):
    """(a, b, p, q) of ψ = a cos βη + b sin βη + p e^{β(η−1)} + q e^{−βη}, sign of the published form (a > 0)."""
    b_ = beta
    e = np.exp(-b_)
    c, s = np.cos(b_), np.sin(b_)
    # tip values per unit p and per unit q, after eliminating a, b with the clamp
    v0 = (1 - e * c - e * s, -c + s + e)       # ψ(1)
    v1 = (1 + e * s - e * c, s + c - e)        # ψ'(1)/β
    v2 = (1 + e * c + e * s, c - s + e)        # ψ''(1)/β²
    v3 = (1 - e * s + e * c, -s - c - e)       # ψ'''(1)/β³
    bM, bD2, bJ3 = M * b_, D * b_**2, J * b_**3
    shear = [v3[i] + bM * v0[i] + bD2 * v1[i] for i in range(2)]
    moment = [v2[i] - bJ3 * v1[i] - bD2 * v0[i] for i in range(2)]
    use_shear = np.hypot(*shear) >= np.hypot(*moment)
    p = np.where(use_shear, shear[1], moment[1])
    q = -np.where(use_shear, shear[0], moment[0])
    a = -(p * e + q)
    bb = q - p * e
    sgn = np.where(a > 0, 1.0, np.where(a < 0, -1.0, np.sign(bb)))
    scale = sgn / np.hypot(np.hypot(a, bb), np.hypot(p, q))
    return a * scale, bb * scale, p * scale, q * scale


@functools.lru_cache(maxsize=32)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)  # as accurate as scipy's roots_legendre
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def _gauss_count(beta_max: float) -> int:
    # ψiψj oscillates with up to 2β_max/(2π) periods plus an e^{β(η−1)} boundary layer;
    # Gauss–Legendre with n points integrates degree 2n−1 exactly. n = 1.2 β + 40 gives
    # orthogonality to ~1e-14 for β up to a few hundred (tested).
    return int(40 + 1.2 * beta_max)


class ClampedMassModes:
    """Exact modes of a clamped beam with a tip body (Ghosal 2010, Lecture 2), mass-normalised.

    Parameters
    ----------
    beam : BeamProperties
        The beam (length l [m], ρA [kg/m], EI [N m²]).
    tip : TipBody or None
        Body at s = l (None: free end).
    count : int
        Number of modes, >= 1.

    Attributes
    ----------
    beta : numpy.ndarray
        Roots βi, shape (count,).
    nu : numpy.ndarray
        νi of the published form (ψi = C2 [cos βη − cosh βη + νi (sin βη − sinh βη)]).
    omega_rad_s : numpy.ndarray
        ωi = βi² √(EI/ρA)/l² [rad/s].
    M, J, D : float
        Dimensionless tip parameters.
    norm : numpy.ndarray
        Factors ci [1/√kg] with φi(s) = ci ψi(s/l), ψi in the published form (C2 = 1).

    Notes
    -----
    φi is mass-normalised: ∫0^l ρA φi φj ds + [φi(l), φi'(l)] Mtip [φj(l), φj'(l)]ᵀ = δij, and
    ∫0^l EI φi'' φj'' ds = ωi² δij. Sign: that of the published form with C2 > 0 (so φi''(0) < 0).
    """

    def __init__(self, beam: BeamProperties, tip: TipBody | None, count: int) -> None:
        if not isinstance(beam, BeamProperties):
            raise TypeError(f"beam = {beam!r} must be a BeamProperties")
        tip = TipBody() if tip is None else tip
        if not isinstance(tip, TipBody):
            raise TypeError(f"tip = {tip!r} must be a TipBody or None")
        self.count = require_int_at_least("count", count, 1)
        self.beam, self.tip = beam, tip
        M, J, D = tip.dimensionless(beam)
        if D * D > M * J:  # TipBody allows a 1e-12 relative excess; clip it away
            D = math.copysign(math.sqrt(M * J), D)
        self.M, self.J, self.D = M, J, D
        self.beta = clamped_mass_roots(self.count, M, J, D)
        self.omega_rad_s = beam.omega_from_beta(self.beta)
        self._a, self._b, self._p, self._q = _shape_coefficients(self.beta, M, J, D)
        with np.errstate(divide="ignore"):
            self.nu = self._b / self._a
        # normalise (dimensionless): m̃ = ∫ψ² + [ψ, ψ'] T [ψ, ψ']ᵀ
        x, w = self._gauss(None)
        y = self._eval(x, 0)
        t0, t1 = self._eval(np.array([1.0]), 0)[0], self._eval(np.array([1.0]), 1)[0]
        mt = w @ (y * y) + M * t0**2 + 2 * D * t0 * t1 + J * t1**2
        self._unit = 1.0 / np.sqrt(mt)            # coefficients → dimensionless mass-normalised
        self._a, self._b, self._p, self._q = (v * self._unit for v in
                                              (self._a, self._b, self._p, self._q))
        self._phys = 1.0 / math.sqrt(beam.rhoA * beam.length)
        self.norm = self._phys * self._a          # the published ψ has a = 1
        self.n_quad = len(x)

    # ---- evaluation -------------------------------------------------------------
    def _gauss(self, n: int | None):
        n = _gauss_count(float(self.beta[-1])) if n is None else require_int_at_least(
            "n_quad", n, 2)
        x, w = _gauss_legendre(n)
        return 0.5 * (x + 1.0), 0.5 * w

    def _eval(self, eta: np.ndarray, k: int) -> np.ndarray:
        """Dimensionless mass-normalised ψ^(k)(η) (before __init__ finishes: unnormalised)."""
        bt = self.beta
        X = np.multiply.outer(eta, bt)
        cx, sx = np.cos(X), np.sin(X)
        ep = np.exp(X - bt)           # e^{β(η−1)} <= 1
        em = np.exp(-X)               # e^{−βη} <= 1
        a, b = self._a, self._b
        ca, cb = ((a, b), (b, -a), (-a, -b), (-b, a))[k]
        return (bt**k) * (ca * cx + cb * sx + self._p * ep + ((-1.0) ** k) * self._q * em)

    @staticmethod
    def _check_derivative(derivative: int) -> int:
        if isinstance(derivative, bool) or derivative not in (0, 1, 2, 3):
            raise InputError(f"derivative = {derivative!r} must be 0, 1, 2 or 3")
        return int(derivative)

    def psi(self, eta, derivative: int = 0) -> np.ndarray:
        """Shapes in the published form ψi(η) = cos βη − cosh βη + νi (sin βη − sinh βη) and d^k/dη^k.

        Parameters
        ----------
        eta : array_like
            η = s/l in [0, 1].
        derivative : int
            k = 0..3.

        Returns
        -------
        numpy.ndarray
            Shape (len(eta), count) (1-D input; scalar input gives (count,)).

        Notes
        -----
        The published form normalises the cos βη coefficient to 1; for D < 0 a mode can have that
        coefficient ≈ 0 (νi → ∞) and this form then blows up. :meth:`phi` is unaffected.
        """
        k = self._check_derivative(derivative)
        e = np.asarray(eta, dtype=float)
        if np.any((e < -1e-12) | (e > 1 + 1e-12)) or not np.all(np.isfinite(e)):
            raise InputError("eta must lie in [0, 1]")
        with np.errstate(divide="ignore", invalid="ignore"):
            return self._eval(e, k) / self._a

    def phi(self, s, derivative: int = 0) -> np.ndarray:
        """Mass-normalised physical shapes φi(s) [1/√kg] and d^k/ds^k [1/(√kg m^k)].

        Parameters
        ----------
        s : array_like
            Positions along the beam [m], 0 <= s <= l.
        derivative : int
            k = 0..3.

        Returns
        -------
        numpy.ndarray
            Shape (len(s), count) (scalar s gives (count,)).
        """
        k = self._check_derivative(derivative)
        l = self.beam.length
        x = np.asarray(s, dtype=float)
        if np.any((x < -1e-12 * l) | (x > l * (1 + 1e-12))) or not np.all(np.isfinite(x)):
            raise InputError(f"s must lie in [0, l = {l}] m")
        return self._eval(np.clip(x / l, 0.0, 1.0), k) * (self._phys / l**k)

    # ---- integrals ----------------------------------------------------------------
    def quadrature(self, n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Gauss–Legendre nodes s [m] and weights [m] on [0, l] (default n = 40 + 1.2 β_max)."""
        x, w = self._gauss(n)
        return x * self.beam.length, w * self.beam.length

    def mass_matrix(self, include_tip: bool = True, n: int | None = None) -> np.ndarray:
        """∫0^l ρA φi φj ds (+ tip body terms) [dimensionless]; the identity with the tip."""
        s, w = self.quadrature(n)
        y = self.phi(s)
        m = self.beam.rhoA * (y.T * w) @ y
        if include_tip:
            l = self.beam.length
            t = np.vstack([self.phi(np.array([l]))[0], self.phi(np.array([l]), 1)[0]])
            m = m + t.T @ self.tip.mass_matrix @ t
        return m

    def stiffness_matrix(self, n: int | None = None) -> np.ndarray:
        """∫0^l EI φi'' φj'' ds [1/s²]; equals diag(ωi²)."""
        s, w = self.quadrature(n)
        y = self.phi(s, 2)
        return self.beam.EI * (y.T * w) @ y

    def tip_values(self) -> tuple[np.ndarray, np.ndarray]:
        """(φi(l) [1/√kg], φi'(l) [1/(√kg m)])."""
        l = np.array([self.beam.length])
        return self.phi(l)[0], self.phi(l, 1)[0]


def amm_modes(beam: BeamProperties, tip: TipBody | None = None, count: int = 4,
              n_points: int = 101) -> ModalResult:
    """Exact (assumed-modes) bending modes of a clamped link with a tip body.

    Parameters
    ----------
    beam : BeamProperties
        The link.
    tip : TipBody or None
        Tip body (None: free end).
    count : int
        Number of modes, >= 1.
    n_points : int
        Sample points (equally spaced on [0, l]) for ``mode_shapes``.

    Returns
    -------
    ModalResult
        method "amm", ω [rad/s], β, mass-normalised shapes (n_points, count) [1/√kg] at
        ``shape_positions`` [m]; info holds M, J, D and ν.
    """
    modes = ClampedMassModes(beam, tip, count)
    n_points = require_int_at_least("n_points", n_points, 2)
    s = np.linspace(0.0, beam.length, n_points)
    return ModalResult(
        method="amm",
        omega_rad_s=modes.omega_rad_s,
        beta=modes.beta,
        mode_shapes=modes.phi(s),
        shape_positions=s,
        info={"M": modes.M, "J": modes.J, "D": modes.D,
              "nu": [float(v) for v in modes.nu],
              "mode_normalisation": "mass (1/sqrt(kg)), including the tip body"},
    )


# --------------------------------------------------------------------------------------
# time-varying tip: dβ/dt
# --------------------------------------------------------------------------------------


def _relative_scale(P, M, J, D):
    return (np.abs(P[0]) + abs(M) * np.abs(P[1]) + abs(J) * np.abs(P[2])
            + abs(M * J - D * D) * np.abs(P[3]) + 2 * abs(D) * np.abs(P[4]))
