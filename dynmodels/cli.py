"""The ``dynmodels`` command: list the plants, run the cross-check, simulate to a file."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import signal
import subprocess
import sys

from . import check, docs, limits, load, names
from .errors import DynmodelsError, InputError
from .plants import plant_class
from .trajectory import check_output, estimate_bytes

EXIT_INTERRUPTED = 128 + signal.SIGINT  # 130, as a shell reports a command stopped by Ctrl-C
EXIT_TERMINATED = 128 + signal.SIGTERM  # 143
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE if hasattr(signal, "SIGPIPE") else 1  # 141: `| head` closed stdout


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
    rows = [(c.name, c.section, c.equations, ", ".join(c.states), ", ".join(c.inputs) or "-")
            for c in (plant_class(n) for n in names())]
    if args.json:
        keys = ("plant", "section", "equation", "states", "inputs")
        print(json.dumps([dict(zip(keys, r)) for r in rows], indent=2))
        return 0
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
    dt = plant.dt if args.dt is None else args.dt
    limits.check_size("samples", args.t_final / dt, 8, "shorten --t-final or raise --dt")
    columns = 1 + len(plant.states) + len(plant.inputs)
    check_output(args.out, (".csv", ".npz"), estimate_bytes(args.t_final / dt + 1, columns), field="--out")
    kwargs = dict(x0=_floats(args.x0, "--x0") if args.x0 else None, t_final=float(args.t_final),
                  u=_floats(args.u, "--u") if args.u else None, dt=None if args.dt is None else float(args.dt))
    traj = plant.reference(**kwargs) if args.reference else plant.simulate(**kwargs)
    path = traj.save(args.out, field="--out")
    print(f"wrote {path}: {len(traj.t)} samples of {', '.join(traj.states)} ({traj.source})")
    return 0

def _size(text: str, suffix: str | None = None, tour: bool = False):
    """--size WIDTHxHEIGHT; for ``suffix`` ".mp4" even sides (H.264 in yuv420p; ``tour``: no .gif hint)."""
    try:
        w, h = text.lower().split("x")
        w, h = int(w), int(h)
    except ValueError:
        raise DynmodelsError(f"--size must be WIDTHxHEIGHT, e.g. 640x480; got {text!r}") from None
    from . import render

    render.check_video_args(1.0, (w, h), names=("--fps", "--size", "--seconds"))
    if suffix is not None:
        render.check_even(w, h, suffix, "--size", gif=not tour)
    return w, h

def _demo(plant, seconds, x0=None):
    """The default run of a render: the plant's check state and input (every channel excited)."""
    cs = check.spec(plant)
    x0 = cs.x0() if x0 is None else x0
    return x0, cs.input(plant.grid(seconds)) if plant.inputs else None

def cmd_render(args) -> int:
    from . import render

    _positive(args.seconds, "--seconds")
    _positive(args.fps, "--fps")
    _positive(args.speed, "--speed")
    check_output(args.out, render.SUFFIXES, field="-o")
    suffix = os.path.splitext(args.out)[1].lower()
    size = _size(args.size, suffix)
    plant = load(args.name, args.preset, **_params(args.param))
    seconds = min(plant.t_final, 10.0) if args.seconds is None else float(args.seconds)
    fps = float(args.fps)
    speed = render.video_speed(plant, args.speed, "--speed")  # None: the plant's (the stepper's 0.1)
    render.check_budget(plant, seconds, fps, size, names=("--seconds", "--fps", "--size"), speed=speed,
                        speed_name="--speed")
    n_frames = render.frame_count(seconds, fps, speed)
    check_output(args.out, render.SUFFIXES, render.estimate_bytes(n_frames, *size, suffix), field="-o")
    x0, u = _demo(plant, render.run_seconds(plant, seconds), _floats(args.x0, "--x0") if args.x0 else None)
    try:
        images = render.frames(plant, x0=x0, seconds=seconds, u=u, fps=fps, size=size,
                               camera=args.camera, progress=render.progress_bar(), ghost=args.ghost,
                               overlay=not args.no_overlay, speed=speed)
    except render.RenderError as egl_error:
        if os.environ.get("MUJOCO_GL") != "egl" or "DYNMODELS_GL_FALLBACK" in os.environ:
            raise
        # EGL failed: the GL backend is fixed when mujoco is imported, so OSMesa needs a fresh process
        reason = render.probe("osmesa")
        if reason is not None:
            raise render.RenderError(f"{egl_error}\nOSMesa, the fallback, failed too: {reason}") from None
        env = {**os.environ, "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa", "DYNMODELS_GL_FALLBACK": "1"}
        return _child([sys.executable, "-m", "dynmodels.cli", *(args.argv or sys.argv[1:])], env)
    path = render.write(args.out, images, fps, field="-o")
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

    check_output(args.out, (".png",), plot.PNG_ESTIMATE, field="-o")
    path = plot.plot(args.name, args.out, args.preset, **_params(args.param))
    print(f"wrote {path}")
    return 0

