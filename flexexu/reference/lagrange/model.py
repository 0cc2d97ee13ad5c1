"""Lagrangian dynamics of a chain of rigid and flexible links.

The equations of motion are those of Ghosal (2010), Lecture 3, 'Equations of motion of
multi-link flexible manipulators' (Lagrange's equations from the kinetic energy of joints,
links and payload and the strain and gravity potential energy), evaluated as below.

How the energies become small matrix products
---------------------------------------------
Every body is fixed in one frame F of the chain (hubs, rigid links and beams in their link
frame ``L_j``, payloads in the deformed tip frame ``T_j``). In F, a material point has the
local position ``r = x + Σ_k φ_k(s) q_k e_{d(k)}`` (x its undeformed position, e_{d(k)} the
bending direction of coordinate k) and its world velocity is ``ṗ = J_p q̇`` with

    J_p = J_O − [R r]× J_ω + R S,     S = ∂r/∂q_f  (columns φ_k e_{d(k)}).

``J_p`` is linear and homogeneous in ``z = (1, x, y, z, φ_1, …, φ_n)``, so every energy
integral ``∫ (linear in z)ᵀ (linear in z) dm`` depends on the mass distribution of F only
through its moment matrix ``Z = ∫ z zᵀ dm``. ``Z`` is computed once (Gauss quadrature of
the tabulated shapes for beams, closed form for rigid bodies) and factored as
``Z = Σ_i σ_i z_i z_iᵀ`` (eigen-decomposition, σ_i = ±1). The few *virtual particles* z_i
then give the exact

    M = Σ σ J_pᵀ J_p,    C = Σ σ J_pᵀ J̇_p,    G = −Σ σ z_0 J_pᵀ g,

i.e. the particle form of Lagrange's equations, for which ``Ṁ − 2C = Σ σ (J̇_pᵀJ_p −
J_pᵀJ̇_p)`` is skew-symmetric by construction. No quadrature runs at evaluation time.

Geometric stiffening (``build_model(..., stiffening=True)``, the default): the link axis is
inextensible to second order, so bending pulls every axis point back along the link by the
quadratic foreshortening ``u(s) = −½ qᵀ H(s) q``, ``H(s) = ∫_0^s φ'φ'ᵀ dσ`` (Kane, Ryan &
Banerjee 1987; Sharf 1996). The moment vector z then also holds the entries of H(s), so the
particle form stays exact: the centrifugal, inertial and gravity axial loads act on the bending
coordinates through C q̇ and G — their tangent is the geometric stiffness
``∫ P(s) φ'φ'ᵀ ds`` of the axial force ``P(s)`` (for a link spinning at Ω about its root
``P(s) = ∫_s^ℓ ρA Ω² ξ dξ``; Wallrapp & Schwertassek 1991) — and energy is conserved
exactly. To the same order the strain energy takes the exact curvature of the inextensible
axis, ``κ² = v''²/(1 − v'²) ≈ v''² (1 + v'²)`` per bending direction: the elastic forces
get the cubic term of ``½ ∫ EI v''² v'² ds`` (without it the inertial cubic terms of the
foreshortening stand alone and Kane's spin-up peak comes out 0.7 % too large).
``stiffening=False`` gives the linear model (neither term), which diverges once a link spins
faster than its first bending frequency.

Stiffness: ``K_ff = ∫ EI φ''φ''ᵀ ds`` per direction; joint springs ``½ k (q_j − rest)²``;
damping: joint viscous dampers and ``β K`` per link.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexexu.errors import InputError
from flexexu.beam import TipBody
from flexexu.reference.lagrange.kinematics import ChainKinematics, ScrewSet, _cross, rot_x, rot_z
from flexexu.reference.lagrange.parameters import ChainSpec, FlexibleLink
from flexexu.reference.lagrange.particles import prepare_stiffened, stiffened_rest
from flexexu.reference.lagrange.shapes import amm_basis, fem_basis

__all__ = ["ChainModel", "DynamicsTerms", "build_model", "outboard_moments"]


@dataclass(frozen=True)
class DynamicsTerms:
    """M, C, G, K of a chain at one state, partitioned as in Ghosal (2010), Lecture 3.

    Attributes
    ----------
    M : (N, N) mass matrix
    C : (N, N) Coriolis/centripetal matrix (``Ṁ − 2C`` skew) or None
    c : (N,) Coriolis/centripetal vector ``C q̇`` or None
    G : (N,) gravity vector ``∂V_g/∂q``
    K : (N, N) stiffness (joint springs on the joint block, ``K_ff`` on the flexible block)
    nr : int
        Number of joint coordinates.
    """

    M: np.ndarray
    C: np.ndarray | None
    c: np.ndarray | None
    G: np.ndarray
    K: np.ndarray
    nr: int

    @property
    def Mrr(self) -> np.ndarray:
        return self.M[: self.nr, : self.nr]

    @property
    def Mrf(self) -> np.ndarray:
        """Coupling block (n_f × n_r), oriented as in Ghosal (2010), L3.

        ``M = [[Mrr, Mrfᵀ], [Mrf, Mff]]``.
        """
        return self.M[self.nr :, : self.nr]

    @property
    def Mff(self) -> np.ndarray:
        return self.M[self.nr :, self.nr :]

    @property
    def Kff(self) -> np.ndarray:
        return self.K[self.nr :, self.nr :]

    @property
    def Cr(self) -> np.ndarray:
        return self.c[: self.nr]

    @property
    def Cf(self) -> np.ndarray:
        return self.c[self.nr :]

    @property
    def Gr(self) -> np.ndarray:
        return self.G[: self.nr]

    @property
    def Gf(self) -> np.ndarray:
        return self.G[self.nr :]


@dataclass(frozen=True)
class _ParticleGroup:
    frame: int
    rows: slice  # rows of the global particle arrays
    flex: slice | None  # coordinates carried by this frame's beam
    dirs: np.ndarray | None  # bending direction (1 = y, 2 = z) of each of those coordinates
    coeff: np.ndarray | None  # (P, n_flex) particle coordinates z_{4+k}
    nv: int = 0  # the first nv coordinates bend along y, the rest along z
    pairs: np.ndarray | None = None  # (m, 2) local coordinate pairs (a <= b) of the H entries
    hcoef: np.ndarray | None = None  # (P, m) particle coordinates of those H entries


def _rigid_pose(spec: ChainSpec, joints: np.ndarray) -> list[np.ndarray]:
    """Undeformed 4×4 poses (base frame) of L_j and T_j at the given joint values."""
    T = np.eye(4)
    out = []
    prev_length = 0.0
    for jnt, lnk, qj in zip(spec.joints, spec.links, joints):
        A = np.eye(4)
        A[:3, 3] = [jnt.a - prev_length, 0.0, 0.0]
        B = np.eye(4)
        B[:3, :3] = rot_x(jnt.alpha)
        D = np.eye(4)
        theta, d = (jnt.theta + qj, jnt.d) if jnt.kind == "revolute" else (jnt.theta, jnt.d + qj)
        D[:3, :3] = rot_z(theta)
        D[2, 3] = d
        L = T @ A @ B @ D
        Tip = L.copy()
        if isinstance(lnk, FlexibleLink):
            Tip[:3, 3] += L[:3, 0] * lnk.length
            prev_length = lnk.length
        else:
            prev_length = 0.0
        out.append((L, Tip))
        T = Tip
    return out


def _transform_moments(Z4: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Moment matrix of a distribution given in a frame with ``pose`` (4×4) relative to a
    reference frame, expressed in the reference frame (rigid part (1, x, y, z) only)."""
    A = np.zeros((4, 4))
    A[0, 0] = 1.0
    A[1:, 0] = pose[:3, 3]
    A[1:, 1:] = pose[:3, :3]
    return A @ Z4 @ A.T


