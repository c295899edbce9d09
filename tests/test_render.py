"""Headless renders: frames, video files written whole, clear errors."""

import os
import stat

import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import cli, drawspec, render


def test_frames_count_shape_and_motion():
    p = dynmodels.load("pendulum")
    images = render.frames(p, x0=[1.0, 0.0], seconds=1.0, fps=10, size=(160, 120))
    assert len(images) == 11 and images[0].shape == (120, 160, 3) and images[0].dtype == np.uint8
    assert not np.array_equal(images[0], images[5])  # the pendulum swings
    again = render.frames(p, x0=[1.0, 0.0], seconds=1.0, fps=10, size=(160, 120))
    assert all(np.array_equal(a, b) for a, b in zip(images, again))  # deterministic


def test_every_mujoco_model_has_two_named_cameras():
    for name in dynmodels.names():
        p = dynmodels.load(name)
        if isinstance(p, dynmodels.MujocoPlant):
            assert p.model.ncam >= 2 and all(p.model.camera(i).name for i in range(p.model.ncam)), name


def test_stepper_poles_show_the_phase_currents():
    p = dynmodels.load("stepper")
    dark = render.frames(p, x0=[0, 0, 0, 0], seconds=0.01, fps=100, size=(160, 120), camera="top")
    lit = render.frames(p, x0=[0, 0, 0.5, -0.5], seconds=0.01, fps=100, size=(160, 120), camera="top")
    assert not np.array_equal(dark[0], lit[0])


def test_bad_arguments():
    p = dynmodels.load("pendulum")
    with pytest.raises(dynmodels.InputError, match="camera must be one of"):
        render.frames(p, seconds=0.1, camera="nope")
    with pytest.raises(dynmodels.InputError, match="fps must be a finite number > 0"):
        render.frames(p, seconds=0.1, fps=0)
    with pytest.raises(dynmodels.InputError, match="size must be between"):
        render.frames(p, seconds=0.1, size=(4000, 10))


def test_no_gl_context_names_egl_and_osmesa(monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("no display")

    monkeypatch.setattr(mujoco, "Renderer", broken)
    with pytest.raises(render.RenderError, match=r"EGL.*OSMesa"):
        render.frames(dynmodels.load("pendulum"), seconds=0.1)


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_video_written_whole_with_usual_permissions(tmp_path, suffix):
    images = render.frames(dynmodels.load("cartpole"), seconds=0.5, fps=10, size=(160, 120))
    path = render.write(tmp_path / f"cartpole{suffix}", images, 10)
    assert path.stat().st_size > 1000
    assert stat.S_IMODE(path.stat().st_mode) & 0o044  # readable by others, not mkstemp's 0600
    assert sorted(os.listdir(tmp_path)) == [f"cartpole{suffix}"]


def test_failed_write_leaves_nothing(tmp_path, monkeypatch):
    import mediapy

    def half(path, images, **kwargs):
        open(path, "wb").write(b"half a video")
        raise OSError("disk full")

    monkeypatch.setattr(mediapy, "write_video", half)
    with pytest.raises(OSError, match="disk full"):
        render.write(tmp_path / "bad.mp4", [np.zeros((10, 10, 3), np.uint8)], 10)
    assert os.listdir(tmp_path) == []
    with pytest.raises(dynmodels.InputError, match=r"must end in .mp4 or .gif"):
        render.write(tmp_path / "bad.avi", [np.zeros((10, 10, 3), np.uint8)], 10)


def test_cli_render(tmp_path, capsys):
    out = tmp_path / "gov.mp4"
    assert cli.main(["render", "governor", "--t-final", "1", "--fps", "10", "--size", "160x120",
                     "--camera", "close", "-o", str(out)]) == 0
    assert out.stat().st_size > 1000
    assert cli.main(["render", "governor", "--size", "big", "-o", str(tmp_path / "x.mp4")]) == 2
    assert "--size must be WIDTHxHEIGHT" in capsys.readouterr().err


def test_cli_falls_back_to_osmesa_or_names_both(tmp_path, capsys, monkeypatch):
    """EGL failing (simulated): the CLI tries OSMesa in a fresh process, or says that both failed."""
    def no_egl(*args, **kwargs):
        raise render.RenderError("could not open an offscreen OpenGL context (MUJOCO_GL='egl'): simulated")

    monkeypatch.setattr(render, "frames", no_egl)
    monkeypatch.setenv("MUJOCO_GL", "egl")
    monkeypatch.delenv("DYNMODELS_GL_FALLBACK", raising=False)
    out = tmp_path / "p.mp4"
    status = cli.main(["render", "pendulum", "--t-final", "0.2", "--fps", "5", "--size", "64x48", "-o", str(out)])
    if render.probe("osmesa") is None:
        assert status == 0 and out.is_file()  # OSMesa rendered it
    else:
        err = capsys.readouterr().err
        assert status == 2 and "MUJOCO_GL='egl'" in err and "OSMesa, the fallback, failed too" in err
        assert not out.exists()


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "1e400"])
def test_cli_seconds_must_be_positive_and_finite(tmp_path, capsys, value):
    """--t-final 0 used to render the 10 s default silently; now it is refused, and the message names
    the flag (never the Python argument t_final)."""
    assert cli.main(["render", "pendulum", "--t-final", value, "-o", str(tmp_path / "p.mp4")]) == 2
    err = capsys.readouterr().err
    assert err == f"dynmodels render: error: --t-final must be a finite number > 0, got '{value}'\n"
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("value", ["0", "nan", "1e400"])
def test_cli_fps_must_be_positive_and_finite(tmp_path, capsys, value):
    assert cli.main(["render", "pendulum", "--fps", value, "-o", str(tmp_path / "p.mp4")]) == 2
    assert f"--fps must be a finite number > 0, got '{value}'" in capsys.readouterr().err


