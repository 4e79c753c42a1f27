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

"""Both sides of every workspace check and every refusal doc/interfaces.md documents.

Each check is probed just inside and just outside its limit, on the r_min side and on the
r_max side, so a check that lost one of its sides fails here. The workspace is
[r_min, r_max] = [0.22, 0.58] m of blade radius; phi = (motor_1 - motor_2)/2 falls as r grows
(the arms close as the blade extends), so the r_min side of a phi check is its upper bound.
"""

import math
import re

import numpy as np
import pytest

from frogleg_ros.compensation.fbs import FBSSettings
from frogleg_ros.compensation.feedforward import (command_points, compensator_settings,
                                                  CONTROLLERS, ControllerSpec)
from frogleg_ros.compensation.motor_limits import check_motor_limits, MotorLimitError
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.points import Points
from frogleg_ros.execution.execution_rules import (lead_in_violation, MAX_LEAD_IN_SPEED,
                                                   MAX_START_AHEAD, MAX_START_JUMP,
                                                   pending_start_refusal, start_state_refusal,
                                                   start_time_refusal, WORKSPACE_MARGIN,
                                                   workspace_phi_limits, workspace_violation)
from frogleg_ros.planning.reference import goal_to_polar

MODEL = FrogLegModel()
D = MODEL.description
R_MIN, R_MAX = D.r_min, D.r_max
INSIDE = 1e-3       # 1 mm inside a limit
OUTSIDE = 2e-3      # 2 mm beyond it


def motor_rest(r: float, duration: float = 0.5) -> Points:
    """A motor command that holds the blade at radius ``r`` (theta = 0)."""
    phi = MODEL.half_angle(r)
    p = np.array([[phi, -phi], [phi, -phi]])
    return Points(np.array([0.0, duration]), p, np.zeros((2, 2)),
                  np.zeros((2, 2)))


def motor_ramp(r0: float, r1: float) -> Points:
    """Motor points along r0 -> r1, linear in r (positions only, linear interpolation)."""
    r = np.linspace(r0, r1, 11)
    phi = MODEL.half_angle(r)
    return Points(np.linspace(0.0, 1.0, 11), np.stack([phi, -phi], 1), None, None)


# ---------------------------------------------------------------------- plant: workspace
def _one_point_arriving_moving(v2: float) -> Points:
    """From rest at r = 0.22 m (phi near its upper limit) to one point at phi = 1.25 rad after
    1 s, arriving with motor_2 at ``v2`` rad/s (found by the property test)."""
    return Points(np.array([1.0]), np.array([[1.0, -1.5]]),
                  np.array([[0.0, v2]]), None)


@pytest.mark.parametrize('v2, refused', [(3.0, True), (0.0, False)])
def test_a_lead_in_that_overshoots_the_workspace_is_a_violation(v2, refused):
    # the command's own point is inside; the cubic lead-in to it with v2 = 3 rad/s swings phi
    # to 1.5607 rad, beyond the limit 1.5479 rad (measured); arriving at rest it stays inside
    phi0 = MODEL.half_angle(R_MIN)
    limits = workspace_phi_limits(MODEL)
    traj = _one_point_arriving_moving(v2)
    assert workspace_violation(traj, limits, MODEL) is None
    state = (np.array([phi0, -phi0]), np.zeros(2), np.zeros(2))
    violation = lead_in_violation(traj, state, limits, MODEL)
    assert (violation is not None) == refused
    if refused:
        assert "the command's lead-in from the motors' state to its first point leaves the " \
            'workspace' in violation


def test_a_lead_in_is_a_quintic_to_the_first_point_s_acceleration():
    # arriving at rest (v = 0) the cubic lead-in stays inside (the case above); with the
    # command's acceleration at its first point (motor_2: 100 rad/s^2) the lead-in is the
    # quintic through it, which swings phi to 0.6565 rad (r = 0.6252 m), beyond the lower
    # limit 0.7195 rad; the refusal names the first 1 ms sample beyond it, 0.446 s in
    # (measured), also in r; at 50 rad/s^2 it stays inside
    phi0 = MODEL.half_angle(R_MIN)
    limits = workspace_phi_limits(MODEL)
    state = (np.array([phi0, -phi0]), np.zeros(2), np.zeros(2))

    def arriving(a2):
        return Points(np.array([1.0, 1.5]), np.array([[1.0, -1.5], [1.0, -1.5]]),
                      np.zeros((2, 2)), np.array([[0.0, a2], [0.0, 0.0]]))

    assert lead_in_violation(arriving(50.0), state, limits, MODEL) is None
    violation = lead_in_violation(arriving(100.0), state, limits, MODEL)
    assert violation is not None
    assert violation.startswith("the command's lead-in from the motors' state to its first "
                                'point leaves the workspace: phi = 0.7172 rad at '
                                'time_from_start 0.446 s (r = 0.6010 m)')


