"""Benchmark suite: ``flexexu bench [--json] [--repeats N] [--quick] [--only GROUP ...]``.

Measures, on this machine and in one run, medians over ``repeats`` of wall-clock time
(``time.perf_counter``) and process CPU time (``time.process_time``, the fairer number when
other processes load the machine) of the groups of :data:`GROUPS`:

* ``peer`` — whole processes against hand-written raw-Exudyn peers (:mod:`flexexu.bench.peers`):
  ``flexexu run solar-panel --variant flexible --elements 8 --end-time 10 --no-plots`` (and
  with its figures) against ``benchmarks/peer_array.py``, the peak RSS with 32 elements per
  link, and ``flexexu run three-r-arm --case 1`` against ``benchmarks/peer_arm.py``, judged
  by CPU-time ratios measured in the same run;
* ``array`` — the two-panel array (Ghosal 2010, Lecture 4) through
  :func:`flexexu.plant.runner.simulate`, 10 s of motion (both locks and the cantilever stage):
  the rigid variant and the flexible one with 2, 8 and 16 ANCF elements per link, each with
  the solver profiles of :data:`ARRAY_PROFILES`; every non-model profile reports its lock-time
  shift against the model profile of the same mesh, measured in the same run;
* ``slewing`` — the slewing link with its two-stage Python controller
  (:func:`flexexu.mechanisms.single_link.run`);
* ``arm`` — the 3R arm with its two-stage model-based controller, Case 1 and Case 2
  (:func:`flexexu.mechanisms.three_r_arm.run`);
* ``controller`` — one evaluation of the model-based controller terms (``M, C, G, K``, ``α, β``
  and the stage-I law) on the in-house Lagrangian model of the 3R arm, µs per call;
* ``inhouse`` — the same mechanisms on the in-house Lagrangian simulator beside Exudyn;
* ``sweep`` — the robustness sweep of several model errors in one process and in two (wall
  speed-up, beside the load average and the speed-up that load leaves possible: it needs an
  otherwise idle machine).

The performance targets (:data:`TARGETS`) are reported as met / MISSED on the wall-time median
(or wall ratio), with the CPU-time verdict beside it — the one to read on a shared machine. Measured numbers live in the benchmark's output, not here.

Importing this package is light: Exudyn, numpy and the mechanisms load when the suite runs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict

from flexexu.bench.rows import (
    ARRAY_ELEMENTS,
    ARRAY_END_TIME,
    ARRAY_PROFILES,
    GROUPS,
    INHOUSE_ARRAY_END_TIME,
    QUICK_ARRAY_END_TIME,
    QUICK_INHOUSE_ARRAY_END_TIME,
    TARGETS,
    ArrayProfile,
    BenchReport,
    BenchRow,
    Target,
    TargetResult,
    _jsonable,
    _judge,
    format_report,
    time_calls,
    time_runs,
)
from flexexu.bench.cases import (
    _bench_array,
    _bench_controller,
    _bench_inhouse,
    _bench_model_runs,
    _cross_ratios,
)
from flexexu.bench.peers import bench_arm_peer, bench_array_peer, bench_sweep
from flexexu.errors import InputError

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
    "add_arguments",
    "cli",
    "format_report",
    "run_benchmarks",
    "time_calls",
    "time_runs",
]


# ------------------------------------------------------------------------------------ driver
def run_benchmarks(
    repeats: int | None = None,
    quick: bool = False,
    groups: Sequence[str] | None = None,
    elements: Sequence[int] | None = None,
    array_end_time: float | None = None,
    profiles: Sequence[str] | None = None,
    calls: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> BenchReport:
    """Run the suite.

    Parameters
    ----------
    repeats : int, optional
        Repeats per case (median reported); default 3, 1 with ``quick``.
    quick : bool
        Short runs (array 3.2 s, models 1–1.2 s, a smaller sweep), one repeat, 2 and 8
        elements; the array's default-profile row with 8 elements still runs its 10 s (the
        other profiles' targets are judged on the time scaled to 10 s, indicative only).
    groups : sequence of str, optional
        Subset of :data:`GROUPS` (default all).
    elements : sequence of int, optional
        Flexible element counts of the array (default :data:`ARRAY_ELEMENTS`; (2, 8) quick).
    array_end_time : float, optional
        Simulated time of each array run [s] (default 10, 3.2 quick).
    profiles : sequence of str, optional
        Names of :data:`ARRAY_PROFILES` to run (default all).
    calls : int, optional
        Controller evaluations per case (default 2000, 400 quick).
    progress : callable, optional
        Receives progress messages.

    Returns
    -------
    BenchReport
    """
    wall0 = time.perf_counter()
    say = progress or (lambda msg: None)
    groups = tuple(GROUPS if groups is None else groups)
    for g in groups:
        if g not in GROUPS:
            raise InputError(f"group {g!r} is unknown; allowed: {', '.join(GROUPS)}")
    repeats = (1 if quick else 3) if repeats is None else int(repeats)
    if repeats < 1:
        raise InputError(f"repeats = {repeats!r} must be >= 1")
    elements = tuple((2, 8) if quick else ARRAY_ELEMENTS) if elements is None else \
        tuple(int(n) for n in elements)
    if any(n < 1 for n in elements):
        raise InputError(f"elements = {elements!r} must all be >= 1")
    t_array = (QUICK_ARRAY_END_TIME if quick else ARRAY_END_TIME) if array_end_time is None \
        else float(array_end_time)
    if not t_array > 0:
        raise InputError(f"array_end_time = {array_end_time!r} must be > 0")
    names = [p.name for p in ARRAY_PROFILES]
    profiles = tuple(names if profiles is None else profiles)
    for p in profiles:
        if p not in names:
            raise InputError(f"profile {p!r} is unknown; allowed: {', '.join(names)}")
    opts = {
        "repeats": repeats, "quick": bool(quick), "groups": groups, "elements": elements,
        "array_end_time": t_array, "array_variants": ("rigid", "flexible"),
        "profiles": tuple(p for p in ARRAY_PROFILES if p.name in profiles),
        "inhouse_array_end_time": min(QUICK_INHOUSE_ARRAY_END_TIME if quick
                                      else INHOUSE_ARRAY_END_TIME, t_array),
        "calls": (400 if quick else 2000) if calls is None else int(calls),
        "peer_end_time": QUICK_ARRAY_END_TIME if quick else 10.0,
        "peer_repeats": max(repeats, 3),  # the array pair's alternating repeats
        "sweep_repeats": 2 if quick else max(repeats, 2),
        "memory_elements": None if quick else 32,
        "arm_end_time": 2.0,  # the target's run (Case 1, 2 s) also in quick mode
        # (elements, profile) of the array rows that run the full 10 s also in quick mode
        "array_full_time_rows": ((8, "model"),) if quick and array_end_time is None else (),
    }
    say(f"expected duration: about {expected_duration(opts):.0f} s on an idle 2-core machine "
        "(longer when it is loaded)")
    machine = _machine()
    machine["bytecode"] = _compile_bytecode()
    # one BLAS thread for the in-process rows: OpenBLAS threads left spinning after one row's
    # multi-threaded call (a warm-up import, the in-house model) were charged to the next row's
    # process CPU time (measured: 10-s array solve 1.16 s CPU for 0.90 s wall)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        rows = _run_groups(opts, groups, say)
    _cross_ratios(rows)
    machine["load_average_after"] = _load()
    options = {k: v for k, v in opts.items() if k != "profiles"}
    options["profiles"] = [asdict(p) for p in opts["profiles"]]
    return BenchReport(rows, _judge(rows), machine, _jsonable(options),
                       time.perf_counter() - wall0)


def _run_groups(opts: dict, groups, say) -> list:
    """The rows of the selected groups, in the suite's order."""
    _warm_imports()
    rows = []
    if "peer" in groups:
        rows += bench_array_peer(opts, say)
        rows += bench_arm_peer(opts, say)
    if "array" in groups:
        rows += _bench_array(opts, say)
    if "slewing" in groups or "arm" in groups:
        rows += _bench_model_runs(opts, say)
    if "controller" in groups:
        rows += _bench_controller(opts, say)
    if "inhouse" in groups:
        rows += _bench_inhouse(opts, say)
    if "sweep" in groups:
        rows += bench_sweep(opts, say)
    return rows


