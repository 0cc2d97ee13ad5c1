"""Any serial arm from a mechanism file, simulated in the Exudyn plants (``flexexu run chain``).

The file (:mod:`flexexu.mechanisms.chain_file`) is read once; a planar arm runs in the Exudyn
planar plant (:func:`flexexu.plant.runner.simulate`: ANCF or rigid links, springs, dampers,
friction, constant joint torques, plastic locks), a spatial arm in the Exudyn spatial plant
(:func:`flexexu.plant.spatial.simulate_arm`, constant joint torques, prescribed joint motions,
from the file's initial angles and rates), both with the ``[simulation]`` settings of the file
unless overridden.

Use::

    from flexexu.mechanisms import chain_run
    result = chain_run.run("arm.toml", end_time=2.0)     # a ChainRun
    result.summary()["tip_position_final_m"]

The summary has the keys of the built-in chains: final joint angles and rates, the lock
events, the energies (initial, final, largest drift of the energy balance) and the tip
position; ``--out DIR`` writes ``summary.json``, ``timeseries.csv`` and the plots
``joint_angles.png`` and ``energy.png``.
"""

from __future__ import annotations

import argparse
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexexu.errors import InputError

__all__ = ["ChainRun", "add_arguments", "cli", "run", "write_outputs"]


@dataclass(frozen=True)
class ChainRun:
    """One simulation of a mechanism file's arm.

    Attributes
    ----------
    mechanism : flexexu.mechanisms.chain_file.Mechanism
    variant : {"flexible", "rigid"}
    end_time : float
        Simulated time [s].
    run : flexexu.results.TimeResponse
        The plant's result (planar: :class:`flexexu.plant.runner.RunResult`; spatial:
        :class:`flexexu.plant.spatial.ArmRun`).
    joint_angles, joint_rates : numpy.ndarray
        (n, joints) joint coordinates [rad] and rates [rad/s], joint 1 first.
    tip : numpy.ndarray
        (n, 2) planar or (n, 3) spatial position of the last link's tip [m].
    energy : dict
        Name → (n,) energy series [J] ("kinetic", "strain", "spring", "gravity", "total" and,
        "torque_work" (work of the constant joint torques), "motion_work" (spatial prescribed
        joints) and "balance": total + dissipated + lock losses − the works of torques,
        prescribed motions and loads, minus its value at t = 0 (zero for an exact integration
        without bending damping; spatial: total − the works).
    wall_time : float
        Wall-clock time of the run [s].
    """

    mechanism: object
    variant: str
    end_time: float
    run: object
    joint_angles: np.ndarray
    joint_rates: np.ndarray
    tip: np.ndarray
    energy: dict
    wall_time: float = 0.0
    messages: tuple = field(default=())

    @property
    def t(self) -> np.ndarray:
        """Sample times [s]."""
        return np.asarray(self.run.t)

    def events(self) -> list[dict]:
        """Lock events (planar), joints numbered from 1 as in the file."""
        out = []
        for ev in getattr(self.run, "events", ()):
            out.append({"joint": ev.joint + 1, "time_s": ev.time,
                        "lock_angle_rad": ev.lock_angle, "locked_angle_rad": ev.locked_angle,
                        "rate_before_rad_s": ev.rate_before,
                        "kinetic_energy_before_J": ev.ke_before,
                        "kinetic_energy_after_J": ev.ke_after, "energy_loss_J": ev.energy_loss})
        return out

    def summary(self) -> dict:
        """The run's numbers (JSON-ready; joints numbered from 1)."""
        n = self.joint_angles.shape[1]
        e = self.energy
        total = e["total"]
        balance = e["balance"]
        scale = max(float(np.max(np.abs(total))), 1e-300)
        return _plain({
            "mechanism": self.mechanism.name,
            "file": self.mechanism.source,
            "kind": self.mechanism.kind,
            "variant": self.variant,
            "end_time_s": self.end_time,
            "elements": list(self.mechanism.elements) if self.variant == "flexible" else None,
            "joint_angles_initial_rad": {f"joint{k + 1}": self.joint_angles[0, k]
                                         for k in range(n)},
            "joint_angles_final_rad": {f"joint{k + 1}": self.joint_angles[-1, k]
                                       for k in range(n)},
            "joint_rates_final_rad_s": {f"joint{k + 1}": self.joint_rates[-1, k]
                                        for k in range(n)},
            "lock_events": self.events(),
            "locked_joints": sorted({ev["joint"] for ev in self.events()}),
            "energy_initial_J": {k: v[0] for k, v in e.items()},
            "energy_final_J": {k: v[-1] for k, v in e.items()},
            "energy_balance_drift_relative": float(np.max(np.abs(balance))) / scale,
            "tip_position_initial_m": list(self.tip[0]),
            "tip_position_final_m": list(self.tip[-1]),
            "samples": int(self.t.size),
            "messages": list(self.messages),
            "wall_time_s": self.wall_time,
        })


