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

"""Tests for frogleg_ros.execution.command_executor: JTC semantics of the plant's motor
commands."""

import numpy as np
import pytest

from frogleg_ros.core.interpolation import interpolate
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.points import Points, StampedPoints
from frogleg_ros.execution.command_executor import CommandExecutor
from frogleg_ros.execution.execution_rules import workspace_phi_limits, workspace_violation

INITIAL = np.array([1.5, -1.5])


def smooth(start: float, t_end: float = 1.0, k: int = 11, goal=(1.2, -1.2),
           origin=INITIAL, kind: str = 'quintic', t0: float = 0.0) -> StampedPoints:
    """A rest-to-rest move of both motors, sampled as points (minimum-jerk profile)."""
    t = np.linspace(t0, t_end, k)
    s = (t - t0) / (t_end - t0)
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    dshape = (30 * s**2 - 60 * s**3 + 30 * s**4) / (t_end - t0)
    ddshape = (60 * s - 180 * s**2 + 120 * s**3) / (t_end - t0) ** 2
    delta = np.asarray(goal) - np.asarray(origin)
    p = np.asarray(origin) + shape[:, None] * delta
    v = dshape[:, None] * delta if kind in ('cubic', 'quintic') else None
    a = ddshape[:, None] * delta if kind == 'quintic' else None
    return StampedPoints(start, Points(t, p, v, a))


def expected(traj: StampedPoints, start: float, times):
    """What the controller commands at ``times`` for ``traj`` started at ``start``."""
    return interpolate(*traj.points, t_query=np.asarray(times) - start)[0]


def test_holds_initial_motor_angles_before_any_trajectory():
    ex = CommandExecutor(INITIAL)
    np.testing.assert_array_equal(ex.motor_at([0.0, 1.0, 5.0]), np.tile(INITIAL, (3, 1)))
    assert not ex.busy(0.0) and ex.end_time is None


@pytest.mark.parametrize('kind', ['linear', 'cubic', 'quintic'])
def test_trajectory_is_interpolated_like_joint_trajectory_controller(kind):
    ex = CommandExecutor(INITIAL)
    traj = smooth(2.0, kind=kind)
    scheduled = ex.add(traj, now=0.5)
    assert not scheduled.shifted and scheduled.start == 2.0 and scheduled.jump == 0.0
    times = 2.0 + np.linspace(0.0, 1.0, 1001)
    np.testing.assert_allclose(ex.motor_at(times), expected(traj, 2.0, times), rtol=0,
                               atol=1e-15)
    p, v, a = ex.state_at(times)
    _, v_ref, a_ref = interpolate(*traj.points, t_query=times - 2.0)
    np.testing.assert_allclose(v, v_ref, atol=1e-12)
    np.testing.assert_allclose(a, a_ref, atol=1e-9)


def test_motors_hold_initial_until_start_and_last_position_after_end():
    ex = CommandExecutor(INITIAL)
    traj = smooth(2.0)
    ex.add(traj, now=0.0)
    p = ex.motor_at([0.0, 1.999, 3.0, 3.5, 100.0])
    np.testing.assert_array_equal(p[:2], np.tile(INITIAL, (2, 1)))
    np.testing.assert_allclose(p[2:], np.tile(traj.points.p[-1], (3, 1)), atol=1e-15)
    _, v, a = ex.state_at([3.5])
    assert np.all(v == 0) and np.all(a == 0)


def test_new_trajectory_supersedes_current_from_its_start():
    ex = CommandExecutor(INITIAL)
    first = smooth(0.0, t_end=2.0)
    ex.add(first, now=0.0)
    second = smooth(1.0, goal=(1.4, -1.4), origin=expected(first, 0.0, [1.0])[0])
    ex.add(second, now=0.5)
    times = np.linspace(0.0, 4.0, 4001)
    p = ex.motor_at(times)
    before = times < 1.0
    np.testing.assert_allclose(p[before], expected(first, 0.0, times[before]), atol=1e-15)
    np.testing.assert_allclose(p[~before], expected(second, 1.0, times[~before]), atol=1e-15)
    assert ex.busy(1.5) and not ex.busy(2.0)   # the superseded one no longer counts


def test_pending_trajectories_run_in_order_of_start_time_whatever_the_arrival_order():
    ex = CommandExecutor(INITIAL)
    late = smooth(5.0, goal=(1.0, -1.0), origin=(1.2, -1.2))
    early = smooth(1.0)
    ex.add(late, now=0.0)
    ex.add(early, now=0.1)
    assert [tr.start for tr in ex.trajectories] == [1.0, 5.0]
    times = np.array([0.5, 1.5, 3.0, 5.5, 7.0])
    np.testing.assert_allclose(ex.motor_at(times), np.vstack([
        INITIAL, expected(early, 1.0, [1.5])[0], early.points.p[-1],
        expected(late, 5.0, [5.5])[0], late.points.p[-1]]), atol=1e-15)
    assert ex.busy(0.0) and ex.busy(3.0) and ex.busy(5.9) and not ex.busy(6.0)


