"""Quarter-car suspension, Zak, *Systems and Control*, Exercise 1.5 (Fig. 1.27, Table 1.4).

Equations
The exercise's equations, Newton's law for each mass, are unnumbered in the book (the registry cites
Ex. 1.5 (Table 1.4)). The sprung mass m_s (the body) sits on the suspension spring k_s, damper b_s and
actuator force F_a over the unsprung mass m_u (tyre and axle), which sits on the tyre spring k_t (no tyre
damping) over the road height z_r; z is positive up. State x = (z_s - z_u, z_s_dot, z_u - z_r, z_u_dot),
the suspension stroke, sprung-mass velocity, tyre deflection and unsprung-mass velocity; inputs u = F_a
and the road velocity d = z_r_dot, a disturbance:

    x1_dot = x2 - x4
    x2_dot = (-k_s x1 - b_s (x2 - x4) + u) / m_s
    x3_dot = x4 - d
    x4_dot = (k_s x1 + b_s (x2 - x4) - k_t x3 - u) / m_u

Output y = x2, the sprung-mass velocity. ``energy``, 1/2 (m_s x2^2 + m_u x4^2 + k_s x1^2 + k_t x3^2), is
conserved when b_s = 0, u = 0 and d = 0. The exercise's experiment is u = 0, d = 0.5 sin(6 t), t in
[0, 5] s: ``exercise_1_5_data`` runs it (d sampled on the model's grid and held over each step, for MuJoCo
and the book's ODE alike) and ``figure("exercise_1_5")`` plots it.

Parameters
Table 1.4, the defaults exactly:
    m_s = 355 kg: sprung mass; book, Table 1.4
    m_u = 46 kg: unsprung mass; book, Table 1.4
    k_s = 14384 N/m: suspension stiffness; book, Table 1.4
    b_s = 1860 N s/m: suspension damping; book, Table 1.4
    k_t = 300000 N/m: tyre stiffness; book, Table 1.4
The preset ``undamped`` sets b_s = 0.

MuJoCo
mjcf/quarter_car.xml is about the static equilibrium, so gravity is off (the book's equations have none).
The body ``unsprung`` slides on ``z_u`` (axis z) with the mass m_u; the body ``sprung`` is nested in it on
the slide ``suspension``, so that joint's coordinate is z_s - z_u, k_s and b_s are its stiffness and
damping, and the motor ``F_a`` on it acts on both masses. The road is the activation of the integrator
actuator ``road`` on z_u (act = z_r, ctrl = d = z_r_dot), whose force k_t act - k_t z_u = k_t (z_r - z_u)
is its gain times act plus its affine bias: no moving road body, no lag. ``edit_spec`` sets m_u, m_s,
k_s, b_s and the road's gain and bias. State map: qpos = (z_u, z_s - z_u), qvel likewise, act = (z_r,); a
run starts at z_r = 0 (``to_mujoco``), so there z_u = x3. Its videos (camera ``road``, ``QuarterCarDrawSpec``)
draw the tyre spring k_t from the axle to the road at z_r, the input arrows, and the road heights passed
under the tyre as a profile going by at ``road_speed``, a speed for drawing only: the book's quarter car
has none.

Checks
The generic checks, at the default tolerances except energy's. The trajectory check drives the book's
road, d = 0.5 sin(6 t), with an actuator force 500 sin(2.3 t) N at another frequency; the check runs start
from x0 = (0.02, 0, -0.005, 0), a 2 cm stroke and a -5 mm tyre deflection; the order checks run 2 s at
4 ms (RK4) and 0.5 ms (Euler). The derivative check's box: |x1| <= 0.05 m, |x2| <= 0.5 m/s,
|x3| <= 0.01 m, |x4| <= 1 m/s, |F_a| <= 2000 N, |d| <= 1 m/s. Energy, in the preset ``undamped``:
energy_tol = 1e-6, because RK4 damps the 13 Hz wheel hop by (w dt)^6 / 72 a step, ~7e-7 over 5 s at the
0.5 ms step.
"""

import numpy as np

from ..checkspec import CheckSpec
from ..drawspec import DPI, REF_STYLE, SIM_STYLE, DrawSpec, abs_error
from ..namespace import array_namespace, stack
from ..params import Param
from ..plant import MujocoPlant


