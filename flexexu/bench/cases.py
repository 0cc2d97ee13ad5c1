"""The benchmark cases: the two-panel array, the model runs, the controller terms and the
in-house Lagrangian simulator beside Exudyn."""

from __future__ import annotations

import inspect
import math

from flexexu.bench.rows import (
    ARRAY_END_TIME,
    BenchRow,
    _failed,
    _jsonable,
    _median,
    time_calls,
    time_runs,
)
from flexexu.errors import InputError, SolverError
from flexexu.mechanisms import load

# ------------------------------------------------------------------------------------ array
def _array_setup():
    """(chain factory ``elements -> Chain``, solver settings, source label) of the two-panel
    array: its one description, :func:`flexexu.mechanisms.solar_panel.panel_chain` of the
    documented defaults."""
    from flexexu.mechanisms.solar_panel import load_parameters, panel_chain

    params = load_parameters()
    sim = params.simulation
    info = {"step": sim.step, "rigid_step": sim.rigid_step,
            "spectral_radius": sim.spectral_radius, "output_interval": sim.output_interval,
            "relative_tolerance": sim.relative_tolerance}
    return (lambda n: panel_chain(params, n)), info, \
        "flexexu.mechanisms.solar_panel default chain (solar_panel/defaults.toml)"


def _with_ea(chain, ea: float | None):
    from dataclasses import replace

    if ea is None:
        return chain
    return replace(chain, links=tuple(replace(lk, EA=ea) if hasattr(lk, "EA") else lk
                                      for lk in chain.links))


def _without_locks(chain):
    from dataclasses import replace

    return replace(chain, joints=tuple(replace(j, lock=None) for j in chain.joints))


def _sim_row(group, case, run, repeats, end_time, settings, note="") -> tuple:
    walls, cpus, res = time_runs(run, repeats)
    st = res.settings
    steps = max(int(st.get("steps", 0)), 1)
    counters = {k: st.get(k) for k in ("steps", "newton_iterations", "jacobians", "segments",
                                       "rejected_landing_steps")}
    counters["newton_iterations_per_step"] = st.get("newton_iterations", 0) / steps
    counters["jacobians_per_step"] = st.get("jacobians", 0) / steps
    settings = dict(settings, step=st.get("step"), spectral_radius=st.get("spectral_radius"),
                    relative_tolerance=st.get("relative_tolerance"),
                    absolute_tolerance=st.get("absolute_tolerance"),
                    output_interval=st.get("output_interval"))
    results = {"lock_times": {f"joint{ev.joint + 1}": ev.time for ev in res.events}}
    return BenchRow(group, case, "exudyn", simulated_time=end_time, wall=_median(walls),
                    cpu=_median(cpus), wall_runs=walls, cpu_runs=cpus, settings=settings,
                    counters=counters, results=results, note=note), res


def _bench_array(opts, progress) -> list:
    from flexexu.plant.runner import simulate

    factory, info, source = _array_setup()
    rows = []
    t_end = opts["array_end_time"]
    # warm-up: first solve of a process pays one-off initialisation
    simulate(factory(2), 0.05, step=info["step"])
    progress(f"array: {source}; {t_end:g} s per run")
    if "rigid" in opts["array_variants"]:
        chain = factory(2)
        progress("array: rigid")
        row, _ = _sim_row(
            "array", "rigid", lambda: simulate(chain, t_end, step=info["rigid_step"],
                                               variant="rigid",
                                               output_interval=info["output_interval"]),
            opts["repeats"], t_end, {"variant": "rigid", "elements": 0, "chain": source,
                                     "profile": "model"})
        rows.append(row)
    for ne in opts["elements"]:
        model_locks = None
        for prof in opts["profiles"]:
            if prof.elements is not None and ne not in prof.elements:
                continue
            chain = _with_ea(factory(ne), prof.axial_stiffness)
            step = info["step"] if prof.step is None else prof.step
            ea = tuple(float(lk.EA) for lk in chain.links)
            progress(f"array: flexible, {ne} elements/link, profile {prof.name}")

            rtol = info["relative_tolerance"] if prof.relative_tolerance is None else \
                prof.relative_tolerance

            # the target row runs its full 10 s also in quick mode (one solve, ~1 s CPU)
            t_row = max(t_end, ARRAY_END_TIME) if (ne, prof.name) in opts.get(
                "array_full_time_rows", ()) else t_end

            def run(chain=chain, step=step, rtol=rtol, t_row=t_row):
                return simulate(chain, t_row, step=step, relative_tolerance=rtol,
                                spectral_radius=info["spectral_radius"],
                                output_interval=info["output_interval"])

            try:
                row, _ = _sim_row("array", f"flexible-{ne}-{prof.name}", run, opts["repeats"],
                                    t_row, {"variant": "flexible", "elements": ne, "EA": ea,
                                            "chain": source, "profile": prof.name},
                                    note=prof.description)
            except (InputError, SolverError) as exc:  # reported; the suite goes on
                rows.append(_failed("array", f"flexible-{ne}-{prof.name}", "exudyn", exc))
                continue
            locks = row.results["lock_times"]
            if prof.name == "model":
                model_locks = locks
            elif model_locks:  # (lock times do not depend on the end time past both locks)
                row.results["dt_lock_vs_model_ms"] = {
                    k: 1e3 * (locks[k] - model_locks[k]) for k in locks if k in model_locks}
            rows.append(row)
    return rows


