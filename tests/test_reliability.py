"""Every run returns the physics or a DynmodelsError that says why: the bad inputs of issue 7, verbatim,
with the messages they get. ``docs/errors.md`` is this table with the messages as raised: regenerate
it with ``make docs`` (DYNMODELS_WRITE_DOCS=1), and the test below fails when it is stale."""

import contextlib
import copy
import multiprocessing
import os
import pickle
import tempfile
from pathlib import Path

import numpy as np
import pytest

import dynmodels
from dynmodels import DynmodelsError, InputError, OutputError, ParameterError, SimulationError, check

DOCS = Path(__file__).parent.parent / "docs" / "errors.md"

# (call, the error it raises, a pattern its message must match: the field named, what was expected)
CASES = [
    # huge integers in every numeric field
    ('load("pendulum", l=10**400)', ParameterError,
     r"parameter 'l' \(rod length\) must be a finite number > 0 \[m\], got an integer of 401 digits"),
    ('load("pendulum").simulate(x0=[10**400, 0])', InputError,
     r"x0 must be a vector of 2 numbers .*integer beyond float64"),
    ('load("pendulum").simulate(dt=10**400)', InputError,
     r"dt must be a finite number > 0, got an integer of 401 digits"),
    ('load("pendulum").simulate(t_final=10**400)', InputError, r"t_final must be a finite number > 0, got an integer"),
    ('load("pendulum").simulate(u=[10**400])', InputError, r"^u must be .*integer beyond float64"),
    ('load("pendulum").simulate(t0=10**400)', InputError, r"t0 must be a finite number, got an integer"),
    # MuJoCo's compile errors, in terms of the parameters
    ('load("pendulum", M=1e-20)', ParameterError,
     r"cannot build the model with parameter M = 1e-20 kg \(bob mass\): .*mjMINVAL"),
    ('load("pendulum", l=1e-20)', ParameterError, r"cannot build the model with parameter l = 1e-20 m \(rod length\)"),
    # time grids that cannot resolve a step, runs that cannot fit
    ('load("exponential").simulate(t0=1e20, t_final=1)', InputError, r"t0 \(1e\+20 s\) .* too large for steps of dt"),
    ('load("pendulum").simulate(t_final=1e9)', InputError,
     r"1e\+11 steps and about .* GB of memory, above the cap of 4 GB"),
    ('load("pendulum").simulate(t_final=1, dt=1e-9)', InputError, r"1e\+09 steps and about .* GB of memory"),
    # numerical instability
    ('load("stepper").simulate(t_final=0.03, dt=0.003, u=[12, 0])', SimulationError,
     r"largest stable step there is 0.002785 s"),
    ('load("stepper").simulate(t_final=0.03, dt=0.01, u=[12, 0])', SimulationError,
     r"largest stable step there is 0.002785 s"),
    ('load("mass_spring_damper").simulate(dt=0.5, t_final=3.0)', SimulationError,
     r"largest stable step there is 0.2951 s"),
    # scipy runs that would hang or overflow
    ('load("first_order", a=100).simulate()', SimulationError, r"x = 1\.\d+e\+150 is beyond the state limit 1e\+150"),
    ('load("lotka_volterra").simulate(x0=[1e200, 1e200])', SimulationError, r"x1 = 1e\+200 is beyond the state limit"),
    ('load("logistic").simulate(x0=[1e308])', SimulationError, r"x = 1e\+308 is beyond the state limit"),
    ('load("competing_species").simulate(x0=[1e300, 0.5])', SimulationError, r"x1 = 1e\+300 is beyond the state limit"),
    ('load("two_tank").simulate(u=[1e300])', SimulationError, r"evaluated f 2000 times in a row without getting past"),
    ('load("exponential", r=200).simulate()', SimulationError, r"is not finite|beyond the state limit"),
    ('load("pendulum", g=1e12).reference(t_final=1)', SimulationError, r"too stiff for DOP853"),
    ('load("two_tank").simulate(x0=[-1.0, 0.0])', InputError, r"x0 must be >= 0 \(water levels in m\)"),
    # output files
    ('load("pendulum").simulate(t_final=0.1).save("no/such/folder/run.csv")', OutputError, r"'no/such/folder/run.csv'"),
    ('load("pendulum").simulate(t_final=0.1).save("run.txt")', InputError, r"must end in .csv or .npz"),
    # reading a file back (the files are made by the helpers below, in a fresh temporary folder)
    ('Trajectory.load("missing.npz")', InputError, r"^trajectory file 'missing.npz' does not exist$"),
    ('Trajectory.load("run.txt")', InputError, r"^trajectory file 'run.txt' must end in .csv or .npz$"),
    ('Trajectory.load(truncated("run.npz"))', InputError,
     r"^trajectory file 'run.npz' is truncated or corrupted \(not a whole NPZ archive"),
    ('Trajectory.load(corrupted("run.npz"))', InputError,
     r"^trajectory file 'run.npz' is corrupted: the bytes of its array 'x' fail their CRC-32 check$"),
    ('Trajectory.load(not_an_archive("run.npz"))', InputError,
     r"^trajectory file 'run.npz' is not an NPZ archive \(it does not start with the ZIP signature PK\)"),
    ('Trajectory.load(with_a_bad_row("run.csv"))', InputError,
     r"^trajectory file 'run.csv': line 4, column 2: 'oops' is not a number$"),
    ('Trajectory.load(with_a_short_row("run.csv"))', InputError,
     r"^trajectory file 'run.csv': line 4 has 3 fields, not the 4 of the header$"),
    ('Trajectory.load(without_its_sidecar("run.csv"))', InputError,
     r"^trajectory file 'run.csv': its metadata file 'run.csv.json' is missing"),
    ('Trajectory.load(with_a_sidecar_not_json("run.csv"))', InputError,
     r"^trajectory file 'run.csv': its metadata file 'run.csv.json' is not JSON: Expecting"),
    # smaller edges
    ('load("pendulum").simulate(u=lambda t: [0.0])', InputError, r"u must be a callable u\(t, x\)"),
    ('load("logistic").simulate(u=[1.0])', InputError, r"logistic has no inputs; u must be None"),
    ('load("pendulum").linearize([0, 0], u=[1, 2])', InputError, r"u must have shape \(1,\) for the inputs \('u',\)"),
]


