"""The per-step state read of the spatial plant (flexexu.plant.spatial.read_arm_state)
equals the reader it replaced, at states of running arms, and the torque write equals a
write load by load.

Reference: the previous implementation of the reader (nested-list kinematics, kept below
verbatim as ``old_read_arm_state``), itself checked against Exudyn's node and joint outputs in
tests/test_arm3d.py. Both evaluate the same expressions in double precision with the sums
grouped differently, so they agree to a few units in the last place: the comparison allows
1e-12 relative plus 1e-13 absolute (in m, rad, m/s, rad/s, 1/s).
"""

from __future__ import annotations

import math

import exudyn as exu
import numpy as np
import pytest

from flexexu.analysis.robustness import ClosedLoopSetup, build_plant
from flexexu.control.helix import HelixJointReference, HelixTask
from flexexu.plant.spatial import (
    Arm3DModel,
    ArmConfiguration,
    ArmState,
    LinkTipState,
    build_arm3d,
    read_arm_state,
    set_joint_torques,
    simulate_arm,
)
from flexexu.reference.lagrange import ChainSpec, DHJoint, Hub, RigidBody, RigidLink

RTOL, ATOL = 1e-12, 1e-13


def _mtv(m, x):
    """mᵀ x for a 3×3 nested list m and a 3-list x (plain floats: ~10× faster than numpy)."""
    return [m[0][0] * x[0] + m[1][0] * x[1] + m[2][0] * x[2],
            m[0][1] * x[0] + m[1][1] * x[1] + m[2][1] * x[2],
            m[0][2] * x[0] + m[1][2] * x[1] + m[2][2] * x[2]]


def _lcross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _link_tip_state(beam, hub_kin, tip_q, tip_qt) -> LinkTipState:
    ph, vh, a, w = hub_kin
    r, rs = tip_q[:3], tip_q[3:]
    rt, rst = tip_qt[:3], tip_qt[3:]
    d = [r[0] - ph[0], r[1] - ph[1], r[2] - ph[2]]
    wd = _lcross(w, d)
    u = _mtv(a, d)
    u[0] -= beam.length
    ut = _mtv(a, [rt[0] - vh[0] - wd[0], rt[1] - vh[1] - wd[1], rt[2] - vh[2] - wd[2]])
    wr = _lcross(w, rs)
    s = _mtv(a, rs)
    st = _mtv(a, [rst[0] - wr[0], rst[1] - wr[1], rst[2] - wr[2]])
    sx2 = s[0] * s[0]
    slope = np.array([s[1] / s[0], s[2] / s[0]])
    slope_t = np.array([(st[1] * s[0] - s[1] * st[0]) / sx2, (st[2] * s[0] - s[2] * st[0]) / sx2])
    hxy2 = sx2 + s[1] * s[1]
    hxy = math.sqrt(hxy2)
    phi_z = math.atan2(s[1], s[0])
    phi_z_t = (s[0] * st[1] - s[1] * st[0]) / hxy2
    hxy_t = (s[0] * st[0] + s[1] * st[1]) / hxy
    phi_y = -math.atan2(s[2], hxy)
    phi_y_t = -(hxy * st[2] - s[2] * hxy_t) / (hxy2 + s[2] * s[2])
    return LinkTipState(
        deflection=np.array(u[1:]), deflection_rate=np.array(ut[1:]), axial=float(u[0]),
        slope=slope, slope_rate=slope_t, rotation=np.array([phi_z, phi_y]),
        rotation_rate=np.array([phi_z_t, phi_y_t]),
    )


def _relative_angle(a_parent, r_zero, a_child) -> float:
    """Angle about z of (A_parent·R0)ᵀ·A_child (nested lists / arrays)."""
    b0 = [sum(a_parent[i][k] * r_zero[k][0] for k in range(3)) for i in range(3)]
    b1 = [sum(a_parent[i][k] * r_zero[k][1] for k in range(3)) for i in range(3)]
    c0 = [a_child[0][0], a_child[1][0], a_child[2][0]]
    return math.atan2(b1[0] * c0[0] + b1[1] * c0[1] + b1[2] * c0[2],
                      b0[0] * c0[0] + b0[1] * c0[1] + b0[2] * c0[2])


