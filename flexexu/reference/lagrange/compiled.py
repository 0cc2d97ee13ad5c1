"""Compiled evaluation of a :class:`~flexexu.reference.lagrange.model.ChainModel`'s controller
terms: M, C q̇, G, the elastic and damping forces and from them the α, β of the stage-I
computed-torque law of Ghosal (2010), Lecture 3 ('Model-based control for trajectory
following').

The formulas are those of the numpy implementation (the reference: ``ChainModel.dynamics``,
``elastic_forces``, ``damping_forces`` and :func:`~flexexu.reference.lagrange.controller_terms.
computed_torque_terms`), written as loops over frames, coordinate screws and virtual
particles and compiled with numba: the frame poses (extended D-H with the foreshortening of
a stiffened model), the coordinate screws ``Tbar_k``, ``W_k`` and their rates, for every
particle its Jacobian ``J_p`` (3, N), its velocity ``ṗ = J_p q̇`` and its bias acceleration
``J̇_p q̇``, accumulated into

    M = Σ σ J_pᵀ J_p (+ rotor inertias),   C q̇ = Σ σ J_pᵀ (J̇_p q̇),   G = −Σ σ z0 J_pᵀ g,

the forces ``h = C q̇ + G + K (q − rest) + f_κ(q) + D q̇`` (``f_κ`` the exact-curvature
term of a stiffened model) and, with the Cholesky factor ``L`` of ``Mff`` and
``Y = L⁻¹ Mrf``, ``α = Mrr − YᵀY``, ``β = h_r − Yᵀ L⁻¹ h_f``. The full C matrix is never
formed. Results equal the numpy path to round-off (``tests/test_controller_fast_path.py``).

A model is packed into plain arrays once (:func:`packed`, cached on the model); the kernels
(:mod:`flexexu.reference.lagrange._jit_kernels`) take only arrays. Which compiled code runs:

1. the control kernel built ahead of time as a small extension module (``numba.pycc``, built
   once per installation in a child process — seconds of CPU, needs a C compiler — and kept in the
   package's ``__pycache__`` or, if that is not writable, ``~/.cache/flexexu``; file named by a
   hash of the kernels' source, numba and Python): later processes load it without importing numba;
2. if that cannot be built (remembered in a ``.failed`` file beside it, holding the build's
   output; delete it to try again), numba's just-in-time dispatcher (``cache=True``): each
   process then pays for importing numba and loading its cached code (the README's benchmark
   section gives the numbers).

``FLEXEXU_JIT=njit`` skips 1; ``FLEXEXU_JIT=0`` (see
:func:`flexexu.reference.lagrange.controller_terms.compiled_terms`) selects the numpy path.
This module imports neither numba nor a kernel until one is needed.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.metadata
import importlib.util
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["alpha_beta", "computed_torque", "kernel_kind", "packed", "terms"]

_CONTROL: list = []  # [callable, kind]: the control kernel chosen on first use

# column indices of the per-coordinate tables
_CI_T_FRAME, _CI_T_COL, _CI_W_FRAME, _CI_W_COL, _CI_P_FRAME, _CI_SHORT_FRAME = range(6)
_CF_T_AMP, _CF_W_AMP, _CF_TIP_VALUE, _CF_TIP_SLOPE, _CF_ROTOR, _CF_REST = range(6)


def packed(model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The arrays of ``model`` the kernels take (built once, cached on the model): the tables
    of :func:`_tables_of` in one float64 and one int64 array, and (17, 4) int64 rows (offset,
    shape) of each table."""
    data = model.__dict__.get("_jit_packed")
    if data is None:
        data = _blobs(_tables_of(model))
        model.__dict__["_jit_packed"] = data
    return data


