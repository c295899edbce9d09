"""Two-tank pumped storage, Zak, *Systems and Control*, Exercise 1.4 (Fig. 1.26, Table 1.3).

Equations
The exercise's equations are unnumbered in the book (the registry cites Ex. 1.4 (Table 1.3)). A pump fills
tank 1 (surface area A1, water height h1) at the rate q_i; a valve, a linear resistance R1, lets
q = (h1 - h2)/R1 into tank 2 (A2, h2), which feeds the turbine supply pump, a linear resistance R2, at
q_o = h2/R2. Conservation of mass of the incompressible water gives, with A = pi D^2 / 4,

    A1 h1_dot = q_i - (h1 - h2)/R1
    A2 h2_dot = (h1 - h2)/R1 - h2/R2

State (h1, h2) in m, input q_i in m^3/s, output q_o = h2/R2 (not a state: ``outflow`` and
``transfer_function`` give it). The transfer function the exercise asks for, by Laplace transform at zero
initial heights: the second equation gives (H1 - H2)/R1 = (A2 s + 1/R2) H2, so
H1 = (1 + R1/R2 + A2 R1 s) H2; adding the two equations gives Q_i = A1 s H1 + A2 s H2 + H2/R2; and
H2 = R2 Q_o. Hence

    Q_o(s) / Q_i(s) = 1 / (A1 A2 R1 R2 s^2 + (A1 R1 + A1 R2 + A2 R2) s + 1),

with DC gain 1 (at rest all the water pumped in flows out) and the steady state h2 = R2 q_i,
h1 = (R1 + R2) q_i (``steady_state``). The system is positive: A has nonnegative off-diagonal entries and
B >= 0, so from h >= 0 with q_i >= 0 the levels stay >= 0 exactly.

Parameters
Table 1.3, the defaults exactly:
    D1 = 2 m: diameter of tank 1; book, Table 1.3
    D2 = 3 m: diameter of tank 2; book, Table 1.3
    R1 = 10 s/m^2: resistance of the valve between the tanks; book, Table 1.3
    R2 = 20 s/m^2: resistance of the turbine supply pump; book, Table 1.3
So A1 = pi m^2, A2 = 9 pi/4 m^2 and the time constants are 215 s and 21 s.

Simulation
The model is linear: its closed form over a step with q_i held is the exact zero-order hold
exp([[A, B], [0, 0]] h) (``exact_step``, one matrix exponential per step length), which is the reference;
``simulate`` is scipy LSODA (rtol 1e-10, atol 1e-12). The default run is 600 s (about 3 slow time
constants) at 1 s steps from empty tanks, the transfer function's zero initial state.

Levels are never negative, and no run reports one. A negative x0 is refused (InputError). What LSODA
returns near an empty tank is >= 0 only up to its absolute tolerance (atol 1e-12 m: a draining run from
(1, 0.5) m reaches -1.0e-13 m after a few hours), so ``check_run`` returns a level in [-LEVEL_NOISE, 0),
LEVEL_NOISE = 1e-9 m (10^4 times that), as 0. A negative q_i is allowed: the pump run backwards, drawing
water out of tank 1. The model has no dry-tank switch, so when that would take a level below
-LEVEL_NOISE the run raises SimulationError, naming the level, the time and q_i: a tank cannot hold
negative water.

Checks
The generic trajectory check (1e-6 m) against the exact zero-order hold, under a physical pump: the inflow
swings 0.05 to 0.15 m^3/s with a 200 s period, never negative. The soak's random states and inputs
(``sample``) are levels in [0, 5] m and q_i in [0, 0.2] m^3/s: the pump fills tank 1. Its own checks:
- steady state: simulate from empty tanks under q_i = 0.1 m^3/s for 40 slow time constants (e^-40 ~ 4e-18
  of the start is left) reaches ((R1 + R2) q_i, R2 q_i) within 1e-6 m;
- transfer function: ``transfer_function()`` against python-control's ss2tf of the linearization with
  the output q_o = h2/R2, in the coefficients (relative to each polynomial's largest) and the DC gain,
  within 1e-8: linearize's central differences on a linear f leave only rounding.
"""

