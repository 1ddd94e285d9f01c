"""Suite files: parsing, every validation error (with file and line), the bundled suites."""

from __future__ import annotations

import re
import tomllib

import numpy as np
import pytest

import methods
import robots
from bench.errors import InputError
from bench.sweep.suite import SUITES_DIR, bundled_suites, default_methods, load_suite, parse_suite
from bench.sweep.tasks import (DYNAMICS_SUITE_CANDIDATES, DYNAMICS_SUITE_SEED, MARGIN_RAD, MIN_MOVE_RAD,
                               RANDOM_SUITE_NLP_STARTS, RANDOM_SUITE_TASKS, draw_tasks, dynamics_suite_text,
                               random_suite_text)

from harness_helpers import PAPER_SUITE, TOY_REGISTRY
from robots.transforms import rpy_of



def _suite_error(text: str) -> str:
    with pytest.raises(InputError) as caught:
        parse_suite(text, "s.toml", TOY_REGISTRY)
    return str(caught.value)


def test_a_valid_suite_resolves_limits_and_defaults():
    suite = parse_suite(PAPER_SUITE + '\n[[tasks]]\nname = "slow"\nq_start = [0, 0, 0, 0, 0, 0]\n'
                        'q_goal = [1, 1, 1, 1, 1, 1]\njerk = [1, 1, 1, 1, 1, 1]\n'
                        '\n[[methods]]\nname = "ruckig"\n\n[[methods]]\nname = "ruckig"\nlabel = "ruckig-phase"\n'
                        'synchronization = "phase"\n', "s.toml", TOY_REGISTRY)
    robot = robots.load("aubo_i5")
    assert [task.name for task in suite.tasks] == ["table4", "slow"]
    assert suite.tasks[0].velocity == tuple(robot.limits.velocity)
    assert suite.tasks[1].jerk == (1.0,) * 6
    assert suite.tasks[1].acceleration == tuple(robot.limits.acceleration)
    assert [(m.label, m.name, m.options) for m in suite.methods] == [
        ("ruckig", "ruckig", {}), ("ruckig-phase", "ruckig", {"synchronization": "phase"})]
    assert suite.seeds == 1
    assert suite.methods[1].config_json == '{"name":"ruckig","options":{"synchronization":"phase"}}'


def test_default_methods_are_the_registered_ones_except_those_that_opt_out():
    suite = parse_suite(PAPER_SUITE, "s.toml", TOY_REGISTRY)
    labels = [m.label for m in suite.methods]
    assert labels == [name for name, planner in TOY_REGISTRY.items() if getattr(planner, "default_in_suites", True)]
    assert "toy-hidden" not in labels and "ruckig" in labels
    assert {m.label: m.stochastic for m in suite.methods}["toy-seeded"] is True
    assert {m.label: m.stochastic for m in suite.methods}["ruckig"] is False


def test_a_star_entry_stands_for_every_default_method_beside_variants():
    text = PAPER_SUITE + '\n[[methods]]\nname = "ruckig"\nlabel = "ruckig-phase"\nsynchronization = "phase"\n' \
        '\n[[methods]]\nname = "*"\n'
    suite = parse_suite(text, "s.toml", TOY_REGISTRY)
    defaults = [m.label for m in parse_suite(PAPER_SUITE, "s.toml", TOY_REGISTRY).methods]
    assert [m.label for m in suite.methods] == ["ruckig-phase", *defaults]
    assert "takes no label or options" in _suite_error(text + 'label = "all"\n')
    assert "'ruckig' appears twice" in _suite_error(PAPER_SUITE + '\n[[methods]]\nname = "ruckig"\n'
                                                    '\n[[methods]]\nname = "*"\n')


def test_start_equal_to_goal_is_a_valid_task():
    text = PAPER_SUITE.replace("q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]",
                              "q_goal = [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472]")
    assert parse_suite(text, "s.toml", TOY_REGISTRY).tasks[0].q_goal == (0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472)


