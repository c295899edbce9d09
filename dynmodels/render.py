"""Headless video of a plant: MuJoCo plants through MuJoCo's offscreen renderer (EGL, or OSMesa), the
others as an animated plot (dynmodels.plot.animate). Files are written by mediapy (ffmpeg from the
imageio-ffmpeg package), whole or not at all.

Visual settings (mjcf/common/visual.xml): a 1024 shadow map, four times faster than MuJoCo's default 4096
on this CPU renderer, with a headlight, a gradient skybox and a checker floor; whole videos at 640x480 run
at 4-13 frames/s here (benchmarks/render.py). A fast plant's video plays in slow motion (its
draw spec's ``video_speed``, simulated seconds per second of video: the stepper's 0.1), the same run's
steps. What a video draws besides the model's geoms (springs, arrows, a trace, colours, the camera) is
the plant's ``dynmodels.drawspec.DrawSpec``; the video's arguments are checked by ``dynmodels.videoargs``.
"""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np

from . import drawspec, mjwarn
from .errors import DynmodelsError, InputError, SimulationError
from .files import atomic_path, check_output
from .inputs import prepare
from .plant import MujocoPlant
from .sim import check_step, set_state, step
from .videoargs import check_budget, check_even, check_frames, check_video_args, frame_count, video_speed

# check_budget, check_even, check_video_args, frame_count and video_speed are dynmodels.videoargs' (plot checks
# its arguments there too); cli and tour call them as render.<name>

SUFFIXES = (".mp4", ".gif")


class RenderError(DynmodelsError, RuntimeError):
    """No offscreen OpenGL context could be made."""


def _gl_error(err) -> RenderError:
    gl = os.environ.get("MUJOCO_GL", "")
    return RenderError(
        f"could not open an offscreen OpenGL context (MUJOCO_GL={gl!r}): {err}. dynmodels renders with EGL "
        f"where there is no display and falls back to OSMesa; neither worked. Install Mesa's EGL "
        f"(Debian: libegl1 libgl1-mesa-dri) or OSMesa (libosmesa6), or set MUJOCO_GL=egl/osmesa/glfw")