def _beam_rigid_moments(link: FlexibleLink) -> np.ndarray:
    b = link.beam
    Z = np.zeros((4, 4))
    Z[0, 0] = b.rhoA * b.length
    Z[0, 1] = Z[1, 0] = b.rhoA * b.length**2 / 2.0
    Z[1, 1] = b.rhoA * b.length**3 / 3.0
    return Z


def outboard_moments(spec: ChainSpec, link: int, joints=None) -> np.ndarray:
    """Rigid moment matrix (4×4, z = (1, x, y, z)) of everything outboard of link ``link``'s
    tip — its tip body, the following hubs, links and payloads — expressed in its tip frame,
    at the given joint values (default ``spec.nominal_joints`` or zeros) and zero deflection."""
    nj = spec.n_joints
    if joints is None:
        joints = spec.nominal_joints if spec.nominal_joints is not None else np.zeros(nj)
    poses = _rigid_pose(spec, np.asarray(joints, dtype=float))
    ref_inv = np.linalg.inv(poses[link][1])
    Z = np.zeros((4, 4))
    lnk = spec.links[link]
    if isinstance(lnk, FlexibleLink):
        Z += lnk.tip.moments()
    for k in range(link + 1, nj):
        L, Tip = poses[k]
        rel_L = ref_inv @ L
        Zl = spec.joints[k].hub.body().moments()
        lk = spec.links[k]
        if isinstance(lk, FlexibleLink):
            Zl = Zl + _beam_rigid_moments(lk)
            Z += _transform_moments(lk.tip.moments(), ref_inv @ Tip)
        else:
            Zl = Zl + lk.body.moments()
        Z += _transform_moments(Zl, rel_L)
    return Z


