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

"""Stops and preemptions planned from a moving state (frogleg_ros.planning.stopping,
stop_rules), and the plant's rules for their replacements (execution.replacement_rules)."""

import numpy as np
import pytest

from frogleg_ros.analysis.scoring import PAPER_MOVES
from frogleg_ros.core.points import Points, StampedPoints
from frogleg_ros.execution.command_executor import CommandExecutor
from frogleg_ros.execution.replacement_rules import (late_replacement_refusal,
                                                     replacement_refusal,
                                                     replacement_state_refusal)
from frogleg_ros.planning.stop_rules import goal_refusal, handoff_index, joint_jumps, state_refusal
from frogleg_ros.planning.stopping import minimum_stop_time, MovingState, plan_preempt, plan_stop
from frogleg_ros.planning.trajectory import MotionLimits, plan_move, RADIAL_LIMITS

WORKSPACE = (0.22, 0.58)


@pytest.mark.parametrize('move', PAPER_MOVES)
@pytest.mark.parametrize('fraction', [0.03, 0.25, 0.5, 0.75, 0.97])
def test_stop_starts_in_the_handoff_state_and_rests_in_the_closed_form_optimum_time(
        move, fraction):
    profile = plan_move(*move)
    state = MovingState.of(profile, fraction * profile.duration)
    stop = plan_stop(state, workspace=WORKSPACE)
    p, v, a = stop.evaluate(np.array([0.0]))
    np.testing.assert_allclose([p[0], v[0], a[0]],
                               [state.position, state.velocity, state.acceleration], atol=1e-12)
    assert stop.duration == pytest.approx(
        minimum_stop_time(state.velocity, state.acceleration), abs=1e-9)
    # jerk-limited, within the limits, monotone: it never turns back
    t = np.linspace(0.0, stop.duration, 2001)
    _, v, a = stop.evaluate(t)
    assert np.all(np.abs(stop.jerks) <= RADIAL_LIMITS.max_jerk * (1 + 1e-9))
    assert np.all(np.abs(a) <= RADIAL_LIMITS.max_acceleration * (1 + 1e-9))
    assert np.all(v * np.sign(state.velocity) >= -1e-9)
    # it stops short of where the move would have gone
    assert (stop.goal - move[1]) * np.sign(move[1] - move[0]) <= 1e-12


def test_minimum_stop_time_covers_the_acceleration_bound_and_a_state_that_overshoots():
    limits = MotionLimits(1.0, 2.0, 10.0)
    # v large: the deceleration saturates at -A
    assert minimum_stop_time(1.0, 0.0, limits) == pytest.approx(
        plan_stop(MovingState(0.0, 1.0, 0.0), limits).duration)
    # decelerating hard at low speed: ramping a to zero overshoots, the mirror case
    assert minimum_stop_time(0.05, -2.0, limits) == pytest.approx(
        plan_stop(MovingState(0.0, 0.05, -2.0), limits).duration)
    assert minimum_stop_time(-0.3, 1.5, limits) == pytest.approx(
        plan_stop(MovingState(0.0, -0.3, 1.5), limits).duration)


def test_stop_at_rest_is_a_profile_of_no_length_that_moves_nothing():
    stop = plan_stop(MovingState(0.4), workspace=WORKSPACE)
    assert stop.duration == 0.0 and stop.goal == 0.4
    p, v, a = stop.evaluate(np.array([0.0, 1.0]))
    np.testing.assert_array_equal(p, 0.4)


