"""The gallery's two pages, from one set of rows: ``README.md`` (the Markdown page ``dynmodels tour``
writes, a table row a plant, then the book's figures) and ``index.html`` beside it (the same table as a
self-contained web page: the check table, each plant's video and check plot, then the book's figures).
Both pages come from the same rows, in the same order (``ordered``), so they always agree; the HTML is
self-contained (inline CSS, no script, no external URL) with relative links, so the folder can be opened
from disk, zipped or served as it is.

A row is one line of the Markdown table whose first cell is the plant's name in backticks (``ROW``); the
rows are read back from the Markdown page (``read_gallery``) to merge a tour of a few plants into it.
A registered plant without a row is allowed (``unrendered`` lists it: a plant whose video is not made
yet); a row of a plant that is no longer registered is kept as it is written.

``python -m dynmodels.gallery [FOLDER]`` writes FOLDER/index.html (default renders/) from FOLDER/README.md
without re-rendering anything."""

from __future__ import annotations

import html as _html
import re
import sys
from collections.abc import Mapping
from pathlib import Path

from . import docs
from .errors import DynmodelsError, InputError, OutputError
from .files import write_atomic
from .plants import names, plant_class

PAGE = "index.html"  # the web page
MARKDOWN = "README.md"  # the Markdown page, which holds the rows
TITLE = "dynmodels gallery"
INTRO = ("The plants of Zak's <cite>Systems and Control</cite>, chapter 1, as MuJoCo models (or, for the "
         "plants with nothing to simulate mechanically, scipy), each cross-checked against the book's ODE. "
         "For each plant: its video, rendered headless from the plant's check run (its check state and an "
         "input that excites every channel), and a plot of the simulation against the book's equations with "
         "the error on a log axis. Written by <code>dynmodels tour</code> (<code>make demo</code>).")
PREAMBLE = ("# dynmodels gallery", "",
            "Written by `dynmodels tour` (`make demo`): for each plant a frame of its video (click for the "
            "MP4), its cross-check against the book, and a plot of MuJoCo (or scipy) against the book's "
            "ODE with the error on a log axis. The run is the plant's check run: its check state and an "
            "input that excites every channel.", "")
HEADER = "| plant | book | video | check | MuJoCo vs the book |"
RULE = "| --- | --- | --- | --- | --- |"
ROW = re.compile(r"\| `([^`|]+)` \|")  # a plant's row: its first cell is the plant's name, in backticks
_VIDEO_CELL = "[![{0}]({0}.png)]({0}.mp4)"
_PNG = b"\x89PNG\r\n\x1a\n"

STYLE = """
body { margin: 0; font: 16px/1.5 system-ui, -apple-system, "Segoe UI", sans-serif; color: #222; background: #fafafa; }
main { max-width: 1100px; margin: 0 auto; padding: 1.5rem 1.25rem 3rem; }
h1 { margin: 0 0 .5rem; font-size: 1.8rem; }
h2 { margin: 2.5rem 0 .25rem; font-size: 1.3rem; border-bottom: 1px solid #ddd; padding-bottom: .2rem; }
p.intro { max-width: 52rem; }
code { font: .92em ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace; }
table { border-collapse: collapse; width: 100%; margin: 1rem 0; font-size: .93rem; background: #fff; }
th, td { border: 1px solid #ddd; padding: .3rem .55rem; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
.pass { color: #17692b; }
.fail { color: #b00020; font-weight: 600; }
.book { color: #555; margin: 0 0 .75rem; }
.pair { display: flex; flex-wrap: wrap; gap: 1.25rem; align-items: flex-start; }
figure { margin: 0; flex: 1 1 420px; max-width: 100%; }
figure.video { flex: 0 1 auto; }
figcaption { font-size: .88rem; color: #555; margin-top: .25rem; }
video, img { display: block; max-width: 100%; height: auto; background: #fff; border: 1px solid #ddd; }
"""


