"""User-facing errors: each carries a one-line message and is shown without a traceback."""

from __future__ import annotations


class GaitsynthError(ValueError):
    """Bad input (configuration, file, option): the message names the problem in one line."""


class ConfigError(GaitsynthError):
    """An invalid robot, terrain, simulator or experiment configuration."""


class FileFormatError(GaitsynthError):
    """A file that is missing, truncated, malformed or of another format."""
