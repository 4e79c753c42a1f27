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

"""frogleg_ros.compensation.running_commands without a ROS graph: which published command is in
force, the refusal of a moving reference with nothing to join, and the splice and its points (the
compensator over them: test_stop_nodes.py)."""

from __future__ import annotations

import numpy as np
import pytest

from frogleg_ros.compensation import running_commands
from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.compensation.replacement import command_state, replace_command
from frogleg_ros.compensation.running_commands import (KEPT, orphan_refusal, PublishedCommand,
                                                       PublishedCommands, replacement_points,
                                                       splice)
from frogleg_ros.core.model import FrogLegModel, motor_angles
from frogleg_ros.planning.stop_rules import handoff_index
from frogleg_ros.planning.stopping import MovingState, plan_stop
from frogleg_ros.planning.trajectory import plan_move, sample

MODEL = FrogLegModel(radial_stiffness=152.94, radial_damping=1.118)
S = 1_000_000_000


def command(stamp_ns: int, end_ns: int, origin_ns: int | None = None) -> PublishedCommand:
    return PublishedCommand(stamp_ns if origin_ns is None else origin_ns, stamp_ns, end_ns,
                            None, np.zeros(3), np.zeros(3))


def test_the_command_in_force_is_the_latest_stamped_before_until_its_reference_ends():
    kept = PublishedCommands()
    kept.add(command(1 * S, 4 * S))
    kept.add(command(3 * S, 5 * S))
    assert kept.running_at(1 * S) is None                     # stamped at, not before
    assert kept.running_at(1 * S + 1).stamp_ns == 1 * S
    assert kept.running_at(3 * S).stamp_ns == 1 * S
    assert kept.running_at(3 * S + 1).stamp_ns == 3 * S
    assert kept.running_at(5 * S - 1).stamp_ns == 3 * S
    assert kept.running_at(5 * S) is None                     # its reference has ended


def test_a_command_replaces_those_stamped_at_or_after_it_and_only_the_last_8_are_kept():
    kept = PublishedCommands()
    for k in range(1, 4):
        kept.add(command(k * S, (k + 1) * S))
    kept.add(command(2 * S, 9 * S))                           # a replacement from 2 s
    assert [c.stamp_ns for c in kept.commands] == [1 * S, 2 * S]
    assert kept.commands[-1].end_ns == 9 * S
    replacement = kept.commands[-1]
    assert [c.stamp_ns for c in replacement.replaced] == [2 * S, 3 * S]
    for k in range(10, 20):
        kept.add(command(k * S, (k + 1) * S))
    assert KEPT == 8 and len(kept.commands) == 8 and kept.commands[0].stamp_ns == 12 * S
    small = PublishedCommands(size=1)
    small.add(command(1 * S, 2 * S))
    small.add(command(2 * S, 3 * S))
    assert [c.stamp_ns for c in small.commands] == [2 * S]


@pytest.mark.parametrize('velocity, acceleration', [(None, None), (np.zeros(2), None),
                                                    (None, np.zeros(2)),
                                                    (np.zeros(2), np.zeros(2))])
def test_a_reference_starting_at_rest_is_no_orphan(velocity, acceleration):
    assert orphan_refusal(velocity, acceleration, '5.000000000') is None


@pytest.mark.parametrize('velocity, acceleration', [(np.array([0.0, 0.1]), None),
                                                    (None, np.array([-2.0, 0.0]))])
def test_a_reference_starting_in_motion_with_nothing_to_join_is_refused(velocity, acceleration):
    assert orphan_refusal(velocity, acceleration, '5.000000000') == (
        'it starts in motion at 5.000000000 s, but no command of this compensator runs then '
        'for it to replace (a stop or preemption joins the running command); nothing was '
        'commanded')


@pytest.fixture(scope='module')
def stop():
    """A running ltv command from 10 s, its stop from 60 % of the move (r only)."""
    c = FeedforwardController(MODEL, 'ltv')
    profile = plan_move(0.22, 0.58)
    r = sample(profile, c.dt, 0.6).position
    running = PublishedCommand(10 * S, 10 * S, 10 * S + round(r.size * c.dt * S), c, r,
                               np.zeros(r.size))
    h = handoff_index(0.6 * profile.duration, c.dt)
    new = sample(plan_stop(MovingState.of(profile, h * c.dt)), c.dt, 0.6).position
    return c, running, h, new


def test_the_splice_is_the_replacement_of_the_running_command_over_the_new_span(stop):
    c, running, h, new = stop
    dt_ns = round(c.dt * S)
    spliced, got_h = splice(running, running.origin_ns + h * dt_ns, dt_ns, new,
                            np.zeros(new.size))
    assert got_h == h and spliced.r.size == h + new.size
    run = running.running()
    assert running.running() is run                          # computed once
    assert run.r.size > h + new.size                          # cut to the new span
    want = replace_command(c, type(run)(run.r[:h + new.size], run.theta[:h + new.size],
                                        run.command[:h + new.size],
                                        run.prediction[:h + new.size], run.dt),
                           h, new, np.zeros(new.size))
    np.testing.assert_array_equal(spliced.command, want.command)


def test_a_splice_off_the_running_commands_grid_is_refused_naming_the_control_period(stop):
    c, running, h, new = stop
    with pytest.raises(ValueError, match=r"^its stamp is 250000 ns off the running command's "
                       r'control grid \(1 ms from 10\.000000000 s\): set the same '
                       'control_period on trajectory_generator and the compensator$'):
        splice(running, running.origin_ns + h * 1_000_000 + 250_000, 1_000_000, new,
               np.zeros(new.size))