def _blobs(tables) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    hd = np.zeros((len(tables), 4), dtype=np.int64)
    parts: dict = {"f": [], "i": []}
    size = {"f": 0, "i": 0}
    for k, t in enumerate(tables):
        kind = "i" if t.dtype.kind == "i" else "f"
        hd[k, 0] = size[kind]
        hd[k, 1 : 1 + t.ndim] = t.shape
        parts[kind].append(t.ravel())
        size[kind] += t.size
    fb = np.concatenate(parts["f"]).astype(np.float64)
    ib = np.concatenate(parts["i"]).astype(np.int64)
    return fb, ib, hd


def _tables_of(model) -> tuple:
    """The model's tables in the order the kernels read them (``_jit_kernels._tables``)."""
    from flexexu.reference.lagrange.kinematics import _JointStep

    kin = model.kinematics
    n, P = model.n, model.n_particles
    steps = kin.steps
    SI = np.full((len(steps), 7), -1, dtype=np.int64)
    SF = np.zeros((len(steps), 18))
    CF = np.zeros((n, 6))
    for s, st in enumerate(steps):
        SI[s, 1], SI[s, 2] = st.parent, st.child
        if isinstance(st, _JointStep):
            SI[s, 0], SI[s, 3], SI[s, 4] = 0, st.index, int(st.revolute)
            SF[s, 0], SF[s, 1], SF[s, 2] = st.offset, st.cos_alpha, st.sin_alpha
            SF[s, 3:6] = st.pos_tuple
            SF[s, 6:15] = st.rot_tuple
            SF[s, 15:18] = st.axis_tuple
        else:
            SI[s, 0], SI[s, 3], SI[s, 4] = 1, st.v.start, st.v.stop
            if st.w is not None:
                SI[s, 5], SI[s, 6] = st.w.start, st.w.stop
                CF[st.w, _CF_TIP_VALUE], CF[st.w, _CF_TIP_SLOPE] = st.tw, st.sw
            SF[s, 0] = st.length
            CF[st.v, _CF_TIP_VALUE], CF[st.v, _CF_TIP_SLOPE] = st.tv, st.sv
    ix = kin._screw_index
    CI = np.full((n, 6), -1, dtype=np.int64)
    CI[:, _CI_T_FRAME], CI[:, _CI_T_COL] = ix.t_frame, ix.t_col
    CI[:, _CI_W_FRAME], CI[:, _CI_W_COL] = ix.w_frame, ix.w_col
    CI[:, _CI_P_FRAME] = ix.p_frame
    CF[:, _CF_T_AMP], CF[:, _CF_W_AMP] = ix.t_amp, ix.w_amp
    CF[:, _CF_ROTOR], CF[:, _CF_REST] = model._rotor, model.rest
    NN = np.zeros((3, n, n))  # H(ℓ) (block diagonal), K, D
    if kin._short_cols is not None:
        CI[kin._short_cols, _CI_SHORT_FRAME] = kin._short_frame
        NN[0][kin._short_cols] = kin._h_rows
    NN[1], NN[2] = model.K, model.damping_matrix
    n_own = model._n_own
    # particle tables: frame, own coordinates [o0, o1) (of its beam); sigma, z0, x, y, z
    PI = np.zeros((P, 4), dtype=np.int64)
    PI[:, 0] = model._frame_of
    PF = np.column_stack([model._sigma, model._z0, model._x]) if P else np.zeros((0, 5))
    coef = np.ascontiguousarray(model._coef) if n_own else np.zeros((P, 0))
    HC = np.zeros((P, n_own, n_own)) if model._hcoef is None else np.ascontiguousarray(model._hcoef)
    OI = np.zeros((n_own, 3), dtype=np.int64)
    if n_own:
        OI[:, 0], OI[:, 1], OI[:, 2] = model._own_cols, model._own_frame, model._own_dir
        for p in range(P):
            nz = np.flatnonzero(coef[p] != 0.0)
            if model._hcoef is not None:
                nz = np.union1d(nz, np.flatnonzero(np.any(HC[p] != 0.0, axis=1)))
            if len(nz):
                PI[p, 1], PI[p, 2] = nz[0], nz[-1] + 1
    PC = np.zeros((P, n), dtype=np.int64)
    for p in range(P):
        moved = kin.ancestry[PI[p, 0]] != 0.0
        moved[OI[PI[p, 1] : PI[p, 2], 0]] = True
        cols = np.flatnonzero(moved)
        PI[p, 3] = len(cols)
        PC[p, : len(cols)] = cols
    if model._curvature is not None:
        wei, d1, d2 = model._curvature
        D12 = np.ascontiguousarray(np.stack([d1, d2]))
        CR = np.zeros((len(wei), 2), dtype=np.int64)
        for i in range(len(wei)):
            nz = np.flatnonzero((d1[i] != 0.0) | (d2[i] != 0.0))
            if len(nz):
                CR[i] = nz[0], nz[-1] + 1
        wei = np.ascontiguousarray(wei, dtype=float)
    else:
        wei, D12, CR = np.zeros(0), np.zeros((2, 0, n)), np.zeros((0, 2), dtype=np.int64)
    flags = np.array([model.nr, kin.n_frames, int(kin._short_cols is not None),
                      int(model._has_damping), int(model._has_gravity)], dtype=np.int64)
    grav = np.array(model._gravity, dtype=float)
    anc = np.ascontiguousarray(kin.ancestry, dtype=float)
    return (SI, SF, CI, CF, NN, anc, PI, PC, PF, coef, HC, OI, wei, D12, CR, grav, flags)


