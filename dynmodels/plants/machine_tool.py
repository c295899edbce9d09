"""Machine-tool table drive, Zak, *Systems and Control*, Exercise 1.6 (Figs. 1.28, 1.29, Table 1.5).

Equations
The exercise's equations are unnumbered in the book (the registry cites Ex. 1.6 (Table 1.5)). A motor
(inertia I_m, viscous friction c_m, torque tau_m) turns a lead screw through a gear of ratio N = N1/N2;
the screw twists like a torsional spring k between the gear output N theta_m and the load angle theta_l;
the load has the inertia I_l and the viscous friction c_l:

    I_m theta_m_ddot = tau_m - c_m theta_m_dot - N k (N theta_m - theta_l)
    I_l theta_l_ddot = k (N theta_m - theta_l) - c_l theta_l_dot

State (x1, x2, x3, x4) = (theta_m, theta_m_dot, theta_l, theta_l_dot), input tau_m, output theta_l.
``energy``, 1/2 (I_m theta_m_dot^2 + I_l theta_l_dot^2 + k (N theta_m - theta_l)^2), is conserved when
c_m = c_l = 0 and tau_m = 0.

Parameters
Table 1.5, the defaults exactly:
    I_m = 1e-4 N m s^2/rad: motor inertia; book, Table 1.5
    I_l = 1e-3 N m s^2/rad: load inertia; book, Table 1.5
    c_m = 0.01 N m s/rad: motor viscous friction; book, Table 1.5
    c_l = 0.01 N m s/rad: load viscous friction; book, Table 1.5 (c_m = c_l)
    k = 1 N m/rad: lead-screw torsional stiffness; book, Table 1.5
    N = 0.2: gear ratio N1/N2; book, Table 1.5 (1/5)
The preset ``undamped`` sets c_m = c_l = 0.

MuJoCo
mjcf/machine_tool.xml has no gravity. The bodies ``motor`` and ``load`` turn on the hinges ``theta_m`` and
``theta_l`` (axis x) with the inertias I_m and I_l (``edit_spec`` sets them about every axis: only the
hinge's matters) and the damping c_m and c_l; the motor ``tau_m`` drives theta_m. Gear and screw together
are one fixed tendon, ``screw``, of length N theta_m - theta_l (coefficient N on the motor, -1 on the
load) with the stiffness k and spring length 0, so MuJoCo applies -N k (N theta_m - theta_l) to the motor
and +k (N theta_m - theta_l) to the load. A tendon's joint coefficients are fixed once added, so
``edit_spec`` rebuilds the tendon with the gear ratio. State map: dof_order (0, 1), that is
(qpos[0], qvel[0], qpos[1], qvel[1]).

The other geoms (the motor's mount, the gearbox, the screw's bearing block, the load's wheel, the stripes
that show the rotors' angles), the sites ``screw_in`` and ``screw_out`` and the camera ``drive`` are
drawing only: nothing collides, and inertiafromgeom is off. A video (``MachineToolDrawSpec``) draws the
screw's twist N theta_m - theta_l, the torsional spring of Fig. 1.29, as marks from the gearbox to the load,
their angles linear from the gear end to the load end. The check run's twist is 0.1 rad at the start and at
most 0.005 rad after 0.5 s (about the torque N tau_m it carries, over k): too small to see, so the marks
draw it ``twist_scale`` = 100 times over, the load end at its true theta_l and the gear end at
theta_l + 100 (N theta_m - theta_l). The motor torque tau_m is an arrow tangent to the motor's rim.

Checks
The generic checks, at the default tolerances except energy's. The check runs start with the load turned
0.1 rad against the motor (the screw twisted), x0 = (0, 0, 0.1, 0); the order checks run 2 s at 4 ms
(RK4) and 0.5 ms (Euler). The derivative check's box: |theta_m| <= 10 rad, |theta_m_dot| <= 50 rad/s,
|theta_l| <= 2 rad, |theta_l_dot| <= 10 rad/s, |tau_m| <= 0.05 N m. Energy, in the preset ``undamped``:
energy_tol = 5e-8, because RK4 damps the screw mode, w = sqrt(k (N^2/I_m + 1/I_l)) = 37 rad/s, by
(w dt)^6 / 72 a step: ~1e-8 over 10 s at the 0.5 ms step.
"""

import numpy as np

from ..checkspec import CheckSpec
from ..drawspec import DrawSpec
from ..namespace import array_namespace, stack
from ..params import Param
from ..plant import MujocoPlant


