"""Trajectory: sample times, book states and held inputs of one run, with CSV/NPZ files written whole."""

from __future__ import annotations

import contextlib
import json
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import DynmodelsError, InputError, OutputError
from .files import atomic_path, check_output, reason, write_atomic


def table_bytes(rows: float, columns: int) -> float:
    """At least how many bytes a trajectory file of ``rows`` samples and ``columns`` numbers a row takes:
    8 a number (an NPZ's float64; a CSV's repr text is 3 to 25 bytes a number, 12 typically), plus the
    header. A lower bound, so that the check before a run never refuses a file that would fit.

    Parameters
    ----------
    rows : float
        Samples (all runs' of a batch).
    columns : int
        Numbers a sample: t, the states, the inputs, the signals.

    Returns
    -------
    float
        Bytes.

    Examples
    --------
    >>> from dynmodels.trajectory import table_bytes
    >>> table_bytes(1001, 4)
    36128.0
    """
    return float(rows) * columns * 8 + 4096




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

    def __repr__(self) -> str:
        """One line: plant, preset, source, batch size, samples, time range and the names (never the arrays)."""
        preset = self.meta.get("preset") if isinstance(self.meta, dict) else None
        head = " ".join(filter(None, [self.plant or "(no plant)", f"preset={preset!r}" if preset else "",
                                      f"({self.source})" if self.source else ""]))
        runs = f"batch of {self.batch} runs x " if self.batch is not None else ""
        span = f"t {self.t[0]:.6g}..{self.t[-1]:.6g} s" if len(self.t) else "t empty"
        names = f"states ({', '.join(self.states)})"
        if self.inputs:
            names += f", inputs ({', '.join(self.inputs)})"
        if self.signals:
            names += f", signals ({', '.join(self.signals)})"
        return f"<Trajectory {head}: {runs}{len(self.t)} samples, {span}, {names}>"

    def _header_dict(self) -> dict:
        return {"plant": self.plant, "source": self.source, "states": list(self.states),
                "inputs": list(self.inputs), "signals": list(self.signals), "meta": self.meta}

    def _header(self) -> str:
        return json.dumps(self._header_dict())

    def columns(self) -> tuple[str, ...]:
        """The CSV's column names, in order: ``t``, the states, the inputs, the signals."""
        return ("t",) + self.states + self.inputs + tuple(self.signals)

    def file_bytes(self) -> float:
        """At least how large ``save`` makes the file (``table_bytes`` of its samples and columns).

        Returns
        -------
        float
            Bytes.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum").simulate(t_final=1.0).file_bytes()  # 101 samples of t, 2 states, 1 input
        7328.0
        """
        runs = self.batch or 1
        return table_bytes(runs * len(self.t), 1 + len(self.states) + len(self.inputs) + len(self.signals))

    def save(self, path, *, field: str = "output file") -> Path:
        """Write the trajectory to ``path``, a ``.csv`` or ``.npz`` file, whole or not at all.

        A ``.npz`` holds the arrays ``t``, ``x``, ``u``, ``signal_<name>`` and a JSON ``header``. A
        ``.csv`` is a plain table that ``pandas.read_csv(path)`` reads as it is: one header row of column
        names (``columns()``: t, the states, the inputs, the signals), then one row per sample, floats
        written by ``repr`` (exact: ``load`` gives the same bits back), the last row's inputs empty (an
        input is held on [t[k], t[k+1]); there is none after the last sample). The metadata a table
        cannot hold (plant, source, names, parameters, preset, dt) goes to a sidecar JSON file beside
        it, named after the whole CSV name plus ``.json`` (``run.csv`` -> ``run.csv.json``,
        ``sidecar_path``): the name ties it to exactly one CSV, so that it cannot be taken for, or
        overwrite, a ``run.json`` of the user's or belong to a ``run.npz`` beside it, and a listing
        sorts it next to its CSV. Both files are written to temporary names first and renamed only when
        both are whole (the sidecar first, so that a new CSV always finds its sidecar); a failure or an
        interrupt leaves neither file half-written nor any temporary behind.

        Parameters
        ----------
        path : str or os.PathLike
            The file, ending in ``.csv`` or ``.npz`` (a batch: ``.npz`` only; its arrays keep the batch
            axis; ``traj[i].save`` writes run i as a CSV).
        field : str
            What to call the path in an error message ("--out" for the CLI).

        Returns
        -------
        pathlib.Path
            ``path``.

        Raises
        ------
        OutputError
            Before anything is written (``check_output``): a missing directory, a directory, another
            suffix, a read-only or full file system, or a batch saved as CSV; while writing: any OSError,
            naming ``path``, never the temporary name.

        Examples
        --------
        >>> import dynmodels, pandas
        >>> run = dynmodels.load("pendulum").simulate(t_final=0.1)
        >>> run.save("run.csv")                     # also writes run.csv.json
        PosixPath('run.csv')
        >>> pandas.read_csv("run.csv").columns.tolist()
        ['t', 'theta', 'theta_dot', 'u']
        """
        suffixes = (".npz",) if self.batch is not None else (".csv", ".npz")
        if self.batch is not None and Path(os.fspath(path)).suffix.lower() == ".csv":
            raise OutputError(f"{field} {str(path)!r}: a batch of {self.batch} runs saves as .npz (a CSV holds "
                              f"one run: save traj[i] for run i)")
        path = check_output(path, suffixes, self.file_bytes(), field=field)
        suffix = path.suffix.lower()
        if suffix == ".npz":
            signals = {f"signal_{k}": v for k, v in self.signals.items()}
            return write_atomic(path, lambda fh: np.savez(fh, t=self.t, x=self.x, u=self.u,
                                                          header=np.array(self._header()), **signals), field)
        sidecar = sidecar_path(path)
        header = dict(self._header_dict(), format=CSV_FORMAT, csv=path.name, columns=list(self.columns()),
                      rows=len(self.t))
        text = (json.dumps(header, indent=1) + "\n").encode()
        placed = False
        try:
            with atomic_path(path, field) as tmp_csv:
                with open(tmp_csv, "wb") as fh:
                    self.write_csv(fh)
                write_atomic(sidecar, lambda fh: fh.write(text), f"{field} {str(path)!r}'s metadata file")
                placed = True
        except BaseException:
            if placed:  # the CSV's rename failed after the sidecar's: take the sidecar back
                with contextlib.suppress(OSError):
                    os.unlink(sidecar)
            raise
        return path

    def write_csv(self, fh, rows_per_chunk: int = 4096) -> None:
        """Write the CSV table of a single run (``save``'s CSV without its sidecar) to the open binary file
        ``fh``, streamed in chunks of rows (a long run's text is never all in memory at once): a header row
        of ``columns()``, then floats by repr (exact), a NaN (the last row's inputs) as an empty field.

        Parameters
        ----------
        fh : binary file
            Open for writing.
        rows_per_chunk : int, default 4096
            Rows formatted at a time.

        Examples
        --------
        >>> import io, dynmodels
        >>> buffer = io.BytesIO()
        >>> dynmodels.load("pendulum").simulate(t_final=0.01).write_csv(buffer)
        >>> buffer.getvalue().decode().splitlines()[0]
        't,theta,theta_dot,u'
        """
        u = np.vstack([self.u, np.full((1, len(self.inputs)), np.nan)])
        table = np.column_stack([self.t, self.x, u, *self.signals.values()])
        fh.write((",".join(self.columns()) + "\n").encode())
        for i in range(0, len(table), rows_per_chunk):
            lines = (",".join(map(repr, row)) for row in table[i:i + rows_per_chunk].tolist())
            fh.write(("\n".join(lines).replace("nan", "") + "\n").encode())

    @classmethod
    def load(cls, path) -> Trajectory:
        """Read a file written by :meth:`save`: every array and every metadata field as saved, bit for bit.

        A CSV is read with its sidecar ``<name>.csv.json``; a CSV of dynmodels 0.1's first format (its
        metadata on a first ``# dynmodels trajectory {...}`` line, no sidecar) still reads.

        Parameters
        ----------
        path : str or os.PathLike
            A ``.csv`` or ``.npz`` file.

        Returns
        -------
        Trajectory

        Raises
        ------
        InputError
            Naming the file and what is wrong with it: another suffix, a missing or unreadable file, an
            NPZ that is truncated, corrupted or lacks an array, a CSV row that is not numbers or has
            another number of columns, a CSV whose sidecar is missing, not JSON or describes other
            columns or rows.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum").simulate(t_final=0.1).save("run.csv")
        PosixPath('run.csv')
        >>> back = dynmodels.Trajectory.load("run.csv")
        >>> back.plant, back.states
        ('pendulum', ('theta', 'theta_dot'))
        """
        try:
            path = Path(os.fspath(path))
        except TypeError:
            raise InputError(f"trajectory file must be a path ending in .csv or .npz, got {path!r}") from None
        name = str(path)
        suffix = path.suffix.lower()
        if suffix not in (".csv", ".npz"):
            raise InputError(f"trajectory file {name!r} must end in .csv or .npz")
        _readable(path, f"trajectory file {name!r}")
        try:
            return _load_npz(cls, path) if suffix == ".npz" else _load_csv(cls, path)
        except DynmodelsError:
            raise
        except OSError as err:
            raise InputError(f"trajectory file {name!r} could not be read: {reason(err)}") from err


