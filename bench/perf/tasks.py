"""The tasks planning time is measured on: one :class:`PerfTask` per entry of :data:`GATE_TASKS`.

A perf task names a task of a bundled suite. Its :meth:`PerfTask.spec` is what a timing
process of any revision needs to rebuild the same :class:`methods.Problem`: the robot's name and
the task's keywords (joint angles and limits resolved by this code), passed to ``Problem`` as
they are. A task whose keywords an older revision's ``Problem`` does not take (e.g. torque
limits) is reported as new in the comparison, not as an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import robots
from bench.sweep.suite import load_suite


@dataclass(frozen=True)
class PerfTask:
    """A task of a bundled suite, timed by ``trajbench perf``.

    Attributes
    ----------
    suite : name of a bundled suite (``bench/suites/<suite>.toml``)
    task : name of one of its tasks
    skip : methods ``perf --against`` does not time on this task (their code path there is
        another method's, timed on it)
    """

    suite: str
    task: str
    skip: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        """``suite/task``, how tables and JSON files name it."""
        return f"{self.suite}/{self.task}"

    def _suite_task(self):
        suite = load_suite(self.suite)
        return suite, next(task for task in suite.tasks if task.name == self.task)

    def problem(self):
        """The task as a :class:`methods.Problem` of this code, on the task's robot."""
        _, task = self._suite_task()
        return task.problem(robots.load(task.robot))

    def spec(self) -> dict:
        """JSON-safe {label, robot, problem}: ``methods.Problem(robots.load(robot), **problem)``
        rebuilds the task in any revision that takes these keywords."""
        _, task = self._suite_task()
        keywords = task.to_dict()
        del keywords["name"], keywords["robot"]
        return {"label": self.label, "robot": task.robot, "problem": keywords}


#: the paper's task (sec. 6.2, Table 4): what ``trajbench perf`` times
PAPER_TASK = PerfTask("paper", "table4")

#: the dynamics suite's paper task: torque limits and a payload (the torque-aware code paths);
#: bspline-cmaes and bspline-de evaluate bspline-ga's fitness, whose torque path bspline-ga times
#: here (the two would add 3.5 s per round and side, the gate's longest step)
DYNAMICS_TASK = PerfTask("dynamics", "table4", skip=("bspline-cmaes", "bspline-de"))

#: the tasks ``trajbench perf --against`` times every method on, in this order
GATE_TASKS: tuple[PerfTask, ...] = (PAPER_TASK, DYNAMICS_TASK)

#: a scene of the obstacles suite: what plain ``trajbench perf`` times the OMPL pipelines on
OBSTACLES_TASK = PerfTask("obstacles", "pillar")
#: methods plain ``trajbench perf`` times on another task than the paper's (the pipelines that plan
#: around obstacles: on the paper's task they would only time the straight line)
TASK_OF = {"ompl-nlp": OBSTACLES_TASK, "ompl-toppra": OBSTACLES_TASK}
#: the scene of ten obstacles the judge's collision check is timed on (``trajbench perf --collision``)
COLLISION_TASK = PerfTask("obstacles", "clutter")
