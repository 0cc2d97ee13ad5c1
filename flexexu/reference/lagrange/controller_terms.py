"""Quantities the controllers of Ghosal (2010), Lecture 3 need, from a :class:`ChainModel`.

The controllers are those of the lecture's slides 'Controllability of flexible-link
manipulators', 'Model-based control for trajectory following' (stage I), 'End position
vibration control' (stage II) and 'Robustness of trajectory following controller'. Use these
functions to evaluate their model terms at a state of the Lagrangian model; the controller
objects themselves are in :mod:`flexexu.control.laws`.

Partition (Ghosal 2010, L3): ``M = [[Mrr, Mrfᵀ], [Mrf, Mff]]`` with ``Mrf`` of shape
(n_f, n_r); joint coordinates in rad (revolute) or m (prismatic), torques in N m or N.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass

import numpy as np

from flexexu._checks import require_int_at_least, require_positive
from flexexu.errors import InputError, SolverError
from flexexu.reference.lagrange.model import ChainModel

__all__ = [
    "ClosedLoopFrequencies",
    "CouplingInverses",
    "closed_loop_frequency_matrix",
    "compiled_terms",
    "computed_torque",
    "computed_torque_terms",
    "computed_torque_terms_numpy",
    "coupling_inverses",
    "inaccessible_coordinates",
    "jit_enabled",
    "rigid_jacobian",
    "spd_solve",
    "static_deflection",
]


@dataclass(frozen=True)
class CouplingInverses:
    """Blocks of ``H = M⁻¹`` (Ghosal 2010, L3, 'Controllability of flexible-link manipulators').

    ``Hrr`` (n_r, n_r), ``Hrf`` (n_f, n_r), ``Hff`` (n_f, n_f):

    ``Hrr = (Mrr − Mrfᵀ Mff⁻¹ Mrf)⁻¹``, ``Hrfᵀ = −Hrr Mrfᵀ Mff⁻¹``,
    ``Hff = (Mff − Mrf Mrr⁻¹ Mrfᵀ)⁻¹``; ``q̈f = Hrf τ + …`` shows which flexible
    accelerations the torques reach directly.
    """

    Hrr: np.ndarray
    Hrf: np.ndarray
    Hff: np.ndarray


def _blocks(model: ChainModel, q):
    M = model.mass_matrix(q)
    nr = model.nr
    return M[:nr, :nr], M[nr:, :nr], M[nr:, nr:]


def coupling_inverses(model: ChainModel, q) -> CouplingInverses:
    """``Hrr``, ``Hrf``, ``Hff`` at configuration q (N,)."""
    Mrr, Mrf, Mff = _blocks(model, q)
    Mff_inv_Mrf = np.linalg.solve(Mff, Mrf)
    Hrr = np.linalg.inv(Mrr - Mrf.T @ Mff_inv_Mrf)
    HrfT = -Hrr @ Mff_inv_Mrf.T  # −Hrr Mrfᵀ Mff⁻¹ (Mff symmetric)
    Hff = np.linalg.inv(Mff - Mrf @ np.linalg.solve(Mrr, Mrf.T))
    return CouplingInverses(Hrr=Hrr, Hrf=HrfT.T, Hff=Hff)


def inaccessible_coordinates(model: ChainModel, q, rtol: float = 1e-10) -> np.ndarray:
    """Indices (into q_f) of flexible coordinates whose row of ``Hrf`` vanishes: their
    accelerations are not directly reachable by the joint torques (Ghosal 2010, L3,
    'Controllability of flexible-link manipulators').

    A row counts as zero when its norm is below ``rtol`` times the largest row norm.
    """
    rtol = require_positive("rtol", rtol)
    Hrf = coupling_inverses(model, q).Hrf
    norms = np.linalg.norm(Hrf, axis=1)
    return np.flatnonzero(norms <= rtol * max(norms.max(), 1e-300))


def jit_enabled(jit: bool | None = None) -> bool:
    """Whether the compiled controller terms are wanted: ``jit`` if given, else the
    environment variable ``FLEXEXU_JIT`` (``0``, ``false``, ``no`` or ``off`` ask for the
    numpy path; default on)."""
    if jit is not None:
        if not isinstance(jit, (bool, np.bool_)):
            raise InputError(f"jit = {jit!r} must be True, False or None")
        return bool(jit)
    return os.environ.get("FLEXEXU_JIT", "1").strip().lower() not in ("0", "false", "no", "off")


def compiled_terms(jit: bool | None = None):
    """The module :mod:`flexexu.reference.lagrange.compiled` (numba kernels of M, C q̇, G and
    α, β) with its kernel loaded, if :func:`jit_enabled` and it loads; else None (use the
    numpy path).

    Raises InputError if ``jit=True`` but the kernels are unavailable (numba missing, or no
    writable cache directory); with ``jit=None`` that is a RuntimeWarning and None."""
    if not jit_enabled(jit):
        return None
    try:
        from flexexu.reference.lagrange import compiled

        compiled.kernel_kind()  # loads (or builds once) the kernel now
    except (ImportError, RuntimeError, OSError) as exc:
        if jit:
            raise InputError(f"jit = True needs the compiled kernels ({exc}); pass jit=False") from exc
        warnings.warn(f"compiled controller terms unavailable ({exc}): the numpy path runs "
                      "(slower; FLEXEXU_JIT=0 silences this)", RuntimeWarning,
                      stacklevel=2)
        return None
    return compiled


def computed_torque_terms(model: ChainModel, q, qd, jit: bool | None = None
                          ) -> tuple[np.ndarray, np.ndarray]:
    """α and β of the model-based law ``τ = α τ' + β`` (stage I, Ghosal 2010, L3,
    slide 70/117).

    ``α = Mrr − Mrfᵀ Mff⁻¹ Mrf``, ``β = Cr + Gr − Mrfᵀ Mff⁻¹ (Cf + Gf + K qf)``, with
    K qf including every spring, strain and damping force of the flexible block, and the
    joint springs and dampers added to β's joint part (they are part of the plant).

    Parameters
    ----------
    model : ChainModel
    q, qd : array_like (N,)
        Coordinates and rates.
    jit : bool, optional
        True: the compiled kernels of :mod:`flexexu.reference.lagrange.compiled`; False: the
        numpy path (:func:`computed_torque_terms_numpy`); None (default): compiled unless the
        environment variable ``FLEXEXU_JIT=0``. Both agree to round-off.

    Returns
    -------
    alpha : (n_r, n_r) ndarray
        [kg m² (revolute joints), kg (prismatic)].
    beta : (n_r,) ndarray
        [N m or N].
    """
    q = np.ascontiguousarray(model._check(q), dtype=float)
    qd = np.ascontiguousarray(model._check(qd, "qd"), dtype=float)
    fast = compiled_terms(jit)
    if fast is not None:
        nr = model.nr
        out = fast.alpha_beta(model, q[:nr], qd[:nr], q[nr:], qd[nr:])
        if out is not None:  # None: Mff not positive definite, LU below
            return out
    return computed_torque_terms_numpy(model, q, qd)


def computed_torque_terms_numpy(model: ChainModel, q, qd) -> tuple[np.ndarray, np.ndarray]:
    """:func:`computed_torque_terms` on the numpy path (the reference of the compiled one), in
    one pass: ``h = C q̇ + G + K (q − rest) + D q̇`` (with the exact-curvature force of a
    stiffened model) and one solve with ``Mff`` (Cholesky; LU if it is not positive definite)
    for ``[Mrf | h_f]``; α symmetrised. Arguments as there (q, qd float arrays (N,))."""
    t = model.dynamics(q, qd)
    h = t.c + t.G + model.elastic_forces(q) + model.damping_forces(qd)
    M, nr = t.M, model.nr
    if model.nf == 0:
        return M.copy(), h
    rhs = np.empty((model.nf, nr + 1))
    rhs[:, :nr] = M[nr:, :nr]
    rhs[:, nr] = h[nr:]
    y = M[nr:, :nr].T @ spd_solve(M[nr:, nr:], rhs)
    alpha = M[:nr, :nr] - y[:, :nr]
    return 0.5 * (alpha + alpha.T), h[:nr] - y[:, nr]


_DPOSV = []


def spd_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a⁻¹ b`` for a symmetric positive definite ``a`` (a mass matrix block): LAPACK's
    Cholesky solver dposv, whose call costs a fifth of ``numpy.linalg.solve``'s on 8×8
    blocks; LU (numpy) if ``a`` is not positive definite."""
    if not _DPOSV:
        from scipy.linalg.lapack import dposv  # imported on first use (start-up time)

        _DPOSV.append(dposv)
    _, x, info = _DPOSV[0](a, b)
    return x if info == 0 else np.linalg.solve(a, b)


