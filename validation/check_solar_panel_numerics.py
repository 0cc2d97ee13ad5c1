"""Accuracy study of the two-panel array's default numerics (8 elements per link).

What the lock times and frequencies of ``flexexu run solar-panel --variant flexible
--elements 8`` converge to, and which step, ρ∞ and Newton tolerance reach that answer within
2 ms (lock times) and 0.1 % (frequencies) at the least CPU time.

* **Converged answer** — lock times: generalized-α with ρ∞ = 1 (no numerical damping: the
  trapezoidal rule's energy-conserving limit), Newton relTol 1e-8, h = 1.25e-4 s and 6.25e-5 s,
  run through both locks (3.2 s); their agreement is the reference's own error. Frequencies:
  the same two steps with ρ∞ = 0.7 over the full 10 s. Undamped, the locked joints' index-3
  constraints ring without end after the lock impulses and Newton fails (h = 1.25e-4 s stopped
  at 7.2 s after ~45 CPU minutes); at these steps the damping changes the period of the
  measured modes by O((ωh)²) ≈ 1e-6 relative (ωh ≤ 2π · 2.7 Hz · 1.25e-4 s = 2e-3), far
  below the 0.1 % judged; checked where both runs have them (the linearised frequencies after
  the locks, ρ∞ = 0.7 against 1 at the same step), and the two steps' agreement bounds what
  is left. The signal's 0.39 Hz is compared, not checked, also between the reference steps:
  with 2.7 cycles in the window its estimate moves with the other components' phases.
* **Numerical damping** — the same fine step with ρ∞ = 0.7: the cable's axial modes
  (EA = 12 EI/h², up to ~8e4 rad/s with 8 elements) are resolved by no affordable step
  (ωh ≈ 5 at h = 6.25e-5 s), so ρ∞ < 1 damps them at every step size; the shift it causes is
  reported separately from the step error.
* **Axial stiffness** — EA is the solid section's (a modelling choice: the physical value); the
  reference is repeated with EA = 1e6 N to show how much the lock times depend on it.
* **Candidates** — cheap numerics (h up to 2.5e-3 s, ρ∞ = 0.7 filtering the unresolved
  modes, relTol 1e-6 … 1e-3), each with its CPU time; the parameter file's setting is checked.

Frequencies: the plant's linearised modes about the locked configurations (the first elastic
mode after the joint-2 lock, first two after the joint-1 lock) and the first two frequencies the
matrix-pencil method identifies in the strain signal after the joint-1 lock (the first, with
2.7 cycles in the window, is compared only: the estimator, not the integrator, limits it).
``--quick`` runs 3.2 s (both locks) with the reference at h = 2.5e-4 s only.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from flexexu.mechanisms.solar_panel import load_parameters, run_panel
from flexexu.validation import StudyOutput, check, comparison, study

ELEMENTS = 8
REFERENCE = ((1.25e-4, 1.0, 1e-8), (6.25e-5, 1.0, 1e-8))  # lock times, run to LOCK_WINDOW
FREQUENCY_REFERENCE = ((1.25e-4, 0.7, 1e-8), (6.25e-5, 0.7, 1e-8))  # frequencies, 10 s
QUICK_REFERENCE = ((2.5e-4, 1.0, 1e-8),)
LOCK_WINDOW = 3.2  # [s] both joints lock before 3 s
CANDIDATES = ((1e-3, 0.7, 1e-6), (1e-3, 0.7, 1e-3), (2e-3, 0.7, 1e-4), (2e-3, 0.7, 1e-3),
              (2.5e-3, 0.7, 1e-3), (3e-3, 0.7, 1e-3), (4e-3, 0.7, 1e-3))
AXIAL_STIFFNESS = 1e6  # [N] the alternative EA of the sensitivity run
LOCK_TOLERANCE = 2e-3  # [s]
#: frequencies the signal cannot fix to 0.1 %: compared, not checked
ESTIMATOR_LIMITED = {"signal f1 after joint-1 lock": (
    "2.7 cycles of 0.39 Hz in the 7 s window: the matrix-pencil estimate moves by ~0.7 % with "
    "the other components' phases (it sits 0.1-0.8 % below the linearised 0.390 Hz); not a "
    "test of the integrator")}
FREQUENCY_TOLERANCE = 1e-3  # relative


def _params(h: float, rho: float, rtol: float, ea: float | None = None):
    p = load_parameters()
    p = p.with_values(simulation={"step": h, "spectral_radius": rho, "relative_tolerance": rtol})
    if ea is not None:  # EA = 12 EI / t² of the section: the thickness that gives EA
        p = p.with_values(**{k: {"thickness": float(np.sqrt(12 * getattr(p, k).EI / ea))}
                             for k in ("link1", "link2")})
    return p


def _measure(h, rho, rtol, end_time, ea=None) -> dict:
    c0 = time.process_time()
    r = run_panel(_params(h, rho, rtol, ea), "flexible", ELEMENTS, end_time=end_time)
    cpu = time.process_time() - c0
    freqs = {"linearised first elastic frequency after joint-2 lock":
             r.first_elastic_after_joint2_lock_hz}
    f1 = tuple(r.frequencies_after_joint1_lock_hz or ()) + (None, None)
    freqs["linearised f1 after joint-1 lock"], freqs["linearised f2 after joint-1 lock"] = f1[:2]
    if r.signal_after_joint1_lock is not None:
        s = tuple(r.signal_after_joint1_lock.frequencies_hz) + (None, None)
        freqs["signal f1 after joint-1 lock"], freqs["signal f2 after joint-1 lock"] = s[:2]
    return {"h": h, "rho": rho, "rtol": rtol, "ea": ea, "cpu": cpu,
            "locks": {"joint 2": r.t_lock_joint2, "joint 1": r.t_lock_joint1}, "freqs": freqs}


def _label(m: dict) -> str:
    ea = "" if m["ea"] is None else f", EA = {m['ea']:g} N"
    return f"h = {m['h']:g} s, rho_inf = {m['rho']:g}, relTol = {m['rtol']:g}{ea}"


def _errors(m: dict, ref: dict) -> tuple[dict, dict]:
    dt = {k: (v - ref["locks"][k]) for k, v in m["locks"].items()
          if v is not None and ref["locks"].get(k) is not None}
    df = {k: (v / ref["freqs"][k] - 1.0) for k, v in m["freqs"].items()
          if v is not None and ref["freqs"].get(k)}
    return dt, df


def _table(rows: list, ref: dict) -> str:
    lines = ["numerics                                          CPU [s]  dt joint2 [ms]  "
             "dt joint1 [ms]  max |df/f| [%]"]
    for m in rows:
        dt, df = _errors(m, ref)
        lines.append(f"{_label(m):50s} {m['cpu']:7.2f}  {1e3 * dt.get('joint 2', np.nan):+14.3f}  "
                     f"{1e3 * dt.get('joint 1', np.nan):+14.3f}  "
                     f"{100 * max((abs(x) for x in df.values()), default=np.nan):14.4f}")
    return "```\n" + "\n".join(lines) + "\n```"


def _reference_checks(out: StudyOutput, refs: list, what: str, src: str) -> None:
    """The reference's own error: its coarser step against its finer one."""
    if len(refs) < 2:
        return
    fine, coarse = refs[-1], refs[0]
    dt, df = _errors(coarse, fine)
    pair = f"h = {coarse['h']:g} vs {fine['h']:g} s"
    for k in (dt if what == "locks" else ()):
        out.checks.append(check(f"reference lock time {k}: {pair}", coarse["locks"][k],
                                fine["locks"][k], 1e-4, "s", src, "the reference converged to "
                                "0.1 ms (20x below the tolerance it judges)", relative=False))
    for k in (df if what == "freqs" else ()):
        args = (f"reference {k}: {pair}", coarse["freqs"][k], fine["freqs"][k])
        out.checks.append(comparison(*args, "Hz", src, ESTIMATOR_LIMITED[k])
                          if k in ESTIMATOR_LIMITED else
                          check(*args, 1e-4, "Hz", src, "the reference converged to 0.01 %"))