def _plain(x):
    """numpy → JSON-ready Python values (non-finite numbers → None)."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (float, np.floating)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def _run_planar(mech, variant: str, end_time: float, step, output_interval, rho):
    from flexexu.plant.runner import simulate

    tol = {"relative_tolerance": mech.settings.relative_tolerance} if variant == "flexible" \
        else {}
    res = simulate(mech.chain, end_time, step=step, variant=variant,
                   output_interval=output_interval, spectral_radius=rho, **tol)
    tips = np.asarray(res.tip_positions)[:, -1, :]
    energy = {"kinetic": res.kinetic_energy, "strain": res.strain_energy,
              "spring": res.spring_energy, "total": res.total_energy}
    if "gravity_energy" in res:
        energy["gravity"] = res["gravity_energy"]
    energy = {k: np.asarray(v, dtype=float) for k, v in energy.items()}
    q = np.asarray(res.joint_angles)
    energy["torque_work"] = _torque_work(mech, q)
    energy["balance"] = np.asarray(res.energy_balance, dtype=float) - energy["torque_work"]
    messages = []
    for i in range(1, mech.n_joints + 1):
        jt = mech.joint(i)
        if jt["lock_angle"] is not None and res.lock_time(i - 1) is None:
            messages.append(f"joint {i} did not lock within end_time = {end_time:g} s")
    return res, q, np.asarray(res.joint_rates), tips, energy, tuple(messages)


def _torque_work(mech, q: np.ndarray) -> np.ndarray:
    """Work of the constant joint torques, sum of tau_i (q_i - q_i(0)) [J]."""
    tau = np.array([mech.joint(i)["torque"] for i in range(1, mech.n_joints + 1)])
    return (q - q[0]) @ tau


def _run_spatial(mech, variant: str, end_time: float, step, rho):
    if variant != "flexible":
        raise InputError(f"variant = {variant!r}: a spatial arm runs with its flexible links "
                         "only (the rigid variant is for planar arms)")
    from flexexu.mechanisms.chain_file import require_exudyn_spatial
    from flexexu.plant.spatial import (
        ArmConfiguration,
        ArmSolverSettings,
        build_arm3d,
        simulate_arm,
    )

    require_exudyn_spatial(mech)
    config = ArmConfiguration(joint_angles=mech.initial_joints, joint_rates=mech.initial_rates)
    model = build_arm3d(mech.spec_for("amm", pinned=False), config,
                        elements=list(mech.elements) or 4, motions=mech.motions or None,
                        base=mech.spatial_base)
    torques = tuple(mech.joint(i)["torque"] for i in range(1, mech.n_joints + 1))
    solver = ArmSolverSettings(step_size=step if step is not None else 1e-3,
                               spectral_radius=rho,
                               relative_tolerance=mech.settings.relative_tolerance)
    res = simulate_arm(model, end_time, torque_law=lambda t, state: torques, solver=solver,
                       record_energy=True, quiet=True)
    e = np.asarray(res.energy, dtype=float)
    energy = {"kinetic": e[:, 0], "strain": e[:, 1], "gravity": e[:, 2], "spring": e[:, 3],
              "total": e.sum(axis=1)}
    q = np.asarray(res["joint_angles"])
    energy["torque_work"] = _torque_work(mech, q)
    energy["balance"] = energy["total"] - energy["total"][0] - energy["torque_work"]
    if mech.motions:  # the work of the prescribed-motion constraints (inverse dynamics)
        power = np.nansum(np.asarray(res["motion_torques"]) * np.asarray(res["joint_rates"]),
                          axis=1)
        t = np.asarray(res.t)
        energy["motion_work"] = np.concatenate(
            [[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
        energy["balance"] = energy["balance"] - energy["motion_work"]
    messages = ()
    if any(mech.joint(i)["damping"] or mech.joint(i)["friction_coulomb"] or
           mech.link(i)["bending_damping"] for i in range(1, mech.n_joints + 1)):
        messages = (("the spatial plant does not record dissipated energy: the balance "
                     "drifts by what the dampers take out"),)
    return res, q, np.asarray(res["joint_rates"]), np.asarray(res["tip_position"]), energy, \
        messages


def run(mechanism, variant: str | None = None, end_time: float | None = None,
        step: float | None = None, progress=None) -> ChainRun:
    """Simulate the arm of a mechanism file.

    Parameters
    ----------
    mechanism : str, Path or flexexu.mechanisms.chain_file.Mechanism
        The file (or a shipped file's name, e.g. ``"deluca_siciliano"``) or the loaded file.
    variant : {"flexible", "rigid"}, optional
        Default ``[simulation] variant``.
    end_time : float, optional
        Simulated time [s] (default ``[simulation] end_time``).
    step : float, optional
        Time step [s] (default the file's step of the variant, else automatic).
    progress : file-like, optional
        Where to print one progress line (e.g. ``sys.stderr``).

    Returns
    -------
    ChainRun
    """
    from flexexu._checks import require_positive
    from flexexu.mechanisms.chain_file import VARIANTS, Mechanism, read_mechanism_file

    mech = mechanism if isinstance(mechanism, Mechanism) else read_mechanism_file(mechanism)
    s = mech.settings
    variant = s.variant if variant is None else variant
    if variant not in VARIANTS:
        raise InputError(f"variant = {variant!r}; allowed: {', '.join(VARIANTS)}")
    end_time = s.end_time if end_time is None else require_positive("end_time", end_time)
    step = s.step_for(variant) if step is None else require_positive("step", step)
    if progress is not None:
        print(f"# {mech.name}: {mech.kind} arm, {variant}, 0 to {end_time:g} s ...",
              file=progress, flush=True)
    wall0 = _time.perf_counter()
    if mech.kind == "planar":
        res, q, v, tip, energy, msgs = _run_planar(mech, variant, end_time, step,
                                                   s.output_interval, s.spectral_radius)
    else:
        res, q, v, tip, energy, msgs = _run_spatial(mech, variant, end_time, step,
                                                    s.spectral_radius)
    return ChainRun(mechanism=mech, variant=variant, end_time=end_time, run=res,
                    joint_angles=q, joint_rates=v, tip=tip, energy=energy,
                    wall_time=_time.perf_counter() - wall0, messages=msgs)


def write_outputs(result: ChainRun, out: Path, summary: dict | None = None) -> list[Path]:
    """Write ``summary.json``, ``timeseries.csv``, ``joint_angles.png`` and ``energy.png`` to
    ``out`` (created); returns the paths written."""
    from flexexu.plotting import new_figure, save_png
    from flexexu.results import json_text

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    path = out / "summary.json"
    path.write_text(json_text(summary if summary is not None else result.summary(), reasons={}) + "\n")
    files.append(path)
    cols = {"t_s": result.t}
    for k in range(result.joint_angles.shape[1]):
        cols[f"joint{k + 1}_rad"] = result.joint_angles[:, k]
        cols[f"joint{k + 1}_rate_rad_s"] = result.joint_rates[:, k]
    for k, axis in enumerate("xyz"[:result.tip.shape[1]]):
        cols[f"tip_{axis}_m"] = result.tip[:, k]
    for name, values in result.energy.items():
        cols[f"{name}_energy_J"] = values
    path = out / "timeseries.csv"
    data = np.column_stack([np.asarray(c, dtype=float) for c in cols.values()])
    np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
    files.append(path)
    fig, ax = new_figure(8, 4, left=0.8, top=0.35)
    for k in range(result.joint_angles.shape[1]):
        ax.plot(result.t, np.degrees(result.joint_angles[:, k]), label=f"joint {k + 1}")
    for ev in result.events():
        ax.axvline(ev["time_s"], color="k", lw=0.8, ls=":")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("joint angle [deg]")
    ax.set_title(f"{result.mechanism.name}: joint angles (dotted: locks)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    files.append(save_png(fig, out / "joint_angles.png"))
    fig, ax = new_figure(8, 4, left=0.8, top=0.35)
    for name, values in result.energy.items():
        ax.plot(result.t, values, label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("energy [J]")
    ax.set_title(f"{result.mechanism.name}: energies (generalized-α ρ∞ = "
                 f"{result.mechanism.settings.spectral_radius:g}; 1 = no numerical damping)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    files.append(save_png(fig, out / "energy.png"))
    return files


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``flexexu run chain``."""
    parser.add_argument("--params", type=Path, required=True,
                        help="mechanism file (TOML; see the README), or the name of a shipped "
                             "one: solar_panel, three_r_arm, deluca_siciliano")
    parser.add_argument("--variant", default=None,
                        help="flexible | rigid (default: the file's [simulation] variant)")
    parser.add_argument("--end-time", type=float, default=None,
                        help="simulated time [s] (default: the file's end_time)")
    parser.add_argument("--step", type=float, default=None,
                        help="time step [s] (default: the file's step, else automatic)")


def cli(args: argparse.Namespace) -> int:
    """Run from parsed options; print a summary; write outputs to ``args.out`` if given."""
    from flexexu.errors import SolverError
    from flexexu.results import json_text

    result = run(args.params, variant=args.variant, end_time=args.end_time, step=args.step,
                 progress=None if getattr(args, "json", False) else sys.stderr)
    from flexexu.animation import offer
    from flexexu.mechanisms.scenes import run_scene

    offer(lambda: run_scene(result.run, f"{result.mechanism.name}: {args.params.name}"))
    summary = result.summary()
    written = write_outputs(result, Path(args.out), summary) if getattr(args, "out", None) \
        else []
    if not np.all(np.isfinite(result.joint_angles)):
        raise SolverError(f"{result.mechanism.name}: the state became non-finite")
    if getattr(args, "json", False):
        print(json_text(summary, reasons={}))
        return 0
    s = summary
    angles = ", ".join(f"{k} {v:.6g}" for k, v in s["joint_angles_final_rad"].items())
    print(f"# {s['mechanism']} ({s['kind']}, {s['variant']}), 0 to {s['end_time_s']:g} s, "
          f"wall time {s['wall_time_s']:.1f} s")
    print(f"final joint angles [rad]: {angles}")
    for ev in s["lock_events"]:
        print(f"joint {ev['joint']} locked at {ev['time_s']:.6g} s (kinetic energy "
              f"{ev['kinetic_energy_before_J']:.4g} -> {ev['kinetic_energy_after_J']:.4g} J)")
    tip = ", ".join(f"{x:.6g}" for x in s["tip_position_final_m"])
    print(f"final tip position [m]: ({tip}); energy balance drift "
          f"{s['energy_balance_drift_relative']:.2g} of the largest total")
    for msg in s["messages"]:
        print(f"# {msg}")
    for path in written:
        print(f"# wrote {path}")
    return 0
