"""Exudyn plant of the translating link driven by an axial force instead of a prescribed length.

The model is the one of :mod:`flexexu.plant.translating` (ANCF cable through the sliding joint
with the rotation clamp, the sliding zone refined, point-mass tip) with the length drive
switched off and a ``LoadCoordinate`` F(t) on the inner end's axial coordinate instead: the
outside length follows from the dynamics.

The hub's clamp (measured here, Exudyn 1.13.6): ``ObjectJointSliding2D`` with
``constrainRotation`` exerts no force along the cable, and its clamp moment μ does work μ κ_hub U
on the material that slides through it (the power the energy balance of
:mod:`flexexu.plant.translating` adds). A frictionless sleeve does no work; it pushes a bent rod
out with the Eshelby-like configurational force M²/(2EI) (Bigoni et al. 2015), which the
in-house model (l a Lagrangian coordinate) contains. With a prescribed length the difference
only moves work between the drive and the clamp; driven by a force it changes the motion. So
the axial force μ κ_hub is added on the beam (explicitly, from the last step), which makes the
joint free of work; the work of the drive is then ∫ F U dt, U the axial speed of the inner end.
"""

from __future__ import annotations

import math
import time

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np

from flexexu._checks import require_positive
from flexexu.errors import InputError, SolverError
from flexexu.plant.settings import quiet_exudyn
from flexexu.plant.translating import (_energies, _hub_fields, _settings, _state_recorder,
                                       build_translating)
from flexexu.reference.translating import LengthProfile, TranslatingLink
from flexexu.reference.translating_force import _force_function
from flexexu.results import TimeResponse

__all__ = ["simulate_translating_force_plant"]


def simulate_translating_force_plant(link: TranslatingLink, force, l_start: float, l_end: float,
                                     end_time: float, tip_amplitudes=(0.01,), elements: int = 24,
                                     step: float = 1e-4, spectral_radius: float = 1.0,
                                     refinement: int = 8, eshelby: bool = True) -> TimeResponse:
    """Simulate the translating link pushed by the axial force ``force`` from rest.

    Parameters
    ----------
    link : TranslatingLink
        The link (point-mass tip: ``tip.inertia`` = 0).
    force : float or callable
        Axial force F(t) [N] on the beam's inner end (positive: pushes the beam out).
    l_start, l_end : float
        Outside length at t = 0 and the other end of the range the run may reach [m] (the
        material of that range is meshed ``refinement`` times finer).
    end_time, step, spectral_radius, elements, refinement, tip_amplitudes
        As in :func:`flexexu.plant.translating.simulate_translating_plant`.
    eshelby : bool
        Add the axial force μ κ_hub on the beam (explicit, from the last step) that makes the
        hub's sliding clamp free of work (see the module docstring). False: Exudyn's joint as
        it is, whose clamp moment does work on the sliding material and which exerts no
        axial force.

    Returns
    -------
    TimeResponse
        Series ``length`` [m] (from the sliding coordinate), ``speed`` [m/s] (of the inner end),
        ``tip_deflection`` [m], ``kinetic_energy``, ``strain_energy``, ``energy`` [J],
        ``drive_force`` [N] (F), ``clamp_moment`` [N m] (raw multiplier) and ``drive_work`` [J].

    Raises
    ------
    SolverError
        Exudyn's solver failed or the beam left the hub (outside the range [l_start, l_end]
        the run goes on with the coarser base mesh).
    """
    force = _force_function(force)
    end, step = require_positive("end_time", end_time), require_positive("step", step)
    if link.tip.inertia > 0.0:
        raise InputError(f"tip inertia = {link.tip.inertia!r} kg m²: the force-driven plant takes "
                         "a point-mass tip (inertia = 0)")
    for name, value in (("l_start", l_start), ("l_end", l_end)):
        link.check_length(name, value)
    profile = LengthProfile(l_start, l_end, end)     # meshing only; the drive is switched off
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    h = build_translating(mbs, link, profile, elements, tip_amplitudes, refinement)
    mbs.SetObjectParameter(h.drive, "activeConnector", False)
    inner = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=h.nodes[0], coordinate=0))
    eshelby_now = [0.0]    # μ κ_hub of the last completed step (explicit, lags one step)
    mbs.AddLoad(eii.LoadCoordinate(
        markerNumber=inner, load=0.0,
        loadUserFunction=lambda mbs_, t, load: force(t) + (eshelby_now[0] if eshelby else 0.0)))
    record = {"t": [], "q": [], "v": [], "s": [], "mu": []}
    rows = None

    store_state = _state_recorder(h, record)

    def store(mbs_, t):
        record["mu"].append(store_state(mbs_, t)[rows])
        if eshelby:
            eshelby_now[0] = record["mu"][-1] * _hub_fields(
                h, record["q"][-1][None, :], idx, [record["s"][-1]])[0]
        return True

    mbs.SetPostStepUserFunction(store)
    mbs.Assemble()
    rows = mbs.systemData.GetObjectLTGAE(h.slider)[3]     # the clamp's rotation multiplier
    idx = np.concatenate([mbs.GetNodeODE2Index(n) + np.arange(4) for n in h.nodes])
    store(mbs, 0.0)
    wall = time.perf_counter()
    with quiet_exudyn():
        try:
            ok = mbs.SolveDynamic(_settings(end, step, spectral_radius))
        except (exu.ExudynError, RuntimeError) as exc:
            raise SolverError(f"Exudyn failed on the force-driven translating link: {exc}") \
                from None
    if ok is False:
        raise SolverError("Exudyn failed on the force-driven translating link (no convergence)")
    return _response(mbs, link, h, record, idx, force, eshelby,
                     {"elements": len(h.element_lengths), "step": step,
                      "spectral_radius": spectral_radius, "wall_time": time.perf_counter() - wall,
                      "drive": "force", "end_time": end, "step_count": math.ceil(end / step)})


