"""What the videos draw besides the model's geoms, through each plant's draw spec (dynmodels.drawspec),
and that none of it touches the physics: every input as an arrow from the point where it acts, as long as
the input over its check box's full scale, turned with its sign, pushing the way MuJoCo's actuator pushes;
the machine tool's lead-screw twist (Zak, Exercise 1.6) as marks from the gear end to the load; the
governor's linkage and valve (Section 1.7.1, Figs. 1.4 and 1.10: the sleeve rises as the arms swing out,
and the lift valve opens by the throttle term kappa cos(phi) of (1.38) times a stated 0.261 m / kappa);
the quarter car's tyre spring, the road it has passed and its camera (Exercise 1.5, Fig. 1.27); the
vehicle's steered wheels, lane, driven path and chase camera; the ghost (the book's ODE as a translucent
second body) and the overlay."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import InputError, checkspec, cli, drawspec, render, sim
from dynmodels.plants import quarter_car as qc
from dynmodels.plants import vehicle
from dynmodels.plants.cartpole import SEGMENTS
from dynmodels.suite.vehicle import LANE


def _links_data(plant, qpos, ctrl, qvel=None):
    m = plant.model
    d = mujoco.MjData(m)
    d.qpos[:], d.ctrl[:] = qpos, ctrl
    if qvel is not None:
        d.qvel[:] = qvel
    mujoco.mj_forward(m, d)
    return d


def _arrows(links):
    return [(np.asarray(a, float), np.asarray(b, float)) for kind, a, b in links if kind == "arrow"]


def _pushes(plant, d, body, point, vector, j):
    """The arrow's generalized force (the body's point Jacobian, transposed, times the arrow) is a positive
    multiple of what MuJoCo's actuator j applies per unit of its input (qfrc_actuator by finite
    difference), times the input's sign: it pushes where and the way the input does."""
    m = plant.model
    jacp = np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jacp, None, point, m.body(body).id)
    drawn = jacp.T @ vector
    e = mujoco.MjData(m)
    e.qpos[:], e.qvel[:], e.ctrl[:] = d.qpos, d.qvel, d.ctrl
    response = []
    for u in (0.0, 1.0):
        e.ctrl[j] = u
        mujoco.mj_forward(m, e)
        response.append(e.qfrc_actuator.copy())
    per_unit = (response[1] - response[0]) * np.sign(d.ctrl[j])
    assert np.linalg.norm(per_unit) > 0
    scale = drawn @ per_unit / (per_unit @ per_unit)
    assert scale > 0, (drawn, per_unit)
    np.testing.assert_allclose(drawn, scale * per_unit, rtol=0, atol=1e-9 * np.linalg.norm(drawn))


def _check_arrow(plant, arrow, point, direction, u, full, length):
    """The arrow starts at ``point`` and runs ``length`` * u / full along the unit ``direction``."""
    a, b = arrow
    np.testing.assert_allclose(a, point, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b - a, np.asarray(direction) * length * u / full, rtol=0, atol=1e-12)
    assert np.linalg.norm(b - a) == pytest.approx(length * abs(u) / full, rel=1e-12)


def _not_drawn(plant, qpos):
    """At zero input every arrow has length 0 and the render adds no arrow geom."""
    m = plant.model
    d = _links_data(plant, qpos, np.zeros(m.nu))
    drawing = drawspec.spec(plant)
    links = drawing.links(m, d)
    for a, b in _arrows(links):
        np.testing.assert_array_equal(a, b)
    scene = mujoco.MjvScene(m, maxgeom=2000)
    render.draw_links(scene, links, drawing.link_radius)
    assert not any(g.type == mujoco.mjtGeom.mjGEOM_ARROW for g in scene.geoms[:scene.ngeom])


def _full(name):
    return checkspec.spec(dynmodels.load(name)).input_box


# --- the inputs, one plant at a time ---------------------------------------------------------------------
@pytest.mark.parametrize("theta, u", [(0.7, 25.0), (-2.0, -12.0), (0.0, 40.0)])
def test_pendulum_torque_pushes_the_bob_along_its_circle(theta, u):
    p = dynmodels.load("pendulum", l=1.5)  # the bob follows l
    dr = drawspec.spec(p)
    l = p.params["l"]
    d = _links_data(p, [theta], [u])
    (arrow,) = _arrows(dr.links(p.model, d))
    # Ex. 1.2: theta from the downward vertical; MuJoCo's hinge is +y, so the bob is at l (-sin, 0, -cos)
    # and a growing theta moves it along (-cos, 0, sin)
    point = (-l * np.sin(theta), dr.arrow_front, -l * np.cos(theta))
    _check_arrow(p, arrow, point, (-np.cos(theta), 0.0, np.sin(theta)), u, _full("pendulum")[0], dr.arrow_length)
    _pushes(p, d, "pole", arrow[0], arrow[1] - arrow[0], 0)
    _not_drawn(p, [theta])


@pytest.mark.parametrize("x, theta, u", [(0.4, 0.3, 7.0), (-1.2, np.pi - 1.2, -20.0)])
def test_cartpole_force_acts_on_the_cart_along_the_track(x, theta, u):
    p = dynmodels.load("cartpole")
    dr = drawspec.spec(p)
    d = _links_data(p, [x, theta], [u])  # qpos = (x, theta)
    (arrow,) = _arrows(dr.links(p.model, d))
    # from the middle of the cart's face on the side it pushes towards, outward: outside the cart (issue 22)
    half = p.model.geom_size[p.model.geom("cart").id][0]
    _check_arrow(p, arrow, (x + np.sign(u) * half, dr.arrow_front, 0.0), (1.0, 0.0, 0.0), u, _full("cartpole")[0],
                 dr.arrow_length)
    _pushes(p, d, "cart", arrow[0], arrow[1] - arrow[0], 0)
    _not_drawn(p, [x, theta])


@pytest.mark.parametrize("x, shown", [(0.0, ["0"]), (10.3, ["10"]), (-1.2, ["0"]), (7.5, [])])
def test_cartpole_rail_labels_its_metres_in_view(x, shown):
    """The tracking camera's view (about 3.6 m of rail) shows the labels of the long marks (every 5 m) wholly
    inside it, as seven-segment digits: as many rods as the digits' segments, right of their mark."""
    p = dynmodels.load("cartpole")
    dr = drawspec.spec(p)
    d = _links_data(p, [x, 0.0], [0.0])
    rods = [(a, b) for kind, a, b in dr.links(p.model, d) if kind != "arrow"]
    assert len(rods) == sum(len(SEGMENTS[c]) for text in shown for c in text)
    for text in shown:
        mark = int(text)
        near = [(a, b) for a, b in rods if mark < a[0] < mark + 1 and mark < b[0] < mark + 1]
        assert len(near) == sum(len(SEGMENTS[c]) for c in text)


@pytest.mark.parametrize("theta, r, T, F", [(0.5, 1.3, 120.0, -30.0), (2.5, 0.6, -150.0, 60.0)])
def test_theta_r_torque_at_the_arm_and_radial_force_at_the_load(theta, r, T, F):
    p = dynmodels.load("theta_r", r1=0.8)  # m1 follows r1
    dr = drawspec.spec(p)
    r1 = p.params["r1"]
    d = _links_data(p, [theta, r], [T, F])
    arrows = _arrows(dr.links(p.model, d))
    assert len(arrows) == 2
    full_T, full_F = _full("theta_r")
    # (1.33) in MuJoCo's x-z plane: theta from +x towards +z, m1 at r1 and m2 at r along (cos, 0, sin)
    radial, tangent = (np.cos(theta), 0.0, np.sin(theta)), (-np.sin(theta), 0.0, np.cos(theta))
    _check_arrow(p, arrows[0], (r1 * np.cos(theta), dr.arrow_front, r1 * np.sin(theta)), tangent, T, full_T,
                 dr.arrow_length)
    _check_arrow(p, arrows[1], (r * np.cos(theta), dr.arrow_front, r * np.sin(theta)), radial, F, full_F,
                 dr.arrow_length)
    _pushes(p, d, "arm", arrows[0][0], arrows[0][1] - arrows[0][0], 0)
    _pushes(p, d, "load", arrows[1][0], arrows[1][1] - arrows[1][0], 1)
    # one input at a time: the other's arrow has length 0
    only_T = _arrows(dr.links(p.model, _links_data(p, [theta, r], [T, 0.0])))
    np.testing.assert_array_equal(only_T[1][0], only_T[1][1])
    assert np.linalg.norm(only_T[0][1] - only_T[0][0]) > 0
    _not_drawn(p, [theta, r])