def probe(backend: str) -> str | None:
    """Try an offscreen context on ``backend`` ("egl", "osmesa") in a fresh process (the GL backend is
    fixed when mujoco is imported); None if it works, else the reason."""
    code = "import mujoco; r = mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 8, 8); r.render()"
    env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    if done.returncode == 0:
        return None
    lines = [ln for ln in done.stderr.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else f"exit status {done.returncode}"


def speed_label(speed: float) -> str:
    """How a video's overlay states its speed: "" at real time, "slow motion x1/10" at 0.1, "slow motion
    x0.3" at 0.3, "fast motion x2" at 2."""
    speed = float(speed)
    if speed == 1:
        return ""
    if speed > 1:
        return f"fast motion x{speed:.3g}"
    n = 1 / speed
    return f"slow motion x1/{round(n)}" if abs(n - round(n)) <= 1e-9 * n else f"slow motion x{speed:.3g}"


def frame_steps(n_frames: int, n_steps: int, dt: float, fps: float, speed: float = 1.0) -> np.ndarray:
    """(n_frames,) int: the step index that each frame j shows, the grid point of step dt nearest its
    simulated time j * speed / fps, at most n_steps (the run's end). Slow motion picks other instants of
    the same run: the steps are simulate's whatever the speed."""
    # j * speed / fps / dt in this order: at speed 1 the same floats as a real-time video always had
    return np.minimum(n_steps, np.rint(np.arange(n_frames) * float(speed) / fps / dt).astype(int))


def run_seconds(plant, seconds: float) -> float:
    """The length of a MuJoCo plant's rendered run: ``seconds`` rounded to whole steps of the model's
    dt (at least one), so that every step is a full step, as in ``simulate``. Build an input array for
    ``frames`` on ``plant.grid(run_seconds(plant, seconds))``."""
    if not isinstance(plant, MujocoPlant):
        return float(seconds)
    return max(1, round(float(seconds) / plant.dt)) * plant.dt


FOG_RGBA = (0.62, 0.68, 0.76, 1.0)
GHOST_ALPHA = 0.3  # the ghost geoms' opacity in a scene (frames draws them as an outline: outline_ghost)
GHOST_RGBA = (0.16, 0.92, 0.35, GHOST_ALPHA)


def frames(plant, x0=None, seconds=None, u=None, fps=30, size=(640, 480), camera=None, progress=None,
           ghost=False, overlay=True, speed=None):
    """The video frames of a run of ``plant``: the same held input as ``simulate``.

    A run whose frames would not fit the memory cap (``dynmodels.limits``) fails before any work. To
    write a file in one call, use ``video``.

    Frame j shows the run at the simulated time j * speed / fps (``frame_steps``), so there are
    round(seconds / speed * fps) + 1 frames, and 0.5 s of the stepper at speed 0.1 (slow motion x1/10)
    plays for 5 s at ``fps``. The steps are ``simulate``'s whatever the speed; the overlay states a speed
    other than 1. A plant that is not MuJoCo's renders as an animated plot (``dynmodels.plot.animate``),
    drawn at fps / speed frames per simulated second, a speed other than 1 written in its top-right
    corner.

    Parameters
    ----------
    plant : Plant
        The plant to run (``dynmodels.load``).
    x0 : array_like, optional
        The initial book state; None: ``plant.x0``.
    seconds : float, optional
        The simulated length of the run (``t_final`` in ``simulate`` and ``video``); None: the plant's
        ``t_final``. A MuJoCo plant's run is rounded to whole steps (``run_seconds``).
    u : None, array_like or callable, optional
        The input, as in ``simulate``: None (zero), a constant vector, an (N, m) array on
        ``plant.grid(run_seconds(plant, seconds))``, or a feedback law ``u(t, x)`` of the book state,
        each held over the step.
    fps : float, default 30
        Frames per second of video.
    size : (int, int), default (640, 480)
        (width, height) in pixels, between 16x16 and 1280x720.
    camera : str, optional
        A named camera of the MuJoCo model; None: the plant's draw spec's ``video_camera``
        (``dynmodels.drawspec``), else the model's first.
    progress : callable, optional
        Called as ``progress(done, total)`` after each frame (``progress_bar``).
    ghost : bool, default False
        Draw a second body driven by the book's ODE (``plant.reference``: the design model, from the same
        x0 with the same inputs; a feedback ``u`` closes its own loop on it) as a green outline over the
        frame (``outline_ghost``), MuJoCo's geometry at the book's state: the outline runs round MuJoCo's
        body where the book's model is the physics and parts from it where it is not; the draw spec's
        ``ghost_label`` geom is labelled "book". MuJoCo plants only.
    overlay : bool, default True
        Write the time, the book states and the inputs in the frame's corner (with a ghost, what the
        outline is and the largest book-minus-MuJoCo difference), and the draw spec's legend.
    speed : float, optional
        Simulated seconds per second of video (0.1: slow motion x1/10); None: the plant's draw spec's
        ``video_speed``.

    Returns
    -------
    list of numpy.ndarray
        The frames, each (height, width, 3) uint8.

    Raises
    ------
    InputError
        A bad fps, size, seconds, speed or camera, frames beyond the memory cap, or ``ghost`` for a
        plant that MuJoCo does not run (before any work).
    SimulationError
        The run is not the physics (``simulate``'s checks; MuJoCo's warnings quoted).
    RenderError
        No offscreen OpenGL context could be made (EGL, then OSMesa).

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import render
    >>> images = render.frames(dynmodels.load("pendulum"), x0=[1.0, 0.0], seconds=1.0, fps=10,
    ...                        size=(160, 120))
    >>> len(images), images[0].shape
    (11, (120, 160, 3))
    """
    fps, width, height = check_video_args(fps, size, seconds)
    speed = video_speed(plant, speed)
    seconds = plant.t_final if seconds is None else float(seconds)
    check_budget(plant, seconds, fps, (width, height), speed=speed)
    if ghost and not isinstance(plant, MujocoPlant):
        raise InputError(f"ghost: {plant.name} is integrated by scipy, not MuJoCo: there is no MuJoCo body "
                         f"for the book's ODE to haunt (its video plots the run against the book)")
    if not isinstance(plant, MujocoPlant):
        return _plotted_frames(plant, x0, seconds, u, fps, (width, height), overlay, speed)
    return _mujoco_frames(plant, x0, seconds, u, fps, (width, height), camera, progress, ghost, overlay, speed)


def _plotted_frames(plant, x0, seconds, u, fps, size, overlay, speed) -> list:
    """``frames`` of a plant that MuJoCo does not run: ``plot.animate``'s, drawn at fps / speed frames per
    simulated second, a speed other than 1 written in the top-right corner."""
    from . import plot  # matplotlib, for these plants only

    check_frames(seconds, fps, speed)
    # animate's frame k shows the time k / its fps: at fps / speed that is k * speed / fps
    images = plot.animate(plant, x0=x0, t_final=seconds, u=u, fps=fps / speed, size=size)
    if overlay and speed != 1:
        images = [_text_box(image, [speed_label(speed)], right=True) for image in images]
    return images


def _scene_model(plant):
    """A copy of the plant's model for a render (a draw spec's ``decorate`` changes its colours per frame),
    with haze, the colour of the sky at the horizon, from 3 to 8 model extents away: the checker floor
    fades out before its squares alias into moire near the horizon."""
    m = copy.copy(plant.model)
    m.vis.rgba.fog[:] = FOG_RGBA
    m.vis.map.fogstart, m.vis.map.fogend = 3.0, 8.0
    return m


def _camera_id(m, plant, camera) -> int:
    """The id of the named ``camera`` of ``m`` (InputError naming the cameras if there is none of that
    name); None: the model's first camera, or -1 (MuJoCo's free camera) where it has none."""
    if camera is None:
        return 0 if m.ncam else -1
    cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, str(camera))
    if cam < 0:
        names = [m.camera(i).name for i in range(m.ncam)]
        raise InputError(f"camera must be one of {names} for {plant.name}, got {camera!r}")
    return cam


def video_camera(m, plant, camera=None) -> mujoco.MjvCamera:
    """The ``mujoco.MjvCamera`` a video of ``plant`` looks through: the named ``camera`` of the model
    ``m`` (InputError naming the cameras where there is none of that name), None: the draw spec's
    ``video_camera``, else the model's first, else MuJoCo's free camera."""
    cam = _camera_id(m, plant, drawspec.spec(plant).video_camera if camera is None else camera)
    view = mujoco.MjvCamera()
    if cam < 0:
        view.type = mujoco.mjtCamera.mjCAMERA_FREE
        mujoco.mjv_defaultFreeCamera(m, view)
    else:
        view.type, view.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, cam
    return view


