"""The result of one helix-task run of the 3R arm: a :class:`flexexu.results.TimeResponse`
with the arm's derived quantities (errors, the summary beside the published numbers)."""

from __future__ import annotations

import numpy as np

from flexexu.analysis.robustness import STAGE1_GAINS, STAGE2_GAINS
from flexexu.results import TimeResponse

__all__ = ["DIVERGENCE_TIP_ERROR", "SOURCE", "ThreeRArmResult"]

DIVERGENCE_TIP_ERROR = 1.0
"""A run counts as diverged (and stops) once the tip is this far from its target [m]."""

SOURCE = {
    1: {"tip_error_t1_m": 0.05, "tip_error_t2_m": 0.01, "joint_errors": "quite small"},
    2: {"max_joint_error_stage1_deg": 20.0, "tip_error_t1_m": 0.30,
        "max_joint_error_t2_deg": 2.0, "tip_error_t2_m": 0.03},
}
"""The published outcome (Ghosal 2010, L3, 'Summary of simulation results'; full study:
Theodore & Ghosal 2003)."""

SERIES_UNITS = {
    "joint_angles": ("rad", "measured joint angles θ"),
    "joint_rates": ("rad/s", "measured joint rates θ̇"),
    "joint_reference": ("rad", "desired joints (helix inverse kinematics)"),
    "joint_reference_rates": ("rad/s", "desired joint rates"),
    "tip_position": ("m", "payload point X"),
    "tip_velocity": ("m/s", "payload velocity Ẋ"),
    "tip_reference": ("m", "desired helix point"),
    "tip_reference_velocity": ("m/s", "desired helix velocity"),
    "deflection": ("m", "elastic tip deflection [link 2, 3][in plane, out of plane]"),
    "deflection_rate": ("m/s", "its rate"),
    "rotation": ("rad", "elastic tip rotation [link 2, 3][φz, φy]"),
    "rotation_rate": ("rad/s", "its rate"),
    "torques": ("N m", "joint torques held over the step"),
    "stage": ("-", "controller stage (1 or 2)"),
}
"""Series of a :class:`ThreeRArmResult`: name → (unit, label)."""


