"""dynmodels.sweep: a parameter grid run point by point into one xarray Dataset, bit for bit the single
runs; its netCDF file; the CLI; every bad input refused before any run, nothing half-written."""

import itertools
import os

import numpy as np
import pytest
import xarray as xr

import dynmodels
from dynmodels import InputError, ParameterError, SimulationError, UnknownPlantError, cli, sweeps
from dynmodels.sweeps import dataset_to_file, sweep

GRID = {"l": [0.5, 1.0, 2.0], "M": [1.0, 3.0]}
RUN = dict(x0=[0.5, -0.2], t_final=0.3, u=[0.4])


def _points(grid):
    return [dict(zip(grid, combo)) for combo in itertools.product(*grid.values())]


@pytest.fixture(scope="module")
def pendulum_sweep():
    return sweep("pendulum", GRID, **RUN)


def test_dims_coords_and_attrs(pendulum_sweep):
    ds = pendulum_sweep
    assert list(ds.dims) == ["l", "M", "time"]
    assert ds["theta"].dims == ("l", "M", "time") and ds["theta"].shape == (3, 2, 31)
    np.testing.assert_array_equal(ds["l"], GRID["l"])
    np.testing.assert_array_equal(ds["M"], GRID["M"])
    assert ds["l"].attrs["units"] == "m" and ds["M"].attrs["units"] == "kg" and ds["time"].attrs["units"] == "s"
    np.testing.assert_allclose(ds["time"], np.arange(31) * 0.01, rtol=0, atol=1e-15)
    assert set(ds.data_vars) == {"theta", "theta_dot", "u"}
    assert np.isnan(ds["u"][..., -1]).all() and (ds["u"][..., :-1] == 0.4).all()
    a = ds.attrs
    assert (a["plant"], a["source"], a["dt"], a["integrator"]) == ("pendulum", "mujoco", 0.01, "rk4")
    assert (a["t0"], a["t_final"], a["param_g"], a["dynmodels_version"]) == (0.0, 0.3, 10.0, dynmodels.__version__)
    assert "param_l" not in a and "param_M" not in a and "preset" not in a


def test_each_point_is_its_single_run_bit_for_bit(pendulum_sweep):
    for point in _points(GRID):
        expected = dynmodels.load("pendulum", **point).simulate(**RUN)
        at = pendulum_sweep.sel(point)
        np.testing.assert_array_equal(at["time"], expected.t)
        for i, s in enumerate(expected.states):
            np.testing.assert_array_equal(at[s], expected.x[:, i])
        np.testing.assert_array_equal(at["u"][:-1], expected.u[:, 0])
    # the points differ: a longer pendulum swings slower
    theta_end = pendulum_sweep["theta"].isel(time=-1, M=0).values
    assert theta_end[0] != theta_end[1] != theta_end[2]


def test_chunks_do_not_change_the_numbers(pendulum_sweep):
    assert sweep("pendulum", GRID, **RUN, chunk=1).identical(pendulum_sweep)
    assert sweep("pendulum", GRID, **RUN, chunk=4).identical(pendulum_sweep)


def test_batch_x0_adds_a_run_dimension():
    X0 = np.array([[0.5, 0.0], [-1.0, 0.3], [2.0, 0.0]])
    U = np.random.default_rng(0).normal(size=(3, 20, 1))
    ds = sweep("pendulum", {"l": [0.7, 1.4]}, x0=X0, t_final=0.2, u=U, preset=None)
    assert ds["theta_dot"].dims == ("l", "run", "time") and ds["theta_dot"].shape == (2, 3, 21)
    np.testing.assert_array_equal(ds["run"], [0, 1, 2])
    for l in (0.7, 1.4):
        plant = dynmodels.load("pendulum", l=l)
        for b in range(3):
            expected = plant.simulate(X0[b], 0.2, U[b])
            np.testing.assert_array_equal(ds["theta"].sel(l=l, run=b), expected["theta"])
            np.testing.assert_array_equal(ds["u"].sel(l=l, run=b)[:-1], U[b, :, 0])


def test_a_scipy_plants_batch_runs_row_by_row_as_its_single_runs():
    """A scipy plant's batch in a sweep is a loop of single runs (a stacked solve_ivp is not bit for bit)."""
    ds = sweep("two_tank", {"R1": [5.0, 10.0]}, x0=[[1.0, 2.0], [0.5, 0.1]], t_final=5.0)
    expected = dynmodels.load("two_tank", R1=10.0).simulate([0.5, 0.1], 5.0)
    np.testing.assert_array_equal(ds["h2"].sel(R1=10.0, run=1), expected["h2"])