def _ep_kinematics(q, v, start):
    """Position, velocity, rotation matrix (nested list) and global angular velocity of an
    Euler-parameter node from the total coordinate lists."""
    pos = q[start:start + 3]
    vel = v[start:start + 3]
    p0, p1, p2, p3 = q[start + 3:start + 7]
    d0, d1, d2, d3 = v[start + 3:start + 7]
    rot = [
        [p0 * p0 + p1 * p1 - p2 * p2 - p3 * p3, 2 * (p1 * p2 - p0 * p3), 2 * (p1 * p3 + p0 * p2)],
        [2 * (p1 * p2 + p0 * p3), p0 * p0 - p1 * p1 + p2 * p2 - p3 * p3, 2 * (p2 * p3 - p0 * p1)],
        [2 * (p1 * p3 - p0 * p2), 2 * (p2 * p3 + p0 * p1), p0 * p0 - p1 * p1 - p2 * p2 + p3 * p3],
    ]
    omega = [2.0 * (-p1 * d0 + p0 * d1 - p3 * d2 + p2 * d3),
             2.0 * (-p2 * d0 + p3 * d1 + p0 * d2 - p1 * d3),
             2.0 * (-p3 * d0 - p2 * d1 + p1 * d2 + p0 * d3)]
    return pos, vel, rot, omega


def _axis_rate(w_child, w_parent, rot_child) -> float:
    return ((w_child[0] - w_parent[0]) * rot_child[0][2] + (w_child[1] - w_parent[1])
            * rot_child[1][2] + (w_child[2] - w_parent[2]) * rot_child[2][2])


_EYE_LIST = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
_ZERO_LIST = [0.0, 0.0, 0.0]


def _tool_kinematics(tool, q, v, kin):
    """Tool point position and velocity (plain lists) from the layout's tool entry."""
    if tool[0] == "node":
        i = tool[1]
        return q[i:i + 3], v[i:i + 3]
    pos, vel, rot, omega = kin[tool[1]]
    offset = tool[2]
    if not any(offset):
        return pos, vel
    d = [sum(rot[i][k] * offset[k] for k in range(3)) for i in range(3)]
    wd = _lcross(omega, d)
    return ([pos[i] + d[i] for i in range(3)], [vel[i] + wd[i] for i in range(3)])


def old_read_arm_state(model: Arm3DModel, configuration: str = "current") -> ArmState:
    """Measured state of the chain (the arm).

    Reads the system's coordinate vectors once (two calls into Exudyn) and evaluates the
    kinematics in plain Python (fast enough for every time step); tests check it against
    Exudyn's node outputs.

    Parameters
    ----------
    model : Arm3DModel
    configuration : {"current", "initial", "start_of_step"}
        Which Exudyn configuration to read. Inside a PreStep function "current" is the state
        at the start of the coming step.

    Returns
    -------
    ArmState
    """
    cfg = {"current": exu.ConfigurationType.Current, "initial": exu.ConfigurationType.Initial,
           "start_of_step": exu.ConfigurationType.StartOfStep}[configuration]
    mbs, h, lay = model.mbs, model.handles, model._layout
    sd = mbs.systemData
    q = (np.asarray(sd.GetODE2Coordinates(cfg)) + lay["reference"]).tolist()
    v = np.asarray(sd.GetODE2Coordinates_t(cfg)).tolist()
    kin = [_ep_kinematics(q, v, i) for i in lay["hubs"]]
    r0 = lay["zero_rotations"]
    angles, rates = [], []
    for j, p in enumerate(lay["parents"]):
        child = kin[j]
        if p < 0:
            angles.append(_relative_angle(_EYE_LIST, r0[j], child[2]))
            rates.append(_axis_rate(child[3], _ZERO_LIST, child[2]))
        else:
            angles.append(_relative_angle(kin[p][2], r0[j], child[2]))
            rates.append(_axis_rate(child[3], kin[p][3], child[2]))
    links = tuple(_link_tip_state(lk.beam, kin[lk.hub], q[i:i + 6], v[i:i + 6])
                  for lk, i in zip(h.links, lay["tips"]))
    tip, tip_v = _tool_kinematics(lay["tool"], q, v, kin)
    t = sd.GetTime(cfg) if cfg != exu.ConfigurationType.Initial else 0.0
    return ArmState(
        time=float(t),
        joint_angles=np.array(angles),
        joint_rates=np.array(rates),
        tip_position=np.array(tip),
        tip_velocity=np.array(tip_v),
        links=links,
    )