def computed_torque(model: ChainModel, q, qd, qr_des, qrd_des, qrdd_des, Kp, Kv) -> np.ndarray:
    """Stage-I torque ``τ = α (q̈rd + Kp e + Kv ė) + β``, ``e = qrd − qr`` (Ghosal 2010, L3).

    q, qd are the state (N,) [rad, m; rad/s, m/s]; qr_des, qrd_des, qrdd_des the desired joint
    trajectory (n_r,); returns the joint torques (n_r,) [N m, or N for prismatic joints].

    Kp, Kv: scalars or (n_r,) diagonals or (n_r, n_r) matrices.
    """
    nr = model.nr
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    e = np.asarray(qr_des, dtype=float) - q[:nr]
    ed = np.asarray(qrd_des, dtype=float) - qd[:nr]
    Kp = np.asarray(Kp, dtype=float)
    Kv = np.asarray(Kv, dtype=float)
    kp_e = Kp @ e if Kp.ndim == 2 else Kp * e
    kv_e = Kv @ ed if Kv.ndim == 2 else Kv * ed
    alpha, beta = computed_torque_terms(model, q, qd)
    return alpha @ (np.asarray(qrdd_des, dtype=float) + kp_e + kv_e) + beta


def rigid_jacobian(model: ChainModel, qr) -> np.ndarray:
    """Tool Jacobian of the rigid arm at joint values qr (3, n_r): ∂X/∂q_r at q_f = 0."""
    q = model.coordinates(joints=qr)
    return model.tool_jacobian(q)[:, : model.nr]


