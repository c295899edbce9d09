"""The Plant description and the behaviour every plant shares.

A plant module in ``dynmodels/plants/`` defines one subclass with its names, parameters, presets and the
book's right-hand side ``f``; a MuJoCo plant adds its MJCF file, how parameters edit the MjSpec, and the
private mapping between MuJoCo's (qpos, qvel, act) and the book's state. Everything else (input hold,
stepping, the reference, linearization, the cross-check) is generic and lives outside the plants.
"""

from __future__ import annotations

import copy
import threading
from collections.abc import Mapping
from typing import ClassVar

import mujoco
import numpy as np

from . import mjwarn, plugins, sim
from . import reference as _reference
from .errors import InputError, ParameterError, SimulationError
from .inputs import is_batch, state_vector, time_grid
from .params import Param, resolve
from .trajectory import Trajectory

# A point mass in the book is a sphere of this radius in MuJoCo: its own inertia 2/5 m rho^2 changes
# the dynamics by about (rho / arm)^2 relative, below 1e-12 for arms longer than 1 mm.
POINT_MASS_RADIUS = 1e-6
# MuJoCo refuses a moving body whose inertia is below mjMINVAL (1e-15); a light point mass (a 2 g bob:
# 8e-16) gets this floor instead, 10x above it: for 2 g on a 2 m arm it changes the dynamics by 1.3e-12.
INERTIA_FLOOR = 10 * mujoco.mjMINVAL


def point_inertia(mass: float) -> list[float]:
    """Principal inertia of a book point mass (see ``POINT_MASS_RADIUS`` and ``INERTIA_FLOOR``)."""
    i = max(0.4 * mass * POINT_MASS_RADIUS**2, INERTIA_FLOOR)
    return [i, i, i]


