"""The stick balancer (cart-pole), Zak, *Systems and Control*, Section 1.7.4 (Fig. 1.24), eqs. (1.62)-(1.79).

Equations
A cart of mass M moves on a track under the control force u and the Coulomb friction f_c = mu_c sign(x_dot)
(1.62); a uniform stick of mass m and length 2l is hinged on it, its centre of gravity at
x_G = x + l sin(theta), y_G = l cos(theta) (1.63) and its inertia about that point I = m l^2 / 3 (1.65);
theta is measured from the upward vertical. Newton's laws for the stick and the cart, (1.64)-(1.74), give
theta_ddot (1.75), in state form (1.76), and x_ddot (1.77). With a = 1 / (m + M) and
x = (theta, theta_dot, x, x_dot) they combine into the state-space model (1.78):

    x1_dot = x2
    x2_dot = [g sin x1 - m l a x2^2 sin(2 x1) / 2 - a cos x1 (u - f_c)] / (4l/3 - m l a cos^2 x1)
    x3_dot = x4
    x4_dot = [-m a g sin(2 x1) / 2 + (4/3) a m l x2^2 sin x1 + (4a/3)(u - f_c)] / (4/3 - m a cos^2 x1)

(1.79) is the same model arranged for control design. ``energy``, conserved when mu_c = 0 and u = 0:
1/2 (M + m) x_dot^2 + m l cos(theta) x_dot theta_dot + 1/2 (4/3) m l^2 theta_dot^2 + m g l cos(theta).

Parameters
The book gives no numbers. The masses, half-length and gravity are those of the classic cart-pole
benchmark (Barto, Sutton & Anderson 1983):
    m = 0.1 kg: stick mass; Barto, Sutton & Anderson (1983)
    M = 1 kg: cart mass; Barto, Sutton & Anderson (1983)
    l = 0.5 m: half the stick length; Barto, Sutton & Anderson (1983)
    mu_c = 1 N: Coulomb friction force on the cart; chosen: their cart friction (0.0005 N) is too small to
        see, while 1 N is visible: a cart coasting at 1 m/s stops in 1.1 s
    g = 9.8 m/s^2: gravity; Barto, Sutton & Anderson (1983)
The preset ``frictionless`` sets mu_c = 0.

MuJoCo
mjcf/cartpole.xml: the body ``cart`` slides on ``slider`` (axis x) under the motor ``u``; the body
``stick``, inside it, turns on ``hinge`` (axis y, so that a positive theta tips the stick toward +x).
``edit_spec`` gives the cart the mass M (its rotational inertia only needs to be valid: it only
translates) and the stick the mass m at (0, 0, l) with the inertia m l^2 / 3 about the two axes across it
and a point mass's about its own axis; it sets the stick geom's length 2l, the friction and the gravity -g
along z. State map: dof_order (1, 0) (MuJoCo's dof 0 is the cart, 1 the stick), so
x = (qpos[1], qvel[1], qpos[0], qvel[0]).

Coulomb friction in MuJoCo is the slide joint's ``frictionloss`` = mu_c, a soft constraint: while the cart
slides its force is exactly mu_c (tests/plants/test_cartpole.py asserts that the constraint is saturated in
every sliding sample of the derivative check), and at rest it sticks like a stiff damper with the time
constant ``solreffriction[0]`` = 2 ms, the shortest that is stable at the 1 ms step (MuJoCo needs >= 2 dt),
and impedance 0.99 (regularisation R ~ 1% of the inverse inertia). The transition therefore smears over a
few time constants. The book's sign(x_dot) has no sticking phase (sign(0) = 0), so the scipy reference is
valid only while the cart slides, and ``linearize`` refuses a state within 1e-5 m/s of x_dot = 0 while
mu_c > 0 (there is no derivative there: linearize the ``frictionless`` preset, friction as a disturbance,
or at a sliding state).

Checks
The generic checks, at the default tolerances, run where the book's model holds, with the cart sliding.
The derivative check draws |x_dot| in [0.5, 3] m/s, either sign (its box otherwise: |theta| <= pi,
|theta_dot| <= 4 rad/s, |x| <= 2 m, |u| <= 20 N). The trajectory and order checks start with the stick
swinging 1.2 rad from hanging and the cart at 4 m/s, x0 = (pi - 1.2, 0, 0, 4) (a stick falling from
upright would amplify every rounding error by e^(4 t) and hide the integrator's order), under
u = mu_c + 2 sin(1.7 t) (trajectory) or the constant u = mu_c (orders, at 0.02 s RK4 and 0.01 s Euler),
which push against the friction so that sign(x_dot) stays +1. Energy: in the preset ``frictionless``.
Its own check, with mu_c > 0: the stop time of the stick transition. A cart coasting at v0 = 1 m/s with
the stick hanging (theta near pi) at the tilt that its deceleration holds steady, tan(pi - theta) =
a mu_c / g, decelerates uniformly: the horizontal momentum (M + m) x_dot + m l cos(theta) theta_dot falls
at the rate mu_c, so the cart stops at t* = (M + m) v0 / mu_c after x* = v0 t* / 2, and then sticks (the
swinging stick pushes with at most about m mu_c / (M + m) < mu_c). MuJoCo's stop must come within 5 time
constants of solreffriction (10 ms) of t*, and |x_dot| stay below 1e-4 v0 afterwards.
"""

