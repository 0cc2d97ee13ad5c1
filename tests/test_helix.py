"""Tests of the helix task and the 3R arm's rigid inverse kinematics (Ghosal 2010, L3)."""

import math

import numpy as np
import pytest

from flexexu.plant.spatial import rigid_frames
from flexexu.reference.lagrange import ThreeRArmParams
from flexexu.control import helix
from flexexu.control.helix import (
    ArmGeometry,
    HelixJointReference,
    HelixTask,
    forward_kinematics,
    inverse_kinematics,
    joint_accelerations,
    joint_rates,
    rigid_jacobian,
    singularity_margins,
)

TASK = HelixTask()
TIMES = np.linspace(0.0, 1.0, 41)


def test_helix_geometry_matches_spec_numbers():
    # Ghosal (2010), L3: radius 0.25 m, pitch 0.025 m, 3π about the axis → rise 0.0375 m
    pts = TASK.sample(301)
    axis = np.asarray(TASK.axis)
    rel = pts - np.asarray(TASK.center)
    radial = rel - np.outer(rel @ axis, axis)
    np.testing.assert_allclose(np.linalg.norm(radial, axis=1), 0.25, rtol=1e-14)
    assert TASK.rise == pytest.approx(0.0375, rel=1e-14)
    np.testing.assert_allclose(TASK.end_point - TASK.start_point, [0.0, 0.5, 0.0375], atol=1e-14)
    # the angle turned about the axis is 3π: start and end on opposite sides
    np.testing.assert_allclose(radial[0], -radial[-1], atol=1e-14)


def test_profile_rests_at_both_ends_and_covers_the_arc_length():
    for t in (0.0, 1.0, 1.5):
        _, v, a = TASK(t)
        assert np.all(v == 0.0) and np.all(a == 0.0)  # exact rest values (RestToRest)
    # ∫|Ẋ| dt = sweep · √(R² + (p/2π)²) (Simpson on 2001 points; error ~1e-12)
    t = np.linspace(0.0, 1.0, 2001)
    speed = np.array([np.linalg.norm(TASK(tt)[1]) for tt in t])
    h = t[1] - t[0]
    arc = h / 3 * (speed[0] + speed[-1] + 4 * speed[1:-1:2].sum() + 2 * speed[2:-1:2].sum())
    assert arc == pytest.approx(TASK.path_length, rel=1e-9)
    assert TASK.path_length == pytest.approx(3 * math.pi * math.hypot(0.25, 0.025 / (2 * math.pi)))


def test_velocity_and_acceleration_are_derivatives_of_the_path():
    # central differences, step 1e-5 s: truncation ~1e-10 relative
    h = 1e-5
    for t in (0.1, 0.37, 0.5, 0.81):
        _x0, v, a = TASK(t)
        xp, vp, _ = TASK(t + h)
        xm, vm, _ = TASK(t - h)
        np.testing.assert_allclose((xp - xm) / (2 * h), v, atol=1e-8 * np.abs(v).max())
        np.testing.assert_allclose((vp - vm) / (2 * h), a, atol=1e-7 * np.abs(a).max())


def test_inverse_kinematics_inverts_forward_kinematics_on_both_branches():
    g = ArmGeometry()
    for t in TIMES:
        x = TASK.position(float(t))
        for elbow in ("up", "down"):
            q = inverse_kinematics(x, g, elbow)
            np.testing.assert_allclose(forward_kinematics(q, g), x, atol=1e-14)
            assert (q[2] <= 0.0) if elbow == "up" else (q[2] >= 0.0)


def test_kinematics_agree_with_the_plant_and_the_lagrangian_model():
    from flexexu.reference.lagrange import build_three_r_arm

    lag = build_three_r_arm(rigid=True)
    params = ThreeRArmParams()
    g = ArmGeometry.from_parameters(params)
    for t in (0.0, 0.3, 0.7, 1.0):
        q = inverse_kinematics(TASK.position(t), g)
        tip_plant = rigid_frames(params, q)[2]
        tip_lag = lag.tool_position(lag.coordinates(joints=q))
        # same D-H placement: equal to round-off
        np.testing.assert_allclose(tip_plant, TASK.position(t), atol=1e-14)
        np.testing.assert_allclose(tip_lag, TASK.position(t), atol=1e-13)
        np.testing.assert_allclose(lag.tool_jacobian(lag.coordinates(joints=q))[:, :3],
                                   rigid_jacobian(q, g), atol=1e-12)


