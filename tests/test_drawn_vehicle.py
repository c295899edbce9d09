"""The vehicle's video (issue 11): wheels that steer, the lane, the driven path, the input arrows and a
camera that keeps them in frame, all drawing only: the physics is the MJCF body's and the tyre plugin's."""

import copy

import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import checkspec, drawspec, render
from dynmodels.plants import vehicle
from dynmodels.suite.vehicle import LANE

SIZE = (640, 480)


@pytest.fixture(scope="module")
def plant():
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


def test_the_drawing_has_no_mass_and_no_contacts(plant):
    m = plant.model
    car = _id(m, "body", "car")
    assert m.body_mass[car] == plant.params["m"] == 1280.0
    np.testing.assert_array_equal(m.body_inertia[car], [plant.params["I_z"]] * 3)
    assert (m.nq, m.nv, m.na, m.nu, m.nsensor, m.nplugin) == (3, 3, 0, 2, 0, 1)
    assert not m.geom_contype.any() and not m.geom_conaffinity.any()


def test_the_drawing_is_not_the_physics(plant):
    """Without a single geom, light or camera the model runs the check's manoeuvre bit for bit the same."""
    spec = plant.spec.copy()
    for element in [*spec.geoms, *spec.lights, *spec.cameras]:
        spec.delete(element)
    bare = dynmodels.load("vehicle")
    bare.model = spec.compile()
    assert bare.model.ngeom == 0
    cs = checkspec.spec(plant)
    u = cs.input(plant.grid(1.0))
    a, b = plant.simulate(x0=cs.x0(), t_final=1.0, u=u), bare.simulate(x0=cs.x0(), t_final=1.0, u=u)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a["X"], b["X"])


@pytest.mark.parametrize("ctrl", [(0.05, 0.0), (-0.03, 0.02), (0.0, 0.0)])
def test_the_wheels_steer_by_the_held_input(plant, ctrl):
    """After decorate the front wheels head delta_f, the rear delta_r from the body (SAE: + to the right,
    clockwise from above: -delta in MuJoCo's counter-clockwise yaw), wherever the car heads."""
    m, d = _state(plant, [0.3, 0.4, -0.2, -2.0], ctrl, X=17.0)
    body = _yaw(d.xmat[_id(m, "body", "car")])
    assert body == pytest.approx(-0.4)
    for axle, delta in zip(("front", "rear"), ctrl):
        for side in ("left", "right"):
            g = _id(m, "geom", f"{axle}_{side}")
            steer = _yaw(d.geom_xmat[g]) - body
            assert steer == pytest.approx(-delta, abs=1e-12), f"{axle}_{side}"
            assert np.asarray(d.geom_xmat[g]).reshape(3, 3)[2, 2] == pytest.approx(0.0, abs=1e-12)  # axle level


def test_the_wheels_stand_on_the_road_at_the_axles(plant):
    m, d = _state(plant, [0, 0, 0, 0], (0.0, 0.0))
    for axle, x in (("front", plant.params["l1"]), ("rear", -plant.params["l2"])):
        for side, y in (("left", vehicle.TRACK / 2), ("right", -vehicle.TRACK / 2)):
            g = _id(m, "geom", f"{axle}_{side}")
            np.testing.assert_allclose(d.geom_xpos[g][:2], [x, y], atol=1e-12)
            assert d.geom_xpos[g][2] - m.geom_size[g][0] == pytest.approx(0.0, abs=1e-12)  # radius down: the road
    short = dynmodels.load("vehicle", "exercise_1_7")  # l1 = l2 = 1 m: the wheels move with the axles
    assert short.model.geom_pos[_id(short.model, "geom", "rear_left")][0] == -1.0


def test_the_tyres_glow_with_their_lateral_force(plant):
    m, d = _state(plant, [0, 0, 0, 0], (0.0, 0.0))
    rubber = m.mat_rgba[_id(m, "material", "rubber")]
    wheel = _id(m, "geom", "front_left")
    np.testing.assert_array_equal(m.geom_rgba[wheel], rubber)  # no slip: plain rubber
    m, d = _state(plant, [0, 0, 0, 0], (0.05, 0.0))  # front slip 0.05 rad, half of LINEAR_RANGE
    glow = np.sqrt(0.5)
    np.testing.assert_allclose(m.geom_rgba[wheel], rubber + glow * (vehicle.SLIP_RGBA - rubber), rtol=1e-6)
    np.testing.assert_array_equal(m.geom_rgba[_id(m, "geom", "rear_left")], rubber)
    sat = dynmodels.load("vehicle", "saturating")
    m, d = _state(sat, [0, 0, 0, 0], (0.3, 0.0))  # F(0.3 rad) = F_peak: full glow
    np.testing.assert_allclose(m.geom_rgba[_id(m, "geom", "front_right")], vehicle.SLIP_RGBA, atol=2e-3)


def test_the_trace_is_the_centre_of_gravity_on_the_road(plant):
    m, d = _state(plant, [0.3, 0.2, 0.1, -4.5], (0.01, 0.0), X=42.0)
    drawing = drawspec.spec(plant)
    point = drawing.trace(m, d)
    np.testing.assert_array_equal(point[:2], d.xpos[_id(m, "body", "car")][:2])
    assert point[:2].tolist() == [42.0, -4.5]
    assert 0.01 < point[2] - drawing.trace_radius < 0.05  # on the road, just above the lane paint (1 cm)


