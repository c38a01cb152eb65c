"""Write docs/results/index.md: one row per generated results page, its title (first
line) and the command that writes it (third line, ``Regenerate: `COMMAND` ...``).

Run from the repository root after a results page is added or its command changes:
``python docs/hooks/results_index.py``; ``tests/test_docs_howto.py`` fails until the
index matches the pages.
"""

from __future__ import annotations

import re
from pathlib import Path

RESULTS = Path(__file__).resolve().parents[1] / "results"
HEAD = """# Results

The pages below are written by commands, never edited by hand. Each page's third line
names the command that writes it (OUT is any folder: the command writes the page as a
`report.md` under it), so a page can be checked by rerunning its command and
comparing. A `gaitsynth experiment` page holds nothing that changes between two runs
of its command (its wall time is in the `results.json` beside it); the learner
comparisons also report wall times, which depend on the machine. This table is
written by `python docs/hooks/results_index.py`.

| Page | Command |
| --- | --- |
"""


def rows() -> list[tuple[str, str, str]]:
    """(path relative to docs/results, title, command) of every results page."""
    out = []
    for page in sorted(RESULTS.rglob("*.md")):
        rel = page.relative_to(RESULTS).as_posix()
        if rel == "index.md":
            continue
        lines = page.read_text().splitlines() + ["", "", ""]
        m = re.match(r"Regenerate: `([^`]+)`", lines[2])
        if not m:
            raise SystemExit(f"docs/results/{rel}: the third line names no command")
        out.append((rel, lines[0].removeprefix("# ").strip(), m.group(1)))
    return out


def render() -> str:
    body = "".join(f"| [{title}]({rel}) | `{cmd}` |\n" for rel, title, cmd in rows())
    return HEAD + body


if __name__ == "__main__":
    (RESULTS / "index.md").write_text(render())
