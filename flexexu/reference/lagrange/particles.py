"""The stiffened model's particle Jacobians in few numpy products (used by
:meth:`flexexu.reference.lagrange.model.ChainModel._particles`).

With geometric stiffening a particle's own beam coordinates enter its Jacobian twice: the
deflection ``R e_d φ_k`` and the foreshortening ``−R e_x (H q)_k``; its rate adds
``ω × (·)`` of both and ``−R e_x (H q̇)_k``. Stacking the particle coefficients as
``L = [coef | −Hq | −Hq̇]`` and the scattered frame vectors as
``A_J = [A(R e_d); A(R e_x)]``, ``A_J̇ = [A(ω × R e_d); A(ω × R e_x); A(R e_x)]`` gives

    J += L[:, :2n] @ A_J,      J̇ += L @ A_J̇

(one product each instead of five; the same sums, equal to round-off).
"""

from __future__ import annotations

import numpy as np

from flexexu.reference.lagrange.kinematics import ScrewSet, _cross

__all__ = ["prepare_stiffened", "stiffened_rest"]


def prepare_stiffened(model, coef: np.ndarray, own_cols) -> None:
    """Index tables and work buffers of :func:`stiffened_rest` on ``model`` (a ChainModel
    whose fast-path tables ``_own_frame``, ``_own_dir``, ``_own_flat`` are set)."""
    n, n_own = model.n, model._n_own
    cols = np.asarray(own_cols)
    model._own_frame2 = np.concatenate([model._own_frame, model._own_frame])
    model._own_dir2 = np.concatenate([model._own_dir, np.zeros(n_own, dtype=int)])
    rows2 = np.repeat(np.arange(2 * n_own), 3)
    comps2 = np.tile(np.arange(3), 2 * n_own)
    model._own_flat2 = rows2 * (3 * n) + comps2 * n + np.repeat(np.concatenate([cols, cols]), 3)
    model._own_flat3 = np.concatenate([model._own_flat2, model._own_flat + 2 * n_own * 3 * n])
    model._A_J = np.zeros((2 * n_own, 3 * n))
    model._A_Jd = np.zeros((3 * n_own, 3 * n))
    model._L3 = np.zeros((coef.shape[0], 3 * n_own))
    model._L3[:, :n_own] = coef


def stiffened_rest(model, sc: ScrewSet, qd, J, Z, A, hq, rho):
    """Finish the particle Jacobians of a stiffened model: (J (P, 3, N), ρ (P, 3), J̇ or None).

    ``J`` holds the screw part, ``Z``/``A`` the work arrays of ``_particles`` (``Z[:, :4]``
    filled), ``hq`` = Hcoef q_own (P, n_own)."""
    n, P, n_own = model.n, model.n_particles, model._n_own
    VV = sc.rotation[model._own_frame2, :, model._own_dir2]  # R e_d, then R e_x
    A_J = model._A_J
    A_J.flat[model._own_flat2] = VV.ravel()
    L3 = model._L3
    np.negative(hq, out=L3[:, n_own : 2 * n_own])
    J += L3[:, : 2 * n_own] @ A_J
    J3 = J.reshape(P, 3, n)
    if qd is None:
        return J3, rho, None
    Jd = model._screw_jdot(sc, J3, qd, Z, A)
    WV = _cross(sc.omega[model._own_frame2], VV)
    model._A_Jd.flat[model._own_flat3] = np.concatenate((WV.ravel(), VV[n_own:].ravel()))
    np.negative(model._hcoef @ qd[model._own_cols], out=L3[:, 2 * n_own :])
    Jd += L3 @ model._A_Jd
    return J3, rho, Jd.reshape(P, 3, n)