import numpy as np

from ..checkspec import CheckResult, CheckSpec
from ..drawspec import DrawSpec
from ..errors import InputError
from ..namespace import array_namespace, stack
from ..params import Param
from ..plant import OdePlant, level_guard

# A level in [-LEVEL_NOISE, 0) is the solver's rounding near an empty tank and is returned as 0 (m).
LEVEL_NOISE = 1e-9


class TwoTank(OdePlant):
    """Two-tank pumped storage: Zak, *Systems and Control*, Exercise 1.4.

    Its equations, parameters, simulation and checks: the docstring of ``dynmodels.plants.two_tank``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "two_tank"
    title = "two-tank pumped storage"
    section = "Exercise 1.4"
    equations = "Ex. 1.4 (Table 1.3)"
    states = ("h1", "h2")
    inputs = ("q_i",)
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "h1": ("m", "water height in tank 1; 0 empty; never negative"),
        "h2": ("m", "water height in tank 2; 0 empty; never negative"),
        "q_i": ("m^3/s", "pump flow into tank 1; 0 off; positive fills tank 1 (negative: the pump run backwards, "
                         "drawing water out)"),
    }
    parameters = (
        Param("D1", 2.0, "m", "diameter of tank 1"),
        Param("D2", 3.0, "m", "diameter of tank 2"),
        Param("R1", 10.0, "s/m^2", "resistance of the valve between the tanks"),
        Param("R2", 20.0, "s/m^2", "resistance of the turbine supply pump"),
    )
    measurements = {"q_o": ("m^3/s", "outflow to the turbine, h2/R2: the exercise's output")}
    default_x0 = (0.0, 0.0)  # empty tanks: the transfer function's zero initial state
    linear = True  # Ex. 1.4 is linear: x_dot = A x + B q_i (``matrices``)
    t_final = 600.0  # about 3 slow time constants
    default_dt = 1.0  # s; the slow mode takes 215 s

    @property
    def areas(self) -> tuple[float, float]:
        return np.pi * self.params["D1"] ** 2 / 4, np.pi * self.params["D2"] ** 2 / 4

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of x_dot = A x + B q_i, exactly (linearize gives them by differences)."""
        (A1, A2), R1, R2 = self.areas, self.params["R1"], self.params["R2"]
        A = np.array([[-1 / (A1 * R1), 1 / (A1 * R1)],
                      [1 / (A2 * R1), -(1 / R1 + 1 / R2) / A2]])
        return A, np.array([[1 / A1], [0.0]])

    def f(self, t, x, u):
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        (A1, A2), R1, R2 = self.areas, self.params["R1"], self.params["R2"]  # areas: read from D1, D2 each call
        h1, h2 = x
        (q_i,) = u
        q = (h1 - h2) / R1  # Ex. 1.4: the valve's flow
        h1_dot = (q_i - q) / A1  # Ex. 1.4: q_i - q = A1 h1_dot
        h2_dot = (q - h2 / R2) / A2  # Ex. 1.4: q - q_o = A2 h2_dot, q_o = h2/R2
        return stack(xp, [h1_dot, h2_dot])

    def check_state(self, x):
        if (x < 0).any():
            i = int(np.argmax(x < 0))
            raise InputError(f"x0 must be >= 0 (water levels in m) for the states {self.states}; "
                             f"{self.states[i]} = {float(x[i])!r}")

    def check_run(self, t, x, u):
        """Levels >= 0: rounding noise in [-LEVEL_NOISE, 0) is returned as 0; a level below that (a
        tank emptied by a negative q_i) raises SimulationError."""
        return level_guard(self, t, x, u, LEVEL_NOISE, ("m", "m^3/s"),
                           "a tank cannot hold negative water, and the model has no dry-tank switch: a negative "
                           "q_i (the pump drawing water out) must stop before tank 1 is empty")

    def exact_step(self, x, u, h):
        cache = self.__dict__.setdefault("_zoh", {})  # a run has one step length (to rounding): few expm
        if h not in cache:
            if len(cache) > 64:
                cache.clear()
            A, B = self.matrices()
            M = np.zeros((3, 3))
            M[:2, :2], M[:2, 2:] = A * h, B * h
            from scipy.linalg import expm  # here: scipy.linalg would slow `dynmodels --help` down

            E = expm(M)
            cache[h] = E[:2, :2], E[:2, 2:]
        Phi, Gamma = cache[h]
        if np.ndim(x) == 2:  # columns (2, B) of a batch: one matrix-vector product each, a single call's bits
            xs, us = (np.ascontiguousarray(np.transpose(v))[:, :, None] for v in (x, u))
            return (np.matmul(Phi, xs) + np.matmul(Gamma, us))[:, :, 0].T
        return Phi @ x + Gamma @ u

    def outflow(self, x) -> np.ndarray:
        """q_o = h2 / R2 of a state (2,) or of rows (..., 2)."""
        return np.asarray(x, dtype=float)[..., 1] / self.params["R2"]

    def measure(self, name, x):
        return self.outflow(x) if name == "q_o" else super().measure(name, x)

    def steady_state(self, q_i: float) -> np.ndarray:
        """(h1, h2) at rest under a constant inflow: q_o = q = q_i."""
        R1, R2 = self.params["R1"], self.params["R2"]
        return np.array([(R1 + R2) * q_i, R2 * q_i])

    def transfer_function(self):
        """Q_o(s) / Q_i(s) as a python-control TransferFunction (derived in the module docstring)."""
        import control

        (A1, A2), R1, R2 = self.areas, self.params["R1"], self.params["R2"]
        den = [A1 * A2 * R1 * R2, A1 * R1 + A1 * R2 + A2 * R2, 1.0]
        return control.tf([1.0], den, inputs=["q_i"], outputs=["q_o"], name=self.name)


