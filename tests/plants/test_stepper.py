"""The stepper motor as a device: step sequences, step length, direction, lost steps."""

import numpy as np
import pytest

import dynmodels
from dynmodels import check
from dynmodels.plants.stepper import SEQUENCES


@pytest.fixture(scope="module")
def motor():
    return dynmodels.load("stepper")


def test_step_length_is_18_degrees(motor):
    assert np.degrees(motor.step_angle) == pytest.approx(18.0, abs=1e-12)
    assert np.degrees(dynmodels.load("stepper", R_t=50).step_angle) == pytest.approx(1.8, abs=1e-12)


def test_phases_alone_hold_one_step_apart(motor):
    """Phase a alone holds R_t theta = 0, phase b alone pi/2 (the book's detents)."""
    for v, target in (((5.0, 0.0), 0.0), ((0.0, 5.0), motor.step_angle)):
        run = motor.simulate(x0=[target + 0.05, 0, 0, 0], t_final=1.0, u=v)
        assert run["theta"][-1] == pytest.approx(target, abs=1e-6)


@pytest.mark.parametrize("mode", ["wave", "full", "half"])
def test_each_pulse_advances_one_step_and_the_reverse_sequence_returns(motor, mode):
    step = motor.step_angle / (2 if mode == "half" else 1)
    seq = SEQUENCES[mode]
    start = np.arctan2(seq[0][1], seq[0][0]) / motor.params["R_t"]  # the first excitation's detent
    i0 = np.array(seq[0], float) * 5.0 / motor.params["R"]
    commands, rate = [1, 1, 1, -1, -1, -1], 2.0
    run = motor.run_steps(commands, rate, mode=mode, dwell=0.0, x0=[start, 0.0, *i0])
    per = round(1.0 / (rate * motor.dt))
    advance = np.diff(run["theta"][::per])[1:]
    np.testing.assert_allclose(advance, step * np.array(commands), rtol=0, atol=1e-4)
    assert run["theta"][-1] == pytest.approx(start, abs=1e-4)


def test_step_voltages_shape_and_errors(motor):
    u = motor.step_voltages(3, rate=100, voltage=12.0, mode="wave")
    per = round(1 / (100 * motor.dt))
    assert u.shape == (4 * per, 2)
    np.testing.assert_array_equal(u[::per], 12.0 * np.array(SEQUENCES["wave"][:4]))
    with pytest.raises(dynmodels.InputError, match="mode must be one of"):
        motor.step_voltages(3, rate=100, mode="micro")
    with pytest.raises(dynmodels.InputError, match="rate must be > 0"):
        motor.step_voltages(3, rate=0)
    with pytest.raises(dynmodels.InputError, match=r"\+1/-1"):
        motor.step_voltages([1, 2], rate=10)


def test_too_fast_a_pulse_rate_loses_steps(motor):
    assert motor.lost_steps(40, 100) == 0
    assert motor.lost_steps(40, 2000) > 0
    (r,) = [c for c in check.spec(motor).extra_checks() if c.check == "pull-in rate"]
    assert r.passed and 100 < r.error < 2000, r.detail
    assert motor.lost_steps(40, r.error - 10) == 0 and motor.lost_steps(40, r.error) > 0


def test_a_heavier_load_pulls_in_slower():
    light = check.spec(dynmodels.load("stepper")).extra_checks()[1].error
    heavy = check.spec(dynmodels.load("stepper", I=4e-6)).extra_checks()[1].error
    assert heavy < light