def test_an_end_given_as_a_flange_pose_is_the_nearest_ik_solution():
    robot = robots.load("aubo_i5")
    q_start = np.array([0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472])
    q_wanted = np.array([0.3, 0.2, 1.2, 0.4, 1.0, 0.5])
    pose = robot.fk(q_wanted)
    xyz, rpy = (", ".join(repr(float(x)) for x in v) for v in (pose[:3, 3], rpy_of(pose)))
    text = PAPER_SUITE.replace("q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]",
                               f"goal_pose = {{ xyz = [{xyz}], rpy = [{rpy}] }}")
    task = parse_suite(text, "s.toml", TOY_REGISTRY).tasks[0]
    np.testing.assert_allclose(task.q_start, q_start)
    np.testing.assert_allclose(robot.fk(task.q_goal), pose, atol=1e-9)
    solutions = robot.ik(pose)
    nearest = solutions[np.argmin(np.linalg.norm(solutions - q_start, axis=1))]
    np.testing.assert_allclose(task.q_goal, nearest, atol=1e-9)
    flipped = f'name = "t"\nrobot = "aubo_i5"\n[[tasks]]\nname = "back"\nstart_pose = {{ xyz = [{xyz}], rpy = [{rpy}] }}\n' \
              f"q_goal = {q_start.tolist()}\n"
    assert parse_suite(flipped, "s.toml", TOY_REGISTRY).tasks[0].q_start == task.q_goal


def test_method_selection_by_label_or_name():
    suite = parse_suite(PAPER_SUITE + '[[methods]]\nname = "ruckig"\n[[methods]]\nname = "toy-fail"\nlabel = "f"\n',
                        "s.toml", TOY_REGISTRY)
    assert [m.label for m in suite.select_methods(["toy-fail"]).methods] == ["f"]
    with pytest.raises(InputError, match="--methods: nope not in suite 't'; its methods are: ruckig, f"):
        suite.select_methods(["nope"])