def _response(mbs, link: TranslatingLink, h, record: dict, idx, force, eshelby: bool,
              info: dict) -> TimeResponse:
    """The TimeResponse of a force-driven run from its per-step record."""
    t = np.array(record["t"])
    keep = np.concatenate([np.diff(t) > 0, [True]])
    t, q, v = t[keep], np.array(record["q"])[keep], np.array(record["v"])[keep]
    s_hub, mu = np.array(record["s"])[keep], np.array(record["mu"])[keep]
    lengths = link.total_length - s_hub
    if np.any(lengths <= 0.0) or np.any(lengths >= link.total_length):
        raise SolverError(f"the length left (0, total_length = {link.total_length:g}) m "
                          f"(reached {lengths.min():.6g} … {lengths.max():.6g} m)")
    tip_idx = None if h.tip_node is None else mbs.GetNodeODE2Index(h.tip_node) + np.arange(2)
    kin, strain = _energies(link, h, q, v, idx, tip_idx)
    U = v[:, idx[0]]
    F = np.array([force(tk) for tk in t])
    clamp = mu * _hub_fields(h, q, idx, s_hub)
    power = (F - (0.0 if eshelby else clamp)) * U     # with the Eshelby force the joint is ideal
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    return TimeResponse(t, {
        "length": (lengths, "m", "outside length (from the sliding coordinate)"),
        "speed": (U, "m/s", "axial speed of the inner end"),
        "tip_deflection": (q[:, idx[-3]], "m", "transverse tip deflection"),
        "kinetic_energy": (kin, "J", "kinetic energy (beam and tip body)"),
        "strain_energy": (strain, "J", "bending + axial strain energy"),
        "energy": (kin + strain, "J", "total mechanical energy"),
        "drive_force": (F, "N", "axial force on the inner end"),
        "clamp_moment": (mu, "N m", "Exudyn's multiplier of the hub's rotation constraint (raw)"),
        "drive_work": (work, "J", "work of the prismatic joint on the beam since t = 0"),
    }, description=link, info={"solver": "Exudyn generalized-alpha, force-driven ANCFCable2D "
                                         "through ObjectJointSliding2D", **info})
