"""The seeded generator that drew the ``random``, ``robots`` and ``dynamics`` suites' tasks, once.

The tasks live in ``bench/suites/random.toml``, ``robots.toml`` and ``dynamics.toml``; they are
not re-drawn at run time. This module documents how they were made and lets a test check that
the committed files equal a fresh draw (the dynamics suite's filter plans every candidate, so its
test checks the draw and a sample of the filter). ``python -m bench.sweep.tasks`` rewrites the
random and robots files, ``python -m bench.sweep.tasks dynamics`` the dynamics one (minutes:
only needed if the generator or the filter's planner changes).
"""

from __future__ import annotations

import sys

import numpy as np

import robots
from bench.sweep.suite import SUITES_DIR

#: the generator seed of the random suite
RANDOM_SUITE_SEED = 20250105
#: tasks in the random suite
RANDOM_SUITE_TASKS = 50
#: seeds per stochastic method in the random suite
RANDOM_SUITE_SEEDS = 5
#: the starts of the random suite's multi-start NLP (the uniform start and random ones per seed)
RANDOM_SUITE_NLP_STARTS = 4
#: distance kept from either end of each joint's range, rad
MARGIN_RAD = np.deg2rad(10.0)
#: every joint moves at least this far, rad
MIN_MOVE_RAD = np.deg2rad(10.0)
#: decimals of the angles written to the suite file (1e-6 rad)
DECIMALS = 6

#: the robots of the robots suite, in order; robot k draws its tasks with seed ROBOTS_SUITE_SEED + k
ROBOTS_SUITE_ROBOTS = ("aubo_i5", "panda", "ur5")
ROBOTS_SUITE_SEED = 20250112
#: tasks per robot in the robots suite
ROBOTS_SUITE_TASKS = 10
#: seeds per stochastic method in the robots suite
ROBOTS_SUITE_SEEDS = 3
#: distance kept from either end of each joint's range in the robots suite, a fraction of the range
ROBOTS_SUITE_MARGIN = 0.1


#: the dynamics suite: acceleration and jerk limits x this, the robot's velocity and effort
DYNAMICS_SCALE = 10.0
#: the dynamics suite's payload: 5 kg, 0.1 m along the flange's z axis (kg, m, kg m^2)
DYNAMICS_PAYLOAD = {"mass": 5.0, "com": [0.0, 0.0, 0.1], "inertia": [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]}
#: the generator seed of the dynamics suite's candidates, how many are drawn, seeds per stochastic method
DYNAMICS_SUITE_SEED = 20250111
DYNAMICS_SUITE_CANDIDATES = 60
DYNAMICS_SUITE_SEEDS = 10
#: a candidate is kept when the straight-line family is at least this much slower with torque limits
DYNAMICS_MIN_SLOWDOWN = 0.03
#: the straight-line family of the filter: (method name, options)
DYNAMICS_FILTER_METHOD = ("bspline-nlp", {"segments": 10, "per_joint": False})
#: the paper's task (sec. 6.2), rad
PAPER_Q_START = (0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472)
PAPER_Q_GOAL = (0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0)

#: the dynamics suite's method configurations
DYNAMICS_METHODS = """\
[[methods]]
name = "bspline-nlp"            # the straight-line family (one path shape for every joint), 10 segments
label = "bspline-nlp-10seg"
segments = 10

[[methods]]
name = "bspline-nlp"            # a free path per joint, 10 segments
label = "bspline-nlp-10seg-per-joint"
segments = 10
per_joint = true

[[methods]]
name = "bspline-nlp"            # the GA's own families (7 segments): straight line and free path
segments = 7

[[methods]]
name = "bspline-nlp"
label = "bspline-nlp-per-joint"
per_joint = true

[[methods]]
name = "bspline-ga"             # the paper's GA on the straight line

[[methods]]
name = "bspline-ga"             # the GA searching the path: a shared shape and each joint's deviation
label = "bspline-ga-per-joint"  # from it within +-0.05 (docs/methods.md#the-path-per-joint)
per_joint = true
joint_deviation = 0.05

[[methods]]
name = "toppra"                 # the velocity / acceleration / torque optimum on the straight line (no jerk)

[[methods]]
name = "drake-kto"              # Drake's effort bounds with the payload in its plant

[[methods]]
name = "ruckig"                 # the jerk-limited optimum, torques ignored (the judge reports them)

[[methods]]
name = "ruckig"                 # ... slowed uniformly until the torques fit: what a practitioner does today
label = "ruckig-torque-scaled"
torque = "scale"
"""