def test_jacobian_and_joint_rates_against_finite_differences():
    ref = HelixJointReference(TASK)
    h = 1e-5
    for t in (0.12, 0.5, 0.77):
        q, qd, qdd = ref(t)
        qp, qdp, _ = ref(t + h)
        qm, qdm, _ = ref(t - h)
        # central differences of the IK path: truncation O(h² q''') ≈ 1e-8 rad/s
        np.testing.assert_allclose((qp - qm) / (2 * h), qd, atol=1e-6)
        np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, atol=1e-4)
        jac = np.column_stack([(forward_kinematics(q + h * e) - forward_kinematics(q - h * e))
                               / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(jac, rigid_jacobian(q), atol=1e-9)
        _x, v, a = TASK(t)
        np.testing.assert_allclose(rigid_jacobian(q) @ joint_rates(q, v), v, atol=1e-12)
        assert joint_accelerations(q, qd, a).shape == (3,)


def _numpy_task(task: HelixTask, t: float):
    """(X, Ẋ, Ẍ) of the task written with numpy vectors (the formula of the class docstring)."""
    phi, dphi, ddphi = task.profile.derivatives(t, 3)
    e1, e2, e3 = task.frame
    a = task.start_phase + phi
    lead = task.pitch / (2.0 * math.pi)
    radial, tangent = math.cos(a) * e1 + math.sin(a) * e2, -math.sin(a) * e1 + math.cos(a) * e2
    x = np.asarray(task.center) + task.radius * radial + lead * phi * e3
    g = task.radius * tangent + lead * e3
    return x, g * dphi, g * ddphi - task.radius * dphi**2 * radial


def test_per_step_reference_equals_the_general_kinematics_to_round_off():
    # the reference's plain-float path (closed-form 2 × 2 solve) against the numpy path
    # (inverse_kinematics, np.linalg.solve of the rigid Jacobian): the same equations, so
    # differences are round-off amplified by cond(J) <= ~10 on this path: bound 1e-12
    # relative + 1e-12 absolute (rad, rad/s, rad/s²; path rates up to ~10 rad/s²)
    task = HelixTask(axis=(0.1, 0.2, 1.0), start_time=0.1)  # a tilted helix too
    for tk in (TASK, task):
        ref = HelixJointReference(tk)
        for t in np.linspace(-0.05, 1.25, 67):
            x, v, a = _numpy_task(tk, float(t))
            xs, vs, as_ = tk(float(t))
            np.testing.assert_allclose(np.concatenate([xs, vs, as_]), np.concatenate([x, v, a]),
                                       rtol=1e-14, atol=1e-14)
            q = inverse_kinematics(x)
            qd = joint_rates(q, v)
            qdd = joint_accelerations(q, qd, a)
            got = ref(float(t))
            for mine, theirs in zip(got, (q, qd, qdd)):
                np.testing.assert_allclose(mine, theirs, rtol=1e-12, atol=1e-12)
            # one evaluation per time: a second call returns the kept, read-only arrays
            assert ref(float(t))[0] is got[0] and not got[0].flags.writeable
            assert ref.tip_reference(float(t))[0] is ref.tip_reference(float(t))[0]
            np.testing.assert_array_equal(ref.tip_reference(float(t))[1], vs)


def test_tabulated_reference_equals_the_per_step_reference():
    # numpy on the whole grid vs math per call: the same formulas, so round-off only
    # (bound 1e-12 relative + 1e-12 absolute in rad, rad/s, rad/s², m, m/s, m/s²)
    for tk in (TASK, HelixTask(axis=(0.1, 0.2, 1.0), start_time=0.1)):
        table = HelixJointReference(tk)
        table.tabulate(1e-3, 1.3)
        plain = HelixJointReference(tk)
        for k in range(0, 1301, 7):
            t = k * 1e-3  # how Exudyn's fixed-step solver stamps the step starts
            for mine, theirs in zip(table(t) + table.tip_reference(t),
                                    plain(t) + plain.tip_reference(t)):
                np.testing.assert_allclose(mine, theirs, rtol=1e-12, atol=1e-12)
        # sample (one numpy pass) equals the per-call path too
        times = np.linspace(-0.05, 1.3, 29)
        for mine, theirs in zip(plain.sample(times), zip(*(plain(float(t)) for t in times))):
            np.testing.assert_allclose(mine, np.array(theirs), rtol=1e-12, atol=1e-12)
        q = plain.sample(times)[0]
        np.testing.assert_allclose(helix._jacobians(q, plain.geometry),
                                   [rigid_jacobian(qq) for qq in q], rtol=1e-15, atol=1e-15)
        assert table(0.5)[0].base is not None  # a row of the table
        assert table(0.5 + 1e-4)[0].base is None  # off the grid: evaluated
        np.testing.assert_allclose(table(0.5 + 1e-4)[1], plain(0.5 + 1e-4)[1], rtol=1e-12)
        np.testing.assert_allclose(table(1.5)[0], plain(1.5)[0], rtol=1e-12)  # beyond it
    with pytest.raises(ValueError, match="step"):
        HelixJointReference(TASK).tabulate(0.0, 1.0)


def test_path_stays_away_from_singularities_as_documented():
    m = singularity_margins()
    # module docstring: |sin θ3| >= 0.83, horizontal reach >= 0.95 m, θ3 in ≈ [−123°, −85°]
    assert m.min_abs_sin_theta3 > 0.83
    assert m.min_horizontal_reach == pytest.approx(0.95, abs=1e-9)
    assert math.degrees(m.theta3_range[0]) > -124 and math.degrees(m.theta3_range[1]) < -84
    assert m.min_abs_det_jacobian > 0.5
    ref = HelixJointReference(TASK)
    np.testing.assert_allclose(ref(0.0)[0], ref.start)
    np.testing.assert_allclose(ref(2.0)[0], ref.end, atol=1e-14)


@pytest.mark.parametrize("kwargs, field", [
    ({"radius": -0.1}, "radius"), ({"sweep": 0.0}, "sweep"), ({"duration": 0.0}, "duration"),
    ({"axis": (0.0, 0.0, 0.0)}, "axis"), ({"center": (1.0, 2.0)}, "center"),
    ({"pitch": float("nan")}, "pitch"),
])
def test_task_rejects_bad_values(kwargs, field):
    with pytest.raises(ValueError, match=field):
        HelixTask(**kwargs)


def test_inverse_kinematics_rejects_unreachable_points():
    with pytest.raises(ValueError, match="out of reach"):
        inverse_kinematics([3.0, 0.0, 0.12])
    with pytest.raises(ValueError, match="shoulder singularity"):
        inverse_kinematics([0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="elbow"):
        inverse_kinematics([1.2, 0.0, 0.12], elbow="sideways")
    with pytest.raises(ValueError, match="l2"):
        ArmGeometry(l2=0.0)
