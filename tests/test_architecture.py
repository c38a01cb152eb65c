"""The house rules (docs/architecture.md): data flows one way, no module imports itself
round a circle, the top level stays short, and the README's library example runs on the
top-level names."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import gaitsynth

PKG = Path(gaitsynth.__file__).parent
README = Path(__file__).resolve().parents[1] / "README.md"

BASE = {"errors", "fileio"}
#: which parts of gaitsynth each part may import (itself always); a part is a subpackage
#: or a top-level module, "" is the package's own ``__init__`` (the user's front door)
ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "fileio": {"errors"},
    "garic": {"errors"},  # the generic learner knows nothing of legs (errors: STRICT)
    "robot": BASE,
    "trace": BASE | {"robot"},
    "analysis": BASE | {"robot", "trace"},
    "runner": BASE | {"robot", "trace"},
    "gaits": BASE | {"robot"},
    "task": BASE | {"robot"},  # rewards, the failure rule, task shares to modes
    "synth": BASE | {"garic", "robot", "gaits", "task", "trace", "analysis", "runner"},
    # reads traces, never runs a robot (physics: the MJCF that a MuJoCo replay draws)
    "viz": BASE | {"robot", "trace", "analysis", "physics"},
    "envs": BASE | {"robot", "task", "synth", "trace", "viz"},  # Gymnasium's view of the robot
    "learners": BASE | {"garic", "robot", "gaits", "synth"},  # the registry: names, settings
    "scoring": BASE | {"robot", "task", "synth", "trace", "analysis", "runner"},  # held-out
    "physics": BASE | {"robot", "trace", "analysis", "runner"},  # the plant alone
    "agents": BASE
    | {"garic", "robot", "task", "synth", "trace", "analysis", "runner", "envs", "viz"}
    | {"scoring", "learners", "experiments"},  # experiments: its parallel runs
    "experiments": BASE
    | {"garic", "robot", "gaits", "task", "synth", "trace", "analysis", "runner", "viz"}
    | {"scoring", "learners", "physics"},
    "benchmark": BASE
    | {"robot", "gaits", "task", "synth", "trace", "analysis", "runner", "viz", "experiments"}
    | {"scoring", "learners", "physics", "agents", "envs"},  # the rescue suite: every controller
    "cli": BASE
    | {"garic", "robot", "gaits", "task", "synth", "trace", "analysis", "runner", "viz"}
    | {"scoring", "learners", "experiments", "agents", "physics", "benchmark"},
    "__main__": {"cli"},
    "": BASE | {"robot", "gaits", "synth", "trace", "analysis", "runner", "envs"},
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
    """Every gaitsynth module a file imports, at the top, inside a function, or by name
    (``import_module("gaitsynth.x")``, any call given a "gaitsynth.x" string: the module
    loaded by name is an import all the same)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            name = node.args[0].value
            if isinstance(name, str) and re.fullmatch(r"gaitsynth(\.\w+)+", name):
                found.add(name)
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
            else:  # 'from gaitsynth.p import m': the module m where it is one
                base = PKG.parent.joinpath(*node.module.split("."))
                for a in node.names:
                    sub = base / a.name
                    is_mod = sub.is_dir() or sub.with_suffix(".py").exists()
                    found.add(f"{node.module}.{a.name}" if is_mod else node.module)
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


def module_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The import graph on modules: 'from gaitsynth.p import m' (m a module) is an edge to
    gaitsynth.p.m, not to the package p (whose ``__init__`` only re-exports)."""
    mods = set(graph)
    return {m: {t for t in ts if t in mods and t != m} for m, ts in graph.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_cycle():
    assert cycles(module_graph(import_graph())) == []


def test_the_cycle_checker_finds_a_circle_also_through_a_name(tmp_path):
    a, b, c = "gaitsynth.a", "gaitsynth.b", "gaitsynth.c"
    assert cycles({a: {b}, b: {c}, c: {a}}) == [[a, b, c]]
    assert cycles({a: {b}, b: {c}, c: set()}) == []
    src = 'import importlib\nk = importlib.import_module("gaitsynth.robot.simulator")\n'
    path = tmp_path / "probe.py"
    path.write_text(src)
    assert "gaitsynth.robot.simulator" in imports_of(path)


def test_the_top_level_stays_short():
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