@pytest.mark.parametrize("dtau", [1500.0, -400.0])
def test_governor_load_step_brakes_the_flywheel_rim(dtau):
    p = dynmodels.load("governor")
    dr = drawspec.spec(p)
    m = p.model
    phi = 0.8
    d = _links_data(p, [0.3, phi, phi], [dtau], qvel=[3.7, 0.0, 0.0])
    (arrow,) = _arrows(dr.links(m, d))
    # on the rim (the flywheel's outer radius, at its height on the spindle's axis), on the side of the
    # video's camera; a positive dtau (a load, (1.36)) against the wheel's turning, +z
    rim = m.geom("rim").id
    camera = d.cam_xpos[m.camera(dr.video_camera).id]
    bearing = np.arctan2(camera[1], camera[0])  # the spindle's axis is the z axis
    radius = m.geom_size[rim].max() + 0.5 * dr.link_radius
    point = (radius * np.cos(bearing), radius * np.sin(bearing), d.geom_xpos[rim][2])
    turning = (-np.sin(bearing), np.cos(bearing), 0.0)
    _check_arrow(p, arrow, point, -np.array(turning), dtau, _full("governor")[0], dr.arrow_length)
    _pushes(p, d, "spindle", arrow[0], arrow[1] - arrow[0], 0)
    _not_drawn(p, [0.3, phi, phi])


@pytest.mark.parametrize("x, F", [(0.2, 35.0), (-0.3, -50.0)])
def test_mass_spring_damper_force_on_the_mass(x, F):
    p = dynmodels.load("mass_spring_damper")
    dr = drawspec.spec(p)
    d = _links_data(p, [x], [F])
    links = dr.links(p.model, d)
    assert [k for k, _, _ in links] == ["spring", "damper", "arrow"]  # the spring and damper stay
    (arrow,) = _arrows(links)
    _check_arrow(p, arrow, (x, dr.arrow_front, 0.0), (1.0, 0.0, 0.0), F, _full("mass_spring_damper")[0],
                 dr.arrow_length)
    _pushes(p, d, "mass", arrow[0], arrow[1] - arrow[0], 0)
    _not_drawn(p, [x])


@pytest.mark.parametrize("x1, x2, u", [(0.5, -0.1, 1.5), (-0.2, 0.3, -2.0)])
def test_two_mass_spring_force_on_cart_1(x1, x2, u):
    p = dynmodels.load("two_mass_spring")
    dr = drawspec.spec(p)
    d = _links_data(p, [x1, x2], [u])
    links = dr.links(p.model, d)
    assert [k for k, _, _ in links] == ["spring", "arrow"]
    (arrow,) = _arrows(links)
    cart1 = -0.5 + x1  # mjcf/two_mass_spring.xml: cart 1's body at x = -0.5, sliding by x1
    _check_arrow(p, arrow, (cart1, dr.arrow_front, 0.0), (1.0, 0.0, 0.0), u, _full("two_mass_spring")[0],
                 dr.arrow_length)
    _pushes(p, d, "cart1", arrow[0], arrow[1] - arrow[0], 0)
    _not_drawn(p, [x1, x2])


@pytest.mark.parametrize("theta_m, tau_m", [(1.3, 0.03), (-4.0, -0.05)])
def test_machine_tool_torque_turns_the_motor(theta_m, tau_m):
    p = dynmodels.load("machine_tool")
    dr = drawspec.spec(p)
    m = p.model
    d = _links_data(p, [theta_m, 0.2], [tau_m])
    (arrow,) = _arrows(dr.links(m, d))
    # tangent to the motor's rim at the fixed angle arrow_angle about +x (from +z), where a positive
    # tau_m turns the rim: x cross radial
    motor = d.body("motor").xpos
    radius = m.geom_size[m.geom("motor").id][0] + 0.5 * dr.link_radius
    alpha = dr.arrow_angle
    radial = np.array([0.0, -np.sin(alpha), np.cos(alpha)])
    _check_arrow(p, arrow, motor + radius * radial, np.cross((1.0, 0.0, 0.0), radial), tau_m,
                 _full("machine_tool")[0], dr.arrow_length)
    _pushes(p, d, "motor", arrow[0], arrow[1] - arrow[0], 0)
    _not_drawn(p, [theta_m, 0.2])


# --- the machine tool's screw ----------------------------------------------------------------------------
def _marks(drawing, d):
    """(centre, angle) of each radial mark along the screw, gear end first: the rods of the marks' colour
    that stand across the axis (the line joining their tips runs along it)."""
    out = []
    for kind, a, b in drawing.links(drawing.plant.model, d):
        if isinstance(kind, tuple) and tuple(kind[2]) == drawing.mark_rgba and abs(b[0] - a[0]) < 1e-12:
            v = np.asarray(b) - np.asarray(a)
            out.append((np.asarray(a) - v * np.linalg.norm(a[1:]) / np.linalg.norm(v),
                        np.arctan2(-v[1], v[2])))  # angle about +x from +z, as a rotor's +z turns
    return out


def _same_angle(a, b):
    assert abs(np.angle(np.exp(1j * (a - b)))) < 1e-9, (a, b)


@pytest.mark.parametrize("theta_m, theta_l", [(3.0, 0.55), (-1.0, -0.1), (0.0, 0.1)])
def test_machine_tool_marks_run_from_the_gear_end_to_the_load(theta_m, theta_l):
    p = dynmodels.load("machine_tool", N=0.25)
    dr = drawspec.spec(p)
    N = p.params["N"]
    d = _links_data(p, [theta_m, theta_l], [0.0])
    dr.twist_scale = 1.0  # true angles at both ends
    marks = _marks(dr, d)
    assert len(marks) == dr.marks
    # the gear end turns with the motor through the gear, N theta_m; the load end with the load, theta_l,
    # as the load's own marker geom shows it (its +z turned by theta_l)
    _same_angle(marks[0][1], N * theta_m)
    _same_angle(marks[-1][1], theta_l)
    marker = d.geom("marker").xpos - d.body("load").xpos
    _same_angle(marks[-1][1], np.arctan2(-marker[1], marker[2]))
    # from the gearbox's face to the load's bearing, evenly
    np.testing.assert_allclose(marks[0][0], d.site("screw_in").xpos, atol=1e-12)
    np.testing.assert_allclose(marks[-1][0], d.site("screw_out").xpos, atol=1e-12)
    np.testing.assert_allclose(np.diff([c[0] for c, _ in marks]), (marks[-1][0][0] - marks[0][0][0]) / (dr.marks - 1))
    # drawn twist_scale times over: the load end stays, the gear end runs twist_scale times the twist ahead
    dr.twist_scale = 100.0
    big = [phi for _, phi in _marks(dr, d)]
    _same_angle(big[-1], theta_l)
    _same_angle(big[0], theta_l + 100.0 * (N * theta_m - theta_l))
    np.testing.assert_allclose(np.diff(dr.screw_angles(d)), -100.0 * (N * theta_m - theta_l) / (dr.marks - 1),
                               rtol=1e-12)


def test_machine_tool_untwisted_screw_draws_its_marks_in_a_row():
    p = dynmodels.load("machine_tool")
    dr = drawspec.spec(p)
    d = _links_data(p, [2.0, 0.4], [0.0])  # N theta_m = theta_l: no twist
    angles = [phi for _, phi in _marks(dr, d)]
    np.testing.assert_allclose(angles, 0.4, atol=1e-12)


def test_machine_tool_check_run_twist_is_drawn_visible_and_unwrapped():
    """The docstring's numbers: after the first 0.5 s of the check run the twist is at most 0.005 rad,
    which twist_scale draws as a visible but unwrapped swing (0.3 to 1.5 rad); the start's 0.1 rad is
    10 rad drawn, under a full turn between neighbouring marks."""
    p = dynmodels.load("machine_tool")
    dr = drawspec.spec(p)
    cs = checkspec.spec(p)
    t = p.grid(p.t_final)
    x = p.simulate(x0=cs.x0(), t_final=p.t_final, u=cs.input(t)).x
    twist = p.params["N"] * x[:, 0] - x[:, 2]
    settled = np.abs(twist[t >= 0.5]).max()
    assert 0.004 < settled < 0.006
    assert 0.3 < dr.twist_scale * settled < 1.5
    assert dr.twist_scale * np.abs(twist).max() / (dr.marks - 1) < np.pi