def _png_size(path: Path) -> tuple[int, int] | None:
    """(width, height) from a PNG's header; None where the file is missing or not a PNG (the page then
    leaves the size to the browser rather than failing the tour)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(24)
    except OSError:
        return None
    if len(head) < 24 or not head.startswith(_PNG) or head[12:16] != b"IHDR":
        return None
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def _cells(line: str) -> list[str]:
    return [cell.strip() for cell in line.strip().removeprefix("|").removesuffix("|").split("|")]


def _size_attrs(size) -> str:
    return f' width="{size[0]}" height="{size[1]}"' if size else ""


def _e(text) -> str:
    return _html.escape(str(text), quote=True)


def check_rows(rows, field: str = "rows") -> dict[str, str]:
    """``rows`` (plant name -> its gallery row, as ``read_gallery`` returns them) checked: a mapping of
    names to lines whose first cell is that name in backticks."""
    if not isinstance(rows, Mapping):
        raise InputError(f"{field} must be a mapping of plant name to its gallery row, got {type(rows).__name__}")
    for name, line in rows.items():
        match = ROW.match(line) if isinstance(line, str) else None
        if not isinstance(name, str) or not match or match.group(1) != name:
            raise InputError(f"{field}[{name!r}] must be the plant's gallery row, a line starting | `{name}` |; "
                             f"got {line!r:.60}")
    return dict(rows)


def ordered(rows) -> list[str]:
    """The plant names of ``rows`` in the pages' order: registered plants in registry order, then any
    others (rows kept from plants no longer registered) by name."""
    order = {name: i for i, name in enumerate(names())}
    return sorted(rows, key=lambda name: (order.get(name, len(order)), name))


def unrendered(rows) -> tuple[str, ...]:
    """The registered plants that have no row in ``rows``: their video is not made yet
    (``dynmodels tour --plants NAME`` makes it and merges the row). Allowed: a new plant is not a
    failure for lack of a video."""
    return tuple(name for name in names() if name not in rows)


def _figures(name: str):
    """(figure, caption) of the book's figures a registered plant draws; none for an unregistered row."""
    return plant_class(name).figures.items() if name in names() else ()


def row(name, section, equations, kind, worst, passed, n) -> str:
    """A plant's row of the Markdown page: its name, the book's section and equations, the video's poster
    linking the video, the verdict of its ``n`` checks (``worst``: the trajectory check's error; ``kind``:
    "MuJoCo" or "scipy"), and the check plot."""
    verdict = f"{'pass' if passed else 'FAIL'}: {docs.plural(n, 'check')}, trajectory error {worst:.1e} ({kind})"
    return (f"| `{name}` | {section}, {equations} | {_VIDEO_CELL.format(name)} | {verdict} | "
            f"[plot]({name}_check.png) |")


def markdown(rows) -> str:
    """The Markdown page of ``rows`` (plant name -> its table row), in ``ordered`` order; below the table
    the figures of the plants that have rows."""
    lines = [*PREAMBLE, HEADER, RULE, *(rows[name] for name in ordered(rows))]
    for name in ordered(rows):
        for figure, caption in _figures(name):
            lines += ["", f"{caption}: ![{figure}]({figure}.png)"]
    return "\n".join(lines + [""])


def read_gallery(out, field: str = "output folder") -> dict[str, str]:
    """The plant rows of the Markdown page in folder ``out``, by plant name, each line exactly as written
    (to merge into); {} when the folder has no page yet. A page that is not a tour's gallery (no plant
    table, a line in the table that is not a plant's row, a plant twice) raises OutputError: a merge
    never overwrites what it cannot read."""
    path = Path(out) / MARKDOWN
    where = f"{field} {str(out)!r}: {MARKDOWN}"
    if not path.exists():
        return {}
    try:
        lines = path.read_bytes().decode("utf-8").split("\n")
    except (OSError, UnicodeDecodeError) as err:
        raise OutputError(f"{where} cannot be read as a gallery page: {err}") from None
    if HEADER not in lines or lines[lines.index(HEADER) + 1:][:1] != [RULE]:
        raise OutputError(f"{where} is not a dynmodels gallery (no plant table: the line {HEADER!r} followed "
                          f"by {RULE!r}); give a folder without one, or move it")
    rows = {}
    for number, line in enumerate(lines[lines.index(HEADER) + 2:], lines.index(HEADER) + 3):
        if not line.startswith("|"):
            break
        match = ROW.match(line)
        if not match:
            raise OutputError(f"{where} line {number}: a row of the plant table must start with the plant's "
                              f"name as | `name` |, got {line[:60]!r}")
        if match.group(1) in rows:
            raise OutputError(f"{where} line {number}: plant {match.group(1)!r} has a second row")
        rows[match.group(1)] = line
    return rows