CSV_FORMAT = "dynmodels trajectory csv 2"  # the sidecar's "format": the CSV a plain table, the metadata beside it
_OLD_CSV_HEADER = "# dynmodels trajectory "  # the first CSV format's metadata line


def sidecar_path(path) -> Path:
    """The metadata file of the CSV ``path``: its whole name plus ``.json`` (``run.csv`` -> ``run.csv.json``)."""
    path = Path(path)
    return path.with_name(path.name + ".json")


def _readable(path: Path, what: str) -> None:
    if not path.exists():
        folder = path.parent
        where = "" if folder.is_dir() else f" (its directory {str(folder)!r} does not exist)"
        raise InputError(f"{what} does not exist{where}")
    if path.is_dir():
        raise InputError(f"{what} is a directory, not a file")


def _header_fields(h, what: str) -> dict:
    """The header dict checked: the names a list of strings, meta a dict."""
    if not isinstance(h, dict):
        raise InputError(f"{what} is not a dynmodels trajectory header (a JSON object), got {type(h).__name__}")
    for key in ("states", "inputs"):
        names = h.get(key)
        if not isinstance(names, list) or not all(isinstance(v, str) for v in names):
            raise InputError(f"{what}: {key!r} must be a list of names, got {names!r}")
    signals = h.get("signals", [])
    if not isinstance(signals, list) or not all(isinstance(v, str) for v in signals):
        raise InputError(f"{what}: 'signals' must be a list of names, got {signals!r}")
    if not isinstance(h.get("meta", {}), dict):
        raise InputError(f"{what}: 'meta' must be an object, got {h.get('meta')!r}")
    return {"plant": str(h.get("plant", "")), "source": str(h.get("source", "")), "states": tuple(h["states"]),
            "inputs": tuple(h["inputs"]), "signals": tuple(signals), "meta": h.get("meta", {})}


