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

"""frogleg_ros.analysis.recording read from bags written here: the streams of one namespace, the
batched CDR decoding of blade_pose and blade_imu against rclpy's deserializer, a crashed bag's
salvaged counts, and the estimates of one namespace (no ROS graph: rclpy's serializer only)."""

from __future__ import annotations

import struct

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu

from frogleg_ros.analysis.recording import (decode_poses, estimates_from_recording,
                                            missing_samples, read_recording, Recording)
from frogleg_ros.bag import BagWriter
from frogleg_ros.core.messages import arrays_to_trajectory, COMMAND_JOINTS, REFERENCE_JOINTS

WALL = 1_800_000_000_123_456_789   # ns: a realtime stamp, beyond float64 seconds' ns


def pose(t_ns: int, x: float, y: float, frame: str = 'frogleg_base') -> bytes:
    m = PoseStamped()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
    m.header.frame_id = frame
    m.pose.position.x, m.pose.position.y = x, y
    m.pose.orientation.w = 1.0
    return serialize_message(m)


def pose_big_endian(t_ns: int, x: float, y: float, frame: str = 'frogleg_base') -> bytes:
    """The same message in big-endian CDR (another writer's encoding): not the layout read in
    one piece, so rclpy decodes it."""
    sec, nsec = divmod(t_ns, 1_000_000_000)
    name = frame.encode() + b'\0'
    data = b'\x00\x00\x00\x00' + struct.pack('>iII', sec, nsec, len(name)) + name
    data += b'\0' * (-(len(data) - 4) % 8)
    return data + struct.pack('>7d', x, y, 0.0, 0.0, 0.0, 0.0, 1.0)


def imu(t_ns: int, a: float) -> bytes:
    m = Imu()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
    m.header.frame_id = 'blade'
    m.linear_acceleration.x = a
    return serialize_message(m)


def diagnostics(name: str, **values) -> bytes:
    return serialize_message(DiagnosticArray(status=[DiagnosticStatus(
        name=name, values=[KeyValue(key=k, value=v) for k, v in values.items()])]))


def trajectory(t_ns: int, joints) -> bytes:
    p = np.array([[0.3, 0.0], [0.4, 0.0], [0.4, 0.0]])
    m = arrays_to_trajectory(0.0, joints, [0.0, 1.0, 1.5], p)
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
    return serialize_message(m)


def test_decode_poses_reads_every_layout_as_rclpy_does_to_the_ns():
    stamps = [WALL + k * 1_000_001 for k in range(7)]
    datas = [pose(stamps[0], 0.31, 0.02),                       # a group of one
             pose(stamps[1], 0.32, 0.03, ''), pose(stamps[2], 0.33, 0.04, ''),
             pose(stamps[3], 0.34, 0.05, 'a_longer_frame_name'),
             pose_big_endian(stamps[4], 0.35, 0.06), pose_big_endian(stamps[5], 0.36, 0.07),
             pose(stamps[6], 0.37, 0.08)]
    t_ns, (x, y) = decode_poses(datas)
    assert t_ns.dtype == np.int64 and t_ns.tolist() == stamps
    np.testing.assert_array_equal(x, [0.31, 0.32, 0.33, 0.34, 0.35, 0.36, 0.37])
    np.testing.assert_array_equal(y, [0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08])
    t_ns, (x, y) = decode_poses([pose(WALL, 0.5, 0.0)])
    assert t_ns.tolist() == [WALL] and x.tolist() == [0.5]
    t_ns, (x, y) = decode_poses([])
    assert t_ns.dtype == np.int64 and (t_ns.size, x.size, y.size) == (0, 0, 0)


def _bag(path, ns: str = '/r1') -> None:
    with BagWriter(path) as bag:
        for topic, kind in ((f'{ns}/reference', 'trajectory_msgs/msg/JointTrajectory'),
                            (f'{ns}/command', 'trajectory_msgs/msg/JointTrajectory'),
                            (f'{ns}/blade_pose', 'geometry_msgs/msg/PoseStamped'),
                            (f'{ns}/blade_imu', 'sensor_msgs/msg/Imu'),
                            ('/r2/reference', 'trajectory_msgs/msg/JointTrajectory'),
                            ('/r2/blade_pose', 'geometry_msgs/msg/PoseStamped'),
                            ('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray')):
            bag.add_topic(topic, kind)
        bag.write(f'{ns}/reference', 1, trajectory(WALL, REFERENCE_JOINTS))
        bag.write('/r2/reference', 2, trajectory(WALL + 5, REFERENCE_JOINTS))
        # a command that is no motor command (reference joints) first, then one that is
        bag.write(f'{ns}/command', 3, trajectory(WALL + 1, REFERENCE_JOINTS))
        bag.write(f'{ns}/command', 4, trajectory(WALL, COMMAND_JOINTS))
        for k in range(4):
            bag.write(f'{ns}/blade_pose', 10 + k, pose(WALL + k * 1_000_000, 0.3, 0.4))
            bag.write(f'{ns}/blade_imu', 20 + k, imu(WALL + k * 1_000_000, 0.5 * k))
        bag.write('/r2/blade_pose', 30, pose(WALL, 9.0, 9.0))
        bag.write('/diagnostics', 40, diagnostics('/r1/compensator', controller='ltv'))


