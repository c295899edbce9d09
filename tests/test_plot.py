"""dynmodels.plot: the comparison figures, Exercise 1.5's figure, PNG files, and the animation frames."""

import time

import matplotlib.image
import numpy as np
import pytest

import dynmodels
from dynmodels import checkspec, cli, plot, render, tour

SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _png(path):
    data = path.read_bytes()
    assert data[:8] == SIGNATURE
    return data


def _expected_shape(fig):
    w, h = np.rint(fig.get_size_inches() * plot.DPI).astype(int)
    return (h, w, 4)


# --- compare and plot -------------------------------------------------------------------------------
@pytest.mark.parametrize("name, t_final", [("pendulum", 2.0), ("governor", 2.0), ("lotka_volterra", 4.0)])
def test_plot_writes_a_png_of_the_comparison(tmp_path, name, t_final):
    plant = dynmodels.load(name)
    fig = plot.compare(plant, t_final=t_final)
    shape = _expected_shape(fig)
    n = len(plant.states)
    axes = fig.get_axes()
    assert len(axes) == n + 1
    assert axes[-1].get_yscale() == "log"
    assert [ax.get_ylabel() for ax in axes[:n]] == list(plant.states)

    # the lines drawn are the runs: simulate solid, its reference dashed (and the book dotted)
    runs = plot.compare_data(plant, t_final=t_final)
    assert [r[2] for r in runs] == (["sim", "ref", "book"] if plant.has_truth_model else ["sim", "ref"])
    for i in range(n):
        lines = axes[i].get_lines()
        assert len(lines) == len(runs)
        for line, (label, traj, _) in zip(lines, runs):
            assert line.get_label() == label
            np.testing.assert_array_equal(line.get_ydata(), traj.x[:, i])
        assert [ln.get_linestyle() for ln in lines][:2] == ["-", "--"]
    labels = [ln.get_label() for ln in axes[0].get_lines()]
    if plant.has_truth_model:
        assert labels[1].startswith("exact ODE of the MuJoCo model")
        assert labels[2].startswith("book's design model (eq. (1.38))")
        assert "MuJoCo (RK4" in labels[0]
    elif isinstance(plant, dynmodels.MujocoPlant):
        assert "MuJoCo (RK4" in labels[0] and "book's ODE" in labels[1]
    else:  # scipy against scipy: say which is which
        assert labels[0].startswith("simulate: scipy LSODA")
        assert labels[1].startswith("reference: scipy DOP853")
    err = np.concatenate([ln.get_ydata() for ln in axes[-1].get_lines()])
    assert err.min() >= plot.ERROR_FLOOR and err.max() < 1e-2  # governor's book model: ~1e-4 off
    assert plant.section in fig.get_suptitle() and plant.equations in fig.get_suptitle()

    out = plot.plot(name, tmp_path / f"{name}.png", t_final=t_final)
    assert out == tmp_path / f"{name}.png"
    _png(out)
    img = matplotlib.image.imread(out)
    assert img.shape == shape
    assert img[..., :3].std() > 0.05  # not a blank canvas
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{name}.png"]  # no temporary left


def test_default_input_excites_every_channel():
    plant = dynmodels.load("quarter_car")
    u = plot.default_input(plant, t_final=1.0)
    assert u.shape == (round(1.0 / plant.dt), 2)
    assert (np.abs(u).max(axis=0) > 0).all()
    runs = plot.compare_data(plant, t_final=0.2)
    assert (np.abs(runs[0][1].u).max(axis=0) > 0).all()
    # theta_r's check input is a feedback law: a callable is a valid u too
    assert callable(plot.default_input(dynmodels.load("theta_r")))


def test_same_call_gives_the_same_bytes(tmp_path):
    a = _png(plot.plot("pendulum", tmp_path / "a.png", t_final=1.0))
    b = _png(plot.plot("pendulum", tmp_path / "b.png", t_final=1.0))
    assert a == b
    assert b"Software" not in a and b"matplotlib" not in a.lower()
    c = _png(plot.plot("pendulum", tmp_path / "c.png", t_final=1.0, l=1.0))
    assert c != a  # and a different plant gives a different picture