def test_a_lead_in_is_checked_at_the_plant_s_control_period():
    # the overshooting lead-in above (peak between 0 and 1 s): sampled every 1 ms it is
    # refused; with a control period as long as the lead-in only its two ends are samples
    phi0 = MODEL.half_angle(R_MIN)
    limits = workspace_phi_limits(MODEL)
    state = (np.array([phi0, -phi0]), np.zeros(2), np.zeros(2))
    traj = _one_point_arriving_moving(3.0)
    assert lead_in_violation(traj, state, limits, MODEL, dt=0.001) is not None
    assert lead_in_violation(traj, state, limits, MODEL, dt=1.0) is None


@pytest.mark.parametrize('t, v2, found', [
    ((2.0, 2.01, 2.02), -50.0, 'phi = 1.5589 rad at time_from_start 2.012 s'),
    ((2.0, 52.0, 102.0), -0.002, 'phi = 1.5490 rad at time_from_start 66.706 s')],
    ids=['dense', 'per-segment'])
def test_an_overshoot_in_a_later_segment_of_a_late_starting_command_is_caught(t, v2, found):
    # three points 5 mrad inside the upper phi limit, at rest but the last, which arrives at
    # v2: the cubic Hermite of the second segment rises |v2| T 4/27 above the points (T its
    # length: 74 and 15 mrad), beyond the limit; the first segment is constant. A 20 ms
    # command is checked every 1 ms from t[0] = 2 s, a 100 s one at 16 points per segment;
    # both find it (measured: where ``found`` says)
    low, high = limits = workspace_phi_limits(MODEL)
    phi = high - 0.005
    traj = Points(np.array(t), np.array([[phi, -phi]] * 3),
                  np.array([[0.0, 0.0], [0.0, 0.0], [v2, -v2]]), None)
    assert all(low < (p[0] - p[1]) / 2 < high for p in traj.p)
    message = workspace_violation(traj, limits, MODEL)
    assert message is not None and found in message


def test_a_command_starting_at_its_first_point_has_no_lead_in_to_check():
    traj = Points(np.array([0.0, 1.0]), np.array([[3.0, -3.0], [1.0, -1.0]]),
                  None, None)
    assert lead_in_violation(traj, (np.zeros(2), np.zeros(2), np.zeros(2)),
                             workspace_phi_limits(MODEL)) is None


@pytest.mark.parametrize('r, side', [
    (R_MIN - WORKSPACE_MARGIN - OUTSIDE, 'r_min'),
    (R_MAX + WORKSPACE_MARGIN + OUTSIDE, 'r_max'),
])
def test_a_command_beyond_either_end_of_the_workspace_margin_is_a_violation(r, side):
    message = workspace_violation(motor_rest(r), workspace_phi_limits(MODEL), MODEL)
    assert message is not None, side
    assert message.startswith('the command leaves the workspace: phi = ')
    assert f'rad at time_from_start 0.000 s (r = {r:.4f} m), outside [' in message
    assert message.endswith(f'(phi = (motor_1 - motor_2)/2); keep r in [{R_MIN:g}, '
                            f'{R_MAX:g}] m')


@pytest.mark.parametrize('r', [R_MIN - WORKSPACE_MARGIN + INSIDE, R_MIN, R_MAX,
                               R_MAX + WORKSPACE_MARGIN - INSIDE])
def test_a_command_inside_the_workspace_margin_at_either_end_passes(r):
    assert workspace_violation(motor_rest(r), workspace_phi_limits(MODEL), MODEL) is None


@pytest.mark.parametrize('r0, r1', [(0.40, R_MIN - WORKSPACE_MARGIN - OUTSIDE),
                                    (0.40, R_MAX + WORKSPACE_MARGIN + OUTSIDE)])
def test_a_command_that_ends_beyond_either_end_is_caught_at_its_last_point(r0, r1):
    message = workspace_violation(motor_ramp(r0, r1), workspace_phi_limits(MODEL), MODEL)
    assert message is not None and 'time_from_start 1.000 s' in message


def test_the_violation_is_stated_in_phi_without_a_model():
    message = workspace_violation(motor_rest(R_MIN - 0.05), workspace_phi_limits(MODEL))
    assert message is not None and 'r =' not in message and 'phi = ' in message
    low, high = workspace_phi_limits(MODEL)
    assert message.endswith(f'outside [{low:.4f}, {high:.4f}] rad (phi = (motor_1 - '
                            'motor_2)/2)')


