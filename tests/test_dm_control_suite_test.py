"""dm_control's own suite test (dm_control/suite/suite_test.py, as the installed wheel ships it) run on
dynmodels.suite: the file is copied at collection time with only its ``from dm_control import suite`` line
pointed at ``dynmodels.suite``, and its test case is collected here, every parameterised check a test. A
second copy points that line at tests/_robust_suite.py: every task with its parameters randomised +-20 %
and noise on its observations and actions (``RobustSuiteTest``)."""

import importlib.util
import pathlib
import tempfile

import dm_control

import dynmodels  # noqa: F401  (first: it selects headless rendering for dm_control)

ORIGINAL = "from dm_control import suite"
REPLACEMENT = "from dynmodels import suite"
ROBUST = "import _robust_suite as suite"


def _copy_of_dm_controls_suite_test(replacement: str = REPLACEMENT, name: str = "dm_control_suite_test_on_dynmodels"):
    source = pathlib.Path(dm_control.__file__).parent / "suite" / "suite_test.py"
    text = source.read_text()
    lines = text.splitlines(keepends=True)
    hits = [i for i, line in enumerate(lines) if line.strip() == ORIGINAL]
    assert len(hits) == 1, f"{source}: expected one line {ORIGINAL!r}, found {len(hits)}"
    lines[hits[0]] = lines[hits[0]].replace(ORIGINAL, replacement)
    folder = pathlib.Path(tempfile.mkdtemp(prefix="dynmodels_suite_test_"))
    copy = folder / "suite_test.py"
    copy.write_text("".join(lines))
    changed = [a for a, b in zip(text.splitlines(), copy.read_text().splitlines()) if a != b]
    assert changed == [ORIGINAL], changed  # nothing else in dm_control's test is touched
    spec = importlib.util.spec_from_file_location(name, copy)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_module = _copy_of_dm_controls_suite_test()
SuiteTest = _module.SuiteTest  # collected by pytest: dm_control's checks, unchanged
RobustSuiteTest = _copy_of_dm_controls_suite_test(ROBUST, "dm_control_suite_test_on_robust_tasks").SuiteTest
