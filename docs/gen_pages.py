"""The site's generated pages, written at build time by mkdocs-gen-files (mkdocs.yml), so that nothing
generated can go stale: a page a plant (the registry's facts from ``dynmodels.docs``, its module
docstring, its video and check plot from renders/), the plants' overview table and the CLI reference
(``dynmodels.cli.reference_markdown``). The conventions table is committed in docs/conventions.md, so that
it reads on the repository's web page too (``make docs`` renews it, a test checks it).

A hand-written page with a generated part holds the line ``<!-- generated: NAME -->`` where it goes
(docs/plants/index.md); this script replaces it in the site's copy.
The files the pages show (renders/, mjcf/) are copied into the site beside them.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import mkdocs_gen_files

import dynmodels
from dynmodels import docs
from dynmodels.plants import plant_class

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
RENDERS = ROOT / "renders"
# The headings of a plant module's docstring (dynmodels/plants/<plant>.py), each alone on its line.
DOC_SECTIONS = ("Equations", "Parameters", "MuJoCo", "Simulation", "Checks")


def marker(name: str) -> str:
    return f"<!-- generated: {name} -->"


def fill(page: str, parts: dict[str, str]) -> None:
    """docs/``page`` with each marker replaced by its part; a marker missing from the page is an error
    (the page and this script disagree), as is a marker left unfilled."""
    text = (DOCS / page).read_text()
    for name, part in parts.items():
        if marker(name) not in text:
            raise SystemExit(f"docs/{page} has no line {marker(name)!r} for gen_pages.py to fill")
        text = text.replace(marker(name), part.strip("\n"))
    left = re.findall(r"<!-- generated: [^>]* -->", text)
    if left:
        raise SystemExit(f"docs/{page}: gen_pages.py has nothing for {left}")
    with mkdocs_gen_files.open(page, "w") as fh:
        fh.write(text)


def copy(source: Path, dest: str) -> None:
    """A file of the repository into the site (``dest``: its path under the site's root)."""
    with mkdocs_gen_files.open(dest, "wb") as fh:
        fh.write(source.read_bytes())


def docstring_markdown(text: str) -> str:
    """A plant module's docstring as Markdown: its section lines become headings, its indented blocks
    (equations, parameter lists) preformatted text; the first line (the title) is left out."""
    out, block = [], []

    def flush():
        if block:
            out.extend(["", "```text", *(line[4:] if line.startswith("    ") else line.lstrip() for line in block),
                        "```", ""])
            block.clear()

    for line in text.strip().splitlines()[1:]:
        if line.startswith((" ", "\t")) and line.strip():
            block.append(line)
            continue
        flush()
        out.append(f"### {line}" if line in DOC_SECTIONS else line)
    flush()
    return re.sub(r"\n{3,}", "\n\n", "\n".join(out)).strip("\n")


def media(name: str, info: dict) -> list[str]:
    """The plant's video and check plot from renders/ (``main`` copies renders/ into the site; the plant
    pages are one level down, in plants/)."""
    out = []
    video, poster, plot = RENDERS / f"{name}.mp4", RENDERS / f"{name}.png", RENDERS / f"{name}_check.png"
    if video.exists():
        attrs = ""
        if poster.exists():
            attrs = f' poster="../renders/{poster.name}"'
        out += [f'<video src="../renders/{video.name}"{attrs} controls muted loop playsinline preload="auto" '
                f'style="max-width: 100%"></video>', "",
                f"The default run as `dynmodels tour` renders it (`renders/{video.name}`): "
                + ("the book's ODE as a green outline over MuJoCo's body, " if info["kind"] == "mujoco" else
                   "an animated plot of the run, ") + "the time, states and inputs in the corner.", ""]
    else:
        out += [f"No video in the gallery yet: `dynmodels tour --plants {name}` renders one.", ""]
    if plot.exists():
        out += [f"![{name}: MuJoCo against the book's ODE and the error](../renders/{plot.name})", "",
                "The check plot (`dynmodels plot " + name + "`): the run against the book's ODE, and the "
                "error on a log axis.", ""]
    for figure, what in info["figures"].items():
        image = RENDERS / f"{figure}.png"
        if image.exists():
            out += [f"![{figure}: {what}](../renders/{image.name})", "", f"`{figure}`: {what}", ""]
    return out


def plant_page(name: str) -> str:
    info = docs.describe(name)
    reference = docs.markdown([name])
    head = f"## `{name}`"
    if head not in reference:
        raise SystemExit(f"dynmodels.docs.markdown([{name!r}]) has no heading {head!r}")
    # the plant's own section, without the one-row overview table above it
    section = reference[reference.index(head) + len(head):].strip("\n")
    if info["kind"] == "mujoco":
        copy(ROOT / "mjcf" / info["mjcf"], f"mjcf/{info['mjcf']}")  # the section links ../mjcf/<file>
    title = info["title"][:1].upper() + info["title"][1:]
    module = sys.modules[plant_class(name).__module__]
    lines = [f"# {name}: {title}", "", *media(name, info), "## The registry's facts", "",
             f"Generated from the registry (`dynmodels info {name}` prints the same; `--json`: as data).", "",
             section, "", "## How the model is built", "",
             f"From the module docstring of `{module.__name__}`.", "", docstring_markdown(module.__doc__ or "")]
    return "\n".join(lines) + "\n"


def overview() -> str:
    rows = ["| plant | book | equations | kind | states | inputs |", "| --- | --- | --- | --- | --- | --- |"]
    for name in dynmodels.names():
        i = docs.describe(name)
        rows.append(f"| [`{name}`]({name}.md) | {i['section']} | {i['equations']} | {i['kind']} | "
                    + ", ".join(f"`{s}`" for s in i["states"]) + " | "
                    + (", ".join(f"`{s}`" for s in i["inputs"]) or "—") + " |")
    return "\n".join(rows)


def main() -> None:
    from dynmodels import cli

    # the gallery: its page (renders/index.html, linked from docs/rendering.md), videos, posters and plots
    for file in sorted(RENDERS.iterdir()):
        if file.suffix in (".mp4", ".png", ".html"):
            copy(file, f"renders/{file.name}")

    for name in dynmodels.names():
        with mkdocs_gen_files.open(f"plants/{name}.md", "w") as fh:
            fh.write(plant_page(name))
    fill("plants/index.md", {"plants-table": overview()})
    # docs/conventions.md holds its table already (`make docs` renews it; tests/test_docs.py checks it)
    with mkdocs_gen_files.open("cli.md", "w") as fh:  # the whole page, its title included
        fh.write(cli.reference_markdown())


main()
