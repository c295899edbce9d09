"""What the governor's videos draw for its linkage and valve (issue 11; Zak, Section 1.7.1, Figs. 1.4, 1.10):
links from the arms' middles to a sleeve on the spindle that rises as the arms swing out, a lever from the
sleeve through a fixed fulcrum to a lift valve whose opening is the throttle term kappa cos(phi) of (1.38)
times a stated 0.261 m / kappa; the load arrow kept; and that none of it touches the physics."""

import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import checkspec, drawspec, render

ARM = 1.0  # mjcf/governor.xml: the balls at (0, 0, -1) in the arms' frames, the hinges at the spindle's origin
HALF = 0.5  # the links pin at the arms' middles and are as long: a rhombus
TRAVEL = 2 * HALF * (1.16 - 0.92) / 0.92  # the sleeve's travel 2 a times the lever's ratio (r_v - r_f) / r_f


@pytest.fixture(scope="module")
def plant():
    return dynmodels.load("governor")


@pytest.fixture(scope="module")
def drawing(plant):
    return drawspec.spec(plant)


def _data(plant, phi1, phi2=None, psi=0.3, dtau=0.0, omega=6.2):
    m = plant.model
    d = mujoco.MjData(m)
    d.qpos[:] = [psi, phi1, phi1 if phi2 is None else phi2]
    d.qvel[:] = [plant.params["N"] * omega, 0.0, 0.0]
    d.ctrl[:] = [dtau]
    mujoco.mj_forward(m, d)
    return d


def _pin(plant, d, k):
    """The point HALF along arm k from its hinge, from MuJoCo's frame of the arm's body (not its geoms)."""
    body = plant.model.body(f"arm{k}").id
    return d.xpos[body] + d.xmat[body].reshape(3, 3) @ (0.0, 0.0, -HALF * ARM)


def _z(point, d, plant):
    """Height above the arms' hinge (the spindle's origin) along the spindle's axis (+z)."""
    return float((np.asarray(point) - d.xpos[plant.model.body("spindle").id]) @ (0.0, 0.0, 1.0))


def _opening(parts):
    """The gap between the seat's top face and the gate's bottom face."""
    (gate_kind, g1, g2), (seat_kind, s1, s2) = parts["gate"][0], parts["seat"][0]
    assert g1[2] == pytest.approx(g2[2], abs=1e-15) and s1[2] == pytest.approx(s2[2], abs=1e-15)  # horizontal
    return (g1[2] - gate_kind[1]) - (s1[2] + seat_kind[1])


def _throttle(plant, phi, dtau):
    """kappa cos(phi) as the plant's equations have it: (1.38)'s third row times I, plus tau and dtau."""
    p = plant.params
    x3_dot = plant.f(0.0, np.array([phi, 0.0, 6.2]), np.array([dtau]))[2]
    return p["I"] * x3_dot + p["tau"] + dtau


@pytest.mark.parametrize("phi", [0.2, 0.6, np.pi / 4, 1.1, 1.4])
def test_links_run_from_the_arms_middles_to_the_sleeves_top(plant, drawing, phi):
    d = _data(plant, phi, psi=1.1)
    parts = drawing.linkage(plant.model, d)
    assert len(parts["links"]) == 2
    top = parts["sleeve"][0][1]
    for k, (_, a, b) in zip((1, 2), parts["links"]):
        np.testing.assert_allclose(a, _pin(plant, d, k), rtol=0, atol=1e-12)  # on the arm, from MuJoCo's frames
        np.testing.assert_array_equal(b, top)  # on the sleeve
        assert np.linalg.norm(b - a) == pytest.approx(HALF * ARM, abs=1e-12)  # rigid: as long as the half-arm
    np.testing.assert_allclose(top[:2], 0.0, atol=1e-12)  # on the spindle's axis
    # the rhombus: the sleeve's top at 2 a cos(phi) below the hinge
    assert _z(top, d, plant) == pytest.approx(-2 * HALF * ARM * np.cos(phi), abs=1e-12)