def test_a_huge_render_fails_at_once_with_its_frames_and_memory(tmp_path, capsys):
    import time

    t0 = time.perf_counter()
    assert cli.main(["render", "pendulum", "--t-final", "1e6", "-o", str(tmp_path / "a.mp4")]) == 2
    err = capsys.readouterr().err
    assert time.perf_counter() - t0 < 10  # no run, no frames: at once
    assert "3e+07 frames" in err and "GB of memory" in err and "DYNMODELS_MAX_RUN_BYTES" in err
    assert "shorten --t-final" in err and "t_final" not in err and err.count("\n") == 1
    with pytest.raises(dynmodels.InputError, match=r"3e\+07 frames .* shorten seconds"):
        render.frames(dynmodels.load("pendulum"), seconds=1e6)
    with pytest.raises(dynmodels.InputError, match=r"frames .* shorten seconds"):
        render.frames(dynmodels.load("two_tank"), seconds=1e6)  # an animated plot, checked the same way
    assert os.listdir(tmp_path) == []


def test_the_frame_cap_is_configurable(monkeypatch):
    from dynmodels import limits

    p = dynmodels.load("pendulum")
    monkeypatch.setenv(limits.ENV, "1e6")  # 31 frames of 160x120 are 1.8 MB
    with pytest.raises(dynmodels.InputError, match=r"31 frames and about 0.00179 GB .* cap of 0.001 GB"):
        render.frames(p, seconds=1.0, fps=30, size=(160, 120))
    assert len(render.frames(p, seconds=1.0, fps=10, size=(160, 120))) == 11  # 0.63 MB fits
    monkeypatch.delenv(limits.ENV)
    limits.set_max_run_bytes(1e6)
    try:
        with pytest.raises(dynmodels.InputError, match="frames"):
            render.frames(p, seconds=1.0, fps=30, size=(160, 120))
    finally:
        limits.set_max_run_bytes(None)


def test_short_seconds_never_mention_t_final(tmp_path):
    """A video shorter than one step of the model still runs one step (no 't_final must be > 0')."""
    images = render.frames(dynmodels.load("pendulum"), seconds=0.001, fps=10, size=(32, 32))
    assert len(images) == 1


