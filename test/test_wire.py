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

"""The Python CDR reader of JointTrajectory against rclpy's and rosbags' serializers."""

from __future__ import annotations

from builtin_interfaces.msg import Duration
from cdr_checks import FIELDS, rosbags_cdr
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from frogleg_ros.core.messages import arrays_to_trajectory, COMMAND_JOINTS, trajectory_to_arrays
from frogleg_ros.core.messages import TrajectoryError
from frogleg_ros.core.wire import (CdrError, header_stamp, PointColumns, read_joint_trajectory,
                                   with_stamp)


def random_trajectory(rng: np.random.Generator, letters: str = 'ab_é') -> JointTrajectory:
    """Every field set, sequences of 0-3 values (so every alignment case occurs), strings of
    ``letters`` (non-ASCII ones take two bytes in UTF-8)."""
    msg = JointTrajectory()
    msg.header.stamp.sec = int(rng.integers(-2**31, 2**31))
    msg.header.stamp.nanosec = int(rng.integers(0, 10**9))
    msg.header.frame_id = ''.join(rng.choice(list(letters), size=int(rng.integers(0, 9))))
    msg.joint_names = [''.join(rng.choice(list(letters), size=int(rng.integers(0, 7))))
                       for _ in range(int(rng.integers(0, 4)))]
    points = []
    for _ in range(int(rng.integers(0, 6))):
        pt = JointTrajectoryPoint()
        for name in FIELDS:
            setattr(pt, name, rng.normal(size=int(rng.integers(0, 4))).tolist())
        pt.time_from_start = Duration(sec=int(rng.integers(-5, 100)),
                                      nanosec=int(rng.integers(0, 10**9)))
        points.append(pt)
    msg.points = points
    return msg


def assert_same(view, msg: JointTrajectory) -> None:
    assert (view.header.stamp.sec, view.header.stamp.nanosec) == (msg.header.stamp.sec,
                                                                  msg.header.stamp.nanosec)
    assert view.header.frame_id == msg.header.frame_id
    assert view.joint_names == list(msg.joint_names)
    assert len(view.points) == len(msg.points)
    for a, b in zip(view.points, msg.points):
        for name in FIELDS:
            assert list(getattr(a, name)) == list(getattr(b, name)), name
        assert (a.time_from_start.sec, a.time_from_start.nanosec) == (
            b.time_from_start.sec, b.time_from_start.nanosec)


def test_reads_what_rclpy_serializes():
    rng = np.random.default_rng(3)
    for _ in range(200):
        msg = random_trajectory(rng)
        assert_same(read_joint_trajectory(serialize_message(msg)), msg)


@pytest.mark.parametrize('little_endian', [True, False])
def test_reads_both_byte_orders_as_rosbags_writes_them(little_endian):
    rng = np.random.default_rng(4)
    for _ in range(50):
        msg = random_trajectory(rng, 'ab_1')   # rosbags miscounts multi-byte characters
        assert_same(read_joint_trajectory(rosbags_cdr(msg, little_endian)), msg)


def regular_trajectory(rng: np.random.Generator, lengths: tuple[int, ...],
                       points: int) -> JointTrajectory:
    """``points`` points, each with ``lengths`` positions, velocities, accelerations and
    efforts; header strings of random length, so the points begin at either alignment."""
    msg = random_trajectory(rng)
    msg.points = []
    for _ in range(points):
        pt = JointTrajectoryPoint()
        for name, n in zip(FIELDS, lengths):
            setattr(pt, name, rng.normal(size=n).tolist())
        pt.time_from_start = Duration(sec=int(rng.integers(-5, 100)),
                                      nanosec=int(rng.integers(0, 10**9)))
        msg.points.append(pt)
    return msg


# the lengths the nodes send (2 joints, effort empty), every field at once, none, and ones
# where an empty sequence leaves a point's size off the 8-byte alignment
@pytest.mark.parametrize('lengths', [(2, 2, 2, 0), (3, 1, 2, 1), (0, 0, 0, 0), (2, 0, 0, 0),
                                     (1, 2, 0, 3), (0, 1, 0, 0), (2, 2, 0, 0)])
