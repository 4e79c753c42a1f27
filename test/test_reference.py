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

"""Tests for frogleg_ros.planning.reference and frogleg_ros.compensation.feedforward: goals to
references, references to motor commands (no ROS).

The command checks are against :class:`frogleg_ros.compensation.feedforward.FeedforwardController`,
the samples the paper's controllers produce: joint_trajectory_controller's quintic interpolation of
the published points, at the control period, must give them back.
"""

import math

import numpy as np
import pytest
import yaml

from frogleg_ros.compensation.fbs import knot_vector
from frogleg_ros.compensation.feedforward import (command_points, command_splines,
                                                  compensator_settings, FeedforwardController,
                                                  identified_model, NONE_POINT_SPACING,
                                                  sample_reference)
from frogleg_ros.compensation.motor_limits import check_motor_limits, MotorLimitError
from frogleg_ros.core.interpolation import interpolate
from frogleg_ros.core.messages import arrays_to_trajectory, REFERENCE_JOINTS, trajectory_to_arrays
from frogleg_ros.core.model import motor_angles
from frogleg_ros.core.points import Points
from frogleg_ros.core.robot_description import (ConfigError, default_identification_file,
                                                RobotDescription)
from frogleg_ros.planning.reference import (goal_to_polar, Move, plan_goal,
                                            planned_reference_bytes, planned_references,
                                            reference_points, ZERO_MOVE)
from frogleg_ros.planning.trajectory import ANGULAR_LIMITS, MotionLimits, plan_move, RADIAL_LIMITS

DT = 0.001
SETTLE = 0.5
DESCRIPTION = RobotDescription()
MODEL = identified_model(DESCRIPTION)
# Quintic interpolation of points at B-spline knots is exact: only rounding remains.
SPLINE_ATOL = 1e-9
# `none`: phi(r(t)) is not a polynomial; points every 10 ms leave this much (measured ~3e-11).
NONE_ATOL = 1e-8


def one_move(start, goal) -> Points:
    (move,) = plan_goal(start, goal)
    return reference_points(move, SETTLE)


def both_moving() -> Points:
    """r 0.25 -> 0.5 m and theta 0 -> 0.6 rad at once: points at both profiles' breakpoints."""
    pr, pt = plan_move(0.25, 0.5, RADIAL_LIMITS), plan_move(0.0, 0.6, ANGULAR_LIMITS)
    t = np.union1d(pr.breakpoints, pt.breakpoints)
    t = np.append(t, t[-1] + SETTLE)
    (r, rv, ra), (th, tv, ta) = pr.evaluate(t), pt.evaluate(t)
    return Points(t, np.column_stack([r, th]), np.column_stack([rv, tv]),
                  np.column_stack([ra, ta]))


def settings(controller='ltv', lti_pose=0.40, degree=5, knot_spacing=0.02,
             discretization='zoh'):
    return compensator_settings(MODEL, controller, lti_pose, degree, knot_spacing,
                                discretization, DT)


def expected_samples(reference, spec, fbs_settings):
    t, r, theta = sample_reference(reference, DT)
    return t, FeedforwardController(MODEL, spec, fbs_settings, DT).command(r, theta)


REFERENCES = [
    pytest.param(lambda: one_move((0.22, 0.0), (0.58, 0.0)), id='r 220->580 mm'),
    pytest.param(lambda: one_move((0.58, 1.0), (0.22, 1.0)), id='r 580->220 mm at 1 rad'),
    pytest.param(lambda: one_move((0.30, 0.0), (0.31, 0.0)), id='r 10 mm'),
    pytest.param(lambda: one_move((0.22, 0.0), (0.22, 1.5)), id='theta +1.5 rad at 220 mm'),
    pytest.param(lambda: one_move((0.58, 0.5), (0.58, -1.0)), id='theta -1.5 rad at 580 mm'),
    pytest.param(both_moving, id='r and theta together'),
]


# ---------------------------------------------------------------------- goals
@pytest.mark.parametrize('x, y, r, theta', [
    (0.4, 0.0, 0.4, 0.0),
    (0.0, 0.3, 0.3, math.pi / 2),
    (-0.5, 0.0, 0.5, math.pi),
    (0.3, -0.3, math.hypot(0.3, 0.3), -math.pi / 4),
])
def test_goal_is_blade_centre_in_polar_coordinates(x, y, r, theta):
    np.testing.assert_allclose(goal_to_polar(x, y, DESCRIPTION), (r, theta), rtol=1e-15)


