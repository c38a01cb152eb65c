"""Griffe extension: the reStructuredText bits of the package's docstrings, as Markdown.

The docstrings are plain prose read in a terminal as much as on the site; a few use
reST that Markdown would print as it stands. Before mkdocstrings renders a docstring
this rewrites, in its text only (the source files are untouched):

* simple tables (``=====  =====`` borders) into pipe tables;
* roles (``:func:`name```, ``:class:`~pkg.Name```, ``:mod:``, ``:meth:``...) into code;
* a paragraph ending in ``::`` (a literal block follows) into one ending in ``:``;

and gives attributes with no docstring one: the ``#:`` comment on or above their line
(the package's way to document an attribute; griffe reads only docstrings), or, for a
field of a pydantic model, its ``Field(description=...)`` (or its default), so the
reference lists every setting and every array of a state.
"""

from __future__ import annotations

import ast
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


def field_doc(value: str | None) -> str:
    """A pydantic field's docstring from its value's source: ``Field(...)``'s
    ``description`` (with its default), else the default itself, else "Required."."""
    if value is None:
        return "Required."
    try:
        call = ast.parse(value, mode="eval").body
    except SyntaxError:
        return f"Default: `{value}`."
    if not (isinstance(call, ast.Call) and ast.unparse(call.func).endswith("Field")):
        return f"Default: `{value}`."
    kw = {k.arg: k.value for k in call.keywords if k.arg}
    desc = kw.get("description")
    text = desc.value if isinstance(desc, ast.Constant) and isinstance(desc.value, str) else ""
    if call.args:
        default = f"Default: `{ast.unparse(call.args[0])}`."
    elif "default" in kw:
        default = f"Default: `{ast.unparse(kw['default'])}`."
    elif "default_factory" in kw:
        default = f"Default: `{ast.unparse(kw['default_factory'])}()`."
    else:
        default = "Required."
    return f"{text[:1].upper()}{text[1:]}. {default}" if text else default


def comment_doc(obj: griffe.Object) -> str | None:
    """The ``#:`` comment of an attribute: trailing its first line, or the run of ``#:``
    lines just above it; None if there is none."""
    if obj.lineno is None or obj.filepath is None:
        return None
    try:
        lines = obj.lines_collection[obj.filepath]
    except KeyError:
        return None
    first = lines[obj.lineno - 1]
    if "#:" in first:
        return first.split("#:", 1)[1].strip() or None
    above: list[str] = []
    k = obj.lineno - 2
    while k >= 0 and lines[k].strip().startswith("#:"):
        above.insert(0, lines[k].strip()[2:].strip())
        k -= 1
    return " ".join(above) or None


def document_attributes(parent: griffe.Object, pydantic: bool) -> None:
    """Give ``parent``'s public attributes without a docstring one (``comment_doc``,
    then, in a pydantic model, ``field_doc``)."""
    for name, member in parent.members.items():
        if member.is_alias or not member.is_attribute or member.docstring is not None:
            continue
        if name.startswith("_") or name == "model_config" or "property" in member.labels:
            continue
        text = comment_doc(member)
        if text is None and pydantic and member.annotation is not None:
            text = field_doc(None if member.value is None else str(member.value))
        if text is not None:
            member.docstring = griffe.Docstring(markdown(text), parent=member)


class RstToMarkdown(griffe.Extension):
    """Rewrite each docstring's reST bits as Markdown when griffe loads it, and document
    the fields of pydantic models from their ``Field`` descriptions."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = markdown(obj.docstring.value)

    def on_class_members(self, *, cls: griffe.Class, **kwargs: Any) -> None:
        pydantic = any(str(b).split(".")[-1] == "BaseModel" for b in cls.bases)
        document_attributes(cls, pydantic)

    def on_module_members(self, *, mod: griffe.Module, **kwargs: Any) -> None:
        document_attributes(mod, pydantic=False)
