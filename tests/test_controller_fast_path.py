"""The controller's one-pass evaluation equals the published partitioned form, and the stiffened
model's stacked particle Jacobians are the derivatives of the particle positions.

Tolerances: 1e-12 relative for two evaluations of the same formulas (round-off of ~10 products
and one 8×8 solve with cond(Mff) ~ 1e3 stays below 1e-13); 1e-7 relative for central
differences with step 1e-5 (truncation O(h²) ~ 1e-10 times the third derivative, round-off
~ eps/h ~ 1e-11)."""

from __future__ import annotations

import numpy as np
import pytest

from flexexu.control.laws import LagrangeControllerModel
from flexexu.reference.lagrange import build_three_r_arm


@pytest.fixture(scope="module", params=[("amm", 2, True, True), ("fem", 2, True, True),
                                        ("amm", 2, False, True), ("amm", 2, True, False)],
                ids=["amm-spatial", "fem-spatial", "amm-planar", "amm-spatial-linear"])
def model(request):
    from flexexu.reference.lagrange import build_model

    disc, count, spatial, stiff = request.param
    arm = build_three_r_arm(discretisation=disc, count=count, spatial=spatial)
    return arm if stiff else build_model(arm.spec, stiffening=False)


def _states(model, k, seed=3):
    rng = np.random.default_rng(seed)
    for _ in range(k):
        q = np.concatenate([rng.uniform(-2.0, 2.0, model.nr), 2e-2 * rng.normal(size=model.nf)])
        yield q, rng.normal(size=model.n)


def test_one_pass_alpha_beta_equals_the_partitioned_form(model):
    cm = LagrangeControllerModel(model)
    nr = model.nr
    for q, qd in _states(model, 20):
        a1, b1 = cm.alpha_beta(q[:nr], qd[:nr], q[nr:], qd[nr:])
        a0, b0 = cm.split_dynamics(q[:nr], qd[:nr], q[nr:], qd[nr:]).alpha_beta(q[nr:])
        assert np.max(np.abs(a1 - a0)) <= 1e-12 * np.max(np.abs(a0))
        assert np.max(np.abs(b1 - b0)) <= 1e-12 * max(np.max(np.abs(b0)), 1e-300)


def test_particle_jacobians_are_the_derivatives_of_the_positions(model):
    h = 1e-5
    for q, qd in _states(model, 3, seed=5):
        def pos_and_j(x):
            J, rho, _ = model._particles(model.kinematics.screws(x), x)
            return rho.copy(), J.copy()

        J, _, Jd = model._particles(model.kinematics.screws(q, qd), q, qd)
        J, Jd = J.copy(), Jd.copy()
        (rp, Jp), (rm, Jm) = pos_and_j(q + h * qd), pos_and_j(q - h * qd)
        vel = J @ qd
        np.testing.assert_allclose(vel, (rp - rm) / (2 * h), rtol=0, atol=1e-7 * np.abs(vel).max())
        jd = (Jp - Jm) / (2 * h)
        np.testing.assert_allclose(Jd, jd, rtol=0, atol=1e-7 * np.abs(jd).max())


# ------------------------------------------------------------------ compiled (numba) kernels
# Tolerance 1e-12 relative (to the largest entry of each quantity): the compiled loops and the
# numpy products sum the same ~10²–10³ products in another order and factor Mff by Cholesky
# instead of LU; round-off of that is ~1e-15 times cond(Mff) ~ 1e3, i.e. below 1e-12.
RTOL = 1e-12


def _close(a, b):
    scale = max(float(np.max(np.abs(b))), 1e-300) if np.size(b) else 1.0
    return float(np.max(np.abs(np.asarray(a) - b), initial=0.0)) <= RTOL * scale


@pytest.fixture(scope="module", params=[(d, c, s) for d in ("amm", "fem") for c in (1, 2)
                                        for s in (True, False)],
                ids=lambda p: f"{p[0]}-case{p[1]}-{'stiffened' if p[2] else 'linear'}")
