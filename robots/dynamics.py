"""Inverse dynamics of a serial chain by the recursive Newton-Euler algorithm, NumPy or CasADi.

``tau = M(q) qdd + C(q, qd) qd + g(q)`` for the rigid bodies of a :class:`SerialChain`, with
an optional payload welded to the flange, gravity 9.81 m/s^2 along the base's -z. No rotor
inertia, no friction. One implementation serves both backends: it works on 3-vectors held as
tuples of scalars, each scalar a NumPy array of samples (vectorised) or a CasADi expression,
and drops the terms that the chain's constants make zero (an axis along z, quarter-turn joint
origins). For NumPy and plain floats it is traced once into straight-line code (a Python
function of the joint values doing only the arithmetic the arm needs), so no bookkeeping runs
per call. Checked against Drake's
``MultibodyPlant`` (``tests/robots/test_dynamics.py``); the algorithm and the measurements:
``docs/robots.md#inverse-dynamics``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robots.chain import SerialChain
from robots.inertial import Inertial, combine

#: standard gravity, m/s^2, acting along -z of the base frame
GRAVITY = 9.81

#: constants of the model within this of 0 or +-1 are taken as exactly that: in rotation matrices
#: and unit axes such values are float noise (~1e-16) of exact ones, and 1e-14 m, kg m or kg m^2
#: is far below what any arm's data resolve
_SNAP = 1e-14


def _snap(value: float) -> float:
    for exact in (0.0, 1.0, -1.0):
        if abs(value - exact) < _SNAP:
            return exact
    return float(value)


def _constants(array) -> tuple:
    """A NumPy vector or matrix as nested tuples of snapped Python floats."""
    array = np.asarray(array, dtype=float)
    if array.ndim == 1:
        return tuple(_snap(x) for x in array)
    return tuple(_constants(row) for row in array)


def _is_constant(x) -> bool:
    return isinstance(x, float)


def _mul(a, b):
    """a * b, skipping constant zeros and ones."""
    if _is_constant(a):
        if a == 0.0:
            return 0.0
        if a == 1.0:
            return b
        if a == -1.0 and not _is_constant(b):
            return -b
    if _is_constant(b):
        if b == 0.0:
            return 0.0
        if b == 1.0:
            return a
        if b == -1.0:
            return -a
    return a * b


def _add(*terms):
    """The sum of ``terms``, skipping constant zeros."""
    total = 0.0
    for term in terms:
        if _is_constant(term) and term == 0.0:
            continue
        total = term if _is_constant(total) and total == 0.0 else total + term
    return total


class _Symbol:
    """A value of the recursion while it is traced into straight-line code (:class:`_Code`)."""

    __slots__ = ("code", "name")

    def __init__(self, code: "_Code", name: str):
        self.code, self.name = code, name

    def __add__(self, other):
        return self.code.assign(f"{self.name} + {_term(other)}", self, other)

    def __radd__(self, other):
        return self.code.assign(f"{_term(other)} + {self.name}", other, self)

    def __mul__(self, other):
        return self.code.assign(f"{self.name} * {_term(other)}", self, other)

    def __rmul__(self, other):
        return self.code.assign(f"{_term(other)} * {self.name}", other, self)

    def __neg__(self):
        return self.code.assign(f"-{self.name}", self)


def _term(x) -> str:
    return x.name if isinstance(x, _Symbol) else repr(float(x))


class _Code:
    """Straight-line code recorded from operations on :class:`_Symbol` values."""

    def __init__(self):
        self.lines: list[tuple[str, str, tuple[str, ...]]] = []  # (target, expression, names it reads)

    def assign(self, text: str, *operands) -> _Symbol:
        name = f"t{len(self.lines)}"
        self.lines.append((name, text, tuple(x.name for x in operands if isinstance(x, _Symbol))))
        return _Symbol(self, name)

    def function(self, inputs: list[str], outputs: list):
        """The recorded code as ``f(*inputs, sin, cos) -> tuple(outputs)``; every value is
        deleted after its last use, so a batch holds only the arrays still needed."""
        returned = {x.name for x in outputs if isinstance(x, _Symbol)}
        last = {}
        for index, (_, _, names) in enumerate(self.lines):
            for name in names:
                last[name] = index
        body = []
        for index, (target, text, names) in enumerate(self.lines):
            body.append(f"    {target} = {text}")
            dead = sorted({name for name in names if last[name] == index and name not in returned})
            if dead:
                body.append(f"    del {', '.join(dead)}")
        source = (f"def traced({', '.join([*inputs, 'sin', 'cos'])}):\n" + "\n".join(body)
                  + f"\n    return ({', '.join(map(_term, outputs))},)\n")
        namespace: dict = {}
        exec(compile(source, "<robots.dynamics traced>", "exec"), namespace)
        return namespace["traced"]


def _sub(a, b):
    return _add(a, _mul(-1.0, b))


def _cross(a: tuple, b: tuple) -> tuple:
    return (_sub(_mul(a[1], b[2]), _mul(a[2], b[1])),
            _sub(_mul(a[2], b[0]), _mul(a[0], b[2])),
            _sub(_mul(a[0], b[1]), _mul(a[1], b[0])))


def _vadd(*vectors) -> tuple:
    return tuple(_add(*components) for components in zip(*vectors))


def _scale(s, v: tuple) -> tuple:
    return tuple(_mul(s, x) for x in v)


def _matvec(R, v: tuple) -> tuple:
    return tuple(_add(*(_mul(r, x) for r, x in zip(row, v))) for row in R)


def _matvec_t(R, v: tuple) -> tuple:
    """R^T v."""
    return tuple(_add(*(_mul(R[i][k], v[i]) for i in range(3))) for k in range(3))


@dataclass(frozen=True)
class _Body:
    """Joint j and the body it moves, as the recursion reads them (all constants in the body's frame).

    ``R(q) = A + sin q B + cos q C`` is the body frame's orientation in its parent's,
    ``p`` its origin there (m), ``axis`` the joint axis, ``mass`` (kg), ``first_moment`` = mass x
    centre of mass (kg m), ``inertia`` about the body frame's origin (kg m^2).
    """

    A: tuple
    B: tuple
    C: tuple
    p: tuple
    axis: tuple
    mass: float
    first_moment: tuple
    inertia: tuple


#: (InverseDynamics.key, qd given, qdd given, gravity) -> the traced function: shared by every
#: instance of the same model (the judge builds one per verdict; tracing costs ~30 ms)
_TRACED: dict[tuple, object] = {}


class InverseDynamics:
    """``tau(q, qd, qdd)`` of a chain with an optional payload welded to its flange.

    Parameters
    ----------
    chain : SerialChain (joint origins and axes, each joint's body)
    payload : Inertial in the flange frame (mass kg, centre of mass m, inertia about it kg m^2),
        or None
    """

    def __init__(self, chain: SerialChain, payload: Inertial | None = None):
        self.dof = chain.dof
        inertials = [joint.inertial for joint in chain.joints]
        if payload is not None:
            inertials[-1] = combine([inertials[-1], payload.transformed(chain.flange)])
        bodies = []
        for joint, inertial in zip(chain.joints, inertials):
            x, y, z = joint.axis
            K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
            R0 = joint.origin[:3, :3]
            com = inertial.com
            about_origin = inertial.inertia + inertial.mass * (com @ com * np.eye(3) - np.outer(com, com))
            # Rodrigues: Rot(axis, q) = I + sin q K + (1 - cos q) K^2
            bodies.append(_Body(_constants(R0 @ (np.eye(3) + K @ K)), _constants(R0 @ K), _constants(-R0 @ K @ K),
                                _constants(joint.origin[:3, 3]), _constants(joint.axis), float(inertial.mass),
                                _constants(inertial.mass * com), _constants(about_origin)))
        self._bodies = tuple(bodies)

    @property
    def key(self) -> tuple:
        """Every constant of the model (hashable): equal keys, equal dynamics (a cache key)."""
        return self._bodies

    def __call__(self, q, qd, qdd, gravity: bool = True) -> np.ndarray:
        """Joint torques, vectorised over samples (NumPy).

        Parameters
        ----------
        q, qd, qdd : (N, dof) rad, rad/s, rad/s^2; ``qd`` or ``qdd`` None means zero (e.g. the
            gravity torque alone is ``tau(q, None, None)``)
        gravity : include gravity; False gives the inertial part ``M qdd + C qd`` alone

        Returns
        -------
        (N, dof) N m
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        # one contiguous row per joint: every operation of the traced code runs on contiguous memory
        given = [np.ascontiguousarray(np.asarray(x, dtype=float).reshape(q.shape).T) for x in (q, qd, qdd)
                 if x is not None]
        traced = self._function(qd is not None, qdd is not None, gravity)
        torques = traced(*(row for x in given for row in x), np.sin, np.cos)
        out = np.empty(q.shape)
        for j, t in enumerate(torques):
            out[:, j] = t
        return out

    def at(self, q, qd, qdd) -> np.ndarray:
        """Joint torques of one state (on Python floats: faster than a batch of one).

        Parameters
        ----------
        q, qd, qdd : (dof,) rad, rad/s, rad/s^2

        Returns
        -------
        (dof,) N m
        """
        state = [float(v) for x in (q, qd, qdd) for v in x]
        return np.array(self._function(True, True, True)(*state, math.sin, math.cos), dtype=float)

    def _function(self, velocity: bool, acceleration: bool, gravity: bool):
        """:meth:`expressions` traced into a function of the joint values (q, then qd and qdd where
        given, then sin and cos), built on first use for every model with these constants; a
        term not given is zero."""
        key = (self.key, velocity, acceleration, gravity)
        if key not in _TRACED:
            code = _Code()
            names = {x: [f"{x}{j}" for j in range(self.dof)] for x in ("q", "qd", "qdd")}
            given = {"q": True, "qd": velocity, "qdd": acceleration}
            state = [[_Symbol(code, name) for name in names[x]] if given[x] else [0.0] * self.dof for x in names]
            torques = self.expressions(*state, lambda x: code.assign(f"sin({x.name})", x),
                                       lambda x: code.assign(f"cos({x.name})", x), gravity)
            inputs = [name for x in names if given[x] for name in names[x]]
            _TRACED[key] = code.function(inputs, torques)
        return _TRACED[key]

    def expressions(self, q, qd, qdd, sin, cos, gravity: bool = True) -> list:
        """The recursion on any backend: one torque per joint.

        Parameters
        ----------
        q, qd, qdd : sequences of dof scalars (NumPy arrays of samples, CasADi expressions, or
            the Python float 0.0 for a term known to vanish)
        sin, cos : the backend's functions (``np.sin``, ``casadi.sin``, ...)
        gravity : include gravity

        Returns
        -------
        list of dof torques, N m, of the backend's type
        """
        w = wd = (0.0, 0.0, 0.0)
        vd = (0.0, 0.0, GRAVITY if gravity else 0.0)  # the base accelerates upwards: gravity
        rotations, forces, moments = [], [], []
        for body, qj, qdj, qddj in zip(self._bodies, q, qd, qdd):
            s, c = sin(qj), cos(qj)
            R = tuple(tuple(_add(a, _mul(s, b_), _mul(c, c_)) for a, b_, c_ in zip(*rows))
                      for rows in zip(body.A, body.B, body.C))
            vd = _matvec_t(R, _vadd(vd, _cross(wd, body.p), _cross(w, _cross(w, body.p))))
            w_parent = _matvec_t(R, w)
            w = _vadd(w_parent, _scale(qdj, body.axis))
            wd = _vadd(_matvec_t(R, wd), _scale(qddj, body.axis), _cross(w_parent, _scale(qdj, body.axis)))
            h, I = body.first_moment, body.inertia
            force = _vadd(_scale(body.mass, vd), _cross(wd, h), _cross(w, _cross(w, h)))
            moment = _vadd(_matvec(I, wd), _cross(w, _matvec(I, w)), _cross(h, vd))
            rotations.append(R)
            forces.append(force)
            moments.append(moment)
        torques = [0.0] * self.dof
        f = n = (0.0, 0.0, 0.0)
        for j in reversed(range(self.dof)):
            body = self._bodies[j]
            f_child = _matvec(rotations[j + 1], f) if j + 1 < self.dof else f
            n_child = _matvec(rotations[j + 1], n) if j + 1 < self.dof else n
            p_child = self._bodies[j + 1].p if j + 1 < self.dof else (0.0, 0.0, 0.0)
            n = _vadd(moments[j], n_child, _cross(p_child, f_child))
            f = _vadd(forces[j], f_child)
            torques[j] = _add(*(_mul(a, x) for a, x in zip(body.axis, n)))
        return torques

    def casadi_function(self, gravity: bool = True):
        """``casadi.Function("tau", [q, qd, qdd], [tau])`` in SX, each (dof, 1)."""
        import casadi

        q, qd, qdd = (casadi.SX.sym(name, self.dof) for name in ("q", "qd", "qdd"))
        split = [[x[j] for j in range(self.dof)] for x in (q, qd, qdd)]
        torques = self.expressions(*split, casadi.sin, casadi.cos, gravity)
        return casadi.Function("tau", [q, qd, qdd], [casadi.vertcat(*(casadi.SX(t) for t in torques))],
                               ["q", "qd", "qdd"], ["tau"])


def payload_inertial(mass, com, inertia) -> Inertial:
    """A payload's :class:`Inertial` in the flange frame, checked.

    Parameters
    ----------
    mass : kg, >= 0
    com : (3,) m, centre of mass in the flange frame
    inertia : (6,) kg m^2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz about the centre of mass, flange axes

    Raises
    ------
    ValueError
        naming the field: a wrong length, a non-finite or negative mass, a non-finite entry, or an
        inertia no rigid body has (not positive semi-definite, or a principal moment larger than
        the sum of the other two).
    """
    try:
        mass = float(mass)
        com = np.asarray(com, dtype=float)
        values = np.asarray(inertia, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"payload: expected mass (kg), com (3 numbers, m) and inertia (6 numbers, kg m^2), "
                         f"got {mass!r}, {com!r}, {inertia!r}") from None
    if not np.isfinite(mass) or mass < 0:
        raise ValueError(f"payload: mass must be a finite number >= 0 kg, got {mass}")
    if com.shape != (3,) or not np.all(np.isfinite(com)):
        raise ValueError(f"payload: com must be 3 finite numbers (m, flange frame), got {com.tolist()}")
    if values.shape != (6,) or not np.all(np.isfinite(values)):
        raise ValueError(f"payload: inertia must be 6 finite numbers (Ixx, Iyy, Izz, Ixy, Ixz, Iyz; kg m^2), "
                         f"got {values.tolist()}")
    payload = Inertial.from_urdf_values(mass, com, *values)
    principal = np.linalg.eigvalsh(payload.inertia)
    scale = max(float(np.max(np.abs(principal))), 1e-12)
    if principal[0] < -1e-9 * scale or principal[2] > principal[0] + principal[1] + 1e-9 * scale:
        raise ValueError(f"payload: inertia {values.tolist()} is not that of a rigid body (principal moments "
                         f"{np.round(principal, 9).tolist()} kg m^2 must be >= 0, each at most the sum of the others)")
    return payload
