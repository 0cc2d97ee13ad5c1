"""Spin-up of a cantilever on a hub whose angle is prescribed (the spin-up benchmark).

A uniform beam clamped to a hub; the hub angle follows the spin-up profile of Kane, Ryan &
Banerjee (1987), θ̇(t) = (Ωs/Ts)(t − (Ts/2π) sin(2πt/Ts)) for t < Ts, then Ωs. The beam bends
back during the ramp; a model without geometric (centrifugal) stiffening diverges once Ω passes
the first bending frequency, a model with it (or a geometrically exact one) settles to a small
steady deflection (Kane et al. 1987; Simo & Vu-Quoc 1986).

Models (``model``):

* ``"ancf"`` — the Exudyn plant: one ``FlexibleLink`` of ANCF cable elements (geometrically
  exact in the plane, stiffening included by construction) whose joint follows the profile as
  a kinematic constraint (:mod:`flexexu.plant.prescribed`); the joint torque is the
  constraint's multiplier (inverse dynamics);
* ``"lagrange"`` / ``"lagrange-linear"`` — the in-house Lagrangian assumed-modes model with /
  without geometric stiffening (``flexexu.reference.spin_up.simulate_spin_up``), when present.

Defaults: the beam of Kane et al. (1987): L = 8 m, A = 7.2968e-5 m², E = 6.8952e10 Pa,
I = 8.2189e-9 m⁴, ρ = 2766.67 kg/m³ (so EA ≈ 5.03e6 N, EI ≈ 566.7 N m², ρA ≈ 0.2019 kg/m);
Ωs = 6 rad/s, Ts = 15 s, end 20 s. The tip deflection is the tip's displacement transverse to
the rotating (hub) axis in the hub frame, u_y = −sin θ x_tip + cos θ y_tip (signed: negative =
lagging the rotation).

Python: ``run(omega=6.0, ramp_time=15.0)`` returns a :class:`SpinUpResult`; command line:
``flexexu run spin-up [--omega WS] [--ramp-time TS] [--end-time T] [--model M]
[--elements N | --modes N] [--out DIR] [--json]``.

References
----------
Kane, T. R., Ryan, R. R., Banerjee, A. K. (1987). Dynamics of a cantilever beam attached to a
moving base. *Journal of Guidance, Control, and Dynamics* 10(2), 139–151.

Simo, J. C., Vu-Quoc, L. (1986). On the dynamics of flexible beams under large overall motions —
the plane case: Parts I and II. *Journal of Applied Mechanics* 53(4), 849–854 and 855–863.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexexu._checks import require_int_at_least, require_positive, require_steps
from flexexu.beam import BeamProperties
from flexexu.errors import InputError, SolverError
from flexexu.motion import JointMotion
from flexexu.results import TimeResponse, explain_nulls, json_text

__all__ = ["KANE_BEAM", "MODELS", "SpinUpResult", "add_arguments", "cli", "kane_beam", "run"]

KANE_BEAM = {"length_m": 8.0, "area_m2": 7.2968e-5, "E_Pa": 6.8952e10, "I_m4": 8.2189e-9,
             "rho_kg_m3": 2766.67}
"""The beam of Kane, Ryan & Banerjee (1987) (SI units)."""

MODELS = ("ancf", "lagrange", "lagrange-linear")
"""Allowed ``model`` values of :func:`run`."""


def kane_beam(length: float = KANE_BEAM["length_m"], area: float = KANE_BEAM["area_m2"],
              E: float = KANE_BEAM["E_Pa"], I: float = KANE_BEAM["I_m4"],
              rho: float = KANE_BEAM["rho_kg_m3"]) -> BeamProperties:
    """The beam as :class:`flexexu.beam.BeamProperties` (ρA, EI, EA) from L [m], A [m²],
    E [Pa], I [m⁴], ρ [kg/m³]; defaults: Kane et al. (1987)."""
    for name, value in (("length", length), ("area", area), ("E", E), ("I", I), ("rho", rho)):
        require_positive(name, value)
    return BeamProperties(length=length, rhoA=rho * area, EI=E * I, EA=E * area)


@dataclass(frozen=True)
class SpinUpResult:
    """One spin-up run.

    Attributes
    ----------
    model : str
        One of :data:`MODELS`.
    beam : BeamProperties
    motion : JointMotion
        The prescribed hub angle.
    omega, ramp_time, end_time : float
        Ωs [rad/s], Ts [s], final time [s].
    response : TimeResponse or None
        Series ``tip_deflection`` [m] (transverse, hub frame), ``joint_torque`` [N m] and,
        for the ANCF model, ``tip_axial_displacement`` [m] (hub frame, u_x = x' − L) and
        ``hub_angle`` [rad]; None if the solve failed before producing samples.
    diverged : bool
        True if |tip deflection| exceeded the beam length or the solve failed.
    failure : str or None
        The solver's message when the solve failed.
    run : object
        The underlying run (a :class:`flexexu.plant.runner.RunResult` for ``"ancf"``), for
        the link shapes and energies; None otherwise.
    info : dict
        Discretisation and solver settings (elements or modes, step, tolerances, wall time).
    """

    model: str
    beam: BeamProperties
    motion: JointMotion
    omega: float
    ramp_time: float
    end_time: float
    response: TimeResponse | None
    diverged: bool
    failure: str | None = None
    run: object = field(default=None, repr=False)
    info: dict = field(default_factory=dict)

    def peak(self) -> tuple[float, float]:
        """(signed tip deflection [m], time [s]) of the largest |tip deflection|, refined by a
        parabola through the extreme sample and its neighbours (NaN without a response)."""
        if self.response is None or self.response.t.size < 3:
            return math.nan, math.nan
        t, y = self.response.t, self.response.tip_deflection
        finite = np.isfinite(y)
        if not finite.any():
            return math.nan, math.nan
        k = int(np.nanargmax(np.where(finite, np.abs(y), -1.0)))
        if 0 < k < t.size - 1 and np.all(np.isfinite(y[k - 1:k + 2])):
            tt, yy = t[k - 1:k + 2], y[k - 1:k + 2]
            c = np.polyfit(tt - t[k], yy, 2)
            if c[0] != 0.0:
                s = -c[1] / (2 * c[0])
                if abs(s) <= max(t[k + 1] - t[k], t[k] - t[k - 1]):
                    return float(np.polyval(c, s)), float(t[k] + s)
        return float(y[k]), float(t[k])

    def link_shapes(self, every: int = 1) -> tuple[np.ndarray, list]:
        """Times [s] and node positions [m] of the beam (a list of (n, 2) arrays, base to tip,
        per sample; every ``every``-th sample) of the ANCF run, for drawing or animation."""
        if self.run is None:
            raise InputError(f"model = {self.model!r} has no link shapes; allowed: ancf")
        every = require_int_at_least("every", every, 1)
        model = self.run.build_model()
        idx = range(0, self.run.t.size, every)
        shapes = [model.link_shapes(self.run.coordinates[k], points_per_element=1)[0]
                  for k in idx]
        return self.run.t[::every].copy(), shapes

    def summary(self) -> dict:
        """The numbers of the run (JSON-ready; a null is explained in ``"nulls"``)."""
        peak, t_peak = self.peak()
        band = torque = math.nan
        r = self.response
        if r is not None:
            after = r.t > self.ramp_time
            y = r.tip_deflection
            if np.any(after & np.isfinite(y)):
                band = float(np.nanmax(np.abs(y[after])))
            if "joint_torque" in r and np.any(np.isfinite(r.joint_torque)):
                torque = float(np.nanmax(np.abs(r.joint_torque)))
        b = self.beam
        why = (f"the run diverged ({self.failure})" if self.diverged and self.failure else
               "the run diverged" if self.diverged else "no finite tip deflection recorded")
        return explain_nulls({
            "model": "spin-up", "route": self.model,
            "omega_rad_s": self.omega, "ramp_time_s": self.ramp_time,
            "end_time_s": self.end_time,
            "tip_deflection_peak_m": peak, "tip_deflection_peak_time_s": t_peak,
            "tip_deflection_after_ramp_band_m": band, "max_joint_torque_Nm": torque,
            "diverged": bool(self.diverged), "failure": self.failure,
            "first_bending_frequency_rad_s": 1.8751040687**2 * b.omega_scale,
            "beam": {"length_m": b.length, "rhoA_kg_m": b.rhoA, "EI_N_m2": b.EI, "EA_N": b.EA},
            **self.info,
        }, {"tip_deflection_peak_m": why, "tip_deflection_peak_time_s": why,
            "tip_deflection_after_ramp_band_m": why if self.diverged or r is None else
            "no finite tip deflection after the ramp (end time within the ramp)",
            "max_joint_torque_Nm": "no joint torque recorded (" + (
                "diverged)" if self.diverged else "not a torque-driven route)"),
            "failure": "the run did not fail"})


def _ancf(beam: BeamProperties, motion: JointMotion, end_time: float, elements: int,
          step: float, output_interval: float, relative_tolerance: float,
          absolute_tolerance: float, spectral_radius: float):
    from flexexu.chain import Chain, FlexibleLink, Joint
    from flexexu.plant.runner import simulate

    link = FlexibleLink.from_beam(beam, elements=elements)
    chain = Chain(links=[link], joints=[Joint(motion=motion)])
    run_ = simulate(chain, end_time, step=step, output_interval=output_interval,
                    spectral_radius=spectral_radius, relative_tolerance=relative_tolerance,
                    absolute_tolerance=absolute_tolerance)
    th = run_.joint_angles[:, 0]
    p = run_.tip_positions[:, 0, :]
    c, s = np.cos(th), np.sin(th)
    series = {
        "tip_deflection": (-s * p[:, 0] + c * p[:, 1], "m",
                           "tip deflection transverse to the hub axis (hub frame)"),
        "tip_axial_displacement": (c * p[:, 0] + s * p[:, 1] - beam.length, "m",
                                   "tip displacement along the hub axis minus L (hub frame)"),
        "joint_torque": (run_.motion_torques[:, 0], "N m",
                         "hub torque of the prescribed motion (inverse dynamics)"),
        "hub_angle": (th, "rad", "hub angle"),
    }
    info = {"elements": elements, "step_s": run_.settings["step"],
            "relative_tolerance": relative_tolerance, "absolute_tolerance": absolute_tolerance,
            "spectral_radius": spectral_radius, "steps": run_.settings["steps"],
            "energy_balance_max_J": float(np.max(np.abs(run_.energy_balance))),
            "motion_work_J": float(run_.motion_work[-1]), "wall_time_s": run_.wall_time}
    return TimeResponse(run_.t, series, description=chain, info=info), run_, info


def _lagrange(beam: BeamProperties, omega: float, ramp_time: float, end_time: float,
              modes: int, stiffening: bool):
    try:
        from flexexu.reference.spin_up import simulate_spin_up
    except ImportError:
        raise InputError("model = 'lagrange'/'lagrange-linear' is not available in this "
                         "version (flexexu.reference.spin_up is missing); allowed: ancf") from None
    r = simulate_spin_up(beam, omega, ramp_time, end_time, modes=modes, stiffening=stiffening)
    info = {"modes": modes, "stiffening": stiffening}
    own = dict(getattr(r, "info", {}))
    info.update({k: own[k] for k in ("discretisation", "diverged_time_s", "stopped_early",
                                     "nfev", "wall_time_s") if k in own})
    return r, info


def run(omega: float = 6.0, ramp_time: float = 15.0, end_time: float = 20.0,
        model: str = "ancf", elements: int = 8, modes: int = 4, step: float = 5e-3,
        output_interval: float = 1e-2, beam: BeamProperties | None = None,
        relative_tolerance: float = 1e-6, absolute_tolerance: float = 1e-6,
        spectral_radius: float = 0.7) -> SpinUpResult:
    """Run the spin-up manoeuvre.

    Parameters
    ----------
    omega : float
        Final hub rate Ωs [rad/s].
    ramp_time : float
        Ramp time Ts [s], > 0.
    end_time : float
        Final time [s], > 0.
    model : str
        One of :data:`MODELS`.
    elements : int
        ANCF cable elements (``"ancf"``), >= 1.
    modes : int
        Assumed modes of the Lagrangian models, >= 1.
    step : float
        Time step of the ANCF plant [s].
    output_interval : float
        Sampling period of the recorded series [s].
    beam : BeamProperties, optional
        The beam; default :func:`kane_beam`.
    relative_tolerance, absolute_tolerance : float
        Newton tolerances of the plant. The absolute one is 1e-6 (not the runner's 1e-8): with
        16 or more elements the residual's round-off floor at Ω = 6 rad/s stalled Newton at
        1e-8 (adaptive steps collapsed) while the peak changed by < 1e-6 m.
    spectral_radius : float
        Generalized-α ρ∞ of the plant.

    Returns
    -------
    SpinUpResult
    """
    if model not in MODELS:
        raise InputError(f"model = {model!r} is unknown; allowed: {', '.join(MODELS)}")
    beam = kane_beam() if beam is None else beam
    if not isinstance(beam, BeamProperties):
        raise InputError(f"beam = {beam!r} must be a flexexu.beam.BeamProperties")
    end_time = require_positive("end_time", end_time)
    motion = JointMotion.spin_up(omega, ramp_time)
    elements = require_int_at_least("elements", elements, 1)
    modes = require_int_at_least("modes", modes, 1)
    for name, value in (("step", step), ("output_interval", output_interval),
                        ("relative_tolerance", relative_tolerance),
                        ("absolute_tolerance", absolute_tolerance)):
        require_positive(name, value)
    if model == "ancf":
        require_steps(end_time, step)
    require_steps(end_time, output_interval, step_name="output_interval")
    run_ = None
    failure = None
    response = None
    if model == "ancf":
        info = {"elements": elements, "step_s": step}
        try:
            response, run_, info = _ancf(beam, motion, end_time, elements, step,
                                         output_interval, relative_tolerance,
                                         absolute_tolerance, spectral_radius)
        except SolverError as exc:
            failure = str(exc)
    else:
        info = {"modes": modes}
        try:
            response, info = _lagrange(beam, float(omega), float(ramp_time), end_time, modes,
                                       stiffening=model == "lagrange")
        except SolverError as exc:
            failure = str(exc)
    diverged = failure is not None
    if response is not None:
        y = response.tip_deflection
        diverged = diverged or bool(np.any(~np.isfinite(y)) or np.nanmax(np.abs(y)) > beam.length)
    return SpinUpResult(model, beam, motion, float(omega), float(ramp_time), end_time, response,
                        diverged, failure, run_, info)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``flexexu run spin-up``."""
    a = parser.add_argument
    a("--omega", type=float, default=6.0, help="final hub rate Ωs [rad/s] (default 6)")
    a("--ramp-time", type=float, default=15.0, help="spin-up time Ts [s] (default 15)")
    a("--end-time", type=float, default=20.0, help="final time [s] (default 20)")
    a("--model", choices=MODELS, default="ancf",
      help="ancf (Exudyn plant), lagrange (assumed modes with geometric stiffening) or "
           "lagrange-linear (without) (default ancf)")
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--elements", type=int, default=8, help="ANCF elements (default 8)")
    g.add_argument("--modes", type=int, default=4,
                   help="assumed modes of the lagrange models (default 4)")
    a("--step", type=float, default=5e-3, help="plant time step [s] (default 5e-3)")


def _write_outputs(result: SpinUpResult, out: Path, summary: dict) -> list[Path]:
    from flexexu.plotting import new_figure, save_png

    out.mkdir(parents=True, exist_ok=True)
    written = [out / "summary.json"]
    written[0].write_text(json_text(summary) + "\n")
    r = result.response
    if r is None:
        return written
    written.append(r.to_csv(out / "spin_up.csv"))
    fig, ax = new_figure(7, 5.5, 2, 1, sharex=True, left=0.8, top=0.35, hspace=0.15)
    ax[0].plot(r.t, r.tip_deflection)
    ax[0].axvline(result.ramp_time, color="k", lw=0.6, ls=":")
    ax[0].set_ylabel("tip deflection [m]")
    ax[0].set_title(f"Spin-up to {result.omega:g} rad/s in {result.ramp_time:g} s "
                    f"({result.model})")
    ax[1].plot(r.t, r.joint_torque)
    ax[1].set_ylabel("hub torque [N m]")
    ax[1].set_xlabel("t [s]")
    written.append(save_png(fig, out / "spin_up.png"))
    return written


def _offer_animation(result: SpinUpResult) -> None:
    """Answer ``--animate``: the deformed ANCF beam (true scale), or the Lagrangian model's
    rigid frame plus its tip deflection."""
    from flexexu.animation import offer
    from flexexu.mechanisms.scenes import chain_scene, slewing_link_scene

    title = f"Spin-up to {result.omega:g} rad/s in {result.ramp_time:g} s ({result.model})"
    if result.run is not None:
        offer(lambda: chain_scene(result.run, title, labels=("beam",)))
    elif result.response is not None and "hub_angle" in result.response:
        r = result.response
        offer(lambda: slewing_link_scene(r.t, r.hub_angle, r.tip_deflection, result.beam.length,
                                         title))


def cli(args: argparse.Namespace) -> int:
    """Run from parsed options; print a summary; write outputs to ``args.out`` if given."""
    result = run(omega=args.omega, ramp_time=args.ramp_time, end_time=args.end_time,
                 model=args.model, elements=args.elements, modes=args.modes, step=args.step)
    s = result.summary()
    written = _write_outputs(result, Path(args.out), s) if getattr(args, "out", None) else []
    _offer_animation(result)
    if getattr(args, "json", False):
        print(json_text(s))
        return 0
    disc = (f"{s['elements']} elements, h = {s['step_s']:g} s" if result.model == "ancf"
            else f"{s['modes']} modes")
    print(f"# spin-up, {result.model}: Ωs = {result.omega:g} rad/s in Ts = "
          f"{result.ramp_time:g} s, to t = {result.end_time:g} s; {disc}")
    if result.diverged:
        print(f"diverged: the tip deflection exceeded the length {result.beam.length:g} m"
              + (f" or the solve failed ({result.failure})" if result.failure else ""))

    def fmt(v):
        return "--" if v is None or not math.isfinite(v) else f"{v:.5g}"

    band = s["tip_deflection_after_ramp_band_m"]
    after = ("the run ends within the ramp" if not math.isfinite(band)
             else f"after the ramp within ±{fmt(band)} m")
    print(f"peak tip deflection {fmt(s['tip_deflection_peak_m'])} m at "
          f"{fmt(s['tip_deflection_peak_time_s'])} s; {after}; max hub torque "
          f"{fmt(s['max_joint_torque_Nm'])} N m")
    for path in written:
        print(f"# wrote {path}")
    return 0
