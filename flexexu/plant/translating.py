"""Exudyn plant of the translating flexible link: an ANCF beam sliding through a prismatic hub.

The whole beam (length l_total) is one straight line of ``ObjectANCFCable2D`` elements. The hub
exit is an ``ObjectJointSliding2D`` with ``constrainRotation=True`` between a ground frame at
the origin and the cable: the material point currently at the hub has zero transverse
displacement and zero slope (the clamp of Ghosal 2010, Lecture 1, 'Translating flexible link'),
while the material slides freely through it (the joint's sliding coordinate is an algebraic
unknown, Gerstmayr 2024). The beam's inner end is the drive: its axial coordinate follows the
prescribed l(t) through a ``CoordinateConstraint`` with an offset user function, its transverse
position and slope are held (the part inside the hub does not vibrate). A point-mass tip
(Jp = 0) is an ``ObjectMassPoint2D`` pinned to the last node. A tip with rotary inertia is an
``ObjectGenericODE2`` on the last node's own coordinates (x, y, x', y') with the constant mass
matrix diag(Mp, Mp, Jp, Jp): its kinetic energy ½Jp|ṙ'|² is the body's ½Jp θ̇² to first order in
the axial strain (|r'| = 1 + ε, ε ~ 1e-6 here). A ``RigidBody2D`` clamped to the sliding cable by
a joint diverged in every moving run measured here (Exudyn 1.13.6); the slope-coordinate inertia
adds no constraint.

The mesh is refined where the hub passes. A point clamp inside a Hermite element restricts the
element's cubic on both sides of the clamp: measured here, with the hub inside an element the
U = 0 frequency is 0.4–1.1 % high, first order in the element length (it halves when the element
halves), and exact to mesh accuracy when the hub sits on a node. During a motion the hub crosses
every element of the material that slides through it, so those elements (material coordinates
[l_total − l_max, l_total − l_min]) are ``refinement`` times shorter than the rest, with nodes at
both ends of that zone (the hub starts and ends on a node).

What was measured here with Exudyn 1.13.6: the initial deflection must satisfy the free-end
conditions (a clamped–mass mode shape, written inextensibly: slope (√(1 − w'²), w')); a shape
with a tip shear force gives tip accelerations of 1e7 m/s² and the first Newton step diverges.

The work of the prismatic joint on the beam has two parts (derived and measured here): the drive
force λ on the inner end (power λU) and the clamp moment μ of the sliding joint. The material at
the hub turns at U·κ_hub as it slides through the clamp (κ_hub the curvature there), so the
moment does work at the rate μ κ_hub U; with Exudyn's sign of the multipliers the work on the
beam is W = −∫ (λ + μ κ_hub) U dt. Along an extension the drive force alone does almost no net
work on the vibration: the vibration energy leaves (or enters) through the clamp moment.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np

from flexexu._checks import require_int_at_least, require_positive, require_steps
from flexexu.errors import InputError, SolverError
from flexexu.plant.settings import quiet_exudyn, quiet_settings
from flexexu.plant.solution import solution_writer
from flexexu.progress import start as start_progress
from flexexu.reference.fem import element_matrices, hermite_shape_functions
from flexexu.reference.translating import LengthProfile, TranslatingLink, TranslatingModes
from flexexu.results import TimeResponse

__all__ = ["TranslatingHandles", "build_translating", "simulate_translating_plant"]

_GAUSS_AXIAL = np.polynomial.legendre.leggauss(5)    # Exudyn's cable rules (see planar_model)
_GAUSS_BENDING = np.polynomial.legendre.leggauss(3)


@dataclass(frozen=True)
class TranslatingHandles:
    """Exudyn items of the translating link.

    Attributes
    ----------
    nodes : tuple of int
        Cable nodes from the inner (driven) end to the tip.
    slider : int
        The hub's ObjectJointSliding2D.
    drive : int
        The CoordinateConstraint on the inner end's axial coordinate.
    tip_node : int or None
        Node of the tip body (None without one): a NodePoint2D for a point-mass tip, the
        cable's last node for a tip with rotary inertia.
    element_lengths : tuple of float
        Element lengths from the inner end to the tip [m] (shorter in the sliding zone).
    x_inner : float
        Reference x of the inner end [m] (the hub is at x = 0).
    """

    nodes: tuple
    slider: int
    drive: int
    tip_node: int | None
    element_lengths: tuple
    x_inner: float

    @property
    def node_arc(self) -> np.ndarray:
        """Material coordinate of every node from the inner end [m]."""
        return np.concatenate([[0.0], np.cumsum(self.element_lengths)])


def mesh_lengths(total_length: float, l_min: float, l_max: float, elements: int,
                 refinement: int) -> np.ndarray:
    """Element lengths [m] of the plant's cable, inner end first: elements of about
    total_length/elements, ``refinement`` times shorter in the sliding zone
    [total_length − l_max, total_length − l_min], with a node at each end of that zone."""
    le = total_length / elements
    cuts = [0.0, total_length - l_max, total_length - l_min, total_length]
    out = []
    for k, (a, b) in enumerate(itertools.pairwise(cuts)):
        size = le / refinement if k == 1 else le
        if b - a > 1e-12 * total_length:
            n = max(1, math.ceil((b - a) / size - 1e-9))
            out.extend([(b - a) / n] * n)
    return np.array(out)


def _initial_shape(link: TranslatingLink, l_start: float, tip_amplitudes, x, speed: float = 0.0):
    """w, w', the axial shift, and the transverse velocity v and its slope v' [m/s, 1/s] of the
    initial state at positions x (0 inside the hub): the deflection Σ ai φi(x)/φi(l) with the
    reference model's material velocity (q̇0 = −U G q0, see
    :meth:`~flexexu.reference.translating.TranslatingModes.material_velocity`)."""
    amp = np.atleast_1d(np.asarray(tip_amplitudes, dtype=float))
    w, w1 = np.zeros_like(x), np.zeros_like(x)
    v, v1 = np.zeros_like(x), np.zeros_like(x)
    if amp.size == 0 or not np.any(amp):
        return w, w1, np.zeros_like(x), v, v1
    modes = TranslatingModes(link, l_start, l_start, max(amp.size, 1), grid=4)
    q0, qd0 = modes.initial_state(l_start, amp, speed)
    out = x > 0
    w[out] = modes.shapes(l_start, x[out]) @ q0
    w1[out] = modes.shapes(l_start, x[out], 1) @ q0
    if speed != 0.0:
        # the material sliding through the clamp turns at U κ_hub: with this the initial
        # velocity satisfies the hub's rotation constraint (without it the energy change of a
        # constant-speed run moves by only 3e-5 J, measured here)
        v[out], v1[out] = modes.material_velocity(l_start, q0, qd0, speed, x[out])
    # inextensible: the axial position of material at arc length s beyond the hub falls
    # behind s by ∫ (1 − √(1 − w'²)) ds (cumulative trapezoid on a fine grid)
    fine = np.linspace(0.0, l_start, 4001)
    slope = modes.shapes(l_start, fine, 1) @ q0
    lag = np.concatenate([[0.0], np.cumsum(np.diff(fine) * 0.5 * (
        (1 - np.sqrt(1 - slope[1:] ** 2)) + (1 - np.sqrt(1 - slope[:-1] ** 2))))])
    dx = np.where(out, -np.interp(np.clip(x, 0.0, l_start), fine, lag), 0.0)
    return w, w1, dx, v, v1


def build_translating(mbs, link: TranslatingLink, profile: LengthProfile, elements: int,
                      tip_amplitudes=(0.01,), refinement: int = 8) -> TranslatingHandles:
    """Add the translating link to ``mbs`` (hub exit at the origin, the beam along +x).

    Parameters
    ----------
    mbs : exudyn MainSystem
        System to add to (not assembled here).
    link : TranslatingLink
        The link (ρA, EI, EA, l_total, tip body).
    profile : LengthProfile
        Prescribed outside length l(t); the beam starts with l = ``profile.l_start``, moving
        axially at U(0).
    elements : int
        Elements of the base mesh over l_total (element length l_total/elements).
    tip_amplitudes : sequence of float
        Initial tip deflection [m] in each of the first clamped–mass modes; the material starts
        with the in-house model's transverse velocity (zero in the mass-weighted sense; at the
        hub its slope turns at U κ_hub, as the rotation clamp requires of sliding material).
    refinement : int
        The elements of the material that slides through the hub are this many times shorter.

    Returns
    -------
    TranslatingHandles
    """
    require_int_at_least("elements", elements, 2)
    lengths = mesh_lengths(link.total_length, profile.l_min, profile.l_max, elements,
                           require_int_at_least("refinement", refinement, 1))
    n = lengths.size
    x_in = profile.l_start - link.total_length
    u0 = float(profile.speed(0.0))
    arc = np.concatenate([[0.0], np.cumsum(lengths)])
    xr = x_in + arc
    w, w1, dx, v, v1 = _initial_shape(link, profile.l_start, tip_amplitudes, xr, u0)
    nodes = []
    for k in range(n + 1):
        c = math.sqrt(max(1.0 - w1[k] ** 2, 0.0))
        nodes.append(mbs.AddNode(eii.NodePoint2DSlope1(
            referenceCoordinates=[float(xr[k]), 0.0, 1.0, 0.0],
            initialCoordinates=[float(dx[k]), float(w[k]), c - 1.0, float(w1[k])],
            initialVelocities=[u0, float(v[k]), -float(w1[k] * v1[k]) / c, float(v1[k])])))
    cables = [mbs.AddObject(eii.ObjectANCFCable2D(
        nodeNumbers=[nodes[k], nodes[k + 1]], length=float(lengths[k]), massPerLength=link.rhoA,
        bendingStiffness=link.EI, axialStiffness=link.EA)) for k in range(n)]
    ground = mbs.AddObject(eii.ObjectGround())
    hub = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
    cable_markers = [mbs.AddMarker(eii.MarkerBodyCable2DCoordinates(bodyNumber=c)) for c in cables]
    s_hub = link.total_length - profile.l_start
    k_hub = min(int(np.searchsorted(arc, s_hub * (1 + 1e-12), side="right")) - 1, n - 1)
    data = mbs.AddNode(eii.NodeGenericData(initialCoordinates=[k_hub, s_hub],
                                           numberOfDataCoordinates=2))
    slider = mbs.AddObject(eii.ObjectJointSliding2D(
        markerNumbers=[hub, cable_markers[k_hub]], slidingMarkerNumbers=cable_markers,
        slidingMarkerOffsets=[float(a) for a in arc[:-1]], nodeNumber=data,
        constrainRotation=True))
    fixed = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=mbs.AddNode(eii.NodePointGround()),
                                                   coordinate=0))
    inner = [mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))
             for c in (0, 1, 3)]
    l0 = profile.l_start

    def offset(mbs_, t, item, lOffset):   # inner-end axial displacement = l(t) − l(0)
        return profile.state(t)[0] - l0

    drive = mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[fixed, inner[0]],
                                                   offsetUserFunction=offset))
    for m in inner[1:]:
        mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[fixed, m]))
    tip_node = _add_tip_body(mbs, link, nodes[-1], profile.l_start, float(dx[-1]), float(w[-1]),
                             math.atan2(float(w1[-1]), 1.0), u0, float(v[-1]))
    return TranslatingHandles(tuple(nodes), slider, drive, tip_node,
                              tuple(float(a) for a in lengths), x_in)


def _add_tip_body(mbs, link: TranslatingLink, node: int, x: float, dx: float, y: float,
                  angle: float, u0: float, v0: float = 0.0):
    tip = link.tip
    if tip.mass == 0.0 and tip.inertia == 0.0:
        return None
    if tip.inertia > 0.0:
        # the tip body (Mp, Jp) on the end node's own coordinates (x, y, x', y'): the kinetic
        # energy ½Mp|ṙ|² + ½Jp|ṙ'|² is the body's ½Mp|ṙ|² + ½Jp θ̇² to first order in the axial
        # strain (|r'| ≈ 1), and no constraint is added
        mbs.AddObject(eii.ObjectGenericODE2(
            nodeNumbers=[node], massMatrix=np.diag([tip.mass, tip.mass, tip.inertia, tip.inertia]),
            stiffnessMatrix=np.zeros((4, 4)), dampingMatrix=np.zeros((4, 4))))
        return node
    # a point mass: no rotary inertia, only the position is tied
    body_node = mbs.AddNode(eii.NodePoint2D(referenceCoordinates=[x, 0.0],
                                            initialCoordinates=[dx, y],
                                            initialVelocities=[u0, v0]))
    body = mbs.AddObject(eii.ObjectMassPoint2D(nodeNumber=body_node, mass=tip.mass))
    a = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=node))
    b = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body))
    mbs.AddObject(eii.RevoluteJoint2D(markerNumbers=[a, b]))
    return body_node


def _energies(link: TranslatingLink, h: TranslatingHandles, q_sys, v_sys, idx, tip_idx):
    """Kinetic and strain energy [J] of every recorded sample (Exudyn's Gauss rules)."""
    q, v = q_sys[:, idx], v_sys[:, idx]                 # (nt, nodes·4)
    kin = np.zeros(q.shape[0])
    strain = np.zeros(q.shape[0])
    r = q + _reference_coordinates(h)
    for e, le in enumerate(h.element_lengths):
        me = np.kron(element_matrices(le, link.rhoA, 1.0)[0], np.eye(2))   # (x, y) interleaved
        sa1 = hermite_shape_functions(0.5 * (_GAUSS_AXIAL[0] + 1), le, 1)
        sb1 = hermite_shape_functions(0.5 * (_GAUSS_BENDING[0] + 1), le, 1)
        sb2 = hermite_shape_functions(0.5 * (_GAUSS_BENDING[0] + 1), le, 2)
        sl = slice(4 * e, 4 * e + 8)
        ve = v[:, sl]
        kin += 0.5 * np.einsum("ti,ij,tj->t", ve, me, ve)
        ce = r[:, sl].reshape(-1, 4, 2)                  # (nt, 4 shape functions, xy)
        d1 = np.einsum("ga,tak->tgk", sb1, ce)
        d2 = np.einsum("ga,tak->tgk", sb2, ce)
        kappa = (d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]) / np.sum(d1 * d1, axis=-1)
        strain += 0.5 * link.EI * le * 0.5 * (kappa**2 @ _GAUSS_BENDING[1])
        a1 = np.einsum("ga,tak->tgk", sa1, ce)
        eps = np.sqrt(np.sum(a1 * a1, axis=-1)) - 1.0
        strain += 0.5 * link.EA * le * 0.5 * (eps**2 @ _GAUSS_AXIAL[1])
    if tip_idx is not None:
        vt = v_sys[:, tip_idx]
        kin += 0.5 * link.tip.mass * (vt[:, 0] ** 2 + vt[:, 1] ** 2)
        if vt.shape[1] > 2:   # the tip body on the end node's slope coordinates
            kin += 0.5 * link.tip.inertia * (vt[:, 2] ** 2 + vt[:, 3] ** 2)
    return kin, strain


