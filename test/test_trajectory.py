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

"""Tests for frogleg_ros.planning.trajectory: jerk-limited rest-to-rest moves (Eq. 11)."""

import math

import numpy as np
import pytest
import ruckig

from frogleg_ros.planning.trajectory import (ANGULAR_LIMITS, breakpoint_states, chain,
                                             MotionLimits, plan_move, RADIAL_LIMITS, sample)

# Slack on the limits: ruckig meets them to rounding, not beyond.
LIMIT_RTOL = 1e-9

MOVES = [
    # (start, goal, limits): the paper's extensions and retractions of r (m), short moves that
    # never reach the velocity or acceleration limit, and theta moves (rad).
    pytest.param(0.22, 0.58, RADIAL_LIMITS, id='r 220->580 mm'),
    pytest.param(0.58, 0.22, RADIAL_LIMITS, id='r 580->220 mm'),
    pytest.param(0.22, 0.40, RADIAL_LIMITS, id='r 220->400 mm'),
    pytest.param(0.40, 0.58, RADIAL_LIMITS, id='r 400->580 mm'),
    pytest.param(0.30, 0.50, RADIAL_LIMITS, id='r 300->500 mm'),
    pytest.param(0.30, 0.31, RADIAL_LIMITS, id='r 10 mm, no cruise'),
    pytest.param(0.30, 0.3001, RADIAL_LIMITS, id='r 0.1 mm, jerk only'),
    pytest.param(0.0, math.pi / 2, ANGULAR_LIMITS, id='theta +90 deg'),
    pytest.param(1.0, -2.0, ANGULAR_LIMITS, id='theta -3 rad'),
]


def ruckig_trajectory(start: float, goal: float, limits: MotionLimits) -> ruckig.Trajectory:
    """Plan the same move directly with ruckig, as an independent reference."""
    inp = ruckig.InputParameter(1)
    inp.current_position = [start]
    inp.target_position = [goal]
    inp.max_velocity = [limits.max_velocity]
    inp.max_acceleration = [limits.max_acceleration]
    inp.max_jerk = [limits.max_jerk]
    trajectory = ruckig.Trajectory(1)
    assert ruckig.Ruckig(1).calculate(inp, trajectory) == ruckig.Result.Working
    return trajectory


def dense_times(duration: float, n: int = 20001) -> np.ndarray:
    """Times covering the move and its breakpoints (s)."""
    return np.linspace(0.0, duration, n)


@pytest.mark.parametrize('start, goal, limits', MOVES)
def test_duration_is_ruckigs_time_optimal_duration(start, goal, limits):
    profile = plan_move(start, goal, limits)
    assert profile.duration == ruckig_trajectory(start, goal, limits).duration
    assert profile.breakpoints[0] == 0.0
    assert profile.breakpoints[-1] == profile.duration


def test_full_range_move_duration_is_seven_phase_closed_form():
    # 360 mm reaches both v_max and a_max, so T = d / v + v / a + a / j.
    limits = RADIAL_LIMITS
    expected = (0.36 / limits.max_velocity + limits.max_velocity / limits.max_acceleration
                + limits.max_acceleration / limits.max_jerk)
    profile = plan_move(0.22, 0.58, limits)
    np.testing.assert_allclose(profile.duration, expected, rtol=1e-14)
    np.testing.assert_allclose(profile.duration, 1.8966666666666667, rtol=1e-14)
    np.testing.assert_array_equal(profile.jerks, [100.0, 0.0, -100.0, 0.0, -100.0, 0.0, 100.0])


def test_full_range_move_sampled_at_1khz_with_half_second_tail_lasts_2_397_s():
    trajectory = sample(plan_move(0.22, 0.58), dt=0.001, settle_time=0.5)
    # ceil(1.89667 / 0.001) + 500 + 1 samples.
    assert trajectory.t.size == 1897 + 500 + 1 == 2398
    np.testing.assert_allclose(trajectory.t[-1], 2.397, rtol=0, atol=1e-12)
    assert 2.3 <= trajectory.t[-1] <= 2.5


