import numpy as np
import pytest

from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.kinematics import forward_kinematics, inverse_kinematics, joint_positions

ROBOT = RobotConfig()


def test_ik_then_fk_over_a_dense_grid_of_every_working_space():
    r = ROBOT
    xs = np.linspace(r.pep, r.aep, 81)
    zs = np.linspace(r.z_bottom, r.z_top, 41)
    gx, gz = np.meshgrid(xs, zs, indexing="ij")
    pts = np.stack([gx.ravel(), np.zeros(gx.size), gz.ravel()], axis=-1)  # (P, 3)
    tips = np.repeat(pts[:, None, :], r.n_legs, axis=1)  # (P, 6, 3): every leg
    q = inverse_kinematics(r, tips)  # raises if any grid point is unreachable
    assert np.all(np.isfinite(q))
    err = np.abs(forward_kinematics(r, q) - tips).max()
    assert err < 1e-9
    assert np.all(q[..., 2] < 0) and np.all(q[..., 2] > -np.pi)  # one knee branch


# data-driven cases: (tip in leg frame, expected property)
CASES = [
    ((0.0, 0.0, 0.0), {"q1": 0.0}),
    ((0.2, 0.0, 0.0), {"q1_sign": 1}),
    ((-0.2, 0.0, 0.0), {"q1_sign": -1}),
]


@pytest.mark.parametrize(("tip", "expect"), CASES)
def test_coxa_yaw_is_the_protraction_angle_on_both_sides(tip, expect):
    tips = np.tile(np.array(tip), (6, 1))
    q = inverse_kinematics(ROBOT, tips)
    if "q1" in expect:
        np.testing.assert_allclose(q[:, 0], expect["q1"], atol=1e-15)
    else:
        assert np.all(np.sign(q[:, 0]) == expect["q1_sign"])
    np.testing.assert_allclose(q[:3], q[3:], atol=1e-15)  # mirror-symmetric sides


def test_closed_form_for_the_working_space_centre():
    r = ROBOT
    q = inverse_kinematics(r, np.zeros((6, 3)))[0]
    reach = r.foot_spread - r.coxa
    d = np.hypot(reach, r.hip_height)
    q3 = -np.arccos((d**2 - r.femur**2 - r.tibia**2) / (2 * r.femur * r.tibia))
    np.testing.assert_allclose(q[2], q3, atol=1e-12)
    pts = joint_positions(r, inverse_kinematics(r, np.array([[0.15, 0.0, -0.08]] * 6)))
    for leg in range(6):
        side = r.sides()[leg]
        _, femur, knee, tip = pts[leg]
        u = lambda p, s=side: s * p[1]  # noqa: E731 - outward distance
        # knee-up branch: the knee lies above the straight line femur joint -> tip
        line_z = femur[2] + (tip[2] - femur[2]) * (u(knee) - u(femur)) / (u(tip) - u(femur))
        assert knee[2] > line_z


def test_joint_positions_chain_has_link_lengths():
    q = inverse_kinematics(ROBOT, np.array([[0.1, 0.0, -0.05]] * 6))
    pts = joint_positions(ROBOT, q)  # (6, 4, 3)
    links = np.linalg.norm(np.diff(pts, axis=1), axis=-1)
    np.testing.assert_allclose(links, [[ROBOT.coxa, ROBOT.femur, ROBOT.tibia]] * 6, atol=1e-12)
    # the coxa joint lies foot_spread inwards of the working-space centre: +y for right legs
    inward = -ROBOT.sides() * ROBOT.foot_spread
    expect = np.stack([np.zeros(6), inward, np.full(6, ROBOT.hip_height)], axis=1)
    np.testing.assert_allclose(pts[:, 0], expect, atol=1e-15)


def test_unreachable_target_raises_or_gives_nan():
    far = np.array([[2.0, 0.0, 0.0]] * 6)
    with pytest.raises(ValueError, match="out of reach"):
        inverse_kinematics(ROBOT, far)
    q = inverse_kinematics(ROBOT, far, check=False)
    assert np.all(np.isnan(q))
    with pytest.raises(ValueError, match="last axis of 3"):
        inverse_kinematics(ROBOT, np.zeros((6, 2)))