def controller_model(request):
    """The 3R arm's controller models as the closed-loop runs build them (Case 1 exact, Case 2
    masses -25 %, stiffness +25 %, Ghosal 2010, L3), spatial, 2 shapes per direction."""
    from flexexu.analysis.robustness import CASES, ClosedLoopSetup
    from flexexu.reference.lagrange import build_model

    disc, case, stiff = request.param
    return build_model(ClosedLoopSetup().arm_spec(CASES[case], disc, 2), stiffening=stiff)


def test_compiled_terms_equal_the_numpy_model(controller_model):
    from flexexu.reference.lagrange import compiled

    m = controller_model
    for q, qd in _states(m, 10, seed=11):
        M, c, G, f = compiled.terms(m, q, qd)
        t = m.dynamics(q, qd)
        assert _close(M, t.M) and _close(c, t.c) and _close(G, t.G)
        assert _close(f, m.elastic_forces(q) + m.damping_forces(qd))
        assert np.array_equal(M, M.T)


def test_compiled_alpha_beta_and_torque_equal_the_numpy_path(controller_model):
    from flexexu.control.laws import ComputedTorqueController, MeasuredState
    from flexexu.reference.lagrange import computed_torque_terms

    m = controller_model
    nr = m.nr
    fast, slow = LagrangeControllerModel(m, jit=True), LagrangeControllerModel(m, jit=False)
    assert fast._compiled is not None and slow._compiled is None
    ref = lambda t: (np.sin([t, 2 * t, 3 * t]), np.cos([t, t, t]), np.ones(3) * t)
    laws = [ComputedTorqueController(cm, ref, (64.0, 50.0, 40.0), 32.0) for cm in (fast, slow)]
    for k, (q, qd) in enumerate(_states(m, 10, seed=13)):
        a1, b1 = computed_torque_terms(m, q, qd, jit=True)
        a0, b0 = computed_torque_terms(m, q, qd, jit=False)
        assert _close(a1, a0) and _close(b1, b0)
        assert np.array_equal(a1, a1.T)
        args = (q[:nr].copy(), qd[:nr].copy(), q[nr:].copy(), qd[nr:].copy())
        a2, b2 = fast.alpha_beta(*args)
        assert _close(a2, a0) and _close(b2, b0)
        state = MeasuredState(0.1 * k, *args)
        tau1, tau0 = laws[0].torques(state), laws[1].torques(state)
        assert _close(tau1, tau0)


def test_compiled_path_of_a_rigid_and_a_planar_arm():
    from flexexu.reference.lagrange import compiled, computed_torque_terms

    for m in (build_three_r_arm(rigid=True), build_three_r_arm(spatial=False, count=1)):
        for q, qd in _states(m, 3, seed=17):
            M, c, G, _ = compiled.terms(m, q, qd)
            t = m.dynamics(q, qd)
            assert _close(M, t.M) and _close(c, t.c) and _close(G, t.G)
            a1, b1 = computed_torque_terms(m, q, qd, jit=True)
            a0, b0 = computed_torque_terms(m, q, qd, jit=False)
            assert _close(a1, a0) and _close(b1, b0)


def test_ahead_of_time_and_njit_kernels_agree_with_the_numpy_path(controller_model):
    """Both compiled forms of the control kernel: the one in use (ahead-of-time module where it
    can be built) and numba's dispatcher."""
    from flexexu.reference.lagrange import compiled
    from flexexu.reference.lagrange._jit_kernels import control_kernel
    from flexexu.reference.lagrange.controller_terms import computed_torque_terms_numpy

    m = controller_model
    data = compiled.packed(m)
    kp, kv = np.diag([64.0, 50.0, 40.0]), 32.0 * np.eye(3)
    for q, qd in _states(m, 5, seed=19):
        x, ref = np.concatenate((q, qd)), np.concatenate((q[:3] + 0.1, qd[:3] - 0.2, q[:3]))
        a0, b0 = computed_torque_terms_numpy(m, q, qd)
        tau0 = a0 @ (ref[6:] + kp @ (ref[:3] - q[:3]) + kv @ (ref[3:6] - qd[:3])) + b0
        for kernel in (compiled._control(), control_kernel):
            res = kernel(x, ref, kp, kv, *data)  # (α row-major, β, τ, ok)
            a, b, tau, ok = res[:9].reshape(3, 3), res[9:12], res[12:15], res[15]
            assert ok == 1.0 and _close(a, a0) and _close(b, b0) and _close(tau, tau0)


