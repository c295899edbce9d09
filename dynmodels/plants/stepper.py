"""Permanent-magnet stepper motor, Zak, *Systems and Control*, Section 1.7.3 (Figs. 1.18-1.23), eq. (1.61).

Equations
A two-phase (N_p = 2) PM stepper with R_t rotor teeth: tooth pitch T_p = 2 pi / R_t, step length
S_l = pi / (R_t N_p), 18 degrees for R_t = 5 (``step_angle``). The phases' flux linkages are
n phi_m cos(R_t theta) and n phi_m sin(R_t theta), so the torque (and back-emf) constant is K_b = n R_t phi_m.
With x = (theta, omega, i_a, i_b), the phase voltages (v_a, v_b) and the book's shorthand K1 = B/I,
K2 = K_b/I, K3 = R_t, K4 = K_b/L, K5 = R/L, u1 = v_a/L, u2 = v_b/L, eq. (1.61) is

    x1_dot = x2
    x2_dot = -K1 x2 - K2 x3 sin(K3 x1) + K2 x4 cos(K3 x1)
    x3_dot = K4 x2 sin(K3 x1) - K5 x3 + u1
    x4_dot = -K4 x2 cos(K3 x1) - K5 x4 + u2

that is x2_dot = (-B x2 - K_b x3 sin(R_t x1) + K_b x4 cos(R_t x1)) / I,
x3_dot = (K_b x2 sin(R_t x1) - R x3 + v_a) / L and x4_dot = (-K_b x2 cos(R_t x1) - R x4 + v_b) / L.
Phase a alone holds the rotor at R_t theta = 0, phase b alone at R_t theta = pi/2: one step apart.
``energy``, kinetic plus magnetic, 1/2 I omega^2 + 1/2 L (i_a^2 + i_b^2), is conserved with v = 0 when
R = B = 0, because the back emf's electrical power e i is the torque's mechanical power.

Drives: ``step_voltages`` turns a sequence of step commands into phase voltages for wave (one phase on),
full (two) or half stepping, along sequences in which every entry advances the field angle by pi/2
(wave, full) or pi/4 (half): currents (cos phi, sin phi) hold the rotor at R_t theta = phi.
``run_steps`` simulates a sequence from rest (``full_step_rest``: R_t theta = pi/4, both currents V / R),
and ``lost_steps`` counts the steps that a pulse rate loses.

Parameters
The book gives only R_t = 5. The electrical and mechanical numbers are chosen as typical of a small
18-degree (20 steps/rev) can-stack PM stepper for 5 V drive (no datasheet could be consulted here):
    R = 10 ohm: winding resistance per phase; chosen (typical)
    L = 0.01 H: winding inductance per phase; chosen (typical): 10 mH, an electrical time constant of 1 ms
    K_b = 0.02 N m/A: back-emf (torque) constant; chosen (typical): 10 mN m of holding torque per phase
        at the rated 0.5 A
    I = 1e-6 kg m^2: rotor inertia; chosen (typical)
    B = 1e-5 N m s/rad: viscous friction; chosen (typical)
    R_t = 5: number of rotor teeth; book, Section 1.7.3
The preset ``lossless`` sets R = B = 0.

MuJoCo
mjcf/stepper.xml: the rotor is the body ``rotor`` on the hinge ``theta`` (axis z), with the inertia I
(``edit_spec`` sets it about every axis: only the hinge's matters) and the damping B. Each phase is an
actuator of the C plugin dynmodels.stepper_phase on that hinge, ``v_a`` and ``v_b``, with one activation
each: the activation is the phase current, the control the phase voltage. At every RK4 stage the plugin
computes the phase's torque, -K_b i_a sin(R_t theta) or K_b i_b cos(R_t theta), and the current's rate
from L di/dt = v - R i + e with the back emf e = K_b omega sin(R_t theta) (phase a) or
-K_b omega cos(R_t theta) (phase b). ``edit_spec`` writes R, L, K_b and R_t into both configs. State map:
qpos = theta, qvel = omega, act = (i_a, i_b). For renders, ``StepperDrawSpec`` colours the stator poles by
their phase currents (red +, blue -; full colour at 12 V / R); the rotor's rim shows its magnet's R_t pole
pairs (massless visual geoms, south blue and north red: phase a alone holds a south pole under the red a1,
unlike colours facing), and videos play in slow motion x1/10 (its ``video_speed``).

Since |e| <= K_b |omega|, a phase current never exceeds the larger of |i(0)| and the largest
(|v| + K_b |omega|) / R so far; ``check_run`` raises SimulationError for a run beyond that bound by 1 %
(far above RK4's error at a stable step: numerical garbage from too coarse a step). There is no bound
without resistance (``lossless``).

Checks
The generic checks at the default tolerances; energy in the preset ``lossless``. The check runs start
spinning at 20 rad/s with currents flowing, x0 = (0.1, 20, 0.3, -0.2), so that energy trades between the
rotor and the windings. The trajectory check drives sine-cosine (microstepping) voltages of 5 V whose
field turns at 20 electrical Hz with a 2 Hz wobble: the rotor follows a rotating, speeding and slowing
field through the whole nonlinear range. The order checks hold a full-step excitation (5 V on both
phases: the rotor swings from 0.1 rad to pi/20) for 0.2 s at 0.2 ms (RK4) and 0.05 ms (Euler). The
derivative check's box: |theta| <= pi, |omega| <= 100 rad/s, |i_a|, |i_b| <= 1 A, |v_a|, |v_b| <= 12 V.
Its own checks:
- step length: each full-step pulse from rest advances the rotor by S_l, and the reverse sequence turns it
  back (four steps each way at two pulses a second, which leaves each step time to settle: the ringing
  decays as ~e^-25t); tolerance 1e-4 rad, above the residual ringing after 0.5 s (about 1e-5 of a step);
- pull-in rate (a measurement, no tolerance): the lowest pulse rate, to 10 steps/s, at which 40 full steps
  from rest at 5 V lose some; it passes when the steps are kept at 50 steps/s and lost below 5000.
"""