def test_an_ode_plant_with_fixed_params_and_a_preset():
    grid = {"R1": [5.0, 10.0, 40.0]}
    ds = sweep("two_tank", grid, x0=[1.0, 2.0], t_final=30.0, u=[0.05], params={"D2": 4.0})
    assert (ds.attrs["source"], ds.attrs["integrator"], ds.attrs["rtol"]) == ("scipy", "LSODA", 1e-10)
    assert (ds.attrs["param_D2"], ds.attrs["param_R2"]) == (4.0, 20.0)
    for point in _points(grid):
        expected = dynmodels.load("two_tank", D2=4.0, **point).simulate([1.0, 2.0], 30.0, [0.05])
        np.testing.assert_array_equal(ds["h1"].sel(point), expected["h1"])
        np.testing.assert_array_equal(ds["h2"].sel(point), expected["h2"])
    # each point's own default x0 when none is given; a preset is recorded
    ds = sweep("cartpole", {"l": [0.5, 1.0]}, t_final=0.05, preset="frictionless")
    assert ds.attrs["preset"] == "frictionless" and ds.attrs["param_mu_c"] == 0.0
    expected = dynmodels.load("cartpole", "frictionless", l=1.0).simulate(t_final=0.05)
    np.testing.assert_array_equal(ds["theta"].sel(l=1.0), expected["theta"])


def test_signals_are_variables_too():
    ds = sweep("vehicle", {"v_x": [10.0, 20.0]}, t_final=0.02, u=[0.02, 0.0])
    expected = dynmodels.load("vehicle", v_x=20.0).simulate(t_final=0.02, u=[0.02, 0.0])
    assert set(expected.signals) <= set(ds.data_vars)
    for name, values in expected.signals.items():
        np.testing.assert_array_equal(ds[name].sel(v_x=20.0), values)


def test_file_round_trip(tmp_path, pendulum_sweep):
    path = dataset_to_file(pendulum_sweep, tmp_path / "sweep.nc")
    back = xr.load_dataset(path)
    for name in pendulum_sweep.variables:
        np.testing.assert_array_equal(back[name], pendulum_sweep[name])  # NaN == NaN here
        assert back[name].attrs == pendulum_sweep[name].attrs
    assert back.attrs == pendulum_sweep.attrs
    assert [f for f in os.listdir(tmp_path)] == ["sweep.nc"]  # no temporary file left
    ds = sweep("pendulum", {"l": [1.0]}, x0=[[0.1, 0.0], [0.2, 0.0]], t_final=0.05, out=tmp_path / "b.nc")
    np.testing.assert_array_equal(xr.load_dataset(tmp_path / "b.nc")["theta"], ds["theta"])


@pytest.mark.parametrize("stop, error, message", [
    (OSError(28, "No space left on device"), dynmodels.OutputError, "sweep.nc' could not be written: No space left"),
    (KeyboardInterrupt(), KeyboardInterrupt, None),  # Ctrl-C while writing
])
def test_a_failing_write_leaves_nothing(tmp_path, pendulum_sweep, monkeypatch, stop, error, message):
    def broken(self, path, *args, **kwargs):
        with open(path, "wb") as fh:
            fh.write(b"half")
        raise stop

    (tmp_path / "sweep.nc").write_bytes(b"old")
    monkeypatch.setattr(xr.Dataset, "to_netcdf", broken)
    with pytest.raises(error, match=message):
        dataset_to_file(pendulum_sweep, tmp_path / "sweep.nc")
    assert os.listdir(tmp_path) == ["sweep.nc"] and (tmp_path / "sweep.nc").read_bytes() == b"old"


def test_a_failing_point_names_it_and_writes_nothing(tmp_path):
    # a stiff spring at this step: the step check refuses the second point only
    with pytest.raises(SimulationError, match=r"grid point K=100000000\.0: .*stability limit") as err:
        sweep("mass_spring_damper", {"K": [100.0, 1e8]}, t_final=0.1, dt=0.002,
              out=tmp_path / "s.nc")
    assert err.value.state.shape == (2,)
    assert os.listdir(tmp_path) == []

@pytest.mark.parametrize("chunk", [1, 2])
def test_a_failing_run_of_a_batch_names_point_and_run(chunk):
    U = np.zeros((2, 50, 1))
    U[1, 20:] = 1e12  # run 1 only: a force beyond what the step can follow
    named = r"^grid point K=100\.0, run 1: mass_spring_damper: MuJoCo mjWARN_BADCTRL"
    with pytest.raises(SimulationError, match=named) as err:
        sweep("mass_spring_damper", {"K": [100.0, 400.0]}, x0=[0.0, 0.0], u=U, t_final=0.1, chunk=chunk)
    assert err.value.time == pytest.approx(0.04)