def test_points_of_the_same_lengths_are_read_at_once_and_the_same(lengths):
    rng = np.random.default_rng(sum(lengths))
    for i in range(40):
        msg = regular_trajectory(rng, lengths, int(rng.integers(0, 7)))
        view = read_joint_trajectory(serialize_message(msg))
        assert_same(view, msg)
        # whatever the lengths, a point ends at the same alignment wherever it began, so from
        # the second point on all lie alike: three or more points are read at once
        assert isinstance(view.points, PointColumns) == (len(msg.points) >= 3)
        if len(msg.points) >= 3:
            # time_from_start as integers, as the message has it
            assert view.points.sec.dtype == view.points.nanosec.dtype == np.int64
            assert view.points == list(view.points)
            assert view.points[-1] == view.points[len(msg.points) - 1]
            assert view.points[1:3] == [view.points[1], view.points[2]]


@pytest.mark.parametrize('little_endian', [True, False])
def test_points_read_at_once_in_both_byte_orders(little_endian):
    rng = np.random.default_rng(6)
    for _ in range(20):
        msg = random_trajectory(rng, 'ab_1')
        msg.points = regular_trajectory(rng, (2, 2, 2, 0), 5).points
        view = read_joint_trajectory(rosbags_cdr(msg, little_endian))
        assert isinstance(view.points, PointColumns)
        assert_same(view, msg)


@pytest.mark.parametrize('which, field', [(1, 'positions'), (2, 'velocities'),
                                          (4, 'accelerations'), (4, 'effort')])
def test_a_point_of_other_lengths_keeps_the_list(which, field):
    rng = np.random.default_rng(7)
    msg = regular_trajectory(rng, (2, 2, 2, 0), 5)
    getattr(msg.points[which], field).append(1.5)
    view = read_joint_trajectory(serialize_message(msg))
    assert isinstance(view.points, list)
    assert_same(view, msg)


def test_a_first_point_of_other_lengths_keeps_the_list():
    msg = regular_trajectory(np.random.default_rng(8), (2, 2, 2, 0), 5)
    msg.points[0].effort = [0.5]
    view = read_joint_trajectory(serialize_message(msg))
    assert isinstance(view.points, list)
    assert_same(view, msg)


def test_points_read_at_once_cut_short_raise_cdr_error():
    msg = regular_trajectory(np.random.default_rng(9), (2, 2, 2, 0), 6)
    data = bytes(serialize_message(msg))
    assert isinstance(read_joint_trajectory(data).points, PointColumns)
    end = len(data)
    while True:   # rclpy may pad the end: find where the message itself ends
        try:
            read_joint_trajectory(data[:end - 1])
        except CdrError:
            break
        end -= 1
    for cut in range(end - 60, end):   # inside the points after the first
        with pytest.raises(CdrError, match='cut short'):
            read_joint_trajectory(data[:cut])


def test_arrays_of_points_read_at_once_are_those_of_the_message():
    rng = np.random.default_rng(10)
    t = np.cumsum(rng.uniform(0.001, 0.5, size=7))
    p, v, a = (rng.normal(size=(7, 2)) for _ in range(3))
    for joints, expected in ((COMMAND_JOINTS, COMMAND_JOINTS),
                             (COMMAND_JOINTS[::-1], COMMAND_JOINTS), (['j'], ['j'])):
        for kinds in ((p,), (p, v), (p, v, a)):
            kinds = [x[:, :len(joints)] for x in kinds]
            msg = arrays_to_trajectory(3.25, joints, t, *kinds, frame_id='frogleg_base')
            view = read_joint_trajectory(serialize_message(msg))
            assert isinstance(view.points, PointColumns)
            got = trajectory_to_arrays(view, expected)
            want = trajectory_to_arrays(msg, expected)
            assert got.start == want.start and got.frame_id == want.frame_id
            for name in 'tpva':
                if getattr(want.points, name) is None:
                    assert getattr(got.points, name) is None
                else:
                    np.testing.assert_array_equal(getattr(got.points, name),
                                                  getattr(want.points, name))


