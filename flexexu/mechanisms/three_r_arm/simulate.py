"""Run the helix task with the two-stage controller on the Exudyn plant (:func:`run`) and the
linear predictions for a run's set-up (:func:`analysis`)."""

from __future__ import annotations

import math
import time

import numpy as np

from flexexu.analysis.robustness import (
    CASES,
    ClosedLoopSetup,
    ModelError,
    TipProjection,
    build_plant,
    closed_loop_rate,
    frequency_matrix,
    make_controller,
)
from flexexu._checks import require_steps
from flexexu.control.helix import HelixJointReference, HelixTask, singularity_margins
from flexexu.errors import InputError, SolverError
from flexexu.mechanisms.three_r_arm.result import (
    DIVERGENCE_TIP_ERROR,
    SERIES_UNITS,
    ThreeRArmResult,
)

__all__ = ["analysis", "run"]


def _checked_error(case, error):
    if error is None:
        if case not in CASES:
            raise InputError(f"case = {case!r} is unknown; allowed: 1, 2 (or give error)")
        return case, CASES[case]
    if not isinstance(error, ModelError):
        raise InputError(f"error = {error!r} must be a ModelError")
    return next((k for k, v in CASES.items() if v == error), None), error


def run(case: int | None = 1, elements: int = 4, stage2: bool = True, end_time: float = 2.0,
        stage2_velocity: str = "rigid", stator_fraction: float = 0.5, step: float = 1e-3,
        controller_modes: int = 2, error: ModelError | None = None, record_every: int = 5,
        task: HelixTask | None = None, isotropic_hubs: bool = False,
        progress=None) -> ThreeRArmResult:
    """Simulate the helix task with the two-stage controller on the Exudyn plant.

    Parameters
    ----------
    case : {1, 2} or None
        Case of Ghosal (2010), L3 (model errors of
        :data:`flexexu.analysis.robustness.CASES`); None with ``error``.
    elements : int
        Plant elements per flexible link, >= 1.
    stage2 : bool
        Switch to stage II at the end of the move (False: stage I holds the final joints).
    end_time : float
        Simulated time [s], > the move's end.
    stage2_velocity : {"end_point", "rigid"}
        Stage-II damping on the measured Ẋ (as published) or on Jr q̇r.
    stator_fraction : float
        Share of joint 3's inertia on link 2's tip (:class:`ClosedLoopSetup`), in [0, 1).
    step : float
        Time step = control period [s].
    controller_modes : int
        AMM modes per bending direction of the controller model (1 or 2).
    error : ModelError, optional
        Custom controller-model errors (overrides ``case``).
    record_every : int
        Record every k-th step (>= 1).
    task : HelixTask, optional
        Default :class:`flexexu.control.helix.HelixTask` (placement documented there).
    isotropic_hubs : bool
        Hub (and housing) inertias about every axis (True) or about the joint axes only
        (False, the default reading); :class:`ClosedLoopSetup`.
    progress : file-like, optional
        Where to print progress lines (e.g. ``sys.stderr``).

    Returns
    -------
    ThreeRArmResult
        Also when the run diverges (then ``failure`` says when and why).
    """
    case, error = _checked_error(case, error)
    if stage2_velocity not in ("end_point", "rigid"):
        raise InputError(f"stage2_velocity = {stage2_velocity!r} is unknown; allowed: end_point, rigid")
    if record_every < 1 or int(record_every) != record_every:
        raise InputError(f"record_every = {record_every!r} must be an integer >= 1")
    task = task if task is not None else HelixTask()
    if not (math.isfinite(float(end_time)) and float(end_time) > task.end_time):
        raise InputError(f"end_time = {end_time!r} must be finite and exceed the move's end "
                         f"{task.end_time:g} s")
    require_steps(end_time, step)
    setup = ClosedLoopSetup(elements=elements, controller_modes=controller_modes,
                            stator_fraction=stator_fraction, step_size=step,
                            isotropic_hubs=isotropic_hubs)
    if progress is not None:  # inputs checked: bad input gets its one error line only
        m = singularity_margins(task)
        print(f"# 3R arm, case {case}, {setup.elements} elements/link, helix: min |sin θ3| "
              f"{m.min_abs_sin_theta3:.3f}, min reach {m.min_horizontal_reach:.3f} m",
              file=progress, flush=True)
    rows, failure, wall, timings = _simulate(setup, error, task, stage2, stage2_velocity,
                                    float(end_time), record_every, progress)
    info = {"case": case, "error": error, "setup": setup, "task": task, "stage2": stage2,
            "stage2_velocity": stage2_velocity, "wall_time_s": wall, "failure": failure,
            "python_cpu_per_step_s": (timings["python_cpu_s"] / timings["python_steps"]
                                      if timings.get("python_steps") else None),
            "end_time": float(end_time)}
    return _result(rows, info)


