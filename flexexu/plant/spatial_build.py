"""Exudyn builder of serial chains (the 3R arm is one): :func:`build_arm3d` (from the chain's
description, read by :mod:`flexexu.plant.spatial_chain`) and actuation of a built model (joint
torques, implicit servos, locks, static equilibrium).

How a link is clamped (no Python in the time loop): an ``ObjectANCFCable`` node has a
position r and a slope r′ but no orientation. Its root is tied to the hub by a spherical
joint at the hub point, a massless ``NodePoint`` V tied linearly to the root node by
``ObjectConnectorCoordinateVector`` (V = r₀ + a·r₀′) and a second spherical joint tying V to
the hub point a·e_x. Together r₀′ equals the hub's x axis (unit length) exactly. The tip of
a flexible link that carries a joint (the 3R arm's link 2) or a tip body with rotary inertia
carries a tip-frame body (the chain's body fixed at that tip, massless by default) clamped
the same way plus one constraint against twist about the link axis (a cable has no torsion;
the link is torsionally rigid, as in the source's model with two bending directions only);
the next joint sits on that tip frame. Joint springs and dampers are
``ObjectConnectorCoordinateSpringDamper`` items on the relative joint rotation; a joint with
Coulomb friction gets an ``ObjectConnectorCoordinateSpringDamperExt`` (regularised law, as in
the planar plant).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flexexu._checks import (
    require_finite,
    require_int_at_least,
    require_nonnegative,
    require_positive,
)
from flexexu.beam import BeamProperties
from flexexu.errors import InputError, SolverError
from flexexu.plant.connectors import add_coordinate_spring
from flexexu.plant.settings import quiet_exudyn, quiet_settings
from flexexu.plant.spatial_description import (
    Arm3DHandles,
    Arm3DModel,
    ArmConfiguration,
    ArmSolverSettings,
    ArmState,
    CableLinkHandles,
    HubHandles,
    SpatialArm,
    default_configuration,
    per_joint,
    read_arm_spec,
    rigid_frames,
    rot_z,
)
from flexexu.plant.spatial_state import read_arm_state

__all__ = [
    "JointCommand",
    "build_arm3d",
    "build_arm_at_rest",
    "set_joint_locks",
    "set_joint_servos",
    "set_joint_torques",
    "solve_arm_static",
]

_EX = np.array([1.0, 0.0, 0.0])
_EZ = np.array([0.0, 0.0, 1.0])


def _exu():
    import exudyn as exu
    import exudyn.itemInterface as eii

    return exu, eii


def new_system():
    """A fresh (SystemContainer, MainSystem); keep the container alive while mbs is used."""
    exu, _ = _exu()
    sc = exu.SystemContainer()
    return sc, sc.AddSystem()


def euler_parameters(rotation: np.ndarray) -> np.ndarray:
    from exudyn.rigidBodyUtilities import RotationMatrix2EulerParameters

    return np.asarray(RotationMatrix2EulerParameters(rotation), dtype=float)


def _ep_t(omega_global: np.ndarray, ep: np.ndarray) -> np.ndarray:
    from exudyn.rigidBodyUtilities import AngularVelocity2EulerParameters_t

    return np.asarray(AngularVelocity2EulerParameters_t(omega_global, ep), dtype=float)


def add_rigid_body(mbs, position, rotation, velocity, omega, mass, inertia, com) -> HubHandles:
    _, eii = _exu()
    ep = euler_parameters(rotation)
    node = mbs.AddNode(
        eii.NodeRigidBodyEP(
            referenceCoordinates=list(position) + list(ep),
            initialVelocities=list(velocity) + list(_ep_t(omega, ep)),
        )
    )
    j = np.asarray(inertia, dtype=float)
    body = mbs.AddObject(
        eii.ObjectRigidBody(
            mass=float(mass),
            inertia=[j[0, 0], j[1, 1], j[2, 2], j[1, 2], j[0, 2], j[0, 1]],
            centerOfMass=list(com),
            nodeNumber=node,
        )
    )
    marker = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
    return HubHandles(node=node, body=body, marker=marker, mass=float(mass), inertia=j,
                      center_of_mass=np.asarray(com, dtype=float))


def add_cable(mbs, beam: BeamProperties, elements: int, root, rotation, v_root, omega,
              bending_damping: float = 0.0):
    """Straight cable from ``root`` along rotation[:, 0]; rigid initial velocity field;
    ``bending_damping`` [N m² s] on the curvature rate."""
    _, eii = _exu()
    e = rotation[:, 0]
    le = beam.length / elements
    nodes, ref = [], []
    for i in range(elements + 1):
        r = root + i * le * e
        v = v_root + np.cross(omega, r - root)
        rc = np.concatenate([r, e])
        ref.append(rc)
        nodes.append(
            mbs.AddNode(
                eii.NodePointSlope1(
                    referenceCoordinates=list(rc),
                    initialVelocities=list(v) + list(np.cross(omega, e)),
                )
            )
        )
    objs = [
        mbs.AddObject(
            eii.ObjectANCFCable(
                length=le,
                massPerLength=beam.rhoA,
                bendingStiffness=beam.EI,
                axialStiffness=beam.EA,
                bendingDamping=float(bending_damping),
                nodeNumbers=[nodes[i], nodes[i + 1]],
            )
        )
        for i in range(elements)
    ]
    return nodes, objs, np.array(ref)


def clamp_slope_node(mbs, body: HubHandles, body_point, node, node_position, lever: float,
                      direction_local, rotation, v_point, omega):
    """Exact clamp of cable node (position + unit slope) to a rigid body point and axis.

    Spherical joint body_point ↔ node; bare NodePoint V = r + a r′ (linear coordinate-vector
    constraint); spherical joint V ↔ body_point + a·direction. Returns (V node, objects).
    """
    _, eii = _exu()
    p_local = np.asarray(body_point, dtype=float)
    d_local = np.asarray(direction_local, dtype=float)
    pos = np.asarray(node_position, dtype=float)
    d_global = rotation @ d_local
    m_body = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body.body, localPosition=list(p_local)))
    m_node = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=node))
    sph0 = mbs.AddObject(eii.ObjectJointSpherical(markerNumbers=[m_body, m_node]))
    v_pos = np.asarray(pos) + lever * d_global
    # V starts moving rigidly with the body: v = v_point + ω × (V − point)
    v_vel = v_point + np.cross(omega, lever * d_global)
    v_node = mbs.AddNode(
        eii.NodePoint(referenceCoordinates=list(v_pos), initialVelocities=list(v_vel))
    )
    m_c_node = mbs.AddMarker(eii.MarkerNodeCoordinates(nodeNumber=node))
    m_c_v = mbs.AddMarker(eii.MarkerNodeCoordinates(nodeNumber=v_node))
    eye = np.eye(3)
    vec = mbs.AddObject(
        eii.ObjectConnectorCoordinateVector(
            markerNumbers=[m_c_node, m_c_v],
            scalingMarker0=np.hstack([eye, lever * eye]),
            scalingMarker1=eye,
        )
    )
    m_body_a = mbs.AddMarker(
        eii.MarkerBodyPosition(bodyNumber=body.body, localPosition=list(p_local + lever * d_local))
    )
    m_v = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=v_node))
    sph1 = mbs.AddObject(eii.ObjectJointSpherical(markerNumbers=[m_body_a, m_v]))
    return v_node, (sph0, vec, sph1)


def _revolute(mbs, parent_body, parent_point, parent_rotation, child_body):
    """GenericJoint with rotation about the joint frame's z free; joint frame on the parent
    at parent_point with rotation parent_rotation (= child frame at zero angle)."""
    exu, eii = _exu()
    m0 = mbs.AddMarker(
        eii.MarkerBodyRigid(
            bodyNumber=parent_body,
            localHT=exu.HT(rotation=np.asarray(parent_rotation), translation=list(parent_point)),
        )
    )
    m1 = mbs.AddMarker(
        eii.MarkerBodyRigid(
            bodyNumber=child_body, localHT=exu.HT(rotation=np.eye(3), translation=[0.0, 0.0, 0.0])
        )
    )
    return mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m0, m1],
                                                constrainedAxes=[1, 1, 1, 1, 1, 0]))


def _lock(mbs, parent, point, r_zero, angle, child_body):
    """GenericJoint constraining only the rotation about the joint axis at ``angle``."""
    exu, eii = _exu()
    m0 = mbs.AddMarker(eii.MarkerBodyRigid(
        bodyNumber=parent, localHT=exu.HT(rotation=r_zero @ rot_z(angle), translation=list(point))))
    m1 = mbs.AddMarker(eii.MarkerBodyRigid(
        bodyNumber=child_body, localHT=exu.HT(rotation=np.eye(3), translation=[0, 0, 0])))
    return mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m0, m1],
                                                constrainedAxes=[0, 0, 0, 0, 0, 1]))


def _origin_marker(mbs, body: int):
    exu, eii = _exu()
    return mbs.AddMarker(eii.MarkerBodyRigid(
        bodyNumber=body, localHT=exu.HT(rotation=np.eye(3), translation=[0.0, 0.0, 0.0])))


def _checked_locks(locked_joints, c: ArmConfiguration) -> tuple[bool, ...]:
    n = c.n_joints
    if isinstance(locked_joints, bool):
        locked = (locked_joints,) * n
    else:
        locked = tuple(locked_joints)
        if len(locked) != n or not all(isinstance(b, bool) for b in locked):
            raise InputError(f"locked_joints = {locked_joints!r} must be a bool or {n} bools")
    for j in range(n):
        if locked[j] and c.joint_rates[j] != 0.0:
            raise InputError(f"locked_joints[{j}] is True but joint_rates[{j}] = "
                             f"{c.joint_rates[j]!r}; a locked joint starts at rest")
    return locked


def _checked_configuration(arm: SpatialArm, configuration) -> ArmConfiguration:
    c = configuration if configuration is not None else default_configuration(arm)
    if not isinstance(c, ArmConfiguration):
        raise InputError(f"configuration = {c!r} must be an ArmConfiguration")
    if c.n_joints != arm.n_joints:
        raise InputError(f"configuration.joint_angles = {c.joint_angles!r} has {c.n_joints} "
                         f"entries; the chain has {arm.n_joints} joints")
    return c


def _element_counts(arm: SpatialArm, elements) -> tuple[int, ...]:
    """Elements per link (0 for rigid links) from one count or one per flexible link."""
    flexible = arm.flexible
    if isinstance(elements, Sequence):
        counts = tuple(elements)
        if len(counts) != len(flexible):
            raise InputError(f"elements = {elements!r} must be one int or {len(flexible)} ints "
                             "(one per flexible link)")
        counts = tuple(require_int_at_least(f"elements[{i}]", n, 1) for i, n in enumerate(counts))
    else:
        counts = (require_int_at_least("elements", elements, 1),) * len(flexible)
    per_link = [0] * arm.n_joints
    for i, n in zip(flexible, counts):
        per_link[i] = n
    return tuple(per_link)


@dataclass
class _Kinematics:
    """Initial rigid placement and velocities of the hubs and of the flexible links' tips."""

    rotations: list
    origins: list
    velocities: list
    omegas: list
    tips: list
    tip_velocities: list