class Shot(NamedTuple):
    """One frame of a MuJoCo plant's video before it is drawn to pixels (``shots``).

    ``scene`` holds every geom the frame shows, in this order: the model's geoms (``mjv_updateScene``,
    from index 0), the trace's rods, the draw spec's links, then the ghost's geoms; ``parts`` gives each
    group's [start, stop) in the scene. ``data`` is MuJoCo's run at ``t``; ``x`` its book state, ``u`` the
    input held over the step, ``x_book`` the ghost's book state (None without a ghost)."""
    t: float
    x: np.ndarray
    u: np.ndarray
    x_book: np.ndarray | None
    model: mujoco.MjModel
    data: mujoco.MjData
    scene: mujoco.MjvScene
    parts: dict


def shots(plant, x0=None, seconds=None, u=None, fps=30, camera=None, ghost=False, speed=None, scene=None,
          option=None):
    """The frames of a MuJoCo plant's video as scenes (``Shot``), before any pixel: what ``frames`` draws
    at each frame, from the same steps. No OpenGL context is needed: a test can project every geom
    through the camera (``scene.camera``) without rendering.

    The arguments are ``frames``' (checked as there: InputError before any step); ``scene`` and ``option``
    are the ``mujoco.MjvScene`` and ``mujoco.MjvOption`` to fill (None: new ones, for the model ``shots``
    renders, which is in each shot). The same scene is refilled at every shot: read it before taking the
    next.

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import render
    >>> first = next(render.shots(dynmodels.load("pendulum"), seconds=0.1, fps=10))
    >>> first.t, first.parts["model"][0]
    (0.0, 0)
    """
    if not isinstance(plant, MujocoPlant):
        raise InputError(f"plant: {getattr(plant, 'name', plant)!r} is not run by MuJoCo: its video is an "
                         f"animated plot (dynmodels.plot.animate), with no scene to shoot")
    fps = check_video_args(fps, (16, 16), seconds)[0]
    speed = video_speed(plant, speed)
    seconds = plant.t_final if seconds is None else float(seconds)
    run = _prepare_run(plant, x0, seconds, u, camera, ghost)
    m = run[1]
    scene = mujoco.MjvScene(m, maxgeom=MAX_GEOM) if scene is None else scene
    option = mujoco.MjvOption() if option is None else option
    yield from _shots(plant, *run, int(frame_count(seconds, fps, speed)), fps, speed, scene, option)


def _prepare_run(plant, x0, seconds, u, camera, ghost):
    """(draw spec, the scene's model, its camera (``video_camera``), x0, t, dt, held input, the ghost's book
    run or None) of a video's run: checked as ``simulate`` checks its first step, before any frame."""
    drawing = drawspec.spec(plant)
    x0, t, dt, held = prepare(plant, x0, run_seconds(plant, seconds), u, plant.dt, 0.0)
    with mjwarn.capture():
        check_step(plant, plant.model, x0, held.first(), 0.0)  # as simulate: no video of a garbage run
    m = _scene_model(plant)
    cam = video_camera(m, plant, camera)
    book = ghost_run(plant, x0, t, u, held) if ghost else None
    return drawing, m, cam, x0, t, dt, held, book


MAX_GEOM = 10000  # mujoco.Renderer's scene size: the coils, traces and ghost of every model fit


def _shots(plant, drawing, m, camera, x0, t, dt, held, book, n_frames, fps, speed, scene, option):
    d = mujoco.MjData(m)
    set_state(plant, d, x0, np.zeros(m.nu))
    mujoco.mj_forward(m, d)
    gd = mujoco.MjData(m) if book is not None else None
    free = free_coordinates(plant, x0) if book is not None else None
    shown = frame_steps(n_frames, len(t) - 1, dt, fps, speed)
    k, x, u_k = 0, x0, held.first()
    traced: list[tuple[float, np.ndarray]] = []  # (time, point) of the draw spec's trace, one per frame
    with mjwarn.capture() as log:  # MuJoCo's warnings go into the error, not to stdout
        try:
            for j in range(len(shown)):
                while k < shown[j]:
                    u_k, x = step(plant, m, d, held, k, t, x)  # the same steps as simulate's
                    k += 1
                parts = _draw_scene(drawing, scene, option, m, d, camera, traced)
                if book is not None:
                    first = scene.ngeom
                    add_ghost(drawing, m, gd, book.x[k], scene, option, d, free)
                    parts["ghost"] = (first, scene.ngeom)
                yield Shot(float(t[k]), x, u_k, None if book is None else book.x[k], m, d, scene, parts)
        except SimulationError as err:
            said = log.describe()
            if not said or said in str(err):
                raise
            raise SimulationError(f"{err}; {said}", err.time, err.state) from err


def _mujoco_frames(plant, x0, seconds, u, fps, size, camera, progress, ghost, overlay, speed) -> list:
    """``frames`` of a MuJoCo plant: ``shots``' scenes, drawn by MuJoCo's renderer."""
    width, height = size
    run = _prepare_run(plant, x0, seconds, u, camera, ghost)
    drawing, m = run[0], run[1]
    try:
        renderer = mujoco.Renderer(m, height, width, max_geom=MAX_GEOM)
    except Exception as err:  # the GL backends raise their own types
        raise _gl_error(err) from err
    decimals = clock_decimals(speed, fps)
    out, n_frames = [], int(frame_count(seconds, fps, speed))
    with renderer:
        label = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, drawing.ghost_label) if drawing.ghost_label else -1
        for shot in _shots(plant, *run, n_frames, fps, speed, renderer.scene, mujoco.MjvOption()):
            if shot.x_book is None:
                image = renderer.render().copy()
            else:
                start, stop = shot.parts["ghost"]
                renderer.scene.ngeom = start  # the body without its ghost, then the ghost's outline over it
                image = outline_ghost(renderer, (start, stop), renderer.render().copy(), label if label >= 0 else None)
            if overlay:
                image = draw_overlay(image, drawing, shot.t, shot.x, shot.u, shot.x_book, speed, decimals)
            out.append(image)
            if progress:
                progress(len(out), n_frames)
    return out