_ERRORS = [
    # (what, replace this, with that (or append), line, message fragment)
    ("not TOML", 'robot = "aubo_i5"', "robot = aubo_i5", 2, "not valid TOML: Invalid value"),
    ("not TOML: a bad header", None, "[[tasks]\n", 8, "not valid TOML: Expected ']]'"),
    ("not TOML: unclosed at the end", None, "seeds = [1,\n", 8, "not valid TOML: Invalid value (at end of document)"),
    ("missing q_start", "q_start = [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472]\n", "", 4,
     "task 'table4': missing q_start (a list of 6 joint angles, rad; or start_pose = { xyz"),
    ("wrong length", "q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]", "q_goal = [0.0, 1.5708]", 7,
     "task 'table4': q_goal: expected 6 numbers (one per joint), got 2"),
    ("a string for a number", "q_start = [0.5236,", 'q_start = ["0.5236",', 6,
     "task 'table4': q_start: entry 1 is '0.5236', expected a number (rad)"),
    ("a bool for a number", "q_start = [0.5236,", "q_start = [true,", 6, "entry 1 is True"),
    ("not a list", "q_start = [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472]", "q_start = 0.5", 6,
     "q_start: expected a list of 6 numbers (rad), got 0.5"),
    ("NaN", "q_goal = [0.0,", "q_goal = [nan,", 7, "q_goal: every entry must be finite"),
    ("infinity", None, "velocity = [inf, 1, 1, 1, 1, 1]\n", 8, "velocity: every entry must be finite"),
    ("zero limit", None, "jerk = [1, 1, 0, 1, 1, 1]\n", 8, "jerk: every limit must be positive"),
    ("negative limit", None, "acceleration = [1, 1, 1, 1, 1, -2]\n", 8, "acceleration: every limit must be positive"),
    ("outside the range", "q_goal = [0.0,", "q_goal = [3.1,", 7,
     "q_goal: joint 1 = 3.1 rad is outside the joint range"),
    ("unknown robot", 'robot = "aubo_i5"', 'robot = "kuka"', 2, "unknown robot 'kuka'; known robots: aubo_i5, panda, ur5"),
    ("missing robot", 'robot = "aubo_i5"\n', "", 1, 'missing robot = "..."'),
    ("unknown method", None, '\n[[methods]]\nname = "ruckig"\n\n[[methods]]\nname = "nope"\n', 13,
     "unknown method 'nope'; registered methods: ruckig"),
    ("unknown option", None, '\n[[methods]]\nname = "ruckig"\nlabel = "r"\nsmoothness = 3\n', 12,
     "method 'r': unknown option 'smoothness'"),
    ("ill-typed option", None, '\n[[methods]]\nname = "ruckig"\nsynchronization = 3\n', 11,
     "method 'ruckig': option 'synchronization': expected 'time' or 'phase', got 3"),
    ("duplicate task", None, '\n[[tasks]]\nname = "table4"\nq_start = [0, 0, 0, 0, 0, 0]\n', 10,
     "task name 'table4' appears twice (first as task 1)"),
    ("duplicate label", None, '\n[[methods]]\nname = "ruckig"\n\n[[methods]]\nname = "toy-fail"\nlabel = "ruckig"\n',
     14, "method label 'ruckig' appears twice (first as method 1)"),
    ("duplicate method without labels", None, '\n[[methods]]\nname = "ruckig"\n\n[[methods]]\nname = "ruckig"\n',
     13, "method label 'ruckig' appears twice"),
    ("unsafe task name", 'name = "table4"', 'name = "table 4"', 5, "got 'table 4'"),
    ("double underscore", 'name = "table4"', 'name = "a__b"', 5, "got 'a__b'"),
    ("unknown task key", None, "q_gaol = [0, 0, 0, 0, 0, 0]\n", 8, "task 1: unknown key 'q_gaol'"),
    ("unknown top-level key", 'name = "t"', 'name = "t"\nseed = 3', 2, "unknown key 'seed'"),
    ("zero seeds", 'name = "t"', 'name = "t"\nseeds = 0', 2, "seeds: expected a positive integer, got 0"),
    ("no tasks", None, None, 1, "no [[tasks]]"),
    ("method without a name", None, '\n[[methods]]\nlabel = "x"\n', 9, "method 1: missing name"),
    ("NaN option", None, '\n[[methods]]\nname = "toy-sleep"\nseconds = nan\n', 11,
     "method 'toy-sleep': option 'seconds': NaN and infinity are not valid values, got nan"),
    ("infinite option in a list", None, '\n[[methods]]\nname = "toy-sleep"\nlabel = "z"\nzz = [1, -inf]\n', 12,
     "method 'z': option 'zz': NaN and infinity are not valid values"),
    ("unreachable goal pose", "q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]",
     "goal_pose = { xyz = [2.0, 0.0, 0.5], rpy = [0.0, 0.0, 0.0] }", 7,
     "task 'table4': goal_pose: no inverse-kinematics solution: out of reach"),
    ("pose and joint angles", None, "goal_pose = { xyz = [0.3, 0.0, 0.5], rpy = [0.0, 0.0, 0.0] }\n", 8,
     "task 'table4': give q_goal or goal_pose, not both"),
    ("two poses", "q_start = [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472]\nq_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]",
     "start_pose = { xyz = [0.3, 0.0, 0.5], rpy = [0, 0, 0] }\ngoal_pose = { xyz = [0.3, 0.1, 0.5], rpy = [0, 0, 0] }", 7,
     "start_pose and goal_pose: give one end as joint angles"),
    ("a pose without rpy", "q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]", "goal_pose = { xyz = [0.3, 0.0, 0.5] }", 7,
     "goal_pose: expected { xyz = [x, y, z], rpy = [roll, pitch, yaw] } (m, rad), got {'xyz'"),
    ("a pose of the wrong length", "q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]",
     "goal_pose = { xyz = [0.3, 0.0], rpy = [0, 0, 0] }", 7, "goal_pose: xyz: expected 3 numbers (x, y, z), got 2"),
    ("a pose with NaN", "q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]",
     "goal_pose = { xyz = [0.3, 0.0, 0.5], rpy = [0, nan, 0] }", 7, "goal_pose: rpy: every entry must be finite"),
    ("torque of the wrong length", None, "torque = [133, 133, 133, 13.5, 13.5]\n", 8,
     "task 'table4': torque: expected 6 numbers (one per joint), got 5"),
    ("a negative torque", None, "torque = [133, 133, 133, 13.5, 13.5, -1]\n", 8,
     "task 'table4': torque: every limit must be positive"),
    ("a NaN torque", None, "torque = [133, 133, nan, 13.5, 13.5, 13.5]\n", 8, "torque: every entry must be finite"),
    ("a payload that is no table", None, "payload = 5.0\n", 8,
     "task 'table4': payload: expected { mass = kg, com = [x, y, z], inertia = [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] }"),
    ("a payload without mass", None, "payload = { com = [0, 0, 0.1] }\n", 8, "payload: missing mass (kg)"),
    ("a payload with an unknown key", None, "payload = { mass = 5.0, weight = 5.0 }\n", 8,
     "payload: unknown key 'weight'; a payload has: mass, com, inertia"),
    ("a negative payload mass", None, "payload = { mass = -5.0 }\n", 8, "payload: mass must be a finite number >= 0"),
    ("a payload com of the wrong length", None, "payload = { mass = 5.0, com = [0, 0.1] }\n", 8,
     "payload: com: expected 3 numbers (x, y, z), got 2"),
    ("a payload inertia no body has", None, "payload = { mass = 5.0, inertia = [1, 0.1, 0.1, 0, 0, 0] }\n", 8,
     "payload: inertia [1.0, 0.1, 0.1, 0.0, 0.0, 0.0] is not that of a rigid body"),
    ("a pose whose reference is invalid",
     "q_start = [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472]\nq_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]",
     "q_start = [9, 0, 0, 0, 0, 0]\ngoal_pose = { xyz = [0.3, 0.0, 0.5], rpy = [0, 0, 0] }", 6,
     "q_start: joint 1 = 9 rad is outside the joint range"),
]


