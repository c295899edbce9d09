"""The documentation site as a reader gets it: ``mkdocs build --strict`` (mkdocs.yml; the tutorial notebooks
executed) must pass without a warning, and every page of the built site, opened in headless Chromium from a
local HTTP server, must load without a console error or a request leaving the machine, with every internal
link resolving to a file (and an anchor to an element id on its page), every video playing and every image
decoding. The build and the browser pass print how long they took (``pytest -s``)."""

from __future__ import annotations

import json
import re
import time
from pathlib import Path
from urllib.parse import unquote, urlsplit

import yaml
from _browser import benign_failure, chromium_path, launch, serve
from _site import build, warnings
from playwright.sync_api import sync_playwright

import dynmodels
from dynmodels import cli, docs, gallery

ROOT = Path(__file__).resolve().parents[1]
def test_the_site_builds_strict_without_a_warning(site):
    folder, done, _ = site
    output = done.stdout + done.stderr
    assert done.returncode == 0, f"mkdocs build --strict failed:\n{output[-6000:]}"
    assert not warnings(output), "\n".join(warnings(output))
    pages = {p.relative_to(folder).as_posix() for p in folder.rglob("*.html")}
    expected = {"index.html", "getting-started.html", "conventions.html", "plants/index.html", "cross-check.html",
                "environments.html", "rendering.html", "sweeps.html", "reliability.html", "errors.html",
                "performance.html", "cli.html", "api.html", "contributing.html", "changelog.html",
                *(f"plants/{name}.html" for name in dynmodels.names()),
                *(f"tutorials/{nb.stem}.html" for nb in (ROOT / "docs" / "tutorials").glob("*.ipynb"))}
    assert expected <= pages, f"pages missing from the site: {sorted(expected - pages)}"


def test_the_generated_pages_are_the_registry_and_the_cli(site):
    folder, _, _ = site
    unrendered = gallery.unrendered(gallery.read_gallery(ROOT / "renders"))
    for name in dynmodels.names():
        page = (folder / "plants" / f"{name}.html").read_text()
        if name in unrendered:  # a new plant: its page says so, and how to render it
            assert "No video in the gallery yet" in page and f"dynmodels tour --plants {name}" in page
        else:
            assert f'<video src="../renders/{name}.mp4"' in page and (folder / "renders" / f"{name}.mp4").is_file()
            assert (f'src="../renders/{name}_check.png"' in page
                    and (folder / "renders" / f"{name}_check.png").is_file())
        for p in docs.describe(name)["parameters"]:  # the registry's parameter table
            assert f"<code>{p['name']}</code>" in page, (name, p["name"])
    cli_page = (folder / "cli.html").read_text()
    for heading in re.findall(r"^## (.+)$", cli.reference_markdown(), re.MULTILINE):
        assert heading in cli_page, f"cli.html lacks the CLI reference's section {heading!r}"
    conventions = (folder / "conventions.html").read_text()
    rows = [line for line in docs.conventions_markdown().splitlines() if line.startswith("| `")]
    assert rows and conventions.count("<tr>") >= len(rows), "conventions.html lacks the conventions table's rows"


def test_contributing_and_changelog_are_included_whole(site):
    folder, _, _ = site
    for page, source in (("contributing.html", "CONTRIBUTING.md"), ("changelog.html", "CHANGELOG.md")):
        # required: the page includes it whole (pymdownx.snippets with check_paths: a missing file fails the
        # build; docs/gen_pages.py tolerates a missing CHANGELOG.md only until it is first written)
        assert (ROOT / source).is_file(), f"{source} does not exist: {page} includes it"
        text = (ROOT / source).read_text()
        title = text.splitlines()[0].lstrip("# ").strip()
        assert title in (folder / page).read_text(), f"{page} does not include {source} (its title {title!r})"


def test_no_page_references_another_host_for_what_it_loads(site):
    """Scripts, styles, fonts, images and videos all come from the site itself: it works offline."""
    folder, _, _ = site
    remote = re.compile(r"<(?:script|link|img|video|source|iframe)\b[^>]*\b(?:src|href)=[\"']?(?:https?:)?//",
                        re.IGNORECASE)
    offenders = [p.relative_to(folder).as_posix() for p in folder.rglob("*.html") if remote.search(p.read_text())]
    assert not offenders, f"pages that load from another host: {offenders}"
    assert "fonts.googleapis.com" not in "".join(p.read_text() for p in folder.rglob("*.html"))


PAGE = """() => ({
  ids: [...document.querySelectorAll('[id]')].map(e => e.id).concat(
       [...document.querySelectorAll('a[name]')].map(e => e.getAttribute('name'))),
  links: [...document.querySelectorAll('a[href]')].map(a => a.href),
  videos: [...document.querySelectorAll('video')].map(v => ({
    src: v.currentSrc || v.src, readyState: v.readyState, duration: v.duration, error: v.error && v.error.message})),
  images: [...document.querySelectorAll('img')].map(i => ({
    src: i.currentSrc || i.src, complete: i.complete, naturalWidth: i.naturalWidth})),
})"""
LOADED = "() => [...document.querySelectorAll('video')].every(v => v.readyState >= 2 || v.error)"
IMAGES = "() => [...document.querySelectorAll('img')].every(i => i.complete)"
HTTP_ERROR = "Failed to load resource: the server responded with a status of"  # reported by "response"