def draw_tasks(robot, count: int, seed: int, margin: float = MARGIN_RAD,
               min_move: float = MIN_MOVE_RAD) -> tuple[np.ndarray, np.ndarray]:
    """Random start and goal configurations, uniform inside the joint range.

    Every angle lies at least ``margin`` (one value, or one per joint) inside the range and every
    joint moves at least
    ``min_move`` (a goal angle too close to its start is redrawn). Angles are rounded to
    :data:`DECIMALS` decimals before the checks, so the written values satisfy them.

    Parameters
    ----------
    robot : Robot
    count : number of tasks
    seed : generator seed (numpy ``default_rng``)
    margin : rad, scalar or (dof,)
    min_move : rad

    Returns
    -------
    q_start, q_goal : each (count, dof) rad
    """
    rng = np.random.default_rng(seed)
    shape = (count, robot.dof)
    low = np.broadcast_to(robot.limits.position_lower + margin, shape)
    high = np.broadcast_to(robot.limits.position_upper - margin, shape)
    q_start = np.round(rng.uniform(low, high), DECIMALS)
    q_goal = np.round(rng.uniform(low, high), DECIMALS)
    short = np.abs(q_goal - q_start) < min_move
    while short.any():
        q_goal[short] = np.round(rng.uniform(low[short], high[short]), DECIMALS)
        short = np.abs(q_goal - q_start) < min_move
    return q_start, q_goal


def random_suite_text() -> str:
    """The content of ``bench/suites/random.toml``, drawn afresh."""
    robot = robots.load("aubo_i5")
    q_start, q_goal = draw_tasks(robot, RANDOM_SUITE_TASKS, RANDOM_SUITE_SEED)
    lines = [
        "# Generated by `python -m bench.sweep.tasks` (bench/sweep/tasks.py); do not edit by hand.",
        f"# {RANDOM_SUITE_TASKS} tasks drawn once with generator seed {RANDOM_SUITE_SEED}: start and goal "
        "uniform in the joint",
        f"# range less a margin of {np.rad2deg(MARGIN_RAD):g} deg at each end, every joint moving "
        f"at least {np.rad2deg(MIN_MOVE_RAD):g} deg.",
        "# Every registered method with its defaults, and the NLP from several starts as the family's yardstick.",
        'name = "random"',
        'robot = "aubo_i5"',
        f"seeds = {RANDOM_SUITE_SEEDS}",
        f'description = "{RANDOM_SUITE_TASKS} random AUBO-i5 tasks, every method, '
        f'{RANDOM_SUITE_SEEDS} seeds of each stochastic one."',
    ]
    width = len(str(RANDOM_SUITE_TASKS))
    for number, (start, goal) in enumerate(zip(q_start, q_goal), start=1):
        lines += ["", "[[tasks]]", f'name = "random-{number:0{width}d}"',
                  f"q_start = {_vector(start)}", f"q_goal = {_vector(goal)}"]
    lines += ["", "[[methods]]", 'name = "*"', "", "[[methods]]", 'name = "bspline-nlp"',
              'label = "bspline-nlp-multistart"', f"starts = {RANDOM_SUITE_NLP_STARTS}"]
    return "\n".join(lines) + "\n"