def _initial_kinematics(arm: SpatialArm, c: ArmConfiguration) -> _Kinematics:
    rots, origins, _ = rigid_frames(arm, c.joint_angles)
    omegas, vels = [], []
    tips, tip_vels = [None] * arm.n_joints, [None] * arm.n_joints
    w, v, p = np.zeros(3), np.zeros(3), np.zeros(3)
    for j in range(arm.n_joints):
        v = v + np.cross(w, origins[j] - p)
        w = w + c.joint_rates[j] * rots[j][:, 2]
        p = origins[j]
        omegas.append(w)
        vels.append(v)
        if arm.links[j].flexible:  # the straight link's tip, moving rigidly with hub j
            tips[j] = origins[j] + arm.links[j].length * rots[j][:, 0]
            tip_vels[j] = v + np.cross(w, tips[j] - p)
    return _Kinematics(rots, origins, vels, omegas, tips, tip_vels)


def build_arm3d(
    description=None,
    configuration: ArmConfiguration | None = None,
    locked_joints: bool | Sequence[bool] = False,
    joint_servos: bool = False,
    elements: int | Sequence[int] = 4,
    clamp_lever: float = 0.1,
    motions=None,
    base=None,
) -> Arm3DModel:
    """Build and assemble the Exudyn model of a serial chain (default: the 3R arm).

    Parameters
    ----------
    description : ChainSpec or ThreeRArmParams, optional
        The chain: revolute joints, rigid or flexible links, hubs, tip bodies, joint springs
        and dampers, gravity (see :mod:`flexexu.plant.spatial_chain` for what is built).
        Default: the published 3R arm of Ghosal (2010), L3, gravity on.
    configuration : ArmConfiguration, optional
        Initial pose and joint rates, one per joint (default: the 3R arm's
        θ = (0, π/4, −π/2); other chains their ``nominal_joints`` or zero), at rest.
    locked_joints : bool or one bool per joint
        Lock joints at their initial angles (a GenericJoint constraining only the rotation
        about the joint axis, on top of the revolute joint; handles in
        :attr:`Arm3DHandles.locks`, switchable with ``activeConnector``). For static
        deflections and eigen-analysis at a fixed pose. Locked joints need zero joint rates.
    joint_servos : bool
        Add an implicit PD servo per joint: an ``ObjectConnectorCoordinateSpringDamper`` on
        the relative joint rotation (``MarkerBodiesRelativeRotationCoordinate``), giving
        τ_servo = k (θ_set − θ) − d θ̇ inside Newton's iterations (gains zero until
        :func:`set_joint_servos`). Use it for stiff derivative feedback: a torque computed in
        PreStep is explicit (zero-order hold) and derivative gains above ≈ 2·J_eff/h
        destabilise it; at joint 3, J_eff is the rotary inertia of link 2's last element.
    elements : int or one int per flexible link
        ANCF cable elements per flexible link, >= 1.
    clamp_lever : float
        Lever a [m] of the slope clamp (V = r₀ + a·r₀′), > 0. It does not change the physics
        (the clamp is exact); it only scales the clamp equations.
    motions : mapping of int to JointMotion, or one JointMotion-or-None per joint, optional
        Prescribed D-H joint angles θ(t) (:mod:`flexexu.motion`), rheonomic constraints
        (:mod:`flexexu.plant.prescribed`); the configuration must start on θ(0), θ̇(0).
    base : flexexu.base.SpatialFloatingBase, optional
        A free body carrying joint 1 instead of the ground (at rest; :attr:`Arm3DHandles.base`).

    Returns
    -------
    Arm3DModel
        Assembled system with all joint torques zero. Use :func:`set_joint_torques` or
        :func:`flexexu.plant.spatial.simulate_arm` (torque law in a PreStep function).

    Notes
    -----
    Joint springs and servos act on Exudyn's relative rotation about the joint axis, which
    is θ offset + joint coordinate wrapped into (−π, π]: keep that sum inside it.
    """
    arm = read_arm_spec(description)
    c = _checked_configuration(arm, configuration)
    counts = _element_counts(arm, elements)
    lever = require_positive("clamp_lever", clamp_lever)
    locked = _checked_locks(locked_joints, c)
    _, eii = _exu()
    sc, mbs = new_system()
    k = _initial_kinematics(arm, c)
    ground = mbs.AddObject(eii.ObjectGround())
    base_body, hubs, tip_frames = _add_bodies(mbs, arm, k, base, c)
    parents = [base_body] + [tip_frames[j - 1] if arm.links[j - 1].flexible else hubs[j - 1]
                        for j in range(1, arm.n_joints)]
    parent_bodies = [ground if pb is None else pb.body for pb in parents]
    zero_rotations = tuple(r @ rot_z(th) for (_, r), th in zip(arm.joint_frames, arm.theta_offsets))
    joints, locks = [], []
    for j, ((point, r_zero), parent) in enumerate(zip(arm.joint_frames, parent_bodies)):
        joints.append(_revolute(mbs, parent, point, r_zero, hubs[j].body))
        locks.append(_lock(mbs, parent, point, r_zero, arm.theta_offsets[j] + c.joint_angles[j],
                           hubs[j].body) if locked[j] else None)
    links, tip_clamps = _add_links(mbs, arm, k, hubs, tip_frames, counts, lever)
    servos = _add_servos(mbs, arm, parent_bodies, hubs, c) if joint_servos else \
        (None,) * arm.n_joints
    springs = _add_springs(mbs, arm, parent_bodies, hubs)
    point_masses = tuple(
        mbs.AddObject(eii.ObjectMassPoint(mass=lk.point_mass, nodeNumber=links[
            arm.flexible.index(i)].nodes[-1])) if lk.flexible and lk.point_mass > 0.0 else None
        for i, lk in enumerate(arm.links))
    bodies = (*hubs, *(t for t in tip_frames if t is not None), *([base_body] if base_body else []))
    gravity_loads = _add_gravity(mbs, arm, bodies, links, point_masses)
    torque_loads = _add_torque_loads(mbs, arm, hubs, parents)
    from flexexu.plant.prescribed import add_spatial_motions  # (lazy: cheap start-up)
    motions, prescribed = add_spatial_motions(mbs, motions, arm, parent_bodies, hubs, c, locked)
    mbs.Assemble()
    handles = Arm3DHandles(
        hubs=tuple(hubs), tip_frames=tuple(tip_frames), links=links, joints=tuple(joints),
        tip_clamps=tip_clamps, torque_loads=torque_loads, point_masses=point_masses,
        gravity_loads=gravity_loads, joint_zero_rotations=zero_rotations,
        parents=tuple(parents), locks=tuple(locks), servos=servos, springs=springs,
        motions=prescribed, base=base_body)
    n = arm.n_joints
    return Arm3DModel(system_container=sc, mbs=mbs, handles=handles, arm=arm, configuration=c,
                      elements=elements, torques=np.zeros(n),
                      servo_gains={"stiffness": np.zeros(n), "damping": np.zeros(n)},
                      _layout=_layout(mbs, arm, handles), motions=motions)


