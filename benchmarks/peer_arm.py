"""The 3R arm's Exudyn plant under a joint PD law in a raw PreStep function: the benchmark's
peer of ``flexexu run three-r-arm --case 1`` (the same plant with the model-based two-stage
controller).

Run: ``python benchmarks/peer_arm.py [--end-time 2] [--elements 4] [--step 1e-3] [--json]``.

The plant is the one ``flexexu run three-r-arm`` simulates (Ghosal 2010, Lecture 3: rigid link
1, flexible links 2 and 3 bending in both planes, joint inertias, payload, gravity, started at
rest in static equilibrium at the helix start), built by ``flexexu.analysis.robustness.
build_plant`` — writing its 3D clamps out by hand would repeat 700 lines of the plant
builder. Everything in the time loop is raw Exudyn: a PreStep function reads the joint
angles and rates from the joint objects (``GetObjectOutput``), tracks the rigid joint path of
the helix task (tabulated before the solve, interpolated per step) with
``τ = Kp (qd − q) + Kv (q̇d − q̇)`` and writes the torque loads (zero-order hold), and
Exudyn's implicit solver integrates with generalized-α (ρ∞ of the package's arm settings,
modified Newton, relTol 1e-6, absTol 1e-8, sparse LU: the numerics of
``flexexu.plant.spatial.simulate_arm``).
"""

from __future__ import annotations

import argparse
import json
import resource
import time

import numpy as np


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=2.0)
    ap.add_argument("--elements", type=int, default=4)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--kp", type=float, default=2000.0, help="joint stiffness [N m/rad]")
    ap.add_argument("--kv", type=float, default=200.0, help="joint damping [N m s/rad]")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    import exudyn as exu

    from flexexu.analysis.robustness import ClosedLoopSetup, build_plant
    from flexexu.control.helix import HelixJointReference, HelixTask

    c0 = time.process_time()
    task = HelixTask()
    ref = HelixJointReference(task)
    setup = ClosedLoopSetup(elements=args.elements, step_size=args.step)
    plant = build_plant(setup, ref.start)
    mbs = plant.mbs
    joints = list(plant.handles.joints)
    loads = [list(ld) for ld in plant.handles.torque_loads]
    # the reference tabulated once (1 ms grid), interpolated in the loop
    grid = np.arange(0.0, args.end_time + 2 * args.step, args.step)
    table = np.array([np.concatenate(ref(t)[:2]) for t in grid])
    rot, omega = exu.OutputVariableType.Rotation, exu.OutputVariableType.AngularVelocityLocal
    q0 = np.array([mbs.GetObjectOutput(j, rot)[2] for j in joints])
    kp, kv = args.kp, args.kv
    build_cpu = time.process_time() - c0

    def pre_step(mbs_, t):
        k = min(int(t / args.step), grid.size - 2)
        w = (t - grid[k]) / args.step
        qd = (1.0 - w) * table[k] + w * table[k + 1]
        for i, j in enumerate(joints):
            q = mbs_.GetObjectOutput(j, rot)[2] - q0[i] + ref.start[i]
            v = mbs_.GetObjectOutput(j, omega)[2]
            tau = kp * (qd[i] - q) + kv * (qd[3 + i] - v)
            for load, direction in loads[i]:
                mbs_.SetLoadParameter(load, "loadVector", list(tau * direction))
        return True

    mbs.SetPreStepUserFunction(pre_step)
    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ss.solution.sensors.active = False
    ss.timeIntegration.verboseMode = 0
    ti = ss.timeIntegration
    ti.endTime = args.end_time
    ti.numberOfSteps = int(round(args.end_time / args.step))
    ti.generalizedAlpha.spectralRadius = setup.solver().spectral_radius
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = 1e-6
    ti.newton.absoluteTolerance = 1e-8
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse  # as simulate_arm
    c1 = time.process_time()
    solver = exu.MainSolverImplicitSecondOrder()
    solver.SolveSystem(mbs, ss)
    out = {"steps": solver.it.currentStepIndex, "newton_iterations": solver.it.newtonStepsCount,
           "jacobians": solver.it.newtonJacobiCount, "build_cpu_s": build_cpu,
           "solve_cpu_s": time.process_time() - c1, "process_cpu_s": time.process_time(),
           "final_joint_angles": [float(mbs.GetObjectOutput(j, rot)[2] - q0[i] + ref.start[i])
                                  for i, j in enumerate(joints)],
           "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}
    print(json.dumps(out) if args.json else "\n".join(f"{k}: {v}" for k, v in out.items()))


if __name__ == "__main__":
    main()
