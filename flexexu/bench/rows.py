"""Benchmark rows, targets, timing helpers, verdicts and the text report."""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

__all__ = [
    "ARRAY_ELEMENTS",
    "ARRAY_PROFILES",
    "GROUPS",
    "TARGETS",
    "ArrayProfile",
    "BenchReport",
    "BenchRow",
    "Target",
    "TargetResult",
    "format_report",
    "time_calls",
    "time_runs",
]


#: Benchmark groups, in run order.
GROUPS = ("peer", "array", "slewing", "arm", "controller", "inhouse", "sweep")

#: Flexible element counts per link of the array benchmark.
ARRAY_ELEMENTS = (2, 8, 16)

ARRAY_END_TIME = 10.0
QUICK_ARRAY_END_TIME = 3.2  # still past both locks of the default chain (2.90 s, 2.98 s)
INHOUSE_ARRAY_END_TIME = 2.5  # free deployment before the joint-2 lock
QUICK_INHOUSE_ARRAY_END_TIME = 1.0


@dataclass(frozen=True)
class ArrayProfile:
    """Solver settings of an array benchmark row.

    Attributes
    ----------
    name : str
        Profile name.
    description : str
        What it is and why.
    step : float or None
        Time step h [s]; None: the model's own step.
    relative_tolerance : float or None
        Newton relative tolerance of :func:`flexexu.plant.runner.simulate`; None: the model's.
    axial_stiffness : float or None
        EA [N] of both links; None: the model's (the section's E·A).
    elements : tuple of int or None
        Element counts the profile runs with (None: all of :data:`ARRAY_ELEMENTS`).
    """

    name: str
    description: str
    step: float | None = None
    relative_tolerance: float | None = None
    axial_stiffness: float | None = None
    elements: tuple | None = None


#: Solver profiles of the flexible array (see the module docstring).
ARRAY_PROFILES = (
    ArrayProfile("model", "the model's own step, rho_inf and Newton relTol (the parameter "
                          "file's, chosen by the study solar_panel_numerics), EA of the section"),
    ArrayProfile("tuned", "h = 1e-3 s, Newton relTol 1e-6 (the previous defaults), EA of the "
                          "section: numerics only", step=1e-3, relative_tolerance=1e-6),
    ArrayProfile("tuned-ea", "as 'tuned' with EA = 1e6 N (modelling choice: bending frequencies "
                             "unchanged, first axial mode 91 Hz instead of 320 Hz)",
                 step=2e-3, relative_tolerance=1e-3, axial_stiffness=1e6, elements=(8,)),
    ArrayProfile("fast", "h = 5e-3 s, relTol 1e-3, EA = 1e5 N (axial mode 29 Hz): what the "
                         "0.5 s target takes; lock times shift by ms (dt_lock)",
                 step=5e-3, relative_tolerance=1e-3, axial_stiffness=1e5, elements=(8,)),
)


@dataclass(frozen=True)
class Target:
    """A performance target, judged on one benchmark row.

    Attributes
    ----------
    name : str
    requirement : str
        Human-readable statement.
    row : str
        Key (``group/case``) of the benchmark row it is judged on.
    quantity : str
        Row field compared with ``limit``: "wall" (median wall time [s], CPU beside it),
        "speed" (simulated seconds per wall second), "us" (µs per call, wall median),
        "ratio" (CPU-time ratio of the row to its peer measured in the same run, wall ratio
        beside it), "rss" (peak resident set size [MB]) or "result:KEY" (``results[KEY]``).
    limit : float
    sense : str
        "max" (value <= limit) or "min" (value >= limit).
    unit : str
    """

    name: str
    requirement: str
    row: str
    quantity: str
    limit: float
    sense: str
    unit: str


