"""Figures: MuJoCo (or the scipy simulation) against the book's ODE, Exercise 1.5, and animated plots.

``compare`` draws one plant's run beside its reference, one panel per state and a last panel with the
absolute error on a log axis; ``exercise_1_5`` draws the quarter-car experiment of Zak's Exercise 1.5;
``animate`` returns the frames of a time series and phase portrait (the non-rigid plants' "video").
``save`` writes a PNG atomically and deterministically (no software or time stamp in its metadata), so
one call gives one file, byte for byte, or none.

Figures are built on ``matplotlib.figure.Figure`` with the Agg canvas, never through pyplot, so this
module selects no backend and keeps no global figure list (it runs headless).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

# The figures' DPI, styles and error floor are dynmodels.drawspec's (a plant's own book figure draws with them
# too), MAX_FRAMES is dynmodels.videoargs': plot.<name> reaches them as before.
from .checkspec import spec
from .drawspec import BOOK_STYLE, DPI, REF_STYLE, SIM_STYLE, abs_error
from .drawspec import ERROR_FLOOR as ERROR_FLOOR
from .errors import InputError
from .files import check_output, write_atomic
from .plant import MujocoPlant, OdePlant, Plant
from .plants import figure_owner, load, registry
from .trajectory import Trajectory
from .videoargs import MAX_FRAMES as MAX_FRAMES
from .videoargs import check_frames, check_video_args

MAX_POINTS = 4000  # the most samples a line of an animation draws (a stepper run has 10^4 per 0.5 s)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


# --- labels -----------------------------------------------------------------------------------------
def _describe(traj: Trajectory) -> str:
    """How a trajectory was computed, from its ``source`` and ``meta`` (integrator, dt, tolerances)."""
    integ, dt = traj.meta.get("integrator", "?"), traj.meta.get("dt", traj.dt)
    if traj.source == "mujoco":
        return f"MuJoCo ({str(integ).upper()}, dt = {dt:g} s)"
    if traj.source == "closed form":
        return "closed form"
    tol = traj.meta.get("rtol")
    return f"scipy {integ}" + (f" (rtol {tol:g})" if tol is not None else "")


def _sim_label(plant: Plant, traj: Trajectory) -> str:
    if isinstance(plant, OdePlant):
        return f"simulate: {_describe(traj)} on the book's ODE"
    return _describe(traj)


def _ref_label(plant: Plant, traj: Trajectory, model: str) -> str:
    if model == "truth":
        return f"exact ODE of the MuJoCo model, {_describe(traj)}"
    if isinstance(plant, OdePlant):
        return f"reference: {_describe(traj)}, {_eq(plant)}"
    book = "book's design model" if plant.has_truth_model else "book's ODE"
    return f"{book} ({_eq(plant)}), {_describe(traj)}"


def _time_label(plant: Plant) -> str:
    # MuJoCo plants run in seconds; the OdePlants' time unit is their own (years, scaled time, seconds).
    return "t (s)" if isinstance(plant, MujocoPlant) else "t"


def _eq(plant: Plant) -> str:
    """The plant's equations as a phrase: "eq. (1.38)", or as they are ("Ex. 1.5 (Table 1.4)")."""
    e = plant.equations
    return f"eq{'s' if '-' in e else ''}. {e}" if e.startswith("(") else e


def _title(plant: Plant) -> str:
    head = f"{plant.name}, {plant.title}: Zak, {plant.section}, {_eq(plant)}"
    extra = [f"preset {plant.preset}"] if plant.preset else []
    extra += [f"{k} = {v:g}" for k, v in plant.changed_params().items()]
    return head + (f"\n{', '.join(extra)}" if extra else "")


# --- inputs -----------------------------------------------------------------------------------------
def default_input(plant: Plant, t_final=None, dt=None):
    """The input when ``u`` is None: the cross-check's input (``CheckSpec.input``) on the run's grid, which
    excites every input channel (an (N, m) array, or a feedback callable for theta_r)."""
    return spec(plant).input(plant.grid(t_final, dt))


