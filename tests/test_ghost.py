"""The videos' ghost (the book's ODE as a translucent second body) and overlay (issue 11)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import InputError, cli, drawspec, render, sim

SIZE = (160, 120)


def _ghost_geoms(plant, x_book, x_mujoco):
    """The scene of the MuJoCo state with the ghost of the book state added: (MuJoCo's dynamic geoms,
    the ghost's), as (position, rgba) arrays."""
    m = plant.model
    d, gd = mujoco.MjData(m), mujoco.MjData(m)
    sim.set_state(plant, d, x_mujoco, np.zeros(m.nu))
    mujoco.mj_forward(m, d)
    with mujoco.Renderer(m, *SIZE[::-1]) as r:
        r.update_scene(d)
        before = r.scene.ngeom
        render.add_ghost(drawspec.spec(plant), m, gd, x_book, r, d, render.free_coordinates(plant, x_book))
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
    with mujoco.Renderer(m, *SIZE[::-1]) as r:
        r.update_scene(d)
        before = r.scene.ngeom
        render.add_ghost(drawspec.spec(p), m, gd, x, r, d, render.free_coordinates(p, x))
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
        render.frames(dynmodels.load("cartpole"), seconds=0.2, fps=10, size=SIZE, ghost=True)


def test_a_ghost_of_a_scipy_plant_is_refused_before_any_work():
    with pytest.raises(InputError, match=r"ghost: logistic is integrated by scipy"):
        render.frames(dynmodels.load("logistic"), seconds=0.2, fps=10, size=SIZE, ghost=True)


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