#: The targets, judged on these rows.
TARGETS = (
    Target("array_vs_peer", "flexexu run solar-panel --variant flexible --elements 8 "
           "--end-time 10 --no-plots: whole process <= 1.3x the CPU of the raw-Exudyn peer",
           "peer/array-8", "ratio", 1.3, "max", "x peer"),
    Target("array_memory", "array, 32 elements/link, 10 s: peak RSS < 500 MB",
           "peer/array-32-memory", "rss", 500.0, "max", "MB"),
    Target("arm_vs_peer", "flexexu run three-r-arm --case 1 (2 s, model-based controller every "
           "step): whole process <= 1.5x the CPU of the same plant with a raw PD law",
           "peer/arm-case-1", "ratio", 1.5, "max", "x peer"),
    Target("arm_python_per_step", "3R arm: Python per step (controller, reference, state read, "
           "torque write: CPU of the PreStep work) <= 150 us", "peer/arm-case-1",
           "result:python_cpu_per_step_us", 150.0, "max", "us"),
    Target("sweep_speedup", "robustness sweep in 2 processes >= 1.7x faster (wall) than "
           "serially (needs an otherwise idle machine: see the load average and the speed-up "
           "possible at that load)",
           "sweep/robustness-2", "result:speedup_wall", 1.7, "min", "x"),
    Target("array_plots", "the array's four figures <= 0.5 s CPU (run with plots minus run "
           "without)", "peer/array-8-plots", "result:plots_cpu_s", 0.5, "max", "s"),
) + tuple(
    Target(f"array_8_{p.name}", f"flexible array, 8 elements/link, 10 s of motion in <= 0.5 s "
           f"(profile {p.name})", f"array/flexible-8-{p.name}", "wall", 0.5, "max", "s")
    for p in ARRAY_PROFILES
) + (
    Target("arm_case1", "3R arm with Python model-based controller, >= 4 elements/link, "
           ">= 2x real time (Case 1)", "arm/case-1", "speed", 2.0, "min", "x real time"),
    Target("arm_case2", "3R arm with Python model-based controller, >= 4 elements/link, "
           ">= 2x real time (Case 2)", "arm/case-2", "speed", 2.0, "min", "x real time"),
    Target("controller_eval", "one evaluation of the model-based controller (3R arm, "
           "tau = alpha tau' + beta with M, C, G, K) <= 50 us", "controller/law-amm2-spatial",
           "us", 50.0, "max", "us"),
)


@dataclass
class BenchRow:
    """One measurement.

    Attributes
    ----------
    group, case : str
        Group (:data:`GROUPS`) and case name; ``key`` = "group/case".
    engine : str
        "exudyn", "in-house" or "python".
    status : str
        "ok", "not available" (model missing) or "failed".
    simulated_time : float or None
        Simulated time [s] of one run.
    wall, cpu : float or None
        Median wall-clock and CPU time of one run [s] (one call for the controller group).
    wall_runs, cpu_runs : list of float
        All repeats.
    us_per_call, cpu_us_per_call : float or None
        Controller group: median µs per evaluation (wall, CPU).
    settings : dict
        Element counts, step, tolerances, ρ∞, EA, integrator, … used.
    counters : dict
        Solver counters (steps, Newton iterations, Jacobians, …) of the last repeat.
    results : dict
        Outcome (lock times, errors, agreement with the other engine, …).
    note : str
    """

    group: str
    case: str
    engine: str
    status: str = "ok"
    simulated_time: float | None = None
    wall: float | None = None
    cpu: float | None = None
    wall_runs: list = field(default_factory=list)
    cpu_runs: list = field(default_factory=list)
    us_per_call: float | None = None
    cpu_us_per_call: float | None = None
    settings: dict = field(default_factory=dict)
    counters: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict)
    note: str = ""

    @property
    def key(self) -> str:
        """``group/case``."""
        return f"{self.group}/{self.case}"

    @property
    def speed(self) -> float | None:
        """Simulated seconds per wall second (median)."""
        if self.simulated_time is None or not self.wall:
            return None
        return self.simulated_time / self.wall

    @property
    def cpu_speed(self) -> float | None:
        """Simulated seconds per CPU second (median)."""
        if self.simulated_time is None or not self.cpu:
            return None
        return self.simulated_time / self.cpu

    def to_dict(self) -> dict:
        """JSON-ready dict (with ``key``, ``speed``, ``cpu_speed``)."""
        d = asdict(self)
        d.update(key=self.key, speed=self.speed, cpu_speed=self.cpu_speed)
        return _jsonable(d)