def test_cli_writes_the_file_and_a_summary(tmp_path, capsys):
    out = tmp_path / "s.nc"
    assert cli.main(["sweep", "pendulum", "--grid", "l=0.5:2:4", "--grid", "M=1,3", "--t-final", "0.2",
                     "--x0", "0.5,-0.2", "--u", "0.4", "--param", "g=9.81", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert f"wrote {out}: 8 points x 1 run, 160 steps in " in captured.out
    assert "8/8" in captured.err  # the progress bar
    back = xr.load_dataset(out)
    np.testing.assert_array_equal(back["l"], [0.5, 1.0, 1.5, 2.0])
    expected = sweep("pendulum", {"l": np.linspace(0.5, 2, 4), "M": [1, 3]}, x0=[0.5, -0.2], t_final=0.2,
                     u=[0.4], params={"g": 9.81})
    np.testing.assert_array_equal(back["theta"], expected["theta"])
    assert back.attrs["param_g"] == 9.81
    assert cli.main(["sweep", "pendulum", "--grid", "l=1", "--x0", "0.1,0;0.2,0;0.3,0", "--t-final", "0.05",
                     "--quiet", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "1 point x 3 runs, 15 steps" in captured.out and captured.err == ""
    assert xr.load_dataset(out)["theta"].shape == (1, 3, 6)


@pytest.mark.parametrize("argv, message", [
    (["--grid", "l"], "--grid must be NAME=A:B:N"),
    (["--grid", "l=0.5:2"], "must be two numbers and a count"),
    (["--grid", "l=0.5:2:1"], "N must be a whole number >= 2"),
    (["--grid", "l=0.5:2:2.5"], "N must be a whole number >= 2"),
    (["--grid", "l=0.5:inf:3"], "finite ends"),
    (["--grid", "l=1,x"], "--grid l must be numbers"),
    (["--grid", "l=1", "--grid", "l=2"], "'l' is given twice"),
    (["--grid", "m=1,2"], "unknown parameter 'm' in grid (did you mean 'M'?)"),
    (["--grid", "l=1,-2"], "grid point l=-2.0: pendulum: parameter 'l'"),
    (["--grid", "l=1", "--x0", "1,2,3"], "x0 must have shape (2,)"),
    (["--grid", "l=1", "--t-final", "-1"], "--t-final must be a finite number > 0"),
    (["--grid", "l=1", "--engine", "local", "--ray-address", "auto"], "ray_address must be a Ray address"),
    (["--grid", "l=1", "--chunk", "0"], "chunk must be a whole number >= 1"),
])
def test_cli_errors(tmp_path, capsys, argv, message):
    out = tmp_path / "s.nc"
    assert cli.main(["sweep", "pendulum", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dynmodels sweep: error: ") and message in err, err
    assert os.listdir(tmp_path) == []


def test_cli_refuses_a_bad_out_path_before_any_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sweeps, "run_points", _no_run)
    assert cli.main(["sweep", "pendulum", "--grid", "l=1,2", "--out", str(tmp_path / "s.csv")]) == 2
    assert "error: --out " in (err := capsys.readouterr().err) and "must end in .nc" in err
    assert cli.main(["sweep", "pendulum", "--grid", "l=1,2", "--out", str(tmp_path / "no" / "s.nc")]) == 2
    assert "does not exist" in capsys.readouterr().err


def _no_run(*args, **kwargs):
    raise AssertionError("a run started before the arguments were checked")


@pytest.mark.parametrize("kwargs, error, message", [
    (dict(grid={}), InputError, "grid must be a non-empty dict"),
    (dict(grid=[("l", [1.0])]), InputError, "grid must be a non-empty dict"),
    (dict(grid={"m": [1.0]}), ParameterError, "unknown parameter 'm' in grid (did you mean 'M'?)"),
    (dict(grid={"l": []}), InputError, "grid['l'] must hold at least one value"),
    (dict(grid={"l": 1.0}), InputError, "grid['l'] must be a list of numbers"),
    (dict(grid={"l": "1,2"}), InputError, "grid['l'] must be a list of numbers"),
    (dict(grid={"l": [1.0, "2"]}), InputError, "entry 1 is '2' (str)"),
    (dict(grid={"l": [1.0, True]}), InputError, "entry 1 is True (bool)"),
    (dict(grid={"l": [1.0, 2.0, 1.0]}), InputError, "must hold distinct values (each is a coordinate); 1.0 is"),
    (dict(grid={"l": [1.0, 10**400]}), InputError, "entry 1 is an integer beyond float64"),
    (dict(grid={"l": [1.0, 2.0], "M": [1.0, -3.0]}), ParameterError,
     "grid point l=1.0, M=-3.0: pendulum: parameter 'M' (bob mass) must be a finite number > 0 [kg], got -3.0"),
    (dict(grid={"l": [1.0, float("nan")]}), ParameterError, "grid point l=nan: "),
    (dict(grid={"l": [1.0]}, params={"l": 2.0}), InputError, "'l' is both in grid and in params"),
    (dict(grid={"l": [1.0]}, params={"g": -1.0}), ParameterError, "pendulum: parameter 'g'"),
    (dict(grid={"l": [1.0]}, params=[("g", 1.0)]), InputError, "params must be a dict"),
    (dict(grid={"l": [1.0]}, preset="nope"), ParameterError, "unknown preset 'nope'"),
    (dict(grid={"l": [1.0]}, u=lambda t, x: [0.0]), InputError, "a feedback u(t, x) cannot follow"),
    (dict(grid={"l": [1.0]}, x0=[1.0]), InputError, "x0 must have shape (2,)"),
    (dict(grid={"l": [1.0]}, x0=np.zeros((0, 2))), InputError, "a batch needs at least one run"),
    (dict(grid={"l": [1.0]}, u=np.zeros((3, 1))), InputError, "u (array) must have shape (1000, 1)"),
    (dict(grid={"l": [1.0]}, t_final=-1.0), InputError, "t_final must be a finite number > 0"),
    (dict(grid={"l": [1.0]}, dt=0.0), InputError, "dt must be a finite number > 0"),
    (dict(grid={"l": [1.0]}, integrator="rk5"), InputError, "integrator must be one of"),
    (dict(grid={"l": [1.0]}, engine="dask"), InputError, "engine must be one of 'local', 'ray'"),
    (dict(grid={"l": [1.0]}, ray_address="auto"), InputError, "ray_address must be a Ray address"),
    (dict(grid={"l": [1.0]}, chunk=0), InputError, "chunk must be a whole number >= 1"),
    (dict(grid={"l": [1.0]}, chunk=2.5), InputError, "chunk must be a whole number >= 1"),
    (dict(grid={"l": [1.0, 2.0]}, t_final=1e6, dt=1e-3), InputError, "above the cap"),
    (dict(grid={"l": [1.0]}, out="s.csv"), dynmodels.OutputError, "must end in .nc"),
    (dict(grid={"l": [1.0]}, out="/nonexistent/s.nc"), dynmodels.OutputError, "does not exist"),
])
def test_bad_inputs_are_refused_before_any_run(monkeypatch, kwargs, error, message):
    monkeypatch.setattr(sweeps, "run_points", _no_run)
    with pytest.raises(error) as err:
        sweep("pendulum", **kwargs)
    assert message in str(err.value)


def test_other_bad_inputs(monkeypatch):
    monkeypatch.setattr(sweeps, "run_points", _no_run)
    with pytest.raises(UnknownPlantError, match="did you mean 'pendulum'"):
        sweep("pendulm", {"l": [1.0]})
    with pytest.raises(InputError, match="two_tank is integrated by scipy; integrator applies to MuJoCo"):
        sweep("two_tank", {"R1": [1.0]}, integrator="rk4")


def test_a_step_that_differs_between_points_needs_dt(monkeypatch, tmp_path):
    # no plant's parameters change its step: pretend first_order's did
    cls = dynmodels.plants.plant_class("first_order")
    monkeypatch.setattr(cls, "dt", property(lambda self: 0.01 if self.params["a"] < 0 else 0.02), raising=False)
    monkeypatch.setattr(sweeps, "run_points", _no_run)
    with pytest.raises(InputError, match=r"dt: grid point a=1\.0 has the default step 0\.02 s, the first point "
                                         r"0\.01 s; pass dt"):
        sweep("first_order", {"a": [-1.0, -0.5, 1.0]}, t_final=1.0)
    monkeypatch.undo()
    # a MuJoCo plant's step is its compiled model's: checked as each chunk is built, before it runs
    mcls = dynmodels.plants.plant_class("pendulum")
    monkeypatch.setattr(mcls, "dt", property(lambda self: 0.01 if self.params["l"] < 1.5 else 0.005))
    with pytest.raises(InputError, match=r"dt: grid point l=2\.0 has the default step 0\.005 s"):
        sweep("pendulum", {"l": [1.0, 2.0]}, t_final=0.05, chunk=1, out=tmp_path / "s.nc")
    assert os.listdir(tmp_path) == []
    ds = sweep("pendulum", {"l": [1.0, 2.0]}, t_final=0.05, dt=0.01)  # dt given: one step for all
    assert ds.sizes["time"] == 6