def html(rows, folder=".", field: str = "rows") -> str:
    """The gallery page of ``rows`` (plant name -> its Markdown table row) for the files in ``folder``:
    plants in the Markdown page's order, a video and plot where the file is there (a kept row of a plant
    whose files are gone shows its text only). Sizes come from the PNGs: the poster is a frame of the
    video, so the player is laid out at the video's size before it loads."""
    rows = check_rows(rows, field)
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"folder {str(folder)!r} must be the gallery's folder, an existing directory")
    table, sections, figures = [], [], []
    for name in ordered(rows):
        cells = _cells(rows[name])
        if len(cells) == 5 and cells[2] == _VIDEO_CELL.format(name):  # the tour's row
            book, verdict = cells[1], cells[3]
        else:  # a row kept as it was (a retired plant): its text as written
            book, verdict = (cells[1] if len(cells) > 1 else ""), " | ".join(cells[2:])
        status = "pass" if verdict.startswith("pass") else "fail" if verdict.startswith("FAIL") else ""
        klass = f' class="{status}"' if status else ""
        have = {f: (folder / f).is_file() for f in (f"{name}.mp4", f"{name}.png", f"{name}_check.png")}
        links = [f'<a href="{_e(f)}">{label}</a>' for f, label in
                 zip(have, ("video", "poster", "plot")) if have[f]]
        table.append(f'<tr><td><a href="#{_e(name)}"><code>{_e(name)}</code></a></td><td>{_e(book)}</td>'
                     f'<td{klass}>{_e(verdict)}</td><td>{" · ".join(links)}</td></tr>')
        parts = [f'<section id="{_e(name)}">', f"<h2><code>{_e(name)}</code></h2>",
                 f'<p class="book">{_e(book)}. <span{klass}>{_e(verdict)}</span></p>', '<div class="pair">']
        if have[f"{name}.mp4"]:
            poster = f' poster="{_e(name)}.png"' if have[f"{name}.png"] else ""
            parts.append(f'<figure class="video"><video src="{_e(name)}.mp4"{poster}'
                         f'{_size_attrs(_png_size(folder / f"{name}.png"))} controls muted loop playsinline '
                         f'preload="auto"><a href="{_e(name)}.mp4">{_e(name)}.mp4</a></video>'
                         f"<figcaption>{_e(name)}: the check run</figcaption></figure>")
        if have[f"{name}_check.png"]:
            plot = f"{name}_check.png"
            parts.append(f'<figure><a href="{_e(plot)}"><img src="{_e(plot)}"'
                         f'{_size_attrs(_png_size(folder / plot))} alt="{_e(name)}: the simulation against the '
                         f'book&#39;s ODE, and the error on a log axis"></a>'
                         f"<figcaption>the simulation against the book's ODE</figcaption></figure>")
        sections += parts + ["</div>", "</section>"]
        for figure, caption in _figures(name):
            if (folder / f"{figure}.png").is_file():
                figures.append(f'<figure><img src="{_e(figure)}.png"{_size_attrs(_png_size(folder / f"{figure}.png"))}'
                               f' alt="{_e(caption)}"><figcaption>{_e(caption)}</figcaption></figure>')

    lines = ["<!doctype html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">', f"<title>{TITLE}</title>",
             f"<style>{STYLE}</style>", "</head>", "<body>", "<main>", f"<h1>{TITLE}</h1>",
             f'<p class="intro">{INTRO}</p>', "<table>",
             "<thead><tr><th>plant</th><th>book</th><th>check</th><th>files</th></tr></thead>", "<tbody>",
             *table, "</tbody>", "</table>", *sections]
    if figures:
        lines += ['<section id="figures">', "<h2>The book's figures</h2>", '<div class="pair">', *figures,
                  "</div>", "</section>"]
    return "\n".join(lines + ["</main>", "</body>", "</html>", ""])


def write(folder, rows=None, field: str = "rows") -> Path:
    """Write ``folder``/index.html, whole or not at all, for ``rows`` (None: those of the folder's
    README.md, read with ``read_gallery``). Returns its path."""
    if rows is None:
        rows = read_gallery(folder)
    text = html(rows, folder, field)
    return write_atomic(Path(folder) / PAGE, lambda fh: fh.write(text.encode()))


def write_pages(folder, rows) -> Path:
    """Write both pages of ``rows`` into ``folder``: README.md (``markdown``), then index.html from the same
    rows (``html``), each whole or not at all. Returns the Markdown page's path."""
    text = markdown(rows)
    path = write_atomic(Path(folder) / MARKDOWN, lambda fh: fh.write(text.encode()))
    write(folder, rows)
    return path


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    folder = argv[0] if argv else "renders"
    try:
        print(write(folder))
    except DynmodelsError as err:
        print(f"dynmodels.gallery: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
