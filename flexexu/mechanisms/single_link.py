"""Slewing single flexible link: a rest-to-rest slew with the two-stage controller (Ghosal
2010, L1, Fig. 11 and L3).

Plant (Exudyn, :func:`plant_chain`, a :class:`flexexu.chain.Chain`): a hub of rotary inertia
``hub_inertia`` turning about a vertical axis (horizontal plane: no gravity in the plane of
motion, so ``Gr = 0`` and the static deflection ``qfd = 0``), a uniform link of ANCF cable
elements clamped to it, and a point payload at the link end. Defaults
(:class:`SingleLinkParameters`) are the link of the 3R example, Ghosal (2010), L3:
ℓ = 1 m, ρA = 0.331 kg/m, EI = 1165.4916 N m², hub 3.275 kg m², payload 0.1 kg.

Controller (:mod:`flexexu.control.stage2`; the controller's model is the in-house Lagrangian
model with clamped–mass assumed modes built from the plant's chain, :func:`controller_model`;
its flexible coordinates are estimated from the ANCF nodes by
:class:`flexexu.control.estimation.FlexibleCoordinateEstimator`):

* stage I, ``0 <= t < move_time``: computed torque ``τ = α τ' + β`` tracking a cycloidal
  rest-to-rest move of the hub by ``angle`` (Ghosal 2010, L3, gains Kp = 64, Kv = 32);
* stage II, ``t >= move_time`` (``stage2=True``): end-point control with one of the laws of
  :data:`flexexu.control.stage2.STAGE2_LAWS` (default ``strain``; ``spec`` is the published
  law as written, which the tip's non-collocation destabilises). ``stage2=False`` keeps the
  stage-I law (the hub is held at the target, the link vibrates in its undamped zero
  dynamics).

:func:`stage2_analysis` linearises each law on the Lagrangian model
(:mod:`flexexu.analysis.stage2`); every :func:`run` reports the prediction beside the measured
decay rate (``flexexu validate --only single_link_residual`` compares them).

Python: ``run(law="strain")`` returns a :class:`SingleLinkResult`; command line:
``flexexu run single-link --stage2 on --law spec --out results/sl``.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexexu._checks import (
    require_finite,
    require_int_at_least,
    require_nonnegative,
    require_steps,
    require_positive,
)
from flexexu.analysis.stage2 import (
    Stage2Analysis,
    closed_loop_eigenvalues,
    first_bending_mode,
    input_gains,
)
from flexexu.beam import BeamProperties, TipBody
from flexexu.chain import Chain, FlexibleLink, Joint, PointBody
from flexexu.control.estimation import (
    FlexibleCoordinateEstimator,
    PlantSensor,
    link_frame_deflection,
)
from flexexu.control.stage2 import (
    STAGE2_LAWS,
    STAGE2_MEASUREMENT,
    SampledLaw,
    lagrange_sensor,
    make_controller,
)
from flexexu.control.trajectory import RestToRest
from flexexu.animation import offer
from flexexu.errors import InputError
from flexexu.mechanisms.scenes import slewing_link_scene
from flexexu.reference.lagrange import build_model, spec_from_chain
from flexexu.results import Series, TimeResponse, explain_nulls, json_text

__all__ = [
    "RESIDUAL_WINDOW",
    "SingleLinkParameters",
    "SingleLinkResult",
    "add_arguments",
    "cli",
    "controller_model",
    "plant_chain",
    "run",
    "stage2_analysis",
]

RESIDUAL_WINDOW = 0.5  # s: residual vibration = max |tip deflection| over the last 0.5 s


@dataclass(frozen=True)
class SingleLinkParameters:
    """The hub–link–payload system (defaults: the link of the 3R example, Ghosal 2010, L3).

    Parameters
    ----------
    length : float
        Link length ℓ [m] (1.0).
    rhoA : float
        Mass per length [kg/m] (0.331).
    EI : float
        Bending stiffness [N m²] (1165.4916).
    EA : float
        Axial stiffness of the ANCF plant [N] (1e7; the Lagrangian model is inextensible).
    hub_inertia : float
        Hub rotary inertia about the joint axis [kg m²] (3.275).
    payload_mass : float
        Point payload at the link end [kg] (0.1).
    payload_inertia : float
        Payload rotary inertia about its centre, which is at the link end [kg m²] (0).
    """

    length: float = 1.0
    rhoA: float = 0.331
    EI: float = 1165.4916
    EA: float = 1.0e7
    hub_inertia: float = 3.275
    payload_mass: float = 0.1
    payload_inertia: float = 0.0

    def __post_init__(self) -> None:
        for name in ("length", "rhoA", "EI", "EA"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        for name in ("hub_inertia", "payload_mass", "payload_inertia"):
            object.__setattr__(self, name, require_nonnegative(name, getattr(self, name)))

    @property
    def beam(self) -> BeamProperties:
        """The link as :class:`flexexu.beam.BeamProperties`."""
        return BeamProperties(self.length, self.rhoA, self.EI, self.EA)

    @property
    def tip_body(self) -> TipBody:
        """The payload on (deflection, slope) at the link end (centre at the end: MDp = 0)."""
        return TipBody(mass=self.payload_mass, inertia=self.payload_inertia)

    @property
    def rigid_inertia(self) -> float:
        """Inertia of the rigid system about the joint, J + ρAℓ³/3 + Mp ℓ² + Jp [kg m²]."""
        l = self.length
        return self.hub_inertia + self.rhoA * l**3 / 3.0 + self.payload_mass * l**2 + self.payload_inertia


def plant_chain(params: SingleLinkParameters, elements: int = 4, torque=0.0,
                bending_damping: float = 0.0) -> Chain:
    """The Exudyn plant as a one-link :class:`flexexu.chain.Chain` (hub at the origin, link
    along +x at t = 0).

    Parameters
    ----------
    params : SingleLinkParameters
    elements : int
        ANCF cable elements, >= 1.
    torque : float or callable
        Joint torque ``τ(t)`` [N m] evaluated by the solver (open-loop runs); controller
        torques are given to :func:`flexexu.plant.runner.simulate` instead.
    bending_damping : float
        ANCF bending (curvature-rate) damping [N m² s], >= 0.
    """
    link = FlexibleLink.from_beam(params.beam, elements=require_int_at_least("elements", elements, 1),
                                  bending_damping=bending_damping)
    joint = Joint(hub_inertia=params.hub_inertia, torque=torque)
    tip = PointBody(mass=params.payload_mass, inertia=params.payload_inertia)
    return Chain(links=(link,), joints=(joint,), tip_bodies=(tip,))


def controller_model(params: SingleLinkParameters, modes: int = 3, stiffness_damping: float = 0.0):
    """The Lagrangian model of the slewing link with ``modes`` clamped–mass assumed modes,
    built from the same :class:`flexexu.chain.Chain` as the Exudyn plant (:func:`plant_chain`,
    :func:`flexexu.reference.lagrange.spec_from_chain`): the controller's model, and the plant
    of :func:`stage2_analysis`.

    Parameters
    ----------
    params : SingleLinkParameters
    modes : int
        Assumed modes, >= 1.
    stiffness_damping : float
        Stiffness-proportional damping β [s], >= 0 (the plant chain's bending damping β EI),
        for the stability scans.
    """
    beta = require_nonnegative("stiffness_damping", stiffness_damping)
    chain = plant_chain(_check_params(params), bending_damping=beta * params.EI)
    return build_model(spec_from_chain(chain, "amm", require_int_at_least("modes", modes, 1),
                                       name="slewing-link"))


# ---------------------------------------------------------------------------- linear analysis
def stage2_analysis(params: SingleLinkParameters | None = None, law: str = "spec",
                    kp_x: float = 100.0, kv_x: float = 40.0, strain_gain: float = 0.02,
                    modes: int = 3, period: float | None = None, structural_damping: float = 0.0,
                    kp: float = 64.0, kv: float = 32.0, final_angle: float = 1.0,
                    integrator_step: float | None = None,
                    spectral_radius: float = 0.7) -> Stage2Analysis:
    """Linearise the closed loop of a stage-II law at rest at the target (model = plant).

    The plant is the Lagrangian model of :func:`controller_model` (``modes`` assumed modes,
    optional stiffness-proportional damping giving ``structural_damping`` = ζ1 on the first
    clamped mode), the law is the real controller object
    (:func:`flexexu.control.stage2.make_controller`) fed by
    :func:`flexexu.control.stage2.lagrange_sensor`; the linear algebra is
    :mod:`flexexu.analysis.stage2` (continuous, exact ZOH over ``period``, or with
    ``integrator_step`` Exudyn's generalized-α recurrence with ρ∞ = ``spectral_radius``).

    Parameters
    ----------
    params : SingleLinkParameters, optional
    law : str
        One of :data:`flexexu.control.stage2.STAGE2_LAWS` or "off".
    kp_x, kv_x, strain_gain, kp, kv : float
        Gains (see :func:`flexexu.control.stage2.make_controller`).
    modes : int
        Assumed modes of the plant/controller model.
    period : float or None
        ZOH period [s].
    structural_damping : float
        ζ1 >= 0.
    final_angle : float
        Target hub angle [rad] (the result does not depend on it: the joint axis is vertical).
    integrator_step : float, optional
        Exudyn step h [s] (P must be a multiple); None: exact ZOH of the continuous plant.
    spectral_radius : float
        ρ∞ of the generalized-α plant (with ``integrator_step``).

    Returns
    -------
    Stage2Analysis
    """
    p = _check_params(params)
    if law not in STAGE2_LAWS + ("off",):
        raise InputError(f"law = {law!r} is unknown; allowed: {', '.join(STAGE2_LAWS + ('off',))}")
    zeta = require_nonnegative("structural_damping", structural_damping)
    base = controller_model(p, modes)
    omega1 = float(base.bases[0][0].info["omega_rad_s"][0])
    model = controller_model(p, modes, 2.0 * zeta / omega1) if zeta > 0 else base
    n = model.n
    final = require_finite("final_angle", final_angle)
    ref = RestToRest(final - 1.0, final, 1.0)  # ends at t = 1: t = 2 is stage II, at rest
    if law == "off":
        ctl = make_controller(model, ref, stage2=False, kp=kp, kv=kv)
    else:
        ctl = make_controller(model, ref, True, law, kp, kv, kp_x, kv_x, strain_gain)
    measure = lagrange_sensor(model, STAGE2_MEASUREMENT[law])
    x0 = np.zeros(2 * n)
    x0[0] = final
    gains = input_gains(lambda x: float(ctl(measure(2.0, x[:n], x[n:]))[0]), x0)
    M = model.mass_matrix(model.coordinates([final]))
    K = model.K.copy()
    s, V = closed_loop_eigenvalues(M, K, model.damping_matrix.copy(), gains, period,
                                   integrator_step, spectral_radius)
    mode1, freq = first_bending_mode(s, V, M, K, omega1, period)
    return Stage2Analysis(law, float(kp_x), float(kv_x), float(strain_gain), p.hub_inertia,
                          period, zeta, s, mode1, freq, float(np.max(s.real)))


def _check_params(params) -> SingleLinkParameters:
    p = params if params is not None else SingleLinkParameters()
    if not isinstance(p, SingleLinkParameters):
        raise InputError(f"params = {params!r} must be a SingleLinkParameters")
    return p


# ---------------------------------------------------------------------------- run
class SingleLinkResult(TimeResponse):
    """A slew of the single flexible link on the Exudyn plant (a
    :class:`flexexu.results.TimeResponse`).

    Series (at the output times ``t`` [s], also as attributes):

    * ``hub_angle``, ``hub_reference`` — hub angle and desired angle [rad];
    * ``tip_deflection`` — tip deflection relative to the rigid link (hub) frame [m];
    * ``qf_estimate`` — (nt, n_f) the controller model's flexible coordinates estimated from
      the plant;
    * ``held_torque`` — torque acting at each output time [N m].

    ``info`` (also as attributes):

    * ``settings`` — move, controller and solver settings (dict);
    * ``analysis`` — :class:`flexexu.analysis.stage2.Stage2Analysis`, the linearised prediction
      for the law used after the move: the Lagrangian model under Exudyn's generalized-α
      recurrence with the torque held over the control period;
    * ``law_analyses`` — the same prediction for every stage-II law and "off";
    * ``torque_times``, ``torques`` — (K,) sampled torques [s], [N m] (held until the next);
    * ``exudyn`` — the Exudyn run's settings and counters (``steps``, ``wall_time`` [s], ...);
    * ``wall_time`` — wall-clock time of the whole run [s].

    ``description`` is the :class:`SingleLinkParameters`.
    """

    @property
    def parameters(self) -> SingleLinkParameters:
        """The simulated parameters (the ``description``)."""
        return self.description

    @property
    def residual_tip_vibration(self) -> float:
        """Largest ``|tip deflection|`` over the last :data:`RESIDUAL_WINDOW` s [m]."""
        keep = self.t >= self.t[-1] - RESIDUAL_WINDOW - 1e-12
        return float(np.max(np.abs(self.tip_deflection[keep])))

    def vibration_at_switch(self) -> float:
        """Largest ``|tip deflection|`` over one first-mode period after the end of the move [m]."""
        t0 = self.settings["move_time_s"]
        per = 2.0 * math.pi / self.settings["mode1_rad_s"]
        keep = (self.t >= t0) & (self.t <= t0 + per)
        return float(np.max(np.abs(self.tip_deflection[keep])))

    def decay_rate(self) -> float:
        """Decay rate of the tip vibration after the move [1/s] (> 0 decays, < 0 grows).

        Slope of log(max ``|v|`` per first-mode period) against time, fitted from the switch
        until the amplitude falls below 3 % of its first value (from about 0.5 % down the slow
        settling of the hub's rigid loop bends the link quasi-statically and takes over) or to
        the end; NaN with fewer than 3 periods."""
        t0 = self.settings["move_time_s"]
        per = 2.0 * math.pi / self.settings["mode1_rad_s"]
        edges = np.arange(t0, self.t[-1] - per + 1e-12, per)
        mid, amp = [], []
        for a in edges:
            keep = (self.t >= a) & (self.t < a + per)
            if np.any(keep):
                mid.append(a + 0.5 * per)
                amp.append(np.max(np.abs(self.tip_deflection[keep])))
        if len(amp) < 3:
            return math.nan
        amp = np.maximum(np.asarray(amp), 1e-300)
        below = np.nonzero(amp < 3e-2 * amp[0])[0]
        stop = max(3, int(below[0])) if below.size else len(amp)
        return -float(np.polyfit(np.asarray(mid[:stop]), np.log(amp[:stop]), 1)[0])

    def summary(self) -> dict:
        """Numbers of the run (JSON-ready; a null is explained in ``"nulls"``)."""
        p, s = self.parameters, self.settings
        err = self.hub_angle - self.hub_reference
        return explain_nulls({
            "model": "single-link",
            "stage2": "on" if s["stage2"] else "off",
            "stage2_law": s["law"] if s["stage2"] else "off",
            "residual_tip_vibration_m": self.residual_tip_vibration,
            "residual_window_s": RESIDUAL_WINDOW,
            "tip_vibration_at_switch_m": self.vibration_at_switch(),
            "peak_tip_deflection_m": float(np.max(np.abs(self.tip_deflection))),
            "measured_decay_rate_1_s": self.decay_rate(),
            "predicted_mode1_decay_rate_1_s": self.analysis.mode1_decay_rate,
            "predicted_stable": self.analysis.stable,
            "max_joint_error_deg": float(np.degrees(np.max(np.abs(err)))),
            "final_joint_error_deg": float(np.degrees(err[-1])),
            "max_abs_torque_Nm": float(np.max(np.abs(self.torques))) if self.torques.size else 0.0,
            "wall_time_s": self.wall_time,
            "exudyn_wall_time_s": float(self.exudyn["wall_time"]),
            "exudyn_steps": int(self.exudyn.get("steps", 0)),
            "settings": s,
            "analysis": self.analysis.as_dict(),
            "stage2_laws_linearised": {
                name: {"mode1_decay_rate_1_s": a.mode1_decay_rate,
                       "spectral_abscissa_1_s": a.spectral_abscissa, "stable": a.stable}
                for name, a in self.law_analyses.items()},
            "parameters": {"length_m": p.length, "rhoA_kg_m": p.rhoA, "EI_N_m2": p.EI,
                           "EA_N": p.EA, "hub_inertia_kg_m2": p.hub_inertia,
                           "payload_mass_kg": p.payload_mass,
                           "payload_inertia_kg_m2": p.payload_inertia},
        }, {"measured_decay_rate_1_s": "fewer than 3 mode-1 periods between the end of the "
                                       "move and the end time: no envelope to fit"})


def run(params: SingleLinkParameters | None = None, angle: float = 1.0, move_time: float = 0.5,
        end_time: float = 2.0, stage2: bool = True, law: str = "strain", elements: int = 4,
        modes: int = 3, kp: float = 64.0, kv: float = 32.0, kp_x: float = 100.0,
        kv_x: float = 40.0, strain_gain: float = 0.02, control_period: float | None = 1e-3,
        step: float = 2.5e-4, spectral_radius: float = 0.7,
        output_interval: float = 1e-3) -> SingleLinkResult:
    """Slew the hub by ``angle`` in ``move_time`` and run stage II (or not) until ``end_time``.

    Parameters
    ----------
    params : SingleLinkParameters, optional
    angle : float
        Hub rotation [rad] (cycloidal rest-to-rest from 0).
    move_time : float
        Duration of the move = switch time [s], > 0.
    end_time : float
        Simulated time [s], > move_time.
    stage2 : bool
        Switch to end-point control at ``move_time``.
    law : str
        Stage-II law, one of :data:`STAGE2_LAWS`.
    elements : int
        ANCF elements of the plant.
    modes : int
        Assumed modes of the controller model.
    kp, kv, kp_x, kv_x, strain_gain : float
        Controller gains (:func:`make_controller`).
    control_period : float or None
        Controller period [s] (torque held over it); None: every step.
    step : float
        Exudyn time step [s].
    spectral_radius : float
        Generalized-α ρ∞.
    output_interval : float
        Sampling of the recorded series [s].

    Returns
    -------
    SingleLinkResult
    """
    from flexexu.plant.runner import simulate

    wall0 = time.perf_counter()
    p = _check_params(params)
    angle = require_finite("angle", angle)
    move_time = require_positive("move_time", move_time)
    end_time = require_positive("end_time", end_time)
    if end_time <= move_time:
        raise InputError(f"end_time = {end_time!r} must exceed move_time = {move_time!r}")
    require_steps(end_time, step)
    require_int_at_least("elements", elements, 1)
    if law not in STAGE2_LAWS:
        raise InputError(f"law = {law!r} is unknown; allowed: {', '.join(STAGE2_LAWS)}")
    ref = RestToRest(0.0, angle, move_time)
    model = controller_model(p, modes)
    omega1 = float(model.bases[0][0].info["omega_rad_s"][0])
    sample = max(require_positive("step", step), require_positive("output_interval", output_interval))
    if sample > 0.5 * math.pi / omega1:  # the vibration measures need samples inside one period
        raise InputError(f"step = {step!r} (output_interval = {output_interval!r}) must be <= a "
                         f"quarter of the first-mode period, {0.5 * math.pi / omega1:.3g} s")
    ctl = make_controller(model, ref, stage2, law, kp, kv, kp_x, kv_x, strain_gain)
    measurement = STAGE2_MEASUREMENT[law if stage2 else "off"]
    plants = []  # the Exudyn model, handed to the sensor at the first sample

    def sensor_factory(plant):
        plants.append(plant)
        return PlantSensor(FlexibleCoordinateEstimator(plant, model), end_point=measurement)

    sampled = SampledLaw(ctl, sensor_factory, control_period)
    res = simulate(plant_chain(p, elements), end_time, step=step, output_interval=output_interval,
                   spectral_radius=spectral_radius, controller=sampled)
    t = res.t
    defl = link_frame_deflection(plants[0], res.coordinates, res.velocities)
    qf, _ = FlexibleCoordinateEstimator(plants[0], model).estimate_series(res.coordinates,
                                                                          res.velocities)
    ts, taus = sampled.history()
    # the prediction on the recurrence the run realises: generalized-α steps h, torque held
    # over the controller period (exact ZOH if the period is not a multiple of h)
    period = step if control_period is None else control_period
    multiple = abs(round(period / step) * step - period) <= 1e-9 * period
    side = {name: stage2_analysis(p, name, kp_x, kv_x, strain_gain, modes, period, 0.0, kp, kv,
                                  angle, step if multiple else None, spectral_radius)
            for name in STAGE2_LAWS + ("off",)}
    settings = {"angle_rad": angle, "move_time_s": move_time, "end_time_s": round(float(t[-1]), 9),
                "stage2": bool(stage2), "law": law, "elements": int(elements), "modes": int(modes),
                "kp": kp, "kv": kv, "kp_x": kp_x, "kv_x": kv_x, "strain_gain_s": strain_gain,
                "control_period_s": control_period, "step_s": res.settings["step"],
                "spectral_radius": spectral_radius, "mode1_rad_s": omega1}
    series = {
        "hub_angle": Series(res.joint_angles[:, 0], "rad", "hub angle θ"),
        "hub_reference": Series(np.asarray(ref.position(t), dtype=float), "rad", "θ reference"),
        "tip_deflection": Series(defl.tip_deflection, "m", "tip deflection in the hub frame"),
        "qf_estimate": Series(qf, "-", "controller-model flexible coordinates (estimated)"),
        "held_torque": Series(sampled.held_at(t)[:, 0], "N m", "hub torque (held)"),
    }
    info = {"settings": settings, "analysis": side[law if stage2 else "off"], "law_analyses": side,
            "torque_times": ts, "torques": taus[:, 0] if taus.size else np.zeros(0),
            "exudyn": dict(res.settings, wall_time=float(res.wall_time)),
            "wall_time": time.perf_counter() - wall0}
    return SingleLinkResult(t, series, res.events, p, info)


# ---------------------------------------------------------------------------- CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``flexexu run single-link``."""
    d = SingleLinkParameters()
    parser.add_argument("--stage2", default="on", type=str.lower, choices=("on", "off"),
                        help="on | off (default on)")
    parser.add_argument("--law", default="strain",
                        help="stage-II law: " + " | ".join(STAGE2_LAWS) + " (default strain: the "
                             "rigid-Jacobian end-point law with collocated damping plus root-"
                             "strain-rate feedback; spec, the published law as written, destabilises)")
    parser.add_argument("--angle", type=float, default=1.0, help="hub rotation [rad] (default 1)")
    parser.add_argument("--move-time", type=float, default=0.5, help="move duration [s] (default 0.5)")
    parser.add_argument("--end-time", type=float, default=2.0, help="simulated time [s] (default 2)")
    parser.add_argument("--elements", type=int, default=4, help="ANCF elements (default 4)")
    parser.add_argument("--modes", type=int, default=3, help="controller-model modes (default 3)")
    parser.add_argument("--kp", type=float, default=64.0, help="stage-I Kp [1/s²] (default 64)")
    parser.add_argument("--kv", type=float, default=32.0, help="stage-I Kv [1/s] (default 32)")
    parser.add_argument("--kp-x", type=float, default=100.0, help="stage-II KpX [N/m] (default 100)")
    parser.add_argument("--kv-x", type=float, default=40.0, help="stage-II KvX [N s/m] (default 40)")
    parser.add_argument("--strain-gain", type=float, default=0.02,
                        help="k_s of the strain law [s] (default 0.02)")
    parser.add_argument("--period", type=float, default=1e-3,
                        help="controller period [s] (default 1e-3; 0 = every step)")
    parser.add_argument("--step", type=float, default=2.5e-4, help="Exudyn step [s] (default 2.5e-4)")
    parser.add_argument("--hub-inertia", type=float, default=d.hub_inertia, help="hub inertia [kg m²]")
    parser.add_argument("--payload-mass", type=float, default=d.payload_mass, help="payload [kg]")
    parser.add_argument("--length", type=float, default=d.length, help="link length [m]")
    parser.add_argument("--rhoA", type=float, default=d.rhoA, help="mass per length [kg/m]")
    parser.add_argument("--EI", type=float, default=d.EI, help="bending stiffness [N m²]")


def _write_outputs(result: SingleLinkResult, out: Path, summary: dict) -> list[Path]:
    from flexexu.plotting import new_figure, save_png

    out.mkdir(parents=True, exist_ok=True)
    written = []
    path = out / "summary.json"
    path.write_text(json_text(summary) + "\n")
    written.append(path)
    path = out / "timeseries.csv"
    nf = result.qf_estimate.shape[1]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "hub_angle_rad", "hub_reference_rad", "tip_deflection_m", "torque_Nm"]
                   + [f"qf{i + 1}_estimate" for i in range(nf)])
        for k in range(result.t.size):
            w.writerow([f"{v:.10g}" for v in (result.t[k], result.hub_angle[k], result.hub_reference[k],
                                              result.tip_deflection[k], result.held_torque[k],
                                              *result.qf_estimate[k])])
    written.append(path)
    t0 = result.settings["move_time_s"]
    label = summary["stage2_law"]
    figs = [("hub_angle.png", "hub angle θ [rad]",
             [(result.hub_angle, "θ (Exudyn)"), (result.hub_reference, "θ reference")]),
            ("tip_deflection.png", "tip deflection in the hub frame [mm]",
             [(1e3 * result.tip_deflection, "v(ℓ)")]),
            ("torque.png", "hub torque τ [N m]", [(result.held_torque, "τ (held)")])]
    for name, ylabel, series in figs:
        fig, ax = new_figure(7, 3.4, left=0.8, top=0.35)
        for y, lab in series:
            ax.plot(result.t, y, label=lab, lw=0.9)
        ax.axvline(t0, color="k", lw=0.6, ls=":")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(f"Slewing link, stage II: {label} (switch at {t0:g} s)")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        written.append(save_png(fig, out / name))
    return written


def cli(args: argparse.Namespace) -> int:
    """Run from parsed options; print a summary; write outputs to ``args.out`` if given."""
    params = SingleLinkParameters(length=args.length, rhoA=args.rhoA, EI=args.EI,
                                  hub_inertia=args.hub_inertia, payload_mass=args.payload_mass)
    period = None if args.period == 0 else args.period
    result = run(params, angle=args.angle, move_time=args.move_time, end_time=args.end_time,
                 stage2=args.stage2 == "on", law=args.law, elements=args.elements,
                 modes=args.modes, kp=args.kp, kv=args.kv, kp_x=args.kp_x, kv_x=args.kv_x,
                 strain_gain=args.strain_gain, control_period=period, step=args.step)
    offer(lambda: slewing_link_scene(result.t, result.hub_angle, result.tip_deflection,
                                     params.length, "Single flexible link: slew, then stage II"))
    summary = result.summary()
    written = _write_outputs(result, Path(args.out), summary) if getattr(args, "out", None) else []
    if getattr(args, "json", False):
        print(json_text(summary))
        return 0
    s = summary
    a = s["analysis"]
    print(f"# single flexible link, stage II {s['stage2']} (law {s['stage2_law']}), "
          f"{s['settings']['elements']} ANCF elements, controller model {s['settings']['modes']} modes")
    print(f"residual tip vibration (last {RESIDUAL_WINDOW:g} s) {s['residual_tip_vibration_m']:.3e} m, "
          f"at the switch {s['tip_vibration_at_switch_m']:.3e} m, peak {s['peak_tip_deflection_m']:.3e} m")
    print(f"mode 1 after the move, Re(s) [1/s] (< 0 decays): measured "
          f"{-s['measured_decay_rate_1_s']:+.3f}, linearised {-a['mode1_decay_rate_1_s']:+.3f} "
          f"({'stable' if a['stable'] else 'UNSTABLE'})")
    print("linearised closed loop of each stage-II law after the move (growth rates Re(s) in 1/s, "
          "> 0 grows):")
    print(f"  {'law':<10} {'mode 1':>8} {'largest':>8}  closed loop")
    for k, v in s["stage2_laws_linearised"].items():
        print(f"  {k:<10} {-v['mode1_decay_rate_1_s']:>+8.3g} {v['spectral_abscissa_1_s']:>+8.3g}  "
              f"{'stable' if v['stable'] else 'UNSTABLE'}")
    print(f"joint error: max {s['max_joint_error_deg']:.4f} deg, final {s['final_joint_error_deg']:.2e} deg; "
          f"max |τ| {s['max_abs_torque_Nm']:.4g} N m; wall time {s['wall_time_s']:.2f} s")
    for path in written:
        print(f"# wrote {path}")
    return 0
