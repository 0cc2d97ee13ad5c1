"""The numba kernels of :mod:`flexexu.reference.lagrange.compiled` (imports numba).

Plain loops only: numba's np.dot/np.linalg call BLAS/LAPACK, whose call overhead dwarfs 3×3
products and an 8×8 Cholesky factorisation; no array views inside loops (each costs a
reference count). The argument tables are those of :func:`flexexu.reference.lagrange.compiled.
packed`. ``python -m flexexu.reference.lagrange._jit_kernels OUT NAME`` builds the control
kernel ahead of time as the extension module NAME in the folder OUT (``numba.pycc``): loading
it needs no numba import and no compile in later processes.
"""

from __future__ import annotations

import math
import sys

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)

# column indices of the per-coordinate tables (as in compiled.py)
_CI_SHORT_FRAME = 5
_CF_T_AMP, _CF_W_AMP, _CF_TIP_VALUE, _CF_TIP_SLOPE, _CF_ROTOR, _CF_REST = range(6)


@_jit
def _poses(q, SI, SF, CF, H, n_frames, stiff):
    """Frame origins (F, 3) and rotations (F, 3, 3), as ``ChainKinematics._pose_loop``."""
    O = np.zeros((n_frames, 3))
    R = np.zeros((n_frames, 3, 3))
    R[0, 0, 0] = R[0, 1, 1] = R[0, 2, 2] = 1.0
    b = np.empty((3, 3))
    pos = np.empty(3)
    for s in range(SI.shape[0]):
        par, ch = SI[s, 1], SI[s, 2]
        if SI[s, 0] == 0:  # joint step: Rot_x(α) Rot_z(θ) (revolute) or the constant rotation
            i = SI[s, 3]
            if SI[s, 4] == 1:
                ang = q[i] + SF[s, 0]
                ct, sn = math.cos(ang), math.sin(ang)
                ca, sa = SF[s, 1], SF[s, 2]
                b[0, 0], b[0, 1], b[0, 2] = ct, -sn, 0.0
                b[1, 0], b[1, 1], b[1, 2] = ca * sn, ca * ct, -sa
                b[2, 0], b[2, 1], b[2, 2] = sa * sn, sa * ct, ca
                for a in range(3):
                    pos[a] = SF[s, 3 + a]
            else:
                dq = q[i] + SF[s, 0]
                for a in range(3):
                    for c in range(3):
                        b[a, c] = SF[s, 6 + 3 * a + c]
                    pos[a] = SF[s, 3 + a] + SF[s, 15 + a] * dq
        else:  # tip step: deflection, foreshortening, Rot_z(φz) Rot_y(φy)
            v0, v1, w0, w1 = SI[s, 3], SI[s, 4], SI[s, 5], SI[s, 6]
            dv, phz, dw, phy, short = 0.0, 0.0, 0.0, 0.0, 0.0
            for k in range(v0, v1):
                dv += CF[k, _CF_TIP_VALUE] * q[k]
                phz += CF[k, _CF_TIP_SLOPE] * q[k]
            for k in range(w0, w1):
                dw += CF[k, _CF_TIP_VALUE] * q[k]
                phy -= CF[k, _CF_TIP_SLOPE] * q[k]
            if stiff:
                for k in range(v0, v1):
                    for j in range(v0, v1):
                        short += q[k] * H[k, j] * q[j]
                for k in range(w0, w1):
                    for j in range(w0, w1):
                        short += q[k] * H[k, j] * q[j]
            cz, sz, cy, sy = math.cos(phz), math.sin(phz), math.cos(phy), math.sin(phy)
            b[0, 0], b[0, 1], b[0, 2] = cz * cy, -sz, cz * sy
            b[1, 0], b[1, 1], b[1, 2] = sz * cy, cz, sz * sy
            b[2, 0], b[2, 1], b[2, 2] = -sy, 0.0, cy
            pos[0], pos[1], pos[2] = SF[s, 0] - 0.5 * short, dv, dw
        for a in range(3):
            o = O[par, a]
            for c in range(3):
                o += R[par, a, c] * pos[c]
                R[ch, a, c] = R[par, a, 0] * b[0, c] + R[par, a, 1] * b[1, c] + R[par, a, 2] * b[2, c]
            O[ch, a] = o
    return O, R


