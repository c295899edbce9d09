"""Every dm_control task is proven by a classical controller designed from the plant's own model: over 10
seeded episodes its mean per-step reward is at least 0.7, and neither the zero action nor uniform random
actions reach 0.6 of it (a task that doing nothing solves measures nothing). The table in
docs/environments.md, nominal and randomised (every mass, length, stiffness and damping +-20 %), is what
``dynmodels baselines --randomize 0.2`` prints, recomputed here."""

import functools
import re
from pathlib import Path

import pytest

from dynmodels import baselines, suite

BASELINE_FLOOR = 0.7
OTHERS_CEILING = 0.6  # the zero and random policies, as a fraction of the baseline's score
RANDOMIZE = 0.2  # the documented robustness row: every mass, length, stiffness and damping +-20 %
DOCS = Path(__file__).resolve().parents[1] / "docs" / "environments.md"


@functools.cache
def _scores() -> dict:
    """Every score of the documented table, once a session, on both cores (the scores are the same bit for
    bit in any process: compare's own test below)."""
    scores = baselines.compare(randomize=RANDOMIZE, processes=2)
    return {(s.plant, s.task, s.policy, s.randomize): s for s in scores}


def _score(domain, task, which, randomize=0.0):
    return _scores()[domain, task, which, randomize]


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS, ids=[f"{d}-{t}" for d, t in suite.ALL_TASKS])
def test_the_baseline_proves_the_task(domain, task):
    best = _score(domain, task, "baseline")
    zero = _score(domain, task, "zero")
    rand = _score(domain, task, "random")
    assert best.mean >= BASELINE_FLOOR, f"{domain} {task}: baseline scores {best.mean:.3f} +- {best.std:.3f}"
    for other in (zero, rand):
        assert other.mean <= OTHERS_CEILING * best.mean, (
            f"{domain} {task}: the {other.policy} policy scores {other.mean:.3f}, more than "
            f"{OTHERS_CEILING} of the baseline's {best.mean:.3f}")


def test_the_documented_table_is_what_the_baselines_score_now():
    """docs/environments.md's table, both rows of every task, recomputed (the nominal row's episodes are the
    ones the test above ran); the baselines are designed on the nominal plant, so the second row measures
    their robustness."""
    scores = [_score(d, t, which, w) for d, t in suite.ALL_TASKS for w in (0.0, RANDOMIZE)
              for which in baselines.POLICIES]
    text = DOCS.read_text()
    found = re.search(r"```text\n(task +baseline.*?)\n```", text, re.DOTALL)
    assert found, "docs/environments.md has no baselines table"
    assert found.group(1) == baselines.table(scores), (
        "docs/environments.md's baselines table is stale: replace it with what "
        "`dynmodels baselines --randomize 0.2` prints")
    for s in scores:
        if s.randomize and s.policy == "baseline":
            assert s.mean > 0, f"{s.plant} {s.task}: the baseline scores nothing on the randomised plants"


def test_scores_are_the_same_in_other_processes():
    one = baselines.compare([("mass_spring_damper", "hold")], seeds=(0, 1), randomize=RANDOMIZE)
    two = baselines.compare([("mass_spring_damper", "hold")], seeds=(0, 1), randomize=RANDOMIZE, processes=2)
    assert one == two and len(one) == 6