def test_machine_tool_drawing_geoms_carry_nothing():
    """The geoms, sites and cameras the drawing added are drawing only: without any of them the model
    steps bit for bit the same, with the same masses and inertias."""
    p = dynmodels.load("machine_tool")
    spec = p.spec.copy()
    for kind in ("geoms", "sites", "cameras"):
        for element in list(getattr(spec, kind)):
            spec.delete(element)
    bare = spec.compile()
    assert (bare.ngeom, bare.nsite, bare.ncam) == (0, 0, 0)
    assert (bare.nq, bare.nv, bare.nu) == (p.model.nq, p.model.nv, p.model.nu) == (2, 2, 1)
    np.testing.assert_array_equal(bare.body_mass, p.model.body_mass)
    np.testing.assert_array_equal(bare.body_inertia, p.model.body_inertia)
    runs = []
    for m in (p.model, bare):
        d = mujoco.MjData(m)
        d.qpos[:] = [0.0, 0.1]
        for k in range(2000):
            d.ctrl[0] = 0.025 * np.sin(k * m.opt.timestep)
            mujoco.mj_step(m, d)
        runs.append(np.r_[d.qpos, d.qvel])
    np.testing.assert_array_equal(runs[0], runs[1])


def test_a_drawn_arrow_is_as_long_as_a_rod_between_the_same_points():
    """In the rendered image, an "arrow" link spans what a ("rod") link between the same two points does
    (MuJoCo draws an arrow geom half as long as its size says; render makes up for it)."""
    p = dynmodels.load("pendulum")
    m = p.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    cam = mujoco.MjvCamera()
    cam.type, cam.lookat[:], cam.distance, cam.azimuth, cam.elevation = mujoco.mjtCamera.mjCAMERA_FREE, \
        (0.5, 0, 1.5), 2.5, 90.0, 0.0  # looking along +y at the x-z plane
    spans = []
    with mujoco.Renderer(m, 240, 320) as r:
        for kind in ("arrow", ("rod", 0.01, (0.95, 0.35, 0.1, 1.0))):
            r.update_scene(d, camera=cam)
            r.scene.ngeom = 0  # only the link
            render.draw_links(r.scene, [(kind, (0.0, -0.5, 1.5), (1.0, -0.5, 1.5))], 0.03)
            image = r.render().astype(int)
            orange = (image[..., 0] > 150) & (image[..., 1] < 140) & (image[..., 2] < 90)
            cols = np.flatnonzero(orange.any(axis=0))
            spans.append(cols[-1] - cols[0])
    arrow, rod = spans
    # 10 %: the rod's round caps add its radius at both ends and the arrow's pointed tip shades below the
    # colour threshold; an arrow drawn half as long misses by 50 %
    assert rod > 100 and abs(arrow - rod) <= 0.1 * rod, spans


ARM = 1.0  # mjcf/governor.xml: the balls at (0, 0, -1) in the arms' frames, the hinges at the spindle's origin
HALF = 0.5  # the links pin at the arms' middles and are as long: a rhombus
TRAVEL = 2 * HALF * (1.16 - 0.92) / 0.92  # the sleeve's travel 2 a times the lever's ratio (r_v - r_f) / r_f


@pytest.fixture(scope="module")
def governor():
    return dynmodels.load("governor")


@pytest.fixture(scope="module")
def drawing(governor):
    return drawspec.spec(governor)


def _governor_data(governor, phi1, phi2=None, psi=0.3, dtau=0.0, omega=6.2):
    m = governor.model
    d = mujoco.MjData(m)
    d.qpos[:] = [psi, phi1, phi1 if phi2 is None else phi2]
    d.qvel[:] = [governor.params["N"] * omega, 0.0, 0.0]
    d.ctrl[:] = [dtau]
    mujoco.mj_forward(m, d)
    return d


def _pin(governor, d, k):
    """The point HALF along arm k from its hinge, from MuJoCo's frame of the arm's body (not its geoms)."""
    body = governor.model.body(f"arm{k}").id
    return d.xpos[body] + d.xmat[body].reshape(3, 3) @ (0.0, 0.0, -HALF * ARM)


def _z(point, d, governor):
    """Height above the arms' hinge (the spindle's origin) along the spindle's axis (+z)."""
    return float((np.asarray(point) - d.xpos[governor.model.body("spindle").id]) @ (0.0, 0.0, 1.0))


def _opening(parts):
    """The gap between the seat's top face and the gate's bottom face."""
    (gate_kind, g1, g2), (seat_kind, s1, s2) = parts["gate"][0], parts["seat"][0]
    assert g1[2] == pytest.approx(g2[2], abs=1e-15) and s1[2] == pytest.approx(s2[2], abs=1e-15)  # horizontal
    return (g1[2] - gate_kind[1]) - (s1[2] + seat_kind[1])


def _throttle(governor, phi, dtau):
    """kappa cos(phi) as the governor's equations have it: (1.38)'s third row times I, plus tau and dtau."""
    p = governor.params
    x3_dot = governor.f(0.0, np.array([phi, 0.0, 6.2]), np.array([dtau]))[2]
    return p["I"] * x3_dot + p["tau"] + dtau


@pytest.mark.parametrize("phi", [0.2, 0.6, np.pi / 4, 1.1, 1.4])
def test_links_run_from_the_arms_middles_to_the_sleeves_top(governor, drawing, phi):
    d = _governor_data(governor, phi, psi=1.1)
    parts = drawing.linkage(governor.model, d)
    assert len(parts["links"]) == 2
    top = parts["sleeve"][0][1]
    for k, (_, a, b) in zip((1, 2), parts["links"]):
        np.testing.assert_allclose(a, _pin(governor, d, k), rtol=0, atol=1e-12)  # on the arm, from MuJoCo's frames
        np.testing.assert_array_equal(b, top)  # on the sleeve
        assert np.linalg.norm(b - a) == pytest.approx(HALF * ARM, abs=1e-12)  # rigid: as long as the half-arm
    np.testing.assert_allclose(top[:2], 0.0, atol=1e-12)  # on the spindle's axis
    # the rhombus: the sleeve's top at 2 a cos(phi) below the hinge
    assert _z(top, d, governor) == pytest.approx(-2 * HALF * ARM * np.cos(phi), abs=1e-12)


def test_sleeve_rises_as_the_arms_swing_out(governor, drawing):
    low, high = 0.5, 1.1
    tops = []
    for phi in (low, high):
        d = _governor_data(governor, phi)
        tops.append(_z(drawing.linkage(governor.model, d)["sleeve"][0][1], d, governor))
    rise = tops[1] - tops[0]
    assert rise > 0.4  # up, by a readable 42 cm
    assert rise == pytest.approx(2 * HALF * ARM * (np.cos(low) - np.cos(high)), abs=1e-12)
    # the sleeve hangs sleeve_length under its top, the lever from its bottom
    d = _governor_data(governor, high)
    parts = drawing.linkage(governor.model, d)
    (_, top, bottom) = parts["sleeve"][0]
    assert _z(top, d, governor) - _z(bottom, d, governor) == pytest.approx(drawing.sleeve_length, abs=1e-12)
    np.testing.assert_array_equal(parts["lever"][0][1], bottom)


def test_sleeve_takes_the_mean_where_the_arms_differ(governor, drawing):
    phi1, phi2 = 0.6, 0.9
    d = _governor_data(governor, phi1, phi2)
    parts = drawing.linkage(governor.model, d)
    top = parts["sleeve"][0][1]
    assert _z(top, d, governor) == pytest.approx(-HALF * ARM * (np.cos(phi1) + np.cos(phi2)), abs=1e-12)
    for k, (_, a, b) in zip((1, 2), parts["links"]):
        np.testing.assert_allclose(a, _pin(governor, d, k), rtol=0, atol=1e-12)
        np.testing.assert_array_equal(b, top)


@pytest.mark.parametrize("phi, dtau", [(0.0, 0.0), (0.3, 500.0), (np.pi / 4, 0.0), (0.9, -1500.0), (1.4, 2000.0),
                                       (-0.7, 0.0)])