@_jit
def _screws(q, qd, O, R, CI, CF, H, anc, stiff):
    """Coordinate screws Tbar, W (N, 3), their rates and the frame angular velocities (F, 3),
    as ``ChainKinematics.screws`` (cross products written out: no array views in loops)."""
    n, nf = q.shape[0], O.shape[0]
    Tb = np.empty((n, 3))
    W = np.empty((n, 3))
    hq = np.zeros(n)
    hqd = np.zeros(n)
    for k in range(n):
        tf, tc, wf, wc, pf = CI[k, 0], CI[k, 1], CI[k, 2], CI[k, 3], CI[k, 4]
        ta, wa = CF[k, _CF_T_AMP], CF[k, _CF_W_AMP]
        w0, w1, w2 = wa * R[wf, 0, wc], wa * R[wf, 1, wc], wa * R[wf, 2, wc]
        ox, oy, oz = O[pf, 0], O[pf, 1], O[pf, 2]
        t0 = ta * R[tf, 0, tc] + (oy * w2 - oz * w1)  # T + P × W
        t1 = ta * R[tf, 1, tc] + (oz * w0 - ox * w2)
        t2 = ta * R[tf, 2, tc] + (ox * w1 - oy * w0)
        sf = CI[k, _CI_SHORT_FRAME]
        if stiff and sf >= 0:  # the foreshortening moves the tip back along x_L
            h, hd = 0.0, 0.0
            for j in range(n):
                h += H[k, j] * q[j]
                hd += H[k, j] * qd[j]
            hq[k], hqd[k] = h, hd
            t0, t1, t2 = t0 - h * R[sf, 0, 0], t1 - h * R[sf, 1, 0], t2 - h * R[sf, 2, 0]
        Tb[k, 0], Tb[k, 1], Tb[k, 2] = t0, t1, t2
        W[k, 0], W[k, 1], W[k, 2] = w0, w1, w2
    omega = np.zeros((nf, 3))
    Od = np.zeros((nf, 3))
    for f in range(nf):
        for k in range(n):
            m = anc[f, k] * qd[k]
            if m != 0.0:
                for a in range(3):
                    omega[f, a] += m * W[k, a]
                    Od[f, a] += m * Tb[k, a]
        o0, o1, o2 = omega[f, 0], omega[f, 1], omega[f, 2]
        Od[f, 0] += o1 * O[f, 2] - o2 * O[f, 1]
        Od[f, 1] += o2 * O[f, 0] - o0 * O[f, 2]
        Od[f, 2] += o0 * O[f, 1] - o1 * O[f, 0]
    Tbd = np.empty((n, 3))
    Wd = np.empty((n, 3))
    for k in range(n):
        tf, tc, wf, wc, pf = CI[k, 0], CI[k, 1], CI[k, 2], CI[k, 3], CI[k, 4]
        ta, wa = CF[k, _CF_T_AMP], CF[k, _CF_W_AMP]
        o0, o1, o2 = omega[wf, 0], omega[wf, 1], omega[wf, 2]
        d0, d1, d2 = R[wf, 0, wc], R[wf, 1, wc], R[wf, 2, wc]
        u0, u1, u2 = wa * (o1 * d2 - o2 * d1), wa * (o2 * d0 - o0 * d2), wa * (o0 * d1 - o1 * d0)
        o0, o1, o2 = omega[tf, 0], omega[tf, 1], omega[tf, 2]
        d0, d1, d2 = R[tf, 0, tc], R[tf, 1, tc], R[tf, 2, tc]
        t0, t1, t2 = ta * (o1 * d2 - o2 * d1), ta * (o2 * d0 - o0 * d2), ta * (o0 * d1 - o1 * d0)
        # Ṫbar = Ṫ + Ṗ × W + P × Ẇ
        v0, v1, v2 = Od[pf, 0], Od[pf, 1], Od[pf, 2]
        w0, w1, w2 = W[k, 0], W[k, 1], W[k, 2]
        t0 += v1 * w2 - v2 * w1
        t1 += v2 * w0 - v0 * w2
        t2 += v0 * w1 - v1 * w0
        v0, v1, v2 = O[pf, 0], O[pf, 1], O[pf, 2]
        t0 += v1 * u2 - v2 * u1
        t1 += v2 * u0 - v0 * u2
        t2 += v0 * u1 - v1 * u0
        sf = CI[k, _CI_SHORT_FRAME]
        if stiff and sf >= 0:  # −(H q̇)_k e_x − (H q)_k ω × e_x
            o0, o1, o2 = omega[sf, 0], omega[sf, 1], omega[sf, 2]
            d0, d1, d2 = R[sf, 0, 0], R[sf, 1, 0], R[sf, 2, 0]
            h, hd = hq[k], hqd[k]
            t0 -= hd * d0 + h * (o1 * d2 - o2 * d1)
            t1 -= hd * d1 + h * (o2 * d0 - o0 * d2)
            t2 -= hd * d2 + h * (o0 * d1 - o1 * d0)
        Tbd[k, 0], Tbd[k, 1], Tbd[k, 2] = t0, t1, t2
        Wd[k, 0], Wd[k, 1], Wd[k, 2] = u0, u1, u2
    return Tb, W, Tbd, Wd, omega


