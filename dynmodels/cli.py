"""The dynmodels command: list the plants, cross-check them against the book, simulate, render, plot,
sweep a parameter grid, score the task baselines, and tour them all into a gallery.

One language across the subcommands: ``-o/--out`` for every file or folder written, ``--t-final`` for every
run length (optional: the plant's or the command's default), ``--json`` for data with lists where there are
lists. ``build_parser()`` is the parser; ``reference_markdown()`` renders it as the CLI reference page.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import signal
import subprocess
import sys

from . import check, docs, limits
from .errors import DynmodelsError, InputError
from .files import check_output
from .identify import CRITERIA
from .plants import load, names, plant_class
from .trajectory import table_bytes
from .version import __version__

EXIT_INTERRUPTED = 128 + signal.SIGINT  # 130, as a shell reports a command stopped by Ctrl-C
EXIT_TERMINATED = 128 + signal.SIGTERM  # 143
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE if hasattr(signal, "SIGPIPE") else 1  # 141: `| head` closed stdout

RENDER_T_FINAL = 10.0  # render's default length: the plant's run, at most this [s]
TOUR_T_FINAL = 6.0  # the tour's video length per plant, at most [s]
DEPRECATED = {"--seconds": "--t-final"}  # old spelling -> new (render, tour); kept for one release


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that every temporary file's cleanup runs (like Ctrl-C)."""


def _on_sigterm(signum, frame):
    raise _Terminated()


class _Number(float):
    """A float that remembers how the user wrote it (for messages: ``1e400`` rather than ``inf``)."""

    text = ""


