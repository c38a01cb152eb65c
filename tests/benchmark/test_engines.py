"""The two engines side by side (gaitsynth.benchmark.engines) on made-up results."""

from __future__ import annotations

import json

import pytest

from gaitsynth.benchmark.engines import side_by_side
from gaitsynth.benchmark.metrics import aggregate
from gaitsynth.cli import main
from gaitsynth.errors import ConfigError


def cell(crossed: int, fell: int, runs: int = 2) -> dict:
    return {"runs": runs, "crossed": crossed, "fell": fell, "stuck": runs - crossed - fell,
            "flagged": 0, "time_to_cross_s": 50.0 if crossed else None,
            "score": (crossed - fell) / runs}  # fmt: skip


def results(engine: str, scenarios: dict, courses: int = 2) -> dict:
    return {"suite": "rescue-v0", "engine": engine, "courses": courses,
            "eval_seeds": list(range(10_000, 10_000 + courses)),
            "controllers": sorted({c for by in scenarios.values() for c in by}),
            "scenarios": scenarios, "aggregate": aggregate(scenarios),
            "command": f"gaitsynth benchmark --engine {engine}"}  # fmt: skip


KIN = results("kinematic", {"flat": {"a": cell(2, 0), "b": cell(1, 0)},
                            "rough": {"a": cell(2, 0), "b": cell(0, 0)}})  # fmt: skip
MJ = results("mujoco", {"flat": {"a": cell(2, 0), "b": cell(1, 0)},
                        "rough": {"a": cell(0, 2), "b": cell(1, 0)},
                        "slippery": {"a": cell(0, 0), "b": cell(2, 0)}})  # fmt: skip


def test_scores_are_recomputed_over_the_scenarios_both_engines_ran():
    sbs = side_by_side(KIN, MJ)
    assert sbs["scenarios"] == ["flat", "rough"] and sbs["only_one_engine"] == ["slippery"]
    a, b = sbs["aggregate"]["a"], sbs["aggregate"]["b"]
    assert a["kinematic"]["score"] == 1.0 and a["mujoco"]["score"] == 0.0  # (1 + -1) / 2
    # b's MuJoCo aggregate over all three scenarios would be 2/3; over the shared two 0.5
    assert MJ["aggregate"]["b"]["score"] == pytest.approx(2 / 3)
    assert b["mujoco"]["score"] == 0.5 and b["kinematic"]["score"] == 0.25
    assert sbs["cells"]["rough"]["a"]["mujoco"]["fell"] == 2


def test_results_of_other_courses_are_refused():
    with pytest.raises(ConfigError, match="eval_seeds|courses"):
        side_by_side(KIN, results("mujoco", MJ["scenarios"], courses=3))


def test_the_cli_writes_the_page_and_refuses_a_wrong_engine(tmp_path, capsys):
    kin, mj = tmp_path / "kin.json", tmp_path / "mj.json"
    kin.write_text(json.dumps(KIN))
    mj.write_text(json.dumps(MJ))
    assert main(["benchmark-engines", str(kin), str(mj), "--out", str(tmp_path / "o")]) == 0
    page = (tmp_path / "o" / "benchmark-engines" / "report.md").read_text()
    assert "| a | 1.000 | 0.000 | 1.000 | 100% | 50% | 50% |" in page
    assert "Left out (run on one engine only): slippery." in page
    capsys.readouterr()
    assert main(["benchmark-engines", str(mj), str(mj), "--out", str(tmp_path / "p")]) != 0
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "expected 'kinematic'" in err
    assert not (tmp_path / "p").exists()