class MachineTool(MujocoPlant):
    """Machine-tool table drive (geared motor, torsional lead screw): Zak, *Systems and Control*, Exercise 1.6.

    Its equations, parameters, MuJoCo model and checks: the docstring of ``dynmodels.plants.machine_tool``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "machine_tool"
    title = "machine-tool table drive (geared motor, torsional lead screw)"
    section = "Exercise 1.6"
    equations = "Ex. 1.6 (Table 1.5)"
    states = ("theta_m", "theta_m_dot", "theta_l", "theta_l_dot")
    inputs = ("tau_m",)
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "theta_m": ("rad", "motor angle; 0 the motor's rest position (its stripe at +z); positive "
                           "counter-clockwise about +x (the shaft axis) seen from +x"),
        "theta_m_dot": ("rad/s", "0 at rest; positive: theta_m increasing"),
        "theta_l": ("rad", "load angle, the output; 0 the load's rest position (its stripe at +z), the screw "
                           "untwisted at theta_m = 0 (its twist is N theta_m - theta_l); positive "
                           "counter-clockwise about +x seen from +x"),
        "theta_l_dot": ("rad/s", "0 at rest; positive: theta_l increasing"),
        "tau_m": ("N m", "motor torque; 0 none; positive drives theta_m positive (and through the gear and screw, "
                         "theta_l)"),
    }
    outputs = ("theta_l",)
    parameters = (
        Param("I_m", 1e-4, "N m s^2/rad", "motor inertia"),
        Param("I_l", 1e-3, "N m s^2/rad", "load inertia"),
        Param("c_m", 0.01, "N m s/rad", "motor viscous friction", range="nonnegative"),
        Param("c_l", 0.01, "N m s/rad", "load viscous friction", range="nonnegative"),
        Param("k", 1.0, "N m/rad", "lead-screw torsional stiffness"),
        Param("N", 0.2, "1", "gear ratio N1/N2"),
    )
    presets = {"undamped": {"c_m": 0.0, "c_l": 0.0}}
    dof_order = (0, 1)
    default_x0 = (0.0, 0.0, 0.0, 0.0)
    linear = True  # Ex. 1.6 is linear: x_dot = A x + B tau_m

    def edit_spec(self, spec):
        p = self.params
        for body, inertia in (("motor", p["I_m"]), ("load", p["I_l"])):
            spec.body(body).inertia = [inertia] * 3  # about the hinge axis; the others only need to be valid
        spec.joint("theta_m").damping[0] = p["c_m"]
        spec.joint("theta_l").damping[0] = p["c_l"]
        # A tendon's joint coefficients are fixed once added, so the screw is rebuilt with the gear ratio.
        old = spec.tendon("screw")
        rgba, width = old.rgba.copy(), old.width
        spec.delete(old)
        screw = spec.add_tendon(name="screw", rgba=rgba, width=width)
        screw.stiffness[0], screw.springlength[:] = p["k"], 0.0
        screw.wrap_joint("theta_m", p["N"])
        screw.wrap_joint("theta_l", -1.0)

    def f(self, t, x, u):
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        I_m, I_l, c_m, c_l, k, N = (self.params[name] for name in ("I_m", "I_l", "c_m", "c_l", "k", "N"))
        x1, x2, x3, x4 = x  # theta_m, theta_m_dot, theta_l, theta_l_dot
        (tau_m,) = u
        twist = k * (N * x1 - x3)  # the screw's torque k (N theta_m - theta_l)
        x1_dot = x2  # Ex. 1.6
        x2_dot = (tau_m - c_m * x2 - N * twist) / I_m  # Ex. 1.6: the motor shaft
        x3_dot = x4  # Ex. 1.6
        x4_dot = (twist - c_l * x4) / I_l  # Ex. 1.6: the load
        return stack(xp, [x1_dot, x2_dot, x3_dot, x4_dot])

    def energy(self, x):
        p = self.params
        tm, wm, tl, wl = x
        return 0.5 * (p["I_m"] * wm**2 + p["I_l"] * wl**2 + p["k"] * (p["N"] * tm - tl) ** 2)


class MachineToolDrawSpec(DrawSpec):
    """What the machine tool's videos draw besides its geoms (dynmodels.drawspec): drawing only, read from
    the state; the physics is the MJCF's."""

    plant_class = MachineTool
    video_camera = "drive"  # from behind the motor's end, above: turns about the screw show
    ghost_label = "load"  # the load wheel: theta_l, the book's output
    link_radius = 0.02  # the torque arrow 1 cm wide, for a drive 0.9 m long
    # The check run's screw twists 0.1 rad at the start and 0.005 rad once it follows the input (k twist is
    # about the torque N tau_m it carries): 0.3 deg is invisible, so the marks draw the twist this many times
    # over, the load end at its true theta_l (the book's output) and the gear end at
    # theta_l + twist_scale (N theta_m - theta_l); 1 draws both ends true.
    twist_scale = 100.0
    marks = 17  # marks along the screw
    mark_reach = 0.06  # m: a mark's tip from the screw's axis
    mark_rgba = (0.98, 0.78, 0.2, 1.0)  # amber, apart from the motor (blue), load (red) and arrow (orange)
    untwisted_rgba = (0.9, 0.92, 0.95, 0.65)  # a faint line where the marks' tips would be without twist
    arrow_length = 0.3  # m, the arrow at the check box's full tau_m (0.05 N m)
    arrow_angle = -0.85  # rad about x from +z: the point of the motor's rim that faces the "drive" camera

    def video_notes(self):
        return [f"screw twist drawn {self.twist_scale:g}x"] if self.twist_scale != 1 else []

    def screw_angles(self, data) -> np.ndarray:
        """The drawn angle of each mark along the screw, gear end first: from theta_l + twist_scale
        (N theta_m - theta_l) to theta_l, linear in between (a uniform shaft under a torque at its ends)."""
        N = self.plant.params["N"]
        theta_m, theta_l = data.joint("theta_m").qpos[0], data.joint("theta_l").qpos[0]
        s = np.linspace(0.0, 1.0, self.marks)  # 0 at the gear, 1 at the load
        return theta_l + self.twist_scale * (1.0 - s) * (N * theta_m - theta_l)

    def links(self, model, data):
        """What a video draws besides the geoms (Ex. 1.6, Figs. 1.28, 1.29): the lead screw's twist
        N theta_m - theta_l (the torsional spring k) as a row of marks from the gearbox to the load, each a
        radial fin at its angle along the screw (``screw_angles``: drawn ``twist_scale`` times over), their
        tips joined into a line that winds as a helix when the screw is twisted; and the motor torque
        tau_m as an arrow tangent to the motor's rim, in the direction it turns the motor."""
        a, b = data.site("screw_in").xpos.copy(), data.site("screw_out").xpos.copy()
        core = model.geom_size[model.geom("screw").id][0]
        kind = ("rod", 0.3 * core, self.mark_rgba)
        tips, out = [], []
        for s, phi in zip(np.linspace(0.0, 1.0, self.marks), self.screw_angles(data)):
            centre, radial = a + s * (b - a), _radial(phi)
            tips.append(centre + self.mark_reach * radial)
            out.append((kind, centre + core * radial, tips[-1]))
        out += [(kind, p, q) for p, q in zip(tips[:-1], tips[1:])]
        rest = self.mark_reach * _radial(data.joint("theta_l").qpos[0])  # the screw turned rigidly with the load
        out.append((("rod", 0.25 * core, self.untwisted_rgba), a + rest, b + rest))
        radius = model.geom_size[model.geom("motor").id][0] + 0.5 * self.link_radius
        point = data.body("motor").xpos + radius * _radial(self.arrow_angle)
        tangent = _radial(self.arrow_angle + np.pi / 2)  # x cross the radial: where a positive tau_m turns it
        tau_m = data.ctrl[model.actuator("tau_m").id]
        return out + [self.input_arrow(point, tangent, tau_m, MachineToolCheck.input_box[0], self.arrow_length)]


def _radial(phi):
    """The unit vector at the angle phi about +x from +z: where a rotor's +z points once turned by phi."""
    return np.array([0.0, -np.sin(phi), np.cos(phi)])


class MachineToolCheck(CheckSpec):
    """How the cross-check exercises the machine tool plant (dynmodels.checkspec)."""

    plant_class = MachineTool
    energy_preset = "undamped"
    energy_tol = 5e-8  # RK4 damps the 33 rad/s screw mode by (w dt)^6 / 72 a step: ~1e-8 over 10 s
    state_box = (10.0, 50.0, 2.0, 10.0)
    input_box = (0.05,)
    convergence_dt = {"rk4": 0.004, "euler": 0.0005}
    convergence_t_final = 2.0

    def x0(self):
        return np.array([0.0, 0.0, 0.1, 0.0])
