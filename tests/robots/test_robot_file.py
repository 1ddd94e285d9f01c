"""A user's robot from a robot file (TOML) and a URDF: the model, and every validation error
with its file and line."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from robots.transforms import from_xyz_rpy, rot_y, rot_z

#: a two-joint arm with a fixed tool and a gripper slide off the chain
URDF = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"><inertial><mass value="2.0"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="upper"><inertial><origin xyz="0 0 0.2"/><mass value="1.5"/><inertia ixx="0.02" iyy="0.02" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="lower"><inertial><origin xyz="0.15 0 0"/><mass value="1.0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool"/>
  <link name="jaw"><inertial><mass value="0.2"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="40"/>
  </joint>
  <joint name="elbow" type="%(elbow)s">
    <parent link="upper"/><child link="lower"/><origin xyz="0 0 0.4" rpy="0 0.3 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" %(elbow_velocity)s effort="20"/>
  </joint>
  <joint name="tool_joint" type="fixed"><parent link="lower"/><child link="tool"/><origin xyz="0.3 0 0"/></joint>
  <joint name="jaw_joint" type="prismatic">
    <parent link="tool"/><child link="jaw"/><axis xyz="1 0 0"/><limit lower="0" upper="0.05" velocity="0.1" effort="10"/>
  </joint>
</robot>
"""

ROBOT_FILE = """name = "two_link"
urdf = "arm.urdf"
base_link = "base"
flange_link = "tool"
acceleration = [4.0, 6.0]
jerk = [40.0, 60.0]
"""


def _write(tmp_path, robot_file: str = ROBOT_FILE, elbow: str = "revolute", elbow_velocity: str = 'velocity="3"'):
    (tmp_path / "arm.urdf").write_text(URDF % {"elbow": elbow, "elbow_velocity": elbow_velocity})
    path = tmp_path / "arm.toml"
    path.write_text(robot_file)
    return path


def test_the_model_follows_the_urdf(tmp_path):
    robot = robots.load(str(_write(tmp_path)))
    assert (robot.name, robot.dof, robot.chain.joint_names) == ("two_link", 2, ("shoulder", "elbow"))
    np.testing.assert_array_equal(robot.limits.velocity, [2.0, 3.0])
    np.testing.assert_array_equal(robot.limits.torque, [40.0, 20.0])
    np.testing.assert_array_equal(robot.limits.jerk, [40.0, 60.0])
    q = np.array([0.4, -0.7])
    expected = (from_xyz_rpy((0, 0, 0.1), (0, 0, 0)) @ rot_z(q[0]) @ from_xyz_rpy((0, 0, 0.4), (0, 0.3, 0))
                @ rot_y(q[1]) @ from_xyz_rpy((0.3, 0, 0), (0, 0, 0)))
    np.testing.assert_allclose(robot.fk(q), expected, atol=1e-15)
    # the jaw slide is held at 0: its 0.2 kg is part of the lower link, 0.3 m out
    lower = robot.chain.joints[1].inertial
    assert robot.chain.welded == ("jaw_joint",)
    assert lower.mass == pytest.approx(1.2)
    np.testing.assert_allclose(lower.com, [(0.15 * 1.0 + 0.3 * 0.2) / 1.2, 0, 0], atol=1e-15)


def test_drake_plant_of_a_user_robot_agrees(tmp_path):
    pytest.importorskip("pydrake")
    robot = robots.load(_write(tmp_path))
    plant = robot.plant()
    context = plant.CreateDefaultContext()
    q = np.array([1.1, 0.5])
    plant.SetPositions(context, q)
    X = plant.CalcRelativeTransform(context, plant.world_frame(), plant.GetFrameByName("tool")).GetAsMatrix4()
    np.testing.assert_allclose(X, robot.fk(q), atol=1e-12)


@pytest.mark.parametrize("edit, urdf_edit, line, message", [
    (("base_link = \"base\"", "base_link = \"plinth\""), {}, 3, "no link 'plinth'"),
    (("flange_link = \"tool\"", "flange_link = \"jaw\""), {}, 4, "joint 'jaw_joint' between 'base' and 'jaw' is prismatic"),
    ((), {"elbow": "prismatic"}, 4, "joint 'elbow' between 'base' and 'tool' is prismatic"),
    (("jerk = [40.0, 60.0]\n", ""), {}, 2, "jerk: the URDF gives none for joint(s) shoulder, elbow: add jerk = [2 numbers]"),
    ((), {"elbow_velocity": ""}, 2, "velocity: the URDF gives none for joint(s) elbow"),
    (("jerk = [40.0, 60.0]", "jerk = [40.0]"), {}, 6, "jerk: expected 2 numbers, one per joint shoulder, elbow; got 1"),
    (("jerk = [40.0, 60.0]", "jerk = [40.0, -1.0]"), {}, 6, "jerk: every limit must be positive; joint elbow has -1"),
    ((), {"elbow_velocity": 'velocity="0"'}, 2, "velocity: every limit must be positive; joint elbow has 0"),
    (("jerk = [40.0, 60.0]", "jerk = [40.0, \"fast\"]"), {}, 6, "jerk: expected a list of 2 numbers (rad/s^3)"),
    (("urdf = \"arm.urdf\"", "urdf = \"missing.urdf\""), {}, 2, "urdf: cannot read"),
    (("urdf = \"arm.urdf\"", "urdf = \"package://no-such-dist/arm.urdf\""), {}, 2, "no installed Python distribution 'no-such-dist'"),
    (("name = \"two_link\"", "name = \"two_link\"\ncolour = \"red\""), {}, 2, "unknown key 'colour'"),
    (("flange_link = \"tool\"\n", ""), {}, 1, "missing flange_link"),
])
def test_bad_robot_files_name_the_file_and_line(tmp_path, edit, urdf_edit, line, message):
    text = ROBOT_FILE.replace(*edit) if edit else ROBOT_FILE
    path = _write(tmp_path, text, **urdf_edit)
    with pytest.raises(ValueError) as error:
        robots.load(path)
    assert str(error.value).startswith(f"{path}:{line}: ")
    assert message in str(error.value)


def test_continuous_joint_needs_its_range_from_the_robot_file(tmp_path):
    path = _write(tmp_path, elbow="continuous")
    with pytest.raises(ValueError, match=r"arm.toml:2: position_lower: the URDF gives none for joint\(s\) elbow"):
        robots.load(path)
    path.write_text(ROBOT_FILE + "position_lower = [-3.0, -6.0]\nposition_upper = [3.0, 6.0]\n")
    robot = robots.load(path)
    np.testing.assert_array_equal(robot.limits.position_upper, [3.0, 6.0])
    assert robot.sources["position"] == "arm.toml"


def test_not_a_urdf(tmp_path):
    path = _write(tmp_path)
    (tmp_path / "arm.urdf").write_text("<robot><link name='a'>")
    with pytest.raises(ValueError, match=r"arm.toml:2: .*arm.urdf: not valid XML"):
        robots.load(path)