def _add_bodies(mbs, arm: SpatialArm, k: _Kinematics, base, c: ArmConfiguration):
    """(floating base or None, hubs, tip frames) of the chain."""
    hubs = [add_rigid_body(mbs, k.origins[j], k.rotations[j], k.velocities[j], k.omegas[j],
                            m, inertia, com) for j, (m, com, inertia) in enumerate(arm.hubs)]
    tip_frames = [None if lk.tip_frame is None else add_rigid_body(
        mbs, k.tips[i], k.rotations[i], k.tip_velocities[i], k.omegas[i], lk.tip_frame[0],
        lk.tip_frame[2], lk.tip_frame[1]) for i, lk in enumerate(arm.links)]
    return _floating_base(mbs, base, c), hubs, tip_frames


def _floating_base(mbs, base, c: ArmConfiguration):
    """The free base body (at rest at the base frame), or None."""
    if base is None:
        return None
    from flexexu.base import SpatialFloatingBase

    if not isinstance(base, SpatialFloatingBase):
        raise InputError(f"base = {base!r} must be a flexexu.base.SpatialFloatingBase or None")
    if c.joint_rates is not None and np.any(np.asarray(c.joint_rates, dtype=float) != 0.0):
        raise InputError("a floating base starts at rest with the chain: joint_rates must be 0")
    zero = np.zeros(3)
    return add_rigid_body(mbs, zero, np.eye(3), zero, zero, base.mass, base.inertia_matrix,
                          base.center_of_mass)


