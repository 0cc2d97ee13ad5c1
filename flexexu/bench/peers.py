"""Whole-process benchmarks against hand-written raw-Exudyn peers.

Each case runs a command in a fresh interpreter and measures that child's CPU time (user +
system, from ``os.wait4``), wall time and peak resident set size; the flexexu command and its
peer run alternately, ``repeats`` times each, so both see the same machine load, and the
verdict is the ratio of their CPU medians measured in the same run.

The peers are the scripts of the repository's ``benchmarks/`` folder (they use Exudyn and numpy
only, nothing of flexexu):

* ``benchmarks/peer_array.py`` — the two-panel array written item by item, reading the numbers
  and the numerics (step, ρ∞, Newton tolerance) from the same parameter file as
  ``flexexu run solar-panel``, landing on both locks and projecting the velocities plastically;
* ``benchmarks/peer_arm.py`` — the 3R arm plant with a joint PD law in a PreStep function.

From an installed wheel (no ``benchmarks/`` folder) the peer rows are reported as not available.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from flexexu.bench.rows import BenchRow, _median

__all__ = ["PEER_DIR", "child_run", "peer_pair", "peer_script"]

PEER_DIR = Path(__file__).resolve().parents[2] / "benchmarks"
"""Folder of the peer scripts (the repository's ``benchmarks/``)."""


def peer_script(name: str) -> Path | None:
    """Path of ``benchmarks/<name>`` or None when it is not there (installed wheel)."""
    path = PEER_DIR / name
    return path if path.is_file() else None


def child_run(argv: list, env: dict | None = None) -> dict:
    """Run ``argv`` as a child process; returns its CPU [s] (user + system of the child),
    wall [s], peak RSS [MB], exit code and stdout."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        w0 = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=out, stderr=err, env=env)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - w0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return {"cpu": usage.ru_utime + usage.ru_stime, "wall": wall,
                "rss_mb": usage.ru_maxrss / 1024.0, "code": proc.returncode,
                "stdout": out.read().decode(errors="replace"),
                "stderr": err.read().decode(errors="replace")[-2000:]}


def _json_tail(text: str) -> dict:
    """The last line of ``text`` that parses as a JSON object ({} if none)."""
    start = text.rfind("\n{")
    for chunk in (text[start + 1:] if start >= 0 else text, text):
        try:
            value = json.loads(chunk)
            return value if isinstance(value, dict) else {}
        except ValueError:
            continue
    return {}


def peer_pair(group: str, case: str, ours: list, peer: list, repeats: int,
              simulated_time: float, settings: dict, note: str,
              progress=lambda msg: None) -> list:
    """Alternate ``ours`` and ``peer`` ``repeats`` times; two rows (ours, peer) with medians,
    the CPU ratio ours/peer in ``results["cpu_ratio"]`` and both processes' JSON output."""
    runs = {"ours": [], "peer": []}
    for k in range(max(int(repeats), 1)):
        for who, argv in (("peer", peer), ("ours", ours)):
            progress(f"{group}/{case}: {who} ({k + 1}/{repeats}): {shlex.join(argv[1:])}")
            runs[who].append(child_run(argv))
    rows = []
    for who, argv in (("ours", ours), ("peer", peer)):
        rr = runs[who]
        failed = [r for r in rr if r["code"] != 0]
        name = f"{case}" if who == "ours" else f"{case}-peer"
        if failed:
            rows.append(BenchRow(group, name, "flexexu" if who == "ours" else "raw exudyn",
                                 status="failed", note=f"exit {failed[0]['code']}: "
                                 f"{failed[0]['stderr'].strip().splitlines()[-1:]}"))
            continue
        cpus = [r["cpu"] for r in rr]
        walls = [r["wall"] for r in rr]
        rows.append(BenchRow(
            group, name, "flexexu" if who == "ours" else "raw exudyn",
            simulated_time=simulated_time, wall=_median(walls), cpu=_median(cpus),
            wall_runs=walls, cpu_runs=cpus,
            settings=dict(settings, command=shlex.join([Path(argv[0]).name] + argv[1:])),
            counters={"peak_rss_mb": max(r["rss_mb"] for r in rr)},
            results={"output": _json_tail(rr[-1]["stdout"])},
            note=note if who == "ours" else "hand-written raw-Exudyn peer (benchmarks/)"))
    if len(rows) == 2 and all(r.status == "ok" for r in rows):
        rows[0].results["cpu_ratio"] = rows[0].cpu / rows[1].cpu
        rows[0].results["wall_ratio"] = rows[0].wall / rows[1].wall
        rows[0].results["peer_row"] = rows[1].key
    return rows


def python() -> str:
    """The interpreter running the bench (children use the same one)."""
    return sys.executable


# ------------------------------------------------------------------------------------ cases
def array_commands(elements: int, end_time: float, out: str, plots: bool = False) -> tuple:
    """(flexexu command, peer command) of the array case: ``flexexu run solar-panel`` with
    its defaults and the raw-Exudyn peer on the same parameter file."""
    ours = [python(), "-m", "flexexu", "run", "solar-panel", "--variant", "flexible",
            "--elements", str(elements), "--end-time", f"{end_time:g}", "--out", out, "--json"]
    if not plots:
        ours.insert(-3, "--no-plots")
    script = peer_script("peer_array.py")
    peer = None if script is None else [python(), str(script), "--elements", str(elements),
                                        "--end-time", f"{end_time:g}", "--json"]
    return ours, peer


def _lock_shift_ms(ours: BenchRow, peer: BenchRow) -> dict:
    a = ours.results.get("output", {})
    b = peer.results.get("output", {}).get("lock_times", {})
    out = {}
    for joint in ("joint2", "joint1"):
        ta, tb = a.get(f"t_lock_{joint}"), b.get(joint)
        if ta is not None and tb is not None:
            out[joint] = 1e3 * (ta - tb)
    return out


def bench_array_peer(opts: dict, progress) -> list:
    """The array: ``flexexu run solar-panel`` (no plots, then with plots) against the raw
    peer, 8 elements per link, ``opts["peer_end_time"]`` seconds (10 s; 3.2 s, both locks,
    in quick mode: the ratio is then indicative); then the peak RSS with
    ``opts["memory_elements"]`` elements per link (skipped when None)."""
    rows = []
    ne, t_end = 8, opts["peer_end_time"]
    with tempfile.TemporaryDirectory() as tmp:
        ours, peer = array_commands(ne, t_end, tmp)
        settings = {"elements": ne, "variant": "flexible", "defaults": "solar_panel/defaults.toml"}
        if peer is None:
            return [BenchRow("peer", "array-8", "flexexu", status="not available",
                             note=f"peer script not found in {PEER_DIR}")]
        # the headline ratio: at least 3 alternating repeats also in quick mode (~1.3 s each)
        pair = peer_pair("peer", "array-8", ours, peer, opts.get("peer_repeats", opts["repeats"]),
                         t_end, settings,
                         "flexexu run solar-panel --variant flexible --no-plots (whole process)",
                         progress)
        rows += pair
        if all(r.status == "ok" for r in pair):
            pair[0].results["dt_lock_vs_peer_ms"] = _lock_shift_ms(*pair)
            plots_cmd, _ = array_commands(ne, t_end, tmp, plots=True)
            runs = []
            for k in range(max(opts["repeats"], 1)):
                progress(f"peer/array-8-plots ({k + 1}/{opts['repeats']})")
                runs.append(child_run(plots_cmd))
            if all(r["code"] == 0 for r in runs):
                cpus = [r["cpu"] for r in runs]
                walls = [r["wall"] for r in runs]
                row = BenchRow("peer", "array-8-plots", "flexexu", simulated_time=t_end,
                               wall=_median(walls), cpu=_median(cpus), wall_runs=walls,
                               cpu_runs=cpus, settings=dict(settings, command=shlex.join(
                                   ["python"] + plots_cmd[1:])),
                               counters={"peak_rss_mb": max(r["rss_mb"] for r in runs)},
                               note="the same run writing its four figures")
                row.results["cpu_ratio"] = row.cpu / pair[1].cpu
                row.results["plots_cpu_s"] = row.cpu - pair[0].cpu
                row.results["peer_row"] = pair[1].key
                rows.append(row)
        if opts.get("memory_elements"):
            nm = opts["memory_elements"]
            cmd, _ = array_commands(nm, 10.0, tmp)
            progress(f"peer/array-{nm}-memory: peak RSS, 10 s")
            r = child_run(cmd)
            rows.append(BenchRow(
                "peer", f"array-{nm}-memory", "flexexu", status="ok" if r["code"] == 0 else
                "failed", simulated_time=10.0, wall=r["wall"], cpu=r["cpu"], wall_runs=[r["wall"]],
                cpu_runs=[r["cpu"]], settings={"elements": nm, "command": shlex.join(
                    ["python"] + cmd[1:])},
                counters={"peak_rss_mb": r["rss_mb"]},
                results={"peak_rss_mb": r["rss_mb"]},
                note="peak resident set size of the whole process (os.wait4)"))
    return rows


def bench_arm_peer(opts: dict, progress) -> list:
    """The 3R arm, Case 1: ``flexexu run three-r-arm`` (model-based two-stage controller every
    step) against the same plant under a raw PreStep PD law; ``opts["arm_end_time"]`` s."""
    script = peer_script("peer_arm.py")
    if script is None:
        return [BenchRow("peer", "arm-case-1", "flexexu", status="not available",
                         note=f"peer script not found in {PEER_DIR}")]
    t_end = opts["arm_end_time"]
    ours = [python(), "-m", "flexexu", "run", "three-r-arm", "--case", "1", "--end-time",
            f"{t_end:g}", "--json"]
    peer = [python(), str(script), "--end-time", f"{t_end:g}", "--json"]
    # like the array's headline ratio: at least 3 alternating repeats also in quick mode
    rows = peer_pair("peer", "arm-case-1", ours, peer, opts.get("peer_repeats", opts["repeats"]),
                     t_end,
                     {"case": 1, "elements": 4, "step": 1e-3},
                     "flexexu run three-r-arm --case 1 (two-stage controller every step, whole "
                     "process)", progress)
    if all(r.status == "ok" for r in rows):
        steps = rows[1].results["output"].get("steps") or round(t_end / 1e-3)
        rows[0].results["extra_cpu_per_step_us"] = 1e6 * (rows[0].cpu - rows[1].cpu) / steps
        # the per-step Python alone (PreStep thread time: state read, law, torque write,
        # recording), as the run measures it; the difference above also holds the start-up
        python_us = (rows[0].results.get("output") or {}).get("python_cpu_per_step_us")
        if python_us is not None:
            rows[0].results["python_cpu_per_step_us"] = float(python_us)
        rows[1].counters.update({k: rows[1].results["output"].get(k)
                                 for k in ("steps", "newton_iterations", "jacobians")})
    return rows


#: Stiffness factors k̂/k of the bench's robustness sweep (full, quick): model errors from 40 %
#: low to 30 % high, the cases of a realistic robustness study (each a 3R-arm hold on the
#: Exudyn plant; a growing case stops early at the 0.5 m deflection limit).
SWEEP_FACTORS = ((0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3), (0.8, 0.9, 1.1, 1.2))
#: Simulated seconds of each case [s] (full, quick): about 1 s and 0.5 s CPU per case.
SWEEP_DURATION = (4.0, 2.0)


def _busy(loops: int) -> tuple:
    """Pure-Python busy loop: (wall, CPU) seconds (a worker's function: module level)."""
    w0, c0 = time.perf_counter(), time.process_time()
    x = 0
    for i in range(loops):
        x += i
    return time.perf_counter() - w0, time.process_time() - c0


def parallel_capacity(loops: int = 4_000_000) -> float:
    """Speed-up two processes get over one on this machine now: the same busy loop in this
    process alone, then in this process and a fork-server worker at once; the ratio of the
    CPU seconds delivered per wall second. About 2 on an idle 2-core machine; on a shared one
    it shows what the scheduler grants (where each user's processes share a fixed CPU weight,
    a second process adds little or nothing, whatever the load average says)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from flexexu.plant.spatial_run import start_worker_server

    wall1, cpu1 = _busy(loops)
    method = "forkserver" if start_worker_server() else "spawn"
    with ProcessPoolExecutor(max_workers=1,
                             mp_context=multiprocessing.get_context(method)) as pool:
        pool.submit(_busy, 1).result()  # worker up, this module imported there
        w0 = time.perf_counter()
        other = pool.submit(_busy, loops)
        _, cpu_here = _busy(loops)
        _, cpu_there = other.result()
        wall2 = time.perf_counter() - w0
    return ((cpu_here + cpu_there) / wall2) / (cpu1 / wall1)


def ideal_speedup(processes: int, cores: int, other_load: float) -> float:
    """Wall speed-up of ``processes`` CPU-bound processes over one when ``other_load``
    runnable processes of other users share the ``cores`` (fair scheduling):
    ``min(p, p c / (L + p)) / min(1, c / (L + 1))``."""
    def share(n: int) -> float:  # cores' worth of CPU that n processes get
        return min(float(n), n * cores / (other_load + n))

    return share(processes) / share(1)


def bench_sweep(opts: dict, progress) -> list:
    """The robustness sweep (:func:`flexexu.analysis.robustness.simulation_sweep`, the model
    errors of :data:`SWEEP_FACTORS`) in one process and in two (this one and a worker): the
    wall-time speed-up, with the machine's load average and the speed-up the load leaves
    possible (:func:`ideal_speedup`) and the measured :func:`parallel_capacity` beside it;
    serial and parallel sweeps alternate ``opts["sweep_repeats"]`` times and the best wall
    time of each counts (the load of a shared machine only ever slows a run down).

    As a study that sweeps would, the bench starts the workers' fork server first
    (:func:`~flexexu.analysis.robustness.start_sweep_workers`; its start-up — a fresh
    interpreter importing numpy, scipy, Exudyn and the models and running one short hold — is
    timed and reported as ``worker_startup_s``) and warms this process with one short case, so
    both timed sweeps start warm; a first sweep without that overlaps the start-up with its
    own cases (:func:`flexexu.plant.spatial.parameter_variation`)."""
    from flexexu.analysis.robustness import hold_growth, simulation_sweep, start_sweep_workers

    quick = bool(opts["quick"])
    factors, duration = SWEEP_FACTORS[quick], SWEEP_DURATION[quick]
    progress("sweep: starting the worker fork server")
    w0 = time.perf_counter()
    start_sweep_workers(wait=True)
    startup = time.perf_counter() - w0
    hold_growth({"stiffness_factor": 1.0, "duration": 0.02})  # warm-up, not timed
    rows, outcomes, capacity = [], {}, []
    runs = {1: [], 2: []}  # (wall, CPU of this process, load average before) per repeat
    cores = os.cpu_count() or 1
    repeats = max(int(opts.get("sweep_repeats", 2)), 1)
    for k in range(repeats):  # alternating, so both see the same (changing) load
        progress("sweep: measuring the parallel capacity (two busy loops against one)")
        capacity.append(parallel_capacity())
        for processes in (1, 2):
            progress(f"sweep: simulation_sweep of {len(factors)} cases x {duration:g} s, "
                     f"{processes} process(es) ({k + 1}/{repeats})")
            load0 = os.getloadavg()[0]
            w0, c0 = time.perf_counter(), time.process_time()
            result = simulation_sweep(factors, processes=processes, duration=duration)
            runs[processes].append((time.perf_counter() - w0, time.process_time() - c0, load0))
            outcomes.setdefault(processes, [
                repr((r.stiffness_factor, r.growth_rate, r.diverged, r.end_time))
                for r in result])  # repr: equal bits, NaN equal to NaN
    capacity.append(parallel_capacity())
    for processes in (1, 2):
        walls = [w for w, _, _ in runs[processes]]
        cpus = [c for _, c, _ in runs[processes]]
        load0 = runs[processes][0][2]
        # the bench itself counts in the load average: the others' load is what is beyond it
        other = max(load0 - 1.0, 0.0)
        rows.append(BenchRow(
            "sweep", f"robustness-{processes}", "exudyn", simulated_time=duration * len(factors),
            wall=min(walls), cpu=min(cpus), wall_runs=walls, cpu_runs=cpus,
            settings={"processes": processes, "cases": len(factors), "duration": duration,
                      "stiffness_factors": list(factors), "repeats": repeats},
            results={"load_average": [load0, os.getloadavg()[0]],
                     "ideal_speedup_given_load": ideal_speedup(2, cores, other)},
            note=("simulation_sweep: this process and one worker (forked from the warm fork "
                  "server) share the cases" if processes > 1 else "simulation_sweep, serial")
            + "; wall = the best of the alternating repeats"))
    par = rows[-1].results
    par["speedup_wall"] = rows[0].wall / rows[1].wall
    par["speedup_vs_ideal"] = par["speedup_wall"] / par["ideal_speedup_given_load"]
    # what two processes could gain at all while the sweeps ran (before each repeat, after)
    par["parallel_capacity"] = capacity
    par["speedup_vs_capacity"] = par["speedup_wall"] / max(capacity)
    par["same_results_as_serial"] = outcomes[1] == outcomes[2]
    par["worker_startup_s"] = startup
    return rows
