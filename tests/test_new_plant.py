"""A plant is two files (issue 20, part 5): on a copy of the checkout with two plants added and nothing else
edited, the registry's generated pages are renewed as `make test` renews them (`make generated`), and the
generic tests pass over the registry there.

The two plants: ``pendulum_copy``, the pendulum's module and MJCF file under a new name (a MuJoCo plant with
no dm_control domain and no video in the committed gallery), and ``verhulst``, a plant from outside the book
(Strogatz's logistic equation: the docstring template's other form, with ``citation``), integrated by scipy.
What is not made yet for them is listed, not failed: their gallery, README and domain tests are skipped
with the command or edit that makes it. The copy imports its own source (the editable install's finder is
left out of every process there by a ``sitecustomize``); the C plugin library is the installed one, which
``dynmodels.plugins.library_path`` finds through the install record.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

VERHULST = '''"""Logistic population growth, Strogatz, *Nonlinear Dynamics and Chaos*, Section 2.3.

Equations
A plant from outside the book (tests/test_new_plant.py adds it to a copy of the package): Strogatz's
logistic equation for a population N with growth rate r and carrying capacity K, and its solution:

    N_dot = r N (1 - N/K),    N(t) = K N0 / (N0 + (K - N0) e^{-r t})

In the form x_dot = x g(x) of dynmodels.population, g(N) = r (1 - N/K) (``growth``).

Parameters
    r = 1 1/s: growth rate; chosen: a unit rate
    K = 1: carrying capacity; chosen: the population in units of K

Simulation
``simulate`` integrates in log coordinates (dynmodels.population) with scipy LSODA (rtol 1e-10,
atol 1e-12) over 10 s; the reference is the closed form (``exact_step``).

Checks
Only the generic trajectory check (1e-6) against the closed form, from N0 = 0.1. The state box, 2 K,
serves the soak and fuzz tests (``sample`` draws N in [0, 2 K]: a population is >= 0).
"""

import numpy as np

from ..params import Param
from ..population import Population, PopulationCheck


class Verhulst(Population):
    """Logistic population growth: Strogatz, *Nonlinear Dynamics and Chaos*, Section 2.3 (not Zak's book).

    Its equations, parameters, simulation and checks: the docstring of ``dynmodels.plants.verhulst``."""
    citation = "Strogatz, *Nonlinear Dynamics and Chaos*"
    name = "verhulst"
    title = "logistic population growth"
    section = "Section 2.3"
    equations = "N_dot = r N (1 - N/K)"
    states = ("N",)
    inputs = ()
    conventions = {"N": ("1", "the population in units of K; 0 none (it stays 0); never negative")}
    parameters = (
        Param("r", 1.0, "1/s", "growth rate", source="chosen: a unit rate"),
        Param("K", 1.0, "1", "carrying capacity", source="chosen: the population in units of K"),
    )
    default_x0 = (0.1,)
    t_final = 10.0

    def growth(self, x):
        r, K = self.params["r"], self.params["K"]
        return r * (1.0 - x / K)  # Section 2.3: N_dot = r N (1 - N/K)

    def exact_step(self, x, u, h):
        r, K = self.params["r"], self.params["K"]
        return K * x / (x + (K - x) * np.exp(-r * h))


class VerhulstCheck(PopulationCheck):
    """How the cross-check exercises the verhulst plant (dynmodels.checkspec)."""

    plant_class = Verhulst
    state_box = (2.0,)
'''

# The editable install's finder would import the checkout's dynmodels: every process of the copy drops it.
SITECUSTOMIZE = '''import sys
sys.meta_path[:] = [f for f in sys.meta_path if "skbc" not in repr(f).lower() and "editable" not in repr(f).lower()]
'''

NEW = ("pendulum_copy", "verhulst")
# The generic tests over the registry: the docstring template and the generated pages and the README (every
# plant, a few seconds), the cross-check, the MJCF and the CLI's description of the new plants, the suite's
# and the gallery's listings, and the import layers (a new plant module fits its pattern).
PER_PLANT = ["tests/test_crosscheck.py::test_trajectory_matches_the_book[{}]",
             "tests/test_api.py::test_plant_attributes[{}]",
             "tests/test_conventions.py::test_every_plant_class_has_its_own_docstring[{}]",
             "tests/test_cli.py::test_info_json_is_the_registry[{}]",
             "tests/test_cli.py::test_info_text_shows_everything_aligned[{}]",
             "tests/test_tour.py::test_the_committed_gallery_shows[{}]"]
TESTS = ["tests/test_docstrings.py", "tests/test_docs.py", "tests/test_layers.py::test_every_module_has_a_layer",
         "tests/test_crosscheck.py::test_derivatives_match_the_book[pendulum_copy]",
         "tests/test_mjcf.py::test_raw_mjcf_compiles_to_the_default_plant[pendulum_copy]",
         "tests/test_mjcf.py::test_top_level_element_order[pendulum_copy]",
         "tests/test_conventions.py::test_every_plant_with_inputs_has_a_sign_test[pendulum_copy]",
         "tests/test_conventions.py::test_every_mujoco_plant_is_in_the_geometry_test[pendulum_copy]",
         "tests/test_suite.py::test_every_mujoco_plant_has_a_domain_or_is_listed_without_one",
         "tests/test_suite.py::test_every_domain_and_exemption_is_a_registered_mujoco_plant",
         "tests/test_tour.py::test_the_committed_gallery_has_only_registered_plants_and_is_what_the_tour_writes",
         *(test.format(name) for test in PER_PLANT for name in NEW)]


def _checkout_files() -> list[str]:
    """The checkout's files as the working tree has them: tracked, and untracked but not ignored."""
    try:
        done = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                              capture_output=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: the copy is made from git's list of the checkout's files")
    return [f for f in done.stdout.decode().split("\0") if f and (ROOT / f).is_file()]


@pytest.fixture(scope="module")
def copy(tmp_path_factory):
    """A copy of the checkout with the two plants added: (its root, the environment its processes run in)."""
    base = tmp_path_factory.mktemp("new_plant")
    src = base / "src"
    for name in _checkout_files():
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, src / name)
    pendulum = (ROOT / "dynmodels" / "plants" / "pendulum.py").read_text()
    renamed = pendulum.replace('name = "pendulum"', 'name = "pendulum_copy"')
    assert renamed != pendulum, "the pendulum's module no longer says name = \"pendulum\": rename it another way"
    # a rename inside the two files: the module's paths and the MJCF's model name follow the file names
    renamed = renamed.replace("mjcf/pendulum.xml", "mjcf/pendulum_copy.xml").replace(
        "``dynmodels.plants.pendulum``", "``dynmodels.plants.pendulum_copy``")
    (src / "dynmodels" / "plants" / "pendulum_copy.py").write_text(renamed)
    xml = (ROOT / "mjcf" / "pendulum.xml").read_text()
    assert '<mujoco model="pendulum">' in xml, "the pendulum's MJCF names its model another way: rename it so"
    (src / "mjcf" / "pendulum_copy.xml").write_text(xml.replace('<mujoco model="pendulum">',
                                                                '<mujoco model="pendulum_copy">'))
    (src / "dynmodels" / "plants" / "verhulst.py").write_text(VERHULST)
    boot = base / "boot"
    boot.mkdir()
    (boot / "sitecustomize.py").write_text(SITECUSTOMIZE)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(boot), str(src)]), "PYTHONDONTWRITEBYTECODE": "1"}
    return src, env


