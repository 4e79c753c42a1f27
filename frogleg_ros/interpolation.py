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

from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ['cubic_hermite', 'interpolate', 'linear', 'quintic_hermite']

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
            f't_knots must increase strictly, but t_knots[{i}]={t_knots[i]!r} s and '
            f't_knots[{i + 1}]={t_knots[i + 1]!r} s; drop or merge repeated points')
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


def _locate(t_knots: NDArray[np.float64], t_query: NDArray[np.float64],
            ) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64],
                       NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
    """Find the segment of each query.

    :returns: flat ``(start knot, end knot, time into the segment (s), its length (s), before
        the first knot, at or after the last knot)``. Where a mask is set the segment is only a
        valid placeholder whose result is overwritten; with a single knot it is that knot
        twice, with length 1 s to keep the arithmetic finite.
    """
    tq = t_query.reshape(-1)
    last = t_knots.size - 1
    i = np.clip(np.searchsorted(t_knots, tq, side='right') - 1, 0, max(last - 1, 0))
    j = np.minimum(i + 1, last)
    h = np.where(j > i, t_knots[j] - t_knots[i], 1.0)
    return i, j, tq - t_knots[i], h, tq < t_knots[0], tq >= t_knots[-1]


def _finish(shape: tuple[int, ...], state: _State, first: _State,
            last_position: NDArray[np.float64], before: NDArray[np.bool_],
            after: NDArray[np.bool_]) -> _State:
    """Apply the hold rules outside the knots and reshape the flat results to ``shape``."""
    held_after = (last_position, np.zeros_like(last_position), np.zeros_like(last_position))
    return tuple(
        np.where(after[:, None], end, np.where(before[:, None], begin, values)).reshape(shape)
        for values, begin, end in zip(state, first, held_after))


