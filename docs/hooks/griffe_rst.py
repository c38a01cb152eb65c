"""Griffe extension: the reStructuredText bits of the package's docstrings, as Markdown.

The docstrings are plain prose read in a terminal as much as on the site; a few use
reST that Markdown would print as it stands. Before mkdocstrings renders a docstring
this rewrites, in its text only (the source files are untouched):

* simple tables (``=====  =====`` borders) into pipe tables;
* roles (``:func:`name```, ``:class:`~pkg.Name```, ``:mod:``, ``:meth:``...) into code;
* a paragraph ending in ``::`` (a literal block follows) into one ending in ``:``.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

BORDER = re.compile(r"^(\s*)(=+)( +=+)+\s*$")
ROLE = re.compile(r":(?:func|class|mod|meth|attr|data|obj|exc|const):`~?([^`]+)`")
LITERAL = re.compile(r"(\S)::$", re.M)


def _columns(border: str) -> list[tuple[int, int]]:
    """(start, end) of each column of a table border line."""
    return [(m.start(), m.end()) for m in re.finditer(r"=+", border)]


def _cells(line: str, cols: list[tuple[int, int]]) -> list[str]:
    """A row cut at the columns' starts (the last column runs to the end of the line)."""
    starts = [s for s, _ in cols] + [len(line) + 1]
    return [line[starts[i] : starts[i + 1]].strip() for i in range(len(cols))]


def _cell(text: str) -> str:
    """A table cell's text for Markdown: pipes escaped, and angle brackets outside code
    spans (``extra_<name>``) as entities, not HTML tags."""
    parts = re.split(r"(`+[^`]*`+)", text.replace("|", "\\|"))
    return "".join(p if p.startswith("`") else p.replace("<", "&lt;") for p in parts)


def _pipe(cells: list[str]) -> str:
    return "| " + " | ".join(_cell(c) for c in cells) + " |"


def tables(text: str) -> str:
    """Every reST simple table of ``text`` (border, header, border, rows, border) as a
    Markdown pipe table; a row whose first cell is empty continues the one above."""
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        m = BORDER.match(lines[i])
        ends = [j for j in range(i + 1, len(lines)) if lines[j].strip() == lines[i].strip()]
        if not m or len(ends) < 2:
            out.append(lines[i])
            i += 1
            continue
        cols = _columns(lines[i])
        head, body_end = lines[i + 1 : ends[0]], ends[1]
        rows: list[list[str]] = []
        for line in lines[ends[0] + 1 : body_end]:
            if not line.strip():
                continue
            cells = _cells(line, cols)
            if rows and not cells[0]:
                rows[-1] = [f"{a} {b}".strip() for a, b in zip(rows[-1], cells, strict=True)]
            else:
                rows.append(cells)
        header = [" ".join(c).strip() for c in zip(*(_cells(h, cols) for h in head), strict=True)]
        if out and out[-1].strip():
            out.append("")
        out += [_pipe(header), _pipe(["---"] * len(cols)), *(_pipe(r) for r in rows)]
        if body_end + 1 < len(lines) and lines[body_end + 1].strip():
            out.append("")
        i = body_end + 1
    return "\n".join(out)


def markdown(text: str) -> str:
    """``text`` with its reST tables, roles and literal-block markers made Markdown."""
    if "==" in text:
        text = tables(text)
    text = ROLE.sub(lambda m: f"`{m.group(1)}`", text)
    return LITERAL.sub(r"\1:", text)


class RstToMarkdown(griffe.Extension):
    """Rewrite each docstring's reST bits as Markdown when griffe loads it."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = markdown(obj.docstring.value)
