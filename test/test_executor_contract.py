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

"""The command executor's refusals, each clause on its own, and the lead-in cases the
joint_trajectory_controller semantics imply (doc/interfaces.md: before the first point's
time the executor holds the current state and interpolates from it to the first point)."""

import math

import numpy as np
import pytest

from frogleg_ros.core.interpolation import interpolate, JointSpline
from frogleg_ros.core.points import Points, StampedPoints
from frogleg_ros.execution.command_executor import CommandExecutor

INITIAL = np.array([1.5, -1.5])


def traj(t, p, v=None, a=None, start=0.0) -> StampedPoints:
    return StampedPoints(start, Points(np.asarray(t, dtype=float), np.asarray(p, dtype=float),
                                       None if v is None else np.asarray(v, dtype=float),
                                       None if a is None else np.asarray(a, dtype=float)))


# ---------------------------------------------------------------------- refusals
@pytest.mark.parametrize('initial', [[], [1.5, math.nan], [math.inf]])
def test_initial_angles_that_are_missing_or_not_finite_are_refused(initial):
    with pytest.raises(ValueError, match='^initial motor angles .* must be finite, one per '
                       'joint$'):
        CommandExecutor(initial)


def test_one_joint_is_a_valid_executor_and_its_angles_are_kept_as_floats():
    ex = CommandExecutor([2])
    assert ex.held_position.dtype == np.float64 and ex.held_position.tolist() == [2.0]
    np.testing.assert_array_equal(CommandExecutor([[1.5], [-1.5]]).held_position, INITIAL)


@pytest.mark.parametrize('t, p', [
    ([], np.zeros((0, 2))),                        # no point
    ([0.0, 1.0], np.zeros(2)),                     # positions not (K, J)
    ([0.0, 1.0], np.zeros((2, 3))),                # three joints for two
    ([0.0], np.zeros((2, 2))),                     # one time for two points
], ids=['empty', '1-D', 'joints', 'lengths'])
def test_arrays_of_the_wrong_shape_are_refused_saying_what_is_expected(t, p):
    with pytest.raises(ValueError, match=r'^trajectory has t .* and p .*; expected \(K,\) and '
                       r'\(K, 2\) with K >= 1$'):
        CommandExecutor(INITIAL).add(traj(t, p), now=0.0)


@pytest.mark.parametrize('t', [[-0.1, 1.0], [0.0, 0.0], [0.0, math.nan]],
                         ids=['negative', 'repeated', 'NaN'])
def test_times_that_are_negative_repeated_or_not_finite_are_refused(t):
    with pytest.raises(ValueError, match='^time_from_start must be finite, >= 0 and strictly '
                       'increasing$'):
        CommandExecutor(INITIAL).add(traj(t, np.zeros((2, 2))), now=0.0)


@pytest.mark.parametrize('start, now', [(math.nan, 0.0), (0.0, math.inf)])
def test_a_start_or_arrival_time_that_is_not_finite_is_refused(start, now):
    with pytest.raises(ValueError, match=r'^start .* s and now .* s must be finite$'):
        CommandExecutor(INITIAL).add(traj([0.0, 1.0], [INITIAL, INITIAL], start=start),
                                     now=now)


# ---------------------------------------------------------------------- lead-ins
def test_a_lead_in_is_not_a_jump_and_ends_at_the_first_point():
    ex = CommandExecutor(INITIAL)
    goal = INITIAL + [0.05, -0.05]
    scheduled = ex.add(traj([0.5, 1.0], [goal, goal], np.zeros((2, 2)), np.zeros((2, 2)),
                            start=1.0), now=0.0)
    assert scheduled.jump == 0.0
    np.testing.assert_allclose(ex.motor_at([1.0, 1.5, 2.0]), [INITIAL, goal, goal], rtol=0,
                               atol=1e-15)


def test_a_positions_only_command_gets_a_linear_lead_in():
    ex = CommandExecutor(INITIAL)
    goal = INITIAL + [0.1, -0.1]
    ex.add(traj([0.5, 1.0], [goal, goal]), now=0.0)
    # linear from the held angles at 0 to the first point at 0.5 s
    np.testing.assert_allclose(ex.motor_at([0.25]), [INITIAL + [0.05, -0.05]], rtol=0,
                               atol=1e-15)


def test_a_lead_in_starts_from_the_state_of_the_trajectory_it_interrupts():
    ex = CommandExecutor(INITIAL)
    goal = INITIAL + [0.2, -0.2]
    t = np.linspace(0.0, 2.0, 5)
    first = traj(t, INITIAL + np.outer(t / 2.0, goal - INITIAL), start=3.0)   # linear
    ex.add(first, now=0.0)
    later = INITIAL + [0.3, -0.3]
    ex.add(traj([0.5, 1.0], [later, later], start=4.0), now=0.0)
    # at 4.0 s the first trajectory is half way: the lead-in starts there
    half = INITIAL + 0.5 * (goal - INITIAL)
    np.testing.assert_allclose(ex.motor_at([4.0, 4.25, 4.5]),
                               [half, 0.5 * (half + later), later], rtol=0, atol=1e-12)