def _run(command, src, env, timeout=300) -> subprocess.CompletedProcess:
    return subprocess.run(command, cwd=src, env=env, capture_output=True, text=True, timeout=timeout)


def test_the_copy_imports_its_own_source_with_the_two_plants(copy):
    src, env = copy
    done = _run([sys.executable, "-c", "import dynmodels; print(dynmodels.__file__); print(*dynmodels.names())"],
                src, env)
    assert done.returncode == 0, done.stderr
    where, names = done.stdout.splitlines()
    assert Path(where) == src / "dynmodels" / "__init__.py"
    assert set(NEW) <= set(names.split()) and len(names.split()) == len(set(names.split()))


def test_two_files_pass_the_generic_tests_with_nothing_else_edited(copy):
    src, env = copy
    # what `make test` does before pytest: the registry's pages renewed (the Makefile's own recipe)
    done = _run(["make", "-s", "generated", f"BIN={Path(sys.executable).parent}", "-o", ".venv/.installed"], src, env)
    assert done.returncode == 0, done.stdout + done.stderr
    plants_md = (src / "docs" / "plants.md").read_text()
    assert all(f"## `{name}`" in plants_md for name in NEW)
    assert "**dm_control tasks**: none (no domain module dynmodels/suite/<plant>.py yet)." in plants_md
    assert "`verhulst` | `N` | state" in (src / "docs" / "conventions.md").read_text()

    done = _run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs", *TESTS], src, env, 600)
    out = done.stdout + done.stderr
    assert done.returncode == 0, out[-8000:]
    skipped = re.findall(r"^SKIPPED \[\d+\] (.*)$", out, re.MULTILINE)
    for name in NEW:  # listed with what makes it, not failed
        assert any(f"no video yet: {name} has no row" in s for s in skipped), skipped
        assert any("not in the README yet" in s and f"{name!r}" in s for s in skipped), skipped
    assert any("no task yet: pendulum_copy has no dm_control domain" in s for s in skipped), skipped
    assert any("no sign test yet: pendulum_copy" in s for s in skipped), skipped
    assert any("no geometry test yet" in s and "pendulum_copy" in s for s in skipped), skipped
    assert not any("verhulst" in s and "no task yet" in s for s in skipped)  # scipy: no domain to have
