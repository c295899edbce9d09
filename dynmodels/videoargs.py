"""The checks of a video's arguments, in one place for renders (``dynmodels.render``), animated plots
(``dynmodels.plot.animate``), the gallery and the command line: fps and size, the speed, the number of
frames and the memory they take, an MP4's even size. Each raises ``InputError`` before any work, naming
the argument as the caller calls it (``names``: the CLI's --fps, --size, --t-final).
"""

from __future__ import annotations

import numpy as np

from . import drawspec, limits
from .errors import InputError
from .plant import MujocoPlant

MAX_FRAMES = 3000  # an animated plot's frames are held in memory: 3000 at 640 x 480 are 2.8 GB


def check_video_args(fps, size, seconds=None, names=("fps", "size", "seconds")):
    """Checked (fps, width, height); ``seconds`` (None: the plant's) a finite number > 0. The one check
    of a video's fps and size, for renders, animated plots and the CLI (``names``: what the messages
    call them, e.g. --fps, --size, --t-final).

    Examples
    --------
    >>> from dynmodels import videoargs
    >>> videoargs.check_video_args(30, (640, 480))
    (30.0, 640, 480)
    """
    rate, pixels, length = names
    try:
        fps = float(fps)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{rate} must be a number of frames per second, got {fps!r}") from None
    try:
        width, height = size
        if isinstance(width, (bool, np.bool_)) or isinstance(height, (bool, np.bool_)) \
                or width != int(width) or height != int(height):
            raise ValueError
        width, height = int(width), int(height)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{pixels} must be (width, height), two integers; got {size!r}") from None
    if not (np.isfinite(fps) and fps > 0):
        raise InputError(f"{rate} must be a finite number > 0, got {fps!r}")
    if not (16 <= width <= 1280 and 16 <= height <= 720):
        raise InputError(f"{pixels} must be between 16x16 and 1280x720 (the models' offscreen buffer), got "
                         f"{width}x{height}")
    if seconds is not None:
        try:
            ok = np.isfinite(float(seconds)) and float(seconds) > 0
        except (TypeError, ValueError, OverflowError):
            ok = False
        if not ok:
            raise InputError(f"{length} (the video's length) must be a finite number > 0, got {seconds!r}")
    return fps, width, height


def check_speed(speed, field: str = "speed") -> float:
    """Checked ``speed``, simulated seconds per second of video (0.1: slow motion x1/10): a finite
    number > 0; the message calls it ``field`` (the CLI: --speed)."""
    try:
        value = float(speed)
    except (TypeError, ValueError, OverflowError):
        value = float("nan")
    if isinstance(speed, (bool, np.bool_)) or not (np.isfinite(value) and value > 0):
        raise InputError(f"{field} (simulated seconds per second of video) must be a finite number > 0, got "
                         f"{speed!r}")
    return value


def video_speed(plant, speed=None, field: str = "speed") -> float:
    """The checked ``speed`` of a video of ``plant`` (a plant or its class); None: its draw spec's
    ``video_speed`` (``dynmodels.drawspec``: the stepper's 0.1).

    Examples
    --------
    >>> from dynmodels import videoargs
    >>> from dynmodels.plants import plant_class
    >>> videoargs.video_speed(plant_class("stepper")), videoargs.video_speed(plant_class("stepper"), 0.5)
    (0.1, 0.5)
    """
    if speed is None:
        speed = drawspec.spec_class(plant if isinstance(plant, type) else type(plant)).video_speed
    return check_speed(speed, field)


def frame_count(seconds: float, fps: float, speed: float = 1.0) -> float:
    """The number of frames of a video of a run of ``seconds`` at ``fps``, played at ``speed`` simulated
    seconds per second of video: round(seconds / speed * fps) + 1 (a float: inf where it overflows)."""
    n = float(seconds) / float(speed) * float(fps)
    return float(round(n)) + 1 if np.isfinite(n) else n


def check_frames(seconds: float, fps: float, speed: float = 1.0, names=("seconds", "fps"),
                 speed_name: str = "speed") -> None:
    """The frame-count guard of an animated plot, whose frames are held in memory: raise InputError
    where a video of ``seconds`` at ``fps``, played at ``speed``, would have more than ``MAX_FRAMES``
    (``frame_count``). ``names``: what the message calls seconds and fps (``plot.animate``: t_final).

    Examples
    --------
    >>> from dynmodels import videoargs
    >>> videoargs.check_frames(10.0, 30)  # 301 frames: fine
    >>> videoargs.check_frames(1000.0, 20, names=("t_final", "fps"))
    Traceback (most recent call last):
    ...
    dynmodels.errors.InputError: t_final * fps = 1000 * 20 gives 20001 frames, more than 3000 ... lower fps or t_final
    """
    length, rate = names
    n_frames = frame_count(seconds, fps, speed)
    if n_frames > MAX_FRAMES:
        what = (f"{length} / {speed_name} * {rate} = {seconds:g} / {speed:g} * {fps:g}" if speed != 1 else
                f"{length} * {rate} = {seconds:g} * {fps:g}")
        raise InputError(f"{what} gives {n_frames:.6g} frames, more than {MAX_FRAMES} (an animated plot's "
                         f"frames are held in memory); lower {rate} or {length}"
                         + (f", or raise {speed_name}" if speed < 1 else ""))


def check_budget(plant, seconds, fps, size, names=("seconds", "fps", "size"), speed: float = 1.0,
                 speed_name: str = "speed") -> None:
    """Raise InputError, before any work, when the frames (frames x height x width x 3 bytes, held in
    memory until the file is written; a slowed video has 1/speed times more) or the run's steps (a
    float64 of time and of each input a step) would exceed the cap of ``dynmodels.limits``, giving their
    number and the memory they would take. ``names``: what the message calls seconds, fps and size (the
    CLI: --t-final, --fps, --size); ``speed_name``: the speed (--speed)."""
    width, height = size
    length, rate, pixels = names
    faster = f", or raise {speed_name}" if speed < 1 else ""
    limits.check_size("frames", frame_count(seconds, fps, speed), width * height * 3,
                      f"shorten {length}, or lower {rate} or {pixels}{faster}")
    if isinstance(plant, MujocoPlant):
        limits.check_size("steps", float(seconds) / plant.dt, 8 * (1 + len(plant.inputs)), f"shorten {length}")


def check_even(width: int, height: int, suffix: str, what: str = "size", gif: bool = True) -> None:
    """An MP4 is H.264 in yuv420p (the pixel format every common player opens), whose chroma is
    subsampled 2x2: its width and height must be even. (mediapy would fall back to yuv444p, which
    QuickTime, browsers and Windows' player refuse.)"""
    if str(suffix).lower() == ".mp4" and (width % 2 or height % 2):
        raise InputError(f"{what} {width}x{height}: an MP4 (H.264 in yuv420p, the format common players "
                         f"open) needs an even width and height; use e.g. {width + width % 2}x"
                         f"{height + height % 2}" + (", or write a .gif" if gif else ""))