def test_valve_opening_is_the_throttle_term(governor, drawing, phi, dtau):
    """The gap between the gate and the seat is (0.261 m / kappa) times kappa cos(phi), the throttle term of
    (1.38), as the governor's f has it and as MuJoCo's valve plugin applies it; and the spindle's angle, the
    speed and the load step do not move it."""
    p = governor.params
    assert drawing.valve_travel() == pytest.approx(TRAVEL, abs=1e-15)
    assert TRAVEL == pytest.approx(0.261, abs=5e-4)  # the docstring's number
    d = _governor_data(governor, phi, psi=2.0, dtau=dtau)
    opening = _opening(drawing.linkage(governor.model, d))
    throttle = _throttle(governor, phi, dtau)
    assert throttle == pytest.approx(p["kappa"] * np.cos(phi), rel=1e-12)
    assert opening == pytest.approx(TRAVEL / p["kappa"] * throttle, abs=1e-12)
    # MuJoCo's valve: qfrc on the spindle (kappa cos(phi) - tau - dtau) / N
    applied = d.qfrc_actuator[0] * p["N"] + p["tau"] + dtau
    assert opening == pytest.approx(TRAVEL / p["kappa"] * applied, abs=1e-9)
    other = _opening(drawing.linkage(governor.model, _governor_data(governor, phi, psi=-0.4, dtau=0.0, omega=3.0)))
    assert other == pytest.approx(opening, abs=1e-12)


def test_valve_at_the_equilibrium_and_its_ends(governor, drawing):
    ops = {phi: _opening(drawing.linkage(governor.model, _governor_data(governor, phi)))
           for phi in (0.0, np.pi / 4, np.pi / 2)}
    assert ops[0.0] == pytest.approx(TRAVEL, abs=1e-12)  # wide open, arms hanging
    assert ops[np.pi / 4] == pytest.approx(0.184, abs=5e-4)  # phi_0 = 45 deg: the docstring's number
    assert ops[np.pi / 2] == pytest.approx(0.0, abs=1e-12)  # shut, arms horizontal
    assert ops[0.0] > ops[np.pi / 4] > ops[np.pi / 2]  # the valve closes as the arms swing out


@pytest.mark.parametrize("phi", [0.3, 0.8, 1.3])
def test_lever_is_straight_through_its_fulcrum_and_carries_the_gate(governor, drawing, phi):
    d = _governor_data(governor, phi)
    parts = drawing.linkage(governor.model, d)
    (_, start, end) = parts["lever"][0]
    post, pin = parts["fulcrum"]
    fulcrum = 0.5 * (pin[1] + pin[2])
    np.testing.assert_allclose(post[2][:2], fulcrum[:2], atol=1e-12)  # the post stands under the pin
    # the fulcrum on the lever's segment: collinear, between its ends
    along = (fulcrum - start) @ (end - start) / np.linalg.norm(end - start) ** 2
    assert 0 < along < 1
    np.testing.assert_allclose(start + along * (end - start), fulcrum, atol=1e-12)
    # the valve rod hangs from the lever's end, vertical, to the gate's middle
    (_, rod_top, rod_bottom) = parts["valve rod"][0]
    (_, g1, g2) = parts["gate"][0]
    np.testing.assert_array_equal(rod_top, end)
    np.testing.assert_allclose(rod_bottom, 0.5 * (g1 + g2), atol=1e-15)
    np.testing.assert_allclose((rod_top - rod_bottom)[:2], 0.0, atol=1e-15)
    # the lever's end moves the other way from the sleeve, by the lever's ratio
    d2 = _governor_data(governor, phi + 0.1)
    parts2 = drawing.linkage(governor.model, d2)
    sleeve_up = parts2["lever"][0][1][2] - start[2]
    end_down = end[2] - parts2["lever"][0][2][2]
    assert sleeve_up > 0 and end_down == pytest.approx((1.16 - 0.92) / 0.92 * sleeve_up, abs=1e-12)


def test_fixed_parts_stay_put_and_colours_are_the_models(governor, drawing):
    m = governor.model
    a = drawing.linkage(m, _governor_data(governor, 0.4, psi=0.0))
    b = drawing.linkage(m, _governor_data(governor, 1.2, psi=2.5, dtau=900.0))
    for part in ("fulcrum", "seat", "valve body"):
        for (_, a1, a2), (_, b1, b2) in zip(a[part], b[part]):
            np.testing.assert_allclose(a1, b1, atol=1e-12)
            np.testing.assert_allclose(a2, b2, atol=1e-12)
    for part in ("gate", "lever", "sleeve", "links"):  # what the arms move
        assert not np.allclose(a[part][0][1], b[part][0][1])

    def rgba(name):
        return m.mat_rgba[m.material(name).id]

    np.testing.assert_array_equal(a["gate"][0][0][2], rgba("effector"))
    for part in ("links", "sleeve", "lever", "valve rod"):
        for kind, _, _ in a[part]:
            np.testing.assert_array_equal(kind[2], rgba("steel"))
    for part in ("fulcrum", "seat", "valve body"):
        for kind, _, _ in a[part]:
            np.testing.assert_array_equal(kind[2], rgba("dark"))


@pytest.mark.parametrize("degrees", [35, 45, 60, 80])
def test_lever_clears_a_ball_passing_over_it(governor, drawing, degrees):
    """With an arm turned into the lever's plane the ball (radius 0.13) passes over the lever, not through
    it, from 35 to 80 degrees (below ~25 degrees the balls hang down to the flywheel itself)."""
    m = governor.model
    phi = np.radians(degrees)
    right = _governor_data(governor, phi).cam_xmat[m.camera(drawing.video_camera).id].reshape(3, 3)[:, 0]
    d = _governor_data(governor, phi, psi=np.arctan2(right[1], right[0]))  # arm2 swings towards +x, turned by psi
    (kind, start, end) = drawing.linkage(m, d)["lever"][0]
    ball = d.geom_xpos[m.geom("ball2").id]
    s = np.clip((ball - start) @ (end - start) / np.linalg.norm(end - start) ** 2, 0, 1)
    assert np.linalg.norm(ball - (start + s * (end - start))) > m.geom_size[m.geom("ball2").id][0] + kind[1]


@pytest.mark.parametrize("dtau", [1200.0, -700.0])
def test_links_are_the_linkage_then_the_load_arrow(governor, drawing, dtau):
    m = governor.model
    d = _governor_data(governor, 0.8, dtau=dtau)
    links = drawing.links(m, d)
    parts = drawing.linkage(m, d)
    flat = [lk for part in parts.values() for lk in part]
    assert len(links) == len(flat) + 1
    for (k1, a1, b1), (k2, a2, b2) in zip(links, flat):
        assert k1[:2] == k2[:2]
        np.testing.assert_array_equal(a1, a2)
        np.testing.assert_array_equal(b1, b2)
    kind, a, b = links[-1]
    assert kind == "arrow"  # the load step, as the input-arrow tests above check it
    full = checkspec.spec(governor).input_box[0]
    assert np.linalg.norm(b - a) == pytest.approx(drawing.arrow_length * abs(dtau) / full, rel=1e-12)
    # every entry reaches the scene: one geom a rod, one for the arrow
    scene = mujoco.MjvScene(m, maxgeom=1000)
    render.draw_links(scene, links, drawing.link_radius)
    assert scene.ngeom == len(links)
    gates = [g for g in scene.geoms[:scene.ngeom] if np.allclose(g.rgba, m.mat_rgba[m.material("effector").id])]
    assert len(gates) == 1


def test_drawing_leaves_the_state_alone(governor, drawing):
    m = governor.model
    d = _governor_data(governor, 0.7, 0.75, psi=0.4, dtau=300.0)
    before = {f: getattr(d, f).copy() for f in ("qpos", "qvel", "ctrl", "qacc", "qfrc_actuator", "xpos", "geom_xpos")}
    drawing.links(m, d)
    for f, v in before.items():
        np.testing.assert_array_equal(getattr(d, f), v, err_msg=f)


WHEEL_RADIUS, BODY_HALF_HEIGHT = 0.3, 0.15  # mjcf/quarter_car.xml
UNSPRUNG_HEIGHT, SPRUNG_HEIGHT = 0.3, 0.6  # the bodies' pos: the wheel's axle over z_u = 0, the body over it