# --- Exercise 1.5 -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ex15():
    return dynmodels.load("quarter_car").exercise_1_5_data()


def test_exercise_1_5_numbers(ex15):
    t, y_mj, y_book = ex15
    plant = dynmodels.load("quarter_car")
    assert t[0] == 0.0 and t[-1] == pytest.approx(5.0) and np.allclose(np.diff(t), plant.dt)
    err = float(np.abs(y_mj - y_book).max())
    assert err < 1e-6  # measured 1.4e-10 m/s

    # y is the sprung-mass velocity driven by d = 0.5 sin 6t: after the transient (the body mode decays
    # as e^{-2.6 t}) its amplitude is 0.5 |G(6j)| of the linear model's d -> x2 transfer function.
    A, B = plant.linearize(np.zeros(4))
    G = np.linalg.solve(6j * np.eye(4) - A, B[:, 1])[1]
    late = y_mj[t >= 5.0 - 2 * np.pi / 6]  # the last full period
    amplitude = (late.max() - late.min()) / 2
    assert 0.05 < amplitude < 1.0  # measured 0.853 m/s
    assert amplitude == pytest.approx(0.5 * abs(G), rel=1e-3)  # 0.5 |G(6j)| = 0.853 (|G| = 1.71)
    assert np.abs(y_mj).max() < 1.0 and y_mj[0] == 0.0


def test_exercise_1_5_figure_draws_those_numbers(tmp_path, monkeypatch, ex15):
    calls = []
    quarter_car = dynmodels.plants.plant_class("quarter_car")
    monkeypatch.setattr(quarter_car, "exercise_1_5_data", lambda self: calls.append(1) or ex15)
    out = plot.plot("exercise_1_5", tmp_path / "ex15.png")  # the figure the quarter car offers
    assert calls == [1]
    _png(out)
    fig = dynmodels.load("quarter_car").figure("exercise_1_5")
    t, y_mj, y_book = ex15
    top, bottom = fig.get_axes()
    lines = {ln.get_label(): ln for ln in top.get_lines()}
    mj = next(ln for k, ln in lines.items() if "MuJoCo" in k)
    book = next(ln for k, ln in lines.items() if "book" in k)
    np.testing.assert_array_equal(mj.get_ydata(), y_mj)
    np.testing.assert_array_equal(book.get_ydata(), y_book)
    assert bottom.get_yscale() == "log"
    assert "Exercise 1.5" in fig.get_suptitle()
    assert matplotlib.image.imread(out).shape == _expected_shape(fig)


