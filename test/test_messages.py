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

"""Tests for frogleg_ros.core.messages: stamps to and from seconds, JointTrajectory to and from
arrays with every refusal's exact text, and the pre-serialized bytes read back by an
independent CDR reader (rosbags). Message classes only, no rclpy.
"""

import re

from builtin_interfaces.msg import Duration, Time
import numpy as np
import pytest
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from frogleg_ros.core.messages import (arrays_to_trajectory, COMMAND_JOINTS, to_duration,
                                       to_seconds, to_time, trajectory_bytes, trajectory_to_arrays,
                                       TrajectoryError)

# (seconds, sec, nanosec): rounded to the nearest ns, nanosec always in [0, 1e9) (a negative
# time is whole seconds below and nanoseconds above, as builtin_interfaces defines it)
SPLITS = [(0.0, 0, 0), (1.5, 1, 500_000_000), (2.000000001, 2, 1), (1.0000000004, 1, 0),
          (1.0000000006, 1, 1), (12.9999999996, 13, 0), (-0.25, -1, 750_000_000),
          (1_765_000_000.5, 1_765_000_000, 500_000_000)]


@pytest.mark.parametrize('convert, kind', [(to_time, Time), (to_duration, Duration)])
@pytest.mark.parametrize('seconds, sec, nanosec', SPLITS)
def test_seconds_are_whole_seconds_and_the_nanoseconds_rounded_to_the_nearest(
        convert, kind, seconds, sec, nanosec):
    stamp = convert(seconds)
    assert isinstance(stamp, kind)
    # an int32/uint32 field holding a float makes the message unpublishable (rclpy's
    # serialize_message raises SystemError), so the types are part of the contract
    assert (stamp.sec, stamp.nanosec) == (sec, nanosec)
    assert type(stamp.sec) is int and type(stamp.nanosec) is int


def test_a_stamp_is_its_seconds_plus_its_nanoseconds():
    assert to_seconds(Time(sec=3, nanosec=250_000_000)) == 3.25
    assert to_seconds(Duration(sec=-1, nanosec=750_000_000)) == -0.25
    # 1.765e9 s carries ~0.24 us of float64 resolution: the round trip is exact to that
    assert abs(to_seconds(to_time(1_765_000_000.123456)) - 1_765_000_000.123456) < 5e-7


def _arrays(n=4, seed=0):
    rng = np.random.default_rng(seed)
    t = 0.25 + 0.5 * np.arange(n)       # whole ns, so the round trip is exact
    p, v, a = (rng.standard_normal((n, 2)) for _ in range(3))
    return t, p, v, a


def test_a_trajectory_built_from_arrays_reads_back_as_those_arrays():
    t, p, v, a = _arrays()
    msg = arrays_to_trajectory(20.5, COMMAND_JOINTS, t, p, v, a, frame_id='frogleg_base')
    assert msg.header.frame_id == 'frogleg_base'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (20, 500_000_000)
    for pt in msg.points:
        assert type(pt.time_from_start.sec) is int and type(pt.time_from_start.nanosec) is int
    back = trajectory_to_arrays(msg, COMMAND_JOINTS)
    assert back.start == 20.5 and back.frame_id == 'frogleg_base'
    np.testing.assert_array_equal(back.points.t, t)
    for got, sent in ((back.points.p, p), (back.points.v, v), (back.points.a, a)):
        np.testing.assert_array_equal(got, sent)


def test_a_trajectory_without_a_frame_or_derivatives_has_none():
    t, p, _, _ = _arrays(n=3)
    msg = arrays_to_trajectory(0.0, COMMAND_JOINTS, t, p)
    assert msg.header.frame_id == ''
    assert all(len(pt.velocities) == 0 and len(pt.accelerations) == 0 for pt in msg.points)
    back = trajectory_to_arrays(msg, COMMAND_JOINTS)
    assert back.points.v is None and back.points.a is None and back.frame_id == ''
    np.testing.assert_array_equal(back.points.p, p)


def test_joints_are_returned_in_the_order_asked_for_not_the_messages():
    t, p, v, _ = _arrays(n=2)
    msg = arrays_to_trajectory(0.0, COMMAND_JOINTS[::-1], t, p, v)
    back = trajectory_to_arrays(msg, COMMAND_JOINTS).points
    np.testing.assert_array_equal(back.p, p[:, ::-1])
    np.testing.assert_array_equal(back.v, v[:, ::-1])


def test_exactly_max_points_is_accepted():
    t, p, _, _ = _arrays(n=3)
    assert trajectory_to_arrays(arrays_to_trajectory(0.0, COMMAND_JOINTS, t, p),
                                COMMAND_JOINTS, max_points=3).points.t.size == 3


def test_a_single_point_at_time_zero_is_accepted():
    msg = arrays_to_trajectory(0.0, COMMAND_JOINTS, [0.0], [[1.0, -1.0]])
    np.testing.assert_array_equal(trajectory_to_arrays(msg, COMMAND_JOINTS).points.p,
                                  [[1.0, -1.0]])


def _malformed(change):
    """A well-formed command of four points with velocities and accelerations, then
    ``change``d."""
    msg = arrays_to_trajectory(0.0, COMMAND_JOINTS, *_arrays())
    change(msg)
    return msg


def _set(index, **fields):
    def change(msg):
        for name, value in fields.items():
            setattr(msg.points[index], name, value)
    return change


def _drop_derivatives(*names):
    def change(msg):
        for pt in msg.points:
            for name in names:
                setattr(pt, name, [])
    return change