@pytest.mark.parametrize("what, old, new, line, fragment", _ERRORS, ids=[e[0] for e in _ERRORS])
def test_validation_errors_name_the_file_and_line(what, old, new, line, fragment):
    if what == "no tasks":
        text = 'name = "t"\nrobot = "aubo_i5"\n'
    elif old is None:
        text = PAPER_SUITE + new
    else:
        assert old in PAPER_SUITE
        text = PAPER_SUITE.replace(old, new)
    message = _suite_error(text)
    assert message.startswith(f"s.toml:{line}: "), message
    assert fragment in message, message
    assert "\n" not in message


def test_torque_and_payload_are_task_keys():
    text = PAPER_SUITE + ("torque = [133.0, 133.0, 133.0, 13.5, 13.5, 13.5]\n"
                          "payload = { mass = 5.0, com = [0.0, 0.0, 0.1], inertia = [0.01, 0.01, 0.01, 0, 0, 0] }\n"
                          '\n[[tasks]]\nname = "point-mass"\nq_start = [0, 0, 0, 0, 0, 0]\nq_goal = [1, 1, 1, 1, 1, 1]\n'
                          "torque = [100, 100, 100, 10, 10, 10]\npayload = { mass = 2 }\n"
                          '\n[[tasks]]\nname = "kinematic"\nq_start = [0, 0, 0, 0, 0, 0]\nq_goal = [1, 1, 1, 1, 1, 1]\n')
    table4, point_mass, kinematic = parse_suite(text, "s.toml", TOY_REGISTRY).tasks
    assert table4.torque == (133.0, 133.0, 133.0, 13.5, 13.5, 13.5)
    assert table4.to_dict()["payload"] == {"mass": 5.0, "com": [0.0, 0.0, 0.1], "inertia": [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]}
    problem = point_mass.problem(robots.load("aubo_i5"))
    assert problem.payload.mass == 2.0 and not problem.payload.com.any() and not problem.payload.inertia.any()
    # a kinematic task is as it was before torque existed: no torque, no payload, no new keys
    assert kinematic.torque is None and kinematic.payload is None
    assert set(kinematic.to_dict()) == {"name", "robot", "q_start", "q_goal", "velocity", "acceleration", "jerk"}
    assert kinematic.problem(robots.load("aubo_i5")).torque is None


def test_load_suite_errors():
    with pytest.raises(InputError, match="unknown suite 'nope': neither a bundled suite"):
        load_suite("nope")
    with pytest.raises(InputError, match="missing.toml: cannot read the suite file"):
        load_suite("missing.toml")