@pytest.mark.parametrize('lengths, match', [
    ((3, 2, 2, 0), '^point 0 has 3 positions for 2 joints$'),
    ((2, 1, 0, 0), '^point 0 has 1 velocities for 2 joints$'),
    ((2, 2, 3, 0), '^point 0 has 3 accelerations for 2 joints$'),
    ((2, 0, 2, 0), '^trajectory has accelerations but no velocities: send velocities with '
                   'them, or neither$'),
])
def test_points_read_at_once_are_refused_as_the_message_is(lengths, match):
    msg = regular_trajectory(np.random.default_rng(11), lengths, 4)
    msg.joint_names = list(COMMAND_JOINTS)
    for i, pt in enumerate(msg.points):
        pt.time_from_start = Duration(sec=i)
    view = read_joint_trajectory(serialize_message(msg))
    assert isinstance(view.points, PointColumns)
    for given in (view, msg):
        with pytest.raises(TrajectoryError, match=match):
            trajectory_to_arrays(given, COMMAND_JOINTS)


@pytest.mark.parametrize('bad, match', [('nan_position', 'non-finite positions'),
                                        ('inf_velocity', 'non-finite velocities'),
                                        ('time_back', 'strictly increasing')])
def test_points_read_at_once_with_bad_values_are_refused(bad, match):
    t = np.array([0.0, 0.5, 1.0, 1.5])
    p = np.ones((4, 2))
    v = np.zeros((4, 2))
    if bad == 'nan_position':
        p[2, 1] = np.nan
    elif bad == 'inf_velocity':
        v[3, 0] = np.inf
    else:
        t[2] = 0.4
    view = read_joint_trajectory(serialize_message(arrays_to_trajectory(0.0, COMMAND_JOINTS,
                                                                        t, p, v)))
    assert isinstance(view.points, PointColumns)
    with pytest.raises(TrajectoryError, match=match):
        trajectory_to_arrays(view, COMMAND_JOINTS)


def test_point_columns_compare_only_with_sequences():
    msg = regular_trajectory(np.random.default_rng(12), (2, 2, 2, 0), 3)
    points = read_joint_trajectory(serialize_message(msg)).points
    assert isinstance(points, PointColumns)
    assert points != 3 and points.__eq__(3) is NotImplemented
    assert points != list(points)[:2]


def test_the_view_gives_the_same_arrays_as_the_message():
    t = np.array([0.0, 0.01, 0.025, 1.5])
    p = np.arange(8.0).reshape(4, 2)
    msg = arrays_to_trajectory(12.5, COMMAND_JOINTS[::-1], t, p, 2 * p, 3 * p, 'frame')
    got = trajectory_to_arrays(read_joint_trajectory(serialize_message(msg)), COMMAND_JOINTS)
    want = trajectory_to_arrays(msg, COMMAND_JOINTS)
    assert got.start == want.start and got.frame_id == want.frame_id == 'frame'
    for name in 'tpva':
        np.testing.assert_array_equal(getattr(got.points, name), getattr(want.points, name))


