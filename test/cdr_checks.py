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

"""A JointTrajectory serialized by rosbags, a CDR writer independent of rclpy and of
frogleg_ros.core.wire, to hold the package's own reader and writer against."""

from __future__ import annotations

import numpy as np
import pytest

FIELDS = ('positions', 'velocities', 'accelerations', 'effort')


def rosbags_cdr(msg, little_endian: bool = True) -> bytes:
    """``msg`` (a trajectory_msgs JointTrajectory) serialized by rosbags in either byte order:
    it zeroes the padding (rclpy leaves it as it finds it) and, like a publisher, adds none
    after the last field. Skips the test where rosbags is not installed."""
    typesys = pytest.importorskip('rosbags.typesys')
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    types = store.types
    stamp = types['builtin_interfaces/msg/Time'](sec=msg.header.stamp.sec,
                                                 nanosec=msg.header.stamp.nanosec)
    header = types['std_msgs/msg/Header'](stamp=stamp, frame_id=msg.header.frame_id)
    points = [types['trajectory_msgs/msg/JointTrajectoryPoint'](
        **{name: np.array(getattr(pt, name), dtype=np.float64) for name in FIELDS},
        time_from_start=types['builtin_interfaces/msg/Duration'](
            sec=pt.time_from_start.sec, nanosec=pt.time_from_start.nanosec))
        for pt in msg.points]
    theirs = types['trajectory_msgs/msg/JointTrajectory'](
        header=header, joint_names=list(msg.joint_names), points=points)
    raw = bytes(store.serialize_cdr(theirs, 'trajectory_msgs/msg/JointTrajectory',
                                    little_endian=little_endian))
    assert raw[1] == (1 if little_endian else 0)
    return raw