def robots_suite_text() -> str:
    """The content of ``bench/suites/robots.toml``, drawn afresh."""
    lines = [
        "# Generated by `python -m bench.sweep.tasks` (bench/sweep/tasks.py); do not edit by hand.",
        f"# {ROBOTS_SUITE_TASKS} tasks per robot, robot k ({', '.join(ROBOTS_SUITE_ROBOTS)}) drawn once with "
        f"generator seed {ROBOTS_SUITE_SEED} + k:",
        f"# start and goal uniform in the joint range less {ROBOTS_SUITE_MARGIN:.0%} of it at each end, every joint "
        f"moving at least {np.rad2deg(MIN_MOVE_RAD):g} deg.",
        "# No [[methods]]: every registered method with its defaults.",
        'name = "robots"',
        f'robot = "{ROBOTS_SUITE_ROBOTS[0]}"',
        f"seeds = {ROBOTS_SUITE_SEEDS}",
        f'description = "{ROBOTS_SUITE_TASKS} random tasks on each of {", ".join(ROBOTS_SUITE_ROBOTS)}, every method, '
        f'{ROBOTS_SUITE_SEEDS} seeds of each stochastic one."',
    ]
    for k, name in enumerate(ROBOTS_SUITE_ROBOTS):
        robot = robots.load(name)
        margin = ROBOTS_SUITE_MARGIN * (robot.limits.position_upper - robot.limits.position_lower)
        q_start, q_goal = draw_tasks(robot, ROBOTS_SUITE_TASKS, ROBOTS_SUITE_SEED + k, margin=margin)
        width = len(str(ROBOTS_SUITE_TASKS))
        for number, (start, goal) in enumerate(zip(q_start, q_goal), start=1):
            lines += ["", "[[tasks]]", f'name = "{name}-{number:0{width}d}"', f'robot = "{name}"',
                      f"q_start = {_vector(start)}", f"q_goal = {_vector(goal)}"]
    return "\n".join(lines) + "\n"


def dynamics_limits(robot) -> dict:
    """The dynamics suite's limits on ``robot``: velocity as the robot's, acceleration and jerk
    x :data:`DYNAMICS_SCALE`, torque the robot's effort (N m)."""
    limits = robot.limits
    return {"velocity": limits.velocity, "acceleration": DYNAMICS_SCALE * limits.acceleration,
            "jerk": DYNAMICS_SCALE * limits.jerk, "torque": limits.torque}


def straight_line_slowdown(robot, q_start, q_goal) -> tuple[float | None, float | None]:
    """The dynamics suite's filter figure of one task: the judged durations (s) of
    :data:`DYNAMICS_FILTER_METHOD` (the straight-line family) without and with the torque limits
    and the payload; None for a run that is not judge-feasible."""
    from bench.judge import judge
    from methods import REGISTRY, Problem

    name, options = DYNAMICS_FILTER_METHOD
    planner = REGISTRY[name](**options)
    limits = dynamics_limits(robot)
    durations = []
    for torque, payload in ((None, None), (limits["torque"], DYNAMICS_PAYLOAD)):
        problem = Problem(robot, q_start, q_goal, limits["velocity"], limits["acceleration"], limits["jerk"],
                          torque=torque, payload=payload)
        plan = planner.plan(problem)
        verdict = None if plan.trajectory is None else judge(problem, plan.trajectory)
        durations.append(verdict.duration_s if verdict is not None and verdict.feasible else None)
    return durations[0], durations[1]