def _layout(mbs, arm: SpatialArm, h: Arm3DHandles) -> dict:
    """Where the state reader finds each body and node in the system's coordinate vectors."""
    exu, _ = _exu()
    bodies = h.bodies
    index = {id(b): i for i, b in enumerate(bodies)}
    last = arm.links[-1]
    if last.flexible and h.tip_frames[-1] is None:
        tool = ("node", mbs.GetNodeODE2Index(h.links[-1].nodes[-1]))
    else:
        body = h.tip_frames[-1] if last.flexible else h.hubs[-1]
        tool = ("body", index[id(body)], arm.tool.tolist())
    parents = [-1 if p is None else index[id(p)] for p in h.parents]
    tips = [mbs.GetNodeODE2Index(lk.nodes[-1]) for lk in h.links]
    zero = [np.asarray(r, dtype=float) for r in h.joint_zero_rotations]
    return {
        "reference": np.asarray(mbs.systemData.GetODE2Coordinates(exu.ConfigurationType.Reference)),
        "hubs": [mbs.GetNodeODE2Index(hb.node) for hb in bodies],
        "parents": parents,
        "tips": tips,
        "tool": tool,
        "zero_rotations": [r.tolist() for r in zero],
        # what read_arm_state and set_joint_torques use every step, as plain floats and ints:
        # (parent body or -1, child body, (R0 column 0, R0 column 1)) per joint
        "joints": [(p, j, (tuple(map(float, r[:, 0])), tuple(map(float, r[:, 1]))))
                   for j, (p, r) in enumerate(zip(parents, zero))],
        # (length, hub body, ODE2 index of the tip node) per flexible link
        "link_tips": [(float(lk.beam.length), lk.hub, i) for lk, i in zip(h.links, tips)],
        # per joint: (load number, direction as 3 floats) of each torque load it drives
        "torque_loads": [tuple((int(load), tuple(map(float, d))) for load, d in loads)
                         for loads in h.torque_loads],
    }