@_jit
def _particle_sums(q, qd, O, R, Tb, W, Tbd, Wd, omega, anc, PI, PC, PF, coef, HC, OI, grav,
                   stiff):
    """M (upper triangle), C q̇ and G summed over the virtual particles (see the module
    docstring; ``ChainModel._particles`` and ``stiffened_rest`` for the Jacobians). Row p of
    ``PC`` lists the PI[p, 3] coordinates that move particle p, ascending (its other columns
    of J are zero): those moving its frame (``anc`` 1) and its own beam's."""
    n, P = q.shape[0], PI.shape[0]
    M = np.zeros((n, n))
    c = np.zeros(n)
    G = np.zeros(n)
    J = np.zeros((n, 3))
    r = np.empty(3)
    n_own = OI.shape[0]
    hq = np.zeros(n_own)
    hqd = np.zeros(n_own)
    qo = np.empty(n_own)  # the own-beam coordinates and rates, gathered once
    qdo = np.empty(n_own)
    for i in range(n_own):
        qo[i], qdo[i] = q[OI[i, 0]], qd[OI[i, 0]]
    for p in range(P):
        f, o0, o1, m = PI[p, 0], PI[p, 1], PI[p, 2], PI[p, 3]
        sig, z0 = PF[p, 0], PF[p, 1]
        r[0], r[1], r[2] = PF[p, 2], PF[p, 3], PF[p, 4]
        for i in range(o0, o1):
            r[OI[i, 2]] += coef[p, i] * qo[i]
        if stiff:
            sh = 0.0
            for i in range(o0, o1):
                h, hd = 0.0, 0.0
                for j in range(o0, o1):
                    h += HC[p, i, j] * qo[j]
                    hd += HC[p, i, j] * qdo[j]
                hq[i], hqd[i] = h, hd
                sh += h * qo[i]
            r[0] -= 0.5 * sh
        x0, x1, x2 = r[0], r[1], r[2]
        p0 = z0 * O[f, 0] + R[f, 0, 0] * x0 + R[f, 0, 1] * x1 + R[f, 0, 2] * x2  # ρ
        p1 = z0 * O[f, 1] + R[f, 1, 0] * x0 + R[f, 1, 1] * x1 + R[f, 1, 2] * x2
        p2 = z0 * O[f, 2] + R[f, 2, 0] * x0 + R[f, 2, 1] * x1 + R[f, 2, 2] * x2
        # J: screw part z0 Tbar_k − ρ × W_k of the coordinates moving the frame (anc = 0 for
        # the own beam's coordinates), then the own beam's deflection and foreshortening
        for t in range(m):
            k = PC[p, t]
            mk = anc[f, k]
            J[k, 0] = mk * (z0 * Tb[k, 0] - (p1 * W[k, 2] - p2 * W[k, 1]))
            J[k, 1] = mk * (z0 * Tb[k, 1] - (p2 * W[k, 0] - p0 * W[k, 2]))
            J[k, 2] = mk * (z0 * Tb[k, 2] - (p0 * W[k, 1] - p1 * W[k, 0]))
        for i in range(o0, o1):
            col, fr, d = OI[i, 0], OI[i, 1], OI[i, 2]
            cp = coef[p, i]
            h = hq[i] if stiff else 0.0
            for a in range(3):
                J[col, a] += cp * R[fr, a, d] - h * R[fr, a, 0]
        v0, v1, v2 = 0.0, 0.0, 0.0  # ṗ = J q̇
        for t in range(m):
            k = PC[p, t]
            v0 += J[k, 0] * qd[k]
            v1 += J[k, 1] * qd[k]
            v2 += J[k, 2] * qd[k]
        # bias acceleration J̇ q̇: own beam ω × (R e_d φ − R e_x Hq) − R e_x Hq̇, then the
        # screw part z0 Ṫbar_k − ρ × Ẇ_k − ṗ × W_k
        a0, a1, a2 = 0.0, 0.0, 0.0
        for i in range(o0, o1):
            col, fr, d = OI[i, 0], OI[i, 1], OI[i, 2]
            u, cp = qd[col], coef[p, i]
            h, hd = (hq[i], hqd[i]) if stiff else (0.0, 0.0)
            e0 = cp * R[fr, 0, d] - h * R[fr, 0, 0]
            e1 = cp * R[fr, 1, d] - h * R[fr, 1, 0]
            e2 = cp * R[fr, 2, d] - h * R[fr, 2, 0]
            w0, w1, w2 = omega[fr, 0], omega[fr, 1], omega[fr, 2]
            a0 += u * (w1 * e2 - w2 * e1 - hd * R[fr, 0, 0])
            a1 += u * (w2 * e0 - w0 * e2 - hd * R[fr, 1, 0])
            a2 += u * (w0 * e1 - w1 * e0 - hd * R[fr, 2, 0])
        for t in range(m):
            k = PC[p, t]
            u = anc[f, k] * qd[k]
            if u != 0.0:
                a0 += u * (z0 * Tbd[k, 0] + Wd[k, 1] * p2 - Wd[k, 2] * p1
                           + W[k, 1] * v2 - W[k, 2] * v1)
                a1 += u * (z0 * Tbd[k, 1] + Wd[k, 2] * p0 - Wd[k, 0] * p2
                           + W[k, 2] * v0 - W[k, 0] * v2)
                a2 += u * (z0 * Tbd[k, 2] + Wd[k, 0] * p1 - Wd[k, 1] * p0
                           + W[k, 0] * v1 - W[k, 1] * v0)
        g0, g1, g2 = sig * z0 * grav[0], sig * z0 * grav[1], sig * z0 * grav[2]
        a0, a1, a2 = sig * a0, sig * a1, sig * a2
        for t in range(m):
            k = PC[p, t]
            j0, j1, j2 = J[k, 0], J[k, 1], J[k, 2]
            c[k] += j0 * a0 + j1 * a1 + j2 * a2
            G[k] -= j0 * g0 + j1 * g1 + j2 * g2
            s0, s1, s2 = sig * j0, sig * j1, sig * j2
            for t2 in range(t, m):
                l = PC[p, t2]
                M[k, l] += s0 * J[l, 0] + s1 * J[l, 1] + s2 * J[l, 2]
    return M, c, G