def test_flexexu_jit_njit_selects_numbas_dispatcher(monkeypatch):
    from flexexu.reference.lagrange import compiled

    monkeypatch.setattr(compiled, "_CONTROL", [])
    monkeypatch.setenv("FLEXEXU_JIT", "njit")
    assert compiled.kernel_kind() == "njit"


def test_flexexu_jit_0_selects_the_numpy_path(monkeypatch):
    from flexexu.errors import InputError
    from flexexu.reference.lagrange.controller_terms import compiled_terms, jit_enabled

    monkeypatch.setenv("FLEXEXU_JIT", "0")
    assert not jit_enabled() and compiled_terms() is None
    assert LagrangeControllerModel(build_three_r_arm(count=1))._compiled is None
    assert compiled_terms(True) is not None  # an explicit argument wins
    monkeypatch.setenv("FLEXEXU_JIT", "1")
    assert jit_enabled() and compiled_terms() is not None
    with pytest.raises(InputError, match="jit"):
        jit_enabled("yes")


def test_the_ahead_of_time_kernel_loads_without_numba():
    """Where the kernel could be built ahead of time, a process loads it without importing
    numba (the point of building it: no 0.35 s numba start-up per process)."""
    import subprocess
    import sys

    from flexexu.reference.lagrange import compiled

    if compiled.kernel_kind() != "ahead-of-time":
        pytest.skip("no ahead-of-time kernel here (no C compiler?): the njit path runs")
    code = ("import sys; from flexexu.reference.lagrange import compiled; "
            "print(compiled.kernel_kind(), 'numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["ahead-of-time", "False"]


def test_a_failed_ahead_of_time_build_is_remembered_and_falls_back(tmp_path):
    """A build that fails (here: a module name no C compiler accepts) leaves a ``.failed``
    file with its output and returns None (then the njit path runs); it is not retried."""
    import importlib.machinery

    from flexexu.reference.lagrange import compiled

    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    assert compiled._build_and_load(tmp_path, "not-a-module-name", suffix) is None
    failed = tmp_path / "not-a-module-name.failed"
    assert failed.is_file() and failed.read_text()
    failed.write_text("kept")
    assert compiled._build_and_load(tmp_path, "not-a-module-name", suffix) is None
    assert failed.read_text() == "kept"


@pytest.mark.slow
def test_the_ahead_of_time_build_into_a_fresh_folder(tmp_path):
    """The whole first-use build (child process, numba.pycc, C compiler), ~10-15 s CPU."""
    import importlib.machinery

    from flexexu.reference.lagrange import compiled
    from flexexu.reference.lagrange._jit_kernels import control_kernel

    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    fn = compiled._build_and_load(tmp_path, "_flexexu_control_fresh", suffix)
    if fn is None:
        pytest.skip((tmp_path / "_flexexu_control_fresh.failed").read_text()[-500:])
    m = build_three_r_arm()
    for q, qd in _states(m, 3, seed=23):
        x, ref, k = np.concatenate((q, qd)), np.zeros(9), np.eye(3)
        aot = fn(x, ref, k, k, *compiled.packed(m))
        jit = control_kernel(x, ref, k, k, *compiled.packed(m))
        assert aot[-1] == jit[-1] == 1.0 and _close(aot, jit)
