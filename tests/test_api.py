"""The public API: registry, parameters, presets, inputs, errors, linearization."""

import math

import control
import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import InputError, ParameterError, SimulationError, UnknownPlantError, check, sim
from dynmodels.plants import plant_class


def test_names_is_the_sorted_registry():
    """The registry is every plant module; its MuJoCo plants are exactly the mjcf/ files (a plant joins
    by adding its MJCF file and its module, and no list names it)."""
    names = dynmodels.names()
    assert names == tuple(sorted(names))
    files = {f.stem for f in sim.mjcf_dir().glob("*.xml")}
    mujoco_plants = {n for n in names if issubclass(plant_class(n), dynmodels.MujocoPlant)}
    assert {plant_class(n).mjcf or f"{n}.xml" for n in mujoco_plants} == {f"{f}.xml" for f in files}
    assert len(mujoco_plants) >= 10 and len(names) - len(mujoco_plants) >= 6  # the book's 16


def test_plant_attributes(name):
    p = dynmodels.load(name)
    assert p.name == name
    assert len(p.states) == len(p.x0) and p.x0.dtype == float
    if isinstance(p, dynmodels.MujocoPlant):
        assert p.model.nu == len(p.inputs)
        assert isinstance(p.model, mujoco.MjModel) and f'model="{name}"' in p.xml
    assert set(p.params) == {q.name for q in type(p).parameters}
    with pytest.raises(TypeError):
        p.params["x"] = 1.0  # read-only mapping
    assert all(isinstance(v, float) for v in p.params.values())
    t = p.simulate(t_final=10 * p.dt)
    assert t.t.shape == (11,) and t.x.shape == (11, len(p.states)) and t.u.shape == (10, len(p.inputs))
    np.testing.assert_array_equal(t.x[0], p.x0)


def test_checks_are_described_apart_from_the_physics(name):
    """Each plant's module defines, beside its Plant class, a CheckSpec naming it; the Plant class (with
    its bases) holds no cross-check setting, and no plant module imports dynmodels.check."""
    import inspect

    cls = plant_class(name)
    spec_cls = check.spec_class(cls)
    assert spec_cls.plant_class is cls and spec_cls.__module__ == cls.__module__
    # every setting and method of a spec, except x0 (the plant's own default state, which the spec's x0
    # defaults to), and the names these had when they lived on the plant
    settings = {k for k in vars(check.CheckSpec) if not k.startswith("_")} - {"plant_class", "x0"}
    on_plant = {k for c in cls.__mro__ for k in vars(c)} & (settings | {"check_x0", "check_input"})
    assert not on_plant, f"{name}: cross-check settings on the Plant class: {sorted(on_plant)}"
    source = inspect.getsource(inspect.getmodule(cls))
    assert "from ..check import" not in source and "dynmodels.check import" not in source
    spec = check.spec(dynmodels.load(name))
    assert len(spec.state_box) == len(cls.states) and len(spec.input_box) == len(cls.inputs)


def test_book_values_are_the_defaults():
    assert dict(dynmodels.load("pendulum").params) == {"M": 3.0, "l": 2.0, "g": 10.0}
    assert dict(dynmodels.load("theta_r").params) == {"m1": 10.0, "r1": 1.0, "m2": 3.0, "g": 10.0}
    assert dict(dynmodels.load("quarter_car").params) == {"m_s": 355.0, "m_u": 46.0, "k_s": 14384.0,
                                                           "b_s": 1860.0, "k_t": 300000.0}
    assert dict(dynmodels.load("machine_tool").params) == {"I_m": 1e-4, "I_l": 1e-3, "c_m": 0.01,
                                                            "c_l": 0.01, "k": 1.0, "N": 0.2}
    assert dynmodels.load("two_mass_spring").params["m1"] == dynmodels.load("two_mass_spring").params["m2"] == 1


