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

"""The rules of frogleg_ros.planning.arm_state: measured pose, rest, plan against the arm,
re-sync."""

from __future__ import annotations

import math

import numpy as np
import pytest

from frogleg_ros.core.model import FrogLegModel, motor_angles
from frogleg_ros.planning.arm_state import (arm_state, blade_pose, Goal, PlannedReference, Planner,
                                            RestDetector, SyncRules)

MODEL = FrogLegModel()
MS = 1_000_000
S = 1_000_000_000
NAMES = ['motor_1', 'motor_2', 'retainer_1', 'retainer_2']


def motors(r: float, theta: float = 0.0) -> list[float]:
    q = motor_angles(MODEL.half_angle(r), theta)
    return [float(q[0]), float(q[1])]


def sample(r, theta=0.0, t_ns=0, speed=0.0, received_ns=None):
    q = motors(r, theta)
    return arm_state(NAMES, q + q, [speed, -speed, 0.0, 0.0], t_ns,
                     t_ns if received_ns is None else received_ns)


def feed(planner: Planner, r, theta=0.0, t0=0, t1=100 * MS, speed=0.0, step=10 * MS):
    """Samples every ``step`` from t0 to t1 (stamps = arrival times)."""
    for t in range(t0, t1 + 1, step):
        planner.observe(sample(r, theta, t, speed))


