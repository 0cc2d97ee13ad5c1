"""Time integration of a built chain (the 3R arm is one): :func:`simulate_arm` calls a torque law once per step
from a PreStep user function and holds the torque over the step (zero-order hold) →
:class:`ArmRun`; :func:`parameter_variation` runs a parameter function over a grid of values
in worker processes (Exudyn's ``ParameterVariation``; multiprocessing or MPI)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from flexexu._checks import require_int_at_least, require_positive, require_steps
from flexexu.errors import InputError, SolverError
from flexexu.plant.hook import at_step_start
from flexexu.plant.settings import quiet_exudyn, quiet_settings
from flexexu.plant.solution import watched
from flexexu.plant.spatial_build import (
    JointCommand,
    set_joint_servos,
    set_joint_torques,
)
from flexexu.plant.spatial_description import (
    ARM_RUN_SERIES,
    Arm3DModel,
    ArmRun,
    ArmSolverSettings,
    ArmState,
)
from flexexu.plant.spatial_state import arm_energy, read_arm_state

__all__ = ["TorqueLaw", "parameter_variation", "simulate_arm", "start_worker_server"]

TorqueLaw = Callable[[float, ArmState], "Sequence[float] | JointCommand"]
"""A torque law ``law(t, state) -> (τ1, τ2, τ3)`` (one torque per joint) [N m] or
:class:`JointCommand`, called at the start of each step."""


def _exu():
    import exudyn as exu

    return exu, None


def _simulation_settings(solver: ArmSolverSettings, duration: float):
    s = quiet_settings()
    s.solution.sensors.active = True  # the Exudyn default; records nothing at this period
    s.solution.sensors.writePeriod = 1.0e9
    s.timeIntegration.endTime = float(duration)
    require_steps(duration, solver.step_size, end_name="duration")
    s.timeIntegration.numberOfSteps = max(1, round(duration / solver.step_size))
    s.timeIntegration.generalizedAlpha.spectralRadius = solver.spectral_radius
    s.timeIntegration.newton.relativeTolerance = solver.relative_tolerance
    s.timeIntegration.newton.absoluteTolerance = solver.absolute_tolerance
    s.timeIntegration.newton.useModifiedNewton = solver.modified_newton
    s.timeIntegration.adaptiveStep = False
    # sparse LU (Eigen) of the Newton matrix: the same Newton iterations and results to
    # round-off as the dense default, at less CPU time (flexexu bench, peer group)
    exu, _ = _exu()
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return s


def simulate_arm(
    model: Arm3DModel,
    duration: float,
    torque_law: TorqueLaw | None = None,
    solver: ArmSolverSettings | None = None,
    record_every: int = 1,
    record_energy: bool = False,
    quiet: bool = False,
    solution_file=None,
    solution_period: float | None = None,
    timings: dict | None = None,
) -> ArmRun:
    """Integrate the arm for ``duration`` seconds from its current initial state.

    Parameters
    ----------
    model : Arm3DModel
        From :func:`build_arm3d` (each model is meant to be simulated once).
    duration : float
        Simulated time [s], > 0.
    torque_law : callable, optional
        ``law(t, state) -> (τ1, τ2, τ3)`` (one per joint) [N m] or a :class:`JointCommand`. It is called
        from a PreStep user function at the start of every step with that step's start time
        and state, and the torque is then held constant over the step (zero-order hold).
        Explicit derivative feedback is limited to gains ≲ 2·J_eff/h (see
        :func:`build_arm3d`, ``joint_servos``); the implicit servo has no such limit. None:
        the torques set by :func:`set_joint_torques` stay (zero by default).
    solver : ArmSolverSettings, optional
    record_every : int
        Record every k-th step start (>= 1); the final state is always recorded.
    record_energy : bool
        Also record :func:`arm_energy` (about a millisecond per record).
    quiet : bool
        Silence Exudyn's console output (its failure banner would spoil ``--json`` output).
    solution_file : str or Path, optional
        Write an Exudyn solution file there (:mod:`flexexu.plant.solution`).
    solution_period : float, optional
        Its write period [s]; default ``record_every`` steps.
    timings : dict, optional
        If given, filled during the solve (also if it fails): ``"python_cpu_s"``, thread CPU
        time [s] of the per-step Python (state read, law, torque write, recording), and
        ``"python_steps"``, the number of steps.

    Returns
    -------
    ArmRun

    Raises
    ------
    SolverError
        If the solver fails or the state becomes non-finite.
    """
    duration = require_positive("duration", duration)
    record_every = require_int_at_least("record_every", record_every, 1)
    solver = solver if solver is not None else ArmSolverSettings()
    from flexexu.plant.prescribed import check_spatial_range, spatial_motion_torques

    check_spatial_range(model, duration)
    exu, _ = _exu()
    mbs = model.mbs
    rows: list[tuple] = []
    counter = {"steps": 0, "line": None}

    def record(state: ArmState):
        e = arm_energy(model) if record_energy else None
        rows.append((state, model.torques.copy(), e, spatial_motion_torques(model)))

    def on_step(t: float) -> bool:
        # the state (and the law) stamped with the step's start time
        want_record = counter["steps"] % record_every == 0
        if counter["line"] is not None:
            counter["line"].update(t)
        if torque_law is None and not want_record:
            counter["steps"] += 1
            return True
        state = _finite(read_arm_state(model, "current", time=t))
        if torque_law is not None:
            _apply(model, torque_law(t, state))
        if want_record:
            record(state)
        counter["steps"] += 1
        return True

    at_step_start(mbs, on_step if timings is None else _timed(on_step, timings))
    settings = _simulation_settings(solver, duration)
    t0 = time.perf_counter()
    period = solution_period or solver.step_size * record_every
    with watched(mbs, solution_file, period, "arm", duration) as (writer, counter["line"]):
        if writer is not None:
            writer.configure(settings)
        ok = _solve(mbs, settings, quiet, exu)
    wall = time.perf_counter() - t0
    if ok is False:
        raise SolverError("arm simulation failed: Exudyn's solver did not converge")
    final = read_arm_state(model, "current")
    if not np.all(np.isfinite(final.tip_position)):
        raise SolverError("arm simulation ended with a non-finite state")
    record(final)

    return _arm_run(model, rows, record_energy, solver, wall, counter["steps"])


def _finite(state: ArmState) -> ArmState:
    """``state``, or a :class:`SolverError` if its joint angles or tool point are not finite."""
    # a NaN or ±inf anywhere makes the sum non-finite (|values| ~ 1e308 would too)
    if not math.isfinite(sum(state.joint_angles.tolist()) + sum(state.tip_position.tolist())):
        raise SolverError(f"arm state is not finite at t = {state.time:.6g} s")
    return state


def _timed(step: Callable[[float], bool], timings: dict) -> Callable[[float], bool]:
    """``step`` charging its thread CPU time and call count to ``timings`` (reset here)."""
    timings.update(python_cpu_s=0.0, python_steps=0)

    def timed_step(t: float) -> bool:
        c0 = time.thread_time()
        try:
            return step(t)
        finally:
            timings["python_cpu_s"] += time.thread_time() - c0
            timings["python_steps"] += 1

    return timed_step


def _solve(mbs, settings, quiet: bool, exu) -> bool:
    """One generalized-α solve (Exudyn's console output silenced if ``quiet``); the PreStep
    hook is removed afterwards."""
    try:
        if quiet:
            with quiet_exudyn():
                return mbs.SolveDynamic(settings,
                                        solverType=exu.DynamicSolverType.GeneralizedAlpha)
        return mbs.SolveDynamic(settings, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    except (RuntimeError, exu.ExudynError) as err:  # Exudyn solver and user-function errors
        raise SolverError(f"arm simulation failed: {err}") from err
    finally:
        mbs.SetPreStepUserFunction(0)


def _apply(model: Arm3DModel, command) -> None:
    """Apply a torque law's output (torques or a :class:`JointCommand`) to the model."""
    if not isinstance(command, JointCommand):
        set_joint_torques(model, command)
        return
    tau = np.asarray(command.torque, dtype=float)
    if command.servo_angles is not None:
        set_joint_servos(model, angles=command.servo_angles)
    if command.servo_rates is not None:
        tau = tau + model.servo_gains["damping"] * np.asarray(command.servo_rates)
    set_joint_torques(model, tau)


def _arm_run(model, rows, record_energy: bool, solver, wall: float, steps: int) -> ArmRun:
    states = [r[0] for r in rows]
    values = {
        "joint_angles": [s.joint_angles for s in states],
        "joint_rates": [s.joint_rates for s in states],
        "tip_position": [s.tip_position for s in states],
        "tip_velocity": [s.tip_velocity for s in states],
        "deflection": [[lk.deflection for lk in s.links] for s in states],
        "deflection_rate": [[lk.deflection_rate for lk in s.links] for s in states],
        "rotation": [[lk.rotation for lk in s.links] for s in states],
        "rotation_rate": [[lk.rotation_rate for lk in s.links] for s in states],
        "torques": [r[1] for r in rows],
    }
    if record_energy:
        values["energy"] = [[e.kinetic, e.strain, e.gravity, e.spring] for _, _, e, _ in rows]
    if getattr(model, "motions", None):
        values["motion_torques"] = [r[3] for r in rows]
    series = {k: (np.array(v), *ARM_RUN_SERIES[k]) for k, v in values.items()}
    info = {"configuration": model.configuration, "solver": solver, "elements": model.elements,
            "wall_time_s": wall, "steps": steps}
    return ArmRun(np.array([s.time for s in states]), series, description=model.spec, info=info)


def parameter_variation(function, values: dict, processes: int = 2, use_mpi: bool = False,
                        function_data: dict | None = None, preload: Sequence[str] = ()) -> list:
    """``function(parameters)`` for every value of a one-parameter grid, in worker processes
    (or through Exudyn's ``ParameterVariation`` with MPI).

    With ``processes = P > 1`` the calling process is one of the P: it starts a pool of
    P − 1 workers (``concurrent.futures.ProcessPoolExecutor``, forkserver start method) from a
    background thread and meanwhile runs cases itself, taking them from the end of the grid
    while the workers take them from the front (at most one queued case per worker, so the
    two meet wherever the work is). The workers' start-up — a fresh interpreter importing
    ``preload`` once in the fork server (:func:`start_worker_server`; it stays up for later
    calls) — thus overlaps with useful work instead of adding to the wall time. Every case
    runs the same function on the same input, so the results are those of the serial run.

    Parameters
    ----------
    function : callable
        A module-level function (the workers import it) taking a dict with the parameter and
        ``functionData``.
    values : dict
        ``{name: list of values}`` (one parameter).
    processes : int
        Processes computing cases, >= 1, the calling one included; 1 runs serially.
    use_mpi : bool
        Use mpi4py's MPIPoolExecutor (launch with ``mpiexec -n N python -m mpi4py.futures
        script.py``).
    function_data : dict, optional
        Passed to every call as ``functionData``.
    preload : sequence of str
        Modules the fork server imports once before forking the workers (what ``function``
        imports, also lazily on its first call); only effective if no fork server runs yet
        in this process.

    Returns
    -------
    list
        The function's results, in the order of the grid.
    """
    processes = require_int_at_least("processes", processes, 1)
    if len(values) != 1:
        raise InputError(f"values has {len(values)} parameters; allowed: exactly one")
    (name, grid), = values.items()
    if use_mpi:
        from exudyn.processing import ParameterVariation

        _, results = ParameterVariation(
            parameterFunction=function, parameters=values, useMultiProcessing=True,
            numberOfThreads=processes, showProgress=False, useMPI=True,
            parameterFunctionData=dict(function_data or {}))
        return list(results)
    calls = [{name: v, "functionData": dict(function_data or {})} for v in grid]
    if processes == 1 or len(calls) <= 1:
        return [function(c) for c in calls]
    return _shared_run(function, calls, min(processes, len(calls)) - 1, tuple(preload))


def start_worker_server(preload: Sequence[str] = (), wait: bool = False) -> bool:
    """Start the fork server that :func:`parameter_variation` forks its workers from, in the
    background, importing the modules ``preload`` first; a no-op if it runs already (its
    imports are then those of its first start). With ``wait``, return only once it has forked
    a first worker (its imports done). Returns False where there is no fork server (the
    workers are then spawned)."""
    import multiprocessing

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    from multiprocessing import forkserver

    context = multiprocessing.get_context("forkserver")
    if preload:
        context.set_forkserver_preload(list(preload))
    forkserver.ensure_running()
    if wait:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=1, mp_context=context) as pool:
            pool.submit(int).result()
    return True


