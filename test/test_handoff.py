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

"""How the trajectory generator plans a stop or a preemption of its running reference
(frogleg_ros.planning.handoff), what its plan keeps (arm_state.Planner.replace), and the
compensator's splice of the new command into the running one
(frogleg_ros.compensation.running_commands)."""

import math

import numpy as np
import pytest

from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.compensation.running_commands import (orphan_refusal, PublishedCommand,
                                                       PublishedCommands, replacement_points,
                                                       splice)
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.points import Points, StampedPoints
from frogleg_ros.execution.command_executor import CommandExecutor
from frogleg_ros.execution.replacement_rules import replacement_state_refusal
from frogleg_ros.planning import handoff
from frogleg_ros.planning.arm_state import Goal, PlannedReference, Planner, SyncRules
from frogleg_ros.planning.handoff import handoff_sample, MIN_HANDOFF_SAMPLES, plan_handoff
from frogleg_ros.planning.reference import Move, reference_points, ZERO_MOVE
from frogleg_ros.planning.stopping import minimum_stop_time, MovingState
from frogleg_ros.planning.trajectory import (ANGULAR_LIMITS, MotionLimits, plan_move,
                                             RADIAL_LIMITS, sample)

NS = 1_000_000_000
MS = 1_000_000
START = 1_000 * NS
WORKSPACE = (0.22, 0.58)


def r_move(a=0.22, b=0.58, theta=0.0):
    return Move('blade_r', plan_move(a, b, RADIAL_LIMITS), theta)


def test_stop_takes_over_on_the_grid_a_lead_after_the_request_and_rests_optimally():
    move = r_move()
    request = START + 700 * MS + 300_000           # 0.7003 s into the move
    plan = plan_handoff(move, START, request, MS, 0.015, workspace=WORKSPACE)
    assert plan.handoff_ns == START + 716 * MS       # the first 1 ms sample after 715.3 ms
    state = MovingState.of(move.profile, 0.716)
    (stop,) = plan.moves
    assert plan.moving and stop.joint == 'blade_r' and stop.start == plan.pose
    assert stop.profile.velocities[0] == pytest.approx(state.velocity, abs=1e-12)
    assert stop.profile.duration == pytest.approx(
        minimum_stop_time(state.velocity, state.acceleration), abs=1e-9)
    assert state.position < plan.rest[0] < 0.58


def test_request_before_the_reference_starts_takes_over_two_samples_into_it():
    plan = plan_handoff(r_move(), START, START - 100 * MS, MS, 0.015, workspace=WORKSPACE)
    assert plan.handoff_ns == START + MIN_HANDOFF_SAMPLES * MS
    assert plan.rest[0] - 0.22 < 1e-5               # it had barely moved


def test_nothing_takes_over_a_reference_in_its_settle_tail():
    move = r_move()
    for goal in (None, (0.30, 0.0)):
        plan = plan_handoff(move, START, START + int((move.profile.duration + 0.1) * NS), MS,
                            0.015, goal, workspace=WORKSPACE)
        assert plan.moving is False and plan.moves == () and plan.rest == (0.58, 0.0)
        assert plan.handoff_ns == START + 2012 * MS     # the request at 1996.67 ms + 15 ms


def test_preempt_of_an_r_move_goes_straight_to_the_new_r():
    plan = plan_handoff(r_move(), START, START + 800 * MS, MS, 0.015, (0.30, 0.0),
                        workspace=WORKSPACE)
    (move,) = plan.moves
    assert move.profile.velocities[0] > 0.0 and move.end == (0.30, 0.0)
    assert plan.handoff_ns == START + 815 * MS and plan.moving is True
    assert plan.pose == move.start == (MovingState.of(r_move().profile, 0.815).position, 0.0)


def test_preempt_of_an_r_move_to_another_direction_stops_then_rotates_and_extends():
    plan = plan_handoff(r_move(), START, START + 800 * MS, MS, 0.015, (0.30, 1.0),
                        workspace=WORKSPACE)
    stop, rotate, extend = plan.moves
    assert stop.joint == 'blade_r' and stop.profile.velocities[-1] == 0.0
    assert rotate.joint == 'blade_theta' and rotate.start == stop.end
    assert extend.end == (0.30, 1.0)