def _reference_coordinates(h: TranslatingHandles) -> np.ndarray:
    """Reference nodal coordinates (x, y, x', y') of every node, flattened."""
    return np.array([[h.x_inner + a, 0.0, 1.0, 0.0] for a in h.node_arc]).ravel()


def _hub_fields(h: TranslatingHandles, q_sys, idx, s_hub):
    """Curvature [1/m] of the cable at the hub exit (material coordinate s_hub) per sample."""
    arc = h.node_arc
    n_el = len(h.element_lengths)
    r = q_sys[:, idx] + _reference_coordinates(h)
    out = np.empty(r.shape[0])
    for i, s in enumerate(s_hub):
        e = min(max(int(np.searchsorted(arc, s, side="right")) - 1, 0), n_el - 1)
        le = h.element_lengths[e]
        xi = np.array([(s - arc[e]) / le])
        ce = r[i, 4 * e:4 * e + 8].reshape(4, 2)
        d1 = (hermite_shape_functions(xi, le, 1) @ ce)[0]
        d2 = (hermite_shape_functions(xi, le, 2) @ ce)[0]
        out[i] = (d1[0] * d2[1] - d1[1] * d2[0]) / (d1 @ d1)
    return out


def _state_recorder(h: TranslatingHandles, record: dict):
    """``store(mbs, t)``: append t, the ODE2 coordinates and rates and the slider's sliding
    coordinate to ``record["t" | "q" | "v" | "s"]``; returns the AE coordinates."""
    def store(mbs_, t):
        record["t"].append(t)
        record["q"].append(np.array(mbs_.systemData.GetODE2Coordinates()))
        record["v"].append(np.array(mbs_.systemData.GetODE2Coordinates_t()))
        record["s"].append(float(mbs_.GetObjectOutput(h.slider,
                                                      exu.OutputVariableType.SlidingCoordinate)))
        return mbs_.systemData.GetAECoordinates()
    return store


