"""Root of a scalar function in a sign-changing bracket by Brent's method, in plain Python.

Brent, R. P. (1973), *Algorithms for Minimization without Derivatives*, ch. 4: inverse
quadratic interpolation or secant steps, safeguarded by bisection, so the bracket shrinks at
least as fast as bisection and the convergence is superlinear for a simple root. The step
rules are those of SciPy's ``brentq`` (whose C code follows Brent), so the roots agree with
it; the module exists so that the clamped–mass frequency equation needs no ``scipy.optimize``
import (which would dominate a short run's start-up).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from flexexu.errors import InputError, SolverError

__all__ = ["brent_root"]


def brent_root(f: Callable[[float], float], a: float, b: float, xtol: float = 2e-12,
               rtol: float = 8.881784197001252e-16, maxiter: int = 100) -> float:
    """A root of ``f`` in [a, b], where f(a) and f(b) differ in sign.

    Parameters
    ----------
    f : callable
        ``f(x) -> float``.
    a, b : float
        The bracket.
    xtol, rtol : float
        The root is returned when the bracket's half width is below ``(xtol + rtol |x|) / 2``.
    maxiter : int
        Function evaluations allowed after the two end points.

    Returns
    -------
    float

    Raises
    ------
    InputError
        If f(a) and f(b) have the same sign (no bracket).
    SolverError
        If ``maxiter`` evaluations do not converge.
    """
    xpre, xcur = float(a), float(b)
    fpre, fcur = float(f(xpre)), float(f(xcur))
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise InputError(f"f(a) = {fpre:g} and f(b) = {fcur:g} at [a, b] = [{a:g}, {b:g}] "
                         "must differ in sign")
    xblk = fblk = spre = scur = 0.0
    for _ in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre  # the root lies between xcur and xblk
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):  # keep the better point as xcur
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = 0.5 * (xtol + rtol * abs(xcur))
        sbis = 0.5 * (xblk - xcur)
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # secant
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # inverse quadratic interpolation
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry  # accept the interpolated step
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = float(f(xcur))
    raise SolverError(f"Brent's method did not converge in {maxiter} evaluations on "
                      f"[{a:g}, {b:g}] (last x = {xcur!r})")