import mujoco
import numpy as np

from ..checkspec import CheckResult, CheckSpec
from ..drawspec import DrawSpec
from ..errors import InputError, SimulationError
from ..namespace import array_namespace, stack
from ..params import Param
from ..plant import MujocoPlant

_TYPICAL = "chosen: typical of a small 18-degree can-stack PM stepper (see the module docstring)"

# Phase excitations (sign of v_a, sign of v_b) of each drive mode, in the forward order. The field angle
# of (cos phi, sin phi) currents holds the rotor at R_t theta = phi: every entry advances phi by pi/2
# (wave, full) or pi/4 (half).
SEQUENCES = {
    "wave": ((1, 0), (0, 1), (-1, 0), (0, -1)),
    "full": ((1, 1), (-1, 1), (-1, -1), (1, -1)),
    "half": ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)),
}


class Stepper(MujocoPlant):
    """Permanent-magnet stepper motor: Zak, *Systems and Control*, Section 1.7.3.

    Its equations, parameters, MuJoCo model and checks: the docstring of ``dynmodels.plants.stepper``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "stepper"
    title = "permanent-magnet stepper motor"
    section = "Section 1.7.3"
    equations = "(1.61)"
    states = ("theta", "omega", "i_a", "i_b")
    inputs = ("v_a", "v_b")
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "theta": ("rad", "rotor angle; 0 where phase a alone holds the rotor (R_t theta = 0); positive "
                         "counter-clockwise about +z (the shaft) seen from +z, as in the top camera's view"),
        "omega": ("rad/s", "0 at rest; positive: theta increasing"),
        "i_a": ("A", "phase a current; 0 none; positive: the direction a positive v_a drives, which holds the "
                     "rotor at R_t theta = 0"),
        "i_b": ("A", "phase b current; 0 none; positive: the direction a positive v_b drives, which holds the "
                     "rotor at R_t theta = pi/2, one step ahead"),
        "v_a": ("V", "phase a voltage; 0 off; positive drives i_a positive"),
        "v_b": ("V", "phase b voltage; 0 off; positive drives i_b positive, stepping a rotor held by phase a "
                     "toward positive theta"),
    }
    parameters = (
        Param("R", 10.0, "ohm", "winding resistance per phase", range="nonnegative", source=_TYPICAL),
        Param("L", 0.01, "H", "winding inductance per phase", source=_TYPICAL),
        Param("K_b", 0.02, "N m/A", "back-emf (torque) constant", source=_TYPICAL),
        Param("I", 1e-6, "kg m^2", "rotor inertia", source=_TYPICAL),
        Param("B", 1e-5, "N m s/rad", "viscous friction", range="nonnegative", source=_TYPICAL),
        Param("R_t", 5.0, "1", "number of rotor teeth", range="count"),
    )
    presets = {"lossless": {"R": 0.0, "B": 0.0}}
    uses_plugins = True
    t_final = 0.5
    default_x0 = (0.0, 0.0, 0.0, 0.0)

    @property
    def step_angle(self) -> float:
        """S_l = pi / (R_t N_p), with N_p = 2 phases."""
        return np.pi / (2 * self.params["R_t"])

    def edit_spec(self, spec):
        p = self.params
        rotor = spec.body("rotor")
        rotor.inertia = [p["I"]] * 3  # about the hinge axis; the others only need to be valid
        spec.joint("theta").damping[0] = p["B"]
        for phase in ("v_a", "v_b"):
            plugin = spec.actuator(phase).plugin
            plugin.config = {**plugin.config, **{k: repr(p[k]) for k in ("R", "L", "K_b", "R_t")}}

    def to_mujoco(self, x):
        x = np.array(x, float)
        return x[..., :1], x[..., 1:2], x[..., 2:4]

    def from_mujoco(self, qpos, qvel, act):
        qpos, qvel, act = np.asarray(qpos), np.asarray(qvel), np.asarray(act)
        return np.stack([qpos[..., 0], qvel[..., 0], act[..., 0], act[..., 1]], axis=-1)

    def f(self, t, x, u):
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        p = self.params
        R, L, K_b, I, B, R_t = (p[k] for k in ("R", "L", "K_b", "I", "B", "R_t"))
        x1, x2, x3, x4 = x  # theta, omega, i_a, i_b
        v_a, v_b = u
        s, c = xp.sin(R_t * x1), xp.cos(R_t * x1)
        # (1.61) with its K1 = B/I, K2 = K_b/I, K3 = R_t, K4 = K_b/L, K5 = R/L, u1 = v_a/L, u2 = v_b/L
        x1_dot = x2  # (1.61), first row
        x2_dot = (-B * x2 - K_b * x3 * s + K_b * x4 * c) / I  # (1.61), second row
        x3_dot = (K_b * x2 * s - R * x3 + v_a) / L  # (1.61), third row
        x4_dot = (-K_b * x2 * c - R * x4 + v_b) / L  # (1.61), fourth row
        return stack(xp, [x1_dot, x2_dot, x3_dot, x4_dot])

    def energy(self, x):
        """Kinetic plus magnetic energy, 1/2 I omega^2 + 1/2 L (i_a^2 + i_b^2): conserved with v = 0 in the
        ``lossless`` preset, because the back emf's electrical power e i is the torque's mechanical power."""
        p = self.params
        return 0.5 * p["I"] * x[1] ** 2 + 0.5 * p["L"] * (x[2] ** 2 + x[3] ** 2)

    def check_run(self, t, x, u):
        """A phase current obeys L di/dt = v - R i + e with |e| <= K_b |omega|, so |i| never exceeds the
        larger of |i(0)| and the largest (|v| + K_b |omega|) / R so far; a run beyond it (by 1 %, far above
        RK4's error at a stable step) is numerical garbage: SimulationError. No bound without resistance
        (``lossless``)."""
        R, Kb = self.params["R"], self.params["K_b"]
        if R == 0 or len(u) == 0:
            return x
        speed = np.maximum(np.abs(x[:-1, 1:2]), np.abs(x[1:, 1:2]))  # the back emf within each step
        drive = (np.abs(u) + Kb * speed) / R  # (N, 2): what each step can drive
        bound = np.maximum(np.abs(x[0, 2:4]), np.maximum.accumulate(drive, axis=0))
        slack = 1e-6 * (np.abs(x[0, 2:4]).max() + np.abs(u).max() / R) + 1e-12  # for omega's peak in a step
        excess = np.abs(x[1:, 2:4]) > 1.01 * bound + slack
        if not excess.any():
            return x
        k, j = (int(v) for v in np.argwhere(excess)[0])
        raise SimulationError(
            f"{self.name}: the run left what the physics allows at t = {t[k + 1]:.6g} s: |{self.states[2 + j]}| "
            f"= {abs(x[k + 1, 2 + j]):.4g} A exceeds the {bound[k, j]:.4g} A that the phase voltage and the "
            f"back emf can drive through R = {R:g} ohm; the step dt = {t[1] - t[0]:g} s is too coarse for "
            f"this run", float(t[k]), x[k].copy())

    def step_voltages(self, steps, rate, voltage=5.0, mode="full", dt=None, dwell=0.0):
        """Phase voltages (N, 2) on the model's step grid for a sequence of step commands.

        ``steps``: an int n (n steps forward; negative n: backward) or a sequence of +-1 (one step each);
        ``rate``: steps per second; ``mode``: "wave" (one phase on), "full" (two phases on) or "half";
        the first sample holds the sequence's first excitation (the start position), each command moves
        one entry along the sequence and holds it for 1/rate s; ``dwell`` s of the last excitation follow.
        """
        if mode not in SEQUENCES:
            raise InputError(f"mode must be one of {sorted(SEQUENCES)}, got {mode!r}")
        try:
            rate, voltage, dwell = float(rate), float(voltage), float(dwell)
        except (TypeError, ValueError):
            raise InputError(f"rate, voltage and dwell must be numbers, got {rate!r}, {voltage!r}, {dwell!r}") from None
        if not (np.isfinite(rate) and rate > 0) or not np.isfinite(voltage) or not (np.isfinite(dwell) and dwell >= 0):
            raise InputError(f"rate must be > 0 steps/s, voltage finite and dwell >= 0 s; got {rate!r}, "
                             f"{voltage!r}, {dwell!r}")
        if isinstance(steps, (int, np.integer)):
            steps = [int(np.sign(steps))] * abs(int(steps))
        steps = [int(s) for s in steps]
        if any(s not in (-1, 1) for s in steps):
            raise InputError(f"steps must be an int or a sequence of +1/-1, got {steps!r}")
        dt = self.dt if dt is None else float(dt)
        per_step = max(1, round(1.0 / (rate * dt)))
        seq = SEQUENCES[mode]
        index = np.concatenate([[0], np.cumsum(steps)]) % len(seq)
        held = np.repeat(index, [per_step] * len(steps) + [per_step + round(dwell / dt)])
        return voltage * np.asarray(seq, dtype=float)[held]

    def full_step_rest(self, voltage=5.0):
        """The state at rest at the first full-step position: R_t theta = pi/4, both currents V / R."""
        i = voltage / self.params["R"]
        return np.array([self.step_angle / 2, 0.0, i, i])

    def run_steps(self, steps, rate, voltage=5.0, mode="full", dwell=0.2, x0=None):
        """Simulate a step command sequence from rest (default: ``full_step_rest``)."""
        u = self.step_voltages(steps, rate, voltage, mode, dwell=dwell)
        x0 = self.full_step_rest(voltage) if x0 is None else x0
        return self.simulate(x0=x0, t_final=len(u) * self.dt, u=u)

    def lost_steps(self, n, rate, voltage=5.0, mode="full"):
        """Commanded minus achieved steps of n forward steps at ``rate`` from rest (0: none lost)."""
        run = self.run_steps(n, rate, voltage, mode)
        step = self.step_angle / (2 if mode == "half" else 1)
        return n - round((run.x[-1, 0] - run.x[0, 0]) / step)


class StepperDrawSpec(DrawSpec):
    """How the stepper's videos are drawn (dynmodels.drawspec): slow motion, and the stator poles coloured
    by the phase currents. Drawing only: the physics is the MJCF's and the plugin's."""

    plant_class = Stepper
    # videos in slow motion x1/10: the 0.5 s check run plays for 5 s, and at 30 fps the rotor (about
    # 25 rad/s) turns 5 degrees a frame and the field (20 Hz electrical) 24 electrical degrees
    video_speed = 0.1
    ghost_label = "pointer"  # the rotor's pointer: its angle theta

    def legend(self):
        """What the colours mean: the stator poles' (``decorate``) red for a positive phase current at a
        phase's first pole (its second pole, the pair's other end, shows the opposite colour), blue for a
        negative one, grey for none, full colour at 12 V / R; the rotor's magnets (the MJCF's materials)
        red north, blue south."""
        return [("stator pole: phase current +", (1.0, 0.2, 0.2)), ("stator pole: phase current -", (0.2, 0.3, 1.0)),
                ("stator pole: no current", (0.5, 0.5, 0.5)), ("rotor magnet: north", self.material_rgb("north")),
                ("rotor magnet: south", self.material_rgb("south"))]

    def decorate(self, model, data):
        """The stator poles coloured by their phase currents (red +, blue -; full colour at 12 V / R), the
        two ends of a phase's pair as opposite poles."""
        i_max = 12.0 / self.plant.params["R"] if self.plant.params["R"] > 0 else 1.0
        for phase, current in zip("ab", data.act):
            level = min(1.0, abs(current) / i_max)
            rgba = [0.5 + 0.5 * level, 0.5 - 0.3 * level, 0.5 - 0.3 * level, 1] if current >= 0 else \
                [0.5 - 0.3 * level, 0.5 - 0.2 * level, 0.5 + 0.5 * level, 1]
            for pole, sign in ((1, 1.0), (2, -1.0)):
                g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"pole_{phase}{pole}")
                model.geom_rgba[g] = rgba if sign > 0 else rgba[2::-1] + [1]