@pytest.mark.parametrize('data, match', [
    (b'', '^not CDR data: no encapsulation header$'),
    (b'\x01\x01\x00\x00' + bytes(16), '^not CDR data: no encapsulation header$'),
    (b'\x00\x0a\x00\x00' + bytes(16), r'^encapsulation 0x0a is not plain CDR \(XCDR1\)$'),
    (b'\x00\x07\x00\x00' + bytes(16), 'not plain CDR'),     # PLAIN_CDR2_LE: rclpy reads it
    (b'\x00\x01\x00\x00', 'cut short'),                     # the header and nothing else
    (b'\x00\x01\x00\x00' + bytes(6), 'cut short'),
    (b'\x00\x01\x00\x00' + bytes(8) + b'\x03\x00\x00\x00ab\x00', 'cut short'),  # at a string's end
    (b'\x00\x01\x00\x00' + bytes(8) + b'\x05\x00\x00\x00ab',
     '^string runs past the end of the data$'),
    (b'\x00\x01\x00\x00' + bytes(8) + b'\x01\x00\x00\x00\x00\x00\x00\x00'
     + b'\x00\x00\x00\x00' + b'\xff\xff\xff\x7f', 'cannot fit'),
    # counts of 2^32 - 1 (names, then points) are corrupt, not negative
    (b'\x00\x01\x00\x00' + bytes(8) + b'\x01\x00\x00\x00\x00\x00\x00\x00'
     + b'\xff\xff\xff\xff' + bytes(4), 'string runs past the end'),
    (b'\x00\x01\x00\x00' + bytes(8) + b'\x01\x00\x00\x00\x00\x00\x00\x00'
     + b'\x00\x00\x00\x00' + b'\xff\xff\xff\xff', '^4294967295 points cannot fit in 28 bytes$'),
    # as many points as bytes after the header (each takes at least 4): read, and cut short
    (b'\x00\x01\x00\x00' + bytes(8) + b'\x01\x00\x00\x00\x00\x00\x00\x00'
     + b'\x00\x00\x00\x00' + (24).to_bytes(4, 'little'), 'cut short'),
])
def test_data_it_cannot_read_raises_cdr_error(data, match):
    with pytest.raises(CdrError, match=match):
        read_joint_trajectory(data)


def test_a_message_cut_anywhere_raises_cdr_error():
    rng = np.random.default_rng(5)
    msg = random_trajectory(rng)
    while not msg.points:
        msg = random_trajectory(rng)
    data = serialize_message(msg)
    needed = len(data)
    while needed > 4:   # rclpy pads the end; find where the message itself ends
        try:
            read_joint_trajectory(data[:needed - 1])
        except CdrError:
            break
        needed -= 1
    for cut in range(4, needed):
        with pytest.raises(CdrError):
            read_joint_trajectory(data[:cut])


@pytest.mark.parametrize('velocities', [[0.1, -0.2, 0.3, 4.5], []])
def test_reads_a_joint_state_as_rclpy_serializes_it(velocities):
    from sensor_msgs.msg import JointState

    from frogleg_ros.core.wire import read_joint_state
    msg = JointState(name=['motor_1', 'motor_2', 'retainer_1', 'retainer_2'],
                     position=[1.25, -1.25, 1.2, -1.3], velocity=velocities)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1797, 123_456_789
    msg.header.frame_id = 'frogleg_base'
    view = read_joint_state(bytes(serialize_message(msg)))
    assert (view.header.stamp.sec, view.header.stamp.nanosec) == (1797, 123_456_789)
    assert view.header.frame_id == 'frogleg_base' and view.name == list(msg.name)
    assert list(view.position) == list(msg.position)
    assert list(view.velocity) == list(msg.velocity) and view.effort == ()
    with pytest.raises(CdrError, match='cut short'):
        read_joint_state(bytes(serialize_message(msg))[:30])


@pytest.mark.parametrize('frame_id', ['blade', 'a_longer_frame'])
def test_reads_an_imu_stamp_and_acceleration_as_rclpy_serializes_it(frame_id):
    from sensor_msgs.msg import Imu

    from frogleg_ros.core.wire import read_imu_acceleration
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1797, 123_456_789
    msg.header.frame_id = frame_id
    msg.orientation_covariance[0] = -1.0
    msg.linear_acceleration.x, msg.linear_acceleration.y = -2.5, 0.125
    msg.linear_acceleration.z = 9.81
    data = bytes(serialize_message(msg))
    assert read_imu_acceleration(data) == (1797, 123_456_789, -2.5, 0.125)
    with pytest.raises(CdrError, match='cut short'):
        read_imu_acceleration(data[:100])


# ---------------------------------------------------------------------- RawLayout
def _joint_state_prototype():
    from sensor_msgs.msg import JointState
    msg = JointState(name=['motor_1', 'motor_2'], velocity=[0.25, -0.5])
    msg.header.frame_id = 'frogleg_base'
    return msg


