"""Ground vehicle turning, Zak, *Systems and Control*, Section 1.7.2 (Figs. 1.11-1.17), eq. (1.54), Table 1.1.

Equations
The bicycle model of a car in a turning manoeuvre at the constant forward speed v_x, SAE axes (x forward,
y right, z down): state x = (y_dot, theta, omega_z, Y), the lateral velocity, heading, yaw rate and
lateral position in the fixed frame; inputs the steering angles (delta_f, delta_r), positive to the right.
The book sums the lateral forces (1.42) and the yaw moments (1.43) of the lumped axles (2 F_yf, 2 F_yr),
takes linear tyres F_yf = C_af alpha_f, F_yr = C_ar alpha_r (1.44)-(1.45) at the slip angles (1.46)-(1.47)
and small angles, which gives (1.50) and (1.51), and in the fixed frame Y_dot = -v_x psi - y_dot (1.52)
with theta = psi (1.53). The design model (1.54):

    x1_dot = -(2C_af + 2C_ar)/(m v_x) x1 + (-v_x - (2C_af l1 - 2C_ar l2)/(m v_x)) x3
             + 2C_af/m delta_f + 2C_ar/m delta_r
    x2_dot = x3
    x3_dot = -(2l1 C_af - 2l2 C_ar)/(I_z v_x) x1 - (2l1^2 C_af + 2l2^2 C_ar)/(I_z v_x) x3
             + 2l1 C_af/I_z delta_f - 2l2 C_ar/I_z delta_r
    x4_dot = -x1 - v_x x2

The truth model (``f_truth``, the MuJoCo model's equations) keeps what (1.54) drops to small angles: the
exact slip angles (1.46)-(1.47), alpha_f = delta_f - atan((l1 omega_z + y_dot) / v_x) and
alpha_r = delta_r + atan((l2 omega_z - y_dot) / v_x); each axle's force 2 F_y(alpha) applied across its
steered wheel (cos delta) in (1.42)-(1.43); a drive force that holds v_x constant; and the exact
kinematics Y_dot = -v_x sin(theta) - y_dot cos(theta) (1.52). A small manoeuvre matches (1.54) to second
order in its size; a large one deviates.

Tyres (``tyre``): linear by default, the book's; with F_peak > 0 each tyre follows Pacejka's magic
formula F_y = D sin(C atan(B alpha)) with the peak D = F_peak, the shape C = C_shape and B = C_a / (C D),
so that the slope at 0 is the cornering stiffness.

Parameters
    C_af = 30000 N/rad: front cornering stiffness (per tyre); book, Table 1.1
    C_ar = 30000 N/rad: rear cornering stiffness (per tyre); book, Table 1.1
    l1 = 1.20 m: CG to front axle; book, Table 1.1
    l2 = 1.22 m: CG to rear axle; book, Table 1.1
    m = 1280 kg: mass; book, Table 1.1
    I_z = 2500 kg m^2: yaw moment of inertia; book, Table 1.1
    v_x = 18.3 m/s: forward speed (held constant); book, Table 1.1
    F_peak = 0 N: magic-formula peak force per tyre; chosen: 0, the book's linear tyres (3000 N in the
        preset ``saturating``)
    C_shape = 1.3: magic-formula shape factor; chosen: the usual lateral value
The preset ``saturating`` sets F_peak = 3000 N, so that F_y(0.3 rad) = 2995 N at C_a = 30000 N/rad:
Fig. 1.15's curve. The preset ``exercise_1_7`` is Table 1.6 (l1 = l2 = 1 m, v_x = 10 m/s, m = 1000 kg,
I_z = 1000 kg m^2, C_af = C_ar = 10000 N/rad, the book's C_f = C_r) for Exercise 1.7, whose front-steered
model has the book states (y_dot, theta_dot): ``exercise_ss`` gives it.

MuJoCo
mjcf/vehicle.xml: the car is the planar rigid body ``car`` on three joints, slide X, slide Y and the
hinge yaw (MuJoCo's frame: X forward, Y left, Z up), with the mass m and the yaw inertia I_z (``edit_spec``
sets all three inertias to I_z: only the yaw's matters), the axle sites at +l1 and -l2 and the wheels there.
The C plugin dynmodels.vehicle_tyres (instance ``tyres``) computes, at every RK4 stage, each axle's force
from the exact slip angle, applied across the steered wheel, and a drive force along the body axis that
keeps the forward speed, and applies them as generalised forces on the three joints; its two actuators
``delta_f`` and ``delta_r`` are the steering angles (the SAE sign), with no force of their own.
``edit_spec`` writes l1, l2, C_af, C_ar, F_peak and C_shape into its config. State map, nonlinear:
MuJoCo's Y is left and its yaw counter-clockwise, the book's y right and theta clockwise, so psi = -theta,
r = -omega_z and the body's lateral velocity v = -y_dot, while the fixed-frame Y is the same;
``rate_from_mujoco`` differentiates that map for the derivative check. The path's other coordinate, X,
is recorded as the signal "X", and ``path`` gives (X, Y) (for the book's model X = v_x t). Manoeuvres,
steering inputs on a run's grid: ``step_steer`` (the book's step), ``lane_change``, ``double_lane_change``.
Videos (dynmodels.render; drawing only, no mass): a schematic car body and cabin on four wheels 1.7 m
apart (``TRACK``: the bicycle model lumps each axle's two tyres) on a road of seven 3.5 m lanes (the
suite's ``LANE``), X = -20 m to 200 m; ``VehicleDrawSpec`` steers the drawn wheels by delta_f and
delta_r and makes the tyres glow with the lateral force they carry, (1.44)-(1.47) (``decorate``), draws
the centre of gravity's path on the road (``trace``) and the steering inputs as arrows over the axles
(``links``); the camera ``chase`` follows the car from behind and above, ``above`` from overhead.

Checks
The generic checks compare MuJoCo with the truth model, at the default tolerances; there is no energy
check (no_energy: tyre slip dissipates, and the drive that holds v_x does work). The check runs start
sliding sideways and yawing, x0 = (0.5 m/s, 0.05 rad, 0.2 rad/s, 0), so that every mode is excited; the
trajectory check steers a double lane change of delta_f = 0.05 rad, the order checks a steady turn
(delta_f = 0.02 rad) at 0.02 s (RK4) and 0.002 s (Euler). The derivative check's box: |y_dot| <= 1 m/s,
|theta| <= 0.3 rad, |omega_z| <= 0.5 rad/s, |Y| <= 3 m, |delta_f| <= 0.05 rad, |delta_r| <= 0.02 rad.
Its own checks:
- design model: MuJoCo (truth) against (1.54) in double lane changes of delta_f = 1e-3, 1e-2 and 1e-1 rad.
  The difference relative to the response grows with the square of the manoeuvre's size (the first terms
  that (1.54) drops are cubic in the angles), ~1e-6 at 1 mrad and ~1 % at 0.1 rad: it must stay below
  1e-5 at 1e-3 rad and grow by 30x to 300x per decade;
- tyre fit (Fig. 1.15): the saturating tyre's slope at 0 is C_a and, at C_a = 30000 N/rad, its force at
  0.3 rad is 3000 N, both to 1 %.
"""

