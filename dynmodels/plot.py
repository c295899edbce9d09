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
import warnings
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
REFERENCE_COLOURS = ("0.2", "C4", "C5", "C6")  # the reference lines' colours, in the draw spec's order
WATER = "#6fa8dc"
TANK_HEIGHT = 1.5  # a drawn tank is 1 wide and this high (the panel's units)


def _limits(values: np.ndarray) -> tuple[float, float]:
    lo, hi = float(np.min(values)), float(np.max(values))
    pad = 0.05 * (hi - lo) if hi > lo else 0.1 * max(abs(hi), 1e-12) or 1.0
    return lo - pad, hi + pad


def phase_coordinates(plant: Plant, traj: Trajectory) -> tuple[np.ndarray, np.ndarray, str, str]:
    """The phase portrait's coordinates: state 1 against state 2, or, for a one-state plant, x against
    x_dot = f(t, x, u) with the input held on each step (the last sample keeps the last step's input)."""
    if len(plant.states) >= 2:
        return traj.x[:, 0], traj.x[:, 1], plant.states[0], plant.states[1]
    u = traj.u if len(traj.u) else np.zeros((1, len(plant.inputs)))
    u = np.vstack([u, u[-1:]])
    xdot = np.array([plant.f(t, x, uk)[0] for t, x, uk in zip(traj.t, traj.x, u)])
    name = plant.states[0]
    return traj.x[:, 0], xdot, name, f"{name}_dot = f"


def font_scale(width: int, height: int) -> float:
    """How much larger than at 640 x 480 an animated plot's text is drawn: the frame's smaller ratio to it,
    so a label takes the same share of the frame on a projector at any size."""
    return min(width / 640, height / 480)


def _unit(plant: Plant, name: str) -> str:
    unit = plant.unit(name)
    return f" ({unit})" if unit else ""


def _axis_label(plant: Plant, names: dict, name: str) -> str:
    """A state's label: its draw spec's curve name, the state and its unit ("prey x1", "h1 (m)")."""
    base = name if name not in plant.states else f"{names[name]} {name}" if name in names else name
    return base + (_unit(plant, name) if name in plant.states else "")


def _citation(plant: Plant) -> str:
    """The title's second line: the work, the section and the equations, as many as fit left of the speed
    label that render writes in the top-right corner (about 55 characters)."""
    parts = [(plant.citation or "Zak").replace("*", ""), plant.section, _eq(plant)]
    while len(parts) > 1 and len(", ".join(parts)) > 55:
        parts.pop()
    return ", ".join(parts)


