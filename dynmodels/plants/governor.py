"""Watt's flyball governor, Zak, *Systems and Control*, Section 1.7.1 (Figs. 1.4, 1.10), eq. (1.38).

Equations
Watt's centrifugal governor: two weights of mass m on arms of unit length (L = 1 m), hinged on the
spindle axis, swing out as the spindle turns; the spindle is geared to the engine flywheel (inertia I),
omega_gov = N omega (1.35). Across an arm the forces give its equation of motion (1.34), with the hinge
friction b; the flywheel obeys I omega_dot = tau_1 - tau_l (1.36); through a sleeve the arm angle phi
(from the vertical) sets the steam valve, tau_1 = tau_d + kappa (cos(phi) - cos(phi_0)) (1.37), so the net
torque on the flywheel is kappa cos(phi) - tau with tau = tau_l - tau_d + kappa cos(phi_0). The input dtau
adds a load step to tau (dtau = 0 is the book's model). The design model, the book's (1.38), with
x = (phi, phi_dot, omega):

    x1_dot = x2
    x2_dot = 1/2 N^2 x3^2 sin(2 x1) - g sin(x1) - (b/m) x2
    x3_dot = (kappa cos(x1) - tau - dtau) / I          (the book: (kappa/I) cos(x1) - tau/I)

The truth model (``f_truth``), the equations of motion of the MuJoCo multibody, by Lagrange: with psi the
spindle angle (psi_dot = N omega), kinetic energy T = 1/2 (I / N^2) psi_dot^2 + 2 * 1/2 m (phi_dot^2 +
sin^2(phi) psi_dot^2), potential V = -2 m g cos(phi), and the generalised forces -b phi_dot (each arm) and
(kappa cos phi - tau - dtau)/N (spindle), each arm obeys the book's x2_dot exactly, but the spindle's
angular momentum (I / N^2 + 2 m sin^2 phi) psi_dot also holds the weights', so

    (I + 2 m N^2 sin^2 x1) x3_dot = kappa cos(x1) - tau - dtau - 4 m N^2 sin(x1) cos(x1) x2 x3

The book's model is this with the weights' share of the inertia, 2 m N^2 sin^2(phi) / I, dropped; the
difference shrinks with 2 m N^2 / I. ``energy`` is the truth model's T + V,
1/2 (I + 2 m N^2 sin^2 phi) omega^2 + m phi_dot^2 - 2 m g cos phi.

Equilibrium (both models, ``equilibrium``): kappa cos(phi_0) = tau and N^2 omega_0^2 cos(phi_0) = g.
Linearised, the characteristic polynomial is s^3 + (b/m) s^2 + (g sin^2 phi_0 / cos phi_0) s
+ 2 (kappa/I) N^2 omega_0 sin^2 phi_0 cos phi_0, stable (Vyshnegradsky's condition, by Routh) iff
b I / m > 2 tau / omega_0: friction, a heavy flywheel and light weights regulate; too little friction makes
the governor hunt.

Parameters
The book gives no numbers. Chosen, for a mill steam engine of about 50 kW at 60 rpm:
    m = 2.5 kg: mass of each weight; chosen (the engine)
    g = 9.81 m/s^2: gravity; standard gravity
    b = 5 N m s/rad: arm hinge friction; chosen (the engine): four times Vyshnegradsky's bound of 1.29
    N = 0.6: spindle / engine speed ratio; chosen (the engine)
    I = 5000 kg m^2: flywheel inertia; chosen (the engine)
    kappa = 11314 N m: valve gain; chosen (the engine), so that phi_0 = 45 deg
    tau = 8000 N m: net load torque at the valve's reference; chosen (the engine)
So phi_0 = 45 deg and omega_0 = 6.21 rad/s = 59.3 rpm. The preset ``hunting`` lowers the friction to
b = 1.2: the equilibrium is unstable and the oscillation grows into a limit cycle (phi between about 10
and 84 deg). The preset ``coasting`` shuts the valve and removes the friction (kappa = tau = b = 0), so the
truth model conserves T + V (and the spindle's angular momentum).

MuJoCo
mjcf/governor.xml is the machine itself, the truth model. The body ``spindle`` turns on the hinge
``spindle`` (axis z); the flywheel, seen through the gear, is that joint's armature I / N^2. The bodies
``arm1`` and ``arm2`` hang from the spindle on the hinges ``arm1`` (axis +y) and ``arm2`` (axis -y), so
that both phi > 0 swing outward, in opposite directions; each has the damping b and carries its weight m
as a point mass (dynmodels.plant.point_inertia) at the end of its 1 m arm. The valve is the actuator
``dtau`` of the C plugin dynmodels.governor_valve on the spindle: at every RK4 stage it reads phi, the mean
of the two arm angles, and applies (kappa cos(phi) - tau - dtau) / N, the flywheel's net torque seen
through the gear. ``edit_spec`` sets g, the armature, the weights and the damping, and writes kappa, tau
and N into the plugin's config. State map (``to_mujoco``, ``from_mujoco``): qpos = (psi, phi_1, phi_2),
qvel = (N omega, phi_dot_1, phi_dot_2); a book state puts both arms at phi (and psi = 0), and the book's
phi, phi_dot are the arms' means. Videos (camera ``close``) draw, besides the geoms, the sleeve the arms'
links lift, the lever and a lift valve opening as cos(phi) (``GovernorDrawSpec``: drawing only), and the
load step dtau as an arrow on the flywheel's rim.

Checks
The generic checks compare MuJoCo with the truth model (``f_truth``), not with (1.38), at the default
tolerances: derivatives, trajectory, and the orders at the default steps (0.04 s RK4, 0.01 s Euler, which
the spec states explicitly); energy in the preset ``coasting``, where T + V is conserved. The derivative
check's box: |phi| <= 1.4 rad, |phi_dot| <= 3 rad/s, |omega| <= 8 rad/s, |dtau| <= 2000 N m. Its own checks:
- equilibrium: MuJoCo's x_dot at the book's (phi_0, 0, omega_0) vanishes to 1e-12, relative to the terms
  that balance there (g for the arms, tau / I for the flywheel);
- regulation, or hunting (a measurement, no tolerance): the linearisations of (1.38) and of MuJoCo against
  Vyshnegradsky's condition, and a 600 s run. Regulating (b I / m > 2 tau / omega_0), every eigenvalue is
  stable and a 0.1 rad disturbance dies out (the swing of phi in the last 100 s below 1e-6 rad). Hunting, a
  complex pair is unstable, and the swing grows from 0.01 rad (above 0.2 rad in the second 100 s) into a
  limit cycle whose size repeats (to 0.1 %) from one 100 s window to the next once it has grown (after
  ~300 s);
- design model: MuJoCo (truth) against (1.38) in the same run (a 0.1 rad disturbance, 20 s) with the
  flywheel 1x, 10x and 100x heavier (and kappa, tau scaled with it, so the equilibrium and the arm
  dynamics stay): the difference must fall about in proportion to the share 2 m N^2 / I, by 3x to 30x per
  decade (first order in the share).
"""

