"""Trajectory: sample times, book states and held inputs of one run, with CSV/NPZ files written whole."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import DynmodelsError, InputError, OutputError


def _reason(err: BaseException) -> str:
    """An OSError's reason without its file name ("No space left on device")."""
    if isinstance(err, OSError) and err.strerror:
        return err.strerror
    return str(err)


def _suffixes(suffixes) -> str:
    suffixes = list(suffixes)
    return suffixes[0] if len(suffixes) == 1 else ", ".join(suffixes[:-1]) + " or " + suffixes[-1]


@contextlib.contextmanager
def _signals_deferred():
    """SIGINT and SIGTERM held back for a few lines (a temporary file's creation and its name's
    assignment), so that the exception their handlers raise finds the name it must clean up."""
    import signal

    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None:
        yield
        return
    held = {signal.SIGINT, signal.SIGTERM}
    old = mask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, old)


def _free_bytes(folder: Path) -> int | None:
    try:
        st = os.statvfs(folder)
    except (OSError, AttributeError):
        return None
    blocks = st.f_bfree if hasattr(os, "geteuid") and os.geteuid() == 0 else st.f_bavail
    return blocks * st.f_frsize


MAX_RESERVE = 64 * 2**20  # the most the probe reserves for real (beyond it the free space is compared)


