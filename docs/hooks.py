"""MkDocs hooks of the site (mkdocs.yml ``hooks``).

- ``on_config``: the nav's generated parts: a page a registered plant under Plants (docs/gen_pages.py
  writes them), and under Tutorials docs/tutorials/index.md and every docs/tutorials/*.ipynb, in the
  order the index page links them (any it does not, after them by name), so a new plant or notebook
  joins the nav without an edit here.
- ``on_post_page``: the notebook pages of mkdocs-jupyter carry nbconvert's script tags for MathJax and
  Mermaid from a CDN (cdnjs, jsdelivr); the site must work offline, opened from a folder, so every
  script loaded from another host is removed (tests/test_site.py asserts that no page loads anything
  from the network).
"""

from __future__ import annotations

import re
from pathlib import Path

DOCS = Path(__file__).resolve().parent
# a script from another host, or nbconvert's MathJax tag with an empty URL (mkdocs-jupyter's default)
_REMOTE_SCRIPT = re.compile(r"<script\b[^>]*\bsrc=(?:[\"']?(?:https?:)?//[^>]*|\"\")>\s*</script>", re.IGNORECASE)


def _section(nav: list, title: str) -> dict:
    for entry in nav:
        if isinstance(entry, dict) and title in entry:
            return entry
    raise SystemExit(f"mkdocs.yml: the nav has no section {title!r} for docs/hooks.py to fill")


def on_config(config):
    import dynmodels

    nav = config["nav"]
    plants = _section(nav, "Plants")
    plants["Plants"] = [entry for entry in plants["Plants"] if entry == "plants/index.md"] + [
        {name: f"plants/{name}.md"} for name in dynmodels.names()]
    tutorials = _section(nav, "Tutorials")
    notebooks = sorted(p.name for p in (DOCS / "tutorials").glob("*.ipynb"))
    index = DOCS / "tutorials" / "index.md"
    listed = re.findall(r"\]\(([^)#]+\.ipynb)\)", index.read_text()) if index.exists() else []
    # in the order the index page lists them, then any it does not list, by name
    order = [n for n in dict.fromkeys(listed) if n in notebooks] + [n for n in notebooks if n not in listed]
    pages = [f"tutorials/{n}" for n in order]
    if index.exists():
        pages.insert(0, "tutorials/index.md")
    if pages:
        tutorials["Tutorials"] = pages
    else:
        nav.remove(tutorials)
    return config


def on_post_page(output: str, page, config) -> str:
    return _REMOTE_SCRIPT.sub("", output)