@dataclass(frozen=True)
class TargetResult:
    """Verdict on one :class:`Target`.

    Attributes
    ----------
    target : Target
    value, cpu_value : float or None
        Measured value from the wall-time and the CPU-time median.
    verdict : str
        "met", "MISSED" or "not measured" (wall-time median).
    cpu_verdict : str
        The same on CPU time.
    note : str
    """

    target: Target
    value: float | None
    cpu_value: float | None
    verdict: str
    cpu_verdict: str
    note: str = ""

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        d = asdict(self.target)
        d.update(value=self.value, cpu_value=self.cpu_value, verdict=self.verdict,
                 cpu_verdict=self.cpu_verdict, note=self.note)
        return _jsonable(d)


@dataclass
class BenchReport:
    """All rows, the target verdicts and the machine.

    Attributes
    ----------
    rows : list of BenchRow
    targets : list of TargetResult
    machine : dict
        Platform, CPU count, load averages before/after, versions.
    options : dict
        Repeats, quick mode, groups, element counts, end times.
    wall_time : float
        Wall time of the whole suite [s].
    """

    rows: list
    targets: list
    machine: dict
    options: dict
    wall_time: float = 0.0

    def row(self, key: str) -> BenchRow | None:
        """The row ``group/case`` (None if absent)."""
        for r in self.rows:
            if r.key == key:
                return r
        return None

    def to_dict(self) -> dict:
        """One JSON-ready object."""
        return _jsonable({"machine": self.machine, "options": self.options,
                          "wall_time_s": self.wall_time,
                          "rows": [r.to_dict() for r in self.rows],
                          "targets": [t.to_dict() for t in self.targets]})


# ------------------------------------------------------------------------------------ timing
def time_runs(fn: Callable[[], object], repeats: int) -> tuple[list, list, object]:
    """Run ``fn`` ``repeats`` times; returns (wall times [s], CPU times [s], last result)."""
    walls, cpus, out = [], [], None
    for _ in range(max(int(repeats), 1)):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        cpus.append(time.process_time() - c0)
        walls.append(time.perf_counter() - w0)
    return walls, cpus, out


