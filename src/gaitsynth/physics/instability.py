"""MuJoCo's warnings during a walk: read its counters, keep its text, write no file.

MuJoCo counts each warning in ``mjData.warning`` and hands the text of a warning's
first occurrence to its warning handler, which by default prints it and appends it to
MUJOCO_LOG.TXT in the working folder. A walk keeps the text instead, for its duration
only (docs/decisions/mujoco-warnings.md)."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

from gaitsynth.errors import ConfigError

#: MuJoCo's warnings that say the simulation is unstable (it resets the state on them)
UNSTABLE = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")
F = TypeVar("F", bound=Callable[..., Any])


def mujoco_module() -> Any:
    """The mujoco package, or a ConfigError saying how to install it."""
    try:
        import mujoco
    except ImportError:
        raise ConfigError("physics needs MuJoCo: pip install 'gaitsynth[physics]'") from None
    return mujoco


def warning_counts(mj: Any, data: Any) -> dict[str, int]:
    """MuJoCo's warning counters of ``data`` that are not zero, by name."""
    out = {}
    for name, w in mj.mjtWarning.__members__.items():
        if name != "mjNWARNING" and int(data.warning[w].number):
            out[name] = int(data.warning[w].number)
    return out


def unstable(mj: Any, data: Any) -> bool:
    """Whether MuJoCo has reported an instability (``UNSTABLE``) on ``data``."""
    number = data.warning.number  # (mjNWARNING,) counters
    return any(number[getattr(mj.mjtWarning, w)] for w in UNSTABLE)


@contextmanager
def warnings_kept(mj: Any) -> Iterator[list[str]]:
    """For the block's duration, MuJoCo's warnings go to the list yielded instead of
    stdout and MUJOCO_LOG.TXT; the handler set before (the process's, maybe the user's)
    is put back after. MuJoCo's handler is process-wide: a thread of the user's program
    stepping MuJoCo meanwhile would have its warnings kept here too."""
    kept: list[str] = []
    previous = mj.get_mju_user_warning()
    mj.set_mju_user_warning(kept.append)
    try:
        yield kept
    finally:
        mj.set_mju_user_warning(previous)


def keeping_warnings(fn: F) -> F:
    """``fn`` (returning an object with ``warning_messages``) run inside ``warnings_kept``,
    the text kept put into its result."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with warnings_kept(mujoco_module()) as kept:
            out = fn(*args, **kwargs)
        out.warning_messages = kept
        return out

    return wrapper  # type: ignore[return-value]