def test_load_suite_from_a_path(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(PAPER_SUITE + '[[methods]]\nname = "ruckig"\nlabel = "r"\nsmoothness = 1\n')
    with pytest.raises(InputError, match=rf"^{path}:11: method 'r': unknown option 'smoothness'"):
        load_suite(path)


def test_bundled_suites_are_listed():
    assert {"paper", "quick", "random", "segments"} <= set(bundled_suites())


def _declared_methods(name: str) -> list[str]:
    return [m["name"] for m in tomllib.loads((SUITES_DIR / f"{name}.toml").read_text()).get("methods", [])]


def test_paper_suite_lists_every_registered_method_but_the_pipelines_around_obstacles():
    """The OMPL pipelines plan around obstacles (the paper's task has none, and its AUBO no
    collision model): they belong to the obstacles suite instead."""
    around_obstacles = {"ompl-nlp", "ompl-toppra"}
    missing = set(methods.REGISTRY) - around_obstacles - set(_declared_methods("paper"))
    assert not missing, f"add {sorted(missing)} to bench/suites/paper.toml"
    assert around_obstacles <= set(_declared_methods("obstacles"))


@pytest.mark.parametrize("name", ["paper", "segments", "quick"])
def test_bundled_suites_name_only_registered_methods_and_load(name):
    unregistered = sorted(set(_declared_methods(name)) - set(methods.REGISTRY))
    assert not unregistered, f"bench/suites/{name}.toml names unregistered methods: {', '.join(unregistered)}"
    suite = load_suite(name)
    assert suite.tasks[0].name == "table4"
    if name == "paper":
        assert suite.seeds == 20
    elif name == "quick":
        random_tasks = {t.name: t for t in load_suite("random").tasks}
        assert all(random_tasks[t.name] == t for t in suite.tasks[1:])  # copied, not retyped
    else:
        assert [m.options["segments"] for m in suite.methods] == [4, 7, 10, 15, 20, 30]
        assert [m.label for m in suite.methods][-1] == "bspline-nlp-30seg"


def test_random_suite_is_the_committed_draw():
    assert (SUITES_DIR / "random.toml").read_text(encoding="utf-8") == random_suite_text()


def test_dynamics_suite_is_the_filtered_draw_of_the_generator():
    """The committed file is the generator's text when the filter's figures are the ones it
    records (replayed from its comments; a rejected candidate replayed as not slowed), so the
    draw, the rule (>= 3 %), the limits, the payload and the methods are as generated; the
    figures themselves come from planning (python -m bench.sweep.tasks dynamics)."""
    text = (SUITES_DIR / "dynamics.toml").read_text(encoding="utf-8")
    recorded = {}
    for name, without, with_torque in re.findall(
            r'name = "([^"]+)"\n# filter: straight line ([0-9.]+) s without torque limits, ([0-9.]+) s', text):
        recorded[name] = (float(without), float(with_torque))
    q_start, q_goal = draw_tasks(robots.load("aubo_i5"), DYNAMICS_SUITE_CANDIDATES, DYNAMICS_SUITE_SEED)
    by_start = {tuple(np.round(start, 6)): name for name, start in
                ((task.name, task.q_start) for task in load_suite("dynamics").tasks)}

    def replay(robot, start, goal):
        name = "table4" if np.allclose(start, [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472]) else \
            by_start.get(tuple(np.round(start, 6)))
        return recorded.get(name, (1.0, 1.0))

    def without_percentages(suite_text: str) -> str:  # recomputed from the rounded durations they differ
        return re.sub(r" \([+-][0-9.]+ %\)", "", suite_text)

    assert without_percentages(text) == without_percentages(dynamics_suite_text(replay))
    suite = load_suite("dynamics")
    assert len(suite.tasks) >= 12 and suite.tasks[0].name == "table4" and suite.seeds == 10
    for task in suite.tasks[1:]:
        without, with_torque = recorded[task.name]
        assert with_torque >= 1.03 * without
    robot = robots.load("aubo_i5")
    for task in suite.tasks:
        assert task.torque == tuple(robot.limits.torque) and task.payload["mass"] == 5.0
        assert task.acceleration == tuple(10 * robot.limits.acceleration) and task.velocity == tuple(robot.limits.velocity)
    labels = {m.label for m in suite.methods}
    assert {"bspline-nlp-10seg", "bspline-nlp-10seg-per-joint", "bspline-nlp-per-joint", "bspline-ga",
            "bspline-ga-per-joint", "toppra", "drake-kto", "ruckig", "ruckig-torque-scaled"} <= labels


def test_random_suite_tasks_are_inside_the_range_and_move_every_joint():
    suite = load_suite("random")
    limits = robots.load("aubo_i5").limits
    q_start = np.array([t.q_start for t in suite.tasks])
    q_goal = np.array([t.q_goal for t in suite.tasks])
    assert len(suite.tasks) == RANDOM_SUITE_TASKS and suite.seeds == 5
    for q in (q_start, q_goal):
        assert np.all(q >= limits.position_lower + MARGIN_RAD) and np.all(q <= limits.position_upper - MARGIN_RAD)
    assert np.all(np.abs(q_goal - q_start) >= MIN_MOVE_RAD)
    # every registered method with its defaults, and the multi-start NLP
    labels = [m.label for m in suite.methods]
    assert labels[:-1] == [m.label for m in default_methods(methods.REGISTRY)]
    assert labels[-1] == "bspline-nlp-multistart" and suite.methods[-1].options == {"starts": RANDOM_SUITE_NLP_STARTS}