def _quarter_car_data(plant, z_u=0.0, stroke=0.0, z_r=0.0, f_a=0.0, d=0.0, time=0.0):
    m = plant.model
    data = mujoco.MjData(m)
    data.qpos[:], data.act[:], data.ctrl[:], data.time = [z_u, stroke], [z_r], [f_a, d], time
    mujoco.mj_kinematics(m, data)
    return data


def _tyre_coil(links):
    return [lk for lk in links if isinstance(lk[0], tuple) and lk[0][1] == qc.TYRE_COIL[1]]


def _quarter_car_arrows(links):
    return [(np.asarray(a), np.asarray(b)) for kind, a, b in links if kind == "arrow"]


@pytest.mark.parametrize("z_r, deflection", [(0.12, -0.006), (-0.03, 0.004), (0.05, 0.0)])
def test_tyre_coil_runs_from_the_axle_to_the_road_at_z_r(z_r, deflection):
    p = dynmodels.load("quarter_car")
    dr = drawspec.spec(p)
    z_u = z_r + deflection  # x3 = z_u - z_r
    coil = _tyre_coil(dr.links(p.model, _quarter_car_data(p, z_u=z_u, stroke=0.03, z_r=z_r)))
    assert len(coil) == 12 * qc.TYRE_TURNS + 2  # the helix and its two lead-ins
    for (_, _, b), (_, a, _) in zip(coil[:-1], coil[1:]):
        np.testing.assert_array_equal(a, b)  # one unbroken wire
    top, bottom = np.asarray(coil[0][1]), np.asarray(coil[-1][2])
    np.testing.assert_allclose(top, [0.0, dr.tyre_front, UNSPRUNG_HEIGHT + z_u], atol=1e-15)  # the axle
    np.testing.assert_allclose(bottom, [0.0, dr.tyre_front, z_r], atol=1e-15)  # the road under it
    # the coil is exactly as long as the axle is above the road: the wheel's radius plus the deflection
    assert top[2] - bottom[2] == pytest.approx(WHEEL_RADIUS + deflection, abs=1e-15)
    rgba = np.asarray(coil[0][0][2])
    s = min(1.0, abs(deflection) / dr.tyre_box)
    want = (1 - s) * qc.GREY + s * (qc.RED if deflection < 0 else qc.BLUE)
    np.testing.assert_allclose(rgba[:3], want, atol=1e-15)  # the mm deflection shown as colour
    if deflection < 0:
        assert rgba[0] > rgba[2] + 0.3  # compressed: red
    elif deflection > 0:
        assert rgba[2] > rgba[0] + 0.2  # stretched: blue
    else:
        np.testing.assert_array_equal(rgba[:3], qc.GREY)


def test_arrows_follow_the_inputs_where_they_act():
    p = dynmodels.load("quarter_car")
    dr = drawspec.spec(p)
    f_full, d_full = checkspec.spec(p).input_box
    z_u, stroke, z_r = 0.02, -0.05, 0.1
    for f_a, d in [(1000.0, 0.5), (-1500.0, -0.3)]:
        arrows = _quarter_car_arrows(dr.links(p.model, _quarter_car_data(p, z_u, stroke, z_r, f_a, d)))
        assert len(arrows) == 3
        (body, body_tip), (wheel, wheel_tip), (road, road_tip) = arrows
        underside = UNSPRUNG_HEIGHT + SPRUNG_HEIGHT + z_u + stroke - BODY_HALF_HEIGHT
        np.testing.assert_allclose(body, [0.0, dr.arrow_front, underside], atol=1e-15)
        np.testing.assert_allclose(wheel, [0.0, dr.arrow_front, UNSPRUNG_HEIGHT + z_u + WHEEL_RADIUS], atol=1e-15)
        np.testing.assert_allclose(road, [0.0, dr.front, z_r], atol=1e-15)  # the road under the tyre
        long_f, long_d = dr.arrow_lengths
        # F_a pushes the masses apart: up on the body, down on the wheel; d is the road's velocity, up
        np.testing.assert_allclose(body_tip - body, [0, 0, long_f * f_a / f_full], atol=1e-15)
        np.testing.assert_allclose(wheel_tip - wheel, [0, 0, -long_f * f_a / f_full], atol=1e-15)
        np.testing.assert_allclose(road_tip - road, [0, 0, long_d * d / d_full], atol=1e-15)
    quiet = _quarter_car_arrows(dr.links(p.model, _quarter_car_data(p, z_u, stroke, z_r)))
    assert all(np.linalg.norm(b - a) < render.ARROW_MIN for a, b in quiet)  # no input: no arrows drawn


def _drawn(monkeypatch, plant, u, seconds, fps):
    """The links render.frames draws at each frame (trace rods first, then the plant's links), and the
    road height z_r of each frame."""
    drawn, heights = [], []
    monkeypatch.setattr(render, "draw_links", lambda scene, links, scale: drawn.append(list(links)))
    drawing = type(drawspec.spec(plant))
    trace = drawing.trace

    def spy(self, model, data):
        heights.append(qc.road_height(model, data))
        return trace(self, model, data)

    monkeypatch.setattr(drawing, "trace", spy)
    render.frames(plant, x0=np.zeros(4), seconds=seconds, u=u, fps=fps, size=(32, 24), overlay=False)
    return drawn, np.array(heights)


def test_the_road_passed_goes_by_at_the_drawing_speed(monkeypatch):
    """A steady climb d = 0.4 m/s: z_r = d t (the integrator's activation), so the road drawn behind
    the tyre is the ramp of slope d / v, each recorded point at its height, moved back v times its age."""
    p = dynmodels.load("quarter_car")
    dr = drawspec.spec(p)
    d, seconds, fps = 0.4, 1.0, 10
    u = np.column_stack([np.zeros(len(p.grid(seconds)) - 1), np.full(len(p.grid(seconds)) - 1, d)])
    drawn, heights = _drawn(monkeypatch, p, u, seconds, fps)
    times = np.arange(round(seconds * fps) + 1) / fps
    np.testing.assert_allclose(heights, d * times, atol=1e-12)  # the road under the tyre at each frame
    assert dr.trace_drift == (-dr.road_speed, 0.0, 0.0) and dr.road_speed > 0
    rods = drawn[-2]  # the last frame's trace
    assert len(rods) == len(times) - 1
    points = np.array([a for _, a, _ in rods] + [rods[-1][2]])
    age = seconds - times
    np.testing.assert_allclose(points[:, 0], -dr.road_speed * age, atol=1e-12)
    np.testing.assert_allclose(points[:, 2], heights - dr.trace_radius, atol=1e-15)  # the band's top is z_r
    np.testing.assert_allclose(np.diff(points[:, 2]) / np.diff(points[:, 0]), d / dr.road_speed, rtol=1e-9)
    assert all(kind == ("rod", dr.trace_radius, dr.trace_rgba) for kind, _, _ in rods)
    # the faint roads: ahead of the tyre level at z_r, and before the run level at z_r(0) = 0, meeting the
    # oldest recorded point; each cut at the video frame's edges, less its band's round end (issue 22: the
    # frame shows every drawn part whole), so the one before the run is drawn while its end is in view
    frame = [_faint(dr, drawn[j]) for j in (1, -1)]  # draw_links' calls: each frame's trace, then its links
    data = mujoco.MjData(p.model)
    mujoco.mj_forward(p.model, data)  # the fixed camera's pose
    left, right = dr.view_edges(p.model, data, 0.0)
    (ahead, ahead_end), (before, before_end) = frame[0]  # t = 0: the run's start in view
    np.testing.assert_allclose(before_end, [0.0, 0.0, -dr.trace_radius], atol=1e-12)
    np.testing.assert_allclose(before[0], max(-dr.road_before, left + dr.trace_radius), atol=1e-12)
    np.testing.assert_allclose(ahead_end[0], min(dr.road_ahead, right - dr.trace_radius), atol=1e-12)
    left, right = dr.view_edges(p.model, data, heights[-1])
    assert points[0][0] < left  # t = 1 s: the road under the tyre at t = 0 has gone by out of view
    ((ahead, ahead_end),) = frame[1]
    np.testing.assert_allclose(ahead, points[-1], atol=1e-12)
    np.testing.assert_allclose(ahead_end[0] - ahead[0], min(dr.road_ahead, right - dr.trace_radius), atol=1e-12)


