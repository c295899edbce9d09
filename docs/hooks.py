"""MkDocs hooks of the site (mkdocs.yml ``hooks``).

- ``on_config``: the nav's generated parts: a page a registered plant under Plants (docs/gen_pages.py
  writes them), and under Tutorials docs/tutorials/index.md and every docs/tutorials/*.ipynb in name
  order, so a new plant or notebook joins the nav without an edit here.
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
    pages = [f"tutorials/{p.name}" for p in sorted((DOCS / "tutorials").glob("*.ipynb"))]
    if (DOCS / "tutorials" / "index.md").exists():
        pages.insert(0, "tutorials/index.md")
    if pages:
        tutorials["Tutorials"] = pages
    else:
        nav.remove(tutorials)
    return config


def on_post_page(output: str, page, config) -> str:
    return _REMOTE_SCRIPT.sub("", output)