# --- compare ----------------------------------------------------------------------------------------
def compare_data(plant: Plant, x0=None, t_final=None, u=None, dt=None) -> list[tuple[str, Trajectory, str]]:
    """The runs ``compare`` draws: [(label, trajectory, role)], the simulation first (role "sim"), then
    the reference it is checked against ("ref": the exact ODE of the MuJoCo model for truth-model
    plants, else the book's ODE), then for truth-model plants the book's design model ("book").

    x0 None: the cross-check's (``CheckSpec.x0``); u None: ``default_input``; t_final None: the plant's."""
    if not isinstance(plant, Plant):
        raise InputError(f"plant must be a dynmodels Plant (dynmodels.load(name)), got {plant!r}")
    x0 = spec(plant).x0() if x0 is None else x0
    u = default_input(plant, t_final, dt) if u is None else u
    run = dict(x0=x0, t_final=t_final, u=u, dt=dt)
    sim = plant.simulate(**run)
    out = [(_sim_label(plant, sim), sim, "sim")]
    if plant.has_truth_model:
        truth = plant.reference(**run, model="truth")
        out.append((_ref_label(plant, truth, "truth"), truth, "ref"))
    book = plant.reference(**run)
    out.append((_ref_label(plant, book, "book"), book, "book" if plant.has_truth_model else "ref"))
    return out


def compare(plant: Plant, x0=None, t_final=None, u=None, dt=None) -> Figure:
    """One row per state: the simulation (MuJoCo, or scipy for an OdePlant) solid, the reference
    dashed (and, for a truth-model plant, the book's design model dotted); a last row with
    |simulation - reference| per state on a log axis. See ``compare_data`` for the runs and defaults."""
    runs = compare_data(plant, x0, t_final, u, dt)
    n = len(plant.states)
    fig = Figure(figsize=(8.0, 1.7 * (n + 1) + 1.0), dpi=DPI, layout="constrained")
    axes = fig.subplots(n + 1, 1, sharex=True, squeeze=False)[:, 0]
    style = {"sim": SIM_STYLE, "ref": REF_STYLE, "book": BOOK_STYLE}
    for i, name in enumerate(plant.states):
        ax = axes[i]
        for label, traj, role in runs:
            ax.plot(traj.t, traj.x[:, i], label=label, **style[role])
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")

    sim = runs[0][1]
    ax = axes[-1]
    for _, traj, role in runs[1:]:
        what = ("exact ODE" if role == "ref" else "book") if plant.has_truth_model else "reference"
        for i, name in enumerate(plant.states):
            ax.semilogy(sim.t, abs_error(sim.x[:, i], traj.x[:, i]), color=f"C{i}",
                        linestyle="-" if role == "ref" else ":", linewidth=1.2, label=f"{name} vs {what}")
    sim_name = "simulate" if isinstance(plant, OdePlant) else "MuJoCo"
    ax.set_ylabel(f"|{sim_name} - ref|")
    ax.set_xlabel(_time_label(plant))
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(loc="best", fontsize="x-small", ncol=min(n, 4))
    fig.suptitle(_title(plant), fontsize="medium")
    return fig


# --- files ------------------------------------------------------------------------------------------
PNG_ESTIMATE = 16_000  # at least about the bytes of a figure's PNG (the gallery's: 45-180 kB)


def _png_path(path) -> Path:
    """``path`` checked before any drawing (``check_output``): ends in .png, its directory exists, a file
    fits there (not a read-only or full file system)."""
    return check_output(path, (".png",), PNG_ESTIMATE)


def _close(fig: Figure) -> None:
    pyplot = sys.modules.get("matplotlib.pyplot")  # only a pyplot figure is registered anywhere
    if pyplot is not None:
        pyplot.close(fig)


def save(fig: Figure, path, dpi: int = DPI) -> Path:
    """Write ``fig`` as a PNG at ``path`` atomically (whole or absent) and deterministically (no
    "Software" entry, and matplotlib's PNG writer stores no time), then close the figure."""
    try:
        path = _png_path(path)
        return write_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi,
                                                         metadata={"Software": None}))
    finally:
        _close(fig)


