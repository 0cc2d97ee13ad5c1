"""Parallel sweeps (:func:`flexexu.plant.spatial.parameter_variation`): the calling process and
its workers share the cases, and the results are those of the serial run, bit for bit."""

import os
import time

import pytest

from flexexu.analysis.robustness import hold_growth, simulation_sweep, start_sweep_workers
from flexexu.bench.peers import ideal_speedup
from flexexu.errors import InputError
from flexexu.plant.spatial_run import parameter_variation, start_worker_server


def _pid_case(parameters):
    """A case that reports who ran it (module level: the workers import it)."""
    time.sleep(0.15)
    return os.getpid(), parameters["x"] ** 2 + parameters["functionData"]["offset"]


def _failing_case(parameters):
    if parameters["x"] == 2:
        raise InputError("x = 2 is refused")
    return parameters["x"]


def _outcome(results):
    # repr: equal strings are equal bits (and NaN compares equal to NaN)
    return [repr((r.stiffness_factor, r.growth_rate, r.diverged, r.end_time)) for r in results]


def test_parallel_sweep_equals_serial_bit_for_bit():
    # the same hold_growth on the same inputs: a case run in the worker or in this process
    # gives exactly the serial number (no tolerance: the same deterministic computation)
    start_sweep_workers(wait=True)  # so that the worker surely takes cases
    factors = (0.9, 1.1, 1.25)
    serial = simulation_sweep(factors, processes=1, duration=0.3)
    parallel = simulation_sweep(factors, processes=2, duration=0.3)
    assert _outcome(parallel) == _outcome(serial)
    assert [r.stiffness_factor for r in parallel] == list(factors)
    one = hold_growth({"stiffness_factor": 1.1, "duration": 0.3})
    assert _outcome([one]) == _outcome(serial[1:2])


def test_both_processes_take_cases_in_grid_order():
    assert start_worker_server(wait=True) is True  # the fork server is up before the cases
    xs = list(range(8))
    out = parameter_variation(_pid_case, {"x": xs}, processes=2, function_data={"offset": 1})
    assert [v for _, v in out] == [x * x + 1 for x in xs]  # in the order of the grid
    pids = {p for p, _ in out}
    assert os.getpid() in pids  # this process computes too
    assert len(pids) == 2  # and one worker (8 x 0.15 s: it is up long before the end)


def test_serial_and_single_case_run_here():
    out = parameter_variation(_pid_case, {"x": [3]}, processes=2, function_data={"offset": 0})
    assert out == [(os.getpid(), 9)]
    out = parameter_variation(_pid_case, {"x": [1, 2]}, processes=1, function_data={"offset": 0})
    assert [p for p, _ in out] == [os.getpid()] * 2
    assert parameter_variation(_pid_case, {"x": []}, processes=2) == []


def test_an_error_in_a_case_is_raised():
    with pytest.raises(InputError, match="x = 2"):
        parameter_variation(_failing_case, {"x": [0, 1, 2, 3]}, processes=2)


def test_bad_grid():
    with pytest.raises(InputError, match="exactly one"):
        parameter_variation(_pid_case, {"x": [1], "y": [2]})
    with pytest.raises(InputError, match="processes"):
        parameter_variation(_pid_case, {"x": [1]}, processes=0)


def test_ideal_speedup_given_the_load():
    # idle 2 cores: 2 processes are 2x one; 2 other runnable processes: one gets 2/3 of a
    # core, two get 2 x 2/4 = 1 core -> 1.5x; one core: no speed-up at all
    assert ideal_speedup(2, 2, 0.0) == pytest.approx(2.0)
    assert ideal_speedup(2, 2, 2.0) == pytest.approx(1.5)
    assert ideal_speedup(2, 1, 0.0) == pytest.approx(1.0)


def test_parallel_capacity_is_a_positive_ratio():
    # a measurement, not a speed: two busy loops deliver at most 2x the work per wall second
    # of one on this 2-core machine (10 % for timer noise), and at least a tenth of it even
    # when other jobs take both cores
    from flexexu.bench.peers import parallel_capacity

    c = parallel_capacity(loops=300_000)
    assert 0.1 < c <= 2.2