def _stream(path):
    import subprocess

    import imageio_ffmpeg

    done = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)],
                          capture_output=True, text=True)
    return next(line for line in done.stderr.splitlines() if "Video:" in line)


def test_odd_sizes_mp4_refused_gif_written(tmp_path, capsys):
    assert cli.main(["render", "pendulum", "--t-final", "0.2", "--fps", "5", "--size", "161x121",
                     "-o", str(tmp_path / "odd.mp4")]) == 2
    err = capsys.readouterr().err
    assert "--size 161x121: an MP4 (H.264 in yuv420p" in err and "even" in err and "162x122" in err
    with pytest.raises(dynmodels.InputError, match="even width and height"):
        render.write(tmp_path / "odd.mp4", [np.zeros((121, 161, 3), np.uint8)] * 2, 5)
    assert os.listdir(tmp_path) == []
    assert cli.main(["render", "pendulum", "--t-final", "0.2", "--fps", "5", "--size", "161x121",
                     "-o", str(tmp_path / "odd.gif")]) == 0
    assert "161x121" in _stream(tmp_path / "odd.gif")


def test_every_mp4_is_h264_yuv420p(tmp_path):
    """What common players (browsers, QuickTime, Windows) open: H.264 in yuv420p."""
    for name in ("cartpole", "two_tank"):  # MuJoCo's renderer and the animated plot
        images = render.frames(dynmodels.load(name), seconds=0.4, fps=5, size=(64, 48))
        stream = _stream(render.write(tmp_path / f"{name}.mp4", images, 5))
        assert "h264" in stream and "yuv420p" in stream and "64x48" in stream, stream


# --- slow motion (issue 11): ``speed`` simulated seconds per second of video -------------------------------

def test_a_slowed_video_has_seconds_over_speed_times_fps_frames_at_the_instants_j_speed_over_fps():
    """Pendulum at speed 0.5 and 10 fps: round(1 / 0.5 * 10) + 1 = 21 frames, frame j the run at
    j * 0.5 / 10 = j / 20 s, so the overlay-free frames are exactly those of the real-time video at 20 fps
    (the same steps of the same run: slow motion changes only which instants become frames)."""
    p = dynmodels.load("pendulum")
    kw = dict(x0=[1.0, 0.0], seconds=1.0, size=(96, 72), overlay=False)
    slowed = render.frames(p, fps=10, speed=0.5, **kw)
    real_time = render.frames(p, fps=20, speed=1.0, **kw)
    assert len(slowed) == round(1.0 / 0.5 * 10) + 1 == 21 == render.frame_count(1.0, 10, 0.5)
    assert all(np.array_equal(a, b) for a, b in zip(slowed, real_time, strict=True))
    assert not np.array_equal(slowed[0], slowed[10])  # it swings: the comparison sees the instant
    assert len(render.frames(p, fps=10, **kw)) == 11  # the pendulum's own speed: real time


def test_frame_steps_sample_simulates_grid_at_j_speed_over_fps():
    """The stepper's 0.5 s at 30 fps in slow motion x1/10: 151 frames, frame j at the grid point of simulate
    nearest j * 0.1 / 30 s, the last at the run's end; at speed 1 the same steps as always (j / fps / dt)."""
    p = dynmodels.load("stepper")
    speed = drawspec.spec(p).video_speed
    assert speed == 0.1 == render.video_speed(p)
    t = p.grid(0.5)
    n = int(render.frame_count(0.5, 30, speed))
    steps = render.frame_steps(n, len(t) - 1, p.dt, 30, speed)
    assert n == 151 and steps[0] == 0 and steps[-1] == len(t) - 1
    np.testing.assert_allclose(t[steps], np.arange(n) * 0.1 / 30, rtol=0, atol=p.dt / 2 + 1e-12)
    run = p.simulate(x0=[0.1, 20.0, 0.3, -0.2], t_final=0.5)
    assert abs(run.t[steps[75]] - 0.25) < 1e-12  # frame 75 of the video, 2.5 s in, shows t = 0.25 s
    real = render.frame_steps(31, 100, 0.01, 30.0)
    assert real.tolist() == [min(100, int(round(j / 30.0 / 0.01))) for j in range(31)]