def _tip_bodies(Z: np.ndarray) -> tuple[TipBody, TipBody]:
    """Tip bodies for the v (bending about z) and w (bending about y) directions."""
    m, hx = Z[0, 0], Z[0, 1]
    ixx, iyy, izz = Z[1, 1], Z[2, 2], Z[3, 3]
    jv = max(ixx + iyy, 0.0)
    jw = max(ixx + izz, 0.0)
    # Round-off can push hx² a hair above m·J for a point mass on the axis.
    def clip(h, j):
        lim = np.sqrt(max(m * j, 0.0))
        return float(np.clip(h, -lim, lim))

    return (
        TipBody(mass=float(m), inertia=float(jv), first_moment=clip(hx, jv)),
        TipBody(mass=float(m), inertia=float(jw), first_moment=clip(hx, jw)),
    )


def _factor_moments(Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Z = Σ σ_i z_i z_iᵀ: returns particles (P, len(Z)) and signs (P,).

    The eigen-decomposition runs on the equilibrated ``D⁻¹ Z D⁻¹`` (D = √diag Z), so that
    entries of very different size (deflection shapes, foreshortening) keep their own
    relative accuracy."""
    Z = 0.5 * (Z + Z.T)
    d = np.sqrt(np.abs(np.diag(Z)))
    d[d == 0.0] = 1.0
    lam, U = np.linalg.eigh(Z / np.outer(d, d))
    scale = max(np.abs(lam).max(), 1e-300)
    keep = np.abs(lam) > 1e-14 * scale
    lam, U = lam[keep], U[:, keep]
    return (U * np.sqrt(np.abs(lam))).T * d[None, :], np.sign(lam)


class ChainModel:
    """The Lagrangian model of a chain: kinematics, M, C, G, K, energies.

    Build it with :func:`build_model`. Coordinates ``q = (q_r, q_f)`` as described in
    :mod:`flexexu.reference.lagrange.parameters`.

    Attributes
    ----------
    spec : ChainSpec
    kinematics : ChainKinematics
    bases : list of (LinkBasis or None, LinkBasis or None)
        Per link, the shape bases of the v and w directions.
    nr, nf, n : int
        Joint, flexible and total coordinate counts.
    flex_slices : list of slice or None
        Per link, its coordinates.
    method : str
        "lagrange-amm", "lagrange-fem", "lagrange-rigid" or "lagrange-mixed".
    """

    def __init__(self, spec: ChainSpec, bases, flex_slices, groups_data, kinematics) -> None:
        self.spec = spec
        self.stiffening = bool(kinematics.stiffening)
        self.bases = bases
        self.flex_slices = flex_slices
        self.nr = spec.n_joints
        self.n = kinematics.n
        self.nf = self.n - self.nr
        self.kinematics = kinematics
        kinds = {b[0].kind for b in bases if b[0] is not None}
        self.method = (
            "lagrange-rigid" if not kinds else f"lagrange-{kinds.pop()}" if len(kinds) == 1 else "lagrange-mixed"
        )
        self._build_particles(groups_data)
        self._build_stiffness()

    # ------------------------------------------------------------ construction
    def _build_particles(self, groups_data) -> None:
        zs, sig, fidx, groups = [], [], [], []
        start = 0
        for frame, Z, flex, dirs, pairs in groups_data:
            parts, s = _factor_moments(Z)
            P = len(s)
            if P == 0:
                continue
            npair = 0 if pairs is None else len(pairs)
            nflex = Z.shape[0] - 4 - npair
            full = np.zeros((P, 4 + max(nflex, 0)))
            full[:, : 4 + max(nflex, 0)] = parts[:, : 4 + max(nflex, 0)]
            zs.append(full[:, :4])
            sig.append(s)
            fidx.append(np.full(P, frame))
            groups.append(
                _ParticleGroup(
                    frame=frame,
                    rows=slice(start, start + P),
                    flex=flex,
                    dirs=dirs,
                    coeff=full[:, 4:].copy() if nflex > 0 else None,
                    nv=int(np.sum(dirs == 1)) if dirs is not None else 0,
                    pairs=pairs,
                    hcoef=parts[:, 4 + nflex :].copy() if npair else None,
                )
            )
            start += P
        z = np.concatenate(zs) if zs else np.zeros((0, 4))
        self._z0 = z[:, 0].copy()
        self._x = z[:, 1:4].copy()
        self._sigma = np.concatenate(sig) if sig else np.zeros(0)
        self._frame_of = np.concatenate(fidx) if fidx else np.zeros(0, dtype=int)
        self._groups = groups
        self._flex_groups = [g for g in groups if g.flex is not None]
        self.n_particles = len(self._sigma)
        self._gravity = np.array(self.spec.gravity)
        self._prepare_fast_path()
        rotor = np.zeros(self.n)
        for j, jnt in enumerate(self.spec.joints):
            rotor[j] = jnt.hub.rotor_inertia
        self._rotor = rotor

    def _prepare_fast_path(self) -> None:
        """Index tables that turn the particle Jacobians into a few matrix products.

        Layout: J is stored as (P, 3N) with column ``a·N + k`` = component a of column k.
        Screw part: ``[z0, ρ] @ [Tbarᵀ; −ε·W]`` (masked by ancestry); the particles' own
        beam deflection: ``Coef @ A_own`` with A_own scattered from frame axes.
        """
        n, P = self.n, self.n_particles
        mask = self.kinematics.ancestry[self._frame_of]  # (P, N)
        self._mask_flat = np.tile(mask, (1, 3))
        own_cols, own_frame, own_dir, blocks = [], [], [], []
        for g in self._flex_groups:
            cols = np.arange(g.flex.start, g.flex.stop)
            own_cols.append(cols)
            own_frame.append(np.full(len(cols), g.frame))
            own_dir.append(g.dirs)
            blocks.append(g)
        n_own = int(sum(len(c) for c in own_cols))
        coef = np.zeros((P, n_own))
        o = 0
        for g, cols in zip(blocks, own_cols):
            coef[g.rows, o : o + len(cols)] = g.coeff
            o += len(cols)
        self._coef = coef
        self._n_own = n_own
        # foreshortening: x-shift of particle p = −½ q_ownᵀ Hcoef[p] q_own
        self._hcoef = None
        if n_own and any(g.pairs is not None for g in blocks):
            hc = np.zeros((P, n_own, n_own))
            o = 0
            for g, cols in zip(blocks, own_cols):
                if g.pairs is not None:
                    a, b = g.pairs[:, 0] + o, g.pairs[:, 1] + o
                    hc[g.rows, a, b] = g.hcoef
                    hc[g.rows, b, a] = g.hcoef
                o += len(cols)
            self._hcoef = hc
        if n_own:
            own_cols = np.concatenate(own_cols)
            self._own_cols = own_cols
            self._own_frame = np.concatenate(own_frame)
            self._own_dir = np.concatenate(own_dir)
            onehot = np.zeros((n_own, 3))
            onehot[np.arange(n_own), self._own_dir] = 1.0
            self._own_onehot = onehot
            rows = np.repeat(np.arange(n_own), 3)
            comps = np.tile(np.arange(3), n_own)
            self._own_flat = rows * (3 * n) + comps * n + np.repeat(own_cols, 3)
        self._sigma3 = np.repeat(self._sigma, 3)[:, None]
        self._zx = np.column_stack([self._z0, self._x])
        self._wg = ((self._sigma * self._z0)[:, None] * self._gravity[None, :]).ravel()
        self._has_gravity = bool(np.any(self._gravity))
        # EW[b, a·N + k] = Σ_c ε_abc W_kc  ⇒  ρ @ EW = ρ × W (columns k)
        eps_bac = np.zeros((9, 3))
        for a in range(3):
            for b in range(3):
                for c in range(3):
                    eps_bac[3 * b + a, c] = _levi_civita(a, b, c)
        self._neg_eps_bac = -eps_bac
        # work buffers (constant parts filled once)
        self._H = np.empty((self.kinematics.n_frames, 3, 4))
        self._A = np.empty((4, 3 * n))
        self._Ad = np.empty((7, 3 * n))
        self._Z = np.empty((P, 7))
        self._Z[:, 0] = self._z0
        self._A_own = np.zeros((n_own, 3 * n))
        if n_own:
            # r = x + Σ_k coef_k q_k e_d(k): (P, 4, n_own) map from own coordinates to (z0, r)
            self._coef_own_xyz = np.zeros((P, 4, n_own))
            for i in range(n_own):
                self._coef_own_xyz[:, 1 + self._own_dir[i], i] = coef[:, i]
        if n_own and self._hcoef is not None:
            prepare_stiffened(self, coef, own_cols)

    def _build_stiffness(self) -> None:
        n, nr = self.n, self.nr
        K = np.zeros((n, n))
        D = np.zeros((n, n))
        rest = np.zeros(n)
        for j, jnt in enumerate(self.spec.joints):
            K[j, j] = jnt.stiffness
            D[j, j] = jnt.damping
            rest[j] = jnt.rest
        for j, lnk in enumerate(self.spec.links):
            sl = self.flex_slices[j]
            if sl is None:
                continue
            bv, bw = self.bases[j]
            a = sl.start
            kv = bv.stiffness(lnk.beam.EI)
            K[a : a + bv.size, a : a + bv.size] = kv
            if bw is not None:
                kw = bw.stiffness(lnk.beam.EI)
                K[a + bv.size : sl.stop, a + bv.size : sl.stop] = kw
            D[sl, sl] = lnk.stiffness_damping * K[sl, sl]
        self.K = K
        self.damping_matrix = D
        self.rest = rest
        self._K_rest = K @ rest
        self._has_damping = bool(np.any(D))
        self.Kff = K[nr:, nr:].copy()
        # cubic elastic term of the exact curvature (stiffened model): the Gauss points of every
        # link and direction stacked, slopes D1 and curvatures D2 as (points, N) maps of q
        self._curvature = None
        blocks = []
        if self.stiffening:
            for j, lnk in enumerate(self.spec.links):
                a = self.flex_slices[j].start if self.flex_slices[j] is not None else 0
                for basis in self.bases[j]:
                    if basis is not None:
                        blocks.append((a, basis, lnk.beam.EI))
                        a += basis.size
        if blocks:
            d1 = [np.zeros((len(b.s), n)) for _, b, _ in blocks]
            d2 = [np.zeros((len(b.s), n)) for _, b, _ in blocks]
            for (a, b, _), x1, x2 in zip(blocks, d1, d2):
                x1[:, a : a + b.size] = b.evaluate(b.s, 1)
                x2[:, a : a + b.size] = b.curvature
            wei = np.concatenate([b.weights * ei for _, b, ei in blocks])
            self._curvature = (wei, np.vstack(d1), np.vstack(d2))

    def _curvature_terms(self, q) -> tuple[np.ndarray, float]:
        """Force ∂E/∂q (N,) and energy E [J] of ``E = ½ ∫ EI v''² v'² ds`` (stiffened model)."""
        wei, d1, d2 = self._curvature
        v1, v2 = d1 @ q, d2 @ q
        a = wei * v2 * v1
        return (a * v1) @ d2 + (a * v2) @ d1, 0.5 * float(a @ (v2 * v1))

    # ------------------------------------------------------------ helpers
    def zero_state(self) -> np.ndarray:
        """A coordinate vector of zeros (N,)."""
        return np.zeros(self.n)

    def coordinates(self, joints=None, flex=None) -> np.ndarray:
        """Assemble q from joint values (n_r,) and flexible coordinates (n_f,), zero if omitted."""
        q = np.zeros(self.n)
        if joints is not None:
            q[: self.nr] = np.asarray(joints, dtype=float)
        if flex is not None:
            q[self.nr :] = np.asarray(flex, dtype=float)
        return q

    def _check(self, q, name="q") -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise InputError(f"{name} has shape {q.shape}; expected ({self.n},)")
        return q

    # ------------------------------------------------------------ particle kinematics
    def _particles(self, sc: ScrewSet, q, qd=None):
        """Particle Jacobians J_p as (P, 3, N), homogeneous positions ρ = z0 O + R r (P, 3)
        and, with qd, J̇_p — from the coordinate screws: for coordinates that move the
        particle's frame rigidly, column k of J_p is ``z0 Tbar_k − ρ × W_k``; the particle's
        own beam adds ``R S``; ``J̇_p`` column k is ``z0 Ṫbar_k − ρ̇ × W_k − ρ × Ẇ_k`` plus
        ``ω × (R S)``. (Work buffers are reused between calls: not thread-safe.)"""
        n, P = self.n, self.n_particles
        fi = self._frame_of
        # homogeneous local coordinates (z0, r) and frame transforms [O | R]
        zr = self._zx
        short = self._hcoef is not None
        if self._n_own:
            q_own = q[self._own_cols]
            zr = zr + self._coef_own_xyz @ q_own
            if short:
                hq = self._hcoef @ q_own  # (P, n_own): −∂(x-shift)/∂q_own
                zr[:, 1] -= 0.5 * (hq @ q_own)
        H = self._H
        H[:, :, 0] = sc.origin
        H[:, :, 1:] = sc.rotation
        rho = (H[fi] @ zr[:, :, None])[:, :, 0]
        A = self._A
        A[0].reshape(3, n)[:] = sc.Tbar.T
        A[1:] = (self._neg_eps_bac @ sc.W.T).reshape(3, 3 * n)  # −ε·W: ρ @ A[1:] = −ρ × W
        Z = self._Z
        Z[:, 1:4] = rho
        J = (Z[:, :4] @ A) * self._mask_flat
        if short:
            return stiffened_rest(self, sc, qd, J, Z, A, hq, rho)
        if self._n_own:
            V = sc.rotation[self._own_frame, :, self._own_dir]  # R e_d of each own coordinate
            A_own = self._A_own
            A_own.flat[self._own_flat] = V.ravel()
            J += self._coef @ A_own
        J3 = J.reshape(P, 3, n)
        if qd is None:
            return J3, rho, None
        Jd = self._screw_jdot(sc, J3, qd, Z, A)
        if self._n_own:
            wf = sc.omega[self._own_frame]
            A_own.flat[self._own_flat] = _cross(wf, V).ravel()
            Jd += self._coef @ A_own
        return J3, rho, Jd.reshape(P, 3, n)

    def _screw_jdot(self, sc: ScrewSet, J3, qd, Z, A) -> np.ndarray:
        """The screw part of J̇_p (P, 3N), column k ``z0 Ṫbar_k − ρ̇ × W_k − ρ × Ẇ_k``, from
        the work arrays ``Z`` (``Z[:, :4]`` filled) and ``A`` of :meth:`_particles`."""
        n = self.n
        Z[:, 4:7] = J3 @ qd
        Ad = self._Ad
        Ad[0].reshape(3, n)[:] = sc.Tbar_rate.T
        Ad[1:4] = (self._neg_eps_bac @ sc.W_rate.T).reshape(3, 3 * n)
        Ad[4:7] = A[1:]
        return (Z @ Ad) * self._mask_flat

    # ------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Mass matrix M(q) (N, N) [SI]."""
        q = self._check(q)
        fs = self.kinematics.screws(q)
        J, _, _ = self._particles(fs, q)
        return self._assemble_M(J)

    def _assemble_M(self, J, Js=None) -> np.ndarray:
        """M = Σ σ JᵀJ (+ rotor inertias); ``Js`` = J·σ if the caller already has it."""
        J2 = J.reshape(-1, self.n)
        Js = J2 * self._sigma3 if Js is None else Js
        M = Js.T @ J2
        M = 0.5 * (M + M.T)
        M.flat[:: self.n + 1] += self._rotor
        return M

    def coriolis_matrix(self, q, qd) -> np.ndarray:
        """Coriolis/centripetal matrix C(q, q̇) (N, N) with ``Ṁ − 2C`` skew-symmetric."""
        q, qd = self._check(q), self._check(qd, "qd")
        fs = self.kinematics.screws(q, qd)
        J, _, Jd = self._particles(fs, q, qd)
        return (J.reshape(-1, self.n) * self._sigma3).T @ Jd.reshape(-1, self.n)

    def coriolis_vector(self, q, qd) -> np.ndarray:
        """Coriolis/centripetal forces ``C(q, q̇) q̇`` (N,)."""
        return self.coriolis_matrix(q, qd) @ np.asarray(qd, dtype=float)

    def gravity_vector(self, q) -> np.ndarray:
        """Gravity forces ``G(q) = ∂V_g/∂q`` (N,)."""
        q = self._check(q)
        fs = self.kinematics.screws(q)
        J, _, _ = self._particles(fs, q)
        return self._assemble_G(J)

    def _assemble_G(self, J) -> np.ndarray:
        if not self._has_gravity:
            return np.zeros(self.n)
        return -(self._wg @ J.reshape(-1, self.n))

    def dynamics(self, q, qd=None) -> DynamicsTerms:
        """M, C (matrix and vector), G and K at (q, q̇) in one pass (C omitted without q̇)."""
        q = self._check(q)
        if qd is None:
            fs = self.kinematics.screws(q)
            J, _, _ = self._particles(fs, q)
            return DynamicsTerms(self._assemble_M(J), None, None, self._assemble_G(J), self.K, self.nr)
        qd = self._check(qd, "qd")
        fs = self.kinematics.screws(q, qd)
        J, _, Jd = self._particles(fs, q, qd)
        J2 = J.reshape(-1, self.n)
        Js = J2 * self._sigma3
        C = Js.T @ Jd.reshape(-1, self.n)
        M = self._assemble_M(J, Js)
        return DynamicsTerms(M, C, C @ qd, self._assemble_G(J), self.K, self.nr)

    def elastic_forces(self, q) -> np.ndarray:
        """Spring and strain forces ``K (q − rest)`` (N,) (rest values on the joint block), plus
        the cubic exact-curvature term in a stiffened model."""
        q = self._check(q)
        out = self.K @ (q - self.rest)
        if self._curvature:
            out += self._curvature_terms(q)[0]
        return out

    def damping_forces(self, qd) -> np.ndarray:
        """Joint and structural damping forces ``D q̇`` (N,)."""
        return self.damping_matrix @ self._check(qd, "qd")

    def accelerations(self, q, qd, tau, free=None) -> np.ndarray:
        """q̈ from ``M q̈ = [τ; 0] − C q̇ − G − K (q − rest) − D q̇`` (N,).

        ``free``: optional index array of the coordinates that move; the others are held
        (locked joints, q̈ = 0) and their equations give the reaction, not an acceleration.
        """
        t = self.dynamics(q, qd)
        rhs = self._K_rest - t.c - t.G - self.K @ np.asarray(q, dtype=float)
        if self._curvature:
            rhs -= self._curvature_terms(np.asarray(q, dtype=float))[0]
        if self._has_damping:
            rhs -= self.damping_matrix @ qd
        rhs[: self.nr] += tau
        if free is None:
            return np.linalg.solve(t.M, rhs)
        out = np.zeros(self.n)
        out[free] = np.linalg.solve(t.M[np.ix_(free, free)], rhs[free])
        return out

    # ------------------------------------------------------------ energies
    def kinetic_energy(self, q, qd) -> float:
        """½ q̇ᵀ M q̇ [J]."""
        qd = self._check(qd, "qd")
        return 0.5 * float(qd @ self.mass_matrix(q) @ qd)

    def gravity_energy(self, q) -> float:
        """Gravitational potential ``−gᵀ ∫ p dm`` [J] (zero at the base origin)."""
        q = self._check(q)
        if not np.any(self._gravity):
            return 0.0
        fs = self.kinematics.screws(q)
        _, pos, _ = self._particles(fs, q)
        return -float(self._gravity @ ((self._sigma * self._z0) @ pos))

    def elastic_energy(self, q) -> float:
        """Strain energy plus joint-spring energy ``½ (q − rest)ᵀ K (q − rest)`` [J] (and the
        exact-curvature term ``½ ∫ EI v''² v'² ds`` in a stiffened model)."""
        q = self._check(q)
        dq = q - self.rest
        extra = self._curvature_terms(q)[1] if self._curvature else 0.0
        return 0.5 * float(dq @ self.K @ dq) + extra

    def potential_energy(self, q) -> float:
        """Gravity + strain + spring energy [J]."""
        return self.gravity_energy(q) + self.elastic_energy(q)

    def total_energy(self, q, qd) -> float:
        """Kinetic + potential energy [J]."""
        return self.kinetic_energy(q, qd) + self.potential_energy(q)

    def mass_properties(self, q) -> tuple[float, np.ndarray]:
        """Total mass [kg] and centre of mass [m] (world) at q."""
        q = self._check(q)
        fs = self.kinematics.screws(q)
        _, pos, _ = self._particles(fs, q)
        w = self._sigma * self._z0
        m = float(w @ self._z0)
        return m, (w @ pos) / m

    # ------------------------------------------------------------ kinematics shortcuts
    def tool_position(self, q) -> np.ndarray:
        """World position of the tool point [m]."""
        return self.kinematics.tool_position(self._check(q))

    def tool_jacobian(self, q) -> np.ndarray:
        """Tool Jacobian (3, N)."""
        return self.kinematics.tool_jacobian(self._check(q))

    def tool_velocity(self, q, qd) -> np.ndarray:
        """Tool velocity [m/s]."""
        return self.kinematics.tool_velocity(self._check(q), self._check(qd, "qd"))

    def point_position(self, q, link: int, s, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
        """World position of the point at arc length s [m] on ``link`` (see ChainKinematics)."""
        return self.kinematics.point_position(self._check(q), link, s, offset)

    def point_jacobian(self, q, link: int, s, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Jacobian of :meth:`point_position` (3, N) or (len(s), 3, N)."""
        return self.kinematics.point_jacobian(self._check(q), link, s, offset)

    def point_velocity(self, q, qd, link: int, s, offset=(0.0, 0.0, 0.0)) -> np.ndarray:
        """World velocity of :meth:`point_position` [m/s]."""
        return self.kinematics.point_velocity(self._check(q), self._check(qd, "qd"), link, s, offset)

    def deflection(self, q, link: int, s, derivative: int = 0) -> np.ndarray:
        """Local deflection (v, w) of ``link`` at s [m] (derivative 0), slopes (1) or
        curvatures (2): (len(s), 2) [m, rad, 1/m]; w = 0 for planar chains."""
        q = self._check(q)
        sl = self.flex_slices[link]
        if sl is None:
            raise InputError(f"link = {link} is rigid: it has no deflection")
        bv, bw = self.bases[link]
        s = np.atleast_1d(np.asarray(s, dtype=float))
        out = np.zeros((len(s), 2))
        out[:, 0] = bv.evaluate(s, derivative) @ q[sl.start : sl.start + bv.size]
        if bw is not None:
            out[:, 1] = bw.evaluate(s, derivative) @ q[sl.start + bv.size : sl.stop]
        return out


def _foreshortening_columns(bv, bw) -> tuple[np.ndarray, np.ndarray]:
    """Local coordinate pairs (a <= b, within one bending direction) and the values
    ``H_ab(s)`` at the basis's Gauss points: the extra entries of the moment vector z."""
    pairs, cols = [], []
    offset = 0
    for basis in (bv, bw):
        if basis is None:
            continue
        a, b = np.triu_indices(basis.size)
        pairs.append(np.column_stack([a + offset, b + offset]))
        cols.append(basis.foreshortening[:, a, b])
        offset += basis.size
    return np.concatenate(pairs), np.hstack(cols)


def _levi_civita(a: int, b: int, c: int) -> float:
    return float((a - b) * (b - c) * (c - a) / 2)


def build_model(spec: ChainSpec, shapes_from: ChainModel | None = None,
                stiffening: bool = True) -> ChainModel:
    """Build the Lagrangian model of ``spec``: shape bases, moment matrices, particles, K.

    AMM links get clamped–mass shapes whose payload is everything outboard of them in the
    nominal configuration (see :class:`FlexibleLink`); FEM links get Hermite elements.

    Parameters
    ----------
    spec : ChainSpec
    shapes_from : ChainModel, optional
        Reuse this model's shape functions (same link lengths and discretisation), so that
        the flexible coordinates mean the same deflections in both models — e.g. an
        estimated model with scaled masses and stiffness for a controller (mass-normalised
        AMM shapes would otherwise be rescaled with the masses).
    stiffening : bool
        True (default): the quadratic foreshortening of the bent links and with it the
        geometric stiffening by centrifugal, inertial and gravity axial loads (see the module
        docstring). False: the linear model.
    """
    if not isinstance(spec, ChainSpec):
        raise InputError(f"spec = {spec!r} must be a ChainSpec")
    if shapes_from is not None and (
        len(shapes_from.spec.links) != len(spec.links) or shapes_from.spec.spatial != spec.spatial
    ):
        raise InputError("shapes_from must be a model of a chain with the same links and directions")
    nr = spec.n_joints
    bases: list = []
    flex_slices: list = []
    start = nr
    for j, lnk in enumerate(spec.links):
        if not isinstance(lnk, FlexibleLink):
            if shapes_from is not None and shapes_from.bases[j][0] is not None:
                raise InputError(f"shapes_from: link {j} is flexible there but rigid here")
            bases.append((None, None))
            flex_slices.append(None)
            continue
        if shapes_from is not None:
            bv, bw = shapes_from.bases[j]
            if bv is None or abs(bv.beam.length - lnk.length) > 1e-12 * lnk.length or bv.kind != lnk.discretisation:
                raise InputError(f"shapes_from: link {j} differs in length or discretisation")
        elif lnk.discretisation == "fem":
            bv = fem_basis(lnk.beam, lnk.count)
            bw = bv if spec.spatial else None
        else:
            if lnk.payload_for_modes is not None:
                tv = tw = lnk.payload_for_modes
            else:
                tv, tw = _tip_bodies(outboard_moments(spec, j))
            bv = amm_basis(lnk.beam, tv, lnk.count)
            bw = (bv if tw == tv else amm_basis(lnk.beam, tw, lnk.count)) if spec.spatial else None
        size = bv.size + (bw.size if bw is not None else 0)
        bases.append((bv, bw))
        flex_slices.append(slice(start, start + size))
        start += size

    if not isinstance(stiffening, (bool, np.bool_)):
        raise InputError(f"stiffening = {stiffening!r} must be True or False")
    kin = ChainKinematics(spec, bases, flex_slices, start, stiffening=bool(stiffening))
    groups = []
    for j, (jnt, lnk) in enumerate(zip(spec.joints, spec.links)):
        f_link = kin.link_frame[j]
        f_tip = kin.tip_frame[j]
        rigid = jnt.hub.body().moments()
        if isinstance(lnk, FlexibleLink):
            bv, bw = bases[j]
            ncoef = bv.size + (bw.size if bw is not None else 0)
            s, w = bv.s, bv.weights
            if bw is not None and not np.array_equal(bw.s, s):
                raise RuntimeError("v and w bases of one link must share their quadrature")
            pairs, hcols = _foreshortening_columns(bv, bw) if stiffening else (None, None)
            npair = 0 if pairs is None else len(pairs)
            zq = np.zeros((len(s), 4 + ncoef + npair))
            zq[:, 0] = 1.0
            zq[:, 1] = s
            zq[:, 4 : 4 + bv.size] = bv.values
            dirs = np.ones(ncoef, dtype=int)
            if bw is not None:
                zq[:, 4 + bv.size : 4 + ncoef] = bw.values
                dirs[bv.size :] = 2
            if npair:
                zq[:, 4 + ncoef :] = hcols
            Z = lnk.beam.rhoA * (zq * w[:, None]).T @ zq
            Z[:4, :4] += rigid
            groups.append((f_link, Z, flex_slices[j], dirs, pairs))
            groups.append((f_tip, lnk.tip.moments(), None, None, None))
        else:
            groups.append((f_link, rigid + lnk.body.moments(), None, None, None))
    return ChainModel(spec, bases, flex_slices, groups, kin)
