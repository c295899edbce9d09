"""dynmodels: the plants of Zak's *Systems and Control*, chapter 1, as MuJoCo models checked against the book.

    >>> import dynmodels
    >>> p = dynmodels.load("pendulum", l=1.0)
    >>> traj = p.simulate(t_final=5.0)          # MuJoCo
    >>> ref = p.reference(t_final=5.0)          # the book's ODE: scipy DOP853 (linear plants: exact)
    >>> bool(abs(traj.x - ref.x).max() < 1e-6)
    True
"""

from __future__ import annotations

import os

# Headless by default: with no display, MuJoCo's and dm_control's offscreen rendering use EGL (Mesa's on a
# CPU-only machine); dynmodels.render falls back to OSMesa. Must be set before mujoco is imported.
if not os.environ.get("DISPLAY") and "MUJOCO_GL" not in os.environ:
    os.environ["MUJOCO_GL"] = "egl"
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

from .checkspec import CheckSpec  # noqa: E402
from .errors import DynmodelsError, InputError, OutputError, ParameterError, SimulationError, UnknownPlantError  # noqa: E402
from .gym import register_when_gymnasium_is_imported as _register_gymnasium  # noqa: E402
from .plant import MujocoPlant, Plant  # noqa: E402
from .plants import plant_class, registry  # noqa: E402
from .sweeps import sweep  # noqa: E402  (the module is dynmodels.sweeps; xarray is imported by a sweep)
from .trajectory import Trajectory  # noqa: E402

_register_gymnasium()  # every suite task as gymnasium.make("dynmodels/<plant>-<task>-v0") (dynmodels/gym.py)


def _point_mediapy_at_ffmpeg(mediapy) -> None:
    """Give mediapy the ffmpeg that imageio-ffmpeg ships (or $IMAGEIO_FFMPEG_EXE), so that
    ``mediapy.read_video`` reads our MP4s on a machine without ffmpeg, but only where mediapy would find
    none: its setting is still the default "ffmpeg" (``mediapy.set_ffmpeg`` not called) and no ffmpeg is
    on PATH. A user's own choice is left as it is; so is mediapy when imageio-ffmpeg is missing."""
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


class _WhenMediapyIsImported:
    """A one-shot finder on sys.meta_path (as dynmodels.gym's): mediapy takes ~0.5 s to import, so
    ``import dynmodels`` does not import it; when the user (or dynmodels.render) first imports it, its
    own loader runs it and then ``_point_mediapy_at_ffmpeg``."""

    def find_spec(self, fullname, path, target=None):
        if fullname != "mediapy":
            return None
        import sys

        if self in sys.meta_path:
            sys.meta_path.remove(self)
        for finder in sys.meta_path:
            spec = finder.find_spec(fullname, path, target) if hasattr(finder, "find_spec") else None
            if spec is not None:
                if spec.loader is not None and hasattr(spec.loader, "exec_module"):
                    spec.loader = _ThenPointAtFfmpeg(spec.loader)
                return spec
        return None


class _ThenPointAtFfmpeg:
    def __init__(self, loader):
        self.loader = loader

    def create_module(self, spec):
        return self.loader.create_module(spec)

    def exec_module(self, module):
        self.loader.exec_module(module)
        _point_mediapy_at_ffmpeg(module)


def _hook_mediapy() -> None:
    import sys

    if "mediapy" in sys.modules:
        _point_mediapy_at_ffmpeg(sys.modules["mediapy"])
    elif not any(isinstance(f, _WhenMediapyIsImported) for f in sys.meta_path):
        sys.meta_path.insert(0, _WhenMediapyIsImported())


_hook_mediapy()

__version__ = "0.1.0"
__all__ = ["names", "load", "sweep", "Plant", "MujocoPlant", "CheckSpec", "Trajectory", "DynmodelsError", "InputError",
           "OutputError", "ParameterError", "SimulationError", "UnknownPlantError"]


def names() -> tuple[str, ...]:
    """The names of the registered plants.

    Returns
    -------
    tuple of str
        Every plant's name, sorted: what `load` takes.

    Examples
    --------
    >>> import dynmodels
    >>> len(dynmodels.names()), dynmodels.names()[:2]
    (16, ('cartpole', 'competing_species'))
    """
    return tuple(registry())


def load(name: str, preset: str | None = None, **params) -> Plant:
    """A plant: the book's parameters, then a named preset, then your overrides.

    Parameters
    ----------
    name : str
        The plant's name, one of `names()`.
    preset : str, optional
        A named set of parameter values of the plant (``Plant.presets``), applied over the defaults.
    **params : float
        Parameter values by name (SI units), applied last; each is checked against its range.

    Returns
    -------
    Plant
        A `MujocoPlant` (its MuJoCo model compiled with these parameters) or an `OdePlant`.

    Raises
    ------
    UnknownPlantError
        For a name that is not a plant (the message names the closest ones).
    ParameterError
        For an unknown preset or parameter, or a value outside its range.

    Examples
    --------
    >>> import dynmodels
    >>> p = dynmodels.load("pendulum", l=1.0)
    >>> p.params["l"], p.states
    (1.0, ('theta', 'theta_dot'))
    >>> dynmodels.load("cartpole", "frictionless").params["mu_c"]
    0.0
    """
    return plant_class(name)(preset, **params)
