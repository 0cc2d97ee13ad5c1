"""Benchmark suite: structure of the table and the JSON object in a minimal mode.

Benchmarks are not timed tests: nothing here asserts a speed, only that every row carries its
measurements and settings, that the verdicts follow from the measured values, and that the
CLI prints one JSON object.
"""

import json
import subprocess
import sys

import pytest

from flexexu import bench
from flexexu.cli import main

VERDICTS = {"met", "MISSED", "not measured"}


@pytest.fixture(scope="module")
def report():
    """Array (rigid, 2 elements, model and tuned profiles, 0.3 s) and controller terms."""
    return bench.run_benchmarks(repeats=1, groups=("array", "controller"), elements=(2,),
                                array_end_time=0.3, profiles=("model", "tuned"), calls=40)


def test_import_is_light():
    code = "import sys, flexexu.bench; print(sorted({'exudyn', 'scipy'} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True).stdout
    assert out.strip() == "[]"


def test_array_rows_carry_times_and_settings(report):
    keys = [r.key for r in report.rows if r.group == "array"]
    assert keys == ["array/rigid", "array/flexible-2-model", "array/flexible-2-tuned"]
    for r in report.rows:
        if r.group != "array":
            continue
        assert r.status == "ok", r.note
        assert r.simulated_time == 0.3
        assert len(r.wall_runs) == len(r.cpu_runs) == 1
        assert r.wall > 0 and r.cpu > 0
        assert r.speed == pytest.approx(0.3 / r.wall)
        for name in ("step", "relative_tolerance", "spectral_radius", "elements", "profile"):
            assert name in r.settings
        assert r.counters["steps"] >= 0.3 / r.settings["step"] - 1
    tuned = report.row("array/flexible-2-tuned")  # the previous defaults
    assert tuned.settings["step"] == 1e-3 and tuned.settings["relative_tolerance"] == 1e-6
    model = report.row("array/flexible-2-model")  # the parameter file's numerics
    assert model.settings["step"] == 2e-3 and model.settings["relative_tolerance"] == 1e-3
    assert report.row("array/rigid").settings["variant"] == "rigid"


def test_controller_rows_and_verdicts(report):
    ctl = [r for r in report.rows if r.group == "controller"]
    assert {r.case for r in ctl} >= {"law-amm2-spatial", "alpha-beta-amm2-spatial",
                                     "MCGK-amm2-spatial"}
    for r in ctl:
        assert r.us_per_call > 0 and r.cpu_us_per_call > 0
    by_name = {t.target.name: t for t in report.targets}
    assert set(by_name) == {t.name for t in bench.TARGETS}
    for t in report.targets:
        assert t.verdict in VERDICTS and t.cpu_verdict in VERDICTS
    # rows not run are "not measured", never a pass
    assert by_name["array_8_model"].verdict == "not measured"
    assert by_name["arm_case1"].verdict == "not measured"
    # the verdict is the comparison of the measured value with the limit
    t = by_name["controller_eval"]
    law = report.row("controller/law-amm2-spatial")
    assert t.value == law.us_per_call
    assert t.verdict == ("met" if law.us_per_call <= t.target.limit else "MISSED")


def test_report_text_and_json(report):
    text = bench.format_report(report)
    assert "array/flexible-2-tuned" in text and "sim/wall" in text
    assert "controller evaluation" in text and "verdict" in text
    data = json.loads(json.dumps(report.to_dict()))
    assert {"machine", "options", "rows", "targets", "wall_time_s"} <= set(data)
    row = next(r for r in data["rows"] if r["key"] == "array/flexible-2-model")
    for name in ("wall", "cpu", "speed", "cpu_speed", "settings", "counters", "results"):
        assert name in row


def test_cli_prints_one_json_object(capsys):
    rc = main(["bench", "--json", "--only", "array", "--elements", "2", "--end-time", "0.2",
               "--repeats", "1", "--profiles", "tuned"])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["key"] for r in data["rows"]] == ["array/rigid", "array/flexible-2-tuned"]


def test_bad_options():
    with pytest.raises(ValueError, match="nope"):
        bench.run_benchmarks(groups=("nope",))
    with pytest.raises(ValueError, match="profile"):
        bench.run_benchmarks(groups=("array",), profiles=("warp",))
    assert main(["bench", "--only", "nope"]) == 2


def test_child_run_measures_the_childs_cpu():
    from flexexu.bench.peers import child_run

    r = child_run([sys.executable, "-c",
                   "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.3: pass"])
    assert r["code"] == 0
    assert 0.25 <= r["cpu"] <= r["wall"] + 0.05  # a busy child: CPU ≈ its 0.3 s of work


def test_array_peer_is_the_same_model_and_numerics():
    # the raw-Exudyn peer (benchmarks/peer_array.py) and flexexu's runner solve the same array
    # with the same numerics: the same lock times, to 2e-7 s (a predicted landing step
    # shorter than 1e-7 s the runner extrapolates, the peer takes as a 1e-7 s step)
    import json

    from flexexu.bench.peers import peer_script
    from flexexu.mechanisms.solar_panel import load_parameters, run_panel

    script = peer_script("peer_array.py")
    if script is None:
        pytest.skip("benchmarks/ not present (installed wheel)")
    out = subprocess.run([sys.executable, str(script), "--elements", "2", "--end-time", "3.2",
                          "--json"], capture_output=True, text=True, check=True)
    peer = json.loads(out.stdout)["lock_times"]
    ours = run_panel(load_parameters(), "flexible", 2, end_time=3.2)
    assert peer["joint2"] == pytest.approx(ours.t_lock_joint2, abs=2e-7)
    assert peer["joint1"] == pytest.approx(ours.t_lock_joint1, abs=2e-7)
