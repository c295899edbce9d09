"""The main job on a few plants (the whole tour is `make demo`): files, gallery, determinism, the merge of
`tour --plants`, and the committed gallery against the registry."""

import shutil
from pathlib import Path

import pytest

import dynmodels
from dynmodels import cli, gallery, tour
from dynmodels.errors import InputError, OutputError, UnknownPlantError

GALLERY = Path(__file__).resolve().parents[1] / "renders"
QUICK = dict(fps=5.0, size=(160, 120), seconds=1.0)
PLANTS = ("pendulum", "two_tank")


@pytest.fixture(scope="module")
def galleries(tmp_path_factory):
    """Two tours of the same two plants into two fresh folders (a subset tour into an empty folder)."""
    root = tmp_path_factory.mktemp("tours")
    for folder in ("a", "b"):
        assert tour.run(root / folder, plants=PLANTS, **QUICK) == 0
    return root / "a", root / "b"


def _files(name):
    return [f"{name}{suffix}" for suffix in (".mp4", ".png", "_check.png")]


def test_tour_writes_a_deterministic_gallery(galleries, capsys):
    a, b = galleries
    for name in PLANTS:
        for file in _files(name):
            assert (a / file).stat().st_size > 500
            assert (a / file).read_bytes() == (b / file).read_bytes()  # same ffmpeg, same frames: same bytes
    page = (a / "README.md").read_text()
    assert page == (b / "README.md").read_text()
    assert "[![pendulum](pendulum.png)](pendulum.mp4)" in page and "pass:" in page and "FAIL" not in page
    assert list(gallery.read_gallery(a)) == list(PLANTS)
    # Exercise 1.5's figure goes with the quarter-car: not toured here, so neither file nor link
    assert not (a / "exercise_1_5.png").exists() and "exercise_1_5" not in page


def test_the_page_lists_rows_in_registry_order_with_the_quarter_cars_figure(tmp_path):
    rows = {name: f"| `{name}` | row |" for name in ("vehicle", "quarter_car", "cartpole")}
    text = gallery.markdown(rows)
    assert [line for line in text.splitlines() if line.startswith("| `")] == [
        "| `cartpole` | row |", "| `quarter_car` | row |", "| `vehicle` | row |"]
    assert text.endswith("| `vehicle` | row |\n\nExercise 1.5's experiment (u = 0, road velocity d = 0.5 sin 6t): "
                         "![exercise_1_5](exercise_1_5.png)\n")
    assert gallery.markdown({"pendulum": "| `pendulum` | row |"}).endswith("| `pendulum` | row |\n")
    (tmp_path / "README.md").write_text(text)
    assert gallery.read_gallery(tmp_path) == rows and gallery.read_gallery(tmp_path / "none") == {}
    assert gallery.unrendered(rows) == tuple(n for n in dynmodels.names() if n not in rows)


def test_tour_plants_merges_into_the_gallery(galleries, tmp_path, capsys):
    a, _ = galleries
    g = tmp_path / "g"
    shutil.copytree(a, g)
    # mark what must be kept (pendulum: not named) and what must be replaced (two_tank: named)
    text = (g / "README.md").read_text()
    old = gallery.read_gallery(g)
    kept_row, replaced_row = old["pendulum"] + " kept", old["two_tank"] + " stale"
    gone = "| `retired` | a plant no longer registered | kept as it is |"
    text = text.replace(old["pendulum"], f"{gone}\n{kept_row}").replace(old["two_tank"], replaced_row)
    (g / "README.md").write_text(text)
    for file in _files("pendulum") + _files("two_tank"):
        (g / file).write_bytes(b"edited " + file.encode())
    assert tour.run(g, plants=["two_tank", "first_order", "two_tank"], **QUICK) == 0
    captured = capsys.readouterr()
    assert "[1/2] first_order: checking" in captured.err and "[2/2] two_tank: checking" in captured.err
    assert "pendulum" not in captured.out  # only the named plants were checked
    assert "gallery: keeping the row of 'retired', which is not a registered plant" in captured.err
    rows = gallery.read_gallery(g)
    assert list(rows) == ["first_order", "pendulum", "two_tank", "retired"]  # registry order, then others
    assert rows["retired"] == gone
    assert rows["pendulum"] == kept_row and rows["two_tank"] == old["two_tank"]
    assert rows["first_order"].startswith("| `first_order` | Example 1.1") and "pass:" in rows["first_order"]
    assert (g / "README.md").read_text() == gallery.markdown(rows)
    for file in _files("pendulum"):  # another plant's files: byte for byte
        assert (g / file).read_bytes() == b"edited " + file.encode()
    for file in _files("two_tank"):  # the named plant's: rewritten, as a fresh tour writes them
        assert (g / file).read_bytes() == (a / file).read_bytes()
    for file in _files("first_order"):
        assert (g / file).stat().st_size > 500


