"""The helix task of the 3R arm (Ghosal 2010, L3) and the arm's rigid inverse kinematics, in one place.

The source asks for "a right-circular helix of radius 25 cm, pitch 2.5 cm and 3π of rotation
about the helix axis, in 1.0 s along a smooth sine profile" and gives neither its placement
nor the joint axes. The joint axes are those of :class:`flexexu.plant.spatial.ArmConfiguration`
(joint 1 vertical, joints 2 and 3 horizontal and parallel, elbow arm, base frame z₀ up);
the placement chosen here is

* helix axis vertical (parallel to z₀ and to joint 1), through ``(1.2, 0, 0.12)`` m, i.e. at
  the height of joint 2 (the top of link 1);
* start phase −π/2: the tip starts at ``(1.2, −0.25, 0.12)`` m, turns counter-clockwise
  seen from above (a right-handed helix, advancing along +z₀) through 3π and ends at
  ``(1.2, +0.25, 0.1575)`` m (rise = pitch · 3π / 2π = 0.0375 m);
* elbow up (θ3 < 0) and the shoulder facing the helix (``|θ1|`` < π/2).

Along the whole path the horizontal reach from the joint-1 axis stays in [0.95, 1.45] m and
the distance from joint 2 in [0.95, 1.45] m, so θ3 stays in about [−123°, −85°]: far from
the elbow singularities (θ3 = 0, stretched, and ±π, folded: ``|sin θ3|`` >= 0.83) and from the
shoulder singularity (tip on the z₀ axis: horizontal reach >= 0.95 m);
:func:`singularity_margins` measures both along the path.

The helix parameter φ(t) (angle turned about the axis) follows the cycloidal rest-to-rest
profile of :class:`flexexu.control.trajectory.RestToRest` from 0 to 3π, so the tip velocity and
acceleration vanish at both ends; after the end time the desired point rests at the end
(``Ẋd = 0``). Tip path:

    X(φ) = c + R (cos(φ0 + φ) e1 + sin(φ0 + φ) e2) + (p / 2π) φ e3.

Rigid forward kinematics of the elbow arm (links straight, lengths l1, l2, l3 of Ghosal (2010), L3):

    X = (cos θ1 · ρ, sin θ1 · ρ, l1 + ζ),   ρ = l2 cos θ2 + l3 cos(θ2 + θ3),
    ζ = l2 sin θ2 + l3 sin(θ2 + θ3),

the same as :func:`flexexu.plant.spatial.rigid_frames` and the Lagrangian model's tool point (the
tests check both). The desired joint path is the closed-form inverse, its rates
``q̇ = J⁻¹ Ẋ`` and accelerations ``q̈ = J⁻¹ (Ẍ − J̇ q̇)`` with the analytic ``J̇ q̇``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from flexexu.errors import InputError
from flexexu._checks import require_finite, require_positive, require_steps
from flexexu.control.trajectory import RestToRest

__all__ = [
    "ArmGeometry",
    "HelixJointReference",
    "HelixTask",
    "SingularityMargins",
    "forward_kinematics",
    "inverse_kinematics",
    "joint_accelerations",
    "joint_rates",
    "rigid_jacobian",
    "singularity_margins",
]


def _vec3(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{name} = {value!r} must be three finite numbers")
    return arr


@dataclass(frozen=True)
class ArmGeometry:
    """Link lengths of the elbow arm (D-H of :class:`flexexu.plant.spatial.ArmConfiguration`).

    Parameters
    ----------
    l1 : float
        Height of joint 2 above joint 1 (rigid link 1) [m], > 0. 0.12.
    l2, l3 : float
        Lengths of the flexible links 2 and 3 [m], > 0. 1.0 each.
    """

    l1: float = 0.12
    l2: float = 1.0
    l3: float = 1.0

    def __post_init__(self) -> None:
        for name in ("l1", "l2", "l3"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))

    @classmethod
    def from_parameters(cls, parameters) -> ArmGeometry:
        """From a :class:`flexexu.reference.lagrange.ThreeRArmParams`."""
        return cls(parameters.link1_length, parameters.link_beam.length,
                   parameters.link3_beam.length)


def forward_kinematics(q, geometry: ArmGeometry | None = None) -> np.ndarray:
    """Tip position X [m] of the rigid arm at joint angles q = (θ1, θ2, θ3) [rad]."""
    g = geometry if geometry is not None else ArmGeometry()
    t1, t2, t3 = (float(v) for v in q)
    rho = g.l2 * math.cos(t2) + g.l3 * math.cos(t2 + t3)
    zeta = g.l2 * math.sin(t2) + g.l3 * math.sin(t2 + t3)
    return np.array([math.cos(t1) * rho, math.sin(t1) * rho, g.l1 + zeta])


def rigid_jacobian(q, geometry: ArmGeometry | None = None) -> np.ndarray:
    """∂X/∂q of the rigid arm (3, 3) [m/rad]."""
    g = geometry if geometry is not None else ArmGeometry()
    return _jacobians(np.array([[float(v) for v in q]]), g)[0]


def _terms(t1, t2, t3, g: ArmGeometry, m):
    """The trigonometric terms and Jacobian entries of the rigid arm at (θ1, θ2, θ3): floats
    with ``m = math``, arrays with ``m = numpy``. Returns (c1, s1, c2, s2, c23, s23, ρ, r2,
    r3, z2, z3): J = [[−s1 ρ, c1 r2, c1 r3], [c1 ρ, s1 r2, s1 r3], [0, z2, z3]]."""
    c1, s1 = m.cos(t1), m.sin(t1)
    s2, c2 = m.sin(t2), m.cos(t2)
    s23, c23 = m.sin(t2 + t3), m.cos(t2 + t3)
    rho = g.l2 * c2 + g.l3 * c23
    r2, r3 = -g.l2 * s2 - g.l3 * s23, -g.l3 * s23
    z2, z3 = g.l2 * c2 + g.l3 * c23, g.l3 * c23
    return c1, s1, c2, s2, c23, s23, rho, r2, r3, z2, z3


def _jdot_terms(terms, w1, w2, w3, g: ArmGeometry) -> tuple:
    """J̇ q̇ (3 values) from :func:`_terms` and the joint rates."""
    c1, s1, c2, s2, c23, s23, rho = terms[:7]
    w23 = w2 + w3
    rho_t = -g.l2 * s2 * w2 - g.l3 * s23 * w23
    rho_tt = -g.l2 * c2 * w2**2 - g.l3 * c23 * w23**2
    zeta_tt = -g.l2 * s2 * w2**2 - g.l3 * s23 * w23**2
    return (-c1 * w1**2 * rho - 2.0 * s1 * w1 * rho_t + c1 * rho_tt,
            -s1 * w1**2 * rho + 2.0 * c1 * w1 * rho_t + s1 * rho_tt,
            zeta_tt)


def _jacobians(q: np.ndarray, g: ArmGeometry) -> np.ndarray:
    """:func:`rigid_jacobian` at each row of q (n, 3): (n, 3, 3) [m/rad]."""
    c1, s1, _, _, _, _, rho, r2, r3, z2, z3 = _terms(*q.T, g, np)
    zero = np.zeros_like(rho)
    return np.stack([np.stack([-s1 * rho, c1 * r2, c1 * r3], axis=-1),
                     np.stack([c1 * rho, s1 * r2, s1 * r3], axis=-1),
                     np.stack([zero, z2, z3], axis=-1)], axis=-2)


def _jdot_qdot(q, qd, g: ArmGeometry) -> np.ndarray:
    """J̇ q̇: the tip acceleration of the rigid arm with q̈ = 0 [m/s²]."""
    t1, t2, t3 = (float(v) for v in q)
    return np.array(_jdot_terms(_terms(t1, t2, t3, g, math), *(float(v) for v in qd), g))


def inverse_kinematics(point, geometry: ArmGeometry | None = None, elbow: str = "up") -> np.ndarray:
    """Joint angles (θ1, θ2, θ3) [rad] that put the rigid arm's tip at ``point`` [m].

    Parameters
    ----------
    point : array_like
        Tip position (3,) in the base frame [m].
    geometry : ArmGeometry, optional
    elbow : {"up", "down"}
        Branch: "up" gives θ3 in (−π, 0] (elbow above the shoulder–tip line, as in the
        default pose of :class:`flexexu.plant.spatial.ArmConfiguration`), "down" θ3 in [0, π).
        The shoulder faces the point (θ1 = atan2(y, x)).

    Raises
    ------
    ValueError
        If the point is out of reach, on the z₀ axis (shoulder singularity) or the branch is
        unknown.
    """
    g = geometry if geometry is not None else ArmGeometry()
    x, y, z = _vec3("point", point).tolist()
    if elbow not in ("up", "down"):
        raise InputError(f"elbow = {elbow!r} is unknown; allowed: up, down")
    return np.array(_inverse(x, y, z, g, elbow, point))


def _inverse(x: float, y: float, z: float, g: ArmGeometry, elbow: str, point) -> tuple:
    """(θ1, θ2, θ3) of :func:`inverse_kinematics` as floats (``point`` names the input in
    the errors)."""
    rho = math.hypot(x, y)
    if rho < 1e-9 * (g.l2 + g.l3):
        raise InputError(f"point = {point!r} lies on the joint-1 axis (shoulder singularity)")
    h = z - g.l1
    c3 = (rho**2 + h**2 - g.l2**2 - g.l3**2) / (2.0 * g.l2 * g.l3)
    if not -1.0 <= c3 <= 1.0:
        raise InputError(f"point = {point!r} is out of reach (distance from joint 2 "
                         f"{math.hypot(rho, h):.4g} m, links {g.l2:g} + {g.l3:g} m)")
    t3 = -math.acos(c3) if elbow == "up" else math.acos(c3)
    t2 = math.atan2(h, rho) - math.atan2(g.l3 * math.sin(t3), g.l2 + g.l3 * math.cos(t3))
    t1 = math.atan2(y, x)
    return t1, t2, t3


def joint_rates(q, velocity, geometry: ArmGeometry | None = None) -> np.ndarray:
    """q̇ = J⁻¹(q) Ẋ [rad/s] for a tip velocity Ẋ [m/s]."""
    g = geometry if geometry is not None else ArmGeometry()
    return np.linalg.solve(rigid_jacobian(q, g), _vec3("velocity", velocity))


def joint_accelerations(q, qd, acceleration, geometry: ArmGeometry | None = None) -> np.ndarray:
    """q̈ = J⁻¹(q) (Ẍ − J̇ q̇) [rad/s²] for a tip acceleration Ẍ [m/s²]."""
    g = geometry if geometry is not None else ArmGeometry()
    rhs = _vec3("acceleration", acceleration) - _jdot_qdot(q, qd, g)
    return np.linalg.solve(rigid_jacobian(q, g), rhs)


def _path_rates(t1, t2, t3, v, acc, g: ArmGeometry, m):
    """(q̇, q̈) in closed form at joint angles (t1, t2, t3) from the tip's Ẋ and Ẍ (3-sequences
    of floats with ``m = math``, or of arrays with ``m = numpy``); the planar block's det = l2 l3 sin θ3 must
    not vanish (the callers check θ3).

    q̇1 = (−s1 Ẋx + c1 Ẋy)/ρ (the tangential row of J); (q̇2, q̇3) solve the radial and
    vertical rows ``[[r2, r3], [z2, z3]]``; q̈ the same with Ẍ − J̇ q̇.
    """
    terms = _terms(t1, t2, t3, g, m)
    c1, s1, _, _, _, _, rho, r2, r3, z2, z3 = terms
    det = r2 * z3 - r3 * z2

    def solve(bx, by, bz):
        br = c1 * bx + s1 * by
        return ((c1 * by - s1 * bx) / rho, (br * z3 - r3 * bz) / det, (r2 * bz - z2 * br) / det)

    w1, w2, w3 = solve(v[0], v[1], v[2])
    jx, jy, jz = _jdot_terms(terms, w1, w2, w3, g)
    return (w1, w2, w3), solve(acc[0] - jx, acc[1] - jy, acc[2] - jz)


def _joint_path(x, v, acc, g: ArmGeometry, elbow: str) -> tuple[tuple, tuple, tuple]:
    """(q, q̇, q̈) as 3-tuples of floats from the tip's (X, Ẋ, Ẍ) (3-tuples) in closed form."""
    t1, t2, t3 = _inverse(x[0], x[1], x[2], g, elbow, x)
    if t3 == 0.0 or abs(t3) == math.pi:
        raise InputError(f"point = {x!r} is at an elbow singularity (sin θ3 = 0)")
    qd, qdd = _path_rates(t1, t2, t3, v, acc, g, math)
    return (t1, t2, t3), qd, qdd