import numpy as np

from ..checkspec import CheckResult, CheckSpec
from ..drawspec import DrawSpec
from ..errors import InputError
from ..namespace import array_namespace, stack
from ..params import Param
from ..plant import MujocoPlant, point_inertia


class CartPole(MujocoPlant):
    """Stick balancer (cart-pole) with Coulomb cart friction: Zak, *Systems and Control*, Section 1.7.4.

    Its equations, parameters, MuJoCo model and checks: the docstring of ``dynmodels.plants.cartpole``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "cartpole"
    title = "stick balancer (cart-pole) with Coulomb cart friction"
    section = "Section 1.7.4"
    equations = "(1.62)-(1.79)"
    states = ("theta", "theta_dot", "x", "x_dot")
    inputs = ("u",)
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "theta": ("rad", "0 the stick upright (+z); positive tips its top toward +x, the cart's positive "
                         "direction: counter-clockwise seen from +y (the hinge axis), clockwise in the front "
                         "camera's view from -y"),
        "theta_dot": ("rad/s", "0 at rest; positive: theta increasing"),
        "x": ("m", "cart position; 0 at the track's centre (the world origin); positive toward +x, to the right in "
                   "the front camera's view"),
        "x_dot": ("m/s", "0 at rest; positive: the cart moving toward +x"),
        "u": ("N", "force on the cart along the track; 0 none; positive pushes the cart toward +x"),
    }
    parameters = (
        Param("m", 0.1, "kg", "stick mass", source="Barto, Sutton & Anderson (1983)"),
        Param("M", 1.0, "kg", "cart mass", source="Barto, Sutton & Anderson (1983)"),
        Param("l", 0.5, "m", "half the stick length", source="Barto, Sutton & Anderson (1983)"),
        Param("mu_c", 1.0, "N", "Coulomb friction force on the cart", range="nonnegative",
              source="chosen: visible friction, a 1 m/s coast stops in 1.1 s"),
        Param("g", 9.8, "m/s^2", "gravity", range="nonnegative",
              source="Barto, Sutton & Anderson (1983)"),
    )
    presets = {"frictionless": {"mu_c": 0.0}}
    dof_order = (1, 0)  # MuJoCo dofs: 0 cart slider, 1 stick hinge
    default_x0 = (0.1, 0.0, 0.0, 0.0)

    def edit_spec(self, spec):
        p = self.params
        m, M, l = p["m"], p["M"], p["l"]
        cart = spec.body("cart")
        cart.mass, cart.inertia = M, [0.01 * M, 0.02 * M, 0.02 * M]  # only translates: any inertia
        stick = spec.body("stick")
        i = m * l * l / 3
        stick.ipos, stick.mass, stick.inertia = [0, 0, l], m, [i, i, point_inertia(m)[0]]
        spec.geom("stick").fromto = [0, 0, 0, 0, 0, 2 * l]
        spec.joint("slider").frictionloss = p["mu_c"]
        spec.option.gravity = [0, 0, -p["g"]]

    def f(self, t, x, u):
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        p = self.params
        m, M, l, g, mu_c = p["m"], p["M"], p["l"], p["g"], p["mu_c"]
        a = 1.0 / (m + M)  # the a of (1.74)
        x1, x2, _, x4 = x  # theta, theta_dot, x, x_dot
        s, c = xp.sin(x1), xp.cos(x1)
        f_c = mu_c * xp.sign(x4)  # (1.62); its derivative is 0 away from x_dot = 0 (check_linearizable)
        x1_dot = x2  # (1.78), first row
        x2_dot = ((g * s - m * l * a * x2**2 * xp.sin(2 * x1) / 2 - a * c * (u[0] - f_c))  # (1.78), second row
                  / (4 * l / 3 - m * l * a * c**2))
        x3_dot = x4  # (1.78), third row
        x4_dot = ((-m * a * g * xp.sin(2 * x1) / 2 + 4 / 3 * a * m * l * x2**2 * s
                   + 4 * a / 3 * (u[0] - f_c))  # (1.78), fourth row
                  / (4 / 3 - m * a * c**2))
        return stack(xp, [x1_dot, x2_dot, x3_dot, x4_dot])

    def energy(self, x):
        p = self.params
        m, M, l, g = p["m"], p["M"], p["l"], p["g"]
        th, w, _, v = x
        return (0.5 * (M + m) * v**2 + m * l * np.cos(th) * v * w + 0.5 * (4 / 3) * m * l**2 * w**2
                + m * g * l * np.cos(th))

    def check_linearizable(self, x, u) -> None:
        if self.params["mu_c"] > 0 and abs(float(x[3])) < 1e-5:
            raise InputError("cartpole: the Coulomb friction mu_c sign(x_dot) has no derivative at x_dot = 0; "
                             "linearize the 'frictionless' preset (friction as a disturbance) or at a sliding "
                             "state")


# Seven-segment digits for the rail's metre labels (CartPoleDrawSpec.labels): each digit's lit segments,
# a top, b top right, c bottom right, d bottom, e bottom left, f top left, g middle
SEGMENTS = {"0": "abcdef", "1": "bc", "2": "abdeg", "3": "abcdg", "4": "bcfg", "5": "acdfg", "6": "acdefg",
            "7": "abc", "8": "abcdefg", "9": "abcdfg", "-": "g"}
# each segment's ends in a digit's cell, (across, up) in units of its width (1) and height (2)
SEGMENT_ENDS = {"a": ((0, 2), (1, 2)), "b": ((1, 2), (1, 1)), "c": ((1, 1), (1, 0)), "d": ((0, 0), (1, 0)),
                "e": ((0, 0), (0, 1)), "f": ((0, 1), (0, 2)), "g": ((0, 1), (1, 1))}


class CartPoleDrawSpec(DrawSpec):
    """What the cart-pole's videos draw besides its geoms (dynmodels.drawspec): drawing only, read from the
    state; the physics is the MJCF's."""

    plant_class = CartPole
    video_camera = "track"  # videos: the cart drives metres away; this camera follows it
    link_radius = 0.05  # the arrow 2.5 cm wide, for a cart 0.4 m long
    arrow_length = 1.5  # m, the arrow at the check box's full u (20 N): inside the tracking camera's view
    arrow_front = 0.0  # y of the arrow: the cart's middle plane, outside the cart, beside its leading face
    label_every = 5  # metres between the rail's labelled marks (the MJCF's tick5 marks)
    label_top = -0.14  # z of the labels' top: just under the rail, beside the long marks, against the sky
    label_gap = 0.14  # m from a long mark to its label's left edge: at 0.05 the mark read as a digit ("|0" as 10)
    digit_width = 0.065  # m; a digit is twice as high, its segments rods of digit_stroke
    digit_stroke = 0.012
    touching = (("cart", "rail"),)  # the cart rides its rail over the whole run
    # the rail and its metre marks: 100 m and 43 marks, most of them out of the tracking camera's view
    unframed = ("rail", "tick*")
    ghost_label = "stick"  # the stick's swing is where the book's model and MuJoCo's could part

    def links(self, model, data):
        """The control force u on the cart ((1.62): along the track) as an arrow from the middle of the
        cart's face on the side it pushes towards (+x for u > 0), outward, ``arrow_length`` at the check box's
        full u: outside the cart, so it never hides in it; and the rail's metre labels (``labels``)."""
        cart = data.body("cart").xpos
        u = data.ctrl[model.actuator("u").id]
        half = model.geom_size[model.geom("cart").id][0]
        point = np.array([cart[0] + np.sign(u) * half, self.arrow_front, cart[2]])
        arrow = self.input_arrow(point, (1.0, 0.0, 0.0), u, CartPoleCheck.input_box[0], self.arrow_length)
        return [arrow, *self.labels(model, data)]

    def labels(self, model, data) -> list:
        """The metres of the rail's long marks (every ``label_every`` m) as seven-segment digits of rods, in the
        marks' plane (y = 0), right of each mark under the rail: only those wholly inside the video camera's
        view (a 4:3 frame), so that the tracking camera shows the distance the cart has driven."""
        cam = model.camera(self.video_camera).id
        eye, right = data.cam_xpos[cam], data.cam_xmat[cam].reshape(3, 3)[:, 0]
        forward = -data.cam_xmat[cam].reshape(3, 3)[:, 2]
        half_width = np.tan(np.radians(model.cam_fovy[cam]) / 2) * 4 / 3  # per metre of depth
        rgba = tuple(model.mat_rgba[model.material("dark").id])
        kind = ("rod", self.digit_stroke, rgba)
        w, gap = self.digit_width, 0.5 * self.digit_width
        out = []
        for mark in range(-2, 41):
            if mark % self.label_every:
                continue
            text = str(mark)
            span = len(text) * w + (len(text) - 1) * gap
            left = mark + self.label_gap
            ends = [np.array([left - self.digit_stroke, 0, self.label_top]),
                    np.array([left + span + self.digit_stroke, 0, self.label_top])]
            if any(abs((e - eye) @ right) > 0.98 * half_width * ((e - eye) @ forward) for e in ends):  # a margin
                continue
            for i, char in enumerate(text):
                x0 = left + i * (w + gap)
                for seg in SEGMENTS[char]:
                    (a1, b1), (a2, b2) = SEGMENT_ENDS[seg]
                    out.append((kind, np.array([x0 + a1 * w, 0.0, self.label_top - (2 - b1) * w]),
                                np.array([x0 + a2 * w, 0.0, self.label_top - (2 - b2) * w])))
        return out