class QuarterCar(MujocoPlant):
    """Quarter-car suspension: Zak, *Systems and Control*, Exercise 1.5.

    Its equations, parameters, MuJoCo model and checks: the docstring of ``dynmodels.plants.quarter_car``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "quarter_car"
    title = "quarter-car suspension"
    section = "Exercise 1.5"
    equations = "Ex. 1.5 (Table 1.4)"
    states = ("z_s_minus_z_u", "z_s_dot", "z_u_minus_z_r", "z_u_dot")
    inputs = ("F_a", "d")
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "z_s_minus_z_u": ("m", "suspension stroke z_s - z_u; 0 at the static equilibrium (the book's coordinates "
                               "leave gravity out); positive: the body higher above the axle, the suspension "
                               "extended"),
        "z_s_dot": ("m/s", "body (sprung-mass) velocity; 0 at rest; positive up (+z)"),
        "z_u_minus_z_r": ("m", "tyre deflection z_u - z_r; 0 at the static equilibrium; positive: the axle higher "
                               "above the road, the tyre less compressed"),
        "z_u_dot": ("m/s", "axle (unsprung-mass) velocity; 0 at rest; positive up (+z)"),
        "F_a": ("N", "actuator force between body and axle; 0 a passive suspension; positive pushes the body up "
                     "and the axle down"),
        "d": ("m/s", "road velocity z_r_dot, a disturbance; 0 a level road; positive: the road rising under the "
                     "tyre"),
    }
    outputs = ("z_s_dot",)
    parameters = (
        Param("m_s", 355.0, "kg", "sprung mass"),
        Param("m_u", 46.0, "kg", "unsprung mass"),
        Param("k_s", 14384.0, "N/m", "suspension stiffness"),
        Param("b_s", 1860.0, "N s/m", "suspension damping", range="nonnegative"),
        Param("k_t", 300000.0, "N/m", "tyre stiffness"),
    )
    presets = {"undamped": {"b_s": 0.0}}
    t_final = 5.0
    default_x0 = (0.0, 0.0, 0.0, 0.0)
    linear = True  # Ex. 1.5 is linear in the state and both inputs (F_a, d)

    figures = {"exercise_1_5": "Exercise 1.5's experiment (u = 0, road velocity d = 0.5 sin 6t)"}

    def edit_spec(self, spec):
        p = self.params
        spec.body("unsprung").mass = p["m_u"]
        spec.body("sprung").mass = p["m_s"]
        susp = spec.joint("suspension")
        susp.stiffness[0], susp.damping[0] = p["k_s"], p["b_s"]
        road = spec.actuator("road")
        road.gainprm[0], road.biasprm[1] = p["k_t"], -p["k_t"]

    # MuJoCo: qpos = (z_u, z_s - z_u), qvel likewise, act = (z_r,).
    def to_mujoco(self, x):
        x = np.asarray(x, float)
        return (np.stack([x[..., 2], x[..., 0]], axis=-1), np.stack([x[..., 3], x[..., 1] - x[..., 3]], axis=-1),
                np.zeros(x.shape[:-1] + (1,)))

    def from_mujoco(self, qpos, qvel, act):
        qpos, qvel, act = np.asarray(qpos), np.asarray(qvel), np.asarray(act)
        return np.stack([qpos[..., 1], qvel[..., 0] + qvel[..., 1], qpos[..., 0] - act[..., 0], qvel[..., 0]],
                        axis=-1)

    def f(self, t, x, u):
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        m_s, m_u, k_s, b_s, k_t = (self.params[k] for k in ("m_s", "m_u", "k_s", "b_s", "k_t"))
        x1, x2, x3, x4 = x  # z_s - z_u, z_s_dot, z_u - z_r, z_u_dot
        F_a, d = u  # the book's u = F_a, and the road velocity d = z_r_dot
        spring = k_s * x1 + b_s * (x2 - x4)  # the suspension's force on the sprung mass, downward
        x1_dot = x2 - x4  # Ex. 1.5: the suspension stroke's rate
        x2_dot = (-spring + F_a) / m_s  # Ex. 1.5: the sprung mass
        x3_dot = x4 - d  # Ex. 1.5: the tyre deflection's rate
        x4_dot = (spring - k_t * x3 - F_a) / m_u  # Ex. 1.5: the unsprung mass
        return stack(xp, [x1_dot, x2_dot, x3_dot, x4_dot])

    def energy(self, x):
        p = self.params
        x1, x2, x3, x4 = x
        return 0.5 * (p["m_s"] * x2**2 + p["m_u"] * x4**2 + p["k_s"] * x1**2 + p["k_t"] * x3**2)

    # --- Exercise 1.5 -------------------------------------------------------------------------------
    def exercise_1_5_data(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, y_mujoco, y_book) of Zak's Exercise 1.5: the quarter car at rest, F_a = 0, road velocity
        d(t) = 0.5 sin(6 t) over [0, 5] s, output y = x2 = z_s_dot (the sprung-mass velocity, m/s).

        d is sampled on the model's own grid (dt) and held over each step, for MuJoCo and for the book's
        ODE alike, so both integrate one signal."""
        t = self.grid(EX15_T_FINAL)
        d = EX15_AMPLITUDE * np.sin(EX15_FREQUENCY * t[:-1])
        u = np.column_stack([np.zeros_like(d), d])  # inputs (F_a, d)
        mj = self.simulate(t_final=EX15_T_FINAL, u=u)
        book = self.reference(t_final=EX15_T_FINAL, u=u)
        return mj.t, mj["z_s_dot"], book["z_s_dot"]

    def figure(self, name):
        """The figure of Zak's Exercise 1.5: the sprung-mass velocity y = x2 driven by the road velocity
        d = 0.5 sin(6 t), MuJoCo solid and the book's ODE dashed, and |MuJoCo - book| on a log axis, for
        this plant's parameters (default: Table 1.4's)."""
        if name != "exercise_1_5":
            return super().figure(name)
        from matplotlib.figure import Figure  # here: a plant without its figure needs no matplotlib

        t, y_mj, y_book = self.exercise_1_5_data()
        fig = Figure(figsize=(8.0, 5.5), dpi=DPI, layout="constrained")
        top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
        top.plot(t[:-1], EX15_AMPLITUDE * np.sin(EX15_FREQUENCY * t[:-1]), color="0.6", linewidth=0.9,
                 label="road velocity d = 0.5 sin 6t")
        top.plot(t, y_mj, label="y = z_s_dot, MuJoCo (RK4)", **SIM_STYLE)
        top.plot(t, y_book, label="y = z_s_dot, book's ODE (Ex. 1.5), scipy DOP853", **REF_STYLE)
        top.set_ylabel("velocity (m/s)")
        top.grid(True, alpha=0.3)
        top.margins(y=0.3)  # room for the legend above the response
        top.legend(loc="upper center", ncol=3, fontsize="x-small")
        bottom.semilogy(t, abs_error(y_mj, y_book), color="C0", linewidth=1.2)
        bottom.set_ylabel("|y MuJoCo - y book| (m/s)")
        bottom.set_xlabel("t (s)")
        bottom.grid(True, alpha=0.3)
        what = ([f"preset {self.preset}"] if self.preset else []) + [
            f"{k} = {v:g}" for k, v in self.changed_params(preset=True).items()]
        extra = f" ({', '.join(what)})" if what else ""
        fig.suptitle("Zak, Exercise 1.5: quarter-car sprung-mass velocity, F_a = 0, d(t) = 0.5 sin(6 t), "
                     f"Table 1.4{extra}", fontsize="medium")
        return fig


