"""``dynmodels tour`` (the main job, ``make demo``): cross-check every plant, print the table, and write
a video, a poster frame and a plot of each plant into the gallery folder with its README."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import mediapy

from . import check, load, names, plot, render
from .plant import MujocoPlant
from .errors import OutputError
from .trajectory import atomic_path, check_folder, write_atomic

def run(out="renders", fps=20.0, size=(480, 360), seconds=6.0, stream=sys.stderr, plants=None) -> int:
    """The whole tour (``plants``: a subset of the names, for a quick look); returns the exit status."""
    plants = names() if plants is None else tuple(plants)
    out = prepare_folder(out, plants, fps, size, seconds)
    rows, results = [], []
    for i, name in enumerate(plants, 1):
        t0 = time.perf_counter()
        plant = load(name)
        print(f"[{i}/{len(plants)}] {name}: checking", file=stream, flush=True)
        res = check.cross_check(plant)
        results += res
        length = min(plant.t_final, seconds)
        x0 = plant.check_x0()
        u = plant.check_input(plant.grid(length)) if plant.inputs else None
        print(f"[{i}/{len(plants)}] {name}: rendering", file=stream, flush=True)
        images = render.frames(plant, x0=x0, seconds=length, u=u, fps=fps, size=size)
        render.write(out / f"{name}.mp4", images, fps)
        poster = images[len(images) // 2]
        with atomic_path(out / f"{name}.png") as tmp:
            mediapy.write_image(tmp, poster)
        plot.plot(name, out / f"{name}_check.png")
        passed = all(r.passed for r in res)
        worst = max((r.error for r in res if r.check == "trajectory"), default=float("nan"))
        kind = "MuJoCo" if isinstance(plant, MujocoPlant) else "scipy"
        rows.append((name, plant.section, plant.equations, kind, worst, passed, len(res)))
        print(f"[{i}/{len(plants)}] {name}: done in {time.perf_counter() - t0:.1f} s", file=stream, flush=True)
    plot.plot("exercise_1_5", out / "exercise_1_5.png")
    print(check.table(results))
    _gallery(out, rows)
    failed = [r for r in results if not r.passed]
    if failed:
        print(f"\n{len(failed)} of {len(results)} checks FAILED", file=stream)
    return 1 if failed else 0

def prepare_folder(out, plants, fps, size, seconds, field: str = "output folder") -> Path:
    """The gallery folder, checked before any work and then created: the video arguments (an MP4 needs
    an even size), the folder (not a file, on a writable file system with room for the gallery)."""
    fps, width, height = render.check_video_args(fps, size, seconds)
    render.check_even(width, height, ".mp4", gif=False)
    frames = render.frame_count(seconds, fps)
    estimate = len(plants) * (render.estimate_bytes(frames, width, height, ".mp4") + 3 * plot.PNG_ESTIMATE)
    out = check_folder(out, estimate, field=field)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"{field} {str(out)!r} cannot be created: {err.strerror or err}", err.errno) from None
    return out


def _gallery(out: Path, rows) -> None:
    lines = ["# dynmodels gallery", "",
             "Written by `dynmodels tour` (`make demo`): for each plant a frame of its video (click for the "
             "MP4), its cross-check against the book, and a plot of MuJoCo (or scipy) against the book's "
             "ODE with the error on a log axis. The run is the plant's check run: its check state and an "
             "input that excites every channel.", "",
             "| plant | book | video | check | MuJoCo vs the book |", "| --- | --- | --- | --- | --- |"]
    for name, section, eq, kind, worst, passed, n in rows:
        verdict = f"{'pass' if passed else 'FAIL'}: {n} checks, trajectory error {worst:.1e} ({kind})"
        lines.append(f"| `{name}` | {section}, {eq} | [![{name}]({name}.png)]({name}.mp4) | {verdict} | "
                     f"[plot]({name}_check.png) |")
    lines += ["", "Exercise 1.5's experiment (u = 0, road velocity d = 0.5 sin 6t): "
              "![exercise 1.5](exercise_1_5.png)", ""]
    write_atomic(out / "README.md", lambda fh: fh.write("\n".join(lines).encode()))