import mujoco
import numpy as np

from ..checkspec import CheckResult, CheckSpec
from ..drawspec import DrawSpec
from ..errors import InputError
from ..namespace import array_namespace, is_number, stack
from ..params import Param
from ..plant import MujocoPlant

# The video (dynmodels.render): drawing only, none of it in the physics.
TRACK = 1.7  # m, the drawn wheels' lateral spacing (the bicycle model lumps each axle's two tyres into one)
# The tyres glow from black to SLIP_RGBA with the lateral force they carry over F_peak, or for the linear
# tyre (F_peak = 0) over its force at LINEAR_RANGE, the end of Fig. 1.15's linear range (3000 N at C_a =
# 30000 N/rad); by its square root, so that the check's few degrees of slip show.
SLIP_RGBA = np.array([1.0, 0.5, 0.05, 1.0])
LINEAR_RANGE = 0.1  # rad
ARROW_LENGTH = 2.0  # m: a steering input's arrow at the check's full steer (VehicleCheck.input_box)
ARROW_MIN = 0.1  # of full steer: below it an arrow would be shorter than its head, a blob; not drawn
ARROW_HEIGHT = 0.95  # m above the axles: over the roof, in view from behind
TRACE_HEIGHT = 0.07  # m: the driven path's tube lies on the road, over the 1 cm of lane paint


