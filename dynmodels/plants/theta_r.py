"""The theta-r robot arm, Zak, *Systems and Control*, Example 1.3 (Figs. 1.8, 1.9), eq. (1.33).

Equations
An arm turns in a vertical plane about a hub; theta is measured from the horizontal x axis, gravity acts
along -y. A lumped mass m1 (the outer cylinder) sits at the fixed radius r1, the load m2 at the end of a
telescoping piston at the variable radius r. Inputs: the hub torque u1 = T_theta and the radial force
u2 = F_r. From K = 1/2 m1 r1^2 theta_dot^2 + 1/2 m2 (r_dot^2 + r^2 theta_dot^2) and
U = (m1 r1 + m2 r) g sin(theta) (``energy`` is K + U), Lagrange gives, with z = (theta, theta_dot, r, r_dot),
eq. (1.33):

    z1_dot = z2
    z2_dot = (-2 m2 z2 z3 z4 - g cos(z1) (m1 r1 + m2 z3) + u1) / (m1 r1^2 + m2 z3^2)
    z3_dot = z4
    z4_dot = z2^2 z3 - g sin(z1) + u2 / m2

Parameters
    m1 = 10 kg: lumped arm mass; book, Example 1.3
    r1 = 1 m: radius of the lumped mass; book, Example 1.3
    m2 = 3 kg: load mass; book, Example 1.3
    g = 10 m/s^2: gravity; book, Example 1.3

MuJoCo
mjcf/theta_r.xml draws the book's plane as MuJoCo's x-z plane: theta turns +x toward +z, and the gravity
is -g along z. The body ``arm`` turns on the hinge ``theta`` (axis -y, so that a positive theta lifts +x
toward +z) and carries m1 as a point mass (dynmodels.plant.point_inertia) at (r1, 0, 0); the body
``load``, inside it, slides on ``r`` along the arm and carries m2 as a point mass at the slide's origin, so
the joint's coordinate is the radius r itself. The motors ``T_theta`` and ``F_r`` drive the two joints.
``edit_spec`` sets m1 and r1 (with the cylinder and m1 geoms), m2 and g. State map: dof_order (0, 1), that
is (qpos[0], qvel[0], qpos[1], qvel[1]) = (theta, theta_dot, r, r_dot).

Checks
Open loop the arm falls and the load is flung outward, so the trajectory check runs a feedback law
instead: gravity compensation plus a PD law to a moving target (theta_ref = 0.5 + 1.2 sin(0.8 t),
r_ref = 1 + 0.5 sin(1.1 t + 1)), so that its 10 s stay bounded and nonlinear. The derivative check's box:
|theta| <= pi, |theta_dot| <= 3 rad/s, |r| <= 2 m, |r_dot| <= 2 m/s, |T_theta| <= 150 N m, |F_r| <= 60 N.
energy_tol = 1e-7 instead of the default 1e-8: with u = 0 the energy run flings the load outward at up to
50 m/s, and RK4's drift at the 5 ms step is ~2e-8. The other tolerances are the defaults.
"""

import numpy as np

from ..checkspec import CheckSpec
from ..drawspec import DrawSpec
from ..namespace import array_namespace, stack
from ..params import Param
from ..plant import MujocoPlant, point_inertia


