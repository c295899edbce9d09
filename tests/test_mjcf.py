"""The MJCF is the plant: each hand-written mjcf/ file, opened as it is (in MuJoCo's viewer, say),
compiles to the model that ``load(name)`` builds with the default parameters."""

import mujoco
import numpy as np

import dynmodels
from dynmodels import plugins, sim

# Plugin configurations are text ("10" in the file, "10.0" once a plant writes repr(R)): compared as the
# numbers they hold, not byte for byte.
TEXT_FIELDS = {"plugin_attr", "plugin_attradr"}


def _numeric_fields(m):
    for name in dir(m):
        if name.startswith("_") or name in TEXT_FIELDS:
            continue
        value = getattr(m, name)
        if isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
            yield name, value


def _plugin_config(m):
    words = bytes(m.plugin_attr).split(b"\0")[:-1]
    out = []
    for w in words:
        try:
            out.append(float(w))
        except ValueError:
            out.append(w.decode())
    return out


def test_raw_mjcf_compiles_to_the_default_plant(mujoco_name):
    p = dynmodels.load(mujoco_name)
    if p.uses_plugins:
        plugins.load()
    raw = mujoco.MjModel.from_xml_path(str(sim.mjcf_dir() / (p.mjcf or f"{mujoco_name}.xml")))
    checked = 0
    for field, value in _numeric_fields(raw):
        built = getattr(p.model, field)
        assert value.shape == built.shape, field
        np.testing.assert_allclose(value, built, rtol=1e-12, atol=0, err_msg=f"{mujoco_name}: {field}")
        checked += 1
    assert checked > 100  # every numeric array of the model, not a chosen few
    assert _plugin_config(raw) == _plugin_config(p.model)