#: Seconds of one repeat of each group on an idle 2-core machine (full, quick), from measured
#: runs (the whole --quick suite: 29 s at load average 2.2); the estimate printed before the
#: suite starts.
_GROUP_SECONDS = {"peer": (12.0, 11.5), "array": (16.0, 4.0), "slewing": (2.0, 1.5),
                  "arm": (3.5, 2.0), "controller": (6.0, 1.5), "inhouse": (62.0, 6.5),
                  "sweep": (40.0, 7.0)}


def expected_duration(opts: dict) -> float:
    """Rough duration [s] of the suite with these options (idle machine)."""
    total = 0.0
    for g in opts["groups"]:
        full, quick = _GROUP_SECONDS.get(g, (10.0, 5.0))
        per = quick if opts["quick"] else full
        total += per * (opts["repeats"] if g not in ("controller", "sweep") else 1)
    return total


def _compile_bytecode() -> str:
    """Compile flexexu's bytecode cache, as ``pip install`` does for a wheel: in a source
    checkout run with ``PYTHONDONTWRITEBYTECODE`` set, every child process of the peer group
    would otherwise recompile the ~60 modules it imports each time, a cost no installed copy
    has. Writes the ``.pyc`` files into the package's ``__pycache__`` folders (also in a
    checkout). Returns what was done (reported with the machine)."""
    import compileall
    from pathlib import Path

    package = Path(__file__).resolve().parents[1]
    # compile_dir reports files it cannot write (a read-only installation, which has its
    # bytecode from pip) by returning False, it does not raise
    ok = compileall.compile_dir(str(package), quiet=2, workers=1)
    return f"compiled ({package})" if ok else "compiled with errors (read-only?)"