@pytest.mark.parametrize('fraction', [0.25, 0.5, 0.75])
def test_preempt_joins_the_running_reference_and_rests_at_the_new_goal(fraction):
    profile = plan_move(0.22, 0.58)
    state = MovingState.of(profile, fraction * profile.duration)
    new = plan_preempt(state, 0.30, workspace=WORKSPACE)
    p, v, a = new.evaluate(np.array([0.0, new.duration]))
    np.testing.assert_allclose([p[0], v[0], a[0]],
                               [state.position, state.velocity, state.acceleration], atol=1e-12)
    assert p[1] == 0.30 and v[1] == 0.0 and a[1] == 0.0
    t = np.linspace(0.0, new.duration, 4001)
    pos, vel, _ = new.evaluate(t)
    assert np.all(np.abs(vel) <= RADIAL_LIMITS.max_velocity * (1 + 1e-9))
    assert WORKSPACE[0] - 1e-9 <= pos.min() and pos.max() <= WORKSPACE[1] + 1e-9


def test_preempting_goal_outside_the_workspace_or_not_finite_is_refused_with_the_reason():
    state = MovingState(0.4, 0.2, 0.0)
    with pytest.raises(ValueError, match='outside the workspace'):
        plan_preempt(state, 0.65, workspace=WORKSPACE)
    with pytest.raises(ValueError, match='not finite'):
        plan_preempt(state, float('nan'), workspace=WORKSPACE)
    assert goal_refusal(0.4, *WORKSPACE) is None


def test_stop_that_would_rest_outside_the_workspace_or_a_state_beyond_the_limits_is_refused():
    with pytest.raises(ValueError, match='outside the workspace'):
        plan_stop(MovingState(0.579, 0.2, 0.0), workspace=WORKSPACE)
    with pytest.raises(ValueError, match='exceeds the limits'):
        plan_stop(MovingState(0.4, 0.5, 0.0))
    assert state_refusal(0.2, 3.0, 0.2, 3.0) is None


def test_handoff_index_is_the_first_sample_a_lead_after_the_request_and_bounds_the_lead():
    assert handoff_index(0.1, 0.001, 0.015) == 115
    assert handoff_index(0.1003, 0.001, 0.015) == 116
    for lead in (0.0, 0.5, float('nan')):
        with pytest.raises(ValueError, match='handoff lead'):
            handoff_index(0.1, 0.001, lead)


def test_joint_jumps_see_a_step_in_velocity_and_pass_a_smooth_join():
    dt = 0.001
    t = np.arange(0, 6) * dt
    running = np.stack([0.1 + 2.0 * t + 3.0 * t ** 2] * 2, axis=1)
    smooth = running + 1e-3 * (np.where(t > 0, t, 0.0) ** 3 + 0.0 * t)[:, None]
    assert replacement_refusal(joint_jumps(running, smooth, dt)) is None
    kinked = running + (0.01 * t)[:, None]
    reason = replacement_refusal(joint_jumps(running, kinked, dt))
    assert reason is not None and 'velocity' in reason


def test_replacement_state_refusal_names_the_jump_and_takes_missing_derivatives_as_zero():
    running = (np.array([0.5, -0.5]), np.array([0.4, -0.4]), np.array([2.0, -2.0]))
    same = tuple(x.copy() for x in running)
    assert replacement_state_refusal(same, running) is None
    reason = replacement_state_refusal((running[0], None, None), running)
    assert 'velocity by 0.4 rad/s' in reason
    bumped = (running[0], running[1], running[2] + 1.0)
    assert 'acceleration' in replacement_state_refusal(bumped, running)
    assert 'before its start' in late_replacement_refusal(0.01, '12.000000000')


def test_executor_tells_the_running_command_from_an_ended_one():
    executor = CommandExecutor([0.0, 0.0])
    arrays = StampedPoints(1.0, Points(np.array([0.0, 1.0]), np.array([[0.0, 0.0], [0.1, -0.1]]),
                                       None, None), 'base_link')
    executor.add(arrays, 0.0)
    assert executor.running_at(0.5) is None
    assert executor.running_at(1.5) is executor.trajectories[0]
    assert executor.running_at(2.0) is None