@pytest.mark.parametrize('x, y', [(0.7, 0.0), (0.1, 0.1), (0.0, 0.0), (-0.59, 0.0)])
def test_goal_outside_the_workspace_is_refused_saying_the_range(x, y):
    with pytest.raises(ValueError, match=r'outside the workspace \[0.22, 0.58\] m'):
        goal_to_polar(x, y, DESCRIPTION)


@pytest.mark.parametrize('x, y', [(math.nan, 0.3), (0.3, math.inf), (-math.inf, math.nan)])
def test_non_finite_goal_is_refused(x, y):
    with pytest.raises(ValueError, match='not finite'):
        goal_to_polar(x, y, DESCRIPTION)


def test_goal_on_the_workspace_edge_by_rounding_is_clamped_inside():
    theta = 0.7
    r, _ = goal_to_polar(0.58 * math.cos(theta) * (1 + 1e-12), 0.58 * math.sin(theta),
                         DESCRIPTION)
    assert r <= DESCRIPTION.r_max


# ---------------------------------------------------------------------- planning
def test_goal_changing_r_and_theta_rotates_at_the_current_radius_then_extends():
    theta_move, r_move = plan_goal((0.22, 0.0), (0.5, 1.2))
    assert theta_move.joint == 'blade_theta' and theta_move.other == 0.22
    assert (theta_move.start, theta_move.end) == ((0.22, 0.0), (0.22, 1.2))
    assert r_move.joint == 'blade_r' and r_move.other == 1.2
    assert (r_move.start, r_move.end) == ((0.22, 1.2), (0.5, 1.2))
    assert theta_move.profile.limits == ANGULAR_LIMITS
    assert r_move.profile.limits == RADIAL_LIMITS


@pytest.mark.parametrize('start, goal, joints', [
    ((0.3, 0.5), (0.3, 0.5), []),
    ((0.3, 0.5), (0.4, 0.5), ['blade_r']),
    ((0.3, 0.5), (0.3, -0.5), ['blade_theta']),
    ((0.3, 0.5), (0.3 + ZERO_MOVE / 2, 0.5 - ZERO_MOVE / 2), []),
])
def test_zero_length_parts_of_a_goal_are_skipped(start, goal, joints):
    assert [m.joint for m in plan_goal(start, goal)] == joints


def test_goal_sent_as_cartesian_at_the_same_radius_is_a_pure_rotation():
    r, theta = 0.4, 2.0
    goal = goal_to_polar(r * math.cos(theta), r * math.sin(theta), DESCRIPTION)
    (move,) = plan_goal((r, 0.0), goal)
    assert move.joint == 'blade_theta'


def test_plan_goal_uses_the_limits_it_is_given():
    slow = MotionLimits(0.05, 1.0, 10.0)
    (move,) = plan_goal((0.22, 0.0), (0.58, 0.0), radial=slow)
    assert move.profile.limits == slow and move.profile.duration > 7.2   # 0.36 m at 0.05 m/s


# ---------------------------------------------------------------------- reference points
@pytest.mark.parametrize('start, goal', [((0.22, 0.0), (0.58, 0.0)), ((0.3, 0.2), (0.3, -1.0)),
                                         ((0.4, 0.0), (0.4001, 0.0))])
def test_reference_points_reproduce_the_jerk_limited_profile_by_quintic_interpolation(start,
                                                                                      goal):
    (move,) = plan_goal(start, goal)
    pts = reference_points(move, SETTLE)
    t = np.linspace(0.0, pts.t[-1] + 0.1, 5001)
    p, v, a = interpolate(pts.t, pts.p, pts.v, pts.a, t_query=t)
    col = REFERENCE_JOINTS.index(move.joint)
    expected = move.profile.evaluate(t)
    for got, want in zip((p, v, a), expected):
        np.testing.assert_allclose(got[:, col], want, rtol=0, atol=1e-10)
    np.testing.assert_array_equal(p[:, 1 - col], move.other)
    np.testing.assert_array_equal(v[:, 1 - col], 0.0)


def test_reference_ends_at_the_goal_at_motion_end_then_rests_for_the_settle_time():
    (move,) = plan_goal((0.22, 0.0), (0.58, 0.0))
    pts = reference_points(move, 0.7)
    np.testing.assert_array_equal(pts.t[:-1], move.profile.breakpoints)
    assert pts.t[0] == 0.0
    assert pts.t[-2] == move.profile.duration
    assert pts.t[-1] == move.profile.duration + 0.7
    for i in (-2, -1):
        np.testing.assert_array_equal(pts.p[i], [0.58, 0.0])
        np.testing.assert_array_equal(pts.v[i], 0.0)
        np.testing.assert_array_equal(pts.a[i], 0.0)
    np.testing.assert_array_equal(pts.p[0], [0.22, 0.0])