def _layout():
    from frogleg_ros.core.wire import RawLayout
    return RawLayout(_joint_state_prototype(), {'sec': ('header.stamp.sec', '<i4', 1),
                                                'nanosec': ('header.stamp.nanosec', '<u4', 1),
                                                'position': ('position', '<f8', 2)})


def test_raw_layout_messages_are_the_messages_as_a_publisher_sends_them():
    # the strict reader (rosbags) takes no padding after the last field (the empty effort's
    # length), as a publisher sends none; rclpy's serialize_message pads the end to 8 bytes
    from rclpy.serialization import deserialize_message
    typesys = pytest.importorskip('rosbags.typesys')
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    layout = _layout()
    batch = layout.batch(3)
    batch['sec'] = [1_797, -3, 2**31 - 1]
    batch['nanosec'] = [123_456_789, 0, 999_999_999]
    batch['position'] = [[1.25, -1.25], [0.0, -0.0], [1e-300, 3.5e12]]
    messages = layout.messages(batch)
    assert len(messages) == 3
    for i, raw in enumerate(messages):
        want = _joint_state_prototype()
        want.header.stamp.sec, want.header.stamp.nanosec = int(batch['sec'][i]), int(
            batch['nanosec'][i])
        want.position = batch['position'][i].tolist()
        assert deserialize_message(raw, type(want)) == want
        theirs = store.deserialize_cdr(raw, 'sensor_msgs/msg/JointState')
        assert len(store.serialize_cdr(theirs, 'sensor_msgs/msg/JointState')) == len(raw)
        assert theirs.position.tolist() == list(want.position)
        assert layout.message(int(batch['sec'][i]), int(batch['nanosec'][i]),
                              *batch['position'][i].tolist()) == raw
        assert len(raw) == layout.size < len(serialize_message(want))


@pytest.mark.parametrize('fields, match', [
    ({'frame': ('header.frame_id', '<f8', 1)}, 'header.frame_id is a string'),
    # big-endian values in little-endian data: the sentinel is not where the field is
    ({'sec': ('header.stamp.sec', '>i4', 1)}, 'header.stamp.sec not found once'),
])
def test_raw_layout_refuses_fields_it_cannot_place(fields, match):
    from frogleg_ros.core.wire import RawLayout
    with pytest.raises(ValueError,
                       match=f'^JointState.{match}.*only fixed-size fields can vary$'):
        RawLayout(_joint_state_prototype(), fields)


def test_raw_layout_refuses_a_prototype_that_already_holds_a_sentinel():
    # a constant field equal to the value the layout plants would make the offset ambiguous
    from frogleg_ros.core.wire import RawLayout
    prototype = _joint_state_prototype()
    prototype.velocity = [-12345.678, -12345.678 - 0.03125]
    with pytest.raises(ValueError, match='^JointState.position not found once'):
        RawLayout(prototype, {'position': ('position', '<f8', 2)})


