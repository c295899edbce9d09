"""What the quarter car's videos draw (issue 11; Zak, Exercise 1.5, Fig. 1.27): the tyre spring from the
axle to the road at z_r, the road it has passed going by, the input arrows where they act, the camera's
frame; and that none of it touches the physics."""

import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import checkspec, drawspec, render
from dynmodels.plants import quarter_car as qc

WHEEL_RADIUS, BODY_HALF_HEIGHT = 0.3, 0.15  # mjcf/quarter_car.xml
UNSPRUNG_HEIGHT, SPRUNG_HEIGHT = 0.3, 0.6  # the bodies' pos: the wheel's axle over z_u = 0, the body over it


def _data(plant, z_u=0.0, stroke=0.0, z_r=0.0, f_a=0.0, d=0.0, time=0.0):
    m = plant.model
    data = mujoco.MjData(m)
    data.qpos[:], data.act[:], data.ctrl[:], data.time = [z_u, stroke], [z_r], [f_a, d], time
    mujoco.mj_kinematics(m, data)
    return data


def _tyre_coil(links):
    return [lk for lk in links if isinstance(lk[0], tuple) and lk[0][1] == qc.TYRE_COIL[1]]


def _arrows(links):
    return [(np.asarray(a), np.asarray(b)) for kind, a, b in links if kind == "arrow"]


@pytest.mark.parametrize("z_r, deflection", [(0.12, -0.006), (-0.03, 0.004), (0.05, 0.0)])
def test_tyre_coil_runs_from_the_axle_to_the_road_at_z_r(z_r, deflection):
    p = dynmodels.load("quarter_car")
    dr = drawspec.spec(p)
    z_u = z_r + deflection  # x3 = z_u - z_r
    coil = _tyre_coil(dr.links(p.model, _data(p, z_u=z_u, stroke=0.03, z_r=z_r)))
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
        arrows = _arrows(dr.links(p.model, _data(p, z_u, stroke, z_r, f_a, d)))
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
    quiet = _arrows(dr.links(p.model, _data(p, z_u, stroke, z_r)))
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
    # oldest recorded point
    links = drawn[-1]
    faint = [(np.asarray(a), np.asarray(b)) for kind, a, b in links
             if isinstance(kind, tuple) and kind[1] == dr.trace_radius]
    (ahead, ahead_end), (before, before_end) = faint
    np.testing.assert_allclose(ahead, points[-1], atol=1e-12)
    np.testing.assert_allclose(ahead_end - ahead, [dr.road_ahead, 0, 0], atol=1e-12)
    np.testing.assert_allclose(before_end, points[0], atol=1e-12)
    np.testing.assert_allclose(before_end - before, [dr.road_before, 0, 0], atol=1e-12)


def _project(m, data, cam, point, size=(640, 480)):
    """Pixel (column, row) of a world point in camera ``cam`` (MuJoCo's pinhole: fovy vertical)."""
    width, height = size
    rel = data.cam_xmat[cam].reshape(3, 3).T @ (np.asarray(point) - data.cam_xpos[cam])
    f = 0.5 * height / np.tan(np.radians(m.cam_fovy[cam]) / 2)
    return width / 2 + f * rel[0] / -rel[2], height / 2 - f * rel[1] / -rel[2]


def test_the_video_camera_frames_the_car_and_the_road_over_the_check_run():
    """Over the gallery's run (the check run, 5 s) the body, the wheel and the road under it stay in the
    640x480 frame of the camera ``road``, clear of the state overlay's corner, and fill most of it."""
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
        for point in body:  # the overlay's box (with a ghost) is about 290 x 160 pixels at the top left
            c, r = _project(m, data, cam, point)
            assert c > 295 or r > 165, (data.time, point, c, r)
    assert max(rows) - min(rows) > 0.7 * 480 and max(cols) - min(cols) > 0.8 * 640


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