def _number(text: str) -> float:
    try:
        value = _Number(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    value.text = text
    return value


class _Deprecated(argparse.Action):
    """An old spelling of an option, kept for one release: it stores into the new option's ``dest`` and
    says once on stderr which spelling to use. Messages about the value then name the spelling typed."""

    def __init__(self, option_strings, dest, new: str, **kwargs):
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        spelled = dict(getattr(namespace, "spelled", None) or {})
        # the OSMesa fallback's child re-parses the same argv: the parent has said it already
        if spelled.get(self.dest) != option_string and "DYNMODELS_GL_FALLBACK" not in os.environ:
            print(f"dynmodels: {option_string} is deprecated, use {self.new}", file=sys.stderr, flush=True)
        spelled[self.dest] = option_string
        namespace.spelled = spelled
        setattr(namespace, self.dest, values)


def _flag(args, dest: str, flag: str) -> str:
    """The spelling of option ``dest`` that the user typed (a deprecated one, if so), else ``flag``."""
    return (getattr(args, "spelled", None) or {}).get(dest, flag)


def _positive(value, flag: str):
    """``value`` (None passes) a finite number > 0, else InputError naming ``flag``."""
    if value is not None and not (math.isfinite(value) and value > 0):
        raise InputError(f"{flag} must be a finite number > 0, got {getattr(value, 'text', '') or value!r}")
    return value

def _floats(text: str, field: str) -> list[float]:
    try:
        return [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise DynmodelsError(f"{field} must be numbers separated by commas, got {text!r}") from None

def _params(pairs: list[str]) -> dict[str, float]:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise DynmodelsError(f"--param must be NAME=VALUE, got {pair!r}")
        out[key.strip()] = value.strip()  # Param.check says what a bad value should be
    return out

def cmd_list(args) -> int:
    classes = [plant_class(n) for n in names()]
    if args.json:  # states and inputs as lists, as `info --json` gives them
        print(json.dumps([{"plant": c.name, "section": c.section, "equation": c.equations,
                           "states": list(c.states), "inputs": list(c.inputs)} for c in classes], indent=2))
        return 0
    rows = [(c.name, c.section, c.equations, ", ".join(c.states), ", ".join(c.inputs) or "-") for c in classes]
    head = ("plant", "book", "equation", "states", "inputs")
    widths = [max(len(r[i]) for r in rows + [head]) for i in range(len(head))]
    for r in [head, tuple("-" * w for w in widths)] + rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    return 0

def cmd_info(args) -> int:
    info = docs.describe(args.name)  # an unknown name: UnknownPlantError with the closest names
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        print(docs.text(info), end="")
    return 0

def cmd_check(args) -> int:
    selected = args.names or list(names())
    for name in selected:
        plant_class(name)  # an unknown name fails before any work
    results = []
    for name in selected:
        if not args.json:
            print(f"checking {name} ...", file=sys.stderr, flush=True)
        results += check.cross_check(load(name))
    print(check.to_json(results) if args.json else check.table(results))
    failed = [r for r in results if not r.passed]
    if failed and not args.json:
        print(f"\n{len(failed)} of {docs.plural(len(results), 'check')} FAILED", file=sys.stderr)
    return 1 if failed else 0

def cmd_simulate(args) -> int:
    _positive(args.t_final, "--t-final")
    _positive(args.dt, "--dt")
    check_output(args.out, (".csv", ".npz"), field="--out")  # a bad path fails before the plant is built
    plant = load(args.name, args.preset, **_params(args.param))
    t_final = float(plant.t_final if args.t_final is None else args.t_final)
    dt = plant.dt if args.dt is None else args.dt
    limits.check_size("samples", t_final / dt, 8, "shorten --t-final or raise --dt")
    columns = 1 + len(plant.states) + len(plant.inputs)
    check_output(args.out, (".csv", ".npz"), table_bytes(t_final / dt + 1, columns), field="--out")
    kwargs = dict(x0=_floats(args.x0, "--x0") if args.x0 else None, t_final=t_final,
                  u=_floats(args.u, "--u") if args.u else None, dt=None if args.dt is None else float(args.dt))
    traj = plant.reference(**kwargs) if args.reference else plant.simulate(**kwargs)
    path = traj.save(args.out, field="--out")
    print(f"wrote {path}: {len(traj.t)} samples of {', '.join(traj.states)} ({traj.source})")
    return 0

def _size(text: str, suffix: str | None = None, tour: bool = False, t_flag: str = "--t-final"):
    """--size WIDTHxHEIGHT; for ``suffix`` ".mp4" even sides (H.264 in yuv420p; ``tour``: no .gif hint)."""
    try:
        w, h = text.lower().split("x")
        w, h = int(w), int(h)
    except ValueError:
        raise DynmodelsError(f"--size must be WIDTHxHEIGHT, e.g. 640x480; got {text!r}") from None
    from . import render

    render.check_video_args(1.0, (w, h), names=("--fps", "--size", t_flag))
    if suffix is not None:
        render.check_even(w, h, suffix, "--size", gif=not tour)
    return w, h

def _demo(plant, seconds, x0=None):
    """The default run of a render: the plant's check state and input (every channel excited)."""
    cs = check.spec(plant)
    x0 = cs.x0() if x0 is None else x0
    return x0, cs.input(plant.grid(seconds)) if plant.inputs else None

def _render_progress(what: str, stream=None):
    """The render's progress callable (done, total): dynmodels.render's bar where stderr is a terminal;
    elsewhere (a pipe, a log) one short line when done, instead of a carriage-return frame per video frame."""
    from . import render, sweeps

    stream = sys.stderr if stream is None else stream
    if sweeps.watched(stream):
        return render.progress_bar(stream)

    def done_line(done, total):
        if done == total:
            print(f"{what}: {done}/{total} frames", file=stream, flush=True)

    return done_line


def cmd_render(args) -> int:
    from . import render

    t_flag = _flag(args, "t_final", "--t-final")
    _positive(args.t_final, t_flag)
    _positive(args.fps, "--fps")
    _positive(args.speed, "--speed")
    check_output(args.out, render.SUFFIXES, field="--out")
    suffix = os.path.splitext(args.out)[1].lower()
    size = _size(args.size, suffix, t_flag=t_flag)
    plant = load(args.name, args.preset, **_params(args.param))
    from . import tour  # the plant's video length: a scipy plant's spans its dynamics (its draw spec)

    seconds = tour.video_length(plant, RENDER_T_FINAL) if args.t_final is None else float(args.t_final)
    fps = float(args.fps)
    speed = render.video_speed(plant, args.speed, "--speed")  # None: the plant's (the stepper's 0.1)
    render.check_budget(plant, seconds, fps, size, names=(t_flag, "--fps", "--size"), speed=speed,
                        speed_name="--speed")
    n_frames = render.frame_count(seconds, fps, speed)
    check_output(args.out, render.SUFFIXES, render.video_bytes(n_frames, *size, suffix), field="--out")
    x0, u = _demo(plant, render.run_seconds(plant, seconds), _floats(args.x0, "--x0") if args.x0 else None)
    try:
        images = render.frames(plant, x0=x0, seconds=seconds, u=u, fps=fps, size=size,
                               camera=args.camera, progress=_render_progress(f"render {plant.name}"),
                               ghost=args.ghost, overlay=not args.no_overlay, speed=speed)
    except render.RenderError as egl_error:
        if os.environ.get("MUJOCO_GL") != "egl" or "DYNMODELS_GL_FALLBACK" in os.environ:
            raise
        # EGL failed: the GL backend is fixed when mujoco is imported, so OSMesa needs a fresh process
        reason = render.probe("osmesa")
        if reason is not None:
            raise render.RenderError(f"{egl_error}\nOSMesa, the fallback, failed too: {reason}") from None
        env = {**os.environ, "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa", "DYNMODELS_GL_FALLBACK": "1"}
        return _child([sys.executable, "-m", "dynmodels.cli", *(args.argv or sys.argv[1:])], env)
    path = render.write(args.out, images, fps, field="--out")
    slowed = f" ({render.speed_label(speed)})" if speed != 1 else ""
    print(f"wrote {path}: {docs.plural(len(images), 'frame')} at {fps:g} fps{slowed}")
    return 0


def _child(command, env) -> int:
    """Run ``command`` and return its exit status; interrupted, pass SIGTERM on (the child removes its
    own temporary file, as this process does) instead of subprocess.run's SIGKILL."""
    proc = subprocess.Popen(command, env=env)
    try:
        return proc.wait()
    except BaseException:
        with contextlib.suppress(OSError):
            proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=30)
        except BaseException:
            proc.kill()
            raise
        raise

def cmd_plot(args) -> int:
    from . import plot

    check_output(args.out, (".png",), plot.PNG_ESTIMATE, field="--out")
    path = plot.plot(args.name, args.out, args.preset, **_params(args.param))
    print(f"wrote {path}")
    return 0

def cmd_tour(args) -> int:
    from . import tour

    t_flag = _flag(args, "t_final", "--t-final")
    _positive(args.fps, "--fps")
    _positive(args.t_final, t_flag)
    size = _size(args.size, ".mp4", tour=True, t_flag=t_flag)
    plants = None if args.plants is None else tour.select(args.plants, "--plants")
    return tour.run(args.out, fps=float(args.fps), size=size, seconds=float(args.t_final), plants=plants,
                    field="--out", ghost=not args.no_ghost)

def cmd_baselines(args) -> int:
    from . import baselines, suite

    tasks = suite.ALL_TASKS if args.tasks is None else baselines.select(args.tasks, "--tasks")
    if args.seeds < 1:
        raise InputError(f"--seeds must be a whole number >= 1 (episodes per policy), got {args.seeds}")
    randomize = 0.0 if args.randomize is None else _positive(args.randomize, "--randomize")
    scores = []
    for d, t in tasks:  # a task at a time, so that stderr says how far it is
        scores += baselines.compare([(d, t)], range(args.seeds), randomize)
        if not args.json:
            print(f"{baselines.task_name(d, t)}: done", file=sys.stderr)
    print(json.dumps(baselines.as_dicts(scores), indent=2) if args.json else baselines.table(scores))
    return 0


def _grid(specs: list[str]) -> dict[str, list[float]]:
    """--grid NAME=A:B:N (N values from A to B, both included) or NAME=V1,V2,... (the values), in order."""
    grid = {}
    for spec in specs:
        key, sep, text = spec.partition("=")
        key, text = key.strip(), text.strip()
        if not sep or not key or not text:
            raise InputError(f"--grid must be NAME=A:B:N (N values from A to B) or NAME=V1,V2,...; got {spec!r}")
        if key in grid:
            raise InputError(f"--grid: parameter {key!r} is given twice; give each parameter once")
        if ":" not in text:
            grid[key] = _floats(text, f"--grid {key}")
            continue
        parts = text.split(":")
        try:
            a, b, n = float(parts[0]), float(parts[1]), float(parts[2])
            if len(parts) != 3:
                raise ValueError
        except (ValueError, IndexError):
            raise InputError(f"--grid {key}=A:B:N must be two numbers and a count, got {text!r}") from None
        if not (math.isfinite(a) and math.isfinite(b)):
            raise InputError(f"--grid {key}=A:B:N must have finite ends, got {text!r}")
        if not (n == round(n) and n >= 2):
            raise InputError(f"--grid {key}=A:B:N: N must be a whole number >= 2 (for one value write "
                             f"{key}=V), got {parts[2]!r}")
        import numpy as np

        grid[key] = [float(v) for v in np.linspace(a, b, int(n))]
    return grid

def cmd_sweep(args) -> int:
    import time

    from .sweeps import SUFFIXES, sweep

    _positive(args.t_final, "--t-final")
    _positive(args.dt, "--dt")
    check_output(args.out, SUFFIXES, field="--out")  # a bad path fails before any work
    grid = _grid(args.grid)
    x0 = None
    if args.x0:
        rows = [_floats(row, "--x0") for row in args.x0.split(";")]
        x0 = rows[0] if len(rows) == 1 else rows
    start = time.perf_counter()
    ds = sweep(args.name, grid, x0=x0, t_final=None if args.t_final is None else float(args.t_final),
               u=_floats(args.u, "--u") if args.u else None, dt=None if args.dt is None else float(args.dt),
               integrator=args.integrator, params=_params(args.param), preset=args.preset, engine=args.engine,
               ray_address=args.ray_address, progress=not args.quiet, chunk=args.chunk, out=args.out,
               field="--out")
    seconds = time.perf_counter() - start
    points = math.prod(len(v) for v in grid.values())
    runs = ds.sizes.get("run", 1)
    steps = points * runs * (ds.sizes["time"] - 1)
    print(f"wrote {args.out}: {docs.plural(points, 'point')} x {docs.plural(runs, 'run')}, "
          f"{docs.plural(steps, 'step')} in {seconds:.3g} s ({args.engine} engine)")
    return 0


# --- dynmodels identify ---------------------------------------------------------------------------------
REPORT_SUFFIXES = (".json", ".md", ".png")  # -o: the report as JSON or Markdown, the plot as a PNG


def _names(text: str | None, field: str) -> list[str]:
    """Comma-separated names (``B,K``), each stripped; None -> []."""
    if text is None:
        return []
    names = [v.strip() for v in text.split(",")]
    if not all(names):
        raise InputError(f"{field} must be names separated by commas, got {text!r}")
    return names


def _pairs(text: str | None, field: str, known: tuple[str, ...], what: str) -> dict[str, str]:
    """``NAME`` or ``NAME=COLUMN`` entries (comma-separated) as {name: column}; each name one of ``known``."""
    from .params import closest

    out = {}
    for entry in _names(text, field):
        name, sep, column = (v.strip() for v in entry.partition("="))
        if not name or (sep and not column):
            raise InputError(f"{field} must be NAME or NAME=COLUMN entries separated by commas, got {entry!r}")
        if known and name not in known:
            raise InputError(f"{field}: {name!r} is not {what}{closest(name, known)}; {what}s: {', '.join(known)}")
        if name in out:
            raise InputError(f"{field}: {name!r} is given twice")
        out[name] = column or name
    return out


def _data_what(path) -> str:
    return f"data file {str(path)!r}"


def _read_table(path) -> tuple[dict, list[int], str]:
    """The columns of a CSV with a header row naming them: ({name: (R,) floats, an empty field NaN}, the
    file's line number of each row, what the messages call the file). Lines starting with ``#`` before the
    header are comments."""
    import csv

    import numpy as np

    what = _data_what(path)
    try:
        fh = open(path, newline="", encoding="utf-8-sig")
    except OSError as err:
        from .files import reason

        raise InputError(f"{what} could not be read: {reason(err)}") from None
    with fh:
        try:
            reader = csv.reader(fh)
            header, lines, rows = None, [], []
            for row in reader:
                if not row or not "".join(row).strip():  # a blank line
                    continue
                if header is None:
                    if row[0].lstrip().startswith("#"):
                        continue
                    header = [c.strip() for c in row]
                    if header and header[-1] == "" and len(header) > 1:  # a trailing comma: no column
                        header = header[:-1]
                    continue
                if len(row) == len(header) + 1 and row[-1].strip() == "":  # the header's trailing comma, again
                    row = row[:-1]
                if len(row) != len(header):
                    raise InputError(f"{what}: line {reader.line_num} has {len(row)} fields, not the "
                                     f"{len(header)} of its header row")
                values = []
                for j, cell in enumerate(row):
                    try:
                        values.append(float(cell) if cell.strip() else float("nan"))
                    except ValueError:
                        raise InputError(f"{what}: line {reader.line_num}, column {header[j]!r}: {cell[:40]!r} "
                                         f"is not a number") from None
                rows.append(values)
                lines.append(reader.line_num)
        except UnicodeDecodeError:
            raise InputError(f"{what} is not a text file (not UTF-8): a CSV with a header row is expected") from None
        except csv.Error as err:
            raise InputError(f"{what}: line {reader.line_num} is not CSV: {err}") from None
    if header is None:
        raise InputError(f"{what} is empty: a CSV with a header row naming its columns is expected")
    if "" in header:
        raise InputError(f"{what}: its header row names no column {header.index('') + 1}: every column needs a name")
    twice = sorted({c for c in header if header.count(c) > 1})
    if twice:
        raise InputError(f"{what}: its header row names the column {twice[0]!r} twice")
    if not rows:
        raise InputError(f"{what} has no rows of numbers below its header row")
    table = np.array(rows, dtype=float)
    return {c: table[:, j] for j, c in enumerate(header)}, lines, what


def _read_data(path) -> tuple[dict, list[int] | None, str]:
    """The data file's columns: a dynmodels trajectory (.npz, or a .csv with its sidecar) through
    ``Trajectory.load`` (columns t, the states, the inputs (N rows), the signals), else a plain CSV table."""
    from pathlib import Path

    from .trajectory import Trajectory, sidecar_path

    what = _data_what(path)
    p = Path(path)
    if p.suffix.lower() not in (".csv", ".npz"):
        raise InputError(f"{what} must end in .csv (a table with a header row) or .npz (a dynmodels trajectory)")
    if not p.exists():
        raise InputError(f"{what} does not exist")
    if p.is_dir():
        raise InputError(f"{what} is a directory, not a file")
    if p.suffix.lower() == ".npz" or sidecar_path(p).is_file():
        traj = Trajectory.load(p)
        if traj.batch is not None:
            raise InputError(f"{what} holds a batch of {traj.batch} runs; fit its runs one by one")
        columns = {"t": traj.t, **{s: traj.x[:, i] for i, s in enumerate(traj.states)},
                   **{s: traj.u[:, i] for i, s in enumerate(traj.inputs)}, **traj.signals}
        lines = list(range(2, len(traj.t) + 2)) if p.suffix.lower() == ".csv" else None
        return columns, lines, what
    return _read_table(p)


def _column(columns: dict, name: str, what: str, role: str, hint: str):
    if name not in columns:
        from .params import closest

        raise InputError(f"{what} has no column {name!r} ({role}){closest(name, columns)}; its columns: "
                         f"{', '.join(columns)}; {hint}")
    return columns[name]


def _finite_column(values, column: str, lines, what: str, role: str, last_may_be_empty: bool = False) -> None:
    """A NaN or inf names its line (a CSV) or sample; an input's last row may be empty: it acts on no sample."""
    import numpy as np

    check = values[:-1] if last_may_be_empty and len(values) > 1 else values
    bad = ~np.isfinite(check)
    if bad.any():
        k = int(np.argmax(bad))
        where = f"line {lines[k]}" if lines else f"sample {k}"
        raise InputError(f"{what}: column {column!r} ({role}), {where}: {float(check[k])!r} is not a finite number "
                         f"(fill or cut missing samples before fitting)")


def _identify_data(args, plant):
    """(t, u, y, outputs) read from the data file as --time/--dt, --inputs and --outputs name them."""
    import numpy as np

    columns, lines, what = _read_data(args.data)
    inputs = _pairs(args.inputs, "--inputs", plant.inputs, f"an input of {plant.name}")
    inputs = {i: inputs.get(i, i) for i in plant.inputs}
    if args.dt is not None and args.time is not None:
        raise InputError("give --time (the data file's time column) or --dt (no time column), not both")
    if args.dt is not None:
        _positive(args.dt, "--dt")
        n = len(next(iter(columns.values())))
        t = np.arange(n) * float(args.dt)
        time_column = None
    else:
        time_column = args.time or "t"
        t = _column(columns, time_column, what, "the time", "name it with --time COLUMN, or give --dt DT for "
                    "samples DT seconds apart from 0")
        _finite_column(t, time_column, lines, what, "the time")
    observable = (*plant.states, *plant.measurements)
    if args.outputs is None:
        taken = {time_column, *inputs.values()}
        outputs = {o: o for o in observable if o in columns and o not in taken}
        if not outputs:
            raise InputError(f"{what} has no column named as a state or measurement of {plant.name} "
                             f"({', '.join(observable)}): name the outputs with --outputs NAME[=COLUMN],... "
                             f"(its columns: {', '.join(columns)})")
    else:
        outputs = _pairs(args.outputs, "--outputs", observable, f"a state or measurement of {plant.name}")
    u_cols = []
    for name, column in inputs.items():
        values = _column(columns, column, what, f"the input {name}", f"name its column with --inputs {name}=COLUMN")
        _finite_column(values, column, lines, what, f"the input {name}", last_may_be_empty=len(values) == len(t))
        u_cols.append(values)
    y_cols = []
    for name, column in outputs.items():
        values = _column(columns, column, what, f"the output {name}", f"name its column with --outputs {name}=COLUMN")
        _finite_column(values, column, lines, what, f"the output {name}")
        y_cols.append(values)
    u = np.column_stack(u_cols) if u_cols else None
    return t, u, np.column_stack(y_cols), tuple(outputs)


def _settings(pairs: list[str], flag: str) -> dict[str, float]:
    out = {}
    for pair in pairs:
        key, sep, value = (v.strip() for v in pair.partition("="))
        if not sep or not key or not value:
            raise InputError(f"{flag} must be NAME=VALUE, got {pair!r}")
        try:
            out[key] = float(value)
        except ValueError:
            raise InputError(f"{flag} {key}: the value must be a number, got {value!r}") from None
    return out


def _bounds_arg(pairs: list[str]) -> dict[str, tuple[float, float]]:
    out = {}
    for pair in pairs:
        key, sep, text = (v.strip() for v in pair.partition("="))
        low, colon, high = text.partition(":")
        try:
            if not sep or not key or not colon:
                raise ValueError
            out[key] = (float(low), float(high))
        except ValueError:
            raise InputError(f"--bound must be NAME=LOW:HIGH (numbers), got {pair!r}") from None
    return out


def cmd_identify(args) -> int:
    from .files import write_atomic
    from .identify import identify

    outs = [check_output(path, REPORT_SUFFIXES, field="--out") for path in args.out]  # before any work
    suffixes = [p.suffix.lower() for p in outs]
    if len(set(map(str, outs))) != len(outs):
        raise InputError(f"--out names the same file twice: {', '.join(map(str, outs))}")
    plant = load(args.name, args.preset, **_params(args.param))
    params = _names(args.params, "--params")
    values = _settings(args.set, "--set")
    for name in values:
        if name in plant.params:
            raise InputError(f"--set {name}: {name} is a parameter of {plant.name}; give its value (held, or the "
                             f"start of a fitted one) with --param {name}=VALUE")
    if args.x0 is None or args.x0.strip() == "fit":
        x0 = "fit" if args.x0 is not None else None
    else:
        x0 = _floats(args.x0, "--x0 (or 'fit')")
    if args.max_evaluations < 1:
        raise InputError(f"--max-evaluations must be a whole number >= 1, got {args.max_evaluations}")
    t, u, y, outputs = _identify_data(args, plant)
    options = {} if args.tolerance is None else {"tolerance": float(args.tolerance)}
    result = identify(plant, t=t, u=u, y=y, params=params, outputs=outputs, x0=x0, criterion=args.criterion,
                      values=values, bounds=_bounds_arg(args.bound), max_evaluations=args.max_evaluations, **options)
    report = result.to_dict()
    for path, suffix in zip(outs, suffixes):
        if suffix == ".png":
            result.plot(path)
        else:
            text = json.dumps(report, indent=2) + "\n" if suffix == ".json" else result.markdown()
            write_atomic(path, lambda fh, text=text: fh.write(text.encode()), field="--out")
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(_identify_summary(result), end="")
    for path in outs:
        print(f"wrote {path}", file=sys.stderr if args.json else sys.stdout)
    return 0


def _identify_summary(result) -> str:
    units = {p.name: p.unit for p in result.plant.parameters}
    lines = [f"{result.plant.name}: {result.criterion} error over {docs.plural(len(result.t), 'sample')} of "
             f"{', '.join(result.outputs)}"]
    rows = [(k, f"{v:.6g}", f"+- {result.stderr[k]:.3g}", f"95 % [{result.interval[k][0]:.6g}, "
             f"{result.interval[k][1]:.6g}]", units.get(k, "")) for k, v in result.estimates.items()]
    if result.x0_stderr is not None:
        rows += [(f"x0.{s}", f"{v:.6g}", f"+- {result.x0_stderr[s]:.3g}", "", "")
                 for s, v in zip(result.plant.states, result.x0)]
    widths = [max(len(r[i]) for r in rows) for i in range(5)] if rows else []
    lines += ["  " + "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    lines += [f"  {o}: RMSE {result.rmse[o]:.4g}, fit {result.fit_percent[o]:.2f} %" for o in result.outputs]
    lines.append(f"  {result.evaluations} model runs ({docs.plural(result.jacobians, 'Jacobian')}); {result.message}")
    return "\n".join(lines) + "\n"


def _add_t_final(p, default: str, value=None, old: tuple[str, ...] = ()) -> None:
    """``--t-final``, the run length in every command that takes one, and its deprecated old spellings."""
    p.add_argument("--t-final", type=_number, default=value, metavar="T", help=f"run length [s] (default: {default})")
    for flag in old:
        p.add_argument(flag, dest="t_final", type=_number, metavar="T", default=argparse.SUPPRESS, action=_Deprecated,
                       new=DEPRECATED[flag], help=f"deprecated spelling of {DEPRECATED[flag]}, kept for one "
                       f"release (prints a warning)")


def _add_out(p, what: str, **kwargs) -> None:
    """``-o/--out``: every file or folder a command writes."""
    p.add_argument("-o", "--out", metavar="PATH", help=what, **kwargs)


def _add_plant_params(p) -> None:
    p.add_argument("--preset", help="a named parameter set (`dynmodels info NAME` lists them)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter's value; repeat for more (applied after --preset)")


class _HelpFormatter(argparse.HelpFormatter):
    """argparse's, with an option's default value appended to its help where the help does not say it (the
    reference page has a column for it instead: the help texts themselves do not repeat it)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default not in (None, False, [], argparse.SUPPRESS) and "default" not in text:
            text += " (default: %(default)s)"
        return text


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of the ``dynmodels`` command, every subcommand with its options.

    ``main`` parses with it; ``reference_markdown`` renders it as the CLI reference.

    Returns
    -------
    argparse.ArgumentParser
        The parser: ``parse_args`` gives a Namespace whose ``run`` is the subcommand's function.

    Examples
    --------
    >>> from dynmodels.cli import build_parser
    >>> build_parser().parse_args(["simulate", "pendulum", "-o", "run.csv"]).t_final is None
    True
    """
    parser = argparse.ArgumentParser(prog="dynmodels", description=__doc__.split("\n\n")[0],
                                     formatter_class=_HelpFormatter)
    parser.add_argument("--version", action="version", version=f"dynmodels {__version__}",
                        help="print `dynmodels VERSION` and exit")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                help="what to do; `dynmodels COMMAND --help` says more")

    def command(name, **kwargs):
        return sub.add_parser(name, formatter_class=_HelpFormatter, **kwargs)

    # in the order of `dynmodels --help`
    for add in (_add_list, _add_info, _add_check, _add_simulate, _add_render, _add_plot, _add_baselines,
                _add_tour, _add_sweep, _add_identify):
        add(command)
    return parser


def _add_list(command) -> None:
    p = command("list", help="the plants: book section, equation, states, inputs")
    p.add_argument("--json", action="store_true", help="the same, as JSON (states and inputs as lists)")
    p.set_defaults(run=cmd_list)


def _add_info(command) -> None:
    p = command("info", help="one plant: parameters (units, ranges, sources), presets, cameras, "
                                    "dm_control tasks, figures, default run")
    p.add_argument("name", metavar="NAME", help="a plant (`dynmodels list` names them)")
    p.add_argument("--json", action="store_true", help="the same, as JSON")
    p.set_defaults(run=cmd_info)


def _add_check(command) -> None:
    p = command("check", help="cross-check MuJoCo against the book's equations")
    p.add_argument("names", nargs="*", metavar="NAME", help="the plants to check (default: every plant)")
    p.add_argument("--json", action="store_true", help="every check with its numbers, as JSON")
    p.set_defaults(run=cmd_check)


def _add_simulate(command) -> None:
    p = command("simulate", help="simulate a plant and write its trajectory (.csv or .npz)")
    p.add_argument("name", metavar="NAME", help="a plant (`dynmodels list` names them)")
    _add_t_final(p, "the plant's t_final, as `dynmodels info NAME` shows it")
    p.add_argument("--x0", help="initial state, comma-separated, book order (default: the plant's x0)")
    p.add_argument("--u", help="a constant input, comma-separated, book order (default zero)")
    p.add_argument("--dt", type=_number, help="step [s] (default: the model's)")
    _add_plant_params(p)
    p.add_argument("--reference", action="store_true", help="the book's ODE (scipy) instead of MuJoCo")
    _add_out(p, "output file, .csv or .npz (written whole or not at all)", required=True)
    p.set_defaults(run=cmd_simulate)


def _add_render(command) -> None:
    p = command("render", help="a headless video (.mp4 or .gif) of a plant")
    p.add_argument("name", metavar="NAME", help="a plant (`dynmodels list` names them)")
    _add_plant_params(p)
    _add_t_final(p, f"the time its dynamics need where its draw spec says (the tanks', the populations'), "
                    f"else the plant's t_final, at most {RENDER_T_FINAL:g} s", old=("--seconds",))
    p.add_argument("--fps", type=_number, default=30.0, help="frames per second of video")
    p.add_argument("--size", default="640x480", metavar="WxH", help="frame size, WIDTHxHEIGHT in pixels")
    p.add_argument("--speed", type=_number, help="simulated seconds per second of video, e.g. 0.1 for slow "
                   "motion x1/10 (default: the plant's, 1 but for fast plants: the stepper's 0.1); --t-final "
                   "stays the simulated length")
    p.add_argument("--camera", help="a camera of the model (default: its first; `dynmodels info NAME` lists them)")
    p.add_argument("--x0", help="initial state, comma-separated, book order (default: the plant's check state)")
    p.add_argument("--ghost", action="store_true", help="draw the book's ODE from the same start and inputs as a "
                   "second body, outlined in green over MuJoCo's (MuJoCo plants)")
    p.add_argument("--no-overlay", action="store_true", help="no text (time, states, inputs) in the frame")
    _add_out(p, "output .mp4 or .gif (written whole or not at all)", required=True)
    p.set_defaults(run=cmd_render)


def _add_plot(command) -> None:
    p = command("plot", help="MuJoCo against the book's ODE, with the error on a log axis, to PNG")
    figures = [f"{fig} ({c.name})" for c in (plant_class(n) for n in names()) for fig in c.figures]
    p.add_argument("name", metavar="NAME", help="a plant, or one of the book's figures that a plant draws: "
                   + (", ".join(figures) or "none"))
    _add_plant_params(p)
    _add_out(p, "output .png (written whole or not at all)", required=True)
    p.set_defaults(run=cmd_plot)


def _add_baselines(command) -> None:
    p = command("baselines", help="mean per-step reward of each task's classical baseline, the zero "
                                         "action and random actions over seeded episodes")
    p.add_argument("--tasks", nargs="+", metavar="TASK",
                   help="domains (cartpole) or DOMAIN-TASK (cartpole-balance), as the table prints them "
                        "(default: every task)")
    p.add_argument("--seeds", type=int, default=10, metavar="N", help="episodes per policy, seeds 0..N-1")
    p.add_argument("--randomize", type=_number, metavar="W",
                   help="also a row per task with every mass, inertia, length, stiffness and damping drawn "
                        "+-W (relative, e.g. 0.2) each episode; the baselines stay designed on the nominal plant")
    p.add_argument("--json", action="store_true", help="every score, as JSON")
    p.set_defaults(run=cmd_baselines)


def _add_tour(command) -> None:
    p = command("tour", help="check every plant, and render and plot each into a gallery")
    _add_out(p, "gallery folder", default="renders")
    p.add_argument("--plants", nargs="+", metavar="NAME",
                   help="only these plants, merged into the gallery already in --out (the other plants' "
                        "rows and files stay as they are); default: every plant, the gallery rewritten")
    p.add_argument("--fps", type=_number, default=30.0, help="frames per second of each video")
    p.add_argument("--size", default="640x480", metavar="WxH", help="frame size, WIDTHxHEIGHT in pixels")
    _add_t_final(p, f"each plant's t_final, at most {TOUR_T_FINAL:g} s (the time its dynamics need where its draw "
                    f"spec says: the tanks', the populations')", value=TOUR_T_FINAL, old=("--seconds",))
    p.add_argument("--no-ghost", action="store_true", help="no ghost of the book's ODE in the MuJoCo videos")
    p.set_defaults(run=cmd_tour)


def _add_sweep(command) -> None:
    p = command("sweep", help="simulate a plant at every point of a parameter grid, to one netCDF "
                                     "file (.nc, an xarray Dataset; docs/sweeps.md)")
    p.add_argument("name", metavar="NAME", help="a plant (`dynmodels list` names them)")
    p.add_argument("--grid", action="append", required=True, metavar="NAME=A:B:N|NAME=V1,V2,...",
                   help="a swept parameter: N values from A to B (both included), or a list; repeat for more "
                        "(an outer product, in the order given)")
    _add_t_final(p, "the plant's t_final")
    p.add_argument("--x0", help="initial state, comma-separated, book order; runs separated by ';' (a batch)")
    p.add_argument("--u", help="a constant input, comma-separated, book order (default zero)")
    p.add_argument("--dt", type=_number, help="step [s] (default: the model's)")
    p.add_argument("--integrator", help="MuJoCo's integrator (default: the model's)")
    p.add_argument("--preset", help="a named parameter set (`dynmodels info NAME` lists them)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a fixed parameter (not swept); repeat for more")
    p.add_argument("--engine", choices=("local", "ray"), default="local",
                   help="local: this process; ray: Ray tasks (pip install \"dynmodels[ray]\")")
    p.add_argument("--ray-address", help="with --engine ray: the cluster's address ('auto', 'ray://HOST:10001'); "
                                         "default: a new local Ray instance")
    p.add_argument("--chunk", type=int, help="points per rollout call or Ray task (default: by the cores)")
    p.add_argument("--quiet", action="store_true", help="no progress (a bar only where stderr is a terminal; "
                                                        "elsewhere one line when done)")
    _add_out(p, "output file, .nc (written whole or not at all)", required=True)
    p.set_defaults(run=cmd_sweep)


def _identify_default(name: str):
    import inspect

    from .identify import identify

    return inspect.signature(identify).parameters[name].default


def _add_identify(command) -> None:
    p = command("identify", help="fit a plant's parameters (and x0, sensor and input gains and offsets) to "
                                 "measured data in a CSV: estimates, standard errors, intervals and the fit")
    p.add_argument("name", metavar="NAME", help="a plant (`dynmodels list` names them)")
    p.add_argument("data", metavar="DATA", help="the measurements: a .csv whose header row names its columns (a "
                   "file `dynmodels simulate` wrote, or any table), or a trajectory .npz; an input's last row may "
                   "be empty (it acts on no sample)")
    p.add_argument("--params", metavar="NAME,...", help="what is fitted: the plant's parameters, and the gains "
                   "and offsets of the outputs and inputs, `OUTPUT.gain`, `OUTPUT.offset`, `INPUT.gain`, "
                   "`INPUT.offset` (e.g. B,K or R1,R2,q_i.gain,h2.offset)")
    p.add_argument("--outputs", metavar="NAME[=COLUMN],...", help="what the data measure: states or measurements "
                   "of the plant, each read from the column of its name or from COLUMN (default: every column "
                   "named as a state or measurement)")
    p.add_argument("--inputs", metavar="NAME=COLUMN,...", help="the column of each of the plant's inputs (default: "
                   "the column of the input's own name)")
    p.add_argument("--time", metavar="COLUMN", help="the time column, evenly spaced seconds (default: t)")
    p.add_argument("--dt", type=_number, help="for a file without a time column: the samples are DT seconds apart, "
                   "from 0")
    p.add_argument("--x0", help="the initial state: 'fit' (estimated with the parameters) or numbers, "
                   "comma-separated, book order (default: the plant's x0)")
    p.add_argument("--criterion", choices=CRITERIA, default="simulation",
                   help="simulation: the output error of one run over the record; prediction: the one-step-ahead "
                        "error from every measured state")
    _add_plant_params(p)
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a sensor's or input's gain or offset (e.g. h2.offset=0.5): held at VALUE, or the start "
                        "of a fitted one; repeat for more (a plant parameter: --param)")
    p.add_argument("--bound", action="append", default=[], metavar="NAME=LOW:HIGH",
                   help="bounds of a fitted quantity, within its parameter's range; repeat for more")
    p.add_argument("--max-evaluations", type=int, default=_identify_default("max_evaluations"), metavar="N",
                   help="the optimiser's budget of residual evaluations")
    p.add_argument("--tolerance", type=_number, metavar="TOL",
                   help="the optimiser's relative tolerances on the step, the cost and the gradient (default: "
                        f"identify's, {_identify_default('tolerance'):g})")
    _add_out(p, "a report (.json: the result's to_dict; .md: its tables) or the plot (.png: measured against "
                "fitted, residuals), written whole or not at all; repeat for more", action="append", default=[])
    p.add_argument("--json", action="store_true", help="the report as JSON on stdout instead of the summary")
    p.set_defaults(run=cmd_identify)


