"""Trajectory files: CSV (a plain table plus a sidecar JSON) and NPZ round trips bit for bit, files written
whole or not at all, a plain pandas.read_csv of the CSV, the one-line repr, and reading errors."""

import json
import os
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pandas as pd
import pytest

import dynmodels
from dynmodels import InputError, Trajectory
from dynmodels.files import write_atomic
from dynmodels.trajectory import sidecar_path, table_bytes


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _same_run(back, run) -> None:
    for k in ("t", "x", "u"):
        assert _same(getattr(back, k), getattr(run, k)), k
    assert set(back.signals) == set(run.signals) and all(_same(back.signals[k], run.signals[k]) for k in run.signals)
    assert (back.states, back.inputs, back.plant, back.source) == (run.states, run.inputs, run.plant, run.source)
    assert back.meta == run.meta and json.dumps(back.meta) == json.dumps(run.meta)  # every field, in order


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_round_trip(tmp_path, suffix):
    run = dynmodels.load("quarter_car").simulate(t_final=0.05, u=[10.0, 0.1])
    path = run.save(tmp_path / f"run{suffix}")
    back = Trajectory.load(path)
    _same_run(back, run)  # repr() writes floats exactly
    assert (back.plant, back.source) == ("quarter_car", "mujoco")
    assert back.meta["params"]["k_t"] == 300000.0


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
@pytest.mark.parametrize("make", [
    lambda: dynmodels.load("vehicle").simulate(t_final=0.1, u=[0.01, -0.003]),  # a signal column (X)
    lambda: dynmodels.load("cartpole", "frictionless").reference(t_final=0.1, x0=[0.1, -1e-300, 5e-324, -0.0]),
    lambda: dynmodels.load("logistic").simulate(t_final=0.2),  # no inputs at all
    lambda: dynmodels.load("pendulum", l=1 / 3).simulate(t_final=0.1, u=lambda t, x: [np.pi * np.sin(7 * t)]),
], ids=["vehicle", "cartpole-reference", "logistic", "pendulum-feedback"])
def test_every_array_and_field_round_trips(tmp_path, suffix, make):
    run = make()
    _same_run(Trajectory.load(run.save(tmp_path / f"run{suffix}")), run)


def test_pandas_reads_the_csv_as_it_is(tmp_path):
    run = dynmodels.load("vehicle").simulate(t_final=0.1, u=[0.01, -0.003])
    path = run.save(tmp_path / "run.csv")
    frame = pd.read_csv(path)
    assert list(frame.columns) == ["t", "y_dot", "theta", "omega_z", "Y", "delta_f", "delta_r", "X"]
    assert len(frame) == len(run.t) == 51 and all(dtype == np.float64 for dtype in frame.dtypes)
    assert _same(frame["t"].to_numpy(), run.t) and _same(frame["X"].to_numpy(), run["X"])
    assert _same(frame[list(run.states)].to_numpy(), run.x)  # pandas' default parser is exact too
    assert _same(frame[list(run.inputs)].to_numpy()[:-1], run.u)
    assert frame[list(run.inputs)].iloc[-1].isna().all()  # no input is held after the last sample
    assert path.read_text().splitlines()[0] == "t,y_dot,theta,omega_z,Y,delta_f,delta_r,X"  # no # line
    side = json.loads(sidecar_path(path).read_text())
    assert sidecar_path(path) == tmp_path / "run.csv.json"
    assert (side["plant"], side["columns"], side["rows"]) == ("vehicle", list(frame.columns), 51)
    assert sorted(os.listdir(tmp_path)) == ["run.csv", "run.csv.json"]


def test_a_csv_of_the_first_format_still_reads(tmp_path):
    run = dynmodels.load("pendulum").simulate(t_final=0.1)
    new = run.save(tmp_path / "new.csv")
    old = tmp_path / "old.csv"
    header = json.dumps({"plant": run.plant, "source": run.source, "states": run.states, "inputs": run.inputs,
                         "signals": [], "meta": run.meta})
    old.write_text(f"# dynmodels trajectory {header}\n" + new.read_text())  # that format, no sidecar
    _same_run(Trajectory.load(old), run)


