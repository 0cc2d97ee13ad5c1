"""Controllers for flexible manipulators (Ghosal 2010, Lecture 3: model-based computed torque and
the two-stage rigid-Jacobian end-point law) and the adapters that run them on a plant.

Layers
------
* :class:`MeasuredState` — what a controller sees once per control step: time, joint angles
  ``qr`` and rates, flexible coordinates ``qf`` and rates (if the plant can estimate them) and
  the measured end point ``X``, ``Ẋ`` (if available).
* :class:`ControllerModel` — the small protocol a model-based law needs (the partitioned
  dynamics ``[[Mrr, Mrfᵀ], [Mrf, Mff]]``, ``C``, ``G``, ``K``, the end point and the rigid
  Jacobian). :class:`LagrangeControllerModel` adapts :class:`flexexu.reference.lagrange.ChainModel`
  to it; :class:`flexexu.control.flexible_joint.FlexibleJointControllerModel` is another one. Any
  object with these methods works, so one law runs on the Lagrangian simulator and on the
  Exudyn plant alike.
* Laws (all :class:`Controller`): :class:`PDController` (baseline),
  :class:`ComputedTorqueController` (``τ = α τ' + β``), :class:`EndPointController` (rigid
  Jacobian transpose with gravity and static-deflection compensation),
  :class:`TwoStageController` (the switch ``τ = (U − S) τqr + S τX``) and
  :class:`OpenLoopController` (a prescribed torque).
* :func:`flexexu.plant.hook.attach_controller` — installs a controller in an Exudyn system as a PreStep user
  function (optionally with a controller period longer than the step); the stability of that
  sampled loop is analysed in :mod:`flexexu.control.zoh`.

"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from flexexu._checks import require_int_at_least
from flexexu.errors import InputError, SolverError

__all__ = [
    "ComputedTorqueController",
    "Controller",
    "ControllerModel",
    "EndPointController",
    "LagrangeControllerModel",
    "MeasuredState",
    "OpenLoopController",
    "PDController",
    "SplitDynamics",
    "TwoStageController",
    "ackermann_gain",
    "as_plant_law",
    "full_state_law",
    "gain_matrix",
    "static_deflection",
]


# ---------------------------------------------------------------------------- data
def _vector(name: str, value, size: int | None = None) -> np.ndarray:
    arr = np.array(value, dtype=float, ndmin=1)
    if arr.ndim != 1:
        raise InputError(f"{name} = {value!r} must be a 1-D array")
    if size is not None and arr.shape[0] != size:
        raise InputError(f"{name} has shape {arr.shape}; expected ({size},)")
    if not math.isfinite(arr.sum()):  # a NaN or ±inf entry makes the sum non-finite
        raise InputError(f"{name} = {value!r} must be finite")
    return arr


@dataclass(frozen=True)
class MeasuredState:
    """The state a controller receives at one control instant.

    Attributes
    ----------
    t : float
        Time of the measurement [s] (the start of the Exudyn step).
    qr, qr_dot : numpy.ndarray
        Joint coordinates [rad or m] and rates [rad/s or m/s], shape (n_r,).
    qf, qf_dot : numpy.ndarray or None
        Flexible coordinates of the controller's model and their rates (n_f,), if the plant
        can estimate them (e.g. a deflection projected on the model's shape functions).
    end_point, end_point_rate : numpy.ndarray or None
        Measured end-point position [m] and velocity [m/s] (as many components as the
        model's :meth:`ControllerModel.end_point`), if available.
    """

    t: float
    qr: np.ndarray
    qr_dot: np.ndarray
    qf: np.ndarray | None = None
    qf_dot: np.ndarray | None = None
    end_point: np.ndarray | None = None
    end_point_rate: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = float(self.t)
        if not math.isfinite(t):
            raise InputError(f"t = {self.t!r} must be finite")
        object.__setattr__(self, "t", t)
        qr = _vector("qr", self.qr)
        object.__setattr__(self, "qr", qr)
        object.__setattr__(self, "qr_dot", _vector("qr_dot", self.qr_dot, qr.size))
        if (self.qf is None) != (self.qf_dot is None):
            raise InputError("qf and qf_dot must be given together (or both None)")
        if self.qf is not None:
            qf = _vector("qf", self.qf)
            object.__setattr__(self, "qf", qf)
            object.__setattr__(self, "qf_dot", _vector("qf_dot", self.qf_dot, qf.size))
        for name in ("end_point", "end_point_rate"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _vector(name, getattr(self, name)))

    @property
    def n_joints(self) -> int:
        """Number of joint coordinates n_r."""
        return self.qr.size

    @classmethod
    def from_arrays(cls, t: float, qr: np.ndarray, qr_dot: np.ndarray,
                    qf: np.ndarray | None = None, qf_dot: np.ndarray | None = None,
                    end_point: np.ndarray | None = None,
                    end_point_rate: np.ndarray | None = None) -> MeasuredState:
        """Build without the checks and conversions of ``__init__``.

        For plant readers that already hold finite 1-D float arrays of consistent sizes and
        call this once per control step; arguments as the class attributes."""
        obj = object.__new__(cls)
        for name, value in (("t", float(t)), ("qr", qr), ("qr_dot", qr_dot), ("qf", qf),
                            ("qf_dot", qf_dot), ("end_point", end_point),
                            ("end_point_rate", end_point_rate)):
            object.__setattr__(obj, name, value)
        return obj


@dataclass(frozen=True)
class SplitDynamics:
    """The partitioned equations of motion at one state (Ghosal 2010, L3).

    ``[[Mrr, Mrfᵀ], [Mrf, Mff]] [q̈r; q̈f] + [Cr; Cf] + [Gr; Gf] + [Er; K qf + Ef] = [τ; 0]``

    Attributes
    ----------
    Mrr : (n_r, n_r) ndarray
    Mrf : (n_f, n_r) ndarray
        Coupling block with the orientation of Ghosal (2010), L3
        (``M = [[Mrr, Mrfᵀ], [Mrf, Mff]]``).
    Mff : (n_f, n_f) ndarray
    Cr, Cf : ndarray
        Coriolis/centripetal force vectors ``C(q, q̇) q̇`` [N m or N].
    Gr, Gf : ndarray
        Gravity forces ``∂V_g/∂q``.
    K : (n_f, n_f) ndarray
        Flexible stiffness.
    Er, Ef : ndarray
        Further generalized forces not in the published list: joint springs and dampers on the
        joint rows, structural damping on the flexible rows (zeros if absent).
    """

    Mrr: np.ndarray
    Mrf: np.ndarray
    Mff: np.ndarray
    Cr: np.ndarray
    Cf: np.ndarray
    Gr: np.ndarray
    Gf: np.ndarray
    K: np.ndarray
    Er: np.ndarray
    Ef: np.ndarray

    def alpha_beta(self, qf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """α and β of the computed-torque law at flexible coordinates ``qf``.

        ``α = Mrr − Mrfᵀ Mff⁻¹ Mrf``, ``β = Cr + Gr + Er − Mrfᵀ Mff⁻¹ (Cf + Gf + K qf + Ef)``.
        """
        nr = self.Mrr.shape[0]
        if self.Mff.size == 0:
            return self.Mrr.copy(), self.Cr + self.Gr + self.Er
        hf = self.Cf + self.Gf + self.K @ qf + self.Ef
        x = np.linalg.solve(self.Mff, np.column_stack([self.Mrf, hf]))
        alpha = self.Mrr - self.Mrf.T @ x[:, :nr]
        beta = self.Cr + self.Gr + self.Er - self.Mrf.T @ x[:, nr]
        return 0.5 * (alpha + alpha.T), beta


@runtime_checkable
class ControllerModel(Protocol):
    """What a model-based controller needs from a model (implemented by adapters).

    Attributes
    ----------
    n_joints : int
        n_r.
    n_flex : int
        n_f (0 for a rigid model).
    """

    n_joints: int
    n_flex: int

    def split_dynamics(self, qr, qr_dot, qf, qf_dot) -> SplitDynamics:
        """Partitioned M, C, G, K and further forces at the state."""

    def static_forces(self, qr, qf) -> tuple[np.ndarray, np.ndarray]:
        """Position-dependent forces other than ``K qf`` (gravity, joint springs): (Sr, Sf)."""

    def stiffness(self) -> np.ndarray:
        """Flexible stiffness K (n_f, n_f)."""

    def end_point(self, qr, qf) -> np.ndarray:
        """End-point position X [m]."""

    def end_point_velocity(self, qr, qf, qr_dot, qf_dot) -> np.ndarray:
        """End-point velocity Ẋ [m/s]."""

    def rigid_jacobian(self, qr) -> np.ndarray:
        """Jacobian ∂X/∂qr of the rigid arm (qf = 0), shape (len(X), n_r)."""


class LagrangeControllerModel:
    """Adapter of :class:`flexexu.reference.lagrange.ChainModel` to :class:`ControllerModel`.

    Parameters
    ----------
    model : flexexu.reference.lagrange.ChainModel
        The Lagrangian chain model (duck-typed: ``nr``, ``nf``, ``n``, ``dynamics``,
        ``elastic_forces``, ``damping_forces``, ``gravity_vector``, ``Kff``,
        ``tool_position``, ``tool_velocity``, ``tool_jacobian``).
    jit : bool, optional
        For a ChainModel, :meth:`alpha_beta` runs the compiled (numba) kernels of
        :mod:`flexexu.reference.lagrange.compiled` — True — or the numpy path — False; None
        (default): compiled unless the environment variable ``FLEXEXU_JIT=0``. Other models
        always take the numpy path.
    """

    def __init__(self, model, jit: bool | None = None) -> None:
        for name in ("nr", "nf", "dynamics", "elastic_forces", "damping_forces", "gravity_vector",
                     "Kff", "tool_position", "tool_velocity", "tool_jacobian"):
            if not hasattr(model, name):
                raise InputError(f"model = {model!r} has no attribute {name!r}: not a ChainModel")
        self.model = model
        self.n_joints = int(model.nr)
        self.n_flex = int(model.nf)
        self._compiled = None
        # a ChainModel exists only if its module is loaded: no import for other models
        chain = sys.modules.get("flexexu.reference.lagrange.model")
        if chain is not None and isinstance(model, chain.ChainModel):
            from flexexu.reference.lagrange.controller_terms import compiled_terms

            self._compiled = compiled_terms(jit)

    def _q(self, qr, qf) -> np.ndarray:
        qr = _vector("qr", qr, self.n_joints)
        qf = np.zeros(self.n_flex) if qf is None else _vector("qf", qf, self.n_flex)
        return np.concatenate([qr, qf])

    def split_dynamics(self, qr, qr_dot, qf, qf_dot) -> SplitDynamics:
        """Partitioned M, C, G, K; joint springs/dampers in Er, structural damping in Ef."""
        q = self._q(qr, qf)
        qd = self._q(qr_dot, qf_dot)
        m = self.model
        t = m.dynamics(q, qd)
        nr = self.n_joints
        extra = m.elastic_forces(q) + m.damping_forces(qd)
        extra[nr:] -= m.Kff @ q[nr:]
        return SplitDynamics(t.Mrr, t.Mrf, t.Mff, t.Cr, t.Cf, t.Gr, t.Gf, m.Kff,
                             extra[:nr].copy(), extra[nr:].copy())

    def alpha_beta(self, qr, qr_dot, qf, qf_dot) -> tuple[np.ndarray, np.ndarray]:
        """α and β of the computed-torque law at the state, in one pass.

        The same quantities as ``split_dynamics(...).alpha_beta(qf)`` (equal to round-off):
        compiled (see ``jit``), or with few numpy calls: ``h = C q̇ + G + K (q − rest) + D q̇``
        (with the exact-curvature force of a stiffened model) and one solve with ``Mff`` for
        ``[Mrf | hf]``. Arguments as :meth:`split_dynamics`, as float arrays (qf, qf_dot of
        size n_f).
        """
        if self._compiled is not None:
            out = self._compiled.alpha_beta(self.model, qr, qr_dot, qf, qf_dot)
            if out is not None:  # None: Mff not positive definite, LU below
                return out
        from flexexu.reference.lagrange.controller_terms import computed_torque_terms_numpy

        return computed_torque_terms_numpy(self.model, np.concatenate((qr, qf)),
                                           np.concatenate((qr_dot, qf_dot)))

    def computed_torque(self, qr, qr_dot, qf, qf_dot, q_des, qd_des, qdd_des, kp, kv):
        """The whole stage-I torque ``τ = α (q̈_d + Kp (q_d − q_r) + Kv (q̇_d − q̇_r)) + β``
        (n_r,) in one compiled call, or None on the numpy path (then the caller forms it from
        :meth:`alpha_beta`) or if ``Mff`` is not positive definite.

        State as :meth:`alpha_beta`; ``q_des``, ``qd_des``, ``qdd_des`` (n_r,) the reference,
        ``kp``, ``kv`` (n_r, n_r) the gains: float arrays."""
        if self._compiled is None:
            return None
        return self._compiled.computed_torque(self.model, qr, qr_dot, qf, qf_dot, q_des, qd_des,
                                              qdd_des, kp, kv)

    def static_forces(self, qr, qf) -> tuple[np.ndarray, np.ndarray]:
        """Gravity plus joint-spring forces (Sr, Sf) at (qr, qf), without ``K qf``."""
        q = self._q(qr, qf)
        nr = self.n_joints
        s = self.model.gravity_vector(q) + self.model.elastic_forces(q)
        s[nr:] -= self.model.Kff @ q[nr:]
        return s[:nr].copy(), s[nr:].copy()

    def stiffness(self) -> np.ndarray:
        """K_ff (n_f, n_f)."""
        return np.asarray(self.model.Kff, dtype=float)

    def end_point(self, qr, qf) -> np.ndarray:
        """Tool point [m] (world)."""
        return np.asarray(self.model.tool_position(self._q(qr, qf)), dtype=float)

    def end_point_velocity(self, qr, qf, qr_dot, qf_dot) -> np.ndarray:
        """Tool velocity [m/s]."""
        return np.asarray(self.model.tool_velocity(self._q(qr, qf), self._q(qr_dot, qf_dot)),
                          dtype=float)

    def rigid_jacobian(self, qr) -> np.ndarray:
        """Joint columns of the tool Jacobian at (qr, qf = 0) (3, n_r)."""
        return np.asarray(self.model.tool_jacobian(self._q(qr, None)), dtype=float)[:, : self.n_joints]


def static_deflection(model: ControllerModel, qr, tolerance: float = 1e-12,
                      max_iterations: int = 100) -> np.ndarray:
    """Static deflection ``qfd = −K⁻¹ Sf(qr, qfd)`` at joint coordinates ``qr``.

    As in Ghosal (2010), L3, 'End position vibration control'.

    Solved by fixed-point iteration (the gravity forces depend weakly on ``qf``).

    Parameters
    ----------
    model : ControllerModel
    qr : array_like
        Joint coordinates (n_r,).
    tolerance : float
        Stop when the update is below ``tolerance · (1 + |qfd|)``.
    max_iterations : int
        Iteration limit.

    Returns
    -------
    numpy.ndarray
        qfd (n_f,).

    Raises
    ------
    RuntimeError
        If the iteration does not converge (e.g. gravity stronger than the stiffness).
    """
    qr = _vector("qr", qr, model.n_joints)
    if model.n_flex == 0:
        return np.zeros(0)
    K = model.stiffness()
    qf = np.zeros(model.n_flex)
    for _ in range(max_iterations):
        new = -np.linalg.solve(K, model.static_forces(qr, qf)[1])
        if np.linalg.norm(new - qf) <= tolerance * (1.0 + np.linalg.norm(new)):
            return new
        qf = new
    raise SolverError(f"static deflection did not converge in {max_iterations} iterations "
                       f"(last update {np.linalg.norm(new - qf):.3e})")


def gain_matrix(name: str, value, size: int) -> np.ndarray:
    """A gain as an (size, size) matrix from a scalar, a diagonal (size,) or a matrix.

    Raises ValueError naming ``name`` if the shape is wrong or an entry is not finite.
    """
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        mat = float(arr) * np.eye(size)
    elif arr.shape == (size,):
        mat = np.diag(arr)
    elif arr.shape == (size, size):
        mat = arr.copy()
    else:
        raise InputError(f"{name} has shape {arr.shape}; expected a scalar, ({size},) or "
                         f"({size}, {size})")
    if not np.all(np.isfinite(mat)):
        raise InputError(f"{name} = {value!r} must be finite")
    return mat


def ackermann_gain(state_matrix, input_vector, poles) -> np.ndarray:
    """State-feedback gain k (n,) placing the eigenvalues of ``F − G k`` at ``poles``.

    Ackermann's formula ``k = e_nᵀ 𝒞⁻¹ φ(F)`` with the controllability matrix
    ``𝒞 = [G | FG | … | Fⁿ⁻¹G]`` and the desired characteristic polynomial φ (single input;
    repeated poles are allowed).

    Raises
    ------
    ValueError
        If the pair is not controllable (𝒞 singular to working precision) or the poles are
        not closed under complex conjugation.
    """
    F = np.atleast_2d(np.asarray(state_matrix, dtype=float))
    n = F.shape[0]
    G = np.asarray(input_vector, dtype=float).reshape(n)
    poles = np.asarray(poles, dtype=complex).ravel()
    if poles.size != n:
        raise InputError(f"poles has {poles.size} entries; the state has {n}")
    coeffs = np.poly(poles)
    if np.max(np.abs(coeffs.imag)) > 1e-9 * np.max(np.abs(coeffs)):
        raise InputError(f"poles = {poles!r} must be closed under complex conjugation")
    coeffs = coeffs.real
    ctrb = np.column_stack([np.linalg.matrix_power(F, i) @ G for i in range(n)])
    if np.linalg.cond(ctrb) > 1e14:
        raise InputError("the pair (F, G) is not controllable: the controllability matrix is singular")
    phi = np.zeros((n, n))
    for c in coeffs:
        phi = phi @ F + c * np.eye(n)
    return np.linalg.solve(ctrb.T, np.eye(n)[-1]) @ phi


# ---------------------------------------------------------------------------- laws
class _Reference:
    """A desired joint trajectory: a callable ``t -> (q, q̇, q̈)`` or a constant position."""

    def __init__(self, reference, size: int) -> None:
        self.size = size
        if callable(reference):
            self._fn = reference
            self.constant = None
            q, qd, qdd = reference(0.0)
            for nm, v in (("reference position", q), ("reference velocity", qd),
                          ("reference acceleration", qdd)):
                _vector(nm, v, size)
        else:
            self._fn = None
            self.constant = _vector("reference", reference, size)
        self.end_time = float(getattr(reference, "end_time", 0.0)) if callable(reference) else 0.0

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._fn is None:
            z = np.zeros(self.size)
            return self.constant, z, z
        q, qd, qdd = self._fn(t)
        return (np.atleast_1d(np.asarray(q, dtype=float)), np.atleast_1d(np.asarray(qd, dtype=float)),
                np.atleast_1d(np.asarray(qdd, dtype=float)))


class Controller:
    """Base class of a control law: ``torques(state) -> τ`` (n_r,) [N m or N].

    Subclasses implement :meth:`torques`; calling the controller is the same as ``torques``.
    """

    n_joints: int = 0

    def torques(self, state: MeasuredState) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def __call__(self, state: MeasuredState) -> np.ndarray:
        return self.torques(state)

    def _check_state(self, state: MeasuredState) -> None:
        if not isinstance(state, MeasuredState):
            raise InputError(f"state = {state!r} must be a MeasuredState")
        if state.n_joints != self.n_joints:
            raise InputError(f"state has {state.n_joints} joints; the controller expects "
                             f"{self.n_joints}")


class PDController(Controller):
    """Plain joint PD (baseline): ``τ = Kp (qrd − qr) + Kv (q̇rd − q̇r)``.

    Parameters
    ----------
    kp : float, (n_r,) or (n_r, n_r)
        Proportional gain [N m/rad].
    kv : float, (n_r,) or (n_r, n_r)
        Derivative gain [N m s/rad].
    reference : callable or array_like
        Desired joints: ``reference(t) -> (q, q̇, q̈)`` (e.g. a
        :class:`flexexu.control.trajectory.RestToRest`) or a constant position (n_r,).
    n_joints : int, optional
        n_r; default the size of the reference.
    bias : array_like, optional
        Constant torque added (e.g. a static gravity torque) [N m], default 0.
    """

    def __init__(self, kp, kv, reference, n_joints: int | None = None, bias=None) -> None:
        if n_joints is None:
            n_joints = np.size(reference(0.0)[0]) if callable(reference) else np.size(reference)
        self.n_joints = int(n_joints)
        self.kp = gain_matrix("kp", kp, self.n_joints)
        self.kv = gain_matrix("kv", kv, self.n_joints)
        self.reference = _Reference(reference, self.n_joints)
        self.bias = np.zeros(self.n_joints) if bias is None else _vector("bias", bias, self.n_joints)

    def torques(self, state: MeasuredState) -> np.ndarray:
        self._check_state(state)
        qd, qd_dot, _ = self.reference(state.t)
        return self.kp @ (qd - state.qr) + self.kv @ (qd_dot - state.qr_dot) + self.bias


class ComputedTorqueController(Controller):
    """Model-based trajectory control (stage I, Ghosal 2010, L3, 'Model-based control for
    trajectory following'): ``τ = α τ' + β``.

    ``α = Mrr − Mrfᵀ Mff⁻¹ Mrf``, ``β = Cr + Gr − Mrfᵀ Mff⁻¹ (Cf + Gf + K qf)`` (plus joint
    springs/dampers and structural damping, :class:`SplitDynamics`),
    ``τ' = q̈rd + Kp e + Kv ė``, ``e = qrd − qr``. With a perfect model the joints obey
    ``ë + Kv ė + Kp e = 0`` exactly and the flexible coordinates follow the zero dynamics
    ``q̈f = −Mff⁻¹ (Mrf q̈r + Cf + Gf + K qf)``.

    Parameters
    ----------
    model : ControllerModel
        The controller's model (may differ from the plant).
    reference : callable or array_like
        ``reference(t) -> (q, q̇, q̈)`` or a constant position (n_r,).
    kp, kv : float, (n_r,) or (n_r, n_r)
        Gains of the error dynamics [1/s², 1/s].
    """

    def __init__(self, model: ControllerModel, reference, kp, kv) -> None:
        _require_model(model, ("split_dynamics",))
        self.model = model
        self.n_joints = int(model.n_joints)
        self.kp = gain_matrix("kp", kp, self.n_joints)
        self.kv = gain_matrix("kv", kv, self.n_joints)
        self.reference = _Reference(reference, self.n_joints)
        # optional one-call torque of the model (LagrangeControllerModel: compiled α τ' + β)
        self._fast_torque = getattr(model, "computed_torque", None)

    def torques(self, state: MeasuredState) -> np.ndarray:
        self._check_state(state)
        qf, qf_dot = _flexible_state(self.model, state, "ComputedTorqueController")
        qd, qd_dot, qd_ddot = self.reference(state.t)
        if self._fast_torque is not None:
            tau = self._fast_torque(state.qr, state.qr_dot, qf, qf_dot, qd, qd_dot, qd_ddot,
                                    self.kp, self.kv)
            if tau is not None:
                return tau
        tau_prime = qd_ddot + self.kp @ (qd - state.qr) + self.kv @ (qd_dot - state.qr_dot)
        fast = getattr(self.model, "alpha_beta", None)
        if fast is not None:  # e.g. LagrangeControllerModel: α, β in one pass
            alpha, beta = fast(state.qr, state.qr_dot, qf, qf_dot)
        else:
            alpha, beta = self.model.split_dynamics(state.qr, state.qr_dot, qf, qf_dot).alpha_beta(qf)
        return alpha @ tau_prime + beta


class EndPointController(Controller):
    """End-point vibration control with the rigid Jacobian (stage II, Ghosal 2010, L3, 'End position
    vibration control').

    ``τX = Jrᵀ(qrd) (−KpX δX − KvX Ẋ) + Sr(qrd, qfd)``, ``δX = X − Xd``, with the static
    deflection ``qfd = −K⁻¹ Sf(qrd, qfd)`` and ``Xd = X(qrd, qfd)`` (the end point of the
    statically deflected arm at the final joints), ``Sr`` the gravity (and joint-spring)
    torques there; ``Jr``, ``Sr`` and ``Xd`` are evaluated once.

    Parameters
    ----------
    model : ControllerModel
    final_joints : array_like
        qrd, the final desired joints (n_r,).
    kp_x, kv_x : float, (m,) or (m, m)
        End-point stiffness [N/m] and damping [N s/m], m = len(X).
    end_point_target : array_like, optional
        Xd; default ``model.end_point(qrd, qfd)``.
    velocity : {"end_point", "rigid"}
        ``"end_point"`` (as published): the measured end-point velocity Ẋ. ``"rigid"``: its rigid
        part ``Jr(qrd) q̇r`` (collocated joint damping; the position term still uses X).

    Notes
    -----
    The end point of a flexible link is not collocated with the joint torque. Linearised on
    the Lagrangian model of a single slewing link (hub inertia 0.05–5 kg m², 1 m link,
    ρA 0.5 kg/m, EI 20 N m², tip mass 0.3 kg, 1–2 modes), the published law with
    ``velocity="end_point"`` has a flexible mode with a positive real part for every gain
    pair tried, (KpX, KvX) = (5, 1) … (400, 80); the ``"rigid"`` variant is stable for small
    gains but adds little damping (both asserted in
    ``tests/test_control.py::test_end_point_rate_feedback_destabilises_a_single_flexible_link``).
    The Lyapunov argument of Ghosal (2010), L3, 'End position vibration control – Stability
    analysis' (slide 76/117) needs
    ``|(Ẋ − Jr q̇r)ᵀ(KpX δX + KvX Ẋ)| < Ẋᵀ KvX Ẋ``, which residual vibration with a nearly
    stopped hub violates.
    """

    def __init__(self, model: ControllerModel, final_joints, kp_x, kv_x,
                 end_point_target=None, velocity: str = "end_point") -> None:
        _require_model(model, ("static_forces", "stiffness", "end_point", "rigid_jacobian"))
        self.model = model
        self.n_joints = int(model.n_joints)
        self.final_joints = _vector("final_joints", final_joints, self.n_joints)
        self.static_deflection = static_deflection(model, self.final_joints)
        self.jacobian = np.atleast_2d(model.rigid_jacobian(self.final_joints))
        m = self.jacobian.shape[0]
        self.kp_x = gain_matrix("kp_x", kp_x, m)
        self.kv_x = gain_matrix("kv_x", kv_x, m)
        self.static_torque = np.asarray(model.static_forces(self.final_joints,
                                                            self.static_deflection)[0], dtype=float)
        if end_point_target is None:
            self.end_point_target = np.asarray(model.end_point(self.final_joints,
                                                               self.static_deflection), dtype=float)
        else:
            self.end_point_target = _vector("end_point_target", end_point_target, m)
        if velocity not in ("end_point", "rigid"):
            raise InputError(f"velocity = {velocity!r} is unknown; allowed: end_point, rigid")
        self.velocity = velocity

    def torques(self, state: MeasuredState) -> np.ndarray:
        self._check_state(state)
        if state.end_point is not None and (state.end_point_rate is not None
                                            or self.velocity == "rigid"):
            x, xd = state.end_point, state.end_point_rate
        else:
            qf, qf_dot = _flexible_state(self.model, state, "EndPointController without a "
                                         "measured end point")
            x = np.asarray(self.model.end_point(state.qr, qf), dtype=float)
            xd = None if self.velocity == "rigid" else np.asarray(
                self.model.end_point_velocity(state.qr, qf, state.qr_dot, qf_dot), dtype=float)
        if self.velocity == "rigid":
            xd = self.jacobian @ state.qr_dot
        if x.shape != self.end_point_target.shape:
            raise InputError(f"end point has shape {x.shape}; expected {self.end_point_target.shape}")
        force = -self.kp_x @ (x - self.end_point_target) - self.kv_x @ xd
        return self.jacobian.T @ force + self.static_torque


class TwoStageController(Controller):
    """The two-stage switch ``τ = (U − S) τqr + S τX`` (Ghosal 2010, L3, 'Two-stage
    control algorithm').

    ``S = 0`` for ``t < switch_time`` (trajectory control), then ``S = diag(selected)``
    (end-point control on the selected joints, all by default).

    Parameters
    ----------
    tracking : Controller
        Stage I law (e.g. :class:`ComputedTorqueController`).
    end_point : Controller
        Stage II law (e.g. :class:`EndPointController`).
    switch_time : float, optional
        Time of the switch [s]; default the end time of the tracking law's reference.
    joints : sequence of int, optional
        Joints switched to stage II (default all).
    """

    def __init__(self, tracking: Controller, end_point: Controller, switch_time: float | None = None,
                 joints: Sequence[int] | None = None) -> None:
        if tracking.n_joints != end_point.n_joints:
            raise InputError(f"tracking has {tracking.n_joints} joints but end_point has "
                             f"{end_point.n_joints}")
        self.tracking = tracking
        self.end_point = end_point
        self.n_joints = tracking.n_joints
        if switch_time is None:
            ref = getattr(tracking, "reference", None)
            switch_time = getattr(ref, "end_time", None)
            if not switch_time:
                raise InputError("switch_time = None needs a tracking law whose reference has an "
                                 "end_time; give switch_time")
        self.switch_time = float(switch_time)
        if not math.isfinite(self.switch_time):
            raise InputError(f"switch_time = {switch_time!r} must be finite")
        sel = np.zeros(self.n_joints)
        for j in range(self.n_joints) if joints is None else joints:
            if not 0 <= int(j) < self.n_joints:
                raise InputError(f"joints contains {j!r}; allowed 0..{self.n_joints - 1}")
            sel[int(j)] = 1.0
        self.selection = sel
        self._all_selected = bool(np.all(sel == 1.0))

    def stage(self, t: float) -> int:
        """1 before the switch, 2 from ``switch_time`` on."""
        return 1 if t < self.switch_time else 2

    def torques(self, state: MeasuredState) -> np.ndarray:
        self._check_state(state)
        if self.stage(state.t) == 1:
            return self.tracking.torques(state)
        tau_x = self.end_point.torques(state)
        if self._all_selected:
            return tau_x
        return (1.0 - self.selection) * self.tracking.torques(state) + self.selection * tau_x


class OpenLoopController(Controller):
    """A prescribed torque ``τ(t)``.

    Parameters
    ----------
    torque : callable or array_like
        ``torque(t) -> τ`` (n_r,) or a constant (n_r,) [N m].
    n_joints : int, optional
        n_r; default from ``torque``.
    """

    def __init__(self, torque, n_joints: int | None = None) -> None:
        self._fn = torque if callable(torque) else None
        self._const = None if callable(torque) else _vector("torque", torque)
        first = np.atleast_1d(torque(0.0)) if callable(torque) else self._const
        self.n_joints = int(first.size if n_joints is None else n_joints)
        _vector("torque", first, self.n_joints)

    def torques(self, state: MeasuredState) -> np.ndarray:
        self._check_state(state)
        if self._fn is None:
            return self._const.copy()
        return _vector("torque", self._fn(state.t), self.n_joints)


def _require_model(model, methods: tuple[str, ...]) -> None:
    for name in ("n_joints", "n_flex") + methods:
        if not hasattr(model, name):
            raise InputError(f"model = {model!r} has no {name!r}: not a ControllerModel")


def _flexible_state(model, state: MeasuredState, who: str) -> tuple[np.ndarray, np.ndarray]:
    nf = int(model.n_flex)
    if nf == 0:
        return np.zeros(0), np.zeros(0)
    if state.qf is None:
        raise InputError(f"{who} needs the flexible coordinates qf (n_f = {nf}); the state has none")
    if state.qf.size != nf:
        raise InputError(f"state.qf has {state.qf.size} entries; the model has n_f = {nf}")
    return state.qf, state.qf_dot


def as_plant_law(controller: Controller | Callable[[MeasuredState], Sequence[float]],
                 measure: Callable[[float, object], MeasuredState]) -> Callable[[float, object], np.ndarray]:
    """Wrap a controller for runners that call ``law(t, plant_state) -> τ``.

    :func:`flexexu.plant.runner.simulate` (``controller(t, ChainState)``) and
    :func:`flexexu.plant.spatial.simulate_arm` (``law(t, ArmState)``) take such laws; ``measure``
    turns their state into a :class:`MeasuredState` (e.g. projecting the measured deflection
    on the controller model's shape functions). Note: a runner whose PreStep passes Exudyn's
    ``t`` argument hands over the *end* of the step with the start-of-step state; give
    ``measure`` the start time (``t − h``) in that case.

    Parameters
    ----------
    controller : Controller or callable
    measure : callable
        ``measure(t, plant_state) -> MeasuredState``.

    Returns
    -------
    callable
        ``law(t, plant_state) -> τ`` (numpy array).
    """
    if not callable(controller) or not callable(measure):
        raise InputError("controller and measure must be callable")

    def law(t, plant_state):
        return np.asarray(controller(measure(t, plant_state)), dtype=float)

    return law


def full_state_law(controller: Controller | Callable[[MeasuredState], Sequence[float]],
                   n_joints: int) -> Callable[[float, np.ndarray, np.ndarray], np.ndarray]:
    """Wrap a controller as ``law(t, q, q̇) -> τ`` with ``q = (qr, qf)`` (all coordinates).

    This is the signature of :func:`flexexu.reference.lagrange.simulator.simulate`: the controller sees
    the model's own joint and flexible coordinates (no estimation).

    Parameters
    ----------
    controller : Controller or callable
    n_joints : int
        n_r: the first n_r entries of q are the joints.
    """
    nr = require_int_at_least("n_joints", n_joints, 1)
    if not callable(controller):
        raise InputError(f"controller = {controller!r} must be callable")

    def law(t, q, qd):
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        state = MeasuredState.from_arrays(t, q[:nr].copy(), qd[:nr].copy(), q[nr:].copy(),
                                          qd[nr:].copy())
        return np.asarray(controller(state), dtype=float)

    return law