def _assert_same(new: ArmState, old: ArmState) -> None:
    assert new.time == old.time
    for name in ("joint_angles", "joint_rates", "tip_position", "tip_velocity"):
        np.testing.assert_allclose(getattr(new, name), getattr(old, name), rtol=RTOL, atol=ATOL,
                                   err_msg=name)
    assert len(new.links) == len(old.links)
    for a, b in zip(new.links, old.links):
        for name in ("deflection", "deflection_rate", "slope", "slope_rate", "rotation",
                     "rotation_rate"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=RTOL, atol=ATOL,
                                       err_msg=name)
        assert a.axial == pytest.approx(b.axial, rel=RTOL, abs=ATOL)


def test_state_read_equals_the_previous_reader_on_the_running_3r_arm():
    # the 3R arm of `flexexu run three-r-arm` (housing body on link 2's tip, payload node),
    # driven off its static equilibrium by a joint PD law towards the helix end: joints,
    # links and payload all move; compared every 20 steps in both step configurations
    task = HelixTask()
    ref = HelixJointReference(task)
    plant = build_plant(ClosedLoopSetup(), ref.start)
    compared = []

    def law(t, state):
        if round(t * 1e3) % 20 == 0:
            for cfg in ("current", "start_of_step"):
                _assert_same(read_arm_state(plant, cfg), old_read_arm_state(plant, cfg))
            _assert_same(read_arm_state(plant, "current", time=t),
                         _stamped(old_read_arm_state(plant, "current"), t))
            compared.append(state)
        return 400.0 * (ref.end - state.joint_angles) - 40.0 * state.joint_rates

    simulate_arm(plant, 0.2, torque_law=law, record_every=1000)
    assert len(compared) == 10
    moved = compared[-1]
    assert np.max(np.abs(moved.joint_rates)) > 0.1  # rad/s: the arm did move
    assert max(np.max(np.abs(lk.deflection_rate)) for lk in moved.links) > 1e-3  # m/s
    _assert_same(read_arm_state(plant, "initial"), old_read_arm_state(plant, "initial"))


def _stamped(state: ArmState, t: float) -> ArmState:
    import dataclasses

    return dataclasses.replace(state, time=t)


def test_state_read_equals_the_previous_reader_with_a_tool_offset_on_a_rigid_hub():
    # tool point on a rigid last link (the body branch of the tool kinematics), spinning
    spec = ChainSpec(joints=(DHJoint(hub=Hub(inertia=0.1)), DHJoint(hub=Hub(inertia=0.05))),
                     links=(RigidLink(RigidBody(1.0, (0.5, 0.0, 0.0), (0.0, 0.1, 0.1))),
                            RigidLink(RigidBody(0.5, (0.2, 0.0, 0.0), (0.0, 0.05, 0.05)))),
                     tool=(0.5, 0.2, 0.1))
    model = build_arm3d(spec, ArmConfiguration(joint_angles=(0.7, -0.4), joint_rates=(2.0, -1.5)))
    _assert_same(read_arm_state(model), old_read_arm_state(model))
    simulate_arm(model, 0.05, torque_law=lambda t, s: (0.3, -0.2))
    _assert_same(read_arm_state(model), old_read_arm_state(model))