def _faint(dr, links):
    return [(np.asarray(a), np.asarray(b)) for kind, a, b in links
            if isinstance(kind, tuple) and kind[1] == dr.trace_radius]


def _project(m, data, cam, point, size=(640, 480)):
    """Pixel (column, row) of a world point in camera ``cam`` (MuJoCo's pinhole: fovy vertical)."""
    width, height = size
    rel = data.cam_xmat[cam].reshape(3, 3).T @ (np.asarray(point) - data.cam_xpos[cam])
    f = 0.5 * height / np.tan(np.radians(m.cam_fovy[cam]) / 2)
    return width / 2 + f * rel[0] / -rel[2], height / 2 - f * rel[1] / -rel[2]


def test_the_video_camera_frames_the_car_and_the_road_over_the_check_run():
    """Over the gallery's run (the check run, 5 s) the body, the wheel and the road under it stay in the
    640x480 frame of the camera ``road``, clear of the state overlay's corner, and fill more than half its
    height and its width (the body, 1 m long, kept right of the overlay's box, 382 px wide, takes the scale)."""
    p = dynmodels.load("quarter_car")
    dr = drawspec.spec(p)
    m = p.model
    cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, dr.video_camera)
    assert cam >= 0
    cs = checkspec.spec(p)
    u = cs.input(p.grid(5.0))
    data = mujoco.MjData(m)
    dynmodels.sim.set_state(p, data, cs.x0(), np.zeros(m.nu))
    rows, cols = [], []
    for k in range(len(u)):
        data.ctrl[:] = u[k]
        mujoco.mj_step(m, data)
        if k % 100:
            continue
        mujoco.mj_kinematics(m, data)
        x_s, z_s = data.body("sprung").xpos[[0, 2]]
        x_u, z_u = data.body("unsprung").xpos[[0, 2]]
        z_r = qc.road_height(m, data)
        body = [(x_s + a, -0.4, z_s + b * BODY_HALF_HEIGHT) for a in (-0.5, 0.5) for b in (-1, 1)]
        wheel = [(x_u, -0.1, z_u + WHEEL_RADIUS), (x_u - WHEEL_RADIUS, -0.1, z_u), (x_u + WHEEL_RADIUS, -0.1, z_u)]
        road = [(x_u, 0.0, z_r - 2 * dr.trace_radius), (x_u - 1.5, 0.0, z_r)]
        for point in body + wheel + road:
            c, r = _project(m, data, cam, point)
            assert 0 <= c <= 640 and 0 <= r <= 480, (data.time, point, c, r)
            cols.append(c)
            rows.append(r)
        for point in body:  # the overlay's box with a ghost: 382 x 227 pixels at the top left (render.overlay_rects)
            c, r = _project(m, data, cam, point)
            assert c > 382 or r > 227, (data.time, point, c, r)
    # measured: the points span 56% of the height and 66% of the width
    assert max(rows) - min(rows) > 0.5 * 480 and max(cols) - min(cols) > 0.6 * 640


def test_drawing_changes_no_physics():
    """The added geoms (the rim) carry no mass and touch nothing; the masses are the parameters' and the
    model's sizes the book's four states and two inputs."""
    for params in ({}, {"m_s": 300.0, "m_u": 40.0}):
        p = dynmodels.load("quarter_car", **params)
        m = p.model
        assert m.body("unsprung").mass[0] == p.params["m_u"] and m.body("sprung").mass[0] == p.params["m_s"]
        np.testing.assert_array_equal(m.body("unsprung").inertia, [1.0, 1.0, 1.0])
        np.testing.assert_array_equal(m.body("sprung").inertia, [10.0, 10.0, 10.0])
        assert (m.nq, m.nv, m.na, m.nu, m.nsensor) == (2, 2, 1, 2, 0)
        assert not m.geom_contype.any() and not m.geom_conaffinity.any()
    spec = mujoco.MjSpec.from_file(str(dynmodels.sim.mjcf_dir() / "quarter_car.xml"))
    assert spec.compiler.inertiafromgeom == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE


CAR_SIZE = (640, 480)


@pytest.fixture(scope="module")
def car():
    return dynmodels.load("vehicle")


def _id(m, kind, name):
    return mujoco.mj_name2id(m, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), name)


def _state(p, x, ctrl, X=0.0):
    """(model copy, data) at the book state x, MuJoCo's X, the held input ctrl, decorated as for a frame."""
    m = copy.copy(p.model)
    d = mujoco.MjData(m)
    qpos, qvel, _ = p.to_mujoco(np.asarray(x, float))
    d.qpos[:], d.qvel[:], d.ctrl[:] = qpos, qvel, ctrl
    d.qpos[_id(m, "joint", "X")] = X
    mujoco.mj_forward(m, d)
    drawspec.spec(p).decorate(m, d)
    return m, d


def _yaw(xmat):
    """The heading (counter-clockwise from MuJoCo's X) of a frame's x axis: a wheel's rolling direction."""
    R = np.asarray(xmat).reshape(3, 3)
    return np.arctan2(R[1, 0], R[0, 0])


def test_the_drawing_has_no_mass_and_no_contacts(car):
    m = car.model
    chassis = _id(m, "body", "car")
    assert m.body_mass[chassis] == car.params["m"] == 1280.0
    np.testing.assert_array_equal(m.body_inertia[chassis], [car.params["I_z"]] * 3)
    assert (m.nq, m.nv, m.na, m.nu, m.nsensor, m.nplugin) == (3, 3, 0, 2, 0, 1)
    assert not m.geom_contype.any() and not m.geom_conaffinity.any()


def test_the_drawing_is_not_the_physics(car):
    """Without a single geom, light or camera the model runs the check's manoeuvre bit for bit the same."""
    spec = car.spec.copy()
    for element in [*spec.geoms, *spec.lights, *spec.cameras]:
        spec.delete(element)
    bare = dynmodels.load("vehicle")
    bare.model = spec.compile()
    assert bare.model.ngeom == 0
    cs = checkspec.spec(car)
    u = cs.input(car.grid(1.0))
    a, b = car.simulate(x0=cs.x0(), t_final=1.0, u=u), bare.simulate(x0=cs.x0(), t_final=1.0, u=u)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a["X"], b["X"])


@pytest.mark.parametrize("ctrl", [(0.05, 0.0), (-0.03, 0.02), (0.0, 0.0)])
def test_the_wheels_steer_by_the_held_input(car, ctrl):
    """After decorate the front wheels head delta_f, the rear delta_r from the body (SAE: + to the right,
    clockwise from above: -delta in MuJoCo's counter-clockwise yaw), wherever the car heads."""
    m, d = _state(car, [0.3, 0.4, -0.2, -2.0], ctrl, X=17.0)
    body = _yaw(d.xmat[_id(m, "body", "car")])
    assert body == pytest.approx(-0.4)
    for axle, delta in zip(("front", "rear"), ctrl):
        for side in ("left", "right"):
            g = _id(m, "geom", f"{axle}_{side}")
            steer = _yaw(d.geom_xmat[g]) - body
            assert steer == pytest.approx(-delta, abs=1e-12), f"{axle}_{side}"
            assert np.asarray(d.geom_xmat[g]).reshape(3, 3)[2, 2] == pytest.approx(0.0, abs=1e-12)  # axle level


def test_the_wheels_stand_on_the_road_at_the_axles(car):
    m, d = _state(car, [0, 0, 0, 0], (0.0, 0.0))
    for axle, x in (("front", car.params["l1"]), ("rear", -car.params["l2"])):
        for side, y in (("left", vehicle.TRACK / 2), ("right", -vehicle.TRACK / 2)):
            g = _id(m, "geom", f"{axle}_{side}")
            np.testing.assert_allclose(d.geom_xpos[g][:2], [x, y], atol=1e-12)
            assert d.geom_xpos[g][2] - m.geom_size[g][0] == pytest.approx(0.0, abs=1e-12)  # radius down: the road
    short = dynmodels.load("vehicle", "exercise_1_7")  # l1 = l2 = 1 m: the wheels move with the axles
    assert short.model.geom_pos[_id(short.model, "geom", "rear_left")][0] == -1.0