# --- the reference page ------------------------------------------------------------------------------

def _commands(parser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    """(name, help line, parser) of each subcommand, in the order of ``dynmodels --help``."""
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return [(choice.dest, choice.help, action.choices[choice.dest]) for choice in action._choices_actions]


def _cell(text: str) -> str:
    """Markdown (with `code` spans) for a table cell, where a bare pipe would end the cell: escaped as ``\\|``
    in text, and in a code span (where Python-Markdown would show the backslash) the span is written as HTML
    ``<code>`` with ``&#124;``."""
    import html

    parts = text.split("`")
    if len(parts) % 2 == 0:  # an unpaired backtick: no code spans, plain text
        return text.replace("|", "\\|")
    out = []
    for i, part in enumerate(parts):
        if i % 2 == 0:
            out.append(part.replace("|", "\\|"))
        elif "|" in part:
            out.append("<code>" + html.escape(part, quote=False).replace("|", "&#124;") + "</code>")
        else:
            out.append(f"`{part}`")
    return "".join(out)


def _usage(parser) -> str:
    """The usage line(s) at a fixed width (not the terminal's), so the page is the same on every machine."""
    formatter = argparse.HelpFormatter(parser.prog, width=100)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups, prefix="")
    return formatter.format_help().strip()


def _value(action) -> str:
    """What an option takes, as in --help: nothing for a switch, else its metavar (or choices)."""
    if action.nargs == 0:
        return ""
    if action.metavar is not None:
        name = action.metavar
    elif action.choices:
        name = "{" + ",".join(map(str, action.choices)) + "}"
    else:
        name = action.dest.upper() if action.option_strings else action.dest
    return {"+": f"{name} [{name} ...]", "*": f"[{name} ...]", "?": f"[{name}]"}.get(action.nargs, name)


