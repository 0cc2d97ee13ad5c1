"""Tests of the 3D Exudyn plant of the 3R arm (flexexu.plant.spatial).

References: the clamped–free / clamped–mass frequency equation of Ghosal (2010), L2
(flexexu.reference.amm), Ghosal (2010), L2, Table 1, Hermite cubic FEM (flexexu.reference.fem, and the hub-mounted frequency
equation solved here), Euler–Bernoulli cantilever formulas, conservation of energy and of
the angular momentum about the vertical joint-1 axis.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from scipy.optimize import brentq

from flexexu.reference.amm import clamped_mass_roots
from flexexu.plant.spatial import (
    ArmConfiguration,
    ArmSolverSettings,
    JointCommand,
    arm_angular_momentum,
    arm_energy,
    arm_modes,
    build_arm3d,
    cable_link_modes,
    read_arm_state,
    rigid_frames,
    set_joint_locks,
    set_joint_servos,
    set_joint_torques,
    simulate_arm,
    solve_arm_static,
)
from flexexu.beam import BeamProperties, TipBody
from flexexu.reference.lagrange import ThreeRArmParams
from flexexu.reference.fem import BeamChainFEM, HubBase, Segment, fem_link_modes

TABLE1_BEAM = BeamProperties(length=1.0, rhoA=0.331, EI=1165.5)
ARM_LINK = BeamProperties(length=1.0, rhoA=0.331, EI=1165.4916)
BETA_CLAMPED_FREE = np.array([1.875104, 4.694091, 7.854757])  # classical clamped–free roots (computed here from the frequency equation of Ghosal (2010), L2)
# Ghosal (2010), L2, Table 1, 3 elements (read as rad/s with ρA = 0.331, corrected here; mode 1
# 208.66 as recomputed here)
TABLE1_THREE_ELEMENTS = np.array([208.66, 1311.8, 3706.7])
G = 9.81


# --------------------------------------------------------------------------------------------
# single link on a hub: frequencies in both planes
# --------------------------------------------------------------------------------------------
def test_held_hub_both_planes_match_hermite_fem_and_amm():
    modes = cable_link_modes(TABLE1_BEAM, elements=4)
    wy, wz = modes.omega("bending_y"), modes.omega("bending_z")
    assert modes.rigid_body_modes == 0
    assert len(wy) == len(wz) == 8  # 2 bending DOFs per node and plane (4 elements)
    # same element count, same Hermite cubic interpolation: the ANCF cable at its straight
    # reference is the classical FEM beam (measured here with Exudyn 1.13.6: "to every printed digit"); 1e-7
    # allows the eigen-solver round-off of the constraint projection
    fem = fem_link_modes(TABLE1_BEAM, elements=4, count=8).omega_rad_s
    np.testing.assert_allclose(wy, fem, rtol=1e-7)
    np.testing.assert_allclose(wz, fem, rtol=1e-7)
    # the notes' measured 4-element values 208.64 / 1309.0 / 3689.4 (printed to 5 digits)
    np.testing.assert_allclose(wy[:3], [208.64, 1309.0, 3689.4], atol=0.05)
    # exact clamped–free values (AMM roots): FEM converges from above; 4 elements must lie
    # between the exact value and the published 3-element value (Ghosal 2010, L2, Table 1) (rounded to its printed digits)
    exact = TABLE1_BEAM.omega_from_beta(BETA_CLAMPED_FREE)
    for w in (wy, wz):
        assert np.all(w[:3] >= exact * (1 - 1e-6))  # 1e-6: the β are given to 7 digits
        assert np.all(w[:3] <= TABLE1_THREE_ELEMENTS + np.array([0.005, 0.05, 0.05]))
    # axial modes are separate (EA = 1e7 → ≈ 8.9e3 rad/s, the clamp fixes |r'| at the root)
    assert modes.omega("axial")[0] > 8000.0
    assert len(modes.omega("torsion")) == 0  # a cable has no torsion coordinate


def test_held_hub_convergence_rate_is_fourth_order():
    # Hermite cubic FEM frequencies converge as h⁴ (eigenvalue error O(h^{2(p+1-m)}), p = 3,
    # m = 2). Over n = 4, 8, 16 (n = 2 is pre-asymptotic for mode 2) the log-log slope of
    # the errors of modes 1 and 2, in both planes, must be 4 ± 0.15 (measured 3.92–3.98)
    exact = TABLE1_BEAM.omega_from_beta(clamped_mass_roots(2))
    ns = np.array([4, 8, 16])
    errs = {"bending_y": [], "bending_z": []}
    for n in ns:
        m = cable_link_modes(TABLE1_BEAM, elements=int(n))
        for kind, values in errs.items():
            values.append(m.omega(kind)[:2] / exact - 1.0)
    for kind, values in errs.items():
        e = np.array(values)
        assert np.all(e > 0)  # from above
        for mode in range(2):
            slope = np.polyfit(np.log(ns), np.log(e[:, mode]), 1)[0]
            assert slope == pytest.approx(-4.0, abs=0.15), (kind, mode, slope)


def _hub_mounted_exact(beam: BeamProperties, hub_inertia: float, count: int) -> np.ndarray:
    """Roots of the hub-mounted (w(0) = 0, EI w''(0) + ω² J w'(0) = 0), free-tip beam.

    ψ = C1 cos βη + C2 sin βη + C3 cosh βη + C4 sinh βη; with J* = J/(ρA l³) the hub
    condition reads ψ''(0) + β⁴ J* ψ'(0) = 0 (Hamilton's principle with ½ J ẇ'(0)²).
    """
    js = hub_inertia / (beam.rhoA * beam.length**3)

    def det(b):
        c, s, ch, sh = math.cos(b), math.sin(b), math.cosh(b), math.sinh(b)
        a = np.array([
            [1.0, 0.0, 1.0, 0.0],
            [-1.0, b**3 * js, 1.0, b**3 * js],
            [-c / ch, -s / ch, 1.0, sh / ch],
            [s / ch, -c / ch, sh / ch, 1.0],
        ])
        return np.linalg.det(a)

    grid = np.linspace(0.5, 4 * math.pi, 4000)
    vals = [det(b) for b in grid]
    roots = [brentq(det, grid[i], grid[i + 1], xtol=1e-14) for i in range(len(grid) - 1)
             if vals[i] * vals[i + 1] < 0]
    return beam.omega_from_beta(np.array(roots[:count]))


@pytest.mark.parametrize("hub_inertia", [3.275, 0.05])
def test_free_hub_in_plane_matches_hub_mounted_fem_and_exact(hub_inertia):
    modes = cable_link_modes(ARM_LINK, elements=4, hub_inertia=hub_inertia)
    assert modes.rigid_body_modes == 1  # the hub turning with the link
    wy, wz = modes.omega("bending_y"), modes.omega("bending_z")
    fem = BeamChainFEM([Segment(ARM_LINK, 4)], base=HubBase(hub_inertia, 0.0)).modes(6)
    assert fem.info["rigid_body_modes"] == 1
    np.testing.assert_allclose(wy[:6], fem.omega_rad_s, rtol=1e-7)  # same FEM, as above
    # out of the plane the hub does not turn: the link stays clamped
    np.testing.assert_allclose(wz[:6], fem_link_modes(ARM_LINK, elements=4, count=6)
                               .omega_rad_s, rtol=1e-7)
    # continuous hub-mounted beam: 4-element discretisation error, from above, of the
    # order of the clamped–free 4-element errors (3.3e-5 and 1.2e-3 for modes 1 and 2):
    # bounds 1e-4 and 3e-3
    exact = _hub_mounted_exact(ARM_LINK, hub_inertia, 2)
    rel = wy[:2] / exact - 1.0
    assert np.all(rel > -1e-9)
    assert rel[0] < 1e-4 and rel[1] < 3e-3
    assert wy[0] > wz[0]  # a free hub stiffens the first mode (it adds a pinned-like root)


def test_tip_body_clamp_matches_clamped_mass_equation():
    # rigid tip body with mass, rotary inertia and first moment, clamped to the cable tip by
    # the same construction as link 2's tip frame (spherical + slope point + twist lock)
    beam = ARM_LINK
    tip = TipBody.from_offset(mass=0.1, offset=0.05, inertia_cm=2e-3)
    modes = cable_link_modes(beam, elements=4, tip=tip)
    fem = fem_link_modes(beam, tip, elements=4, count=4).omega_rad_s
    np.testing.assert_allclose(modes.omega("bending_y")[:4], fem, rtol=1e-7)
    np.testing.assert_allclose(modes.omega("bending_z")[:4], fem, rtol=1e-7)
    exact = beam.omega_from_beta(clamped_mass_roots(2, *tip.dimensionless(beam)))
    rel = modes.omega("bending_y")[:2] / exact - 1.0
    assert np.all(rel > -1e-9) and rel[0] < 1e-4 and rel[1] < 5e-3  # FEM from above
    # a pure payload mass becomes a point mass on the tip node: M = 0.1/0.331
    point = cable_link_modes(beam, elements=4, tip=TipBody(mass=0.1))
    np.testing.assert_allclose(point.omega("bending_z")[:4],
                               fem_link_modes(beam, TipBody(mass=0.1), elements=4, count=4)
                               .omega_rad_s, rtol=1e-7)


# --------------------------------------------------------------------------------------------
# the arm
# --------------------------------------------------------------------------------------------
def test_locked_arm_link2_modes_match_clamped_link_with_distal_tip_body():
    # with link 3 made 1e5 times stiffer (and EA 1e11), link 2 carries a rigid tip body: hub 3 + link 3 +
    # payload. Default pose θ3 = −π/2 puts link 3 along −y2, so (axially rigid link 2)
    # in-plane: Jp = J3 + ρA l³/3 + mp l², D = 0;  out of plane (rotation about y2, the
    # line of link 3): Jp = J3,transverse; Mp = ρA l + mp in both.
    stiff3 = BeamProperties(1.0, 0.331, 1165.4916e5, EA=1e11)
    params = ThreeRArmParams(link3_beam=stiff3, gravity=0.0)
    am = arm_modes(params)
    mp = params.payload_mass + params.link3_beam.mass
    j_in = params.hub_inertias[2] + 0.331 / 3 + params.payload_mass
    j_out = params.hub_transverse_inertias[2]
    fem_in = fem_link_modes(ARM_LINK, TipBody(mass=mp, inertia=j_in), elements=4, count=3)
    fem_out = fem_link_modes(ARM_LINK, TipBody(mass=mp, inertia=j_out), elements=4, count=3)
    w_in = np.array([w for w, k in zip(am.omega_rad_s, am.kinds) if k == "link2:bending_y"])
    w_out = np.array([w for w, k in zip(am.omega_rad_s, am.kinds) if k == "link2:bending_z"])
    # residual coupling with link 3's own (now > 4e4 rad/s bending, > 5e5 rad/s axial)
    # modes perturbs by ~(ω/ω_3)² < 1e-3 for ω < 1.4e3 rad/s; link 2's axial stiffness
    # does not enter (its tip does not move axially in these modes): rtol 1e-3
    np.testing.assert_allclose(w_in[:3], fem_in.omega_rad_s, rtol=1e-3)
    np.testing.assert_allclose(w_out[:3], fem_out.omega_rad_s, rtol=1e-3)
    assert w_in[0] == pytest.approx(fem_in.omega_rad_s[0], rel=1e-5)  # ω1 ≈ 18 rad/s


def test_initial_state_and_reader_against_exudyn_outputs():
    import exudyn as exu

    cfg = ArmConfiguration(joint_angles=(0.3, 0.6, -1.2), joint_rates=(0.5, -0.4, 0.7))
    model = build_arm3d(ThreeRArmParams(gravity=0.0), cfg)
    s0 = read_arm_state(model)
    np.testing.assert_allclose(s0.joint_angles, cfg.joint_angles, atol=1e-14)
    np.testing.assert_allclose(s0.joint_rates, cfg.joint_rates, atol=1e-14)
    _, _, tip = rigid_frames(model.spec, cfg.joint_angles)
    np.testing.assert_allclose(s0.tip_position, tip, atol=1e-14)
    np.testing.assert_allclose(s0.flexible_coordinates, 0.0, atol=1e-14)
    np.testing.assert_allclose(s0.flexible_rates, 0.0, atol=1e-12)  # rigid initial field
    simulate_arm(model, 0.05)
    s = read_arm_state(model)
    mbs, h = model.mbs, model.handles
    o = exu.OutputVariableType
    np.testing.assert_allclose(s.tip_position, mbs.GetNodeOutput(h.links[1].nodes[-1],
                                                                 o.Position), atol=1e-14)
    np.testing.assert_allclose(s.tip_velocity, mbs.GetNodeOutput(h.links[1].nodes[-1],
                                                                 o.Velocity), atol=1e-12)
    # joint angles and rates against the joints' own outputs (relative z rotation, rate)
    for j, joint in enumerate(h.joints):
        assert s.joint_angles[j] == pytest.approx(mbs.GetObjectOutput(joint, o.Rotation)[2],
                                                  abs=1e-9)
        assert s.joint_rates[j] == pytest.approx(
            mbs.GetObjectOutput(joint, o.AngularVelocityLocal)[2], abs=1e-9)
    # deflection of link 3 from Exudyn's node outputs and hub rotation
    a3 = np.asarray(mbs.GetNodeOutput(h.hubs[2].node, o.RotationMatrix)).reshape(3, 3)
    p3 = np.asarray(mbs.GetNodeOutput(h.hubs[2].node, o.Position))
    u = a3.T @ (s.tip_position - p3) - np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(s.links[1].deflection, u[1:], atol=1e-14)
    assert np.max(np.abs(s.flexible_coordinates)) > 1e-6  # the links did deform


def test_rates_are_time_derivatives():
    # exactness of the rate formulas: central differences of the tip-state map along a
    # smooth synthetic motion (rotating, translating hub; moving tip node), step 1e-6 → the
    # difference error is ~1e-10
    from scipy.spatial.transform import Rotation

    from flexexu.plant.spatial_state import _link_tip_state, _link_tip_values

    rng = np.random.default_rng(1)
    w0, ph0, vh, r0, rt, st = (rng.normal(size=3) for _ in range(6))
    s0 = np.array([1.0, 0.05, -0.03])
    a0 = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()

    def state(t):
        a = Rotation.from_rotvec(w0 * t).as_matrix() @ a0
        hub = (list(ph0 + vh * t), list(vh), a.ravel().tolist(), list(w0))
        values = _link_tip_values(ARM_LINK.length, hub, list(np.r_[r0 + rt * t, s0 + st * t]),
                                  list(np.r_[rt, st]), 0)
        return _link_tip_state(np.array(values), 0)

    eps = 1e-6
    lo, mid, hi = state(-eps), state(0.0), state(eps)
    for name in ("deflection", "slope", "rotation"):
        fd = (getattr(hi, name) - getattr(lo, name)) / (2 * eps)
        np.testing.assert_allclose(getattr(mid, name + "_rate"), fd, rtol=1e-7, atol=1e-9)
    # in a simulation, recorded rates agree with central differences of the recorded
    # angles and tip path (both at step starts): generalized-α velocities differ from
    # differenced positions by O(h) in the unresolved modes; measured ≤ 0.55 % at h = 1e-3
    model = build_arm3d(ThreeRArmParams(), ArmConfiguration(joint_rates=(1.0, -0.8, 1.5)))
    run = simulate_arm(model, 0.1)
    t = run.time
    np.testing.assert_allclose(np.diff(t), 1e-3, rtol=1e-9)  # stamped with step start times
    for x, xd in ((run.joint_angles, run.joint_rates), (run.tip_position, run.tip_velocity)):
        fd = (x[2:] - x[:-2]) / (t[2:] - t[:-2])[:, None]
        assert np.max(np.abs(fd - xd[1:-1])) < 1e-2 * np.max(np.abs(xd))


def test_clamps_are_exact_during_motion():
    cfg = ArmConfiguration(joint_rates=(1.0, -0.8, 1.5))
    model = build_arm3d(ThreeRArmParams(gravity=G), cfg)
    set_joint_torques(model, (2.0, -3.0, 1.0))
    simulate_arm(model, 0.2)
    import exudyn as exu

    mbs, h = model.mbs, model.handles
    o = exu.OutputVariableType

    def frame(hub):
        return (np.asarray(mbs.GetNodeOutput(hub.node, o.Position)),
                np.asarray(mbs.GetNodeOutput(hub.node, o.RotationMatrix)).reshape(3, 3))

    def node(link, i):
        return (np.asarray(mbs.GetNodeOutput(link.nodes[i], o.Coordinates))
                + link.reference[i])

    checks = [(h.hubs[1], h.links[0], 0), (h.tip_frame, h.links[0], -1), (h.hubs[2], h.links[1], 0)]
    for body, link, i in checks:
        p, a = frame(body)
        q = node(link, i)
        # index-3 constraints hold to the Newton tolerance (|r| ~ 1 m, relTol 1e-6 on the
        # increments, residuals far smaller): 1e-9 m, 1e-9 in the unit slope
        np.testing.assert_allclose(q[:3], p, atol=1e-9)
        np.testing.assert_allclose(q[3:], a[:, 0], atol=1e-9)
    # no twist of link 2's tip frame relative to hub 2: y(hub 2) · z(tip frame) = 0
    _, a2 = frame(h.hubs[1])
    _, at = frame(h.tip_frame)
    assert abs(a2[:, 1] @ at[:, 2]) < 1e-9
    # the links did bend (slope at the tip differs from the hub axis)
    s = read_arm_state(model)
    assert np.max(np.abs(s.flexible_coordinates)) > 1e-5


def test_static_deflection_matches_cantilever_formulas():
    # horizontal pose θ = 0: gravity is transverse to both links (no axial load), locked
    # joints. Link 3: q = ρA g, P = mp g at its tip. Link 2: own weight plus the distal
    # force F = (ρA l3 + mp) g and moment M = g (ρA l3²/2 + mp l3) at its tip.
    # Hermite FEM nodal deflections are exact for these loads; the geometric nonlinearity
    # (tip rotations ~1e-2 rad) is ~1e-4 relative: tolerance 1e-3.
    params = ThreeRArmParams()
    model = build_arm3d(params, ArmConfiguration(joint_angles=(0.0, 0.0, 0.0)),
                        locked_joints=True)
    st = solve_arm_static(model)
    ei, ra, mp, l = ARM_LINK.EI, ARM_LINK.rhoA, params.payload_mass, 1.0
    u3 = -(ra * G * l**4 / (8 * ei) + mp * G * l**3 / (3 * ei))
    f3 = -(ra * G * l**3 / (6 * ei) + mp * G * l**2 / (2 * ei))
    big_f = (ra * l + mp) * G
    big_m = G * (ra * l**2 / 2 + mp * l)
    u2 = -(ra * G * l**4 / (8 * ei) + big_f * l**3 / (3 * ei) + big_m * l**2 / (2 * ei))
    f2 = -(ra * G * l**3 / (6 * ei) + big_f * l**2 / (2 * ei) + big_m * l / ei)
    # hub y is global +z for θ = 0, so a sagging link has u_y < 0 and φz < 0
    assert st.links[1].deflection[0] == pytest.approx(u3, rel=1e-3)
    assert st.links[1].rotation[0] == pytest.approx(f3, rel=1e-3)
    assert st.links[0].deflection[0] == pytest.approx(u2, rel=1e-3)
    assert st.links[0].rotation[0] == pytest.approx(f2, rel=1e-3)
    assert abs(st.links[0].deflection[1]) < 1e-12 and abs(st.links[1].deflection[1]) < 1e-12
    np.testing.assert_allclose(st.joint_angles, 0.0, atol=1e-12)
    # released from the static state with the locks still on, the arm stays at rest
    run = simulate_arm(model, 0.05)
    np.testing.assert_allclose(run.deflection[-1], run.deflection[0], atol=1e-9)
    set_joint_locks(model, False)


def test_energy_and_momentum_conserved_without_torque_and_gravity():
    cfg = ArmConfiguration(joint_rates=(1.0, -0.5, 0.8))
    model = build_arm3d(ThreeRArmParams(gravity=0.0), cfg)
    # numpy kinetic energy vs Exudyn's own per-body kinetic energy (independent code paths)
    import exudyn as exu

    ke_exu = 0.0
    for obj in range(model.mbs.systemData.NumberOfObjects()):
        kind = model.mbs.GetObject(obj)["objectType"]
        if kind in ("RigidBody", "ANCFCable", "MassPoint"):
            ke_exu += model.mbs.GetObjectOutputBody(obj, exu.OutputVariableType.KineticEnergy,
                                                    localPosition=[0, 0, 0],
                                                    configuration=exu.ConfigurationType.Current)
    e0 = arm_energy(model, "current")
    assert e0.kinetic == pytest.approx(ke_exu, rel=1e-12)
    h0 = arm_angular_momentum(model, "initial")
    run = simulate_arm(model, 0.5, record_every=25, record_energy=True)
    total = run.energy.sum(axis=1)
    h1 = arm_angular_momentum(model)
    # generalized-α (ρ∞ = 0.9) damps only unresolved high modes; measured drift ≈ 2e-7 of E
    # and 5e-8 of H_z over 0.5 s: tolerances 1e-5 and 1e-6 leave margin for other machines
    assert np.max(np.abs(total - total[0])) < 1e-5 * total[0]
    assert h1[2] == pytest.approx(h0[2], rel=1e-6)
    # the motion was not trivial: joints moved and links strained
    assert np.max(np.abs(run.joint_angles[-1] - run.joint_angles[0])) > 0.3
    assert np.max(run.energy[:, 1]) > 1e-5


def test_energy_conserved_under_gravity_without_torque():
    model = build_arm3d(ThreeRArmParams(gravity=G))
    run = simulate_arm(model, 0.5, record_every=25, record_energy=True)
    total = run.energy.sum(axis=1)
    ke_max = run.energy[:, 0].max()
    assert ke_max > 0.1  # the arm falls
    assert np.max(np.abs(total - total[0])) < 1e-5 * ke_max  # measured ≈ 7e-7 · KE_max


def _rigid_gravity_torques(params: ThreeRArmParams, q) -> np.ndarray:
    """Static joint torques holding the rigid arm against gravity (independent numpy)."""
    rots, origins, tip = rigid_frames(params, q)
    e2, e3 = rots[1][:, 0], rots[2][:, 0]
    p2, p3 = origins[1], origins[2]
    down = np.array([0.0, 0.0, -G])
    masses = [  # (mass, position) of everything beyond joint 2
        (params.link_beam.mass, p2 + 0.5 * e2), (params.link3_beam.mass, p3 + 0.5 * e3),
        (params.payload_mass, tip), (params.hub_masses[2], p3),
    ]
    tau = np.zeros(3)
    for j, (origin, axis) in enumerate([(p2, rots[1][:, 2]), (p3, rots[2][:, 2])], start=1):
        for m, r in masses[(0 if j == 1 else 1):]:
            tau[j] -= axis @ np.cross(r - origin, m * down)
    return tau


def test_constant_gravity_torques_hold_the_arm_and_pd_prestep_runs():
    params = ThreeRArmParams()
    q0 = np.array(ArmConfiguration().joint_angles)
    tau_g = _rigid_gravity_torques(params, q0)
    # without torques joint 2 falls ≈ 0.02 rad in 0.2 s (measured); with the rigid static
    # torques it stays: the residual imbalance comes from the elastic sag (≈ 0.3 % of τ)
    free = simulate_arm(build_arm3d(params), 0.2)
    held_model = build_arm3d(params)
    set_joint_torques(held_model, tau_g)
    held = simulate_arm(held_model, 0.2)
    # Joint 3 sits on link 2's elastic tip and hub 3's inertia (3.275 kg m²) keeps its
    # absolute orientation, so θ3 absorbs link 2's tip rotation (up to 2× the 3e-3 rad sag);
    # the held quantity is link 3's absolute elevation θ3 + φz(link 2).
    def elevations(run):
        return np.column_stack([run.joint_angles[:, 1],
                                run.joint_angles[:, 2] + run.rotation[:, 0, 0]])

    e0 = q0[1:]
    fall = np.abs(elevations(free)[-1] - e0)
    drift = np.max(np.abs(elevations(held) - e0), axis=0)
    assert np.all(fall > 0.01)  # measured 0.022 and 0.011 rad
    assert np.all(drift < 0.1 * fall)  # measured ≈ 2.5 % and 4.5 % of the fall
    assert np.max(np.abs(held.joint_angles[:, 0] - q0[0])) < 1e-6  # no torque about z
    # PD + gravity feed-forward, evaluated in PreStep and held over each step (ZOH). The
    # explicit gains at joint 3 must stay small: it reacts on link 2's last element,
    # J_eff ≈ 2e-4 kg m², and a held torque needs d < ≈ 2 J_eff/h, k < ≈ 4 J_eff/h²
    # (k = 400 was marginal: it diverged after ~1 s). Joints 1, 2 drive heavy hubs.
    kp = np.array([400.0, 400.0, 50.0])
    kd = np.array([20.0, 20.0, 0.1])

    def law(t, s):
        return tau_g + kp * (q0 - s.joint_angles) - kd * s.joint_rates

    model = build_arm3d(params)
    t0 = time.perf_counter()
    run = simulate_arm(model, 0.3, torque_law=law)
    wall = time.perf_counter() - t0
    print(f"\n3R arm, 4 elements/link, PD in PreStep: {wall:.3f} s wall for 0.3 s "
          f"({wall / 0.3:.2f} s per simulated second, {run.steps} steps)")
    assert np.all(np.isfinite(run.joint_angles)) and np.all(np.isfinite(run.deflection))
    assert np.max(np.abs(run.joint_angles[:, :2] - q0[:2])) < 0.1 * fall[0]
    # zero-order hold: the torque recorded at a step start is the law's value at that state
    k = len(run.time) // 2
    state_like = type("S", (), {"joint_angles": run.joint_angles[k],
                                "joint_rates": run.joint_rates[k]})
    np.testing.assert_allclose(run.torques[k], law(run.time[k], state_like), rtol=1e-12)
    # the tip of link 3 vibrates about its gravity sag (links start undeformed)
    assert np.max(np.abs(run.deflection[:, 1, 0])) > 1e-4


def test_explicit_derivative_feedback_limit_and_implicit_servo():
    params = ThreeRArmParams()
    q0 = np.array(ArmConfiguration().joint_angles)
    tau_g = _rigid_gravity_torques(params, q0)
    # ZOH damping d = 40 N m s on joint 3 is far above 2 J_eff/h ≈ 0.4: it diverges within a
    # few dozen steps, and the runner must say so (not return a silent wrong answer)
    with pytest.raises(RuntimeError, match="arm simulation failed"):
        simulate_arm(build_arm3d(params), 0.1,
                     torque_law=lambda t, s: tau_g - np.array([0.0, 0.0, 40.0]) * s.joint_rates)
    # the same gains as an implicit servo (spring-damper on the relative joint angle,
    # inside Newton's iterations) are stable and hold the pose; set point rates add d·θ̇_set
    model = build_arm3d(params, joint_servos=True)
    set_joint_servos(model, angles=q0, stiffness=[400.0] * 3, damping=[40.0] * 3)
    run = simulate_arm(model, 0.3, torque_law=lambda t, s: JointCommand(
        torque=tau_g, servo_angles=q0, servo_rates=(0.0, 0.0, 0.01)))
    assert np.all(np.isfinite(run.joint_angles))
    np.testing.assert_allclose(run.torques[-1], tau_g + np.array([0.0, 0.0, 0.4]), rtol=1e-12)
    # holds better than the free fall by far (0.022 rad): measured ≤ 2e-3 rad
    assert np.max(np.abs(run.joint_angles - q0)) < 5e-3
    # servo torque appears in the joint dynamics: a set point step moves joint 1 toward it
    model = build_arm3d(ThreeRArmParams(gravity=0.0), joint_servos=True)
    set_joint_servos(model, angles=q0 + np.array([0.05, 0.0, 0.0]),
                     stiffness=[400.0] * 3, damping=[40.0] * 3)
    run = simulate_arm(model, 0.3)
    assert 0.0 < run.joint_angles[-1, 0] - q0[0] < 0.05 * 1.2  # moves up to the set point


def test_torque_sign_follows_joint_axes():
    # τ > 0 about +z_j must accelerate θj positively (gravity off, arm at rest)
    for j in range(3):
        model = build_arm3d(ThreeRArmParams(gravity=0.0))
        tau = np.zeros(3)
        tau[j] = 1.0
        set_joint_torques(model, tau)
        run = simulate_arm(model, 0.02)
        dq = run.joint_angles[-1] - run.joint_angles[0]
        assert dq[j] > 0.0
        assert dq[j] == pytest.approx(np.max(np.abs(dq)))


# --------------------------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "build", "field"),
    [
        ({"payload_mass": -0.1}, {}, "payload_mass"),
        ({"hub_inertias": (0.4, 0.0, 3.275)}, {}, "hub_inertias[1]"),  # > 0 for the plant
        ({"hub_inertias": (0.4, 3.275)}, {}, "hub_inertias"),
        ({}, {"elements": 0}, "elements"),
        ({"gravity": float("nan")}, {}, "gravity"),
        ({}, {"clamp_lever": 0.0}, "clamp_lever"),
        ({"link_beam": 1.0}, {}, "link_beam"),
    ],
)
def test_parameters_reject_bad_values(kwargs, build, field):
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        build_arm3d(ThreeRArmParams(**kwargs), **build)


def test_configuration_and_runner_reject_bad_values():
    with pytest.raises(ValueError, match="joint_angles"):
        ArmConfiguration(joint_angles=(0.0, 4.0, 0.0))
    with pytest.raises(ValueError, match="spectral_radius"):
        ArmSolverSettings(spectral_radius=1.5)
    with pytest.raises(ValueError, match="locked_joints"):
        build_arm3d(configuration=ArmConfiguration(joint_rates=(1.0, 0.0, 0.0)),
                    locked_joints=True)
    model = build_arm3d()
    with pytest.raises(ValueError, match="torques"):
        set_joint_torques(model, (1.0, 2.0))
    with pytest.raises(ValueError, match="all joints locked"):
        solve_arm_static(model)
    with pytest.raises(ValueError, match="duration"):
        simulate_arm(model, 0.0)


def test_start_from_static_equilibrium_then_unlock():
    # lock → static sag → unlock → hold with the rigid gravity torques: the links stay near
    # their static deflection (the undeformed start swings by ±100 % of it instead) and the
    # joints move far less than from an undeformed start (5.6e-3 rad at joint 3, see above)
    params = ThreeRArmParams()
    q0 = np.array(ArmConfiguration().joint_angles)
    model = build_arm3d(params, locked_joints=True)
    static = solve_arm_static(model)
    set_joint_locks(model, False)
    set_joint_torques(model, _rigid_gravity_torques(params, q0))
    run = simulate_arm(model, 0.3)
    sag = np.array([lk.deflection for lk in static.links])
    np.testing.assert_allclose(run.deflection[0], sag, atol=1e-12)
    # residual: the rigid torques ignore the sag's ≈ 0.3 % change of the gravity moments
    assert np.max(np.abs(run.deflection - sag)) < 0.05 * np.max(np.abs(sag))
    assert np.max(np.abs(run.joint_angles - q0)) < 1e-3