def test_a_spline_the_caller_built_is_used_as_it_is():
    p = np.array([INITIAL, INITIAL + [0.1, -0.1]])
    arrays = traj([0.0, 1.0], p)
    spline = JointSpline(arrays.points.t, arrays.points.p, None, None)
    scheduled = CommandExecutor(INITIAL).add(arrays, now=0.0, spline=spline)
    assert scheduled.spline is spline
    fresh = CommandExecutor(INITIAL).add(arrays, now=0.0)
    assert fresh.spline is not spline
    np.testing.assert_allclose(fresh.state(np.array([0.5]))[0],
                               interpolate(arrays.points.t, arrays.points.p, t_query=[0.5])[0],
                               atol=1e-15)


# ---------------------------------------------------------------------- clear, prune, busy
@pytest.mark.parametrize('hold', [[1.0], [1.0, math.nan], [1.0, 2.0, 3.0]])
def test_a_hold_position_that_is_not_one_finite_angle_per_joint_is_refused(hold):
    ex = CommandExecutor(INITIAL)
    with pytest.raises(ValueError, match=r'^hold position .* must be 2 finite angles$'):
        ex.clear(hold)
    np.testing.assert_array_equal(ex.held_position, INITIAL)   # nothing changed


def test_clear_drops_every_trajectory_and_holds_where_asked():
    ex = CommandExecutor(INITIAL)
    ex.add(traj([0.0, 1.0], [INITIAL, INITIAL + 0.1], start=1.0), now=0.0)
    ex.clear()
    assert ex.trajectories == () and ex.end_time is None and not ex.busy(0.0)
    np.testing.assert_array_equal(ex.held_position, INITIAL)
    ex.clear([[1.2], [-1.2]])
    np.testing.assert_array_equal(ex.motor_at([5.0]), [[1.2, -1.2]])


def test_prune_keeps_the_trajectory_in_force_and_holds_the_last_one_after_it_ends():
    ex = CommandExecutor(INITIAL)
    a = traj([0.0, 1.0], [INITIAL, INITIAL + 0.1], start=0.0)
    b = traj([0.0, 1.0], [INITIAL + 0.1, INITIAL + 0.2], start=2.0)
    ex.add(a, now=0.0)
    ex.add(b, now=0.0)
    ex.prune(2.0)            # b has started exactly now: a can go, b stays
    assert [s.start for s in ex.trajectories] == [2.0]
    ex.prune(2.5)            # b still runs
    assert len(ex.trajectories) == 1 and ex.busy(2.5) and not ex.busy(3.0)
    ex.prune(3.0)            # b ended exactly now: its last point is held
    assert ex.trajectories == ()
    np.testing.assert_allclose(ex.held_position, INITIAL + 0.2, rtol=0, atol=1e-15)


def test_a_time_is_the_same_state_asked_alone_or_in_any_batch():
    # three back-to-back positions-only commands (linear between their points, each starting
    # where the one before ends), the hold before them and the last point held after: a time
    # is the same (p, v, a) asked alone (the realtime plant asks one sample at a time), in a
    # batch, or in a pair that straddles a command's start
    ex = CommandExecutor(INITIAL)
    for k in range(3):
        ex.add(traj([0.0, 1.0], [INITIAL + 0.1 * k, INITIAL + 0.1 * (k + 1)], start=1.0 + k),
               now=0.0)
    times = np.array([0.5, 1.25, 1.9, 2.1, 2.5, 3.75, 5.0])
    p, v, a = ex.state_at(times)
    offset = np.clip(times - 1.0, 0.0, 3.0) * 0.1
    np.testing.assert_allclose(p, INITIAL + offset[:, None], rtol=0, atol=1e-12)
    for i, t in enumerate(times):
        alone = ex.state_at(float(t))
        for got, want in zip(alone, (p, v, a)):
            np.testing.assert_array_equal(got, want[i:i + 1])
    # 1.9 s in the first command, 2.1 s in the second; 1.25 s and 3.75 s with one between
    for pick in ([2, 3], [1, 5]):
        for got, want in zip(ex.state_at(times[pick]), (p, v, a)):
            np.testing.assert_array_equal(got, want[pick])
    assert [x.shape for x in ex.state_at([])] == [(0, 2)] * 3


@pytest.mark.parametrize('bad', [math.nan, math.inf])
def test_a_sample_time_that_is_not_finite_is_refused(bad):
    ex = CommandExecutor(INITIAL)
    ex.add(traj([0.0, 1.0], [INITIAL, INITIAL + 0.1]), now=0.0)
    with pytest.raises(ValueError, match='^sample times must be finite$'):
        ex.state_at([0.5, bad])