def _default(action) -> str:
    if action.required and action.nargs not in ("?", "*"):  # argparse marks a "*" positional required too
        return "required"
    if action.default in (None, False, [], argparse.SUPPRESS) or action.nargs == 0:
        return ""
    return f"`{action.default}`"


def reference_markdown() -> str:
    """The whole command line as Markdown, generated from ``build_parser()`` only: the command's usage and
    global options, then a section per subcommand with its help line, usage and a table of its options and
    positionals (flags, value, default, help).

    Returns
    -------
    str
        The page, ending in a newline; the docs site writes it out as its CLI reference.

    Examples
    --------
    >>> from dynmodels.cli import reference_markdown
    >>> "## dynmodels simulate" in reference_markdown()
    True
    """
    parser = build_parser()

    def table(p) -> list[str]:
        rows = ["| Option | Value | Default | Help |", "| --- | --- | --- | --- |"]
        for action in p._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            flags = ", ".join(f"`{s}`" for s in action.option_strings) or f"`{_value(action)}`"
            value = f"`{_value(action)}`" if action.option_strings and _value(action) else ""
            rows.append(f"| {_cell(flags)} | {_cell(value)} | {_cell(_default(action))} | {_cell(action.help)} |")
        return rows

    lines = ["# CLI reference", "", parser.description, "",
             "Generated from `dynmodels.cli.build_parser()` by `dynmodels.cli.reference_markdown()`. Every command "
             "also takes `-h`, `--help`: its help, printed.", "", "```text", _usage(parser), "```", ""]
    lines += table(parser) + [""]
    for name, help_line, p in _commands(parser):
        lines += [f"## dynmodels {name}", "", help_line[0].upper() + help_line[1:] + ".", "", "```text", _usage(p),
                  "```", ""] + table(p) + [""]
    return "\n".join(lines).rstrip("\n") + "\n"