@_jit
def _forces(q, qd, NN, CF, wei, D12, CR, has_damping):
    """``K (q − rest) + f_κ(q) + D q̇`` (N,), as ``ChainModel.elastic_forces`` plus
    ``damping_forces``; ``f_κ`` is ``ChainModel._curvature_terms``' force."""
    n = q.shape[0]
    K, D = NN[1], NN[2]
    e = np.zeros(n)
    for k in range(n):
        s = 0.0
        for j in range(n):
            s += K[k, j] * (q[j] - CF[j, _CF_REST])
        if has_damping:
            for j in range(n):
                s += D[k, j] * qd[j]
        e[k] = s
    d1, d2 = D12[0], D12[1]
    for i in range(wei.shape[0]):
        c0, c1 = CR[i, 0], CR[i, 1]
        v1, v2 = 0.0, 0.0
        for k in range(c0, c1):
            v1 += d1[i, k] * q[k]
            v2 += d2[i, k] * q[k]
        a = wei[i] * v2 * v1
        for k in range(c0, c1):
            e[k] += a * v1 * d2[i, k] + a * v2 * d1[i, k]
    return e


@_jit
def _evaluate(q, qd, SI, SF, CI, CF, NN, anc, PI, PC, PF, coef, HC, OI, wei, D12, CR, grav, flags):
    """M (N, N) with rotor inertias, C q̇, G and the elastic plus damping forces (N,)."""
    n = q.shape[0]
    stiff = flags[2] == 1
    O, R = _poses(q, SI, SF, CF, NN[0], flags[1], stiff)
    Tb, W, Tbd, Wd, omega = _screws(q, qd, O, R, CI, CF, NN[0], anc, stiff)
    M, c, G = _particle_sums(q, qd, O, R, Tb, W, Tbd, Wd, omega, anc, PI, PC, PF, coef, HC,
                             OI, grav, stiff)
    for k in range(n):
        M[k, k] += CF[k, _CF_ROTOR]
        for l in range(k + 1, n):  # PC rows ascending: the sums sit in the upper triangle
            M[l, k] = M[k, l]
    e = _forces(q, qd, NN, CF, wei, D12, CR, flags[3] == 1)
    return M, c, G, e