def _id(model, kind: str, name: str) -> int:
    return mujoco.mj_name2id(model, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), name)


class Vehicle(MujocoPlant):
    """Ground vehicle (bicycle model) in a lane change: Zak, *Systems and Control*, Section 1.7.2.

    Its equations, parameters, MuJoCo model and checks: the docstring of ``dynmodels.plants.vehicle``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "vehicle"
    title = "ground vehicle (bicycle model) in a lane change"
    section = "Section 1.7.2"
    equations = "(1.54)"
    states = ("y_dot", "theta", "omega_z", "Y")
    inputs = ("delta_f", "delta_r")
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "y_dot": ("m/s", "lateral velocity in the car's frame (SAE: y to the right); 0 no sideslip; positive: "
                         "sliding to the right"),
        "theta": ("rad", "heading; 0 along the fixed X axis (the lane's direction); positive clockwise seen from "
                         "above (SAE, z down): heading to the right"),
        "omega_z": ("rad/s", "yaw rate; 0 straight on; positive turning right (clockwise seen from above)"),
        "Y": ("m", "lateral position in the fixed frame; 0 on the fixed X axis, the line the car starts along; "
                   "positive to the left (MuJoCo's +Y), so Y_dot = -v_x theta - y_dot"),
        "delta_f": ("rad", "front steering angle; 0 straight; positive steers right (SAE), turning the car "
                           "clockwise"),
        "delta_r": ("rad", "rear steering angle; 0 straight; positive steers the rear wheels right, which turns "
                           "the car counter-clockwise (left)"),
    }
    parameters = (
        Param("C_af", 30000.0, "N/rad", "front cornering stiffness (per tyre)"),
        Param("C_ar", 30000.0, "N/rad", "rear cornering stiffness (per tyre)"),
        Param("l1", 1.20, "m", "CG to front axle"),
        Param("l2", 1.22, "m", "CG to rear axle"),
        Param("m", 1280.0, "kg", "mass"),
        Param("I_z", 2500.0, "kg m^2", "yaw moment of inertia"),
        Param("v_x", 18.3, "m/s", "forward speed (held constant)"),
        Param("F_peak", 0.0, "N", "magic-formula peak force per tyre (0: linear tyres)", range="nonnegative",
              source="chosen: 0, the book's linear tyres; 3000 N (Fig. 1.15) in the preset saturating"),
        Param("C_shape", 1.3, "1", "magic-formula shape factor", source="chosen: the usual lateral value"),
    )
    presets = {
        "exercise_1_7": {"l1": 1.0, "l2": 1.0, "v_x": 10.0, "m": 1000.0, "I_z": 1000.0,
                         "C_af": 10000.0, "C_ar": 10000.0},
        "saturating": {"F_peak": 3000.0},
    }
    uses_plugins = True
    t_final = 10.0
    default_x0 = (0.0, 0.0, 0.0, 0.0)
    linear = True  # (1.54), the design model, is linear (f_truth is not: it keeps the exact slip angles)

    def edit_spec(self, spec):
        p = self.params
        car = spec.body("car")
        car.mass, car.inertia = p["m"], [p["I_z"]] * 3
        spec.site("front_axle").pos = [p["l1"], 0, 0]
        spec.site("rear_axle").pos = [-p["l2"], 0, 0]
        for side, y in (("left", TRACK / 2), ("right", -TRACK / 2)):
            spec.geom(f"front_{side}").pos = [p["l1"], y, 0]
            spec.geom(f"rear_{side}").pos = [-p["l2"], y, 0]
        tyres = spec.plugins[0]
        tyres.config = {**tyres.config,
                        **{k: repr(p[k]) for k in ("l1", "l2", "C_af", "C_ar", "F_peak", "C_shape")}}

    # MuJoCo's frame has Y left and yaw counter-clockwise, the book's y right and theta clockwise:
    # psi = -theta, r = -omega_z, body lateral velocity v = -y_dot; the fixed-frame Y is the same.
    def to_mujoco(self, x):
        x = np.asarray(x, float)
        psi, v, u = -x[..., 1], -x[..., 0], self.params["v_x"]
        qvel = [u * np.cos(psi) - v * np.sin(psi), u * np.sin(psi) + v * np.cos(psi), -x[..., 2]]
        return (np.stack([np.zeros(x.shape[:-1]), x[..., 3], psi], axis=-1), np.stack(qvel, axis=-1),
                np.zeros(x.shape[:-1] + (0,)))

    def from_mujoco(self, qpos, qvel, act):
        qpos, qvel = np.asarray(qpos), np.asarray(qvel)
        psi = qpos[..., 2]
        v = -np.sin(psi) * qvel[..., 0] + np.cos(psi) * qvel[..., 1]
        return np.stack([-v, -psi, -qvel[..., 2], qpos[..., 1]], axis=-1)

    def rate_from_mujoco(self, qpos, qvel, act, qacc, act_dot):
        psi, r = qpos[2], qvel[2]
        s, c = np.sin(psi), np.cos(psi)
        v_dot = -c * r * qvel[0] - s * qacc[0] - s * r * qvel[1] + c * qacc[1]
        return np.array([-v_dot, -r, -qacc[2], qvel[1]])

    def signals(self, qpos, qvel, act):
        return {"X": np.asarray(qpos)[..., 0].copy()}  # the path's other coordinate, Y, is a state

    def path(self, run):
        """(X, Y) in the fixed frame: MuJoCo's recorded X, or for the book's model X = v_x t."""
        X = run["X"] if "X" in run.signals else self.params["v_x"] * (run.t - run.t[0])
        return X, run["Y"]

    def tyre(self, alpha, C):
        """Lateral force of one tyre at slip alpha (linear, or the magic formula when F_peak > 0)."""
        D, shape = self.params["F_peak"], self.params["C_shape"]
        xp = array_namespace(alpha, D)
        if is_number(D):  # a number: the tyre model is chosen once, in Python (F_peak = 0: the book's linear tyre)
            return C * alpha if D == 0 else _magic_formula(xp, alpha, C, D, shape)
        # a traced F_peak (dynmodels.autodiff's gradient): both branches, the unused magic formula at a peak of 1
        # rather than 0, so that its derivative holds no 0/0
        linear = D == 0
        return xp.where(linear, C * alpha, _magic_formula(xp, alpha, C, xp.where(linear, 1.0, D), shape))

    def f(self, t, x, u):
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        p = self.params
        C_af, C_ar, l1, l2, m, I_z, v_x = (p[k] for k in ("C_af", "C_ar", "l1", "l2", "m", "I_z", "v_x"))
        x1, x2, x3, _ = x  # y_dot, theta, omega_z, Y
        delta_f, delta_r = u
        x1_dot = (-(2 * C_af + 2 * C_ar) / (m * v_x) * x1
                  + (-v_x - (2 * C_af * l1 - 2 * C_ar * l2) / (m * v_x)) * x3
                  + 2 * C_af / m * delta_f + 2 * C_ar / m * delta_r)  # (1.54), first row: (1.50)
        x2_dot = x3  # (1.54), second row: theta = psi (1.53)
        x3_dot = (-(2 * l1 * C_af - 2 * l2 * C_ar) / (I_z * v_x) * x1
                  - (2 * l1**2 * C_af + 2 * l2**2 * C_ar) / (I_z * v_x) * x3
                  + 2 * l1 * C_af / I_z * delta_f - 2 * l2 * C_ar / I_z * delta_r)  # (1.54), third row: (1.51)
        x4_dot = -x1 - v_x * x2  # (1.54), fourth row: (1.52) to small angles
        return stack(xp, [x1_dot, x2_dot, x3_dot, x4_dot])

    def f_truth(self, t, x, u):
        xp = array_namespace(x, u)
        p = self.params
        l1, l2, m, I_z, v_x = (p[k] for k in ("l1", "l2", "m", "I_z", "v_x"))
        x1, x2, x3, _ = x  # y_dot, theta, omega_z, Y
        delta_f, delta_r = u
        alpha_f = delta_f - xp.atan2(l1 * x3 + x1, v_x)  # (1.46), exact
        alpha_r = delta_r + xp.atan2(l2 * x3 - x1, v_x)  # (1.47), exact
        F_f = 2 * self.tyre(alpha_f, p["C_af"])  # 2 F_yf: (1.44), or the magic formula
        F_r = 2 * self.tyre(alpha_r, p["C_ar"])  # 2 F_yr: (1.45), or the magic formula
        lateral = F_f * xp.cos(delta_f) + F_r * xp.cos(delta_r)  # along the book's y (right)
        x1_dot = lateral / m - v_x * x3  # (1.42): m (y_ddot + v_x omega_z) = the lateral forces
        x2_dot = x3  # theta = psi (1.53)
        x3_dot = (l1 * F_f * xp.cos(delta_f) - l2 * F_r * xp.cos(delta_r)) / I_z  # (1.43)
        x4_dot = -v_x * xp.sin(x2) - x1 * xp.cos(x2)  # (1.52), exact
        return stack(xp, [x1_dot, x2_dot, x3_dot, x4_dot])

    def exercise_ss(self):
        """Exercise 1.7's model: states (y_dot, theta_dot), input delta_f, output theta_dot (small angles)."""
        import control

        A, B = self.linearize(np.zeros(4))
        keep = [0, 2]
        return control.ss(A[np.ix_(keep, keep)], B[keep, :1], [[0.0, 1.0]], [[0.0]],
                          states=["y_dot", "theta_dot"], inputs=["delta_f"], outputs=["theta_dot"],
                          name="exercise_1_7")

    # --- manoeuvres: (N, 2) steering inputs sampled at t[:-1] -----------------------------------------
    @staticmethod
    def _grid(t):
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or len(t) < 2:
            raise InputError("t must be the run's sample times, a 1-D array of at least 2 times")
        return t[:-1]

    def step_steer(self, t, delta=0.01, t_on=0.5):
        """The book's step manoeuvre: the front wheels steer delta (rad, + right) from t_on on."""
        s = self._grid(t)
        return np.column_stack([np.where(s >= t_on, delta, 0.0), np.zeros_like(s)])

    def lane_change(self, t, delta=0.01, period=2.0, t_on=0.5):
        """One lane change: one period of a sine on the front steering (right, then back left)."""
        s = self._grid(t) - t_on
        on = (s >= 0) & (s < period)
        return np.column_stack([np.where(on, delta * np.sin(2 * np.pi * s / period), 0.0), np.zeros_like(s)])

    def double_lane_change(self, t, delta=0.01, period=2.0, dwell=1.0, t_on=0.5):
        """A double lane change by steering alone: a lane change, ``dwell`` s straight, and the reverse."""
        first = self.lane_change(t, delta, period, t_on)
        back = self.lane_change(t, -delta, period, t_on + period + dwell)
        return first + back