def clock_decimals(speed: float, fps: float) -> int:
    """The overlay clock's decimal places: 2 in real time; slowed, enough to tick every frame (0.1 s at
    30 fps: 3)."""
    return 2 if speed == 1 else max(2, int(np.ceil(-np.log10(speed / fps) - 1e-9)))


def _draw_scene(drawing, scene, option, m, d, camera, traced) -> dict:
    """One frame's scene: the draw spec's per-frame colours (``decorate``), MuJoCo's geoms seen from
    ``camera`` in the haze, the trace (its point of this frame added to ``traced``) and the links. Returns
    each group's [start, stop) in the scene (``Shot.parts``)."""
    drawing.decorate(m, d)  # per-frame colours (the stepper's poles by their currents)
    mujoco.mjv_updateScene(m, d, option, None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene)
    scene.flags[mujoco.mjtRndFlag.mjRND_FOG] = True  # the floor fades out: no moire far off
    parts = {"model": (0, scene.ngeom)}
    point = drawing.trace(m, d)
    if point is not None:
        traced.append((float(d.time), np.array(point, float)))
        draw_links(scene, _trace_rods(drawing, traced, float(d.time)), drawing.link_radius)
    parts["trace"] = (parts["model"][1], scene.ngeom)
    draw_links(scene, drawing.links(m, d), drawing.link_radius)
    parts["links"] = (parts["trace"][1], scene.ngeom)
    return parts


LINK_RGBA = {"spring": np.array([0.75, 0.75, 0.78, 1.0]), "damper": np.array([0.35, 0.35, 0.4, 1.0]),
             "arrow": np.array([0.95, 0.35, 0.1, 1.0])}
ARROW_MIN = 1e-3  # metres: an input arrow shorter than this (zero input) is not drawn


def _trace_rods(drawing, traced, now: float) -> list:
    """The recorded trace as rods between its points, each moved by the draw spec's ``trace_drift`` times
    its age."""
    drift = np.asarray(drawing.trace_drift, float)
    points = [p + drift * (now - t) for t, p in traced]
    kind = ("rod", drawing.trace_radius, drawing.trace_rgba)
    return [(kind, a, b) for a, b in zip(points[:-1], points[1:])]


def draw_links(scene, links, scale: float) -> None:
    """Draw a draw spec's ``links`` into a MuJoCo scene, as ``frames`` does at every frame.

    Springs are coils (``DrawSpec.coil``: a helix of capsules, 8 turns, that stretch and compress between
    their ends), dampers a cylinder at the first end and a thinner rod to the second, input arrows MuJoCo
    arrows (none shorter than ``ARROW_MIN``), ("rod", radius, rgba) plain capsules. A full scene takes no
    more geoms.

    Parameters
    ----------
    scene : mujoco.MjvScene
        The scene to add geoms to (a renderer's ``scene`` after ``update_scene``).
    links : list of (kind, p1, p2)
        What to draw (``DrawSpec.links``): kind "spring", "damper", "arrow" or ("rod", radius, rgba),
        between the world points p1 and p2.
    scale : float
        The coil's radius in metres (the draw spec's ``link_radius``, the plant's size); a damper and an
        arrow scale with it.

    Raises
    ------
    ValueError
        A link of an unknown kind.

    Examples
    --------
    >>> import mujoco
    >>> import dynmodels
    >>> from dynmodels import render
    >>> scene = mujoco.MjvScene(dynmodels.load("pendulum").model, maxgeom=100)
    >>> render.draw_links(scene, [("arrow", (0, 0, 0), (0.5, 0, 0)),
    ...                           (("rod", 0.01, (1, 1, 1, 1)), (0, 0, 0), (0, 0, 1))], 0.03)
    >>> scene.ngeom
    2
    """
    def add(geom, rgba, a, b, width):
        if scene.ngeom >= scene.maxgeom:
            return
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, geom, np.zeros(3), np.zeros(3), np.eye(3).ravel(), np.asarray(rgba, np.float32))
        mujoco.mjv_connector(g, geom, width, np.asarray(a, float), np.asarray(b, float))
        # a drawing, not a model geom: the scene slot may hold a geom of an earlier frame's
        g.objtype, g.objid, g.category = mujoco.mjtObj.mjOBJ_UNKNOWN, -1, mujoco.mjtCatBit.mjCAT_DECOR
        g.segid = scene.ngeom
        scene.ngeom += 1

    capsule, cylinder = mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER
    for kind, p1, p2 in links:
        p1, p2 = np.asarray(p1, float), np.asarray(p2, float)
        axis = p2 - p1
        length = float(np.linalg.norm(axis))
        if length < 1e-9:
            continue
        if isinstance(kind, tuple):  # ("rod", radius, rgba)
            add(capsule, kind[2], p1, p2, kind[1])
        elif kind == "arrow":
            if length >= ARROW_MIN:  # MuJoCo draws an arrow geom of size[2] L only L/2 long: aim it twice as far
                add(mujoco.mjtGeom.mjGEOM_ARROW, LINK_RGBA["arrow"], p1, p1 + 2 * axis, 0.5 * scale)
        elif kind == "spring":
            for (_, wire, rgba), a, b in drawspec.DrawSpec.coil(p1, p2, scale, 0.12 * scale, LINK_RGBA["spring"]):
                add(capsule, rgba, a, b, wire)
        elif kind == "damper":
            body = p1 + 0.55 * axis
            add(cylinder, LINK_RGBA["damper"], p1, body, 0.6 * scale)  # the cylinder, fixed to the first end
            add(capsule, LINK_RGBA["spring"], body, p2, 0.2 * scale)  # the rod, which slides in it
        else:
            raise ValueError(f"links: unknown kind {kind!r} (spring, damper, arrow or ('rod', radius, rgba))")