# ---------------------------------------------------------------------- goals
@pytest.mark.parametrize('r', [R_MIN - OUTSIDE, R_MAX + OUTSIDE])
def test_a_goal_beyond_either_end_of_the_workspace_is_refused(r):
    with pytest.raises(ValueError, match=r'outside the workspace \[0.22, 0.58\] m'):
        goal_to_polar(r * math.cos(0.7), r * math.sin(0.7), D)


@pytest.mark.parametrize('r', [R_MIN, R_MIN + INSIDE, R_MAX - INSIDE, R_MAX])
def test_a_goal_inside_the_workspace_at_either_end_is_accepted(r):
    got_r, theta = goal_to_polar(r * math.cos(-2.0), r * math.sin(-2.0), D)
    assert got_r == pytest.approx(r, abs=1e-12) and theta == pytest.approx(-2.0, abs=1e-12)


# ---------------------------------------------------------------------- references
def reference(r0: float, r1: float) -> Points:
    """A reference from r0 to r1 in 0.5 s (quintic, at rest at both ends), theta = 0."""
    p = np.array([[r0, 0.0], [r1, 0.0]])
    return Points(np.array([0.0, 0.5]), p, np.zeros((2, 2)), np.zeros((2, 2)))


@pytest.mark.parametrize('controller', ['ltv', 'none'])
@pytest.mark.parametrize('r1', [R_MIN - OUTSIDE, R_MAX + OUTSIDE])
def test_a_reference_leaving_either_end_of_the_workspace_is_refused(controller, r1):
    with pytest.raises(ValueError, match='leaves the workspace'):
        command_points(MODEL, reference(0.40, r1), ControllerSpec(controller), FBSSettings(),
                       0.001)


@pytest.mark.parametrize('r1', [R_MIN, R_MAX])
def test_a_reference_to_either_end_of_the_workspace_is_commanded(r1):
    points = command_points(MODEL, reference(0.40, r1), ControllerSpec('none'), FBSSettings(),
                            0.001)
    phi = 0.5 * (points.p[-1, 0] - points.p[-1, 1])
    assert float(MODEL.radial_position(phi)) == pytest.approx(r1, abs=1e-9)


@pytest.mark.parametrize('r', [R_MIN - OUTSIDE, R_MAX + OUTSIDE])
def test_a_reference_standing_still_outside_the_workspace_is_refused(r):
    with pytest.raises(ValueError, match='leaves the workspace'):
        command_points(MODEL, reference(r, r), ControllerSpec('ltv'), FBSSettings(), 0.001)


# ---------------------------------------------------------------------- motor limits
def points(v: float, a: float) -> Points:
    t = np.array([0.0, 1.0])
    return Points(t, np.zeros((2, 2)), np.array([[0.0, 0.0], [0.0, -v]]),
                  np.array([[0.0, 0.0], [0.0, -a]]))


@pytest.mark.parametrize('v, a, what', [(5.01, 0.0, 'velocity'), (0.0, 200.5, 'acceleration')])
def test_a_command_beyond_a_motor_limit_is_refused_naming_the_motor_and_limit(v, a, what):
    with pytest.raises(MotorLimitError, match=f'motor_2 {what} reaches .* beyond '
                       f'motor_max_{what}'):
        check_motor_limits(points(v, a), 5.0, 200.0)


def test_a_command_exactly_at_the_motor_limits_passes():
    check_motor_limits(points(5.0, 200.0), 5.0, 200.0)


def test_non_finite_motor_rates_are_refused():
    with pytest.raises(MotorLimitError):
        check_motor_limits(points(math.nan, 0.0), 5.0, 200.0)


# ---------------------------------------------------------------------- compensator settings
def settings(**changes):
    values = dict(controller='ltv', lti_pose=0.40, degree=5, knot_spacing=0.02,
                  discretization='zoh', dt=0.001)
    values.update(changes)
    return compensator_settings(MODEL, **values)


@pytest.mark.parametrize('lti_pose', [R_MIN - OUTSIDE, R_MAX + OUTSIDE, math.nan])
def test_an_lti_pose_beyond_either_end_of_the_workspace_is_refused(lti_pose):
    with pytest.raises(ValueError, match='lti_pose .* outside the workspace'):
        settings(controller='lti', lti_pose=lti_pose)


@pytest.mark.parametrize('lti_pose', [R_MIN, R_MAX])
def test_an_lti_pose_at_either_end_of_the_workspace_is_accepted(lti_pose):
    spec, _ = settings(controller='lti', lti_pose=lti_pose)
    assert spec.key == f'lti{lti_pose * 1e3:.0f}'