def test_repr_is_one_line():
    run = dynmodels.load("cartpole", "frictionless").simulate(t_final=5.0)
    assert repr(run) == ("<Trajectory cartpole preset='frictionless' (mujoco): 5001 samples, t 0..5 s, "
                         "states (theta, theta_dot, x, x_dot), inputs (u)>")
    batch = dynmodels.load("vehicle").simulate(x0=np.zeros((3, 4)), t_final=0.2)
    assert repr(batch) == ("<Trajectory vehicle (mujoco): batch of 3 runs x 101 samples, t 0..0.2 s, "
                           "states (y_dot, theta, omega_z, Y), inputs (delta_f, delta_r), signals (X)>")
    assert repr(dynmodels.load("logistic").simulate(t_final=1)) == \
        "<Trajectory logistic (scipy): 101 samples, t 0..1 s, states (x)>"


def test_a_files_size_is_estimated_before_it_is_written(tmp_path):
    """``file_bytes`` is ``table_bytes`` of every run's samples and the columns (t, states, inputs,
    signals): 8 bytes a number, an NPZ's float64 (a CSV's text of zeros is shorter)."""
    batch = dynmodels.load("vehicle").simulate(x0=np.zeros((3, 4)), t_final=0.2)
    assert batch.file_bytes() == table_bytes(3 * 101, 1 + 4 + 2 + 1)
    run = batch[0]
    assert run.save(tmp_path / "run.npz").stat().st_size >= run.file_bytes() - 4096


def test_access_by_name():
    run = dynmodels.load("pendulum").simulate(t_final=0.1)
    np.testing.assert_array_equal(run["theta"], run.x[:, 0])
    np.testing.assert_array_equal(run["u"], run.u[:, 0])
    with pytest.raises(KeyError, match="neither a state"):
        run["phi"]


def test_bad_suffix(tmp_path):
    run = dynmodels.load("pendulum").simulate(t_final=0.1)
    with pytest.raises(InputError, match=r"must end in .csv or .npz"):
        run.save(tmp_path / "run.txt")
    assert os.listdir(tmp_path) == []


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text("old")

    def broken(fh):
        fh.write(b"half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_atomic(path, broken)
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["run.csv"]


def _pair(tmp_path):
    return {p.name: p.read_bytes() for p in tmp_path.iterdir()}


def test_a_csv_that_fails_midway_leaves_the_old_pair_whole(tmp_path, monkeypatch):
    old = dynmodels.load("pendulum").simulate(t_final=0.1)
    old.save(tmp_path / "run.csv")
    before = _pair(tmp_path)
    new = dynmodels.load("pendulum").simulate(t_final=0.2)

    def half(self, fh, rows_per_chunk=4096):
        fh.write(b"t,theta\n0.0,")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Trajectory, "write_csv", half)
    with pytest.raises(dynmodels.OutputError, match=r"'.*run\.csv' could not be written: No space left"):
        new.save(tmp_path / "run.csv")
    assert _pair(tmp_path) == before  # the old CSV and its old sidecar, and no temporary
    monkeypatch.undo()
    _same_run(Trajectory.load(tmp_path / "run.csv"), old)


def test_a_sidecar_that_cannot_be_placed_leaves_no_csv(tmp_path):
    (tmp_path / "run.csv.json").mkdir()  # the sidecar's rename onto a directory fails
    with pytest.raises(dynmodels.OutputError, match=r"run\.csv'.s metadata file '.*run\.csv\.json' could not"):
        dynmodels.load("pendulum").simulate(t_final=0.1).save(tmp_path / "run.csv")
    assert sorted(os.listdir(tmp_path)) == ["run.csv.json"] and not os.listdir(tmp_path / "run.csv.json")


def test_a_csv_whose_rename_fails_takes_its_new_sidecar_back(tmp_path, monkeypatch):
    replace = os.replace

    def refuse_the_csv(src, dst):
        if str(dst).endswith(".csv"):
            raise PermissionError(13, "Permission denied")
        replace(src, dst)

    monkeypatch.setattr(os, "replace", refuse_the_csv)
    with pytest.raises(dynmodels.OutputError, match="Permission denied"):
        dynmodels.load("pendulum").simulate(t_final=0.1).save(tmp_path / "run.csv")
    assert os.listdir(tmp_path) == []