class CartPoleCheck(CheckSpec):
    """How the cross-check exercises the cart-pole."""

    plant_class = CartPole
    state_box = (np.pi, 4.0, 2.0, 3.0)
    input_box = (20.0,)
    energy_preset = "frictionless"
    convergence_dt = {"rk4": 0.02, "euler": 0.01}

    def sample(self, rng, n):
        """Derivative-check states in which the cart slides (|x_dot| in [0.5, 3] m/s)."""
        x, u = super().sample(rng, n)
        x[:, 3] = rng.choice([-1.0, 1.0], n) * rng.uniform(0.5, 3.0, n)
        return x, u

    def x0(self):
        # The stick swings +-1.2 rad about hanging while the cart slides at ~4 m/s. (A stick falling from
        # upright amplifies every rounding error by e^(4 t) and hides the integrator's order.)
        return np.array([np.pi - 1.2, 0.0, 0.0, 4.0])

    def input(self, t):
        # mu_c pushes against the friction so the cart keeps sliding: the book's sign(x_dot) stays +1.
        return self.plant.params["mu_c"] + 2.0 * np.sin(1.7 * t[:-1, None])

    def convergence_input(self):
        return np.array([self.plant.params["mu_c"]])  # balances the friction: the cart slides at ~4 m/s

    def extra_checks(self):
        return [_stop_check(self.plant)] if self.plant.params["mu_c"] > 0 else []  # frictionless: no stick


