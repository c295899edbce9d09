"""How large a run may be: a cap on the memory a run's arrays (states, inputs, frames) would take.

The cap is checked before any work is done, so a run that could not fit fails at once with the number
of steps and the memory it would take, instead of growing for minutes into a ``MemoryError``. The
default is 4 GB; set the environment variable ``DYNMODELS_MAX_RUN_BYTES`` (a number of bytes, e.g.
``16e9``) or call ``set_max_run_bytes`` to change it.
"""

from __future__ import annotations

import os

from .errors import InputError

ENV = "DYNMODELS_MAX_RUN_BYTES"
DEFAULT_MAX_RUN_BYTES = 4e9

_override: float | None = None


def set_max_run_bytes(value: float | None) -> None:
    """Set the cap in bytes for this process (None: back to the environment variable or the default)."""
    global _override
    if value is not None:
        try:
            value = float(value)
        except (TypeError, ValueError, OverflowError):
            raise InputError(f"max_run_bytes must be a number of bytes > 0, got {value!r}") from None
        if not value > 0 or value == float("inf"):
            raise InputError(f"max_run_bytes must be a finite number of bytes > 0, got {value!r}")
    _override = value


def max_run_bytes() -> float:
    """The cap in bytes: ``set_max_run_bytes``, else ``$DYNMODELS_MAX_RUN_BYTES``, else 4 GB."""
    if _override is not None:
        return _override
    text = os.environ.get(ENV)
    if text is None:
        return DEFAULT_MAX_RUN_BYTES
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"${ENV} must be a number of bytes, got {text!r}") from None
    if not 0 < value < float("inf"):
        raise InputError(f"${ENV} must be a finite number of bytes > 0, got {text!r}")
    return value


def _gb(n: float) -> str:
    return f"{n / 1e9:.3g} GB"


def check_size(what: str, count: float, bytes_each: float, hint: str) -> None:
    """Raise InputError when ``count`` items (steps, frames) of ``bytes_each`` exceed the cap.

    ``what`` names the items ("steps"), ``hint`` the fields to change ("shorten t_final or raise dt").
    """
    total = float(count) * float(bytes_each)
    cap = max_run_bytes()
    if total > cap:
        raise InputError(f"the run would take {count:.6g} {what} and about {_gb(total)} of memory, above "
                         f"the cap of {_gb(cap)} (${ENV} or dynmodels.limits.set_max_run_bytes); {hint}")