def test_torque_write_sets_each_load_to_torque_times_direction():
    model = build_plant(ClosedLoopSetup(), HelixJointReference(HelixTask()).start)
    tau = (1.5, -2.25, 0.75)
    set_joint_torques(model, tau)
    np.testing.assert_array_equal(model.torques, tau)
    for tj, loads in zip(tau, model.handles.torque_loads):
        for load, direction in loads:
            np.testing.assert_array_equal(model.mbs.GetLoadParameter(load, "loadVector"),
                                          tj * np.asarray(direction))
    for bad in ((1.0, 2.0), (1.0, math.nan, 0.0), (1.0, 2.0, math.inf)):
        with pytest.raises(ValueError, match="torques"):
            set_joint_torques(model, bad)


def test_tip_projection_equals_the_map_by_map_projection():
    # TipProjection applies its per-link, per-direction pseudo-inverses as one stacked
    # product: the same sums with exact zeros added, so equal to 1e-12 relative
    from flexexu.analysis.robustness import TipProjection

    setup = ClosedLoopSetup()
    proj = TipProjection(setup.controller_model())
    rng = np.random.default_rng(3)
    links = tuple(LinkTipState(deflection=rng.normal(size=2) * 1e-2,
                               deflection_rate=rng.normal(size=2) * 0.1, axial=0.0,
                               slope=rng.normal(size=2) * 1e-2,
                               slope_rate=rng.normal(size=2) * 0.1,
                               rotation=np.zeros(2), rotation_rate=np.zeros(2))
                  for _ in range(2))
    state = ArmState(0.3, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), links)
    qf, qfd = proj.flexible(state)
    want, want_d = [], []
    for k, lk in enumerate(links):
        for d in (0, 1):
            p = proj.maps[2 * k + d]
            want.append(p @ np.array([lk.deflection[d], lk.slope[d]]))
            want_d.append(p @ np.array([lk.deflection_rate[d], lk.slope_rate[d]]))
    np.testing.assert_allclose(qf, np.concatenate(want), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(qfd, np.concatenate(want_d), rtol=1e-12, atol=1e-15)
    assert qf.size == 8 and np.all(np.abs(qf) > 0)


def test_simulate_arm_times_its_per_step_python():
    # the timings dict counts every step start (also the step of the final state) and
    # charges it CPU time of this thread: more than nothing, less than the whole solve's
    import time

    model = build_plant(ClosedLoopSetup(), HelixJointReference(HelixTask()).start)
    timings: dict = {}
    c0 = time.process_time()
    simulate_arm(model, 0.05, torque_law=lambda t, s: (0.0, 0.0, 0.0), timings=timings)
    cpu = time.process_time() - c0
    assert timings["python_steps"] == 50
    assert 0.0 < timings["python_cpu_s"] < cpu


def test_step_start_times_hit_the_tabulated_reference_grid():
    # HelixJointReference.tabulate answers a call from its table only at exactly
    # start + k * step (np.arange): the step start times the plant hands the law must be those
    # floats, else every call would silently fall back to the closed-form evaluation
    h = ClosedLoopSetup().step_size
    ref = HelixJointReference(HelixTask())
    ref.tabulate(h, 0.3)
    plant = build_plant(ClosedLoopSetup(), ref.start)
    times = []

    def law(t, state):
        times.append(t)
        q, qd, _ = ref(t)
        return 400.0 * (q - state.joint_angles) + 40.0 * (qd - state.joint_rates)

    simulate_arm(plant, 0.3, torque_law=law, record_every=1000)
    grid = np.arange(len(times)) * h
    assert len(times) == round(0.3 / h)
    assert times == grid.tolist()  # bit for bit, every step