import numpy as np

from .. import sim
from ..checkspec import CheckResult, CheckSpec
from ..drawspec import DrawSpec
from ..namespace import array_namespace, stack
from ..params import Param
from ..plant import MujocoPlant, point_inertia

_ENGINE = "chosen: a mill steam engine of ~50 kW at 60 rpm (see the module docstring)"


class Governor(MujocoPlant):
    """Watt's centrifugal governor: Zak, *Systems and Control*, Section 1.7.1.

    Its equations, parameters, MuJoCo model and checks: the docstring of ``dynmodels.plants.governor``.
    ``conventions`` gives each state's and input's unit, zero and sign."""
    name = "governor"
    title = "Watt's centrifugal governor"
    section = "Section 1.7.1"
    equations = "(1.38)"
    states = ("phi", "phi_dot", "omega")
    inputs = ("dtau",)
    conventions = {  # name -> (unit, what zero is and which sign is positive)
        "phi": ("rad", "arm angle from the spindle's downward vertical (the mean of the two arms'); 0 the weights "
                       "hanging against the spindle; positive swings both outward (arm1 about +y toward -x, arm2 "
                       "about -y toward +x)"),
        "phi_dot": ("rad/s", "0 at rest; positive: the weights swinging outward"),
        "omega": ("rad/s", "engine (flywheel) speed, the spindle turning at N omega about +z; 0 stopped; positive "
                           "counter-clockwise seen from above (+z)"),
        "dtau": ("N m", "a load step added to tau; 0 the book's model; positive slows the engine (omega_dot falls "
                        "by dtau / I)"),
    }
    parameters = (
        Param("m", 2.5, "kg", "mass of each weight", source=_ENGINE),
        Param("g", 9.81, "m/s^2", "gravity", range="nonnegative", source="standard gravity"),
        Param("b", 5.0, "N m s/rad", "arm hinge friction", range="nonnegative", source=_ENGINE),
        Param("N", 0.6, "1", "spindle / engine speed ratio", source=_ENGINE),
        Param("I", 5000.0, "kg m^2", "flywheel inertia", source=_ENGINE),
        Param("kappa", 11314.0, "N m", "valve gain", range="nonnegative", source=_ENGINE),
        Param("tau", 8000.0, "N m", "net load torque at the valve's reference", range="real", source=_ENGINE),
    )
    # coasting: valve shut and no friction, so energy (and the spindle's angular momentum) is conserved
    presets = {"hunting": {"b": 1.2}, "coasting": {"kappa": 0.0, "tau": 0.0, "b": 0.0}}
    uses_plugins = True
    t_final = 20.0
    default_x0 = (np.pi / 4 + 0.1, 0.0, 6.2)
    dof_order = ()  # not (position, velocity) pairs: see to_mujoco

    def edit_spec(self, spec):
        p = self.params
        spec.option.gravity = [0, 0, -p["g"]]
        spec.joint("spindle").armature = p["I"] / p["N"] ** 2
        for k in (1, 2):
            arm = spec.body(f"arm{k}")
            arm.mass, arm.inertia = p["m"], point_inertia(p["m"])
            spec.joint(f"arm{k}").damping[0] = p["b"]
        plugin = spec.actuator("dtau").plugin
        plugin.config = {**plugin.config, **{k: repr(p[k]) for k in ("kappa", "tau", "N")}}

    # MuJoCo: qpos = (psi, phi_1, phi_2), qvel = (N omega, phi_dot_1, phi_dot_2); phi is the arms' mean.
    def to_mujoco(self, x):
        x = np.asarray(x, float)
        return (np.stack([np.zeros(x.shape[:-1]), x[..., 0], x[..., 0]], axis=-1),
                np.stack([self.params["N"] * x[..., 2], x[..., 1], x[..., 1]], axis=-1), np.zeros(x.shape[:-1] + (0,)))

    def from_mujoco(self, qpos, qvel, act):
        qpos, qvel = np.asarray(qpos), np.asarray(qvel)
        return np.stack([0.5 * (qpos[..., 1] + qpos[..., 2]), 0.5 * (qvel[..., 1] + qvel[..., 2]),
                         qvel[..., 0] / self.params["N"]], axis=-1)

    def f(self, t, x, u):
        xp = array_namespace(x, u)  # numpy, or jax.numpy (dynmodels.autodiff)
        m, g, b, N, I, kappa, tau = (self.params[k] for k in ("m", "g", "b", "N", "I", "kappa", "tau"))
        x1, x2, x3 = x  # phi, phi_dot, omega
        (dtau,) = u
        x1_dot = x2  # (1.38), first row
        x2_dot = 0.5 * N**2 * x3**2 * xp.sin(2 * x1) - g * xp.sin(x1) - b / m * x2  # (1.38), second row
        x3_dot = (kappa * xp.cos(x1) - tau - dtau) / I  # (1.38), third row, with the load step dtau
        return stack(xp, [x1_dot, x2_dot, x3_dot])

    def f_truth(self, t, x, u):
        xp = array_namespace(x, u)
        m, N, I, kappa, tau = (self.params[k] for k in ("m", "N", "I", "kappa", "tau"))
        x1, x2, x3 = x  # phi, phi_dot, omega
        (dtau,) = u
        x1_dot, x2_dot, _ = self.f(t, x, u)  # (1.38), first and second rows: each arm obeys them exactly
        s, c, n2m = xp.sin(x1), xp.cos(x1), N**2 * m
        # the spindle's angular momentum holds the weights' too (the module docstring's Lagrange equation):
        # (I + 2 m N^2 sin^2 x1) x3_dot = kappa cos(x1) - tau - dtau - 4 m N^2 sin(x1) cos(x1) x2 x3
        x3_dot = (kappa * c - tau - dtau - 4 * n2m * s * c * x2 * x3) / (I + 2 * n2m * s * s)
        return stack(xp, [x1_dot, x2_dot, x3_dot])

    def energy(self, x):
        """T + V of the truth model: 1/2 (I + 2 m N^2 sin^2 phi) omega^2 + m phi_dot^2 - 2 m g cos phi."""
        p = self.params
        phi, w, omega = x
        return (0.5 * (p["I"] + 2 * p["m"] * p["N"] ** 2 * np.sin(phi) ** 2) * omega**2 + p["m"] * w**2
                - 2 * p["m"] * p["g"] * np.cos(phi))

    def equilibrium(self):
        """(phi_0, 0, omega_0) from kappa cos(phi_0) = tau and N^2 omega_0^2 cos(phi_0) = g."""
        p = self.params
        phi0 = np.arccos(p["tau"] / p["kappa"])
        return np.array([phi0, 0.0, np.sqrt(p["g"] / (p["N"] ** 2 * np.cos(phi0)))])