def _slow_rate(plant) -> float:
    """|lambda| of the slow mode (1/s): 1/215 s with Table 1.3."""
    return float(np.abs(np.linalg.eigvals(plant.matrices()[0])).min())


class TwoTankDrawSpec(DrawSpec):
    """What the two tanks' animated plot draws (dynmodels.drawspec): drawing only, read from the run."""

    plant_class = TwoTank
    # Five slow time constants (5 x 215 s with Table 1.3, to 25 s): the levels end within e^-5 ~ 0.7 % of where
    # they settle, so the approach to steady state is seen whole.
    @property
    def video_seconds(self) -> float:
        return float(np.ceil(5.0 / _slow_rate(self.plant) / 25.0) * 25.0)

    video_speed = 150.0  # 1075 s in 7.2 s of video
    curve_names = {"h1": "tank 1", "h2": "tank 2"}

    def _inflow(self, traj) -> float:
        """The inflow the levels settle about: the middle of the input's swing (the check's sinusoid: its mean,
        0.1 m^3/s, which a mean over a run of 5.4 periods would miss by 2 %); a held inflow itself."""
        return float(np.min(traj.u[:, 0]) + np.max(traj.u[:, 0])) / 2 if len(traj.u) else 0.0

    def reference_lines(self, traj):
        """The steady state ((R1 + R2) q, R2 q) of that inflow q: a linear plant's periodic response to a
        sinusoid swings about the steady state of its mean, and under a constant q_i settles on it."""
        q = self._inflow(traj)
        held = len(traj.u) and float(np.ptp(traj.u[:, 0])) == 0.0
        h1, h2 = self.plant.steady_state(q)
        return [(f"steady state, q_i = {q:.3g} m^3/s{'' if held else ' (mid-swing)'}", {"h1": h1, "h2": h2})]

    def tanks(self, traj):
        """Tank 1 feeds tank 2 through the valve R1; both drawn as high, a quarter above the highest level."""
        top = 1.25 * max(float(traj.x.max()), *self.plant.steady_state(self._inflow(traj)))
        return [("h1", top, "valve R1"), ("h2", top, "q_o = h2/R2")]


