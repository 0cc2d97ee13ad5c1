"""Flexible joint: move the link of a motor–spring–link joint to a target angle (Ghosal 2010,
L1, 'Characteristic of a flexible joint').

The plant is the Exudyn flexible joint of :mod:`flexexu.plant.flexible_joint` (motor and link on a
torsion spring, optional gravity on the link; parameters and linear theory in
:mod:`flexexu.flexible_joint`). The link follows a cycloidal rest-to-rest move to ``target``
(or a step with ``move_time = 0``) under a controller of :mod:`flexexu.control.flexible_joint`:

* ``linear``: state feedback from Ackermann's formula on the controllable pair (F, G) with the
  flat-output feedforward (exact without gravity), or
* ``fl``: the feedback-linearising law of Marino & Spong (1986) (exact with gravity),

(``auto``: linear without gravity, fl with gravity), applied once per step (zero-order hold).

Python: ``run(gravity=True, target=1.0)`` returns a :class:`FlexibleJointResult`; command
line: ``flexexu run flexible-joint --gravity on --target 1.0 --out results/fj``.
"""

from __future__ import annotations

import argparse
import csv
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from flexexu._checks import require_finite, require_nonnegative, require_positive, require_steps
from flexexu.control.flexible_joint import FeedbackLinearizingController, LinkStateFeedback
from flexexu.control.trajectory import RestToRest
from flexexu.animation import offer
from flexexu.errors import InputError
from flexexu.mechanisms.scenes import flexible_joint_scene
from flexexu.flexible_joint import (
    FlexibleJointParameters,
    controllability_determinant,
    controllability_matrix,
    natural_frequency,
    state_matrices,
    static_equilibrium,
)
from flexexu.plant.flexible_joint import FlexibleJointRun, simulate_flexible_joint
from flexexu.results import json_text

__all__ = ["CONTROLLERS", "FlexibleJointResult", "add_arguments", "cli", "run"]

CONTROLLERS = ("auto", "linear", "fl")
SETTLING_TOLERANCE = 1e-3  # rad


class FlexibleJointResult(FlexibleJointRun):
    """A controlled move of the flexible joint: the :class:`FlexibleJointRun` of the Exudyn
    plant (series ``theta_m``, ``theta_l``, ``omega_m``, ``omega_l``; the torque log) with
    the move in ``info``:

    * ``target`` — final link angle [rad];
    * ``move_time`` — duration of the cycloidal move [s] (0: step);
    * ``controller`` — "linear" or "fl" (``controller_class``: the law's class name);
    * ``bandwidth`` — the four closed-loop poles sit at −bandwidth [rad/s].
    """

    @classmethod
    def from_run(cls, run: FlexibleJointRun, target: float, move_time: float, controller: str,
                 bandwidth: float) -> FlexibleJointResult:
        """The result of ``run`` (a plant response) for the given move."""
        info = dict(run.info, controller_class=run.info["controller"], controller=controller,
                    target=float(target), move_time=float(move_time), bandwidth=float(bandwidth))
        return cls(run.t, run.series, run.events, run.description, info)

    def reference(self, t) -> np.ndarray:
        """Desired link angle at times t [rad]."""
        t = np.asarray(t, dtype=float)
        if self.move_time == 0.0:
            return np.full(t.shape, self.target)
        return RestToRest(0.0, self.target, self.move_time).position(t)

    def summary(self) -> dict:
        """Numbers of the run (JSON-ready)."""
        r, p = self, self.parameters
        F, G = state_matrices(p, link_angle=self.target)
        det_num = float(np.linalg.det(controllability_matrix(F, G)))
        th_m, tau_static = static_equilibrium(p, self.target)
        err = r.theta_l - self.reference(r.time)
        return {
            "model": "flexible-joint",
            "controller": self.controller,
            "gravity_m_s2": p.gravity,
            "target_rad": self.target,
            "move_time_s": self.move_time,
            "end_time_s": round(float(r.time[-1]), 9),
            "step_s": r.step,
            "bandwidth_rad_s": self.bandwidth,
            "final_link_error_rad": float(r.theta_l[-1] - self.target),
            "final_motor_angle_rad": float(r.theta_m[-1]),
            "static_motor_angle_rad": th_m,
            "settling_time_s": r.settling_time(self.target, SETTLING_TOLERANCE),
            "settling_tolerance_rad": SETTLING_TOLERANCE,
            "max_tracking_error_rad": float(np.max(np.abs(err))),
            "max_abs_torque_Nm": float(np.max(np.abs(r.torque))) if r.torque.size else 0.0,
            "final_torque_Nm": float(r.torque[-1]) if r.torque.size else 0.0,
            "static_torque_Nm": tau_static,
            "natural_frequency_rad_s": natural_frequency(p),
            "controllability_det": det_num,
            "controllability_det_closed_form": controllability_determinant(p, self.target),
            "wall_time_s": r.wall_time,
            "parameters": {
                "motor_inertia_kg_m2": p.motor_inertia, "link_inertia_kg_m2": p.link_inertia,
                "link_mass_kg": p.link_mass, "com_distance_m": p.com_distance,
                "stiffness_N_m_rad": p.stiffness, "link_inertia_pivot_kg_m2": p.link_inertia_pivot,
            },
        }


