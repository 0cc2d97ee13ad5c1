"""Measurement of a built chain (Exudyn model; the 3R arm is one): :func:`read_arm_state`
(joint angles and rates, tool position and velocity, elastic tip deflections and rotations of
the flexible links), :func:`arm_energy`, :func:`spring_energy` and
:func:`arm_angular_momentum`.

The state is read from the system's coordinate vectors once and evaluated in plain Python
(fast enough to call every time step); energy and momentum are evaluated in numpy from the
node states, except the cables' strain energy (Exudyn's own).
"""

from __future__ import annotations

import math

import numpy as np

from flexexu.errors import InputError
from flexexu.plant.spatial_description import (
    Arm3DModel,
    ArmEnergy,
    ArmState,
    CableLinkHandles,
    HubHandles,
    LinkTipState,
)

__all__ = ["arm_angular_momentum", "arm_energy", "read_arm_state", "spring_energy"]


def _exu():
    import exudyn as exu

    return exu, None


_CONFIGURATIONS: dict = {}


def _config(configuration: str):
    names = _CONFIGURATIONS
    if not names:
        exu, _ = _exu()
        names.update(current=exu.ConfigurationType.Current,
                     initial=exu.ConfigurationType.Initial,
                     start_of_step=exu.ConfigurationType.StartOfStep)
    if configuration not in names:
        raise InputError(f"configuration = {configuration!r} is unknown; allowed: "
                         f"{', '.join(names)}")
    return names[configuration]


def _body_kinematics(mbs, hub: HubHandles, cfg):
    exu, _ = _exu()
    o = exu.OutputVariableType
    pos = np.asarray(mbs.GetNodeOutput(hub.node, o.Position, cfg))
    vel = np.asarray(mbs.GetNodeOutput(hub.node, o.Velocity, cfg))
    rot = np.asarray(mbs.GetNodeOutput(hub.node, o.RotationMatrix, cfg)).reshape(3, 3)
    omega = np.asarray(mbs.GetNodeOutput(hub.node, o.AngularVelocity, cfg))
    return pos, vel, rot, omega


def _node_coordinates(mbs, link: CableLinkHandles, index: int, cfg):
    exu, _ = _exu()
    o = exu.OutputVariableType
    q = np.asarray(mbs.GetNodeOutput(link.nodes[index], o.Coordinates, cfg)) + link.reference[index]
    qt = np.asarray(mbs.GetNodeOutput(link.nodes[index], o.Coordinates_t, cfg))
    return q, qt


def _ep_frame(q, v, i):
    """Position, velocity, rotation matrix (9 floats, row-major) and global angular velocity
    (3 floats) of the Euler-parameter node whose coordinates start at ``i`` in the total
    coordinate lists ``q`` and ``v`` (plain floats: a few µs per body)."""
    p0, p1, p2, p3 = q[i + 3], q[i + 4], q[i + 5], q[i + 6]
    d0, d1, d2, d3 = v[i + 3], v[i + 4], v[i + 5], v[i + 6]
    rot = (p0 * p0 + p1 * p1 - p2 * p2 - p3 * p3, 2 * (p1 * p2 - p0 * p3), 2 * (p1 * p3 + p0 * p2),
           2 * (p1 * p2 + p0 * p3), p0 * p0 - p1 * p1 + p2 * p2 - p3 * p3, 2 * (p2 * p3 - p0 * p1),
           2 * (p1 * p3 - p0 * p2), 2 * (p2 * p3 + p0 * p1), p0 * p0 - p1 * p1 - p2 * p2 + p3 * p3)
    omega = (2.0 * (-p1 * d0 + p0 * d1 - p3 * d2 + p2 * d3),
             2.0 * (-p2 * d0 + p3 * d1 + p0 * d2 - p1 * d3),
             2.0 * (-p3 * d0 - p2 * d1 + p1 * d2 + p0 * d3))
    return (q[i], q[i + 1], q[i + 2]), (v[i], v[i + 1], v[i + 2]), rot, omega


_GROUND = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
           (0.0, 0.0, 0.0))


