"""What dynmodels does when another package is first imported, without importing it itself: Gymnasium's
registry gets dynmodels' ids (``dynmodels.gym``), and mediapy gets the ffmpeg that imageio-ffmpeg ships.
Importing either at ``import dynmodels`` would cost every user its import time (Gymnasium ~0.15 s, mediapy
~0.5 s), so ``after_import`` runs the action at once if the module is loaded, and otherwise puts a one-shot
finder on ``sys.meta_path`` whose loader runs the module's own loader and then the action.
"""

from __future__ import annotations

import sys
import threading

_lock = threading.Lock()


class _AfterImport:
    """A one-shot finder (sys.meta_path's protocol; not importlib.abc's class, whose import costs more than
    this module): the spec the other finders give ``name`` gets a loader that runs the module, then
    ``action(module)``; the finder removes itself first."""

    def __init__(self, name: str, action):
        self.name, self.action = name, action

    def find_spec(self, fullname, path, target=None):
        if fullname != self.name:
            return None
        with _lock:
            if self in sys.meta_path:
                sys.meta_path.remove(self)
        for finder in sys.meta_path:
            spec = finder.find_spec(fullname, path, target) if hasattr(finder, "find_spec") else None
            if spec is not None:
                if spec.loader is not None and hasattr(spec.loader, "exec_module"):
                    spec.loader = _ThenAct(spec.loader, self.action)
                return spec
        return None


class _ThenAct:
    """The module's own loader, then the action (the loader protocol: create and exec)."""

    def __init__(self, loader, action):
        self.loader, self.action = loader, action

    def create_module(self, spec):
        return self.loader.create_module(spec)

    def exec_module(self, module):
        self.loader.exec_module(module)
        self.action(module)


def after_import(name: str, action) -> None:
    """Run ``action(module)`` on the module ``name`` now if it is imported, else right after its first
    import (once: a second call for the same name and action adds nothing).

    Parameters
    ----------
    name : str
        The module's full name (``"gymnasium.envs.registration"``).
    action : callable
        Called with the module.

    Examples
    --------
    >>> import sys
    >>> from dynmodels import hooks
    >>> seen = []
    >>> hooks.after_import("json", lambda module: seen.append(module.__name__))
    >>> "json" in sys.modules, seen
    (True, ['json'])
    """
    if name in sys.modules:
        action(sys.modules[name])
        return
    with _lock:
        if not any(isinstance(f, _AfterImport) and f.name == name and f.action is action for f in sys.meta_path):
            sys.meta_path.insert(0, _AfterImport(name, action))


def point_mediapy_at_ffmpeg(mediapy) -> None:
    """Give mediapy the ffmpeg that imageio-ffmpeg ships (or $IMAGEIO_FFMPEG_EXE), so that
    ``mediapy.read_video`` reads dynmodels' MP4s on a machine without ffmpeg, but only where mediapy would
    find none: its setting is still the default "ffmpeg" (``mediapy.set_ffmpeg`` not called) and no ffmpeg
    is on PATH. A user's own choice is left as it is; so is mediapy when imageio-ffmpeg is missing.

    Parameters
    ----------
    mediapy : module
        The imported mediapy.
    """
    import shutil

    config = getattr(mediapy, "_config", None)  # mediapy keeps its setting there; set_ffmpeg writes it
    if config is None or getattr(config, "ffmpeg_name_or_path", None) != "ffmpeg" or shutil.which("ffmpeg"):
        return
    try:
        import imageio_ffmpeg

        exe = imageio_ffmpeg.get_ffmpeg_exe()  # $IMAGEIO_FFMPEG_EXE first, then its own binary
    except (ImportError, RuntimeError):
        return
    mediapy.set_ffmpeg(exe)
