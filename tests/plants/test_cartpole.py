"""Coulomb cart friction: exact while sliding, and the stick transition against its analytic stop time."""

import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import check, sim


def test_friction_constraint_is_saturated_in_every_sliding_sample():
    plant = dynmodels.load("cartpole")
    xs, us = check.spec(plant).sample(np.random.default_rng(0), 128)
    for x, u in zip(xs, us):
        d = mujoco.MjData(plant.model)
        sim.set_state(plant, d, x, u)
        mujoco.mj_forward(plant.model, d)
        assert d.nefc == 1
        # The constraint's state at the solved qacc, from MuJoCo itself (mj_constraintUpdate): with the warm
        # start off (mjcf/cartpole.xml) mujoco 4.2's mj_forward leaves efc_state unwritten; the force it
        # computes there must be the solver's own, bit for bit.
        force = d.efc_force.copy()
        jar = np.zeros((1, 1))
        mujoco.mj_mulJacVec(plant.model, d, jar[:, 0], d.qacc)
        mujoco.mj_constraintUpdate(plant.model, d, jar - d.efc_aref[:, None], np.zeros((1, 1)))
        assert np.array_equal(d.efc_force, force)
        # LINEARNEG/LINEARPOS: the force sits at -+mu_c, the book's mu_c sign(x_dot)
        assert int(d.efc_state[0]) in (int(mujoco.mjtConstraintState.mjCNSTRSTATE_LINEARNEG),
                                       int(mujoco.mjtConstraintState.mjCNSTRSTATE_LINEARPOS))
        assert abs(d.qfrc_constraint[0] + plant.params["mu_c"] * np.sign(x[3])) < 1e-12


def test_coasting_cart_stops_at_the_analytic_time_and_sticks():
    (r,) = check.spec(dynmodels.load("cartpole")).extra_checks()
    assert r.passed, r.detail
    assert r.error <= 0.01  # 5 friction time constants (2 ms each)


def test_stop_time_scales_with_friction():
    slow = check.spec(dynmodels.load("cartpole", mu_c=0.5)).extra_checks()[0]
    assert slow.passed, slow.detail
    assert slow.error <= 0.01 and "vs (M+m) v0/mu_c = 2.20000 s" in slow.detail


def test_frictionless_preset_has_no_friction_constraint():
    plant = dynmodels.load("cartpole", "frictionless")
    d = mujoco.MjData(plant.model)
    d.qvel[0] = 1.0
    mujoco.mj_forward(plant.model, d)
    assert plant.params["mu_c"] == 0.0 and d.nefc == 0


def test_linearizing_through_the_friction_kink_is_refused():
    with pytest.raises(dynmodels.InputError, match=r"no derivative at x_dot = 0.*'frictionless'"):
        dynmodels.load("cartpole").linearize([0.0, 0.0, 0.0, 0.0])
    A, B = dynmodels.load("cartpole", "frictionless").linearize([0.0, 0.0, 0.0, 0.0])
    # upright: theta_ddot = g theta / (4l/3 - m l a) with a = 1 / (m + M)
    m, M, l, g = 0.1, 1.0, 0.5, 9.8
    assert A[1, 0] == pytest.approx(g / (4 * l / 3 - m * l / (m + M)), rel=1e-8)
    assert np.real(np.linalg.eigvals(A)).max() > 0  # the inverted stick is unstable