def _joint_path_arrays(x, v, acc, g: ArmGeometry, elbow: str) -> tuple:
    """:func:`_joint_path` for (n, 3) arrays of X, Ẋ, Ẍ: (q, q̇, q̈), each (n, 3)."""
    px, py, pz = x.T
    rho = np.hypot(px, py)
    h = pz - g.l1
    c3 = (rho**2 + h**2 - g.l2**2 - g.l3**2) / (2.0 * g.l2 * g.l3)
    bad = (rho < 1e-9 * (g.l2 + g.l3)) | ~((-1.0 <= c3) & (c3 <= 1.0))
    if np.any(bad):
        k = int(np.argmax(bad))
        _inverse(px[k], py[k], pz[k], g, elbow, x[k])  # raises the scalar path's error
    t3 = -np.arccos(c3) if elbow == "up" else np.arccos(c3)
    t2 = np.arctan2(h, rho) - np.arctan2(g.l3 * np.sin(t3), g.l2 + g.l3 * np.cos(t3))
    t1 = np.arctan2(py, px)
    if np.any((t3 == 0.0) | (np.abs(t3) == math.pi)):
        raise InputError("the path reaches an elbow singularity (sin θ3 = 0)")
    qd, qdd = _path_rates(t1, t2, t3, v.T, acc.T, g, np)
    return (np.column_stack([t1, t2, t3]), np.column_stack(qd), np.column_stack(qdd))


