"""The Examples sections of the docstrings run as written: the API reference (docs/api.md) shows them, so a
reader may paste them. Every module of the package is run through doctest, in a temporary directory (some
examples write files); a module whose examples need an optional extra names its modules in ``REQUIRES``
and is skipped, saying so, where they are absent (CI installs every extra)."""

import doctest
import importlib
import importlib.util
import pkgutil

import pytest

import dynmodels

# the Python modules (the C plugin library is found by walk_packages too: it has no docstrings to run)
MODULES = sorted(m.name for m in pkgutil.walk_packages(dynmodels.__path__, "dynmodels.")
                 if importlib.util.find_spec(m.name).origin.endswith(".py"))


@pytest.mark.parametrize("name", ["dynmodels", *MODULES])
def test_the_docstring_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    module = importlib.import_module(name)
    for extra in getattr(module, "REQUIRES", ()):  # an optional part's modules (dynmodels.autodiff: JAX)
        pytest.importorskip(extra, reason=f"{name}'s examples need {extra}, an optional extra not installed here")
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, report=False,
                             verbose=False)
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} docstring examples failed " \
                               f"(python -m doctest -v on the module shows them)"