def test_sleeve_rises_as_the_arms_swing_out(plant, drawing):
    low, high = 0.5, 1.1
    tops = []
    for phi in (low, high):
        d = _data(plant, phi)
        tops.append(_z(drawing.linkage(plant.model, d)["sleeve"][0][1], d, plant))
    rise = tops[1] - tops[0]
    assert rise > 0.4  # up, by a readable 42 cm
    assert rise == pytest.approx(2 * HALF * ARM * (np.cos(low) - np.cos(high)), abs=1e-12)
    # the sleeve hangs sleeve_length under its top, the lever from its bottom
    d = _data(plant, high)
    parts = drawing.linkage(plant.model, d)
    (_, top, bottom) = parts["sleeve"][0]
    assert _z(top, d, plant) - _z(bottom, d, plant) == pytest.approx(drawing.sleeve_length, abs=1e-12)
    np.testing.assert_array_equal(parts["lever"][0][1], bottom)


def test_sleeve_takes_the_mean_where_the_arms_differ(plant, drawing):
    phi1, phi2 = 0.6, 0.9
    d = _data(plant, phi1, phi2)
    parts = drawing.linkage(plant.model, d)
    top = parts["sleeve"][0][1]
    assert _z(top, d, plant) == pytest.approx(-HALF * ARM * (np.cos(phi1) + np.cos(phi2)), abs=1e-12)
    for k, (_, a, b) in zip((1, 2), parts["links"]):
        np.testing.assert_allclose(a, _pin(plant, d, k), rtol=0, atol=1e-12)
        np.testing.assert_array_equal(b, top)


@pytest.mark.parametrize("phi, dtau", [(0.0, 0.0), (0.3, 500.0), (np.pi / 4, 0.0), (0.9, -1500.0), (1.4, 2000.0),
                                       (-0.7, 0.0)])
def test_valve_opening_is_the_throttle_term(plant, drawing, phi, dtau):
    """The gap between the gate and the seat is (0.261 m / kappa) times kappa cos(phi), the throttle term of
    (1.38), as the plant's f has it and as MuJoCo's valve plugin applies it; and the spindle's angle, the
    speed and the load step do not move it."""
    p = plant.params
    assert drawing.valve_travel() == pytest.approx(TRAVEL, abs=1e-15)
    assert TRAVEL == pytest.approx(0.261, abs=5e-4)  # the docstring's number
    d = _data(plant, phi, psi=2.0, dtau=dtau)
    opening = _opening(drawing.linkage(plant.model, d))
    throttle = _throttle(plant, phi, dtau)
    assert throttle == pytest.approx(p["kappa"] * np.cos(phi), rel=1e-12)
    assert opening == pytest.approx(TRAVEL / p["kappa"] * throttle, abs=1e-12)
    # MuJoCo's valve: qfrc on the spindle (kappa cos(phi) - tau - dtau) / N
    applied = d.qfrc_actuator[0] * p["N"] + p["tau"] + dtau
    assert opening == pytest.approx(TRAVEL / p["kappa"] * applied, abs=1e-9)
    other = _opening(drawing.linkage(plant.model, _data(plant, phi, psi=-0.4, dtau=0.0, omega=3.0)))
    assert other == pytest.approx(opening, abs=1e-12)


def test_valve_at_the_equilibrium_and_its_ends(plant, drawing):
    ops = {phi: _opening(drawing.linkage(plant.model, _data(plant, phi))) for phi in (0.0, np.pi / 4, np.pi / 2)}
    assert ops[0.0] == pytest.approx(TRAVEL, abs=1e-12)  # wide open, arms hanging
    assert ops[np.pi / 4] == pytest.approx(0.184, abs=5e-4)  # phi_0 = 45 deg: the docstring's number
    assert ops[np.pi / 2] == pytest.approx(0.0, abs=1e-12)  # shut, arms horizontal
    assert ops[0.0] > ops[np.pi / 4] > ops[np.pi / 2]  # the valve closes as the arms swing out