def _settings(end_time: float, step: float, rho: float) -> exu.SimulationSettings:
    ss = quiet_settings()
    ti = ss.timeIntegration
    ti.endTime = end_time
    ti.numberOfSteps = max(1, math.ceil(end_time / step - 1e-9))
    ti.generalizedAlpha.spectralRadius = rho
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = 1e-8
    ti.newton.absoluteTolerance = 1e-8
    ti.adaptiveStep = True
    return ss


def simulate_translating_plant(link: TranslatingLink, profile: LengthProfile,
                               tip_amplitudes=(0.01,), elements: int = 24,
                               end_time: float | None = None, step: float = 5e-4,
                               spectral_radius: float = 0.9, refinement: int = 8) -> TimeResponse:
    """Simulate the translating link in Exudyn with the prescribed outside length l(t).

    Parameters
    ----------
    link : TranslatingLink
        The link.
    profile : LengthProfile
        Prescribed l(t) (imposed on the beam's inner end).
    tip_amplitudes : sequence of float
        Initial tip deflection [m] in each of the first clamped–mass modes.
    elements : int
        Elements of the base mesh over l_total (element length l_total/elements).
    end_time : float or None
        End of the run [s] (default: the profile's duration).
    step : float
        Time step [s] of the generalized-α integrator (one output sample per step).
    spectral_radius : float
        ρ∞ of generalized-α (damps the unresolved high modes; 1 = no numerical damping).
    refinement : int
        The elements of the material that slides through the hub are this many times shorter
        (see the module docstring; 1 = a uniform mesh).

    Returns
    -------
    TimeResponse
        Series ``length`` [m] (from the hub's sliding coordinate), ``speed`` [m/s] (prescribed),
        ``tip_deflection`` [m] (tip y), ``tip_position`` [m], ``root_curvature`` [1/m] (at the hub
        exit), ``kinetic_energy``, ``strain_energy`` (bending + axial), ``energy`` [J],
        ``drive_multiplier`` [N] and ``clamp_moment`` [N m] (Exudyn's raw multipliers of the
        drive and of the hub's rotation constraint) and ``drive_work`` [J] (the work of the
        prismatic joint on the beam, −∫(λ + μ κ_hub) U dt, trapezoidal in the output samples;
        see the module docstring).

    Raises
    ------
    SolverError
        Exudyn's solver failed.
    """
    end = profile.duration if end_time is None else require_positive("end_time", end_time)
    require_steps(end, step)
    if not 0.0 <= spectral_radius <= 1.0:
        raise InputError(f"spectral_radius = {spectral_radius!r} must lie in [0, 1]")
    link.check_length("l_start", profile.l_start)
    link.check_length("l_end", profile.l_end)
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    h = build_translating(mbs, link, profile, elements, tip_amplitudes, refinement)
    record = {"t": [], "q": [], "v": [], "s": [], "f": []}
    ae_rows = None
    store_state = _state_recorder(h, record)

    def store(mbs_, t):
        ae = store_state(mbs_, t)
        record["f"].append((ae[ae_rows[0]], ae[ae_rows[1]]))   # drive λ, clamp moment μ

    line = start_progress("translating link", 0.0, end)  # None unless progress is reported

    def post_step(mbs_, t):
        store(mbs_, t)
        if line is not None:
            line.update(t)
        return True

    mbs.SetPostStepUserFunction(post_step)
    mbs.Assemble()
    # multipliers: the drive's one and the sliding joint's rotation one (its 4th, after λ0, λ1, s)
    ae_rows = (mbs.systemData.GetObjectLTGAE(h.drive)[0],
               mbs.systemData.GetObjectLTGAE(h.slider)[3])
    store(mbs, 0.0)
    wall = time.perf_counter()
    with quiet_exudyn():
        try:
            ss = _settings(end, step, spectral_radius)
            writer = solution_writer(None, step * max(1, round(end / step / 1000)))  # ~1000 rows
            if writer is not None:
                writer.configure(ss)
            ok = mbs.SolveDynamic(ss)
        except (exu.ExudynError, RuntimeError) as exc:   # Exudyn's own solver errors
            raise SolverError(f"Exudyn failed on the translating link: {exc}") from None
        finally:
            if line is not None:
                line.close()
    if ok is False:
        raise SolverError("Exudyn failed on the translating link (solver did not converge)")
    if writer is not None:
        writer.finish(mbs)
    return _plant_response(mbs, link, profile, h, record, elements,
                           time.perf_counter() - wall, step, spectral_radius)


