"""The two tanks of Exercise 1.4 (a scipy plant): steady state, transfer function, and the closed form
as the exact zero-order hold."""

import math

import control
import numpy as np
import pytest

import dynmodels
from dynmodels import check

POPULATIONS = ("exponential", "logistic", "competing_species", "lotka_volterra")
PLANTS = POPULATIONS + ("two_tank",)


def test_two_tank_steady_state():
    p = dynmodels.load("two_tank")
    R1, R2, q = p.params["R1"], p.params["R2"], 0.1
    target = np.array([(R1 + R2) * q, R2 * q])
    np.testing.assert_allclose(p.steady_state(q), target, rtol=1e-15)
    A, B = p.matrices()
    np.testing.assert_allclose(A @ target + B @ [q], 0.0, atol=1e-15)
    for exact, differenced in zip((A, B), p.linearize(target, [q])):
        np.testing.assert_allclose(differenced, exact, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(p.f(0.0, target, np.array([q])), 0.0, atol=1e-16)
    np.testing.assert_allclose(p.exact_step(np.zeros(2), np.array([q]), 1e5), target, rtol=1e-12)
    run = p.simulate(x0=[0.0, 0.0], t_final=9000.0, dt=5.0, u=[q])
    np.testing.assert_allclose(run.x[-1], target, rtol=0, atol=1e-9)
    assert p.outflow(run.x[-1]) == pytest.approx(q, rel=1e-9)  # at rest all the water pumped in flows out
    assert (run.x >= 0).all()  # a positive inflow into empty tanks: heights stay physical


def test_two_tank_transfer_function():
    p = dynmodels.load("two_tank")
    A1, A2 = math.pi * 2.0**2 / 4, math.pi * 3.0**2 / 4
    R1, R2 = 10.0, 20.0
    tf = p.transfer_function()
    assert isinstance(tf, control.TransferFunction)
    assert tf.input_labels == ["q_i"] and tf.output_labels == ["q_o"]
    np.testing.assert_allclose(np.ravel(tf.den[0][0]), [A1 * A2 * R1 * R2, A1 * R1 + A1 * R2 + A2 * R2, 1.0],
                               rtol=1e-15)
    assert control.dcgain(tf) == pytest.approx(1.0, rel=1e-15)
    # against python-control from the plant's own linearization, restricted to the output q_o = h2/R2
    sys = p.ss([0.0, 0.0], [0.0], outputs=["h2"])
    q_o = control.ss2tf(control.ss(sys.A, sys.B, sys.C / R2, sys.D / R2))
    w = np.logspace(-4, 0, 9)
    np.testing.assert_allclose(tf(1j * w), q_o(1j * w), rtol=1e-9)
    A, _ = p.linearize([0.0, 0.0], [0.0])
    np.testing.assert_allclose(np.sort(tf.poles().real), np.sort(np.linalg.eigvals(A).real), rtol=1e-9)
    assert np.all(tf.poles().imag == 0) and np.all(tf.poles().real < 0)  # two real, stable modes


def test_two_tank_exact_step_is_the_zero_order_hold():
    """The closed form equals scipy's tight reference on a held, changing inflow."""
    p = dynmodels.load("two_tank")
    t = np.arange(301) * p.dt
    u = check.spec(p).input(t)
    assert (u > 0).all()
    exact = p.reference(x0=[1.0, 0.5], t_final=300.0, u=u)
    tight = dynmodels.reference.integrate(p, [1.0, 0.5], 300.0, u, None, 0.0)
    assert exact.source == "closed form"
    np.testing.assert_allclose(exact.x, tight.x, rtol=0, atol=1e-10)
