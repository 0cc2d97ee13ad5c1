"""Input checks shared by the parameter dataclasses, the solvers and the command line.

Every check raises an :class:`~flexexu.errors.InputError` naming the parameter, the value and the
rule: a value of the wrong type (a bool, a string or None for a number, something that is not a
``Chain`` for a chain) is an :class:`~flexexu.errors.InputTypeError` (also a :class:`TypeError`),
NaN, infinity or a value out of range a plain InputError (a :class:`ValueError`). Counts and
end-time/step pairs are held to the limits of :mod:`flexexu.limits` before any work starts.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from flexexu.errors import InputError, InputTypeError
from flexexu.limits import MAX_STEPS, count_limit

__all__ = [
    "require_finite",
    "require_instance",
    "require_int_at_least",
    "require_nonnegative",
    "require_output_dir",
    "require_output_file",
    "require_positive",
    "require_steps",
]


def _type_name(value) -> str:
    return type(value).__name__


def require_finite(name: str, value: float) -> float:
    """``value`` as a finite float; a bool, string, None or other non-number is a type error."""
    if isinstance(value, (bool, str, bytes)) or value is None or not (
            hasattr(value, "__float__") or hasattr(value, "__index__")):
        raise InputTypeError(f"{name} = {value!r} must be a number, not {_type_name(value)}")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputTypeError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(v):
        raise InputError(f"{name} = {value!r} must be finite")
    return v


def require_positive(name: str, value: float) -> float:
    """``value`` as a finite float > 0."""
    v = require_finite(name, value)
    if v <= 0.0:
        raise InputError(f"{name} = {value!r} must be > 0")
    return v


def require_nonnegative(name: str, value: float) -> float:
    """``value`` as a finite float >= 0."""
    v = require_finite(name, value)
    if v < 0.0:
        raise InputError(f"{name} = {value!r} must be >= 0")
    return v


def require_int_at_least(name: str, value: int, minimum: int, maximum: int | None = None) -> int:
    """``value`` as an int in [minimum, maximum]; ``maximum`` defaults to the limit of the count
    called ``name`` in :data:`flexexu.limits.COUNT_LIMITS` (none for other names). A whole float (``4.0``) is accepted; a bool, None or string is a type error,
    NaN, a fraction or a value out of range a value error."""
    if isinstance(value, (bool, str, bytes)) or value is None or not (
            hasattr(value, "__index__") or hasattr(value, "__float__")):
        raise InputTypeError(f"{name} = {value!r} must be an integer >= {minimum}, not "
                             f"{_type_name(value)}")
    try:
        whole = int(value) == value
    except (TypeError, ValueError, OverflowError):
        whole = False
    if not whole or value < minimum:
        raise InputError(f"{name} = {value!r} must be an integer >= {minimum}")
    reason = ""
    if maximum is None and count_limit(name) is not None:
        maximum, what = count_limit(name)
        reason = f" ({what}; flexexu.limits)"
    if maximum is not None and value > maximum:
        raise InputError(f"{name} = {int(value)} is above the limit {maximum}{reason}")
    return int(value)


def require_steps(end_time: float, step: float, start: float = 0.0, end_name: str = "end_time",
                  step_name: str = "step", limit: int = MAX_STEPS) -> int:
    """Number of steps ``ceil((end_time − start)/step)`` of a run, checked against ``limit``
    (:data:`flexexu.limits.MAX_STEPS`) before anything is allocated; both times must be finite
    and > 0, and the run at least one step long (``end_time >= start + step``)."""
    t_end = require_positive(end_name, end_time)
    h = require_positive(step_name, step)
    span = t_end - require_finite("start time", start)
    if span <= 0.0:
        raise InputError(f"{end_name} = {end_time!r} must be > the start time {start!r} s")
    ratio = span / h
    if ratio < 1.0 - 1e-9:  # below one step the integrator would take a sub-normal step
        raise InputError(f"{end_name} = {t_end:g} s is shorter than one {step_name} "
                         f"({h:g} s) after the start {start:g} s; allowed: at least one step")
    if not ratio <= limit:
        raise InputError(f"{end_name} = {t_end:g} s with {step_name} = {h:g} s is {ratio:.3g} "
                         f"time steps, above the limit {limit} (flexexu.limits.MAX_STEPS)")
    return max(1, math.ceil(ratio - 1e-9))


def require_instance(name: str, value, types, what: str | None = None):
    """``value`` if it is an instance of ``types``, else an :class:`InputTypeError` naming it
    (``what`` describes the expected type, default the class names)."""
    if not isinstance(value, types):
        names = what or " or ".join(t.__name__ for t in (types if isinstance(types, tuple)
                                                          else (types,)))
        raise InputTypeError(f"{name} = {value!r:.60} must be a {names}, not {_type_name(value)}")
    return value


def _first_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _writable_parent(name: str, shown: str, path: Path) -> None:
    anc = _first_existing(path.parent)
    if not anc.is_dir():
        raise InputError(f"{name} = {shown!r}: {anc} is not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise InputError(f"{name} = {shown!r}: {anc} is not writable")


def require_output_dir(name: str, value) -> Path:
    """An output folder that can be created or written: not empty, not an existing file, with
    a writable first existing ancestor. Nothing is created."""
    shown = os.fspath(value) if isinstance(value, (str, os.PathLike)) else value
    if not isinstance(shown, str) or not shown.strip():
        raise InputError(f"{name} = {shown!r} must name a folder")
    path = Path(shown)
    if path.exists():
        if not path.is_dir():
            raise InputError(f"{name} = {shown!r} exists and is not a folder")
        if not os.access(path, os.W_OK | os.X_OK):
            raise InputError(f"{name} = {shown!r} is not writable")
        return path
    _writable_parent(name, shown, path)
    return path


def require_output_file(name: str, value) -> Path:
    """An output file that can be written: not empty, not an existing folder, with a writable
    first existing ancestor. Nothing is created."""
    shown = os.fspath(value) if isinstance(value, (str, os.PathLike)) else value
    if not isinstance(shown, str) or not shown.strip():
        raise InputError(f"{name} = {shown!r} must name a file")
    path = Path(shown)
    if path.is_dir() or shown.endswith(("/", os.sep)):
        raise InputError(f"{name} = {shown!r} is a folder; give a file name")
    if path.exists() and not os.access(path, os.W_OK):
        raise InputError(f"{name} = {shown!r} is not writable")
    _writable_parent(name, shown, path)
    return path
