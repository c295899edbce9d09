"""Docs that cannot go stale: docs/plants.md is what the registry generates, and the README says what the
registry and the CLI give (the plant table's columns, what `dynmodels list` prints)."""

import functools
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import dynmodels
from dynmodels import cli, docs
from dynmodels.params import BOOK

ROOT = Path(__file__).parent.parent
PLANTS_MD = ROOT / "docs" / "plants.md"


@functools.cache
def _page() -> str:
    """docs.markdown() once a session (it builds every plant)."""
    return docs.markdown()


def _readme() -> str:
    return (ROOT / "README.md").read_text()


def _section(page: str, name: str) -> str:
    """A plant's section of docs/plants.md."""
    return page.split(f"\n## `{name}`\n", 1)[1].split("\n## ", 1)[0]


def test_plants_md_is_current():
    """`make test` renews the page before the tests (as `make docs` does), so a new plant is never "missing":
    run alone, pytest says which command renews it."""
    assert PLANTS_MD.read_text() == _page(), ("docs/plants.md is stale (a plant added or changed?): regenerate it "
                                              "with `python -m dynmodels.docs docs/plants.md` (`make test` and "
                                              "`make docs` run it)")


def test_make_docs_command_writes_the_page(tmp_path):
    """The Makefile's `python -m dynmodels.docs PATH` writes docs.markdown(), and names its usage."""
    out = tmp_path / "plants.md"
    subprocess.run([sys.executable, "-m", "dynmodels.docs", str(out)], check=True, capture_output=True)
    assert out.read_text() == _page()
    assert "python -m dynmodels.docs docs/plants.md" in (ROOT / "Makefile").read_text()


def test_docs_main_usage_and_write(tmp_path, capsys):
    assert docs.main([]) == 2 and "usage: python -m dynmodels.docs PATH" in capsys.readouterr().err
    out = tmp_path / "plants.md"
    assert docs.main([str(out)]) == 0 and capsys.readouterr().out == f"wrote {out}\n"
    assert out.read_text() == _page()


def test_plants_md_has_every_parameter_preset_camera_and_task(name):
    from dynmodels import suite

    page = _page()
    assert f"[`{name}`](#{name})" in page  # the contents table links the section
    text = _section(page, name)
    plant = dynmodels.load(name)
    for p in plant.parameters:
        row = (f"| `{p.name}` | {docs.number(p.default)} | {p.unit} | {docs.range_text(p.range)} | {p.doc} | "
               f"{p.source} |")
        assert row in text.splitlines(), row
    for preset, values in plant.presets.items():
        assert f"`{preset}` (" in text and all(f"{k} = {docs.number(v)}" in text for k, v in values.items())
    cameras = [plant.model.camera(i).name for i in range(plant.model.ncam)] if isinstance(
        plant, dynmodels.MujocoPlant) else []
    cams = text.split("**Cameras**: ", 1)[1].split("\n", 1)[0]
    assert re.findall(r"`(\w+)` \(", cams) == cameras
    tasks = sorted(t for d, t in suite.ALL_TASKS if d == name)
    line = text.split("**dm_control tasks**: ", 1)[1].split("\n", 1)[0]
    assert re.findall(r"`(\w+)` \(", line) == tasks
    assert all(f'dynmodels.suite.load("{name}", "{t}")' in line for t in tasks)
    for figure in plant.figures:
        assert f"`{figure}`" in text.split("**Figures**: ", 1)[1]


def test_readme_links_plants_md_and_info():
    text = " ".join(_readme().split("## The plants", 1)[1].split("\n## ", 1)[0].split())
    assert "[docs/plants.md](docs/plants.md)" in text and "`make docs`" in text
    assert "`dynmodels info NAME` shows the same" in text