def ghost_run(plant, x0, t, u, held):
    """The run of the book's ODE that a video's ghost shows: ``plant.reference`` on the render's grid.

    Parameters
    ----------
    plant : MujocoPlant
        The plant rendered.
    x0 : numpy.ndarray
        The run's initial book state.
    t : numpy.ndarray
        The render's time grid (``plant.grid``), of uniform step.
    u : None, array_like or callable
        The input as ``frames`` was given it.
    held : dynmodels.inputs.HeldInput
        ``u`` prepared for the grid: the ghost runs its array, or its feedback law on the book's own state
        (the book's closed loop).

    Returns
    -------
    Trajectory
        The book's run on ``t``.

    Raises
    ------
    SimulationError
        The reference refuses the run ("ghost: the book's ODE for this run failed: ...").

    Examples
    --------
    >>> import numpy as np, dynmodels
    >>> from dynmodels import render
    >>> from dynmodels.inputs import HeldInput
    >>> p = dynmodels.load("pendulum")
    >>> t = p.grid(0.1)
    >>> u = np.zeros((len(t) - 1, 1))
    >>> len(render.ghost_run(p, p.x0, t, u, HeldInput.build(u, len(t) - 1, p.inputs)).t)
    11
    """
    law = held.feedback if held.feedback is not None else held.array
    try:
        return plant.reference(x0=x0, t_final=t[-1] - t[0], u=law, dt=t[1] - t[0] if len(t) > 1 else None)
    except SimulationError as err:  # e.g. the cart-pole's Coulomb friction at rest: too stiff for DOP853
        raise SimulationError(f"ghost: the book's ODE for this run failed: {err}", err.time, err.state) from None


def free_coordinates(plant, x) -> np.ndarray:
    """(nq,) bool: MuJoCo's positions that the book state does not set (``to_mujoco`` leaves them at a
    constant whatever x is: the vehicle's distance along the road, the governor's spindle angle)."""
    q0 = np.asarray(plant.to_mujoco(np.asarray(x, float))[0], float)
    free = np.ones(q0.shape, bool)
    for i in range(len(x)):
        e = np.zeros(len(x))
        e[i] = 1.0
        free &= np.asarray(plant.to_mujoco(np.asarray(x, float) + e)[0], float) == q0
    return free


def add_ghost(drawing, m, gd, x, scene, option, d, free) -> None:
    """Add the ghost of the book state ``x`` to a scene, as ``frames`` does with ``ghost`` (which then
    draws them as an outline, ``outline_ghost``).

    The moving geoms of ``m`` at the draw spec's ``ghost_state`` of ``x``, green and translucent
    (``GHOST_RGBA``), casting no shadow: mjv_addGeoms draws MuJoCo's own geometry, so the ghost is the same body.
    The positions the book state does not set (``free``) are MuJoCo's in ``d``: the ghost travels with the
    run.

    Parameters
    ----------
    drawing : DrawSpec
        The plant's draw spec (``dynmodels.drawspec.spec(plant)``).
    m : mujoco.MjModel
        The model rendered.
    gd : mujoco.MjData
        Scratch data of ``m`` for the ghost's pose (overwritten).
    x : numpy.ndarray
        The book state the ghost shows.
    scene : mujoco.MjvScene
        The frame's scene, already updated from ``d``.
    option : mujoco.MjvOption
        The scene's options (which geom groups are drawn).
    d : mujoco.MjData
        MuJoCo's run at this frame.
    free : numpy.ndarray
        (nq,) bool, ``free_coordinates(plant, x)``.
    """
    gd.qpos[:], gd.qvel[:], gd.act[:] = drawing.ghost_state(x, d, free)
    mujoco.mj_kinematics(m, gd)
    first = scene.ngeom
    mujoco.mjv_addGeoms(m, gd, option, mujoco.MjvPerturb(),
                        int(mujoco.mjtCatBit.mjCAT_DYNAMIC), scene)
    for i in range(first, scene.ngeom):
        g = scene.geoms[i]
        g.rgba[:] = GHOST_RGBA
        g.castshadow = False