@_jit
def _v1(blob, hd, k):
    o = hd[k, 0]
    return blob[o : o + hd[k, 1]]


@_jit
def _v2(blob, hd, k):
    o, d0, d1 = hd[k, 0], hd[k, 1], hd[k, 2]
    return blob[o : o + d0 * d1].reshape((d0, d1))


@_jit
def _v3(blob, hd, k):
    o, d0, d1, d2 = hd[k, 0], hd[k, 1], hd[k, 2], hd[k, 3]
    return blob[o : o + d0 * d1 * d2].reshape((d0, d1, d2))


@_jit
def _tables(fb, ib, hd):
    """The 17 tables of ``compiled._tables_of`` as views of the float and int blobs (row k of
    ``hd``: offset and shape of table k; few kernel arguments cost less to pass)."""
    return (_v2(ib, hd, 0), _v2(fb, hd, 1), _v2(ib, hd, 2), _v2(fb, hd, 3), _v3(fb, hd, 4),
            _v2(fb, hd, 5), _v2(ib, hd, 6), _v2(ib, hd, 7), _v2(fb, hd, 8), _v2(fb, hd, 9),
            _v3(fb, hd, 10), _v2(ib, hd, 11), _v1(fb, hd, 12), _v3(fb, hd, 13), _v2(ib, hd, 14),
            _v1(fb, hd, 15), _v1(ib, hd, 16))


@_jit
def terms_kernel(x, fb, ib, hd):
    """M, C q̇, G and the elastic plus damping forces at ``x = (q, q̇)``."""
    n = x.shape[0] // 2
    SI, SF, CI, CF, NN, anc, PI, PC, PF, coef, HC, OI, wei, D12, CR, grav, flags = _tables(fb, ib,
                                                                                           hd)
    return _evaluate(x[:n], x[n:], SI, SF, CI, CF, NN, anc, PI, PC, PF, coef, HC, OI, wei, D12, CR,
                     grav, flags)