class ThreeRArmResult(TimeResponse):
    """One run of the helix task (series every ``record_every`` steps).

    Series (first axis = sample; see :data:`SERIES_UNITS`): ``joint_angles``, ``joint_rates``,
    ``joint_reference``, ``joint_reference_rates`` (n, 3); ``tip_position``, ``tip_velocity``,
    ``tip_reference``, ``tip_reference_velocity`` (n, 3); ``deflection``, ``deflection_rate``,
    ``rotation``, ``rotation_rate`` (n, 2, 2) [link 2, 3][in plane, out of plane];
    ``torques`` (n, 3); ``stage`` (n,).

    Info: ``case`` (1, 2 or None), ``error`` (ModelError), ``setup`` (ClosedLoopSetup),
    ``task`` (HelixTask), ``stage2``, ``stage2_velocity``, ``wall_time_s``, ``failure`` (why
    the run stopped early, else None), ``end_time`` (requested [s]),
    ``python_cpu_per_step_s`` (CPU time of the per-step Python — state read, tip projection,
    reference, controller, torque write, recording — per step [s]; None without steps).
    """

    @property
    def time(self) -> np.ndarray:
        """Sample times [s] (the same as ``t``)."""
        return self.t

    @property
    def diverged(self) -> bool:
        """True if the run stopped before ``end_time``."""
        return self.failure is not None

    @property
    def joint_error(self) -> np.ndarray:
        """(n, 3) θ − θ_d [rad]."""
        return self.joint_angles - self.joint_reference

    @property
    def joint_rate_error(self) -> np.ndarray:
        """(n, 3) θ̇ − θ̇_d [rad/s]."""
        return self.joint_rates - self.joint_reference_rates

    @property
    def tip_error(self) -> np.ndarray:
        """(n, 3) X − X_d [m]."""
        return self.tip_position - self.tip_reference

    @property
    def tip_rate_error(self) -> np.ndarray:
        """(n, 3) Ẋ − Ẋ_d [m/s]."""
        return self.tip_velocity - self.tip_reference_velocity

    def at(self, t: float) -> int | None:
        """Index of the record nearest to t [s], None if the run ended before t − h."""
        if self.t.size == 0 or t > self.t[-1] + 1.5 * self.setup.step_size:
            return None
        return int(np.argmin(np.abs(self.t - t)))

    def tip_error_norm_at(self, t: float) -> float | None:
        """``|X − X_d|`` at t [m] (None if not reached)."""
        i = self.at(t)
        return None if i is None else float(np.linalg.norm(self.tip_error[i]))

    def residual_vibration(self, start: float | None = None) -> float | None:
        """RMS over the last 0.25 s (from ``start`` if given) of the tip deflection rates of
        links 2 and 3 [m/s]: how much the links still vibrate (None if not reached)."""
        a = self.end_time - 0.25 if start is None else start
        sel = self.t >= a
        if self.diverged or not np.any(sel):
            return None
        return float(np.sqrt(np.mean(self.deflection_rate[sel] ** 2)))

    def summary(self) -> dict:
        """Numbers of the run (JSON-ready); the published ones beside them."""
        stage1 = self.t <= self.task.end_time + 1e-12
        e_deg = np.degrees(np.abs(self.joint_error))
        i2 = self.at(self.end_time)
        any1 = bool(np.any(stage1))
        per_step = self.info.get("python_cpu_per_step_s")
        return {
            "model": "three-r-arm",
            "case": self.case,
            "controller_model_errors": {"mass_factor": self.error.mass_factor,
                                        "stiffness_factor": self.error.stiffness_factor},
            "stage2": self.stage2,
            "stage2_velocity": self.stage2_velocity if self.stage2 else None,
            "end_time_s": self.end_time,
            "simulated_to_s": round(float(self.t[-1]), 9) if self.t.size else 0.0,
            "diverged": self.diverged,
            "failure": self.failure,
            "max_joint_error_stage1_deg": float(e_deg[stage1].max()) if any1 else None,
            "max_joint_error_stage1_per_joint_deg":
                e_deg[stage1].max(axis=0).tolist() if any1 else None,
            "tip_error_t1_m": self.tip_error_norm_at(self.task.end_time),
            "max_tip_error_stage1_m": float(np.linalg.norm(self.tip_error[stage1], axis=1).max())
            if any1 else None,
            "tip_error_t2_m": self.tip_error_norm_at(self.end_time),
            "max_joint_error_t2_deg": float(e_deg[i2].max()) if i2 is not None else None,
            "residual_vibration_m_s": self.residual_vibration(),
            "largest_elastic_deflection_m": float(np.abs(self.deflection).max()),
            "largest_elastic_deflection_per_link_m":
                np.abs(self.deflection).max(axis=(0, 2)).tolist(),
            "largest_elastic_rotation_rad": float(np.abs(self.rotation).max()),
            "max_abs_torque_Nm": np.abs(self.torques).max(axis=0).tolist(),
            "plant_elements_per_link": self.setup.elements,
            "controller_model": f"Lagrangian AMM, {self.setup.controller_modes} modes per bending "
                                "direction, q_f from measured tip deflection and slope",
            "stator_fraction": self.setup.stator_fraction,
            "isotropic_hubs": self.setup.isotropic_hubs,
            "stator_inertia_kg_m2": self.setup.stator_inertia,
            "step_s": self.setup.step_size,
            "gains": {"Kp": STAGE1_GAINS[0], "Kv": STAGE1_GAINS[1], "KpX": list(STAGE2_GAINS[0]),
                      "KvX": list(STAGE2_GAINS[1])},
            "helix": self._helix(),
            "wall_time_s": self.wall_time_s,
            "python_cpu_per_step_us": None if per_step is None else 1e6 * per_step,
            "source": SOURCE.get(self.case),
        }

    def _helix(self) -> dict:
        task = self.task
        return {"radius_m": task.radius, "pitch_m": task.pitch, "sweep_rad": task.sweep,
                "duration_s": task.duration, "center_m": list(task.center),
                "axis": list(task.axis), "start_m": task.start_point.tolist(),
                "end_m": task.end_point.tolist()}
