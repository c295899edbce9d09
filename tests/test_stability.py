"""Numerical instability is caught, never returned: the step check of dynmodels.stability on every MuJoCo
plant and integrator, and the issue's cases verbatim."""

import numpy as np
import pytest

import dynmodels
from dynmodels import SimulationError, check, sim, stability

INTEGRATORS = ("rk4", "euler", "implicit", "implicitfast")

# At the check state theta_r's load is being flung out (two modes grow by themselves) and the two that
# decay, lambda = -1.8 +- 0.95j, stay stable under MuJoCo's semi-implicit Euler family at any step.
NO_LIMIT = {("theta_r", "euler"), ("theta_r", "implicit"), ("theta_r", "implicitfast")}
# 0.5x of the stable step at x0 is refused by the check along the run, where a stiffer mode appears:
# the cart-pole's Coulomb friction (solreffriction 2 ms) once the cart sticks; theta_r's feedback law
# (the closed loop's modes, which no open-loop check sees: MuJoCo's own warning stops that run).
# (The cart-pole's Euler run at 0.46 s was refused at t = 8.7 s under mujoco 4.0.1; under 4.2.0 that chaotic
# run at a step 460 times the model's takes another path, is not, and passes the generic bounds below.)
STIFFER_ALONG_THE_RUN = {("cartpole", "implicitfast"), ("theta_r", "rk4")}


def _check_run(p, dt):
    t_final = max(p.t_final, 40 * dt)
    return check.spec(p).x0(), t_final, check.spec(p).input(p.grid(t_final, dt))


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_stable_step_is_stated_and_enforced(mujoco_name, integrator):
    p = dynmodels.load(mujoco_name)
    x0 = check.spec(p).x0()
    u = check.spec(p).input(p.grid())
    h = p.stable_step(x0, None if callable(u) else u[0], integrator)
    if (mujoco_name, integrator) in NO_LIMIT:
        assert h == np.inf
        return
    assert np.isfinite(h) and h > 0
    x0, t_final, u = _check_run(p, 1.5 * h)
    with pytest.raises(SimulationError, match=r"stability limit at x0: the largest stable step there is "
                                              r".*The fastest mode is lambda = .*Use dt <="):
        p.simulate(x0=x0, t_final=t_final, u=u, dt=1.5 * h, integrator=integrator)
    x0, t_final, u = _check_run(p, 0.5 * h)
    if (mujoco_name, integrator) in STIFFER_ALONG_THE_RUN:
        with pytest.raises(SimulationError, match=r"stability limit at t = |MuJoCo mjWARN"):
            p.simulate(x0=x0, t_final=t_final, u=u, dt=0.5 * h, integrator=integrator)
        return
    try:
        run = p.simulate(x0=x0, t_final=t_final, u=u, dt=0.5 * h, integrator=integrator)
    except SimulationError as err:
        pytest.fail(f"{mujoco_name} {integrator}: half the stable step at x0 ({0.5 * h:.4g} s) was refused "
                    f"along the check run: {err}. If the plant grows stiffer along its run (a feedback "
                    f"law, a sticking friction), list ({mujoco_name!r}, {integrator!r}) in this module's "
                    f"STIFFER_ALONG_THE_RUN with the reason in its comment")
    # Stable is not accurate: at half the limit the error is 1e-3 to 10x the motion (measured against
    # the reference), so the trajectory check's 1e-6 does not apply; the run must be finite and its
    # states the size of the same run at the model's own step (RK4, which the trajectory check holds to
    # 1e-6 of the reference).
    fine = p.simulate(x0=x0, t_final=t_final, u=check.spec(p).input(p.grid(t_final)))
    assert np.isfinite(run.x).all()
    assert np.abs(run.x).max() <= 100 * np.abs(fine.x).max()


def test_truth_linear_is_mujocos_own_jacobian(mujoco_name):
    """Plant.truth_linear (which spares a run its step checks after x0) holds exactly where MuJoCo's
    Jacobian is the same at every state and input: checked both ways at 20 random states over the whole
    check box. Central differences of an affine model agree to ~1e-10 of |A| (measured 1e-12 to 5e-10);
    a nonlinear plant's differ by 0.5 or more."""
    p = dynmodels.load(mujoco_name)
    m, d = p.model, sim.scratch(p)
    rng = np.random.default_rng(1)
    X = p.x0 + np.asarray(check.spec(p).state_box, float) * rng.uniform(-1, 1, (20, len(p.states)))
    A = stability.jacobians(m, d, *p.to_mujoco(X), rng.uniform(-1, 1, (20, m.nu)))
    A0 = stability.jacobian(m, d, *p.to_mujoco(p.x0), np.zeros(m.nu))
    same = np.abs(A - A0).max() <= 1e-7 * max(1.0, np.abs(A0).max())
    assert same == p.truth_linear, f"{mujoco_name}: truth_linear {p.truth_linear}, Jacobian constant {same}"