class GovernorDrawSpec(DrawSpec):
    """What the governor's videos draw besides its geoms (dynmodels.drawspec): drawing only, read from the
    state; the physics is the MJCF's."""

    plant_class = Governor
    video_camera = "close"  # videos: the arms, balls and valve large enough to read
    overlay_right = True  # the boxes top right: the spindle and the arms at the left of the frame
    ghost_label = "ball1"  # a flyball: the arm angle phi, where the book's design model parts
    link_radius = 0.06  # the arrow 3 cm wide, as the flywheel's spokes
    arrow_length = 0.8  # m, the arrow at the check box's full dtau (2000 N m)
    # The linkage and valve (``links``), in metres in the vertical plane through the spindle's axis towards
    # the video camera's right (r out from the axis, z up from the arms' hinge). The links pin at the arms'
    # middles and are as long (a rhombus): the sleeve's top is 2 (L/2) cos(phi) below the hinge.
    link_at = 0.5  # where the links pin, a fraction of the arm's length from the hinge
    sleeve_length = 0.2  # its top collar on the links, its bottom one in the lever's fork: the lever below the balls
    sleeve_radius = 0.055  # over the spindle's 0.04
    fulcrum = (0.92, -1.0)  # (r, z): on a post just outside the flywheel's rim (0.81)
    valve_r = 1.16  # the lever's valve end: its travel is (1.16 - 0.92) / 0.92 of the sleeve's
    valve_rod = 0.4  # from the lever's end down to the gate's centre line
    gate_half_width = 0.09
    plate_radius = 0.03  # the gate's and the seat's half-thickness

    def valve_travel(self, arm_length: float = 1.0) -> float:
        """The valve's opening at cos(phi) = 1: the sleeve's travel 2 a (a = ``link_at`` L) times the lever's
        ratio (r_v - r_f) / r_f; 0.261 m for the 1 m arms (``links``)."""
        r_f = self.fulcrum[0]
        return 2 * self.link_at * arm_length * (self.valve_r - r_f) / r_f

    def links(self, model, data):
        """What the video draws besides the MJCF's geoms: the linkage, the valve and the load arrow.

        The linkage and valve (Section 1.7.1, Figs. 1.4, 1.10): the arm angle phi sets the steam valve,
        tau_1 = tau_d + kappa (cos(phi) - cos(phi_0)) (1.37), so that the flywheel's net torque is
        kappa cos(phi) - tau (1.38). Two links run from the arms' middles (``link_at``, read from the arms'
        hinges and balls in ``data``) to a sleeve on the spindle; as long as the half-arms, they hold its
        top at 2 a cos(phi) below the hinge (a = L/2), found from each link's end on the arm (their mean
        where the arms differ): the sleeve rises as the arms swing out. A lever forked on its bottom collar
        turns about a fulcrum on a post outside the flywheel (``fulcrum``) and lowers its far end as the
        sleeve rises; that end carries the gate of a lift valve beside the flywheel, between two guides, over
        a fixed seat on the steam pipe. The gap between the seat and the gate is the lever's ratio times the
        sleeve's depth below the hinge, so opening = ``valve_travel`` cos(phi) = (0.261 m / kappa) kappa
        cos(phi): the throttle term of (1.38), 0.184 m at phi_0 = 45 deg, shut with the arms horizontal
        (past that, outside the check box's |phi| <= 1.4, the gate would pass the seat: the equations'
        negative kappa cos(phi) has no valve). With kappa = 0 (the preset coasting) the valve still moves
        but passes no torque. Colours: the model's materials, steel for the moving linkage, dark for the
        fixed posts and the valve's body, effector for the gate (what the eye follows).

        The load step dtau where it acts: on the flywheel ((1.36), I omega_dot = tau_1 - tau_l, and dtau
        adds to the load tau_l), as an arrow tangent to the flywheel's rim against the direction the engine
        turns it (+z) for dtau > 0, a brake; ``arrow_length`` at the check box's full dtau. It sits on the
        rim's point nearest the video's camera, fixed there while the wheel turns: across that camera's view.
        (The model's flywheel is the spindle's armature; the drawn one turns with the spindle.)"""
        rim = model.geom("rim").id
        centre = data.geom_xpos[rim]  # on the spindle's axis
        camera = data.cam_xpos[model.camera(self.video_camera).id]
        bearing = np.arctan2(camera[1] - centre[1], camera[0] - centre[0])
        radial = np.array([np.cos(bearing), np.sin(bearing), 0.0])
        outer = model.geom_size[rim].max()  # a mesh geom's size: its box's half-sides, the largest the rim's radius
        point = centre + (outer + 0.5 * self.link_radius) * radial
        brake = -np.cross((0.0, 0.0, 1.0), radial)  # against the rim's motion when the spindle turns +z
        dtau = data.ctrl[model.actuator("dtau").id]
        arrow = self.input_arrow(point, brake, dtau, GovernorCheck.input_box[0], self.arrow_length)
        return [link for part in self.linkage(model, data).values() for link in part] + [arrow]

    def linkage(self, model, data) -> dict[str, list]:
        """The links, sleeve, lever and valve that ``links`` draws, from the arms' positions in ``data``, by
        part: "links" (one a side, from its pin on the arm to the sleeve's top), "sleeve" (the sleeve, then its
        top collar's rods, then its bottom one's), "lever" (from the sleeve's bottom to its valve end),
        "fulcrum" (its post and pin), "valve rod", "gate", "seat", "valve body" (the steam pipe, the bonnet,
        the guides): lists of ``links`` entries."""
        steel, dark, effector = (model.mat_rgba[model.material(n).id].copy() for n in ("steel", "dark", "effector"))
        spindle = model.body("spindle").id
        hinge = data.xpos[spindle]  # the arms' hinges, on the spindle's axis
        axis = data.xmat[spindle].reshape(3, 3)[:, 2]
        # the lever's plane: the video camera's right, square to the axis, so the lever is seen side on
        right = data.cam_xmat[model.camera(self.video_camera).id].reshape(3, 3)[:, 0]
        out = right - (right @ axis) * axis
        out /= np.linalg.norm(out)
        depths, pins = [], []
        for k in (1, 2):
            root, ball = data.xpos[model.body(f"arm{k}").id], data.geom_xpos[model.geom(f"ball{k}").id]
            pin = root + self.link_at * (ball - root)  # the link's end on the arm
            arm = np.linalg.norm(ball - root)  # L, 1 m
            length = self.link_at * arm  # the link, as long as the half-arm
            along = (pin - hinge) @ axis
            aside = np.linalg.norm(pin - hinge - along * axis)
            depths.append(along - np.sqrt(max(length**2 - aside**2, 0.0)))  # its other end, on the axis below
            pins.append(pin)
        top = hinge + np.mean(depths) * axis  # the sleeve's top collar, where the links meet it
        bottom = top - self.sleeve_length * axis  # its bottom collar, in the lever's fork
        rod, thin = ("rod", 0.025, steel), ("rod", 0.02, steel)
        normal = np.cross(axis, out)  # across the lever's plane
        drawn = {"links": [(thin, pin, top) for pin in pins],
                 "sleeve": [(("rod", self.sleeve_radius, steel), top, bottom)]
                 + self._ring(top, out, normal, steel) + self._ring(bottom, out, normal, steel)}
        # the lever: straight through the fulcrum, so its end's height is linear in the sleeve's
        r_f, z_f = self.fulcrum
        z_bottom = (bottom - hinge) @ axis
        z_end = z_f + (z_f - z_bottom) * (self.valve_r - r_f) / r_f
        fulcrum = hinge + r_f * out + z_f * axis
        end = hinge + self.valve_r * out + z_end * axis
        floor = data.geom_xpos[model.geom("floor").id]
        ground = lambda p: p - ((p - floor) @ axis) * axis  # noqa: E731  (the floor under p)
        drawn["lever"] = [(rod, bottom, end)]
        drawn["fulcrum"] = [(("rod", 0.03, dark), ground(fulcrum), fulcrum - 0.03 * axis),
                            (("rod", 0.04, dark), fulcrum - 0.06 * normal, fulcrum + 0.06 * normal)]
        # the valve, a lift valve: steam from the pipe below passes the gap between the seat and the gate, which
        # hangs on its rod from the lever's end; the seat where the sleeve at the hinge (cos(phi) = 0) shuts it
        z_shut = z_f + (z_f + self.sleeve_length) * (self.valve_r - r_f) / r_f
        gate_c = end - self.valve_rod * axis
        seat_c = hinge + self.valve_r * out + (z_shut - self.valve_rod - 2 * self.plate_radius) * axis
        w, guide = self.gate_half_width * out, (self.gate_half_width + 0.05) * out
        bonnet = seat_c + (self.valve_travel(arm) + 4 * self.plate_radius + 0.03) * axis  # above the open gate
        body = ("rod", 0.025, dark)
        drawn["valve rod"] = [(rod, end, gate_c)]
        drawn["gate"] = [(("rod", self.plate_radius, effector), gate_c - w, gate_c + w)]
        drawn["seat"] = [(("rod", self.plate_radius, dark), seat_c - guide, seat_c + guide)]
        drawn["valve body"] = [(("rod", 0.05, dark), ground(seat_c), seat_c - self.plate_radius * axis),
                               (body, bonnet - guide, bonnet + guide)]
        drawn["valve body"] += [(body, seat_c + s * guide, bonnet + s * guide) for s in (-1, 1)]
        return drawn

    @staticmethod
    def _ring(centre, a, b, rgba, radius=0.075, n=16):
        """A collar around the spindle: a ring of ``n`` short rods of ``radius`` about ``centre`` in the plane of
        the unit vectors a, b (a capsule alone cannot draw a flat disc)."""
        angles = np.linspace(0.0, 2 * np.pi, n + 1)
        points = [centre + radius * (np.cos(t) * a + np.sin(t) * b) for t in angles]
        return [(("rod", 0.015, rgba), p, q) for p, q in zip(points[:-1], points[1:])]