def _add_links(mbs, arm: SpatialArm, k: _Kinematics, hubs, tip_frames, counts, a: float):
    """Each flexible link clamped to its hub; its tip clamped to its tip frame (if any), with
    no twist of the tip frame relative to the hub."""
    _, eii = _exu()
    links, tip_clamps = [], []
    for i, lk in enumerate(arm.links):
        if not lk.flexible:
            tip_clamps.append(None)
            continue
        rot, p, v, w = k.rotations[i], k.origins[i], k.velocities[i], k.omegas[i]
        nodes, els, ref = add_cable(mbs, lk.beam, counts[i], p, rot, v, w, lk.bending_damping)
        vnode, clamp = clamp_slope_node(mbs, hubs[i], [0, 0, 0], nodes[0], p, a, _EX, rot, v, w)
        links.append(CableLinkHandles(tuple(nodes), tuple(els), ref, vnode, clamp, i, lk.beam))
        if tip_frames[i] is None:
            tip_clamps.append(None)
            continue
        vtip, tipclamp = clamp_slope_node(mbs, tip_frames[i], [0, 0, 0], nodes[-1], k.tips[i],
                                          a, _EX, rot, k.tip_velocities[i], w)
        # t_y(hub) · t_z(tip frame) = 0: no twist of the tip frame about the link axis
        twist = mbs.AddObject(eii.ObjectJointGeneric(
            markerNumbers=[_origin_marker(mbs, hubs[i].body),
                           _origin_marker(mbs, tip_frames[i].body)],
            constrainedAxes=[0, 0, 0, 1, 0, 0]))
        tip_clamps.append((vtip, (*tipclamp, twist)))
    return tuple(links), tuple(tip_clamps)