# ------------------------------------------------------------------------------------ models
def _bench_model_runs(opts, progress) -> list:
    rows = []
    quick = opts["quick"]
    if "slewing" in opts["groups"]:
        mod = load("single-link")
        end = 1.0 if quick else 2.0
        progress(f"slewing link (flexexu.mechanisms.single_link run, {end:g} s)")
        try:
            walls, cpus, res = time_runs(lambda end=end: mod.run(end_time=end),
                                         opts["repeats"])
            s = dict(getattr(res, "settings", {}) or {})
            st = dict(getattr(res, "exudyn", {}) or {})  # the Exudyn run's counters
            rows.append(BenchRow(
                "slewing", "two-stage", "exudyn", simulated_time=end, wall=_median(walls),
                cpu=_median(cpus), wall_runs=walls, cpu_runs=cpus,
                settings=dict({k: s.get(k) for k in ("elements", "modes", "step_s",
                                                      "control_period_s", "spectral_radius",
                                                      "law", "stage2")},
                              step=s.get("step_s")),
                counters={k: st.get(k) for k in ("steps", "newton_iterations", "jacobians")},
                note="flexexu.mechanisms.single_link run(end_time) with its defaults"))
        except (InputError, SolverError) as exc:  # reported; the suite goes on
            rows.append(_failed("slewing", "two-stage", "exudyn", exc))
    if "arm" in opts["groups"]:
        mod = load("three-r-arm")
        for case in (1, 2):
            end = 1.2 if quick else 2.0
            progress(f"3R arm case {case} (flexexu.mechanisms.three_r_arm run, {end:g} s)")
            try:
                walls, cpus, res = time_runs(
                    lambda case=case, end=end: mod.run(case=case, end_time=end), opts["repeats"])
                failure = getattr(res, "failure", None)
                settings = {"case": case, "end_time": end}
                # the run's defaults (this benchmark passes only case and end_time)
                params = inspect.signature(mod.run).parameters
                for name in ("elements", "step", "controller_modes", "stage2"):
                    if name in params and params[name].default is not inspect.Parameter.empty:
                        settings[name] = params[name].default
                rows.append(BenchRow(
                    "arm", f"case-{case}", "exudyn", simulated_time=end, wall=_median(walls),
                    cpu=_median(cpus), wall_runs=walls, cpu_runs=cpus, settings=_jsonable(settings),
                    results={"failure": failure},
                    status="ok" if not failure else "failed",
                    note="flexexu.mechanisms.three_r_arm.run(case, end_time): helix task, two-stage "
                         "controller called every step (ZOH)"))
            except (InputError, SolverError) as exc:  # reported; the suite goes on
                rows.append(_failed("arm", f"case-{case}", "exudyn", exc))
    return rows


# ------------------------------------------------------------------------------------ controller
def _arm_state(model, seed: int = 0):
    import numpy as np

    rng = np.random.default_rng(seed)
    q = np.zeros(model.n)
    q[: model.nr] = (0.3, 0.6, -1.2)
    q[model.nr:] = 1e-3 * rng.normal(size=model.nf)
    qd = 0.3 * rng.normal(size=model.n)
    return q, qd


