"""Cascaded tanks with overflow, Schoukens et al., *Cascaded tanks benchmark* (2016), system description.

Equations
A plant from outside the book: the rig of the cascaded-tanks benchmark (M. Schoukens, P. Mattsson,
T. Wigren and J.-P. Noël, "Cascaded tanks benchmark combining soft and hard nonlinearities", Workshop on
Nonlinear System Identification Benchmarks, 2016; data DOI 10.4121/12960104, shipped as
``dynmodels.datasets.cascaded_tanks()``). A pump driven by the voltage u fills an upper tank; it drains
through a small opening into a lower tank, which drains through another one into the reservoir. Only the
lower tank's level is measured, by a capacitive sensor, in volts. The benchmark's system description
models the rig by Bernoulli's principle (Torricelli's outflow through an orifice) and conservation of mass:

    x1_dot = -k1 sqrt(x1) + k4 u, x2_dot = k2 sqrt(x1) - k3 sqrt(x2), y = x2 (+ overflow)

with process and measurement noise beside (left out here: this is the noise-free truth model), and says
what that model leaves out: the upper tank overflows when it is full, part of the water falling into the
lower tank and the rest into the reservoir, and the sensor saturates (at 10 V in the records). This plant is
that model with the overflow and the sensor added, in physical parameters:

    h1_dot = k_p u - c1 sqrt(h1) - q_s
    h2_dot = r (c1 sqrt(h1) + s q_s) - c2 sqrt(h2)
    q_s = c_w (h1 - h1_max)^(3/2) for h1 > h1_max, else 0
    y = min(max(h2 + y_off, 0), y_max)

so k1 = c1, k2 = r c1, k3 = c2, k4 = k_p. h1 and h2 are the heads above each tank's orifice, in the lower
sensor's volts (the benchmark publishes no calibration to metres, so a volt is the unit of level):
Torricelli's law q = c sqrt(h) needs the head above the orifice, and the sensor's zero need not be there, so
the sensor reads y = h2 + y_off (``measure("y", x)``), saturating at 0 and y_max. r is the ratio of the
tanks' cross-sections, A1/A2: the lower level rises r V for each volt the upper one loses. h1 is never
measured, so its scale cannot be told from y: scaling h1 by a, k_p and h1_max by a, c1 by sqrt(a), c_w by
1/sqrt(a) and r by 1/a leaves y unchanged. r = 1 (equal tanks) fixes it; an identification must hold r.

The overflow: water above the upper tank's rim h1_max spills over it as over a sharp-crested weir, q_s = c_w
H^(3/2) with H = h1 - h1_max the head above the crest (Poleni's weir law); a share s of it falls into the
lower tank, the rest is lost. A large c_w keeps the level at the rim: under the records' largest pump
voltage (6.47 V, a spill of 0.233 V/s at rest) it stands 0.0085 V above h1_max. The rate is continuous there
(C^1), which a hard stop at h1_max (h1_dot = 0 while the pump outruns the orifice) is not: LSODA's implicit
corrector cannot cross such a jump from below (its equation has no solution there), and a run of the
estimation record stalled at the rim (2000 evaluations without progress,
dynmodels.reference.STALL_EVALUATIONS).

Steady state under a constant pump voltage u below the overflow (``steady_state``): k_p u = c1 sqrt(h1)
and r c1 sqrt(h1) = c2 sqrt(h2), so h1 = (k_p u / c1)^2 and h2 = (r k_p u / c2)^2; the overflow starts at
u = c1 sqrt(h1_max) / k_p. Above it h1 solves k_p u = c1 sqrt(h1) + c_w (h1 - h1_max)^(3/2) (one root,
the right-hand side increasing in h1) and h2 = (r (c1 sqrt(h1) + s q_s) / c2)^2. Water, counted in volts of
the upper tank (A1 V), is conserved: d/dt (h1 + h2 / r) = k_p u - c2 sqrt(h2) / r - (1 - s) q_s
(``flows``).

Parameters
Fitted to the benchmark's estimation record (the rig publishes no dimensions): the simulation error of y
against the record's yEst, minimised over k_p, c1, c2, h1_max, s, y_off and the initial state by
scipy.optimize.least_squares (12 random starts: one minimum, RMSE 0.297 V; a shallow valley along k_p and
h1_max), rounded to three digits. r, c_w and y_max are not fitted. The sensor's offset y_off is what brings
the model near the benchmark's nonlinear black boxes: with y = h2 (the benchmark's y = x2) the best fit of
the same kind leaves 0.475 V on the estimation record and 0.518 V on the validation record, with y_off 0.298
V and 0.355 V (the validation record's initial state fitted on its first 50 samples;
tests/plants/test_cascaded_tanks.py measures the latter pair).
    k_p = 0.0743 1/s: pump inflow per volt, in upper-tank volts a second; fitted to the estimation record
    c1 = 0.0491 V^0.5/s: upper orifice, outflow c1 sqrt(h1); fitted to the estimation record
    c2 = 0.0752 V^0.5/s: lower orifice, outflow c2 sqrt(h2); fitted to the estimation record
    r = 1: cross-section ratio A1/A2; chosen: equal tanks (y alone cannot tell r from h1's scale)
    h1_max = 25.4 V: the upper tank's rim, as a head above its orifice; fitted to the estimation record
    s = 0.648: share of the overflow that falls into the lower tank; fitted to the estimation record
    c_w = 300 1/(V^0.5 s): the rim's weir coefficient; chosen: a sharp rim, 0.0085 V of head at 6.47 V
    y_off = -2.07 V: the sensor's reading at the lower orifice's level; fitted to the estimation record
    y_max = 10 V: the sensor's top of range; the records, which saturate at exactly 10 V

Simulation
scipy LSODA (rtol 1e-10, atol 1e-12) at dt = Ts = 4 s over the records' length, 4092 s (1023 steps); the
reference is DOP853 at rtol = atol = 1e-12 (no closed form under a changing input). The default run is the
estimation record: x0 = (16.0, 7.36) V, the initial state fitted with the defaults, under the record's
pump voltage (``dynmodels.datasets``). The square roots read a level below 0 as 0 (f is finite
everywhere), and an emptying tank reaches 0 with zero slope. A negative x0 is refused (InputError); what
LSODA returns in [-LEVEL_NOISE, 0) (1e-9 V) is returned as 0; a level below that, which only a negative
pump voltage draining an empty tank can make, raises SimulationError. A level above h1_max is allowed:
the weir drains it.

Checks
The generic trajectory check (1e-6 V) against DOP853 runs the estimation record's pump voltage from its
sample 100 (t = 400 s) on, and around again, held over each 4 s step, from the default run's state there,
(12.27, 6.02) V: both nonlinearities come early (the upper tank spills from 172, 512, 2952 and 3136 s into
the run, and the sensor saturates on 38 samples), so that a short record of it (the identification round
trip's 400 s) sees the rim. Measured: 1.0e-7 V. The soak's random states and inputs (``sample``) are levels
in [0, h1_max] x [0, 10] V and u in [0, 6.5] V, the records' range. Its own checks:
- steady state: from empty tanks under u = 2 V for 40 slow time constants reaches
  ((k_p u / c1)^2, (r k_p u / c2)^2) within 1e-6 V;
- overflow: under u = 6 V the upper level settles on the rim (the root above, less than 0.01 V above
  h1_max) and the lower tank receives the share s of the spill, within 1e-6 V and 1e-6; the sensor
  then reads y_max.
"""