def test_parameters_change_the_model_itself():
    p = dynmodels.load("pendulum", l=1.0)
    assert p.model.body("pole").ipos[2] == -1.0
    assert 'pos="0 0 -1"' in p.xml
    # small oscillations: period 2 pi sqrt(l / g), counted by the upward zero crossings of theta
    run = p.simulate(x0=[1e-3, 0.0], t_final=20.0)
    up = np.flatnonzero((run.x[:-1, 0] < 0) & (run.x[1:, 0] >= 0))
    period = np.diff(run.t[up]).mean()
    assert period == pytest.approx(2 * math.pi * math.sqrt(1.0 / 10.0), rel=1e-3)


def test_xml_recompiles_to_the_same_physics(mujoco_name):
    p = dynmodels.load(mujoco_name)
    again = mujoco.MjSpec.from_string(p.xml).compile()
    for field in ("body_mass", "body_inertia", "dof_damping", "jnt_stiffness", "actuator_gainprm"):
        # rtol 1e-6: MuJoCo's XML writer (MjSpec.to_xml) prints 6 significant digits, e.g. m l^2 / 3
        np.testing.assert_allclose(getattr(again, field), getattr(p.model, field), rtol=1e-6, atol=0)


def test_presets():
    assert dynmodels.load("cartpole", "frictionless").params["mu_c"] == 0.0
    assert dynmodels.load("cartpole", "frictionless", M=2.0).params["M"] == 2.0  # overrides after preset
    with pytest.raises(ParameterError, match=r"unknown preset 'frictionles'.*'frictionless'"):
        dynmodels.load("cartpole", "frictionles")


def test_unknown_plant_names_the_closest():
    with pytest.raises(UnknownPlantError, match=r"'pendulm'.*did you mean 'pendulum'"):
        dynmodels.load("pendulm")


def test_unknown_parameter_names_the_closest():
    with pytest.raises(ParameterError, match=r"unknown parameter 'mass'.*parameters: M, l, g"):
        dynmodels.load("pendulum", mass=1.0)
    with pytest.raises(ParameterError, match=r"did you mean 'k_s'"):
        dynmodels.load("quarter_car", k_S=1.0)


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, "heavy"])
def test_non_positive_or_non_finite_parameters(mujoco_name, value):
    positive = [p for p in plant_class(mujoco_name).parameters if p.range == "positive"]
    assert positive, f"{mujoco_name} has no parameter that must be positive"
    for p in positive:
        with pytest.raises(ParameterError, match=rf"parameter '{p.name}'.*must be a finite number > 0"):
            dynmodels.load(mujoco_name, **{p.name: value})


@pytest.mark.parametrize("value", [math.nan, -math.inf, "fast"])
def test_non_finite_parameters(name, value):
    for p in plant_class(name).parameters:
        with pytest.raises(ParameterError, match=rf"parameter '{p.name}'.*must be a finite number"):
            dynmodels.load(name, **{p.name: value})


def test_masses_lengths_and_inertias_must_be_positive():
    for name, param in [("pendulum", "M"), ("pendulum", "l"), ("theta_r", "r1"), ("cartpole", "l"),
                        ("machine_tool", "I_m"), ("machine_tool", "I_l"), ("quarter_car", "m_u")]:
        with pytest.raises(ParameterError, match=param):
            dynmodels.load(name, **{param: -0.5})
    assert dynmodels.load("mass_spring_damper", B=0.0).params["B"] == 0.0  # dampers may be zero