class GovernorCheck(CheckSpec):
    """How the cross-check exercises the governor plant (dynmodels.checkspec)."""

    plant_class = Governor
    energy_preset = "coasting"
    state_box = (1.4, 3.0, 8.0)
    input_box = (2000.0,)
    convergence_dt = {"rk4": 0.04, "euler": 0.01}

    def extra_checks(self):
        return [_equilibrium_check(self.plant), _stability_check(self.plant), _design_model_check(self.plant)]


def _equilibrium_check(plant):
    """MuJoCo's x_dot at the book's equilibrium vanishes (relative to the terms that balance there)."""
    x_eq = plant.equilibrium()
    xdot = sim.mujoco_rhs(plant, x_eq, np.zeros(1))
    p = plant.params
    scale = np.array([1.0, p["g"], p["tau"] / p["I"]])  # the size of the balancing terms
    err = float(np.abs(xdot / scale).max())
    return CheckResult(plant.name, "equilibrium", "(1.38)", err, 1e-12, err <= 1e-12, None,
                       f"phi_0 = {np.degrees(x_eq[0]):.4g} deg, omega_0 = {x_eq[2]:.5g} rad/s: MuJoCo x_dot "
                       f"{xdot.round(15).tolist()}")


def _stability_check(plant):
    """The linearisation at the equilibrium against Vyshnegradsky's condition, and what a run does.

    Regulating (b I / m > 2 tau / omega_0): every eigenvalue is stable and a 0.1 rad disturbance dies.
    Hunting: a complex pair is unstable, and the swing grows from 0.01 rad into a limit cycle whose size
    repeats (to 0.1 %) from one 100 s window to the next once it has grown (after ~300 s)."""
    p = plant.params
    x_eq = plant.equilibrium()
    margin = p["b"] * p["I"] / p["m"] - 2 * p["tau"] / x_eq[2]
    A_book, _ = plant.linearize(x_eq)
    A_mj, _ = plant.linearize(x_eq, model="mujoco")
    re_book, re_mj = np.linalg.eigvals(A_book).real.max(), np.linalg.eigvals(A_mj).real.max()
    stable = margin > 0
    run = plant.simulate(x0=x_eq + [0.1 if stable else 0.01, 0, 0], t_final=600.0)
    swing = [np.ptp(run["phi"][(run.t >= a) & (run.t < a + 100)]) for a in range(0, 600, 100)]
    if stable:
        behaves = swing[-1] < 1e-6
        what = f"swing of phi in successive 100 s: {', '.join(f'{s:.2e}' for s in swing)} rad (dies out)"
    else:
        behaves = swing[1] > 10 * 0.02 and abs(swing[-1] - swing[-2]) < 1e-3 * swing[-1]
        what = (f"swing of phi in successive 100 s: {', '.join(f'{s:.4f}' for s in swing)} rad "
                f"(grows from 0.02, then repeats: a limit cycle)")
    passed = bool((re_book < 0) == stable and (re_mj < 0) == stable and behaves)
    return CheckResult(plant.name, "hunting" if not stable else "regulation", "(1.38)", float(re_mj), float("nan"),
                       passed, None,
                       f"b I/m - 2 tau/omega_0 = {margin:.4g} ({'regulates' if stable else 'hunts'}); max Re "
                       f"eig: book {re_book:.4g}, MuJoCo {re_mj:.4g} 1/s; {what}")