@pytest.fixture
def no_work(monkeypatch):
    """Every check comes first: a cross-check, a render or a plot fails the test."""
    def refuse(*args, **kwargs):
        raise AssertionError("the tour's work started before its arguments were checked")
    for module, name in ((dynmodels.check, "cross_check"), (tour.render, "frames"), (tour.plot, "plot")):
        monkeypatch.setattr(module, name, refuse)


def test_unknown_plants_fail_before_any_work_with_the_closest_names(tmp_path, capsys, no_work):
    with pytest.raises(UnknownPlantError, match=r"^plants: unknown plant 'pendulm' \(did you mean 'pendulum'"
                                                r".*\); plants: cartpole, "):
        tour.run(tmp_path / "g", plants=["two_tank", "pendulm"], **QUICK)
    assert cli.main(["tour", "--plants", "two_tank", "cartpol", "--out", str(tmp_path / "g")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dynmodels tour: error: --plants: unknown plant 'cartpol' (did you mean 'cartpole'")
    assert err.count("\n") == 1
    with pytest.raises(InputError, match=r"^plants must name at least one plant; plants: cartpole, "):
        tour.run(tmp_path / "g", plants=[], **QUICK)
    with pytest.raises(InputError, match=r"^plants must be a list of plant names, got 3"):
        tour.run(tmp_path / "g", plants=3, **QUICK)
    with pytest.raises(UnknownPlantError, match=r"^plants: a plant name must be a string, got \['pendulum'\]"):
        tour.run(tmp_path / "g", plants=[["pendulum"]], **QUICK)
    assert not (tmp_path / "g").exists()  # nothing was created


@pytest.mark.parametrize("page, message", [
    ("# my notes\n\nnot a gallery\n", r"README.md is not a dynmodels gallery \(no plant table"),
    (f"{gallery.HEADER}\n| plant |\n", r"README.md is not a dynmodels gallery"),
    (f"{gallery.HEADER}\n{gallery.RULE}\n| `pendulum` | x |\n| pendulum | x |\n",
     r"README.md line 4: a row of the plant table must start with the plant's name as \| `name` \|"),
    (f"{gallery.HEADER}\n{gallery.RULE}\n| `pendulum` | x |\n| `pendulum` | y |\n",
     r"README.md line 4: plant 'pendulum' has a second row"),
])
def test_a_merge_refuses_a_page_it_cannot_read_before_any_work(tmp_path, page, message, capsys, no_work):
    (tmp_path / "README.md").write_text(page)
    with pytest.raises(OutputError, match=rf"^output folder '{tmp_path}': {message}"):
        tour.run(tmp_path, plants=["pendulum"], **QUICK)
    assert cli.main(["tour", "--plants", "pendulum", "--out", str(tmp_path)]) == 2
    assert f"error: --out '{tmp_path}': " in capsys.readouterr().err
    assert (tmp_path / "README.md").read_text() == page  # untouched
    assert sorted(f.name for f in tmp_path.iterdir()) == ["README.md"]


# --- the committed gallery (renders/) against the registry ------------------------------------------
# A registered plant may be missing from it (a new plant: its video is not made yet); the test of that
# plant is skipped with the one command that adds it, and every row that is there must be right.

def _committed_rows():
    return gallery.read_gallery(GALLERY)


@pytest.mark.parametrize("name", dynmodels.names())
def test_the_committed_gallery_shows(name):
    rows = _committed_rows()
    if name in gallery.unrendered(rows):
        pytest.skip(f"no video yet: {name} has no row in the committed gallery renders/README.md; "
                    f"`dynmodels tour --plants {name}` renders it and merges it into renders/ (leaving the other "
                    f"plants as they are); then commit renders/")
    missing = [file for file in _files(name) if not (GALLERY / file).is_file()]
    assert not missing, f"renders/ lacks {', '.join(missing)}: run `dynmodels tour --plants {name}`"
    assert f"[![{name}]({name}.png)]({name}.mp4)" in rows[name] and f"[plot]({name}_check.png)" in rows[name]
    assert "| pass: " in rows[name], f"{name}'s committed row records a failed check: {rows[name]}"


def test_the_committed_gallery_has_only_registered_plants_and_is_what_the_tour_writes():
    registered = set(dynmodels.names())
    rows = _committed_rows()
    stale = sorted(set(rows) - registered)
    assert not stale, (f"renders/README.md has rows of plants that are not registered: {', '.join(stale)}; "
                       "remove them (and their files), or rewrite the gallery with `dynmodels tour`")
    expected = {"README.md", "index.html"} | {file for name in rows for file in _files(name)}
    expected |= {f"{figure}.png" for name in rows for figure in dynmodels.plants.plant_class(name).figures}
    files = {f.name for f in GALLERY.iterdir() if not f.name.startswith(".")}
    assert files == expected, (f"renders/: files of no gallery row {sorted(files - expected)}, "
                               f"missing {sorted(expected - files)}")
    text = (GALLERY / "README.md").read_text()
    assert text == gallery.markdown(rows), "renders/README.md is not the page `dynmodels tour` writes for its rows"
    assert sum(f.stat().st_size for f in GALLERY.iterdir()) < 10_000_000  # a few MB