@pytest.mark.parametrize('settle', [0.0, -1.0, math.nan])
def test_settle_time_must_be_positive(settle):
    (move,) = plan_goal((0.22, 0.0), (0.3, 0.0))
    with pytest.raises(ValueError, match='settle_time'):
        reference_points(move, settle)


def test_move_is_a_named_tuple_of_joint_profile_and_the_other_value():
    move = Move('blade_r', plan_move(0.3, 0.4), 1.0)
    assert move.start == (0.3, 1.0) and move.end == (0.4, 1.0)


# ---------------------------------------------------------------------- sampling
def test_reference_is_sampled_every_period_from_its_start_through_its_last_point():
    ref = one_move((0.22, 0.0), (0.58, 0.0))
    t, r, theta = sample_reference(ref, DT)
    assert t[0] == 0.0 and t[-1] >= ref.t[-1] and t[-1] - ref.t[-1] < DT
    np.testing.assert_allclose(np.diff(t), DT, rtol=1e-9)
    assert r[0] == 0.22 and r[-1] == 0.58 and np.all(theta == 0.0)


def test_a_reference_spanning_more_than_max_points_periods_is_refused():
    ref = one_move((0.22, 0.0), (0.58, 0.0))
    with pytest.raises(ValueError, match='more than max_points = 1000'):
        sample_reference(ref, DT, max_samples=1000)
    with pytest.raises(ValueError, match='max_points'):
        command_points(MODEL, ref, *settings('none'), DT, max_samples=1000)


# ---------------------------------------------------------------------- commands
@pytest.mark.parametrize('controller', ['ltv', 'lti'])
@pytest.mark.parametrize('make', REFERENCES)
def test_quintic_interpolation_of_fbs_command_points_gives_the_compensator_samples(
        make, controller):
    ref = make()
    spec, fbs_settings = settings(controller)
    pts = command_points(MODEL, ref, spec, fbs_settings, DT)
    t, expected = expected_samples(ref, spec, fbs_settings)
    got, _, _ = interpolate(pts.t, pts.p, pts.v, pts.a, t_query=t)
    np.testing.assert_allclose(got, expected, rtol=0, atol=SPLINE_ATOL)
    # points at the knots of the B-spline on the samples' span (Eq. 7)
    knots = np.unique(knot_vector(t[-1], fbs_settings))
    np.testing.assert_allclose(pts.t, knots, rtol=0, atol=5e-10)


@pytest.mark.parametrize('degree, knot_spacing, discretization', [
    (3, 0.02, 'zoh'), (4, 0.05, 'zoh'), (5, 0.01, 'foh'), (5, 0.002, 'zoh')])
def test_command_points_are_exact_for_every_allowed_degree_and_spacing(degree, knot_spacing,
                                                                       discretization):
    ref = one_move((0.22, 0.0), (0.45, 0.0))
    spec, fbs_settings = settings('ltv', degree=degree, knot_spacing=knot_spacing,
                                  discretization=discretization)
    pts = command_points(MODEL, ref, spec, fbs_settings, DT)
    t, expected = expected_samples(ref, spec, fbs_settings)
    got, _, _ = interpolate(pts.t, pts.p, pts.v, pts.a, t_query=t)
    np.testing.assert_allclose(got, expected, rtol=0, atol=SPLINE_ATOL)


@pytest.mark.parametrize('make', REFERENCES)
def test_command_points_survive_the_message_round_trip(make):
    # Times travel as whole nanoseconds; the states were evaluated there, so nothing is lost.
    ref = make()
    spec, fbs_settings = settings('ltv')
    pts = command_points(MODEL, ref, spec, fbs_settings, DT)
    msg = arrays_to_trajectory(0.0, ('motor_1', 'motor_2'), *pts)
    back = trajectory_to_arrays(msg, ('motor_1', 'motor_2')).points
    np.testing.assert_array_equal(back.t, pts.t)
    t, expected = expected_samples(ref, spec, fbs_settings)
    got, _, _ = interpolate(back.t, back.p, back.v, back.a, t_query=t)
    np.testing.assert_allclose(got, expected, rtol=0, atol=SPLINE_ATOL)