def _relative_rotation_connector(mbs, m_zero, parent, child, axis, stiffness, damping, offset,
                                 friction=0.0, friction_velocity=1e-2):
    _, eii = _exu()
    m_rel = mbs.AddMarker(eii.MarkerBodiesRelativeRotationCoordinate(
        bodyNumbers=[parent, child], axis0=list(axis)))
    return add_coordinate_spring(mbs, (m_zero, m_rel), stiffness, damping, offset,
                                 friction=friction, friction_velocity=friction_velocity)


def _ground_coordinate(mbs):
    _, eii = _exu()
    g_node = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    return mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=g_node, coordinate=0))


def _add_servos(mbs, arm: SpatialArm, parents, hubs, c: ArmConfiguration):
    m_zero = _ground_coordinate(mbs)
    return tuple(
        _relative_rotation_connector(mbs, m_zero, parent, child.body, r_zero[:, 2], 0.0, 0.0,
                                     arm.theta_offsets[j] + float(c.joint_angles[j]))
        for j, ((_, r_zero), parent, child) in enumerate(zip(arm.joint_frames, parents, hubs)))


def _add_springs(mbs, arm: SpatialArm, parents, hubs):
    """The joints' torsion springs, dampers and Coulomb friction: ½ k (θ − rest)², −d θ̇,
    −F_c sat(θ̇/ω_reg)."""
    joints = arm.spec.joints
    if not any(jt.stiffness or jt.damping or jt.friction_coulomb for jt in joints):
        return (None,) * arm.n_joints
    m_zero = _ground_coordinate(mbs)
    return tuple(
        _relative_rotation_connector(mbs, m_zero, parent, child.body, r_zero[:, 2],
                                     jt.stiffness, jt.damping, jt.theta + jt.rest,
                                     jt.friction_coulomb, jt.friction_velocity)
        if jt.stiffness or jt.damping or jt.friction_coulomb else None
        for jt, (_, r_zero), parent, child in zip(joints, arm.joint_frames, parents, hubs))


def _add_gravity(mbs, arm: SpatialArm, bodies, links, point_masses) -> tuple[int, ...]:
    _, eii = _exu()
    if not np.any(arm.gravity_vector):
        return ()
    g = [float(x) for x in arm.gravity_vector]
    items = [b.body for b in bodies if b.mass > 0.0] + [e for lk in links for e in lk.elements]
    items += [pm for pm in point_masses if pm is not None]
    loads = []
    for item in items:
        mm = mbs.AddMarker(eii.MarkerBodyMass(bodyNumber=item))
        loads.append(mbs.AddLoad(eii.LoadMassProportional(markerNumber=mm, loadVector=g)))
    return tuple(loads)