def _shared_run(function, calls: list, workers: int, preload: tuple) -> list:
    """Run ``calls`` in this process (from the end) and in ``workers`` pool processes (from the
    front, fed by a background thread once the pool is up); results in the order of ``calls``."""
    # Workers start from a fresh interpreter ("forkserver"/"spawn"), never by forking this
    # process: a fork copies BLAS thread locks held by other threads and can hang the child.
    import multiprocessing
    import threading
    from concurrent.futures import ProcessPoolExecutor

    context = multiprocessing.get_context(
        "forkserver" if start_worker_server(preload) else "spawn")
    lock = threading.Lock()
    free = threading.Semaphore(workers)  # one case in flight per worker
    span = {"front": 0, "back": len(calls) - 1}  # next case of the pool / of this process
    futures, results = {}, {}

    def claim():
        with lock:
            if span["front"] > span["back"]:
                return None
            span["back"] -= 1
            return span["back"] + 1

    def feed(pool) -> None:
        try:
            # wait until the pool is up (a no-op) before claiming any case: a case this
            # process could do while the workers start is never left waiting for them
            pool.submit(int).result()
            while True:
                free.acquire()
                with lock:  # claim and submit at once: this process sees every started case
                    if span["front"] > span["back"]:
                        return
                    i = span["front"]
                    span["front"] += 1
                    futures[i] = pool.submit(function, calls[i])
                futures[i].add_done_callback(lambda _f: free.release())
        except BaseException:  # no pool (or it broke): this process runs what is left
            return

    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
    feeder = threading.Thread(target=feed, args=(pool,), daemon=True)
    feeder.start()
    try:
        while (i := claim()) is not None:
            results[i] = function(calls[i])
    except BaseException:
        with lock:  # stop the feeder; queued cases are dropped
            span["front"], span["back"] = 1, 0
        free.release()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    free.release()  # a feeder waiting for a free worker now finds the grid exhausted
    with lock:
        started = dict(futures)
    if not started:  # this process did everything while the pool was starting
        pool.shutdown(wait=False, cancel_futures=True)
    else:
        feeder.join()
        try:
            for i, fut in futures.items():
                results[i] = fut.result()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    for i in range(len(calls)):  # a case the pool could not take (it failed to start)
        if i not in results:
            results[i] = function(calls[i])
    return [results[i] for i in range(len(calls))]