def test_r_and_theta_commands_share_their_knots_and_a_constant_channel_stays_constant():
    ref = both_moving()
    _, r, theta = sample_reference(ref, DT)
    phi_c, theta_c = command_splines(MODEL, r, theta, *settings('ltv'), DT)
    np.testing.assert_array_equal(phi_c.t, theta_c.t)
    _, r, theta = sample_reference(one_move((0.22, 0.3), (0.58, 0.3)), DT)
    phi_c, theta_c = command_splines(MODEL, r, theta, *settings('ltv'), DT)
    assert theta_c == 0.3 and hasattr(phi_c, 't')
    pts = command_points(MODEL, one_move((0.22, 0.3), (0.58, 0.3)), *settings('ltv'), DT)
    np.testing.assert_allclose(pts.p.sum(axis=1), 2 * 0.3, rtol=0, atol=1e-15)   # m1 + m2


@pytest.mark.parametrize('make', REFERENCES)
def test_uncompensated_command_is_inverse_kinematics_at_reference_points_and_every_10_ms(make):
    ref = make()
    spec, fbs_settings = settings('none')
    pts = command_points(MODEL, ref, spec, fbs_settings, DT)
    assert np.all(np.min(np.abs(ref.t[:, None] - pts.t[None, :]), axis=1) <= 5e-10)
    grid = np.arange(0.0, ref.t[-1], NONE_POINT_SPACING)
    assert np.all(np.min(np.abs(grid[:, None] - pts.t[None, :]), axis=1) < 1.1e-6)
    assert np.max(np.diff(pts.t)) <= NONE_POINT_SPACING + 1e-9
    t, expected = expected_samples(ref, spec, fbs_settings)
    got, _, _ = interpolate(pts.t, pts.p, pts.v, pts.a, t_query=t)
    np.testing.assert_allclose(got, expected, rtol=0, atol=NONE_ATOL)


def test_uncompensated_velocity_and_acceleration_follow_the_chain_rule():
    # Against finite differences of phi(r(t)) on a fine grid.
    ref = one_move((0.22, 0.0), (0.58, 0.0))
    pts = command_points(MODEL, ref, *settings('none'), DT)
    h = 1e-5
    t = pts.t[1:-1]
    r = [interpolate(ref.t, ref.p, ref.v, ref.a, t_query=t + k * h)[0][:, 0] for k in (-1, 0, 1)]
    phi = [MODEL.half_angle(x) for x in r]
    np.testing.assert_allclose(pts.v[1:-1, 0], (phi[2] - phi[0]) / (2 * h), rtol=0, atol=1e-7)
    np.testing.assert_allclose(pts.a[1:-1, 0], (phi[2] - 2 * phi[1] + phi[0]) / h**2, rtol=0,
                               atol=2e-3)


@pytest.mark.parametrize('controller', ['ltv', 'ltv_coriolis', 'lti', 'zv', 'zvd', 'ei', 'none'])
def test_command_starts_where_the_arm_is_and_ends_at_the_goal_at_rest(controller):
    ref = one_move((0.22, 0.4), (0.58, 0.4))
    pts = command_points(MODEL, ref, *settings(controller), DT)
    np.testing.assert_allclose(pts.p[0], motor_angles(MODEL.half_angle(0.22), 0.4), atol=1e-12)
    np.testing.assert_allclose(pts.p[-1], motor_angles(MODEL.half_angle(0.58), 0.4), atol=1e-12)
    for end in (0, -1):
        np.testing.assert_allclose(pts.v[end], 0.0, atol=1e-9)
        np.testing.assert_allclose(pts.a[end], 0.0, atol=1e-6)


def test_a_reference_standing_still_is_commanded_as_rest():
    t = np.array([0.0, 0.5, 1.0])
    ref = Points(t, np.tile([0.3, 0.2], (3, 1)), np.zeros((3, 2)),
                 np.zeros((3, 2)))
    for controller in ('ltv', 'lti', 'none'):
        pts = command_points(MODEL, ref, *settings(controller), DT)
        np.testing.assert_allclose(pts.p, np.tile(motor_angles(MODEL.half_angle(0.3), 0.2),
                                                  (len(pts.t), 1)), atol=1e-15)
        assert np.all(pts.v == 0) and np.all(pts.a == 0) and pts.t[-1] >= 1.0