def _add_torque_loads(mbs, arm: SpatialArm, hubs, parents):
    """Per joint: +τ·e_z on the driven hub, −τ·(joint axis in the parent frame) on the parent."""
    _, eii = _exu()

    def load(hub: HubHandles):
        return mbs.AddLoad(eii.LoadTorqueVector(markerNumber=hub.marker,
                                                loadVector=[0.0, 0.0, 0.0], bodyFixed=True))

    out = []
    for j, ((_, r_zero), parent) in enumerate(zip(arm.joint_frames, parents)):
        loads = [(load(hubs[j]), _EZ.copy())]
        if parent is not None:
            loads.append((load(parent), -r_zero[:, 2]))
        out.append(tuple(loads))
    return tuple(out)


# --------------------------------------------------------------------------------------------
# actuation
# --------------------------------------------------------------------------------------------
def set_joint_torques(model: Arm3DModel, torques: Sequence[float]) -> None:
    """Set the joint torques (τ1, τ2, τ3 for the 3R arm; one per joint) [N m] acting from the
    next step on.

    τj acts on hub j about +z_j (the joint axis) and, as reaction, on its parent (the 3R
    arm: hub 1 for joint 2, link 2's tip frame for joint 3; ground for joint 1). The value is
    held until the next call (zero-order hold).
    """
    tau = np.array(torques, dtype=float).reshape(-1)
    values = tau.tolist()
    n = model.n_joints
    if len(values) != n or not all(map(math.isfinite, values)):
        raise InputError(f"torques = {torques!r} must be {n} finite numbers [N m]")
    set_load = model.mbs.SetLoadParameter
    for tj, loads in zip(values, model._layout["torque_loads"]):
        for load, (d0, d1, d2) in loads:
            set_load(load, "loadVector", [tj * d0, tj * d1, tj * d2])
    model.torques = tau


@dataclass(frozen=True)
class JointCommand:
    """What a torque law may return instead of a plain torque triple.

    Attributes
    ----------
    torque : sequence of float
        One per joint: explicit joint torques [N m], held over the step (zero-order hold).
    servo_angles : sequence of float or None
        Set points θ_set [rad] of the implicit servos (needs ``joint_servos=True``).
    servo_rates : sequence of float or None
        Desired joint rates [rad/s]: adds d·θ̇_set to the explicit torque, so the servo
        acts as k (θ_set − θ) + d (θ̇_set − θ̇).
    """

    torque: Sequence[float] = (0.0, 0.0, 0.0)
    servo_angles: Sequence[float] | None = None
    servo_rates: Sequence[float] | None = None


def set_joint_servos(
    model: Arm3DModel,
    angles: Sequence[float] | None = None,
    stiffness: Sequence[float] | None = None,
    damping: Sequence[float] | None = None,
) -> None:
    """Set the implicit joint servos' set points and/or gains.

    Parameters
    ----------
    model : Arm3DModel
        Built with ``joint_servos=True``.
    angles : floats, one per joint, optional
        Set points θ_set [rad] (D-H joint coordinates).
    stiffness : floats, one per joint, optional
        k [N m/rad], >= 0.
    damping : floats, one per joint, optional
        d [N m s/rad], >= 0.
    """
    servos = model.handles.servos
    if any(sv is None for sv in servos):
        raise InputError("set_joint_servos needs a model built with joint_servos=True")
    mbs = model.mbs
    gains_changed = False
    for name, values, check in (("stiffness", stiffness, require_nonnegative),
                                ("damping", damping, require_nonnegative),
                                ("offset", angles, require_finite)):
        if values is None:
            continue
        vals = per_joint(name if name != "offset" else "angles", values, check,
                         model.n_joints)
        if name == "offset":  # Exudyn's relative rotation includes the D-H θ offset
            vals = tuple(th + v for th, v in zip(model.arm.theta_offsets, vals))
        for sv, v in zip(servos, vals):
            mbs.SetObjectParameter(sv, name, v)
        if name != "offset":
            model.servo_gains[name] = np.array(vals)
            gains_changed = True
    if gains_changed:
        mbs.solverSignalJacobianUpdate = True


def set_joint_locks(model: Arm3DModel, active: bool | Sequence[bool]) -> None:
    """Switch the locks of joints built with ``locked_joints`` on or off.

    Parameters
    ----------
    model : Arm3DModel
    active : bool or one bool per joint
        New state per joint; joints built without a lock must get False.
    """
    n = model.n_joints
    flags = (active,) * n if isinstance(active, bool) else tuple(active)
    if len(flags) != n or not all(isinstance(b, bool) for b in flags):
        raise InputError(f"active = {active!r} must be a bool or {n} bools")
    for j, (lock, flag) in enumerate(zip(model.handles.locks, flags)):
        if lock is None:
            if flag:
                raise InputError(f"active[{j}] = True but joint {j + 1} was built without a lock")
            continue
        model.mbs.SetObjectParameter(lock, "activeConnector", flag)