def _columns(*arrays: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """View (K,) arrays as (K, 1) so one code path serves one joint and many."""
    return [a.reshape(a.shape[0], -1) for a in arrays]


def linear(t_knots: ArrayLike, p: ArrayLike, t_query: ArrayLike) -> _State:
    """Piecewise-linear interpolation of positions.

    :param t_knots: strictly increasing knot times (s), shape (K,).
    :param p: positions at the knots, shape (K,) or (K, J).
    :param t_query: query times (s), any shape.
    :returns: ``(p, v, a)`` at the queries: v is the segment's slope, a is zero.
    :raises ValueError: if the knots are not finite and strictly increasing or shapes differ.
    """
    t_knots, t_query, p_arr = _as_points(t_knots, p, t_query=t_query)
    (pk,) = _columns(p_arr)
    i, j, s, h, before, after = _locate(t_knots, t_query)
    slope = (pk[j] - pk[i]) / h[:, None]
    state = (pk[i] + s[:, None] * slope, slope, np.zeros_like(slope))
    zeros = np.zeros_like(pk[0])
    return _finish(t_query.shape + p_arr.shape[1:], state, (pk[0], zeros, zeros), pk[-1],
                   before, after)


def cubic_hermite(t_knots: ArrayLike, p: ArrayLike, v: ArrayLike, t_query: ArrayLike) -> _State:
    """Piecewise cubic matching position and velocity at both ends of every segment.

    :param t_knots: strictly increasing knot times (s), shape (K,).
    :param p: positions at the knots, shape (K,) or (K, J).
    :param v: velocities at the knots, shape of ``p``.
    :param t_query: query times (s), any shape.
    :returns: ``(p, v, a)`` at the queries.
    :raises ValueError: if the knots are not finite and strictly increasing or shapes differ.
    """
    t_knots, t_query, p_arr, v_arr = _as_points(t_knots, p, ('v', v), t_query=t_query)
    pk, vk = _columns(p_arr, v_arr)
    i, j, s, h, before, after = _locate(t_knots, t_query)
    s, h = s[:, None], h[:, None]
    p0, v0, p1, v1 = pk[i], vk[i], pk[j], vk[j]
    # joint_trajectory_controller's coefficients, with p1 - p0 formed first.
    dp = p1 - p0
    c2 = (3.0 * dp - (2.0 * v0 + v1) * h) / h**2
    c3 = (-2.0 * dp + (v0 + v1) * h) / h**3
    state = (p0 + s * (v0 + s * (c2 + s * c3)),
             v0 + s * (2.0 * c2 + s * 3.0 * c3),
             2.0 * c2 + s * 6.0 * c3)
    return _finish(t_query.shape + p_arr.shape[1:], state, (pk[0], vk[0], np.zeros_like(pk[0])),
                   pk[-1], before, after)


def quintic_hermite(t_knots: ArrayLike, p: ArrayLike, v: ArrayLike, a: ArrayLike,
                    t_query: ArrayLike) -> _State:
    """Piecewise quintic matching position, velocity and acceleration at every knot.

    A polynomial of degree at most five is reproduced exactly, so is any piecewise cubic with
    knots at its breaks (e.g. a ruckig profile through
    :func:`frogleg_ros.trajectory.breakpoint_states`).

    :param t_knots: strictly increasing knot times (s), shape (K,).
    :param p: positions at the knots, shape (K,) or (K, J).
    :param v: velocities at the knots, shape of ``p``.
    :param a: accelerations at the knots, shape of ``p``.
    :param t_query: query times (s), any shape.
    :returns: ``(p, v, a)`` at the queries.
    :raises ValueError: if the knots are not finite and strictly increasing or shapes differ.
    """
    t_knots, t_query, p_arr, v_arr, a_arr = _as_points(
        t_knots, p, ('v', v), ('a', a), t_query=t_query)
    pk, vk, ak = _columns(p_arr, v_arr, a_arr)
    i, j, s, h, before, after = _locate(t_knots, t_query)
    s, h = s[:, None], h[:, None]
    p0, v0, a0, p1, v1, a1 = pk[i], vk[i], ak[i], pk[j], vk[j], ak[j]
    # joint_trajectory_controller's coefficients, with p1 - p0 formed first.
    dp = p1 - p0
    c3 = (20.0 * dp - (12.0 * v0 + 8.0 * v1) * h - (3.0 * a0 - a1) * h**2) / (2.0 * h**3)
    c4 = (-30.0 * dp + (16.0 * v0 + 14.0 * v1) * h + (3.0 * a0 - 2.0 * a1) * h**2) / (
        2.0 * h**4)
    c5 = (12.0 * dp - 6.0 * (v0 + v1) * h - (a0 - a1) * h**2) / (2.0 * h**5)
    c2 = 0.5 * a0
    state = (p0 + s * (v0 + s * (c2 + s * (c3 + s * (c4 + s * c5)))),
             v0 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5))),
             2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5)))
    return _finish(t_query.shape + p_arr.shape[1:], state, (pk[0], vk[0], ak[0]), pk[-1],
                   before, after)


def interpolate(t_knots: ArrayLike, p: ArrayLike, v: Optional[ArrayLike] = None,
                a: Optional[ArrayLike] = None, *, t_query: ArrayLike) -> _State:
    """Interpolate by what the points give, like joint_trajectory_controller.

    Positions only: :func:`linear`; with velocities: :func:`cubic_hermite`; with velocities
    and accelerations: :func:`quintic_hermite`.

    :param t_knots: strictly increasing knot times (s), shape (K,).
    :param p: positions at the knots, shape (K,) or (K, J).
    :param v: velocities at the knots, shape of ``p``, or None.
    :param a: accelerations at the knots, shape of ``p``, or None (needs ``v``).
    :param t_query: query times (s), any shape (keyword only).
    :returns: ``(p, v, a)`` at the queries.
    :raises ValueError: if ``a`` is given without ``v``, or the inputs are invalid.
    """
    if v is None and a is not None:
        raise ValueError(
            'accelerations were given without velocities; joint_trajectory_controller has no '
            'such spline: give velocities too, or drop the accelerations')
    if v is None:
        return linear(t_knots, p, t_query)
    if a is None:
        return cubic_hermite(t_knots, p, v, t_query)
    return quintic_hermite(t_knots, p, v, a, t_query)