def _json(text: str, what: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"{what} is not JSON: {err.msg} at line {err.lineno}, column {err.colno}") from None


def _load_npz(cls, path: Path) -> Trajectory:
    import zipfile
    import zlib

    name = str(path)
    what = f"trajectory file {name!r}"
    with open(path, "rb") as fh:
        magic = fh.read(4)
    if not magic:
        raise InputError(f"{what} is empty (0 bytes): not an NPZ archive")
    if magic not in (b"PK\x03\x04", b"PK\x05\x06"):  # np.load would take any other file for a pickle
        raise InputError(f"{what} is not an NPZ archive (it does not start with the ZIP signature PK): "
                         "another kind of file, or corrupted")
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()  # every member's CRC-32: corruption inside the data shows here
    except (zipfile.BadZipFile, EOFError, zlib.error) as err:
        raise InputError(f"{what} is truncated or corrupted (not a whole NPZ archive: {err})") from None
    except ValueError as err:  # a damaged member header: a name that does not decode, a bad field
        raise InputError(f"{what} is corrupted (a damaged ZIP member header: {err})") from None
    try:
        if bad is not None:
            raise InputError(f"{what} is corrupted: the bytes of its array {bad.removesuffix('.npy')!r} fail "
                             "their CRC-32 check")
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in ("t", "x", "u", "header") if k not in data.files]
            if missing:
                raise InputError(f"{what} is not a dynmodels trajectory: it has no array "
                                 f"{', '.join(map(repr, missing))} (arrays: {', '.join(data.files) or 'none'})")
            h = _header_fields(_json(str(data["header"]), f"{what}'s header"), f"{what}'s header")
            absent = [k for k in h["signals"] if f"signal_{k}" not in data.files]
            if absent:
                raise InputError(f"{what}: its header names the signal {absent[0]!r} but it has no array "
                                 f"'signal_{absent[0]}'")
            arrays = {k: data[k] for k in ("t", "x", "u")}
            signals = {k: data[f"signal_{k}"] for k in h["signals"]}
    except DynmodelsError:
        raise
    except (zipfile.BadZipFile, EOFError, zlib.error) as err:
        raise InputError(f"{what} is truncated or corrupted (not a whole NPZ archive: {err})") from None
    except ValueError as err:  # np.load's "Cannot load file containing pickled data", a bad .npy header
        raise InputError(f"{what} is not a dynmodels NPZ trajectory: {err}") from None
    return _build(cls, what, arrays["t"], arrays["x"], arrays["u"], h, signals)