@dataclass(frozen=True)
class HelixTask:
    """A right-circular helix traversed on a cycloidal (smooth sine) profile.

    Parameters
    ----------
    radius : float
        R [m], > 0. 0.25 (Ghosal 2010, L3).
    pitch : float
        Rise per full turn p [m], finite. 0.025 (Ghosal 2010, L3).
    sweep : float
        Angle turned about the axis [rad], > 0. 3π (Ghosal 2010, L3).
    duration : float
        Time of the move T [s], > 0. 1.0 (Ghosal 2010, L3).
    start_time : float
        Start of the move [s]. 0.
    center : tuple of 3 float
        Point of the axis at the start height [m]. (1.2, 0, 0.12) (module docstring).
    axis : tuple of 3 float
        Direction e3 of the helix axis (normalised here). (0, 0, 1): vertical.
    start_phase : float
        φ0 [rad]: the start point is c + R (cos φ0 e1 + sin φ0 e2). −π/2.
        e1 is x₀ projected normal to the axis (y₀ if the axis is along x₀), e2 = e3 × e1.
    """

    radius: float = 0.25
    pitch: float = 0.025
    sweep: float = 3.0 * math.pi
    duration: float = 1.0
    start_time: float = 0.0
    center: tuple = (1.2, 0.0, 0.12)
    axis: tuple = (0.0, 0.0, 1.0)
    start_phase: float = -0.5 * math.pi

    def __post_init__(self) -> None:
        for name in ("radius", "sweep", "duration"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        for name in ("pitch", "start_time", "start_phase"):
            object.__setattr__(self, name, require_finite(name, getattr(self, name)))
        object.__setattr__(self, "center", tuple(_vec3("center", self.center)))
        a = _vec3("axis", self.axis)
        if np.linalg.norm(a) == 0.0:
            raise InputError(f"axis = {self.axis!r} must not be the zero vector")
        object.__setattr__(self, "axis", tuple(a / np.linalg.norm(a)))

    # ------------------------------------------------------------------ geometry
    # frame and profile are cached: the task is called several times per control step
    @functools.cached_property
    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(e1, e2, e3): in-plane directions and the axis."""
        e3 = np.asarray(self.axis)
        ref = np.array([1.0, 0.0, 0.0]) if abs(e3[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        e1 = ref - (ref @ e3) * e3
        e1 /= np.linalg.norm(e1)
        return e1, np.cross(e3, e1), e3

    @functools.cached_property
    def profile(self) -> RestToRest:
        """φ(t): the cycloidal move of the helix angle from 0 to ``sweep``."""
        return RestToRest(0.0, self.sweep, self.duration, self.start_time)

    @property
    def end_time(self) -> float:
        """End of the move [s]."""
        return self.start_time + self.duration

    @property
    def rise(self) -> float:
        """Advance along the axis over the sweep [m]: p · sweep / 2π."""
        return self.pitch * self.sweep / (2.0 * math.pi)

    @property
    def path_length(self) -> float:
        """Length of the helix arc [m]: sweep · √(R² + (p/2π)²)."""
        return self.sweep * math.hypot(self.radius, self.pitch / (2.0 * math.pi))

    def point_at_angle(self, phi) -> np.ndarray:
        """X(φ) [m] for helix angle(s) φ [rad]; shape ``φ.shape + (3,)``."""
        phi = np.asarray(phi, dtype=float)
        e1, e2, e3 = self.frame
        a = self.start_phase + phi
        lead = self.pitch / (2.0 * math.pi)
        return (np.asarray(self.center) + self.radius * (np.cos(a)[..., None] * e1
                                                         + np.sin(a)[..., None] * e2)
                + (lead * phi)[..., None] * e3)

    @functools.cached_property
    def _constants(self) -> tuple:
        """(e1, e2, e3, center) as 3-tuples of floats, R, p/2π and φ0 (for :meth:`components`)."""
        e1, e2, e3 = (tuple(float(x) for x in e) for e in self.frame)
        return (e1, e2, e3, tuple(float(x) for x in self.center), float(self.radius),
                self.pitch / (2.0 * math.pi), float(self.start_phase))

    def components(self, t: float) -> tuple[tuple, tuple, tuple]:
        """(X, Ẋ, Ẍ) at time t [s] as 3-tuples of floats [m, m/s, m/s²] (:meth:`__call__`
        without the arrays; plain-float arithmetic, for the per-step reference)."""
        phi, dphi, ddphi = self.profile.derivatives(float(t), 3)
        (e1x, e1y, e1z), (e2x, e2y, e2z), (e3x, e3y, e3z), (cx, cy, cz), r, lead, phi0 = \
            self._constants
        a = phi0 + phi
        ca, sa = math.cos(a), math.sin(a)
        rx, ry, rz = ca * e1x + sa * e2x, ca * e1y + sa * e2y, ca * e1z + sa * e2z
        tx, ty, tz = -sa * e1x + ca * e2x, -sa * e1y + ca * e2y, -sa * e1z + ca * e2z
        lp = lead * phi
        x = (cx + r * rx + lp * e3x, cy + r * ry + lp * e3y, cz + r * rz + lp * e3z)
        gx, gy, gz = r * tx + lead * e3x, r * ty + lead * e3y, r * tz + lead * e3z
        v = (gx * dphi, gy * dphi, gz * dphi)
        cen = r * dphi**2
        acc = (gx * ddphi - cen * rx, gy * ddphi - cen * ry, gz * ddphi - cen * rz)
        return x, v, acc

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(X, Ẋ, Ẍ) [m, m/s, m/s²] at time t [s] (at rest before and after the move)."""
        x, v, acc = self.components(t)
        return np.array(x), np.array(v), np.array(acc)

    def path(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(X, Ẋ, Ẍ) at an array of times [s], each (n, 3) [m, m/s, m/s²] (the formulas of
        :meth:`components` on arrays)."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        phi, dphi, ddphi = (np.asarray(self.profile.derivative(t, k), dtype=float)
                            for k in range(3))
        e1, e2, e3, c, r, lead, phi0 = self._constants
        a = phi0 + phi
        ca, sa = np.cos(a)[:, None], np.sin(a)[:, None]
        e1, e2, e3 = np.array(e1), np.array(e2), np.array(e3)
        radial, tangent = ca * e1 + sa * e2, -sa * e1 + ca * e2
        x = np.array(c) + r * radial + (lead * phi)[:, None] * e3
        g = r * tangent + lead * e3
        return x, g * dphi[:, None], g * ddphi[:, None] - (r * dphi**2)[:, None] * radial

    def position(self, t: float) -> np.ndarray:
        """X(t) [m]."""
        return self(t)[0]

    @property
    def start_point(self) -> np.ndarray:
        """X at the start [m]."""
        return self.point_at_angle(0.0)

    @property
    def end_point(self) -> np.ndarray:
        """X at the end (the stage-II target) [m]."""
        return self.point_at_angle(self.sweep)

    def sample(self, count: int = 400) -> np.ndarray:
        """``count`` points along the whole helix (uniform in φ), (count, 3) [m]."""
        return self.point_at_angle(np.linspace(0.0, self.sweep, int(count)))


class HelixJointReference:
    """The desired joint path of a helix task: ``reference(t) -> (q, q̇, q̈)``.

    Closed-form inverse kinematics of the rigid arm at every call, in plain floats: the
    rates and accelerations from the arm's Jacobian in closed form (the tangential row gives
    q̇1, a 2 × 2 solve in the arm's plane q̇2, q̇3), equal to :func:`inverse_kinematics`,
    :func:`joint_rates` and :func:`joint_accelerations` to round-off (tests). It can be the
    ``reference`` of :class:`flexexu.control.laws.ComputedTorqueController`; ``end_time`` is
    the task's end (where the two-stage controller switches).

    The last evaluation is kept: a second call at the same time (the controller and the
    recorder of one control step) returns the same read-only arrays, and
    :meth:`tip_reference` the task's (X, Ẋ, Ẍ) of that time. :meth:`tabulate` evaluates a
    uniform time grid at once (numpy on arrays); a call at a grid time then returns that
    row (a fixed-step simulation's step starts are such times).

    Parameters
    ----------
    task : HelixTask
    geometry : ArmGeometry, optional
    elbow : {"up", "down"}
    """

    def __init__(self, task: HelixTask, geometry: ArmGeometry | None = None, elbow: str = "up"):
        if not isinstance(task, HelixTask):
            raise InputError(f"task = {task!r} must be a HelixTask")  # noqa: TRY004 (project: ValueError)
        self.task = task
        self.geometry = geometry if geometry is not None else ArmGeometry()
        self.elbow = elbow
        self.end_time = task.end_time
        self.start = inverse_kinematics(task.start_point, self.geometry, elbow)
        self.end = inverse_kinematics(task.end_point, self.geometry, elbow)
        self._last: tuple | None = None
        self._table: tuple | None = None

    def tabulate(self, step: float, end_time: float, start_time: float = 0.0) -> None:
        """Evaluate the path at ``start_time + k·step`` up to ``end_time`` (inclusive) at once
        and answer calls at exactly those times from the table.

        Parameters
        ----------
        step : float
            Grid step [s], > 0 (the simulation's time step).
        end_time : float
            Last time [s] (the grid goes one step beyond it if it does not land on it).
        start_time : float
            First time [s]. 0.
        """
        count = require_steps(end_time, step, start_time, step_name="step") + 1
        times = start_time + np.arange(count) * step
        x, v, acc = self.task.path(times)
        columns = (*_joint_path_arrays(x, v, acc, self.geometry, self.elbow), x, v, acc)
        for arr in columns:
            arr.flags.writeable = False
        self._table = (start_time, step, times, columns)
        self._last = None

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._evaluate(float(t))[1]

    def tip_reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The task's (X, Ẋ, Ẍ) [m, m/s, m/s²] at time t [s] (read-only arrays; kept with the
        joint values of the same time)."""
        return self._evaluate(float(t))[2]

    def _evaluate(self, t: float) -> tuple:
        last = self._last
        if last is not None and last[0] == t:
            return last
        table = self._table
        if table is not None and math.isfinite(t):
            t0, step, times, c = table
            k = round((t - t0) / step)
            if 0 <= k < times.size and times[k] == t:
                self._last = (t, (c[0][k], c[1][k], c[2][k]), (c[3][k], c[4][k], c[5][k]))
                return self._last
        x, v, acc = self.task.components(t)
        joints = _joint_path(x, v, acc, self.geometry, self.elbow)
        out = [np.array(c) for c in (*joints, x, v, acc)]
        for arr in out:
            arr.flags.writeable = False
        self._last = (t, tuple(out[:3]), tuple(out[3:]))
        return self._last

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) at an array of times, each (n, 3) (one numpy pass, as :meth:`tabulate`)."""
        x, v, acc = self.task.path(times)
        return _joint_path_arrays(x, v, acc, self.geometry, self.elbow)