@pytest.mark.parametrize('start, goal, limits', MOVES)
def test_evaluate_matches_ruckig_at_time(start, goal, limits):
    profile = plan_move(start, goal, limits)
    reference = ruckig_trajectory(start, goal, limits)
    t = np.concatenate([dense_times(profile.duration, 2001), profile.breakpoints])
    expected = np.array([[x[0] for x in reference.at_time(ti)] for ti in t])
    p, v, a = profile.evaluate(t)
    np.testing.assert_allclose(p, expected[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, expected[:, 1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(a, expected[:, 2], rtol=0, atol=1e-12)


@pytest.mark.parametrize('start, goal, limits', MOVES)
def test_velocity_acceleration_and_jerk_stay_within_limits(start, goal, limits):
    profile = plan_move(start, goal, limits)
    t = np.union1d(dense_times(profile.duration), profile.breakpoints)
    _, v, a = profile.evaluate(t)
    assert np.abs(v).max() <= limits.max_velocity * (1 + LIMIT_RTOL)
    assert np.abs(a).max() <= limits.max_acceleration * (1 + LIMIT_RTOL)
    assert np.abs(profile.jerks).max() <= limits.max_jerk * (1 + LIMIT_RTOL)
    # Finite differences of the acceleration, independent of the stored jerks.
    dt = 1e-4
    _, _, a_fine = profile.evaluate(np.arange(0.0, profile.duration + dt, dt))
    assert np.abs(np.diff(a_fine) / dt).max() <= limits.max_jerk * (1 + 1e-6)


@pytest.mark.parametrize('start, goal, limits', MOVES)
def test_profile_is_piecewise_cubic_with_the_stored_jerk(start, goal, limits):
    profile = plan_move(start, goal, limits)
    # The third derivative of position is the stored jerk mid-interval: check it through
    # the acceleration slope between two points inside every interval.
    t_lo = profile.breakpoints[:-1] + 0.25 * np.diff(profile.breakpoints)
    t_hi = profile.breakpoints[:-1] + 0.75 * np.diff(profile.breakpoints)
    _, _, a_lo = profile.evaluate(t_lo)
    _, _, a_hi = profile.evaluate(t_hi)
    np.testing.assert_allclose((a_hi - a_lo) / (t_hi - t_lo), profile.jerks,
                               rtol=1e-6, atol=1e-6 * limits.max_jerk)
    # Only jerk changes are breakpoints.
    assert np.all(np.diff(profile.jerks) != 0.0)


@pytest.mark.parametrize('start, goal, limits', MOVES)
def test_move_is_rest_to_rest_and_ends_exactly_at_goal(start, goal, limits):
    profile = plan_move(start, goal, limits)
    p, v, a = profile.evaluate([-1.0, 0.0, profile.duration, profile.duration + 1.0])
    np.testing.assert_array_equal(p, [start, start, goal, goal])
    np.testing.assert_array_equal(v, 0.0)
    np.testing.assert_array_equal(a, 0.0)
    assert profile.positions[-1] == goal
    assert profile.velocities[-1] == 0.0 and profile.accelerations[-1] == 0.0


@pytest.mark.parametrize('start, goal', [(0.22, 0.58), (0.22, 0.40), (0.30, 0.31)])
def test_retraction_mirrors_extension(start, goal):
    extension = plan_move(start, goal)
    retraction = plan_move(goal, start)
    assert retraction.duration == extension.duration
    t = dense_times(extension.duration)
    p_e, v_e, a_e = extension.evaluate(t)
    p_r, v_r, a_r = retraction.evaluate(t)
    np.testing.assert_allclose(p_r, start + goal - p_e, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v_r, -v_e, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a_r, -a_e, rtol=0, atol=1e-12)


def test_zero_length_move_has_zero_duration_and_stays_at_rest():
    profile = plan_move(0.4, 0.4)
    assert profile.duration == 0.0
    np.testing.assert_array_equal(profile.breakpoints, [0.0])
    assert profile.jerks.size == 0
    trajectory = sample(profile, dt=0.001, settle_time=0.5)
    assert trajectory.t.size == 501
    np.testing.assert_array_equal(trajectory.position, 0.4)
    np.testing.assert_array_equal(trajectory.velocity, 0.0)
    assert trajectory.motion_end == 0.0


@pytest.mark.parametrize('start, goal, limits', MOVES)
@pytest.mark.parametrize('dt, settle_time, t0', [(0.001, 0.5, 0.0), (0.0005, 0.2, 3.0)])
def test_sampling_grid_count_and_goal_snap(start, goal, limits, dt, settle_time, t0):
    profile = plan_move(start, goal, limits)
    trajectory = sample(profile, dt=dt, settle_time=settle_time, t0=t0)
    steps = math.ceil(profile.duration / dt)
    assert trajectory.t.size == steps + round(settle_time / dt) + 1
    np.testing.assert_allclose(trajectory.t, t0 + np.arange(trajectory.t.size) * dt,
                               rtol=0, atol=1e-12)
    np.testing.assert_array_equal(trajectory.position[steps:], goal)
    np.testing.assert_array_equal(trajectory.velocity[steps:], 0.0)
    np.testing.assert_array_equal(trajectory.acceleration[steps:], 0.0)
    p, v, a = profile.evaluate(np.arange(steps) * dt)
    np.testing.assert_array_equal(trajectory.position[:steps], p)
    np.testing.assert_array_equal(trajectory.velocity[:steps], v)
    assert trajectory.motion_end == t0 + profile.duration
    assert trajectory.goal == goal


def test_duration_of_whole_steps_gains_no_extra_sample():
    profile = plan_move(0.22, 0.58)
    dt = profile.duration / 1000
    assert sample(profile, dt=dt, settle_time=0.0).t.size == 1001


def test_back_and_forth_chain_is_continuous_and_rests_between_moves():
    out, back = plan_move(0.22, 0.58), plan_move(0.58, 0.22)
    moves = [out, back] * 15
    dt, settle = 0.001, 0.5
    trajectory = chain(moves, dt=dt, settle_time=settle)
    steps = math.ceil(out.duration / dt)
    assert trajectory.t.size == 30 * (steps + 500) + 1
    np.testing.assert_allclose(np.diff(trajectory.t), dt, rtol=1e-9)
    # Continuity: no sample-to-sample jump beyond what the limits allow.
    assert (np.abs(np.diff(trajectory.position)).max()
            <= RADIAL_LIMITS.max_velocity * dt * (1 + LIMIT_RTOL))
    assert (np.abs(np.diff(trajectory.velocity)).max()
            <= RADIAL_LIMITS.max_acceleration * dt * (1 + LIMIT_RTOL))
    assert (np.abs(np.diff(trajectory.acceleration)).max()
            <= RADIAL_LIMITS.max_jerk * dt * (1 + 1e-6))
    # Each move starts one settle tail after the previous one reached its goal.
    starts = np.arange(30) * (steps + 500) * dt
    np.testing.assert_allclose(trajectory.motion_ends, starts + out.duration, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(trajectory.goals, [0.58, 0.22] * 15)
    for start_time, goal_before in zip(starts[1:], trajectory.goals[:-1]):
        k = round(start_time / dt)
        np.testing.assert_array_equal(trajectory.position[k - 500:k + 1], goal_before)
        np.testing.assert_array_equal(trajectory.velocity[k - 500:k + 1], 0.0)
    assert trajectory.goal == 0.22 and trajectory.position[-1] == 0.22


def test_chain_of_one_move_equals_sample():
    profile = plan_move(0.30, 0.50)
    single, chained = sample(profile, 0.001, 0.5, 1.0), chain([profile], 0.001, 0.5, 1.0)
    for name in ('t', 'position', 'velocity', 'acceleration', 'motion_ends', 'goals'):
        np.testing.assert_array_equal(getattr(chained, name), getattr(single, name))


def test_chain_rejects_moves_that_do_not_meet():
    with pytest.raises(ValueError, match='plan each move from the previous goal'):
        chain([plan_move(0.22, 0.58), plan_move(0.40, 0.22)])
    with pytest.raises(ValueError, match='at least one profile'):
        chain([])


@pytest.mark.parametrize('start, goal, limits', MOVES)
def test_breakpoint_states_are_the_profile_at_its_breakpoints(start, goal, limits):
    profile = plan_move(start, goal, limits)
    states = breakpoint_states(profile, t0=2.0)
    np.testing.assert_array_equal(states.t, 2.0 + profile.breakpoints)
    p, v, a = profile.evaluate(profile.breakpoints)
    np.testing.assert_allclose(states.position, p, rtol=0, atol=1e-15)
    np.testing.assert_allclose(states.velocity, v, rtol=0, atol=1e-15)
    np.testing.assert_allclose(states.acceleration, a, rtol=0, atol=1e-15)


@pytest.mark.parametrize('field', ['max_velocity', 'max_acceleration', 'max_jerk'])
@pytest.mark.parametrize('bad', [0.0, -1.0, math.nan, math.inf, 'fast'])
def test_invalid_limits_are_rejected_naming_the_field(field, bad):
    values = {'max_velocity': 0.2, 'max_acceleration': 3.0, 'max_jerk': 100.0}
    values[field] = bad
    with pytest.raises(ValueError, match=rf'MotionLimits\.{field}=.*\(0, inf\)'):
        MotionLimits(**values)


@pytest.mark.parametrize('start, goal', [(math.nan, 0.5), (0.2, math.inf), (-math.inf, 0.0)])
def test_non_finite_positions_are_rejected(start, goal):
    with pytest.raises(ValueError, match='finite'):
        plan_move(start, goal)


@pytest.mark.parametrize('kwargs', [
    {'dt': 0.0}, {'dt': -0.001}, {'dt': math.nan}, {'settle_time': -0.1},
    {'settle_time': math.inf}, {'t0': math.nan}])
def test_invalid_sampling_arguments_are_rejected(kwargs):
    with pytest.raises(ValueError, match='must be finite'):
        sample(plan_move(0.22, 0.58), **kwargs)


def test_evaluate_rejects_nan_time():
    with pytest.raises(ValueError, match='NaN'):
        plan_move(0.22, 0.58).evaluate([0.1, math.nan])


def test_profile_arrays_are_read_only():
    profile = plan_move(0.22, 0.58)
    with pytest.raises(ValueError):
        profile.positions[0] = 1.0