def _times(*ns):
    def change(msg):
        for pt, value in zip(msg.points, ns):
            pt.time_from_start = Duration(sec=value // 1_000_000_000,
                                          nanosec=value % 1_000_000_000)
    return change


def _first_points(n, change):
    """Keep only the first ``n`` points, then ``change``."""
    def keep(msg):
        msg.points = msg.points[:n]
        change(msg)
    return keep


def _no_points(msg):
    msg.points = []


def _names(names):
    def change(msg):
        msg.joint_names = names
    return change


NAN = float('nan')
REFUSALS = {
    'no points': (_no_points, 'trajectory has no points'),
    'wrong joint': (_names(['motor_1', 'elbow']),
                    "joint_names ['motor_1', 'elbow'] must be exactly ['motor_1', 'motor_2']"),
    'a joint twice': (_names(['motor_1', 'motor_1']),
                      "joint_names ['motor_1', 'motor_1'] must be exactly "
                      "['motor_1', 'motor_2']"),
    'accelerations without velocities': (
        _drop_derivatives('velocities'),
        'trajectory has accelerations but no velocities: send velocities with them, or '
        'neither'),
    'short positions': (_set(1, positions=[0.1]), 'point 1 has 1 positions for 2 joints'),
    'short velocities': (_set(2, velocities=[0.1, 0.2, 0.3]),
                         'point 2 has 3 velocities for 2 joints'),
    'velocities on some points': (_set(3, velocities=[], accelerations=[]),
                                  'point 3 has 0 velocities for 2 joints'),
    'short accelerations': (_set(1, accelerations=[0.1]),
                            'point 1 has 1 accelerations for 2 joints'),
    'non-finite position': (_set(2, positions=[0.1, NAN]),
                            'trajectory has non-finite positions'),
    'non-finite velocity': (_set(0, velocities=[float('inf'), 0.0]),
                            'trajectory has non-finite velocities'),
    'non-finite acceleration': (_set(3, accelerations=[0.0, -float('inf')]),
                                'trajectory has non-finite accelerations'),
    'a time repeated': (_times(0, 10, 10, 30),
                        'time_from_start must be >= 0 and strictly increasing'),
    'a time going back': (_times(0, 20, 10, 30),
                          'time_from_start must be >= 0 and strictly increasing'),
    'a first time before the start': (_times(-1, 10, 20, 30),
                                      'time_from_start must be >= 0 and strictly increasing'),
    'two points at one time': (_first_points(2, _times(10, 10)),
                               'time_from_start must be >= 0 and strictly increasing'),
}


@pytest.mark.parametrize('change, text', REFUSALS.values(), ids=REFUSALS.keys())
def test_a_malformed_trajectory_is_refused_saying_what_to_fix(change, text):
    with pytest.raises(TrajectoryError, match=f'^{re.escape(text)}$'):
        trajectory_to_arrays(_malformed(change), COMMAND_JOINTS)


def test_more_points_than_allowed_are_refused_saying_to_send_fewer():
    text = ('trajectory has 4 points, more than the 3 allowed; send fewer points (e.g. only '
            'the phase boundaries)')
    with pytest.raises(TrajectoryError, match=f'^{re.escape(text)}$'):
        trajectory_to_arrays(_malformed(lambda msg: None), COMMAND_JOINTS, max_points=3)


def test_a_trajectory_point_with_nothing_set_is_refused_not_read_as_zero():
    msg = JointTrajectory(joint_names=list(COMMAND_JOINTS), points=[JointTrajectoryPoint()])
    with pytest.raises(TrajectoryError, match='point 0 has 0 positions for 2 joints'):
        trajectory_to_arrays(msg, COMMAND_JOINTS)


@pytest.mark.parametrize('derivatives', ['pva', 'pv', 'p'])
@pytest.mark.parametrize('frame_id', [None, 'frogleg_base'])
def test_the_bytes_written_from_arrays_are_read_back_by_an_independent_reader(
        derivatives, frame_id):
    typesys = pytest.importorskip('rosbags.typesys')
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    rng = np.random.default_rng(len(derivatives))
    # times up to 6 s, not on whole ns: each is rounded to the nearest ns
    t = np.sort(rng.uniform(0.0, 6.0, 5))
    p = rng.standard_normal((5, 2))
    v = rng.standard_normal(p.shape) if 'v' in derivatives else None
    a = rng.standard_normal(p.shape) if 'a' in derivatives else None
    stamp = Time(sec=1_765_000_000, nanosec=123_456_789)
    kwargs = {} if frame_id is None else {'frame_id': frame_id}
    data = trajectory_bytes(stamp, COMMAND_JOINTS, t, p, v, a, **kwargs)
    msg = store.deserialize_cdr(data, 'trajectory_msgs/msg/JointTrajectory')
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1_765_000_000, 123_456_789)
    assert msg.header.frame_id == (frame_id or '')
    assert list(msg.joint_names) == list(COMMAND_JOINTS)
    ns = [pt.time_from_start.sec * 1_000_000_000 + pt.time_from_start.nanosec
          for pt in msg.points]
    assert ns == [round(x * 1e9) for x in t]
    for name, sent in (('positions', p), ('velocities', v), ('accelerations', a)):
        got = np.array([getattr(pt, name) for pt in msg.points])
        if sent is None:
            assert got.size == 0, name
        else:
            np.testing.assert_array_equal(got, sent, err_msg=name)
