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

"""frogleg_ros.execution.admission without a ROS graph: each verdict, its exact text, the order
in which the rules decide, and what is read under the lock (the plant's node that acts on the
verdicts: test_node_refusals.py, test_plant_replacement.py)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from frogleg_ros.core.interpolation import JointSpline
from frogleg_ros.core.messages import arrays_to_trajectory, COMMAND_JOINTS
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.points import Points, StampedPoints
from frogleg_ros.execution.admission import Accepted, CommandAdmission, Dropped, Refused
from frogleg_ros.execution.command_executor import CommandExecutor
from frogleg_ros.execution.execution_rules import (lead_in_violation, WORKSPACE_MARGIN,
                                                   workspace_phi_limits, workspace_violation)

MODEL = FrogLegModel()
DT = 0.001
T0_NS = 1_000_000_000_000      # the plant's first sample at 1000 s of ROS time
PHI = float(MODEL.half_angle(0.4))
HOLD = np.array([PHI, -PHI])   # the motors at r = 0.4 m


class Clock:
    """The plant's clock at ``now`` [s], checking that it is read under ``lock``."""

    def __init__(self, lock: threading.Lock, now: float = 0.0) -> None:
        self.lock = lock
        self.now = now
        self.started = 0

    def start_clock(self) -> None:
        assert self.lock.locked()
        self.started += 1

    @property
    def sim_time(self) -> float:
        assert self.lock.locked()
        return self.now

    @property
    def stamp_ns(self) -> int:
        assert self.lock.locked()
        return T0_NS + int(round(self.now * 1e9))

    @property
    def start_time_ns(self) -> int:
        return T0_NS


class Plant:
    """What the admission reads: an executor, a clock and the lock over both."""

    def __init__(self, now: float = 0.0) -> None:
        self.lock = threading.Lock()
        self.clock = Clock(self.lock, now)
        self.executor = CommandExecutor(HOLD)
        self.admission = CommandAdmission(MODEL, 'frogleg_base', 1000, DT)

    def judge(self, msg):
        return self.admission.judge(msg, self.executor, self.clock, self.lock)

    def take(self, msg):
        """Judge ``msg`` and schedule it if accepted, as the plant's node does."""
        verdict = self.judge(msg)
        assert isinstance(verdict, Accepted), verdict
        if verdict.replacing is not None:
            self.executor.drop_after(verdict.trajectory.start)
        return self.executor.add(verdict.trajectory, self.clock.now, verdict.spline)


def command(start_s: float, t, p, v=None, a=None, frame_id: str = '', joints=COMMAND_JOINTS):
    """A command stamped ``start_s`` [s of the plant's time base, ROS time T0 + start_s]."""
    stamp = 0.0 if start_s is None else T0_NS * 1e-9 + start_s
    return arrays_to_trajectory(stamp, joints, t, p, v, a, frame_id)


def hold(start_s, duration: float = 1.0, frame_id: str = '', at=HOLD):
    """A command that holds the motors at ``at`` for ``duration`` from its start."""
    return command(start_s, [0.0, duration], [at, at], frame_id=frame_id)


def test_an_accepted_command_starts_at_its_stamp_in_the_plants_time_base():
    plant = Plant(now=0.5)
    verdict = plant.judge(hold(2.0))
    assert isinstance(verdict, Accepted)
    assert verdict.stamp == '1002.000000000'
    assert verdict.trajectory.start == pytest.approx(2.0, abs=1e-9)
    assert verdict.replacing is None
    np.testing.assert_array_equal(verdict.trajectory.points.p, [HOLD, HOLD])
    np.testing.assert_allclose(verdict.spline.position(np.array([0.5]))[0], HOLD)
    assert plant.clock.started == 1


def test_a_zero_stamp_starts_now():
    plant = Plant(now=0.25)
    verdict = plant.judge(hold(None))
    assert isinstance(verdict, Accepted)
    assert verdict.stamp == '0.000000000'
    assert verdict.trajectory.start == 0.25


