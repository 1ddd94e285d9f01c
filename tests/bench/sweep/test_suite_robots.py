"""Suites with several robots: a per-task robot, a user's robot file, numeric IK through a suite,
and the bundled robots suite drawn by the shared generator."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import robots
from bench.errors import InputError
from bench.sweep.jobs import expand
from bench.sweep.suite import SUITES_DIR, load_suite, parse_suite
from bench.sweep.tasks import (MIN_MOVE_RAD, ROBOTS_SUITE_MARGIN, ROBOTS_SUITE_ROBOTS, ROBOTS_SUITE_SEEDS,
                               ROBOTS_SUITE_TASKS, robots_suite_text)
from robots.transforms import rpy_of

from harness_helpers import PAPER_SUITE, TOY_REGISTRY

PANDA_TASK = """
[[tasks]]
name = "panda-move"
robot = "panda"
q_start = [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0]
q_goal = [0.5, 0.3, -0.2, -1.0, 0.4, 2.0, 0.7]
"""

#: a one-joint arm for a user's robot file
URDF = """<robot name="pendulum">
  <link name="base"/><link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="1"/>
  <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link><link name="tip"/>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
  <limit lower="-2" upper="2" velocity="1" effort="5"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="1 0 0"/></joint>
</robot>
"""


def _user_robot(folder, jerk: str = "jerk = [10.0]\n"):
    (folder / "arms").mkdir(exist_ok=True)
    (folder / "arms" / "pendulum.urdf").write_text(URDF)
    (folder / "arms" / "pendulum.toml").write_text(
        'urdf = "pendulum.urdf"\nbase_link = "base"\nflange_link = "tip"\nacceleration = [2.0]\n' + jerk)


def test_a_task_overrides_the_suites_robot():
    suite = parse_suite(PAPER_SUITE + PANDA_TASK, "s.toml", TOY_REGISTRY)
    assert [task.robot for task in suite.tasks] == ["aubo_i5", "panda"]
    assert suite.robots == ["aubo_i5", "panda"]
    panda = robots.load("panda")
    assert suite.tasks[1].velocity == tuple(panda.limits.velocity)
    assert suite.tasks[1].to_dict()["robot"] == "panda"
    jobs = expand(suite.select_methods(["ruckig"]), 1, {"table4": 3.0, "panda-move": 1.0})
    assert [(job.task.name, job.robot) for job in jobs] == [("table4", "aubo_i5"), ("panda-move", "panda")]
    assert jobs[1].row("ok", 0.1)["robot"] == "panda"


def test_a_task_is_checked_against_its_own_robot():
    text = PAPER_SUITE + PANDA_TASK.replace("q_goal = [0.5, 0.3, -0.2, -1.0, 0.4, 2.0, 0.7]",
                                            "q_goal = [0.5, 0.3, -0.2, -1.0, 0.4, 2.0]")
    with pytest.raises(InputError, match=r"s.toml:13: task 'panda-move': q_goal: expected 7 numbers"):
        parse_suite(text, "s.toml", TOY_REGISTRY)
    text = PAPER_SUITE + PANDA_TASK.replace('robot = "panda"', 'robot = "kuka"')
    with pytest.raises(InputError, match=r"s.toml:11: task 'panda-move': unknown robot 'kuka'"):
        parse_suite(text, "s.toml", TOY_REGISTRY)


def test_a_robot_file_relative_to_the_suite(tmp_path):
    _user_robot(tmp_path)
    suite_file = tmp_path / "mine.toml"
    suite_file.write_text('name = "mine"\nrobot = "arms/pendulum.toml"\n[[tasks]]\nname = "swing"\n'
                          "q_start = [-1.0]\nq_goal = [1.5]\n")
    suite = load_suite(suite_file, TOY_REGISTRY)
    assert suite.robot == str(tmp_path / "arms" / "pendulum.toml")
    assert suite.tasks[0].jerk == (10.0,)
    assert robots.load(suite.tasks[0].robot).name == "pendulum"


def test_a_bad_robot_file_names_both_files_and_lines(tmp_path):
    _user_robot(tmp_path, jerk="")
    suite_file = tmp_path / "mine.toml"
    suite_file.write_text('name = "mine"\nrobot = "arms/pendulum.toml"\n[[tasks]]\nname = "swing"\n'
                          "q_start = [-1.0]\nq_goal = [1.5]\n")
    with pytest.raises(InputError) as error:
        load_suite(suite_file, TOY_REGISTRY)
    assert str(error.value).startswith(f"{suite_file}:2: {tmp_path / 'arms' / 'pendulum.toml'}:1: jerk: the URDF gives "
                                       "none for joint(s) hinge")


def test_a_goal_pose_on_the_panda_is_solved_numerically_nearest_to_the_start():
    panda = robots.load("panda")
    q_start = np.array([0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0])
    pose = panda.fk(np.array([0.3, 0.2, -0.1, -1.2, 0.2, 1.8, 0.4]))
    xyz, rpy = (", ".join(repr(float(x)) for x in v) for v in (pose[:3, 3], rpy_of(pose)))
    text = (PAPER_SUITE + PANDA_TASK).replace("q_goal = [0.5, 0.3, -0.2, -1.0, 0.4, 2.0, 0.7]",
                                              f"goal_pose = {{ xyz = [{xyz}], rpy = [{rpy}] }}")
    task = parse_suite(text, "s.toml", TOY_REGISTRY).tasks[1]
    np.testing.assert_allclose(panda.fk(task.q_goal), pose, atol=1e-9)
    np.testing.assert_allclose(task.q_goal, panda.ik_nearest(pose, q_start), atol=1e-12)


def test_an_unreachable_pose_on_the_panda_is_an_input_error():
    text = (PAPER_SUITE + PANDA_TASK).replace("q_goal = [0.5, 0.3, -0.2, -1.0, 0.4, 2.0, 0.7]",
                                              "goal_pose = { xyz = [2.0, 0.0, 0.5], rpy = [0.0, 0.0, 0.0] }")
    with pytest.raises(InputError, match=r"s.toml:13: task 'panda-move': goal_pose: no inverse-kinematics "
                                         r"solution: unreachable"):
        parse_suite(text, "s.toml", TOY_REGISTRY)


def test_the_robots_suite_is_the_generators_draw():
    assert (SUITES_DIR / "robots.toml").read_text(encoding="utf-8") == robots_suite_text()
    data = tomllib.loads(robots_suite_text())
    assert data["seeds"] == ROBOTS_SUITE_SEEDS and "methods" not in data
    for name in ROBOTS_SUITE_ROBOTS:
        robot = robots.load(name)
        tasks = [task for task in data["tasks"] if task["robot"] == name]
        assert len(tasks) == ROBOTS_SUITE_TASKS
        margin = ROBOTS_SUITE_MARGIN * (robot.limits.position_upper - robot.limits.position_lower)
        for task in tasks:
            for key in ("q_start", "q_goal"):
                q = np.array(task[key])
                assert np.all(q >= robot.limits.position_lower + margin - 1e-12)
                assert np.all(q <= robot.limits.position_upper - margin + 1e-12)
            assert np.all(np.abs(np.subtract(task["q_goal"], task["q_start"])) >= MIN_MOVE_RAD)
    assert load_suite("robots").robots == list(ROBOTS_SUITE_ROBOTS)
