"""The dynmodels MuJoCo plugin library (C, built with the package) and the one place that loads it.

The plugins compute, inside MuJoCo's integrator and so at every RK4 stage, what plain MJCF cannot
express: the stepper motor's phases (``dynmodels.stepper_phase``), Watt's governor valve
(``dynmodels.governor_valve``) and the vehicle's tyres (``dynmodels.vehicle_tyres``). Registering a
plugin name twice is a fatal MuJoCo error, so the library is loaded once per process, here, under a lock.
"""

from __future__ import annotations

import threading
from importlib import metadata
from pathlib import Path

import mujoco

from ..errors import DynmodelsError

LIBRARY = "libdynmodels_plugins.so"
PLUGINS = ("dynmodels.stepper_phase", "dynmodels.governor_valve", "dynmodels.vehicle_tyres")
BUILT_FOR = "4.2.0"  # the mujoco the library is compiled against (pyproject.toml pins it at build and run)

_lock = threading.Lock()
_loaded: Path | None = None


class PluginLibraryError(DynmodelsError, RuntimeError):
    """The plugin library is missing or does not load; the message says why and how to fix it."""


def library_path() -> Path:
    """The installed library: inside the package (a wheel), or listed in its install record (editable)."""
    here = Path(__file__).parent / LIBRARY
    if here.is_file():
        return here
    try:
        for f in metadata.files("dynmodels") or ():
            if f.name == LIBRARY:
                return Path(f.locate())
    except metadata.PackageNotFoundError:
        pass
    raise PluginLibraryError(
        f"the dynmodels plugin library {LIBRARY} is not built: dynmodels is imported from a source tree that "
        f"was not installed. Install it (`pip install .`, or `make test` which installs it into .venv); the "
        f"build compiles dynmodels/plugins/*.c against mujoco=={BUILT_FOR}")


def _registered() -> bool:
    """Whether this process already has the plugins (loaded here, or by mj_loadPluginLibrary elsewhere)."""
    xml = f'<mujoco><extension><plugin plugin="{PLUGINS[0]}"/></extension></mujoco>'
    try:
        mujoco.MjSpec.from_string(xml).compile()
        return True
    except ValueError:
        return False


def load() -> Path:
    """Load the plugin library into MuJoCo once per process and return its path. Calling it again
    returns the same path and loads nothing (MuJoCo aborts on a plugin registered twice); where the
    plugins are already registered (mj_loadPluginLibrary called elsewhere in the process), it does not
    load the library again either."""
    global _loaded
    with _lock:
        if _loaded is None:
            path = library_path()
            if mujoco.__version__ != BUILT_FOR:
                raise PluginLibraryError(
                    f"the dynmodels plugin library is compiled for mujoco=={BUILT_FOR} but mujoco "
                    f"{mujoco.__version__} is installed: install mujoco=={BUILT_FOR} (pyproject.toml pins it)")
            if not _registered():
                try:
                    mujoco.mj_loadPluginLibrary(str(path))
                except Exception as err:  # mujoco raises FatalError or ValueError depending on the failure
                    raise PluginLibraryError(
                        f"could not load the dynmodels plugin library {path}: {err}. Reinstall dynmodels "
                        f"(`pip install .`) so that it is rebuilt against the installed mujoco") from err
                if not _registered():
                    raise PluginLibraryError(f"{path} loaded but did not register {', '.join(PLUGINS)}; "
                                             f"reinstall dynmodels (`pip install .`)")
            _loaded = path
        return _loaded


_rates_fn: list = []  # [the ctypes function or None], resolved on first use
_rates_lock = threading.Lock()  # not _lock: resolving calls load(), which takes that one


def forward_rates():
    """The library's ``dm_forward_rates`` (dynmodels/plugins/jacobian.c: the mj_forward loop of a
    batch's step check) as a ctypes function, or None where the library is not built or the bindings
    give no raw pointers (``MjModel._address``); then ``dynmodels.stability`` loops in Python."""
    if not _rates_fn:
        with _rates_lock:
            if not _rates_fn:
                _rates_fn.append(_load_forward_rates())
    return _rates_fn[0]


def _load_forward_rates():
    import ctypes

    if not hasattr(mujoco.MjModel, "_address") or not hasattr(mujoco.MjData, "_address"):
        return None
    try:
        path = load()  # mujoco's dlopen first: ctypes then gets the same handle (no second registration)
        fn = ctypes.CDLL(str(path)).dm_forward_rates
    except (DynmodelsError, OSError, AttributeError):
        return None
    pointer = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int, pointer, pointer, pointer]
    fn.restype = ctypes.c_int
    return fn
