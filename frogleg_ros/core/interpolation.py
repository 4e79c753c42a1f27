# Copyright 2026 The frogleg_ros Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Trajectory-point interpolation as joint_trajectory_controller's ``spline`` method does it.

Between two points of a ``JointTrajectory`` the controller uses the polynomial that matches
what the points give (``joint_trajectory_controller/src/trajectory.cpp``,
``interpolate_between_points``):

* positions only: linear (velocity is the slope, acceleration 0);
* positions and velocities: the cubic Hermite polynomial;
* positions, velocities and accelerations: the quintic Hermite polynomial.

Segment ``i`` covers ``[t_knots[i], t_knots[i + 1])``, as in the controller. Outside the
knots the functions here differ from the controller on purpose, to stay a pure function of the
points:

* before the first knot they return the first point's state (the controller instead
  interpolates from the state it had when the trajectory arrived; the two agree when the first
  point is that state, e.g. a move planned from where the robot stands);
* from the last knot on they hold the last position with zero velocity and acceleration (the
  controller forwards the last point as given; the two agree when it is at rest).

Every function takes ``p`` of shape (K,) or (K, J) for J joints and queries of any shape, and
returns arrays of shape ``t_query.shape + p.shape[1:]``. Times are in seconds.
"""

import bisect
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import PPoly

__all__ = ['cubic_hermite', 'interpolate', 'JointSpline', 'linear', 'quintic_hermite']

_State = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def _as_points(t_knots: ArrayLike, p: ArrayLike, *derivatives: tuple[str, ArrayLike],
               t_query: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    """Validate knots, point arrays and queries; return them as float arrays.

    :returns: ``(t_knots, t_query, p, *derivatives)``.
    :raises ValueError: with what is wrong and how to fix it.
    """
    t_knots = np.asarray(t_knots, dtype=np.float64)
    if t_knots.ndim != 1 or t_knots.size == 0:
        raise ValueError(
            f't_knots must be a non-empty 1-D array of times in s, got shape {t_knots.shape}')
    if not np.all(np.isfinite(t_knots)):
        raise ValueError('t_knots contains NaN or inf; pass finite times in s')
    if np.any(np.diff(t_knots) <= 0.0):
        i = int(np.argmax(np.diff(t_knots) <= 0.0))
        raise ValueError(
            f't_knots must increase strictly, but t_knots[{i}]={float(t_knots[i])!r} s and '
            f't_knots[{i + 1}]={float(t_knots[i + 1])!r} s; drop or merge repeated points')
    p = np.asarray(p, dtype=np.float64)
    if p.ndim not in (1, 2) or p.shape[0] != t_knots.size:
        raise ValueError(
            f'p must have shape (K,) or (K, J) with K = len(t_knots) = {t_knots.size}, '
            f'got {p.shape}')
    arrays = []
    for name, values in (('p', p),) + derivatives:
        values = np.asarray(values, dtype=np.float64)
        if values.shape != p.shape:
            raise ValueError(f'{name} has shape {values.shape} but p has {p.shape}; '
                             'give one value per knot and joint')
        if not np.all(np.isfinite(values)):
            raise ValueError(f'{name} contains NaN or inf; pass finite values')
        arrays.append(values)
    t_query = np.asarray(t_query, dtype=np.float64)
    if np.isnan(t_query).any():
        raise ValueError('t_query contains NaN; pass times in s')
    return (t_knots, t_query, *arrays)


def _columns(*arrays: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """View (K,) arrays as (K, 1) so one code path serves one joint and many."""
    return [a.reshape(a.shape[0], -1) for a in arrays]


def _linear_coefficients(h, pk):
    """Per segment, ascending powers of the time into it: (p0, slope)."""
    return [pk[:-1], (pk[1:] - pk[:-1]) / h]


def _cubic_coefficients(h, pk, vk):
    p0, v0, p1, v1 = pk[:-1], vk[:-1], pk[1:], vk[1:]
    # joint_trajectory_controller's coefficients, with p1 - p0 formed first.
    dp = p1 - p0
    c2 = (3.0 * dp - (2.0 * v0 + v1) * h) / h**2
    c3 = (-2.0 * dp + (v0 + v1) * h) / h**3
    return [p0, v0, c2, c3]


def _quintic_coefficients(h, pk, vk, ak):
    p0, v0, a0, p1, v1, a1 = pk[:-1], vk[:-1], ak[:-1], pk[1:], vk[1:], ak[1:]
    # joint_trajectory_controller's coefficients, with p1 - p0 formed first.
    dp = p1 - p0
    c3 = (20.0 * dp - (12.0 * v0 + 8.0 * v1) * h - (3.0 * a0 - a1) * h**2) / (2.0 * h**3)
    c4 = (-30.0 * dp + (16.0 * v0 + 14.0 * v1) * h + (3.0 * a0 - 2.0 * a1) * h**2) / (
        2.0 * h**4)
    c5 = (12.0 * dp - 6.0 * (v0 + v1) * h - (a0 - a1) * h**2) / (2.0 * h**5)
    return [p0, v0, 0.5 * a0, c3, c4, c5]


class JointSpline:
    """The controller's spline through trajectory points, built once, evaluated often.

    The segment polynomials (linear, cubic or quintic by what the points give, with the
    controller's coefficients) are held as a :class:`scipy.interpolate.PPoly` with one more,
    constant piece from the last knot on, so that a query costs a few microseconds whatever
    the number of points, and the last position is held with zero velocity and acceleration.
    Before the first knot the first point's state is returned (module docstring).

    :param t_knots: strictly increasing knot times (s), shape (K,).
    :param p: positions at the knots, shape (K,) or (K, J).
    :param v: velocities at the knots, shape of ``p``, or None (linear).
    :param a: accelerations at the knots, shape of ``p``, or None (needs ``v``).
    :raises ValueError: if ``a`` is given without ``v``, or the inputs are invalid.
    """

    def __init__(self, t_knots: ArrayLike, p: ArrayLike, v: Optional[ArrayLike] = None,
                 a: Optional[ArrayLike] = None) -> None:
        if v is None and a is not None:
            raise ValueError(
                'accelerations were given without velocities; joint_trajectory_controller has '
                'no such spline: give velocities too, or drop the accelerations')
        derivatives = [(n, d) for n, d in (('v', v), ('a', a)) if d is not None]
        t_knots, _, p_arr, *d_arrs = _as_points(t_knots, p, *derivatives, t_query=0.0)
        columns = _columns(p_arr, *d_arrs)
        pk = columns[0]
        h = np.diff(t_knots)[:, None]
        if len(columns) == 1:
            coefficients = _linear_coefficients(h, pk)
        elif len(columns) == 2:
            coefficients = _cubic_coefficients(h, *columns)
        else:
            coefficients = _quintic_coefficients(h, *columns)
        order = len(coefficients)
        # PPoly wants descending powers, shape (order, segments, J); the hold piece is p[-1]
        c = np.zeros((order, t_knots.size, pk.shape[1]))
        c[::-1, :-1] = coefficients
        c[-1, -1] = pk[-1]
        x = np.append(t_knots, t_knots[-1] + 1.0)
        self._poly = PPoly(c, x, extrapolate=True)
        # before the first knot: the first point's p (linear), p, v (cubic) or p, v, a
        self._first = tuple(col[0] for col in columns) + (np.zeros_like(pk[0]),) * (
            3 - len(columns))
        self._t0 = float(t_knots[0])
        self._joint_shape = p_arr.shape[1:]
        # for one query at a time (at): the breakpoints and, per piece and joint, the
        # coefficients in ascending powers, as floats
        self._x = x.tolist()
        self._pieces = np.ascontiguousarray(c[::-1].transpose(1, 2, 0)).tolist()
        self._first_p = columns[0][0].tolist()
        self._first_v = columns[1][0].tolist() if len(columns) > 1 else [0.0] * pk.shape[1]

    @property
    def start(self) -> float:
        """The first knot time (s)."""
        return self._t0

    def combination_extrema(self, weights: ArrayLike) -> NDArray[np.float64]:
        """Times in [first knot, last knot] where ``sum(weights[j] * position_j(t))`` has a
        turning point (its derivative's roots; segments along which it is constant add
        none). With the knots, these are all the places its extrema can be.

        :param weights: one weight per joint (e.g. (0.5, -0.5) for phi = (m1 - m2)/2).
        """
        w = np.asarray(weights, dtype=np.float64)
        poly = self._poly
        if poly.x.size < 3:   # one point: only the hold piece after it, constant
            return np.empty(0)
        combined = PPoly(poly.c[:, :-1] @ w, poly.x[:-1], extrapolate=False)
        roots = combined.derivative().roots(extrapolate=False)
        # scipy lists a segment where the derivative is identically zero as its start
        # followed by nan: neither is a turning point
        gap = np.isnan(roots)
        return roots[~(gap | np.append(gap[1:], False))]

    def __call__(self, t_query: ArrayLike) -> _State:
        """``(p, v, a)`` at the queries, each of shape ``t_query.shape + p.shape[1:]``."""
        return self._evaluate(t_query, (0, 1, 2))

    def position(self, t_query: ArrayLike) -> NDArray[np.float64]:
        """``p`` at the queries (the first of :meth:`__call__`'s three, a third of the work)."""
        return self._evaluate(t_query, (0,))[0]

    def _evaluate(self, t_query: ArrayLike, orders: tuple[int, ...]) -> tuple:
        t_query = np.asarray(t_query, dtype=np.float64)
        if np.isnan(t_query).any():
            raise ValueError('t_query contains NaN; pass times in s')
        flat = t_query.reshape(-1)
        poly = self._poly
        state = [poly(flat, nu) for nu in orders]
        before = flat < self._t0
        if before.any():
            for values, first in zip(state, self._first):
                values[before] = first
        shape = t_query.shape + self._joint_shape
        return tuple(values.reshape(shape) for values in state)

    def at(self, s: float) -> tuple[list[float], list[float]]:
        """``(p, v)`` at one query time ``s`` (s), one float per joint: the realtime plant's
        every sample. Floats in Python, where a numpy call on one element costs more than the
        arithmetic; the same operations in the same order as :class:`scipy.interpolate.PPoly`
        (powers of ``s - x_i`` summed from the lowest), so the values equal ``self(s)``'s.
        """
        if s < self._t0:
            return list(self._first_p), list(self._first_v)
        x = self._x
        i = min(max(bisect.bisect_right(x, s) - 1, 0), len(x) - 2)
        ds = s - x[i]
        p, v = [], []
        for coefficients in self._pieces[i]:
            z, value = 1.0, 0.0
            for c in coefficients:
                value = value + c * z
                z *= ds
            z, rate, order = 1.0, 0.0, len(coefficients)
            for k in range(1, order):
                rate = rate + coefficients[k] * z * float(k)
                if k < order - 1:
                    z *= ds
            p.append(value)
            v.append(rate)
        return p, v


def linear(t_knots: ArrayLike, p: ArrayLike, t_query: ArrayLike) -> _State:
    """Piecewise-linear interpolation of positions.

    :param t_knots: strictly increasing knot times (s), shape (K,).
    :param p: positions at the knots, shape (K,) or (K, J).
    :param t_query: query times (s), any shape.
    :returns: ``(p, v, a)`` at the queries: v is the segment's slope, a is zero.
    :raises ValueError: if the knots are not finite and strictly increasing or shapes differ.
    """
    return JointSpline(t_knots, p)(t_query)


def cubic_hermite(t_knots: ArrayLike, p: ArrayLike, v: ArrayLike, t_query: ArrayLike) -> _State:
    """Piecewise cubic matching position and velocity at both ends of every segment.

    :param t_knots: strictly increasing knot times (s), shape (K,).
    :param p: positions at the knots, shape (K,) or (K, J).
    :param v: velocities at the knots, shape of ``p``.
    :param t_query: query times (s), any shape.
    :returns: ``(p, v, a)`` at the queries.
    :raises ValueError: if the knots are not finite and strictly increasing or shapes differ.
    """
    return JointSpline(t_knots, p, v)(t_query)


def quintic_hermite(t_knots: ArrayLike, p: ArrayLike, v: ArrayLike, a: ArrayLike,
                    t_query: ArrayLike) -> _State:
    """Piecewise quintic matching position, velocity and acceleration at every knot.

    A polynomial of degree at most five is reproduced exactly, so is any piecewise cubic with
    knots at its breaks (e.g. a ruckig profile through
    :func:`frogleg_ros.planning.trajectory.breakpoint_states`).

    :param t_knots: strictly increasing knot times (s), shape (K,).
    :param p: positions at the knots, shape (K,) or (K, J).
    :param v: velocities at the knots, shape of ``p``.
    :param a: accelerations at the knots, shape of ``p``.
    :param t_query: query times (s), any shape.
    :returns: ``(p, v, a)`` at the queries.
    :raises ValueError: if the knots are not finite and strictly increasing or shapes differ.
    """
    return JointSpline(t_knots, p, v, a)(t_query)


def interpolate(t_knots: ArrayLike, p: ArrayLike, v: Optional[ArrayLike] = None,
                a: Optional[ArrayLike] = None, *, t_query: ArrayLike) -> _State:
    """Interpolate by what the points give, like joint_trajectory_controller.

    Positions only: :func:`linear`; with velocities: :func:`cubic_hermite`; with velocities
    and accelerations: :func:`quintic_hermite`. To query the same points many times, build a
    :class:`JointSpline` once.

    :param t_knots: strictly increasing knot times (s), shape (K,).
    :param p: positions at the knots, shape (K,) or (K, J).
    :param v: velocities at the knots, shape of ``p``, or None.
    :param a: accelerations at the knots, shape of ``p``, or None (needs ``v``).
    :param t_query: query times (s), any shape (keyword only).
    :returns: ``(p, v, a)`` at the queries.
    :raises ValueError: if ``a`` is given without ``v``, or the inputs are invalid.
    """
    return JointSpline(t_knots, p, v, a)(t_query)