def test_the_replacements_first_point_carries_the_running_state_the_rest_their_own(stop):
    c, running, h, new = stop
    dt_ns = round(c.dt * S)
    spliced, h = splice(running, running.origin_ns + h * dt_ns, dt_ns, new, np.zeros(new.size))
    run = running.running()
    points = replacement_points(run, spliced, h)
    n = spliced.r.size - h
    np.testing.assert_array_equal(points.t, np.arange(n) * round(c.dt * S) / S)
    np.testing.assert_array_equal(points.p, spliced.motor[h:])
    v0, a0 = zip(*(command_state(run.command[:, i], h, c.dt) for i in range(2)))
    np.testing.assert_allclose(points.v[0], motor_angles(*v0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(points.a[0], motor_angles(*a0), rtol=0, atol=1e-9)
    # inside: five-point central differences of the spliced channels, mapped to the motors
    k = h + 10
    x = spliced.command
    v = (x[k - 2] - 8 * x[k - 1] + 8 * x[k + 1] - x[k + 2]) / (12 * c.dt)
    a = (-x[k - 2] + 16 * x[k - 1] - 30 * x[k] + 16 * x[k + 1] - x[k + 2]) / (12 * c.dt ** 2)
    np.testing.assert_allclose(points.v[10], motor_angles(v[0], v[1]), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(points.a[10], motor_angles(a[0], a[1]), rtol=1e-9, atol=1e-9)
    # at rest within two samples of the end
    np.testing.assert_array_equal(points.v[-2:], 0.0)
    np.testing.assert_array_equal(points.a[-2:], 0.0)


@pytest.mark.parametrize('kind', ['ltv', 'ltv_coriolis', 'lti:0.40', 'zv', 'none'])
def test_warm_up_splices_a_moving_command_and_writes_the_replacements_points(monkeypatch, kind):
    # what the compensator's first stop calls, for whichever controller it runs: a splice of a
    # command in motion at the handoff, on its grid, and the points of the spliced command
    calls = []
    real_splice, real_points = running_commands.splice, running_commands.replacement_points

    def spy_splice(running, handoff_ns, dt_ns, r_new, theta_new):
        calls.append(('splice', running, handoff_ns, dt_ns, np.asarray(r_new)))
        return real_splice(running, handoff_ns, dt_ns, r_new, theta_new)

    def spy_points(running, spliced, h):
        calls.append(('points', running, spliced, h))
        return real_points(running, spliced, h)
    monkeypatch.setattr(running_commands, 'splice', spy_splice)
    monkeypatch.setattr(running_commands, 'replacement_points', spy_points)
    controller = FeedforwardController(MODEL, kind, dt=0.002)
    running_commands.warm_up(controller)
    (_, running, handoff_ns, dt_ns, r_new), (_, run, spliced, h) = calls
    assert dt_ns == 2_000_000 and handoff_ns == running.origin_ns + h * dt_ns
    assert run is running.running() and spliced.r.size == h + r_new.size
    assert 0.30 < running.r[h] < 0.31 and running.r[h + 1] != running.r[h]    # in motion
    np.testing.assert_array_equal(r_new, running.r[h])            # replaced by rest there


def test_a_refused_replacement_puts_back_what_it_replaced_from_its_own_stamp_on():
    kept = PublishedCommands()
    queued = [command(k * S, (k + 1) * S) for k in (1, 2, 3)]
    for c in queued:
        kept.add(c)
    kept.add(command(2 * S, 9 * S))                           # refused by the plant
    assert kept.refused(2 * S)
    assert kept.commands == queued
    assert not kept.refused(7 * S)                            # no command stamped there


def test_a_late_command_is_shifted_once_however_often_the_plant_reports_it():
    kept = PublishedCommands()
    late = command(1 * S, 3 * S)
    kept.add(late)
    for _ in range(3):                                        # the plant's status, repeated
        kept.executed(1 * S, 1 * S + 27_300_000)
    assert (late.origin_ns, late.end_ns) == (1 * S + 27_300_000, 3 * S + 27_300_000)
    kept.executed(2 * S, 2 * S + 5)                           # another stamp: not this one
    assert late.origin_ns == 1 * S + 27_300_000


def test_every_replacement_point_after_the_first_has_its_own_differences_the_last_two_rest(stop):
    c, running, h, new = stop
    dt_ns = round(c.dt * S)
    spliced, h = splice(running, running.origin_ns + h * dt_ns, dt_ns, new, np.zeros(new.size))
    points = replacement_points(running.running(), spliced, h)
    x, n = spliced.command, spliced.command.shape[0]
    k = np.arange(h + 1, n - 2)                                # up to n - 3: two after it
    v = (x[k - 2] - 8 * x[k - 1] + 8 * x[k + 1] - x[k + 2]) / (12 * c.dt)
    a = (-x[k - 2] + 16 * x[k - 1] - 30 * x[k] + 16 * x[k + 1] - x[k + 2]) / (12 * c.dt ** 2)
    np.testing.assert_allclose(points.v[1:-2], motor_angles(v[:, 0], v[:, 1]), rtol=1e-12,
                               atol=1e-15)
    np.testing.assert_allclose(points.a[1:-2], motor_angles(a[:, 0], a[:, 1]), rtol=1e-12,
                               atol=1e-12)
    assert np.all(points.v[-2:] == 0.0) and np.all(points.a[-2:] == 0.0)
    assert points.v[-3, 0] != 0.0                               # measured 4.7e-9 rad/s