def test_a_copy_of_an_accepted_command_is_dropped_and_a_refused_one_judged_again():
    plant = Plant()
    plant.take(hold(1.0))
    again = plant.judge(hold(1.0))
    assert again == Dropped('1001.000000000', 'command stamped 1001.000000000 s was accepted '
                            'before (two compensators, or sent twice): executed once, this '
                            'copy dropped')
    # the copy is dropped before its frame is looked at
    assert isinstance(plant.judge(hold(1.0, frame_id='world')), Dropped)
    far = hold(5.0, at=HOLD + 0.02)
    assert isinstance(plant.judge(far), Refused)
    assert isinstance(plant.judge(far), Refused)   # not remembered: refused again, not dropped


def test_zero_stamps_are_never_taken_for_one_another():
    plant = Plant()
    plant.take(hold(None, 0.1))
    assert isinstance(plant.judge(hold(None, 0.2)), Accepted)


def test_a_command_in_another_frame_is_refused_before_its_points_are_read():
    plant = Plant()
    bad_joints = command(1.0, [0.0, 1.0], [HOLD, HOLD], frame_id='world',
                         joints=('motor_2', 'motor_3'))
    assert plant.judge(bad_joints) == Refused(
        '1001.000000000', "its frame_id 'world' is not the base frame 'frogleg_base'; send the "
        'command in frogleg_base (or with an empty frame_id), transformed there by the sender')
    assert isinstance(plant.judge(hold(1.0, frame_id='frogleg_base')), Accepted)


def test_a_malformed_command_or_one_of_too_many_points_is_refused_with_the_reason():
    plant = Plant()
    verdict = plant.judge(command(1.0, [0.0, 1.0], [HOLD, HOLD], joints=('motor_2', 'motor_3')))
    assert isinstance(verdict, Refused) and 'motor_1' in verdict.reason
    n = 1001
    long = command(1.0, np.arange(n) * DT, np.tile(HOLD, (n, 1)))
    verdict = plant.judge(long)
    assert isinstance(verdict, Refused) and '1001' in verdict.reason and '1000' in verdict.reason
    assert isinstance(plant.judge(command(1.0, np.arange(n - 1) * DT,
                                          np.tile(HOLD, (n - 1, 1)))), Accepted)


def test_a_command_leaving_the_workspace_is_refused_before_the_lock_is_taken():
    plant = Plant()
    phi = float(MODEL.half_angle(MODEL.description.r_min - WORKSPACE_MARGIN - 0.005))
    out = np.array([phi, -phi])
    plant.lock.acquire()   # held: a check under the lock would wait forever
    try:
        verdict = plant.judge(command(1.0, [0.0, 1.0, 2.0], [HOLD, out, HOLD]))
    finally:
        plant.lock.release()
    assert isinstance(verdict, Refused)
    assert verdict.reason.startswith('the command leaves the workspace: phi = ')
    assert plant.clock.started == 0
    assert plant.admission.phi_limits == workspace_phi_limits(MODEL, WORKSPACE_MARGIN)


def test_a_command_stamped_an_hour_ahead_of_the_plant_clock_is_refused():
    plant = Plant(now=0.5)
    assert isinstance(plant.judge(hold(3600.5)), Accepted)
    verdict = plant.judge(hold(3600.6))
    assert verdict == Refused('4600.600000000', 'header.stamp 4600.600000000 s is 3600 s ahead '
                              'of the plant clock (1000.500 s): does the sender use the '
                              "plant's clock (use_sim_time:=true with a fast-mode plant)?")


def test_a_late_command_is_accepted_when_nothing_runs_and_refused_as_a_replacement():
    plant = Plant(now=2.0)
    late = plant.judge(hold(1.5))
    assert isinstance(late, Accepted) and late.replacing is None   # the executor shifts it
    plant = Plant(now=0.0)
    plant.take(hold(0.0, 5.0))
    plant.clock.now = 2.0
    verdict = plant.judge(hold(1.9876))
    assert verdict == Refused('1001.987600000', 'command stamped 1001.987600000 s would replace '
                              'the running command from 0.0124 s ago: a replacement must '
                              'arrive before its start (plan it a handoff lead ahead); the '
                              'running command continues')


