"""The house rules (docs/architecture.md): data flows one way, modules stay small, the
top level stays short, and the README's library example runs on the top-level names."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import gaitsynth

PKG = Path(gaitsynth.__file__).parent
README = Path(__file__).resolve().parents[1] / "README.md"

BASE = {"errors", "fileio"}
#: NumPy's AVX-512 loops off before NumPy loads: imported by the package first, imports none
PORTABLE = {"portable"}
#: which parts of gaitsynth each part may import (itself always); a part is a subpackage
#: or a top-level module, "" is the package's own ``__init__`` (the user's front door)
ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "portable": set(),
    "fileio": {"errors"},
    "garic": {"errors"},  # the generic learner knows nothing of legs (errors: STRICT)
    "robot": BASE,
    "trace": BASE | {"robot"},
    "analysis": BASE | {"robot", "trace"},
    "runner": BASE | {"robot", "trace"},
    "gaits": BASE | {"robot"},
    "synth": BASE | {"garic", "robot", "gaits", "trace", "analysis", "runner"},
    "viz": BASE | {"robot", "trace", "analysis"},  # reads traces, never runs a robot
    "envs": BASE | {"robot", "synth", "trace", "viz"},  # Gymnasium's view of the robot
    "learners": BASE | {"garic", "synth"},  # the registry of learners: names and settings
    "physics": BASE | {"robot", "trace", "analysis", "runner", "gaits", "viz"},  # gaits: its checks
    "agents": BASE
    | {"garic", "robot", "synth", "trace", "analysis", "runner", "envs", "experiments", "viz"}
    | {"learners"},
    "experiments": BASE
    | {"garic", "robot", "gaits", "synth", "trace", "analysis", "runner", "viz", "physics"}
    | {"learners"},
    "benchmark": BASE
    | {"robot", "gaits", "synth", "trace", "analysis", "runner", "viz", "experiments"}
    | {"physics", "learners"},  # the rescue suite: walks every controller, trains the learners
    "cli": BASE
    | {"garic", "robot", "gaits", "synth", "trace", "analysis", "runner", "viz", "experiments"}
    | {"agents", "physics", "benchmark", "learners"},
    "__main__": {"cli"},
    "": BASE | PORTABLE | {"robot", "gaits", "synth", "trace", "analysis", "runner", "envs"},
}


def part_of(module: str) -> str:
    """'gaitsynth.robot.config' -> 'robot'; 'gaitsynth' -> ''."""
    rest = module.split(".")[1:]
    return rest[0] if rest else ""


def module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path) -> set[str]:
    """Every gaitsynth module a file imports, at the top or inside a function."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "gaitsynth"}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.split(".")[0] != "gaitsynth":
                continue
            if node.module == "gaitsynth":  # 'from gaitsynth import x': x a part, or a name
                found |= {
                    f"gaitsynth.{a.name}"
                    if (PKG / a.name).is_dir() or (PKG / f"{a.name}.py").exists()
                    else "gaitsynth"
                    for a in node.names
                }
            else:
                found.add(node.module)
        elif isinstance(node, ast.ImportFrom) and node.level > 0:
            found.add("gaitsynth.<relative import>")
    return found


def import_graph() -> dict[str, set[str]]:
    return {module_name(p): imports_of(p) for p in sorted(PKG.rglob("*.py"))}


def violations(graph: dict[str, set[str]]) -> list[str]:
    """'a imports b' for every edge that breaks ALLOWED."""
    bad = []
    for mod, targets in graph.items():
        src = part_of(mod)
        if src not in ALLOWED:
            bad.append(f"{mod}: part {src!r} has no rule in ALLOWED")
            continue
        for t in sorted(targets):
            dst = part_of(t)
            if t == "gaitsynth" and mod != "gaitsynth":
                bad.append(f"{mod} imports the top-level package (use the module itself)")
            elif dst != src and dst not in ALLOWED[src]:
                bad.append(f"{mod} imports {t}")
    return bad


def test_no_lower_layer_imports_a_higher_one():
    graph = import_graph()
    assert len(graph) > 40  # the walk found the package
    assert violations(graph) == []


@pytest.mark.parametrize(
    ("edge", "expected"),
    [
        (("gaitsynth.robot.simulator", "gaitsynth.synth.rules"), "robot never imports synth"),
        (("gaitsynth.garic.agent", "gaitsynth.robot.config"), "garic imports no gaitsynth"),
        (("gaitsynth.viz.plots", "gaitsynth.experiments.fig5_1"), "viz runs no experiments"),
        (("gaitsynth.viz.plots", "gaitsynth.runner"), "viz runs no robot"),
        (("gaitsynth.synth.training", "gaitsynth.cli"), "nothing but cli imports cli"),
        (("gaitsynth.gaits.fixed", "gaitsynth"), "no module imports the front door"),
    ],
)
def test_the_checker_catches_each_kind_of_upward_import(edge, expected):
    mod, target = edge
    assert violations({mod: {target}}) == [
        f"{mod} imports the top-level package (use the module itself)"
        if target == "gaitsynth"
        else f"{mod} imports {target}"
    ], expected
    assert violations({mod: {mod}}) == []  # a part may import itself


def test_modules_stay_small_and_the_top_level_short():
    sizes = {p: len(p.read_text().splitlines()) for p in PKG.rglob("*.py")}
    assert [str(p) for p, n in sizes.items() if n > 400] == []
    assert len(list(PKG.glob("*.py"))) <= 8


def test_the_top_level_exports_the_starting_names():
    assert set(gaitsynth.__all__) >= {
        "RobotConfig",
        "Simulator",
        "FixedGaitController",
        "GaitSynthesizer",
        "run",
        "Trace",
    }
    for name in gaitsynth.__all__:
        assert hasattr(gaitsynth, name), name


def test_the_readme_library_example_runs_on_top_level_names(tmp_path, monkeypatch, capsys):
    text = README.read_text()
    section = text[text.index("## Library") :]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    imported = re.findall(r"^from (\S+) import (.+)$", code, re.M)
    assert imported and all(mod == "gaitsynth" for mod, _ in imported)
    names = {n.strip() for _, ns in imported for n in ns.split(",")}
    assert names <= set(gaitsynth.__all__)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0] in ("tetrapod", "tripod", "wave", "irregular", "standing")
    assert (tmp_path / "synth.npz").exists()
