"""The tutorials (docs/tutorials/*.ipynb) run from top to bottom without an error, as the docs build
(mkdocs-jupyter, execute: true, allow_errors: false) runs them, and are stored without outputs, so that
their diffs stay readable. Each starts with a Markdown title. Every test's name holds "tutorial":
``pytest -k "not tutorial"`` leaves them out (they take about two minutes on 2 cores)."""

import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

TUTORIALS = Path(__file__).resolve().parent.parent / "docs" / "tutorials"
NOTEBOOKS = sorted(TUTORIALS.glob("*.ipynb"))
EXPECTED = {"lqr_cartpole", "quarter_car_exercise_1_5", "rl_cartpole", "sweep", "governor"}
CELL_TIMEOUT = 300  # s: the longest cell (the RL training) takes about 45 s on a quiet 2-core machine


def _ids(paths):
    return [p.stem for p in paths]


def test_tutorials_are_the_five_and_the_index_lists_each():
    assert {p.stem for p in NOTEBOOKS} == EXPECTED
    index = (TUTORIALS / "index.md").read_text()
    for name in EXPECTED:
        assert f"({name}.ipynb)" in index, name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_tutorial_is_stored_without_outputs_and_opens_with_a_title(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    first = nb.cells[0]
    assert first.cell_type == "markdown" and re.match(r"# \S", first.source), "the first cell is a # title"
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"cell {i} holds stored outputs"
    assert nb.metadata["kernelspec"]["name"] == "python3"


def _text(nb) -> str:
    """Every stream and text/plain output of an executed notebook, in order."""
    out = []
    for cell in nb.cells:
        for o in cell.get("outputs", []):
            if o.output_type == "stream":
                out.append(o.text)
            elif o.output_type == "error":
                out.append(f"{o.ename}: {o.evalue}")
    return "\n".join(out)


def _number(pattern: str, text: str) -> float:
    found = re.search(pattern, text)
    assert found, f"no output matches {pattern!r}"
    return float(found.group(1))


# what each tutorial must show, read from its own printed output: its headline result, not just "it ran"
def _lqr(text):
    assert "InputError: cartpole: the Coulomb friction mu_c sign(x_dot) has no derivative" in text
    friction = _number(r"with friction \(default\)\s+2 % settling of theta: ([\d.]+) s", text)
    frictionless = _number(r"frictionless\s+2 % settling of theta: ([\d.]+) s", text)
    assert 1.0 < frictionless < friction < 5.0  # both settle within the 5 s run, friction slows it


def _quarter_car(text):
    assert _number(r"max \|MuJoCo - ss, zero-order hold\| = (\S+) m/s", text) < 1e-8
    predicted = _number(r"predicted steady amplitude 0.5 x \|G\(6j\)\| = ([\d.]+)", text)
    assert abs(_number(r"amplitude of MuJoCo's run over t in \[3, 5\] s: ([\d.]+)", text) - predicted) < 1e-3


def _rl(text):
    random = _number(r"random policy:\s+([\d.]+)\n", text)
    trained = _number(r"CMA-ES linear:\s+([\d.]+)", text)
    baseline = _number(r"LQR baseline:\s+([\d.]+)\n", text)
    assert random < 0.5 and trained > 0.9 and baseline > 0.9


def _sweep(text):
    assert _number(r"max \|T / T_exact - 1\| over the grid: (\S+)\n", text) < 1e-4
    assert abs(_number(r"theta0 = 0.1 rad: T / T0 = ([\d.]+)", text) - (1 + 0.1**2 / 16)) < 1e-4


def _governor(text):
    assert 0.95 < _number(r"log-log slope: ([\d.]+)", text) < 1.05
    assert _number(r"max \|MuJoCo - truth ODE\| = (\S+)\n", text) < 1e-6


SHOWS = {"lqr_cartpole": _lqr, "quarter_car_exercise_1_5": _quarter_car, "rl_cartpole": _rl, "sweep": _sweep,
         "governor": _governor}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids(NOTEBOOKS))
def test_tutorial_executes_without_an_error_and_shows_its_result(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    # the working directory is a fresh one: a tutorial may write only there or to a temporary directory
    client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3", allow_errors=False,
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError, naming the cell, on the first error
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count for c in code)
    assert not any(o.output_type == "error" for c in code for o in c.outputs)
    SHOWS[path.stem](_text(nb))
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # nothing left in the working directory