@pytest.mark.parametrize('namespace', [None, '/r1', '/r1/'])
def test_a_recording_holds_one_namespaces_streams_with_their_exact_stamps(tmp_path, namespace):
    _bag(tmp_path / 'bag')
    rec = read_recording(tmp_path / 'bag', namespace)
    assert rec.extras['namespace'] == '/r1'
    assert rec.extras['reference_ns'].tolist() == [WALL]
    assert rec.extras['reference_ns'].dtype == np.int64
    assert list(rec.extras['commands']) == [WALL]
    assert rec.extras['commands'][WALL].points.p.shape == (3, 2)
    stamps = [WALL + k * 1_000_000 for k in range(4)]
    assert rec.extras['pose_ns'].tolist() == stamps and rec.extras['imu_ns'].tolist() == stamps
    np.testing.assert_array_equal(rec.pose_t, np.array(stamps) * 1e-9)
    np.testing.assert_array_equal(rec.imu_t, np.array(stamps) * 1e-9)
    np.testing.assert_allclose(rec.pose_r, 0.5, rtol=1e-15)                # hypot(0.3, 0.4)
    np.testing.assert_array_equal(rec.imu_a, [0.0, 0.5, 1.0, 1.5])
    assert rec.statuses == [{'controller': 'ltv', '_name': '/r1/compensator', '_level': 0}]
    assert 'salvaged' not in rec.extras and 'model_changes' not in rec.extras


def test_the_other_namespace_is_read_when_asked_for(tmp_path):
    _bag(tmp_path / 'bag')
    rec = read_recording(tmp_path / 'bag', '/r2')
    assert rec.extras['reference_ns'].tolist() == [WALL + 5]
    assert rec.extras['pose_ns'].tolist() == [WALL] and rec.extras['imu_ns'].size == 0
    assert rec.imu_a.size == 0 and rec.extras['commands'] == {}


def test_a_bag_without_references_reads_the_root_namespace(tmp_path):
    with BagWriter(tmp_path / 'bag') as bag:
        bag.add_topic('/blade_pose', 'geometry_msgs/msg/PoseStamped')
        bag.write('/blade_pose', 1, pose(WALL, 0.3, 0.4))
    rec = read_recording(tmp_path / 'bag')
    assert rec.extras['namespace'] == '' and rec.extras['pose_ns'].tolist() == [WALL]
    assert rec.extras['imu_ns'].size == 0 and rec.imu_t.size == 0


def test_a_crashed_bag_is_read_as_far_as_it_goes_with_the_salvaged_counts(tmp_path):
    bag = BagWriter(tmp_path / 'bag', chunk_size=4096)
    try:
        bag.add_topic('/r1/blade_pose', 'geometry_msgs/msg/PoseStamped')
        bag.add_topic('/r1/blade_imu', 'sensor_msgs/msg/Imu')
        for k in range(300):
            bag.write('/r1/blade_pose', 2 * k, pose(WALL + k * 1_000_000, 0.3, 0.4))
            bag.write('/r1/blade_imu', 2 * k + 1, imu(WALL + k * 1_000_000, 1.0))
        bag.flush()
        rec = read_recording(bag.path, '/r1')          # the recorder still writing (or killed)
    finally:
        bag.close()
    salvaged = rec.extras['salvaged']
    assert len(salvaged['files']) == 1
    assert salvaged['messages'] == {'/r1/blade_pose': rec.extras['pose_ns'].size,
                                    '/r1/blade_imu': rec.extras['imu_ns'].size}
    assert rec.extras['pose_ns'].size > 100


def _estimate(stamp: str, k: float, name: str = '/r1/model_estimator') -> dict:
    return {'_name': name, 'kind': 'estimate', 'command_stamp': stamp, 'moves': '2',
            'radial_stiffness': f'{k}', 'radial_stiffness_std': '0.1',
            'radial_damping': '1.1', 'radial_damping_std': '0.01',
            'payload_mass': '0.0', 'payload_mass_std': '0.001'}


def test_the_estimates_of_the_namespace_are_read_in_move_order_with_their_application():
    statuses = [_estimate('3.000000000', 170.0), _estimate('2.000000000', 160.0),
                {'_name': '/r1/model_estimator', 'kind': 'estimate', 'command_stamp': 'x'},
                _estimate('4.000000000', 180.0),
                _estimate('1.000000000', 999.0, name='/model_estimator'),     # another ns
                {'_name': '/r1/model_estimator', 'kind': 'estimate_applied',
                 'command_stamp': '3.000000000'},
                {'kind': 'estimate_applied', 'command_stamp': '2.000000000'}]   # no name
    rec = Recording([], statuses, np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0),
                    extras={'namespace': '/r1'})
    estimates, changes = estimates_from_recording(rec)
    assert changes == []
    assert [(e['command_stamp_ns'], e['radial_stiffness'], e['applied']) for e in estimates] == [
        (2_000_000_000, 160.0, False), (3_000_000_000, 170.0, True),
        (4_000_000_000, 180.0, False)]
    assert estimates[0]['moves'] == 2 and estimates[0]['radial_damping_std'] == 0.01


def _stamps(ns) -> Recording:
    ns = np.asarray(ns, dtype=np.int64)
    return Recording([], [], ns * 1e-9, np.zeros(ns.size), ns * 1e-9, np.zeros(ns.size),
                     extras={'pose_ns': ns, 'imu_ns': ns[:1]})


def test_missing_samples_count_whole_periods_from_three_stamps_on():
    ms = 1_000_000
    assert missing_samples(_stamps([0, ms, 4 * ms])) == 2          # the default: blade_pose
    assert missing_samples(_stamps([0, 3 * ms])) == 0               # two stamps: no period
    assert missing_samples(_stamps([0, ms, 2 * ms, 4 * ms + ms // 2])) == 1   # 2.5 periods
    # the period is the most common step, not the shortest
    assert missing_samples(_stamps([0, ms, 3 * ms, 5 * ms, 7 * ms, 13 * ms])) == 1
    assert missing_samples(_stamps([0, ms, 2 * ms]), 'imu') == 0