@pytest.mark.parametrize('after', [0.0, 0.02, 0.05])
def test_a_second_stop_during_a_stop_rests_where_and_when_the_first_does(after):
    profile = plan_move(0.22, 0.58)
    first = plan_stop(MovingState.of(profile, 0.5 * profile.duration), workspace=WORKSPACE)
    again = plan_stop(MovingState.of(first, after), workspace=WORKSPACE)
    assert again.goal == pytest.approx(first.goal, abs=1e-12)
    assert after + again.duration == pytest.approx(first.duration, abs=1e-9)


def test_a_shifted_trajectory_keeps_its_planned_end_so_a_late_follow_on_is_no_replacement():
    executor = CommandExecutor([0.0, 0.0])
    arrays = StampedPoints(1.0, Points(np.array([0.0, 1.0]), np.array([[0.0, 0.0], [0.1, -0.1]]),
                                       None, None), 'base_link')
    executor.add(arrays, 1.5)       # arrives 0.5 s late: runs 1.5 .. 2.5
    assert executor.running_at(1.9) is executor.trajectories[0]
    assert executor.running_at(2.1) is None     # after its planned end at 2.0


def test_stops_and_preemptions_carry_their_start_and_the_limits_they_were_planned_with():
    limits = MotionLimits(0.1, 2.0, 40.0)
    moving = MovingState(0.4, 0.05, -0.5)
    for profile in (plan_stop(moving, limits), plan_preempt(moving, 0.3, limits),
                    plan_stop(MovingState(0.35), limits)):
        assert profile.start == profile.positions[0] and profile.limits is limits
        assert profile.positions.dtype == np.float64
    assert plan_stop(moving, limits).start == plan_preempt(moving, 0.3, limits).start == 0.4
    rest = plan_stop(MovingState(0.35), limits)
    assert (rest.start, rest.goal, rest.duration) == (0.35, 0.35, 0.0)
    np.testing.assert_array_equal(rest.positions, [0.35])


def test_without_a_workspace_any_finite_goal_is_planned_and_a_non_finite_one_refused():
    state = MovingState(0.4, 0.1, 0.0)
    assert plan_preempt(state, 0.7).goal == 0.7
    with pytest.raises(ValueError, match='^the new goal nan is not finite$'):
        plan_preempt(state, float('nan'))
    with pytest.raises(ValueError, match='^the handoff position inf is not finite$'):
        plan_stop(MovingState(float('inf'), 0.1, 0.0))


def test_a_stop_resting_outside_the_workspace_is_refused_naming_its_resting_point():
    with pytest.raises(ValueError, match=r"^the stop's resting point r = 0\.58\d\d m is "
                       r'outside the workspace \[0\.22, 0\.58\] m; the running move '
                       'continues$'):
        plan_stop(MovingState(0.579, 0.2, 0.0), workspace=WORKSPACE)


def test_a_deceleration_that_ramps_to_rest_by_itself_takes_its_ramp_time():
    # v + a|a|/(2J) = 0: ramping the deceleration to zero at full jerk is the whole stop
    jerk = RADIAL_LIMITS.max_jerk
    a = -2.0
    v = 4.0 / (2.0 * jerk)
    assert minimum_stop_time(v, a) == 2.0 / jerk
    assert minimum_stop_time(-v, -a) == 2.0 / jerk


@pytest.mark.parametrize('fraction', [0.2, 0.5, 0.8])
def test_a_deceleration_that_would_overshoot_rest_is_reversed_in_the_optimum_time(fraction):
    # v + a|a|/(2J) < 0: ramping the deceleration out alone would reverse the arm, so the
    # optimum pulls the acceleration positive first (ruckig's plan, independently)
    jerk = RADIAL_LIMITS.max_jerk
    a = -2.0
    v = fraction * a * a / (2.0 * jerk)
    assert minimum_stop_time(v, a) == pytest.approx(
        plan_stop(MovingState(0.4, v, a)).duration, rel=1e-9)
    assert minimum_stop_time(v, a) > 2.0 / jerk