def _bench_controller(opts, progress) -> list:
    from flexexu.control.laws import ComputedTorqueController, LagrangeControllerModel, MeasuredState
    from flexexu.reference.lagrange import build_three_r_arm, computed_torque_terms

    calls = opts["calls"]
    rows = []
    for disc, count in (("amm", 2), ("fem", 2)):
        label = f"{disc}{count}-spatial"
        progress(f"controller terms: 3R arm, {disc} {count}/link, spatial")
        model = build_three_r_arm(discretisation=disc, count=count, spatial=True)
        q, qd = _arm_state(model)
        nr = model.nr
        law = ComputedTorqueController(LagrangeControllerModel(model), q[:nr] + 0.01, 64.0, 32.0)
        state = MeasuredState(0.0, q[:nr], qd[:nr], q[nr:], qd[nr:])
        cases = {
            f"MCGK-{label}": (lambda m=model, q=q, qd=qd: m.dynamics(q, qd),
                              "M, C(q, q̇)q̇, G, K: ChainModel.dynamics"),
            f"alpha-beta-{label}": (lambda m=model, q=q, qd=qd: computed_torque_terms(m, q, qd),
                                    "α, β: lagrange.computed_torque_terms"),
            f"law-{label}": (lambda law=law, state=state: law.torques(state),
                             ("stage-I law τ = α τ' + β (ComputedTorqueController.torques, "
                              "incl. M, C, G, K)")),
        }
        for case, (fn, what) in cases.items():
            w, c = time_calls(fn, calls)
            rows.append(BenchRow("controller", case, "python", wall=w * 1e-6, cpu=c * 1e-6,
                                 us_per_call=w, cpu_us_per_call=c,
                                 settings={"model": f"3R arm, {disc}, {count} per direction, spatial",
                                           "coordinates": model.n, "calls": calls},
                                 note=what))
    return rows


# ------------------------------------------------------------------------------------ in-house
def _lagrange_array(chain, count: int):
    """In-house model of the same array chain (Hermite FEM with ``count`` elements per link),
    built from the chain by :func:`flexexu.reference.lagrange.spec_from_chain`."""
    from flexexu.reference.lagrange import build_model, spec_from_chain

    return build_model(spec_from_chain(chain, "fem", count, name="two-panel array (bench)"))


def _inhouse_pair(case, exu_run, inh_run, repeats, end_time, settings_exu, settings_inh,
                  compare=None, note="") -> list:
    rows = []
    try:
        w, c, rx = time_runs(exu_run, repeats)
        ex = BenchRow("inhouse", f"{case}-exudyn", "exudyn", simulated_time=end_time,
                      wall=_median(w), cpu=_median(c), wall_runs=w, cpu_runs=c,
                      settings=settings_exu, note=note)
    except (InputError, SolverError) as exc:  # reported; the suite goes on
        ex, rx = _failed("inhouse", f"{case}-exudyn", "exudyn", exc), None
    try:
        w, c, ri = time_runs(inh_run, repeats)
        ih = BenchRow("inhouse", f"{case}-inhouse", "in-house", simulated_time=end_time,
                      wall=_median(w), cpu=_median(c), wall_runs=w, cpu_runs=c,
                      settings=settings_inh, counters=dict(ri.info), note=note)
    except (InputError, SolverError) as exc:  # reported; the suite goes on
        ih, ri = _failed("inhouse", f"{case}-inhouse", "in-house", exc), None
    if ex.status == "ok" and ih.status == "ok":
        ratio = ih.wall / ex.wall
        ih.results["exudyn_speedup_wall"] = ratio
        ih.results["exudyn_speedup_cpu"] = ih.cpu / ex.cpu
        ex.results["exudyn_speedup_wall"] = ratio
        ex.results["exudyn_speedup_cpu"] = ih.cpu / ex.cpu
        if compare is not None and rx is not None and ri is not None:
            try:
                ih.results.update(compare(rx, ri))
            except (InputError, SolverError) as exc:  # reported; the suite goes on
                ih.results["comparison_error"] = str(exc)
    rows += [ex, ih]
    return rows