def test_preempt_of_a_theta_move_goes_to_the_new_theta_then_extends():
    turn = Move('blade_theta', plan_move(0.0, 1.0, ANGULAR_LIMITS), 0.22)
    plan = plan_handoff(turn, START, START + 500 * MS, MS, 0.015, (0.40, -0.5),
                        workspace=WORKSPACE)
    rotate, extend = plan.moves
    assert rotate.joint == 'blade_theta' and rotate.profile.velocities[0] > 0.0
    assert rotate.end == (0.22, -0.5) and extend.end == (0.40, -0.5)


@pytest.mark.parametrize('goal, lead, reason', [
    ((0.70, 0.0), 0.015, 'outside the workspace'),
    ((math.nan, 0.0), 0.015, 'not finite'),
    ((0.30, 0.0), 0.5, 'handoff lead'),
])
def test_refused_preemption_says_why(goal, lead, reason):
    with pytest.raises(ValueError, match=reason):
        plan_handoff(r_move(), START, START + 800 * MS, MS, lead, goal, workspace=WORKSPACE)


def _ref(stamp, move, goal=None):
    end = stamp + int(round((move.profile.duration + 0.5) * NS))
    return PlannedReference(stamp, stamp + int(round(move.profile.duration * NS)), end,
                            move.start, move.end, goal=goal, move=move)


def test_planner_cuts_the_running_reference_and_puts_it_back_if_the_stop_is_refused():
    planner = Planner(FrogLegModel(), SyncRules())
    a, b = Goal(0.58, 0.0, 0.58, 0.0, 0), Goal(0.40, 0.0, 0.40, 0.0, 1)
    first = _ref(START, r_move(), a)
    second = _ref(first.end_ns, r_move(0.58, 0.40), b)
    planner.published(first)
    planner.published(second)
    replaced, dropped = planner.replace(0, START + 700 * MS, (0.45, 0.0))
    assert replaced == (first, second) and dropped == [b]
    assert planner.references[0].end_ns == START + 700 * MS
    assert planner.end_state == (0.45, 0.0)
    stop = _ref(START + 700 * MS, r_move(0.45, 0.46))._replace(kind='stop', replaced=replaced)
    planner.published(stop)
    text = planner.refused(stop.stamp_ns)
    assert 'the stop did not happen' in text
    assert planner.references == [first, second]
    assert planner.end_state == (0.40, 0.0) and planner.end_ns == second.end_ns


def test_executor_drops_what_was_pending_after_a_replacement():
    ex = CommandExecutor([0.0, 0.0])
    for start in (0.0, 1.0, 2.0):
        ex.add(StampedPoints(start, Points(np.array([0.0, 1.0]), np.zeros((2, 2)), None, None)),
               0.0)
    dropped = ex.drop_after(0.5)
    assert [d.start for d in dropped] == [1.0, 2.0]
    assert [t.start for t in ex.trajectories] == [0.0]


@pytest.fixture(scope='module')
def running():
    controller = FeedforwardController(FrogLegModel(), 'ltv', None, 0.001)
    ref = sample(plan_move(0.22, 0.58), 0.001, 0.5)
    command = PublishedCommand(START, START, START + int(ref.t[-1] * NS), controller,
                               ref.position, np.zeros_like(ref.position))
    return command


def test_splice_joins_the_running_command_within_the_plant_tolerance(running):
    h = 700
    profile = plan_move(0.22, 0.58)
    stop = plan_handoff(Move('blade_r', profile, 0.0), START, START + 685 * MS, MS, 0.015,
                        workspace=WORKSPACE).moves[0].profile
    new = sample(stop, 0.001, 0.5)
    spliced, at = splice(running, START + h * MS, MS, new.position, np.zeros_like(new.position))
    assert at == h
    points = replacement_points(running.running(), spliced, h)
    assert points.t[0] == 0.0 and points.t[1] == pytest.approx(0.001)
    # the first point against the running command's exact state there (its B-spline)
    channels = running.controller.channels(running.r, running.theta)
    phi = channels[0].spline()
    t = h * 0.001
    state = [np.array([x, -x]) for x in (phi(t), phi(t, 1), phi(t, 2))]
    assert replacement_state_refusal((points.p[0], points.v[0], points.a[0]), state) is None
    assert np.max(np.abs(points.v[0])) > 0.1
    np.testing.assert_allclose(points.v[-1], 0.0, atol=1e-9)


def test_splice_off_the_grid_is_refused(running):
    with pytest.raises(ValueError, match='off the running command'):
        splice(running, START + 700 * MS + 5, MS, np.full(10, 0.4), np.zeros(10))