@pytest.mark.parametrize("kwargs, match", [
    (dict(x0=[1.0]), r"x0 must have shape \(2,\)"),
    (dict(x0=[1.0, math.nan]), r"x0 must be finite; theta_dot"),
    (dict(x0="up"), r"x0"),
    (dict(t_final=0.0), r"t_final must be a finite number > 0"),
    (dict(t_final=-1.0), r"t_final"),
    (dict(t_final=math.inf), r"t_final"),
    (dict(dt=0.0), r"dt must be a finite number > 0"),
    (dict(dt=-0.01), r"dt"),
    (dict(u=[1.0, 2.0]), r"u .*shape"),
    (dict(u=np.zeros((7, 1))), r"u \(array\) must have shape \(100, 1\)"),
    (dict(u=np.full((100, 1), math.inf)), r"u \(array\) must be finite; input 'u' is inf at step 0"),
    (dict(u=math.nan), r"finite"),
    (dict(u=lambda t, x: [1.0, 2.0]), r"u\(t, x\) at t = 0 s must have shape \(1,\)"),
    (dict(u=lambda t, x: [math.nan] if t > 0.5 else [0.0]), r"u\(t, x\) at t = 0.51 s must be finite"),
    (dict(integrator="leapfrog"), r"integrator must be one of"),
])
def test_bad_run_arguments(kwargs, match):
    p = dynmodels.load("pendulum")
    kwargs = {"t_final": 1.0, **kwargs}
    with pytest.raises(InputError, match=match):
        p.simulate(**kwargs)
    if "integrator" not in kwargs:
        with pytest.raises(InputError, match=match):
            p.reference(**kwargs)


def test_input_forms_give_one_signal(mujoco_name):
    """None, a constant, an array and a callable returning the same values are the same run."""
    p = dynmodels.load(mujoco_name)
    n, m = 50, len(p.inputs)
    const = 0.1 * np.asarray(check.spec(p).input_box)
    runs = [p.simulate(t_final=n * p.dt, u=form) for form in
            (const, np.tile(const, (n, 1)), lambda t, x: const)]
    for run in runs[1:]:
        np.testing.assert_array_equal(run.u, runs[0].u)
        np.testing.assert_allclose(run.x, runs[0].x, rtol=0, atol=1e-12)
    zero = p.simulate(t_final=n * p.dt)
    np.testing.assert_array_equal(zero.x, p.simulate(t_final=n * p.dt, u=np.zeros(m)).x)


def test_feedback_sees_the_book_state():
    seen = []
    p = dynmodels.load("quarter_car")
    p.simulate(x0=[0.01, 0.2, -0.003, 0.1], t_final=p.dt, u=lambda t, x: seen.append((t, x)) or [0.0, 0.0])
    assert seen[0][0] == 0.0
    np.testing.assert_allclose(seen[0][1], [0.01, 0.2, -0.003, 0.1], rtol=0, atol=1e-15)


def test_mujoco_instability_raises_with_time_and_state(monkeypatch):
    p = dynmodels.load("quarter_car")
    # wheel hop w*dt = 4 > RK4's 2.8 limit: refused before the run (tests/test_stability.py) ...
    with pytest.raises(SimulationError, match=r"largest stable step there is 0.03556 s"):
        p.simulate(x0=[0.01, 0, 0, 0], t_final=20.0, dt=0.05)
    # ... and without that check, MuJoCo's own warning stops the run with the failing step
    monkeypatch.setattr(dynmodels.sim, "check_step", lambda *a, **k: None)
    with pytest.raises(SimulationError, match=r"MuJoCo mjWARN_BAD\w+ .* at t = [\d.]+ s \(state z_s_minus_z_u=") as err:
        p.simulate(x0=[0.01, 0, 0, 0], t_final=20.0, dt=0.05)
    assert 0 < err.value.time < 20 and err.value.state.shape == (4,)
    with pytest.raises(SimulationError, match=r"at t = [\d.]+ s"):  # the feedback path checks too
        p.simulate(x0=[0.01, 0, 0, 0], t_final=20.0, dt=0.05, u=lambda t, x: [0.0, 0.0])


def test_linearize_pendulum_at_rest():
    A, B = dynmodels.load("pendulum").linearize([0.0, 0.0])
    np.testing.assert_allclose(A, [[0, 1], [-5, 0]], atol=1e-8)
    np.testing.assert_allclose(B, [[0], [1 / 12]], atol=1e-10)