def _bench_inhouse(opts, progress) -> list:
    import numpy as np

    from flexexu.control.laws import full_state_law
    from flexexu.reference.lagrange import simulate as lagrange_simulate
    from flexexu.plant.runner import simulate

    rows = []
    factory, info, source = _array_setup()
    t_end = opts["inhouse_array_end_time"]
    h = info["step"]
    # the Hermite-FEM twin costs ~13 s CPU per simulated second with 8 elements: quick runs 2
    for ne in [n for n in opts["elements"] if n <= (2 if opts["quick"] else 8)]:
        chain = _without_locks(factory(ne))
        model = _lagrange_array(chain, ne)
        q0 = np.zeros(model.n)
        q0[: model.nr] = chain.initial_angles
        progress(f"in-house vs Exudyn: array deployment, {ne} elements/link, {t_end:g} s")

        def compare(rx, ri):
            th_x = np.array([np.interp(ri.t, rx.t, rx.joint_angles[:, k]) for k in range(2)]).T
            return {"max_joint_angle_difference_rad": float(np.max(np.abs(th_x - ri.q[:, :2])))}

        rows += _inhouse_pair(
            f"array-{ne}",
            lambda chain=chain: simulate(chain, t_end, step=h, spectral_radius=info["spectral_radius"],
                                         output_interval=info["output_interval"]),
            lambda model=model, q0=q0: lagrange_simulate(model, t_end, q0=q0, integrator="newmark",
                                                         newmark_step=h),
            opts["repeats"], t_end,
            {"elements": ne, "step": h, "spectral_radius": info["spectral_radius"],
             "relative_tolerance": 1e-6, "chain": source, "locks": "removed"},
            {"model": f"Hermite FEM {ne}/link", "coordinates": model.n, "integrator": "newmark",
             "step": h},
            compare, note="free deployment (stage 1, no locks) of the same chain")

    # slewing link: the single-link model's controller acting on its own Lagrangian model
    mod = load("single-link")
    end = 1.0 if opts["quick"] else 2.0
    try:
        from flexexu.control.stage2 import make_controller
        from flexexu.control.trajectory import RestToRest

        p = mod.SingleLinkParameters()
        lmodel = mod.controller_model(p, 3)
        ctl = make_controller(lmodel, RestToRest(0.0, 1.0, 0.5), True)
        progress(f"in-house: slewing link, {end:g} s")
        w, c, ri = time_runs(lambda: lagrange_simulate(
            lmodel, end, controller=full_state_law(ctl, lmodel.nr), control_period=1e-3,
            integrator="newmark", newmark_step=2.5e-4), opts["repeats"])
        row = BenchRow("inhouse", "slewing-inhouse", "in-house", simulated_time=end,
                       wall=_median(w), cpu=_median(c), wall_runs=w, cpu_runs=c,
                       settings={"model": "AMM 3 modes (the controller's model as plant)",
                                 "coordinates": lmodel.n, "integrator": "newmark",
                                 "step": 2.5e-4, "control_period": 1e-3},
                       counters=dict(ri.info),
                       note="same two-stage law as the Exudyn row slewing/two-stage")
        rows.append(row)
    except (InputError, SolverError) as exc:  # reported; the suite goes on
        rows.append(_failed("inhouse", "slewing-inhouse", "in-house", exc))

    # 3R arm: computed torque on the controller's Lagrangian model as the plant
    try:
        from flexexu.control.laws import ComputedTorqueController, LagrangeControllerModel
        from flexexu.reference.lagrange import build_three_r_arm
        from flexexu.control.trajectory import RestToRest

        end = 1.2 if opts["quick"] else 2.0
        amodel = build_three_r_arm(discretisation="amm", count=2, spatial=True)
        qr0 = np.array([0.0, math.pi / 4, -math.pi / 2])
        ref = RestToRest(qr0, qr0 + np.array([0.6, 0.3, -0.3]), 1.0)
        ctl = ComputedTorqueController(LagrangeControllerModel(amodel), ref, 64.0, 32.0)
        q0 = np.zeros(amodel.n)
        q0[: amodel.nr] = qr0
        progress(f"in-house: 3R arm, {end:g} s")
        w, c, ri = time_runs(lambda: lagrange_simulate(
            amodel, end, q0=q0, controller=full_state_law(ctl, amodel.nr), control_period=1e-3,
            integrator="newmark", newmark_step=1e-3), opts["repeats"])
        rows.append(BenchRow("inhouse", "arm-inhouse", "in-house", simulated_time=end,
                             wall=_median(w), cpu=_median(c), wall_runs=w, cpu_runs=c,
                             settings={"model": "AMM 2 modes/direction, spatial (controller "
                                                "model as plant)", "coordinates": amodel.n,
                                       "integrator": "newmark", "step": 1e-3,
                                       "control_period": 1e-3},
                             counters=dict(ri.info),
                             note="stage-I computed torque on a joint rest-to-rest move (not the "
                                  "helix of arm/case-1); compare per simulated second"))
    except (InputError, SolverError) as exc:  # reported; the suite goes on
        rows.append(_failed("inhouse", "arm-inhouse", "in-house", exc))
    return rows


def _cross_ratios(rows: list) -> None:
    """Exudyn/in-house speed ratio for the model rows that have an in-house twin."""
    by_key = {r.key: r for r in rows}
    for ex_key, ih_key in (("slewing/two-stage", "inhouse/slewing-inhouse"),
                           ("arm/case-1", "inhouse/arm-inhouse")):
        ex, ih = by_key.get(ex_key), by_key.get(ih_key)
        if ex and ih and ex.status == "ok" and ih.status == "ok" and ex.speed and ih.speed:
            ih.results["exudyn_speedup_wall"] = ex.speed / ih.speed
            ih.results["exudyn_speedup_cpu"] = ex.cpu_speed / ih.cpu_speed
            ih.results["exudyn_row"] = ex_key