# --- animate ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name, kw, n, shape", [
    ("two_tank", dict(x0=[1.0, 0.5], t_final=20.0, fps=2), 41, (480, 640, 3)),
    ("competing_species", dict(t_final=5.0, fps=3, size=(320, 240)), 16, (240, 320, 3)),
    ("logistic", dict(t_final=2.0, fps=5, size=(333, 211)), 11, (211, 333, 3)),  # one state: x vs f
])
def test_animate_frames(name, kw, n, shape):
    plant = dynmodels.load(name)
    start = time.perf_counter()
    frames = plot.animate(plant, **kw)
    per_frame = (time.perf_counter() - start) / len(frames)
    print(f"{name}: {len(frames)} frames of {shape}, {per_frame * 1e3:.1f} ms a frame")
    assert len(frames) == n
    assert all(f.shape == shape and f.dtype == np.uint8 for f in frames)
    # every frame is another moment (the clock at least), and the curves move between first and last
    assert all(not np.array_equal(a, b) for a, b in zip(frames, frames[1:]))
    changed = np.any(frames[0] != frames[-1], axis=2)
    w = shape[1]
    assert changed[:, : w // 2].mean() > 0.002 and changed[:, w // 2:].mean() > 0.002  # both panels
    assert per_frame < 0.5  # measured ~6-9 ms (blitting over one figure)


def test_animate_is_deterministic():
    plant = dynmodels.load("competing_species")
    a = plot.animate(plant, t_final=1.0, fps=4, size=(160, 120))
    b = plot.animate(plant, t_final=1.0, fps=4, size=(160, 120))
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


# --- the gallery's plot videos (issue 22): their span, names, references, legend, tanks -------------
SCIPY_PLANTS = [n for n in dynmodels.names() if not issubclass(dynmodels.plants.plant_class(n), dynmodels.MujocoPlant)]


def _video_run(name):
    """The run a plant's gallery video plots (``dynmodels tour``): the check's x0 and input over the video's span."""
    plant = dynmodels.load(name)
    span = tour.video_length(plant, cli.TOUR_T_FINAL)
    cs = checkspec.spec(plant)
    u = cs.input(plant.grid(span)) if plant.inputs else None
    return plant, span, plant.simulate(x0=cs.x0(), t_final=span, u=u)


def _dynamics_covered(plant, span, run):
    """What each video must show, from the plant's parameters: (measured, bound) pairs, each measured <= bound."""
    p, x, name = plant.params, run.x, plant.name
    if name == "two_tank":  # five slow time constants: a constant inflow would be within 1 % of its steady state
        slow = np.abs(np.linalg.eigvals(plant.matrices()[0])).min()
        held = plant.simulate(x0=[0.0, 0.0], t_final=span, u=[0.1])
        return [(5.0 / slow, span), (float(np.max(np.abs(held.x[-1] / plant.steady_state(0.1) - 1))), 0.01)]
    if name == "cascaded_tanks":  # several time constants 2 sqrt(h)/c, and the upper tank reaches its rim
        slow = max(2 * np.sqrt(run.x[0, 0]) / p["c1"], 2 * np.sqrt(run.x[0, 1]) / p["c2"])
        return [(6 * slow, span), (p["h1_max"] - float(x[:, 0].max()), 0.0)]
    if name == "lotka_volterra":  # two whole orbits: the state comes back to x0 twice (it is periodic)
        back = run.t[(np.linalg.norm(x - x[0], axis=1) < 1e-2) & (run.t > 1.0)]
        cycles = 1 + int(np.sum(np.diff(back) > 1.0)) if len(back) else 0
        return [(2, cycles), (2 * np.pi / np.sqrt(p["r1"] * p["r2"]), span)]
    if name == "competing_species":  # within 2 % of the way from x0 to the coexistence equilibrium
        xs = plant.coexistence()
        return [(float(np.linalg.norm(x[-1] - xs) / np.linalg.norm(x[0] - xs)), 0.02)]
    if name == "logistic":  # within 0.5 % of K
        return [(abs(float(x[-1, 0]) / p["K"] - 1), 0.005)]
    if name == "exponential":  # at least four time constants 1/r: e^4 growth, less rounding
        return [(np.exp(4.0) * 0.999, float(x[-1, 0] / x[0, 0]))]
    if name == "first_order":  # decays to below e^-5 of x0
        return [(abs(float(x[-1, 0] / x[0, 0])), np.exp(-5.0))]
    raise AssertionError(f"{name}: a scipy plant whose gallery video no test sizes; add its case here")


@pytest.mark.parametrize("name", SCIPY_PLANTS)
def test_a_plot_video_spans_its_dynamics(name):
    plant, span, run = _video_run(name)
    speed = render.video_speed(plant)
    frames = render.frame_count(span, 30, speed)
    assert 5.0 <= span / speed <= 10.0, f"{name}: plays {span / speed:.3g} s at 30 fps"
    assert frames <= plot.MAX_FRAMES
    assert len(run.t) >= max(frames, 250), f"{name}: {len(run.t)} samples for {frames:g} frames"  # a smooth curve
    for measured, bound in _dynamics_covered(plant, span, run):
        assert measured <= bound, f"{name}: {measured:.6g} > {bound:.6g}"
    # a plant without video_seconds keeps the tour's cap; the video_seconds ignore it
    assert tour.video_length(dynmodels.load("pendulum"), 1.5) == 1.5
    # the span follows a plant's own parameters: seven time constants 1/r of a faster logistic
    assert tour.video_length(dynmodels.load("logistic", r=0.5), 6.0) == pytest.approx(14.0)
    assert tour.video_length(type(plant), 1.0) == pytest.approx(span)


def _figure(name, t_final, size=(640, 480)):
    plant = dynmodels.load(name)
    cs = checkspec.spec(plant)
    u = cs.input(plant.grid(t_final)) if plant.inputs else None
    traj = plant.simulate(x0=cs.x0(), t_final=t_final, u=u)
    drawn = np.arange(len(traj.t))
    canvas, artists = plot.animation_figure(plant, traj, plot.phase_coordinates(plant, traj), drawn, *size)
    canvas.draw()
    return plant, traj, canvas.figure, artists


def _flat_lines(ax):
    """{y: line} of the horizontal lines of ``ax`` (axhline: two points at one height)."""
    return {float(ln.get_ydata()[0]): ln for ln in ax.get_lines()
            if len(ln.get_ydata()) == 2 and ln.get_ydata()[0] == ln.get_ydata()[1]}


@pytest.mark.parametrize("name, t_final", [("lotka_volterra", 18.14), ("two_tank", 1075.0), ("logistic", 9.9),
                                           ("competing_species", 34.2), ("cascaded_tanks", 1144.0)])
def test_a_plot_videos_curves_are_named_with_reference_lines_and_a_legend_off_the_data(name, t_final):
    plant, traj, fig, artists = _figure(name, t_final)
    refs = dynmodels.drawspec.spec(plant).reference_lines(traj)
    n = len(plant.states)
    state_axes, phase = fig.axes[:n], fig.axes[n]
    names = dynmodels.drawspec.spec(plant).curve_names
    for i, (ax, state) in enumerate(zip(state_axes, plant.states)):
        unit = plant.conventions[state][0]
        assert ax.get_ylabel() == f"{names[state]} {state}" + ("" if unit == "1" else f" ({unit})")
        lo, hi = ax.get_ylim()  # its own scale (nothing flattened against zero): the state spans most of it
        assert (traj.x[:, i].max() - traj.x[:, i].min()) / (hi - lo) > 0.6
        for _, values in refs:  # a dashed line at each reference value of this state, inside the axes
            if state in values:
                y, line = min(_flat_lines(ax).items(), key=lambda kv: abs(kv[0] - values[state]))
                assert y == pytest.approx(values[state], abs=1e-12) and line.get_linestyle() == "--"
                assert lo < values[state] < hi
    points = [(float(ln.get_xdata()[0]), float(ln.get_ydata()[0])) for ln in phase.get_lines()
              if ln.get_marker() == "X"]
    expected = [(v[plant.states[0]], v[plant.states[1]]) for _, v in refs if n == 2 and len(v) == 2]
    np.testing.assert_allclose(np.reshape(points, (-1, 2)), np.reshape(expected, (-1, 2)), rtol=1e-12)
    # the legend names every reference and lies outside every axes (no curve passes under it)
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == [label for label, _ in refs]
    box = legend.get_window_extent()
    for ax in fig.axes:
        assert not box.overlaps(ax.get_window_extent()), f"{name}: the legend overlaps {ax}"
    assert box.y0 >= 0 and box.x0 >= 0 and box.x1 <= fig.bbox.x1


def test_the_reference_values_are_the_plants_equilibria():
    lv = dynmodels.load("lotka_volterra")
    p = lv.params
    (_, centre), = dynmodels.drawspec.spec(lv).reference_lines(None)
    assert centre == {"x1": p["r2"] / p["e"], "x2": p["r1"] / p["d"]} == {"x1": 3.0, "x2": 2.0}
    logistic = dynmodels.load("logistic")
    assert dynmodels.drawspec.spec(logistic).reference_lines(None)[0][1] == {"x": 80.5}
    # competing species: coexistence (0.5, 0.5) where it is stable; without it, the winner's level
    cs = dynmodels.load("competing_species")
    assert dynmodels.drawspec.spec(cs).reference_lines(None)[0][1] == pytest.approx({"x1": 0.5, "x2": 0.5})
    strong = dynmodels.load("competing_species", a2=2.0)  # c1 c2 = 1 < a1 a2 = 2: no stable coexistence
    run = strong.simulate(t_final=40.0)
    (label, winner), = dynmodels.drawspec.spec(strong).reference_lines(run)
    assert np.abs(run.x[-1] - [winner["x1"], winner["x2"]]).max() < 1e-3, label
    # the tanks: the steady state of the sinusoid's middle, 0.1 m^3/s, is ((R1 + R2) q, R2 q) = (3, 2) m
    tank = dynmodels.load("two_tank")
    _, _, run = _video_run("two_tank")
    (label, steady), = dynmodels.drawspec.spec(tank).reference_lines(run)
    assert steady == pytest.approx({"h1": 3.0, "h2": 2.0}) and "0.1 m^3/s" in label
    # the video's last 200 s (one period of the pump) swing about it: their mean within 1.5 % of it
    late = run.x[run.t >= run.t[-1] - 200.0]
    assert np.abs(late.mean(axis=0) / [3.0, 2.0] - 1).max() < 0.015
    held = tank.simulate(t_final=10.0, u=[0.05])
    assert dynmodels.drawspec.spec(tank).reference_lines(held)[0][0] == "steady state, q_i = 0.05 m^3/s"


@pytest.mark.parametrize("name", ["two_tank", "cascaded_tanks"])
def test_the_tanks_fill_with_their_levels(name):
    plant = dynmodels.load(name)
    cs = checkspec.spec(plant)
    t_final = 400.0
    frames = plot.animate(plant, x0=cs.x0(), t_final=t_final, u=cs.input(plant.grid(t_final)), fps=0.02,
                          size=(320, 240))
    assert len(frames) == 9
    _, traj, fig, artists = _figure(name, t_final, (320, 240))
    assert len(fig.axes) == 4 and not fig.axes[3].axison  # the tank panel, a drawing
    tanks = dynmodels.drawspec.spec(plant).tanks(traj)
    assert [t[0] for t in tanks] == ["h1", "h2"] and len(artists.water) == 2
    plot.blit(fig.canvas, artists, traj, plot.phase_coordinates(plant, traj)[:2], np.arange(len(traj.t)),
               np.array([len(traj.t) - 1]), np.array([t_final]), (320, 240))
    for rect, (state, top, _) in zip(artists.water, tanks):
        level = traj[state][-1]
        assert rect.get_height() == pytest.approx(plot.TANK_HEIGHT * min(level / top, 1.0))
        assert 0 < rect.get_height() <= plot.TANK_HEIGHT
    assert [t.get_text().split(" = ")[0] for t in artists.levels] == ["h1", "h2"]
    assert artists.inflow.get_text().startswith(f"{plant.inputs[0]} = ")
    # the tanks' panel lies beside the curves, not over them
    assert not fig.axes[3].get_window_extent().overlaps(fig.axes[2].get_window_extent())


def test_plot_text_scales_with_the_frame():
    assert plot.font_scale(640, 480) == 1.0 and plot.font_scale(1280, 720) == 1.5
    sizes = {}
    for size in ((640, 480), (1280, 720)):
        _, _, fig, artists = _figure("lotka_volterra", 2.0, size)
        title = next(t for t in fig.texts if t.get_text().startswith("lotka_volterra"))
        sizes[size] = (title.get_fontsize(), fig.axes[0].yaxis.label.get_fontsize(), artists.clock.get_fontsize())
        # every text inside the frame
        for text in [*fig.texts, *(ax.yaxis.label for ax in fig.axes), *(ax.xaxis.label for ax in fig.axes)]:
            box = text.get_window_extent()
            assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= size[0] and box.y1 <= size[1], text.get_text()
    assert np.allclose(np.array(sizes[(1280, 720)]) / sizes[(640, 480)], 1.5)
    assert sizes[(640, 480)][1] >= 10  # points: 14.6 px at 100 dpi, 1/33 of the frame's height
    frames = plot.animate(dynmodels.load("lotka_volterra"), t_final=1.0, fps=2, size=(1280, 720))
    assert len(frames) == 3 and frames[0].shape == (720, 1280, 3)


# --- bad input --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, field", [
    (dict(fps=0), "fps"), (dict(fps=-1), "fps"), (dict(fps="fast"), "fps"), (dict(fps=float("nan")), "fps"),
    (dict(size=(0, 480)), "size"), (dict(size=(15, 480)), "size"), (dict(size=(640,)), "size"),
    (dict(size="big"), "size"),
    (dict(size=(640.5, 480)), "size"), (dict(size=(True, 480)), "size"),
    (dict(t_final=1000.0, fps=20), "frames"), (dict(t_final=-1.0), "t_final"),
    (dict(x0=[1.0]), "x0"),
])
def test_animate_bad_input(kw, field):
    with pytest.raises(dynmodels.InputError, match=field):
        plot.animate(dynmodels.load("competing_species"), **kw)