def ref(start_ns, r0, r1, motion=1 * S, settle=S // 2, theta=0.0, goal=None):
    return PlannedReference(start_ns, start_ns + motion, start_ns + motion + settle,
                            (r0, theta), (r1, theta), goal=goal)


def goal(r: float, k: int = 0) -> Goal:
    return Goal(r, 0.0, r, 0.0, k)


# ---------------------------------------------------------------------- the measured pose
@pytest.mark.parametrize('r, theta', [(0.22, 0.0), (0.4, 1.2), (0.58, -2.5)])
def test_blade_pose_is_eq3_and_the_kinematics(r, theta):
    state = sample(r, theta)
    got = blade_pose(MODEL, state.motors)
    np.testing.assert_allclose(got, (r, theta), rtol=0, atol=1e-12)


def test_arm_state_reads_the_motors_by_name_in_any_order():
    q = motors(0.3, 0.2)
    state = arm_state(['retainer_1', 'motor_2', 'motor_1'], [9.0, q[1], q[0]],
                      [0.0, -0.004, 0.003], 5, 7)
    assert state.motors == (q[0], q[1]) and state.speed == 0.004
    assert (state.stamp_ns, state.received_ns) == (5, 7)


@pytest.mark.parametrize('names, positions, velocities, reason', [
    (['motor_1'], [0.1], [], r"needs \['motor_1', 'motor_2'\]"),
    (['motor_1', 'motor_2'], [0.1], [], '1 positions for 2 names'),
    (['motor_1', 'motor_2'], [math.nan, 0.1], [], 'not finite'),
])
def test_arm_state_refuses_what_names_no_motor_angles(names, positions, velocities, reason):
    with pytest.raises(ValueError, match=reason):
        arm_state(names, positions, velocities, 0, 0)


def test_without_velocities_the_speed_is_unknown_and_never_at_rest():
    state = arm_state(['motor_1', 'motor_2'], motors(0.3), [], 0, 0)
    assert state.speed == math.inf
    rest = RestDetector(SyncRules())
    rest.update(state)
    assert not rest.at_rest


def test_blade_pose_beyond_reach_is_an_error():
    with pytest.raises(ValueError, match="beyond the arm's reach"):
        blade_pose(MODEL, (-1.5708, 1.5708))   # phi = -pi/2: no linkage


# ---------------------------------------------------------------------- rest
def test_rest_needs_rest_time_below_rest_velocity_or_since_the_first_sample():
    rules = SyncRules(rest_velocity=1e-3, rest_time=0.05)
    rest = RestDetector(rules)
    rest.update(sample(0.3, t_ns=0))
    assert rest.at_rest                        # a plant that starts at rest counts at once
    rest.update(sample(0.3, t_ns=10 * MS, speed=0.01))
    assert not rest.at_rest
    for t in (20, 40, 59):
        rest.update(sample(0.3, t_ns=t * MS, speed=5e-4))
        assert not rest.at_rest, t
    rest.update(sample(0.3, t_ns=70 * MS))
    assert rest.at_rest and rest.rest_for_ns() == 50 * MS


def test_rest_starts_over_when_the_arm_clock_goes_back():
    rest = RestDetector(SyncRules())
    rest.update(sample(0.3, t_ns=100 * S, speed=0.1))
    assert not rest.at_rest
    rest.update(sample(0.22, t_ns=1 * MS))     # a restarted fast-mode plant
    assert rest.at_rest


@pytest.mark.parametrize('field', ['rest_velocity', 'rest_time', 'state_timeout',
                                   'position_tolerance', 'angle_tolerance', 'lost_after'])
@pytest.mark.parametrize('value', [0.0, -1.0, math.nan, math.inf])
def test_rules_must_be_finite_and_positive(field, value):
    with pytest.raises(ValueError, match=field):
        SyncRules(**{field: value})


# ---------------------------------------------------------------------- the decision
def test_no_state_or_a_stale_one_makes_a_goal_wait():
    planner = Planner(MODEL, SyncRules(state_timeout=0.5))
    d = planner.decide(1, 0)   # ROS time 1 ns: started (0 is the clock test below)
    assert d.start is None and 'no joint_states' in d.reason
    feed(planner, 0.3)
    assert planner.decide(100 * MS, 600 * MS).start is not None
    d = planner.decide(100 * MS, 601 * MS)
    assert d.start is None and 'arrived 0.50 s ago' in d.reason


def test_at_rest_with_no_plan_the_goal_starts_where_the_arm_is():
    planner = Planner(MODEL, SyncRules())
    feed(planner, 0.41, 0.3)
    d = planner.decide(100 * MS, 100 * MS)
    np.testing.assert_allclose(d.start, (0.41, 0.3), atol=1e-12)
    assert d.resync is None and d.not_before_ns is None


def test_moving_with_nothing_of_ours_pending_waits():
    planner = Planner(MODEL, SyncRules())
    feed(planner, 0.41, speed=0.2)
    d = planner.decide(100 * MS, 100 * MS)
    assert d.start is None and 'the arm is moving' in d.reason


def test_a_plan_that_agrees_within_tolerance_is_kept_exactly():
    planner = Planner(MODEL, SyncRules(position_tolerance=1e-5))
    planner.published(ref(0, 0.22, 0.40))
    feed(planner, 0.40 + 9e-6, t0=2 * S, t1=2 * S + 100 * MS)
    d = planner.decide(2 * S + 100 * MS, 2 * S + 100 * MS)
    assert d.start == (0.40, 0.0) and d.resync is None      # the plan's end, not rounded


def test_at_rest_elsewhere_after_the_plan_ended_is_a_resync():
    planner = Planner(MODEL, SyncRules(position_tolerance=1e-5))
    planner.published(ref(0, 0.22, 0.40))
    feed(planner, 0.40 + 11e-6, t0=2 * S, t1=2 * S + 100 * MS)
    d = planner.decide(2 * S + 100 * MS, 2 * S + 100 * MS)
    np.testing.assert_allclose(d.start, (0.40 + 11e-6, 0.0), atol=1e-12)
    assert '+0.011 mm in r' in d.resync and 're-synchronised' in d.resync
    # the plan now follows the arm: the next decision agrees with it
    assert planner.decide(2 * S + 100 * MS, 2 * S + 100 * MS).resync is None


def test_a_goal_while_a_reference_moves_the_arm_is_queued_after_it():
    planner = Planner(MODEL, SyncRules())
    planner.published(ref(0, 0.22, 0.40))
    planner.published(ref(1500 * MS, 0.40, 0.30))
    feed(planner, 0.33, t0=100 * MS, t1=400 * MS, speed=0.3)      # moving
    d = planner.decide(400 * MS, 400 * MS)
    assert d.start == (0.30, 0.0) and d.not_before_ns == 3 * S and d.resync is None


def test_at_rest_where_the_next_reference_starts_is_queued_after_it():
    planner = Planner(MODEL, SyncRules())
    planner.published(ref(500 * MS, 0.22, 0.40))
    feed(planner, 0.22, t1=300 * MS)
    d = planner.decide(300 * MS, 300 * MS)
    assert d.start == (0.40, 0.0) and d.not_before_ns == 2 * S


def test_at_rest_elsewhere_than_the_next_reference_starts_drops_the_plan():
    planner = Planner(MODEL, SyncRules())
    planner.published(ref(500 * MS, 0.22, 0.40))
    feed(planner, 0.30, t1=300 * MS)           # a plant restarted somewhere else
    d = planner.decide(300 * MS, 300 * MS)
    np.testing.assert_allclose(d.start, (0.30, 0.0), atol=1e-12)
    assert 'from where the next reference starts' in d.resync and d.not_before_ns is None
    assert planner.references == []


def test_at_rest_for_lost_after_while_a_reference_should_move_it_drops_it_and_the_rest():
    planner = Planner(MODEL, SyncRules(lost_after=0.2))
    planner.published(ref(0, 0.22, 0.40))
    planner.published(ref(1500 * MS, 0.40, 0.30))
    feed(planner, 0.22, t1=190 * MS)
    assert planner.decide(190 * MS, 190 * MS).not_before_ns == 3 * S    # not yet
    feed(planner, 0.22, t0=200 * MS, t1=210 * MS)
    d = planner.decide(210 * MS, 210 * MS)
    assert 'should be moving it' in d.resync and planner.references == []
    np.testing.assert_allclose(d.start, (0.22, 0.0), atol=1e-12)


def test_at_rest_elsewhere_in_the_settle_tail_drops_the_plan():
    planner = Planner(MODEL, SyncRules())
    planner.published(ref(0, 0.22, 0.40))
    feed(planner, 0.25, t0=1100 * MS, t1=1200 * MS)
    d = planner.decide(1200 * MS, 1200 * MS)
    assert 'from where the executing reference ends' in d.resync


def test_a_refusal_drops_that_reference_and_the_later_ones():
    planner = Planner(MODEL, SyncRules())
    a, b, c = ref(0, 0.22, 0.40), ref(1500 * MS, 0.40, 0.30), ref(3 * S, 0.30, 0.5)
    for r in (a, b, c):
        planner.published(r)
    assert planner.refused(12345) is None and len(planner.references) == 3
    text = planner.refused(b.stamp_ns)
    assert 'refused downstream' in text and 'the 1 after it' in text
    assert planner.references == [a]
    assert planner.end_state == (0.40, 0.0) and planner.end_ns == a.end_ns
    assert planner.refused(a.stamp_ns) and planner.end_state == (0.22, 0.0)
    assert planner.end_ns is None


def test_a_refusal_keeps_the_goals_it_dropped_each_once_in_order():
    planner = Planner(MODEL, SyncRules())
    ga, gb = goal(0.40, 1), goal(0.30, 2)
    # gb is planned as two references (a theta move, then an r move): one goal
    refs = [ref(0, 0.22, 0.40, goal=ga), ref(1500 * MS, 0.40, 0.40, goal=gb),
            ref(3 * S, 0.40, 0.30, goal=gb)]
    for r in refs:
        planner.published(r)
    planner.refused(refs[0].stamp_ns)
    assert planner.take_dropped() == [ga, gb]
    assert planner.take_dropped() == []       # taken once


def test_lost_while_it_should_move_keeps_the_goals_for_a_new_plan():
    planner = Planner(MODEL, SyncRules())
    feed(planner, 0.22, t1=50 * MS)
    ga, gb = goal(0.40, 1), goal(0.30, 2)
    planner.published(ref(100 * MS, 0.22, 0.40, goal=ga))
    planner.published(ref(1600 * MS, 0.40, 0.30, goal=gb))
    feed(planner, 0.22, t0=60 * MS, t1=400 * MS)   # at rest while the first should move
    d = planner.decide(400 * MS, 400 * MS)
    assert 'should be moving it' in d.resync and d.start == pytest.approx((0.22, 0.0))
    assert planner.take_dropped() == [ga, gb]


def test_an_unconfirmed_reference_is_not_judged_lost_by_the_arm_at_rest():
    # nobody has spoken of it: its command may be late (shifted on arrival), so only the
    # delivery timeout may drop it; once confirmed, lost_after does
    for unconfirmed, dropped in ((frozenset(), True), ({100 * MS}, False)):
        planner = Planner(MODEL, SyncRules())
        feed(planner, 0.22, t1=50 * MS)
        planner.published(ref(100 * MS, 0.22, 0.40, goal=goal(0.40)))
        feed(planner, 0.22, t0=60 * MS, t1=400 * MS)
        d = planner.decide(400 * MS, 400 * MS, unconfirmed)
        assert (d.resync is not None) == dropped
        assert len(planner.references) == (0 if dropped else 1)


def test_references_ended_without_the_arm_are_dropped_from_the_last_one_it_reached():
    planner = Planner(MODEL, SyncRules())
    feed(planner, 0.22, t1=50 * MS)
    ga, gb, gc = goal(0.40, 1), goal(0.30, 2), goal(0.50, 3)
    refs = [ref(100 * MS, 0.22, 0.40, goal=ga), ref(1600 * MS, 0.40, 0.30, goal=gb),
            ref(3100 * MS, 0.30, 0.50, goal=gc)]
    for r in refs:
        planner.published(r)
    # the arm took the first and then nothing (none confirmed): at rest at 0.40 after all
    # three ended
    feed(planner, 0.40, t0=4700 * MS, t1=4800 * MS)
    d = planner.decide(4800 * MS, 4800 * MS, {r.stamp_ns for r in refs})
    assert 'from where the last reference ends' in d.resync
    assert planner.take_dropped() == [gb, gc]
    # at rest where the plan ends: nothing is dropped
    planner.published(ref(5 * S, 0.40, 0.45, goal=gb))
    feed(planner, 0.45, t0=6600 * MS, t1=6700 * MS)
    assert planner.decide(6700 * MS, 6700 * MS, {5 * S}).resync is None
    assert planner.take_dropped() == [] and planner.ended == []


def test_a_confirmed_reference_that_ended_is_not_dropped_when_the_arm_is_elsewhere():
    # the plant said it ran it, and then restarted elsewhere: a re-sync, but the goal was
    # reached, and is not planned again
    planner = Planner(MODEL, SyncRules())
    feed(planner, 0.22, t1=50 * MS)
    planner.published(ref(100 * MS, 0.22, 0.40, goal=goal(0.40, 1)))
    feed(planner, 0.22, t0=4700 * MS, t1=4800 * MS)
    d = planner.decide(4800 * MS, 4800 * MS, frozenset())
    assert 'from where the last reference ends' in d.resync
    assert planner.take_dropped() == []


def test_a_goal_queued_behind_an_unconfirmed_reference_waits_for_its_word():
    planner = Planner(MODEL, SyncRules())
    feed(planner, 0.22, t1=50 * MS)
    a = ref(100 * MS, 0.22, 0.40)
    planner.published(a)
    d = planner.decide(60 * MS, 60 * MS, {a.stamp_ns})
    assert d.start is None and d.confirming and 'word on the reference' in d.reason
    d = planner.decide(60 * MS, 60 * MS, frozenset())
    assert d.start == (0.40, 0.0) and d.not_before_ns == a.end_ns and not d.confirming


@pytest.mark.parametrize('r, speed, t_ns, running', [
    (0.30, 0.2, 200 * MS, True),     # moving, between start and end, after the start
    (0.30, 0.0, 200 * MS, False),    # at rest: not the move running
    (0.50, 0.2, 200 * MS, False),    # beyond the reference's end
    (0.30, 0.2, 50 * MS, False),     # before the reference starts
])
def test_joint_states_confirm_a_reference_whose_move_they_show_running(
        r, speed, t_ns, running):
    planner = Planner(MODEL, SyncRules())
    a = ref(100 * MS, 0.22, 0.40)
    planner.published(a)
    got = planner.running(sample(r, t_ns=t_ns, speed=speed), {a.stamp_ns})
    assert got == (a.stamp_ns if running else None)
    assert planner.running(sample(r, t_ns=t_ns, speed=speed), set()) is None


def test_the_clock_going_back_drops_the_plan():
    planner = Planner(MODEL, SyncRules())
    assert planner.observe_time(50 * S) is None
    planner.published(ref(50 * S, 0.22, 0.40))
    assert planner.observe_time(51 * S) is None
    text = planner.observe_time(2 * S)
    assert 'clock went back 49.000 s' in text and planner.references == []
    assert planner.end_ns is None


# ---------------------------------------------------------------------- a late command
def test_a_command_started_late_moves_its_reference_and_the_plans_end():
    # the failure this guards (CI, a realtime plant): the first command reached the plant 0.9 s
    # after its stamp and was started on arrival; the next goal was queued at the unshifted end,
    # so its command started while the arm was still moving and the plant refused it
    planner = Planner(MODEL, SyncRules(lost_after=0.2))
    a = ref(1 * S, 0.22, 0.40)
    planner.published(a)
    assert planner.executed(a.stamp_ns, a.stamp_ns) is None      # on time: nothing moves
    assert planner.executed(12345, 5 * S) is None                 # none of ours
    text = planner.executed(a.stamp_ns, a.stamp_ns + 900 * MS)
    assert 'runs 0.900 s late' in text and 'plan ends at 3.400000000 s' in text
    (moved,) = planner.references
    assert (moved.stamp_ns, moved.start_ns) == (1 * S, 1900 * MS)
    assert (moved.motion_end_ns, moved.end_ns) == (2900 * MS, 3400 * MS)
    assert planner.end_ns == 3400 * MS
    # the arm still at rest 0.3 s after the stamp is not taken as lost (lost_after 0.2 s):
    # its command starts at 1.9 s
    feed(planner, 0.22, t0=1000 * MS, t1=1300 * MS)
    d = planner.decide(1300 * MS, 1300 * MS)
    assert d.resync is None and d.start == (0.40, 0.0) and d.not_before_ns == 3400 * MS
    # the next goal, queued while the arm moves, starts where the late command really ends
    feed(planner, 0.30, t0=2000 * MS, t1=2100 * MS, speed=0.3)
    d = planner.decide(2100 * MS, 2100 * MS)
    assert d.start == (0.40, 0.0) and d.not_before_ns == 3400 * MS
    # a second report adds nothing; an earlier start is not a shift
    assert planner.executed(a.stamp_ns, 1900 * MS) is None
    assert planner.executed(a.stamp_ns, 1 * S) is None and planner.end_ns == 3400 * MS


def test_a_late_command_before_others_keeps_the_plans_end_and_their_stamps():
    planner = Planner(MODEL, SyncRules())
    a, b = ref(0, 0.22, 0.40), ref(1500 * MS, 0.40, 0.30)
    planner.published(a)
    planner.published(b)
    assert planner.executed(a.stamp_ns, 300 * MS)
    assert planner.references[0].end_ns == 1800 * MS and planner.references[1] == b
    assert planner.end_ns == b.end_ns
    # at rest 0.25 s after the shifted start of a: lost (lost_after 0.2 s), with b after it
    feed(planner, 0.22, t0=300 * MS, t1=550 * MS)
    d = planner.decide(550 * MS, 550 * MS)
    assert 'should be moving it' in d.resync and planner.references == []


def test_before_the_clock_has_started_a_goal_waits_and_the_plan_stays():
    # seen in CI: a trajectory_generator restarted under use_sim_time planned before its first
    # /clock message and stamped the reference 0.2 s, 18 s before the plant's present
    planner = Planner(MODEL, SyncRules())
    feed(planner, 0.30, t1=100 * MS)
    d = planner.decide(0, 100 * MS)
    assert d.start is None and 'ROS clock has not started' in d.reason
    assert planner.observe_time(50 * S) is None
    assert planner.observe_time(0) is None          # not "the clock went back"
    planner.published(ref(50 * S, 0.22, 0.40))
    assert planner.observe_time(0) is None and len(planner.references) == 1
    assert planner.decide(0, 100 * MS).start is None


# ---------------------------------------------------------------------- tolerances, both ways
@pytest.mark.parametrize('dr, dtheta', [(-11e-6, 0.0), (11e-6, 0.0), (0.0, 21e-6),
                                        (0.0, -21e-6)])
def test_at_rest_past_a_tolerance_either_way_after_the_plan_ended_is_a_resync(dr, dtheta):
    planner = Planner(MODEL, SyncRules(position_tolerance=1e-5, angle_tolerance=2e-5))
    planner.published(ref(0, 0.22, 0.40, theta=0.3))
    feed(planner, 0.40 + dr, 0.3 + dtheta, t0=2 * S, t1=2 * S + 100 * MS)
    d = planner.decide(2 * S + 100 * MS, 2 * S + 100 * MS)
    assert d.resync is not None and 're-synchronised' in d.resync
    np.testing.assert_allclose(d.start, (0.40 + dr, 0.3 + dtheta), atol=1e-12)


@pytest.mark.parametrize('dr, dtheta', [(-9e-6, 19e-6), (9e-6, -19e-6)])
def test_at_rest_within_both_tolerances_either_way_keeps_the_plan(dr, dtheta):
    planner = Planner(MODEL, SyncRules(position_tolerance=1e-5, angle_tolerance=2e-5))
    planner.published(ref(0, 0.22, 0.40, theta=0.3))
    feed(planner, 0.40 + dr, 0.3 + dtheta, t0=2 * S, t1=2 * S + 100 * MS)
    d = planner.decide(2 * S + 100 * MS, 2 * S + 100 * MS)
    assert d.start == (0.40, 0.3) and d.resync is None


@pytest.mark.parametrize('r, theta, running', [
    (0.40 + 0.9e-5, 0.0, True), (0.40 + 2e-5, 0.0, False),       # past the end in r
    (0.22 - 0.9e-5, 0.0, True), (0.22 - 2e-5, 0.0, False),       # short of the start in r
    (0.30, 1.9e-5, True), (0.30, 4e-5, False),                   # off in theta, each way
    (0.30, -1.9e-5, True), (0.30, -4e-5, False),
])
def test_a_running_move_is_confirmed_only_within_the_tolerances_of_its_span(r, theta, running):
    planner = Planner(MODEL, SyncRules(position_tolerance=1e-5, angle_tolerance=2e-5))
    a = ref(100 * MS, 0.22, 0.40)
    planner.published(a)
    got = planner.running(sample(r, theta, t_ns=200 * MS, speed=0.2), {a.stamp_ns})
    assert got == (a.stamp_ns if running else None)


def test_a_joint_state_stamped_at_the_references_start_confirms_it():
    planner = Planner(MODEL, SyncRules())
    a = ref(100 * MS, 0.22, 0.40)
    planner.published(a)
    assert planner.running(sample(0.221, t_ns=a.start_ns, speed=0.2), {a.stamp_ns}) == a.stamp_ns
    assert planner.running(sample(0.221, t_ns=a.start_ns - 1, speed=0.2), {a.stamp_ns}) is None


def test_a_reference_that_ends_exactly_now_has_ended():
    planner = Planner(MODEL, SyncRules())
    a = ref(0, 0.22, 0.40)
    planner.published(a)
    feed(planner, 0.40, t0=a.end_ns - 100 * MS, t1=a.end_ns)
    d = planner.decide(a.end_ns - 1, a.end_ns)
    assert d.start == (0.40, 0.0) and d.not_before_ns == a.end_ns    # still pending
    d = planner.decide(a.end_ns, a.end_ns)
    assert d.start == (0.40, 0.0) and d.not_before_ns is None and planner.references == []


# ---------------------------------------------------------------------- stops and preemptions
def test_a_replacement_cuts_the_running_reference_at_the_handoff_and_drops_the_later_ones():
    planner = Planner(MODEL, SyncRules())
    a, b, c = goal(0.40, 1), goal(0.30, 2), goal(0.50, 3)
    first = ref(0, 0.22, 0.40, goal=a)
    planner.published(first)
    # queued: the rest of a's move (same goal), then b, b again (r then theta), then c
    rest = [ref(first.end_ns, 0.40, 0.40, goal=a), ref(3 * S, 0.40, 0.30, goal=b),
            ref(5 * S, 0.30, 0.30, goal=b), ref(7 * S, 0.30, 0.50, goal=c)]
    for r in rest:
        planner.published(r)
    replaced, goals = planner.replace(0, 700 * MS, (0.35, 0.0))
    assert replaced == (first, *rest)
    assert goals == [b, c]                         # a is the running one's; b once
    (cut,) = planner.references
    assert (cut.stamp_ns, cut.motion_end_ns, cut.end_ns, cut.end, cut.start) == (
        0, 700 * MS, 700 * MS, (0.35, 0.0), first.start)
    assert (planner.end_state, planner.end_ns) == ((0.35, 0.0), 700 * MS)
    # a handoff after the motion ended keeps the motion's end
    planner = Planner(MODEL, SyncRules())
    planner.published(first)
    planner.replace(0, first.motion_end_ns + 100 * MS, (0.40, 0.0))
    assert planner.references[0].motion_end_ns == first.motion_end_ns


def test_a_refused_stop_puts_back_what_it_replaced_in_stamp_order():
    planner = Planner(MODEL, SyncRules())
    first, second = ref(0, 0.22, 0.40, goal=goal(0.40, 1)), ref(2 * S, 0.40, 0.30)
    planner.published(first)
    planner.published(second)
    replaced, _ = planner.replace(0, 700 * MS, (0.35, 0.0))
    stop = ref(700 * MS, 0.35, 0.36)._replace(kind='stop', replaced=replaced)
    planner.published(stop)
    text = planner.refused(stop.stamp_ns)
    assert text == ('the reference stamped 0.700000000 s was refused downstream: dropped it '
                    'and the 0 after it from the plan; the stop did not happen: the running '
                    'move and the 1 references queued after it go on')
    assert planner.references == [first, second]
    assert (planner.end_state, planner.end_ns) == (second.end, second.end_ns)
    # a refusal of a plain reference puts nothing back
    assert 'did not happen' not in planner.refused(second.stamp_ns)
    assert planner.references == [first]


# ---------------------------------------------------------------------- texts and edges
def test_each_wait_says_what_to_check_in_full():
    planner = Planner(MODEL, SyncRules(state_timeout=0.5))
    assert planner.decide(0, 0).reason == (
        'the ROS clock has not started (use_sim_time and no /clock message yet): is the plant '
        '(the clock source) running?')
    assert planner.decide(1, 0).reason == (
        'no joint_states from the arm yet: is the plant (or the robot driver) running under '
        'this namespace?')
    feed(planner, 0.3)
    assert planner.decide(100 * MS, 700 * MS).reason == (
        'the last joint_states arrived 0.60 s ago (more than state_timeout 0.5 s): is the '
        'plant (or the robot driver) running?')
    planner.observe(sample(0.3, t_ns=110 * MS, speed=0.25))
    assert planner.decide(110 * MS, 110 * MS).reason == (
        'the arm is moving (motor speed 0.25 rad/s) and no reference of this '
        'trajectory_generator is executing: waiting for it to come to rest')
    planner.observe(arm_state(['motor_1', 'motor_2'], [-1.5708, 1.5708], [0.0, 0.0],
                              120 * MS, 120 * MS))
    d = planner.decide(120 * MS, 120 * MS)
    assert d.start is None and d.reason.startswith("joint_states: ") and 'reach' in d.reason


def test_a_resync_says_where_the_arm_is_and_where_the_plan_ends_in_full():
    planner = Planner(MODEL, SyncRules())
    planner.published(ref(0, 0.22, 0.40, theta=0.1))
    feed(planner, 0.402, 0.13, t0=2 * S, t1=2 * S + 100 * MS)
    d = planner.decide(2 * S + 100 * MS, 2 * S + 100 * MS)
    assert d.resync == (
        'the arm is at rest +2.000 mm in r and +0.03000 rad in theta (at r = 0.402000 m, '
        'theta = 0.130000 rad, planned r = 0.400000 m, theta = 0.100000 rad) from where the '
        'last reference ends: a reference or command was lost or refused, or a node '
        'restarted; re-synchronised to the measured r = 0.402000 m, theta = 0.130000 rad')


def test_the_pending_reference_is_judged_from_its_start_and_motion_end_to_the_ns():
    planner = Planner(MODEL, SyncRules())
    a = ref(500 * MS, 0.22, 0.40)
    planner.published(a)
    feed(planner, 0.30, t1=300 * MS)                    # elsewhere, at rest
    # unconfirmed and started (now == its start): left to its command's word
    assert planner._check_pending(a.start_ns, (0.30, 0.0), {a.stamp_ns}) is None
    # not started yet (1 ns before): compared with where it starts
    text = planner._check_pending(a.start_ns - 1, (0.30, 0.0), {a.stamp_ns})
    assert text.startswith('the arm is at rest +80.000 mm in r') and 'next reference starts' \
        in text
    planner = Planner(MODEL, SyncRules())
    planner.published(a)
    feed(planner, 0.40, t1=300 * MS)
    # at its motion's end exactly: compared with where it ends (the arm is there)
    assert planner._check_pending(a.motion_end_ns, (0.40, 0.0)) is None
    assert planner.references == [a]


def test_lost_after_needs_both_the_time_since_the_start_and_the_rest_this_long():
    rules = SyncRules(lost_after=0.2, rest_time=0.05)
    planner = Planner(MODEL, rules)
    a = ref(100 * MS, 0.22, 0.40)
    planner.published(a)
    feed(planner, 0.22, t0=0, t1=90 * MS, speed=0.1)         # moving until 90 ms
    feed(planner, 0.22, t0=100 * MS, t1=290 * MS)            # at rest 190 ms
    assert planner._check_pending(350 * MS, (0.22, 0.0)) is None   # 250 ms since its start
    assert planner.references == [a]
    feed(planner, 0.22, t0=300 * MS, t1=300 * MS)            # at rest 200 ms: now lost
    assert 'at rest for 0.2 s while the reference stamped 0.100000000 s should be moving it' \
        in planner._check_pending(300 * MS, (0.22, 0.0))
    planner = Planner(MODEL, rules)
    planner.published(a)
    feed(planner, 0.22, t0=0, t1=300 * MS)                   # at rest 300 ms
    assert planner._check_pending(299 * MS, (0.22, 0.0)) is None     # 199 ms since its start
    assert planner._check_pending(300 * MS, (0.22, 0.0)) is not None


def test_rest_for_is_zero_while_moving_or_before_any_state():
    rest = RestDetector(SyncRules())
    assert rest.rest_for_ns() == 0
    rest.update(sample(0.3, t_ns=0, speed=0.1))
    assert rest.rest_for_ns() == 0


def test_a_motor_speed_of_exactly_rest_velocity_is_moving():
    planner = Planner(MODEL, SyncRules(rest_velocity=1e-3))
    a = ref(100 * MS, 0.22, 0.40)
    planner.published(a)
    assert planner.running(sample(0.30, t_ns=200 * MS, speed=1e-3), {a.stamp_ns}) == a.stamp_ns


def test_the_clock_back_by_a_nanosecond_drops_the_plan_and_an_equal_one_does_not():
    planner = Planner(MODEL, SyncRules())
    planner.observe_time(5)
    planner.published(ref(5, 0.22, 0.40))
    assert planner.observe_time(5) is None and len(planner.references) == 1
    assert planner.observe_time(1) == ('the clock went back 0.000 s (the time source '
                                       'restarted?): dropped the plan (1 references)')


def test_a_late_command_of_a_later_reference_moves_that_one_by_a_single_ns_too():
    planner = Planner(MODEL, SyncRules())
    a, b = ref(0, 0.22, 0.40), ref(2 * S, 0.40, 0.30)
    planner.published(a)
    planner.published(b)
    assert planner.executed(b.stamp_ns, b.start_ns + 1) is not None
    assert planner.references[1].end_ns == b.end_ns + 1 and planner.end_ns == b.end_ns + 1


def test_ended_references_none_of_which_the_arm_reached_are_all_dropped():
    planner = Planner(MODEL, SyncRules())
    feed(planner, 0.22, t1=50 * MS)
    gb, gc = goal(0.30, 2), goal(0.50, 3)
    refs = [ref(100 * MS, 0.22, 0.30, goal=gb), ref(1600 * MS, 0.30, 0.50, goal=gc)]
    for r in refs:
        planner.published(r)
    feed(planner, 0.45, t0=3200 * MS, t1=3300 * MS)          # at neither end
    d = planner.decide(3300 * MS, 3300 * MS, {r.stamp_ns for r in refs})
    assert d.resync is not None and planner.take_dropped() == [gb, gc]