def _warm_imports() -> None:
    """Import the heavy modules once before timing (a model's first run would otherwise pay
    the scipy and model imports inside its timed run)."""
    import importlib

    for name in ("numpy", "scipy.integrate", "scipy.linalg", "flexexu.plant.runner",
                 "flexexu.reference.lagrange", "flexexu.control.laws",
                 "flexexu.analysis.robustness", "flexexu.control.helix"):
        importlib.import_module(name)


def _load():
    try:
        return list(os.getloadavg())
    except OSError:  # not available on every platform
        return None


def _machine() -> dict:
    import numpy as np

    from flexexu.plant.settings import exudyn_version

    return {"platform": platform.platform(), "python": platform.python_version(),
            "cpu_count": os.cpu_count(), "numpy": np.__version__, "exudyn": exudyn_version(),
            "load_average_before": _load()}


# ------------------------------------------------------------------------------------ CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``flexexu bench`` (no heavy imports)."""
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument("--repeats", type=int, default=None,
                        help="repeats per case, medians reported (default 3; 1 with --quick)")
    parser.add_argument("--quick", action="store_true",
                        help="short runs, one repeat, 2 and 8 elements (indicative)")
    parser.add_argument("--only", nargs="+", metavar="GROUP",
                        help="run only these groups: " + ", ".join(GROUPS))
    parser.add_argument("--elements", nargs="+", type=int, metavar="N",
                        help="array element counts per link (default 2 8 16)")
    parser.add_argument("--end-time", type=float, default=None,
                        help="simulated time of each array run [s] (default 10)")
    parser.add_argument("--profiles", nargs="+", metavar="NAME",
                        help="array solver profiles: " + ", ".join(p.name for p in ARRAY_PROFILES))


def cli(args: argparse.Namespace) -> int:
    """Run from parsed options; prints the table (or JSON). Returns 0 (targets missed are
    reported, not errors)."""
    report = run_benchmarks(repeats=args.repeats, quick=args.quick, groups=args.only,
                            elements=args.elements, array_end_time=args.end_time,
                            profiles=args.profiles,
                            progress=lambda msg: print(f"[bench] {msg}", file=sys.stderr,
                                                       flush=True))
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
    else:
        print(format_report(report))
    return 0