class QuarterCarDrawSpec(DrawSpec):
    """What the quarter car's videos draw besides its geoms (dynmodels.drawspec): the springs, the damper,
    the tyre, the input arrows and the road going by. Drawing only, read from the state; the physics is the
    MJCF's."""

    plant_class = QuarterCar
    link_radius = 0.05
    video_camera = "road"  # side on, the car at the right, the road it has driven at the left
    ghost_label = "body"  # the car body: z_s, what the suspension is for
    tyre_box = 0.01  # m, the check box's |x3| = |z_u - z_r|: the tyre coil's full colour
    # the road never rises into the wheel but by the tyre's own deflection: the drawn wheel is rigid, the tyre
    # spring k_t it stands for compresses by up to the check box's |z_u - z_r|
    apart = (("wheel", "trace", tyre_box),)
    # The book's quarter car has no forward speed: the road only rises and falls under the tyre (z_r). A
    # video draws the road heights it has passed as a profile going by at this speed, for drawing only.
    # 3 m/s: about one period of the check run's road (d = 0.5 sin 6t, 1.05 s) in view, and a road passed
    # flat enough (slope d / v <= 1/6) that its profile behind the tyre stays under the wheel's round
    # (at 1.5 m/s it rose 13 mm into the wheel; now only the tyre's own deflection, x3 <= 6.6 mm, shows)
    road_speed = 3.0
    trace_drift = (-road_speed, 0.0, 0.0)
    trace_radius = 0.04  # the road band, 8 cm thick, its top the road height z_r
    trace_rgba = (0.36, 0.34, 0.31, 1.0)  # asphalt, warmer than the blue-grey floor
    road_ahead = 0.8  # m of road drawn ahead of the tyre: unknown (d is an input), so level and faint
    road_before = 3.0  # m of road drawn behind where the run began: unknown too, level at its z_r = 0, faint
    front = -0.25  # y of the suspension's spring and damper, and d's arrow: between the wheel and the camera
    tyre_front = -0.15  # y of the tyre spring: just in front of the wheel's face (y = -0.1)
    arrow_front = -0.45  # y of F_a's arrows: in front of the body's face (y = -0.4) and the springs
    # m, the input arrows (F_a, d) at their check box's full scale (2000 N, 1 m/s): the check run's
    # 500 N and 0.5 m/s both 0.2-0.25 m
    arrow_lengths = (0.8, 0.5)

    def links(self, model, data):
        """What a video draws besides the geoms (Ex. 1.5, Fig. 1.27): the suspension's spring k_s and damper
        b_s from the axle to the body's underside; the tyre spring k_t from the axle to the road under it,
        at z_r; the actuator force F_a where it acts, up on the body and down on the wheel; the road
        velocity d at the road under the tyre; and the road ahead, level and faint (it is not known yet),
        and the road before the run began, level at its start z_r = 0 (``to_mujoco``), faint.

        Every drawn end is a real position of the state (plus a constant offset in y, towards the
        camera). The tyre deflection z_u - z_r is millimetres (k_t is 20 k_s): the coil's length changes
        by exactly that, too little to see, so its colour shows it, grey at none, towards red compressed
        and blue stretched, full at the check box's 1 cm."""
        x_w, _, axle = data.body("unsprung").xpos
        body = data.body("sprung").xpos[2] - model.geom_size[model.geom("body").id][2]
        top = data.body("unsprung").xpos[2] + model.geom_size[model.geom("wheel").id][0]  # the wheel's top
        z_r = road_height(model, data)
        f_a, d = data.ctrl[model.actuator("F_a").id], data.ctrl[model.actuator("road").id]
        y, ya, (long_f, long_d) = self.front, self.arrow_front, self.arrow_lengths
        box = QuarterCarCheck.input_box
        up, down = (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)
        faint = ("rod", self.trace_radius, self.trace_rgba[:3] + (0.35,))
        start = x_w - self.road_speed * data.time  # where the road under the tyre at t = 0 has gone by to
        return [("spring", (x_w - 0.2, y, axle), (x_w - 0.2, y, body)),
                ("damper", (x_w + 0.2, y, axle), (x_w + 0.2, y, body)),
                *tyre_coil((x_w, self.tyre_front, axle), (x_w, self.tyre_front, z_r),
                           data.joint("z_u").qpos[0] - z_r, self.tyre_box),
                *self.faint_roads(model, data, x_w, z_r, start, faint),
                self.input_arrow((x_w, ya, body), up, f_a, box[0], long_f),  # F_a on m_s, up
                self.input_arrow((x_w, ya, top), down, f_a, box[0], long_f),  # and -F_a on m_u
                self.input_arrow((x_w, y, z_r), up, d, box[1], long_d)]  # the road's velocity, up

    def view_edges(self, model, data, z: float) -> tuple[float, float]:
        """The x of the video camera's left and right frame edges (a 4:3 frame, less a 2 % margin) on the line
        y = 0, z = ``z`` (the road's): the faint roads end there rather than leave the frame."""
        cam = model.camera(self.video_camera).id
        eye, rot = data.cam_xpos[cam], data.cam_xmat[cam].reshape(3, 3)
        depth = (np.array([eye[0], 0.0, z]) - eye) @ -rot[:, 2]  # the camera's x axis is the world's
        half = 0.98 * np.tan(np.radians(model.cam_fovy[cam]) / 2) * 4 / 3 * depth
        return eye[0] - half, eye[0] + half

    def faint_roads(self, model, data, x_w, z_r, start, kind) -> list:
        """The road ahead of the tyre (``road_ahead``, level at z_r) and the road before the run began
        (``road_before``, level at 0, ending where the road under the tyre at t = 0 has gone by to, ``start``),
        each cut at the video frame's edges (``view_edges``), none once wholly out of it."""
        r = self.trace_radius
        left, right = self.view_edges(model, data, z_r)
        out = []
        for (a, b), z in (((x_w, x_w + self.road_ahead), z_r), ((start - self.road_before, start), 0.0)):
            a, b = max(a, left + r), min(b, right - r)  # the band's round ends inside too
            if b > a:
                out.append((kind, (a, 0.0, z - r), (b, 0.0, z - r)))
        return out

    def ghost_state(self, x, data, free):
        """The book state is relative to the road (x3 = z_u - z_r): the ghost stands on MuJoCo's road,
        z_u = x3 + z_r, the road height being the same input's in both runs (act = z_r = the integral of d)."""
        qpos, qvel, act = super().ghost_state(x, data, free)
        z_r = data.act[0]
        qpos[0] += z_r
        return qpos, qvel, np.array(data.act)

    def video_notes(self):
        return [f"road drawn passing at {self.road_speed:g} m/s"]

    def trace(self, model, data):
        """The road under the tyre, recorded each frame: its height z_r (the road band's top; the point is
        its centre line), drifting back at ``road_speed``."""
        x_w = data.body("unsprung").xpos[0]
        return np.array([x_w, 0.0, road_height(model, data) - self.trace_radius])