def animate(plant: Plant, x0=None, t_final=None, u=None, fps=20, size=(640, 480)) -> list[np.ndarray]:
    """Frames (H x W x 3 uint8) of an animated plot of ``plant.simulate``: left each state against time on
    its own axes, drawn up to the current time; right the phase portrait (state 1 against state 2; for a
    one-state plant x against x_dot = f) with the current point marked and the whole path faint behind it,
    and, where the plant's draw spec has ``tanks``, the tanks filling. The draw spec's ``reference_lines``
    (equilibria, a carrying capacity) are dashed lines and markers, named in a legend below the axes; its
    ``curve_names`` name the states. Text scales with the frame (``font_scale``).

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
    phase = phase_coordinates(plant, traj)
    canvas, artists = animation_figure(plant, traj, phase, drawn, width, height)
    return blit(canvas, artists, traj, phase[:2], drawn, index, times, (width, height))


class _Artists(NamedTuple):
    """What an animation's frame moves: per state a line and its head, the phase trail and point, the clock,
    and the tanks' water (rectangles), level texts, (state index, drawn top) and the inflow's text (none
    without tanks)."""
    series: list
    heads: list
    trail: object
    point: object
    clock: object
    water: list
    levels: list
    fills: list
    inflow: object | None
    units: dict  # name -> " unit" (or "") of each state and input, for the tanks' texts


def animation_figure(plant: Plant, traj: Trajectory, phase, drawn, width: int, height: int):
    """(canvas, the moving artists) of ``animate``'s figure, width x height pixels: the axes, labels, legend,
    reference lines and the faint whole path drawn, the moving artists empty and animated (drawn by
    ``blit`` alone). ``canvas.figure.axes``: the states' axes (top to bottom), the phase portrait, then
    the tanks' (where the draw spec has them)."""
    from .drawspec import spec as draw_spec

    px, py, px_name, py_name = phase
    drawing = draw_spec(plant)
    names = dict(drawing.curve_names)
    refs = list(drawing.reference_lines(traj))
    tanks = list(drawing.tanks(traj))
    scale = font_scale(width, height)
    n = len(plant.states)
    # +1e-6: figsize * dpi must not round down to one pixel less than asked (w / 100 * 100 < w for some w)
    fig = Figure(figsize=((width + 1e-6) / DPI, (height + 1e-6) / DPI), dpi=DPI, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    # the top strip holds the title (left) and the clock (right, under render's speed label)
    top = 0.13
    fig.get_layout_engine().set(rect=(0.0, 0.0, 1.0, 1.0 - top), w_pad=4 / DPI * scale, h_pad=3 / DPI * scale)
    rows = max(n, 2) if tanks else n
    grid = fig.add_gridspec(rows, 2, width_ratios=(1.35, 1))
    state_axes = [fig.add_subplot(grid[i, 0]) for i in range(n)]
    for ax in state_axes[1:]:
        ax.sharex(state_axes[0])
    right = fig.add_subplot(grid[0, 1] if tanks else grid[:, 1])
    tank_ax = fig.add_subplot(grid[1:, 1]) if tanks else None
    label_size, tick_size = 10.5 * scale, 9.0 * scale
    ref_handles = []
    for j, (label, values) in enumerate(refs):
        style = dict(color=REFERENCE_COLOURS[j % len(REFERENCE_COLOURS)], linestyle="--", linewidth=1.3 * scale)
        ref_handles.append((label, style, values))
    series, heads = [], []
    for i, (ax, name) in enumerate(zip(state_axes, plant.states)):
        series.append(ax.plot([], [], color=f"C{i}", linewidth=1.8 * scale)[0])
        heads.append(ax.plot([], [], "o", color=f"C{i}", markersize=4.5 * scale)[0])
        marks = [values[name] for _, _, values in ref_handles if name in values]
        for _, style, values in ref_handles:
            if name in values:
                ax.axhline(values[name], **style)
        ax.set_xlim(traj.t[0], traj.t[-1])
        ax.set_ylim(*_limits(np.concatenate([traj.x[:, i], marks])))  # its own scale: no state flattened
        ax.set_ylabel(_axis_label(plant, names, name), fontsize=label_size)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=tick_size)
        if ax is not state_axes[-1]:
            ax.tick_params(labelbottom=False)
    state_axes[-1].set_xlabel(_time_label(plant), fontsize=label_size)
    right.plot(px[drawn], py[drawn], color="0.82", linewidth=1.0 * scale)  # the whole path, faint
    trail = right.plot([], [], color="C0", linewidth=1.8 * scale)[0]
    point = right.plot([], [], "o", color="C3", markersize=7 * scale, zorder=5)[0]
    xs, ys = [px], [py]
    for _, style, values in ref_handles:
        at_x, at_y = values.get(px_name), values.get(py_name)
        if at_x is not None and at_y is not None:  # a point of the phase plane: an equilibrium
            right.plot([at_x], [at_y], marker="X", markersize=9 * scale, color=style["color"], linestyle="none",
                       markeredgecolor="white", markeredgewidth=0.8 * scale, zorder=4)
        elif at_x is not None:
            right.axvline(at_x, **style)
        elif at_y is not None:
            right.axhline(at_y, **style)
        xs += [[at_x]] if at_x is not None else []
        ys += [[at_y]] if at_y is not None else []
    right.set_xlim(*_limits(np.concatenate(xs)))
    right.set_ylim(*_limits(np.concatenate(ys)))
    right.set_xlabel(_axis_label(plant, names, px_name), fontsize=label_size)
    right.set_ylabel(_axis_label(plant, names, py_name), fontsize=label_size)
    right.grid(True, alpha=0.3)
    right.tick_params(labelsize=tick_size)
    if ref_handles:  # below the axes, outside them: no curve passes under it
        from matplotlib.lines import Line2D

        handles = [Line2D([], [], marker="X" if all(k in values for k in (px_name, py_name)) else None,
                          markersize=8 * scale, markeredgecolor="white", **style)
                   for label, style, values in ref_handles]
        fig.legend(handles, [label for label, _, _ in ref_handles], loc="outside lower center",
                   ncol=min(len(handles), 3), fontsize=tick_size, frameon=False)
    water, levels, fills, inflow = [], [], [], None
    if tanks:
        water, levels, inflow = _tank_panel(tank_ax, tanks, scale)
        fills = [(plant.states.index(name), float(top)) for name, top, _ in tanks]
    fig.text(0.01, 0.995, f"{plant.name}: {plant.title}\n{_citation(plant)}", ha="left", va="top",
             fontsize=11 * scale, linespacing=1.25)
    clock = fig.text(0.99, 1.0 - top + 0.005, "", ha="right", va="bottom", fontsize=11 * scale)
    units = {name: f" {plant.unit(name)}".rstrip() for name in (*plant.states, *plant.inputs)}
    artists = _Artists(series, heads, trail, point, clock, water, levels, fills, inflow, units)
    for a in _moving(artists):
        a.set_animated(True)
    return canvas, artists