def main(argv=None) -> int:
    """Run the ``dynmodels`` command with the arguments ``argv`` (default: ``sys.argv[1:]``).

    Parameters
    ----------
    argv : list of str, optional
        The arguments after ``dynmodels``.

    Returns
    -------
    int
        The exit status: 0 done, 1 a failed check, 2 bad input (one line on stderr, nothing written),
        130 Ctrl-C, 143 SIGTERM, 141 a closed stdout.

    Raises
    ------
    SystemExit
        From argparse: ``--help`` and ``--version`` (status 0), an unparsable command line (status 2).

    Examples
    --------
    >>> from dynmodels.cli import main
    >>> main(["list"])  # doctest: +SKIP
    0
    """
    args = build_parser().parse_args(argv)
    args.argv = argv
    with _signal_handlers():
        try:
            status = args.run(args)
            sys.stdout.flush()  # a closed pipe (`| head`) shows here, not at exit
            return status
        except DynmodelsError as err:
            print(f"dynmodels {args.command}: error: {err}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:  # Ctrl-C: every temporary file is gone (atomic_path); no traceback
            return EXIT_INTERRUPTED
        except _Terminated:
            return EXIT_TERMINATED
        except BrokenPipeError:
            _silence_stdout()
            return EXIT_BROKEN_PIPE


@contextlib.contextmanager
def _signal_handlers():
    """SIGTERM raises _Terminated in the main thread for the command's duration (the previous handler is
    restored after), so that cleanups run; elsewhere (a thread) nothing changes."""
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: signals cannot be handled here
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _silence_stdout() -> None:
    """After a BrokenPipeError: point stdout at /dev/null, so that the interpreter's last flush at exit
    does not print "Exception ignored ... BrokenPipeError"."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # stdout is no file (a test's capture)
        pass


if __name__ == "__main__":
    sys.exit(main())