class ThetaR(MujocoPlant):
    """Theta-r robot arm: Zak, *Systems and Control*, Example 1.3.

    Its equations, parameters, MuJoCo model and checks: the docstring of ``dynmodels.plants.theta_r``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "theta_r"
    title = "theta-r robot arm"
    section = "Example 1.3"
    equations = "(1.33)"
    states = ("theta", "theta_dot", "r", "r_dot")
    inputs = ("T_theta", "F_r")
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "theta": ("rad", "arm angle; 0 horizontal, along +x; positive lifts the arm toward +z (up): "
                         "counter-clockwise in the front camera's view from -y (the hinge axis is -y)"),
        "theta_dot": ("rad/s", "0 at rest; positive: theta increasing, the arm rising"),
        "r": ("m", "the load's distance from the hub along the arm; 0 at the hub; positive outward"),
        "r_dot": ("m/s", "0 at rest; positive: the piston extending"),
        "T_theta": ("N m", "hub torque; 0 none (gravity then pulls the arm down); positive drives theta positive, "
                           "lifting the arm"),
        "F_r": ("N", "radial force on the load; 0 none; positive pushes it outward, r increasing"),
    }
    parameters = (
        Param("m1", 10.0, "kg", "lumped arm mass"),
        Param("r1", 1.0, "m", "radius of the lumped mass"),
        Param("m2", 3.0, "kg", "load mass"),
        Param("g", 10.0, "m/s^2", "gravity", range="nonnegative"),
    )
    dof_order = (0, 1)
    default_x0 = (0.5, 0.0, 1.0, 0.0)

    def edit_spec(self, spec):
        p = self.params
        arm = spec.body("arm")
        arm.ipos, arm.mass, arm.inertia = [p["r1"], 0, 0], p["m1"], point_inertia(p["m1"])
        spec.geom("cylinder").fromto = [0, 0, 0, p["r1"], 0, 0]
        spec.geom("m1").pos = [p["r1"], 0, 0]
        load = spec.body("load")
        load.mass, load.inertia = p["m2"], point_inertia(p["m2"])
        spec.option.gravity = [0, 0, -p["g"]]

    def f(self, t, x, u):
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        p = self.params
        m1, r1, m2, g = p["m1"], p["r1"], p["m2"], p["g"]
        z1, z2, z3, z4 = x  # theta, theta_dot, r, r_dot
        u1, u2 = u  # T_theta, F_r
        z1_dot = z2  # (1.33), first row
        z2_dot = ((-2 * m2 * z2 * z3 * z4 - g * xp.cos(z1) * (m1 * r1 + m2 * z3) + u1)  # (1.33), second row
                  / (m1 * r1**2 + m2 * z3**2))
        z3_dot = z4  # (1.33), third row
        z4_dot = z2**2 * z3 - g * xp.sin(z1) + u2 / m2  # (1.33), fourth row
        return stack(xp, [z1_dot, z2_dot, z3_dot, z4_dot])

    def energy(self, x):
        p = self.params
        m1, r1, m2, g = p["m1"], p["r1"], p["m2"], p["g"]
        theta, w, r, v = x
        return (0.5 * m1 * r1**2 * w**2 + 0.5 * m2 * (v**2 + r**2 * w**2)
                + (m1 * r1 + m2 * r) * g * np.sin(theta))


class ThetaRDrawSpec(DrawSpec):
    """What the theta-r robot's videos draw besides its geoms (dynmodels.drawspec): drawing only, read from
    the state; the physics is the MJCF's."""

    plant_class = ThetaR
    link_radius = 0.06  # the arrows 3 cm wide, for an arm 1 to 2 m long
    arrow_length = 0.8  # m, an arrow at its check box's full input (T_theta 150 N m, F_r 60 N)
    arrow_front = -0.2  # y of the arrows: in front of the masses (radius 0.13 and 0.1), towards the cameras
    # the load's piston telescopes out of the arm's cylinder over the whole gallery run (mjcf/theta_r.xml);
    # the load rides its piston
    touching = (("piston", "cylinder"), ("m2", "piston"))
    ghost_label = "m2"  # the load: where r and theta both show

    def legend(self):
        """Which ball is which: m1 (blue, the arm's colour) fixed at r1 on the arm's cylinder, the load m2
        (red) at the variable radius r on its piston (Example 1.3, Fig. 1.8)."""
        return [(f"m1, fixed at r1 = {self.plant.params['r1']:g} m", self.material_rgb("self")),
                ("m2, the load, at r", self.material_rgb("effector"))]

    def links(self, model, data):
        """The two inputs of (1.33) where they act: the hub torque T_theta as the push it gives the arm at the
        lumped mass m1 (radius r1), an arrow across the arm towards increasing theta for T_theta > 0; the
        radial force F_r on the load m2, an arrow along the arm, outward for F_r > 0. Each from its mass's
        centre, ``arrow_length`` at its check box's full input, moved towards the camera."""
        hinge = model.joint("theta").id
        radial = data.xmat[model.body("arm").id].reshape(3, 3)[:, 0]  # the arm's x axis: (cos, 0, sin) theta
        tangent = np.cross(data.xaxis[hinge], radial)  # axis x radius: where theta grows
        full_T, full_F = ThetaRCheck.input_box
        out = []
        for geom, direction, actuator, full in (("m1", tangent, "T_theta", full_T), ("m2", radial, "F_r", full_F)):
            centre = data.geom(geom).xpos
            point = np.array([centre[0], self.arrow_front, centre[2]])
            out.append(self.input_arrow(point, direction, data.ctrl[model.actuator(actuator).id], full,
                                        self.arrow_length))
        return out


class ThetaRCheck(CheckSpec):
    """How the cross-check exercises the theta r plant (dynmodels.checkspec)."""

    plant_class = ThetaR
    state_box = (np.pi, 3.0, 2.0, 2.0)
    input_box = (150.0, 60.0)
    energy_tol = 1e-7  # u = 0 flings the load outward at up to 50 m/s: RK4's drift at dt = 5 ms is ~2e-8

    def input(self, t):
        # Open-loop the arm falls and the load is flung outward; the check instead runs a feedback law
        # (gravity compensation + PD to a moving target) so that 10 s stay bounded and nonlinear.
        p = self.plant.params
        m1, r1, m2, g = p["m1"], p["r1"], p["m2"], p["g"]

        def u(t, x):
            theta, w, r, v = x
            th_ref, r_ref = 0.5 + 1.2 * np.sin(0.8 * t), 1.0 + 0.5 * np.sin(1.1 * t + 1)
            torque = (g * np.cos(theta) * (m1 * r1 + m2 * r)
                      + (m1 * r1**2 + m2 * r**2) * (-9 * (theta - th_ref) - 4 * w))
            force = m2 * (g * np.sin(theta) - w**2 * r) + m2 * (-16 * (r - r_ref) - 6 * v)
            return np.array([torque, force])

        return u
