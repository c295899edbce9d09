"""Mass, spring and damper, Zak, *Systems and Control*, Exercise 1.9 (Fig. 1.32).

Equations
The exercise's equation is unnumbered in the book (the registry cites Ex. 1.9). A mass M on a spring K
and a damper B is pushed by the force F; x is measured from the spring's rest position. State
(x, x_dot):

    M x_ddot + B x_dot + K x = F

``energy``, 1/2 (M x_dot^2 + K x^2), is conserved when B = 0 and F = 0.

Parameters
The book gives no numbers. Chosen, a lightly damped lab oscillator (natural frequency 10 rad/s = 1.6 Hz,
damping ratio 0.1):
    M = 1 kg: mass; chosen (the oscillator)
    B = 2 N s/m: damping; chosen (the oscillator)
    K = 100 N/m: stiffness; chosen (the oscillator)
The preset ``undamped`` sets B = 0.

MuJoCo
mjcf/mass_spring_damper.xml: the body ``mass`` slides on ``x`` (axis x) with the mass M (it only slides:
its rotational inertia only needs to be valid); the joint's stiffness is K and its damping B, and the
motor ``F`` pushes it. ``edit_spec`` sets M, K and B. State map: the default one, qpos = x, qvel = x_dot.

Checks
The generic checks at the default tolerances; energy in the preset ``undamped``. The check runs start
from the default x0 = (0.1, 0), released 0.1 m from rest; the order checks run 4 s at 16 ms (RK4) and
2 ms (Euler). The derivative check's box: |x| <= 0.5 m, |x_dot| <= 5 m/s, |F| <= 50 N.
"""


from ..checkspec import CheckSpec
from ..drawspec import DrawSpec
from ..namespace import array_namespace, stack
from ..params import Param
from ..plant import MujocoPlant

_CHOSEN = "chosen: a lightly damped lab oscillator, w_n = 10 rad/s, zeta = 0.1"


class MassSpringDamper(MujocoPlant):
    """Mass-spring-damper: Zak, *Systems and Control*, Exercise 1.9.

    Its equations, parameters, MuJoCo model and checks: the docstring of ``dynmodels.plants.mass_spring_damper``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "mass_spring_damper"
    title = "mass-spring-damper"
    section = "Exercise 1.9"
    equations = "Ex. 1.9"
    states = ("x", "x_dot")
    inputs = ("F",)
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "x": ("m", "mass position; 0 the spring's rest position; positive toward +x, to the right in the side "
                   "camera's view"),
        "x_dot": ("m/s", "0 at rest; positive: the mass moving toward +x"),
        "F": ("N", "force on the mass; 0 none; positive pushes it toward +x"),
    }
    parameters = (
        Param("M", 1.0, "kg", "mass", source=_CHOSEN),
        Param("B", 2.0, "N s/m", "damping", range="nonnegative", source=_CHOSEN),
        Param("K", 100.0, "N/m", "stiffness", range="nonnegative", source=_CHOSEN),
    )
    presets = {"undamped": {"B": 0.0}}
    default_x0 = (0.1, 0.0)
    linear = True  # Ex. 1.9 is linear: x_dot = A x + B F

    def edit_spec(self, spec):
        p = self.params
        spec.body("mass").mass = p["M"]
        joint = spec.joint("x")
        joint.stiffness[0], joint.damping[0] = p["K"], p["B"]

    def f(self, t, x, u):
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        M, B, K = self.params["M"], self.params["B"], self.params["K"]
        x1, x2 = x  # x, x_dot
        (F,) = u
        x1_dot = x2  # Ex. 1.9
        x2_dot = (F - B * x2 - K * x1) / M  # Ex. 1.9: M x_ddot + B x_dot + K x = F
        return stack(xp, [x1_dot, x2_dot])

    def energy(self, x):
        p = self.params
        return 0.5 * (p["M"] * x[1] ** 2 + p["K"] * x[0] ** 2)


class MassSpringDamperDrawSpec(DrawSpec):
    """What the mass-spring-damper's videos draw besides its geoms (dynmodels.drawspec): drawing only, read
    from the state; the physics is the MJCF's."""

    plant_class = MassSpringDamper
    arrow_length = 0.5  # m, the arrow at the check box's full F (50 N), which holds the mass 0.5 m out
    arrow_front = -0.13  # y of the arrow: on the mass's face towards the cameras (the mass's is at -0.1)
    touching = (("mass", "floor"),)  # the mass slides on its floor
    unframed = ("floor",)  # the floor the mass slides on: longer than the close view
    ghost_label = "mass"

    def links(self, model, data):
        """The spring K and the damper B from the wall's face to the mass's (drawn; the joint is the physics),
        and the force F (Ex. 1.9) as an arrow from the mass's centre, towards +x for F > 0,
        ``arrow_length`` at the check box's full F, drawn on the mass's front face."""
        wall = model.geom("wall")
        x_wall = model.geom_pos[wall.id][0] + model.geom_size[wall.id][0]
        centre = data.body("mass").xpos
        x_mass = centre[0] - model.geom_size[model.geom("mass").id][0]
        F = data.ctrl[model.actuator("F").id]
        arrow = self.input_arrow((centre[0], self.arrow_front, centre[2]), (1.0, 0.0, 0.0), F,
                                 MassSpringDamperCheck.input_box[0], self.arrow_length)
        return [("spring", (x_wall, 0, 0.04), (x_mass, 0, 0.04)), ("damper", (x_wall, 0, -0.05), (x_mass, 0, -0.05)),
                arrow]


class MassSpringDamperCheck(CheckSpec):
    """How the cross-check exercises the mass spring damper plant (dynmodels.checkspec)."""

    plant_class = MassSpringDamper
    energy_preset = "undamped"
    state_box = (0.5, 5.0)
    input_box = (50.0,)
    convergence_dt = {"rk4": 0.016, "euler": 0.002}
    convergence_t_final = 4.0
