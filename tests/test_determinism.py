"""Determinism without process-wide switches (docs/decisions/same-bits-on-every-cpu.md).

gaitsynth changes no environment variable and no setting of NumPy or OpenBLAS; its
figures do not depend on which SIMD loops NumPy picks for the CPU, because every
transcendental function a figure rests on runs in compiled kernels (libm's). Golden
figures pin small runs with the tolerance that documented figures are held to across
machines."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from gaitsynth.cli import app

#: NumPy's AVX-512 dispatch targets: grouped from NumPy 2.4, one by one before it
AVX512 = {
    True: "X86_V4 AVX512_ICL AVX512_SPR",
    False: "AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR",
}

#: documented figures across machines: kinematic walks (discrete steps, exact arithmetic
#: in compiled kernels) to 1e-9 relative; a learnt figure (a mean over seeds of chaotic
#: runs, where one last bit on another libm can move a walk) to 0.01 m/s; a MuJoCo walk
#: (another MuJoCo build) to 2 % of its distance
TOL_KINEMATIC = 1e-9
TOL_LEARNT = 0.01
TOL_PHYSICS = 0.02


def _python(code: str, **env: str) -> str:
    clean = {k: v for k, v in os.environ.items() if k != "NPY_DISABLE_CPU_FEATURES"}
    out = subprocess.run([sys.executable, "-c", code], env={**clean, **env},
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_importing_gaitsynth_changes_no_environment_variable():
    code = (
        "import os, json; before = dict(os.environ); import gaitsynth, gaitsynth.cli; "
        "print(json.dumps({k: v for k, v in os.environ.items() if before.get(k) != v}))"
    )
    assert json.loads(_python(code)) == {}


FIGURES = """
import hashlib, json
import numpy as np
from gaitsynth import FixedGaitController, Simulator, run
from gaitsynth.robot.config import RobotConfig
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import train
h = hashlib.sha256()
synth = GaitSynthesizer(RobotConfig(), SynthesizerConfig(), [0, 1])
train(synth, 1, 600)
for v in synth.garic.state_dict().values():
    h.update(np.ascontiguousarray(v).tobytes())
tr = run(Simulator(), FixedGaitController("tripod"), 400).traces[0]
h.update(np.ascontiguousarray(tr.joint).tobytes())
print(h.hexdigest())
"""


def _avx512_names() -> str:
    major, minor = (int(p) for p in np.__version__.split(".")[:2])
    return AVX512[(major, minor) >= (2, 4)]


def test_the_figures_do_not_depend_on_numpys_simd_loops():
    """A training and a walk's joint angles, with NumPy's AVX-512 loops on and off: the
    same bits (on a CPU without AVX-512 both runs take the same loops)."""
    native = _python(FIGURES)
    without = _python(FIGURES, NPY_DISABLE_CPU_FEATURES=_avx512_names())
    assert native == without


def _json_of(capsys, argv: list[str]) -> dict:
    from typer.testing import CliRunner

    res = CliRunner().invoke(app, argv)
    assert res.exit_code == 0, res.output
    return json.loads(res.output.strip().splitlines()[-1])


def test_same_seed_same_bits(tmp_path, capsys):
    argv = ["train", "--seeds", "2", "--steps", "500", "--sessions", "1", "--no-traces",
            "--json"]  # fmt: skip
    a = _json_of(capsys, [*argv, "--out", str(tmp_path / "a")])
    b = _json_of(capsys, [*argv, "--out", str(tmp_path / "b")])
    assert a == b
    ma, mb = np.load(tmp_path / "a" / "model.npz"), np.load(tmp_path / "b" / "model.npz")
    assert all(np.array_equal(ma[k], mb[k]) for k in ma.files)


def test_golden_kinematic_walk(tmp_path, capsys):
    got = _json_of(capsys, ["run", "--controller", "tripod", "--terrain", "rough",
                            "--terrain-seed", "3", "--search-holes", "--steps", "2000",
                            "--no-plots", "--out", str(tmp_path), "--json"])  # fmt: skip
    assert got["distance"] == pytest.approx(14.80222222222193, rel=TOL_KINEMATIC)
    assert got["stability_violations"] == 0
    assert got["blocked_steps"] == 6


@pytest.mark.parametrize(
    ("learner", "speed"),
    [
        # measured: 0.14049, 0.13459, 0.14406, 0.13891 m/s (the default, search)
        ("search", 0.13951),
        # measured: 0.13265, 0.11258, 0.14015, 0.12165 m/s (online GARIC)
        ("thesis", 0.12676),
    ],
)
def test_golden_learnt_speed(tmp_path, capsys, learner, speed):
    got = _json_of(capsys, ["train", "--learner", learner, "--seeds", "4", "--steps", "1500",
                            "--sessions", "2", "--no-traces", "--out", str(tmp_path),
                            "--json"])  # fmt: skip
    last = [s["sessions"][-1]["mean_speed"] for s in got["seeds"]]
    assert float(np.mean(last)) == pytest.approx(speed, abs=TOL_LEARNT)


@pytest.mark.slow
def test_golden_physics_walk(tmp_path, capsys):
    pytest.importorskip("mujoco")
    got = _json_of(capsys, ["physics", "--controller", "tripod", "--steps", "1000",
                            "--no-plots", "--out", str(tmp_path), "--json"])  # fmt: skip
    assert got["physics_distance"] == pytest.approx(7.283533379160543, rel=TOL_PHYSICS)
    assert not got["fell"]