import math

import numpy as np

from ..checkspec import CheckResult, CheckSpec
from ..datasets import cascaded_tanks
from ..drawspec import DrawSpec
from ..errors import InputError, ParameterError
from ..namespace import array_namespace, stack
from ..params import Param
from ..plant import OdePlant, level_guard

# A level in [-LEVEL_NOISE, 0) is the solver's rounding near an empty tank and is returned as 0 (V).
LEVEL_NOISE = 1e-9
# linearize's central differences step 1e-6 V; sqrt needs a level 100 times that to be differenced well.
LINEARIZABLE_LEVEL = 1e-4
# The check run: the estimation record from sample 100 (t = 400 s) on, from the default run's state there
# (rounded), so that the rim spills early in it (at 572 s of the record, 172 s into the check run).
CHECK_START = 100
CHECK_X0 = (12.27, 6.02)
FITTED = "fitted to the estimation record (dynmodels.datasets.cascaded_tanks: least squares on yEst)"


class CascadedTanks(OdePlant):
    """Cascaded tanks with overflow: Schoukens et al., *Cascaded tanks benchmark* (2016), system description
    (not Zak's book).

    Its equations, parameters, simulation and checks: the docstring of ``dynmodels.plants.cascaded_tanks``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    citation = "Schoukens et al., *Cascaded tanks benchmark* (2016)"
    name = "cascaded_tanks"
    title = "cascaded tanks with overflow"
    section = "system description"
    equations = "x1_dot = -k1 sqrt(x1) + k4 u, x2_dot = k2 sqrt(x1) - k3 sqrt(x2)"
    states = ("h1", "h2")
    inputs = ("u",)
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "h1": ("V", "upper tank's head above its orifice, in level-sensor volts; 0 empty; never negative "
                    "(at h1_max it spills)"),
        "h2": ("V", "lower tank's head above its orifice, in level-sensor volts (the sensor reads h2 + y_off); "
                    "0 empty; never negative"),
        "u": ("V", "pump voltage; 0 off; positive fills the upper tank (the records: 0.4 to 6.5 V)"),
    }
    parameters = (
        Param("k_p", 0.0743, "1/s", "pump inflow per volt, in upper-tank volts a second", source=FITTED),
        Param("c1", 0.0491, "V^0.5/s", "upper orifice: outflow c1 sqrt(h1)", source=FITTED),
        Param("c2", 0.0752, "V^0.5/s", "lower orifice: outflow c2 sqrt(h2)", source=FITTED),
        Param("r", 1.0, "1", "cross-section ratio A1/A2: lower-tank volts per upper-tank volt of water",
              source="chosen: equal tanks; y alone cannot tell r from the scale of h1, so it fixes that scale"),
        Param("h1_max", 25.4, "V", "the upper tank's rim, as a head above its orifice", source=FITTED),
        Param("s", 0.648, "1", "share of the overflow that falls into the lower tank (0 to 1)",
              range="nonnegative", source=FITTED),
        Param("c_w", 300.0, "1/(V^0.5 s)", "the rim's weir coefficient: spill c_w (h1 - h1_max)^1.5",
              source="chosen: a sharp rim, 0.0085 V of head above it at the records' largest pump voltage"),
        Param("y_off", -2.07, "V", "the level sensor's reading at the lower orifice's level", range="real",
              source=FITTED),
        Param("y_max", 10.0, "V", "the level sensor's top of range",
              source="the records, which saturate at exactly 10 V"),
    )
    measurements = {"y": ("V", "the lower tank's level as its sensor reads it: h2 + y_off within [0, y_max]")}
    default_x0 = (16.0, 7.36)  # V: the estimation record's initial state, fitted with the defaults
    t_final = 4092.0  # s: a record, 1024 samples
    default_dt = 4.0  # s: the records' sampling time Ts

    def __init__(self, preset=None, **params):
        super().__init__(preset, **params)
        if self.params["s"] > 1:  # params.RANGES has no interval: the share's upper end is checked here
            raise ParameterError(f"{self.name}: parameter 's' (share of the overflow that falls into the lower "
                                 f"tank) must be a finite number in [0, 1] [1], got {self.params['s']!r}")

    def flows(self, x, u) -> dict[str, np.ndarray]:
        """The flows at state(s) x under the pump voltage u, each in its tank's volts a second.

        Parameters
        ----------
        x : array_like
            (h1, h2), shape (2,), or columns (2, B).
        u : array_like
            (u,), shape (1,), or columns (1, B).

        Returns
        -------
        dict
            ``pump`` k_p u and ``between`` c1 sqrt(h1) (upper-tank V/s), ``spill`` q_s over the rim
            (upper-tank V/s; a share s reaches the lower tank), ``out`` c2 sqrt(h2) (lower-tank V/s).

        Examples
        --------
        >>> import dynmodels
        >>> p = dynmodels.load("cascaded_tanks")
        >>> {k: round(float(v), 6) for k, v in p.flows([4.0, 9.0], [2.0]).items()}
        {'pump': 0.1486, 'between': 0.0982, 'spill': 0.0, 'out': 0.2256}
        """
        p = self.params
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        h1, h2 = xp.asarray(x, dtype=xp.float64)
        (v,) = xp.asarray(u, dtype=xp.float64)
        head = xp.maximum(h1 - p["h1_max"], 0.0)
        return {"pump": p["k_p"] * v,
                "between": p["c1"] * _root(xp, h1),  # an empty tank: no outflow
                "spill": p["c_w"] * head * _root(xp, head),
                "out": p["c2"] * _root(xp, h2)}

    def f(self, t, x, u):
        p = self.params
        xp = array_namespace(x, u)
        if xp is np and np.ndim(x) == 1:  # one state: Python floats, the columns' operations in their order (the
            # same bits); JAX (dynmodels.autodiff) takes the columns' path with a state (2,) as well
            h1, h2, v = float(x[0]), float(x[1]), float(u[0])
            head = max(h1 - p["h1_max"], 0.0)
            between, spill = p["c1"] * math.sqrt(max(h1, 0.0)), p["c_w"] * head * math.sqrt(head)
            # system description: x1_dot = -k1 sqrt(x1) + k4 u (k4 = k_p, k1 = c1), less the spill over the rim
            return np.array([p["k_p"] * v - between - spill,
                             p["r"] * (between + p["s"] * spill) - p["c2"] * math.sqrt(max(h2, 0.0))])
        q = self.flows(x, u)
        # system description: x1_dot = -k1 sqrt(x1) + k4 u (k4 = k_p, k1 = c1), less the spill over the rim
        h1_dot = q["pump"] - q["between"] - q["spill"]
        # system description: x2_dot = k2 sqrt(x1) - k3 sqrt(x2) (k2 = r c1, k3 = c2), plus the spill's share
        h2_dot = p["r"] * (q["between"] + p["s"] * q["spill"]) - q["out"]
        return stack(xp, [h1_dot, h2_dot])

    def measure(self, name, x):
        """``y``: the lower level as its sensor reads it, h2 + y_off saturated to [0, y_max] (V), of
        states (..., 2); any other name: ``Plant.measure``.

        Examples
        --------
        >>> import dynmodels
        >>> p = dynmodels.load("cascaded_tanks")
        >>> p.measure("y", [[16.0, 7.36], [25.4, 30.0]]).round(6).tolist()
        [5.29, 10.0]
        """
        if name == "y":
            h2 = np.asarray(x, dtype=float)[..., 1]
            return np.clip(h2 + self.params["y_off"], 0.0, self.params["y_max"])
        return super().measure(name, x)

    def stored(self, x) -> np.ndarray:
        """The water in both tanks, h1 + h2 / r, in upper-tank volts (A1 V), of states (..., 2)."""
        x = np.asarray(x, dtype=float)
        return x[..., 0] + x[..., 1] / self.params["r"]

    def steady_state(self, u: float) -> np.ndarray:
        """(h1, h2) at rest under a constant pump voltage u >= 0 (V): the closed form below the overflow,
        the weir's root above it (module docstring).

        Raises
        ------
        InputError
            u is not a finite number >= 0 (a pump run backwards empties the upper tank: no rest).

        Examples
        --------
        >>> import dynmodels
        >>> p = dynmodels.load("cascaded_tanks")
        >>> p.steady_state(2.0).round(4).tolist()
        [9.1596, 3.9048]
        """
        try:
            u = float(u)
        except (TypeError, ValueError):
            raise InputError(f"u must be a pump voltage, a finite number >= 0 (V), got {u!r}") from None
        if not (np.isfinite(u) and u >= 0):
            raise InputError(f"u must be a finite number >= 0 (V): a negative pump voltage has no rest, got {u!r}")
        p = self.params
        q_in = p["k_p"] * u
        h1 = (q_in / p["c1"]) ** 2
        if h1 > p["h1_max"]:  # the rim spills: k_p u = c1 sqrt(h1) + c_w (h1 - h1_max)^1.5, one root
            from scipy.optimize import brentq  # here: scipy.optimize would slow `import dynmodels` down

            def excess(level):
                head = level - p["h1_max"]
                return p["c1"] * np.sqrt(level) + p["c_w"] * head * np.sqrt(head) - q_in

            h1 = brentq(excess, p["h1_max"], h1, xtol=1e-14, rtol=4 * np.finfo(float).eps)
        q = self.flows([h1, 0.0], [u])
        return np.array([h1, (p["r"] * (q["between"] + p["s"] * q["spill"]) / p["c2"]) ** 2])

    def check_state(self, x):
        if (x < 0).any():
            i = int(np.argmax(x < 0))
            raise InputError(f"x0 must be >= 0 (heads above the orifices, in V) for the states {self.states}; "
                             f"{self.states[i]} = {float(x[i])!r}")

    def check_linearizable(self, x, u):
        low = x < LINEARIZABLE_LEVEL
        if low.any():
            i = int(np.argmax(low))
            raise InputError(f"{self.name} has no derivative at an empty tank: the outflow c sqrt(h) is vertical "
                             f"at h = 0; linearize at {self.states[i]} >= {LINEARIZABLE_LEVEL:g} V, got "
                             f"{float(x[i])!r}")

    def check_run(self, t, x, u):
        """Levels >= 0: rounding noise in [-LEVEL_NOISE, 0) is returned as 0; a level below that (a tank
        emptied by a negative pump voltage) raises SimulationError."""
        return level_guard(self, t, x, u, LEVEL_NOISE, ("V", "V"),
                           "a tank cannot hold negative water: a negative pump voltage must stop before the upper "
                           "tank is empty")


def _root(xp, h):
    """sqrt(max(h, 0)) of a head h (the orifices' and the weir's law): 0 at and below 0, where its derivative
    is taken as 0 (xp.sqrt's at 0 is infinite, and inf * 0 would make a JAX derivative NaN below the rim); the
    bits of sqrt(max(h, 0)) everywhere."""
    dry = h <= 0
    return xp.where(dry, 0.0, xp.sqrt(xp.where(dry, 1.0, h)))


class CascadedTanksCheck(CheckSpec):
    """How the cross-check exercises the cascaded tanks plant (dynmodels.checkspec)."""

    plant_class = CascadedTanks
    state_box = (25.4, 10.0)
    input_box = (6.5,)

    def sample(self, rng, n):
        x, u = super().sample(rng, n)
        # levels in [0, h1_max] x [0, 10] V, and the pump on (u >= 0): the domain
        x = np.abs(x) * np.array([self.plant.params["h1_max"] / self.state_box[0], 1.0])
        return x, np.abs(u)

    def x0(self):
        return np.array(CHECK_X0)

    def input(self, t):
        # The estimation record's pump voltage from its sample CHECK_START on, held over each 4 s sample from
        # t[0] (and around again past its end): the upper tank spills 172 s into it.
        est = cascaded_tanks()[0]
        k = (np.floor((t[:-1] - t[0]) / est.Ts + 1e-9).astype(int) + CHECK_START) % len(est.u)
        return est.u[k].copy()

    def extra_checks(self):
        return [_steady_state_check(self.plant), _overflow_check(self.plant)]


def _slow_time(plant, h):
    """The slower of the two tanks' time constants 2 sqrt(h_i) / c_i at the levels h (s)."""
    return max(2 * np.sqrt(h[0]) / plant.params["c1"], 2 * np.sqrt(h[1]) / plant.params["c2"])


class CascadedTanksDrawSpec(DrawSpec):
    """What the cascaded tanks' animated plot draws (dynmodels.drawspec): drawing only, read from the run."""

    plant_class = CascadedTanks
    # Eight slow time constants 2 sqrt(h) / c of the check run's start (8 x 143 s with the defaults, to the
    # records' 4 s samples): the first two spills over the rim (172 and 512 s into it) and the levels' swing
    # with the pump.
    @property
    def video_seconds(self) -> float:
        return float(np.ceil(8 * _slow_time(self.plant, CHECK_X0) / 4.0) * 4.0)

    video_speed = 150.0  # 1144 s in 7.6 s of video
    curve_names = {"h1": "upper", "h2": "lower"}

    def reference_lines(self, traj):
        """The upper tank's rim h1_max (above it the weir spills) and the lower level at which the sensor
        saturates (h2 + y_off = y_max)."""
        p = self.plant.params
        return [("rim h1_max: the upper tank spills", {"h1": p["h1_max"]}),
                ("sensor's top: y = y_max", {"h2": p["y_max"] - p["y_off"]})]

    def tanks(self, traj):
        """The upper tank drains into the lower one; both drawn to the rim h1_max (equal tanks, r = 1)."""
        top = self.plant.params["h1_max"]
        return [("h1", top, "c1 sqrt(h1)"), ("h2", top, "c2 sqrt(h2)")]


def _settle(plant, x0, u):
    """simulate under the constant u for 40 slow time constants of its rest (e^-40 ~ 4e-18 left)."""
    target = plant.steady_state(u)
    t_final = float(np.ceil(40.0 * _slow_time(plant, target) / plant.dt) * plant.dt)
    return plant.simulate(x0=x0, t_final=t_final, u=[u]), target, t_final


def _steady_state_check(plant, u=2.0):
    """From empty tanks under u = 2 V: ((k_p u / c1)^2, (r k_p u / c2)^2) within 1e-6 V."""
    p = plant.params
    run, target, t_final = _settle(plant, [0.0, 0.0], u)
    closed = np.array([(p["k_p"] * u / p["c1"]) ** 2, (p["r"] * p["k_p"] * u / p["c2"]) ** 2])
    err = float(max(np.abs(run.x[-1] - closed).max(), np.abs(target - closed).max()))
    tol = 1e-6
    return CheckResult(plant.name, "steady state", plant.section, err, tol, err <= tol, None,
                       f"u = {u:g} V over {t_final:g} s from empty tanks: h = {np.round(run.x[-1], 9).tolist()} V "
                       f"vs ((k_p u / c1)^2, (r k_p u / c2)^2) = {np.round(closed, 9).tolist()} V")


def _overflow_check(plant, u=6.0):
    """Under u = 6 V: h1 on the rim (the weir's root, < 0.01 V above h1_max), the lower tank fed the share
    s of the spill, and the sensor at y_max."""
    p = plant.params
    run, target, t_final = _settle(plant, plant.x0, u)
    h1, h2 = run.x[-1]
    q = plant.flows(run.x[-1], [u])
    share = float((q["out"] / p["r"] - q["between"]) / q["spill"])  # at rest: r (between + s spill) = out
    head = float(target[0] - p["h1_max"])
    y = float(plant.measure("y", run.x[-1]))
    err = float(max(np.abs(run.x[-1] - target).max(), abs(share - p["s"])))
    tol = 1e-6
    passed = err <= tol and 0 < head < 0.01 and y == p["y_max"]
    return CheckResult(plant.name, "overflow", plant.section, err, tol, passed, None,
                       f"u = {u:g} V over {t_final:g} s: h1 = {h1:.9f} V ({head:.2e} V above the rim h1_max = "
                       f"{p['h1_max']:g} V), spill {float(q['spill']):.6g} V/s, share reaching the lower tank "
                       f"{share:.9f} (s = {p['s']:g}), h2 = {h2:.6f} V, y = {y:g} V")
