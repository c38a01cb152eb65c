"""MkDocs hook: the command-line reference page, rendered from the typer app at build time.

``reference/cli.md`` is not a file in the repository: each build writes it from
``gaitsynth --help`` and every ``gaitsynth COMMAND --help`` (the same click objects the
command line runs), so it names the options as they are today and cannot go stale.
"""

from __future__ import annotations

from typing import Any

import typer
from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import File, Files

PAGE = "reference/cli.md"
WIDTH = 88  # columns the help is wrapped to


def _commands(cmd: Any, path: list[str], parent: Any = None):
    """(path, help) of ``cmd`` and of every command under it, in the order help lists.

    ``cmd`` is one of typer's click commands (typer carries its own click, so a group is
    known by its ``list_commands``); the help is what ``gaitsynth ... --help`` prints,
    WIDTH columns wide."""
    ctx = cmd.context_class(cmd, info_name=path[-1], parent=parent, max_content_width=WIDTH,
                            terminal_width=WIDTH)  # fmt: skip
    yield path, cmd.get_help(ctx)
    if hasattr(cmd, "list_commands"):
        for name in cmd.list_commands(ctx):
            sub = cmd.get_command(ctx, name)
            if sub is not None and not sub.hidden:
                yield from _commands(sub, [*path, name], ctx)


def render() -> str:
    """The page's markdown: one section per command, its help in a code block."""
    from gaitsynth.cli import app

    root = typer.main.get_command(app)
    lines = [
        "# Command line",
        "",
        "Generated when the site is built (`docs/hooks/cli.py`) from each command's",
        "`--help`; `gaitsynth COMMAND --help` prints the same text. Bad input ends with",
        "one line `error: ...` on stderr and exit code 2.",
        "",
    ]
    for path, text in _commands(root, ["gaitsynth"], None):
        lines += [f"## `{' '.join(path)}`", "", "```text", text.rstrip(), "```", ""]
    return "\n".join(lines)


def on_files(files: Files, config: MkDocsConfig) -> Files:
    """Add the generated page to the site's files (replacing any file of that name)."""
    old = files.get_file_from_path(PAGE)
    if old is not None:
        files.remove(old)
    files.append(File.generated(config, PAGE, content=render()))
    return files