def _stop_check(plant):
    """The stick transition: a cart coasting to rest, against the analytic stop time.

    The stick hangs (theta near pi) at the tilt that the cart's deceleration holds steady,
    tan(pi - theta) = a mu_c / g. Then the whole machine decelerates uniformly: horizontal momentum
    (M + m) x_dot + m l cos(theta) theta_dot falls at the rate mu_c, so the cart stops at
    t* = (M + m) v0 / mu_c after x* = v0 t* / 2, and then sticks: the swinging stick pushes with at most
    about m mu_c / (M + m) < mu_c.
    """
    p = plant.params
    m, M, g, mu = p["m"], p["M"], p["g"], p["mu_c"]
    a, v0 = 1.0 / (m + M), 1.0
    theta_e = np.pi - np.arctan(a * mu / g)
    t_star = (M + m) * v0 / mu
    run = plant.simulate(x0=[theta_e, 0.0, 0.0, v0], t_final=round(t_star + 1.0, 2))
    v = run["x_dot"]
    tc = plant.spec.joint("slider").solref_friction[0]
    tol = 5 * tc  # the soft stick smears the stop over a few time constants of solreffriction
    at_rest = np.abs(v) <= 1e-5 * v0
    t_stop = float(run.t[np.argmax(at_rest)]) if at_rest.any() else float("inf")
    creep = float(np.abs(v[run.t >= t_stop + tol]).max()) if at_rest.any() else float("inf")
    err = abs(t_stop - t_star)
    passed = bool(err <= tol and creep <= 1e-4 * v0)
    return CheckResult(plant.name, "stop time", "(1.62)", float(err), float(tol), passed, None,
                       f"t_stop {t_stop:.5f} s vs (M+m) v0/mu_c = {t_star:.5f} s; x {run['x'][-1]:.5f} m vs "
                       f"{v0 * t_star / 2:.5f} m; max |x_dot| after stop {creep:.2e} m/s")
