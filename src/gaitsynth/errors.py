"""User-facing errors: each carries a one-line message and is shown without a traceback."""

from __future__ import annotations

from pydantic import ConfigDict


class GaitsynthError(ValueError):
    """Bad input (configuration, file, option): the message names the problem in one line."""


class ConfigError(GaitsynthError):
    """An invalid robot, terrain, simulator or experiment configuration."""


class FileFormatError(GaitsynthError):
    """A file that is missing, truncated, malformed or of another format."""


#: the largest counts that options and files may give: steps of a run or session, robots
#: (seeds, sessions, courses), and a seed
MAX_STEPS = 10**8
MAX_ROBOTS = 10**5
MAX_SEED = 2**63 - 1

#: the model configuration of every validated settings object: immutable, no unknown
#: fields, and no NaN or infinity in any number (each range is on its field)
STRICT = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)