def _build(cls, what, t, x, u, h, signals) -> Trajectory:
    try:
        return cls(t, x, u, h["states"], h["inputs"], h["plant"], h["source"], h["meta"], signals)
    except ValueError as err:
        raise InputError(f"{what}: its arrays do not fit together: {err}") from None


def _load_csv(cls, path: Path) -> Trajectory:
    name = str(path)
    what = f"trajectory file {name!r}"
    sidecar = sidecar_path(path)
    with open(path, encoding="utf-8", errors="replace") as fh:
        first = fh.readline()
    if not first:
        raise InputError(f"{what} is empty (0 bytes): not a trajectory table")
    if first.startswith(_OLD_CSV_HEADER):  # the first format: the metadata on the first line, then the names
        h = _header_fields(_json(first.removeprefix(_OLD_CSV_HEADER), f"{what}'s header line"),
                           f"{what}'s header line")
        skip = 2
    else:
        side = f"its metadata file {str(sidecar)!r}"
        if not sidecar.is_file():
            raise InputError(f"{what}: {side} is missing (Trajectory.save writes the plant, names and "
                             "parameters there, beside the CSV; a CSV alone is a plain table: read it with "
                             "pandas.read_csv)")
        try:
            text = sidecar.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise InputError(f"{what}: {side} could not be read: {reason(err)}") from None
        raw = _json(text, f"{what}: {side}")
        h = _header_fields(raw, f"{what}: {side}")
        expected = ("t",) + h["states"] + h["inputs"] + h["signals"]
        names = tuple(first.rstrip("\r\n").split(","))
        if names != expected:
            raise InputError(f"{what}: its header row {','.join(names)!r} is not the columns its metadata file "
                             f"names, {','.join(expected)!r} (is {sidecar.name!r} another run's?)")
        skip = 1
    n, m, s = len(h["states"]), len(h["inputs"]), len(h["signals"])
    width = 1 + n + m + s
    try:
        with warnings.catch_warnings():  # numpy warns of a table without rows: the check below says so
            warnings.simplefilter("ignore", UserWarning)
            table = np.loadtxt(path, delimiter=",", skiprows=skip, ndmin=2, dtype=np.float64,
                               converters=lambda v: float(v) if v.strip() else np.nan)
    except ValueError:
        raise InputError(f"{what}: {_bad_row(path, skip, width)}") from None
    if table.shape[0] == 0:
        raise InputError(f"{what} has no rows of numbers below its header")
    if table.shape[1] != width:
        raise InputError(f"{what}: its rows have {table.shape[1]} numbers; its metadata names {width} columns")
    if skip == 1 and raw.get("rows") is not None and raw["rows"] != table.shape[0]:
        raise InputError(f"{what} has {table.shape[0]} rows; its metadata file says {raw['rows']} "
                         "(truncated, or another run's metadata)")
    signals = {k: table[:, 1 + n + m + i] for i, k in enumerate(h["signals"])}
    return _build(cls, what, table[:, 0], table[:, 1:1 + n], table[:-1, 1 + n:1 + n + m], h, signals)


def _bad_row(path: Path, skip: int, width: int) -> str:
    """Which line of a CSV numpy could not read, and why (found again line by line: numpy's message counts
    rows its own way)."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        for number, line in enumerate(fh, 1):
            if number <= skip or not line.strip():
                continue
            fields = line.rstrip("\r\n").split(",")
            if len(fields) != width:
                return f"line {number} has {len(fields)} fields, not the {width} of the header"
            for column, value in enumerate(fields, 1):
                try:
                    if value.strip():
                        float(value)
                except ValueError:
                    return f"line {number}, column {column}: {value[:40]!r} is not a number"
    return "a row is not numbers"