def dynamics_suite_text(slowdown=straight_line_slowdown) -> str:
    """The content of ``bench/suites/dynamics.toml``: the paper's task and the random candidates
    that pass the filter, each with the filter's figures in a comment.

    Parameters
    ----------
    slowdown : ``(robot, q_start, q_goal) -> (duration without torque, with torque)``, s (None:
        not judge-feasible); the default plans :data:`DYNAMICS_FILTER_METHOD`
    """
    robot = robots.load("aubo_i5")
    limits = dynamics_limits(robot)
    q_start, q_goal = draw_tasks(robot, DYNAMICS_SUITE_CANDIDATES, DYNAMICS_SUITE_SEED)
    name, options = DYNAMICS_FILTER_METHOD
    family = f"{name} " + ", ".join(f"{key} = {str(value).lower()}" for key, value in options.items())
    kept, rejected = [], []
    for number, (start, goal) in enumerate(zip(q_start, q_goal), start=1):
        without, with_torque = slowdown(robot, start, goal)
        ratio = None if without is None or with_torque is None else with_torque / without - 1
        (kept if ratio is not None and ratio >= DYNAMICS_MIN_SLOWDOWN else rejected).append(
            (number, start, goal, without, with_torque, ratio))
    unsolved = sum(ratio is None for *_, ratio in rejected)
    paper = slowdown(robot, np.array(PAPER_Q_START), np.array(PAPER_Q_GOAL))
    lines = [
        "# Generated by `python -m bench.sweep.tasks dynamics` (bench/sweep/tasks.py); do not edit by hand.",
        "# Torque limits and a payload on the AUBO-i5: the paper's velocity limits, its acceleration and jerk",
        f"# limits x {DYNAMICS_SCALE:g}, the rated effort (133 / 13.5 N m, AUBO's description) and a {DYNAMICS_PAYLOAD['mass']:g} kg "
        "payload 0.1 m",
        "# along the flange's z axis. Then torque binds, and the path a method takes matters.",
        "#",
        f"# Filter: {DYNAMICS_SUITE_CANDIDATES} candidates drawn with generator seed {DYNAMICS_SUITE_SEED} as the random "
        "suite's are (joint",
        f"# range less {np.rad2deg(MARGIN_RAD):g} deg at each end, every joint moving at least "
        f"{np.rad2deg(MIN_MOVE_RAD):g} deg); a candidate is kept when the",
        f"# straight-line family ({family}) is judge-feasible with and without",
        f"# the torque limits and payload and at least {100 * DYNAMICS_MIN_SLOWDOWN:g} % slower with them, so that the suite "
        "discriminates.",
        f"# Result: {len(kept)} of {DYNAMICS_SUITE_CANDIDATES} kept ({len(rejected) - unsolved} slowed by less, "
        f"{unsolved} not solved by the filter's planner);",
        "# each task's line gives the two judged durations. Names keep the candidate's number.",
        "# The paper's task (table4) is in regardless: " + _filter_words(*paper) + ".",
        'name = "dynamics"',
        'robot = "aubo_i5"',
        f"seeds = {DYNAMICS_SUITE_SEEDS}",
        f'description = "Torque limits and a {DYNAMICS_PAYLOAD["mass"]:g} kg payload on the AUBO-i5 (acceleration and jerk '
        f'x {DYNAMICS_SCALE:g}): the paper\'s task and {len(kept)} random tasks where torque slows the straight line by '
        f'>= {100 * DYNAMICS_MIN_SLOWDOWN:g} %; {DYNAMICS_SUITE_SEEDS} seeds of each stochastic method."',
    ]
    width = len(str(DYNAMICS_SUITE_CANDIDATES))
    tasks = [("table4", np.array(PAPER_Q_START), np.array(PAPER_Q_GOAL), paper)]
    tasks += [(f"dynamics-{number:0{width}d}", start, goal, (without, with_torque))
              for number, start, goal, without, with_torque, _ in kept]
    payload = ", ".join(f"{key} = {_exact(value) if isinstance(value, list) else repr(value)}"
                        for key, value in DYNAMICS_PAYLOAD.items())
    for task_name, start, goal, figures in tasks:
        lines += ["", "[[tasks]]", f'name = "{task_name}"', f"# filter: {_filter_words(*figures)}",
                  f"q_start = {_vector(start)}", f"q_goal = {_vector(goal)}",
                  *(f"{key} = {_exact(limits[key])}" for key in ("acceleration", "jerk", "torque")),
                  f"payload = {{ {payload} }}"]
    return "\n".join(lines) + "\n\n" + DYNAMICS_METHODS


def _filter_words(without: float | None, with_torque: float | None) -> str:
    if without is None or with_torque is None:
        return f"straight line {_seconds(without)} s without torque limits, {_seconds(with_torque)} s with them"
    return (f"straight line {without:.4f} s without torque limits, {with_torque:.4f} s with them "
            f"({100 * (with_torque / without - 1):+.2f} %)")


def _seconds(value: float | None) -> str:
    return "not feasible" if value is None else f"{value:.4f}"


def _vector(values) -> str:
    return "[" + ", ".join(f"{value:.{DECIMALS}f}" for value in values) + "]"


def _exact(values) -> str:
    """Numbers in their shortest exact (round-trip) form."""
    return "[" + ", ".join(repr(float(value)) for value in values) + "]"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    suites = {"dynamics": dynamics_suite_text} if argv == ["dynamics"] else {
        "random": random_suite_text, "robots": robots_suite_text}
    for name, make in suites.items():
        path = SUITES_DIR / f"{name}.toml"
        path.write_text(make(), encoding="utf-8")
        print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