@_jit
def control_kernel(x, ref, kp, kv, fb, ib, hd):
    """``(α (row-major), β, τ, ok)`` in one array, ``τ = α (q̈_d + Kp (q_d − q_r) + Kv (q̇_d −
    q̇_r)) + β``, ok = 1 or 0 if ``Mff`` is not positive definite; ``x = (q, q̇)``,
    ``ref = (q_d, q̇_d, q̈_d)``. (One kernel for both uses: each compiled entry point costs
    seconds in a fresh environment; one result array costs less to return than four.)"""
    SI, SF, CI, CF, NN, anc, PI, PC, PF, coef, HC, OI, wei, D12, CR, grav, flags = _tables(fb, ib,
                                                                                           hd)
    n, nr = x.shape[0] // 2, flags[0]
    q, qd = x[:n], x[n:]
    alpha, beta, ok = _schur(q, qd, SI, SF, CI, CF, NN, anc, PI, PC, PF, coef, HC, OI, wei, D12,
                             CR, grav, flags)
    res = np.empty(nr * nr + 2 * nr + 1)
    tp = np.empty(nr)
    for a in range(nr):
        s = ref[2 * nr + a]
        for b in range(nr):
            s += kp[a, b] * (ref[b] - q[b]) + kv[a, b] * (ref[nr + b] - qd[b])
        tp[a] = s
    for a in range(nr):
        s = beta[a]
        for b in range(nr):
            s += alpha[a, b] * tp[b]
            res[a * nr + b] = alpha[a, b]
        res[nr * nr + a] = beta[a]
        res[nr * nr + nr + a] = s
    res[-1] = 1.0 if ok else 0.0
    return res


@_jit
def _schur(q, qd, SI, SF, CI, CF, NN, anc, PI, PC, PF, coef, HC, OI, wei, D12, CR, grav, flags):
    """α, β and True, or zeros and False if ``Mff`` is not positive definite."""
    n, nr = q.shape[0], flags[0]
    nf = n - nr
    M, c, G, e = _evaluate(q, qd, SI, SF, CI, CF, NN, anc, PI, PC, PF, coef, HC, OI, wei, D12,
                           CR, grav, flags)
    h = np.empty(n)
    for k in range(n):
        h[k] = c[k] + G[k] + e[k]
    alpha = np.zeros((nr, nr))
    beta = np.empty(nr)
    for a in range(nr):
        beta[a] = h[a]
    # Cholesky factor L of Mff
    L = np.zeros((nf, nf))
    for j in range(nf):
        s = M[nr + j, nr + j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return alpha, beta, False
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, nf):
            t = M[nr + i, nr + j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / L[j, j]
    # Y = L⁻¹ [Mrf | hf] by forward substitution
    Y = np.empty((nf, nr + 1))
    for col in range(nr + 1):
        for i in range(nf):
            t = M[nr + i, col] if col < nr else h[nr + i]
            for k in range(i):
                t -= L[i, k] * Y[k, col]
            Y[i, col] = t / L[i, i]
    for a in range(nr):
        for b_ in range(a, nr):
            s = M[a, b_]
            for i in range(nf):
                s -= Y[i, a] * Y[i, b_]
            alpha[a, b_] = s
            alpha[b_, a] = s
        for i in range(nf):
            beta[a] -= Y[i, a] * Y[i, nr]
    return alpha, beta, True


def control_signature():
    """numba signature of :func:`control_kernel` (C-contiguous float64/int64 arrays)."""
    t = numba.types
    f1, f2, i1, i2 = t.float64[::1], t.float64[:, ::1], t.int64[::1], t.int64[:, ::1]
    return f1(f1, f1, f2, f2, f1, i1, i2)


def build_ahead_of_time(out_dir: str, name: str) -> None:
    """Compile :func:`control_kernel` as the extension module ``name`` (function ``control``)
    into ``out_dir`` with ``numba.pycc`` (needs a C compiler; generic CPU target)."""
    if not name.isidentifier():
        raise ValueError(f"name = {name!r} must be a Python identifier (the module's name)")
    from numba.pycc import CC

    cc = CC(name)
    cc.output_dir = out_dir
    cc.verbose = False
    cc.export("control", control_signature())(control_kernel.py_func)
    cc.compile()


if __name__ == "__main__":
    build_ahead_of_time(sys.argv[1], sys.argv[2])
