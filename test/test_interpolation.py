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

"""Tests for frogleg_ros.core.interpolation: joint_trajectory_controller's spline interpolation."""

import math

import numpy as np
from numpy.polynomial import Polynomial
import pytest

from frogleg_ros.core.interpolation import (cubic_hermite, interpolate, JointSpline, linear,
                                            quintic_hermite)
from frogleg_ros.planning.trajectory import (ANGULAR_LIMITS, breakpoint_states, plan_move,
                                             RADIAL_LIMITS)

KNOTS = np.array([0.0, 0.1, 0.35, 0.5, 0.9, 1.2])


def polynomial_points(degree: int, seed: int) -> tuple[Polynomial, np.ndarray, np.ndarray,
                                                       np.ndarray]:
    """A random polynomial of the given degree and its p, v, a at KNOTS."""
    poly = Polynomial(np.random.default_rng(seed).uniform(-1.0, 1.0, degree + 1))
    return poly, poly(KNOTS), poly.deriv(1)(KNOTS), poly.deriv(2)(KNOTS)


def inside_times(n: int = 4001) -> np.ndarray:
    """Query times spanning the knots, ending just before the last one (s)."""
    return np.linspace(KNOTS[0], np.nextafter(KNOTS[-1], -np.inf), n)


def jtc_sample(t_knots, p, v, a, t):
    """Transcription of joint_trajectory_controller's interpolate_between_points, one point.

    Scalar and loop-based on purpose, as the controller's C++ is, to check the vectorised
    code against it.
    """
    i = max(k for k in range(len(t_knots) - 1) if t_knots[k] <= t)
    s, big_t = t - t_knots[i], t_knots[i + 1] - t_knots[i]
    p0, p1 = p[i], p[i + 1]
    if v is None:
        c = [p0, (p1 - p0) / big_t]
    elif a is None:
        v0, v1 = v[i], v[i + 1]
        c = [p0, v0,
             (-3.0 * p0 + 3.0 * p1 - 2.0 * v0 * big_t - v1 * big_t) / big_t**2,
             (2.0 * p0 - 2.0 * p1 + v0 * big_t + v1 * big_t) / big_t**3]
    else:
        v0, v1, a0, a1 = v[i], v[i + 1], a[i], a[i + 1]
        c = [p0, v0, 0.5 * a0,
             (-20.0 * p0 + 20.0 * p1 - 3.0 * a0 * big_t**2 + a1 * big_t**2
              - 12.0 * v0 * big_t - 8.0 * v1 * big_t) / (2.0 * big_t**3),
             (30.0 * p0 - 30.0 * p1 + 3.0 * a0 * big_t**2 - 2.0 * a1 * big_t**2
              + 16.0 * v0 * big_t + 14.0 * v1 * big_t) / (2.0 * big_t**4),
             (-12.0 * p0 + 12.0 * p1 - a0 * big_t**2 + a1 * big_t**2
              - 6.0 * v0 * big_t - 6.0 * v1 * big_t) / (2.0 * big_t**5)]
    poly = Polynomial(c)
    return poly(s), poly.deriv(1)(s), poly.deriv(2)(s)


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_quintic_hermite_reproduces_a_quintic_polynomial(seed):
    poly, p, v, a = polynomial_points(5, seed)
    t = inside_times()
    got = quintic_hermite(KNOTS, p, v, a, t)
    for derivative, values in enumerate(got):
        np.testing.assert_allclose(values, poly.deriv(derivative)(t), rtol=0, atol=1e-12)


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_cubic_hermite_reproduces_a_cubic_polynomial(seed):
    poly, p, v, _ = polynomial_points(3, seed)
    t = inside_times()
    got = cubic_hermite(KNOTS, p, v, t)
    for derivative, values in enumerate(got):
        np.testing.assert_allclose(values, poly.deriv(derivative)(t), rtol=0, atol=1e-12)


def test_linear_reproduces_a_straight_line():
    t = inside_times()
    p, v, a = linear(KNOTS, 0.3 - 2.0 * KNOTS, t)
    np.testing.assert_allclose(p, 0.3 - 2.0 * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, -2.0, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a, 0.0)


@pytest.mark.parametrize('method', ['linear', 'cubic', 'quintic'])
def test_vectorised_interpolation_matches_joint_trajectory_controller_arithmetic(method):
    rng = np.random.default_rng(7)
    p, v, a = rng.uniform(-1.0, 1.0, (3, KNOTS.size))
    v = None if method == 'linear' else v
    a = a if method == 'quintic' else None
    t = rng.uniform(KNOTS[0], KNOTS[-1], 200)
    got = interpolate(KNOTS, p, v, a, t_query=t)
    expected = np.array([jtc_sample(KNOTS, p, v, a, ti) for ti in t]).T
    # Same polynomials, coefficients rounded differently: up to 4e-12 apart (acceleration).
    for values, reference in zip(got, expected):
        np.testing.assert_allclose(values, reference, rtol=0, atol=1e-10)


