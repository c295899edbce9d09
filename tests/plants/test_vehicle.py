"""The vehicle: MuJoCo truth model (exact slip angles, steered-wheel forces) against the book's (1.54)."""

import control
import numpy as np
import pytest

import dynmodels
from dynmodels import check


@pytest.fixture(scope="module")
def car():
    return dynmodels.load("vehicle")


def test_table_1_1_is_the_default(car):
    assert {k: car.params[k] for k in ("C_af", "C_ar", "l1", "l2", "m", "I_z", "v_x")} == {
        "C_af": 30000.0, "C_ar": 30000.0, "l1": 1.2, "l2": 1.22, "m": 1280.0, "I_z": 2500.0, "v_x": 18.3}


def test_linearization_of_the_truth_is_the_books_model(car):
    """At straight running, f_truth's Jacobian is (1.54)'s matrices: the design model is its small-angle part."""
    A, B = car.linearize(np.zeros(4))
    At, Bt = car.linearize(np.zeros(4), model="truth")
    Am, Bm = car.linearize(np.zeros(4), model="mujoco")
    for M in (At, Am):
        np.testing.assert_allclose(M, A, rtol=1e-6, atol=1e-6)
    for M in (Bt, Bm):
        np.testing.assert_allclose(M, B, rtol=1e-6, atol=1e-3)


def test_small_manoeuvre_matches_and_large_one_deviates(car):
    (r,) = [c for c in check.spec(car).extra_checks() if c.check == "design model"]
    assert r.passed and r.error < 1e-5, r.detail
    # saturating tyres deviate more in the same large manoeuvre
    t = np.arange(round(car.t_final / car.dt) + 1) * car.dt
    u = car.double_lane_change(t, delta=0.1)
    sat = dynmodels.load("vehicle", "saturating")
    lin_dev = np.abs(car.simulate(u=u).x - car.reference(u=u).x).max()
    sat_dev = np.abs(sat.simulate(u=u).x - sat.reference(u=u).x).max()
    assert sat_dev > 2 * lin_dev


def test_saturating_tyre_fits_fig_1_15(car):
    (r,) = [c for c in check.spec(car).extra_checks() if c.check == "tyre fit"]
    assert r.passed, r.detail
    sat = dynmodels.load("vehicle", "saturating")
    assert sat.tyre(0.3, 30000.0) == pytest.approx(3000.0, rel=0.01)
    assert sat.tyre(0.6, 30000.0) < 3000.0  # saturated: no more than the peak


def test_exercise_1_7_model():
    ex = dynmodels.load("vehicle", "exercise_1_7").exercise_ss()
    # Table 1.6 by hand: a11 = -4C/(m v_x), a12 = -v_x, a22 = -4 l^2 C/(I_z v_x), b = 2C/m, 2 l C/I_z
    np.testing.assert_allclose(ex.A, [[-4.0, -10.0], [0.0, -4.0]], atol=1e-6)
    np.testing.assert_allclose(ex.B, [[20.0], [20.0]], atol=1e-4)
    assert ex.output_labels == ["theta_dot"]
    assert control.dcgain(ex) == pytest.approx(20.0 / 4.0, rel=1e-6)


def test_path_in_the_fixed_frame(car):
    t = np.arange(round(car.t_final / car.dt) + 1) * car.dt
    u = car.lane_change(t, delta=0.005)
    run, ref = car.simulate(u=u), car.reference(u=u)
    X, Y = car.path(run)
    Xb, Yb = car.path(ref)
    np.testing.assert_array_equal(Y, run["Y"])
    assert X[-1] == pytest.approx(car.params["v_x"] * t[-1], rel=1e-4)  # small angles: X ~ v_x t
    np.testing.assert_allclose(Y, Yb, rtol=0, atol=1e-4 * np.abs(Yb).max())
    assert Y[-1] < -0.2  # a right steer first: the car moves to the right (Y is left-positive)


def test_manoeuvre_helpers(car):
    t = np.arange(101) * 0.1
    step = car.step_steer(t, delta=0.02, t_on=0.5)
    assert step.shape == (100, 2) and step[4, 0] == 0 and step[5, 0] == 0.02 and not step[:, 1].any()
    dlc = car.double_lane_change(t, delta=0.01, period=2.0, dwell=1.0, t_on=0.5)
    assert dlc[:, 0].max() == pytest.approx(0.01, rel=1e-3) and abs(dlc[:, 0].sum()) < 1e-12
    with pytest.raises(dynmodels.InputError, match="sample times"):
        car.step_steer([1.0])


def test_cross_check_passes_with_saturating_tyres():
    for r in check.cross_check(dynmodels.load("vehicle", "saturating")):
        assert r.passed, (r.check, r.error, r.detail)


def test_path_survives_the_trajectory_files(car, tmp_path):
    run = car.simulate(x0=check.spec(car).x0(), t_final=0.5)
    for suffix in (".csv", ".npz"):
        back = dynmodels.Trajectory.load(run.save(tmp_path / f"run{suffix}"))
        np.testing.assert_array_equal(back["X"], run["X"])
        np.testing.assert_array_equal(back.x, run.x)
