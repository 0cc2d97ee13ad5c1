"""Translating flexible link: a beam sliding out of (or into) a prismatic-joint hub.

Ghosal (2010), Lecture 1, 'Translating flexible link': the outside length l(t) vibrates, the
part inside the hub does not, the tip carries a body (Mp, Jp). This worked model drives l(t)
(a smooth rest-to-rest extension or retraction, or a constant axial speed) through

* the Exudyn plant (:mod:`flexexu.plant.translating`: an ANCF cable through a sliding joint
  with the rotation clamp), from which the lowest two instantaneous bending frequencies are
  measured on short windows of the tip deflection (matrix pencil,
  :func:`flexexu.analysis.signal.signal_frequencies`) and the energy balance is closed with the
  work of the prismatic joint (drive force and clamp moment);
* the dβ/dt ODE of the clamped–mass roots (Ghosal 2010, Lecture 2; Theodore & Ghosal 1995) and
  the frozen roots at every length;
* the in-house time-varying-mode model (:mod:`flexexu.reference.translating`) for the tip
  deflection and its own energy balance.

Defaults: the link of Ghosal (2010), Lecture 3 (ρA = 0.331 kg/m, EI = 1165.5 N m², 1 m,
payload 0.1 kg), extended from 0.5 m to 0.8 m in 1 s and held for 0.1 s; the initial deflection
is 10 mm in mode 1 and 0.5 mm in mode 2 at the tip.

Python: ``run(length_start=0.5, length_end=0.8, duration=1.0)`` returns a
:class:`TranslatingLinkResult`; command line: ``flexexu run translating-link --out DIR``.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexexu._checks import require_int_at_least, require_nonnegative, require_positive, require_steps
from flexexu.analysis.signal import signal_frequencies
from flexexu.beam import TipBody
from flexexu.animation import offer
from flexexu.errors import InputError
from flexexu.mechanisms.scenes import translating_scene
from flexexu.reference.translating import (
    LengthProfile,
    TranslatingLink,
    frozen_frequencies,
    ode_frequencies,
    simulate_translating,
)
from flexexu.results import TimeResponse, explain_nulls, json_text

__all__ = ["TranslatingLinkResult", "add_arguments", "cli", "plant_frequencies", "run"]

WINDOW_PERIODS = 3.0
"""Length of the frequency-measurement window, in periods of the frozen first mode."""


@dataclass(frozen=True)
class TranslatingLinkResult:
    """One run of the translating link.

    Attributes
    ----------
    link : TranslatingLink
    profile : LengthProfile
    plant : TimeResponse
        The Exudyn run (:func:`flexexu.plant.translating.simulate_translating_plant`).
    reference : TimeResponse
        The time-varying-mode model on the same l(t)
        (:func:`flexexu.reference.translating.simulate_translating`).
    times : numpy.ndarray
        Sample times of the frequency tables [s].
    frequency_plant_hz, frequency_ode_hz, frequency_frozen_hz : numpy.ndarray
        Shape (samples, 2): measured from the plant (NaN where not measurable), from the dβ/dt
        ODE, and the clamped–mass roots solved afresh at l(t) [Hz].
    """

    link: TranslatingLink
    profile: LengthProfile
    plant: TimeResponse
    reference: TimeResponse
    times: np.ndarray
    frequency_plant_hz: np.ndarray
    frequency_ode_hz: np.ndarray
    frequency_frozen_hz: np.ndarray

    def energy_balance_error(self, response: TimeResponse | None = None) -> float:
        """max ``|E(t) − E(0) − W(t)|`` / E(0) of the plant (or of ``response``), W the work of
        the prismatic joint on the beam."""
        r = self.plant if response is None else response
        return float(np.max(np.abs(r.energy - r.energy[0] - r.drive_work)) / r.energy[0])

    def summary(self) -> dict:
        """Numbers of the run (JSON-ready; a null frequency is explained in ``"nulls"``)."""
        p, r, ref = self.profile, self.plant, self.reference
        y_plant = np.interp(ref.t, r.t, r.tip_deflection)

        def table(a):
            return [[None if not math.isfinite(v) else float(v) for v in row] for row in a]

        tip = self.link.tip
        return explain_nulls({
            "model": "translating-link",
            "profile": p.kind, "length_start_m": p.l_start, "length_end_m": p.l_end,
            "duration_s": p.duration, "end_time_s": float(r.t[-1]),
            "max_speed_m_s": float(np.max(np.abs(r.speed))),
            "speed_ratio_U_over_Ug": float(np.max(np.abs(r.speed)) * p.l_min
                                           / self.link.wave_speed),
            "times_s": [float(v) for v in self.times],
            "length_m": [float(v) for v in p.length(np.minimum(self.times, p.duration))],
            "frequency_plant_hz": table(self.frequency_plant_hz),
            "frequency_ode_hz": table(self.frequency_ode_hz),
            "frequency_frozen_hz": table(self.frequency_frozen_hz),
            "tip_deflection_max_m": float(np.max(np.abs(r.tip_deflection))),
            "tip_deflection_difference_max_m": float(np.max(np.abs(y_plant - ref.tip_deflection))),
            "energy_balance_error": self.energy_balance_error(),
            "energy_balance_source": "plant: drive force and hub clamp moment",
            "energy_balance_error_reference": self.energy_balance_error(ref),
            "energy_change_plant_J": float(r.energy[-1] - r.energy[0]),
            "energy_change_reference_J": float(ref.energy[-1] - ref.energy[0]),
            "elements": r.info["elements"], "step_s": r.info["step"],
            "wall_time_s": r.info["wall_time"],
            "parameters": {"rhoA_kg_m": self.link.rhoA, "EI_N_m2": self.link.EI,
                           "total_length_m": self.link.total_length, "EA_N": self.link.EA,
                           "tip_mass_kg": tip.mass, "tip_inertia_kg_m2": tip.inertia},
        }, {"frequency_plant_hz": f"not measurable: the {WINDOW_PERIODS:g}-period window at that "
                                  "time leaves the run, or fewer components are found in it",
            "frequency_ode_hz": "the dβ/dt ODE gave no finite root at that time",
            "frequency_frozen_hz": "no finite frozen-length root at that time"})


def plant_frequencies(response: TimeResponse, times, period_of, count: int = 2) -> np.ndarray:
    """The lowest ``count`` frequencies [Hz] of the tip deflection on windows centred at
    ``times``, each ``WINDOW_PERIODS`` periods ``period_of(t)`` [s] long; NaN where the window
    leaves the run or fewer components are found."""
    out = np.full((len(times), count), np.nan)
    t, y = response.t, response.tip_deflection
    for k, tk in enumerate(times):
        half = 0.5 * WINDOW_PERIODS * period_of(tk)
        inside = (t >= tk - half) & (t <= tk + half)
        if tk - half < t[0] - 1e-12 or tk + half > t[-1] + 1e-12 or np.count_nonzero(inside) < 32:
            continue
        f = signal_frequencies(t[inside], y[inside], max_components=count).frequencies_hz
        out[k, :len(f)] = f[:count]
    return out


def run(length_start: float = 0.5, length_end: float = 0.8, duration: float = 1.0,
        speed: float | None = None, hold: float = 0.1, rhoA: float = 0.331, EI: float = 1165.5,
        total_length: float = 1.0, tip_mass: float = 0.1, tip_inertia: float = 0.0,
        elements: int = 20, step: float = 1e-4, tip_amplitudes=(0.01, 0.0005),
        samples: int = 11, spectral_radius: float = 0.9) -> TranslatingLinkResult:
    """Run the translating link in the plant and the in-house models.

    Parameters
    ----------
    length_start, length_end : float
        Outside length at the start and the end of the motion [m] (``length_end`` is ignored
        when ``speed`` is given).
    duration : float
        Duration of the motion [s].
    speed : float or None
        Constant axial speed [m/s] from t = 0 (negative: retraction) instead of the smooth
        rest-to-rest profile; the run then ends with the motion.
    hold : float
        Time at rest at ``length_end`` after a smooth motion [s].
    rhoA, EI, total_length, tip_mass, tip_inertia : float
        The link [kg/m, N m², m] and its tip body [kg, kg m² about the beam end].
    elements : int
        Base mesh of the plant over ``total_length`` (the sliding zone is refined).
    step : float
        Plant time step [s].
    tip_amplitudes : sequence of float
        Initial tip deflection in the first modes [m].
    samples : int
        Number of sample times of the frequency tables.
    spectral_radius : float
        ρ∞ of the plant's generalized-α integrator.

    Returns
    -------
    TranslatingLinkResult
    """
    from flexexu.plant.translating import simulate_translating_plant

    link = TranslatingLink(rhoA=rhoA, EI=EI, total_length=total_length,
                           tip=TipBody(mass=tip_mass, inertia=tip_inertia))
    if speed is None:
        profile = LengthProfile(length_start, length_end, duration)
        end = duration + require_nonnegative("hold", hold)
    else:
        profile = LengthProfile.from_speed(length_start, float(speed), duration)
        end = duration
    for name, value in (("length_start", profile.l_start), ("length_end", profile.l_end)):
        if not value < total_length:
            raise InputError(f"{name} = {value!r} m must be below total_length = "
                             f"{total_length!r} m (part of the beam stays in the hub)")
    samples = require_int_at_least("samples", samples, 2)
    require_steps(end, step, end_name="duration" if speed is not None or hold == 0 else
                  "duration + hold")
    plant = simulate_translating_plant(link, profile, tip_amplitudes, elements=elements,
                                       end_time=end, step=require_positive("step", step),
                                       spectral_radius=spectral_radius)
    reference = simulate_translating(link, profile, tip_amplitudes, count=4, end_time=end,
                                     samples=1001)
    times = np.linspace(0.0, end, samples)
    held = np.minimum(times, profile.duration)
    frozen = frozen_frequencies(link, profile.length(held), 2) / (2 * math.pi)
    # after the motion the length (and the ODE's root) stays at its end value
    unique, back = np.unique(held, return_inverse=True)
    ode = ode_frequencies(link, profile, unique, 2)[0][back] / (2 * math.pi)

    def period(tk):
        return 1.0 / frozen_frequencies(link, [profile.length(min(tk, profile.duration))], 1)[0, 0] \
            * 2 * math.pi

    measured = plant_frequencies(plant, times, period, 2)
    return TranslatingLinkResult(link, profile, plant, reference, times, measured, ode, frozen)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``flexexu run translating-link``."""
    a = parser.add_argument
    a("--length-start", type=float, default=0.5, help="outside length at t = 0 [m] (default 0.5)")
    a("--length-end", type=float, default=0.8,
      help="outside length after the smooth motion [m] (default 0.8)")
    a("--duration", type=float, default=1.0, help="duration of the motion [s] (default 1.0)")
    a("--speed", type=float, default=None,
      help="constant axial speed [m/s] instead of the smooth profile (default: smooth)")
    a("--hold", type=float, default=0.1, help="rest after a smooth motion [s] (default 0.1)")
    a("--rhoA", type=float, default=0.331, help="mass per length [kg/m] (default 0.331)")
    a("--EI", type=float, default=1165.5, help="bending stiffness [N m²] (default 1165.5)")
    a("--total-length", type=float, default=1.0, help="whole beam length [m] (default 1.0)")
    a("--tip-mass", type=float, default=0.1, help="tip mass [kg] (default 0.1)")
    a("--tip-inertia", type=float, default=0.0,
      help="tip rotary inertia about the beam end [kg m²] (default 0)")
    a("--elements", type=int, default=20, help="plant base mesh over the whole beam (default 20)")
    a("--step", type=float, default=1e-4, help="plant time step [s] (default 1e-4)")