def _run(quick: bool) -> StudyOutput:
    out = StudyOutput()
    end = 3.2 if quick else 10.0
    refs = [_measure(*spec, LOCK_WINDOW) for spec in (QUICK_REFERENCE if quick else REFERENCE)]
    frefs = refs if quick else [_measure(*spec, end) for spec in FREQUENCY_REFERENCE]
    ref = {"h": refs[-1]["h"], "locks": refs[-1]["locks"], "freqs": frefs[-1]["freqs"]}
    default = load_parameters().simulation
    dflt = (default.step, default.spectral_radius, default.relative_tolerance)
    cands = (dflt,) if quick else tuple(dict.fromkeys((dflt, *CANDIDATES)))
    rows = [_measure(*spec, end) for spec in cands]
    # numerical damping at the reference step (the damped frequency reference), and EA
    extra = [] if quick else [frefs[0], _measure(*REFERENCE[0], LOCK_WINDOW, ea=AXIAL_STIFFNESS)]
    src = f"converged answer: lock times {_label(refs[-1])}" + (
        "" if quick else f"; frequencies {_label(frefs[-1])}")
    _reference_checks(out, refs, "locks", src)
    _reference_checks(out, frefs, "freqs", src)
    if not quick:  # the damping's effect on the frequency reference, measured where both exist
        for k, v in refs[0]["freqs"].items():
            if v and frefs[0]["freqs"].get(k):
                out.checks.append(check(
                    f"rho_inf = 0.7 vs 1 at h = {refs[0]['h']:g} s: {k}", frefs[0]["freqs"][k],
                    v, 1e-4, "Hz", f"undamped run {_label(refs[0])}", "the damped frequency "
                    "reference is not biased by its numerical damping (0.01 %)"))
    for m in rows:
        tag = "default" if (m["h"], m["rho"], m["rtol"]) == dflt else "candidate"
        dt, df = _errors(m, ref)
        for k in dt:
            args = (f"{tag} lock time {k} ({_label(m)})", m["locks"][k], ref["locks"][k])
            out.checks.append(check(*args, LOCK_TOLERANCE, "s", src, "accuracy target of the "
                                    "default numerics: 2 ms", relative=False) if tag == "default"
                              else comparison(*args, "s", src, f"CPU {m['cpu']:.2f} s"))
        for k in df:
            args = (f"{tag} {k} ({_label(m)})", m["freqs"][k], ref["freqs"][k])
            if tag == "default" and k not in ESTIMATOR_LIMITED:
                out.checks.append(check(*args, FREQUENCY_TOLERANCE, "Hz", src, "accuracy target "
                                        "of the default numerics: 0.1 %"))
            else:
                out.checks.append(comparison(*args, "Hz", src, ESTIMATOR_LIMITED.get(
                    k, f"CPU {m['cpu']:.2f} s")))
    for m, why in zip(extra, ("numerical damping of the unresolved (axial) modes at the "
                              "reference step", "axial stiffness EA = 1e6 N instead of the "
                              "section's (modelling choice)")):
        for k, v in m["locks"].items():
            if v is not None and ref["locks"].get(k) is not None:
                out.checks.append(comparison(f"lock time {k}: {_label(m)}", v, ref["locks"][k],
                                             "s", src, why))
    out.notes.append("Lock-time and frequency errors against the converged answer, CPU time "
                     f"of the whole run_panel ({end:g} s simulated; the undamped references "
                     f"{LOCK_WINDOW:g} s; this machine):\n"
                     + _table(refs + ([] if quick else frefs) + rows + extra[1:], ref))
    return out


@study("solar_panel_numerics", "Two-panel array: converged lock times and frequencies, and the "
       "cheapest numerics within 2 ms / 0.1 %")
def solar_panel_numerics(out_dir: Path) -> StudyOutput:
    return _run(quick=False)


@study("solar_panel_numerics_quick", "Two-panel array: the default numerics' lock times within "
       "2 ms of a converged undamped run (3.2 s)", quick=True)
def solar_panel_numerics_quick(out_dir: Path) -> StudyOutput:
    return _run(quick=True)