def _joint_angle_rate(parent, r_zero, child) -> tuple[float, float]:
    """Angle about z of (A_parent·R0)ᵀ·A_child and the rate (ω_child − ω_parent)·z_child.

    ``r_zero`` is (first column, second column) of R0 as 3-tuples."""
    a, w = parent[2], parent[3]
    c, wc = child[2], child[3]
    # m = A_parentᵀ · (first column of A_child)
    m0 = a[0] * c[0] + a[3] * c[3] + a[6] * c[6]
    m1 = a[1] * c[0] + a[4] * c[3] + a[7] * c[6]
    m2 = a[2] * c[0] + a[5] * c[3] + a[8] * c[6]
    r0, r1 = r_zero
    angle = math.atan2(r1[0] * m0 + r1[1] * m1 + r1[2] * m2, r0[0] * m0 + r0[1] * m1 + r0[2] * m2)
    rate = (wc[0] - w[0]) * c[2] + (wc[1] - w[1]) * c[5] + (wc[2] - w[2]) * c[8]
    return angle, rate


def _link_tip_values(length: float, hub, q, v, i) -> tuple:
    """Elastic tip state of a cable whose tip node's coordinates (r, r′) start at ``i``, as
    13 floats (u_y, u_z, s_y/s_x, s_z/s_x, their rates,
    φz, φy, their rates, u_x)."""
    ph, vh, a, w = hub
    d0, d1, d2 = q[i] - ph[0], q[i + 1] - ph[1], q[i + 2] - ph[2]
    rs0, rs1, rs2 = q[i + 3], q[i + 4], q[i + 5]
    w0, w1, w2 = w
    # ṙ − v_h − ω × d and ṙ′ − ω × r′ in the base frame
    e0 = v[i] - vh[0] - (w1 * d2 - w2 * d1)
    e1 = v[i + 1] - vh[1] - (w2 * d0 - w0 * d2)
    e2 = v[i + 2] - vh[2] - (w0 * d1 - w1 * d0)
    f0 = v[i + 3] - (w1 * rs2 - w2 * rs1)
    f1 = v[i + 4] - (w2 * rs0 - w0 * rs2)
    f2 = v[i + 5] - (w0 * rs1 - w1 * rs0)
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = a
    s0 = a0 * rs0 + a3 * rs1 + a6 * rs2
    s1 = a1 * rs0 + a4 * rs1 + a7 * rs2
    s2 = a2 * rs0 + a5 * rs1 + a8 * rs2
    st0 = a0 * f0 + a3 * f1 + a6 * f2
    st1 = a1 * f0 + a4 * f1 + a7 * f2
    st2 = a2 * f0 + a5 * f1 + a8 * f2
    sx2 = s0 * s0
    hxy2 = sx2 + s1 * s1
    hxy = math.sqrt(hxy2)
    hxy_t = (s0 * st0 + s1 * st1) / hxy
    return (a1 * d0 + a4 * d1 + a7 * d2, a2 * d0 + a5 * d1 + a8 * d2,
            s1 / s0, s2 / s0,
            a1 * e0 + a4 * e1 + a7 * e2, a2 * e0 + a5 * e1 + a8 * e2,
            (st1 * s0 - s1 * st0) / sx2, (st2 * s0 - s2 * st0) / sx2,
            math.atan2(s1, s0), -math.atan2(s2, hxy),
            (s0 * st1 - s1 * st0) / hxy2, -(hxy * st2 - s2 * hxy_t) / (hxy2 + s2 * s2),
            a0 * d0 + a3 * d1 + a6 * d2 - length)


_LINK_SIZE = 13


def _link_tip_state(flat: np.ndarray, o: int) -> LinkTipState:
    """The :class:`LinkTipState` whose 13 values start at ``flat[o]`` (views of ``flat``)."""
    return LinkTipState(flat[o:o + 2], flat[o + 4:o + 6], float(flat[o + 12]), flat[o + 2:o + 4],
                        flat[o + 6:o + 8], flat[o + 8:o + 10], flat[o + 10:o + 12])


def _tool_kinematics(tool, q, v, frames):
    """Tool point position and velocity (3-tuples) from the layout's tool entry."""
    if tool[0] == "node":
        i = tool[1]
        return (q[i], q[i + 1], q[i + 2]), (v[i], v[i + 1], v[i + 2])
    pos, vel, a, w = frames[tool[1]]
    o0, o1, o2 = tool[2]
    if not (o0 or o1 or o2):
        return pos, vel
    d0 = a[0] * o0 + a[1] * o1 + a[2] * o2
    d1 = a[3] * o0 + a[4] * o1 + a[5] * o2
    d2 = a[6] * o0 + a[7] * o1 + a[8] * o2
    return ((pos[0] + d0, pos[1] + d1, pos[2] + d2),
            (vel[0] + w[1] * d2 - w[2] * d1, vel[1] + w[2] * d0 - w[0] * d2,
             vel[2] + w[0] * d1 - w[1] * d0))


