"""The ``gaitsynth`` command line.

Every bad input (unknown leg, negative steps, malformed terrain file, invalid robot
configuration, unknown option, an output folder that is a file or not writable) ends
with one line ``error: ...`` on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import sys

import typer
from pydantic import ValidationError

from gaitsynth.cli import benchmark, learn, physics, replay, studies, walk  # noqa: F401  (each registers its commands)
from gaitsynth.cli.common import CLICK_ERROR, app
from gaitsynth.errors import GaitsynthError
from gaitsynth.robot.config import format_validation_error

__all__ = ["app", "main"]


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the app, turning every input error into one line and exit 2."""
    cmd = typer.main.get_command(app)
    try:
        rv = cmd.main(args=argv, prog_name="gaitsynth", standalone_mode=False)
    except typer.Abort:
        print("error: aborted", file=sys.stderr)
        return 130
    except CLICK_ERROR as exc:
        if type(exc).__name__.startswith("NoArgsIsHelp"):
            print(exc.format_message())  # type: ignore[attr-defined]
            return 0
        msg = exc.format_message().strip().splitlines()  # type: ignore[attr-defined]
        print(f"error: {msg[0] if msg else type(exc).__name__}", file=sys.stderr)
        return 2
    except GaitsynthError as exc:
        print(f"error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    except ValidationError as exc:  # a setting built from options: name the field
        print(f"error: {format_validation_error(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # an output path that is a file, a folder not writable, ...
        print(f"error: {_os_error(exc)}", file=sys.stderr)
        return 2
    return int(rv) if isinstance(rv, int) else 0


def _os_error(exc: OSError) -> str:
    """'PATH: reason' of a file system error (the path the call was given)."""
    reason = exc.strerror or (str(exc).splitlines() or [type(exc).__name__])[0]
    return f"{exc.filename}: {reason}" if exc.filename is not None else reason


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
