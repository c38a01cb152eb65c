import zipfile

import numpy as np
import pytest

from gaitsynth.errors import FileFormatError
from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.config import SimulatorConfig
from gaitsynth.robot.kinematics import forward_kinematics
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.robot.terrain import generate_rough_terrain
from gaitsynth.runner import run
from gaitsynth.trace import Trace

ARRAYS = (
    "t",
    "body_x",
    "speed",
    "cm",
    "sm",
    "modes",
    "contact",
    "tip",
    "tip_velocity",
    "joint",
    "disabled",
    "blocked",
    "task_share",
    "tip_initial",
    "mode_initial",
)


@pytest.fixture(scope="module")
def rough_trace() -> Trace:
    sim = Simulator(
        terrain=generate_rough_terrain(2),
        config=SimulatorConfig(posture="lowered"),
        events=(LegEvent(leg="R1", step=200),),
    )
    return run(sim, FixedGaitController("tetrapod"), 400, seed=9).traces[0]


def test_trace_has_the_documented_arrays(rough_trace):
    tr = rough_trace
    assert tr.legs == ("R1", "R2", "R3", "L1", "L2", "L3")
    assert tr.modes.shape == (400, 6) and tr.modes.dtype == np.int8
    assert tr.contact.dtype == bool and tr.tip.shape == (400, 6, 3)
    np.testing.assert_allclose(tr.t, np.arange(1, 401) * tr.dt)
    # joint angles reproduce the tips
    np.testing.assert_allclose(forward_kinematics(tr.robot, tr.joint), tr.tip, atol=1e-9)


def test_save_load_round_trip(tmp_path, rough_trace):
    path = rough_trace.save(tmp_path / "run.npz")
    back = Trace.load(path)
    for k in ARRAYS:
        a, b = getattr(rough_trace, k), getattr(back, k)
        np.testing.assert_array_equal(a, b, err_msg=k)
        assert np.asarray(a).dtype == np.asarray(b).dtype, k
    assert back.terrain == rough_trace.terrain
    assert back.config == rough_trace.config
    assert back.robot == rough_trace.robot and back.events == rough_trace.events
    with np.load(path) as raw:  # readable by any numpy program
        assert list(raw["legs"]) == list(rough_trace.legs)
        assert raw["modes"].shape == (400, 6)


def test_same_seed_same_trace_bit_for_bit(tmp_path, rough_trace):
    sim = Simulator(
        terrain=generate_rough_terrain(2),
        config=SimulatorConfig(posture="lowered"),
        events=(LegEvent(leg="R1", step=200),),
    )
    again = run(sim, FixedGaitController("tetrapod"), 400, seed=9).traces[0]
    for k in ARRAYS:
        assert (
            np.asarray(getattr(again, k)).tobytes() == np.asarray(getattr(rough_trace, k)).tobytes()
        ), k


def test_truncated_foreign_and_incomplete_files(tmp_path, rough_trace):
    path = rough_trace.save(tmp_path / "run.npz")
    data = path.read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(FileFormatError, match="not a readable") as info:
        Trace.load(cut)
    assert "\n" not in str(info.value)
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, a=np.zeros(3))
    with pytest.raises(FileFormatError, match="format must be"):
        Trace.load(foreign)
    partial = tmp_path / "partial.npz"
    with zipfile.ZipFile(path) as z:
        keep = {n: z.read(n) for n in z.namelist() if n != "joint.npy"}
    with zipfile.ZipFile(partial, "w") as z:
        for n, b in keep.items():
            z.writestr(n, b)
    with pytest.raises(FileFormatError, match="missing arrays joint"):
        Trace.load(partial)
    with pytest.raises(FileFormatError, match="no such file"):
        Trace.load(tmp_path / "none.npz")


def test_save_leaves_no_temporary_files(tmp_path, rough_trace):
    rough_trace.save(tmp_path / "a.npz")
    rough_trace.save(tmp_path / "a.npz")  # overwrite in place
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz"]
