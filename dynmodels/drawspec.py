"""How a video draws a plant, described apart from its physics.

A plant module defines its ``Plant`` subclass (the book's model), its ``CheckSpec`` (how the cross-check
exercises it) and, where its videos draw more than the model's geoms, one ``DrawSpec`` subclass that names
the plant class in ``plant_class``: the camera, the playing speed, the springs, dampers and input arrows
drawn at each frame (``links``), a recorded path (``trace``), per-frame colours (``decorate``), where the
book's ghost stands (``ghost_state``) and what the overlay adds (``video_notes``). ``dynmodels.render``
and ``dynmodels.plot`` read only the spec; the plant class holds only physics. ``spec(plant)`` finds the
spec of a plant instance (of a subclass, too), ``spec_class`` that of a plant class; a plant whose module
defines none draws with the defaults of ``DrawSpec`` itself.

The module also holds what the figures share (``DPI``, the line styles, ``abs_error``), so that a plant
module drawing one of the book's figures (the quarter car's Exercise 1.5) needs nothing from
``dynmodels.plot``, which re-exports them.
"""

from __future__ import annotations

import importlib
from typing import ClassVar

import numpy as np

_SPECS: dict[type, type[DrawSpec]] = {}
TOUCH_TOLERANCE = 1e-3  # metres: a gap or overlap a 640x480 frame of any of the models cannot show