def static_deflection(
    model: ChainModel, qr, tol: float = 1e-12, max_iterations: int = 100
) -> np.ndarray:
    """Static deflection ``qfd = −K⁻¹ Gf(qr, qfd)`` at joint values qr (Ghosal 2010, L3,
    'End position vibration control').

    Returns the flexible coordinates qfd (n_f,) in the model's units.

    Gf depends on qf (the deflection turns the outer links), so the fixed point is
    iterated from qf = 0 until the update is below ``tol`` (relative). Raises
    ``RuntimeError`` if it does not converge (gravity too strong for the links).
    """
    max_iterations = require_int_at_least("max_iterations", max_iterations, 1)
    nr = model.nr
    Kff = model.Kff
    if Kff.shape[0] == 0:
        return np.zeros(0)
    qf = np.zeros(model.nf)
    for it in range(max_iterations):
        G = model.gravity_vector(model.coordinates(joints=qr, flex=qf))
        new = -np.linalg.solve(Kff, G[nr:])
        step = np.linalg.norm(new - qf)
        qf = new
        if step <= tol * max(np.linalg.norm(qf), 1e-300):
            return qf
    raise SolverError(
        f"static deflection did not converge in {max_iterations} iterations (last update {step:.3e})"
    )


@dataclass(frozen=True)
class ClosedLoopFrequencies:
    """The closed-loop frequency matrix for an estimated model (Ghosal 2010, L3,
    'Robustness of trajectory following controller'; Inman 1989).

    Attributes
    ----------
    matrix : (n_f, n_f) ``Ω − 𝓜 ΔΩ``
    eigenvalues : (n_f,) its eigenvalues (ω² of the closed-loop flexible motion) [rad²/s²]
    Omega, Omega_est : ``Mff⁻¹K`` of the true and of the estimated model
    coupling : ``𝓜 = Mff⁻¹ Mrf α⁻¹ Mrfᵀ`` (true model)
    stable : bool
        True when every eigenvalue is real-positive (the qf dynamics stays oscillatory).
    """

    matrix: np.ndarray
    eigenvalues: np.ndarray
    Omega: np.ndarray
    Omega_est: np.ndarray
    coupling: np.ndarray
    stable: bool


def closed_loop_frequency_matrix(
    true_model: ChainModel, estimated_model: ChainModel, q
) -> ClosedLoopFrequencies:
    """``Ω − 𝓜 ΔΩ`` at q with ``Ω = (Mff⁻¹K)_true``, ``Ω̂ = (Mff⁻¹K)_est``, ``ΔΩ = Ω̂ − Ω``.

    Derivation (Ghosal 2010, L3, 'Effect of overestimation of natural frequency'; positive
    definiteness of the matrix as the stability condition after Inman, 1989): with exact
    masses and the torque ``τ = α τ' + β̂`` from a model with stiffness K̂,
    ``β̂ − β = −Mrfᵀ ΔΩ qf`` and the flexible coordinates obey ``q̈f = … − (Ω − 𝓜 ΔΩ) qf``,
    ``𝓜 = Mff⁻¹ Mrf α⁻¹ Mrfᵀ`` (true model). Both models must have the same coordinates
    (same discretisation).
    """
    if true_model.n != estimated_model.n or true_model.nr != estimated_model.nr:
        raise InputError(
            f"models have {true_model.n} and {estimated_model.n} coordinates: they must match"
        )
    q = np.asarray(q, dtype=float)
    Mrr, Mrf, Mff = _blocks(true_model, q)
    _, _, Mff_e = _blocks(estimated_model, q)
    Omega = np.linalg.solve(Mff, true_model.Kff)
    Omega_e = np.linalg.solve(Mff_e, estimated_model.Kff)
    alpha = Mrr - Mrf.T @ np.linalg.solve(Mff, Mrf)
    coupling = np.linalg.solve(Mff, Mrf) @ np.linalg.solve(alpha, Mrf.T)
    A = Omega - coupling @ (Omega_e - Omega)
    ev = np.linalg.eigvals(A)
    ev = ev[np.argsort(ev.real)]
    stable = bool(np.all(ev.real > 0.0) and np.all(np.abs(ev.imag) <= 1e-9 * np.abs(ev).max()))
    return ClosedLoopFrequencies(A, ev, Omega, Omega_e, coupling, stable)