def _plant_response(mbs, link, profile, h, record, elements, wall, step, rho) -> TimeResponse:
    t = np.array(record["t"])
    # a rejected step repeats its start time: keep the last record of every time
    keep = np.concatenate([np.diff(t) > 0, [True]])
    t = t[keep]
    q, v = np.array(record["q"])[keep], np.array(record["v"])[keep]
    s_hub, mult = np.array(record["s"])[keep], np.array(record["f"])[keep]
    lam, mu = mult[:, 0], mult[:, 1]
    idx = np.concatenate([mbs.GetNodeODE2Index(n) + np.arange(4) for n in h.nodes])
    tip_idx = None
    if h.tip_node is not None:
        k0 = mbs.GetNodeODE2Index(h.tip_node)
        tip_idx = k0 + np.arange(4 if link.tip.inertia > 0 else 2)
    kin, strain = _energies(link, h, q, v, idx, tip_idx)
    U = profile.speed(t)
    curv = _hub_fields(h, q, idx, s_hub)
    power = -(lam + mu * curv) * U
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    last = idx[-4:]
    tip_pos = q[:, last[:2]] + np.array([h.x_inner + link.total_length, 0.0])
    series = {
        "length": (link.total_length - s_hub, "m", "outside length (from the sliding coordinate)"),
        "speed": (U, "m/s", "prescribed axial speed U(t)"),
        "tip_deflection": (tip_pos[:, 1], "m", "transverse tip deflection"),
        "tip_position": (tip_pos, "m", "tip position (hub exit at the origin)"),
        "root_curvature": (curv, "1/m", "curvature at the hub exit"),
        "kinetic_energy": (kin, "J", "kinetic energy (beam and tip body)"),
        "strain_energy": (strain, "J", "bending + axial strain energy"),
        "energy": (kin + strain, "J", "total mechanical energy"),
        "drive_multiplier": (lam, "N", "Exudyn's multiplier of the drive constraint (raw)"),
        "clamp_moment": (mu, "N m", "Exudyn's multiplier of the hub's rotation constraint (raw)"),
        "drive_work": (work, "J", "work of the prismatic joint on the beam since t = 0"),
    }
    return TimeResponse(t, series, description=link, info={
        "solver": "Exudyn generalized-alpha, ANCFCable2D through ObjectJointSliding2D",
        "elements": len(h.element_lengths), "base_elements": int(elements), "step": step,
        "spectral_radius": rho,
        "wall_time": wall, "profile": profile})