def test_a_sidecar_of_another_run_is_refused(tmp_path):
    dynmodels.load("pendulum").simulate(t_final=0.1).save(tmp_path / "a.csv")
    dynmodels.load("cartpole").simulate(t_final=0.1).save(tmp_path / "b.csv")
    os.replace(tmp_path / "b.csv.json", tmp_path / "a.csv.json")
    with pytest.raises(InputError, match=r"'.*a\.csv': its header row 't,theta,theta_dot,u' is not the columns "
                                         r"its metadata file names, 't,theta,theta_dot,x,x_dot,u'"):
        Trajectory.load(tmp_path / "a.csv")
    dynmodels.load("pendulum").simulate(t_final=0.2).save(tmp_path / "c.csv")  # the same columns, 21 rows
    dynmodels.load("pendulum").simulate(t_final=0.1).save(tmp_path / "d.csv")
    os.replace(tmp_path / "c.csv.json", tmp_path / "d.csv.json")
    with pytest.raises(InputError, match=r"'.*d\.csv' has 11 rows; its metadata file says 21"):
        Trajectory.load(tmp_path / "d.csv")


# --- reading back the videos dynmodels writes: mediapy finds the ffmpeg that imageio-ffmpeg ships ------
VIDEO = Path(__file__).parent.parent / "renders" / "pendulum.mp4"


def _python(code, path=None, **env):
    """Run ``code`` in a fresh interpreter whose PATH is ``path`` (default: only the system's folders and no
    ffmpeg there); prints of the code come back."""
    if path is None:
        path = os.pathsep.join(d for d in ("/usr/bin", "/bin") if not os.path.exists(os.path.join(d, "ffmpeg")))
    environ = {k: v for k, v in os.environ.items() if k != "IMAGEIO_FFMPEG_EXE"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={**environ, "PATH": path, **env})
    assert done.returncode == 0, done.stderr
    return done.stdout.split("\n")


def test_mediapy_reads_our_mp4_without_ffmpeg_on_path():
    bundled = imageio_ffmpeg.get_ffmpeg_exe()
    frames = imageio_ffmpeg.count_frames_and_secs(str(VIDEO))[0]  # ffmpeg's own count, to compare with
    assert frames > 10
    read = f"v = mediapy.read_video({str(VIDEO)!r}); print(v.shape, v.dtype, mediapy._config.ffmpeg_name_or_path)"
    for first in ("import dynmodels, mediapy", "import mediapy, dynmodels"):  # in either order
        out = _python(f"import shutil, sys\nassert shutil.which('ffmpeg') is None\n{first}\n{read}")
        assert out[0] == f"({frames}, 480, 640, 3) uint8 {bundled}", first
    # import dynmodels alone leaves mediapy unimported (it costs ~0.5 s)
    assert _python("import sys, dynmodels\nprint('mediapy' in sys.modules)")[0] == "False"


def test_a_users_own_ffmpeg_is_left_alone(tmp_path):
    show = "print(mediapy._config.ffmpeg_name_or_path)"
    # mediapy.set_ffmpeg before dynmodels: kept
    assert _python(f"import mediapy\nmediapy.set_ffmpeg('/opt/my/ffmpeg')\nimport dynmodels\n{show}")[0] == \
        "/opt/my/ffmpeg"
    # $IMAGEIO_FFMPEG_EXE: the one mediapy gets
    exe = tmp_path / "my-ffmpeg"
    exe.symlink_to(imageio_ffmpeg.get_ffmpeg_exe())
    assert _python(f"import dynmodels, mediapy\n{show}", IMAGEIO_FFMPEG_EXE=str(exe))[0] == str(exe)
    # an ffmpeg on PATH: mediapy's own default ("ffmpeg", looked up on PATH) stays
    (tmp_path / "ffmpeg").symlink_to(imageio_ffmpeg.get_ffmpeg_exe())
    out = _python(f"import dynmodels, mediapy\n{show}\nprint(len(mediapy.read_video({str(VIDEO)!r})))",
                  path=os.pathsep.join([str(tmp_path), "/usr/bin", "/bin"]))
    assert out[:2] == ["ffmpeg", str(imageio_ffmpeg.count_frames_and_secs(str(VIDEO))[0])]


def test_an_empty_csv_or_one_without_rows_says_so(tmp_path):
    dynmodels.load("pendulum").simulate(t_final=0.1).save(tmp_path / "run.csv")
    (tmp_path / "run.csv").write_text("t,theta,theta_dot,u\n")
    with pytest.raises(InputError, match=r"'.*run\.csv' has no rows of numbers below its header"):
        Trajectory.load(tmp_path / "run.csv")
    (tmp_path / "run.csv").write_text("")
    with pytest.raises(InputError, match=r"'.*run\.csv' is empty \(0 bytes\)"):
        Trajectory.load(tmp_path / "run.csv")
