"""Imported by the fork server of :func:`flexexu.analysis.robustness.simulation_sweep`: warms
that one process so that every worker forked from it starts ready.

Importing this module imports what :func:`~flexexu.analysis.robustness.hold_growth` uses
(numpy, scipy.optimize, Exudyn, the controller and plant modules) and runs one 20-ms hold, so
the one-off costs of a first case — lazy imports, compiled or cached controller terms, Exudyn's
first solve — are paid once in the fork server instead of in every worker. The hold runs with
one BLAS thread (``threadpoolctl``): the fork server forks its workers from a process whose
BLAS threads never ran, as with the plain imports. A failure here only costs the warm-up (the
workers then pay the first-case costs themselves). Nothing imports this module but the fork
server, and importing it anywhere else is harmless (one short simulation).
"""

from __future__ import annotations


def warm_up() -> bool:
    """Run one 20-ms :func:`~flexexu.analysis.robustness.hold_growth`; True if it ran."""
    try:
        from threadpoolctl import threadpool_limits

        from flexexu.analysis.robustness import hold_growth

        with threadpool_limits(limits=1, user_api="blas"):
            hold_growth({"stiffness_factor": 1.0, "duration": 0.02})
        return True
    except Exception:  # the warm-up is an optimisation only
        return False


WARM = warm_up()
"""Whether the warm-up at import ran."""
