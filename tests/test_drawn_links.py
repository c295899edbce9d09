"""What the videos draw for the inputs and the machine tool's screw (issue 11): each input as an arrow from
the point where it acts, as long as the input over its check box's full scale and turned with its sign,
pushing the way MuJoCo's actuator pushes; the lead screw's twist (Zak, Exercise 1.6) as marks whose
angles run from the gear end to the load; and that none of it touches the physics."""

import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import checkspec, drawspec, render


def _data(plant, qpos, ctrl, qvel=None):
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
    d = _data(plant, qpos, np.zeros(m.nu))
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
    d = _data(p, [theta], [u])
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
    d = _data(p, [x, theta], [u])  # qpos = (x, theta)
    (arrow,) = _arrows(dr.links(p.model, d))
    _check_arrow(p, arrow, (x, dr.arrow_front, 0.0), (1.0, 0.0, 0.0), u, _full("cartpole")[0], dr.arrow_length)
    _pushes(p, d, "cart", arrow[0], arrow[1] - arrow[0], 0)
    _not_drawn(p, [x, theta])


@pytest.mark.parametrize("theta, r, T, F", [(0.5, 1.3, 120.0, -30.0), (2.5, 0.6, -150.0, 60.0)])
def test_theta_r_torque_at_the_arm_and_radial_force_at_the_load(theta, r, T, F):
    p = dynmodels.load("theta_r", r1=0.8)  # m1 follows r1
    dr = drawspec.spec(p)
    r1 = p.params["r1"]
    d = _data(p, [theta, r], [T, F])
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
    only_T = _arrows(dr.links(p.model, _data(p, [theta, r], [T, 0.0])))
    np.testing.assert_array_equal(only_T[1][0], only_T[1][1])
    assert np.linalg.norm(only_T[0][1] - only_T[0][0]) > 0
    _not_drawn(p, [theta, r])


@pytest.mark.parametrize("dtau", [1500.0, -400.0])
def test_governor_load_step_brakes_the_flywheel_rim(dtau):
    p = dynmodels.load("governor")
    dr = drawspec.spec(p)
    m = p.model
    phi = 0.8
    d = _data(p, [0.3, phi, phi], [dtau], qvel=[3.7, 0.0, 0.0])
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
    d = _data(p, [x], [F])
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
    d = _data(p, [x1, x2], [u])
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
    d = _data(p, [theta_m, 0.2], [tau_m])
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
    d = _data(p, [theta_m, theta_l], [0.0])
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
    d = _data(p, [2.0, 0.4], [0.0])  # N theta_m = theta_l: no twist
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
