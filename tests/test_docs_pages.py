"""The decision pages stay short and complete, and the changelog exists.

docs/decisions/ holds one page per decision (issue 38): each at most 400 words with
the sections What, Why, Alternative and Evidence, every page listed in the index and
the index linking no page that is missing. CHANGELOG.md holds the history and keeps
an ``## [Unreleased]`` section for the next release's entries.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DECISIONS = ROOT / "docs" / "decisions"
MAX_WORDS = 400
HEADINGS = ("What", "Why", "Alternative", "Evidence")


def decision_pages() -> list[Path]:
    """Every decision page, the index left out."""
    return sorted(p for p in DECISIONS.glob("*.md") if p.name != "index.md")


def test_there_are_decision_pages_and_no_single_file() -> None:
    assert len(decision_pages()) >= 20
    assert not (ROOT / "docs" / "decisions.md").exists()


def test_every_decision_page_is_short_and_has_the_four_sections() -> None:
    for page in decision_pages():
        text = page.read_text(encoding="utf-8")
        words = len(text.split())  # what `wc -w` counts
        assert words <= MAX_WORDS, f"{page.name}: {words} words"
        assert text.startswith("# "), f"{page.name}: no title"
        found = re.findall(r"^## (.+?)\s*$", text, flags=re.MULTILINE)
        assert found == list(HEADINGS), f"{page.name}: sections {found}"
        for heading in HEADINGS:
            body = text.split(f"## {heading}", 1)[1].split("\n## ", 1)[0]
            assert body.strip(), f"{page.name}: empty {heading}"


def test_the_index_links_every_page_and_no_missing_one() -> None:
    index = (DECISIONS / "index.md").read_text(encoding="utf-8")
    linked = set(re.findall(r"\]\(([a-z0-9-]+\.md)\)", index))
    names = {p.name for p in decision_pages()}
    assert names - linked == set(), "pages missing from the index"
    assert linked - names == set(), "index links pages that do not exist"


def test_links_between_decision_pages_resolve() -> None:
    for page in [*decision_pages(), DECISIONS / "index.md"]:
        for target in re.findall(r"\]\(([^)#\s]+\.md)(?:#[^)]*)?\)", page.read_text("utf-8")):
            assert (page.parent / target).resolve().is_file(), f"{page.name} -> {target}"


def test_the_changelog_has_an_unreleased_section() -> None:
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert changelog.startswith("# Changelog")
    assert re.search(r"^## \[Unreleased\]\s*$", changelog, flags=re.MULTILINE)
