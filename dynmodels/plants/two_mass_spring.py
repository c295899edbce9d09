"""Two carts joined by a spring, Zak, *Systems and Control*, Exercise 1.8 (Fig. 1.31).

Equations
The exercise's equations are unnumbered in the book (the registry cites Ex. 1.8). Two carts of mass m1
and m2 on a frictionless surface are joined by a spring k; the force u acts on cart 1; the positions are
measured from the unstretched spring. State (x1, x1_dot, x2, x2_dot), output y = x2:

    m1 x1_ddot = u - k (x1 - x2)
    m2 x2_ddot = k (x1 - x2)

``energy``, 1/2 (m1 x1_dot^2 + m2 x2_dot^2 + k (x1 - x2)^2), is conserved at u = 0.

Parameters
    m1 = 1 kg: mass of cart 1 (pushed); book, Exercise 1.8
    m2 = 1 kg: mass of cart 2; book, Exercise 1.8
    k = 1 N/m: spring stiffness; the book gives none: Wie & Bernstein (1992) benchmark, nominal, the
        nominal value of the same two-cart problem as the ACC robust-control benchmark
The benchmark's k ranges over [0.5, 2]: the presets ``k_low`` (k = 0.5) and ``k_high`` (k = 2) are its
ends.

MuJoCo
mjcf/two_mass_spring.xml: the bodies ``cart1`` and ``cart2`` slide on ``x1`` and ``x2`` (axis x) with the
masses m1 and m2 (a cart only slides: its rotational inertia only needs to be valid); the spring is the
fixed tendon ``spring`` of length x1 - x2 with the stiffness k and spring length 0; the motor ``u`` pushes
cart 1. ``edit_spec`` sets m1, m2 and k. State map: dof_order (0, 1), that is
(qpos[0], qvel[0], qpos[1], qvel[1]).

Checks
The generic checks at the default tolerances, energy at the default parameters (nothing dissipates).
The check runs start from x0 = (0.5, 0, 0, 0), the spring stretched 0.5 m; the order checks run 10 s at
0.1 s (RK4) and 0.01 s (Euler). The derivative check's box: |x1|, |x2| <= 2 m, |x1_dot|, |x2_dot| <= 2 m/s,
|u| <= 2 N.
"""

import numpy as np

from ..checkspec import CheckSpec
from ..drawspec import DrawSpec
from ..namespace import array_namespace, stack
from ..params import Param
from ..plant import MujocoPlant


class TwoMassSpring(MujocoPlant):
    """Two carts joined by a spring: Zak, *Systems and Control*, Exercise 1.8.

    Its equations, parameters, MuJoCo model and checks: the docstring of ``dynmodels.plants.two_mass_spring``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "two_mass_spring"
    title = "two carts joined by a spring"
    section = "Exercise 1.8"
    equations = "Ex. 1.8"
    states = ("x1", "x1_dot", "x2", "x2_dot")
    inputs = ("u",)
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "x1": ("m", "cart 1's displacement (the left cart, drawn at x = -0.5 m); 0 its rest position, with x2 = 0 "
                    "the spring unstretched (its length x1 - x2 = 0); positive toward +x, toward cart 2"),
        "x1_dot": ("m/s", "0 at rest; positive: cart 1 moving toward +x"),
        "x2": ("m", "cart 2's displacement, the output (the right cart, drawn at x = +0.5 m); 0 its rest position; "
                    "positive toward +x, away from cart 1"),
        "x2_dot": ("m/s", "0 at rest; positive: cart 2 moving toward +x"),
        "u": ("N", "force on cart 1; 0 none; positive pushes it toward +x, toward cart 2"),
    }
    outputs = ("x2",)
    parameters = (
        Param("m1", 1.0, "kg", "mass of cart 1 (pushed)"),
        Param("m2", 1.0, "kg", "mass of cart 2"),
        Param("k", 1.0, "N/m", "spring stiffness", source="Wie & Bernstein (1992) benchmark, nominal"),
    )
    presets = {"k_low": {"k": 0.5}, "k_high": {"k": 2.0}}
    dof_order = (0, 1)
    default_x0 = (0.0, 0.0, 0.0, 0.0)
    linear = True  # Ex. 1.8 is linear: x_dot = A x + B u

    def edit_spec(self, spec):
        p = self.params
        spec.body("cart1").mass = p["m1"]
        spec.body("cart2").mass = p["m2"]
        spec.tendon("spring").stiffness[0] = p["k"]

    def f(self, t, x, u):
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        m1, m2, k = self.params["m1"], self.params["m2"], self.params["k"]
        x1, x1_dot, x2, x2_dot = x
        stretch = k * (x1 - x2)  # the spring's force k (x1 - x2)
        x1_ddot = (u[0] - stretch) / m1  # Ex. 1.8: m1 x1_ddot = u - k (x1 - x2)
        x2_ddot = stretch / m2  # Ex. 1.8: m2 x2_ddot = k (x1 - x2)
        return stack(xp, [x1_dot, x1_ddot, x2_dot, x2_ddot])

    def energy(self, x):
        p = self.params
        return 0.5 * (p["m1"] * x[1] ** 2 + p["m2"] * x[3] ** 2 + p["k"] * (x[0] - x[2]) ** 2)


class TwoMassSpringDrawSpec(DrawSpec):
    """What the two-mass-spring's videos draw besides its geoms (dynmodels.drawspec): drawing only, read
    from the state; the physics is the MJCF's."""

    plant_class = TwoMassSpring
    arrow_length = 0.7  # m, the arrow at the check box's full u (2 N): in the frame beside the carts
    video_camera = "track"  # videos: the carts drift off (the rigid-body mode); this camera follows them
    arrow_front = -0.13  # y of the arrow: on cart 1's face towards the cameras (the cart's is at -0.1)
    touching = (("cart1", "floor"), ("cart2", "floor"))  # both carts on their track over the whole run
    unframed = ("floor",)  # the track: longer than the tracking camera's view
    ghost_label = "cart2"  # the far cart: the spring's and the force's effect shows last there

    def links(self, model, data):
        """The spring k between the carts' hooks (drawn; the fixed tendon "spring" of the MJCF is the physics),
        and the force u on cart 1 (Ex. 1.8) as an arrow from its centre, towards +x for u > 0,
        ``arrow_length`` at the check box's full u, drawn on the cart's front face."""
        centre = data.body("cart1").xpos
        u = data.ctrl[model.actuator("u").id]
        arrow = self.input_arrow((centre[0], self.arrow_front, centre[2]), (1.0, 0.0, 0.0), u,
                                 TwoMassSpringCheck.input_box[0], self.arrow_length)
        return [("spring", data.site("hook1").xpos.copy(), data.site("hook2").xpos.copy()), arrow]


class TwoMassSpringCheck(CheckSpec):
    """How the cross-check exercises the two mass spring plant (dynmodels.checkspec)."""

    plant_class = TwoMassSpring
    state_box = (2.0, 2.0, 2.0, 2.0)
    input_box = (2.0,)
    convergence_dt = {"rk4": 0.1, "euler": 0.01}
    convergence_t_final = 10.0

    def x0(self):
        return np.array([0.5, 0.0, 0.0, 0.0])
