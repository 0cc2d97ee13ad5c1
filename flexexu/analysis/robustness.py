"""The 3R arm's two-stage controller on the Exudyn plant, and its robustness to model errors.

Ghosal (2010), L3 (stage I ``τ = α τ' + β``, stage II ``τX = Jrᵀ(qrd)(−KpX δX − KvX Ẋ) + Gr``;
the 3R example's gains, Case 1 exact model, Case 2 masses 25 % low and stiffness 25 % high).
This module holds what :mod:`flexexu.mechanisms.three_r_arm` and the robustness study share:

* :class:`ModelError` — the controller model's mass and stiffness factors;
* :class:`ClosedLoopSetup` — how the controller is realised on the Exudyn plant (plant
  discretisation, controller model, the joint-3 motor reading, time step); its
  :meth:`ClosedLoopSetup.arm_spec` is the one description both the plant
  (:func:`build_plant`, static equilibrium start) and the controller model
  (:meth:`ClosedLoopSetup.controller_model`) are built from; :class:`TipProjection` maps
  the measured tip deflections and slopes to the controller model's flexible coordinates;
* the robustness analysis: :func:`frequency_matrix` (``Ω − 𝓜 ΔΩ`` and its smallest
  eigenvalue), :func:`stiffness_sweep` (over/under-estimated stiffness),
  :func:`closed_loop_rate` (the linearised closed loop) and the simulated check
  :func:`hold_growth` / :func:`simulation_sweep` on the Exudyn plant, run in worker processes
  through :func:`flexexu.plant.spatial.parameter_variation`.

This module is numpy-level: everything that talks to Exudyn is in :mod:`flexexu.plant.spatial`.

How the controller is realised (the validation study ``three_r_arm`` and
``tests/test_robustness.py`` hold the measurements)
-----------------------------------------------------------------------------------------
*Controller model.* The in-house Lagrangian model (:mod:`flexexu.reference.lagrange`) of the
same arm with assumed modes, 2 per bending direction and flexible link; its clamped–mass
shapes carry the outboard links as payload. The plant is Exudyn's ANCF cable model, so the
controller needs an estimate of its own q_f: per link and bending direction the two modal
amplitudes that reproduce the measured tip deflection and tip slope exactly (2 × 2 solve of
the shapes' tip values; the rates likewise). The end point X, Ẋ is the measured payload.

*Sampling.* The law is evaluated once per time step h at the step start and held (ZOH,
:func:`flexexu.plant.spatial.simulate_arm`); h = 1 ms.

*The joint-3 motor (the one assumption added to the source).* Joint 3 sits on the elastic
tip of link 2. With the source's reading of the joint inertia as a hub that turns with link
3, the other side of joint 3 is the bare beam end, and ``α = Mrr − Mrfᵀ Mff⁻¹ Mrf`` — the
inertia a joint torque sees while the flexible coordinates are free — has at joint 3 only the
rotary inertia of the beam end, which vanishes under refinement. The law's joint-3 feedback
α₃₃(Kp e + Kv ė) then vanishes and joint 3 is held only by the exact cancellation in β; on
the plant the loop diverges. A real motor has a housing on the other side:
``stator_fraction`` puts that share of joint 3's 3.275 kg m² on link 2's tip (the body fixed
at that tip in the arm's chain, in the plant and in the controller model alike) and the rest
on the rotor hub. With the default 0.5 (rotor and housing of equal inertia) α₃₃ is the
reduced inertia J_r J_s / (J_r + J_s), independent of the discretisation, and stage I tracks
on the plant. ``stator_fraction = 0`` is the source's reading.

*Implicit joint servos are not needed*: the computed torque makes each joint error obey
``ë + Kv ė + Kp e = 0`` up to the hold, whose limit is Kv h < 2; with the housing the explicit
derivative gains α_jj·Kv stay below the plant's hold limit 2 J/h.

Robustness (Ghosal 2010, L3; Inman 1989; Theodore & Ghosal 2003)
-----------------------------------------------------------------
With exact masses and a stiffness estimate K̂ the flexible coordinates obey
``q̈f + … + (Ω − 𝓜 ΔΩ) q_f = …``, ``Ω = Mff⁻¹K``, ``ΔΩ = Ω̂ − Ω``,
``𝓜 = Mff⁻¹ Mrf α⁻¹ Mrfᵀ``: a negative eigenvalue λ of ``Ω − 𝓜 ΔΩ`` is a mode that grows
like ``exp(√−λ · t)``. :func:`hold_growth` holds a pose on the Exudyn plant with the
stage-I law built on a model with scaled stiffness and measures the growth rate of the tip
deflections; :func:`simulation_sweep` runs it for several factors in worker processes.

Running the sweep under MPI (a cluster): Exudyn's ParameterVariation uses mpi4py's
``MPIPoolExecutor`` with ``use_mpi=True``; start the script through mpi4py's launcher, e.g.::

    mpiexec -n 16 python -m mpi4py.futures my_sweep.py

where ``my_sweep.py`` calls ``simulation_sweep(factors, use_mpi=True)`` under
``if __name__ == "__main__":`` (the parameter function :func:`hold_growth` is a module-level
function, so the workers can import it).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from flexexu.errors import InputError, SolverError
from flexexu._checks import require_finite, require_int_at_least, require_positive, require_steps
from flexexu.reference.lagrange import (
    FlexibleLink,
    RigidBody,
    ThreeRArmParams,
    build_model,
    closed_loop_frequency_matrix,
    static_deflection,
    three_r_arm_spec,
)
from flexexu.control.helix import HelixJointReference, HelixTask
from flexexu.control.laws import (
    ComputedTorqueController,
    EndPointController,
    LagrangeControllerModel,
    MeasuredState,
    TwoStageController,
)

if TYPE_CHECKING:  # the Exudyn plant loads when a run needs it
    from flexexu.plant.spatial import Arm3DModel, ArmState

__all__ = [
    "AXIAL_READING_TRANSVERSE_SHARE",
    "CASES",
    "STAGE1_GAINS",
    "STAGE2_GAINS",
    "ClosedLoopSetup",
    "FrequencySweep",
    "GrowthResult",
    "ModelError",
    "TipProjection",
    "build_plant",
    "closed_loop_rate",
    "frequency_matrix",
    "hold_growth",
    "make_controller",
    "simulation_sweep",
    "start_sweep_workers",
    "stiffness_sweep",
]

#: Transverse inertia of a hub read "about its joint axis", as a share of its axial inertia.
AXIAL_READING_TRANSVERSE_SHARE = 0.01

STAGE1_GAINS = (64.0, 32.0)
"""Stage I (Kp, Kv), diagonal with equal entries [1/s², 1/s] (Ghosal 2010, L3)."""

STAGE2_GAINS = ((100.0, 100.0, 400.0), (40.0, 40.0, 80.0))
"""Stage II (KpX, KvX) diagonals [N/m], [N s/m] (Ghosal 2010, L3)."""


@dataclass(frozen=True)
class ModelError:
    """Errors of the controller's model relative to the plant.

    Parameters
    ----------
    mass_factor : float
        Every mass and rotary inertia of the controller model is the plant's times this, > 0.
    stiffness_factor : float
        The model's EI is the plant's times this, > 0.
    """

    mass_factor: float = 1.0
    stiffness_factor: float = 1.0

    def __post_init__(self) -> None:
        for name in ("mass_factor", "stiffness_factor"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))

    @property
    def exact(self) -> bool:
        """True when both factors are 1."""
        return self.mass_factor == 1.0 and self.stiffness_factor == 1.0

    @property
    def frequency_factor(self) -> float:
        """How much the model over-estimates the natural frequencies: √(k_f / m_f)."""
        return math.sqrt(self.stiffness_factor / self.mass_factor)


CASES = {1: ModelError(), 2: ModelError(0.75, 1.25)}
"""Ghosal (2010), L3: Case 1 exact model, Case 2 masses 25 % low and stiffness 25 % high."""


@dataclass(frozen=True)
class ClosedLoopSetup:
    """How the two-stage controller is realised on the Exudyn plant (module docstring).

    Parameters
    ----------
    elements : int
        ANCF cable elements per flexible link of the plant, >= 1. 4.
    controller_modes : int
        Assumed modes per bending direction and link of the controller model, 1 or 2
        (the tip deflection and slope determine at most 2). 2.
    stator_fraction : float
        Share of joint 3's rotary inertia (3.275 kg m²) carried by the motor housing on
        link 2's tip, in [0, 1); the rest turns with link 3 (hub 3). 0.5. 0 is the source's
        reading as :mod:`flexexu.plant.spatial` builds it (the law then fails, see above).
    step_size : float
        Time step = control period h [s], > 0. 1e-3.
    gravity : float
        g [m/s²] along −z₀, >= 0. 9.81.
    isotropic_hubs : bool
        How the source's one scalar per joint is read. False (default): hubs and housing act
        about their joint axis — 3.275 kg m² on links of 0.33 kg is a geared motor's reflected
        inertia, which acts about the joint axis alone — with a transverse inertia of
        ``AXIAL_READING_TRANSVERSE_SHARE`` (1 %) of it: not 0, because rigid bodies with zero
        principal inertias leave the plant's mass matrix singular in those rotations (the
        free arm's energy drift falls with this share). True: the same inertia about every axis, the
        library default of :mod:`flexexu.plant.spatial` and :mod:`flexexu.reference.lagrange`.
    """

    elements: int = 4
    controller_modes: int = 2
    stator_fraction: float = 0.5
    step_size: float = 1.0e-3
    gravity: float = 9.81
    isotropic_hubs: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "elements", require_int_at_least("elements", self.elements, 1))
        modes = require_int_at_least("controller_modes", self.controller_modes, 1)
        if modes > 2:
            raise InputError(f"controller_modes = {self.controller_modes!r} must be 1 or 2: the "
                             "measured tip deflection and slope determine at most 2 modes")
        object.__setattr__(self, "controller_modes", modes)
        f = require_finite("stator_fraction", self.stator_fraction)
        if not 0.0 <= f < 1.0:
            raise InputError(f"stator_fraction = {self.stator_fraction!r} must lie in [0, 1)")
        object.__setattr__(self, "stator_fraction", f)
        object.__setattr__(self, "step_size", require_positive("step_size", self.step_size))
        g = require_finite("gravity", self.gravity)
        if g < 0.0:
            raise InputError(f"gravity = {self.gravity!r} must be >= 0")
        object.__setattr__(self, "gravity", g)
        if not isinstance(self.isotropic_hubs, bool):
            raise InputError(f"isotropic_hubs = {self.isotropic_hubs!r} must be True or False")  # noqa: TRY004

    @property
    def stator_inertia_tensor(self) -> tuple[float, float, float]:
        """Principal inertias of the housing in link 2's tip frame (z = joint 3's axis)."""
        js = self.stator_inertia
        t = 1.0 if self.isotropic_hubs else AXIAL_READING_TRANSVERSE_SHARE
        return (t * js, t * js, js)

    @property
    def source_joint3_inertia(self) -> float:
        """Joint 3's rotary inertia in the source [kg m²]."""
        return ThreeRArmParams().hub_inertias[2]

    @property
    def stator_inertia(self) -> float:
        """Rotary inertia of joint 3's housing on link 2's tip about joint 3's axis [kg m²]."""
        return self.stator_fraction * self.source_joint3_inertia

    def plant_parameters(self) -> ThreeRArmParams:
        """The arm's parameters as this set-up reads them: the published values with hub 3 =
        the rotor share of joint 3 and the hub reading of ``isotropic_hubs``."""
        j = ThreeRArmParams().hub_inertias
        axial = (j[0], j[1], j[2] * (1.0 - self.stator_fraction))
        share = AXIAL_READING_TRANSVERSE_SHARE
        return ThreeRArmParams(
            hub_inertias=axial,
            hub_transverse_inertias=None if self.isotropic_hubs else tuple(share * x for x in axial),
            gravity=self.gravity)

    def arm_spec(self, error: ModelError | None = None, discretisation: str = "amm",
                 count: int | None = None):
        """The arm's chain (:class:`flexexu.reference.lagrange.ChainSpec`): the plant's
        parameters, scaled by ``error``, with the joint-3 housing as the body fixed at link
        2's tip. The Exudyn plant and the controller model are both built from it."""
        error = error if error is not None else ModelError()
        count = self.controller_modes if count is None else count
        params = self.plant_parameters().scaled(error.mass_factor, error.stiffness_factor)
        spec = three_r_arm_spec(params, discretisation, count, spatial=True)
        if self.stator_inertia > 0.0:
            js = tuple(v * error.mass_factor for v in self.stator_inertia_tensor)
            link2 = FlexibleLink(params.link_beam, discretisation, count,
                                 tip=RigidBody(0.0, (0.0, 0.0, 0.0), js))
            spec = spec.with_link(1, link2)
        return spec

    def solver(self) -> ArmSolverSettings:
        """Exudyn solver settings with this step."""
        from flexexu.plant.spatial import ArmSolverSettings

        return ArmSolverSettings(step_size=self.step_size)

    def controller_model(self, error: ModelError | None = None, shapes_from=None):
        """The Lagrangian controller model (a :class:`flexexu.reference.lagrange.ChainModel`).

        Parameters
        ----------
        error : ModelError, optional
            Scaled masses and stiffness (default exact).
        shapes_from : ChainModel, optional
            Reuse this model's shape functions (pass the exact model for an erroneous one,
            so both share the flexible coordinates; with uniformly scaled masses the
            clamped–mass shapes are the same anyway).
        """
        return build_model(self.arm_spec(error, "amm", self.controller_modes), shapes_from)