def plot(name: str, path, preset: str | None = None, *, x0=None, t_final=None, dt=None, **params) -> Path:
    """Draw plant ``name``'s ``compare`` (``dynmodels.load(name, preset, **params)``), or, where ``name`` is
    one of the book's figures that a plant offers (``Plant.figures``: the quarter car's
    ``exercise_1_5``), that plant's ``figure(name)``; save it at ``path`` (.png). Returns the path."""
    path = _png_path(path)  # before the run: a bad path should not cost a simulation
    if name in registry():
        fig = compare(load(name, preset, **params), x0=x0, t_final=t_final, dt=dt)
    else:
        owner = figure_owner(name)
        if x0 is not None or t_final is not None or dt is not None:
            raise InputError(f"{name} is the book's fixed experiment ({owner.figures[name]}); x0, t_final "
                             f"and dt do not apply")
        fig = owner(preset, **params).figure(name)
    return save(fig, path)


# --- animation --------------------------------------------------------------------------------------
def _limits(values: np.ndarray) -> tuple[float, float]:
    lo, hi = float(np.min(values)), float(np.max(values))
    pad = 0.05 * (hi - lo) if hi > lo else 0.1 * max(abs(hi), 1e-12) or 1.0
    return lo - pad, hi + pad


def _phase(plant: Plant, traj: Trajectory) -> tuple[np.ndarray, np.ndarray, str, str]:
    """The phase portrait's coordinates: state 1 against state 2, or, for a one-state plant, x against
    x_dot = f(t, x, u) with the input held on each step (the last sample keeps the last step's input)."""
    if len(plant.states) >= 2:
        return traj.x[:, 0], traj.x[:, 1], plant.states[0], plant.states[1]
    u = traj.u if len(traj.u) else np.zeros((1, len(plant.inputs)))
    u = np.vstack([u, u[-1:]])
    xdot = np.array([plant.f(t, x, uk)[0] for t, x, uk in zip(traj.t, traj.x, u)])
    name = plant.states[0]
    return traj.x[:, 0], xdot, name, f"{name}_dot = f"


def animate(plant: Plant, x0=None, t_final=None, u=None, fps=20, size=(640, 480)) -> list[np.ndarray]:
    """Frames (H x W x 3 uint8) of an animated plot of ``plant.simulate``: left the states against time,
    drawn up to the current time; right the phase portrait (state 1 against state 2; for a one-state
    plant x against x_dot = f) with the current point marked and the whole path faint behind it.

    Meant for the plants that are not rigid bodies (the OdePlants: populations, two tanks, first
    order), whose "video" is this plot; any plant works. There are round(t_final * fps) + 1 frames at
    the times k / fps (the plant's time), each showing the nearest sample of the run (step plant.dt).
    x0 None: the plant's x0; u None: ``default_input``; t_final None: the plant's."""
    if not isinstance(plant, Plant):
        raise InputError(f"plant must be a dynmodels Plant (dynmodels.load(name)), got {plant!r}")
    fps, width, height = check_video_args(fps, size)
    t_run = plant.t_final if t_final is None else t_final
    if isinstance(t_run, (int, float, np.number)) and math.isfinite(t_run) and t_run > 0:
        check_frames(t_run, fps, names=("t_final", "fps"))  # else simulate says what is wrong with t_final
    traj = plant.simulate(x0=x0, t_final=t_final, u=default_input(plant, t_final) if u is None else u)
    t_end = float(traj.t[-1] - traj.t[0])
    n_frames = round(t_end * fps) + 1
    times = np.minimum(np.arange(n_frames) / fps, t_end)
    index = np.clip(np.rint(times / traj.dt).astype(int), 0, len(traj.t) - 1)
    # A line draws at most MAX_POINTS samples (plus the current one): a long fine run stays cheap.
    drawn = np.unique(np.linspace(0, len(traj.t) - 1, min(len(traj.t), MAX_POINTS)).astype(int))
    phase = _phase(plant, traj)
    canvas, artists = _animation_figure(plant, traj, phase, drawn, width, height)
    return _blit(canvas, artists, traj, phase[:2], drawn, index, times, (width, height))