class TwoTankCheck(CheckSpec):
    """How the cross-check exercises the two tank plant (dynmodels.checkspec)."""

    plant_class = TwoTank
    state_box = (5.0, 5.0)
    input_box = (0.2,)

    def sample(self, rng, n):
        x, u = super().sample(rng, n)
        return np.abs(x), np.abs(u)  # levels >= 0, and the pump fills tank 1 (q_i >= 0)

    def input(self, t):
        # A physical pump: the inflow swings 0.05..0.15 m^3/s with a 200 s period, never negative.
        return 0.1 + 0.05 * np.sin(2 * np.pi * t[:-1, None] / 200.0)

    def extra_checks(self):
        return [_steady_state_check(self.plant), _transfer_function_check(self.plant)]


def _steady_state_check(plant, q_i=0.1):
    """simulate from empty tanks under a constant inflow reaches (R1 + R2) q_i, R2 q_i after 40 slow
    time constants (e^-40 ~ 4e-18 of the start is left)."""
    slow = np.abs(np.linalg.eigvals(plant.matrices()[0])).min()
    t_final = float(np.ceil(40.0 / slow / plant.dt) * plant.dt)
    run = plant.simulate(x0=[0.0, 0.0], t_final=t_final, u=[q_i])
    target = plant.steady_state(q_i)
    err = float(np.abs(run.x[-1] - target).max())
    tol = 1e-6
    return CheckResult(plant.name, "steady state", "Ex. 1.4", err, tol, err <= tol, None,
                       f"q_i = {q_i:g} m^3/s over {t_final:g} s: h = {np.round(run.x[-1], 9).tolist()} m vs "
                       f"((R1 + R2) q_i, R2 q_i) = {target.tolist()} m; q_o / q_i = "
                       f"{plant.outflow(run.x[-1]) / q_i:.9f}")


def _transfer_function_check(plant):
    """transfer_function() against python-control's ss2tf of the linearization with output q_o = h2/R2."""
    import control

    A, B = plant.linearize([0.0, 0.0], [0.0])
    C = np.array([[0.0, 1.0 / plant.params["R2"]]])
    from_ss = control.ss2tf(control.ss(A, B, C, 0.0))
    tf = plant.transfer_function()

    def monic(sys):  # (numerator padded to the denominator's length, denominator) with den[0] = 1
        num, den = np.ravel(sys.num[0][0]), np.ravel(sys.den[0][0])
        return np.concatenate([np.zeros(len(den) - len(num)), num]) / den[0], den / den[0]

    (num, den), (num_ss, den_ss) = monic(tf), monic(from_ss)
    if num.shape == num_ss.shape and den.shape == den_ss.shape:  # relative to each polynomial's largest
        coeff = float(max(np.abs(num - num_ss).max() / np.abs(num).max(),
                          np.abs(den - den_ss).max() / np.abs(den).max()))
    else:
        coeff = float("inf")
    dc = float(np.real(control.dcgain(tf)))
    err = max(coeff, abs(dc - 1.0))
    tol = 1e-8  # linearize's central differences on a linear f: rounding only
    a2, a1, _ = np.ravel(tf.den[0][0])
    return CheckResult(plant.name, "transfer function", "Ex. 1.4", err, tol, err <= tol, None,
                       f"Q_o/Q_i = 1 / ({a2:.6g} s^2 + {a1:.6g} s + 1): coefficients vs ss2tf {coeff:.2e}, "
                       f"DC gain {dc:.12g}; poles {np.round(tf.poles().real, 6).tolist()} 1/s")