def terms(model, q, qd) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Compiled ``M`` (N, N), ``C q̇`` (N,), ``G`` (N,) and the elastic plus damping forces
    ``K (q − rest) + f_κ(q) + D q̇`` (N,) of ``model`` at (q, q̇) (array_like (N,))."""
    from flexexu.reference.lagrange._jit_kernels import terms_kernel

    x = np.concatenate((q, qd), dtype=float)
    return terms_kernel(x, *packed(model))


def alpha_beta(model, qr, qr_dot, qf, qf_dot):
    """Compiled α (n_r, n_r) and β (n_r,) of the computed-torque law at the state, or None
    if ``Mff`` is not positive definite (the caller then takes the numpy path).

    ``qr``, ``qr_dot`` (n_r,) and ``qf``, ``qf_dot`` (n_f,): float arrays."""
    # the state and reference go in as one new array each: every call has the same argument
    # types (read-only or strided inputs would each need their own compiled specialisation)
    x = np.concatenate((qr, qf, qr_dot, qf_dot), dtype=float)
    ref, gains = _zero_reference(model)
    res = _control()(x, ref, gains, gains, *packed(model))
    nr = model.nr
    return (res[: nr * nr].reshape(nr, nr), res[nr * nr : nr * nr + nr]) if res[-1] else None


def computed_torque(model, qr, qr_dot, qf, qf_dot, q_des, qd_des, qdd_des, kp, kv):
    """Compiled stage-I torque ``τ = α (q̈_d + Kp (q_d − q_r) + Kv (q̇_d − q̇_r)) + β`` (n_r,)
    [N m or N], or None if ``Mff`` is not positive definite.

    State as :func:`alpha_beta`; desired joints, rates and accelerations (n_r,) and the gains
    ``kp``, ``kv`` as (n_r, n_r) float matrices (C order)."""
    x = np.concatenate((qr, qf, qr_dot, qf_dot), dtype=float)
    ref = np.concatenate((q_des, qd_des, qdd_des), dtype=float)
    kp = np.ascontiguousarray(kp, dtype=float)  # no copy for the controller's own gains
    kv = np.ascontiguousarray(kv, dtype=float)
    res = _control()(x, ref, kp, kv, *packed(model))
    nr = model.nr
    return res[nr * nr + nr : -1] if res[-1] else None


def _zero_reference(model) -> tuple[np.ndarray, np.ndarray]:
    z = model.__dict__.get("_jit_zero_reference")
    if z is None:
        z = (np.zeros(3 * model.nr), np.zeros((model.nr, model.nr)))
        model.__dict__["_jit_zero_reference"] = z
    return z


def kernel_kind() -> str:
    """Which control kernel runs: ``"ahead-of-time"`` or ``"njit"`` (chosen on first use)."""
    _control()
    return _CONTROL[1]


def _control():
    if not _CONTROL:
        fn = None
        if os.environ.get("FLEXEXU_JIT", "").strip().lower() != "njit":
            fn = _ahead_of_time_kernel()
        if fn is not None:
            _CONTROL[:] = [fn, "ahead-of-time"]
        else:
            from flexexu.reference.lagrange._jit_kernels import control_kernel

            _CONTROL[:] = [control_kernel, "njit"]
    return _CONTROL[0]


def _aot_name() -> str:
    """Module name of the ahead-of-time kernel: a hash of what the build depends on."""
    src = Path(__file__).with_name("_jit_kernels.py").read_bytes()
    try:
        numba_version = importlib.metadata.version("numba")
    except importlib.metadata.PackageNotFoundError:
        numba_version = "none"
    key = b"|".join([src, numba_version.encode(), sys.version.encode(),
                     platform.machine().encode(), np.__version__.encode()])
    return "_flexexu_control_" + hashlib.sha256(key).hexdigest()[:16]


def _aot_dirs() -> list[Path]:
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "flexexu"
    return [Path(__file__).with_name("__pycache__"), cache]


def _ahead_of_time_kernel():
    """The ``control`` function of the ahead-of-time module: loaded, or built first (in a child
    process, under a file lock); None if it cannot be built (no compiler, no numba.pycc)."""
    name = _aot_name()
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    for folder in _aot_dirs():
        path = folder / (name + suffix)
        if path.is_file():
            kernel = _load(name, path)
            if kernel is not None:
                return kernel
    for folder in _aot_dirs():
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if not os.access(folder, os.W_OK):
                continue
            return _build_and_load(folder, name, suffix)
        except OSError:
            continue
    return None


def _build_and_load(folder: Path, name: str, suffix: str):
    path, failed = folder / (name + suffix), folder / (name + ".failed")
    with open(folder / (name + ".lock"), "w") as lock:
        try:
            import fcntl

            fcntl.flock(lock, fcntl.LOCK_EX)  # one build at a time; the others wait and load
        except ImportError:  # no fcntl (Windows): concurrent builds replace atomically
            pass
        if not path.is_file() and not failed.is_file():
            if sys.stderr is not None and sys.stderr.isatty():  # as progress lines: terminals only
                print("flexexu: compiling the model-based controller's kernel once for this "
                      f"installation (about 15 s of CPU) into {folder}", file=sys.stderr, flush=True)
            with tempfile.TemporaryDirectory(dir=folder) as tmp:
                root = str(Path(__file__).resolve().parents[3])  # the folder holding flexexu/
                env = dict(os.environ, PYTHONWARNINGS="ignore",
                           PYTHONPATH=os.pathsep.join(filter(None, [root, os.environ.get(
                               "PYTHONPATH")])))
                cmd = [sys.executable, "-m", "flexexu.reference.lagrange._jit_kernels", tmp, name]
                try:
                    run = subprocess.run(cmd, check=False, capture_output=True, text=True,
                                         env=env, timeout=1800)
                    log = run.stdout[-2000:] + run.stderr[-4000:]
                    ok = run.returncode == 0
                except subprocess.TimeoutExpired:  # a slow machine: try again next time
                    return None
                except (subprocess.SubprocessError, OSError) as exc:
                    log, ok = str(exc), False
                built = Path(tmp) / (name + suffix)
                if ok and built.is_file():
                    os.replace(built, path)
                else:  # remembered: later processes go straight to the njit path
                    failed.write_text(log or "build failed")
    return _load(name, path) if path.is_file() else None


def _load(name: str, path: Path):
    try:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module.control
    except (ImportError, OSError, AttributeError):
        return None
