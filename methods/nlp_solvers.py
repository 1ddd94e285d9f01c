"""The two solvers of bspline-nlp on one CasADi problem (x, p, f, g): SQP and IPOPT.

- :class:`SqpSolver`: CasADi's ``sqpmethod`` with a Hessian of :data:`HESSIANS` (the exact one
  of the Lagrangian, made positive definite by clipping its eigenvalues, or a quasi-Newton
  approximation) and a QP solver of :data:`QP_SOLVERS`: qpOASES (primal active set) or DAQP
  (dual active set).
- :class:`IpoptSolver`: IPOPT (MUMPS), optionally warm-started from given multipliers.

Both are deterministic: the same start and problem data give the same result whatever was
solved before. IPOPT keeps no state between calls. CasADi's qpOASES and DAQP interfaces do
(qpOASES hot-starts every QP from the last working set, across calls; one DAQP object reused
across plans gave other results after its QPs had failed), so the SQP builds a fresh
``sqpmethod`` for every solve from derivative functions built once (about 0.25 ms), keeping one
template instance alive so that the QP plugin is not unloaded and reloaded (about 7 ms).
qpOASES prints a banner on stdout when its memory is allocated; its construction runs with
file descriptor 1 silenced (DAQP prints nothing; silencing costs ~0.05 ms). Why these choices
and what they cost: ``docs/methods.md#bspline-nlp``.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os
import time
from dataclasses import dataclass

import casadi
import numpy as np

#: SQP statuses that may end at a KKT point: converged, or no QP step left (a solved QP's
#: optimality conditions with a zero step are the NLP's first-order conditions, whatever the
#: Hessian; the gradient of the Lagrangian tells them from a failed QP's, :data:`_SQP_STATIONARITY`)
_SQP_CONVERGED = ("Solve_Succeeded", "Search_Direction_Becomes_Too_Small")

#: the largest constraint violation an SQP result may have (rows are O(1): normalised limits, rad)
_SQP_FEASIBILITY = 1e-8

#: the largest gradient of the Lagrangian (max norm; the objective is in s) an SQP result that
#: ended on a short step may have: a QP that fails returns no step, which ``sqpmethod`` reports as
#: a short one. Measured on 81 tasks at 7 and 10 segments: at most 2.7e-5 where the step was short
#: at an optimum, 0.69 to 2.3 where it was short because DAQP's QP failed (docs/methods.md)
_SQP_STATIONARITY = 1e-3

#: ``sqpmethod`` settings per QP solver. DAQP works in the dual through the inverse Hessian, so
#: the exact Hessian's eigenvalues are clipped at 1e-4 rather than ``sqpmethod``'s 1e-7 (at 1e-7
#: its QP solutions violated their rows by up to 6e-7; at 1e-4 by about 1e-9), and its tolerances are tightened;
#: its steps then end in that noise, so a step below 1e-9 (the variables are O(1): s, ratios)
#: ends the solve (``Search_Direction_Becomes_Too_Small``) instead of nine more iterations of it
#: (docs/methods.md#bspline-nlp)
QP_SOLVERS = {
    "qpoases": {"qpsol": "qpoases", "qpsol_options": {"printLevel": "none", "error_on_fail": False}},
    "daqp": {"qpsol": "daqp", "convexify_margin": 1e-4, "min_step_size": 1e-9,
             "qpsol_options": {"error_on_fail": False,
                               "daqp": {"primal_tol": 1e-12, "zero_tol": 1e-15, "pivot_tol": 1e-10}}},
}


#: ``sqpmethod`` settings per Hessian: "exact" (the Hessian of the Lagrangian, its eigenvalues
#: clipped to make it positive definite) or "bfgs" (``sqpmethod``'s damped BFGS update, positive
#: definite by construction, from the identity; no second derivatives are built or evaluated)
HESSIANS = {
    "exact": {"hessian_approximation": "exact", "convexify_strategy": "eigen-clip"},
    "bfgs": {"hessian_approximation": "limited-memory", "convexify_strategy": "none"},
}


@dataclass(frozen=True)
class Solution:
    """The outcome of one solve.

    Attributes
    ----------
    x : (n,) the final point (also when the solve failed)
    lam_g, lam_x : multipliers of the constraints and of the bounds
    solver : "sqp" or "ipopt"
    status : the solver's return status
    iterations : its iteration count
    success : converged to a feasible KKT point
    time_s : wall time of the solve, s (for an SQP including its fresh construction)
    """

    x: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    solver: str
    status: str
    iterations: int
    success: bool
    time_s: float


def _flat(value) -> np.ndarray:
    return np.asarray(value, dtype=float).ravel()


class IpoptSolver:
    """IPOPT on (x, p, f, g).

    Parameters
    ----------
    x, p, f, g : CasADi SX decision vector, parameters, objective, constraints
    tolerance, max_iter : IPOPT's ``tol`` and ``max_iter``
    warm_options : further IPOPT options (a warm start, a Hessian approximation)
    """

    name = "ipopt"

    def __init__(self, x, p, f, g, tolerance: float, max_iter: int, warm_options: dict):
        options = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                   "ipopt.tol": tolerance, "ipopt.max_iter": max_iter, **warm_options}
        self._solver = casadi.nlpsol("bspline_nlp_ipopt", "ipopt", {"x": x, "p": p, "f": f, "g": g}, options)

    def solve(self, x0, bounds: dict, p, lam_g0=None, lam_x0=None) -> Solution:
        start = time.perf_counter()
        warm = {} if lam_g0 is None else {"lam_g0": lam_g0, "lam_x0": lam_x0}
        result = self._solver(x0=x0, p=p, **warm, **bounds)
        stats = self._solver.stats()
        return Solution(_flat(result["x"]), _flat(result["lam_g"]), _flat(result["lam_x"]), self.name,
                        stats["return_status"], int(stats["iter_count"]), bool(stats["success"]),
                        time.perf_counter() - start)


class SqpSolver:
    """CasADi ``sqpmethod``, fresh per solve.

    Parameters
    ----------
    x, p, f, g : CasADi SX decision vector, parameters, objective, constraints
    tolerance : ``tol_pr`` and ``tol_du``
    max_iter : SQP iterations
    qp : the QP solver, a key of :data:`QP_SOLVERS`
    hessian : a key of :data:`HESSIANS` (also an attribute)
    """

    name = "sqp"

    def __init__(self, x, p, f, g, tolerance: float, max_iter: int, qp: str = "qpoases", hessian: str = "exact"):
        jac_fg = casadi.Function("jac_fg", [x, p], [f, casadi.gradient(f, x), g, casadi.jacobian(g, x)],
                                 ["x", "p"], ["f", "grad_f_x", "g", "jac_g_x"])
        derivatives = {"jac_fg": jac_fg}
        lam_g = casadi.SX.sym("lam_g", g.shape[0])
        if hessian == "exact":
            lam_f = casadi.SX.sym("lam_f")
            derivatives["hess_lag"] = casadi.Function("hess_lag", [x, p, lam_f, lam_g],
                                                      [casadi.hessian(lam_f * f + casadi.dot(lam_g, g), x)[0]],
                                                      ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
        self.hessian = hessian
        self._fg = casadi.Function("bspline_nlp_fg", [x, p], [f, g])
        # the gradient of the Lagrangian without the bounds' multipliers: grad f + J^T lam_g
        self._lagrangian_gradient = casadi.Function("bspline_nlp_grad_lag", [x, p, lam_g],
                                                    [casadi.gradient(f, x) + casadi.jtimes(g, x, lam_g, True)])
        X, P = casadi.MX.sym("x", x.shape[0]), casadi.MX.sym("p", p.shape[0])
        F, G = self._fg(X, P)
        self._problem = {"x": X, "p": P, "f": F, "g": G}
        self._options = {**HESSIANS[hessian], **derivatives, "max_iter": max_iter,
                         "tol_pr": tolerance, "tol_du": tolerance, "error_on_fail": False,
                         # no parametric sensitivities (lam_p): its gradient function is not built
                         # (a third of each construction, 0.12 ms)
                         "calc_lam_p": False, "no_nlp_grad": True,
                         "print_header": False, "print_iteration": False, "print_status": False, "print_time": False,
                         **QP_SOLVERS[qp]}
        self._template = self._fresh()  # keeps the QP plugin loaded

    def _fresh(self) -> casadi.Function:
        with _quiet_stdout() if self._options["qpsol"] == "qpoases" else contextlib.nullcontext():
            return casadi.nlpsol("bspline_nlp_sqp", "sqpmethod", self._problem, self._options)

    def solve(self, x0, bounds: dict, p, lam_g0=None, lam_x0=None) -> Solution:
        start = time.perf_counter()
        solver = self._fresh()
        warm = {} if lam_g0 is None else {"lam_g0": lam_g0, "lam_x0": lam_x0}
        result = solver(x0=x0, p=p, **warm, **bounds)
        try:
            stats = solver.stats()
            status, iterations = stats["return_status"], int(stats["iter_count"])
        except RuntimeError:  # CasADi cannot name some failures (an unset status string)
            status, iterations = "Unknown_Failure", 0
        x, g, lam_g, lam_x = (_flat(result[key]) for key in ("x", "g", "lam_g", "lam_x"))
        violation = np.max(np.maximum(np.maximum(g - bounds["ubg"], bounds["lbg"] - g), 0.0), initial=0.0)
        success = status in _SQP_CONVERGED and bool(np.all(np.isfinite(x)) and violation <= _SQP_FEASIBILITY)
        if success and status != "Solve_Succeeded":  # a short step: at a KKT point, or a failed QP?
            success = self._stationarity(x, p, lam_g, lam_x) <= _SQP_STATIONARITY
        return Solution(x, lam_g, lam_x, self.name, status, iterations, success, time.perf_counter() - start)

    def _stationarity(self, x, p, lam_g, lam_x) -> float:
        """The max norm of the Lagrangian's gradient at (x, p) with these multipliers."""
        return float(np.max(np.abs(_flat(self._lagrangian_gradient(x, p, lam_g)) + lam_x), initial=0.0))


@functools.lru_cache(maxsize=1)
def _libc() -> ctypes.CDLL:
    return ctypes.CDLL(None)


@contextlib.contextmanager
def _quiet_stdout():
    """Silence standard output inside the block: CasADi forwards its plugins' prints (qpOASES's
    banner) to Python's ``sys.stdout``, plain C code prints to file descriptor 1; both go to
    /dev/null, with every buffer flushed on both sides so that nothing else is lost."""
    with open(os.devnull, "w") as null, contextlib.redirect_stdout(null):
        try:
            saved = os.dup(1)
        except OSError:  # no file descriptor 1 (a closed or embedded stdout)
            yield
            return
        _libc().fflush(None)
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            _libc().fflush(None)
            os.dup2(saved, 1)
            os.close(saved)