def build_plant(setup: ClosedLoopSetup, joint_angles) -> Arm3DModel:
    """The Exudyn plant at rest in static equilibrium under gravity at ``joint_angles``.

    Built from :meth:`ClosedLoopSetup.arm_spec` (the housing on link 2's tip included) by
    :func:`flexexu.plant.spatial.build_arm_at_rest`: joints locked, solved statically,
    unlocked, so the first :func:`flexexu.plant.spatial.simulate_arm` starts from the sagged
    equilibrium at rest and a law that compensates gravity starts without a transient.
    """
    from flexexu.plant.spatial import build_arm_at_rest

    if not isinstance(setup, ClosedLoopSetup):
        raise InputError(f"setup = {setup!r} must be a ClosedLoopSetup")  # noqa: TRY004
    return build_arm_at_rest(setup.arm_spec(), joint_angles, elements=setup.elements)


class TipProjection:
    """Measured plant state → :class:`flexexu.control.laws.MeasuredState` of the controller model.

    Per flexible link and bending direction (v in the arm's plane, w out of it) the model's
    modal amplitudes q solve ``[ψ(ℓ); ψ'(ℓ)] q = [u; u']`` with the measured tip deflection u
    and slope u' relative to the link's hub frame (least squares with 1 mode); the rates
    likewise. X and Ẋ are the measured payload position and velocity.

    Parameters
    ----------
    model : flexexu.reference.lagrange.ChainModel
        The controller model (AMM, spatial; links 1 and 2 flexible).
    """

    def __init__(self, model) -> None:
        self.model = model
        self.maps = []
        for link in (1, 2):
            bases = model.bases[link]
            if bases[0] is None or bases[1] is None:
                raise InputError("TipProjection needs a spatial model with flexible links 2, 3")
            for basis in bases:
                end = np.array([basis.beam.length])
                tip = np.vstack([basis.evaluate(end, 0), basis.evaluate(end, 1)])
                self.maps.append(np.linalg.pinv(tip))
        # all maps in one matrix on the links' stacked measurements (see flexible):
        # per link [u_y, u_z, s_y, s_z, u̇_y, u̇_z, ṡ_y, ṡ_z]; rows: q_f, then q̇_f
        sizes = [p.shape[0] for p in self.maps]
        nf = sum(sizes)
        big = np.zeros((2 * nf, 8 * len(self.maps) // 2))
        row = 0
        for k, p in enumerate(self.maps):
            link, d = divmod(k, 2)
            col = 8 * link + d
            for rate in (0, 1):
                r = row + rate * nf
                big[r:r + p.shape[0], col + 4 * rate] = p[:, 0]      # deflection (rate)
                big[r:r + p.shape[0], col + 4 * rate + 2] = p[:, 1]  # slope (rate)
            row += p.shape[0]
        self._stacked = big
        self._nf = nf

    def flexible(self, state: ArmState) -> tuple[np.ndarray, np.ndarray]:
        """(q_f, q̇_f) of the controller model from a plant state (one product of the
        stacked maps with the links' tip deflections, slopes and their rates)."""
        m = np.concatenate([a for lk in state.links[:2] for a in (
            lk.deflection, lk.slope, lk.deflection_rate, lk.slope_rate)])
        out = self._stacked @ m
        return out[:self._nf], out[self._nf:]

    def __call__(self, t: float, state: ArmState) -> MeasuredState:
        qf, qfd = self.flexible(state)
        return MeasuredState.from_arrays(t, _frozen(state.joint_angles), _frozen(state.joint_rates),
                                         qf, qfd, _frozen(state.tip_position),
                                         _frozen(state.tip_velocity))


def _frozen(a: np.ndarray) -> np.ndarray:
    """``a`` itself if read-only (as :func:`flexexu.plant.spatial.read_arm_state` returns
    them), else a copy: the measured state never aliases an array someone may change."""
    return a if not a.flags.writeable else a.copy()


def make_controller(model, reference, final_joints=None, end_point_target=None,
                    stage2: bool = True, stage2_velocity: str = "end_point",
                    switch_time: float | None = None):
    """The source's controller on a controller model: stage I, then (optionally) stage II.

    Parameters
    ----------
    model : flexexu.reference.lagrange.ChainModel
        Controller model (possibly erroneous).
    reference : callable or array_like
        Desired joints ``reference(t) -> (q, q̇, q̈)`` (with ``end_time``) or a constant pose.
    final_joints : array_like, optional
        q_rd at the end (default ``reference.end`` or the constant pose).
    end_point_target : array_like, optional
        X_d of stage II (default: the model's statically deflected end point at
        ``final_joints``).
    stage2 : bool
        False: stage I all the time (after the move it holds q_rd(T), Ẋd = 0).
    stage2_velocity : {"end_point", "rigid"}
        Velocity in the stage-II damping term: the measured Ẋ (as published) or Jr q̇r.
    switch_time : float, optional
        Default: the reference's end time.

    Returns
    -------
    flexexu.control.laws.Controller
    """
    kp, kv = STAGE1_GAINS
    cm = LagrangeControllerModel(model)
    track = ComputedTorqueController(cm, reference, kp, kv)
    if not stage2:
        return track
    if final_joints is None:
        final_joints = getattr(reference, "end", reference)
    kpx, kvx = STAGE2_GAINS
    end = EndPointController(cm, final_joints, np.array(kpx), np.array(kvx),
                             end_point_target=end_point_target, velocity=stage2_velocity)
    return TwoStageController(track, end, switch_time=switch_time)


# --------------------------------------------------------------------------------------------
# robustness: closed-loop frequency matrix
# --------------------------------------------------------------------------------------------
def _static_coordinates(model, joint_angles) -> np.ndarray:
    qf = static_deflection(model, joint_angles)
    return model.coordinates(joints=joint_angles, flex=qf)


def frequency_matrix(setup: ClosedLoopSetup, error: ModelError, joint_angles):
    """``Ω − 𝓜 ΔΩ`` of Ghosal (2010), L3 (Inman 1989; Theodore & Ghosal 2003) at ``joint_angles`` (static deflection of the exact model).

    Ω from the exact controller model, Ω̂ from the erroneous one (same shapes), 𝓜 from the
    exact one (the derivation assumes exact masses; for a mass error Ω̂ carries it).

    Returns
    -------
    flexexu.reference.lagrange.ClosedLoopFrequencies
        ``eigenvalues[0]`` is the smallest (by real part) [rad²/s²].
    """
    true = setup.controller_model()
    est = setup.controller_model(error, shapes_from=true)
    return closed_loop_frequency_matrix(true, est, _static_coordinates(true, joint_angles))


def closed_loop_rate(setup: ClosedLoopSetup, error: ModelError, joint_angles,
                     stage2: bool = False, stage2_velocity: str = "end_point") -> complex:
    """Rightmost eigenvalue of the linearised closed loop holding ``joint_angles`` [1/s].

    The plant is the exact Lagrangian controller model (continuous time, full state
    measured), the law the stage-I computed torque (or, with ``stage2``, the stage-II law)
    built on the model with ``error``; linearised by central differences about the static
    equilibrium. Unlike the frequency-matrix criterion this keeps the coupling through the
    joint-error dynamics (``ë + Kv ė + Kp e = −α⁻¹ Mrfᵀ ΔΩ q_f`` feeds ``τ'`` back into q_f),
    and it is what the Exudyn simulations follow (see the tests).
    """
    true = setup.controller_model()
    est = true if error.exact else setup.controller_model(error, shapes_from=true)
    pose = np.asarray(joint_angles, dtype=float)
    ctl = make_controller(est, pose, final_joints=pose, stage2=stage2,
                          stage2_velocity=stage2_velocity, switch_time=0.0)
    n = true.n
    y0 = np.concatenate([_static_coordinates(true, pose), np.zeros(n)])

    def rhs(y):
        q, qd = y[:n], y[n:]
        state = MeasuredState(1.0, q[:3], qd[:3], q[3:], qd[3:], true.tool_position(q),
                              true.tool_velocity(q, qd))
        return np.concatenate([qd, true.accelerations(q, qd, ctl(state))])

    jac = np.zeros((2 * n, 2 * n))
    eps = 1e-7
    for i in range(2 * n):
        dy = np.zeros(2 * n)
        dy[i] = eps
        jac[:, i] = (rhs(y0 + dy) - rhs(y0 - dy)) / (2.0 * eps)
    ev = np.linalg.eigvals(jac)
    return complex(ev[np.argmax(ev.real)])


@dataclass(frozen=True)
class FrequencySweep:
    """Smallest eigenvalue of ``Ω − 𝓜 ΔΩ`` over a sweep of the stiffness estimate.

    Attributes
    ----------
    stiffness_factors : numpy.ndarray
        k̂/k of the controller model.
    mass_factor : float
        Its mass factor.
    min_eigenvalue : numpy.ndarray
        Real part of the smallest eigenvalue per factor [rad²/s²].
    predicted_growth_rate : numpy.ndarray
        √(−λ_min) where λ_min < 0, else 0 [1/s].
    coupling_max_eigenvalue : float
        Largest eigenvalue of 𝓜 (the factor by which a frequency over-estimate is amplified).
    threshold : float or None
        Largest stiffness factor of the sweep's stable side before the first unstable one,
        refined by bisection (None if the whole sweep has one sign).
    joint_angles : numpy.ndarray
    """

    stiffness_factors: np.ndarray
    mass_factor: float
    min_eigenvalue: np.ndarray
    predicted_growth_rate: np.ndarray
    coupling_max_eigenvalue: float
    threshold: float | None
    joint_angles: np.ndarray


def stiffness_sweep(setup: ClosedLoopSetup, stiffness_factors, joint_angles,
                    mass_factor: float = 1.0) -> FrequencySweep:
    """λ_min(Ω − 𝓜 ΔΩ) for controller models with EI scaled by each factor.

    Parameters
    ----------
    setup : ClosedLoopSetup
    stiffness_factors : array_like
        k̂/k values, > 0.
    joint_angles : array_like
        Pose (3,) [rad].
    mass_factor : float
        Mass factor of the model (1: the published derivation; 0.75: Case 2's).
    """
    factors = np.array([require_positive("stiffness_factors[i]", f)
                        for f in np.atleast_1d(stiffness_factors)], dtype=float)
    true = setup.controller_model()
    q = _static_coordinates(true, joint_angles)

    def lam(f: float) -> float:
        est = setup.controller_model(ModelError(mass_factor, f), shapes_from=true)
        return float(closed_loop_frequency_matrix(true, est, q).eigenvalues[0].real)

    values = np.array([lam(f) for f in factors])
    cl = closed_loop_frequency_matrix(true, true, q)
    coupling = float(np.max(np.linalg.eigvals(cl.coupling).real))
    threshold = None
    order = np.argsort(factors)
    fs, vs = factors[order], values[order]
    for a, b, va, vb in zip(fs[:-1], fs[1:], vs[:-1], vs[1:]):
        if va > 0.0 >= vb:
            lo, hi = a, b
            for _ in range(30):
                mid = 0.5 * (lo + hi)
                if lam(mid) > 0.0:
                    lo = mid
                else:
                    hi = mid
            threshold = 0.5 * (lo + hi)
            break
    return FrequencySweep(factors, float(mass_factor), values,
                          np.sqrt(np.maximum(-values, 0.0)), coupling, threshold,
                          np.asarray(joint_angles, dtype=float))


# --------------------------------------------------------------------------------------------
# robustness: simulated growth on the Exudyn plant
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GrowthResult:
    """Growth or decay of the flexible coordinates while the stage-I law holds a pose.

    Attributes
    ----------
    stiffness_factor, mass_factor : float
        Controller model errors.
    growth_rate : float
        Slope of log(envelope) of the tip deflections' deviation from the static sag, fitted
        over the run's complete 0.05 s windows [1/s]; for a diverged run over those before
        the stop, +inf if fewer than 3 windows were completed.
    diverged : bool
        The plant's solve failed or the deflection exceeded 0.5 m (the run stopped there).
    end_time : float
        Last simulated time [s].
    envelope : numpy.ndarray
        (windows,) max ``|deviation|`` per window [m].
    window_times : numpy.ndarray
        Window centres [s].
    """

    stiffness_factor: float
    mass_factor: float
    growth_rate: float
    diverged: bool
    end_time: float
    envelope: np.ndarray = field(repr=False)
    window_times: np.ndarray = field(repr=False)


def hold_growth(parameters: dict) -> GrowthResult:
    """Hold a pose on the Exudyn plant with a mis-estimated stage-I law; measure growth.

    The parameter function of :func:`simulation_sweep` (module level so that the worker
    processes can import it).

    Parameters
    ----------
    parameters : dict
        ``stiffness_factor`` (required); optional ``mass_factor`` (1.0), ``duration`` [s]
        (0.6), ``elements`` (2), ``stator_fraction`` (0.5), ``isotropic_hubs`` (False),
        ``joint_angles`` (the helix
        start), ``kick`` — an initial joint-3 torque pulse [N m] over the first 10 ms
        (2.0) that excites the flexible modes. The sweep adds ``functionData``, which may
        hold any of these.

    Returns
    -------
    GrowthResult

    Raises
    ------
    InputError
        Bad parameters or a run beyond :mod:`flexexu.limits` (never counted as diverged).
    """
    from flexexu.plant.spatial import read_arm_state, simulate_arm

    p = dict(parameters.get("functionData", {}))
    p.update({k: v for k, v in parameters.items() if k != "functionData"})
    kf = float(p["stiffness_factor"])
    mf = float(p.get("mass_factor", 1.0))
    duration = float(p.get("duration", 0.6))
    setup = ClosedLoopSetup(elements=int(p.get("elements", 2)),
                            stator_fraction=float(p.get("stator_fraction", 0.5)),
                            isotropic_hubs=bool(p.get("isotropic_hubs", False)))
    if "joint_angles" in p:
        pose = np.asarray(p["joint_angles"], dtype=float)
    else:
        pose = HelixJointReference(HelixTask()).start
    kick = float(p.get("kick", 2.0))
    steps = require_steps(duration, setup.step_size, end_name="duration")  # before any work
    true = setup.controller_model()
    est = setup.controller_model(ModelError(mf, kf), shapes_from=true)
    law = make_controller(est, pose, stage2=False)
    measure = TipProjection(est)
    model = build_plant(setup, pose)
    sag = np.concatenate([lk.deflection for lk in read_arm_state(model).links])
    times, devs = [], []

    def torque(t, state):
        dev = np.concatenate([lk.deflection for lk in state.links]) - sag
        times.append(t)
        devs.append(float(np.max(np.abs(dev))))
        if not np.isfinite(devs[-1]) or devs[-1] > 0.5:
            raise SolverError(f"tip deflection {devs[-1]:.3g} m at t = {t:.4g} s")
        tau = law(measure(t, state))
        if t < 0.01:
            tau = tau + np.array([0.0, 0.0, kick])
        return tau

    diverged = False
    try:  # records only the start and the end: one record period = the whole run
        simulate_arm(model, duration, torque_law=torque, solver=setup.solver(),
                     record_every=steps, quiet=True)
    except SolverError:  # the solve failed or the deflection limit stopped it (an
        diverged = True  # InputError, e.g. a limit of flexexu.limits, is raised, not counted)
    t = np.asarray(times)
    d = np.asarray(devs)
    # envelope over windows of 0.05 s after the kick
    edges = np.arange(0.02, (t[-1] if t.size else 0.0) + 1e-12, 0.05)
    env, centres = [], []
    for a, b in itertools.pairwise(edges):
        sel = (t >= a) & (t < b)
        if np.any(sel):
            env.append(float(np.max(d[sel])))
            centres.append(0.5 * (a + b))
    env, centres = np.asarray(env), np.asarray(centres)
    if env.size >= 3 and np.all(env > 0):  # a diverged run: its growth up to the stop
        rate = float(np.polyfit(centres, np.log(env), 1)[0])
    else:
        rate = math.inf if diverged else math.nan
    return GrowthResult(kf, mf, rate, diverged, float(t[-1]) if t.size else 0.0, env, centres)


#: Modules the fork server of :func:`simulation_sweep` imports before it forks the workers:
#: ``flexexu.analysis._sweep_warmup`` imports what :func:`hold_growth` uses and runs one short
#: hold, so no worker pays the first-case costs (imports, compiled controller terms).
SWEEP_WORKER_MODULES = ("flexexu.analysis._sweep_warmup",)


def start_sweep_workers(wait: bool = False) -> None:
    """Start the fork server of :func:`simulation_sweep` now, in the background (it imports and
    warms up while this process goes on; with ``wait``, return when it is ready): call it
    early in a script that sweeps later, so the first sweep's worker start-up overlaps with
    other work. Later sweeps of this process reuse the same fork server."""
    from flexexu.plant.spatial_run import start_worker_server

    start_worker_server(SWEEP_WORKER_MODULES, wait=wait)


def simulation_sweep(stiffness_factors, mass_factor: float = 1.0, processes: int = 2,
                     use_mpi: bool = False, **function_data) -> list[GrowthResult]:
    """:func:`hold_growth` for several stiffness factors in parallel worker processes.

    Parameters
    ----------
    stiffness_factors : sequence of float
        k̂/k of the controller model, > 0.
    mass_factor : float
        Its mass factor.
    processes : int
        Processes computing cases on this machine, >= 1, this one included (it runs cases
        while the workers start: :func:`flexexu.plant.spatial.parameter_variation`); 1 runs
        serially.
    use_mpi : bool
        Use mpi4py's MPIPoolExecutor (launch with ``mpiexec -n N python -m mpi4py.futures
        script.py``; module docstring).
    **function_data
        Further :func:`hold_growth` parameters (duration, elements, stator_fraction, …).

    Returns
    -------
    list of GrowthResult
        In the order of ``stiffness_factors``.
    """
    from flexexu.plant.spatial import parameter_variation

    factors = [require_positive("stiffness_factors[i]", f) for f in stiffness_factors]
    data = dict(function_data, mass_factor=float(mass_factor))
    values = parameter_variation(hold_growth, {"stiffness_factor": list(factors)},
                                 processes=processes, use_mpi=use_mpi, function_data=data,
                                 preload=SWEEP_WORKER_MODULES)
    by_factor = {v.stiffness_factor: v for v in values}
    return [by_factor[float(f)] for f in factors]