def _design_model_check(plant):
    """MuJoCo (truth) against the book's (1.38) (design) as the weights' share 2 m N^2 / I shrinks.

    The same run (a 0.1 rad disturbance, 20 s) with the flywheel 1x, 10x and 100x heavier (and kappa, tau
    scaled with it, so the equilibrium and the arm dynamics stay): the difference must fall about in
    proportion to the share."""
    p = dict(plant.params)
    rows = []
    for scale in (1.0, 10.0, 100.0):
        q = type(plant)(None, **{**p, "I": p["I"] * scale, "kappa": p["kappa"] * scale, "tau": p["tau"] * scale})
        x0 = q.equilibrium() + [0.1, 0, 0]
        diff = np.abs(q.simulate(x0=x0).x - q.reference(x0=x0).x).max()
        rows.append((2 * p["m"] * p["N"] ** 2 / q.params["I"], diff))
    ratios = [rows[i][1] / rows[i + 1][1] for i in range(2)]
    passed = all(3 < r < 30 for r in ratios)  # ~10x per decade of share: first order in the share
    return CheckResult(plant.name, "design model", "(1.38)", float(rows[0][1]), float("nan"), passed, None,
                       "max |MuJoCo - (1.38)| by share 2mN^2/I: "
                       + ", ".join(f"{s:.1e}: {d:.2e}" for s, d in rows)
                       + f" (falls {ratios[0]:.1f}x, {ratios[1]:.1f}x per decade)")