def check_output(path, suffixes, estimate_bytes: float = 0, *, field: str = "output file") -> Path:
    """Check, before any work, that a file ``path`` ending in one of ``suffixes`` (".csv", ...) can be
    written: its directory exists, it is not itself a directory, a file can be created there (not a
    read-only file system, not denied) and about ``estimate_bytes`` fit (the free space, and a probe file
    beside it given min(estimate_bytes, 64 MiB) with posix_fallocate, then removed). Raises OutputError
    (an InputError) naming ``field`` and the user's path; returns ``Path(path)``."""
    try:
        path = Path(os.fspath(path))
    except TypeError:
        raise InputError(f"{field} must be a path ending in {_suffixes(suffixes)}, got {path!r}") from None
    name = str(path)
    if path.is_dir():
        raise OutputError(f"{field} {name!r} is a directory; give a file name ending in {_suffixes(suffixes)}")
    if path.suffix.lower() not in tuple(s.lower() for s in suffixes):
        raise OutputError(f"{field} {name!r} must end in {_suffixes(suffixes)}")
    parent = path.parent
    if not parent.exists():
        raise OutputError(f"{field} {name!r}: its directory {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise OutputError(f"{field} {name!r}: {str(parent)!r} is not a directory")
    _probe(parent, path.stem, estimate_bytes, f"{field} {name!r}")
    return path


def check_folder(path, estimate_bytes: float = 0, *, field: str = "output folder") -> Path:
    """Check, before any work, that a folder ``path`` can be created (if missing) and written, and that
    about ``estimate_bytes`` fit there: like ``check_output``, probing the folder or, when it does not
    exist yet, its nearest existing ancestor (nothing is created). Returns ``Path(path)``."""
    try:
        path = Path(os.fspath(path))
    except TypeError:
        raise InputError(f"{field} must be a path to a folder, got {path!r}") from None
    name = str(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{field} {name!r} exists and is not a directory")
    ancestor = path
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"{field} {name!r}: {str(ancestor)!r} is not a directory")
    _probe(ancestor, path.name or "folder", estimate_bytes, f"{field} {name!r}")
    return path


def _probe(folder: Path, stem: str, estimate_bytes: float, what: str) -> None:
    """Create a probe file in ``folder``, reserve min(estimate_bytes, MAX_RESERVE) bytes in it (at least
    one), and remove it; a failure (read-only, denied, full) is an OutputError starting with ``what``."""
    try:
        estimate = max(0, int(min(float(estimate_bytes), 2.0**62)))
    except (TypeError, ValueError, OverflowError):
        estimate = 0
    tmp = None
    try:
        with _signals_deferred():
            fd, tmp = tempfile.mkstemp(prefix=f".{stem}.", suffix=".probe", dir=folder)
        try:
            free = _free_bytes(folder)
            if free is not None and estimate > free:
                raise OutputError(f"{what}: no room for about {_size(estimate)} in {str(folder)!r}, whose "
                                  f"file system has {_size(free)} free ({os.strerror(errno.ENOSPC)})", errno.ENOSPC)
            reserve = max(1, min(estimate, MAX_RESERVE))
            try:
                os.posix_fallocate(fd, 0, reserve)
            except AttributeError:  # no posix_fallocate (macOS): a write shows a full disk too
                os.write(fd, b"\0")
            except OSError as err:
                if err.errno not in (errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                    raise
                os.write(fd, b"\0")  # the file system cannot preallocate: write a byte instead
        finally:
            os.close(fd)
    except OutputError:
        raise
    except OSError as err:
        if err.errno in (errno.ENOSPC, errno.EDQUOT):
            text = f"no room for about {_size(max(estimate, 1))} in {str(folder)!r} ({_reason(err)})"
        else:
            text = f"cannot create a file in {str(folder)!r} ({_reason(err)})"
        raise OutputError(f"{what}: {text}", err.errno) from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def _size(n: float) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{int(n)} bytes"


@contextlib.contextmanager
def atomic_path(path, field: str = "output file"):
    """A temporary path beside ``path`` (same suffix) that becomes ``path`` when the block succeeds and
    is removed when it fails or is interrupted (KeyboardInterrupt, the CLI's SIGTERM): the file is whole
    or absent. An OSError of the block or of the rename is raised as OutputError naming ``path``."""
    path = Path(path)
    name = str(path)
    tmp = None
    try:
        with _signals_deferred():
            fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent or ".")
        os.close(fd)
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a finished file gets the usual permissions
        os.replace(tmp, path)
        tmp = None
    except BaseException as err:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        if isinstance(err, DynmodelsError) or not isinstance(err, (OSError, RuntimeError)):
            raise
        text = _reason(err)
        if isinstance(err, RuntimeError):  # mediapy: "Error writing '<tmp>': <ffmpeg's stderr, lines>"
            if tmp is None or os.path.basename(tmp) not in text:
                raise
            lines = [re.sub(r"^(\[[^]]*\]\s*)+", "", ln).strip() for ln in text.splitlines()]
            text = "ffmpeg: " + ([ln for ln in lines if ln][-1])  # its last word: the reason
        if tmp is not None:
            text = text.replace(tmp, name).replace(os.path.basename(tmp), path.name)
        errno_ = err.errno if isinstance(err, OSError) else None
        raise OutputError(f"{field} {name!r} could not be written: {text}", errno_) from err


def estimate_bytes(rows: float, columns: int) -> float:
    """At least how many bytes a trajectory file of ``rows`` samples and ``columns`` numbers a row takes:
    8 a number (an NPZ's float64; a CSV's repr text is 3 to 25 bytes a number, 12 typically), plus the
    header. A lower bound, so that the check before a run never refuses a file that would fit."""
    return float(rows) * columns * 8 + 4096


def write_atomic(path, write, field: str = "output file") -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, then rename: the file is whole or absent."""
    with atomic_path(path, field) as tmp, open(tmp, "wb") as fh:
        write(fh)
    return Path(path)


@dataclass(frozen=True)
class Trajectory:
    """``t`` (N+1,), ``x`` (N+1, n) in the book's state order, ``u`` (N, m): u[k] is held on [t[k], t[k+1]).

    A batch of B runs on one time grid (``simulate`` or ``reference`` from an (B, n) ``x0``) has a leading
    batch axis: ``x`` (B, N+1, n), ``u`` (B, N, m), signals (B, N+1); ``traj[i]`` is run i alone and
    ``traj["theta"]`` is (B, N+1). ``batch`` is B, or None for a single run."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    plant: str = ""
    source: str = ""  # "mujoco", "reference", "scipy" or "closed form"
    meta: dict = field(default_factory=dict)
    signals: dict = field(default_factory=dict)  # name -> (N+1,) or (B, N+1): MuJoCo quantities beside x

    def __post_init__(self):
        n, m = len(self.states), len(self.inputs)
        lead = self.x.shape[:1] if self.x.ndim == 3 else ()
        if (self.t.ndim != 1 or self.x.shape != (*lead, len(self.t), n)
                or self.u.shape != (*lead, len(self.t) - 1, m)):
            raise ValueError(f"inconsistent trajectory shapes t {self.t.shape}, x {self.x.shape}, "
                             f"u {self.u.shape} for (states, inputs) = ({n}, {m})")
        if any(np.shape(v) != (*lead, *self.t.shape) for v in self.signals.values()):
            raise ValueError(f"signals must have the shape {(*lead, *self.t.shape)} of x without its last axis")

    @property
    def batch(self) -> int | None:
        """B, the number of runs of a batched trajectory; None for a single run."""
        return self.x.shape[0] if self.x.ndim == 3 else None

    def __len__(self) -> int:
        """B for a batch; a single run has no length (it is not a sequence of runs)."""
        if self.batch is None:
            raise TypeError("a single-run Trajectory has no len(); len(traj.t) is its number of samples")
        return self.batch

    def __getitem__(self, key):
        """One state (.., N+1), input (.., N) or signal (.., N+1) by name; in a batch, run ``key`` by index."""
        if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
            if self.batch is None:
                raise TypeError(f"a single-run Trajectory is indexed by a state, input or signal name, got {key!r}")
            i = range(self.batch)[key]  # IndexError beyond the batch, negative indices as usual
            return Trajectory(self.t, self.x[i], self.u[i], self.states, self.inputs, self.plant, self.source,
                              dict(self.meta), {k: v[i] for k, v in self.signals.items()})
        name = key
        if name in self.states:
            return self.x[..., self.states.index(name)]
        if name in self.inputs:
            return self.u[..., self.inputs.index(name)]
        if name in self.signals:
            return self.signals[name]
        raise KeyError(f"{name!r} is neither a state {self.states}, an input {self.inputs} nor a signal "
                       f"{tuple(self.signals)}")

    @classmethod
    def stack(cls, runs) -> Trajectory:
        """One batched Trajectory of single runs of one plant on one time grid (the inverse of
        ``traj[i]``); the first run's plant, source and meta."""
        runs = list(runs)
        if not runs or any(r.batch is not None for r in runs):
            raise InputError("runs must be one or more single-run Trajectories")
        first = runs[0]
        for i, r in enumerate(runs[1:], 1):
            if (r.states, r.inputs, r.plant, tuple(r.signals)) != (first.states, first.inputs, first.plant,
                                                                   tuple(first.signals)) \
                    or not np.array_equal(r.t, first.t):
                raise InputError(f"runs[{i}] is not a run of {first.plant or 'the first run'}'s on the same time "
                                 f"grid (states, inputs, signals and t must be the first run's)")
        return cls(first.t, np.stack([r.x for r in runs]), np.stack([r.u for r in runs]), first.states,
                   first.inputs, first.plant, first.source, dict(first.meta),
                   {k: np.stack([r.signals[k] for r in runs]) for k in first.signals})

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    def _header(self) -> str:
        return json.dumps({"plant": self.plant, "source": self.source, "states": self.states,
                           "inputs": self.inputs, "signals": list(self.signals), "meta": self.meta})

    def estimate_bytes(self) -> float:
        """At least how large ``save`` makes the file (``estimate_bytes``)."""
        runs = self.batch or 1
        return estimate_bytes(runs * len(self.t), 1 + len(self.states) + len(self.inputs) + len(self.signals))

    def save(self, path, *, field: str = "output file") -> Path:
        """Write ``.csv`` (one row per sample; the last row's inputs are empty) or ``.npz``, atomically.
        The path is checked first (``check_output``): a missing directory, a directory, a read-only or
        full file system fail before anything is written, naming ``path`` (``field``: what to call it).
        A batch saves as ``.npz`` only (its arrays keep the batch axis); ``traj[i].save`` writes one run."""
        suffixes = (".npz",) if self.batch is not None else (".csv", ".npz")
        if self.batch is not None and Path(os.fspath(path)).suffix.lower() == ".csv":
            raise OutputError(f"{field} {str(path)!r}: a batch of {self.batch} runs saves as .npz (a CSV holds "
                              f"one run: save traj[i] for run i)")
        path = check_output(path, suffixes, self.estimate_bytes(), field=field)
        suffix = path.suffix.lower()
        if suffix == ".npz":
            signals = {f"signal_{k}": v for k, v in self.signals.items()}
            return write_atomic(path, lambda fh: np.savez(fh, t=self.t, x=self.x, u=self.u,
                                                          header=np.array(self._header()), **signals), field)
        return write_atomic(path, self._write_csv, field)

    def _write_csv(self, fh, rows_per_chunk: int = 4096) -> None:
        """The CSV, streamed in chunks of rows (a long run's text is never all in memory at once);
        floats by repr (exact), a NaN (the last row's inputs) as an empty field."""
        u = np.vstack([self.u, np.full((1, len(self.inputs)), np.nan)])
        table = np.column_stack([self.t, self.x, u, *self.signals.values()])
        fh.write(f"# dynmodels trajectory {self._header()}\n".encode())
        fh.write((",".join(("t",) + self.states + self.inputs + tuple(self.signals)) + "\n").encode())
        for i in range(0, len(table), rows_per_chunk):
            lines = (",".join(map(repr, row)) for row in table[i:i + rows_per_chunk].tolist())
            fh.write(("\n".join(lines).replace("nan", "") + "\n").encode())

    @classmethod
    def load(cls, path) -> Trajectory:
        """Read a file written by :meth:`save`."""
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".npz":
            with np.load(path) as data:
                h = json.loads(str(data["header"]))
                return cls(data["t"], data["x"], data["u"], tuple(h["states"]), tuple(h["inputs"]),
                           h["plant"], h["source"], h["meta"],
                           {k: data[f"signal_{k}"] for k in h.get("signals", [])})
        if suffix == ".csv":
            with open(path) as fh:
                h = json.loads(fh.readline().removeprefix("# dynmodels trajectory "))
            table = np.loadtxt(path, delimiter=",", skiprows=2, ndmin=2,
                               converters=lambda s: float(s) if s.strip() else np.nan)
            n, m = len(h["states"]), len(h["inputs"])
            signals = {k: table[:, 1 + n + m + i] for i, k in enumerate(h.get("signals", []))}
            return cls(table[:, 0], table[:, 1:1 + n], table[:-1, 1 + n:1 + n + m], tuple(h["states"]),
                       tuple(h["inputs"]), h["plant"], h["source"], h["meta"], signals)
        raise InputError(f"trajectory file {str(path)!r} must end in .csv or .npz")
