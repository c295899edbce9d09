"""Output files: bad paths, read-only and full file systems fail before any work with the user's path;
a file is written whole or not at all (a signal while writing leaves no temporary); a closed pipe prints
no traceback."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import dynmodels
from dynmodels import InputError, Trajectory, cli, plot, render, tour
from dynmodels.errors import OutputError
from dynmodels.files import atomic_path, check_folder, check_output, write_atomic

EXE = os.path.join(os.path.dirname(sys.executable), "dynmodels")


def leftovers(folder):
    return sorted(p.name for p in folder.iterdir())


@pytest.fixture
def tmpfs(tmp_path):
    """make(size, readonly): a fresh tmpfs mounted under tmp_path (root and CAP_SYS_ADMIN needed; as
    root, chmod does not stop writes, so a real read-only or full file system is the only true test)."""
    mounts = []

    def make(size="64k", readonly=False):
        where = tmp_path / f"fs{len(mounts)}"
        where.mkdir()
        opts = f"size={size}" + (",ro" if readonly else "")
        try:
            done = subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(where)],
                                  capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.SubprocessError) as err:
            pytest.skip(f"cannot mount a tmpfs here: {err}")
        if done.returncode:
            pytest.skip(f"cannot mount a tmpfs here (needs root and CAP_SYS_ADMIN): "
                        f"{(done.stderr or done.stdout).strip()}")
        mounts.append(where)
        return where

    yield make
    for where in reversed(mounts):
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


def fill(folder):
    """Fill folder's file system to the last byte."""
    fd = os.open(folder / "filler", os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        for chunk in (65536, 4096, 1):
            try:
                while True:
                    os.write(fd, b"\0" * chunk)
            except OSError:
                pass
    finally:
        os.close(fd)


@pytest.fixture(scope="module")
def short_run():
    return dynmodels.load("pendulum").simulate(t_final=0.5)


# --- check_output --------------------------------------------------------------------------------
def test_check_output_accepts_a_writable_path_and_leaves_nothing(tmp_path):
    assert check_output(tmp_path / "run.csv", (".csv", ".npz"), 10_000) == tmp_path / "run.csv"
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("make, message", [
    (lambda d: d / "missing" / "run.csv", r"'.*missing/run\.csv': its directory '.*missing' does not exist"),
    (lambda d: d, r"is a directory; give a file name ending in \.csv or \.npz"),
    (lambda d: d / "run.txt", r"'.*run\.txt' must end in \.csv or \.npz"),
    (lambda d: d / "afile" / "run.csv", r"'.*afile' is not a directory"),
])
def test_check_output_refuses_bad_paths(tmp_path, make, message):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(InputError, match=message):
        check_output(make(tmp_path), (".csv", ".npz"))
    assert leftovers(tmp_path) == ["afile"]


def test_read_only_file_system_fails_before_any_work(tmpfs, short_run, monkeypatch):
    ro = tmpfs(readonly=True)
    with pytest.raises(InputError, match=r"'.*/run\.csv': cannot create a file in .*Read-only file system") as err:
        check_output(ro / "run.csv", (".csv",))
    assert isinstance(err.value, OSError) and err.value.errno == 30  # EROFS
    with pytest.raises(InputError, match="Read-only file system"):
        short_run.save(ro / "run.npz")
    with pytest.raises(InputError, match="Read-only file system"):
        render.write(ro / "v.mp4", [np.zeros((16, 16, 3), np.uint8)], 10)

    def no_run(*args, **kwargs):
        raise AssertionError("the work ran before the path was checked")

    monkeypatch.setattr(plot, "compare", no_run)
    with pytest.raises(InputError, match="Read-only file system"):
        plot.plot("pendulum", ro / "p.png")
    monkeypatch.setattr(dynmodels.check, "cross_check", no_run)
    with pytest.raises(InputError, match=r"output folder '.*gallery'.*Read-only file system"):
        tour.run(ro / "gallery", plants=("pendulum",))
    assert leftovers(ro) == []


def test_full_file_system_fails_before_any_work(tmpfs):
    small = tmpfs("64k")
    big = dynmodels.load("pendulum").simulate(t_final=100.0)  # 10^4 samples: about 300 kB of numbers
    with pytest.raises(InputError, match=r"'.*/big\.npz': no room for about .* kB in .*free") as err:
        big.save(small / "big.npz")
    assert err.value.errno == 28  # ENOSPC
    assert leftovers(small) == []
    fill(small)
    with pytest.raises(InputError, match=r"'.*/tiny\.csv': no room .*No space left on device"):
        check_output(small / "tiny.csv", (".csv",))  # even a byte does not fit
    assert leftovers(small) == ["filler"]


def test_cli_read_only_and_full(tmpfs, capsys):
    ro, small = tmpfs(readonly=True), tmpfs("64k")
    fill(small)
    for argv in (["simulate", "pendulum", "--t-final", "1", "--out", str(ro / "run.csv")],
                 ["simulate", "pendulum", "--t-final", "1", "--out", str(small / "run.csv")],
                 ["render", "pendulum", "--t-final", "0.5", "--size", "64x48", "-o", str(ro / "v.mp4")],
                 ["plot", "pendulum", "-o", str(small / "p.png")],
                 ["tour", "--out", str(ro / "gallery")]):
        assert cli.main(argv) == 2, argv
        err = capsys.readouterr().err
        command, path = argv[0], argv[-1]
        assert err.startswith(f"dynmodels {command}: error: ") and err.count("\n") == 1, err
        assert repr(path) in err and ".probe" not in err, err
        assert ("Read-only file system" in err) or ("No space left on device" in err), err
    assert leftovers(ro) == [] and leftovers(small) == ["filler"]


def test_cli_bad_paths_one_line(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    for argv, message in [
        (["simulate", "pendulum", "--t-final", "1", "--out", str(tmp_path / "no" / "r.csv")], "does not exist"),
        (["simulate", "pendulum", "--t-final", "1", "--out", str(tmp_path)], "is a directory"),
        (["render", "pendulum", "-o", str(tmp_path / "no" / "v.mp4")], "does not exist"),
        (["plot", "pendulum", "-o", str(tmp_path / "no" / "p.png")], "does not exist"),
        (["tour", "--out", str(tmp_path / "afile")], "exists and is not a directory"),
    ]:
        assert cli.main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"dynmodels {argv[0]}: error: ") and message in err and err.count("\n") == 1, err
    assert leftovers(tmp_path) == ["afile"]


def test_check_folder(tmp_path, tmpfs):
    assert check_folder(tmp_path / "a" / "b") == tmp_path / "a" / "b"
    assert leftovers(tmp_path) == []  # nothing created
    with pytest.raises(InputError, match="Read-only"):
        check_folder(tmpfs(readonly=True) / "gallery")


# --- the final write -----------------------------------------------------------------------------
def test_a_failed_final_write_names_the_users_path(tmpfs):
    small = tmpfs("64k")

    def too_much(fh):
        for _ in range(100):
            fh.write(b"\0" * 4096)

    with pytest.raises(OutputError) as err:
        write_atomic(small / "run.csv", too_much)
    text = str(err.value)
    assert repr(str(small / "run.csv")) in text and "No space left on device" in text
    assert ".run." not in text  # never the temporary name
    assert isinstance(err.value, InputError) and isinstance(err.value, OSError)
    assert leftovers(small) == []


def test_interrupted_block_removes_its_temporary(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(tmp_path / "v.mp4") as tmp:
            open(tmp, "wb").write(b"half")
            raise KeyboardInterrupt
    assert leftovers(tmp_path) == []


def test_csv_is_streamed_exactly(tmp_path):
    run = dynmodels.load("vehicle").simulate(t_final=0.3)  # a signal column too
    path = run.save(tmp_path / "v.csv")
    back = Trajectory.load(path)
    np.testing.assert_array_equal(back.x, run.x)
    np.testing.assert_array_equal(back.u, run.u)
    np.testing.assert_array_equal(back["X"], run["X"])
    last = path.read_text().splitlines()[-1].split(",")
    assert last[1 + len(run.states)] == ""  # the last row's inputs are empty


# --- signals and pipes ---------------------------------------------------------------------------
@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_while_writing_leaves_no_temporary(tmp_path, sig, status):
    """A real `dynmodels simulate` writing a big CSV (6 x 10^4 rows), signalled while its temporary file
    is being written: it exits quietly with 128 + the signal, and leaves neither file."""
    out = tmp_path / "run.csv"
    proc = subprocess.Popen([EXE, "simulate", "pendulum", "--t-final", "60", "--dt", "0.001", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    try:
        while True:
            started = False
            for p in tmp_path.iterdir():
                if p.name.startswith(".run.") and p.suffix == ".csv":
                    try:
                        started = p.stat().st_size > 0  # past the first buffered chunk of rows
                    except FileNotFoundError:
                        pass
            if started:
                break
            if proc.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"the run ended (status {proc.returncode}) before its file was being written")
            time.sleep(0.002)
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == status, stderr
    assert "Traceback" not in stderr and stderr.strip() == "" and stdout == ""
    assert leftovers(tmp_path) == []  # no .run.*.csv, no run.csv


def test_closed_pipe_prints_no_broken_pipe_error():
    r, w = os.pipe()
    os.close(r)  # the reader is gone before the first byte: every write is EPIPE
    try:
        done = subprocess.run([EXE, "list", "--json"], stdout=w, stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(w)
    assert "BrokenPipe" not in done.stderr and "Traceback" not in done.stderr, done.stderr
    assert done.stderr == "" and done.returncode == 141
    shell = subprocess.run(["bash", "-c", f"'{EXE}' list --json | head -1"], capture_output=True, text=True,
                           timeout=120)
    assert shell.stdout == "[\n" and shell.stderr == ""




def test_a_video_that_does_not_fit_names_the_users_path(tmpfs, monkeypatch):
    """ffmpeg runs out of room while writing (the estimate made too small on purpose): one line naming
    the user's path and ffmpeg's reason, and no temporary file."""
    small = tmpfs("64k")
    monkeypatch.setattr(render, "video_bytes", lambda *args: 0)
    noise = np.random.default_rng(0).integers(0, 255, (10, 240, 320, 3), dtype=np.uint8)  # incompressible
    with pytest.raises(OutputError) as err:
        render.write(small / "v.mp4", list(noise), 10)
    text = str(err.value)
    assert text.startswith(f"output file {str(small / 'v.mp4')!r} could not be written: ffmpeg: ")
    assert "No space left on device" in text and "\n" not in text and ".v." not in text
    assert leftovers(small) == []
