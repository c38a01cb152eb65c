"""The documentation site cannot rot: every ``python`` block of the how-to pages and of
getting started runs (a page's blocks in order, in one namespace, as a reader would
paste them), getting started names only real commands and options, every page the
nav names exists, the results index lists every results page with the command its
third line names, and the site's hooks render what they should."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
HOWTO = sorted((DOCS / "how-to").glob("*.md"))
#: pages whose python blocks must run: the how-to pages and getting started
RUNNABLE = [*HOWTO, DOCS / "getting-started.md"]
FENCE = re.compile(r"^```python\n(.*?)^```", re.M | re.S)
#: pages the site's build writes itself (docs/hooks), not files in docs/
GENERATED = {"reference/cli.md"}


def python_blocks(page: Path) -> list[str]:
    """The page's ```python blocks, in order."""
    return FENCE.findall(page.read_text())


def test_every_howto_page_has_code():
    assert [p.name for p in HOWTO] == [
        "new-reward.md", "new-robot.md", "new-rule-base.md", "new-terrain.md",
    ]  # fmt: skip
    for page in HOWTO:
        assert python_blocks(page), f"{page.name} has no python block"


@pytest.mark.parametrize("page", RUNNABLE, ids=[p.stem for p in RUNNABLE])
def test_page_code_runs(page, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # files a page writes land here
    namespace: dict = {"__name__": f"howto_{page.stem.replace('-', '_')}"}
    for k, code in enumerate(python_blocks(page)):
        exec(compile(code, f"{page.name} block {k + 1}", "exec"), namespace)
    assert capsys.readouterr().out.strip(), f"{page.name} printed nothing"


def nav_files(nav: list) -> list[str]:
    """Every file the mkdocs nav names (entries ``title: file``, bare files, sections)."""
    out: list[str] = []
    for entry in nav:
        items = entry.values() if isinstance(entry, dict) else [entry]
        for v in items:
            out += nav_files(v) if isinstance(v, list) else [v]
    return out


def load_mkdocs() -> dict:
    yaml = pytest.importorskip("yaml")  # PyYAML comes with mkdocs (the docs extra)
    return yaml.safe_load((ROOT / "mkdocs.yml").read_text())


def test_every_nav_page_exists():
    files = nav_files(load_mkdocs()["nav"])
    assert "index.md" in files and "reference/cli.md" in files
    missing = [f for f in files if f not in GENERATED and not (DOCS / f).is_file()]
    assert not missing, f"nav names pages that do not exist: {missing}"


def test_nav_walker_finds_nested_entries():
    nav = [{"A": "a.md"}, "b.md", {"S": [{"C": "c.md"}, {"T": ["d.md"]}]}]
    assert nav_files(nav) == ["a.md", "b.md", "c.md", "d.md"]


def results_pages() -> dict[str, str]:
    """Every generated results page (relative to docs/results) and the command its
    third line names (``Regenerate: `COMMAND` ...``)."""
    out = {}
    for page in sorted((DOCS / "results").rglob("*.md")):
        rel = page.relative_to(DOCS / "results").as_posix()
        if rel == "index.md":
            continue
        lines = page.read_text().splitlines()
        m = re.match(r"Regenerate: `([^`]+)`", lines[2] if len(lines) > 2 else "")
        assert m, f"docs/results/{rel}: the third line does not name its command"
        out[rel] = m.group(1)
    return out


def test_results_index_lists_every_page_with_its_command():
    index = (DOCS / "results" / "index.md").read_text()
    rows = dict(re.findall(r"^\| \[[^\]]+\]\(([^)]+)\) \| `([^`]+)` \|", index, re.M))
    assert rows == results_pages()


def getting_started_commands() -> list[list[str]]:
    """The ``gaitsynth ...`` command lines of the getting-started page's bash blocks
    (comments dropped), as tokens."""
    text = (DOCS / "getting-started.md").read_text()
    out = []
    for block in re.findall(r"^```bash\n(.*?)^```", text, re.M | re.S):
        for line in block.splitlines():
            tokens = line.split("#")[0].split()
            if tokens[:1] == ["gaitsynth"]:
                out.append(tokens[1:])
    return out


def test_getting_started_names_only_real_commands_and_options():
    import typer

    from gaitsynth.cli import app

    root = typer.main.get_command(app)
    ctx = root.context_class(root, info_name="gaitsynth")
    lines = getting_started_commands()
    assert len(lines) >= 8
    for tokens in lines:
        if tokens == ["--version"]:
            continue
        cmd = root.get_command(ctx, tokens[0])
        assert cmd is not None, f"gaitsynth {tokens[0]}: no such command"
        known = {o for p in cmd.params for o in (*p.opts, *p.secondary_opts)}
        unknown = [t for t in tokens[1:] if t.startswith("-") and t not in known]
        assert not unknown, f"gaitsynth {' '.join(tokens)}: unknown options {unknown}"


def load_hook(name: str):
    """A module of docs/hooks (the site's build scripts), imported from its file."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        f"docs_hook_{name}", DOCS / "hooks" / f"{name}.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_cli_page_renders_every_command_help():
    pytest.importorskip("mkdocs")
    import typer

    from gaitsynth.cli import app

    page = load_hook("cli").render()
    root = typer.main.get_command(app)
    names = root.list_commands(root.context_class(root, info_name="gaitsynth"))
    assert len(names) >= 10
    for name in names:
        assert f"## `gaitsynth {name}`" in page
        assert f"Usage: gaitsynth {name} [OPTIONS]" in page


def test_docstring_rst_becomes_markdown():
    pytest.importorskip("griffe")
    md = load_hook("griffe_rst").markdown
    text = """Arrays::

    x = 1

============  ==========
key           meaning
============  ==========
legs          leg names,
              in order
extra_<name>  a signal
============  ==========
See :func:`run` and :class:`~gaitsynth.trace.Trace`."""
    out = md(text).splitlines()
    assert out[0] == "Arrays:" and out[2] == "    x = 1"
    assert out[4:8] == [
        "| key | meaning |",
        "| --- | --- |",
        "| legs | leg names, in order |",
        "| extra_&lt;name> | a signal |",
    ]
    assert out[-1] == "See `run` and `gaitsynth.trace.Trace`."


def test_reference_documents_fields_and_commented_attributes():
    griffe = pytest.importorskip("griffe")
    ext = griffe.load_extensions(str(DOCS / "hooks" / "griffe_rst.py"))
    src = [str(ROOT / "src")]
    config = griffe.load("gaitsynth.robot.config", search_paths=src, extensions=ext)
    coxa = config["RobotConfig"]["coxa"].docstring.value
    assert coxa == "Coxa link length, m. Default: `0.06`."
    assert config["LegMount"]["name"].docstring.value.endswith("Required.")
    sim = griffe.load("gaitsynth.robot.simulator", search_paths=src, extensions=ext)
    assert sim["HexapodState"]["tip"].docstring.value == "(B, n, 3) tip positions in leg frames"
    trace = griffe.load("gaitsynth.trace", search_paths=src, extensions=ext)
    assert "| body_x | (T,) |" in trace.docstring.value  # the reST table, as Markdown
