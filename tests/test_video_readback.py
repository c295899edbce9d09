"""mediapy reads back every video the project writes, with the ffmpeg of the installed imageio-ffmpeg
(pyproject.toml bounds it below 0.8, whose ffmpeg 9 rejects the -vsync option mediapy passes to read)."""

from pathlib import Path

import imageio_ffmpeg
import mediapy
import numpy as np
import pytest

from dynmodels import gallery, render

GALLERY = Path(__file__).resolve().parents[1] / "renders"
FPS = 10.0


@pytest.fixture(autouse=True)
def ffmpeg():
    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())  # none on PATH: the one render.write uses


def _gradient():
    """8 frames 64x48: red across, green down, blue up frame by frame (a smooth image, as renders are)."""
    y, x = np.mgrid[0:48, 0:64]
    return np.stack([np.stack([x * 4, y * 5, np.full_like(x, 30 * i)], -1) for i in range(8)]).astype(np.uint8)


def test_an_mp4_reads_back_with_its_frames_shape_rate_and_pixels(tmp_path):
    images = _gradient()
    video = mediapy.read_video(render.write(tmp_path / "v.mp4", list(images), FPS))
    assert video.shape == images.shape and video.dtype == np.uint8
    assert video.metadata.num_images == 8 and video.metadata.shape == (48, 64) and video.metadata.fps == FPS
    # H.264 is lossy: mediapy's qp 20, the YUV round trip and yuv420p's 2x2 chroma give a few levels on this
    # gradient (measured: mean 1.8, max 9 of 255); the bounds leave room for another x264 build, not more.
    error = np.abs(video.astype(int) - images)
    assert error.mean() < 3 and error.max() <= 16, (error.mean(), error.max())


def test_a_gif_reads_back_exactly(tmp_path):
    # A GIF holds a palette of 256 colours (mediapy: one palette for the whole video, from ffmpeg's
    # palettegen), so frames of 64 colours come back exactly; a smooth gradient would be dithered.
    y, x = np.mgrid[0:48, 0:64]
    levels = np.array([0, 85, 170, 255])
    images = np.stack([np.stack([levels[(x // 16 + i) % 4], levels[(y // 12) % 4], np.full_like(x, levels[i % 4])],
                                -1) for i in range(8)]).astype(np.uint8)
    video = mediapy.read_video(render.write(tmp_path / "v.gif", list(images), FPS))
    assert video.shape == images.shape and video.metadata.fps == FPS
    assert np.array_equal(video, images)


def test_every_video_of_the_gallery_reads_back():
    """Each committed MP4: as many frames as its header says, the poster's size, and its middle frame is
    the poster (the tour's poster is frame len // 2 of the same images, saved losslessly as a PNG)."""
    rows = gallery.read_gallery(GALLERY)
    videos = sorted(GALLERY.glob("*.mp4"))
    assert [v.stem for v in videos] == sorted(rows)
    for path in videos:
        video = mediapy.read_video(path)
        meta = video.metadata
        poster = mediapy.read_image(path.with_suffix(".png"))[..., :3]
        assert len(video) == meta.num_images > 1 and meta.fps > 0, (path.name, meta)
        assert video.shape[1:] == (*meta.shape, 3) == poster.shape, (path.name, video.shape, poster.shape)
        middle = len(video) // 2
        error = np.abs(video[middle].astype(int) - poster)
        # a rendered scene has edges, where H.264 rings: measured mean <= 2.9 of 255; the 99th percentile up to
        # 41 where the ghost's 2-pixel saturated green outline loses its colour to yuv420p's halved chroma (a
        # frame without it: 7), so the poster is told from its neighbours by the mean, which is least there
        p99 = np.percentile(error, 99)
        assert error.mean() < 3.5 and p99 < 48, (path.name, float(error.mean()), p99)
        beside = [np.abs(video[j].astype(int) - poster).mean() for j in (middle - 1, middle + 1)]
        assert error.mean() < min(beside), (path.name, float(error.mean()), beside)


def _top_level_boxes(path: Path) -> list[str]:
    """The types of an MP4's top-level boxes in file order (ISO/IEC 14496-12: a 32-bit big-endian size, then
    the 4-character type; size 1: a 64-bit size follows)."""
    data, types, at = path.read_bytes(), [], 0
    while at + 8 <= len(data):
        size, kind = int.from_bytes(data[at:at + 4], "big"), data[at + 4:at + 8].decode("latin-1")
        if size == 1:
            size = int.from_bytes(data[at + 8:at + 16], "big")
        assert size >= 8, f"{path.name}: a box of size {size} at byte {at}"
        types.append(kind)
        at += size
    assert at == len(data), f"{path.name}: the boxes end at byte {at} of {len(data)}"
    return types


@pytest.mark.parametrize("source", ["written", *sorted(p.name for p in GALLERY.glob("*.mp4"))])
def test_an_mp4s_index_comes_before_its_frames(source, tmp_path):
    """faststart: the moov box (the index) before mdat (the frames), so that a browser plays an MP4 before
    it has the whole file; render.write's and every committed gallery video."""
    path = render.write(tmp_path / "v.mp4", list(_gradient()), FPS) if source == "written" else GALLERY / source
    boxes = _top_level_boxes(path)
    assert "moov" in boxes and "mdat" in boxes and boxes.index("moov") < boxes.index("mdat"), boxes