def test_the_overlay_says_the_slow_motion():
    assert render.speed_label(0.1) == "slow motion x1/10" and render.speed_label(0.25) == "slow motion x1/4"
    assert render.speed_label(0.3) == "slow motion x0.3" and render.speed_label(2) == "fast motion x2"
    assert render.speed_label(1.0) == ""
    p = dynmodels.load("pendulum")
    size = (320, 240)
    slowed = render.frames(p, x0=[1.0, 0.0], seconds=0.1, fps=10, speed=0.5, size=size)
    real_time = render.frames(p, x0=[1.0, 0.0], seconds=0.1, fps=20, size=size)
    x0, y0, x1, y1 = render.overlay_rects(size, drawspec.spec(p), 0.0, p.x0, [0.0], speed=0.5, decimals=3)[0]
    assert x1 < size[0] * 0.9 and y1 < size[1] / 2
    box = (slice(y0, y1), slice(x0, x1))
    rest = np.ones(slowed[0].shape[:2], bool)
    rest[box] = False
    for a, b in zip(slowed, real_time, strict=True):
        assert np.any(a[box] != b[box])  # "slow motion x1/2" after the clock in the text box ...
        assert np.array_equal(a[rest], b[rest])  # ... and nothing else differs


def test_an_animated_plot_takes_the_speed_and_says_it():
    """two_tank (scipy: its video is dynmodels.plot.animate) at speed 0.5: drawn at 2 * fps frames per
    simulated second, the same frames as a real-time plot at 2 * fps but for the label in the top-right
    corner."""
    p = dynmodels.load("two_tank")
    kw = dict(seconds=2.0, size=(320, 240))
    slowed = render.frames(p, fps=2, speed=0.5, **kw)
    real_time = render.frames(p, fps=4, speed=1.0, **kw)
    assert len(slowed) == round(2.0 / 0.5 * 2) + 1 == len(real_time) == 9
    corner = (slice(0, 240 // 8), slice(320 // 2, None))
    rest = np.ones((240, 320), bool)
    rest[corner] = False
    assert np.any(slowed[4][corner] != real_time[4][corner])
    assert all(np.array_equal(a[rest], b[rest]) for a, b in zip(slowed, real_time))
    assert np.array_equal(render.frames(p, fps=2, speed=0.5, overlay=False, **kw)[4], real_time[4])


@pytest.mark.parametrize("speed", [0, -1, float("nan"), float("inf"), "fast", True])
def test_a_bad_speed_is_refused_before_any_work(speed):
    with pytest.raises(dynmodels.InputError, match=r"^speed \(simulated seconds per second of video\) must be "
                                                   r"a finite number > 0"):
        render.frames(dynmodels.load("pendulum"), seconds=0.1, speed=speed)


def test_the_frame_budget_counts_the_slowed_frames(monkeypatch):
    from dynmodels import limits

    p = dynmodels.load("pendulum")
    monkeypatch.setenv(limits.ENV, "1e6")  # 11 frames of 160x120 (0.63 MB) fit; slowed x1/2, 21 do not
    assert len(render.frames(p, seconds=1.0, fps=10, size=(160, 120))) == 11
    with pytest.raises(dynmodels.InputError, match=r"21 frames .* shorten seconds, or lower fps or size, or raise "
                                                   r"speed"):
        render.frames(p, seconds=1.0, fps=10, size=(160, 120), speed=0.5)


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_cli_speed_must_be_positive_and_finite(tmp_path, capsys, value):
    assert cli.main(["render", "pendulum", "--speed", value, "-o", str(tmp_path / "p.mp4")]) == 2
    err = capsys.readouterr().err
    assert err == f"dynmodels render: error: --speed must be a finite number > 0, got '{value}'\n"
    assert os.listdir(tmp_path) == []


def test_cli_render_in_slow_motion(tmp_path, capsys):
    import mediapy

    out = tmp_path / "slow.mp4"
    assert cli.main(["render", "pendulum", "--t-final", "0.5", "--fps", "10", "--size", "64x48", "--speed",
                     "0.25", "-o", str(out)]) == 0
    assert "21 frames at 10 fps (slow motion x1/4)" in capsys.readouterr().out  # round(0.5 / 0.25 * 10) + 1
    assert len(mediapy.read_video(out)) == 21
    assert cli.main(["render", "stepper", "--t-final", "0.05", "--fps", "10", "--size", "64x48",
                     "-o", str(tmp_path / "st.mp4")]) == 0
    assert "6 frames at 10 fps (slow motion x1/10)" in capsys.readouterr().out  # the stepper's own speed


def test_the_tour_plays_each_video_at_its_plants_speed(tmp_path, monkeypatch):
    """A plant's ``video_speed`` (its draw spec's) sets its gallery video's length: the pendulum at 0.5
    (patched here) gets round(1 / 0.5 * 5) + 1 = 11 frames for its 1 s run at 5 fps, not 6."""
    import mediapy

    from dynmodels import tour
    from dynmodels.plants import plant_class

    monkeypatch.setattr(drawspec.spec_class(plant_class("pendulum")), "video_speed", 0.5)
    assert tour.run(tmp_path, plants=["pendulum"], fps=5.0, size=(64, 48), seconds=1.0) == 0
    assert len(mediapy.read_video(tmp_path / "pendulum.mp4")) == 11


def test_video_writes_a_closed_loop_run_that_decodes_with_its_frame_count(tmp_path):
    """render.video: a feedback law's run (the same held input as simulate), 1 s at 12 fps, is
    round(1 * 12) + 1 = 13 frames in the file, the frames of render.frames for the same run."""
    import mediapy

    p = dynmodels.load("cartpole", "frictionless")
    gain = np.array([47.8, 12.7, 3.2, 5.8])  # u = -K x, an LQR gain of the upright
    law = lambda t, x: [gain @ x]  # noqa: E731
    out = render.video(p, tmp_path / "loop.mp4", x0=[0.2, 0, 0, 0], u=law, t_final=1.0, fps=12, size=(96, 64))
    assert out == tmp_path / "loop.mp4" and sorted(os.listdir(tmp_path)) == ["loop.mp4"]  # no temporary left
    back = mediapy.read_video(out)
    assert back.shape == (13, 64, 96, 3)
    images = render.frames(p, x0=[0.2, 0, 0, 0], seconds=1.0, u=law, fps=12, size=(96, 64))
    # H.264 is lossy: the decoded frames are close to the rendered ones, not equal
    assert np.abs(back.astype(float) - np.asarray(images, float)).mean() < 6
    run = p.simulate(x0=[0.2, 0, 0, 0], t_final=1.0, u=law)
    assert abs(run["theta"][-1]) < 0.5 * 0.2  # the loop the video shows balances the stick


def test_video_gif_and_the_plot_of_a_scipy_plant(tmp_path):
    import mediapy

    out = render.video(dynmodels.load("first_order"), tmp_path / "x.gif", t_final=1.0, fps=5, size=(80, 60))
    assert len(mediapy.read_video(out)) == 6


def test_video_checks_the_path_before_rendering(tmp_path, monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("rendered before the path was checked")

    monkeypatch.setattr(render, "frames", never)
    p = dynmodels.load("pendulum")
    with pytest.raises(dynmodels.OutputError, match=r"path .*missing.*does not exist"):
        render.video(p, tmp_path / "missing" / "p.mp4", t_final=0.5)
    with pytest.raises(dynmodels.OutputError, match=r"must end in"):
        render.video(p, tmp_path / "p.avi", t_final=0.5)
    with pytest.raises(dynmodels.InputError, match="even width and height"):
        render.video(p, tmp_path / "p.mp4", t_final=0.5, size=(65, 48))
    with pytest.raises(dynmodels.InputError, match=r"t_final \(the video's length\) must be a finite number > 0"):
        render.video(p, tmp_path / "p.mp4", t_final=-1.0)
    with pytest.raises(dynmodels.InputError, match="frames.*shorten t_final"):
        render.video(p, tmp_path / "p.mp4", t_final=1e9)
    assert os.listdir(tmp_path) == []


def test_drawing_is_described_apart_from_the_physics(name):
    """What a video draws is the plant module's DrawSpec (dynmodels.drawspec), not the plant class's: the
    class and its bases in the plant modules hold no drawing setting or hook, a draw spec names its plant
    class and sits beside it, and no plant module imports render or plot (both are above the plants)."""
    import inspect
    import re

    from dynmodels.plants import plant_class

    cls = plant_class(name)
    drawing = drawspec.spec_class(cls)
    assert drawing is drawspec.DrawSpec or (drawing.plant_class is cls and drawing.__module__ == cls.__module__)
    hooks = {k for k in vars(drawspec.DrawSpec) if not k.startswith("_")} - {"plant_class"}
    mine = [c for c in cls.__mro__ if c.__module__.startswith(("dynmodels.plants.", "dynmodels.population"))]
    on_plant = {k for c in mine for k in vars(c)} & hooks
    assert not on_plant, f"{name}: drawing on the plant class: {sorted(on_plant)}"
    source = inspect.getsource(inspect.getmodule(cls))
    assert not re.search(r"^\s*(from \.\.(render|plot)\b|from \.\. import [^\n]*\b(render|plot)\b|"
                         r"(from|import) dynmodels\.(render|plot)\b)", source, re.M)
    assert isinstance(drawspec.spec(dynmodels.load(name)), drawing)


def test_a_subclass_draws_as_its_plant():
    """A plant class made elsewhere from a registered one finds that one's draw spec through its MRO."""
    from dynmodels.plants import plant_class

    class LongPendulum(plant_class("pendulum")):
        pass

    assert drawspec.spec_class(LongPendulum) is drawspec.spec_class(plant_class("pendulum"))
    drawing = drawspec.spec(LongPendulum(l=3.0))
    assert type(drawing).__name__ == "PendulumDrawSpec" and drawing.plant.params["l"] == 3.0
    assert render.video_speed(LongPendulum) == 1.0


def _outline_on_edges(plant, x0, seconds, u, size=(640, 480)) -> float:
    """The share of the ghost's outline pixels (exactly ``GHOST_RGB``, overlay off, at the run's end)
    within 2 pixels of an edge of MuJoCo's moving body (the silhouette and the borders between its geoms,
    from MuJoCo's segmentation image of the same scene)."""
    *_, shot = render.shots(plant, x0=x0, seconds=seconds, u=u)
    m = shot.model
    with mujoco.Renderer(m, size[1], size[0]) as r:
        r.enable_segmentation_rendering()
        mujoco.mjv_updateScene(m, shot.data, mujoco.MjvOption(), None, render.video_camera(m, plant),
                               mujoco.mjtCatBit.mjCAT_DYNAMIC, r.scene)
        ids = r.render()[..., 0]
    edges = np.zeros(ids.shape, bool)
    edges[:, 1:] |= ids[:, 1:] != ids[:, :-1]
    edges[1:] |= ids[1:] != ids[:-1]
    for _ in range(2):
        edges[1:] |= edges[:-1].copy()
        edges[:-1] |= edges[1:].copy()
        edges[:, 1:] |= edges[:, :-1].copy()
        edges[:, :-1] |= edges[:, 1:].copy()
    image = render.frames(plant, x0=x0, seconds=seconds, u=u, size=size, overlay=False, fps=10, ghost=True)[-1]
    outline = np.all(image == render.GHOST_RGB, axis=2)
    assert outline.sum() > 100  # the outline is drawn
    return float((outline & edges).sum() / outline.sum())


@pytest.mark.parametrize("name, preset, parts", [("pendulum", None, False), ("theta_r", None, False),
                                                 ("cartpole", "frictionless", False),
                                                 ("vehicle", "saturating", True)])
def test_the_ghost_outline_runs_round_the_body_or_stands_apart(name, preset, parts, monkeypatch):
    """The ghost is drawn as a green outline (render.outline_ghost): where the book's model is the physics
    (1e-7 apart or closer) it runs along MuJoCo's body's edges; where the design model parts (the vehicle
    with saturating tyres, 13 cm apart at the end of its check run) much of it runs elsewhere."""
    p = dynmodels.load(name, preset)
    monkeypatch.setattr(type(drawspec.spec(p)), "ghost_label", None)  # its label is text, not outline
    cs = dynmodels.check.spec(p)
    seconds = min(p.t_final, 6.0)
    share = _outline_on_edges(p, cs.x0(), seconds, cs.input(p.grid(seconds)) if p.inputs else None)
    if parts:
        assert share < 0.7
    else:
        assert share > 0.97


def test_the_overlay_shows_the_books_difference_with_its_unit():
    p = dynmodels.load("pendulum")
    assert render.difference_line(p, [0.5, 0.0], [0.501, 0.0]) == "book - MuJoCo: +1.0e-03 rad in theta"
    # relative to the state's size: 1e-3 of a 100 rad/s rate is less than 1e-4 rad of an angle
    assert render.difference_line(p, [0.5, 100.0], [0.5001, 100.001]).endswith("rad in theta")


def test_the_overlay_scales_with_the_frame_and_draws_the_legend(monkeypatch):
    """The text box is the same share of a 1280x720 frame as of a 640x480 one (its text 1/28 of the
    height); a draw spec's legend is a box of colour swatches in the bottom-left corner."""
    p = dynmodels.load("pendulum")
    drawing = drawspec.spec(p)

    def box_rows(h, w):
        frame = np.zeros((h, w, 3), np.uint8)
        rows = np.flatnonzero(np.any(render.draw_overlay(frame, drawing, 0.0, p.x0, [0.0]) != frame, axis=(1, 2)))
        return rows.max() + 1

    assert box_rows(720, 1280) / 720 == pytest.approx(box_rows(480, 640) / 480, rel=0.1)
    monkeypatch.setattr(type(drawing), "legend", lambda self: [("phase a +", (1.0, 0.0, 0.0))])
    frame = np.zeros((480, 640, 3), np.uint8)
    out = render.draw_overlay(frame, drawing, 0.0, p.x0, [0.0])
    bottom_left = out[400:, :200]
    assert (np.all(bottom_left == (255, 0, 0), axis=2)).sum() > 50  # the red swatch, in its own box


def test_a_1280x720_video_renders_whole():
    """The largest size (the offscreen buffer's 1280x720), the ghost's outline 3 pixels wide there."""
    p = dynmodels.load("pendulum")
    images = render.frames(p, seconds=0.1, fps=10, size=(1280, 720), ghost=True, overlay=False)
    assert len(images) == 2 and images[0].shape == (720, 1280, 3)
    outline = np.all(images[-1] == render.GHOST_RGB, axis=2)
    widths = outline.sum(axis=1)[outline.any(axis=1)]
    assert np.median(widths) >= 3


@pytest.mark.parametrize("name, kwargs, match", [
    ("pendulum", {"fps": -1}, r"^fps must be a finite number > 0, got -1"),
    ("pendulum", {"seconds": -2}, r"^seconds \(the video's length\) must be a finite number > 0"),
    ("pendulum", {"camera": "nowhere"}, r"^camera must be one of \['front'"),
    ("logistic", {}, r"^plant: 'logistic' is not run by MuJoCo"),
])
def test_shots_refuse_bad_arguments_before_any_step(name, kwargs, match):
    with pytest.raises(dynmodels.InputError, match=match):
        next(render.shots(dynmodels.load(name), **kwargs))