class DrawSpec:
    """The drawing settings and hooks of one plant class (``plant_class``), bound to a plant instance.

    Drawing only: nothing here is read by a run, so a video's steps are ``simulate``'s. The defaults draw
    the model's geoms alone, in real time, from the model's first camera.

    Attributes
    ----------
    plant : Plant
        The plant this spec draws.
    video_speed : float
        A video's simulated seconds per second (0.1: slow motion x1/10), for renders and animated
        plots alike (``dynmodels.render.frames``' default speed).
    video_camera : str or None
        The camera a video uses when none is asked for (None: the model's first): one that keeps the
        moving parts in the frame (the cart-pole's tracking camera).
    link_radius : float
        Metres: the radius of a drawn spring's coil; a damper and an input arrow scale with it.
    trace_drift, trace_radius, trace_rgba
        How ``trace``'s recorded points are drawn: each moved by ``trace_drift`` (m/s) times its age,
        as rods of ``trace_radius`` (m) in ``trace_rgba``.
    touching : tuple of (str, str)
        Pairs of geom names drawn in contact at every instant (a sliding mass on its rod, a mass on its
        track): their distance (``mujoco.mj_geomDistance``, negative when they overlap) is at most
        ``TOUCH_TOLERANCE`` over a video (tests/test_framing.py checks the gallery's runs).
    apart : tuple of (str, str) or (str, str, float)
        Pairs of geom names that must not pass through each other, the second may be "trace" (the
        trace's drawn rods: the quarter car's wheel and its road): they overlap by at most the pair's
        third entry in metres (a deformation the rigid drawing cannot show, with its reason), else
        ``TOUCH_TOLERANCE``.
    unframed : tuple of str
        Geoms a video may cut at the frame's edge (a road or rail longer than the view), by name or shell
        pattern ("dash_*"); every other geom, planes aside, every drawn link and the ghost stay inside the
        frame at every frame of the gallery's run.
    overlay_right : bool
        The overlay's boxes (the states, the legend) on the frame's right side rather than its left:
        where they hide no moving part (tests/test_framing.py checks the gallery's runs).
    ghost_label : str or None
        The geom on which a ghost video writes its labels (the MuJoCo body's, and the book ghost's): the
        part where the eye looks for a difference. None: no labels in the scene.
    video_seconds : float or None
        The simulated span of the plant's gallery video (``dynmodels tour``): as long as its dynamics need
        (a few time constants, a full cycle), a property computed from ``self.plant``'s parameters where
        they set it. None: the tour's cap, min(t_final, 6 s).
    curve_names : dict
        What an animated plot calls each state ({"x1": "prey"}), beside its name and unit; default: the name.

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import drawspec
    >>> drawspec.spec(dynmodels.load("cartpole")).video_camera
    'track'
    >>> from dynmodels.plants import plant_class
    >>> drawspec.spec_class(plant_class("stepper")).video_speed
    0.1
    >>> drawspec.spec(dynmodels.load("logistic")).links(None, None)  # the defaults: nothing drawn
    []
    """

    plant_class: ClassVar[type]
    video_speed: ClassVar[float] = 1.0
    video_camera: ClassVar[str | None] = None
    link_radius: ClassVar[float] = 0.03
    trace_drift: ClassVar[tuple[float, float, float]] = (0.0, 0.0, 0.0)
    trace_radius: ClassVar[float] = 0.02  # metres
    trace_rgba: ClassVar[tuple[float, float, float, float]] = (0.95, 0.55, 0.1, 1.0)
    touching: ClassVar[tuple[tuple[str, str], ...]] = ()
    apart: ClassVar[tuple[tuple, ...]] = ()
    unframed: ClassVar[tuple[str, ...]] = ()
    ghost_label: ClassVar[str | None] = None
    overlay_right: ClassVar[bool] = False
    video_seconds: ClassVar[float | None] = None
    curve_names: ClassVar[dict[str, str]] = {}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "plant_class" in cls.__dict__:  # a shared base names no plant
            _SPECS[cls.plant_class] = cls

    def __init__(self, plant):
        self.plant = plant

    def video_notes(self) -> list[str]:
        """Lines the video's overlay adds: what its drawing exaggerates or invents (the machine tool's
        twist drawn 100x, the quarter car's drawing speed), so a viewer is told. Default: none."""
        return []

    def legend(self) -> list[tuple[str, tuple[float, float, float]]]:
        """What the video's colours mean, as (label, rgb) pairs, rgb in [0, 1] (the stepper's poles: red
        for a positive phase current, blue for a negative one): the overlay draws each as a swatch and its
        label. Default: none."""
        return []

    def reference_lines(self, traj) -> list[tuple[str, dict[str, float]]]:
        """What an animated plot (``dynmodels.plot.animate``) marks as reference over the run ``traj``, as
        (label, {state: value}) pairs: an equilibrium, a carrying capacity, a tank's rim. Each value is a
        dashed line on its state's axes; where both coordinates of the phase portrait are given, a marker
        there. Default: none."""
        return []

    def tanks(self, traj) -> list[tuple[str, float, str]]:
        """The vessels an animated plot draws beside its curves, in the order the water flows, as
        (state, top, outflow): the state's level fills a tank drawn ``top`` high (in the state's unit),
        ``outflow`` names the flow out of it (into the next tank; the last one's out of the plant); the
        plant's first input fills the first. Default: none (no tank panel)."""
        return []

    def material_rgb(self, name: str) -> tuple[float, float, float]:
        """The rgb of the plant's MJCF material ``name``, for a ``legend`` that names a model's colours."""
        model = self.plant.model
        return tuple(float(c) for c in model.mat_rgba[model.material(name).id][:3])

    def links(self, model, data) -> list:
        """What a video draws at this instant besides the model's geoms, read from ``data`` (bodies,
        sites, ``data.ctrl``: the input held over the step): a list of (kind, p1, p2) between the world
        points p1 and p2, kind one of
          "spring": a coil that stretches and compresses; "damper": a cylinder at p1 and its rod to p2;
          "arrow": an input where it acts, from p1 (its point) to p2 (its direction and size);
          ("rod", radius, rgba): a plain capsule (a shaft, a mark; the tuple is the kind).
        Drawing only: the physics is the MJCF's. Default: none."""
        return []

    @staticmethod
    def input_arrow(point, direction, value: float, full: float, length: float) -> tuple:
        """An "arrow" link for an input ``value`` acting at ``point`` along the unit ``direction``:
        ``length`` metres long at the input's full scale ``full`` (its check box), proportional below
        it, reversed for a negative value."""
        point, direction = np.asarray(point, float), np.asarray(direction, float)
        return ("arrow", point, point + direction * (length * float(value) / float(full)))

    @staticmethod
    def coil(p1, p2, radius: float, wire: float, rgba, turns: int = 8, per_turn: int = 10,
             lead: float = 0.08) -> list:
        """A helical spring from ``p1`` to ``p2`` as ("rod", wire, rgba) links, one unbroken wire: straight
        lead-ins over ``lead`` of the length at both ends (a real spring's hooks), then ``turns`` turns of
        ``radius``, each ``per_turn`` rods; its ends are p1 and p2 exactly, so it stretches with them."""
        p1, p2 = np.asarray(p1, float), np.asarray(p2, float)
        axis = p2 - p1
        length = float(np.linalg.norm(axis))
        if length < 1e-9:
            return []
        e = axis / length
        n1 = np.cross(e, [0.0, 0.0, 1.0] if abs(e[2]) < 0.9 else [1.0, 0.0, 0.0])
        n1 /= np.linalg.norm(n1)
        n2 = np.cross(e, n1)
        s = np.linspace(0.0, 1.0, turns * per_turn + 1)
        phase = 2 * np.pi * turns * s
        points = p1 + np.outer((lead + (1 - 2 * lead) * s) * length, e) + radius * (
            np.outer(np.cos(phase), n1) + np.outer(np.sin(phase), n2))
        points = np.vstack([p1, points, p2])
        kind = ("rod", wire, tuple(rgba))
        return [(kind, a, b) for a, b in zip(points[:-1], points[1:])]

    def ghost_state(self, x, data, free) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(qpos, qvel, act) at which a video draws the ghost of the book state ``x`` over MuJoCo's run
        ``data``: the plant's ``to_mujoco(x)``, with the positions the book state does not set (``free``,
        a bool mask from ``dynmodels.render.free_coordinates``) taken from the run, so the ghost travels
        with it. A plant whose book state is relative to something the run moves (the quarter car's road)
        adds it."""
        qpos, qvel, act = self.plant.to_mujoco(x)
        return np.where(free, data.qpos, qpos), qvel, act

    def trace(self, model, data):
        """A world point (3,) the video records at every frame and draws as a line through the recorded
        points (the vehicle's driven path), or None (the default: no trace). Each recorded point moves by
        ``trace_drift`` (m/s) times its age: the road going by under the quarter car."""
        return None

    def decorate(self, model, data) -> None:
        """Per-frame changes to a render's copy of the model (colours showing a state: the stepper's
        poles by their currents); ``dynmodels.render`` calls it before each frame. Default: none."""


def spec_class(plant_class: type) -> type[DrawSpec]:
    """The DrawSpec subclass of a plant class: that of the nearest class in its MRO whose module defines
    one (each module is imported, so its spec has registered itself), else ``DrawSpec``.

    Parameters
    ----------
    plant_class : type
        A plant class (a ``Plant`` subclass) or any of its subclasses.

    Returns
    -------
    type
        The ``DrawSpec`` subclass that draws it.

    Examples
    --------
    >>> from dynmodels import drawspec
    >>> from dynmodels.plants import plant_class
    >>> drawspec.spec_class(plant_class("pendulum")).__name__
    'PendulumDrawSpec'
    >>> from dynmodels.plant import OdePlant
    >>> drawspec.spec_class(OdePlant) is drawspec.DrawSpec  # no module defines its spec
    True
    """
    for cls in plant_class.__mro__:
        try:
            importlib.import_module(cls.__module__)  # already imported: a lookup in sys.modules
        except ImportError:  # a class made where no module can be imported (a doctest's, say)
            continue
        if cls in _SPECS:
            return _SPECS[cls]
    return DrawSpec


def spec(plant) -> DrawSpec:
    """The draw spec of a plant instance (``spec_class`` of its class, bound to it).

    Parameters
    ----------
    plant : Plant
        The plant (``dynmodels.load``).

    Returns
    -------
    DrawSpec
        A new spec bound to ``plant``.

    Examples
    --------
    >>> import dynmodels
    >>> from dynmodels import drawspec
    >>> drawspec.spec(dynmodels.load("machine_tool")).video_notes()
    ['screw twist drawn 100x']
    """
    return spec_class(type(plant))(plant)


# --- what the figures share (dynmodels.plot, and a plant's own book figure) ----------------------------
DPI = 100
ERROR_FLOOR = 1e-17  # |error| below this (exact zeros: a state copied from x0) is drawn at the floor
# Colours: MuJoCo (or scipy's simulation) solid blue; the reference it is checked against dashed red;
# the book's design model of a truth-model plant dotted green.
SIM_STYLE = {"color": "C0", "linestyle": "-", "linewidth": 1.6}
REF_STYLE = {"color": "C3", "linestyle": "--", "linewidth": 1.4}
BOOK_STYLE = {"color": "C2", "linestyle": ":", "linewidth": 1.6}


def abs_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b|, at least ``ERROR_FLOOR``: a log axis cannot show 0."""
    return np.maximum(np.abs(a - b), ERROR_FLOOR)