def solve_arm_static(
    model: Arm3DModel, solver: ArmSolverSettings | None = None, keep_as_initial: bool = True,
    relative_tolerance: float = 1.0e-10, absolute_tolerance: float = 1.0e-12,
    quiet: bool = False,
) -> ArmState:
    """Static equilibrium under gravity and the current joint torques.

    A joint without a spring has no static stiffness (joint 1 of the 3R arm not even from
    gravity), so every joint must be locked (build with ``locked_joints=True``) or sprung
    (``stiffness`` > 0 in its D-H row). With ``keep_as_initial`` the equilibrium becomes the initial
    state of the next :func:`flexexu.plant.spatial.simulate_arm` (at rest); unlock with
    :func:`set_joint_locks` before driving the joints.

    Parameters
    ----------
    model : Arm3DModel
    solver : ArmSolverSettings, optional
        Unused by the static solve except for its defaults (kept for symmetry).
    keep_as_initial : bool
    relative_tolerance, absolute_tolerance : float
        Newton tolerances of the static solve (relative; absolute [N]). Round-off keeps the
        residual near 1e-8 N away from θ1 = 0: use e.g. 1e-8 and 1e-6 there.
    quiet : bool
        Silence Exudyn's console output during the solve.

    Returns
    -------
    ArmState
        The static state (elastic deflections under gravity, e.g. the q_fd of
        Ghosal (2010), L3).

    Raises
    ------
    InputError
        If a joint is neither locked nor sprung.
    SolverError
        If the static solver fails.
    """
    exu, _ = _exu()
    for j, (lock, jt) in enumerate(zip(model.handles.locks, model.spec.joints)):
        if lock is None and not jt.stiffness > 0.0:
            raise InputError(f"solve_arm_static needs all joints locked or sprung "
                             f"(build_arm3d(..., locked_joints=True)): joint {j + 1} has no "
                             "static stiffness otherwise")
    s = quiet_settings()
    s.solution.sensors.active = True  # the Exudyn default; records nothing
    s.staticSolver.newton.relativeTolerance = require_positive("relative_tolerance",
                                                               relative_tolerance)
    s.staticSolver.newton.absoluteTolerance = require_positive("absolute_tolerance",
                                                               absolute_tolerance)
    s.staticSolver.verboseMode = 0
    mbs = model.mbs
    try:
        if quiet:
            with quiet_exudyn():
                ok = mbs.SolveStatic(s)
        else:
            ok = mbs.SolveStatic(s)
    except (RuntimeError, exu.ExudynError) as err:  # Exudyn raises its own error class
        raise SolverError(f"static solve of the arm failed: {err}") from err
    if ok is False:
        raise SolverError("static solve of the arm failed")
    state = read_arm_state(model, "current")
    if keep_as_initial:
        sd = mbs.systemData
        sd.SetODE2Coordinates(sd.GetODE2Coordinates(exu.ConfigurationType.Current),
                              exu.ConfigurationType.Initial)
        sd.SetODE2Coordinates_t(np.zeros(sd.ODE2Size()), exu.ConfigurationType.Initial)
    return state


def build_arm_at_rest(description, joint_angles, elements: int = 4, quiet: bool = True,
                      relative_tolerance: float = 1.0e-8,
                      absolute_tolerance: float = 1.0e-6) -> Arm3DModel:
    """The chain (arm) at rest in static equilibrium under gravity at ``joint_angles`` [rad].

    Built with all joints locked, solved statically, then unlocked: the first
    :func:`flexexu.plant.spatial.simulate_arm` starts from the sagged equilibrium at rest, so
    a law that compensates gravity starts without a transient. The default tolerances
    (1e-8 relative, 1e-6 N absolute) are those round-off reaches at any θ1.
    """
    q0 = tuple(float(v) for v in joint_angles)
    model = build_arm3d(description, ArmConfiguration(joint_angles=q0), locked_joints=True,
                        elements=elements)
    solve_arm_static(model, relative_tolerance=relative_tolerance,
                     absolute_tolerance=absolute_tolerance, quiet=quiet)
    set_joint_locks(model, False)
    return model