@pytest.mark.parametrize('degree, ok', [(2, False), (3, True), (5, True), (6, False)])
def test_the_degree_is_accepted_from_3_to_5_only(degree, ok):
    if ok:
        assert settings(degree=degree)[1].degree == degree
    else:
        with pytest.raises(ValueError, match='degree'):
            settings(degree=degree)


@pytest.mark.parametrize('dt', [0.001, 0.002])
def test_knots_finer_than_two_control_periods_are_refused(dt):
    assert settings(knot_spacing=2 * dt, dt=dt)[1].knot_spacing == 2 * dt
    with pytest.raises(ValueError, match=f'finer than two control periods \\({2 * dt:g} s\\)'):
        settings(knot_spacing=2 * dt * 0.99, dt=dt)


def test_an_unknown_controller_is_refused_with_the_choices():
    with pytest.raises(ValueError, match=re.escape(f'use one of {list(CONTROLLERS)}')):
        settings(controller='pid')
    assert {'ltv', 'ltv_coriolis', 'lti', 'zv', 'zvd', 'ei', 'none'} == set(CONTROLLERS)


def test_both_motor_limits_beyond_are_refused_together_naming_each_motor():
    t = np.array([0.0, 1.0])
    pts = Points(t, np.zeros((2, 2)), np.array([[0.0, 0.0], [-6.0, 1.0]]),
                 np.array([[0.0, 0.0], [3.0, 250.0]]))
    with pytest.raises(MotorLimitError) as refusal:
        check_motor_limits(pts, 5.0, 200.0)
    assert str(refusal.value) == (
        'motor_1 velocity reaches 6 rad/s, beyond motor_max_velocity = 5 rad/s; '
        'motor_2 acceleration reaches 250 rad/s^2, beyond motor_max_acceleration = '
        '200 rad/s^2; slow the move down (trajectory_generator limits) or use a coarser '
        'knot_spacing')


# ---------------------------------------------------------------------- plant start rules
PHI0 = MODEL.half_angle(0.22)
HELD = np.array([PHI0, -PHI0])


@pytest.mark.parametrize('gap, lead_in, refused', [
    (MAX_START_JUMP * 0.99, 0.0, False),                # within the start tolerance: a jump
    (MAX_START_JUMP * 1.01, 0.0, True),                 # beyond it with no lead-in
    (0.1, 0.1 / (MAX_LEAD_IN_SPEED * 1.01), True),      # a lead-in just faster than 5 rad/s
    (0.1, 0.1 / (MAX_LEAD_IN_SPEED * 0.99), False),     # just slower
])
def test_the_start_state_rule_on_both_sides_of_each_limit(gap, lead_in, refused):
    first = HELD + np.array([0.0, -gap])
    refusal = start_state_refusal(first, HELD, lead_in)
    assert (refusal is not None) == refused
    if refused:
        assert refusal == (f'its first point is {gap:.4f} rad from the motor angles at its '
                           f'start (at most 0.01 rad, or a lead-in slower than 5 rad/s): it '
                           'was planned for an arm that is elsewhere; plan from where the arm '
                           'is')


@pytest.mark.parametrize('short, fraction', [(0.012, 0.5), (0.007, 0.25), (0.004, 0.0)])
def test_the_workspace_margin_shrinks_to_what_an_arm_with_little_spare_reach_reaches(
        short, fraction):
    # this arm reaches 0.7494 m (straight): with r_max `short` below that, the 20 mm margin
    # beyond r_max is shrunk to the first of 20, 10, 5 and 0 mm it reaches
    from frogleg_ros.core.robot_description import RobotDescription
    model = FrogLegModel(RobotDescription(r_max=round(0.74936 - short, 4)))
    low, high = workspace_phi_limits(model)
    r_max = model.description.r_max
    assert low == float(model.half_angle(r_max + fraction * WORKSPACE_MARGIN))
    assert high == workspace_phi_limits(MODEL)[1]


def test_a_jump_of_exactly_001_rad_or_a_lead_in_of_exactly_5_rad_per_s_is_accepted():
    # the bounds belong to what is accepted ("at most"); exact in binary floating point
    held = np.zeros(2)
    assert start_state_refusal(np.array([0.0, MAX_START_JUMP]), held, 0.0) is None
    assert start_state_refusal(np.array([0.0, 0.625]), held, 0.125) is None   # 5.0 rad/s
    assert start_state_refusal(np.array([0.0, 0.625]), held, 0.1249) is not None