def test_bad_plot_input(tmp_path):
    with pytest.raises(dynmodels.InputError, match=r"output file '.*out\.jpg' must end in \.png"):
        plot.plot("pendulum", tmp_path / "out.jpg")
    with pytest.raises(dynmodels.InputError, match="directory"):
        plot.plot("pendulum", tmp_path / "missing" / "out.png")
    with pytest.raises(dynmodels.UnknownPlantError, match="pendulm"):
        plot.plot("pendulm", tmp_path / "out.png")
    with pytest.raises(dynmodels.ParameterError, match="l"):
        plot.plot("pendulum", tmp_path / "out.png", l=-1.0)
    with pytest.raises(dynmodels.InputError, match="t_final"):
        plot.plot("pendulum", tmp_path / "out.png", t_final=0.0)
    with pytest.raises(dynmodels.InputError, match="t_final"):
        plot.plot("exercise_1_5", tmp_path / "out.png", t_final=1.0)
    with pytest.raises(dynmodels.InputError, match="plant"):
        plot.compare("pendulum")
    with pytest.raises(dynmodels.InputError, match="output file"):
        plot.save(plot.Figure(), tmp_path / "out.svg")
    assert list(tmp_path.iterdir()) == []


def test_failed_save_leaves_no_file(tmp_path):
    fig = plot.Figure()
    fig.text(0.5, 0.5, r"$\notacommand{x}$")  # mathtext fails while the PNG is being drawn
    with pytest.raises(ValueError):
        plot.save(fig, tmp_path / "bad.png")
    assert list(tmp_path.iterdir()) == []

    def half_written(fh, **kw):  # a writer that dies after some bytes are out
        fh.write(SIGNATURE + b"partial")
        raise OSError("disk full")

    fig = plot.Figure()
    fig.savefig = half_written
    with pytest.raises(OSError, match="disk full"):
        plot.save(fig, tmp_path / "half.png")
    assert list(tmp_path.iterdir()) == []
    # and an existing file survives a failed overwrite whole
    good = plot.save(plot.Figure(figsize=(2, 2)), tmp_path / "keep.png")
    before = good.read_bytes()
    fig = plot.Figure()
    fig.savefig = half_written
    with pytest.raises(OSError):
        plot.save(fig, good)
    assert good.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["keep.png"]