class StepperCheck(CheckSpec):
    """How the cross-check exercises the stepper plant (dynmodels.checkspec)."""

    plant_class = Stepper
    energy_preset = "lossless"
    state_box = (np.pi, 100.0, 1.0, 1.0)
    input_box = (12.0, 12.0)
    convergence_dt = {"rk4": 0.0002, "euler": 0.00005}
    convergence_t_final = 0.2

    def x0(self):
        # spinning at 20 rad/s with currents flowing: energy to trade between rotor and windings
        return np.array([0.1, 20.0, 0.3, -0.2])

    def convergence_input(self):
        return np.array([5.0, 5.0])  # a full-step excitation: the rotor swings from 0.1 rad to pi/20

    def input(self, t):
        # Sine-cosine (microstepping) drive whose field turns at 20 electrical Hz, with a 2 Hz wobble:
        # the rotor follows a rotating, speeding and slowing field through the whole nonlinear range.
        s = t[:-1]
        phi = 2 * np.pi * 20 * s + 2 * np.sin(2 * np.pi * 2 * s)
        return 5.0 * np.column_stack([np.cos(phi), np.sin(phi)])

    def extra_checks(self):
        return [_step_length_check(self.plant), _pull_in_check(self.plant)]


def _step_length_check(plant):
    """Each full-step pulse from rest advances the rotor by S_l = pi / (R_t N_p); the reverse sequence
    turns it back. Two pulses a second leave each step time to settle (the ringing decays as ~e^-25t)."""
    steps, rate = [1] * 4 + [-1] * 4, 2.0
    run = plant.run_steps(steps, rate, dwell=0.0)
    per = round(1.0 / (rate * plant.dt))
    advance = np.diff(run.x[::per, 0])[1:len(steps) + 1]  # the first interval holds the start position
    err = float(np.abs(advance - plant.step_angle * np.array(steps)).max())
    tol = 1e-4  # rad: the residual ringing after 0.5 s (about 1e-5 of a step)
    return CheckResult(plant.name, "step length", "(1.61)", err, tol, err <= tol, None,
                       f"S_l = {np.degrees(plant.step_angle):.4g} deg; full-step advances "
                       + ", ".join(f"{np.degrees(a):+.5f}" for a in advance) + " deg")


def _pull_in_check(plant, n=40):
    """The pull-in rate: the lowest pulse rate (to 10 steps/s) at which n full steps from rest lose some.

    A measurement, not a bound: it passes when steps are kept at 50 steps/s and lost below 5000."""
    def first_loss(rates):
        return next(((r, lost) for r in rates if (lost := plant.lost_steps(n, r))), (None, 0))

    coarse, _ = first_loss(range(50, 5001, 50))
    rate, lost = first_loss(range(coarse - 40, coarse + 1, 10)) if coarse and coarse > 50 else (coarse, 0)
    found = rate is not None and rate > 50
    detail = (f"{n} full steps from rest at 5 V (I = {plant.params['I']:g} kg m^2): all kept below "
              f"{rate} steps/s, {lost} lost at {rate}" if found else "no pull-in rate between 50 and 5000 steps/s")
    return CheckResult(plant.name, "pull-in rate", "(1.61)", float(rate or "nan"), float("nan"), found, None,
                       detail)
