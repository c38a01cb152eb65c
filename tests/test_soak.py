"""The soak benchmark at CI scale: 1e5 robot-steps on random courses, controllers and
leg events, every step audited (brute-force CoG test, working spaces, finite state)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from gaitsynth.robot.terrain import flat_terrain
from gaitsynth.trace import Trace

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "soak.py"
_spec = importlib.util.spec_from_file_location("soak", _PATH)
soak = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(soak)


@pytest.mark.slow
def test_soak_of_1e5_robot_steps_finds_no_violation():
    out = soak.soak(100_000, 32, 400, seed=0, progress=False)
    assert out["robot_steps"] >= 100_000
    assert out["moved_while_unstable"] == 0
    assert out["workspace_violations"] == 0
    assert out["non_finite"] == 0
    assert sum(out["robot_steps_by_controller"].values()) == out["robot_steps"]


def test_the_audit_catches_what_it_checks():
    from gaitsynth.gaits import FixedGaitController
    from gaitsynth.robot.simulator import Simulator
    from gaitsynth.runner import run

    tr = run(Simulator(terrain=flat_terrain()), FixedGaitController("tripod"), 50).traces[0]
    assert soak.audit(tr) == {"moved_while_unstable": 0, "workspace_violations": 0, "non_finite": 0}
    tip = tr.tip.copy()
    tip[10, 2, 0] = tr.robot.aep + 0.01  # a tip past its AEP
    tip[20, 1, 1] = np.nan
    bad = Trace(**{**tr.__dict__, "tip": tip})
    got = soak.audit(bad)
    assert got["workspace_violations"] == 1 and got["non_finite"] == 1


@pytest.mark.slow
def test_long_learning_reports_norms_and_r_hat_per_session():
    out = soak.long_learning(600, 2, seed=0, progress=False)
    assert out["steps_per_robot"] == 600 and out["non_finite"] == 0
    assert len(out["parameter_norms_per_session"]) == 1
    assert np.isfinite(out["max_abs_r_hat"])


@pytest.mark.slow
def test_mujoco_soak_audits_its_walks_and_writes_nothing(tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    monkeypatch.chdir(tmp_path)
    out = soak.soak_mujoco(3000, 600, seed=1, progress=False)
    assert out["robot_steps"] >= 3000 and out["episodes"] >= 5
    assert sum(out["robot_steps_by_scenario"].values()) == out["robot_steps"]
    assert out["non_finite"] == 0 and out["unstable"] == 0 and out["instability_warnings"] == 0
    assert out["falls_not_recorded"] == 0 and out["falls_not_ended"] == 0
    assert out["files_written"] == [] and not out["mujoco_log_in_folder"]
    assert list(tmp_path.iterdir()) == []