class _Artists(NamedTuple):
    """What an animation's frame moves: per state a line and its head, the phase trail and point, the clock."""
    series: list
    heads: list
    trail: object
    point: object
    clock: object


def _animation_figure(plant: Plant, traj: Trajectory, phase, drawn, width: int, height: int):
    """(canvas, the moving artists) of ``animate``'s figure, width x height pixels: the axes, labels and the
    faint whole path drawn, the moving artists empty and animated (drawn by ``_blit`` alone)."""
    px, py, px_name, py_name = phase
    # +1e-6: figsize * dpi must not round down to one pixel less than asked (w / 100 * 100 < w for some w)
    fig = Figure(figsize=((width + 1e-6) / DPI, (height + 1e-6) / DPI), dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2, width_ratios=(1.5, 1))
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.13, top=0.82, wspace=0.3)
    series = [left.plot([], [], color=f"C{i}", linewidth=1.5, label=name)[0]
              for i, name in enumerate(plant.states)]
    heads = [left.plot([], [], "o", color=f"C{i}", markersize=4)[0] for i in range(len(plant.states))]
    left.set_xlim(traj.t[0], traj.t[-1])
    left.set_ylim(*_limits(traj.x))
    left.set_xlabel(_time_label(plant))
    left.set_ylabel("state")
    left.grid(True, alpha=0.3)
    left.legend(loc="upper right", fontsize="small")
    right.plot(px[drawn], py[drawn], color="0.85", linewidth=1.0)  # the whole path, faint
    trail = right.plot([], [], color="C0", linewidth=1.5)[0]
    point = right.plot([], [], "o", color="C3", markersize=7)[0]
    right.set_xlim(*_limits(px))
    right.set_ylim(*_limits(py))
    right.set_xlabel(px_name)
    right.set_ylabel(py_name)
    right.grid(True, alpha=0.3)
    # two short lines: small frames (the gallery's 480 px) must hold the whole title
    fig.suptitle(f"{plant.name}: {plant.title}\nZak, {plant.section}, {_eq(plant)}", fontsize="small")
    clock = fig.text(0.5, 0.845, "", ha="center", fontsize="small")
    artists = _Artists(series, heads, trail, point, clock)
    for a in _moving(artists):
        a.set_animated(True)
    return canvas, artists


def _moving(artists: _Artists) -> list:
    return artists.series + artists.heads + [artists.trail, artists.point, artists.clock]


def _blit(canvas, artists: _Artists, traj: Trajectory, phase, drawn, index, times, size) -> list[np.ndarray]:
    """The frames, each ``size`` (width, height): frame k shows the run up to sample index[k] at the clock's
    times[k].

    Blitting: the static part (axes, ticks, labels, the faint path) is drawn once and restored before each
    frame, and only the moving artists are drawn over it (several times faster than a full draw)."""
    px, py = phase
    width, height = size
    moving = _moving(artists)
    canvas.draw()
    background = canvas.copy_from_bbox(canvas.figure.bbox)
    renderer = canvas.get_renderer()
    frames = []
    for k, i in enumerate(index):
        shown = np.append(drawn[drawn < i], i)
        for j, (line, head) in enumerate(zip(artists.series, artists.heads)):
            line.set_data(traj.t[shown], traj.x[shown, j])
            head.set_data([traj.t[i]], [traj.x[i, j]])
        artists.trail.set_data(px[shown], py[shown])
        artists.point.set_data([px[i]], [py[i]])
        artists.clock.set_text(f"t = {times[k]:.2f}")
        canvas.restore_region(background)
        for a in moving:
            a.draw(renderer)
        frame = np.asarray(canvas.buffer_rgba())[..., :3].copy()  # the buffer is reused by the next frame
        if frame.shape != (height, width, 3):
            raise RuntimeError(f"Agg canvas drew {frame.shape[1]} x {frame.shape[0]} pixels, not "
                               f"{width} x {height}")
        frames.append(frame)
    return frames