@pytest.mark.parametrize('controller', ['ltv', 'none'])
def test_a_reference_leaving_the_workspace_is_refused(controller):
    t = np.array([0.0, 1.0, 1.5])
    ref = Points(t, np.array([[0.3, 0.0], [0.65, 0.0], [0.65, 0.0]]), None,
                 None)
    with pytest.raises(ValueError, match='leaves the workspace'):
        command_points(MODEL, ref, *settings(controller), DT)


def test_a_reference_too_short_for_the_knots_is_refused_saying_what_to_change():
    t = np.array([0.0, 0.004])
    ref = Points(t, np.array([[0.3, 0.0], [0.3001, 0.0]]), None, None)
    with pytest.raises(ValueError, match='knot spacing'):
        command_points(MODEL, ref, *settings('ltv'), DT)


# ---------------------------------------------------------------------- motor limits
@pytest.mark.parametrize('controller', ['ltv', 'ltv_coriolis', 'lti', 'zv', 'zvd', 'ei', 'none'])
@pytest.mark.parametrize('make', REFERENCES)
def test_default_moves_stay_within_the_default_motor_limits(make, controller):
    pts = command_points(MODEL, make(), *settings(controller), DT)
    check_motor_limits(pts, 5.0, 200.0)


def test_command_beyond_the_motor_limits_is_refused_with_the_numbers():
    pts = command_points(MODEL, one_move((0.22, 0.0), (0.58, 0.0)), *settings('ltv'), DT)
    peak_v = np.abs(pts.v).max()
    with pytest.raises(MotorLimitError, match=r'velocity reaches 0\.\d+ rad/s, beyond '
                                              r'motor_max_velocity = 0\.1 rad/s'):
        check_motor_limits(pts, 0.1, 200.0)
    with pytest.raises(MotorLimitError, match=r'acceleration reaches .* beyond '
                                              r'motor_max_acceleration = 1 rad/s\^2'):
        check_motor_limits(pts, 5.0, 1.0)
    check_motor_limits(pts, peak_v, 200.0)     # the peak itself is allowed
    assert issubclass(MotorLimitError, ValueError)


# ---------------------------------------------------------------------- configuration
@pytest.mark.parametrize('changes, match', [
    (dict(controller='pid'), "use one of \\['ltv', 'ltv_coriolis', 'lti', 'zv', 'zvd', 'ei', "
                             "'none'\\]"),
    (dict(lti_pose=0.7), r'outside the workspace \[0.22, 0.58\] m'),
    (dict(lti_pose=math.nan), 'outside the workspace'),
    (dict(degree=6), 'degree 3 to 5'),
    (dict(degree=2), 'degree 3 to 5'),
    (dict(knot_spacing=0.0015), 'two control periods'),
    (dict(knot_spacing=2.0), 'knot_spacing'),
    (dict(discretization='tustin'), 'discretization'),
])
def test_unsafe_compensator_settings_are_refused_with_a_reason(changes, match):
    with pytest.raises(ValueError, match=match):
        settings(**changes)


def test_compensator_settings_build_the_controller():
    spec, fbs_settings = settings('lti', lti_pose=0.3, degree=4, knot_spacing=0.03,
                                  discretization='foh')
    assert spec.key == 'lti300'
    assert (fbs_settings.degree, fbs_settings.knot_spacing, fbs_settings.discretization) == (
        4, 0.03, 'foh')
    assert settings('ltv')[0].key == 'ltv' and settings('none')[0].key == 'none'


# ---------------------------------------------------------------------- identification
def test_default_identification_is_the_shipped_file(repo_root):
    shipped = yaml.safe_load((repo_root / 'config' / 'identified.yaml').read_text())
    model = shipped['/**']['ros__parameters']['model']
    assert default_identification_file().name == 'identified.yaml'
    assert MODEL.radial_stiffness == model['radial_stiffness']
    assert MODEL.radial_damping == model['radial_damping']
    assert MODEL.description == DESCRIPTION


def write_identification(path, k, b):
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'model': {'radial_stiffness': k, 'radial_damping': b}}}}))
    return path


def test_identification_file_sets_k_r_and_b_r_for_the_given_description(tmp_path):
    desc = DESCRIPTION.replace(payload_mass=0.128)
    model = identified_model(desc, write_identification(tmp_path / 'id.yaml', 120.0, 0.9))
    assert (model.radial_stiffness, model.radial_damping) == (120.0, 0.9)
    assert model.description == desc


@pytest.mark.parametrize('k, b', [(0.0, 1.0), (-5.0, 1.0), (150.0, -0.1)])
def test_unphysical_identification_is_refused(tmp_path, k, b):
    with pytest.raises(ConfigError, match='id.yaml: radial_'):
        identified_model(DESCRIPTION, write_identification(tmp_path / 'id.yaml', k, b))


