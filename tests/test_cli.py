"""The dynmodels command."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import dynmodels
from dynmodels import Trajectory, cli


def test_list_shows_every_plant(capsys):
    assert cli.main(["list"]) == 0
    out = capsys.readouterr().out
    for name in dynmodels.names():
        assert name in out
    assert "Example 1.3" in out and "(1.33)" in out and "T_theta, F_r" in out
    assert cli.main(["list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["plant"] for r in rows] == list(dynmodels.names())


def test_check_table_and_json(capsys):
    assert cli.main(["check", "pendulum", "two_mass_spring"]) == 0
    out = capsys.readouterr().out
    assert "order RK4" in out and "pass" in out and "FAIL" not in out
    assert cli.main(["check", "pendulum", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {r["check"] for r in rows} >= {"derivatives", "trajectory", "order RK4", "order EULER", "energy"}
    assert all(r["passed"] for r in rows)


def test_check_fails_with_non_zero_status(monkeypatch, capsys):
    monkeypatch.setattr(dynmodels.plants.plant_class("pendulum"), "trajectory_tol", 1e-15)
    assert cli.main(["check", "pendulum"]) == 1
    captured = capsys.readouterr()
    assert "FAIL" in captured.out and "FAILED" in captured.err


def test_check_unknown_name(capsys):
    assert cli.main(["check", "pendulm"]) == 2
    assert "did you mean 'pendulum'" in capsys.readouterr().err


@pytest.mark.parametrize("suffix", ["csv", "npz"])
def test_simulate_writes_the_file(tmp_path, suffix):
    out = tmp_path / f"run.{suffix}"
    assert cli.main(["simulate", "pendulum", "--t-final", "2", "--x0", "0.5,0", "--param", "l=1",
                     "--out", str(out)]) == 0
    run = Trajectory.load(out)
    assert run.x.shape == (201, 2) and run.meta["params"]["l"] == 1.0
    expected = dynmodels.load("pendulum", l=1.0).simulate(x0=[0.5, 0], t_final=2.0)
    np.testing.assert_array_equal(run.x, expected.x)


def test_simulate_reference_and_preset(tmp_path):
    out = tmp_path / "ref.npz"
    assert cli.main(["simulate", "cartpole", "--preset", "frictionless", "--t-final", "1",
                     "--reference", "--out", str(out)]) == 0
    run = Trajectory.load(out)
    assert run.source == "reference" and run.meta["preset"] == "frictionless"


@pytest.mark.parametrize("args, message", [
    (["--param", "l=-1"], "parameter 'l'"),
    (["--param", "length=1"], "unknown parameter 'length'"),
    (["--param", "l"], "--param must be NAME=VALUE"),
    (["--x0", "1,2,3"], "x0 must have shape (2,)"),
    (["--x0", "a,b"], "--x0 must be numbers"),
    (["--dt", "0"], "dt must be a finite number > 0"),
])
def test_simulate_bad_input_writes_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "run.csv"
    assert cli.main(["simulate", "pendulum", "--t-final", "1", *args, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


def test_simulate_failed_run_keeps_no_file(tmp_path, capsys):
    out = tmp_path / "run.npz"
    assert cli.main(["simulate", "quarter_car", "--t-final", "20", "--dt", "0.05", "--x0", "0.01,0,0,0",
                     "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "unstable" in err or "stability limit" in err  # MuJoCo's warning, or the step check before it
    assert os.listdir(tmp_path) == []


def test_console_script_runs():
    exe = os.path.join(os.path.dirname(sys.executable), "dynmodels")
    done = subprocess.run([exe, "list"], capture_output=True, text=True, check=True)
    assert "pendulum" in done.stdout


@pytest.mark.parametrize("args, message", [
    (["--t-final", "1e400"], "--t-final must be a finite number > 0, got '1e400'"),
    (["--t-final", "inf"], "--t-final must be a finite number > 0, got 'inf'"),
    (["--t-final", "nan"], "--t-final must be a finite number > 0, got 'nan'"),
    (["--t-final", "-1"], "--t-final must be a finite number > 0, got '-1'"),
    (["--t-final", "1", "--dt", "1e400"], "--dt must be a finite number > 0, got '1e400'"),
    (["--t-final", "1", "--dt", "nan"], "--dt must be a finite number > 0, got 'nan'"),
    (["--t-final", "1e12"], "shorten --t-final or raise --dt"),
])
def test_simulate_huge_and_non_finite_numbers(tmp_path, capsys, args, message):
    out = tmp_path / "run.csv"
    assert cli.main(["simulate", "pendulum", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dynmodels simulate: error: ") and message in err and err.count("\n") == 1, err
    assert os.listdir(tmp_path) == []


def test_non_numbers_are_argparse_errors_without_traceback(capsys):
    with pytest.raises(SystemExit) as done:
        cli.main(["simulate", "pendulum", "--t-final", "soon", "--out", "x.csv"])
    assert done.value.code == 2
    err = capsys.readouterr().err
    assert "argument --t-final: must be a number, got 'soon'" in err and "Traceback" not in err


def test_console_one_line_error_and_status_2(tmp_path):
    exe = os.path.join(os.path.dirname(sys.executable), "dynmodels")
    done = subprocess.run([exe, "simulate", "pendulum", "--t-final", "1e400", "--out", str(tmp_path / "r.csv")],
                          capture_output=True, text=True)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == "dynmodels simulate: error: --t-final must be a finite number > 0, got '1e400'\n"


def test_main_restores_the_sigterm_handler(tmp_path, capsys):
    import signal

    before = signal.getsignal(signal.SIGTERM)
    assert cli.main(["list"]) == 0
    assert cli.main(["simulate", "pendulum", "--t-final", "nan", "--out", str(tmp_path / "r.csv")]) == 2
    assert signal.getsignal(signal.SIGTERM) is before
