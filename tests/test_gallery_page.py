"""The gallery's web page (renders/index.html) as a browser shows it: headless Chromium, Debian's (installed
by scripts/install-chromium where missing), driven by Playwright through ``executable_path`` (Playwright
cannot download its own browsers here). Every video must load and play as H.264 with the duration it was
rendered with, every image must decode, and nothing may fail or log an error. A full-page screenshot is
saved in the test's temporary folder (its path is printed: ``pytest -s``)."""

import time
from pathlib import Path

import imageio_ffmpeg
import mediapy
import pytest
from _browser import benign_failure, chromium_path, launch
from playwright.sync_api import sync_playwright

import dynmodels
from dynmodels import gallery
from dynmodels.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
GALLERY = ROOT / "renders"


def test_the_committed_page_is_what_the_tour_writes():
    rows = gallery.read_gallery(GALLERY)
    assert (GALLERY / gallery.PAGE).read_text() == gallery.html(rows, GALLERY), (
        "renders/index.html is not the page `dynmodels tour` writes for renders/README.md: run "
        "`python -m dynmodels.gallery renders`")


def test_the_page_is_self_contained_with_relative_links():
    text = (GALLERY / gallery.PAGE).read_text()
    assert "<script" not in text and "http://" not in text and "https://" not in text and "src=\"/" not in text
    rows = gallery.read_gallery(GALLERY)
    for name in rows:
        assert (f'<video src="{name}.mp4" poster="{name}.png" width="' in text
                and 'controls muted loop playsinline preload="auto"' in text and f'src="{name}_check.png"' in text)


def test_a_kept_row_without_files_shows_its_text_and_bad_rows_are_refused(tmp_path):
    text = gallery.html({"retired": "| `retired` | a plant no longer registered | kept |"}, tmp_path)
    assert "<td>a plant no longer registered</td><td>kept</td>" in text and "<video" not in text
    with pytest.raises(InputError, match=r"^rows\['pendulum'\] must be the plant's gallery row, a line starting "
                                         r"\| `pendulum` \|"):
        gallery.html({"pendulum": "| `cartpole` | x |"}, tmp_path)
    with pytest.raises(InputError, match=r"^rows must be a mapping of plant name to its gallery row, got list"):
        gallery.html(["pendulum"], tmp_path)
    with pytest.raises(InputError, match=r"^folder '.*none' must be the gallery's folder, an existing directory"):
        gallery.html({}, tmp_path / "none")


def test_the_tour_writes_both_pages_from_the_same_rows(tmp_path):
    rows = {name: line for name, line in gallery.read_gallery(GALLERY).items() if name in ("pendulum", "quarter_car")}
    for file in ("pendulum.mp4", "pendulum.png", "pendulum_check.png", "exercise_1_5.png"):
        (tmp_path / file).write_bytes((GALLERY / file).read_bytes())
    gallery.write_pages(tmp_path, rows)
    assert gallery.read_gallery(tmp_path) == rows
    text = (tmp_path / gallery.PAGE).read_text()
    assert text == gallery.html(rows, tmp_path) == gallery.html(rows, tmp_path)  # deterministic
    height, width = mediapy.read_image(tmp_path / "pendulum.png").shape[:2]  # laid out at the poster's size
    assert (f'<video src="pendulum.mp4" poster="pendulum.png" width="{width}" height="{height}" controls muted '
            f'loop playsinline preload="auto">') in text
    assert "<code>quarter_car</code>" in text and "quarter_car.mp4" not in text  # its row; no file, no link
    assert 'src="exercise_1_5.png"' in text  # the quarter-car's figure
    assert sorted(f.name for f in tmp_path.iterdir()) == sorted(
        ["README.md", "index.html", "pendulum.mp4", "pendulum.png", "pendulum_check.png", "exercise_1_5.png"])


@pytest.fixture(scope="module")
def chromium():
    return chromium_path()


MEASURE = """() => ({
  videos: [...document.querySelectorAll('video')].map(v => ({
    src: v.getAttribute('src'), readyState: v.readyState, duration: v.duration, error: v.error && v.error.message,
    videoWidth: v.videoWidth, videoHeight: v.videoHeight, width: v.width, height: v.height})),
  images: [...document.querySelectorAll('img')].map(i => ({
    src: i.getAttribute('src'), complete: i.complete, naturalWidth: i.naturalWidth, alt: i.alt})),
  h264: document.createElement('video').canPlayType('video/mp4; codecs="avc1.64001e"'),
})"""
LOADED = "() => [...document.querySelectorAll('video')].every(v => v.readyState >= 2 || v.error)"


def test_every_video_loads_with_its_rendered_duration_and_every_image_decodes(chromium, tmp_path):
    rows = gallery.read_gallery(GALLERY)
    assert set(rows) <= set(dynmodels.names())  # a plant without a video yet has no row (tests/test_tour.py)
    t0 = time.perf_counter()
    errors, failed = [], []
    with sync_playwright() as pw:
        browser = launch(pw, chromium)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.on("console", lambda msg: errors.append(msg.text) if msg.type == "error" else None)
            page.on("pageerror", lambda err: errors.append(str(err)))
            page.on("requestfailed", lambda req: None if benign_failure(req) else
                    failed.append(f"{req.url}: {req.failure}"))
            page.goto((GALLERY / gallery.PAGE).as_uri(), wait_until="load")
            page.wait_for_function(LOADED, timeout=30_000)
            seen = page.evaluate(MEASURE)
            shot = tmp_path / "index.png"
            page.screenshot(path=shot, full_page=True)
        finally:
            browser.close()
    print(f"\n{browser.version}: the page loaded in {time.perf_counter() - t0:.1f} s; screenshot {shot} "
          f"({shot.stat().st_size // 1000} kB)")
    assert not errors, f"console errors: {errors}"
    assert not failed, f"failed requests: {failed}"
    assert seen["h264"] == "probably", f"this Chromium cannot play H.264 (High profile): {seen['h264']!r}"

    assert [v["src"] for v in seen["videos"]] == [f"{name}.mp4" for name in rows]
    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())  # the ffmpeg that wrote them (none on PATH)
    for video in seen["videos"]:
        with mediapy.VideoReader(GALLERY / video["src"]) as reader:  # the frames and the rate as written
            meta = reader.metadata
        rendered = meta.num_images / meta.fps
        print(f"  {video['src']:24} readyState {video['readyState']}, duration {video['duration']:.3f} s "
              f"(rendered {meta.num_images} frames / {meta.fps:g} fps = {rendered:.3f} s), "
              f"{video['videoWidth']}x{video['videoHeight']}")
        assert video["error"] is None and video["readyState"] >= 2, video  # HAVE_CURRENT_DATA: a frame decoded
        assert abs(video["duration"] - rendered) <= 1 / meta.fps, video  # within one frame
        assert (video["videoWidth"], video["videoHeight"]) == (meta.shape[1], meta.shape[0])
        assert (video["width"], video["height"]) == (video["videoWidth"], video["videoHeight"])  # laid out as is

    figures = [f"{f}.png" for name in rows for f in dynmodels.plants.plant_class(name).figures]
    assert [i["src"] for i in seen["images"]] == [f"{name}_check.png" for name in rows] + figures
    for image in seen["images"]:
        assert image["complete"] and image["naturalWidth"] > 0 and image["alt"], image
