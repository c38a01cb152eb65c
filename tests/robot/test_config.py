import pytest
from pydantic import ValidationError

from gaitsynth.errors import ConfigError
from gaitsynth.robot.config import LegMount, RobotConfig, SimulatorConfig


def test_defaults_are_valid_and_match_the_thesis_plots():
    r = RobotConfig()
    assert r.leg_names == ("R1", "R2", "R3", "L1", "L2", "L3")
    assert (r.pep, r.aep) == (-0.2, 0.2)  # thesis plots: tips within +-0.2
    assert r.cm_max == r.stroke
    assert SimulatorConfig().dt > 0


def _with_mount(name: str, **kw):
    legs = [
        m if m.name != name else LegMount(name=m.name, x=kw.get("x", m.x), y=kw.get("y", m.y))
        for m in RobotConfig().legs
    ]
    return RobotConfig(legs=tuple(legs))


def test_overlapping_working_spaces_are_rejected():
    with pytest.raises(ValidationError, match="working spaces of legs .* overlap"):
        _with_mount("R2", x=0.3)


def test_touching_but_not_overlapping_working_spaces_are_accepted():
    r = RobotConfig(stroke=0.45)  # mounts 0.45 apart: intervals touch at one point
    assert r.stroke == 0.45
    with pytest.raises(ValidationError, match="overlap"):
        RobotConfig(stroke=0.46)


def test_unreachable_working_space_is_rejected():
    with pytest.raises(ValidationError, match="not reachable"):
        RobotConfig(femur=0.1, tibia=0.1)
    with pytest.raises(ValidationError, match="not reachable"):
        RobotConfig(femur=0.40, tibia=0.10)  # too close to the femur joint


def test_ground_outside_working_space_is_rejected():
    with pytest.raises(ValidationError, match="flat ground"):
        RobotConfig(body_height=0.40)


def test_duplicate_leg_names_and_axis_mounts_are_rejected():
    legs = list(RobotConfig().legs)
    legs[1] = LegMount(name="R1", x=0.0, y=-0.15)
    with pytest.raises(ValidationError, match="unique"):
        RobotConfig(legs=tuple(legs))
    with pytest.raises(ValidationError, match="body axis"):
        LegMount(name="X", x=0.0, y=0.0)


def test_unknown_leg_name_names_the_choices():
    with pytest.raises(ConfigError, match="unknown leg name 'R7'.*R1, R2, R3, L1, L2, L3"):
        RobotConfig().leg_index("R7")


def test_extra_fields_are_rejected():
    with pytest.raises(ValidationError):
        RobotConfig(strok=0.3)  # type: ignore[call-arg]
