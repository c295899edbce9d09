"""Simple pendulum, Zak, *Systems and Control*, Example 1.2 (Fig. 1.7).

Equations
A point mass M on a massless rod of length l swings under gravity g; theta is the angle from the downward
vertical. The book's Lagrangian is K - U with K = 1/2 M l^2 theta_dot^2 and U = M g l (1 - cos theta); its
equation of motion, M l^2 theta_ddot = -M g l sin(theta), is unnumbered (the registry cites Ex. 1.2).
dynmodels adds a hub torque u for control (u = 0 is the book's model). With the state (theta, theta_dot):

    d/dt theta     = theta_dot
    d/dt theta_dot = -(g / l) sin(theta) + u / (M l^2)

With the book's numbers theta_ddot = -5 sin(theta), K = 6 theta_dot^2 and U = 60 (1 - cos theta)
(``energy`` is K + U).

Parameters
    M = 3 kg: bob mass; book, Example 1.2 (Fig. 1.7)
    l = 2 m: rod length; book, Example 1.2 (Fig. 1.7)
    g = 10 m/s^2: gravity; book, Example 1.2 (the book rounds g to 10)

MuJoCo
mjcf/pendulum.xml is one body, ``pole``, on the hinge ``hinge`` (axis y), driven by the motor ``u``.
``edit_spec`` puts the book's point mass at (0, 0, -l): mass M with the inertia of
dynmodels.plant.point_inertia (a 1 um sphere, so MuJoCo's inertia about the hinge is M l^2 to better than
1e-12 relative); it moves the rod and bob geoms to match (they carry no mass: the compiler's
inertiafromgeom is off) and sets the gravity -g along z. State map: the default one, qpos = theta,
qvel = theta_dot.

Checks
Only the generic ones, every tolerance the default: derivatives (1e-9), trajectory (1e-6), the RK4 and
semi-implicit Euler orders (at 0.04 s and 0.01 s over 5 s), and energy (1e-8) at the default parameters,
since nothing dissipates. The derivative check draws states over a whole swing (|theta| <= pi,
|theta_dot| <= 4 rad/s) and hub torques up to 40 N m (M g l = 60 N m); the trajectory check's input is the
generic sine at half that amplitude.
"""

import numpy as np

from ..checkspec import CheckSpec
from ..drawspec import DrawSpec
from ..namespace import array_namespace, stack
from ..params import Param
from ..plant import MujocoPlant, point_inertia


class Pendulum(MujocoPlant):
    """Simple pendulum: Zak, *Systems and Control*, Example 1.2.

    Its equations, parameters, MuJoCo model and checks: the docstring of ``dynmodels.plants.pendulum``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "pendulum"
    title = "simple pendulum"
    section = "Example 1.2"
    equations = "Ex. 1.2"
    states = ("theta", "theta_dot")
    inputs = ("u",)
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "theta": ("rad", "0 hanging straight down; positive counter-clockwise seen from +y (the hinge axis): the "
                         "bob swings toward -x, to the left in the front camera's view from -y"),
        "theta_dot": ("rad/s", "0 at rest; positive: theta increasing"),
        "u": ("N m", "hub torque about the hinge axis +y; 0 the book's model; positive drives theta positive"),
    }
    parameters = (
        Param("M", 3.0, "kg", "bob mass"),
        Param("l", 2.0, "m", "rod length"),
        Param("g", 10.0, "m/s^2", "gravity", range="nonnegative"),
    )
    default_x0 = (1.0, 0.0)

    def edit_spec(self, spec):
        M, l, g = self.params["M"], self.params["l"], self.params["g"]
        pole = spec.body("pole")
        pole.ipos, pole.mass, pole.inertia = [0, 0, -l], M, point_inertia(M)
        spec.geom("rod").fromto = [0, 0, 0, 0, 0, -l]
        spec.geom("bob").pos = [0, 0, -l]
        spec.option.gravity = [0, 0, -g]

    def f(self, t, x, u):
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        M, l, g = self.params["M"], self.params["l"], self.params["g"]
        theta, theta_dot = x
        theta_ddot = -g / l * xp.sin(theta) + u[0] / (M * l * l)  # Ex. 1.2, plus the hub torque u
        return stack(xp, [theta_dot, theta_ddot])

    def energy(self, x):
        M, l, g = self.params["M"], self.params["l"], self.params["g"]
        return 0.5 * M * l * l * x[1] ** 2 + M * g * l * (1 - np.cos(x[0]))


class PendulumDrawSpec(DrawSpec):
    """What the pendulum's videos draw besides its geoms (dynmodels.drawspec): drawing only, read from the
    state; the physics is the MJCF's."""

    plant_class = Pendulum
    ghost_label = "bob"
    link_radius = 0.06  # the arrow 3 cm wide, as the rod, for a pendulum 2 m long
    arrow_length = 2.0  # m, the arrow at the check box's full u (40 N m): as long as the rod
    arrow_front = -0.2  # y of the arrow: in front of the bob (radius 0.15), towards the cameras

    def links(self, model, data):
        """The hub torque u (Ex. 1.2 plus the control input) as the push it gives the bob: an arrow from the
        bob's centre along the tangent of its circle, towards increasing theta for u > 0 (its length
        ``arrow_length`` at the check box's full u, moved towards the camera so the bob does not hide it)."""
        hinge = model.joint("hinge").id
        bob = data.geom("bob").xpos
        tangent = np.cross(data.xaxis[hinge], bob - data.xanchor[hinge])  # axis x radius: where theta grows
        point = np.array([bob[0], self.arrow_front, bob[2]])
        u = data.ctrl[model.actuator("u").id]
        return [self.input_arrow(point, tangent / np.linalg.norm(tangent), u, PendulumCheck.input_box[0],
                                 self.arrow_length)]


class PendulumCheck(CheckSpec):
    """How the cross-check exercises the pendulum plant (dynmodels.checkspec)."""

    plant_class = Pendulum
    state_box = (np.pi, 4.0)
    input_box = (40.0,)