def _magic_formula(xp, alpha, C, D, shape):
    """Pacejka's magic formula F_y = D sin(shape atan(B alpha)), B = C / (shape D): the slope C at 0 (the
    cornering stiffness), the peak D."""
    return D * xp.sin(shape * xp.atan(C / (shape * D) * alpha))


class VehicleDrawSpec(DrawSpec):
    """What the vehicle's videos draw besides its geoms (dynmodels.drawspec): steered, glowing wheels, the
    driven path and the steering arrows. Drawing only: the physics is the MJCF's and the tyre plugin's."""

    plant_class = Vehicle
    video_camera = "chase"  # videos: behind and above the car, following it; the lanes and the path in view
    # the lane's edges and dashes: a road longer than the chase camera's view, passing under the car
    unframed = ("edge_*", "dash_*")
    ghost_label = "body"  # the car body: where the book's saturating-tyre model parts from MuJoCo's
    link_radius = 0.2  # the input arrows 0.1 m thick: readable at a car's scale
    trace_radius = 0.05
    trace_rgba = (1.0, 0.85, 0.1, 1.0)  # yellow: apart from the white lane paint and the orange input arrows

    def __init__(self, plant):
        super().__init__(plant)
        m = plant.model
        self._wheels = {axle: [_id(m, "geom", f"{axle}_{side}") for side in ("left", "right")]
                        for axle in ("front", "rear")}
        # the unsteered wheels' orientation (the axle along the body's Y), which decorate turns about Z
        self._wheel_quat = {axle: m.geom_quat[ids].copy() for axle, ids in self._wheels.items()}
        self._rubber = m.mat_rgba[_id(m, "material", "rubber")].copy()
        self._car = _id(m, "body", "car")
        self._xy = [m.jnt_qposadr[_id(m, "joint", j)] for j in ("X", "Y")]
        self._axles = [_id(m, "site", s) for s in ("front_axle", "rear_axle")]

    def slip_angles(self, qpos, qvel, act, delta):
        """(alpha_f, alpha_r), the exact slip angles (1.46)-(1.47) of a MuJoCo state steered delta."""
        p = self.plant.params
        x1, _, x3, _ = self.plant.from_mujoco(qpos, qvel, act)
        return (delta[0] - np.arctan2(p["l1"] * x3 + x1, p["v_x"]),
                delta[1] + np.arctan2(p["l2"] * x3 - x1, p["v_x"]))

    def decorate(self, model, data):
        """Steer the drawn wheels by the held input, the front ones by delta_f and the rear ones by delta_r
        (SAE: + to the right, clockwise seen from above, so -delta about MuJoCo's Z), and make each axle's
        tyres glow with the lateral force F_y(alpha) they carry at the exact slip angles, (1.44)-(1.47).
        Writes the render's copy of the model and, by mj_kinematics from the same qpos, data's positions:
        nothing a step reads, so the run goes on bit for bit as ``simulate``'s."""
        p = self.plant.params
        delta = np.asarray(data.ctrl, float)
        turn, quat = np.empty(4), np.empty(4)
        slips = self.slip_angles(data.qpos, data.qvel, data.act, delta)
        for k, (axle, alpha) in enumerate(zip(("front", "rear"), slips)):
            stiffness = p["C_af"] if axle == "front" else p["C_ar"]
            full = p["F_peak"] if p["F_peak"] > 0 else stiffness * LINEAR_RANGE
            glow = np.sqrt(min(1.0, abs(float(self.plant.tyre(alpha, stiffness))) / full))
            mujoco.mju_axisAngle2Quat(turn, np.array([0.0, 0.0, 1.0]), -delta[k])
            for g, base in zip(self._wheels[axle], self._wheel_quat[axle]):
                mujoco.mju_mulQuat(quat, turn, base)
                model.geom_quat[g] = quat
                model.geom_rgba[g] = self._rubber + glow * (SLIP_RGBA - self._rubber)
        mujoco.mj_kinematics(model, data)  # the steered wheels' geom_xmat, which update_scene draws

    def trace(self, model, data):
        """The driven path: the centre of gravity's X, Y, on the road."""
        return np.array([data.qpos[self._xy[0]], data.qpos[self._xy[1]], TRACE_HEIGHT])

    def links(self, model, data):
        """The steering inputs as arrows over their axles, to the car's right for + (SAE), ARROW_LENGTH
        long at the check's full steer (the wheels' own angle, a few degrees, is hard to see); none below
        ARROW_MIN of it."""
        right = -data.xmat[self._car].reshape(3, 3)[:, 1]
        full = VehicleCheck.input_box
        return [self.input_arrow(data.site_xpos[s] + [0.0, 0.0, ARROW_HEIGHT], right, data.ctrl[k], full[k],
                                 ARROW_LENGTH)
                for k, s in enumerate(self._axles) if abs(data.ctrl[k]) >= ARROW_MIN * full[k]]