def test_pending_after_is_the_first_trajectory_that_takes_over_strictly_later():
    ex = CommandExecutor(INITIAL)
    assert ex.pending_after(0.0) is None
    ex.add(smooth(5.0, goal=(1.0, -1.0), origin=(1.2, -1.2)), now=0.0)
    ex.add(smooth(1.0), now=0.1)
    first, second = ex.trajectories
    assert ex.pending_after(0.5) is first and ex.pending_after(1.0) is second   # not at 1.0
    assert ex.pending_after(4.999) is second and ex.pending_after(5.0) is None


def test_trajectory_with_the_same_start_replaces_the_earlier_one():
    ex = CommandExecutor(INITIAL)
    ex.add(smooth(1.0), now=0.0)
    newer = smooth(1.0, goal=(1.3, -1.3))
    ex.add(newer, now=0.2)
    assert len(ex.trajectories) == 1
    np.testing.assert_allclose(ex.motor_at([1.5]), expected(newer, 1.0, [1.5]), atol=1e-15)


def test_start_already_past_on_arrival_is_shifted_to_arrival_and_flagged():
    ex = CommandExecutor(INITIAL)
    traj = smooth(1.0)
    scheduled = ex.add(traj, now=1.25)
    assert scheduled.shifted and scheduled.start == 1.25 and scheduled.requested_start == 1.0
    times = 1.25 + np.linspace(0, 1, 101)
    np.testing.assert_allclose(ex.motor_at(times), expected(traj, 1.25, times), atol=1e-15)
    assert not ex.add(smooth(3.0), now=3.0).shifted   # exactly now is not past


def test_first_point_after_the_start_gets_a_lead_in_from_the_motor_state():
    ex = CommandExecutor(INITIAL)
    first = smooth(0.0, t_end=2.0)
    ex.add(first, now=0.0)
    # starts at 1.0 s, its first point 0.5 s later: a quintic from the state at 1.0 s
    second = smooth(1.0, t0=0.5, t_end=1.5, origin=(1.3, -1.3), goal=(1.25, -1.25))
    scheduled = ex.add(second, now=0.0)
    assert scheduled.t[0] == 0.0 and scheduled.t[1] == 0.5
    p, v, a = ex.state_at([1.0, 1.5])
    p1, v1, a1 = interpolate(*first.points, t_query=[1.0])
    np.testing.assert_allclose(p[0], p1[0], atol=1e-15)   # continuous in p, v, a
    np.testing.assert_allclose(v[0], v1[0], atol=1e-12)
    np.testing.assert_allclose(a[0], a1[0], atol=1e-9)
    np.testing.assert_allclose(p[1], second.points.p[0], atol=1e-15)
    # inserting the first one after the second recomputes the second's lead-in
    ex2 = CommandExecutor(INITIAL)
    ex2.add(second, now=0.0)
    ex2.add(first, now=0.0)
    np.testing.assert_allclose(ex2.motor_at(np.linspace(0, 3, 301)),
                               ex.motor_at(np.linspace(0, 3, 301)), atol=1e-15)


def test_step_to_a_first_point_away_from_the_motors_is_reported_as_jump():
    ex = CommandExecutor(INITIAL)
    scheduled = ex.add(smooth(1.0, origin=INITIAL + [0.01, 0.0]), now=0.0)
    assert scheduled.jump == pytest.approx(0.01)


def test_prune_leaves_later_samples_unchanged():
    ex = CommandExecutor(INITIAL)
    ex.add(smooth(0.0, t_end=2.0), now=0.0)
    ex.add(smooth(1.0, goal=(1.4, -1.4)), now=0.0)
    ex.add(smooth(4.0, goal=(1.0, -1.0), origin=(1.4, -1.4)), now=0.0)
    times = np.linspace(1.2, 8.0, 500)
    before = ex.motor_at(times)
    ex.prune(1.2)
    assert len(ex.trajectories) == 2
    np.testing.assert_array_equal(ex.motor_at(times), before)
    ex.prune(6.0)
    assert not ex.trajectories and not ex.busy(6.0)
    np.testing.assert_array_equal(ex.motor_at(times[times >= 6.0]), before[times >= 6.0])
    np.testing.assert_array_equal(ex.held_position, [1.0, -1.0])


def test_long_trajectory_evaluated_on_a_window_equals_interpolating_all_points():
    rng = np.random.default_rng(3)
    k = 5000
    t = np.cumsum(rng.uniform(0.001, 0.01, k))
    t -= t[0]
    traj = StampedPoints(0.0, Points(t, rng.normal(size=(k, 2)), rng.normal(size=(k, 2)),
                                     rng.normal(size=(k, 2))))
    ex = CommandExecutor(traj.points.p[0])
    ex.add(traj, now=0.0)
    for lo, hi in ((0.0, 0.02), (3.0, 3.001), (t[-1] - 0.01, t[-1] + 1.0), (t[100], t[101])):
        times = np.linspace(lo, hi, 37)
        np.testing.assert_array_equal(ex.motor_at(times), expected(traj, 0.0, times))