def _saved(name):
    return dynmodels.load("pendulum").simulate(t_final=0.1).save(name)


def _truncated(name):
    data = _saved(name).read_bytes()
    Path(name).write_bytes(data[:len(data) // 2])
    return name


def _corrupted(name):
    path = _saved(name)
    data = bytearray(path.read_bytes())
    at = data.index(b"x.npy") + 200  # inside the array x's bytes, past its member and .npy headers
    data[at:at + 8] = b"\x00" * 8 if data[at:at + 8] != b"\x00" * 8 else b"\xff" * 8
    path.write_bytes(bytes(data))
    return name


def _not_an_archive(name):
    Path(name).write_text("t,theta\n0.0,1.0\n")
    return name


def _edited_row(name, edit):
    lines = _saved(name).read_text().splitlines()
    lines[3] = edit(lines[3])  # line 4 of the file: the third sample
    Path(name).write_text("\n".join(lines) + "\n")
    return name


def _without_its_sidecar(name):
    os.unlink(str(_saved(name)) + ".json")
    return name


def _with_a_sidecar_not_json(name):
    Path(str(_saved(name)) + ".json").write_text("{plant: pendulum}")
    return name


NAMESPACE = {"load": dynmodels.load, "np": np, "Trajectory": dynmodels.Trajectory, "truncated": _truncated,
             "corrupted": _corrupted, "not_an_archive": _not_an_archive,
             "with_a_bad_row": lambda n: _edited_row(n, lambda line: line.replace(line.split(",")[1], "oops")),
             "with_a_short_row": lambda n: _edited_row(n, lambda line: line.rsplit(",", 1)[0]),
             "without_its_sidecar": _without_its_sidecar, "with_a_sidecar_not_json": _with_a_sidecar_not_json}


def _run(code):
    """Run a case in a fresh temporary folder: the files it makes or names are relative to it, so that the
    messages (and docs/errors.md) are the same everywhere."""
    with tempfile.TemporaryDirectory() as folder, contextlib.chdir(folder):
        return eval(code, dict(NAMESPACE))


@pytest.mark.parametrize("code, error, pattern", CASES, ids=[c[0] for c in CASES])
def test_bad_input_gets_its_error(code, error, pattern):
    with pytest.raises(error, match=pattern):
        _run(code)


def _table() -> str:
    lines = ["# Bad inputs and what they get", "",
             "Generated from `tests/test_reliability.py` (`make docs`); every row is a test. Each error is a",
             "`dynmodels.DynmodelsError` whose message names the field and what was expected.", "",
             "Each row runs in an empty folder. In the rows that read a file back, `truncated(NAME)`,",
             "`corrupted(NAME)`, `with_a_bad_row(NAME)` and the like save a 0.1 s pendulum run as NAME",
             "(a CSV with its sidecar NAME.json) and then damage it as they say.", "",
             "| call | error | message |", "| --- | --- | --- |"]
    for code, error, _ in CASES:
        try:
            _run(code)
            message = "(no error)"
        except DynmodelsError as err:
            message = str(err)
        message = message.replace("|", "\\|").replace("\n", " ")
        lines.append(f"| `{code}` | `{error.__name__}` | {message} |")
    return "\n".join(lines) + "\n"


def test_docs_table_is_current():
    table = _table()
    if os.environ.get("DYNMODELS_WRITE_DOCS"):
        DOCS.parent.mkdir(exist_ok=True)
        tmp = DOCS.with_suffix(".tmp")
        tmp.write_text(table)
        tmp.replace(DOCS)
    assert DOCS.read_text() == table, "docs/errors.md is stale: run `make docs`"


def test_light_point_masses_work():
    for name, params in (("pendulum", {"M": 0.002}), ("cartpole", {"m": 0.001})):
        p = dynmodels.load(name, **params)
        run = p.simulate(t_final=100 * p.dt)
        assert np.isfinite(run.x).all()
        result = check.derivatives(p)  # the stand-in's floor inertia keeps MuJoCo on the book's f
        assert result.passed, result


@pytest.mark.parametrize("t_final", [0.0123, 0.004, 1.0 + 1e-7])
def test_any_positive_t_final_ends_exactly_there(t_final):
    p = dynmodels.load("pendulum")  # dt = 0.01
    run, ref = p.simulate(t_final=t_final), p.reference(t_final=t_final)
    assert run.t[-1] == t_final and ref.t[-1] == t_final
    assert np.all(np.diff(run.t) <= p.dt * (1 + 1e-12))
    np.testing.assert_allclose(run.x, ref.x, rtol=0, atol=1e-7)  # the trajectory check's accuracy
    feedback = p.simulate(t_final=t_final, u=lambda t, x: [0.0])
    np.testing.assert_array_equal(feedback.x, run.x)


def test_semigroup_through_a_shortened_step():
    p = dynmodels.load("pendulum")
    whole = p.simulate(t_final=0.5)
    first = p.simulate(t_final=0.3)
    second = p.simulate(x0=first.x[-1], t_final=0.2, t0=first.t[-1])
    np.testing.assert_allclose(second.x[-1], whole.x[-1], rtol=0, atol=1e-13)


def test_identity_is_exact_on_every_path(name):
    p = dynmodels.load(name)
    x0 = check.spec(p).x0() + 1e-3 * np.arange(1, len(p.states) + 1) / 7  # a state whose bits a map would touch
    p.check_state(x0)
    for u in (None, lambda t, x: np.zeros(len(p.inputs))) if p.inputs else (None,):
        np.testing.assert_array_equal(p.simulate(x0=x0, t_final=3 * p.dt, u=u).x[0], x0)
    np.testing.assert_array_equal(p.reference(x0=x0, t_final=3 * p.dt).x[0], x0)


def test_plants_pickle_and_deep_copy(name):
    p = dynmodels.load(name, *(sorted(dynmodels.plants.plant_class(name).presets)[:1]))
    run = p.simulate()
    for q in (pickle.loads(pickle.dumps(p)), copy.deepcopy(p)):
        assert type(q) is type(p) and dict(q.params) == dict(p.params) and q.preset == p.preset
        np.testing.assert_array_equal(q.simulate().x, run.x)


def _final_state(plant):
    return plant.simulate(t_final=50 * plant.dt).x[-1]


@pytest.mark.parametrize("method", ["spawn", "fork"])
def test_multiprocessing_pool_maps_over_plants(method):
    plants = [dynmodels.load(n) for n in ("pendulum", "stepper", "vehicle", "governor", "logistic")]
    with multiprocessing.get_context(method).Pool(2) as pool:
        finals = pool.map(_final_state, plants)
    for p, x in zip(plants, finals):
        np.testing.assert_array_equal(x, _final_state(p))


def test_ss_outputs_takes_one_name():
    sys = dynmodels.load("pendulum").ss([0, 0], outputs="theta")
    assert sys.noutputs == 1 and sys.output_labels == ["theta"]
