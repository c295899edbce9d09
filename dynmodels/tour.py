"""``dynmodels tour`` (the main job, ``make demo``): cross-check every plant, print the table, and write
a video, a poster frame and a plot of each plant into the gallery folder with its two pages, README.md and
index.html (dynmodels.gallery owns both: their rows, order and layout).

``plants`` (``dynmodels tour --plants NAME ...``) tours those plants only and merges them into the
gallery already in the folder: their rows and files are replaced or added, every other plant's row (the
page's line that starts ``| `name` |``) and files stay as they are, byte for byte, and the rows stay in
registry order. A plain tour rewrites the whole page."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import mediapy

from . import check, docs, drawspec, gallery, plot, render
from .checkspec import spec
from .errors import InputError, OutputError, UnknownPlantError
from .files import atomic_path, check_folder
from .plant import MujocoPlant
from .plants import load, names, plant_class

PAGE = gallery.MARKDOWN  # the page a merge reads its rows from


SECONDS = 6.0  # the cap on a MuJoCo plant's gallery run [s] (its t_final where shorter)


def run(out="renders", fps=30.0, size=(640, 480), seconds=SECONDS, stream=None, plants=None,
        field: str = "output folder", ghost: bool = True) -> int:
    """The tour; returns the exit status. ``plants`` None: every plant, the gallery page rewritten;
    else those plants only (names, in any order), merged into the gallery in ``out`` (the page is
    rewritten after each plant, so it always lists the files as they are). Everything is checked before
    any work: the names (UnknownPlantError with the closest), the video arguments, the folder, and the
    page to merge into. Progress goes to ``stream`` (default: sys.stderr). ``ghost``: the MuJoCo videos
    carry the book's ODE as a second body outlined in green (dynmodels.render.frames). Each video plays at its
    draw spec's ``video_speed`` (the stepper's 0.1: its 0.5 s run in slow motion, 5 s at ``fps``)."""
    stream = sys.stderr if stream is None else stream
    merge = plants is not None
    plants = select(plants) if merge else names()
    out = prepare_folder(out, plants, fps, size, seconds, field=field)
    rows = gallery.read_gallery(out, field) if merge else {}
    for name in rows:
        if name not in names():
            print(f"gallery: keeping the row of {name!r}, which is not a registered plant (a full "
                  "`dynmodels tour` drops it)", file=stream, flush=True)
    results = []
    for i, name in enumerate(plants, 1):
        t0 = time.perf_counter()
        plant = load(name)
        print(f"[{i}/{len(plants)}] {name}: checking", file=stream, flush=True)
        res = check.cross_check(plant)
        results += res
        x0, length, u = gallery_run(plant, seconds)
        print(f"[{i}/{len(plants)}] {name}: rendering", file=stream, flush=True)
        mujoco_plant = isinstance(plant, MujocoPlant)  # a ghost of the book's ODE over MuJoCo's run
        # at the draw spec's video_speed (frames' default): the stepper's 0.5 s run in slow motion, a 5 s video
        images = render.frames(plant, x0=x0, seconds=length, u=u, fps=fps, size=size, ghost=ghost and mujoco_plant)
        render.write(out / f"{name}.mp4", images, fps)
        poster = images[len(images) // 2]
        with atomic_path(out / f"{name}.png") as tmp:
            mediapy.write_image(tmp, poster)
        plot.plot(name, out / f"{name}_check.png")
        for figure in plant.figures:  # the book's figures the plant draws, beside its own plots
            plot.plot(figure, out / f"{figure}.png")
        passed = all(r.passed for r in res)
        worst = max((r.error for r in res if r.check == "trajectory"), default=float("nan"))
        kind = "MuJoCo" if mujoco_plant else "scipy"
        rows[name] = gallery.row(name, plant.section, plant.equations, kind, worst, passed, len(res))
        if merge:
            gallery.write_pages(out, rows)
        print(f"[{i}/{len(plants)}] {name}: done in {time.perf_counter() - t0:.1f} s", file=stream, flush=True)
    print(check.table(results))
    gallery.write_pages(out, rows)
    if merge:
        print(f"gallery: merged {', '.join(plants)} into {out / PAGE}, which shows {len(rows)} plant"
              f"{'' if len(rows) == 1 else 's'}", file=stream)
    failed = [r for r in results if not r.passed]
    if failed:
        print(f"\n{len(failed)} of {docs.plural(len(results), 'check')} FAILED", file=stream)
    return 1 if failed else 0


def gallery_run(plant, seconds: float = SECONDS):
    """(x0, length, u) of a plant's gallery video: its check run (the check state, and an input that
    excites every channel, on the run's grid) over ``video_length``; u None for a plant without inputs."""
    length = video_length(plant, seconds)
    cs = spec(plant)
    return cs.x0(), length, cs.input(plant.grid(length)) if plant.inputs else None


def video_length(plant, seconds: float) -> float:
    """The simulated seconds of a plant's (or plant class's: its defaults') video: its draw spec's
    ``video_seconds``, the time its dynamics need from its parameters (the tanks' time constants, a
    predator-prey cycle), else min(t_final, ``seconds``)."""
    cls = plant if isinstance(plant, type) else type(plant)
    if drawspec.spec_class(cls).video_seconds is None:  # a class attribute: no plant needs building
        return min(plant.t_final, seconds)
    return float(drawspec.spec(cls() if isinstance(plant, type) else plant).video_seconds)  # from its parameters


def select(plants, field: str = "plants") -> tuple[str, ...]:
    """``plants`` (plant names; one name may be a plain string) checked against the registry: an unknown
    name raises UnknownPlantError with the closest names. Duplicates dropped, in registry order."""
    if isinstance(plants, str):
        plants = (plants,)
    try:
        plants = list(plants)
    except TypeError:
        raise InputError(f"{field} must be a list of plant names, got {plants!r}") from None
    registered = names()
    if not plants:
        raise InputError(f"{field} must name at least one plant; plants: {', '.join(registered)}")
    for name in plants:
        if not isinstance(name, str):
            raise UnknownPlantError(f"{field}: a plant name must be a string, got {name!r}; plants: "
                                    f"{', '.join(registered)}")
        try:
            plant_class(name)
        except UnknownPlantError as err:
            raise UnknownPlantError(f"{field}: {err}") from None
    return tuple(n for n in registered if n in plants)


def prepare_folder(out, plants, fps, size, seconds, field: str = "output folder") -> Path:
    """The gallery folder, checked before any work and then created: the video arguments (an MP4 needs
    an even size), the folder (not a file, on a writable file system with room for the gallery)."""
    fps, width, height = render.check_video_args(fps, size, seconds)
    render.check_even(width, height, ".mp4", gif=False)
    estimate = 0.0
    for name in plants:  # each video as long as the plant's run at its speed (the stepper's: x1/10)
        cls = plant_class(name)
        frames = render.frame_count(video_length(cls, seconds), fps, render.video_speed(cls))
        estimate += render.video_bytes(frames, width, height, ".mp4") + 3 * plot.PNG_ESTIMATE
    out = check_folder(out, estimate, field=field)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"{field} {str(out)!r} cannot be created: {err.strerror or err}", err.errno) from None
    return out