@pytest.mark.parametrize('start, goal, limits', [
    (0.22, 0.58, RADIAL_LIMITS), (0.58, 0.22, RADIAL_LIMITS), (0.30, 0.31, RADIAL_LIMITS),
    (0.30, 0.3001, RADIAL_LIMITS), (0.0, math.pi / 2, ANGULAR_LIMITS)])
def test_quintic_through_breakpoint_states_reproduces_a_ruckig_profile(start, goal, limits):
    profile = plan_move(start, goal, limits)
    states = breakpoint_states(profile, t0=5.0)
    t = np.linspace(-0.1, profile.duration + 0.1, 20001)
    p, v, a = quintic_hermite(states.t, states.position, states.velocity, states.acceleration,
                              5.0 + t)
    p_ref, v_ref, a_ref = profile.evaluate(t)
    np.testing.assert_allclose(p, p_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, v_ref, rtol=0, atol=1e-12)
    # The quintic's coefficients divide rounding in p by h**3 .. h**5 (h = 8 to 50 ms here):
    # the acceleration is off by up to 7e-13 (m/s^2 or rad/s^2) for these moves.
    np.testing.assert_allclose(a, a_ref, rtol=0, atol=2e-12)


@pytest.mark.parametrize('method, continuous', [
    ('linear', 1), ('cubic', 2), ('quintic', 3)])
def test_interpolant_is_continuous_across_knots(method, continuous):
    # linear: position; cubic: position and velocity; quintic: p, v and a.
    rng = np.random.default_rng(3)
    p, v, a = rng.uniform(-1.0, 1.0, (3, KNOTS.size))
    v = None if method == 'linear' else v
    a = a if method == 'quintic' else None
    inner = KNOTS[1:-1]
    left = interpolate(KNOTS, p, v, a, t_query=np.nextafter(inner, -np.inf))
    right = interpolate(KNOTS, p, v, a, t_query=inner)
    given = (p, v, a)
    for k in range(continuous):
        np.testing.assert_allclose(left[k], right[k], rtol=0, atol=1e-11)
        np.testing.assert_allclose(right[k], given[k][1:-1], rtol=0, atol=1e-12)


def test_before_first_knot_holds_first_state_and_after_last_holds_position_at_rest():
    p, v, a = np.array([1.0, 2.0, 4.0]), np.array([0.5, 1.0, 3.0]), np.array([0.1, 0.2, 0.3])
    knots = np.array([1.0, 2.0, 3.0])
    t = np.array([-5.0, 0.999, 3.0, 10.0])
    got = quintic_hermite(knots, p, v, a, t)
    np.testing.assert_array_equal(got[0], [1.0, 1.0, 4.0, 4.0])
    np.testing.assert_array_equal(got[1], [0.5, 0.5, 0.0, 0.0])
    np.testing.assert_array_equal(got[2], [0.1, 0.1, 0.0, 0.0])
    got = cubic_hermite(knots, p, v, t)
    np.testing.assert_array_equal(got[1], [0.5, 0.5, 0.0, 0.0])
    np.testing.assert_array_equal(got[2], 0.0)
    got = linear(knots, p, t)
    np.testing.assert_array_equal(got[0], [1.0, 1.0, 4.0, 4.0])
    np.testing.assert_array_equal(got[1], 0.0)


def test_single_point_trajectory_is_held():
    got = interpolate([2.0], [0.3], [0.0], [0.0], t_query=[0.0, 2.0, 9.0])
    np.testing.assert_array_equal(got[0], 0.3)
    np.testing.assert_array_equal(got[1], 0.0)
    np.testing.assert_array_equal(got[2], 0.0)


@pytest.mark.parametrize('method', ['linear', 'cubic', 'quintic'])
def test_joints_in_columns_interpolate_independently(method):
    rng = np.random.default_rng(11)
    p, v, a = rng.uniform(-1.0, 1.0, (3, KNOTS.size, 2))
    v = None if method == 'linear' else v
    a = a if method == 'quintic' else None
    t = rng.uniform(-0.2, 1.4, (5, 7))
    got = interpolate(KNOTS, p, v, a, t_query=t)
    for values in got:
        assert values.shape == (5, 7, 2)
    for joint in range(2):
        column = interpolate(KNOTS, p[:, joint], None if v is None else v[:, joint],
                             None if a is None else a[:, joint], t_query=t)
        for values, reference in zip(got, column):
            np.testing.assert_array_equal(values[..., joint], reference)


