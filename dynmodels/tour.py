"""``dynmodels tour`` (the main job, ``make demo``): cross-check every plant, print the table, and write
a video, a poster frame and a plot of each plant into the gallery folder with its README.md and
index.html (dynmodels.gallery: the same table as a self-contained web page).

``plants`` (``dynmodels tour --plants NAME ...``) tours those plants only and merges them into the
gallery already in the folder: their rows and files are replaced or added, every other plant's row (the
page's line that starts ``| `name` |``) and files stay as they are, byte for byte, and the rows stay in
registry order. A plain tour rewrites the whole page."""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

import mediapy

from . import check, docs, gallery, load, names, plot, render
from .checkspec import spec
from .errors import InputError, OutputError, UnknownPlantError
from .files import atomic_path, check_folder, write_atomic
from .plant import MujocoPlant
from .plants import plant_class, registry

PAGE = "README.md"
PREAMBLE = ("# dynmodels gallery", "",
            "Written by `dynmodels tour` (`make demo`): for each plant a frame of its video (click for the "
            "MP4), its cross-check against the book, and a plot of MuJoCo (or scipy) against the book's "
            "ODE with the error on a log axis. The run is the plant's check run: its check state and an "
            "input that excites every channel.", "")
HEADER = "| plant | book | video | check | MuJoCo vs the book |"
RULE = "| --- | --- | --- | --- | --- |"
ROW = re.compile(r"\| `([^`|]+)` \|")  # a plant's row: its first cell is the plant's name, in backticks


def run(out="renders", fps=30.0, size=(640, 480), seconds=6.0, stream=None, plants=None,
        field: str = "output folder", ghost: bool = True) -> int:
    """The tour; returns the exit status. ``plants`` None: every plant, the gallery page rewritten;
    else those plants only (names, in any order), merged into the gallery in ``out`` (the page is
    rewritten after each plant, so it always lists the files as they are). Everything is checked before
    any work: the names (UnknownPlantError with the closest), the video arguments, the folder, and the
    page to merge into. Progress goes to ``stream`` (default: sys.stderr). ``ghost``: the MuJoCo videos
    carry the book's ODE as a translucent second body (dynmodels.render.frames). Each video plays at its
    plant's ``video_speed`` (the stepper's 0.1: its 0.5 s run in slow motion, 5 s at ``fps``)."""
    stream = sys.stderr if stream is None else stream
    merge = plants is not None
    plants = select(plants) if merge else names()
    out = prepare_folder(out, plants, fps, size, seconds, field=field)
    rows = read_gallery(out, field) if merge else {}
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
        length = min(plant.t_final, seconds)
        cs = spec(plant)
        x0 = cs.x0()
        u = cs.input(plant.grid(length)) if plant.inputs else None
        print(f"[{i}/{len(plants)}] {name}: rendering", file=stream, flush=True)
        mujoco_plant = isinstance(plant, MujocoPlant)  # a ghost of the book's ODE over MuJoCo's run
        # at the plant's own video_speed (frames' default): the stepper's 0.5 s run in slow motion, a 5 s video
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
        kind = "MuJoCo" if isinstance(plant, MujocoPlant) else "scipy"
        rows[name] = _row(name, plant.section, plant.equations, kind, worst, passed, len(res))
        if merge:
            _gallery(out, rows)
        print(f"[{i}/{len(plants)}] {name}: done in {time.perf_counter() - t0:.1f} s", file=stream, flush=True)
    print(check.table(results))
    _gallery(out, rows)
    if merge:
        print(f"gallery: merged {', '.join(plants)} into {out / PAGE}, which shows {len(rows)} plant"
              f"{'' if len(rows) == 1 else 's'}", file=stream)
    failed = [r for r in results if not r.passed]
    if failed:
        print(f"\n{len(failed)} of {docs.plural(len(results), 'check')} FAILED", file=stream)
    return 1 if failed else 0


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
        frames = render.frame_count(min(cls.t_final, seconds), fps, render.video_speed(cls))
        estimate += render.estimate_bytes(frames, width, height, ".mp4") + 3 * plot.PNG_ESTIMATE
    out = check_folder(out, estimate, field=field)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"{field} {str(out)!r} cannot be created: {err.strerror or err}", err.errno) from None
    return out


def read_gallery(out, field: str = "output folder") -> dict[str, str]:
    """The plant rows of the gallery page in folder ``out``, by plant name, each line exactly as written
    (to merge into); {} when the folder has no page yet. A page that is not a tour's gallery (no plant
    table, a line in the table that is not a plant's row, a plant twice) raises OutputError: a merge
    never overwrites what it cannot read."""
    path = Path(out) / PAGE
    where = f"{field} {str(out)!r}: {PAGE}"
    if not path.exists():
        return {}
    try:
        lines = path.read_bytes().decode("utf-8").split("\n")
    except (OSError, UnicodeDecodeError) as err:
        raise OutputError(f"{where} cannot be read as a gallery page: {err}") from None
    if HEADER not in lines or lines[lines.index(HEADER) + 1:][:1] != [RULE]:
        raise OutputError(f"{where} is not a dynmodels gallery (no plant table: the line {HEADER!r} followed "
                          f"by {RULE!r}); give a folder without one, or move it")
    rows = {}
    for number, line in enumerate(lines[lines.index(HEADER) + 2:], lines.index(HEADER) + 3):
        if not line.startswith("|"):
            break
        match = ROW.match(line)
        if not match:
            raise OutputError(f"{where} line {number}: a row of the plant table must start with the plant's "
                              f"name as | `name` |, got {line[:60]!r}")
        if match.group(1) in rows:
            raise OutputError(f"{where} line {number}: plant {match.group(1)!r} has a second row")
        rows[match.group(1)] = line
    return rows


def _row(name, section, eq, kind, worst, passed, n) -> str:
    verdict = f"{'pass' if passed else 'FAIL'}: {docs.plural(n, 'check')}, trajectory error {worst:.1e} ({kind})"
    return (f"| `{name}` | {section}, {eq} | [![{name}]({name}.png)]({name}.mp4) | {verdict} | "
            f"[plot]({name}_check.png) |")


def page(rows: dict[str, str]) -> str:
    """The gallery page of ``rows`` (plant name -> its table row): registered plants in registry order,
    then any others by name; below the table the figures of the plants that have rows."""
    order = {name: i for i, name in enumerate(names())}
    ordered = sorted(rows, key=lambda name: (order.get(name, len(order)), name))
    lines = [*PREAMBLE, HEADER, RULE, *(rows[name] for name in ordered)]
    for name in ordered:
        for figure, caption in plant_class(name).figures.items() if name in registry() else ():
            lines += ["", f"{caption}: ![{figure}]({figure}.png)"]
    return "\n".join(lines + [""])


def _gallery(out: Path, rows: dict[str, str]) -> None:
    """The Markdown page and, from the same rows, the web page (dynmodels.gallery) beside it."""
    text = page(rows)
    write_atomic(out / PAGE, lambda fh: fh.write(text.encode()))
    gallery.write(out, rows)
