"""The top-down view of a planar walk: the path walked and the commanded one, in the run's
figure and in the replay's scene (docs/decisions/path-follower.md)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitsynth.gaits import FixedGaitController
from gaitsynth.robot.paths import PathFollower, parse_path
from gaitsynth.robot.simulator import Simulator
from gaitsynth.runner import run
from gaitsynth.trace import Trace
from gaitsynth.viz.plots import path_plot, planar, save_run_plots
from gaitsynth.viz.render.scene import Scene


@pytest.fixture(scope="module")
def walked() -> Trace:
    path = parse_path("circle:0.8")
    tr = run(Simulator(), PathFollower(FixedGaitController("tripod"), path), 500).traces[0]
    from dataclasses import replace

    return replace(tr, path=path.points.copy())


def _line(fig, gid: str):  # noqa: ANN001, ANN202
    for ax in fig.axes:
        for line in ax.get_lines():
            if line.get_gid() == gid:
                return line
    raise AssertionError(f"no line {gid}")


def test_path_plot_draws_both_paths(walked: Trace) -> None:
    fig = path_plot(walked)
    x, y = _line(fig, "path:walked").get_data()
    assert np.allclose(x, walked.body_x - walked.body_x_initial)
    assert np.allclose(y, walked.body_y)
    cx, cy = _line(fig, "path:commanded").get_data()
    assert np.allclose(cx, walked.path[:, 0]) and np.allclose(cy, walked.path[:, 1])
    assert np.ptp(y) > 0.3  # it left the x axis


def test_run_plots_add_the_path_only_for_a_planar_walk(walked: Trace, tmp_path) -> None:  # noqa: ANN001
    paths = save_run_plots(walked, tmp_path / "p", formats=("png",))
    assert [p.stem for p in paths][-1] == "path"
    straight = run(Simulator(), FixedGaitController("tripod"), 50).traces[0]
    assert not planar(straight)
    stems = [p.stem for p in save_run_plots(straight, tmp_path / "s", formats=("png",))]
    assert "path" not in stems


def test_replay_scene_turns_the_body_with_its_yaw(walked: Trace, tmp_path) -> None:  # noqa: ANN001
    k = walked.steps - 1
    frame = Scene(walked).frame(k)
    assert frame.cog_body[1] == pytest.approx(walked.body_y[k])
    # the feet in the scene are the trace's feet turned by the yaw into the world
    r = walked.robot
    off = r.foot_xy_offset()
    c, s = np.cos(walked.body_yaw[k]), np.sin(walked.body_yaw[k])
    bx, by = off[:, 0] + walked.tip[k, :, 0], off[:, 1] + walked.tip[k, :, 1]
    wx = walked.body_x[k] + c * bx - s * by
    wy = walked.body_y[k] + s * bx + c * by
    assert np.allclose(frame.legs[:, -1, 0], wx, atol=1e-9)
    assert np.allclose(frame.legs[:, -1, 1], wy, atol=1e-9)
    walked.save(tmp_path / "t.npz")  # the pose and the path survive a file
    back = Trace.load(tmp_path / "t.npz")
    assert back.body_yaw is not None and np.array_equal(back.body_yaw, walked.body_yaw)
    assert back.path is not None and np.array_equal(back.path, walked.path)