@pytest.mark.parametrize('ahead, refused', [(MAX_START_AHEAD, False),
                                            (MAX_START_AHEAD + 1.0, True)])
def test_a_command_starting_over_an_hour_ahead_of_the_plant_clock_is_refused(ahead, refused):
    refusal = start_time_refusal(10.0 + ahead, 10.0, '1234.000000000', 1234.5)
    assert (refusal is not None) == refused
    if refused:
        assert refusal == ("header.stamp 1234.000000000 s is 3601 s ahead of the plant clock "
                           "(1234.500 s): does the sender use the plant's clock "
                           "(use_sim_time:=true with a fast-mode plant)?")


@pytest.mark.parametrize('scale, found', [
    (1.0, 'phi = 0.7195 rad at time_from_start 1.002 s'),     # dense: the first 1 ms beyond
    (10.0, 'phi = 0.7192 rad at time_from_start 10.093 s')],  # sparse: the dip's bottom
    ids=['dense', 'per-segment'])
def test_a_command_that_dips_out_between_its_points_is_refused(scale, found):
    # found by hypothesis (test_validators_property): a point 0.18 mrad inside the r_max + 20
    # mm limit with a phi velocity of -0.125 rad/s dips 0.40 mrad beyond it for ~15 ms after
    # it (cubic segment to a point 0.5 s later). The sparse check (16 samples per segment,
    # 30 ms apart there) stepped over it and the plant executed it: the segments' turning
    # points of phi are checked too. At 6.5 s the command is now checked every 1 ms; ten times
    # slower (65 s, 65,000 periods) it is checked per segment, and the turning point finds it
    low, high = workspace_phi_limits(MODEL)
    t = scale * np.array([0.0, 1.0, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5])
    p = np.array([[1.0, -1.0], [0.708984375, -0.73046875], [1.0, -1.5]] + [[1.0, -1.0]] * 5)
    v = np.zeros_like(p)
    v[1] = [0.0, 0.25 / scale]
    traj = Points(t, p, v, None)
    assert 0.5 * (p[1, 0] - p[1, 1]) - low == pytest.approx(1.79e-4, abs=1e-6)  # points inside
    reason = workspace_violation(traj, (low, high), MODEL)
    assert reason is not None and 'leaves the workspace' in reason
    assert found in reason


@pytest.mark.parametrize('gap, refused', [(0.0099, False), (0.0101, True)])
def test_a_command_leaving_the_motors_away_from_a_pending_ones_first_point(gap, refused):
    from frogleg_ros.core.interpolation import JointSpline
    # the new command holds 1.4 rad, then moves `gap` away over 0.2 s; the pending one takes
    # over 0.5 s after its start, from the first point (1.4, -1.4) with no lead-in
    t = np.array([0.0, 0.1, 0.3])
    p = np.array([[1.4, -1.4], [1.4, -1.4], [1.4 - gap, -1.4 + gap]])
    traj = Points(t, p, None, None)
    spline = JointSpline(t, p)
    text = pending_start_refusal(traj, spline, 10.0, 10.5, np.array([1.4, -1.4]), 0.0,
                                 '12.000000000')
    assert (text is not None) == refused
    if refused:
        assert text == (f'it would leave the motors {gap:.4f} rad from the first point of the '
                        'command stamped 12.000000000 s, which takes over 0.500 s after its '
                        f'start (at most {MAX_START_JUMP:g} rad): that command would jump; end '
                        'this one where the pending one starts, or stamp it after the pending '
                        'one ends')
    # taking over during the hold (0.05 s in), or during its lead-in: where the motors are then
    assert pending_start_refusal(traj, spline, 10.0, 10.05, np.array([1.4, -1.4]), 0.0,
                                 '12.0') is None
    late = Points(t + 0.2, p, None, None)
    assert pending_start_refusal(late, JointSpline(t + 0.2, p), 10.0, 10.1,
                                 np.array([1.4, -1.4]), 0.0, '12.0') is None
    # during a lead-in the motors head for the first point, not past it: a command whose next
    # point is elsewhere still leaves them at the first one then
    ahead = Points(np.array([0.2, 0.5]), np.array([[1.4, -1.4], [1.3, -1.3]]),
                   None, None)
    assert pending_start_refusal(ahead, JointSpline(ahead.t, ahead.p), 10.0, 10.1,
                                 np.array([1.4, -1.4]), 0.0, '12.0') is None
    # a pending first point reached by a slow lead-in is no jump
    assert pending_start_refusal(traj, spline, 10.0, 10.5, np.array([1.4, -1.4]), 1.0,
                                 '12.0') is None