def cmd_tour(args) -> int:
    from . import tour

    _positive(args.fps, "--fps")
    _positive(args.seconds, "--seconds")
    size = _size(args.size, ".mp4", tour=True)
    plants = None if args.plants is None else tour.select(args.plants, "--plants")
    return tour.run(args.out, fps=float(args.fps), size=size, seconds=float(args.seconds), plants=plants,
                    field="--out", ghost=not args.no_ghost)

def cmd_baselines(args) -> int:
    from . import baselines, suite

    tasks = suite.ALL_TASKS
    if args.tasks:
        wanted = set(args.tasks)
        unknown = wanted - {d for d, _ in tasks} - {f"{d}-{t}" for d, t in tasks}
        if unknown:
            raise InputError(f"--tasks: unknown {', '.join(sorted(unknown))}; give domains or DOMAIN-TASK "
                             f"from {', '.join(f'{d}-{t}' for d, t in tasks)}")
        tasks = tuple((d, t) for d, t in tasks if d in wanted or f"{d}-{t}" in wanted)
    if args.seeds < 1:
        raise InputError(f"--seeds must be a whole number >= 1 (episodes per policy), got {args.seeds}")
    seeds = range(args.seeds)
    scores = []
    for d, t in tasks:
        for which in baselines.POLICIES:
            scores.append(baselines.evaluate(d, t, which, seeds))
        if not args.json:
            print(f"{d} {t}: done", file=sys.stderr)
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