def test_the_tyres_glow_with_their_lateral_force(car):
    m, d = _state(car, [0, 0, 0, 0], (0.0, 0.0))
    rubber = m.mat_rgba[_id(m, "material", "rubber")]
    wheel = _id(m, "geom", "front_left")
    np.testing.assert_array_equal(m.geom_rgba[wheel], rubber)  # no slip: plain rubber
    m, d = _state(car, [0, 0, 0, 0], (0.05, 0.0))  # front slip 0.05 rad, half of LINEAR_RANGE
    glow = np.sqrt(0.5)
    np.testing.assert_allclose(m.geom_rgba[wheel], rubber + glow * (vehicle.SLIP_RGBA - rubber), rtol=1e-6)
    np.testing.assert_array_equal(m.geom_rgba[_id(m, "geom", "rear_left")], rubber)
    sat = dynmodels.load("vehicle", "saturating")
    m, d = _state(sat, [0, 0, 0, 0], (0.3, 0.0))  # F(0.3 rad) = F_peak: full glow
    np.testing.assert_allclose(m.geom_rgba[_id(m, "geom", "front_right")], vehicle.SLIP_RGBA, atol=2e-3)


def test_the_trace_is_the_centre_of_gravity_on_the_road(car):
    m, d = _state(car, [0.3, 0.2, 0.1, -4.5], (0.01, 0.0), X=42.0)
    drawing = drawspec.spec(car)
    point = drawing.trace(m, d)
    np.testing.assert_array_equal(point[:2], d.xpos[_id(m, "body", "car")][:2])
    assert point[:2].tolist() == [42.0, -4.5]
    assert 0.01 < point[2] - drawing.trace_radius < 0.05  # on the road, just above the lane paint (1 cm)


def test_the_input_arrows_act_at_the_axles(car):
    m, d = _state(car, [0, 0.3, 0, 0], (0.05, -0.02))
    right = -np.asarray(d.xmat[_id(m, "body", "car")]).reshape(3, 3)[:, 1]
    drawing = drawspec.spec(car)
    arrows = drawing.links(m, d)
    assert [k for k, *_ in arrows] == ["arrow", "arrow"]
    for (_, p1, p2), site, sign in zip(arrows, ("front_axle", "rear_axle"), (1.0, -1.0)):
        np.testing.assert_allclose(p1[:2], d.site_xpos[_id(m, "site", site)][:2], atol=1e-12)
        np.testing.assert_allclose(p2 - p1, sign * vehicle.ARROW_LENGTH * right, atol=1e-12)  # full steer
    m, d = _state(car, [0, 0, 0, 0], (0.001, 0.0))  # 2 % of full steer: no blob of an arrow
    assert drawing.links(m, d) == []


def test_the_lanes_are_where_the_lane_change_goes(car):
    """Dashed lines every LANE (3.5 m) with the car's start lane centred on Y = 0, the suite's target lanes
    (Y = +-LANE) and the check run's whole drift (t_final) inside the solid edges, and paint along its X."""
    m = car.model
    edges = [_id(m, "geom", f"edge_{s}") for s in ("left", "right")]
    dashes = [g for g in range(m.ngeom) if m.geom(g).name.startswith("dash_")]
    paint = np.flatnonzero(m.geom_matid == _id(m, "material", "marking"))
    assert sorted(paint) == sorted(dashes + edges) and len(dashes) == 72
    lines = np.unique(m.geom_pos[dashes][:, 1])
    np.testing.assert_allclose(np.diff(lines), LANE)
    assert LANE / 2 in lines and -LANE / 2 in lines  # the start lane, centred on Y = 0
    left, right = m.geom_pos[edges][:, 1]
    edges = np.array([right, *lines, left])
    np.testing.assert_allclose(np.diff(edges), LANE)
    assert right < -LANE < LANE < left  # the suite's lane change either way
    cs = checkspec.spec(car)
    run = car.simulate(x0=cs.x0(), u=cs.input(car.grid()))
    half = vehicle.TRACK / 2 + 0.1
    assert right < run["Y"].min() - half and run["Y"].max() + half < left
    ends = m.geom_pos[dashes][:, 0] + m.geom_size[dashes][:, 0]
    assert m.geom_pos[dashes][:, 0].min() < run["X"][0] and run["X"][-1] < ends.max()
    road = _id(m, "geom", "road")
    assert m.geom_pos[road][0] + m.geom_size[road][0] >= ends.max()
    book = car.simulate(u=car.double_lane_change(car.grid(), delta=0.05))  # from straight, one lane over
    assert -1.5 * LANE < book["Y"].min() < -LANE / 2 and np.abs(book["Y"][-1]) < 0.1


def test_nothing_to_alias_far_off(car):
    """The road, the verge and the lane paint are flat colours (no texture to alias into moire), and the
    chase camera looks down at the road: its top edge's ray meets the road within 60 m, short of the horizon."""
    m = car.model
    assert all(m.mat_texid[_id(m, "material", n)].max() < 0 for n in ("asphalt", "verge", "marking"))
    cam = _id(m, "camera", "chase")
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    R = np.asarray(d.cam_xmat[cam]).reshape(3, 3)
    half = np.radians(m.cam_fovy[cam] / 2)
    top = -R[:, 2] * np.cos(half) + R[:, 1] * np.sin(half)
    assert top[2] < 0
    assert d.cam_xpos[cam][2] / -top[2] * np.hypot(*top[:2]) < 60.0


def _corners(m, d, g):
    """The world corners of geom g's bounding box (a box's, or a cylinder's: radius, radius, half-length)."""
    size = m.geom_size[g][[0, 0, 1]] if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER else m.geom_size[g]
    signs = np.array(np.meshgrid(*[[-1.0, 1.0]] * 3)).reshape(3, -1).T
    return d.geom_xpos[g] + (signs * size) @ np.asarray(d.geom_xmat[g]).reshape(3, 3).T


def test_the_chase_camera_keeps_the_car_in_frame(car):
    """The video's camera follows the car: along the check run the whole car, its wheels included, stays
    inside a 640x480 frame, a fifth of its width and a third of its height at least."""
    assert drawspec.spec(car).video_camera == "chase"
    m = car.model
    cam, chassis = _id(m, "camera", "chase"), _id(m, "body", "car")
    cs = checkspec.spec(car)
    t = car.grid(6.0)
    run = car.simulate(x0=cs.x0(), t_final=6.0, u=cs.input(t))
    f = 0.5 * CAR_SIZE[1] / np.tan(np.radians(m.cam_fovy[cam] / 2))
    d = mujoco.MjData(m)
    for k in range(0, len(t), 250):
        qpos, qvel, _ = car.to_mujoco(run.x[k])
        d.qpos[:], d.qvel[:] = qpos, qvel
        d.qpos[0] = run["X"][k]
        mujoco.mj_forward(m, d)
        points = np.concatenate([_corners(m, d, g) for g in range(m.ngeom) if m.geom_bodyid[g] == chassis])
        R = np.asarray(d.cam_xmat[cam]).reshape(3, 3)
        local = (points - d.cam_xpos[cam]) @ R
        u = CAR_SIZE[0] / 2 + f * local[:, 0] / -local[:, 2]
        v = CAR_SIZE[1] / 2 - f * local[:, 1] / -local[:, 2]
        assert (local[:, 2] < 0).all()
        assert u.min() > 0 and u.max() < CAR_SIZE[0] and v.min() > 0 and v.max() < CAR_SIZE[1], t[k]
        assert u.max() - u.min() > CAR_SIZE[0] / 5 and v.max() - v.min() > CAR_SIZE[1] / 3, t[k]  # large


def test_frames_run_bit_for_bit_as_simulate(car, monkeypatch):
    """render.frames, which decorates (steers the wheels, mj_kinematics) before every frame, steps the same
    run as simulate, bit for bit; its frames show the wheels, the path and the arrows."""
    cs = checkspec.spec(car)
    seconds = 0.6
    u = cs.input(car.grid(seconds))
    states = []
    step = render.step

    def recording(*args):
        out = step(*args)
        states.append(out[1])
        return out

    monkeypatch.setattr(render, "step", recording)
    images = render.frames(car, x0=cs.x0(), seconds=seconds, u=u, fps=50, size=(64, 48), overlay=False)
    run = car.simulate(x0=cs.x0(), t_final=seconds, u=u)
    assert len(images) == 31 and len(states) == len(run.t) - 1
    np.testing.assert_array_equal(np.array(states), run.x[1:])


GHOST_SIZE = (160, 120)