def test_published_commands_find_the_one_in_force_and_forget_the_replaced(running):
    kept = PublishedCommands()
    later = PublishedCommand(running.end_ns, running.end_ns, running.end_ns + NS,
                             running.controller, running.r, running.theta)
    kept.add(running)
    kept.add(later)
    assert kept.running_at(START) is None          # at its stamp it is not yet running
    assert kept.running_at(START + 1) is running
    assert kept.running_at(running.end_ns) is None  # the next one starts there: not inside
    assert kept.running_at(running.end_ns + 1) is later
    replacement = PublishedCommand(START, START + 700 * MS, START + 900 * MS,
                                   running.controller, running.r, running.theta)
    kept.add(replacement)
    assert kept.commands == [running, replacement]


def test_reference_starting_in_motion_with_nothing_to_join_is_refused():
    assert orphan_refusal(np.zeros(2), np.zeros(2), '1.0') is None
    assert orphan_refusal(None, None, '1.0') is None
    assert 'no command of this compensator runs' in orphan_refusal(np.array([0.1, 0.0]), None,
                                                                   '1.0')


def test_stop_with_a_phase_shorter_than_a_nanosecond_gives_points_a_message_can_carry():
    # ruckig plans this stop with a first phase of 9e-18 s: two points 0 ns apart
    move = r_move(0.4673596655753166, 0.39441954014049785)
    plan = plan_handoff(move, 0, 432281503, MS, 0.015, workspace=WORKSPACE)
    profile = plan.moves[0].profile
    assert np.any(np.diff(np.round(profile.breakpoints * 1e9)) == 0)
    points = reference_points(plan.moves[0], 0.5)
    assert np.all(np.diff(np.round(points.t * 1e9)) > 0)
    assert points.v[0, 0] == profile.velocities[0] and points.p[-1, 0] == profile.goal


def test_a_command_the_plant_refused_is_forgotten_and_what_it_replaced_put_back(running):
    kept = PublishedCommands()
    queued = PublishedCommand(running.end_ns, running.end_ns, running.end_ns + NS,
                              running.controller, running.r, running.theta)
    kept.add(running)
    kept.add(queued)
    stop = PublishedCommand(START, START + 700 * MS, START + 900 * MS, running.controller,
                            running.r, running.theta)
    kept.add(stop)
    assert kept.running_at(START + 800 * MS) is stop
    assert kept.refused(stop.stamp_ns) and not kept.refused(stop.stamp_ns)
    assert kept.commands == [running, queued]
    assert kept.running_at(START + 800 * MS) is running


def test_a_command_executed_late_is_joined_on_the_grid_of_when_it_runs(running):
    kept = PublishedCommands()
    late = PublishedCommand(START, START, START + 2 * NS, running.controller, running.r,
                            running.theta)
    kept.add(late)
    kept.executed(START, START + 27_300_000)      # the plant's status: shifted by 27.3 ms
    assert late.origin_ns == START + 27_300_000 and late.end_ns == START + 2 * NS + 27_300_000
    new = sample(plan_move(0.30, 0.31), 0.001, 0.5)
    with pytest.raises(ValueError, match='off the running command'):
        splice(late, START + 700 * MS, MS, new.position, np.zeros_like(new.position))
    _, h = splice(late, START + 27_300_000 + 700 * MS, MS, np.full(600, 0.4), np.zeros(600))
    assert h == 700


def test_request_before_the_reference_starts_counts_the_lead_from_the_request():
    # 10 ms before the start with a 15 ms lead: 5 ms into the reference (its start delay)
    assert handoff_sample(START, START - 10 * MS, MS, 0.015) == 5
    assert handoff_sample(START, START - 10 * MS, 2 * MS, 0.015) == 3      # 2.5 periods
    assert handoff_sample(START, START - 14 * MS, MS, 0.015) == MIN_HANDOFF_SAMPLES
    plan = plan_handoff(r_move(), START, START - 10 * MS, MS, 0.015, workspace=WORKSPACE)
    assert plan.handoff_ns == START + 5 * MS and plan.moving is True
    # the lead's bounds hold before the start too
    for lead in (0.5, 0.0):
        with pytest.raises(ValueError, match='handoff lead'):
            handoff_sample(START, START - 10 * MS, MS, lead)