def test_linearize_book_and_mujoco_agree(mujoco_name):
    """MuJoCo's linearization against its exact equations (the book's, except for the governor)."""
    p = dynmodels.load(mujoco_name)
    x = check.spec(p).x0()
    A, B = p.linearize(x, None, model="truth")
    Am, Bm = p.linearize(x, None, model="mujoco")
    np.testing.assert_allclose(Am, A, rtol=1e-6, atol=1e-6 * np.abs(A).max())
    np.testing.assert_allclose(Bm, B, rtol=1e-6, atol=1e-6 * np.abs(B).max())


def test_one_keyword_names_the_model_and_the_old_one_still_works():
    """``model=`` picks book, truth or mujoco in reference, rhs, linearize and ss alike; ``source=``, the
    old name in linearize and ss, gives the same numbers with a DeprecationWarning pointing at the call."""
    p = dynmodels.load("governor")
    x = check.spec(p).x0()
    for model in ("book", "truth", "mujoco"):
        A, B = p.linearize(x, model=model)
        with pytest.warns(DeprecationWarning, match=r"linearize\(source=\.\.\.\) is deprecated; use model=") as seen:
            old = p.linearize(x, source=model)
        assert seen[0].filename == __file__
        np.testing.assert_array_equal(old[0], A)
        np.testing.assert_array_equal(old[1], B)
        with pytest.warns(DeprecationWarning, match=r"ss\(source=\.\.\.\) is deprecated; use model=") as seen:
            sys = p.ss(x, source=model)
        assert seen[0].filename == __file__
        np.testing.assert_array_equal(sys.A, p.ss(x, model=model).A)
    assert not np.array_equal(p.linearize(x, model="book")[0], p.linearize(x, model="truth")[0])
    with pytest.raises(InputError, match=r"model must be 'book', 'truth' or 'mujoco', got 'exact'"):
        p.linearize(x, model="exact")
    with pytest.raises(InputError, match=r"name one choice twice"), pytest.warns(DeprecationWarning):
        p.linearize(x, model="truth", source="mujoco")
    with pytest.raises(InputError, match=r"is not a MuJoCo plant; use model='book'"):
        dynmodels.load("logistic").linearize([1.0], model="mujoco")


def test_changed_params_against_the_book_or_the_preset():
    p = dynmodels.load("cartpole", "frictionless", l=1.0)
    assert p.default_params()["mu_c"] > 0 and p.default_params(preset=True)["mu_c"] == 0.0
    assert p.changed_params() == {"l": 1.0, "mu_c": 0.0}  # the preset's own change counts
    assert p.changed_params(preset=True) == {"l": 1.0}  # what was set beyond choosing the preset
    assert dynmodels.load("pendulum").changed_params() == {}
    assert repr(p) == f"<{type(p).__name__} 'cartpole' preset='frictionless' {p.changed_params()}>"


def test_statespace_objects():
    qc = dynmodels.load("quarter_car")
    sys = qc.ss(np.zeros(4))
    assert isinstance(sys, control.StateSpace)
    assert sys.output_labels == ["z_s_dot"] and sys.input_labels == ["F_a", "d"]
    assert np.all(np.real(sys.poles()) < 0)  # the passive suspension is stable
    mt = dynmodels.load("machine_tool").ss(np.zeros(4))
    assert mt.output_labels == ["theta_l"]
    # free rotation: one pole at the origin, the rest damped
    assert np.sum(np.abs(mt.poles()) < 1e-9) == 1
    nl = dynmodels.load("pendulum").nlsys()
    resp = control.input_output_response(nl, [0, 0.5, 1.0], 0.0, [0.3, 0.0],
                                         solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-12})
    ref = dynmodels.load("pendulum").reference(x0=[0.3, 0.0], t_final=1.0, dt=0.5)
    np.testing.assert_allclose(resp.states[:, -1], ref.x[-1], rtol=1e-8)