def read_arm_state(model: Arm3DModel, configuration: str = "current",
                   time: float | None = None) -> ArmState:
    """Measured state of the chain (the arm).

    Reads the system's ODE2 coordinate vector and its rates once (two calls into Exudyn, a
    third for the time when ``time`` is not given) and
    evaluates the kinematics in plain Python floats with the coordinate indices the builder
    stored (fast enough for every time step: the 3R arm in a few tens of µs); tests check
    it against Exudyn's node and joint outputs. The state's arrays are read-only views of
    one array.

    Parameters
    ----------
    model : Arm3DModel
    configuration : {"current", "initial", "start_of_step"}
        Which Exudyn configuration to read. Inside a PreStep function "current" is the state
        at the start of the coming step.
    time : float, optional
        The time stamp of the returned state [s] (default: Exudyn's time of that
        configuration, 0 for "initial"); a PreStep hook passes the step's start time.

    Returns
    -------
    ArmState
    """
    mbs, lay = model.mbs, model._layout
    cfg = _config(configuration)
    sd = mbs.systemData
    q = (sd.GetODE2Coordinates(cfg) + lay["reference"]).tolist()
    v = sd.GetODE2Coordinates_t(cfg).tolist()
    frames = [_ep_frame(q, v, i) for i in lay["hubs"]]
    frames.append(_GROUND)  # parent index −1: the base frame
    joints = [_joint_angle_rate(frames[p], r_zero, frames[c]) for p, c, r_zero in lay["joints"]]
    tip, tip_v = _tool_kinematics(lay["tool"], q, v, frames)
    # every value in one array (one allocation); the state's arrays are views of it
    values = [a for a, _ in joints] + [r for _, r in joints]
    values += tip
    values += tip_v
    for length, hub, i in lay["link_tips"]:
        values += _link_tip_values(length, frames[hub], q, v, i)
    flat = np.array(values)
    flat.flags.writeable = False  # the views may be shared (e.g. with a controller's state)
    n = len(joints)
    o = 2 * n + 6
    if time is None:
        time = 0.0 if configuration == "initial" else sd.GetTime(cfg)
    return ArmState(float(time), flat[:n], flat[n:2 * n], flat[2 * n:2 * n + 3],
                    flat[2 * n + 3:o],
                    tuple(_link_tip_state(flat, o + _LINK_SIZE * k)
                          for k in range(len(lay["link_tips"]))))


# --------------------------------------------------------------------------------------------
# energy and momentum (independent numpy evaluation except the cable strain energy)
# --------------------------------------------------------------------------------------------
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)


def _hermite(xi: np.ndarray, le: float):
    s = np.stack([1 - 3 * xi**2 + 2 * xi**3, le * xi * (xi - 1) ** 2,
                  xi**2 * (3 - 2 * xi), le * xi**2 * (xi - 1)])
    return s


def _cable_element_fields(q0, q1, qt0, qt1, le):
    xi = 0.5 * (_GAUSS_X + 1.0)
    s = _hermite(xi, le)  # (4, ng)
    r = np.outer(s[0], q0[:3]) + np.outer(s[1], q0[3:]) + np.outer(s[2], q1[:3]) + np.outer(
        s[3], q1[3:])
    v = np.outer(s[0], qt0[:3]) + np.outer(s[1], qt0[3:]) + np.outer(s[2], qt1[:3]) + np.outer(
        s[3], qt1[3:])
    w = 0.5 * le * _GAUSS_W
    return r, v, w


def _rigid_momentum_energy(mbs, hub: HubHandles, cfg, g):
    """Angular momentum about the origin, kinetic energy and gravity potential −m g·r_c of
    one rigid body (``g`` the gravity vector [m/s²])."""
    if hub.mass == 0.0 and not np.any(hub.inertia):
        return np.zeros(3), 0.0, 0.0
    pos, vel, rot, omega = _body_kinematics(mbs, hub, cfg)
    w_loc = rot.T @ omega
    c_glob = rot @ hub.center_of_mass
    r_com = pos + c_glob
    v_com = vel + np.cross(omega, c_glob)
    cc = hub.center_of_mass
    j_com = hub.inertia - hub.mass * (cc @ cc * np.eye(3) - np.outer(cc, cc))
    h = hub.mass * np.cross(r_com, v_com) + rot @ (j_com @ w_loc)
    ke = 0.5 * hub.mass * v_com @ v_com + 0.5 * w_loc @ j_com @ w_loc
    return h, ke, -hub.mass * float(g @ r_com)


