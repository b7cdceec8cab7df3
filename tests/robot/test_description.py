"""The shipped robot description and loading one's own URDF."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from gazeintent.robot import RobotDescriptionError, default_urdf_path, load_description

TWO_JOINTS = """<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <joint name="a" type="{kind}">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="2"/>
  </joint>
  <link name="l1"/>
  <joint name="b" type="revolute">
    <parent link="l1"/><child link="end"/><origin xyz="0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="3"/>
  </joint>
  <link name="end"/>
</robot>
"""


def test_shipped_robot_is_a_six_dof_revolute_arm_with_limits() -> None:
    robot = load_description()
    assert robot.urdf_path == default_urdf_path()
    assert len(robot.joints) == 6
    kinds = {j.get("name"): j.get("type") for j in ET.fromstring(robot.urdf_xml).iter("joint")}
    assert [kinds[n] for n in robot.names] == ["revolute"] * 6
    assert all(j.lower_rad < 0 < j.upper_rad and j.max_velocity_rad_s > 0 for j in robot.joints)
    assert "stand-in" in robot.urdf_xml.lower()


def test_tip_is_a_quarter_metre_in_front_of_the_handle_at_zero() -> None:
    robot = load_description()
    model = pin.buildModelFromXML(robot.urdf_xml)
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(model.nq))
    tip = data.oMf[model.getFrameId(robot.tip_frame)]
    assert 0.25 <= float(np.linalg.norm(tip.translation)) <= 0.30
    assert tip.translation[0] > 0.25  # +x forward
    np.testing.assert_allclose(tip.rotation @ robot.tip_axis, [1.0, 0.0, 0.0], atol=1e-12)


def test_crouch_is_within_limits_and_folds_the_tip_back() -> None:
    robot = load_description()
    q = robot.crouch
    assert np.all(q >= robot.lower_rad) and np.all(q <= robot.upper_rad)
    model = pin.buildModelFromXML(robot.urdf_xml)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    assert np.linalg.norm(data.oMf[model.getFrameId(robot.tip_frame)].translation) < 0.2


def test_own_urdf_with_sidecar(tmp_path: Path) -> None:
    urdf = tmp_path / "mine.urdf"
    urdf.write_text(TWO_JOINTS.format(kind="revolute"))
    (tmp_path / "mine.json").write_text(
        json.dumps(
            {
                "format": "gazeintent.robot/1",
                "tip_frame": "end",
                "configurations": {"crouch": {"a": 0.2, "b": -0.1}},
            }
        )
    )
    robot = load_description(urdf)
    assert robot.names == ("a", "b")
    np.testing.assert_allclose(robot.crouch, [0.2, -0.1])
    assert robot.joints[1].max_velocity_rad_s == 3.0


def test_own_urdf_without_sidecar_needs_tip_and_crouch(tmp_path: Path) -> None:
    urdf = tmp_path / "bare.urdf"
    urdf.write_text(TWO_JOINTS.format(kind="revolute"))
    with pytest.raises(RobotDescriptionError, match="tip frame"):
        load_description(urdf)
    with pytest.raises(RobotDescriptionError, match="crouch"):
        load_description(urdf, tip_frame="end")
    robot = load_description(urdf, tip_frame="end", crouch_rad=(0.0, 0.0))
    assert robot.tip_frame == "end"
    with pytest.raises(RobotDescriptionError, match="outside their limits"):
        load_description(urdf, tip_frame="end", crouch_rad=(0.0, 2.0))
    with pytest.raises(RobotDescriptionError, match="2 joints"):
        load_description(urdf, tip_frame="end", crouch_rad=(0.0,))
    with pytest.raises(RobotDescriptionError, match="no frame named"):
        load_description(urdf, tip_frame="nowhere", crouch_rad=(0.0, 0.0))


def test_continuous_joint_and_missing_file_are_refused(tmp_path: Path) -> None:
    urdf = tmp_path / "spin.urdf"
    urdf.write_text(TWO_JOINTS.format(kind="continuous"))
    with pytest.raises(RobotDescriptionError, match="continuous"):
        load_description(urdf, tip_frame="end", crouch_rad=(0.0, 0.0))
    with pytest.raises(RobotDescriptionError, match="does not exist"):
        load_description(tmp_path / "absent.urdf")