@dataclass(frozen=True)
class SingularityMargins:
    """How far a joint path stays from the singularities of the elbow arm.

    Attributes
    ----------
    min_abs_sin_theta3 : float
        min ``|sin θ3|`` (0 at the elbow singularities θ3 = 0, ±π) [-].
    min_horizontal_reach : float
        min distance of the tip from the joint-1 axis [m] (0: shoulder singularity).
    min_abs_det_jacobian : float
        min ``|det J|`` [m³].
    theta3_range : tuple of 2 float
        (min, max) of θ3 along the path [rad].
    max_joint_rate, max_joint_acceleration : numpy.ndarray
        Per joint max ``|q̇|`` [rad/s], max ``|q̈|`` [rad/s²].
    """

    min_abs_sin_theta3: float
    min_horizontal_reach: float
    min_abs_det_jacobian: float
    theta3_range: tuple[float, float]
    max_joint_rate: np.ndarray
    max_joint_acceleration: np.ndarray


def singularity_margins(task: HelixTask | None = None, geometry: ArmGeometry | None = None,
                        samples: int = 501) -> SingularityMargins:
    """Measure the joint path of ``task`` (default :class:`HelixTask`) on ``samples`` times."""
    task = task if task is not None else HelixTask()
    ref = HelixJointReference(task, geometry)
    times = np.linspace(task.start_time, task.end_time, int(samples))
    q, qd, qdd = ref.sample(times)
    x = task.path(times)[0]
    dets = np.abs(np.linalg.det(_jacobians(q, ref.geometry)))
    return SingularityMargins(
        min_abs_sin_theta3=float(np.min(np.abs(np.sin(q[:, 2])))),
        min_horizontal_reach=float(np.min(np.hypot(x[:, 0], x[:, 1]))),
        min_abs_det_jacobian=float(np.min(dets)),
        theta3_range=(float(q[:, 2].min()), float(q[:, 2].max())),
        max_joint_rate=np.max(np.abs(qd), axis=0),
        max_joint_acceleration=np.max(np.abs(qdd), axis=0),
    )
