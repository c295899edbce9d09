"""The Plant description and the behaviour every plant shares.

A plant module in ``dynmodels/plants/`` defines one subclass with its names, parameters, presets and the
book's right-hand side ``f``; a MuJoCo plant adds its MJCF file, how parameters edit the MjSpec, and the
private mapping between MuJoCo's (qpos, qvel, act) and the book's state. Everything else (input hold,
stepping, the reference, linearization, the cross-check) is generic and lives outside the plants.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Mapping
from typing import ClassVar

import mujoco
import numpy as np

from . import mjwarn, plugins, sim
from . import reference as _reference
from .errors import InputError, ParameterError, SimulationError
from .inputs import state_vector, time_grid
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
    ``presets``, ``default_x0`` and ``t_final`` (a sensible run length); a plant from outside the book
    also names its ``citation``. How the cross-check exercises the plant and how a video draws it are not
    physics: its module describes them in a ``dynmodels.checkspec.CheckSpec`` and a
    ``dynmodels.drawspec.DrawSpec`` beside it.
    """

    name: ClassVar[str]
    title: ClassVar[str]
    section: ClassVar[str]  # where in the cited work: "Example 1.2" of Zak's book, or of ``citation``
    equations: ClassVar[str]
    citation: ClassVar[str | None] = None  # the work a plant from outside the book cites; None: Zak's book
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
    # What a sensor reads that is not a state (the two tanks' outflow, a rig's saturating level sensor):
    # name -> (unit, what it is); ``measure`` computes them. dynmodels.identify fits to them by name.
    measurements: ClassVar[dict[str, tuple[str, str]]] = {}
    figures: ClassVar[dict[str, str]] = {}  # the book's figures this plant draws (``figure``): name -> what
    t_final: ClassVar[float] = 10.0
    default_dt: ClassVar[float] = 0.01  # an OdePlant's default step (a MuJoCo plant's is its MJCF timestep)
    # |x| beyond it in a scipy run raises SimulationError (dynmodels.reference): products of states
    # (the populations' x_i x_j) overflow float64 near 1e154.
    state_limit: ClassVar[float] = 1e150
    # The book's f is affine in (x, u) and independent of t (x_dot = A x + B u + c): its reference is the
    # exact zero-order hold (dynmodels.reference.hold), not an integration. tests/test_reference.py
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
        return f"<{type(self).__name__} {self.name!r} preset={self.preset!r} {self.changed_params()}>"

    def default_params(self, preset: bool = False) -> dict[str, float]:
        """The parameters' default values: the book's, or (``preset``) the book's with this plant's preset
        applied.

        Parameters
        ----------
        preset : bool, default False
            Apply the plant's preset (if it has one) over the book's values.

        Returns
        -------
        dict
            {name: value}, every parameter, in the parameters' order.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("cartpole", "frictionless").default_params(preset=True)["mu_c"]
        0.0
        """
        values = {p.name: p.default for p in self.parameters}
        if preset and self.preset is not None:
            values.update(self.presets[self.preset])
        return values

    def changed_params(self, preset: bool = False) -> dict[str, float]:
        """The parameters whose values differ from the defaults (``default_params``): those a caller set,
        as a plant's repr, a compile error and a figure's title name them.

        Parameters
        ----------
        preset : bool, default False
            Compare with the defaults with the preset applied (what was set beyond choosing the preset);
            False: with the book's values (a preset's own changes count).

        Returns
        -------
        dict
            {name: value} of the changed parameters, in the parameters' order.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum", l=1.0).changed_params()
        {'l': 1.0}
        """
        defaults = self.default_params(preset)
        return {k: v for k, v in self.params.items() if v != defaults[k]}

    @property
    def dt(self) -> float:
        """The default step of a run, in seconds: its sample interval (a MuJoCo plant's is its MJCF
        ``<option timestep>``; an OdePlant's ``default_dt``).

        Returns
        -------
        float
            The step, > 0.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum").dt
        0.01
        """
        return self.default_dt

    # --- the book's model -------------------------------------------------------------------------
    @property
    def x0(self) -> np.ndarray:
        """The default initial state, in the book's order (a new array on every access).

        Returns
        -------
        numpy.ndarray
            Shape (n,), float64.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum").x0
        array([1., 0.])
        """
        return np.array(self.default_x0, dtype=float)

    def f(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The book's right-hand side x_dot = f(t, x, u), with this plant's parameters.

        Parameters
        ----------
        t : float
            Time in seconds (the book's plants are time-invariant; it is passed for the ODE solvers).
        x : numpy.ndarray
            The state in the book's order, shape (n,), or columns (n, B) of B states.
        u : numpy.ndarray
            The input, shape (m,) (m = 0: an empty array), or columns (m, B).

        Returns
        -------
        numpy.ndarray
            x_dot, shape (n,), or (n, B) for columns: column j is, bit for bit, f of column j alone.

        Examples
        --------
        >>> import numpy as np, dynmodels
        >>> p = dynmodels.load("pendulum")
        >>> p.f(0.0, np.array([0.0, 1.0]), np.zeros(1))
        array([1., 0.])
        """
        raise NotImplementedError

    def f_truth(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The exact equations of motion of the MuJoCo model where they are richer than the book's ``f``
        (a truth model beside the book's design model: the governor, the vehicle); by default ``f``.

        Parameters
        ----------
        t : float
            Time in seconds.
        x : numpy.ndarray
            The state (n,), or columns (n, B).
        u : numpy.ndarray
            The input (m,), or columns (m, B).

        Returns
        -------
        numpy.ndarray
            x_dot, shape (n,) or (n, B), as ``f``.

        Examples
        --------
        >>> import numpy as np, dynmodels
        >>> p = dynmodels.load("governor")
        >>> p.has_truth_model
        True
        >>> bool(np.all(np.isfinite(p.f_truth(0.0, p.x0, np.zeros(1)))))
        True
        """
        return self.f(t, x, u)

    @property
    def has_truth_model(self) -> bool:
        """Whether the plant defines ``f_truth``, equations richer than the book's ``f``.

        Returns
        -------
        bool
            True for the truth-model plants (the governor, the vehicle).

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum").has_truth_model, dynmodels.load("vehicle").has_truth_model
        (False, True)
        """
        return type(self).f_truth is not Plant.f_truth

    @property
    def truth_linear(self) -> bool:
        """Whether the equations a run integrates (``f_truth``) are affine in (x, u) too: the book's f is
        (``linear``) and is the truth model. Their Jacobian, and with it the step's stability, is then
        the same at every state (tests/test_stability.py checks it against MuJoCo's Jacobians).

        Returns
        -------
        bool
            ``linear and not has_truth_model``.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("mass_spring_damper").truth_linear, dynmodels.load("pendulum").truth_linear
        (True, False)
        """
        return self.linear and not self.has_truth_model

    def rhs(self, model: str = "book"):
        """The right-hand side of ``model``.

        Parameters
        ----------
        model : {"book", "truth"}, default "book"
            "book": the book's ``f``; "truth": ``f_truth``, the MuJoCo model's exact equations.

        Returns
        -------
        callable
            ``rhs(t, x, u) -> x_dot``.

        Raises
        ------
        InputError
            ``model`` is neither "book" nor "truth".

        Examples
        --------
        >>> import numpy as np, dynmodels
        >>> p = dynmodels.load("pendulum")
        >>> p.rhs("book")(0.0, np.array([0.0, 1.0]), np.zeros(1))
        array([1., 0.])
        """
        if model not in ("book", "truth"):
            raise InputError(f"model must be 'book' or 'truth', got {model!r}")
        return self.f if model == "book" else self.f_truth

    def measure(self, name: str, x: np.ndarray) -> np.ndarray:
        """The measurement ``name`` (one of ``measurements``) of states x.

        Parameters
        ----------
        name : str
            A key of ``measurements``.
        x : numpy.ndarray
            States (..., n), in the book's order.

        Returns
        -------
        numpy.ndarray
            Shape (...,): the measurement of each state.

        Raises
        ------
        InputError
            ``name`` is not one of the plant's measurements.

        Examples
        --------
        >>> import dynmodels
        >>> p = dynmodels.load("two_tank")
        >>> float(p.measure("q_o", [1.0, 0.5]))           # q_o = h2 / R2
        0.025
        """
        raise InputError(f"{self.name} has no measurement {name!r}; its measurements: "
                         f"{', '.join(self.measurements) or 'none'} (a state is measured by its name)")

    @classmethod
    def unit(cls, name: str) -> str:
        """The unit of the state or input ``name`` from ``conventions`` ("rad", "m^3/s"); "" for a pure
        number ("1") or a name the plant does not declare.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum").unit("theta_dot"), dynmodels.load("logistic").unit("x")
        ('rad/s', '1e6 kg')
        """
        unit = getattr(cls, "conventions", {}).get(name, ("",))[0]
        return "" if unit == "1" else unit

    def check_state(self, x: np.ndarray) -> None:
        """Check an initial state against the model's domain; the default accepts every finite state.

        Parameters
        ----------
        x : numpy.ndarray
            The initial state (n,).

        Raises
        ------
        InputError
            ``x`` is outside the domain (a negative population, a negative tank level).

        Examples
        --------
        >>> import numpy as np, dynmodels
        >>> dynmodels.load("logistic").check_state(np.array([-1.0]))
        Traceback (most recent call last):
        ...
        dynmodels.errors.InputError: ...
        """

    def check_run(self, t: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The states of a finished run (``simulate`` or ``reference``) against what the physics
        guarantees. A plant that can state a bound raises where a run breaks it (the stepper's currents
        cannot exceed what the voltages drive; the two tanks' levels stay >= 0), and may return x with
        rounding noise moved back onto the boundary. Default: x as it is.

        Parameters
        ----------
        t : numpy.ndarray
            The sample times (N+1,).
        x : numpy.ndarray
            The states (N+1, n).
        u : numpy.ndarray
            The held inputs (N, m).

        Returns
        -------
        numpy.ndarray
            The states, (N+1, n).

        Raises
        ------
        SimulationError
            The run breaks the plant's bound, with the time and state where it does.

        Examples
        --------
        >>> import dynmodels
        >>> p = dynmodels.load("pendulum")
        >>> run = p.simulate(t_final=0.1)
        >>> (p.check_run(run.t, run.x, run.u) == run.x).all()
        np.True_
        """
        return x

    def bytes_per_step(self) -> int:
        """The memory one step of a run takes (states, held inputs, their copies), for ``dynmodels.limits``.

        Returns
        -------
        int
            Bytes per step.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("first_order").bytes_per_step()
        40
        """
        return 8 * (3 * len(self.states) + 2 * len(self.inputs)) + 16

    def energy(self, x: np.ndarray) -> float:
        """Total energy K + U of a state, for plants where the book gives or implies one (the cross-check's
        energy row).

        Parameters
        ----------
        x : numpy.ndarray
            The state (n,).

        Returns
        -------
        float
            K + U in joules.

        Raises
        ------
        NotImplementedError
            The plant defines no energy (the populations, the tanks, the vehicle).

        Examples
        --------
        >>> import numpy as np, dynmodels
        >>> round(float(dynmodels.load("mass_spring_damper").energy(np.array([0.1, 0.0]))), 6)
        0.5
        """
        raise NotImplementedError(f"{self.name} has no energy function")

    def grid(self, t_final=None, dt=None) -> np.ndarray:
        """The sample times 0, dt, ..., t_final of a run, as ``simulate`` builds them (the last step
        shortened where t_final is not a whole number of steps): an (N, m) input has one row per step.

        Parameters
        ----------
        t_final : float, optional
            The run's length in seconds; None: the plant's ``t_final``.
        dt : float, optional
            The step; None: the plant's ``dt``.

        Returns
        -------
        numpy.ndarray
            The N+1 sample times.

        Raises
        ------
        InputError
            ``t_final`` or ``dt`` is not a finite number > 0.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum").grid(0.05)
        array([0.  , 0.01, 0.02, 0.03, 0.04, 0.05])
        """
        return time_grid(self.t_final if t_final is None else t_final, self.dt if dt is None else dt)

    def figure(self, name: str):
        """The matplotlib Figure of the book's figure ``name``, for ``dynmodels.plot``.

        Parameters
        ----------
        name : str
            One of the plant's ``figures`` (the quarter car's ``"exercise_1_5"``).

        Returns
        -------
        matplotlib.figure.Figure
            The figure, drawn on the Agg canvas.

        Raises
        ------
        InputError
            The plant draws no figure of that name (the message lists its figures).

        Examples
        --------
        >>> import dynmodels
        >>> fig = dynmodels.load("quarter_car").figure("exercise_1_5")
        """
        raise InputError(f"{self.name} draws no figure {name!r}; its figures: {', '.join(self.figures) or 'none'}")

    # --- runs -------------------------------------------------------------------------------------
    def simulate(self, x0=None, t_final=None, u=None, dt=None, *, t0=0.0, integrator=None, engine: str = "c"
                 ) -> Trajectory:
        """Integrate the plant from ``x0`` over ``t_final`` with the input ``u`` held over each step.

        A MuJoCo plant steps its compiled model (RK4 at the MJCF step unless told otherwise) through
        ``mujoco.rollout`` in C for an open-loop input, or step by step in Python for a feedback law; an
        OdePlant integrates the book's ODE with scipy (its ``solver``). Before the first step the step is
        checked against the integrator's stability limit at (x0, u0) (``stable_step``), and again at 8
        samples along a nonlinear plant's finished run.

        Parameters
        ----------
        x0 : array_like, optional
            The initial state in the book's order, (n,); None: ``x0``. A (B, n) array is a batch of B runs.
        t_final : float, optional
            The run's length in seconds, > 0; None: the plant's ``t_final``. When it is not a whole number
            of steps the last step is shortened, so the run ends exactly at ``t0 + t_final``.
        u : None, array_like or callable, optional
            None (zero), a constant vector (m,), an (N, m) array (one row a step of ``grid``), a (B, N, m)
            array (a batch: one sequence a run), or a feedback law ``u(t, x) -> (m,)`` of the book state
            (for a batch, vectorised: ``u(t, X) -> (B, m)``), evaluated once per step.
        dt : float, optional
            The step in seconds, > 0; None: ``dt``.
        t0 : float, default 0.0
            The start time.
        integrator : {"rk4", "euler", "implicit", "implicitfast"}, optional
            MuJoCo's integrator (MuJoCo plants only); None: the model's own.
        engine : {"c", "mjx"}, default "c"
            "c": MuJoCo's C engine (an OdePlant: scipy). "mjx": MuJoCo's JAX engine (``dynmodels.mjx``),
            for the plugin-free MuJoCo plants and an open-loop u: the runs as one jitted batch on JAX's
            device in float64, every check the same, matching the C engine to the plant's check spec's
            ``mjx_rtol``; the extra ``pip install "dynmodels[jax]"``.

        Returns
        -------
        Trajectory
            ``t`` (N+1,), ``x`` (N+1, n), ``u`` (N, m), with a leading batch axis for a batch (each run
            bit-identical to its single call); ``x[0]`` is the caller's x0 bit for bit.

        Raises
        ------
        InputError
            A bad x0, t_final, u, dt, t0 or integrator (the message names the field and what was
            expected), or a run whose arrays would exceed the memory cap (``dynmodels.limits``).
        SimulationError
            A step beyond the integrator's stability limit (naming the largest stable step), a state
            that is not finite, or a bound of ``check_run`` broken, with the time and state.
        dynmodels.mjx.MjxError
            ``engine="mjx"`` for a plant MJX cannot run (a scipy plant, one with the C plugins), naming it.

        Examples
        --------
        >>> import dynmodels
        >>> p = dynmodels.load("pendulum")
        >>> traj = p.simulate(x0=[1.0, 0.0], t_final=2.0)
        >>> traj.x.shape, traj.u.shape
        ((201, 2), (200, 1))
        >>> closed = p.simulate(x0=[1.0, 0.0], t_final=2.0, u=lambda t, x: [-20 * x[0] - 5 * x[1]])
        """
        raise NotImplementedError

    def reference(self, x0=None, t_final=None, u=None, dt=None, *, t0=0.0, model="book") -> Trajectory:
        """The book's ODE integrated by scipy (DOP853, rtol = atol = 1e-12, restarted at every input
        change) on the same held input as ``simulate``.

        A linear plant (``linear``) gets the exact solution instead, the zero-order hold
        x_{k+1} = Ad x_k + Bd u_k + cd (``dynmodels.reference.hold``), for the book's model and for
        "truth" where the plant has no other truth model (its f_truth is f).

        A batch (x0 (B, n), or u (B, N, m)) returns a batched Trajectory: the B runs stacked into one
        solve_ivp per stretch of equal inputs, at tolerances scaled so that every run meets
        rtol = atol = 1e-12 (``dynmodels.reference.integrate``), or the hold on all runs at once.

        Parameters
        ----------
        x0 : array_like, optional
            The initial state (n,) or a batch (B, n); None: ``x0``.
        t_final : float, optional
            The run's length in seconds; None: the plant's ``t_final``.
        u : None, array_like or callable, optional
            The input, in the forms ``simulate`` takes, held over each step.
        dt : float, optional
            The sample interval; None: ``dt``.
        t0 : float, default 0.0
            The start time.
        model : {"book", "truth"}, default "book"
            "book": the book's ``f``; "truth": the MuJoCo model's exact equations (``f_truth``).

        Returns
        -------
        Trajectory
            On the same grid as ``simulate``'s, so ``traj.x - ref.x`` compares them.

        Raises
        ------
        InputError
            A bad argument, named.
        SimulationError
            A state beyond ``state_limit`` or an f that is not finite, a problem too stiff for DOP853
            (refused up front, naming the mode), or an integration that exceeds its evaluation budget.

        Examples
        --------
        >>> import numpy as np, dynmodels
        >>> p = dynmodels.load("pendulum")
        >>> ref = p.reference(x0=[1.0, 0.0], t_final=2.0)
        >>> bool(np.abs(p.simulate(x0=[1.0, 0.0], t_final=2.0).x - ref.x).max() < 1e-6)
        True
        """
        rhs = self.rhs(model)
        if self.linear and (model == "book" or not self.has_truth_model):
            return _reference.hold(self, x0, t_final, u, dt, t0)
        return _reference.integrate(self, x0, t_final, u, dt, t0, rhs=rhs)

    # --- linear models ----------------------------------------------------------------------------
    def _operating_point(self, x, u):
        x = state_vector(x, self.states, "x")
        if u is not None and not self.inputs and np.size(u):
            raise InputError(f"{self.name} has no inputs; u must be None, got {u!r}")
        u = np.zeros(len(self.inputs)) if u is None else state_vector(u, self.inputs, "u", kind="inputs")
        return x, u

    def check_linearizable(self, x: np.ndarray, u: np.ndarray) -> None:
        """Raise InputError where f has no derivative at (x, u) (the cart-pole's Coulomb friction at rest);
        ``linearize`` and ``ss`` call it. Default: f is smooth everywhere."""

    def linearize(self, x, u=None, model: str = "book", *, method: str = "central", source: str | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of x_dot = f(x, u) at the operating point (x, u): by central differences (error about
        1e-9 relative), or exactly (``method="exact"``: JAX's forward-mode derivative of the same f,
        ``dynmodels.autodiff.jacobians``; the extra ``pip install dynmodels[jax]``).

        Parameters
        ----------
        x : array_like
            The state (n,) to linearize at.
        u : array_like, optional
            The input (m,); None: zero.
        model : {"book", "truth", "mujoco"}, default "book"
            "book" differentiates the book's ODE, "truth" the exact equations of the MuJoCo model
            (``f_truth``), "mujoco" the MuJoCo model itself (MuJoCo plants): the choice ``reference``
            and ``rhs`` name ``model`` too.
        method : {"central", "exact"}, default "central"
            "central": central differences (relative step 1e-6); "exact": ``jax.jacfwd`` of f, for the
            models "book" and "truth" (MuJoCo's model is C code: it is differenced).
        source : str, optional
            Deprecated: the old name of ``model`` (a DeprecationWarning).

        Returns
        -------
        A : numpy.ndarray
            (n, n), d f / d x.
        B : numpy.ndarray
            (n, m), d f / d u.

        Raises
        ------
        InputError
            A bad x or u, an input for a plant without inputs, a point where f has no derivative
            (``check_linearizable``), an unknown model or method, "mujoco" for a plant that is not
            MuJoCo's, "exact" with "mujoco", or ``model`` and ``source`` both given and different.
        DynmodelsError
            ``method="exact"`` without JAX (the extra ``pip install dynmodels[jax]``).

        Examples
        --------
        >>> import dynmodels
        >>> A, B = dynmodels.load("pendulum", l=1.0).linearize([0.0, 0.0])
        >>> A.round(6)
        array([[ 0.,  1.],
               [-10.,  0.]])
        """
        if source is not None:
            warnings.warn("linearize(source=...) is deprecated; use model=", DeprecationWarning, stacklevel=2)
            model = _renamed(model, source)
        if method not in ("central", "exact"):
            raise InputError(f"method must be 'central' (central differences) or 'exact' (JAX), got {method!r}")
        x, u = self._operating_point(x, u)
        self.check_linearizable(x, u)
        rhs = {"book": lambda xx, uu: self.f(0.0, xx, uu), "truth": lambda xx, uu: self.f_truth(0.0, xx, uu),
               "mujoco": self._mujoco_rhs}.get(model)
        if rhs is None:
            raise InputError(f"model must be 'book', 'truth' or 'mujoco', got {model!r}")
        if method == "exact":
            if model == "mujoco":
                raise InputError("method='exact' differentiates the equations in Python (model 'book' or 'truth'); "
                                 "model='mujoco' is MuJoCo's C code: use method='central'")
            from . import autodiff  # here: JAX is an extra, imported only when asked for

            return autodiff.jacobians(self, x, u, model)

        return (_reference.central_jacobian(lambda xx: rhs(xx, u), x, len(x)),
                _reference.central_jacobian(lambda uu: rhs(x, uu), u, len(x)))

    def _mujoco_rhs(self, x, u):
        raise InputError(f"{self.name} is not a MuJoCo plant; use model='book'")

    def ss(self, x, u=None, model: str = "book", outputs=None, *, method: str = "central",
           source: str | None = None):
        """A python-control ``StateSpace`` of the linearization at (x, u) (``linearize``), with the
        plant's state, input and output names.

        Parameters
        ----------
        x : array_like
            The state (n,) to linearize at.
        u : array_like, optional
            The input (m,); None: zero.
        model : {"book", "truth", "mujoco"}, default "book"
            What is differentiated, as in ``linearize``.
        outputs : str or sequence of str, optional
            State names for the output y = C x; None: the book's outputs (``outputs``), else every state.
        method : {"central", "exact"}, default "central"
            How (A, B) are found, as in ``linearize``.
        source : str, optional
            Deprecated: the old name of ``model`` (a DeprecationWarning).

        Returns
        -------
        control.StateSpace
            (A, B, C, D) with D = 0.

        Raises
        ------
        InputError
            The plant has no inputs (``linearize(x)`` gives its A), an output that is not a state name, or
            a bad x, u, model or method.

        Examples
        --------
        >>> import dynmodels
        >>> sys = dynmodels.load("quarter_car").ss([0, 0, 0, 0])
        >>> sys.output_labels
        ['z_s_dot']
        """
        import control

        if source is not None:
            warnings.warn("ss(source=...) is deprecated; use model=", DeprecationWarning, stacklevel=2)
            model = _renamed(model, source)
        if not self.inputs:
            raise InputError(f"{self.name} has no inputs, and python-control's StateSpace needs one; "
                             f"linearize(x) gives its A")
        A, B = self.linearize(x, u, model, method=method)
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
        """The book's nonlinear model as a python-control ``nlsys``, with full-state output.

        Returns
        -------
        control.NonlinearIOSystem
            Its update function is ``f``; states, inputs and outputs carry the plant's names.

        Examples
        --------
        >>> import control, dynmodels
        >>> p = dynmodels.load("pendulum")
        >>> resp = control.input_output_response(p.nlsys(), [0.0, 0.5, 1.0], 0.0, X0=[1.0, 0.0])
        >>> resp.states.shape
        (2, 3)
        """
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
        # what dynmodels.sim keeps between this plant's runs: per-thread MjData, the steps found stable
        self.sim_cache = sim.SimCache()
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
        defaults, changed = self.default_params(preset=True), self.changed_params(preset=True)
        culprits = []
        for name in changed:
            try:
                self._compile({**self.params, name: defaults[name]})
                culprits.append(name)
            except ValueError:
                pass
        docs = {p.name: f"{p.name} = {self.params[p.name]!r} {p.unit} ({p.doc})" for p in self.parameters}
        which = ("parameter " + ", ".join(docs[c] for c in culprits) if culprits else
                 "these parameters: " + ", ".join(docs[n] for n in changed))
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        return ParameterError(f"{self.name}: MuJoCo cannot build the model with {which}: {first}")

    @property
    def xml(self) -> str:
        """The MJCF of this parametrisation (the mjcf/ file with the parameters applied).

        MuJoCo's XML writer prints 6 significant digits, so a model compiled from this text can differ
        from ``model`` by ~1e-6 relative (an inertia m l^2 / 3, say); ``model`` is exact.

        Returns
        -------
        str
            The XML text (``MjSpec.to_xml``).

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum", l=1.0).xml.startswith('<mujoco model="pendulum">')
        True
        """
        return self.spec.to_xml()

    @property
    def dt(self) -> float:
        """The model's step, its MJCF ``<option timestep>`` in seconds (see ``Plant.dt``).

        Returns
        -------
        float
            ``model.opt.timestep``.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("cartpole").dt
        0.001
        """
        return float(self.model.opt.timestep)

    def model_for(self, dt: float | None = None, integrator: str | None = None):
        """The compiled model, or a copy of it with another timestep or integrator.

        Parameters
        ----------
        dt : float, optional
            Another timestep; None: the model's.
        integrator : {"rk4", "euler", "implicit", "implicitfast"}, optional
            Another integrator; None: the model's.

        Returns
        -------
        mujoco.MjModel
            ``model`` itself when both are None, else a copy (``model`` is never changed).

        Raises
        ------
        InputError
            An unknown integrator.

        Examples
        --------
        >>> import dynmodels
        >>> p = dynmodels.load("pendulum")
        >>> p.model_for(dt=0.005).opt.timestep, p.model.opt.timestep
        (0.005, 0.01)
        """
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

    def signals(self, qpos, qvel, act) -> dict:
        """Named MuJoCo quantities (..., ) recorded beside the book state (the vehicle's path X, Y)."""
        return {}

    @property
    def has_signals(self) -> bool:
        """Whether the plant records MuJoCo signals beside the book state (it defines ``signals``): a
        feedback run keeps MuJoCo's full state of every step only for such a plant (``dynmodels.sim``).

        Returns
        -------
        bool
            True for the vehicle (its path X, Y).

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum").has_signals, dynmodels.load("vehicle").has_signals
        (False, True)
        """
        return type(self).signals is not MujocoPlant.signals

    def simulate(self, x0=None, t_final=None, u=None, dt=None, *, t0=0.0, integrator=None, engine: str = "c"
                 ) -> Trajectory:
        """``Plant.simulate`` (the same arguments, returns and errors) in MuJoCo: ``mujoco.rollout`` in C for
        an open-loop input, a Python loop for a feedback law, the step checked first (``stable_step``).

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum").simulate(x0=[1.0, 0.0], t_final=2.0).x.shape
        (201, 2)
        """
        return sim.simulate(self, x0, t_final, u, dt, t0, integrator, engine)

    def bytes_per_step(self) -> int:
        """The memory one step of a MuJoCo run takes: ``Plant.bytes_per_step`` plus MuJoCo's full-physics
        state row.

        Returns
        -------
        int
            Bytes per step.

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("pendulum").bytes_per_step() > dynmodels.load("first_order").bytes_per_step()
        True
        """
        return super().bytes_per_step() + 8 * mujoco.mj_stateSize(self.model, mujoco.mjtState.mjSTATE_FULLPHYSICS)

    def stable_step(self, x0=None, u=None, integrator=None) -> float:
        """The largest stable step of ``integrator`` at the book state x0 with the constant input u held,
        from the linearization there in MuJoCo's own coordinates (``dynmodels.stability``): a mode that
        does not grow physically must not grow numerically. ``simulate`` refuses a longer first step.

        Parameters
        ----------
        x0 : array_like, optional
            The state (n,); None: ``x0``.
        u : array_like, optional
            The constant input (m,); None: zero.
        integrator : {"rk4", "euler", "implicit", "implicitfast"}, optional
            None: the model's own.

        Returns
        -------
        float
            The step in seconds (bisection to 1e-6 relative); inf if no step up to 1e6 model steps is
            unstable.

        Raises
        ------
        InputError
            A bad x0, u or integrator.
        SimulationError
            MuJoCo's derivatives at x0 are not finite.

        Examples
        --------
        >>> import dynmodels
        >>> round(dynmodels.load("stepper").stable_step(u=[12, 0]), 6)
        0.002785
        """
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
        """Other coordinates for the scipy integration of a run from x0 (log x keeps populations
        positive), or None: the book's.

        Parameters
        ----------
        x0 : numpy.ndarray
            The initial state (n,), or columns (n, B) of a batch's x0.

        Returns
        -------
        tuple of callable or None
            (to, back, rhs): the map to the coordinates, its inverse, and the right-hand side in them.

        Examples
        --------
        >>> import numpy as np, dynmodels
        >>> dynmodels.load("first_order").coordinates(np.array([1.0])) is None
        True
        """
        return None

    def exact_step(self, x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
        """The state h seconds after x with u held: the closed form, where the plant has one
        (``has_closed_form``); ``reference`` then steps it.

        Parameters
        ----------
        x : numpy.ndarray
            The state (n,), or columns (n, B).
        u : numpy.ndarray
            The held input (m,), or columns (m, B).
        h : float
            The step in seconds.

        Returns
        -------
        numpy.ndarray
            The state h later, (n,) or (n, B), each column the bits of its single call.

        Examples
        --------
        >>> import numpy as np, dynmodels
        >>> p = dynmodels.load("first_order")             # x_dot = a x, a = -1
        >>> p.exact_step(np.array([1.0]), np.zeros(0), 1.0).round(6)
        array([0.367879])
        """
        raise NotImplementedError

    @property
    def has_closed_form(self) -> bool:
        """Whether the plant defines ``exact_step``, a closed-form solution.

        Returns
        -------
        bool

        Examples
        --------
        >>> import dynmodels
        >>> dynmodels.load("logistic").has_closed_form, dynmodels.load("lotka_volterra").has_closed_form
        (True, False)
        """
        return type(self).exact_step is not OdePlant.exact_step

    def simulate(self, x0=None, t_final=None, u=None, dt=None, *, t0=0.0, integrator=None, engine: str = "c"
                 ) -> Trajectory:
        """The book's ODE integrated by scipy with ``solver`` (the co-simulation), in ``coordinates`` where
        the plant gives them; a batch (x0 (B, n) or u (B, N, m)) as one stacked solve_ivp per stretch of
        equal inputs, at ``solver``'s tolerances for every run (LSODA's error norm is the max over the
        components: ``dynmodels.reference.integrate``).

        Parameters
        ----------
        x0 : array_like, optional
            The initial state (n,) or a batch (B, n); None: ``x0``.
        t_final : float, optional
            The run's length in seconds; None: the plant's ``t_final``.
        u : None, array_like or callable, optional
            The input, in the forms ``Plant.simulate`` takes.
        dt : float, optional
            The sample interval; None: ``default_dt``.
        t0 : float, default 0.0
            The start time.
        integrator : None
            Must be None: integrators are MuJoCo's.
        engine : {"c"}
            Must be "c": "mjx" runs MuJoCo plants (a DynmodelsError says so).

        Returns
        -------
        Trajectory
            As ``Plant.simulate``'s.

        Raises
        ------
        InputError
            A bad argument, an integrator given, or an x0 outside the domain (``check_state``).
        SimulationError
            A state beyond ``state_limit``, an f that is not finite, or the evaluation budget exceeded.

        Examples
        --------
        >>> import dynmodels
        >>> traj = dynmodels.load("logistic").simulate(t_final=5.0)
        >>> traj.x.shape
        (501, 1)
        """
        if integrator is not None:
            raise InputError(f"{self.name} is integrated by scipy ({self.solver['method']}); integrator "
                             f"applies to MuJoCo plants only")
        sim.check_engine(self, engine, u)
        return _reference.integrate(self, x0, t_final, u, dt, t0, source="scipy", coordinates=self.coordinates,
                                    **self.solver)

    def reference(self, x0=None, t_final=None, u=None, dt=None, *, t0=0.0, model="book") -> Trajectory:
        """The closed form where one exists (``exact_step``), else the exact zero-order hold of a linear
        plant, else scipy DOP853 at rtol = atol = 1e-12; ``model="truth"``: DOP853 on f (an independent
        check of the closed form). A batch as in ``Plant.reference``.

        Parameters
        ----------
        x0 : array_like, optional
            The initial state (n,) or a batch (B, n); None: ``x0``.
        t_final : float, optional
            The run's length in seconds; None: the plant's ``t_final``.
        u : None, array_like or callable, optional
            The input, in the forms ``Plant.simulate`` takes.
        dt : float, optional
            The sample interval; None: ``default_dt``.
        t0 : float, default 0.0
            The start time.
        model : {"book", "truth"}, default "book"
            "truth": DOP853 on f even where a closed form exists.

        Returns
        -------
        Trajectory
            On the same grid as ``simulate``'s.

        Raises
        ------
        InputError
            A bad argument, named.
        SimulationError
            A state beyond ``state_limit``, an f that is not finite, or a stiff or over-budget integration.

        Examples
        --------
        >>> import numpy as np, dynmodels
        >>> p = dynmodels.load("logistic")
        >>> bool(np.abs(p.simulate(t_final=5.0).x - p.reference(t_final=5.0).x).max() < 1e-6)
        True
        """
        rhs = self.rhs(model)
        if self.has_closed_form and model == "book":
            return _reference.stepwise(self, x0, t_final, u, dt, t0)
        if self.linear and model == "book":
            return _reference.hold(self, x0, t_final, u, dt, t0)
        return _reference.integrate(self, x0, t_final, u, dt, t0, rhs=rhs)


def level_guard(plant, t, x, u, noise: float, units: tuple[str, str], why: str) -> np.ndarray:
    """A tank plant's ``check_run`` (its states are the levels h1, h2 of tanks 1 and 2): ``x`` with
    the solver's rounding near an empty tank, a level in [-noise, 0), returned as 0; a level below that
    raises SimulationError naming it, the time, the levels and input before the step, then ``why``.
    ``units``: the levels' and the input's."""
    low = x < 0
    if not low.any():
        return x
    dry = x < -noise
    if dry.any():
        k, i = (int(v) for v in np.argwhere(dry)[0])
        level, flow = units
        raise SimulationError(
            f"{plant.name}: {plant.states[i]} = {float(x[k, i]):.6g} {level} < 0 at t = {t[k]:.6g} s: tank {i + 1} "
            f"ran dry during the step from t = {t[k - 1]:.6g} s (h1 = {x[k - 1, 0]:.6g} {level}, h2 = "
            f"{x[k - 1, 1]:.6g} {level}, {plant.inputs[0]} = {float(u[k - 1, 0]):.6g} {flow}); {why}",
            float(t[k - 1]), x[k - 1].copy())
    x = x.copy()
    x[low] = 0.0
    return x


def _rebuild(cls, preset, params):
    return cls(preset, **params)


def _renamed(model: str, source: str) -> str:
    """The model named by the deprecated keyword ``source``; both given (``model`` not its default) must agree."""
    if model != "book" and model != source:
        raise InputError(f"model={model!r} and source={source!r} name one choice twice; give model only")
    return source