def test_the_input_arrows_act_at_the_axles(plant):
    m, d = _state(plant, [0, 0.3, 0, 0], (0.05, -0.02))
    right = -np.asarray(d.xmat[_id(m, "body", "car")]).reshape(3, 3)[:, 1]
    drawing = drawspec.spec(plant)
    arrows = drawing.links(m, d)
    assert [k for k, *_ in arrows] == ["arrow", "arrow"]
    for (_, p1, p2), site, sign in zip(arrows, ("front_axle", "rear_axle"), (1.0, -1.0)):
        np.testing.assert_allclose(p1[:2], d.site_xpos[_id(m, "site", site)][:2], atol=1e-12)
        np.testing.assert_allclose(p2 - p1, sign * vehicle.ARROW_LENGTH * right, atol=1e-12)  # full steer
    m, d = _state(plant, [0, 0, 0, 0], (0.001, 0.0))  # 2 % of full steer: no blob of an arrow
    assert drawing.links(m, d) == []


def test_the_lanes_are_where_the_lane_change_goes(plant):
    """Dashed lines every LANE (3.5 m) with the car's start lane centred on Y = 0, the suite's target lanes
    (Y = +-LANE) and the check run's whole drift (t_final) inside the solid edges, and paint along its X."""
    m = plant.model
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
    cs = checkspec.spec(plant)
    run = plant.simulate(x0=cs.x0(), u=cs.input(plant.grid()))
    half = vehicle.TRACK / 2 + 0.1
    assert right < run["Y"].min() - half and run["Y"].max() + half < left
    ends = m.geom_pos[dashes][:, 0] + m.geom_size[dashes][:, 0]
    assert m.geom_pos[dashes][:, 0].min() < run["X"][0] and run["X"][-1] < ends.max()
    road = _id(m, "geom", "road")
    assert m.geom_pos[road][0] + m.geom_size[road][0] >= ends.max()
    book = plant.simulate(u=plant.double_lane_change(plant.grid(), delta=0.05))  # from straight, one lane over
    assert -1.5 * LANE < book["Y"].min() < -LANE / 2 and np.abs(book["Y"][-1]) < 0.1


def test_nothing_to_alias_far_off(plant):
    """The road, the verge and the lane paint are flat colours (no texture to alias into moire), and the
    chase camera looks down at the road: its top edge's ray meets the road within 60 m, short of the horizon."""
    m = plant.model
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


def test_the_chase_camera_keeps_the_car_in_frame(plant):
    """The video's camera follows the car: along the check run the whole car, its wheels included, stays
    inside a 640x480 frame, a fifth of its width and a third of its height at least."""
    assert drawspec.spec(plant).video_camera == "chase"
    m = plant.model
    cam, car = _id(m, "camera", "chase"), _id(m, "body", "car")
    cs = checkspec.spec(plant)
    t = plant.grid(6.0)
    run = plant.simulate(x0=cs.x0(), t_final=6.0, u=cs.input(t))
    f = 0.5 * SIZE[1] / np.tan(np.radians(m.cam_fovy[cam] / 2))
    d = mujoco.MjData(m)
    for k in range(0, len(t), 250):
        qpos, qvel, _ = plant.to_mujoco(run.x[k])
        d.qpos[:], d.qvel[:] = qpos, qvel
        d.qpos[0] = run["X"][k]
        mujoco.mj_forward(m, d)
        points = np.concatenate([_corners(m, d, g) for g in range(m.ngeom) if m.geom_bodyid[g] == car])
        R = np.asarray(d.cam_xmat[cam]).reshape(3, 3)
        local = (points - d.cam_xpos[cam]) @ R
        u = SIZE[0] / 2 + f * local[:, 0] / -local[:, 2]
        v = SIZE[1] / 2 - f * local[:, 1] / -local[:, 2]
        assert (local[:, 2] < 0).all()
        assert u.min() > 0 and u.max() < SIZE[0] and v.min() > 0 and v.max() < SIZE[1], t[k]
        assert u.max() - u.min() > SIZE[0] / 5 and v.max() - v.min() > SIZE[1] / 3, t[k]  # large


def test_frames_run_bit_for_bit_as_simulate(plant, monkeypatch):
    """render.frames, which decorates (steers the wheels, mj_kinematics) before every frame, steps the same
    run as simulate, bit for bit; its frames show the wheels, the path and the arrows."""
    cs = checkspec.spec(plant)
    seconds = 0.6
    u = cs.input(plant.grid(seconds))
    states = []
    step = render.step

    def recording(*args):
        out = step(*args)
        states.append(out[1])
        return out

    monkeypatch.setattr(render, "step", recording)
    images = render.frames(plant, x0=cs.x0(), seconds=seconds, u=u, fps=50, size=(64, 48), overlay=False)
    run = plant.simulate(x0=cs.x0(), t_final=seconds, u=u)
    assert len(images) == 31 and len(states) == len(run.t) - 1
    np.testing.assert_array_equal(np.array(states), run.x[1:])