def _ghost_geoms(plant, x_book, x_mujoco):
    """The scene of the MuJoCo state with the ghost of the book state added: (MuJoCo's dynamic geoms,
    the ghost's), as (position, rgba) arrays."""
    m = plant.model
    d, gd = mujoco.MjData(m), mujoco.MjData(m)
    sim.set_state(plant, d, x_mujoco, np.zeros(m.nu))
    mujoco.mj_forward(m, d)
    with mujoco.Renderer(m, *GHOST_SIZE[::-1]) as r:
        r.update_scene(d)
        before = r.scene.ngeom
        render.add_ghost(drawspec.spec(plant), m, gd, x_book, r.scene, mujoco.MjvOption(), d,
                         render.free_coordinates(plant, x_book))
        geoms = [r.scene.geoms[i] for i in range(r.scene.ngeom)]
        dynamic = [g for g in geoms[:before] if g.category == mujoco.mjtCatBit.mjCAT_DYNAMIC]
        ghost = geoms[before:]
        return ([(np.array(g.pos), np.array(g.rgba)) for g in dynamic],
                [(np.array(g.pos), np.array(g.rgba)) for g in ghost])


def test_the_ghost_is_the_models_own_moving_geometry_translucent():
    p = dynmodels.load("cartpole")
    x = np.array([0.3, 0.0, 0.2, 0.0])
    solid, ghost = _ghost_geoms(p, x, x)
    assert len(ghost) == len(solid) > 0
    for (pos_s, _), (pos_g, rgba_g) in zip(solid, ghost):
        np.testing.assert_allclose(pos_g, pos_s, atol=1e-12)  # the same state: the same place
        assert rgba_g[3] == pytest.approx(render.GHOST_ALPHA)


def test_the_quarter_cars_ghost_stands_on_mujocos_road():
    """Its book state is relative to the road (z_u - z_r): with the road up 15 cm, the ghost of MuJoCo's
    own book state is where MuJoCo's body is, not 15 cm below it."""
    p = dynmodels.load("quarter_car")
    m = p.model
    d, gd = mujoco.MjData(m), mujoco.MjData(m)
    x = np.array([0.01, 0.2, -0.004, 0.1])
    sim.set_state(p, d, x, np.zeros(m.nu))
    d.act[0] = 0.15  # z_r
    d.qpos[0] += 0.15  # z_u = x3 + z_r: the same book state on a raised road
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(p.from_mujoco(d.qpos, d.qvel, d.act), x, atol=1e-15)
    with mujoco.Renderer(m, *GHOST_SIZE[::-1]) as r:
        r.update_scene(d)
        before = r.scene.ngeom
        render.add_ghost(drawspec.spec(p), m, gd, x, r.scene, mujoco.MjvOption(), d, render.free_coordinates(p, x))
        geoms = [r.scene.geoms[i] for i in range(r.scene.ngeom)]
    solid = [np.array(g.pos) for g in geoms[:before] if g.category == mujoco.mjtCatBit.mjCAT_DYNAMIC]
    ghost = [np.array(g.pos) for g in geoms[before:]]
    assert len(ghost) == len(solid) > 0
    np.testing.assert_allclose(ghost, solid, atol=1e-12)


def test_the_ghost_travels_with_the_run_where_the_book_state_says_nothing():
    assert list(render.free_coordinates(dynmodels.load("vehicle"), np.zeros(4))) == [True, False, False]
    assert not render.free_coordinates(dynmodels.load("pendulum"), np.zeros(2)).any()


def test_the_ghost_is_the_book_run_on_the_render_grid():
    p = dynmodels.load("pendulum")
    x0 = [1.0, 0.0]
    t = p.grid(1.0)
    u = np.full((len(t) - 1, 1), 0.5)
    held = dynmodels.inputs.HeldInput.build(u, len(t) - 1, p.inputs)
    book = render.ghost_run(p, np.array(x0), t, u, held)
    ref = p.reference(x0=x0, t_final=1.0, u=u)
    np.testing.assert_array_equal(book.x, ref.x)


@pytest.mark.parametrize("name, preset, apart", [("pendulum", None, False), ("vehicle", "saturating", True)])
def test_the_ghost_parts_from_mujoco_where_the_book_is_not_the_physics(name, preset, apart):
    """The pendulum's book ODE is its MuJoCo model (to ~1e-7: the ghost covers the body); the vehicle's
    book model (1.54) has linear tyres, MuJoCo's saturating ones (preset "saturating"): after its check
    run's lane change the two cars stand visibly apart (13 cm in Y), though the ghost travels along the
    road with MuJoCo's car (the distance X is not a book state)."""
    p = dynmodels.load(name, preset)
    cs = dynmodels.check.spec(p)
    t_final = min(p.t_final, 6.0)
    u = cs.input(p.grid(t_final)) if p.inputs else None
    run = p.simulate(x0=cs.x0(), t_final=t_final, u=u)
    book = p.reference(x0=cs.x0(), t_final=t_final, u=u)
    solid, ghost = _ghost_geoms(p, book.x[-1], run.x[-1])
    gap = max(np.linalg.norm(a[0] - b[0]) for a, b in zip(solid, ghost))
    if apart:
        assert gap > 0.05  # 5 cm: visible at the frame's scale
    else:
        assert gap < 1e-5


def test_frames_with_a_ghost_and_an_overlay(tmp_path):
    p = dynmodels.load("cartpole", "frictionless")  # at rest its book ODE with friction is too stiff for DOP853
    size = (640, 480)  # the default: the text box fills the corner, not the frame
    plain = render.frames(p, seconds=0.2, fps=10, size=size, overlay=False)
    ghost = render.frames(p, seconds=0.2, fps=10, size=size, ghost=True, overlay=False)
    text = render.frames(p, seconds=0.2, fps=10, size=size, ghost=True, overlay=True)
    assert len(plain) == len(ghost) == len(text) == 3
    assert all(a.shape == (size[1], size[0], 3) and a.dtype == np.uint8 for a in ghost + text)
    assert any(np.any(a != b) for a, b in zip(plain, ghost))  # the ghost is drawn
    corner = (slice(0, size[1] // 4), slice(0, size[0] // 3))
    rest = (slice(size[1] // 2, None), slice(size[0] // 2, None))
    assert np.any(text[0][corner] != ghost[0][corner])  # the text box is in the corner ...
    assert np.array_equal(text[0][rest], ghost[0][rest])  # ... and nowhere else


def test_a_ghost_the_book_cannot_run_says_so():
    with pytest.raises(dynmodels.SimulationError, match=r"^ghost: the book's ODE for this run failed: cartpole: "
                                                        r"too stiff for DOP853"):
        render.frames(dynmodels.load("cartpole"), seconds=0.2, fps=10, size=GHOST_SIZE, ghost=True)


def test_a_ghost_of_a_scipy_plant_is_refused_before_any_work():
    with pytest.raises(InputError, match=r"ghost: logistic is integrated by scipy"):
        render.frames(dynmodels.load("logistic"), seconds=0.2, fps=10, size=GHOST_SIZE, ghost=True)


def test_render_ghost_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "g.mp4"
    assert cli.main(["render", "pendulum", "--ghost", "--t-final", "0.3", "--fps", "10", "--size", "160x120",
                     "-o", str(out)]) == 0
    assert out.stat().st_size > 0 and "wrote" in capsys.readouterr().out


def test_the_overlay_says_what_the_drawing_exaggerates(monkeypatch):
    """The machine tool's twist is drawn 100x and the quarter car's road passes at a drawing speed: the
    overlay says so (its draw spec's video_notes), in the same box."""
    mt = drawspec.spec(dynmodels.load("machine_tool"))
    qc = drawspec.spec(dynmodels.load("quarter_car"))
    assert mt.video_notes() == ["screw twist drawn 100x"]
    assert qc.video_notes() == [f"road drawn passing at {qc.road_speed:g} m/s"]
    assert drawspec.spec(dynmodels.load("pendulum")).video_notes() == []
    image = np.full((240, 320, 3), 90, np.uint8)
    with_note = render.draw_overlay(image, mt, 0.0, mt.plant.x0, np.zeros(1))
    monkeypatch.setattr(type(mt), "video_notes", lambda self: [])
    without = render.draw_overlay(image, mt, 0.0, mt.plant.x0, np.zeros(1))
    rows = np.flatnonzero((with_note != without).any(axis=(1, 2)))
    assert len(rows) and rows.min() > 0.1 * 240  # a line more, below the states