def test_clear_drops_commands_and_holds():
    ex = CommandExecutor(INITIAL)
    ex.add(smooth(0.0), now=0.0)
    ex.clear(hold=[1.4, -1.4])
    assert not ex.busy(0.0)
    np.testing.assert_array_equal(ex.motor_at([0.5]), [[1.4, -1.4]])


@pytest.mark.parametrize('t, p', [
    (np.array([0.0, 1.0]), np.zeros((2, 3))),       # three joints
    (np.array([0.0, 0.0]), np.zeros((2, 2))),       # times not increasing
    (np.array([-1.0, 1.0]), np.zeros((2, 2))),      # negative time_from_start
    (np.array([0.0]), np.zeros((2, 2))),            # lengths disagree
])
def test_malformed_arrays_are_refused_with_value_error(t, p):
    with pytest.raises(ValueError):
        CommandExecutor(INITIAL).add(StampedPoints(0.0, Points(t, p, None, None)), now=0.0)


# ---------------------------------------------------------------------- workspace
def test_workspace_phi_limits_are_the_workspace_plus_margin():
    model = FrogLegModel()
    low, high = workspace_phi_limits(model, margin=0.02)
    d = model.description
    assert low == pytest.approx(model.half_angle(d.r_max + 0.02))
    assert high == pytest.approx(model.half_angle(d.r_min - 0.02))
    lo0, hi0 = workspace_phi_limits(model, margin=0.0)
    assert low < lo0 < hi0 < high


def motor_points(r):
    phi = FrogLegModel().half_angle(np.asarray(r, dtype=float))
    return np.stack([phi, -phi], axis=1)


def test_command_inside_the_workspace_passes():
    model = FrogLegModel()
    traj = Points(np.array([0.0, 1.0]), motor_points([0.22, 0.58]), None, None)
    assert workspace_violation(traj, workspace_phi_limits(model), model) is None


def test_command_beyond_r_max_is_a_violation_that_names_r():
    model = FrogLegModel()
    traj = Points(np.array([0.0, 1.0]), motor_points([0.4, 0.605]), None, None)
    message = workspace_violation(traj, workspace_phi_limits(model), model)
    assert message is not None and 'leaves the workspace' in message and 'r = 0.605' in message


def test_spline_overshooting_between_points_in_range_is_a_violation():
    model = FrogLegModel()
    p = motor_points([0.56, 0.56])
    v = np.array([[-10.0, 10.0], [-10.0, 10.0]])   # phi dips between the points: r overshoots
    traj = Points(np.array([0.0, 0.2]), p, v, None)
    assert workspace_violation(traj, workspace_phi_limits(model), model) is not None


def test_long_sparse_command_is_checked_per_segment_and_still_catches_overshoot():
    model = FrogLegModel()
    limits = workspace_phi_limits(model)
    p = motor_points([0.56, 0.56, 0.56])
    t = np.array([0.0, 50.0, 100.0])          # 100 s: 100,000 samples at 1 ms, 3 points
    rest = Points(t, p, np.zeros((3, 2)), np.zeros((3, 2)))
    assert workspace_violation(rest, limits, model) is None
    v = np.array([[-0.01, 0.01], [0.0, 0.0], [0.0, 0.0]])   # phi dips 0.1 rad in segment 1
    assert workspace_violation(Points(t, p, v, np.zeros((3, 2))), limits,
                               model) is not None


def test_one_sample_motor_state_equals_state_at_before_during_between_and_after():
    rng = np.random.default_rng(5)
    ex = CommandExecutor(INITIAL)
    for start in (0.5, 2.0):
        t = np.concatenate(([0.0], np.cumsum(rng.uniform(0.01, 0.05, 20))))
        p = INITIAL + 0.01 * rng.standard_normal((t.size, 2))
        ex.add(StampedPoints(start, Points(t, p, np.zeros_like(p), None)), now=0.0)
    for s in np.linspace(0.0, 4.0, 801):
        p, v, _ = ex.state_at(np.array([s]))
        assert ex.motor_state_one(float(s)) == (p[0].tolist(), v[0].tolist()), s


@pytest.mark.parametrize('offset', [(-0.01, 0.0), (0.0, -0.01), (0.004, -0.01)])
def test_the_jump_is_the_largest_distance_from_the_motors_either_way(offset):
    ex = CommandExecutor(INITIAL)
    scheduled = ex.add(smooth(1.0, origin=INITIAL + offset), now=0.0)
    assert scheduled.jump == pytest.approx(0.01)