def road_height(model, data) -> float:
    """z_r: the activation of the actuator ``road``."""
    return float(data.act[model.actuator_actadr[model.actuator("road").id]])


TYRE_TURNS = 6  # fewer, thicker turns than the suspension's coil: the tyre is 20 times as stiff
TYRE_COIL = (0.06, 0.011)  # the tyre coil's radius and its wire's, m
GREY, RED, BLUE = np.array([0.75, 0.75, 0.78]), np.array([0.9, 0.2, 0.15]), np.array([0.2, 0.45, 0.95])


def tyre_coil(top, bottom, deflection: float, box: float) -> list:
    """The tyre spring as a helix of ("rod", wire, rgba) links from ``top`` (the axle) to ``bottom`` (the
    road under it): its ends the real points, so it is exactly as long as the axle is above the road. Its
    colour shows the tyre ``deflection`` z_u - z_r, which is millimetres: grey at none, towards red
    compressed (< 0) and blue stretched, fully at |deflection| = ``box``."""
    s = min(1.0, abs(deflection) / box)
    rgba = (*((1 - s) * GREY + s * (RED if deflection < 0 else BLUE)), 1.0)
    radius, wire = TYRE_COIL
    return DrawSpec.coil(top, bottom, radius, wire, rgba, turns=TYRE_TURNS, per_turn=12, lead=0.1)


class QuarterCarCheck(CheckSpec):
    """How the cross-check exercises the quarter car plant (dynmodels.checkspec)."""

    plant_class = QuarterCar
    energy_preset = "undamped"
    energy_tol = 1e-6  # RK4 damps the 13 Hz wheel hop by (w dt)^6 / 72 a step: ~7e-7 over 5 s at 0.5 ms
    state_box = (0.05, 0.5, 0.01, 1.0)
    input_box = (2000.0, 1.0)
    convergence_dt = {"rk4": 0.004, "euler": 0.0005}
    convergence_t_final = 2.0

    def x0(self):
        return np.array([0.02, 0.0, -0.005, 0.0])

    def input(self, t):
        # The book's road, d = 0.5 sin(6 t), with an actuator force at another frequency.
        s = t[:-1]
        return np.column_stack([500.0 * np.sin(2.3 * s), 0.5 * np.sin(6.0 * s)])

EX15_T_FINAL = 5.0
EX15_AMPLITUDE, EX15_FREQUENCY = 0.5, 6.0  # the exercise's road velocity d(t) = 0.5 sin(6 t), m/s