def _point_masses(model: Arm3DModel):
    """(mass, link handles) of every point mass on a cable's tip node."""
    h, arm = model.handles, model.arm
    cables = {lk.hub: lk for lk in h.links}
    return [(arm.links[i].point_mass, cables[i]) for i, pm in enumerate(h.point_masses)
            if pm is not None]


def arm_angular_momentum(model: Arm3DModel, configuration: str = "current") -> np.ndarray:
    """Angular momentum of the whole chain about the base origin, base frame [kg m²/s].

    Evaluated in numpy from the node states (rigid bodies with their COM and inertia; cables
    by 5-point Gauss quadrature of ∫ρA r × ṙ ds, exact for the cubic ANCF interpolation;
    point masses). Without joint-1 torque and gravity (and for the 3R arm, whose joint 1 is
    vertical) its z component is conserved.
    """
    cfg = _config(configuration)
    mbs, h = model.mbs, model.handles
    total = np.zeros(3)
    for hub in h.bodies:
        total += _rigid_momentum_energy(mbs, hub, cfg, np.zeros(3))[0]
    for link in h.links:
        le = link.beam.length / len(link.elements)
        for i in range(len(link.elements)):
            q0, qt0 = _node_coordinates(mbs, link, i, cfg)
            q1, qt1 = _node_coordinates(mbs, link, i + 1, cfg)
            r, v, w = _cable_element_fields(q0, q1, qt0, qt1, le)
            total += link.beam.rhoA * (w[:, None] * np.cross(r, v)).sum(axis=0)
    for mass, link in _point_masses(model):
        q, qt = _node_coordinates(mbs, link, -1, cfg)
        total += mass * np.cross(q[:3], qt[:3])
    return total


def spring_energy(model: Arm3DModel, state: ArmState | None = None,
                  configuration: str = "current") -> float:
    """Potential energy of the joints' torsion springs, Σ ½ k (θ − rest)² [J], at ``state``
    (default: the model's state in ``configuration``)."""
    joints = model.spec.joints
    if not any(jt.stiffness for jt in joints):
        return 0.0
    q = (state if state is not None else read_arm_state(model, configuration)).joint_angles
    return float(sum(0.5 * jt.stiffness * (qj - jt.rest) ** 2 for jt, qj in zip(joints, q)))


def arm_energy(model: Arm3DModel, configuration: str = "current") -> ArmEnergy:
    """Kinetic, strain, gravitational and joint-spring energy of the chain [J].

    Kinetic and gravitational energy are evaluated in numpy from the node states (cables by
    Gauss quadrature, exact for the cubic interpolation); the strain energy is Exudyn's own
    (``PotentialEnergy`` of each ANCF cable element, bending + axial); the spring energy is
    ½ k (θ − rest)² of the measured joint angles.
    """
    exu, _ = _exu()
    cfg = _config(configuration)
    mbs, h, arm = model.mbs, model.handles, model.arm
    g = arm.gravity_vector
    ke = pe_g = strain = 0.0
    for hub in h.bodies:
        _, k, v = _rigid_momentum_energy(mbs, hub, cfg, g)
        ke += k
        pe_g += v
    for link in h.links:
        le = link.beam.length / len(link.elements)
        for i, el in enumerate(link.elements):
            q0, qt0 = _node_coordinates(mbs, link, i, cfg)
            q1, qt1 = _node_coordinates(mbs, link, i + 1, cfg)
            r, v, w = _cable_element_fields(q0, q1, qt0, qt1, le)
            ke += 0.5 * link.beam.rhoA * float(w @ np.einsum("ij,ij->i", v, v))
            pe_g -= link.beam.rhoA * float(w @ (r @ g))
            strain += float(mbs.GetObjectOutputBody(el, exu.OutputVariableType.PotentialEnergy,
                                                    localPosition=[0.0, 0.0, 0.0],
                                                    configuration=cfg))
    for mass, link in _point_masses(model):
        q, qt = _node_coordinates(mbs, link, -1, cfg)
        ke += 0.5 * mass * float(qt[:3] @ qt[:3])
        pe_g -= mass * float(g @ q[:3])
    spring = spring_energy(model, configuration=configuration)
    return ArmEnergy(kinetic=ke, strain=strain, gravity=pe_g, spring=spring)
