import functools

import pytest

import dynmodels
from dynmodels import check


@functools.cache
def cross_check(name):
    """One cross-check per plant per session, shared by the tests that read it."""
    return {r.check: r for r in check.cross_check(dynmodels.load(name))}


MUJOCO = tuple(n for n in dynmodels.names() if issubclass(dynmodels.plants.plant_class(n), dynmodels.MujocoPlant))


@pytest.fixture(params=dynmodels.names())
def name(request):
    """Every plant."""
    return request.param


@pytest.fixture(params=MUJOCO)
def mujoco_name(request):
    """Every plant simulated by MuJoCo."""
    return request.param


@pytest.fixture
def no_plant_is_loaded(monkeypatch):
    """Argument checks come first: loading a plant (compiling its model) fails the test."""
    def refuse(*args, **kwargs):
        raise AssertionError("a plant was loaded before the arguments were checked")
    monkeypatch.setattr(dynmodels, "load", refuse)
    monkeypatch.setattr(dynmodels.plants, "load", refuse)  # what the suite calls


@pytest.fixture(scope="session")
def site(tmp_path_factory):
    """The documentation site, built once per session with mkdocs.yml as `make docs` builds it (the tutorial
    notebooks executed): (folder, the finished build process, files the build left in docs/tutorials)."""
    from pathlib import Path

    from _site import build

    root = Path(__file__).resolve().parents[1]
    tutorials = root / "docs" / "tutorials"
    before = {p.name for p in tutorials.iterdir()}
    folder = tmp_path_factory.mktemp("site")
    done, seconds = build(root / "mkdocs.yml", folder)
    print(f"\nmkdocs build --strict: {seconds:.1f} s, exit status {done.returncode}")
    return folder, done, sorted({p.name for p in tutorials.iterdir()} - before)


# The test files that open the docs site (the ``site`` fixture: built once a session, the tutorials executed,
# minutes): under pytest-xdist they run on one worker, so that it is built once (pytest_xdist_make_scheduler).
SITE_FILES = ("tests/test_site.py", "tests/test_tutorials.py")


def pytest_collection_modifyitems(config, items):
    """A test that opens the docs site lives in one of SITE_FILES: else, under xdist, a second worker would
    build the site again."""
    stray = [item.nodeid for item in items
             if "site" in getattr(item, "fixturenames", ()) and item.nodeid.split("::")[0] not in SITE_FILES]
    if stray:
        raise pytest.UsageError(f"tests that open the docs site outside {SITE_FILES}: {stray}; add their file to "
                                f"tests/conftest.py's SITE_FILES")


@pytest.hookimpl(optionalhook=True)  # pytest-xdist's hook: only where it is installed (make test runs -n 2)
def pytest_xdist_make_scheduler(config, log):
    """Each test file runs whole on one worker (its module fixtures built once), and SITE_FILES together on
    one (the site built once): xdist's loadscope, with the site's files one scope."""
    from xdist.scheduler import LoadScopeScheduling

    class ByFile(LoadScopeScheduling):
        def _split_scope(self, nodeid):
            path = nodeid.split("::")[0]
            return "docs site" if path in SITE_FILES else path

    return ByFile(config, log)
