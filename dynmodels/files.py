"""Files written whole or not at all, checked before any work: an output path is checked first (its folder
exists and takes a file of the expected size, its suffix is one the writer knows), then written to a
temporary name beside it and renamed; SIGINT and SIGTERM leave no temporary behind. Trajectories, videos,
plots, sweeps, docs pages and the gallery all write through here."""

from __future__ import annotations

import contextlib
import errno
import os
import re
import tempfile
from pathlib import Path

from .errors import DynmodelsError, InputError, OutputError


def reason(err: BaseException) -> str:
    """An OSError's reason without its file name ("No space left on device")."""
    if isinstance(err, OSError) and err.strerror:
        return err.strerror
    return str(err)


def _suffixes(suffixes) -> str:
    suffixes = list(suffixes)
    return suffixes[0] if len(suffixes) == 1 else ", ".join(suffixes[:-1]) + " or " + suffixes[-1]


@contextlib.contextmanager
def _signals_deferred():
    """SIGINT and SIGTERM held back for a few lines (a temporary file's creation and its name's
    assignment), so that the exception their handlers raise finds the name it must clean up."""
    import signal

    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None:
        yield
        return
    held = {signal.SIGINT, signal.SIGTERM}
    old = mask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, old)


def _free_bytes(folder: Path) -> int | None:
    try:
        st = os.statvfs(folder)
    except (OSError, AttributeError):
        return None
    blocks = st.f_bfree if hasattr(os, "geteuid") and os.geteuid() == 0 else st.f_bavail
    return blocks * st.f_frsize


MAX_RESERVE = 64 * 2**20  # the most the probe reserves for real (beyond it the free space is compared)


def check_output(path, suffixes, estimate_bytes: float = 0, *, field: str = "output file") -> Path:
    """Check, before any work, that a file ``path`` ending in one of ``suffixes`` (".csv", ...) can be
    written: its directory exists, it is not itself a directory, a file can be created there (not a
    read-only file system, not denied) and about ``estimate_bytes`` fit (the free space, and a probe file
    beside it given min(estimate_bytes, 64 MiB) with posix_fallocate, then removed). Raises OutputError
    (an InputError) naming ``field`` and the user's path; returns ``Path(path)``."""
    try:
        path = Path(os.fspath(path))
    except TypeError:
        raise InputError(f"{field} must be a path ending in {_suffixes(suffixes)}, got {path!r}") from None
    name = str(path)
    if path.is_dir():
        raise OutputError(f"{field} {name!r} is a directory; give a file name ending in {_suffixes(suffixes)}")
    if path.suffix.lower() not in tuple(s.lower() for s in suffixes):
        raise OutputError(f"{field} {name!r} must end in {_suffixes(suffixes)}")
    parent = path.parent
    if not parent.exists():
        raise OutputError(f"{field} {name!r}: its directory {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise OutputError(f"{field} {name!r}: {str(parent)!r} is not a directory")
    _probe(parent, path.stem, estimate_bytes, f"{field} {name!r}")
    return path


def check_folder(path, estimate_bytes: float = 0, *, field: str = "output folder") -> Path:
    """Check, before any work, that a folder ``path`` can be created (if missing) and written, and that
    about ``estimate_bytes`` fit there: like ``check_output``, probing the folder or, when it does not
    exist yet, its nearest existing ancestor (nothing is created). Returns ``Path(path)``."""
    try:
        path = Path(os.fspath(path))
    except TypeError:
        raise InputError(f"{field} must be a path to a folder, got {path!r}") from None
    name = str(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{field} {name!r} exists and is not a directory")
    ancestor = path
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"{field} {name!r}: {str(ancestor)!r} is not a directory")
    _probe(ancestor, path.name or "folder", estimate_bytes, f"{field} {name!r}")
    return path


def _probe(folder: Path, stem: str, estimate_bytes: float, what: str) -> None:
    """Create a probe file in ``folder``, reserve min(estimate_bytes, MAX_RESERVE) bytes in it (at least
    one), and remove it; a failure (read-only, denied, full) is an OutputError starting with ``what``."""
    try:
        estimate = max(0, int(min(float(estimate_bytes), 2.0**62)))
    except (TypeError, ValueError, OverflowError):
        estimate = 0
    tmp = None
    try:
        with _signals_deferred():
            fd, tmp = tempfile.mkstemp(prefix=f".{stem}.", suffix=".probe", dir=folder)
        try:
            free = _free_bytes(folder)
            if free is not None and estimate > free:
                raise OutputError(f"{what}: no room for about {_size(estimate)} in {str(folder)!r}, whose "
                                  f"file system has {_size(free)} free ({os.strerror(errno.ENOSPC)})", errno.ENOSPC)
            reserve = max(1, min(estimate, MAX_RESERVE))
            try:
                os.posix_fallocate(fd, 0, reserve)
            except AttributeError:  # no posix_fallocate (macOS): a write shows a full disk too
                os.write(fd, b"\0")
            except OSError as err:
                if err.errno not in (errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                    raise
                os.write(fd, b"\0")  # the file system cannot preallocate: write a byte instead
        finally:
            os.close(fd)
    except OutputError:
        raise
    except OSError as err:
        if err.errno in (errno.ENOSPC, errno.EDQUOT):
            text = f"no room for about {_size(max(estimate, 1))} in {str(folder)!r} ({reason(err)})"
        else:
            text = f"cannot create a file in {str(folder)!r} ({reason(err)})"
        raise OutputError(f"{what}: {text}", err.errno) from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def _size(n: float) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{int(n)} bytes"


@contextlib.contextmanager
def atomic_path(path, field: str = "output file"):
    """A temporary path beside ``path`` (same suffix) that becomes ``path`` when the block succeeds and
    is removed when it fails or is interrupted (KeyboardInterrupt, the CLI's SIGTERM): the file is whole
    or absent. An OSError of the block or of the rename is raised as OutputError naming ``path``."""
    path = Path(path)
    name = str(path)
    tmp = None
    try:
        with _signals_deferred():
            fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent or ".")
        os.close(fd)
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a finished file gets the usual permissions
        os.replace(tmp, path)
        tmp = None
    except BaseException as err:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        if isinstance(err, DynmodelsError) or not isinstance(err, (OSError, RuntimeError)):
            raise
        text = reason(err)
        if isinstance(err, RuntimeError):  # mediapy: "Error writing '<tmp>': <ffmpeg's stderr, lines>"
            if tmp is None or os.path.basename(tmp) not in text:
                raise
            lines = [re.sub(r"^(\[[^]]*\]\s*)+", "", ln).strip() for ln in text.splitlines()]
            text = "ffmpeg: " + ([ln for ln in lines if ln][-1])  # its last word: the reason
        if tmp is not None:
            text = text.replace(tmp, name).replace(os.path.basename(tmp), path.name)
        errno_ = err.errno if isinstance(err, OSError) else None
        raise OutputError(f"{field} {name!r} could not be written: {text}", errno_) from err


def write_atomic(path, write, field: str = "output file") -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, then rename: the file is whole or absent."""
    with atomic_path(path, field) as tmp, open(tmp, "wb") as fh:
        write(fh)
    return Path(path)