def test_scalar_query_gives_zero_dimensional_arrays():
    p, v, a = quintic_hermite(KNOTS, KNOTS, np.ones(KNOTS.size), np.zeros(KNOTS.size), 0.2)
    assert p.shape == v.shape == a.shape == ()
    np.testing.assert_allclose([p, v, a], [0.2, 1.0, 0.0], rtol=0, atol=1e-12)


@pytest.mark.parametrize('t_knots, p, match', [
    ([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], 'increase strictly'),
    ([0.0, 2.0, 1.0], [0.0, 1.0, 2.0], 'increase strictly'),
    ([0.0, math.nan], [0.0, 1.0], 'NaN or inf'),
    ([], [], 'non-empty 1-D'),
    ([[0.0, 1.0]], [0.0, 1.0], 'non-empty 1-D'),
    ([0.0, 1.0], [0.0, 1.0, 2.0], r'K = len\(t_knots\) = 2'),
    ([0.0, 1.0], np.zeros((2, 2, 2)), r'\(K,\) or \(K, J\)'),
    ([0.0, 1.0], [0.0, math.inf], 'p contains NaN or inf'),
])
def test_invalid_knots_or_positions_are_rejected(t_knots, p, match):
    with pytest.raises(ValueError, match=match):
        interpolate(t_knots, p, t_query=[0.5])


def test_mismatched_derivative_shapes_are_rejected():
    with pytest.raises(ValueError, match='v has shape'):
        cubic_hermite([0.0, 1.0], [0.0, 1.0], [0.0], [0.5])
    with pytest.raises(ValueError, match='a has shape'):
        quintic_hermite([0.0, 1.0], [0.0, 1.0], [0.0, 0.0], [[0.0, 0.0]], [0.5])


def test_accelerations_without_velocities_are_rejected():
    with pytest.raises(ValueError, match='give velocities too'):
        interpolate([0.0, 1.0], [0.0, 1.0], a=[0.0, 0.0], t_query=[0.5])


def test_nan_query_is_rejected():
    with pytest.raises(ValueError, match='t_query contains NaN'):
        linear([0.0, 1.0], [0.0, 1.0], [0.5, math.nan])


@pytest.mark.parametrize('kind', ['linear', 'cubic', 'quintic'])
def test_a_spline_built_once_answers_single_queries_as_interpolate_does(kind):
    rng = np.random.default_rng(11)
    p, v, a = (rng.normal(size=(KNOTS.size, 2)) for _ in range(3))
    v, a = {'linear': (None, None), 'cubic': (v, None), 'quintic': (v, a)}[kind]
    spline = JointSpline(KNOTS, p, v, a)
    queries = np.concatenate(([-0.5, KNOTS[0]], KNOTS, rng.uniform(-0.2, 1.5, 40), [7.0]))
    want = interpolate(KNOTS, p, v, a, t_query=queries)
    for i, tq in enumerate(queries):
        got = spline(np.array([tq]))
        for g, w in zip(got, want):
            np.testing.assert_allclose(g[0], w[i], rtol=0, atol=1e-12)
    assert spline.start == KNOTS[0]
    # before the first knot: the first point's state; from the last on: its position, at rest
    before, after = spline(np.array([-1.0])), spline(np.array([99.0]))
    zero = np.zeros(2)
    for got, first in zip(before, (p[0], zero if v is None else v[0],
                                   zero if a is None else a[0])):
        np.testing.assert_array_equal(got[0], first)
    np.testing.assert_array_equal(after[0][0], p[-1])
    np.testing.assert_array_equal(after[1][0], zero)
    np.testing.assert_array_equal(after[2][0], zero)


