"""The C plugin library: one guarded load, clear errors, and plugin plants that stay exact under
mujoco.rollout's thread pool and mujoco.batch (time-varying state lives in mjData.act)."""

import subprocess
import sys

import mujoco
import numpy as np
import pytest
from mujoco import rollout
from mujoco.batch import Batch

import dynmodels
from dynmodels import check, plugins, sim

PLUGIN_PLANTS = [n for n in dynmodels.names() if getattr(dynmodels.plants.plant_class(n), "uses_plugins", False)]


def test_the_plugin_plants():
    assert set(PLUGIN_PLANTS) == {"stepper", "governor", "vehicle"}


def test_load_is_idempotent():
    first = plugins.load()
    assert plugins.load() == first and first.is_file()
    # the plugins are registered: a model that names one compiles
    xml = f'<mujoco><extension><plugin plugin="{plugins.PLUGINS[0]}"/></extension></mujoco>'
    mujoco.MjSpec.from_string(xml).compile()


def _run(code):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)


def test_a_library_that_does_not_load_says_why_and_how_to_fix():
    done = _run("from pathlib import Path\nimport dynmodels, dynmodels.plugins as p\n"
                "p.library_path = lambda: Path('/etc/hostname')\n"
                "try:\n    dynmodels.load('stepper')\nexcept p.PluginLibraryError as e:\n    print(e)\n")
    assert "could not load the dynmodels plugin library /etc/hostname" in done.stdout
    assert "pip install ." in done.stdout


def test_a_mujoco_version_mismatch_is_refused():
    done = _run("import dynmodels, dynmodels.plugins as p\np.BUILT_FOR = '9.9.9'\n"
                "try:\n    dynmodels.load('governor')\nexcept p.PluginLibraryError as e:\n    print(e)\n")
    assert "compiled for mujoco==9.9.9" in done.stdout


def test_a_missing_build_is_explained(monkeypatch):
    monkeypatch.setattr(plugins, "LIBRARY", "libnot_built.so")
    with pytest.raises(plugins.PluginLibraryError, match=r"not built.*pip install \."):
        plugins.library_path()


def test_bad_plugin_config_in_raw_mjcf_is_refused_with_its_name():
    """MJCF written by hand reaches the plugin's own checks (the Python parameters check first)."""
    plugins.load()
    spec = sim.load_spec("stepper.xml")
    plugin = spec.actuator("v_a").plugin
    plugin.config = {**plugin.config, "L": "-1"}
    with pytest.raises(ValueError, match=r"dynmodels.stepper_phase: config 'L' must be a finite number > 0"):
        spec.compile()


@pytest.mark.parametrize("name", ["stepper", "governor", "vehicle"])
def test_plugin_parameters_out_of_range(name):
    cls = dynmodels.plants.plant_class(name)
    for p in cls.parameters:
        if p.range == "positive":
            with pytest.raises(dynmodels.ParameterError, match=p.name):
                dynmodels.load(name, **{p.name: -1.0})


def _batch_setup(name, nsim=4, nstep=300):
    plant = dynmodels.load(name)
    rng = np.random.default_rng(1)
    m = plant.model
    states = []
    cs = check.spec(plant)
    for _ in range(nsim):
        x0 = cs.x0() + 0.1 * rng.standard_normal(len(plant.states)) * np.asarray(cs.state_box) * 0.1
        d = mujoco.MjData(m)
        sim.set_state(plant, d, x0, np.zeros(m.nu))
        s = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
        mujoco.mj_getState(m, d, s, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        states.append(s)
    ctrl = rng.uniform(-1, 1, (nsim, nstep, m.nu)) * np.asarray(cs.input_box) * 0.5
    return plant, np.array(states), ctrl


def _plain_loop(m, states, ctrl):
    out = np.empty((len(states), ctrl.shape[1], states.shape[1]))
    for i, s0 in enumerate(states):
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, s0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        for k in range(ctrl.shape[1]):
            d.ctrl[:] = ctrl[i, k]
            mujoco.mj_step(m, d)
            mujoco.mj_getState(m, d, out[i, k], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    return out


@pytest.mark.parametrize("name", ["stepper", "governor", "vehicle"])
def test_rollout_with_two_threads_is_bit_identical_to_a_loop(name):
    plant, states, ctrl = _batch_setup(name)
    m = plant.model
    expected = _plain_loop(m, states, ctrl)
    got, _ = rollout.rollout(m, [mujoco.MjData(m) for _ in range(2)], states, ctrl)
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("name", ["stepper", "governor", "vehicle"])
def test_batch_is_bit_identical_to_a_loop(name):
    plant, states, ctrl = _batch_setup(name)
    m = plant.model
    expected = _plain_loop(m, states, ctrl)
    batch = Batch(m, nsim=len(states), nthread=2)
    qpos, qvel, act, u = (batch.bind(f) for f in ("qpos", "qvel", "act", "ctrl"))
    for i, s0 in enumerate(states):
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, s0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        qpos[i], qvel[i], act[i] = d.qpos, d.qvel, d.act
    for k in range(ctrl.shape[1]):
        u[:] = ctrl[:, k]
        batch.step()
    qpos_loop, qvel_loop, act_loop = sim.state_columns(m, expected[:, -1])
    np.testing.assert_array_equal(qpos, qpos_loop)
    np.testing.assert_array_equal(qvel, qvel_loop)
    np.testing.assert_array_equal(act, act_loop)