def test_every_page_loads_and_every_link_video_and_image_works(site):
    folder, done, _ = site
    assert done.returncode == 0, "the site did not build"
    executable = chromium_path()
    pages = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*.html"))
    seen, problems = {}, []
    t0 = time.perf_counter()
    with serve(folder) as base, sync_playwright() as pw:
        browser = launch(pw, executable)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            log = []
            page.on("console", lambda msg: log.append(f"console error: {msg.text}")
                    if msg.type == "error" and not msg.text.startswith(HTTP_ERROR) else None)
            page.on("pageerror", lambda err: log.append(f"page error: {err}"))
            page.on("requestfailed", lambda req: None if benign_failure(req) else
                    log.append(f"failed request: {req.url}: {req.failure}"))
            # a missing file, with its URL (the console's message has none); a page without an icon link
            # (the gallery's) gets the browser's own request for /favicon.ico, which is not the page's
            page.on("response", lambda r: log.append(f"HTTP {r.status}: {r.url}")
                    if r.status >= 400 and r.url != base + "favicon.ico" else None)
            page.on("request", lambda req: None if req.url.startswith((base, "data:", "blob:"))
                    else log.append(f"request off the site: {req.url}"))
            # the page's own requests still in flight (a video's buffering aside): a page is left only when
            # they have ended, so that going on to the next page aborts none of them (the search index
            # and the icon were, once, on a loaded machine)
            pending = set()
            page.on("request", lambda req: pending.add(req) if req.resource_type != "media" else None)
            page.on("requestfinished", pending.discard)
            page.on("requestfailed", pending.discard)
            for name in pages:
                log.clear()
                # networkidle: what the page loads after "load" (the search worker and its index) is in too,
                # not aborted by going on to the next page
                page.goto(base + name, wait_until="networkidle")
                page.wait_for_function(LOADED, timeout=30_000)
                page.wait_for_function(IMAGES, timeout=30_000)
                seen[name] = page.evaluate(PAGE)
                settled = time.perf_counter() + 30
                while pending and time.perf_counter() < settled:
                    page.wait_for_timeout(50)
                problems += [f"{name}: {line}" for line in log]
                problems += [f"{name}: a request did not end in 30 s: {req.url}" for req in pending]
                pending.clear()
        finally:
            browser.close()
    print(f"\n{browser.version}: {len(pages)} pages opened and checked in {time.perf_counter() - t0:.1f} s")

    videos = images = links = 0
    for name, found in seen.items():
        for video in found["videos"]:
            videos += 1
            if video["error"] or video["readyState"] < 2 or not video["duration"] > 0:
                problems.append(f"{name}: a video does not play: {json.dumps(video)}")
        for image in found["images"]:
            images += 1
            if not (image["complete"] and image["naturalWidth"] > 0):
                problems.append(f"{name}: an image does not decode: {json.dumps(image)}")
        for href in found["links"]:
            if not href.startswith(base):
                continue  # another site (plain links; nothing is fetched from them) or mailto:
            links += 1
            parts = urlsplit(href)
            target = unquote(parts.path[len(urlsplit(base).path):]) or "index.html"
            if not (folder / target).is_file():
                problems.append(f"{name}: link {href} -> no file {target}")
            elif parts.fragment and target.endswith(".html"):
                if target not in seen or unquote(parts.fragment) not in seen[target]["ids"]:
                    problems.append(f"{name}: link {href} -> no element id {parts.fragment!r} on {target}")
    print(f"  {links} internal links, {videos} videos, {images} images")
    rendered = len(set(gallery.read_gallery(ROOT / "renders")) & set(dynmodels.names()))  # a new plant: no video yet
    assert videos >= rendered and images >= rendered
    assert not problems, "\n".join(problems)


def test_a_failing_notebook_cell_fails_the_build_and_cells_are_executed(tmp_path):
    """mkdocs.yml's own mkdocs-jupyter settings, on a throwaway site of two tiny notebooks: one whose cell
    prints, whose output must be in the page (the notebooks are executed), and one whose cell raises, which
    must fail the build (allow_errors: false)."""
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    jupyter = next(p for p in config["plugins"] if isinstance(p, dict) and "mkdocs-jupyter" in p)
    assert jupyter["mkdocs-jupyter"]["execute"] is True and jupyter["mkdocs-jupyter"]["allow_errors"] is False

    def notebook(source: str) -> str:
        return json.dumps({"cells": [{"cell_type": "code", "execution_count": None, "id": "c1", "metadata": {},
                                      "outputs": [], "source": [source]}],
                           "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                       "language": "python"}},
                           "nbformat": 4, "nbformat_minor": 5})

    def site(cells: dict[str, str]):
        project = tmp_path / "-".join(cells)
        (project / "docs" / "tutorials").mkdir(parents=True)
        (project / "docs" / "index.md").write_text("# Throwaway\n")
        for stem, source in cells.items():
            (project / "docs" / "tutorials" / f"{stem}.ipynb").write_text(notebook(source))
        (project / "mkdocs.yml").write_text(yaml.safe_dump({
            "site_name": "throwaway", "use_directory_urls": False, "theme": {"name": "material", "font": False},
            "plugins": [jupyter]}))
        return project, *build(project / "mkdocs.yml", project / "site", timeout=600)

    project, done, _ = site({"good": "print(6 * 7, 'executed')"})
    assert done.returncode == 0, done.stderr[-3000:]
    assert "42 executed" in (project / "site" / "tutorials" / "good.html").read_text()

    project, done, seconds = site({"good": "print(1)", "bad": "raise RuntimeError('this cell fails on purpose')"})
    print(f"\nthe failing notebook's build stopped after {seconds:.1f} s with exit status {done.returncode}")
    assert done.returncode != 0
    assert "this cell fails on purpose" in done.stdout + done.stderr
