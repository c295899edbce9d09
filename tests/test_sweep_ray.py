"""engine="ray": the sweep's chunks as Ray tasks on a local cluster of 2 workers give the local engine's
numbers bit for bit; errors in a worker come back as the DynmodelsError they are; no Ray, a clear message."""

import os
import sys

import numpy as np
import pytest
import ray

from dynmodels import DynmodelsError, InputError, ParameterError, SimulationError, cli, sweeps
from dynmodels.sweeps import sweep

GRID = {"l": [0.5, 1.0, 2.0], "M": [1.0, 3.0]}


@pytest.fixture(scope="module")
def cluster():
    """A local Ray instance of 2 CPUs (2 workers: at most 2 tasks at once) and a small object store; its
    workers import dynmodels as installed in this environment (the editable install of `make`)."""
    if ray.is_initialized():
        ray.shutdown()
    ray.init(num_cpus=2, object_store_memory=80 * 2**20, include_dashboard=False, log_to_driver=False,
             configure_logging=False)
    yield
    ray.shutdown()


def test_ray_gives_the_local_numbers_bit_for_bit(cluster):
    kwargs = dict(x0=np.array([[0.5, 0.0], [-1.0, 0.4]]), t_final=0.3, u=[0.2])
    local = sweep("pendulum", GRID, **kwargs)
    remote = sweep("pendulum", GRID, engine="ray", chunk=2, **kwargs)  # 3 tasks on 2 workers
    assert remote.identical(local)
    for name in local.variables:
        np.testing.assert_array_equal(remote[name].values, local[name].values)
    assert sweep("two_tank", {"R1": [5.0, 10.0, 20.0]}, x0=[1.0, 2.0], t_final=20.0, engine="ray").identical(
        sweep("two_tank", {"R1": [5.0, 10.0, 20.0]}, x0=[1.0, 2.0], t_final=20.0))


def test_errors_in_a_worker_come_back_as_themselves(cluster, tmp_path):
    with pytest.raises(SimulationError, match=r"grid point K=100000000\.0: .*stability limit") as err:
        sweep("mass_spring_damper", {"K": [100.0, 1e8]}, t_final=0.1, dt=0.002, engine="ray", chunk=1,
              out=tmp_path / "s.nc")
    assert err.value.state.shape == (2,) and err.value.time == 0.0
    assert os.listdir(tmp_path) == []
    with pytest.raises(ParameterError, match=r"grid point l=-1\.0"):  # before any task
        sweep("pendulum", {"l": [1.0, -1.0]}, engine="ray")
    with pytest.raises(InputError, match="Ray is already initialised"):
        sweep("pendulum", {"l": [1.0]}, t_final=0.05, engine="ray", ray_address="auto")


def test_cli_engine_ray(cluster, tmp_path, capsys):
    import xarray as xr

    out = tmp_path / "s.nc"
    assert cli.main(["sweep", "pendulum", "--grid", "l=0.5:2:3", "--t-final", "0.1", "--engine", "ray",
                     "--quiet", "--out", str(out)]) == 0
    assert "3 points x 1 run, 30 steps" in capsys.readouterr().out
    np.testing.assert_array_equal(xr.load_dataset(out)["theta"],
                                  sweep("pendulum", {"l": np.linspace(0.5, 2, 3)}, t_final=0.1)["theta"])


def test_missing_ray_says_how_to_install_it(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(DynmodelsError, match=r'engine=.ray. needs Ray, which is not installed: '
                                             r'pip install "dynmodels\[ray\]"'):
        sweep("pendulum", {"l": [1.0]}, engine="ray")
    assert cli.main(["sweep", "pendulum", "--grid", "l=1", "--engine", "ray", "--out", str(tmp_path / "s.nc")]) == 2
    assert 'pip install "dynmodels[ray]"' in capsys.readouterr().err
    assert os.listdir(tmp_path) == []
    assert sweep("pendulum", {"l": [1.0]}, t_final=0.05).sizes["time"] == 6  # the local engine needs no Ray


@pytest.mark.parametrize("address", [None, "ray://head:10001"])
def test_without_ray_init_the_sweep_calls_it(monkeypatch, address):
    """Not initialised: ray.init(address=ray_address), None starting a local instance (a stand-in for
    ray here, which stops at init: no second Ray instance is started)."""
    calls = []

    class Stop(Exception):
        pass

    class FakeRay:
        @staticmethod
        def is_initialized():
            return False

        @staticmethod
        def init(address=None):
            calls.append(address)
            raise Stop

    monkeypatch.setattr(sweeps, "ray_module", lambda: FakeRay)
    monkeypatch.setattr(sweeps, "run_points", lambda *a, **k: pytest.fail("ran before ray.init"))
    with pytest.raises(Stop):
        sweep("pendulum", {"l": [1.0]}, t_final=0.05, engine="ray", ray_address=address)
    assert calls == [address]