@pytest.mark.parametrize("phi", [0.3, 0.8, 1.3])
def test_lever_is_straight_through_its_fulcrum_and_carries_the_gate(plant, drawing, phi):
    d = _data(plant, phi)
    parts = drawing.linkage(plant.model, d)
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
    d2 = _data(plant, phi + 0.1)
    parts2 = drawing.linkage(plant.model, d2)
    sleeve_up = parts2["lever"][0][1][2] - start[2]
    end_down = end[2] - parts2["lever"][0][2][2]
    assert sleeve_up > 0 and end_down == pytest.approx((1.16 - 0.92) / 0.92 * sleeve_up, abs=1e-12)


def test_fixed_parts_stay_put_and_colours_are_the_models(plant, drawing):
    m = plant.model
    a = drawing.linkage(m, _data(plant, 0.4, psi=0.0))
    b = drawing.linkage(m, _data(plant, 1.2, psi=2.5, dtau=900.0))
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
def test_lever_clears_a_ball_passing_over_it(plant, drawing, degrees):
    """With an arm turned into the lever's plane the ball (radius 0.13) passes over the lever, not through
    it, from 35 to 80 degrees (below ~25 degrees the balls hang down to the flywheel itself)."""
    m = plant.model
    phi = np.radians(degrees)
    right = _data(plant, phi).cam_xmat[m.camera(drawing.video_camera).id].reshape(3, 3)[:, 0]
    d = _data(plant, phi, psi=np.arctan2(right[1], right[0]))  # arm2 swings towards +x, turned by psi
    (kind, start, end) = drawing.linkage(m, d)["lever"][0]
    ball = d.geom_xpos[m.geom("ball2").id]
    s = np.clip((ball - start) @ (end - start) / np.linalg.norm(end - start) ** 2, 0, 1)
    assert np.linalg.norm(ball - (start + s * (end - start))) > m.geom_size[m.geom("ball2").id][0] + kind[1]


@pytest.mark.parametrize("dtau", [1200.0, -700.0])
def test_links_are_the_linkage_then_the_load_arrow(plant, drawing, dtau):
    m = plant.model
    d = _data(plant, 0.8, dtau=dtau)
    links = drawing.links(m, d)
    parts = drawing.linkage(m, d)
    flat = [lk for part in parts.values() for lk in part]
    assert len(links) == len(flat) + 1
    for (k1, a1, b1), (k2, a2, b2) in zip(links, flat):
        assert k1[:2] == k2[:2]
        np.testing.assert_array_equal(a1, a2)
        np.testing.assert_array_equal(b1, b2)
    kind, a, b = links[-1]
    assert kind == "arrow"  # the load step, as tests/test_drawn_links.py checks it
    full = checkspec.spec(plant).input_box[0]
    assert np.linalg.norm(b - a) == pytest.approx(drawing.arrow_length * abs(dtau) / full, rel=1e-12)
    # every entry reaches the scene: one geom a rod, one for the arrow
    scene = mujoco.MjvScene(m, maxgeom=1000)
    render.draw_links(scene, links, drawing.link_radius)
    assert scene.ngeom == len(links)
    gates = [g for g in scene.geoms[:scene.ngeom] if np.allclose(g.rgba, m.mat_rgba[m.material("effector").id])]
    assert len(gates) == 1


def test_drawing_leaves_the_state_alone(plant, drawing):
    m = plant.model
    d = _data(plant, 0.7, 0.75, psi=0.4, dtau=300.0)
    before = {f: getattr(d, f).copy() for f in ("qpos", "qvel", "ctrl", "qacc", "qfrc_actuator", "xpos", "geom_xpos")}
    drawing.links(m, d)
    for f, v in before.items():
        np.testing.assert_array_equal(getattr(d, f), v, err_msg=f)