def test_a_replacement_must_join_the_running_command_and_is_told_what_it_replaces():
    def running_with_one_pending():
        plant = Plant()
        running = plant.take(command(0.0, [0.0, 2.0], [HOLD, HOLD + 0.5], [np.zeros(2)] * 2))
        plant.take(hold(3.0, 1.0, at=HOLD + 0.5))   # pending after it
        plant.clock.now = 0.5
        return plant, running

    plant, running = running_with_one_pending()
    p, v, a = (x[0] for x in plant.executor.state_at(np.array([1.0])))
    assert np.all(np.abs(v) > 0.1)   # a moving join
    joins = plant.judge(command(1.0, [0.0, 0.5], [p, p], [v, np.zeros(2)], [a, np.zeros(2)]))
    # not checked against the command pending after it (the replacement drops it)
    assert isinstance(joins, Accepted) and joins.replacing is running
    plant, _ = running_with_one_pending()
    jumps = plant.judge(command(1.0, [0.0, 0.5], [p, p], [v + 0.002, np.zeros(2)],
                                [a, np.zeros(2)]))
    assert isinstance(jumps, Refused)
    assert jumps.reason == ('the replacement jumps in motor velocity by 0.002 rad/s at its start '
                            "(at most 0.001): plan it from the running command's state at that "
                            'instant; the running command continues')
    # a first point later than its start is no replacement: judged against the motors, and
    # against the command pending after it
    plant, _ = running_with_one_pending()
    later = plant.judge(command(1.0, [0.1, 0.5], [p, p]))
    assert isinstance(later, Refused) and later.reason.startswith('it would leave the motors ')
    plant, _ = running_with_one_pending()
    later = plant.judge(command(1.0, [0.1, 0.5], [p, HOLD + 0.5]))
    assert isinstance(later, Accepted) and later.replacing is None


def test_a_first_point_away_from_the_motors_is_refused():
    plant = Plant()
    verdict = plant.judge(hold(1.0, at=HOLD + np.array([0.0, 0.0101])))
    assert verdict == Refused('1001.000000000', 'its first point is 0.0101 rad from the motor '
                              'angles at its start (at most 0.01 rad, or a lead-in slower than '
                              '5 rad/s): it was planned for an arm that is elsewhere; plan from '
                              'where the arm is')


def test_a_command_leaving_the_motors_away_from_a_pending_one_is_refused_with_its_stamp():
    plant = Plant()
    plant.take(hold(2.0, 1.0))
    away = HOLD + np.array([0.02, 0.0])
    verdict = plant.judge(command(1.0, [0.0, 0.5, 1.5], [HOLD, away, away]))
    assert verdict == Refused('1001.000000000', 'it would leave the motors 0.0200 rad from the '
                              'first point of the command stamped 1002.000000000 s, which takes '
                              'over 1.000 s after its start (at most 0.01 rad): that command '
                              'would jump; end this one where the pending one starts, or stamp '
                              'it after the pending one ends')
    back = plant.judge(command(1.0, [0.0, 0.5, 0.9], [HOLD, away, HOLD]))
    assert isinstance(back, Accepted)


def test_a_lead_in_that_leaves_the_workspace_is_refused_as_the_lead_in():
    plant = Plant()
    plant.executor = CommandExecutor(
        [float(MODEL.half_angle(0.22)), -float(MODEL.half_angle(0.22))])
    verdict = plant.judge(command(1.0, [1.0], [[1.0, -1.5]], [[0.0, 3.0]]))
    assert isinstance(verdict, Refused)
    assert verdict.reason.startswith("the command's lead-in from the motors' state to its first "
                                     'point leaves the workspace: phi = ')
    assert isinstance(plant.judge(command(1.0, [1.0], [[1.0, -1.5]], [[0.0, 0.0]])), Accepted)


def test_the_accepted_trajectory_keeps_the_points_as_received():
    plant = Plant()
    t = np.array([0.0, 0.4, 1.0])
    p = np.array([HOLD, HOLD + 0.01, HOLD])
    v = np.array([np.zeros(2), [0.01, 0.01], np.zeros(2)])
    verdict = plant.judge(command(1.0, t, p, v, frame_id='frogleg_base'))
    assert isinstance(verdict, Accepted)
    assert isinstance(verdict.trajectory, StampedPoints)
    assert verdict.trajectory.frame_id == 'frogleg_base'
    got = verdict.trajectory.points
    np.testing.assert_array_equal(got.t, t)
    np.testing.assert_array_equal(got.p, p)
    np.testing.assert_array_equal(got.v, v)
    assert got.a is None