def test_model_step_is_well_inside_its_limit(mujoco_name):
    """The MJCF's own step is at most half the stability limit at the check state (the 1.76x of the
    cart-pole under implicit is its only integrator that is not RK4, and not the model's)."""
    p = dynmodels.load(mujoco_name)
    u = check.spec(p).input(p.grid())
    assert p.stable_step(check.spec(p).x0(), None if callable(u) else u[0]) >= 2 * p.dt


@pytest.mark.parametrize("dt", [0.003, 0.01])
def test_stepper_coarse_step_is_refused(dt):
    # today: i_a = -27.8 A at dt = 0.003 and -2.9e246 A at dt = 0.01; the true current is about 1.2 A
    p = dynmodels.load("stepper")
    with pytest.raises(SimulationError, match=r"largest stable step there is 0.002785 s.*lambda = -1000 1/s "
                                              r"\(time constant 0.001 s\), mostly in the activation of v_a"):
        p.simulate(t_final=0.03, dt=dt, u=[12, 0])
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sim, "check_step", lambda *a, **k: None)  # without the step check: the current bound
        with pytest.raises(SimulationError, match=r"\|i_a\| = .* A exceeds the 1.2 A that the phase voltage"):
            p.simulate(t_final=0.03, dt=dt, u=[12, 0])
        mp.setattr(type(p), "check_run", lambda self, t, x, u: x)  # without either: garbage, silently
        try:
            assert np.abs(p.simulate(t_final=0.03, dt=dt, u=[12, 0])["i_a"]).max() > 20  # against 1.2 A
        except SimulationError as err:  # or MuJoCo notices the overflow
            assert "MuJoCo" in str(err)


def test_mass_spring_damper_coarse_step_is_refused():
    p = dynmodels.load("mass_spring_damper")
    with pytest.raises(SimulationError, match=r"largest stable step there is 0.2951 s.*lambda = -1 \+- 9.95j"):
        p.simulate(dt=0.5, t_final=3.0)
    fine = p.simulate(dt=0.1, t_final=3.0)  # within the limit: the true motion stays below 0.1
    assert np.abs(fine["x"]).max() <= 0.1


def test_stepper_currents_are_bounded_by_the_voltages():
    """The run-time bound: |i| <= max(|i0|, (|v| + K_b |omega|) / R) holds on every normal run."""
    p = dynmodels.load("stepper")
    run = p.run_steps(20, 100.0)
    assert p.check_run(run.t, run.x, run.u) is run.x
    forged = run.x.copy()
    forged[50, 2] = 3.0  # 3 A from 5 V over 10 ohm
    with pytest.raises(SimulationError, match=r"at t = 0.0025 s: \|i_a\| = 3 A exceeds the 0.5 A") as err:
        p.check_run(run.t, forged, run.u)
    assert err.value.time == run.t[49]


def test_limits_are_the_textbook_stability_boundaries():
    """Where the fastest mode is known in closed form, the stated limit is the integrator's textbook
    boundary: RK4 reaches |h lambda| = 2 sqrt 2 on the imaginary axis and 2.7853 on the negative real
    axis (where R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 = 1 again: z^3 + 4 z^2 + 12 z + 24 = 0), semi-implicit
    Euler h omega = 2
    for an undamped oscillator, explicit Euler (MuJoCo's for activations) h |lambda| = 2."""
    springs = dynmodels.load("two_mass_spring")  # m1 = m2 = 1, k = 1: omega = sqrt(2 k) = sqrt 2
    omega = np.sqrt(2.0)
    x0 = [0.1, 0.0, -0.1, 0.0]
    assert springs.stable_step(x0, integrator="rk4") == pytest.approx(2 * np.sqrt(2) / omega, rel=1e-5)
    assert springs.stable_step(x0, integrator="euler") == pytest.approx(2 / omega, rel=1e-5)
    stepper = dynmodels.load("stepper")  # at rest, no current: the electrical mode -R/L = -1000 1/s
    rk4_real = -next(r.real for r in np.roots([1, 4, 12, 24]) if abs(r.imag) < 1e-9)  # 2.7853
    assert stepper.stable_step(integrator="rk4") == pytest.approx(rk4_real / 1000, rel=1e-5)
    assert stepper.stable_step(integrator="euler") == pytest.approx(2 / 1000, rel=1e-5)
