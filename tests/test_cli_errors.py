"""The CLI's error standard, end to end through a subprocess: bad input gets exit code 2 and
ONE stderr line naming the parameter (no traceback, no progress line before it); a failed
solve gets exit code 1 and says so; ``-h`` prints help with exit code 0."""

import subprocess
import sys

import pytest

BEAM = ["--length", "1", "--rhoA", "0.331", "--EI", "1165.5"]


def run_cli(args, cwd):
    return subprocess.run([sys.executable, "-m", "flexexu.cli", *args], capture_output=True,
                          text=True, timeout=300, cwd=cwd)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("params")
    (d / "bad.toml").write_text("this is [not toml\n")
    (d / "neg_sp.toml").write_text("[link1]\nmass = -0.5\n")
    (d / "neg_arm.toml").write_text("link1_mass = -1.0\n")
    (d / "unk_sp.toml").write_text("[link1]\nbogus = 1.0\n")
    return d


@pytest.mark.parametrize("args, words", [
    # mechanism modes: q not finite, params a folder / not TOML / unknown key / negative mass
    (["modes", "--model", "three-r-arm", "--q", "nan,0,0"], ["q[0]", "nan", "finite"]),
    (["modes", "--model", "solar-panel", "--params", "{d}"], ["params", "cannot be read"]),
    (["modes", "--model", "three-r-arm", "--params", "{d}/bad.toml"], ["params", "not valid TOML"]),
    (["modes", "--model", "solar-panel", "--params", "{d}/unk_sp.toml"], ["bogus", "allowed"]),
    (["modes", "--model", "three-r-arm", "--params", "{d}/neg_arm.toml"], ["link1_mass", "-1.0"]),
    # a partial file is laid over the defaults (as in `run solar-panel`): the real error shows
    (["modes", "--model", "solar-panel", "--params", "{d}/neg_sp.toml"], ["[link1] mass", "-0.5"]),
    # link modes whose frequency scale under/overflows double precision (was: traceback / inf)
    (["modes", "--length", "1e-200", "--rhoA", "1", "--EI", "1"], ["length", "rescale"]),
    (["modes", "--length", "1", "--rhoA", "1e-300", "--EI", "1e300"], ["EI", "rescale"]),
    # run: the 3R arm checks its input before its progress header
    (["run", "three-r-arm", "--end-time", "-1"], ["end_time", "-1.0"]),
    (["run", "three-r-arm", "--end-time", "inf"], ["end_time", "inf", "finite"]),
    (["run", "three-r-arm", "--elements", "0"], ["elements", "0"]),
    (["run", "three-r-arm", "--step", "0"], ["step", "0.0"]),
    (["run", "solar-panel", "--end-time", "nan"], ["--end-time", "nan", "finite"]),
    # a run shorter than one step (was: Exudyn's solve failed on a sub-normal step, exit 1)
    (["run", "solar-panel", "--end-time", "5e-324"], ["end_time", "4.94066e-324", "one step"]),
    (["run", "solar-panel", "--params", "{d}/neg_sp.toml"], ["[link1] mass", "-0.5"]),
    (["run", "solar-panel", "--params", "{d}/bad.toml"], ["not valid TOML"]),
    (["run", "flexible-joint", "--end-time", "nan"], ["end_time", "nan"]),
    (["run", "flexible-joint", "--step", "0"], ["step", "0.0"]),
    (["run", "single-link", "--end-time", "-1"], ["end_time", "-1.0"]),
    # a step coarser than the first-mode period (was: numpy zero-size reduction)
    (["run", "single-link", "--step", "0.05", "--end-time", "0.6", "--period", "0"],
     ["step", "0.05", "first-mode period"]),
    # calibrate: every input checked before the scans start (was: 2 progress lines first;
    # --mass-scan 0 silently became 2, --rest-scan -1 silently meant no scan)
    (["calibrate", "solar-panel", "--lock-times", "-1", "2"], ["target lock time", "-1.0"]),
    (["calibrate", "solar-panel", "--mass-scan", "0"], ["mass_scan_points", "0", ">= 2"]),
    (["calibrate", "solar-panel", "--rest-scan", "-1"], ["rest_scan_points", "-1"]),
    (["calibrate", "solar-panel", "--frequencies", "2", "1"], ["target_hz", "increasing"]),
    (["calibrate", "solar-panel", "--params", "{d}/unk_sp.toml"], ["bogus"]),
    # an output folder that cannot be created (was: FileNotFoundError traceback)
    (["validate", "--out", "/proc/flexexu-no-such/out", "--only", "x"], ["/proc/flexexu-no-such"]),
    (["bench", "--end-time", "nan"], ["end_time", "nan"]),
    (["run", "nope"], ["model", "nope", "allowed"]),
])
def test_bad_input_exits_2_with_one_line(args, words, files, tmp_path):
    args = [a.replace("{d}", str(files)) for a in args]
    proc = run_cli(args, tmp_path)
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1, proc.stderr
    assert err[0].startswith("flexexu: error: ")
    for w in words:
        assert w in err[0], err[0]
    assert list(tmp_path.iterdir()) == []  # nothing written to cwd


@pytest.mark.parametrize("args, usage", [
    (["run", "-h"], "usage: flexexu run"),
    (["calibrate", "-h"], "usage: flexexu calibrate"),
    (["run", "solar-panel", "-h"], "usage: flexexu run solar-panel"),
    (["run", "flexible-joint", "-h"], "usage: flexexu run flexible-joint"),
    (["run", "single-link", "-h"], "usage: flexexu run single-link"),
    (["run", "three-r-arm", "-h"], "usage: flexexu run three-r-arm"),
    (["calibrate", "solar-panel", "-h"], "usage: flexexu calibrate solar-panel"),
    (["validate", "-h"], "usage: flexexu validate"),
    (["bench", "-h"], "usage: flexexu bench"),
])
def test_help_exits_0(args, usage, tmp_path):
    proc = run_cli(args, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(usage)
    assert proc.stderr == ""


def test_failed_solve_exits_1_and_says_so(tmp_path):
    # h = 0.3 s: Exudyn's solver gives up in the first steps (was: exit 0 with a summary)
    proc = run_cli(["run", "three-r-arm", "--step", "0.3", "--end-time", "1.5"], tmp_path)
    assert proc.returncode == 1, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("flexexu: failed: ") and "SolveDynamic" in last
    assert "Traceback" not in proc.stderr


def test_count_beyond_the_mesh_is_said(tmp_path):
    # 2 Hermite elements clamped: 4 bending DOFs, so at most 4 modes (fem_link_modes docstring)
    proc = run_cli(["modes", *BEAM, "--method", "fem", "--elements", "2", "--count", "9"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "# only 4 modes exist with 2 elements (--count 9)" in proc.stdout