def test_readme_says_what_list_prints(capsys):
    text = " ".join(_readme().split())
    said = re.search(r"`dynmodels list` prints one row a plant from the registry, with the columns ([\w, ]+) "
                     r"\(`--json`: a list of objects with the keys ([\w, ]+)\)", text)
    assert said, "the README no longer says which columns `dynmodels list` prints"
    columns, keys = (g.split(", ") for g in said.groups())
    assert cli.main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == columns
    assert len(lines) == 2 + len(dynmodels.names())  # header, rule, one row a plant
    assert cli.main(["list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert all(list(r) == keys for r in rows) and [r["plant"] for r in rows] == list(dynmodels.names())


def _strip_notes(cell: str) -> str:
    """A README cell without its parenthesised notes: 'u (hub torque; ...)' -> 'u'."""
    while True:
        shorter = re.sub(r"\s*\([^()]*\)", "", cell)
        if shorter == cell:
            return cell.strip()
        cell = shorter


def _readme_rows() -> dict[str, list[str]]:
    table = _readme().split("## The plants", 1)[1].split("\n## ", 1)[0]
    lines = [ln for ln in table.splitlines() if ln.startswith("| ")]
    head = [c.strip() for c in lines[0].strip("|").split(" | ")]
    assert head == ["plant", "book", "equations", "states (book order)", "inputs", "defaults"], head
    rows = {}
    for ln in lines[2:]:
        cells = [c.strip() for c in ln.strip().strip("|").split(" | ")]
        assert len(cells) == len(head), ln
        rows[cells[0].strip("`")] = cells
    return rows


def test_readme_table_states_inputs_presets_and_sources(name):
    """Each row of the README's table: the plant's states and inputs in book order (notes in brackets
    aside), exactly its presets, and "book:" / "chosen" as its parameters' sources are."""
    rows = _readme_rows()
    strays = sorted(set(rows) - set(dynmodels.names()))
    assert not strays, f"README.md's plant table has rows for plants that are not registered: {strays}"
    if name not in rows:  # a new plant: allowed (the table is written by hand), and said
        pytest.skip(f"not in the README yet: README.md's plant table (## The plants) has no row for {name!r}; "
                    f"add | `{name}` | book section | equations | states | inputs | defaults |")
    _, section, _, states, inputs, defaults = rows[name]
    cls = dynmodels.plants.plant_class(name)
    assert section == cls.section
    assert _strip_notes(states) == ", ".join(cls.states)
    assert _strip_notes(inputs) == (", ".join(cls.inputs) or "—")
    said = re.search(r"\bPresets? (.*)$", defaults)
    assert (re.findall(r"`(\w+)`", said.group(1)) if said else []) == list(cls.presets), defaults
    sources = {p.source == BOOK for p in cls.parameters}
    assert ("book:" in defaults) == (True in sources), \
        f"{name}: the defaults cell should say 'book:' iff a value is the book's"
    assert (re.search(r"\bchosen\b", defaults) is not None) == (False in sources), \
        f"{name}: the defaults cell should say 'chosen' iff a value is not the book's"


def test_the_front_pages_link_only_to_files_that_exist():
    """README.md and CONTRIBUTING.md are read on the repository's web page: every relative link and image
    there must be a file of the checkout (the site's own links are tests/test_site.py's)."""
    for page in ("README.md", "CONTRIBUTING.md", "CHANGELOG.md"):
        text = (ROOT / page).read_text()
        targets = re.findall(r"\]\(([^)\s]+)\)", text) + re.findall(r'<img src="([^"]+)"', text)
        local = [t.split("#")[0] for t in targets if not re.match(r"[a-z]+:", t) and not t.startswith("#")]
        assert local or page != "README.md", page
        missing = [t for t in local if not (ROOT / t).exists()]
        assert not missing, f"{page} links to files that do not exist: {missing}"


def test_the_readme_is_a_front_page():
    assert len(_readme().splitlines()) <= 150


def test_the_conventions_page_holds_the_registrys_table():
    page = (ROOT / "docs" / "conventions.md").read_text()
    assert page == docs.with_conventions(page), ("docs/conventions.md's table is stale (a plant added or changed?): "
                                                 "regenerate it with `python -m dynmodels.docs --conventions "
                                                 "docs/conventions.md` (`make test` and `make docs` run it)")
    assert docs.main(["--conventions"]) == 2
