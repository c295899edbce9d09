"""MuJoCo's own warnings, caught: never on stdout or in a MUJOCO_LOG.TXT, but in the error message.

MuJoCo's C function ``mju_warning`` (called the first time an mjData meets a warning: instability, a bad
qacc, a full contact buffer) prints ``WARNING: ...`` to the process's stdout and appends it to
``MUJOCO_LOG.TXT`` in the current directory, unless a user handler is installed. ``capture`` installs one
for the duration of a block and records the texts::

    with mjwarn.capture() as log:
        mujoco.mj_step(m, d)
    log.messages        # ('Nan, Inf or huge value in QACC at DOF 0. The simulation is unstable. ...',)
    mjwarn.describe(log.messages)   # 'MuJoCo said: "Nan, Inf or huge value in QACC ..."' ('' if none)
    mjwarn.current()                # the calling thread's innermost open block's Log (None outside)

Blocks nest and may run in several threads at once: a lock and a depth counter install the handler when
the first block opens and put the previous handler (usually none: MuJoCo's default) back when the last
one closes. MuJoCo calls the handler from whatever thread warned, including ``mujoco.rollout``'s worker
threads (measured: it is called there, without deadlock, since rollout releases the GIL while it waits),
and does not say which mjData warned, so a block's ``messages`` are every warning the process emitted
while it was open, from any thread.

The handler is the ``append`` of a plain list, a builtin: no Python bytecode runs inside MuJoCo's
callback, so no Python signal handler (SIGINT's KeyboardInterrupt, the CLI's SIGTERM) can raise there.
An exception escaping the callback would abort the process (the binding cannot unwind through MuJoCo's C
code; measured: "libc++abi: terminating").
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterable, Iterator

import mujoco

_lock = threading.Lock()
_depth = 0
_previous = None
_record: list[str] = []  # every message since the outermost block opened; only ever appended to then
_open = threading.local()  # .logs: this thread's open blocks, innermost last


class Log:
    """The MuJoCo warnings of one ``capture`` block (``messages``: their texts, in order)."""

    def __init__(self, start: int):
        self._start = start
        self._final: tuple[str, ...] | None = None

    @property
    def messages(self) -> tuple[str, ...]:
        if self._final is not None:
            return self._final
        return tuple(_record[self._start:])

    def _close(self) -> None:
        self._final = tuple(_record[self._start:])

    def describe(self, limit: int = 3) -> str:
        """``describe(self.messages, limit)``."""
        return describe(self.messages, limit)

    def __repr__(self) -> str:
        return f"mjwarn.Log({self.messages!r})"


@contextlib.contextmanager
def capture() -> Iterator[Log]:
    """Record MuJoCo's warnings in the block instead of printing them and writing MUJOCO_LOG.TXT."""
    global _depth, _previous
    with _lock:
        if _depth == 0:
            _previous = mujoco.get_mju_user_warning()
            _record.clear()
            mujoco.set_mju_user_warning(_record.append)
        _depth += 1
        log = Log(len(_record))
    stack = _open.__dict__.setdefault("logs", [])
    stack.append(log)
    try:
        yield log
    finally:
        stack.remove(log)
        with _lock:
            log._close()
            _depth -= 1
            if _depth == 0:
                mujoco.set_mju_user_warning(_previous)
                _previous = None
                _record.clear()


def current() -> Log | None:
    """The innermost open ``capture`` block of the calling thread, or None: for code deep inside a run
    (a step that raises) to put what MuJoCo said into its error, ``current().describe()``."""
    stack = getattr(_open, "logs", None)
    return stack[-1] if stack else None


def describe(messages: Iterable[str], limit: int = 3) -> str:
    """The warnings for an error message: ``MuJoCo said: "A"; "B" (3 times)`` (repeats counted, at most
    ``limit`` distinct texts, then how many more), or ``""`` when there are none."""
    counts: dict[str, int] = {}
    for text in messages:
        text = " ".join(str(text).split())
        if text:
            counts[text] = counts.get(text, 0) + 1
    if not counts:
        return ""
    parts = [f'"{text}"' + (f" ({n} times)" if n > 1 else "") for text, n in list(counts.items())[:limit]]
    more = len(counts) - limit
    return "MuJoCo said: " + "; ".join(parts) + (f"; and {more} other warning(s)" if more > 0 else "")
