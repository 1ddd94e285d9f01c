"""The planners. Each turns a :class:`Problem` into a :class:`Plan` holding a :class:`Trajectory`.

``REGISTRY[name](**options).plan(problem, seed=0)`` runs the method called ``name``. Each
planner class has ``name``, ``stochastic`` (whether the seed matters) and ``Options`` (the
dataclass of its options, with defaults).
"""

from __future__ import annotations

from methods.plan import Plan, PlanStatus
from methods.problem import Problem
from methods.ruckig_planner import RuckigPlanner
from methods.trajectory import PiecewisePolynomial, Trajectory

#: method name -> planner class
REGISTRY: dict[str, type] = {
    RuckigPlanner.name: RuckigPlanner,
}

__all__ = ["REGISTRY", "Plan", "PlanStatus", "Problem", "PiecewisePolynomial", "Trajectory"]
