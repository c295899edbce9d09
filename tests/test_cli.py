"""The dynmodels command."""

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import dynmodels
from dynmodels import Trajectory, check, cli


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
    monkeypatch.setattr(check.spec_class(dynmodels.plants.plant_class("pendulum")), "trajectory_tol", 1e-15)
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


# --- dynmodels info ---------------------------------------------------------------------------------
def _cameras(plant):
    """The camera names of the plant's compiled model (none for a scipy plant)."""
    if not isinstance(plant, dynmodels.MujocoPlant):
        return []
    return [plant.model.camera(i).name for i in range(plant.model.ncam)]


def test_info_json_is_the_registry(name, capsys):
    from dynmodels import sim, suite

    assert cli.main(["info", name, "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    plant = dynmodels.load(name)
    assert (info["plant"], info["title"], info["section"], info["equations"]) == \
        (name, plant.title, plant.section, plant.equations)
    assert info["states"] == list(plant.states) and info["inputs"] == list(plant.inputs)
    assert info["outputs"] == (None if plant.outputs is None else list(plant.outputs))
    assert [(p["name"], p["default"], p["unit"], p["range"], p["doc"], p["source"]) for p in info["parameters"]] \
        == [(p.name, p.default, p.unit, p.range, p.doc, p.source) for p in plant.parameters]
    assert info["presets"] == {k: dict(v) for k, v in plant.presets.items()}
    assert [c["name"] for c in info["cameras"]] == _cameras(plant)
    assert info["figures"] == dict(plant.figures)
    assert info["x0"] == plant.x0.tolist() and info["t_final"] == plant.t_final and info["dt"] == plant.dt
    mujoco_plant = isinstance(plant, dynmodels.MujocoPlant)
    assert info["kind"] == ("mujoco" if mujoco_plant else "scipy")
    if mujoco_plant:
        assert (sim.mjcf_dir() / info["mjcf"]).is_file() and info["integrator"]
    tasks = sorted(t for domain, t in suite.ALL_TASKS if domain == name)
    assert [t["name"] for t in info["tasks"]] == tasks
    for task in info["tasks"]:
        assert task["tags"] == [tag for tag, pairs in suite.TASKS_BY_TAG.items() if (name, task["name"]) in pairs]
    if tasks:
        assert info["tasks_note"] is None
    elif mujoco_plant:  # without a domain: suite.without_domain() says why (tests/test_suite.py)
        assert info["tasks_note"] == suite.without_domain()[name]
    else:
        assert "scipy" in info["tasks_note"]


def _columns(header: str, line: str) -> dict[str, str]:
    """A row of an aligned table cut at the header's column starts."""
    starts = [m.start() for m in re.finditer(r"\S+", header)]
    cuts = starts[1:] + [None]
    return {h: line[a:b].strip() for h, a, b in zip(header.split(), starts, cuts)}


def test_info_text_shows_everything_aligned(name, capsys):
    assert cli.main(["info", name]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    plant = dynmodels.load(name)
    assert lines[0] == f"{name}: {plant.title}"
    facts = dict(ln.split(None, 1) for ln in lines[1:lines.index("")] if not ln.startswith("truth model"))
    assert facts["book"] == plant.section and facts["equations"] == plant.equations
    assert facts["states"] == ", ".join(plant.states) and facts["inputs"] == (", ".join(plant.inputs) or "none")
    header = next(i for i, ln in enumerate(lines) if ln.split()[:3] == ["name", "default", "unit"])
    rows = lines[header + 2:header + 2 + len(plant.parameters)]
    for p, row in zip(plant.parameters, rows):
        cells = _columns(lines[header], row)
        assert (cells["name"], float(cells["default"]), cells["unit"], cells["what"], cells["source"]) == \
            (p.name, p.default, p.unit, p.doc, p.source), row
    for preset, values in plant.presets.items():
        assert any(ln.split()[:1] == [preset] and all(f"{k} = " in ln for k in values) for ln in lines), preset
    for camera in _cameras(plant):
        assert any(ln.split()[:1] == [camera] for ln in lines), camera
    if not _cameras(plant):
        assert any(ln.startswith("cameras: none") for ln in lines)
    for figure in plant.figures:
        assert any(ln.split()[:1] == [figure] for ln in lines), figure
    slip = r"(?<![\d.])\b1 (checks|parameters|presets|cameras|tasks|figures|plants|states|inputs|outputs)\b"
    assert re.search(slip, out) is None, out  # no "1 presets"


def test_info_unknown_name(capsys):
    assert cli.main(["info", "cartpol"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("dynmodels info: error: unknown plant 'cartpol' (did you mean 'cartpole'")


@pytest.mark.parametrize("failed, total, message", [(1, 1, "1 of 1 check FAILED"), (1, 3, "1 of 3 checks FAILED")])
def test_check_failure_count_grammar(monkeypatch, capsys, failed, total, message):
    from types import SimpleNamespace

    results = [SimpleNamespace(passed=i >= failed) for i in range(total)]
    monkeypatch.setattr(check, "cross_check", lambda plant: results)
    monkeypatch.setattr(check, "table", lambda rs: "table")
    monkeypatch.setattr(cli, "load", lambda name: None)
    assert cli.main(["check", "pendulum"]) == 1
    assert capsys.readouterr().err.endswith(f"\n{message}\n")


def test_plural():
    assert [cli.docs.plural(n, "check") for n in (0, 1, 2)] == ["0 checks", "1 check", "2 checks"]
    assert cli.docs.plural(1, "mass", "masses") == "1 mass" and cli.docs.plural(2, "mass", "masses") == "2 masses"


def test_baselines_command_scores_each_policy(capsys):
    assert cli.main(["baselines", "--tasks", "mass_spring_damper", "--seeds", "2", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["task"], r["policy"]) for r in rows] == [("hold", "baseline"), ("hold", "zero"), ("hold", "random")]
    assert all(r["episodes"] == 2 and 0 <= r["mean"] <= 1 for r in rows)
    assert rows[0]["mean"] > 0.7 and rows[1]["mean"] < 0.6 * rows[0]["mean"]
    assert cli.main(["baselines", "--tasks", "mass_spring_damper-hold", "--seeds", "1"]) == 0
    table = capsys.readouterr().out
    assert table.splitlines()[0].split()[:4] == ["task", "baseline", "zero", "random"]
    assert table.splitlines()[2].split()[0] == "mass_spring_damper-hold"  # as --tasks takes it


def test_baselines_command_refuses_an_unknown_task(capsys):
    assert cli.main(["baselines", "--tasks", "cartpol"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dynmodels baselines: error: --tasks: unknown task 'cartpol' (did you mean 'cartpole'")
    assert "cartpole-balance" in err and err.count("\n") == 1
    assert cli.main(["baselines", "--tasks", "cartpole-balanse"]) == 2  # a task, as the table prints it
    assert "(did you mean 'cartpole-balance'" in capsys.readouterr().err
    assert cli.main(["baselines", "--seeds", "0"]) == 2
    assert "--seeds must be a whole number >= 1" in capsys.readouterr().err


# --- one language (issue 18): flags, deprecations, --version, help, JSON, the reference page ----------------
def _actions(parser):
    """(command, action) of every action of the parser and of each subcommand's parser."""
    import argparse

    out = [("dynmodels", a) for a in parser._actions]
    for sub in (a for a in parser._actions if isinstance(a, argparse._SubParsersAction)):
        out += [(f"dynmodels {choice.dest}", choice) for choice in sub._choices_actions]  # the help lines
        for name, p in sub.choices.items():
            out += [(f"dynmodels {name}", a) for a in p._actions]
    return out


def test_every_option_and_positional_has_help():
    import argparse

    parser = cli.build_parser()
    actions = _actions(parser)
    assert len(actions) > 60  # every subcommand's actions were walked
    empty = [(cmd, a.option_strings or a.dest) for cmd, a in actions
             if not a.help or not a.help.strip() or a.help == argparse.SUPPRESS]
    assert empty == []
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for p in sub.choices.values():
        assert "usage: dynmodels " in p.format_help()  # argparse's %-formatting of every help text works


def test_the_same_flags_in_every_command():
    """-o/--out wherever a file or folder is written; --t-final, optional, wherever a run has a length."""
    import argparse

    sub = next(a for a in cli.build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    flags = {name: {s for a in p._actions for s in a.option_strings} for name, p in sub.choices.items()}
    writers = {"simulate", "render", "plot", "tour", "sweep", "identify"}
    assert {name for name, f in flags.items() if "--out" in f} == writers
    assert all("-o" in flags[name] for name in writers)
    lengths = {"simulate", "render", "tour", "sweep"}
    assert {name for name, f in flags.items() if "--t-final" in f} == lengths
    for name in lengths:
        action = next(a for a in sub.choices[name]._actions if "--t-final" in a.option_strings)
        assert not action.required and action.metavar == "T"
    assert not any("--seconds" in f for name, f in flags.items() if name not in ("render", "tour"))


def test_version(capsys):
    with pytest.raises(SystemExit) as done:
        cli.main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out == f"dynmodels {dynmodels.__version__}\n"
    exe = os.path.join(os.path.dirname(sys.executable), "dynmodels")
    done = subprocess.run([exe, "--version"], capture_output=True, text=True)
    assert (done.returncode, done.stdout) == (0, f"dynmodels {dynmodels.__version__}\n")


def test_simulate_takes_o_and_defaults_to_the_plants_t_final(tmp_path, capsys):
    out = tmp_path / "run.npz"
    assert cli.main(["simulate", "stepper", "-o", str(out)]) == 0
    plant = dynmodels.load("stepper")
    run = Trajectory.load(out)
    assert run.t[-1] == pytest.approx(plant.t_final) and len(run.t) == round(plant.t_final / plant.dt) + 1
    assert capsys.readouterr().err == ""


def test_sweep_takes_o(tmp_path, capsys):
    import xarray as xr

    out = tmp_path / "s.nc"
    assert cli.main(["sweep", "pendulum", "--grid", "l=1,2", "--t-final", "0.05", "--quiet", "-o", str(out)]) == 0
    assert xr.load_dataset(out)["theta"].shape == (2, 6)


def _fake_frames(calls):
    def frames(plant, seconds=None, fps=30, size=(640, 480), progress=None, **kwargs):
        calls.append(seconds)
        if progress:
            progress(2, 2)
        return [np.zeros((size[1], size[0], 3), np.uint8)] * 2
    return frames


def test_render_t_final_default_and_deprecated_seconds(tmp_path, capsys, monkeypatch):
    from dynmodels import render

    calls = []
    monkeypatch.setattr(render, "frames", _fake_frames(calls))
    for name in ("governor", "stepper"):  # t_final 20 s: the 10 s at most; 0.5 s: its own
        assert cli.main(["render", name, "--size", "64x48", "-o", str(tmp_path / f"{name}.gif")]) == 0
    assert calls == [10.0, 0.5]
    assert cli.main(["render", "pendulum", "--t-final", "0.3", "--size", "64x48", "-o", str(tmp_path / "p.gif")]) == 0
    assert capsys.readouterr().err.count("deprecated") == 0
    assert cli.main(["render", "pendulum", "--seconds", "0.4", "--size", "64x48", "--out",
                     str(tmp_path / "q.gif")]) == 0
    assert calls[2:] == [0.3, 0.4]
    err = capsys.readouterr().err
    assert err.splitlines()[0] == "dynmodels: --seconds is deprecated, use --t-final" and err.count("deprecated") == 1
    # a bad value: the deprecation line, then the error naming the spelling typed; nothing written
    assert cli.main(["render", "pendulum", "--seconds", "0", "-o", str(tmp_path / "r.gif")]) == 2
    assert capsys.readouterr().err == ("dynmodels: --seconds is deprecated, use --t-final\n"
                                       "dynmodels render: error: --seconds must be a finite number > 0, got '0'\n")
    assert cli.main(["render", "pendulum", "--t-final", "-1", "-o", str(tmp_path / "r.gif")]) == 2
    assert capsys.readouterr().err == "dynmodels render: error: --t-final must be a finite number > 0, got '-1'\n"
    assert sorted(os.listdir(tmp_path)) == ["governor.gif", "p.gif", "q.gif", "stepper.gif"]


def test_tour_t_final_and_deprecated_seconds(tmp_path, capsys, monkeypatch):
    from dynmodels import tour

    runs = []
    monkeypatch.setattr(tour, "run", lambda out, **kw: runs.append((out, kw["seconds"])) or 0)
    assert cli.main(["tour", "--plants", "pendulum"]) == 0
    assert cli.main(["tour", "-o", str(tmp_path), "--t-final", "2"]) == 0
    assert capsys.readouterr().err == ""
    assert cli.main(["tour", "--seconds", "3", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().err == "dynmodels: --seconds is deprecated, use --t-final\n"
    assert runs == [("renders", 6.0), (str(tmp_path), 2.0), (str(tmp_path), 3.0)]
    assert cli.main(["tour", "--seconds", "nan"]) == 2
    assert capsys.readouterr().err.endswith("dynmodels tour: error: --seconds must be a finite number > 0, got 'nan'\n")


def test_baselines_prints_a_task_as_it_is_typed(capsys):
    assert cli.main(["baselines", "--tasks", "mass_spring_damper", "--seeds", "1"]) == 0
    captured = capsys.readouterr()
    typed = captured.out.splitlines()[2].split()[0]
    assert typed == "mass_spring_damper-hold" and captured.err == "mass_spring_damper-hold: done\n"
    assert cli.main(["baselines", "--tasks", typed, "--seeds", "1", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["plant"], r["task"]) for r in rows] == [("mass_spring_damper", "hold")] * 3


def test_list_json_has_lists_as_info_json(capsys):
    assert cli.main(["list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    for row in rows:
        assert cli.main(["info", row["plant"], "--json"]) == 0
        info = json.loads(capsys.readouterr().out)
        assert row["states"] == info["states"] and row["inputs"] == info["inputs"], row["plant"]
        assert isinstance(row["inputs"], list)
    assert next(r for r in rows if r["plant"] == "theta_r")["inputs"] == ["T_theta", "F_r"]
    assert next(r for r in rows if r["plant"] == "logistic")["inputs"] == []


def _strings(value):
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for v in value.values():
            yield from _strings(v)
    elif isinstance(value, list):
        for v in value:
            yield from _strings(v)


def test_no_json_output_joins_a_list_with_commas(capsys):
    """A string of two or more names joined by ", " (states, inputs, tags) should have been a list."""
    joined = re.compile(r"^[\w.-]+(, [\w.-]+)+$")
    outputs = [["list", "--json"], ["check", "pendulum", "--json"],
               ["baselines", "--tasks", "mass_spring_damper", "--seeds", "1", "--json"]]
    outputs += [["info", name, "--json"] for name in dynmodels.names()]
    for argv in outputs:
        cli.main(argv)
        data = json.loads(capsys.readouterr().out)
        assert [s for s in _strings(data) if joined.match(s)] == [], argv
    assert joined.match("theta, theta_dot") and not joined.match("Barto, Sutton & Anderson (1983)")


def test_reference_markdown_names_every_command_and_option():
    import argparse

    text = cli.reference_markdown()
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert list(sub.choices) == ["list", "info", "check", "simulate", "render", "plot", "baselines", "tour", "sweep",
                                 "identify"]
    headings = [ln[len("## dynmodels "):] for ln in text.splitlines() if ln.startswith("## dynmodels ")]
    assert headings == list(sub.choices)
    sections = re.split(r"^## dynmodels ", text, flags=re.M)
    for (name, p), section in zip(sub.choices.items(), sections[1:]):
        assert section.startswith(f"{name}\n")
        assert "usage: " not in section and f"dynmodels {name}" in section  # the usage, without argparse's prefix
        for action in p._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            for flag in action.option_strings:
                assert f"`{flag}`" in section, (name, flag)
            keys = [f"`{f}`" for f in action.option_strings] or [action.metavar]  # a positional: its metavar
            row = next(ln for ln in section.splitlines()
                       if ln.startswith("| ") and all(k in ln.split(" | ")[0] for k in keys))
            assert action.help.replace("|", "\\|") in row, (name, action.dest)
    assert sections[0].startswith("# CLI reference\n")
    assert "`--version`" in sections[0] and "`-h`, `--help`" in sections[0]
    rows = [ln for ln in text.splitlines() if ln.startswith("| ")]
    assert len(rows) > 60
    for row in rows:  # four cells: no pipe of a help text or metavar splits one
        bare = re.sub(r"<code>.*?</code>|`[^`]*`", "", row).replace("\\|", "")
        assert bare.count("|") == 5, row
    assert "| `--grid` | <code>NAME=A:B:N&#124;NAME=V1,V2,...</code> | required |" in text
    assert ("| `--t-final` | `T` |  | run length [s] (default: the time its dynamics need where its draw spec says "
            "(the tanks', the populations'), else the plant's t_final, at most 10 s) |") in sections[5]
    assert "| `--engine` | `{local,ray}` | `local` |" in text and "| `NAME` |" in text
    assert text.endswith("\n") and "\n\n\n" not in text


# --- progress only where a person watches (issue 18) ---------------------------------------------------------
def _run(argv, cwd, tty: bool):
    """The console script with stderr a pipe or (``tty``) a pseudo-terminal: (status, stdout, stderr)."""
    exe = os.path.join(os.path.dirname(sys.executable), "dynmodels")
    if not tty:
        done = subprocess.run([exe, *argv], capture_output=True, text=True, cwd=cwd, timeout=300)
        return done.returncode, done.stdout, done.stderr
    import fcntl
    import struct
    import termios

    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # a terminal has a size
    try:
        proc = subprocess.Popen([exe, *argv], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=slave, cwd=cwd)
        os.close(slave)
        err = b""
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:  # EIO: every writer closed the terminal
                break
            if not data:
                break
            err += data
        out = proc.stdout.read().decode()
        proc.stdout.close()
        return proc.wait(timeout=300), out, err.decode()
    finally:
        os.close(master)


RENDER = ["render", "pendulum", "--t-final", "0.4", "--fps", "10", "--size", "64x48", "-o", "p.mp4"]
SWEEP = ["sweep", "pendulum", "--grid", "l=0.5:2:4", "--t-final", "0.05", "-o", "s.nc"]


def test_no_progress_frames_in_a_pipe(tmp_path):
    status, out, err = _run(RENDER, tmp_path, tty=False)
    assert status == 0 and out == "wrote p.mp4: 5 frames at 10 fps\n"
    assert "\r" not in err and err == "render pendulum: 5/5 frames\n"  # one line when done, not 5 frames
    status, out, err = _run(SWEEP, tmp_path, tty=False)
    assert status == 0 and out.startswith("wrote s.nc: 4 points x 1 run")
    assert "\r" not in err and err == "sweep pendulum: 4/4 points\n"
    status, out, err = _run([*SWEEP, "--quiet"], tmp_path, tty=False)
    assert status == 0 and err == ""


def test_progress_bars_on_a_terminal(tmp_path):
    status, out, err = _run(RENDER, tmp_path, tty=True)
    assert status == 0 and out == "wrote p.mp4: 5 frames at 10 fps\n"
    frames = re.findall(r"\r\[[#.]{30}\] (\d)/5 frames", err)
    assert frames == ["1", "2", "3", "4", "5"], err
    status, out, err = _run(SWEEP, tmp_path, tty=True)
    assert status == 0 and out.startswith("wrote s.nc: 4 points x 1 run")
    assert re.search(r"\rsweep pendulum: 100%.*\| 4/4 \[", err) and "4/4 points" not in err, err


def test_a_sweep_in_a_notebook_shows_its_progress():
    """tqdm.auto in a Jupyter kernel: the notebook's bar (its widget with ipywidgets, else tqdm's text bar,
    which the notebook shows), though the kernel's stderr is no terminal."""
    import nbclient
    import nbformat

    code = ("import sys, dynmodels\n"
            "print(sys.stderr.isatty())\n"
            "ds = dynmodels.sweep('pendulum', {'l': [1.0, 2.0]}, t_final=0.05, progress=True)")
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(code)])
    nbclient.NotebookClient(nb, timeout=120, kernel_name="python3").execute()
    outputs = nb.cells[0].outputs
    assert [o.text for o in outputs if o.get("name") == "stdout"] == ["False\n"]  # stderr is no terminal, yet:
    text = "".join(o.get("text", "") + o.get("data", {}).get("text/plain", "") for o in outputs)
    assert re.search(r"sweep pendulum: 100%.*2/2", text) and "2/2 points" not in text, text


def test_baselines_randomize_adds_a_row_per_task(capsys):
    assert cli.main(["baselines", "--tasks", "mass_spring_damper", "--seeds", "2", "--randomize", "0.2"]) == 0
    nominal, randomized = capsys.readouterr().out.splitlines()[2:]
    assert nominal.split()[0] == "mass_spring_damper-hold" and nominal.split()[1] != "+-20"
    assert randomized.split()[:3] == ["mass_spring_damper-hold", "+-20", "%"]
    assert cli.main(["baselines", "--tasks", "pendulum", "--randomize", "0"]) == 2
    assert "--randomize must be a finite number > 0" in capsys.readouterr().err


# --- dynmodels identify (issue 21, part 4) ---------------------------------------------------------------
MSD_TRUE = {"B": 3.0, "K": 140.0}  # moved from the defaults B = 2 N s/m, K = 100 N/m (the fit's start)
STEP_DT, STEP_N, STEP_F, NOISE = 0.01, 200, 10.0, 0.002  # a 10 N step over 2 s, 2 mm noise on x (~70 mm)


def _step(x0=(0.0, 0.0)):
    """The true plant's step response sampled every STEP_DT: simulated at the model's own step (2 ms), as
    identify simulates it, so that noise-free data are the model's to rounding."""
    true = dynmodels.load("mass_spring_damper", **MSD_TRUE)
    k = round(STEP_DT / true.dt)
    run = true.simulate(x0=list(x0), t_final=STEP_N * STEP_DT, u=np.full((STEP_N * k, 1), STEP_F))
    return run.t[::k], run["x"][::k]


def _write_step_csv(path, seed: int = 1) -> None:
    """A measured step response as a user's plain CSV: columns t, F, x; F's last row empty (it acts on no
    sample), x with Gaussian noise."""
    t, x = _step()
    x = x + np.random.default_rng(seed).normal(0.0, NOISE, len(t))
    rows = [f"{float(tk)!r},{STEP_F if k < STEP_N else ''},{float(v)!r}" for k, (tk, v) in enumerate(zip(t, x))]
    path.write_text("t,F,x\n" + "\n".join(rows) + "\n")


@pytest.fixture
def no_fit(monkeypatch):
    """scipy's least_squares, which identify calls for the fit, fails the test if it is called."""
    import scipy.optimize

    def refuse(*args, **kwargs):
        raise AssertionError("the fit started: the bad input should have been refused before it")

    monkeypatch.setattr(scipy.optimize, "least_squares", refuse)


def test_identify_fits_b_and_k_from_a_noisy_step_csv(tmp_path, capsys, monkeypatch):
    from scipy.stats import t as student

    monkeypatch.chdir(tmp_path)
    _write_step_csv(tmp_path / "step.csv")
    assert cli.main(["identify", "mass_spring_damper", "step.csv", "--params", "B,K", "--outputs", "x",
                     "--x0", "0,0", "-o", "fit.json", "-o", "fit.md", "-o", "fit.png"]) == 0
    captured = capsys.readouterr()
    report = json.loads((tmp_path / "fit.json").read_text())
    assert report["plant"] == "mass_spring_damper" and report["outputs"] == ["x"] and report["samples"] == 201
    assert report["dof"] == 201 - 2
    for name, truth in MSD_TRUE.items():
        est, se = report["estimates"][name], report["stderr"][name]
        # 2 mm of noise on a 70 mm response: standard errors about 1 % (B) and 0.15 % (K) of the value
        assert 0 < se < 0.02 * truth, (name, se)
        assert abs(est - truth) < 4 * se, (name, est, se)  # 4 sigma: a fixed seed, never a flaky draw
        lo, hi = report["interval_95"][name]
        assert hi - lo == pytest.approx(2 * student.ppf(0.975, report["dof"]) * se, rel=1e-9)
    assert report["rmse"]["x"] == pytest.approx(NOISE, rel=0.2)  # the residual is the noise (201 samples)
    assert 80 < report["fit_percent"]["x"] < 100
    assert (tmp_path / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "fit.png").stat().st_size > 10_000
    md = (tmp_path / "fit.md").read_text()
    assert f"| B | {report['estimates']['B']:.6g} |" in md and f"| K | {report['estimates']['K']:.6g} |" in md
    out = captured.out.splitlines()
    assert out[0] == "mass_spring_damper: simulation error over 201 samples of x"
    assert out[1].split()[:2] == ["B", f"{report['estimates']['B']:.6g}"] and out[1].endswith("N s/m")
    assert out[2].split()[:2] == ["K", f"{report['estimates']['K']:.6g}"]
    assert out[-3:] == ["wrote fit.json", "wrote fit.md", "wrote fit.png"]
    assert captured.err == ""
    assert sorted(os.listdir(tmp_path)) == ["fit.json", "fit.md", "fit.png", "step.csv"]  # no temporary left


@pytest.mark.parametrize("suffix", ["csv", "npz"])
def test_identify_reads_what_simulate_wrote(tmp_path, capsys, suffix):
    """A trajectory file read back with Trajectory.load (the CSV with its sidecar): every state a column, so
    the outputs default to x and x_dot; noise-free, B and K come back to 1e-6."""
    run = tmp_path / f"run.{suffix}"
    assert cli.main(["simulate", "mass_spring_damper", "--param", "B=3", "--param", "K=140", "--x0", "0,0",
                     "--u", "10", "--t-final", "0.5", "-o", str(run)]) == 0
    capsys.readouterr()
    assert cli.main(["identify", "mass_spring_damper", str(run), "--params", "B,K", "--x0", "0,0", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["outputs"] == ["x", "x_dot"] and report["samples"] == 251
    for name, truth in MSD_TRUE.items():
        assert report["estimates"][name] == pytest.approx(truth, rel=1e-6), name


def test_identify_fits_x0_and_a_sensor_offset_from_named_columns(tmp_path, capsys, monkeypatch):
    """A table without a time column (--dt), the input and output under other names, the initial state
    fitted and the sensor's offset fitted: every option of the data's layout in one run."""
    monkeypatch.chdir(tmp_path)
    _, x = _step(x0=(0.02, 0.0))
    rows = [f"{STEP_F!r},{float(v) + 0.5!r}" for v in x]  # the sensor reads 0.5 m at rest
    (tmp_path / "rig.csv").write_text("force,position\n" + "\n".join(rows) + "\n")
    assert cli.main(["identify", "mass_spring_damper", "rig.csv", "--dt", str(STEP_DT), "--inputs", "F=force",
                     "--outputs", "x=position", "--params", "B,K,x.offset", "--x0", "fit", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for name, truth in {**MSD_TRUE, "x.offset": 0.5}.items():
        assert report["estimates"][name] == pytest.approx(truth, rel=1e-6), name
    assert report["x0"]["x"] == pytest.approx(0.02, abs=1e-8) and abs(report["x0"]["x_dot"]) < 1e-6


STEP_ARGS = ["--params", "B,K", "--x0", "0,0"]


@pytest.mark.parametrize("args, message", [
    (["--params", "B,Q"], "params: unknown parameter 'Q'"),
    (["--params", "B,,K"], "--params must be names separated by commas"),
    (["--outputs", "y"], "--outputs: 'y' is not a state or measurement of mass_spring_damper"),
    (["--outputs", "x=pos"], "data file 'step.csv' has no column 'pos' (the output x)"),
    (["--outputs", "x_dot"], "data file 'step.csv' has no column 'x_dot' (the output x_dot)"),
    (["--inputs", "F=force"], "data file 'step.csv' has no column 'force' (the input F)"),
    (["--inputs", "G=F"], "--inputs: 'G' is not an input of mass_spring_damper"),
    (["--time", "time"], "data file 'step.csv' has no column 'time' (the time)"),
    (["--time", "t", "--dt", "0.01"], "give --time (the data file's time column) or --dt (no time column), not both"),
    (["--dt", "0"], "--dt must be a finite number > 0"),
    (["--x0", "a,b"], "--x0 (or 'fit') must be numbers separated by commas"),
    (["--x0", "1,2,3"], "x0 must have shape (2,)"),
    (["--set", "M=2"], "--set M: M is a parameter of mass_spring_damper; give its value"),
    (["--set", "x.gain"], "--set must be NAME=VALUE"),
    (["--set", "x.gain=big"], "--set x.gain: the value must be a number"),
    (["--set", "y.gain=2"], "values: unknown parameter 'y.gain'"),
    (["--bound", "B=1"], "--bound must be NAME=LOW:HIGH"),
    (["--bound", "K=1:10"], "K: the starting value 100.0 must lie strictly inside its bounds"),
    (["--param", "B=-1"], "parameter 'B'"),
    (["--criterion", "prediction", "--x0", "fit"], "x0: the one-step prediction starts every step"),
    (["--max-evaluations", "0"], "--max-evaluations must be a whole number >= 1"),
    (["--tolerance", "2"], "tolerance must be a number in [1e-15, 1)"),
    (["-o", "fit.txt"], "--out 'fit.txt' must end in .json, .md or .png"),
    (["-o", "missing/fit.json"], "its directory 'missing' does not exist"),
    (["-o", "fit.json", "-o", "fit.json"], "--out names the same file twice"),
])
def test_identify_bad_arguments_are_refused_before_the_fit(tmp_path, capsys, monkeypatch, no_fit, args, message):
    monkeypatch.chdir(tmp_path)
    _write_step_csv(tmp_path / "step.csv")
    assert cli.main(["identify", "mass_spring_damper", "step.csv", *STEP_ARGS, *args]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("dynmodels identify: error: ") and message in captured.err, captured.err
    assert captured.err.count("\n") == 1 and captured.out == ""
    assert os.listdir(tmp_path) == ["step.csv"]  # nothing written


def _lines(*rows):
    return "\n".join(rows) + "\n"


@pytest.mark.parametrize("name, content, message", [
    ("gap.csv", _lines("t,F,x", "0,10,0", "0.01,10,0.001", "0.02,10,", "0.03,10,0.004", "0.04,,0.005"),
     "data file 'gap.csv': column 'x' (the output x), line 4: nan is not a finite number"),
    ("nan.csv", _lines("t,F,x", "0,10,0", "0.01,nan,0.001", "0.02,10,0.002", "0.03,,0.004"),
     "data file 'nan.csv': column 'F' (the input F), line 3: nan is not a finite number"),
    ("text.csv", _lines("t,F,x", "0,10,0", "0.01,10,abc", "0.02,,0.002"),
     "data file 'text.csv': line 3, column 'x': 'abc' is not a number"),
    ("ragged.csv", _lines("t,F,x", "0,10,0", "0.01,10"), "data file 'ragged.csv': line 3 has 2 fields, not the 3"),
    ("empty.csv", "", "data file 'empty.csv' is empty: a CSV with a header row"),
    ("header.csv", "t,F,x\n", "data file 'header.csv' has no rows of numbers below its header row"),
    ("twice.csv", _lines("t,x,x", "0,0,0"), "data file 'twice.csv': its header row names the column 'x' twice"),
    ("binary.csv", b"\x89PNG\r\n\x1a\n\xff\xfe\x00", "data file 'binary.csv' is not a text file (not UTF-8)"),
    ("back.csv", _lines("t,F,x", "0,10,0", "0.01,10,0.001", "0.01,10,0.002", "0.03,,0.004"),
     "t must increase from sample to sample; t[1] = "),
    ("uneven.csv", _lines("t,F,x", "0,10,0", "0.01,10,0.001", "0.03,10,0.002", "0.04,,0.004"),
     "t must be evenly spaced"),
    ("data.txt", _lines("t,F,x", "0,10,0"), "data file 'data.txt' must end in .csv"),
])
def test_identify_bad_data_files_are_refused_before_the_fit(tmp_path, capsys, monkeypatch, no_fit, name, content,
                                                            message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / name).write_bytes(content if isinstance(content, bytes) else content.encode())
    assert cli.main(["identify", "mass_spring_damper", name, *STEP_ARGS, "-o", "fit.json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dynmodels identify: error: ") and message in err and err.count("\n") == 1, err
    assert os.listdir(tmp_path) == [name]


def test_identify_missing_data_file_and_unknown_plant(tmp_path, capsys, monkeypatch, no_fit):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["identify", "mass_spring_damper", "none.csv", *STEP_ARGS]) == 2
    assert "dynmodels identify: error: data file 'none.csv' does not exist" in capsys.readouterr().err
    _write_step_csv(tmp_path / "step.csv")
    assert cli.main(["identify", "mass_spring_dampr", "step.csv", *STEP_ARGS]) == 2
    assert "unknown plant 'mass_spring_dampr' (did you mean 'mass_spring_damper'" in capsys.readouterr().err
    (tmp_path / "run.csv.json").write_text("{}")  # a CSV with a sidecar is read as a trajectory: checked as one
    (tmp_path / "run.csv").write_text("t,F,x\n0,10,0\n")
    assert cli.main(["identify", "mass_spring_damper", "run.csv", *STEP_ARGS]) == 2
    assert "trajectory file 'run.csv'" in capsys.readouterr().err


def test_identify_unidentifiable_parameters_are_named_before_the_fit(tmp_path, capsys, no_fit):
    """The pendulum's M, l and g: its angle sees only g / l and M l^2 (identify's rank check)."""
    run = tmp_path / "swing.npz"
    assert cli.main(["simulate", "pendulum", "--t-final", "1", "--x0", "0.5,0", "--u", "1", "-o", str(run)]) == 0
    capsys.readouterr()
    assert cli.main(["identify", "pendulum", str(run), "--params", "M,l,g", "--outputs", "theta"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dynmodels identify: error: ") and "cannot be identified together" in err, err


def test_identify_reads_the_benchmark_layout(tmp_path, capsys, monkeypatch):
    """The cascaded-tanks CSV's layout as its benchmark distributes it: quoted names, a trailing comma on
    every line, no time column, the sampling time on the first row only (its other cells empty: a column
    nothing reads may have gaps)."""
    monkeypatch.chdir(tmp_path)
    _, x = _step()
    rows = [f"{STEP_F!r},{float(v)!r},{STEP_DT if k == 0 else ''}," for k, v in enumerate(x)]
    (tmp_path / "bench.csv").write_text('"uEst","yEst","Ts",\n' + "\n".join(rows) + "\n")
    assert cli.main(["identify", "mass_spring_damper", "bench.csv", "--dt", str(STEP_DT), "--inputs", "F=uEst",
                     "--outputs", "x=yEst", "--params", "B,K", "--x0", "0,0", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for name, truth in MSD_TRUE.items():
        assert report["estimates"][name] == pytest.approx(truth, rel=1e-6), name