def run(gravity: bool = True, target: float = 1.0, move_time: float = 1.0, end_time: float = 2.0,
        step: float = 1e-3, controller: str = "auto", bandwidth: float = 15.0,
        parameters: FlexibleJointParameters | None = None, g: float = 9.81,
        period: float | None = None) -> FlexibleJointResult:
    """Simulate a controlled move of the flexible joint.

    Parameters
    ----------
    gravity : bool
        Gravity on the link (g along −y, θl = 0 hangs down).
    target : float
        Final link angle [rad].
    move_time : float
        Duration of the cycloidal move [s], >= 0 (0: a step to the target).
    end_time : float
        Simulated time [s], > move_time.
    step : float
        Time step h [s] (also the control period unless ``period`` is given).
    controller : {"auto", "linear", "fl"}
        Control law (auto: linear without gravity, fl with gravity).
    bandwidth : float
        Closed-loop poles at −bandwidth [rad/s], > 0.
    parameters : FlexibleJointParameters, optional
        Joint parameters (default :class:`FlexibleJointParameters`); their ``gravity`` is
        replaced by ``g`` or 0 according to ``gravity``.
    g : float
        Gravitational acceleration when gravity is on [m/s²].
    period : float, optional
        Controller period [s] (torque held over several steps).

    Returns
    -------
    FlexibleJointResult
    """
    target = require_finite("target", target)
    move_time = require_nonnegative("move_time", move_time)
    end_time = require_positive("end_time", end_time)
    if end_time <= move_time:
        raise InputError(f"end_time = {end_time!r} must exceed move_time = {move_time!r}")
    require_steps(end_time, step)
    bandwidth = require_positive("bandwidth", bandwidth)
    if controller not in CONTROLLERS:
        raise InputError(f"controller = {controller!r} is unknown; allowed: {', '.join(CONTROLLERS)}")
    base = FlexibleJointParameters() if parameters is None else parameters
    if not isinstance(base, FlexibleJointParameters):
        raise InputError(f"parameters = {parameters!r} must be a FlexibleJointParameters")
    p = base.with_gravity(require_positive("g", g) if gravity else 0.0)
    law = ("fl" if gravity else "linear") if controller == "auto" else controller
    reference = target if move_time == 0.0 else RestToRest(0.0, target, move_time)
    cls = FeedbackLinearizingController if law == "fl" else LinkStateFeedback
    ctl = cls(p, reference, bandwidth=bandwidth)
    response = simulate_flexible_joint(p, ctl, end_time=end_time, step=step, period=period)
    return FlexibleJointResult.from_run(response, target, move_time, law, bandwidth)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``flexexu run flexible-joint``."""
    d = FlexibleJointParameters()
    parser.add_argument("--gravity", default="on", type=str.lower, choices=("on", "off"),
                        help="on | off (default on)")
    parser.add_argument("--target", type=float, default=1.0, help="final link angle [rad] (default 1.0)")
    parser.add_argument("--move-time", type=float, default=1.0,
                        help="cycloidal move duration [s], 0 = step (default 1.0)")
    parser.add_argument("--end-time", type=float, default=2.0, help="simulated time [s] (default 2.0)")
    parser.add_argument("--step", type=float, default=1e-3, help="time step [s] (default 1e-3)")
    parser.add_argument("--period", type=float, default=None,
                        help="controller period [s] (default: every step)")
    parser.add_argument("--controller", default="auto",
                        help="auto | linear | fl (default auto: linear without, fl with gravity)")
    parser.add_argument("--bandwidth", type=float, default=15.0,
                        help="closed-loop poles at -bandwidth [rad/s] (default 15)")
    parser.add_argument("--g", type=float, default=9.81, help="gravity [m/s²] when on (default 9.81)")
    parser.add_argument("--Jm", type=float, default=d.motor_inertia, help="motor inertia [kg m²]")
    parser.add_argument("--I1", type=float, default=d.link_inertia,
                        help="link inertia about its centre of mass [kg m²]")
    parser.add_argument("--m1", type=float, default=d.link_mass, help="link mass [kg]")
    parser.add_argument("--r1", type=float, default=d.com_distance, help="pivot to centre of mass [m]")
    parser.add_argument("--Ks", type=float, default=d.stiffness, help="spring stiffness [N m/rad]")


def _write_outputs(result: FlexibleJointResult, out: Path, summary: dict) -> list[Path]:
    from flexexu.plotting import new_figure, plain_log_labels, save_png

    out.mkdir(parents=True, exist_ok=True)
    r = result
    ref = result.reference(r.time)
    tau = r.torque_at(r.time)
    written = []
    path = out / "summary.json"
    path.write_text(json_text(summary, reasons={}) + "\n")
    written.append(path)
    path = out / "timeseries.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "theta_m_rad", "theta_l_rad", "omega_m_rad_s", "omega_l_rad_s",
                    "torque_Nm", "theta_l_ref_rad"])
        for row in zip(r.time, r.theta_m, r.theta_l, r.omega_m, r.omega_l, tau, ref):
            w.writerow([f"{v:.10g}" for v in row])
    written.append(path)
    fig, ax = new_figure(7, 5.5, 2, 1, sharex=True, left=0.8, top=0.35, hspace=0.15)
    ax[0].plot(r.time, r.theta_m, label="θm (motor)")
    ax[0].plot(r.time, r.theta_l, label="θl (link)")
    ax[0].plot(r.time, ref, "k--", lw=0.8, label="θl reference")
    ax[0].set_ylabel("angle [rad]")
    ax[0].legend()
    ax[0].set_title(f"Flexible joint, {result.controller} law, g = {r.parameters.gravity} m/s²")
    ax[1].semilogy(r.time, np.maximum(np.abs(r.theta_l - result.target), 1e-12))
    plain_log_labels(ax[1].yaxis)
    ax[1].axhline(SETTLING_TOLERANCE, color="k", lw=0.6, ls=":")
    ax[1].set_ylabel("|θl − target| [rad]")
    ax[1].set_xlabel("t [s]")
    written.append(save_png(fig, out / "angles.png"))
    fig, ax = new_figure(7, 3.2, left=0.8, top=0.35)
    ax.step(r.time, tau, where="post")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("motor torque τ [N m]")
    ax.set_title("Torque (zero-order hold per step)")
    written.append(save_png(fig, out / "torque.png"))
    return written


_OPTIONS = {"motor_inertia": "Jm", "link_inertia": "I1", "link_mass": "m1", "com_distance": "r1",
            "stiffness": "Ks"}


def _parameters_from_options(args: argparse.Namespace) -> FlexibleJointParameters:
    """The parameters of ``--Jm --I1 --m1 --r1 --Ks``; a bad value names its option."""
    default = FlexibleJointParameters()
    values = {field: getattr(args, option) for field, option in _OPTIONS.items()}
    for field, value in values.items():  # each alone first, so the error names the option
        try:
            replace(default, **{field: value})
        except InputError as exc:
            raise InputError(f"--{_OPTIONS[field]} ({exc})") from None
    return FlexibleJointParameters(**values)


def cli(args: argparse.Namespace) -> int:
    """Run from parsed options; print a summary; write outputs to ``args.out`` if given."""
    params = _parameters_from_options(args)
    result = run(gravity=args.gravity == "on", target=args.target,
                 move_time=args.move_time, end_time=args.end_time, step=args.step,
                 controller=args.controller, bandwidth=args.bandwidth, parameters=params, g=args.g,
                 period=args.period)
    offer(lambda: flexible_joint_scene(result.t, result.theta_m, result.theta_l,
                                       2.0 * params.com_distance, "Flexible joint: motor and link"))
    summary = result.summary()
    written = _write_outputs(result, Path(args.out), summary) if getattr(args, "out", None) else []
    if getattr(args, "json", False):
        print(json_text(summary, reasons={}))
        return 0
    s = summary
    settle = s["settling_time_s"]
    print(f"# flexible joint, {s['controller']} law, g = {s['gravity_m_s2']} m/s², "
          f"ω = {s['natural_frequency_rad_s']:.4g} rad/s, h = {s['step_s']:g} s")
    print(f"target {s['target_rad']:.6g} rad: final link error {s['final_link_error_rad']:.3e} rad, "
          f"max tracking error {s['max_tracking_error_rad']:.3e} rad")
    print(f"settled (|e| <= {SETTLING_TOLERANCE:g} rad) at "
          f"{'never' if math.isinf(settle) else f'{settle:.3f} s'}")
    print(f"torque: max |τ| {s['max_abs_torque_Nm']:.4g} N m, final {s['final_torque_Nm']:.6g} N m "
          f"(static {s['static_torque_Nm']:.6g} N m)")
    print(f"controllability det {s['controllability_det']:.6e} "
          f"(closed form {s['controllability_det_closed_form']:.6e}); wall time {s['wall_time_s']:.2f} s")
    for path in written:
        print(f"# wrote {path}")
    return 0