def time_calls(fn: Callable[[], object], calls: int, batch: int = 20) -> tuple[float, float]:
    """Median wall and CPU µs per call of ``fn`` over batches of ``batch`` calls (one warm-up
    call first)."""
    fn()
    walls, cpus = [], []
    for _ in range(max(calls // batch, 1)):
        w0, c0 = time.perf_counter(), time.process_time()
        for _ in range(batch):
            fn()
        walls.append((time.perf_counter() - w0) / batch)
        cpus.append((time.process_time() - c0) / batch)
    return 1e6 * statistics.median(walls), 1e6 * statistics.median(cpus)


def _median(xs):
    return statistics.median(xs) if xs else None


def _jsonable(x):
    """Plain Python types (numpy scalars/arrays → float/list, non-finite → None)."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if hasattr(x, "tolist"):
        return _jsonable(x.tolist())
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, (bool, int, str)) or x is None:
        return x
    return str(x)


def _failed(group: str, case: str, engine: str, exc: BaseException) -> BenchRow:
    return BenchRow(group, case, engine, status="failed", note=f"{type(exc).__name__}: {exc}")


# ------------------------------------------------------------------------------------ verdicts
def _judge(report_rows: list) -> list:
    by_key = {r.key: r for r in report_rows}
    out = []
    for tg in TARGETS:
        row = by_key.get(tg.row)
        if row is None or row.status != "ok":
            why = "row not run" if row is None else f"{row.status}: {row.note}"
            out.append(TargetResult(tg, None, None, "not measured", "not measured", why))
            continue
        if tg.quantity == "wall":
            value, cpu_value = row.wall, row.cpu
            scale = ARRAY_END_TIME / row.simulated_time if row.simulated_time else 1.0
            value, cpu_value = value * scale, cpu_value * scale
            note = "" if scale == 1.0 else (f"scaled from a {row.simulated_time:g} s run "
                                            f"(×{scale:.3g}; quick mode, indicative)")
        elif tg.quantity == "speed":
            value, cpu_value, note = row.speed, row.cpu_speed, ""
        elif tg.quantity == "ratio":
            value, cpu_value = row.results.get("wall_ratio"), row.results.get("cpu_ratio")
            note = f"vs {row.results.get('peer_row')}, same run"
        elif tg.quantity == "rss":
            value = cpu_value = row.counters.get("peak_rss_mb")
            note = ""
        elif tg.quantity.startswith("result:"):
            value = cpu_value = row.results.get(tg.quantity.split(":", 1)[1])
            note = ""
        else:
            value, cpu_value, note = row.us_per_call, row.cpu_us_per_call, ""

        def verdict(v, tg=tg):
            if v is None:
                return "not measured"
            ok = v <= tg.limit if tg.sense == "max" else v >= tg.limit
            return "met" if ok else "MISSED"

        if tg.row.startswith("arm/") and row.settings.get("elements", 4) < 4:
            note = (note + "; " if note else "") + "fewer than 4 elements per link"
        out.append(TargetResult(tg, value, cpu_value, verdict(value), verdict(cpu_value), note))
    return out


# ------------------------------------------------------------------------------------ output
def _f(x, fmt="{:.3g}") -> str:
    return "-" if x is None else fmt.format(x)


def format_report(report: BenchReport) -> str:
    """The table and the target verdicts as text."""
    lines = []
    m = report.machine
    lines.append(f"# flexexu bench: {m.get('platform')}, {m.get('cpu_count')} cores, Exudyn "
                 f"{m.get('exudyn')}, load average {m.get('load_average_before')} → "
                 f"{m.get('load_average_after')}; {report.options.get('repeats')} repeat(s), "
                 f"medians{' (quick)' if report.options.get('quick') else ''}")
    head = ["case", "engine", "elem", "h [s]", "relTol", "EA [N]", "sim [s]", "wall [s]",
            "CPU [s]", "sim/wall", "sim/CPU", "it/step", "jac/step", "result"]
    table = []
    for r in report.rows:
        if r.group == "controller":
            continue
        s, c = r.settings, r.counters
        ea = s.get("EA")
        result = r.note if r.status != "ok" else _result_text(r)
        table.append([r.key, r.engine, _f(s.get("elements"), "{}"),
                      _f(s.get("step"), "{:.3g}"), _f(s.get("relative_tolerance"), "{:.0e}"),
                      "-" if not ea else f"{min(ea):.3g}", _f(r.simulated_time, "{:g}"),
                      _f(r.wall), _f(r.cpu), _f(r.speed, "{:.2f}"), _f(r.cpu_speed, "{:.2f}"),
                      _f(c.get("newton_iterations_per_step"), "{:.2f}"),
                      _f(c.get("jacobians_per_step"), "{:.2f}"),
                      result if r.status == "ok" else f"{r.status.upper()}: {result}"])
    lines += _table(head, table)
    ctl = [r for r in report.rows if r.group == "controller"]
    if ctl:
        lines.append("")
        lines += _table(["controller evaluation", "coords", "wall [µs]", "CPU [µs]", "what"],
                        [[r.case, _f(r.settings.get("coordinates"), "{}"),
                          _f(r.us_per_call, "{:.1f}"), _f(r.cpu_us_per_call, "{:.1f}"), r.note]
                         for r in ctl])
    lines.append("")
    lines += _table(["target", "measured (wall)", "CPU", "limit", "verdict", "CPU verdict", "note"],
                    [[t.target.requirement, _f(t.value, "{:.3g}"), _f(t.cpu_value, "{:.3g}"),
                      (f"{'<=' if t.target.sense == 'max' else '>='} {t.target.limit:g} "
                       f"{t.target.unit}"), t.verdict, t.cpu_verdict, t.note]
                     for t in report.targets])
    lines.append(f"# suite wall time {report.wall_time:.1f} s")
    return "\n".join(lines)


def _result_text(r: BenchRow) -> str:
    parts = []
    locks = r.results.get("lock_times")
    if locks:
        parts.append("locks " + ", ".join(f"{k} {v:.4f} s" for k, v in locks.items()))
    dt = r.results.get("dt_lock_vs_model_ms")
    if dt:
        parts.append("dt_lock " + ", ".join(f"{v:+.2f}" for v in dt.values()) + " ms vs model")
    if "cpu_ratio" in r.results:
        parts.append(f"{r.results['cpu_ratio']:.2f}x the CPU of {r.results.get('peer_row')}")
    dt = r.results.get("dt_lock_vs_peer_ms")
    if dt:
        parts.append("dt_lock " + ", ".join(f"{k} {v:+.3f}" for k, v in dt.items())
                     + " ms vs peer")
    if "extra_cpu_per_step_us" in r.results:
        parts.append(f"{r.results['extra_cpu_per_step_us']:.0f} us CPU per step beyond the peer"
                     " (start-up included)")
    if "python_cpu_per_step_us" in r.results:
        parts.append(f"Python {r.results['python_cpu_per_step_us']:.0f} us CPU per step")
    if "speedup_wall" in r.results:
        parts.append(f"speed-up {r.results['speedup_wall']:.2f}x (wall) vs 1 process")
    if "ideal_speedup_given_load" in r.results and "speedup_wall" in r.results:
        parts.append(f"{r.results['ideal_speedup_given_load']:.2f}x possible at this load")
    if "parallel_capacity" in r.results:
        parts.append("two busy loops got " + "/".join(f"{c:.2f}" for c in
                                                     r.results["parallel_capacity"])
                     + "x one (before each repeat, after)")
    if "worker_startup_s" in r.results:
        parts.append(f"worker server start-up {r.results['worker_startup_s']:.2f} s (before)")
    if r.results.get("same_results_as_serial") is False:
        parts.append("RESULTS DIFFER from the serial run")
    if "load_average" in r.results:
        parts.append("load average " + " -> ".join(f"{x:.1f}" for x in r.results["load_average"]))
    if "plots_cpu_s" in r.results:
        parts.append(f"figures {r.results['plots_cpu_s']:.2f} s CPU")
    if "peak_rss_mb" in r.counters:
        parts.append(f"peak RSS {r.counters['peak_rss_mb']:.0f} MB")
    out = r.results.get("output") or {}
    if "lock_times" in out:
        parts.append("locks " + ", ".join(f"{k} {v:.5f} s" for k, v in out["lock_times"].items()))
    elif "t_lock_joint2" in out:
        parts.append(f"locks joint2 {out['t_lock_joint2']:.5f} s, joint1 "
                     f"{out.get('t_lock_joint1') or float('nan'):.5f} s")
    if "exudyn_speedup_wall" in r.results:
        parts.append(f"Exudyn/in-house speed {r.results['exudyn_speedup_wall']:.2f}x wall, "
                     f"{r.results['exudyn_speedup_cpu']:.2f}x CPU")
    if "max_joint_angle_difference_rad" in r.results:
        parts.append(f"max |Δθ| {r.results['max_joint_angle_difference_rad']:.2g} rad")
    if r.results.get("failure"):
        parts.append(f"failure: {r.results['failure']}")
    return "; ".join(parts)


def _table(head: list, rows: list) -> list:
    widths = [max([len(h)] + [len(str(row[i])) for row in rows]) for i, h in enumerate(head)]
    out = ["  ".join(h.ljust(w) for h, w in zip(head, widths))]
    out += ["  ".join(str(c).ljust(w) for c, w in zip(row, widths)) for row in rows]
    return [line.rstrip() for line in out]
