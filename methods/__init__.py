"""The planners. Each turns a :class:`Problem` into a :class:`Plan` holding a :class:`Trajectory`.

``REGISTRY[name](**options).plan(problem, seed=0)`` runs the method called ``name``. Each
planner class has ``name``, ``stochastic`` (whether the seed matters) and ``Options`` (the
dataclass of its options, with defaults).
"""

from __future__ import annotations

from methods.bspline_cmaes import BSplineCmaesPlanner
from methods.bspline_de import BSplineDePlanner
from methods.bspline_ga import BSplineGAPaperPlanner, BSplineGAPlanner, BSplineRandomPlanner, BSplineUniformPlanner
from methods.bspline_nlp import BsplineNlpPlanner
from methods.drake_kto import DrakeKtoPlanner
from methods.ompl_nlp import OmplNlpPlanner
from methods.ompl_toppra import OmplToppraPlanner
from methods.paper_table3 import PaperTable3Planner
from methods.plan import Plan, PlanStatus
from methods.polynomial import CubicPlanner, QuinticPlanner
from methods.problem import Problem
from methods.ruckig_planner import RuckigPlanner
from methods.toppra_planner import ToppraPlanner
from methods.trajectory import PiecewisePolynomial, Trajectory

#: method name -> planner class
REGISTRY: dict[str, type] = {
    RuckigPlanner.name: RuckigPlanner,
    BSplineGAPlanner.name: BSplineGAPlanner,
    BSplineGAPaperPlanner.name: BSplineGAPaperPlanner,
    BSplineUniformPlanner.name: BSplineUniformPlanner,
    BSplineRandomPlanner.name: BSplineRandomPlanner,
    CubicPlanner.name: CubicPlanner,
    QuinticPlanner.name: QuinticPlanner,
    PaperTable3Planner.name: PaperTable3Planner,
    BsplineNlpPlanner.name: BsplineNlpPlanner,
    BSplineCmaesPlanner.name: BSplineCmaesPlanner,
    BSplineDePlanner.name: BSplineDePlanner,
    ToppraPlanner.name: ToppraPlanner,
    DrakeKtoPlanner.name: DrakeKtoPlanner,
    OmplNlpPlanner.name: OmplNlpPlanner,
    OmplToppraPlanner.name: OmplToppraPlanner,
}

__all__ = ["REGISTRY", "Plan", "PlanStatus", "Problem", "PiecewisePolynomial", "Trajectory"]