def _simulate(setup, error, task, stage2, stage2_velocity, end_time, record_every, progress):
    """The closed loop on the plant: (records, failure or None, wall time [s], the per-step
    Python timings of :func:`flexexu.plant.spatial.simulate_arm`)."""
    from flexexu.plant.spatial import read_arm_state, simulate_arm

    ref = HelixJointReference(task)
    ref.tabulate(setup.step_size, end_time)  # the step starts: one numpy pass, no per-step IK
    true = setup.controller_model()
    model_ctl = true if error.exact else setup.controller_model(error, shapes_from=true)
    controller = make_controller(model_ctl, ref, final_joints=ref.end,
                                 end_point_target=task.end_point, stage2=stage2,
                                 stage2_velocity=stage2_velocity, switch_time=task.end_time)
    measure = TipProjection(model_ctl)
    plant = build_plant(setup, ref.start)
    rows: list = []
    counter = {"k": 0, "next_report": 0.0, "t_last": 0.0, "diverged": None}
    t_wall = time.perf_counter()

    def record(t, state, tau):
        q, qd, _ = ref(t)  # kept by the reference: one evaluation per step
        x, xd, _ = ref.tip_reference(t)
        rows.append((t, state, q, qd, x, xd, np.array(tau, dtype=float),
                     1 if t < task.end_time else 2))

    def law(t, state):
        counter["t_last"] = t
        tau = np.asarray(controller(measure(t, state)), dtype=float)
        x_err = math.dist(state.tip_position.tolist(), ref.tip_reference(t)[0].tolist())
        if counter["k"] % record_every == 0:
            record(t, state, tau)
        counter["k"] += 1
        if progress is not None and t >= counter["next_report"]:
            print(f"  t = {t:5.2f} s  stage {1 if t < task.end_time else 2}  tip error "
                  f"{x_err:.4f} m  wall {time.perf_counter() - t_wall:6.1f} s",
                  file=progress, flush=True)
            counter["next_report"] += 0.1
        if not math.isfinite(x_err) or x_err > DIVERGENCE_TIP_ERROR:
            counter["diverged"] = (f"tip error {x_err:.3g} m > {DIVERGENCE_TIP_ERROR} m at "
                                   f"t = {t:.4g} s")
            raise SolverError(counter["diverged"])
        return tau

    failure = None
    timings: dict = {}
    try:
        # quiet: Exudyn's solver-failure banner would spoil --json output
        simulate_arm(plant, float(end_time), torque_law=law, solver=setup.solver(),
                     record_every=10**9, quiet=True,
                     solution_period=setup.step_size * record_every, timings=timings)
    except SolverError as err:
        # our divergence stop, or the plant's solver failure (first line of its message)
        reason = counter["diverged"]
        if reason is None:
            lines = [ln.strip() for ln in str(err).splitlines() if ln.strip()]
            reason = lines[0] if lines else type(err).__name__
        failure = f"stopped near t = {counter['t_last']:.3f} s: {reason}"
    wall = time.perf_counter() - t_wall
    if failure is None:
        record(float(end_time), read_arm_state(plant, "current"), plant.torques)
    if progress is not None:
        print(f"  {'FAILED: ' + failure if failure else 'done'}; wall time {wall:.1f} s",
              file=progress, flush=True)
    return rows, failure, wall, timings


def _result(rows: list, info: dict) -> ThreeRArmResult:
    def col(fn):
        return np.array([fn(r) for r in rows])

    values = {
        "joint_angles": col(lambda r: r[1].joint_angles),
        "joint_rates": col(lambda r: r[1].joint_rates),
        "joint_reference": col(lambda r: r[2]),
        "joint_reference_rates": col(lambda r: r[3]),
        "tip_position": col(lambda r: r[1].tip_position),
        "tip_velocity": col(lambda r: r[1].tip_velocity),
        "tip_reference": col(lambda r: r[4]),
        "tip_reference_velocity": col(lambda r: r[5]),
        "deflection": col(lambda r: [lk.deflection for lk in r[1].links]),
        "deflection_rate": col(lambda r: [lk.deflection_rate for lk in r[1].links]),
        "rotation": col(lambda r: [lk.rotation for lk in r[1].links]),
        "rotation_rate": col(lambda r: [lk.rotation_rate for lk in r[1].links]),
        "torques": col(lambda r: r[6]),
        "stage": col(lambda r: r[7]),
    }
    series = {k: (v, *SERIES_UNITS[k]) for k, v in values.items()}
    return ThreeRArmResult(col(lambda r: r[0]), series, description=info["setup"], info=info)


def analysis(result: ThreeRArmResult) -> dict:
    """Linear predictions for the run's setup (Lagrangian model, no Exudyn): the closed-loop
    frequency matrix of the case's model error at the helix start, and the rightmost
    closed-loop eigenvalues of stage I (start pose) and stage II (end pose)."""
    ref = HelixJointReference(result.task)
    fm = frequency_matrix(result.setup, result.error, ref.start)
    s1 = closed_loop_rate(result.setup, result.error, ref.start)
    s2 = closed_loop_rate(result.setup, result.error, ref.end, stage2=True,
                          stage2_velocity=result.stage2_velocity)
    return {
        "frequency_matrix_min_eigenvalue_rad2_s2": float(fm.eigenvalues[0].real),
        "frequency_matrix_positive_definite": bool(fm.stable),
        "stage1_rightmost_eigenvalue_1_s": [s1.real, s1.imag],
        "stage2_rightmost_eigenvalue_1_s": [s2.real, s2.imag],
    }
