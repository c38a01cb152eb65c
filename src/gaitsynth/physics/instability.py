"""MuJoCo's warnings during a walk: read its counters, keep its text, write no file.

MuJoCo counts each warning in ``mjData.warning`` and hands the text of a warning's
first occurrence to its warning handler, which by default prints it and appends it to
MUJOCO_LOG.TXT in the working folder. A walk keeps the text instead, for its duration
only (docs/decisions/mujoco-warnings.md). MuJoCo's handler is one for the process;
walks on several threads at once share it, each keeping its own thread's text."""

from __future__ import annotations

import functools
import sys
import threading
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
    return any(number[w] for w in _unstable_index(mj))


@functools.cache
def _unstable_index(mj: Any) -> list[int]:
    """The indices of ``UNSTABLE``'s warnings in MuJoCo's counters."""
    return [int(getattr(mj.mjtWarning, w)) for w in UNSTABLE]


class _Router:
    """The process's MuJoCo warning handler while some thread keeps warnings: a warning
    goes to the innermost list its own thread keeps (MuJoCo calls the handler in the
    thread that stepped); a thread that keeps none hands it to the handler set before,
    or, where that is MuJoCo's default, to stderr (never a file). Installed by the first
    ``warnings_kept`` to open, put back by the last to close."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.local = threading.local()  #: .stack: the lists this thread keeps, innermost last
        self.open = 0  #: warnings_kept blocks open in all threads
        self.previous: Callable[[str], None] | None = None

    def stack(self) -> list[list[str]]:
        if not hasattr(self.local, "stack"):
            self.local.stack = []
        return self.local.stack

    def __call__(self, text: str) -> None:
        stack = self.stack()
        if stack:
            stack[-1].append(text)
        elif self.previous is not None:
            self.previous(text)
        else:
            print(f"MuJoCo warning: {text}", file=sys.stderr)


_ROUTER = _Router()


@contextmanager
def warnings_kept(mj: Any) -> Iterator[list[str]]:
    """For the block's duration, MuJoCo's warnings of this thread go to the list yielded
    instead of stdout and MUJOCO_LOG.TXT; the handler set before (the process's, maybe
    the user's) is put back when the last block open in any thread closes. Blocks on
    several threads at once each keep their own thread's text; a thread of the user's
    program stepping MuJoCo meanwhile has its warnings handed to the handler set
    before (or stderr, where that was MuJoCo's default)."""
    kept: list[str] = []
    r = _ROUTER
    with r.lock:
        if r.open == 0:
            r.previous = mj.get_mju_user_warning()
            mj.set_mju_user_warning(r)
        r.open += 1
    stack = r.stack()
    stack.append(kept)
    try:
        yield kept
    finally:
        stack.pop()
        with r.lock:
            r.open -= 1
            if r.open == 0:
                mj.set_mju_user_warning(r.previous)
                r.previous = None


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