def test_a_single_point_spline_holds_it():
    spline = JointSpline([0.5], [[1.0, -2.0]], [[0.3, 0.1]], [[0.0, 0.2]])
    p, v, a = spline(np.array([0.0, 0.5, 3.0]))
    np.testing.assert_array_equal(p, [[1.0, -2.0]] * 3)
    np.testing.assert_array_equal(v, [[0.3, 0.1], [0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(a, [[0.0, 0.2], [0.0, 0.0], [0.0, 0.0]])


@pytest.mark.parametrize('kind', ['linear', 'cubic', 'quintic'])
def test_one_query_in_floats_equals_the_array_query_bit_for_bit(kind):
    rng = np.random.default_rng(2)
    t = 0.1 + np.concatenate(([0.0], np.cumsum(rng.uniform(0.005, 0.02, 40))))
    p = rng.standard_normal((t.size, 2))
    v = None if kind == 'linear' else rng.standard_normal((t.size, 2))
    a = rng.standard_normal((t.size, 2)) if kind == 'quintic' else None
    spline = JointSpline(t, p, v, a)
    # before the first knot, inside, on every knot, past the hold piece's end
    for s in np.concatenate((rng.uniform(-0.1, t[-1] + 2.0, 500), t, [t[-1] + 1.0, 9.0])):
        pa, va, _ = spline(np.array([s]))
        assert spline.at(float(s)) == (pa[0].tolist(), va[0].tolist()), s


def test_combination_extrema_are_the_turning_points_of_a_weighted_sum_of_joints():
    # cubic Hermite from p = 0, v = 1 to p = 0, v = 1 over 1 s: p = 2 t^3 - 3 t^2 + t, turning
    # where 6 t^2 - 6 t + 1 = 0, at 1/2 -+ sqrt(3)/6 s; the second joint is constant
    spline = JointSpline([0.0, 1.0], [[0.0, 2.0], [0.0, 2.0]], [[1.0, 0.0], [1.0, 0.0]])
    turning = np.sort(spline.combination_extrema((0.5, -0.5)))
    np.testing.assert_allclose(turning, [0.5 - 3**0.5 / 6, 0.5 + 3**0.5 / 6], atol=1e-12)
    assert spline.combination_extrema((0.0, 1.0)).size == 0        # constant: no turning point


def test_combination_extrema_cover_every_segment_and_nothing_beyond_the_knots():
    # two cubic Hermite segments: on [0, 1] from p = 0, v = 0 to p = 0, v = -3, p = 3t^2 - 3t^3,
    # p' = 6t - 9t^2 = 0 at 0 and 2/3; on [1, 2] (s = t - 1) to p = 1, v = 9, p = 4s^3 - 3s,
    # p' = 12 s^2 - 3 = 0 at s = 1/2 (t = 1.5; s = -1/2 is outside the segment)
    spline = JointSpline([0.0, 1.0, 2.0], [[0.0, 5.0], [0.0, 5.0], [1.0, 5.0]],
                         [[0.0, 0.0], [-3.0, 0.0], [9.0, 0.0]])
    np.testing.assert_allclose(np.sort(spline.combination_extrema((1.0, 0.0))),
                               [0.0, 2.0 / 3.0, 1.5], atol=1e-12)
    # one segment whose derivative vanishes at t = +-1/2: p = 4t^3 - 3t on [0, 1] (p(0) = 0,
    # v(0) = -3, p(1) = 1, v(1) = 9); the root at -1/2 lies before the first knot: not listed
    one = JointSpline([0.0, 1.0], [[0.0, 0.0], [1.0, 0.0]], [[-3.0, 0.0], [9.0, 0.0]])
    np.testing.assert_allclose(one.combination_extrema((1.0, 0.0)), [0.5], atol=1e-12)
    # a linear spline turns only at its points; one whose combination is constant not at all
    line = JointSpline([0.0, 1.0, 2.0], [[1.0, 2.0], [2.0, 1.0], [2.0, 1.0]])
    assert line.combination_extrema((0.5, -0.5)).size == 0
    assert line.combination_extrema((1.0, 1.0)).size == 0
    # a single point is held: no turning point (and no error)
    assert JointSpline([0.3], [[1.0, 2.0]]).combination_extrema((0.5, -0.5)).size == 0
    # weights scale and combine the joints: phi = (m1 - m2) / 2 of opposite motions is m1
    both = JointSpline([0.0, 1.0], [[0.0, 0.0], [1.0, -1.0]], [[-3.0, 3.0], [9.0, -9.0]])
    np.testing.assert_allclose(both.combination_extrema((0.5, -0.5)), [0.5], atol=1e-12)


@pytest.mark.parametrize('kind', ['linear', 'cubic', 'quintic'])
def test_position_is_the_first_of_the_three_states(kind):
    rng = np.random.default_rng(11)
    t = np.cumsum(rng.uniform(0.1, 0.5, 6))
    p = rng.standard_normal((t.size, 2))
    v = None if kind == 'linear' else rng.standard_normal((t.size, 2))
    a = rng.standard_normal((t.size, 2)) if kind == 'quintic' else None
    spline = JointSpline(t, p, v, a)
    queries = np.concatenate((rng.uniform(t[0] - 0.2, t[-1] + 0.5, 200), t))
    np.testing.assert_array_equal(spline.position(queries), spline(queries)[0])
    grid = queries[:200].reshape(20, -1)    # any shape, as the three states
    assert spline.position(grid).shape == grid.shape + (2,)
    with pytest.raises(ValueError, match='NaN'):
        spline.position(np.array([0.1, np.nan]))