class VehicleCheck(CheckSpec):
    """How the cross-check exercises the vehicle plant (dynmodels.checkspec)."""

    plant_class = Vehicle
    no_energy = "tyre slip dissipates and the drive that holds v_x does work: no energy is conserved"
    state_box = (1.0, 0.3, 0.5, 3.0)
    input_box = (0.05, 0.02)
    convergence_dt = {"rk4": 0.02, "euler": 0.002}

    def x0(self):
        return np.array([0.5, 0.05, 0.2, 0.0])  # sliding sideways and yawing: every mode excited

    def convergence_input(self):
        return np.array([0.02, 0.0])  # a steady turn

    def input(self, t):
        return self.plant.double_lane_change(t, delta=0.05)

    def extra_checks(self):
        return [_small_angle_check(self.plant), _tyre_check(self.plant)]


def _small_angle_check(plant):
    """MuJoCo (truth) against (1.54) (design) in a double lane change of growing size.

    The difference relative to the response grows with the square of the manoeuvre's size (the first
    terms that (1.54) drops are cubic in the angles): ~1e-6 at delta = 1e-3 rad, ~1 % at 0.1 rad."""
    t = plant.grid()
    rows = []
    for delta in (1e-3, 1e-2, 1e-1):
        u = plant.double_lane_change(t, delta=delta)
        mj, book = plant.simulate(u=u), plant.reference(u=u)
        rows.append((delta, float(np.abs(mj.x - book.x).max() / np.abs(book.x).max())))
    ratios = [rows[i + 1][1] / rows[i][1] for i in range(2)]
    small = rows[0][1]
    passed = small < 1e-5 and all(30 < r < 300 for r in ratios)  # ~100x per decade: second order
    return CheckResult(plant.name, "design model", "(1.54)", small, 1e-5, passed, None,
                       "max |MuJoCo - (1.54)| / max |x| in a double lane change of delta_f = "
                       + ", ".join(f"{d:g} rad: {e:.2e}" for d, e in rows)
                       + f" (grows {ratios[0]:.0f}x, {ratios[1]:.0f}x per decade)")


def _tyre_check(plant):
    """The saturating tyre's fit to Fig. 1.15: slope C_a at 0 and about 3000 N at 0.3 rad."""
    sat = type(plant)("saturating", **{k: v for k, v in plant.params.items() if k not in ("F_peak",)})
    C = sat.params["C_af"]
    slope = (sat.tyre(1e-6, C) - sat.tyre(-1e-6, C)) / 2e-6
    f03 = float(sat.tyre(0.3, C))
    err = max(abs(slope / C - 1), abs(f03 / 3000.0 - 1) if C == 30000.0 else 0.0)
    return CheckResult(plant.name, "tyre fit", "Fig. 1.15", err, 0.01, err <= 0.01, None,
                       f"magic formula D = {sat.params['F_peak']:g} N, C = {sat.params['C_shape']:g}: slope at 0 "
                       f"{slope:.6g} N/rad (C_a = {C:g}), F(0.3 rad) = {f03:.1f} N")