def test_a_workspace_refusal_is_the_rules_text_with_the_radius_and_the_commands_stamp():
    plant = Plant()
    phi = float(MODEL.half_angle(MODEL.description.r_min - WORKSPACE_MARGIN - 0.005))
    t, p = [0.0, 1.0, 2.0], [HOLD, [phi, -phi], HOLD]
    verdict = plant.judge(command(1.0, t, p))
    want = workspace_violation(Points(np.array(t), np.array(p), None, None),
                               workspace_phi_limits(MODEL), MODEL, DT)
    assert verdict == Refused('1001.000000000', want)
    assert '(r = 0.1950 m)' in want and want.endswith('; keep r in [0.22, 0.58] m')
    malformed = plant.judge(command(1.0, t, p, joints=('motor_2', 'motor_3')))
    assert isinstance(malformed, Refused) and malformed.stamp == '1001.000000000'


def test_the_lead_in_is_checked_at_the_admissions_control_period_with_the_radius():
    held = [float(MODEL.half_angle(0.22)), -float(MODEL.half_angle(0.22))]
    t, p, v = np.array([1.0]), np.array([[1.0, -1.5]]), np.array([[0.0, 3.0]])
    texts = []
    for dt in (0.007, 0.001):
        admission = CommandAdmission(MODEL, 'frogleg_base', 1000, dt)
        lock = threading.Lock()
        verdict = admission.judge(command(1.0, t, p, v), CommandExecutor(held), Clock(lock),
                                  lock)
        want = lead_in_violation(Points(t, p, v, None), (np.array(held), np.zeros(2),
                                                         np.zeros(2)),
                                 admission.phi_limits, MODEL, dt)
        assert verdict == Refused('1001.000000000', want) and '(r = ' in want
        texts.append(want)
    assert texts[0] != texts[1]   # the first sample outside differs with the period


def test_a_replacement_joins_with_its_first_point_not_its_second():
    # the running command turns theta (both motors +0.5 rad in 1 s, a cubic): at 0.25 s its
    # motor acceleration is 1.5 rad/s^2, beyond the 0.5 rad/s^2 a missing one could hide
    plant = Plant()
    plant.take(command(0.0, [0.0, 1.0], [HOLD, HOLD + 0.5], [np.zeros(2)] * 2))
    plant.clock.now = 0.1
    p, v, a = (x[0] for x in plant.executor.state_at(np.array([0.25])))
    assert np.all(np.abs(a) > 1.0)
    verdict = plant.judge(command(0.25, [0.0, 0.4], [p, p + 0.1], [v, np.zeros(2)],
                                  [a, np.zeros(2)]))
    assert isinstance(verdict, Accepted) and verdict.replacing is not None
    plant = Plant()
    plant.take(command(0.0, [0.0, 1.0], [HOLD, HOLD + 0.5], [np.zeros(2)] * 2))
    plant.clock.now = 0.1
    verdict = plant.judge(command(0.25, [0.0, 0.4], [p, p + 0.1], [v, np.zeros(2)]))
    assert isinstance(verdict, Refused) and 'motor acceleration by 1.5' in verdict.reason


def test_a_command_must_leave_the_motors_at_the_first_point_of_the_pending_one():
    plant = Plant()
    plant.take(command(2.0, [0.0, 1.0], [HOLD, HOLD + 0.1]))   # its second point elsewhere
    assert isinstance(plant.judge(command(1.0, [0.0, 0.5], [HOLD, HOLD])), Accepted)


def test_the_spline_handed_on_is_the_commands_own_with_its_accelerations():
    plant = Plant()
    t = np.array([0.0, 0.5, 1.0])
    p = np.array([HOLD, HOLD + 0.05, HOLD])
    v = np.array([np.zeros(2), [0.2, 0.2], np.zeros(2)])
    a = np.array([np.zeros(2), [1.0, -1.0], np.zeros(2)])
    verdict = plant.judge(command(1.0, t, p, v, a))
    assert isinstance(verdict, Accepted)
    s = np.linspace(0.0, 1.0, 21)
    np.testing.assert_array_equal(verdict.spline.position(s), JointSpline(t, p, v, a).position(s))
    assert not np.allclose(JointSpline(t, p, v).position(s), JointSpline(t, p, v, a).position(s))
