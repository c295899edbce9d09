"""A plain, non-editable install carries the MJCF files and the shipped data: build the wheel, install it
into a folder of its own and load every plant and the records from there, outside the source tree.
(.ci/run also does a full `pip install .` into a fresh venv: `make install-check`.)"""

import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import dynmodels
from dynmodels.plugins import BUILT_FOR

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_ships_the_mjcf_and_loads_every_plant(tmp_path):
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(ROOT)],
                   check=True, capture_output=True)
    (wheel,) = wheels.glob("dynmodels-*.whl")
    files = set(zipfile.ZipFile(wheel).namelist())
    for name in dynmodels.names():
        if issubclass(dynmodels.plants.plant_class(name), dynmodels.MujocoPlant):
            assert f"dynmodels/mjcf/{name}.xml" in files
    for data in (ROOT / "dynmodels" / "data").iterdir():  # the shipped records, byte for byte, with their licence
        assert zipfile.ZipFile(wheel).read(f"dynmodels/data/{data.name}") == data.read_bytes(), data.name

    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target),
                    str(wheel)], check=True, capture_output=True)
    script = ("import dynmodels, sys\n"
              "assert dynmodels.__file__.startswith(sys.argv[1]), dynmodels.__file__\n"
              "for n in dynmodels.names():\n"
              "    p = dynmodels.load(n); p.simulate(t_final=10 * p.dt)\n"
              "from dynmodels import datasets\n"
              "assert datasets.__file__.startswith(sys.argv[1]), datasets.__file__\n"
              "est, val = datasets.cascaded_tanks()\n"
              "assert est.y.shape == (1024, 1) and float(val.y[-1, 0]) == 3.7179\n"
              "print(len(dynmodels.names()))\n")
    # -S: no site processing, so the editable install's import hook (a .pth file) stays out; the
    # dependencies come from this environment's site-packages, after the installed wheel.
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(target), sysconfig.get_paths()["purelib"]])}
    done = subprocess.run([sys.executable, "-S", "-c", script, str(target)], cwd=tmp_path, env=env,
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == str(len(dynmodels.names()))


def _declared_distributions(*extras: str) -> set[str]:
    import re
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    specs, todo, seen = list(project["dependencies"]), list(extras), set()
    while todo:  # an extra may name others: test = ["dynmodels[docs,ray]", ...]
        extra = todo.pop()
        for spec in project["optional-dependencies"][extra] if extra not in seen else ():
            if spec.startswith("dynmodels["):
                todo += spec[len("dynmodels["):spec.index("]")].split(",")
            else:
                specs.append(spec)
        seen.add(extra)
    return {re.split(r"[<>=!~\[; ]", s, maxsplit=1)[0].lower().replace("_", "-") for s in specs}


def _extras() -> tuple[str, ...]:
    import tomllib

    return tuple(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"])


def _third_party_imports(folder: Path, nested: bool | None = None) -> set[str]:
    """The top-level names of the third-party modules imported in ``folder``; ``nested`` True: only the
    imports inside a function (run where they are used), False: only those at a module's top level."""
    import ast

    names = set()
    for path in folder.rglob("*.py"):
        tree = ast.parse(path.read_text())
        top = set(map(id, tree.body))
        for node in ast.walk(tree):
            if nested is not None and (id(node) not in top) != nested:
                continue
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    own = {p.stem for p in folder.rglob("*.py")}  # the folder's own modules (tests/_browser.py)
    return {n for n in names if n not in sys.stdlib_module_names and n not in {"dynmodels", "tests", *own}}


def test_every_imported_package_is_declared():
    """Each third-party module that dynmodels imports comes from a distribution in pyproject.toml's
    dependencies, or, for an import inside a function (where an optional part is used: Ray), from one of
    its extras; the tests' also from the ``test`` extra: nothing arrives only through another package."""
    from importlib.metadata import packages_distributions

    owners = packages_distributions()
    checks = ((ROOT / "dynmodels", False, _declared_distributions()),
              (ROOT / "dynmodels", True, _declared_distributions(*_extras())),
              (ROOT / "tests", None, _declared_distributions("test")))
    for folder, nested, declared in checks:
        for module in sorted(_third_party_imports(folder, nested)):
            dists = {d.lower().replace("_", "-") for d in owners.get(module, [])}
            source = sorted(dists) or "no installed distribution"
            where = {False: "at module level ", True: "inside a function ", None: ""}[nested]
            assert dists & declared, (f"{folder.name}/ imports {module!r} {where}(from {source}), undeclared in "
                                      f"pyproject.toml" + (" (an optional extra is for imports inside functions)"
                                                           if nested is False else ""))


def test_the_core_needs_no_extra():
    """What dynmodels imports at module level is a core dependency: the optional extras (Ray) are imported
    only where they are used, so `pip install dynmodels` without extras imports every module."""
    core = _declared_distributions()
    from importlib.metadata import packages_distributions

    owners = packages_distributions()
    for extra in set(_extras()) - {"test"}:
        only_extra = _declared_distributions(extra) - core
        for module in _third_party_imports(ROOT / "dynmodels", nested=False):
            dists = {d.lower().replace("_", "-") for d in owners.get(module, [])}
            # a package a core distribution installs is core though an extra adds to it (mujoco-mjx puts
            # mujoco.mjx into mujoco): `make install-check` imports every module without the extras
            assert dists & core or not dists & only_extra, module


def _lock(name: str) -> dict[str, str]:
    lines = (ROOT / name).read_text().splitlines()
    pins = dict(line.split("==") for line in lines if line and not line.startswith("#"))
    return {k.lower().replace("_", "-"): v for k, v in pins.items()}


def test_the_runtime_lock_is_the_core_and_the_dev_lock_adds_to_it():
    """requirements.lock holds no test, docs or Ray tool (`make install` is a library's install), and
    requirements-dev.lock pins every runtime package at the runtime lock's version."""
    runtime, dev = _lock("requirements.lock"), _lock("requirements-dev.lock")
    assert runtime["mujoco"] == dev["mujoco"] == BUILT_FOR  # the version the C plugins are built for
    assert not {"ray", "playwright", "hypothesis", "ruff", "pytest", "mkdocs", "ipykernel"} & set(runtime)
    assert {name: dev.get(name) for name in runtime} == runtime
    assert _declared_distributions() <= set(runtime)
    assert _declared_distributions(*_extras()) - {"dynmodels"} <= set(dev)