def _tank_panel(ax, tanks, scale: float):
    """Draw the tanks, outlines and flows, on ``ax``; return (water, level texts, inflow text), animated.

    Tank i is [left_i, left_i + 1] x [bottom_i, bottom_i + TANK_HEIGHT], each one lower than the one that
    feeds it (a cascade); its level is written under it, its outflow's name beside the arrow."""
    from matplotlib.patches import FancyArrowPatch, Rectangle

    n, tall = len(tanks), TANK_HEIGHT
    step, gap = 0.7, 1.1  # each tank this much lower than its feeder, this far to its right
    size = 8.5 * scale
    water, levels = [], []
    lefts = [i * (1.0 + gap) for i in range(n)]
    bottoms = [(n - 1 - i) * step for i in range(n)]
    arrow = dict(arrowstyle="-|>", mutation_scale=12 * scale, linewidth=1.5 * scale, color="C0")
    for i, ((_, _, out), left, bottom) in enumerate(zip(tanks, lefts, bottoms)):
        rect = Rectangle((left, bottom), 1.0, 0.0, facecolor=WATER, edgecolor="none")
        ax.add_patch(rect)
        ax.plot([left, left, left + 1, left + 1], [bottom + tall, bottom, bottom, bottom + tall], color="0.15",
                linewidth=1.6 * scale, solid_joinstyle="miter")
        water.append(rect)
        levels.append(ax.text(left + 0.5, bottom - 0.08, "", ha="center", va="top", fontsize=size))
        # the flow out of this tank, from its foot: into the next one's top, or out of the plant
        start = (left + 1.0, bottom + 0.1)
        if i + 1 < n:
            end = (lefts[i + 1] + 0.25, bottoms[i + 1] + tall + 0.15)
            where = dict(x=left + 1.08, y=bottoms[i + 1] + tall + 0.3, va="bottom", ha="left")  # over the next
        else:  # out to the right, named over the arrow (the level's text is under the tank)
            end = (left + 1.7, bottom + 0.1)
            where = dict(x=left + 1.1, y=bottom + 0.3, va="bottom", ha="left")
        bend = "arc3,rad=0.3" if i + 1 < n else "arc3,rad=0"
        ax.add_patch(FancyArrowPatch(start, end, connectionstyle=bend, **arrow))
        ax.text(s=out, fontsize=size, **where)
    rim = bottoms[0] + tall
    ax.add_patch(FancyArrowPatch((lefts[0] - 0.35, rim + 0.45), (lefts[0] + 0.3, rim + 0.05),
                                 connectionstyle="arc3,rad=-0.3", **arrow))
    inflow = ax.text(lefts[0] - 0.4, bottoms[0] + tall + 0.5, "", ha="left", va="bottom", fontsize=size)
    ax.set_xlim(-0.45, lefts[-1] + 2.3)
    ax.set_ylim(min(bottoms) - 0.8, bottoms[0] + tall + 0.85)
    ax.set_axis_off()
    return water, levels, inflow