def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="dynmodels", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("list", help="the plants: book section, equation, states, inputs")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_list)
    p = sub.add_parser("info", help="one plant: parameters (units, ranges, sources), presets, cameras, "
                                    "dm_control tasks, figures, default run")
    p.add_argument("name", metavar="NAME")
    p.add_argument("--json", action="store_true", help="the same, as JSON")
    p.set_defaults(run=cmd_info)
    p = sub.add_parser("check", help="cross-check MuJoCo against the book's equations")
    p.add_argument("names", nargs="*", metavar="NAME")
    p.add_argument("--json", action="store_true", help="every check with its numbers, as JSON")
    p.set_defaults(run=cmd_check)
    p = sub.add_parser("simulate", help="simulate a plant and write its trajectory (.csv or .npz)")
    p.add_argument("name", metavar="NAME")
    p.add_argument("--t-final", type=_number, required=True, help="run length [s]")
    p.add_argument("--x0", help="initial state, comma-separated, book order")
    p.add_argument("--u", help="a constant input, comma-separated, book order (default zero)")
    p.add_argument("--dt", type=_number, help="step [s] (default: the model's)")
    p.add_argument("--preset", help="a named parameter set")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("--reference", action="store_true", help="the book's ODE (scipy) instead of MuJoCo")
    p.add_argument("--out", required=True, help="output file, .csv or .npz (written whole or not at all)")
    p.set_defaults(run=cmd_simulate)
    p = sub.add_parser("render", help="a headless video (.mp4 or .gif) of a plant")
    p.add_argument("name", metavar="NAME")
    p.add_argument("--preset")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("--seconds", type=_number, help="length (default: the plant's run, at most 10 s)")
    p.add_argument("--fps", type=_number, default=30.0)
    p.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (default 640x480)")
    p.add_argument("--speed", type=_number, help="simulated seconds per second of video, e.g. 0.1 for slow "
                   "motion x1/10 (default: the plant's, 1 but for fast plants: the stepper's 0.1); --seconds "
                   "stays the simulated length")
    p.add_argument("--camera", help="a camera of the model (default: its first)")
    p.add_argument("--x0", help="initial state, comma-separated, book order")
    p.add_argument("--ghost", action="store_true", help="draw the book's ODE from the same start and inputs as a "
                   "translucent second body over MuJoCo's (MuJoCo plants)")
    p.add_argument("--no-overlay", action="store_true", help="no text (time, states, inputs) in the frame")
    p.add_argument("-o", "--out", required=True, help="output .mp4 or .gif (written whole or not at all)")
    p.set_defaults(run=cmd_render)
    p = sub.add_parser("plot", help="MuJoCo against the book's ODE, with the error on a log axis, to PNG")
    figures = [f"{fig} ({c.name})" for c in (plant_class(n) for n in names()) for fig in c.figures]
    p.add_argument("name", metavar="NAME", help="a plant, or one of the book's figures that a plant draws: "
                   + (", ".join(figures) or "none"))
    p.add_argument("--preset")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("-o", "--out", required=True, help="output .png")
    p.set_defaults(run=cmd_plot)
    p = sub.add_parser("baselines", help="mean per-step reward of each task's classical baseline, the zero "
                                         "action and random actions over seeded episodes")
    p.add_argument("--tasks", nargs="+", metavar="TASK", help="domains or DOMAIN-TASK (default: every task)")
    p.add_argument("--seeds", type=int, default=10, help="episodes per policy, seeds 0..N-1 (default 10)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_baselines)
    p = sub.add_parser("tour", help="check every plant, and render and plot each into a gallery")
    p.add_argument("--out", default="renders", help="gallery folder (default renders/)")
    p.add_argument("--plants", nargs="+", metavar="NAME",
                   help="only these plants, merged into the gallery already in --out (the other plants' "
                        "rows and files stay as they are); default: every plant, the gallery rewritten")
    p.add_argument("--fps", type=_number, default=30.0)
    p.add_argument("--size", default="640x480")
    p.add_argument("--seconds", type=_number, default=6.0, help="video length per plant, at most")
    p.add_argument("--no-ghost", action="store_true", help="no ghost of the book's ODE in the MuJoCo videos")
    p.set_defaults(run=cmd_tour)
    p = sub.add_parser("sweep", help="simulate a plant at every point of a parameter grid, to one netCDF "
                                     "file (.nc, an xarray Dataset; docs/sweeps.md)")
    p.add_argument("name", metavar="NAME")
    p.add_argument("--grid", action="append", required=True, metavar="NAME=A:B:N|NAME=V1,V2,...",
                   help="a swept parameter: N values from A to B (both included), or a list; repeat for more "
                        "(an outer product, in the order given)")
    p.add_argument("--t-final", type=_number, help="run length [s] (default: the plant's)")
    p.add_argument("--x0", help="initial state, comma-separated, book order; runs separated by ';' (a batch)")
    p.add_argument("--u", help="a constant input, comma-separated, book order (default zero)")
    p.add_argument("--dt", type=_number, help="step [s] (default: the model's)")
    p.add_argument("--integrator", help="MuJoCo's integrator (default: the model's)")
    p.add_argument("--preset", help="a named parameter set")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="a fixed parameter")
    p.add_argument("--engine", choices=("local", "ray"), default="local",
                   help="local: this process; ray: Ray tasks (pip install \"dynmodels[ray]\")")
    p.add_argument("--ray-address", help="with --engine ray: the cluster's address ('auto', 'ray://HOST:10001'); "
                                         "default: a new local Ray instance")
    p.add_argument("--chunk", type=int, help="points per rollout call or Ray task (default: by the cores)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", required=True, help="output file, .nc (written whole or not at all)")
    p.set_defaults(run=cmd_sweep)
    args = parser.parse_args(argv)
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