def test_missing_identification_file_is_refused(tmp_path):
    with pytest.raises(ConfigError, match='not found'):
        identified_model(DESCRIPTION, tmp_path / 'nowhere.yaml')


def test_a_goal_planned_again_with_the_same_state_and_limits_is_the_plan_kept():
    args = ((0.22, 0.1), (0.58, 0.4), RADIAL_LIMITS, ANGULAR_LIMITS, 0.5)
    kept = planned_references(*args)
    assert planned_references(*args) is kept        # not planned again
    # what planning it now gives: the theta move, then the r move, their points
    fresh = plan_goal(args[0], args[1])
    assert [m.joint for m, _ in kept] == [m.joint for m in fresh] == ['blade_theta', 'blade_r']
    for (move, points), again in zip(kept, fresh):
        for a, b in zip(points, reference_points(again, 0.5)):
            np.testing.assert_array_equal(a, b)
            assert not a.flags.writeable
    assert planned_references(args[0], args[1], RADIAL_LIMITS, ANGULAR_LIMITS, 0.25) is not kept
    slower = MotionLimits(0.1, 3.0, 100.0)
    assert planned_references(args[0], args[1], slower, ANGULAR_LIMITS, 0.5)[1][1].t[-2] > (
        kept[1][1].t[-2])   # slower r: a longer move


def test_a_plans_bytes_restamped_are_the_message_written_with_that_stamp():
    from builtin_interfaces.msg import Time

    from frogleg_ros.core.messages import REFERENCE_JOINTS, trajectory_bytes
    from frogleg_ros.core.wire import read_joint_trajectory, with_stamp
    args = ((0.22, 0.1), (0.58, 0.4), RADIAL_LIMITS, ANGULAR_LIMITS, 0.5)
    kept = planned_reference_bytes(*args, 'frogleg_base')
    assert planned_reference_bytes(*args, 'frogleg_base') is kept
    assert planned_reference_bytes(*args, 'robot2_base') is not kept
    for planned, (move, (t, p, v, a)) in zip(kept, planned_references(*args)):
        assert planned.move == move and planned.points == len(t)
        # time_from_start of the last two points, as the message has them [ns]
        assert (planned.motion_end_ns, planned.end_ns) == tuple(
            int(x) for x in np.round(t[-2:] * 1e9))
        for sec, nanosec in ((0, 0), (1_797_334_539, 4_000_001), (2**31 - 1, 999_999_999)):
            assert with_stamp(planned.data, sec, nanosec) == trajectory_bytes(
                Time(sec=sec, nanosec=nanosec), REFERENCE_JOINTS, t, p, v, a,
                frame_id='frogleg_base')
        view = read_joint_trajectory(with_stamp(planned.data, 12, 34))
        assert (view.header.stamp.sec, view.header.stamp.nanosec) == (12, 34)
    with pytest.raises(ValueError, match='nanosec in'):
        with_stamp(kept[0].data, 0, 1_000_000_000)
    with pytest.raises(ValueError, match='sec int32'):
        with_stamp(kept[0].data, 2**31, 0)
    with pytest.raises(ValueError, match='not plain little-endian CDR'):
        with_stamp(b'\x00\x00\x00\x00' + kept[0].data[4:], 1, 2)   # big-endian CDR
    with pytest.raises(ValueError, match='not plain little-endian CDR'):
        with_stamp(kept[0].data[:8], 1, 2)   # too short for a stamp


def test_a_goal_that_cannot_be_planned_is_refused_each_time():
    for _ in range(2):
        with pytest.raises(ValueError):
            planned_references((math.inf, 0.0), (0.3, 0.0), RADIAL_LIMITS, ANGULAR_LIMITS, 0.5)


def test_a_part_of_exactly_zero_move_is_skipped_and_a_goal_not_finite_asks_for_metres():
    assert plan_goal((0.0, 0.0), (1e-9, 1e-9)) == []           # |difference| == ZERO_MOVE
    assert [m.joint for m in plan_goal((0.0, 0.0), (2e-9, 2e-9))] == ['blade_theta', 'blade_r']
    with pytest.raises(ValueError, match=r'^goal x=nan, y=0\.0 is not finite; send the blade '
                       'centre in frogleg_base in metres$'):
        goal_to_polar(math.nan, 0.0, DESCRIPTION)
