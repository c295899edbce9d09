"""``simulate(..., engine="mjx")``: MuJoCo's JAX engine on the plugin-free MuJoCo plants, batch for batch
against the C engine to each plant's ``mjx_rtol``; the plugin plants and the scipy plants refused by name
before any work, as are a feedback law and an unknown engine (dynmodels.mjx)."""

import numpy as np
import pytest

import dynmodels
from dynmodels import MujocoPlant, check, plants
from dynmodels.checkspec import CheckSpec

pytest.importorskip("jax", reason="the jax extra (pip install 'dynmodels[jax]') is not installed: MJX needs JAX")
pytest.importorskip("mujoco.mjx", reason="the jax extra (pip install 'dynmodels[jax]') brings mujoco-mjx")

from dynmodels.mjx import MjxError  # noqa: E402 (after the skip: it needs nothing, but says what is tested)

MUJOCO = [n for n in plants.names() if isinstance(plants.load(n), MujocoPlant)]
MJX = [n for n in MUJOCO if not plants.load(n).uses_plugins]
PLUGINS = [n for n in MUJOCO if plants.load(n).uses_plugins]
SCIPY = [n for n in plants.names() if n not in MUJOCO]
B, SECONDS = 6, 1.0


def _batch(p, seconds=SECONDS):
    """B runs around the check run: x0 moved by up to 5 % of the state box, the check spec's smooth
    open-loop sine (its generic one, where a plant's own check input is a feedback law) scaled per run."""
    spec = check.spec(p)
    rng = np.random.default_rng(3)
    X0 = spec.x0() + 0.05 * rng.uniform(-1, 1, (B, len(p.states))) * np.asarray(spec.state_box)
    t = p.grid(seconds)
    U = CheckSpec.input(spec, t)[None] * rng.uniform(0.5, 1.0, (B, 1, 1))
    return X0, U


# Each plant's batch is one XLA compile of its RK4 step (35-65 s on this 2-core machine under load): the
# first plant's runs in every suite, the others in the soak, which CI runs too.
@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.soak) if i else n for i, n in enumerate(MJX)])
def test_mjx_batch_matches_the_c_engine(name):
    p = dynmodels.load(name)
    X0, U = _batch(p)
    c = p.simulate(x0=X0, t_final=SECONDS, u=U)
    j = p.simulate(x0=X0, t_final=SECONDS, u=U, engine="mjx")
    assert j.x.shape == c.x.shape and np.array_equal(j.t, c.t) and np.array_equal(j.u, c.u)
    assert np.array_equal(j.x[:, 0], X0)
    err = float((np.abs(j.x - c.x) / np.maximum(1.0, np.abs(c.x))).max())
    assert err <= check.spec(p).mjx_rtol, f"{name}: MJX vs C {err:.3g} (mjx_rtol {check.spec(p).mjx_rtol:g})"
    assert j.meta["engine"] == "mjx" and "engine" not in c.meta


def test_a_single_run_and_a_short_last_step():
    """One run is a batch of one; t_final off the grid ends with the shortened step, as in C."""
    p = dynmodels.load(MJX[0])
    t_final = 0.5 + 0.3 * p.dt
    c = p.simulate(t_final=t_final, u=np.ones(len(p.inputs)))
    j = p.simulate(t_final=t_final, u=np.ones(len(p.inputs)), engine="mjx")
    assert j.t[-1] == c.t[-1] == t_final and j.x.shape == c.x.shape
    assert np.abs(j.x - c.x).max() <= check.spec(p).mjx_rtol * max(1.0, np.abs(c.x).max())


@pytest.mark.parametrize("name", PLUGINS)
def test_a_plugin_plant_is_refused_by_name(name):
    with pytest.raises(MjxError, match=rf"^{name}: engine='mjx' cannot run it: its MJCF uses the MuJoCo plugin "
                                       rf"dynmodels\.\w+ .*MJX runs no plugins"):
        dynmodels.load(name).simulate(engine="mjx")


@pytest.mark.parametrize("name", SCIPY[:1] + SCIPY[-1:])
def test_a_scipy_plant_is_refused_by_name(name):
    with pytest.raises(MjxError, match=rf"^{name}: engine='mjx' runs MuJoCo plants"):
        dynmodels.load(name).simulate(engine="mjx")


def test_feedback_and_unknown_engines_are_refused():
    p = dynmodels.load(MJX[0])
    with pytest.raises(dynmodels.InputError, match=r"u: engine='mjx' takes an open-loop input"):
        p.simulate(engine="mjx", u=lambda t, x: np.zeros(len(p.inputs)))
    with pytest.raises(dynmodels.InputError, match=r"^engine must be one of 'c', 'mjx', got 'gpu'"):
        p.simulate(engine="gpu")