def _write_outputs(result: TranslatingLinkResult, out: Path, summary: dict) -> list[Path]:
    from flexexu.plotting import new_figure, plain_log_labels, save_png

    out.mkdir(parents=True, exist_ok=True)
    r, ref = result.plant, result.reference
    written = [out / "summary.json", out / "plant.csv", out / "reference.csv"]
    written[0].write_text(json_text(summary) + "\n")
    r.to_csv(written[1])
    ref.to_csv(written[2])
    fig, ax = new_figure(7, 5.5, 2, 1, sharex=True, left=0.8, top=0.35, hspace=0.15)
    ax[0].plot(r.t, r.length, label="plant (sliding coordinate)")
    ax[0].plot(ref.t, ref.length, "k--", lw=0.8, label="prescribed l(t)")
    ax[0].set_ylabel("outside length l [m]")
    ax[0].legend()
    ax[0].set_title("Translating link: length and tip deflection")
    ax[1].plot(r.t, 1e3 * r.tip_deflection, label="Exudyn plant")
    ax[1].plot(ref.t, 1e3 * ref.tip_deflection, "--", lw=0.8, label="time-varying modes")
    ax[1].set_ylabel("tip deflection [mm]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend()
    written.append(save_png(fig, out / "length_tip.png"))
    fig, ax = new_figure(7, 4, left=0.8, top=0.35)
    for i in range(2):
        ax.plot(result.times, result.frequency_frozen_hz[:, i], "k:", label=None if i else
                "frozen roots")
        ax.plot(result.times, result.frequency_ode_hz[:, i], "-", label=None if i else "dβ/dt ODE")
        ax.plot(result.times, result.frequency_plant_hz[:, i], "o", label=None if i else
                "plant (short windows)")
    ax.set_yscale("log")
    plain_log_labels(ax.yaxis)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("bending frequency [Hz]")
    ax.set_title("Lowest two bending frequencies along the motion")
    ax.legend()
    written.append(save_png(fig, out / "frequencies.png"))
    return written


def cli(args: argparse.Namespace) -> int:
    """Run from parsed options; print a summary; write outputs to ``args.out`` if given."""
    result = run(length_start=args.length_start, length_end=args.length_end,
                 duration=args.duration, speed=args.speed, hold=args.hold, rhoA=args.rhoA,
                 EI=args.EI, total_length=args.total_length, tip_mass=args.tip_mass,
                 tip_inertia=args.tip_inertia, elements=args.elements, step=args.step)
    offer(lambda: translating_scene(result.plant, "Translating link through a prismatic hub"))
    s = result.summary()
    written = _write_outputs(result, Path(args.out), s) if getattr(args, "out", None) else []
    if getattr(args, "json", False):
        print(json_text(s))
        return 0
    print(f"# translating link, {s['profile']} l: {s['length_start_m']:g} -> "
          f"{result.profile.l_end:g} m in {s['duration_s']:g} s (max U = "
          f"{s['max_speed_m_s']:.3g} m/s, U/Ug = {s['speed_ratio_U_over_Ug']:.2g})")
    print(f"# {s['elements']} elements, h = {s['step_s']:g} s")
    print(f"{'t [s]':>7} {'l [m]':>7}  {'plant f1, f2 [Hz]':>18}  {'ODE f1, f2 [Hz]':>18}")
    for t, l, fp, fo in zip(s["times_s"], s["length_m"], s["frequency_plant_hz"],
                            s["frequency_ode_hz"]):
        meas = "  ".join("   --  " if v is None else f"{v:7.2f}" for v in fp)
        print(f"{t:7.3f} {l:7.4f}  {meas:>18}  {fo[0]:8.2f} {fo[1]:8.2f}")
    print(f"tip deflection max {s['tip_deflection_max_m']:.4g} m, plant - reference max "
          f"{s['tip_deflection_difference_max_m']:.3g} m")
    print(f"energy change: plant {s['energy_change_plant_J']:.5g} J, reference "
          f"{s['energy_change_reference_J']:.5g} J")
    print(f"energy balance error (prismatic-joint work): plant "
          f"{s['energy_balance_error']:.2e}, reference {s['energy_balance_error_reference']:.2e}; "
          f"wall time {s['wall_time_s']:.1f} s")
    for path in written:
        print(f"# wrote {path}")
    return 0