# ---------------------------------------------------------------------- writing a JointTrajectory
def test_written_trajectory_carries_times_and_stamps_at_the_ends_of_their_ranges():
    # time_from_start split at whole seconds (1 ns either side), up to Duration's largest
    # second; a stamp before the epoch (Time.sec is signed); accelerations without velocities
    from frogleg_ros.core.wire import write_joint_trajectory
    t_ns = np.array([0, 999_999_999, 1_000_000_000, 1_000_000_001, 2_000_000_000,
                     (2**31 - 1) * 1_000_000_000 + 999_999_999], dtype=np.int64)
    p = np.arange(12.0).reshape(6, 2)
    data = write_joint_trajectory((-5, 999_999_999), 'base', ['j1', 'j2'], t_ns, p, a=-p)
    msg = JointTrajectory()
    msg.header.stamp.sec, msg.header.stamp.nanosec = -5, 999_999_999
    msg.header.frame_id = 'base'
    msg.joint_names = ['j1', 'j2']
    msg.points = [JointTrajectoryPoint(positions=row.tolist(), accelerations=(-row).tolist(),
                                       time_from_start=Duration(sec=int(t // 10**9),
                                                                nanosec=int(t % 10**9)))
                  for row, t in zip(p, t_ns)]
    assert_same(read_joint_trajectory(data), msg)
    from rclpy.serialization import deserialize_message
    assert deserialize_message(data, JointTrajectory) == msg


@pytest.mark.parametrize('shapes, match', [
    (dict(t=(3,), p=(3,)), r'^positions \(3,\) and times \(3,\) must be \(K, J\) and \(K,\)$'),
    (dict(t=(2,), p=(3, 2)),
     r'^positions \(3, 2\) and times \(2,\) must be \(K, J\) and \(K,\)$'),
    (dict(t=(3,), p=(3, 2), v=(3, 1)),
     r'^velocities/accelerations \(3, 1\) must be shaped like the positions \(3, 2\)$'),
    (dict(t=(3,), p=(3, 2), a=(2, 2)),
     r'^velocities/accelerations \(2, 2\) must be shaped like the positions \(3, 2\)$'),
])
def test_writing_arrays_that_disagree_is_refused(shapes, match):
    from frogleg_ros.core.wire import write_joint_trajectory
    arrays = {name: np.zeros(shape) for name, shape in shapes.items()}
    t = arrays.pop('t').astype(np.int64)
    with pytest.raises(ValueError, match=match):
        write_joint_trajectory((0, 0), '', ['j1', 'j2'], t, **arrays)


def test_a_joint_state_whose_name_count_is_corrupt_raises_cdr_error():
    from frogleg_ros.core.wire import read_joint_state
    head = b'\x00\x01\x00\x00' + bytes(8) + b'\x01\x00\x00\x00\x00\x00\x00\x00'   # stamp, ''
    body = bytes(8)
    with pytest.raises(CdrError, match='^4294967295 names cannot fit in 32 bytes$'):
        read_joint_state(head + b'\xff\xff\xff\xff' + body)
    # a count as large as the bytes after the header (each name takes at least 4) is read,
    # and runs out
    with pytest.raises(CdrError, match='^string runs past the end of the data$'):
        read_joint_state(head + (28).to_bytes(4, 'little') + body)


def test_with_stamp_sets_the_header_stamp_and_nothing_else():
    msg = arrays_to_trajectory(0.0, COMMAND_JOINTS, [0.0, 0.5], [[0.1, -0.1], [0.2, -0.2]])
    data = bytes(serialize_message(msg))
    for sec, nanosec in ((0, 0), (1, 2), (-2**31, 0), (2**31 - 1, 999_999_999)):
        out = with_stamp(data, sec, nanosec)
        assert isinstance(out, bytes) and len(out) == len(data)
        assert out[:4] == data[:4] and out[12:] == data[12:]        # only bytes 4-11
        view = read_joint_trajectory(out)
        assert (view.header.stamp.sec, view.header.stamp.nanosec) == (sec, nanosec)
        assert header_stamp(out) == (sec, nanosec)
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        assert out == bytes(serialize_message(msg))
    assert with_stamp(bytearray(data), 3, 4) == with_stamp(data, 3, 4)
    for sec, nanosec, match in ((2**31, 0, 'sec int32'), (-2**31 - 1, 0, 'sec int32'),
                                (0, 10**9, 'nanosec in'), (0, -1, 'nanosec in')):
        with pytest.raises(ValueError, match=match):
            with_stamp(data, sec, nanosec)
    big_endian = b'\x00\x00\x00\x00' + data[4:]
    with pytest.raises(CdrError, match=r"b'\\x00\\x00\\x00\\x00' is not plain little-endian"):
        with_stamp(big_endian, 1, 2)
    with pytest.raises(CdrError):
        with_stamp(b'\x00\x01\x00\x00' + bytes(7), 1, 2)   # 11 bytes: no room for a stamp
    for bad in (big_endian, b'\x00\x01\x00\x00' + bytes(7)):
        with pytest.raises(CdrError, match='is not plain little-endian CDR'):
            header_stamp(bad)
    assert with_stamp(b'\x00\x01\x00\x00' + bytes(8), 1, 2) == (
        b'\x00\x01\x00\x00' + (1).to_bytes(4, 'little') + (2).to_bytes(4, 'little'))