class Plant:
    """One plant of the book: parameters, the book's ODE ``f`` and the generic run methods.

    Class attributes a plant module sets: ``name``, ``title``, ``section`` (the book's place),
    ``equations`` (its equation numbers), ``states`` and ``inputs`` (book order), ``parameters``,
    ``presets``, ``default_x0`` and ``t_final`` (a sensible run length). How the cross-check exercises
    the plant is not physics: its module describes that in a ``dynmodels.checkspec.CheckSpec`` beside it.
    """

    name: ClassVar[str]
    title: ClassVar[str]
    section: ClassVar[str]
    equations: ClassVar[str]
    states: ClassVar[tuple[str, ...]]
    inputs: ClassVar[tuple[str, ...]]
    # Every state and input name -> (its unit, what 0 is and which sign is positive), from the module
    # docstring, the MJCF's axes and the book's equations: docs.conventions_markdown makes the docs table of
    # them, and tests/test_conventions.py checks the names and, by simulation, the signs.
    conventions: ClassVar[dict[str, tuple[str, str]]]
    parameters: ClassVar[tuple[Param, ...]]
    presets: ClassVar[dict[str, dict[str, float]]] = {}
    default_x0: ClassVar[tuple[float, ...]]
    outputs: ClassVar[tuple[str, ...] | None] = None  # the book's output states, where it names some
    figures: ClassVar[dict[str, str]] = {}  # the book's figures this plant draws (``figure``): name -> what
    t_final: ClassVar[float] = 10.0
    # a video's simulated seconds per second (0.1: slow motion x1/10), for renders and animated plots alike
    video_speed: ClassVar[float] = 1.0
    default_dt: ClassVar[float] = 0.01  # an OdePlant's default step (a MuJoCo plant's is its MJCF timestep)
    # |x| beyond it in a scipy run raises SimulationError (dynmodels.reference): products of states
    # (the populations' x_i x_j) overflow float64 near 1e154.
    state_limit: ClassVar[float] = 1e150
    # The book's f is affine in (x, u) and independent of t (x_dot = A x + B u + c): its reference is the
    # exact zero-order hold (dynmodels.reference.hold), not an integration. tests/test_reference_batch.py
    # checks the flag against f for every plant, both ways.
    linear: ClassVar[bool] = False

    def __init__(self, preset: str | None = None, **params):
        self.preset = preset
        self.params: Mapping[str, float] = resolve(self.name, self.parameters, self.presets, preset, params)

    def __reduce__(self):
        # Rebuilt from name, preset and parameters (the compiled model and spec do not pickle): a copy
        # simulates bit for bit like the original, in this process or another one.
        return _rebuild, (type(self), self.preset, dict(self.params))

    def __repr__(self):
        changed = {k: v for k, v in self.params.items()
                   if v != next(p.default for p in self.parameters if p.name == k)}
        return f"<{type(self).__name__} {self.name!r} preset={self.preset!r} {changed}>"

    @property
    def dt(self) -> float:
        """The default step of a run (its sample interval; a MuJoCo plant's is its MJCF <option timestep>)."""
        return self.default_dt

    # --- the book's model -------------------------------------------------------------------------
    @property
    def x0(self) -> np.ndarray:
        return np.array(self.default_x0, dtype=float)

    def f(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The book's right-hand side x_dot = f(t, x, u): x (n,) and u (m,) give (n,); columns x (n, B)
        and u (m, B) give (n, B), column j bit for bit f of column j alone (a batch of runs)."""
        raise NotImplementedError

    def f_truth(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The exact equations of motion of the MuJoCo model where they are richer than the book's f
        (a truth model beside the book's design model, e.g. the governor); by default the book's f.
        Takes columns like ``f``."""
        return self.f(t, x, u)

    @property
    def has_truth_model(self) -> bool:
        return type(self).f_truth is not Plant.f_truth

    @property
    def truth_linear(self) -> bool:
        """The equations a run integrates (``f_truth``) are affine in (x, u) too: the book's f is
        (``linear``) and is the truth model. Their Jacobian, and with it the step's stability, is then
        the same at every state (tests/test_stability.py checks it against MuJoCo's Jacobians)."""
        return self.linear and not self.has_truth_model

    def rhs(self, model: str = "book"):
        """The right-hand side of ``model``: "book" (the book's f) or "truth" (``f_truth``)."""
        if model not in ("book", "truth"):
            raise InputError(f"model must be 'book' or 'truth', got {model!r}")
        return self.f if model == "book" else self.f_truth

    def check_state(self, x: np.ndarray) -> None:
        """Raise InputError for an initial state outside the model's domain (a negative population)."""

    def check_run(self, t: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The states x of a finished run (simulate or reference) against what the physics guarantees:
        a plant that can state a bound raises SimulationError where a run breaks it (the stepper's
        currents cannot exceed what the voltages drive; the two tanks' levels stay >= 0), and may return
        x with rounding noise moved back onto the boundary. Default: x as it is."""
        return x

    def bytes_per_step(self) -> int:
        """The memory one step of a run takes (states, held inputs, their copies), for dynmodels.limits."""
        return 8 * (3 * len(self.states) + 2 * len(self.inputs)) + 16

    def energy(self, x: np.ndarray) -> float:
        """Total energy K + U, for plants where the book gives or implies one."""
        raise NotImplementedError(f"{self.name} has no energy function")

    def grid(self, t_final=None, dt=None) -> np.ndarray:
        """The sample times 0, dt, ..., t_final of a run (defaults: the plant's t_final and step), as
        ``simulate`` builds them."""
        return time_grid(self.t_final if t_final is None else t_final, self.dt if dt is None else dt)

    def figure(self, name: str):
        """The matplotlib Figure of the book's figure ``name`` (one of ``figures``), for dynmodels.plot."""
        raise InputError(f"{self.name} draws no figure {name!r}; its figures: {', '.join(self.figures) or 'none'}")

    # --- runs -------------------------------------------------------------------------------------
    def simulate(self, x0=None, t_final=None, u=None, dt=None, *, t0=0.0, integrator=None) -> Trajectory:
        """Integrate the plant (MuJoCo for MuJoCo plants) from x0 over t_final with input u held per step."""
        raise NotImplementedError

    def reference(self, x0=None, t_final=None, u=None, dt=None, *, t0=0.0, model="book") -> Trajectory:
        """The book's ODE integrated by scipy (DOP853, rtol = atol = 1e-12) on the same held input;
        ``model="truth"``: the exact equations of the MuJoCo model (``f_truth``) instead.

        A linear plant (``linear``) gets the exact solution instead, the zero-order hold
        x_{k+1} = Ad x_k + Bd u_k + cd (``dynmodels.reference.hold``), for the book's model and for
        "truth" where the plant has no other truth model (its f_truth is f).

        A batch (``dynmodels.inputs.is_batch``: x0 (B, n), or u (B, N, m)) returns a batched Trajectory:
        the B runs stacked into one solve_ivp per stretch of equal inputs, at tolerances scaled so that
        every run meets rtol = atol = 1e-12 (``dynmodels.reference.integrate_batch``), or the hold on all
        runs at once."""
        rhs = self.rhs(model)
        batch = is_batch(x0, u)
        if self.linear and (model == "book" or not self.has_truth_model):
            return (_reference.hold_batch if batch else _reference.hold)(self, x0, t_final, u, dt, t0)
        return (_reference.integrate_batch if batch else _reference.integrate)(self, x0, t_final, u, dt, t0, rhs=rhs)

    # --- linear models ----------------------------------------------------------------------------
    def _operating_point(self, x, u):
        x = state_vector(x, self.states, "x")
        if u is not None and not self.inputs and np.size(u):
            raise InputError(f"{self.name} has no inputs; u must be None, got {u!r}")
        u = np.zeros(len(self.inputs)) if u is None else state_vector(u, self.inputs, "u", kind="inputs")
        return x, u

    def linearize(self, x, u=None, source: str = "book") -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of x_dot = f(x, u) at (x, u) by central differences (error ~1e-9 relative).

        ``source="book"`` differentiates the book's ODE, ``"truth"`` the exact equations of the MuJoCo
        model (``f_truth``), ``"mujoco"`` the MuJoCo model itself (MuJoCo plants).
        """
        x, u = self._operating_point(x, u)
        rhs = {"book": lambda xx, uu: self.f(0.0, xx, uu), "truth": lambda xx, uu: self.f_truth(0.0, xx, uu),
               "mujoco": self._mujoco_rhs}.get(source)
        if rhs is None:
            raise InputError(f"source must be 'book', 'truth' or 'mujoco', got {source!r}")

        return (_reference.central_jacobian(lambda xx: rhs(xx, u), x, len(x)),
                _reference.central_jacobian(lambda uu: rhs(x, uu), u, len(x)))

    def _mujoco_rhs(self, x, u):
        raise InputError(f"{self.name} is not a MuJoCo plant; use source='book'")

    def ss(self, x, u=None, source: str = "book", outputs=None):
        """A python-control StateSpace of the linearization; outputs default to the book's outputs."""
        import control

        if not self.inputs:
            raise InputError(f"{self.name} has no inputs, and python-control's StateSpace needs one; "
                             f"linearize(x) gives its A")
        A, B = self.linearize(x, u, source)
        if isinstance(outputs, str):  # one name, not its letters
            outputs = (outputs,)
        outputs = tuple(outputs or self.outputs or self.states)
        for name in outputs:
            if name not in self.states:
                raise InputError(f"outputs must be state names {self.states}, got {name!r}")
        C = np.eye(len(self.states))[[self.states.index(o) for o in outputs]]
        D = np.zeros((len(outputs), len(self.inputs)))
        return control.ss(A, B, C, D, states=list(self.states), inputs=list(self.inputs),
                          outputs=list(outputs), name=self.name)

    def nlsys(self):
        """The book's nonlinear model as a python-control ``nlsys`` (full-state output)."""
        import control

        return control.nlsys(lambda t, x, u, params: self.f(t, x, np.atleast_1d(u)), None,
                             states=list(self.states), inputs=list(self.inputs),
                             outputs=list(self.states), name=self.name)


class MujocoPlant(Plant):
    """A plant simulated by MuJoCo from its hand-written ``mjcf/<name>.xml``.

    The module edits the MjSpec (``edit_spec``) so that parameters change the model itself, and maps
    states with ``to_mujoco``/``from_mujoco``. Where that map is linear (all plants but the vehicle) the
    same ``from_mujoco`` turns (qvel, qacc, act_dot) into the book's x_dot for the derivative check;
    otherwise the plant overrides ``rate_from_mujoco``.
    """

    mjcf: ClassVar[str | None] = None  # file name in mjcf/; default "<name>.xml"
    uses_plugins: ClassVar[bool] = False  # the MJCF needs the dynmodels plugin library

    def __init__(self, preset: str | None = None, **params):
        super().__init__(preset, **params)
        if self.uses_plugins:
            plugins.load()
        self._stable_steps: dict = {}  # (dt, integrator, x0, u0) already found stable (dynmodels.sim)
        self._scratch = threading.local()  # per-thread MjData for derivatives (dynmodels.sim.scratch)
        try:
            self.spec, self.model = self._compile(self.params)
        except ValueError as err:
            raise self._compile_error(err) from None

    def _compile(self, params):
        """(MjSpec, MjModel) of the MJCF file edited for ``params``; MuJoCo's ValueError if it refuses."""
        saved, self.params = self.params, params
        try:
            spec = sim.load_spec(self.mjcf or f"{self.name}.xml")
            self.edit_spec(spec)
            return spec, spec.compile()
        finally:
            self.params = saved

    def _compile_error(self, err: ValueError) -> ParameterError:
        """MuJoCo's compile error in terms of the parameters: the changed ones whose default value alone
        makes the model compile are named (MuJoCo's own message names an MJCF element, not a parameter)."""
        defaults = {p.name: p.default for p in self.parameters}
        if self.preset is not None:
            defaults.update(self.presets[self.preset])
        culprits = []
        for name, value in self.params.items():
            if value != defaults[name]:
                try:
                    self._compile({**self.params, name: defaults[name]})
                    culprits.append(name)
                except ValueError:
                    pass
        docs = {p.name: f"{p.name} = {self.params[p.name]!r} {p.unit} ({p.doc})" for p in self.parameters}
        which = ("parameter " + ", ".join(docs[c] for c in culprits) if culprits else
                 "these parameters: " + ", ".join(docs[n] for n, v in self.params.items() if v != defaults[n]))
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        return ParameterError(f"{self.name}: MuJoCo cannot build the model with {which}: {first}")

    @property
    def xml(self) -> str:
        """The MJCF of this parametrisation (the mjcf/ file with the parameters applied).

        MuJoCo's XML writer prints 6 significant digits, so a model compiled from this text can differ
        from ``model`` by ~1e-6 relative (an inertia m l^2 / 3, say); ``model`` is exact.
        """
        return self.spec.to_xml()

    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)

    def model_for(self, dt: float | None = None, integrator: str | None = None):
        """The compiled model, or a copy of it with another timestep or integrator."""
        if dt is None and integrator is None:
            return self.model
        m = copy.copy(self.model)
        if dt is not None:
            m.opt.timestep = dt
        if integrator is not None:
            m.opt.integrator = sim.integrator_enum(integrator)
        return m

    def edit_spec(self, spec) -> None:
        """Apply ``self.params`` to the MjSpec loaded from the MJCF file."""
        raise NotImplementedError

    # The usual book state is (position, velocity) pairs of MuJoCo's degrees of freedom, in this order
    # of MuJoCo dof indices; a plant with another state overrides to_mujoco/from_mujoco.
    dof_order: ClassVar[tuple[int, ...]] = (0,)

    def to_mujoco(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(qpos, qvel, act) of a book state (n,), or rows (..., nq), (..., nv), (..., na) of stacked states
        (..., n) (a batch's step check converts all its states at once), each row the bits of one state's."""
        x = np.asarray(x, float)
        qpos, qvel = np.empty(x.shape[:-1] + (self.model.nq,)), np.empty(x.shape[:-1] + (self.model.nv,))
        qpos[..., list(self.dof_order)], qvel[..., list(self.dof_order)] = x[..., 0::2], x[..., 1::2]
        return qpos, qvel, np.zeros(x.shape[:-1] + (self.model.na,))

    def from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray, act: np.ndarray) -> np.ndarray:
        """The book state (..., n) of MuJoCo rows (..., nq), (..., nv), (..., na); linear."""
        qpos, qvel = np.asarray(qpos), np.asarray(qvel)
        return np.stack([c for i in self.dof_order for c in (qpos[..., i], qvel[..., i])], axis=-1)

    def rate_from_mujoco(self, qpos, qvel, act, qacc, act_dot) -> np.ndarray:
        """The book's x_dot of MuJoCo's state and its derivatives; for a linear map (the default) it is
        from_mujoco(qvel, qacc, act_dot). A plant with a nonlinear map (the vehicle) overrides it."""
        return self.from_mujoco(qvel, qacc, act_dot)

    link_radius: ClassVar[float] = 0.03  # the radius of a drawn spring's coil, metres
    # the camera a video uses when none is asked for (None: the model's first): one that keeps the moving
    # parts in the frame (the cart-pole's tracking camera)
    video_camera: ClassVar[str | None] = None
    def video_notes(self) -> list[str]:
        """Lines the video's overlay adds: what its drawing exaggerates or invents (the machine tool's
        twist drawn 100x, the quarter car's drawing speed), so a viewer is told. Default: none."""
        return []

    def links(self, model, data) -> list:
        """What a video draws at this instant besides the model's geoms (``dynmodels.render``), read from
        ``data`` (bodies, sites, ``data.ctrl``: the input held over the step): a list of (kind, p1, p2)
        between the world points p1 and p2, kind one of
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
        ``data``: ``to_mujoco(x)``, with the positions the book state does not set (``free``, a bool mask
        from ``dynmodels.render.free_coordinates``) taken from the run, so the ghost travels with it. A
        plant whose book state is relative to something the run moves (the quarter car's road) adds it."""
        qpos, qvel, act = self.to_mujoco(x)
        return np.where(free, data.qpos, qpos), qvel, act

    def trace(self, model, data):
        """A world point (3,) the video records at every frame and draws as a line through the recorded
        points (the vehicle's driven path), or None (the default: no trace). Each recorded point moves by
        ``trace_drift`` (m/s) times its age: the road going by under the quarter car."""
        return None

    trace_drift: ClassVar[tuple[float, float, float]] = (0.0, 0.0, 0.0)
    trace_radius: ClassVar[float] = 0.02  # metres
    trace_rgba: ClassVar[tuple[float, float, float, float]] = (0.95, 0.55, 0.1, 1.0)

    def decorate(self, model, data) -> None:
        """Per-frame changes to a render's copy of the model (colours showing a state: the stepper's
        poles by their currents); dynmodels.render calls it before each frame. Default: none."""

    def signals(self, qpos, qvel, act) -> dict:
        """Named MuJoCo quantities (..., ) recorded beside the book state (the vehicle's path X, Y)."""
        return {}

    def simulate(self, x0=None, t_final=None, u=None, dt=None, *, t0=0.0, integrator=None) -> Trajectory:
        return sim.simulate(self, x0, t_final, u, dt, t0, integrator)

    def bytes_per_step(self) -> int:
        return super().bytes_per_step() + 8 * mujoco.mj_stateSize(self.model, mujoco.mjtState.mjSTATE_FULLPHYSICS)

    def stable_step(self, x0=None, u=None, integrator=None) -> float:
        """The largest stable step of ``integrator`` (default: the model's) at the book state x0 with the
        constant input u held, from the linearization there (see dynmodels.stability); inf if none
        up to 1e6 model steps is unstable. ``simulate`` refuses a longer first step."""
        x0, u0 = self._operating_point(self.x0 if x0 is None else x0, u)
        self.check_state(x0)
        with mjwarn.capture():
            limit = sim.step_limit(self, self.model_for(None, integrator), x0, u0)
            if not limit.finite:
                raise SimulationError(f"{self.name}: MuJoCo's derivatives at x0 are not finite; no step is "
                                      f"stable", 0.0, x0)
            return limit.largest_stable_step(self.dt)

    def _mujoco_rhs(self, x, u):
        return sim.mujoco_rhs(self, x, u)


class OdePlant(Plant):
    """A plant that is not a rigid body: its ``simulate`` integrates the book's ODE with scipy (the design
    card's co-simulation route), and its ``reference`` is the closed form where the plant gives one
    (``exact_step``), else the tight DOP853 reference.

    ``solver`` is the simulation's scipy method and tolerances; ``coordinates(x0)`` may return (to,
    back, rhs) to integrate in other coordinates (log x keeps populations positive).
    """

    solver: ClassVar[dict] = {"method": "LSODA", "rtol": 1e-10, "atol": 1e-12}

    def coordinates(self, x0: np.ndarray):
        """None, or (to, back, rhs) for the states x0 (n,), or for columns (n, B) of a batch's x0."""
        return None

    def exact_step(self, x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
        """The state h seconds after x with u held: the closed form, where one exists. Takes columns
        x (n, B), u (m, B) like ``f``, each the bits of its single call."""
        raise NotImplementedError

    @property
    def has_closed_form(self) -> bool:
        return type(self).exact_step is not OdePlant.exact_step

    def simulate(self, x0=None, t_final=None, u=None, dt=None, *, t0=0.0, integrator=None) -> Trajectory:
        """The book's ODE integrated by scipy with ``solver`` (the co-simulation); a batch (x0 (B, n) or
        u (B, N, m)) as one stacked solve_ivp per stretch of equal inputs, at ``solver``'s tolerances for
        every run (LSODA's error norm is the max over the components: ``dynmodels.reference.integrate_batch``)."""
        if integrator is not None:
            raise InputError(f"{self.name} is integrated by scipy ({self.solver['method']}); integrator "
                             f"applies to MuJoCo plants only")
        integrate = _reference.integrate_batch if is_batch(x0, u) else _reference.integrate
        return integrate(self, x0, t_final, u, dt, t0, source="scipy", coordinates=self.coordinates, **self.solver)

    def reference(self, x0=None, t_final=None, u=None, dt=None, *, t0=0.0, model="book") -> Trajectory:
        """The closed form where one exists (``exact_step``), else the exact zero-order hold of a linear
        plant, else scipy DOP853 at rtol = atol = 1e-12; ``model="truth"``: DOP853 on f (an independent
        check of the closed form). A batch as in ``Plant.reference``."""
        rhs = self.rhs(model)
        batch = is_batch(x0, u)
        if self.has_closed_form and model == "book":
            return (_reference.stepwise_batch if batch else _reference.stepwise)(self, x0, t_final, u, dt, t0)
        if self.linear and model == "book":
            return (_reference.hold_batch if batch else _reference.hold)(self, x0, t_final, u, dt, t0)
        return (_reference.integrate_batch if batch else _reference.integrate)(self, x0, t_final, u, dt, t0, rhs=rhs)


def _rebuild(cls, preset, params):
    return cls(preset, **params)