def test_a_stop_that_would_rest_outside_the_workspace_is_refused():
    # at 700 ms the 0.22 -> 0.58 m move is at 0.3503 m at 0.2 m/s: it rests at 0.36 m
    with pytest.raises(ValueError, match=r"^the stop's resting point r = 0\.3600 m is outside "
                       r'the workspace \[0\.22, 0\.35\] m'):
        plan_handoff(r_move(), START, START + 685 * MS, MS, 0.015, workspace=(0.22, 0.35))


def test_a_theta_stop_is_not_judged_by_the_radial_workspace():
    turn = Move('blade_theta', plan_move(0.0, 1.5, ANGULAR_LIMITS), 0.4)
    plan = plan_handoff(turn, START, START + 800 * MS, MS, 0.015, workspace=WORKSPACE)
    (stop,) = plan.moves
    assert stop.joint == 'blade_theta' and plan.rest[0] == 0.4
    assert plan.rest[1] == pytest.approx(0.815) and plan.rest[1] > WORKSPACE[1]


def test_a_goal_outside_the_workspace_in_another_direction_is_refused_before_the_stop():
    with pytest.raises(ValueError, match=r'^the new goal r = 0\.7000 m is outside the workspace'):
        plan_handoff(r_move(), START, START + 800 * MS, MS, 0.015, (0.70, 1.0),
                     workspace=WORKSPACE)


def test_without_a_workspace_a_preemption_is_planned_unjudged():
    plan = plan_handoff(r_move(), START, START + 800 * MS, MS, 0.015, (0.30, 1.0))
    assert [m.joint for m in plan.moves] == ['blade_r', 'blade_theta', 'blade_r']
    assert plan.rest == (0.30, 1.0)


@pytest.mark.parametrize('theta, goal_theta', [(0.5, 0.5), (0.0, ZERO_MOVE)])
def test_a_goal_in_the_running_moves_direction_is_reached_without_stopping(theta, goal_theta):
    # the same theta (to ZERO_MOVE, as plan_goal counts a move) at any theta: straight there
    plan = plan_handoff(r_move(theta=theta), START, START + 800 * MS, MS, 0.015,
                        (0.30, goal_theta), workspace=WORKSPACE)
    (move,) = plan.moves
    assert move.joint == 'blade_r' and move.profile.velocities[0] > 0.0
    assert move.end == (0.30, theta)


def test_a_preemptions_new_moves_are_planned_with_the_limits_given():
    slow_r, fast_theta = MotionLimits(0.1, 1.0, 50.0), MotionLimits(2.0, 8.0, 200.0)
    stop, rotate, extend = plan_handoff(r_move(), START, START + 800 * MS, MS, 0.015,
                                        (0.30, 1.0), slow_r, fast_theta, WORKSPACE).moves
    assert stop.profile.limits == RADIAL_LIMITS       # the running move's own
    assert (rotate.profile.limits, extend.profile.limits) == (fast_theta, slow_r)
    fast_r = MotionLimits(0.4, 6.0, 200.0)
    (straight,) = plan_handoff(r_move(), START, START + 800 * MS, MS, 0.015, (0.30, 0.0),
                               fast_r, fast_theta, WORKSPACE).moves
    assert straight.profile.limits == fast_r
    turn = Move('blade_theta', plan_move(0.0, 1.0, ANGULAR_LIMITS), 0.22)
    rotate, extend = plan_handoff(turn, START, START + 500 * MS, MS, 0.015, (0.40, -0.5),
                                  slow_r, fast_theta, WORKSPACE).moves
    assert (rotate.profile.limits, extend.profile.limits) == (fast_theta, slow_r)


def test_warm_up_plans_a_stop_and_a_preemption_in_motion_and_writes_their_points(monkeypatch):
    # what trajectory_generator's first stop would call first, each once
    written = []

    def points(move, settle_time):
        written.append((move, settle_time))
        return reference_points(move, settle_time)
    monkeypatch.setattr(handoff, 'reference_points', points)
    handoff.warm_up(0.25)
    (stop, settle_stop), (preempt, settle_preempt) = written
    assert settle_stop == settle_preempt == 0.25
    assert stop.joint == preempt.joint == 'blade_r' and stop.start == preempt.start
    assert stop.profile.velocities[0] > 0.0 and preempt.profile.velocities[0] > 0.0
    assert stop.profile.velocities[-1] == 0.0 and stop.end[0] > stop.start[0]
    assert preempt.end[0] < preempt.start[0]          # back to where the short move began