def _moving(artists: _Artists) -> list:
    extra = artists.water + artists.levels + ([artists.inflow] if artists.inflow is not None else [])
    return artists.series + artists.heads + [artists.trail, artists.point, artists.clock] + extra


def _fmt(value: float) -> str:
    return f"{value:.3g}"


def blit(canvas, artists: _Artists, traj: Trajectory, phase, drawn, index, times, size) -> list[np.ndarray]:
    """The frames, each ``size`` (width, height): frame k shows the run up to sample index[k] at the clock's
    times[k].

    Blitting: the static part (axes, ticks, labels, the faint path) is drawn once and restored before each
    frame, and only the moving artists are drawn over it (several times faster than a full draw)."""
    px, py = phase
    width, height = size
    moving = _moving(artists)
    with warnings.catch_warnings():  # a thumbnail (64 x 48) has no room for the layout: drawn as it comes
        warnings.filterwarnings("ignore", "constrained_layout not applied", UserWarning)
        canvas.draw()
    background = canvas.copy_from_bbox(canvas.figure.bbox)
    renderer = canvas.get_renderer()
    unit = [artists.units.get(name, "") for name in traj.states]
    # the clock to the place its frames step in (a 5 s step: whole seconds; 1/30 s: hundredths), at most 3
    step = float(times[1] - times[0]) if len(times) > 1 else 1.0
    decimals = int(min(max(np.ceil(-np.log10(step) - 1e-9), 0), 3)) if step > 0 else 3
    frames = []
    for k, i in enumerate(index):
        shown = np.append(drawn[drawn < i], i)
        for j, (line, head) in enumerate(zip(artists.series, artists.heads)):
            line.set_data(traj.t[shown], traj.x[shown, j])
            head.set_data([traj.t[i]], [traj.x[i, j]])
        artists.trail.set_data(px[shown], py[shown])
        artists.point.set_data([px[i]], [py[i]])
        artists.clock.set_text(f"t = {times[k]:.{decimals}f}")
        for rect, text, (j, top) in zip(artists.water, artists.levels, artists.fills):
            level = float(traj.x[i, j])
            # a level over the rim fills the tank, no more
            rect.set_height(TANK_HEIGHT * min(max(level / top, 0.0), 1.0))
            text.set_text(f"{traj.states[j]} = {_fmt(level)}{unit[j]}")
        if artists.inflow is not None and len(traj.u):
            step = min(i, len(traj.u) - 1)  # the input held over the step from sample i (the last: the last)
            name = traj.inputs[0]
            artists.inflow.set_text(f"{name} = {_fmt(traj.u[step, 0])}{artists.units.get(name, '')}")
        canvas.restore_region(background)
        for a in moving:
            a.draw(renderer)
        frame = np.asarray(canvas.buffer_rgba())[..., :3].copy()  # the buffer is reused by the next frame
        if frame.shape != (height, width, 3):
            raise RuntimeError(f"Agg canvas drew {frame.shape[1]} x {frame.shape[0]} pixels, not "
                               f"{width} x {height}")
        frames.append(frame)
    return frames