def outline_ghost(renderer, ghost: tuple[int, int], image: np.ndarray, label: int | None = None) -> np.ndarray:
    """``image`` with the ghost drawn as an outline: its geoms (the renderer's scene's [start, stop) of
    ``ghost``, after the frame was rendered without them) rendered alone as MuJoCo's segmentation image,
    and every edge of it, the silhouette and the borders between its parts, drawn in ``GHOST_RGB`` over a
    faint fill. A picture, not geometry in the scene: nothing of the ghost can z-fight the body, and
    where the two agree the outline runs round the body's own silhouette. ``label``: the id of the model
    geom by whose ghost ``GHOST_LABEL`` is written. The scene is left with the body hidden: refill it
    (``mjv_updateScene``) before the next frame."""
    scene = renderer.scene
    start, stop = ghost
    for j in range(start):  # the ghost alone: its outline is drawn whole, in front of the body too
        scene.geoms[j].type = int(mujoco.mjtGeom.mjGEOM_NONE)
    scene.ngeom = stop
    renderer.enable_segmentation_rendering()
    try:
        ids = renderer.render()[..., 0]
    finally:
        renderer.disable_segmentation_rendering()
    inside = ids >= 0
    edge = np.zeros_like(inside)
    for a, b in (((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
                 ((slice(1, None), slice(None)), (slice(None, -1), slice(None)))):
        step = (ids[a] != ids[b]) & (inside[a] | inside[b])
        edge[a] |= step
        edge[b] |= step
    for _ in range(max(1, round(image.shape[0] / 240)) - 1):  # 2 pixels wide at 480, 3 at 720
        edge[1:] |= edge[:-1]
        edge[:, 1:] |= edge[:, :-1]
    out = image.astype(np.float32)
    out[inside] = (1 - GHOST_FILL) * out[inside] + GHOST_FILL * np.asarray(GHOST_RGB, np.float32)
    out[edge] = GHOST_RGB
    out = out.astype(np.uint8)
    if label is not None and (ids == label).any():
        rows, cols = np.nonzero(ids == label)
        out = _label(out, GHOST_LABEL, (int(cols.max()) + 4, int(rows.min())), GHOST_RGB)
    return out


GHOST_RGB = (40, 235, 90)  # green: no part of any model is, so the ghost is never a body's own colour
GHOST_FILL = 0.12  # the ghost's faint fill inside its outline: a second body where the two part
GHOST_LABEL = "book"


def draw_overlay(image, drawing, t, x, u, x_book=None, speed=1.0, decimals=2):
    """A frame with ``frames``' overlay: the time, the speed, the states and the inputs in a box, and the
    draw spec's legend in another.

    The box, translucent white in the top-left corner (top-right with the draw spec's ``overlay_right``; Pillow,
    its text 1/28 of the frame's height: readable at 640x480 on a projector), holds the plant's name and the
    time (``decimals`` places), the speed when it is not real time (``speed_label``), the book states and the
    inputs held over the step to three significant figures with their units (the plant's ``conventions``), with
    a ghost what its outline is and the largest difference between the book ODE's state ``x_book`` and MuJoCo's,
    then the draw spec's ``video_notes``. The draw spec's ``legend`` (what its colours mean) is a second box, of
    colour swatches, in the bottom corner below it. ``overlay_rects`` gives the rectangles they cover.

    Parameters
    ----------
    image : numpy.ndarray
        The frame, (height, width, 3) uint8.
    drawing : DrawSpec
        The plant's draw spec (``dynmodels.drawspec.spec(plant)``).
    t : float
        The simulated time.
    x, u : array_like
        The book state and the input held over the step.
    x_book : array_like, optional
        The ghost's book state (None: no ghost).
    speed : float, default 1.0
        Simulated seconds per second of video.
    decimals : int, default 2
        The clock's decimal places.

    Returns
    -------
    numpy.ndarray
        A new frame; ``image`` is left as it was.

    Examples
    --------
    >>> import numpy as np, dynmodels
    >>> from dynmodels import drawspec, render
    >>> p = dynmodels.load("pendulum")
    >>> frame = np.zeros((120, 160, 3), np.uint8)
    >>> bool((render.draw_overlay(frame, drawspec.spec(p), 0.0, p.x0, [0.0]) != frame).any())
    True
    """
    for lines, bottom in _overlay_texts(drawing, t, x, u, x_book, speed, decimals):
        image = _text_box(image, lines, right=drawing.overlay_right, bottom=bottom)
    return image


def overlay_rects(size, drawing, t, x, u, x_book=None, speed=1.0, decimals=2) -> list[tuple[int, int, int, int]]:
    """The pixel rectangles (left, top, right, bottom) that ``draw_overlay``'s boxes cover in a frame of
    ``size`` (width, height), for the same arguments: what a part of the scene must stay clear of to be
    seen."""
    return [_box_rect(size, lines, right=drawing.overlay_right, bottom=bottom)
            for lines, bottom in _overlay_texts(drawing, t, x, u, x_book, speed, decimals)]


def _overlay_texts(drawing, t, x, u, x_book, speed, decimals) -> list[tuple[list, bool]]:
    """The overlay's boxes as (lines, at the bottom): the states' box, then the legend's if any (on the
    side the draw spec's ``overlay_right`` says)."""
    plant = drawing.plant
    lines = [f"{plant.name}   t = {t:.{decimals}f} s" + (f"   {speed_label(speed)}" if speed != 1 else "")]
    lines += [f"{n} = {v:.3g}{_unit(plant, n)}" for n, v in zip(plant.states, x)]
    lines += [f"{n} = {v:.3g}{_unit(plant, n)}  (input)" for n, v in zip(plant.inputs, u)]
    if x_book is not None:
        lines += [("green outline: the book's ODE", GHOST_RGB), difference_line(plant, x, x_book)]
    lines += drawing.video_notes()
    legend = [(label, tuple(round(255 * c) for c in rgb)) for label, rgb in drawing.legend()]
    return [(lines, False)] + ([(legend, True)] if legend else [])


def _unit(plant, name: str) -> str:
    unit = plant.unit(name)
    return f" {unit}" if unit else ""


def difference_line(plant, x, x_book) -> str:
    """The overlay's line on how far the book's ODE is from MuJoCo at this frame: the state where the two
    differ most, relative to the state's size (at least 1 in its unit), and by how much."""
    x, x_book = np.asarray(x, float), np.asarray(x_book, float)
    gap = np.abs(x_book - x)
    worst = int(np.argmax(gap / np.maximum(1.0, np.abs(x))))
    name = plant.states[worst]
    return f"book - MuJoCo: {x_book[worst] - x[worst]:+.1e}{_unit(plant, name)} in {name}"


def _font(height: int):
    from PIL import ImageFont

    size = max(10, round(height / 28))
    try:
        return ImageFont.load_default(size=size), size
    except TypeError:  # Pillow < 10.1: one bitmap size
        return ImageFont.load_default(), size


def _label(image, text: str, at: tuple[int, int], rgb) -> np.ndarray:
    """``image`` with ``text`` written at the pixel ``at`` (its top-left corner, kept inside the frame) in
    ``rgb``, outlined in black so that it reads on the sky and on the floor alike."""
    from PIL import Image, ImageDraw

    frame = Image.fromarray(image)
    draw = ImageDraw.Draw(frame)
    font, size = _font(image.shape[0])
    w = draw.textlength(text, font=font)
    x = int(min(max(at[0], 0), image.shape[1] - w - 2))
    y = int(min(max(at[1], 0), image.shape[0] - size - 4))
    draw.text((x, y), text, font=font, fill=tuple(rgb), stroke_width=max(1, size // 9), stroke_fill=(0, 0, 0))
    return np.asarray(frame)


def _box_layout(size, lines, right=False, bottom=False):
    """(font, font size, items as (text, rgb or None), their indents, the box's (x0, y0, x1, y1)) of a
    text box of ``lines`` in a frame of ``size`` (width, height)."""
    from PIL import Image, ImageDraw

    draw = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    font, font_size = _font(size[1])
    pad, step = font_size // 2, round(font_size * 1.25)
    items = [(line, None) if isinstance(line, str) else (line[0], tuple(line[1])) for line in lines]
    indent = [round(1.4 * font_size) if rgb else 0 for _, rgb in items]
    width = max(draw.textlength(text, font=font) + ind for (text, _), ind in zip(items, indent))
    box_w, box_h = width + 2 * pad, len(items) * step + 2 * pad
    x0 = size[0] - box_w if right else 0
    y0 = size[1] - box_h if bottom else 0
    return font, font_size, items, indent, (x0, y0, x0 + box_w, y0 + box_h)


def _box_rect(size, lines, right=False, bottom=False) -> tuple[int, int, int, int]:
    x0, y0, x1, y1 = _box_layout(size, lines, right, bottom)[-1]
    return int(np.floor(x0)), int(np.floor(y0)), int(np.ceil(x1)) + 1, int(np.ceil(y1)) + 1


def _text_box(image, lines, right=False, bottom=False):
    """The frame with ``lines`` of text in a translucent white box in its top-left corner (``right``: its
    top-right corner, free in an animated plot; ``bottom``: a bottom corner), the text 1/28 of the
    frame's height (Pillow). A line given as (text, rgb) has a swatch of that colour before it."""
    from PIL import Image, ImageDraw

    frame = Image.fromarray(image).convert("RGBA")
    layer = Image.new("RGBA", frame.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    font, size, items, indent, (x0, y0, x1, y1) = _box_layout(frame.size, lines, right, bottom)
    pad, step = size // 2, round(size * 1.25)
    draw.rectangle([x0, y0, x1, y1], fill=(255, 255, 255, 185))
    for i, ((text, rgb), ind) in enumerate(zip(items, indent)):
        top = y0 + pad + i * step
        if rgb:
            draw.rectangle([x0 + pad, top + 0.15 * size, x0 + pad + size, top + 1.1 * size], fill=rgb + (255,),
                           outline=(40, 40, 40, 255))
        draw.text((x0 + pad + ind, top), text, font=font, fill=(20, 20, 20, 255))
    return np.asarray(Image.alpha_composite(frame, layer).convert("RGB"))


def video_bytes(n_frames: float, width: int, height: int, suffix: str) -> float:
    """At least about how large a video file is (for the check before a render): 1/4000 of the raw
    frames for an H.264 MP4 (measured: the gallery's 480x360 MP4s of 121 frames, 63 MB raw, are 14-103
    kB, 1/4500 to 1/600), 1/100 for a GIF (a 161x121 one of 11 frames: 1/55)."""
    raw = float(n_frames) * width * height * 3
    return raw / (100 if str(suffix).lower() == ".gif" else 4000) + 4096


def write(path, images, fps, *, field: str = "output file") -> Path:
    """Write frames to an .mp4 (H.264, yuv420p: even sizes only) or .gif with mediapy, whole or not at all.

    The path is checked first (``check_output``: its directory exists, it can be written and the file
    fits), then the file is written to a temporary name and renamed.

    Parameters
    ----------
    path : str or os.PathLike
        The output file, ending in .mp4 or .gif.
    images : sequence of numpy.ndarray
        The frames, each (height, width, 3) uint8 (``frames``).
    fps : float
        Frames per second of the file.
    field : str, default "output file"
        What error messages call ``path`` (the CLI: -o).

    Returns
    -------
    pathlib.Path
        The written file.

    Raises
    ------
    OutputError
        The path cannot be written: a missing directory, a directory, a wrong suffix, a read-only or
        full file system.
    InputError
        No frames, or an MP4 of odd width or height.

    Examples
    --------
    >>> import dynmodels, tempfile, pathlib
    >>> from dynmodels import render
    >>> images = render.frames(dynmodels.load("pendulum"), seconds=0.5, fps=10, size=(160, 120))
    >>> out = render.write(pathlib.Path(tempfile.mkdtemp()) / "pendulum.mp4", images, 10)
    >>> out.suffix
    '.mp4'
    """
    import mediapy  # its ffmpeg: the user's choice, else imageio-ffmpeg's (set when dynmodels was imported)

    shape = np.shape(images[0]) if len(images) else (0, 0)
    suffix = Path(path).suffix.lower() if isinstance(path, (str, os.PathLike)) else ""
    path = check_output(path, SUFFIXES, video_bytes(len(images), shape[1], shape[0], suffix), field=field)
    if not len(images):
        raise InputError("images must hold at least one frame, got none")
    check_even(shape[1], shape[0], suffix, "frames of")
    # an MP4's index (moov) at the front ("faststart"): a browser starts playing before the whole file is in
    codec = {"codec": "gif"} if suffix == ".gif" else {"codec": "h264", "encoded_format": "yuv420p",
                                                      "ffmpeg_args": ["-movflags", "+faststart"]}
    with atomic_path(path, field) as tmp:
        mediapy.write_video(tmp, images, fps=fps, **codec)
    return path


def video(plant, path, x0=None, u=None, t_final=None, fps=30, size=(640, 480), camera=None, ghost=False,
          overlay=True, speed=None, progress=None) -> Path:
    """Render a run of ``plant`` and write it to an .mp4 or .gif, in one call: ``frames`` then ``write``.

    The run is the same held input as ``simulate`` (``u`` may be a feedback law ``u(t, x)``), so a
    closed loop of one's own renders as it simulates. Everything that can be checked is checked before
    the first frame: the arguments, the memory of the frames, and the output path (its directory, its
    suffix, an MP4's even size, room for the file). The file is written to a temporary name and renamed:
    whole or not at all.

    Parameters
    ----------
    plant : Plant
        The plant to run (``dynmodels.load``).
    path : str or os.PathLike
        The output file, ending in .mp4 (H.264, yuv420p: even width and height) or .gif.
    x0 : array_like, optional
        The initial book state; None: ``plant.x0``.
    u : None, array_like or callable, optional
        The input, as in ``simulate``: None (zero), a constant vector, an (N, m) array on
        ``plant.grid(run_seconds(plant, t_final))``, or a feedback law ``u(t, x)`` of the book state.
    t_final : float, optional
        The simulated length of the run; None: the plant's ``t_final``.
    fps : float, default 30
        Frames per second of video.
    size : (int, int), default (640, 480)
        (width, height) in pixels, between 16x16 and 1280x720.
    camera : str, optional
        A named camera of the MuJoCo model; None: the plant's draw spec's ``video_camera``.
    ghost : bool, default False
        Draw the book's ODE as a second body, outlined in green (MuJoCo plants; see ``frames``).
    overlay : bool, default True
        Write the time, the states and the inputs in the frame's corner.
    speed : float, optional
        Simulated seconds per second of video; None: the plant's draw spec's ``video_speed``.
    progress : callable, optional
        Called as ``progress(done, total)`` after each frame (``progress_bar``).

    Returns
    -------
    pathlib.Path
        The written file; it holds round(t_final / speed * fps) + 1 frames.

    Raises
    ------
    OutputError
        The path cannot be written (a missing directory, a directory, a suffix other than .mp4 or
        .gif, a read-only or full file system), before any rendering.
    InputError
        A bad fps, size, t_final, speed or camera, an odd size for an MP4, or frames beyond the memory
        cap (``dynmodels.limits``), before any rendering.
    SimulationError
        The run is not the physics (``simulate``'s checks).
    RenderError
        No offscreen OpenGL context could be made.

    Examples
    --------
    A balancing law on the frictionless cart-pole, 1 s at 10 frames per second:

    >>> import tempfile, pathlib
    >>> import numpy as np, dynmodels
    >>> from dynmodels import render
    >>> p = dynmodels.load("cartpole", "frictionless")
    >>> law = lambda t, x: [np.dot([47.8, 12.7, 3.2, 5.8], x)]  # u = -K x, an LQR gain
    >>> out = render.video(p, pathlib.Path(tempfile.mkdtemp()) / "cartpole.mp4", x0=[0.1, 0, 0, 0], u=law,
    ...                    t_final=1.0, fps=10, size=(160, 120))
    >>> out.name
    'cartpole.mp4'
    """
    names = ("t_final", "fps", "size")
    rate, width, height = check_video_args(fps, size, t_final, names=("fps", "size", "t_final"))
    speed = video_speed(plant, speed)
    seconds = plant.t_final if t_final is None else float(t_final)
    check_budget(plant, seconds, rate, (width, height), names=names, speed=speed)
    suffix = Path(path).suffix.lower() if isinstance(path, (str, os.PathLike)) else ""
    # the path before the frames: a typo in a folder name must not cost a whole render
    check_output(path, SUFFIXES, video_bytes(frame_count(seconds, rate, speed), width, height, suffix),
                 field="path")
    check_even(width, height, suffix)
    images = frames(plant, x0=x0, seconds=seconds, u=u, fps=rate, size=(width, height), camera=camera,
                    progress=progress, ghost=ghost, overlay=overlay, speed=speed)
    return write(path, images, rate, field="path")


def progress_bar(stream=sys.stderr, width=30):
    """A text progress bar for long renders (a callable (done, total))."""
    def show(done, total):
        filled = int(width * done / total)
        stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} frames")
        if done == total:
            stream.write("\n")
        stream.flush()
    return show
