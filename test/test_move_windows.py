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

"""model_estimator's bookkeeping (frogleg_ros.estimation.move_windows): which samples are a move's,
and whether a move executes."""

import numpy as np
import pytest

from frogleg_ros.estimation.move_windows import Move, MoveLog, SensorBuffer

MS = 1_000_000   # ns
S = 1_000 * MS   # ns


def test_a_move_ends_once_its_settle_tail_is_over_and_is_returned_once():
    log = MoveLog(tail_ns=200 * MS)
    assert log.executed(Move(5 * MS, 100 * MS, 600 * MS))
    assert not log.executed(Move(5 * MS, 100 * MS, 600 * MS))     # the status again
    assert log.window(Move(5 * MS, 100 * MS, 600 * MS)) == (100 * MS, 800 * MS)
    assert log.ended(799 * MS) == []
    (move,) = log.ended(800 * MS)
    assert move.command_stamp_ns == 5 * MS
    assert log.ended(10_000 * MS) == []


def test_a_move_executes_from_its_start_to_its_end_not_in_its_tail():
    log = MoveLog(tail_ns=200 * MS)
    log.executed(Move(1, 100 * MS, 600 * MS))
    assert [log.executing(t * MS) for t in (99, 100, 599, 600, 700)] == [
        False, True, True, False, False]


def test_a_move_that_ends_before_it_starts_is_refused():
    with pytest.raises(ValueError, match='before its start'):
        MoveLog(0).executed(Move(1, 100, 50))


def test_a_window_has_the_joint_samples_in_stamp_order_and_the_acceleration_of_each_stamp():
    buf = SensorBuffer(dt=0.001, capacity=100)
    for k in (3, 1, 2, 4, 5):                       # one out of order
        buf.add_joint_state(k * MS, k, -k, 0.5 * k, -0.5 * k)
    for k in (1, 2, 4, 5):                          # blade_imu lost sample 3
        buf.add_acceleration(k * MS, 10.0 * k)
    s = buf.samples(2 * MS, 4 * MS)
    np.testing.assert_array_equal(s.t_ns, [2 * MS, 3 * MS, 4 * MS])
    np.testing.assert_array_equal(s.motor, [[2, -2], [3, -3], [4, -4]])
    np.testing.assert_array_equal(s.retainer, [[1, -1], [1.5, -1.5], [2, -2]])
    np.testing.assert_array_equal(s.accel_radial, [20.0, np.nan, 40.0])
    assert buf.latest_ns == 5 * MS and s.dt == 0.001
    assert buf.samples(6 * MS, 9 * MS).accel_radial is None     # no blade_imu there


def test_the_buffer_keeps_the_last_samples_it_can_hold():
    buf = SensorBuffer(dt=0.001, capacity=10)
    for k in range(25):
        buf.add_joint_state(k * MS, k, 0, 0, 0)
    np.testing.assert_array_equal(buf.samples(0, 100 * MS).t_ns, np.arange(15, 25) * MS)


def test_moves_are_kept_in_start_order_and_the_oldest_beyond_64_forgotten():
    log = MoveLog(tail_ns=0)
    assert log.executed(Move(2, 300 * MS, 400 * MS))
    assert log.executed(Move(1, 100 * MS, 200 * MS))        # its status came second
    assert [m.command_stamp_ns for m in log.ended(500 * MS)] == [1, 2]
    for k in range(3, 67):                                   # 64 more after those two
        log.executed(Move(k, k * S, k * S + 1))
    assert not log.executing(150 * MS) and not log.executing(350 * MS)
    assert log.executed(Move(1, 100 * MS, 200 * MS))        # forgotten, so new again
    log = MoveLog(tail_ns=0)
    for k in range(1, 65):
        log.executed(Move(k, k * S, k * S + 10))
    assert log.executing(1 * S) and not log.executed(Move(1, 1 * S, 1 * S + 10))


def test_a_move_of_no_duration_is_accepted_and_a_negative_tail_refused():
    assert MoveLog(0).executed(Move(1, 100, 100))
    with pytest.raises(ValueError, match='^settle tail -1 ns must be >= 0$'):
        MoveLog(-1)


def test_a_buffer_holds_60_s_at_1_khz_by_default_and_at_least_one_sample():
    buf = SensorBuffer(dt=0.001)
    for k in range(60_001):
        buf.add_joint_state(k, 0.0, 0.0, 0.0, 0.0)
    assert buf.samples(0, 60_001).t_ns[0] == 1
    one = SensorBuffer(dt=0.001, capacity=1)
    one.add_joint_state(7, 1.0, 2.0, 3.0, 4.0)
    np.testing.assert_array_equal(one.samples(0, 10).t_ns, [7])
    with pytest.raises(ValueError, match='^capacity = 0 samples must be >= 1$'):
        SensorBuffer(dt=0.001, capacity=0)


def test_a_window_from_stamp_0_holds_only_the_samples_given():
    buf = SensorBuffer(dt=0.001, capacity=100)
    buf.add_joint_state(1 * MS, 1.0, -1.0, 0.5, -0.5)
    buf.add_acceleration(2 * MS, 3.0)
    s = buf.samples(0, 10 * MS)
    np.testing.assert_array_equal(s.t_ns, [1 * MS])
    # the joint sample's stamp has no blade_imu sample: NaN, a float the rules can test
    assert s.accel_radial.dtype == np.float64 and np.isnan(s.accel_radial[0])
