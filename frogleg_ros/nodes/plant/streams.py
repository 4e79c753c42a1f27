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

"""The plant's sensor topics, published raw from pre-serialized messages.

:class:`SensorStreams` publishes ``joint_states``, ``blade_pose``, ``blade_imu`` (and ``/clock``
in fast mode: once per batch, at its last sample's time, first) for a batch of samples, each
message a :class:`frogleg_ros.core.wire.RawLayout` copy
with its stamp and values filled in: no Python-to-C message conversion per sample.
``joint_states`` velocities are the command's interpolated motor velocities and the retainer
rates; ``blade_imu`` has no gravity (z = 0) and its x, y covariance is ``accel_noise``^2 (0:
unknown).
"""

from __future__ import annotations

import math
import time

from geometry_msgs.msg import PoseStamped
import numpy as np
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState

from frogleg_ros.core.frames import BASE_FRAME
from frogleg_ros.core.wire import RawLayout

__all__ = ['BASE_FRAME', 'BLADE_FRAME', 'JOINT_NAMES', 'SENSOR_DEPTH', 'SensorStreams',
           'planar_pose']

_NS = 1_000_000_000
#: joint_states names: the commanded motor angles, then the outer magnet retainers.
JOINT_NAMES = ['motor_1', 'motor_2', 'retainer_1', 'retainer_2']
BLADE_FRAME = 'blade'
#: A one-sample publish (three messages) longer than this is marked in the trace [ns].
SLOW_PUBLISH_NS = 500_000
#: Sensor topics and /clock keep this many messages (doc/interfaces.md: 1000 at 1 kHz).
SENSOR_DEPTH = 1000


class SensorStreams:
    """The publishers and message layouts of the plant's samples.

    :param node: the plant node, which owns the publishers.
    :param accel_noise: the IMU noise std [m/s^2], for its covariance.
    :param with_clock: also publish each sample's time on ``/clock`` (fast mode), first.
    :param base_frame: blade_pose's frame_id.
    """

    def __init__(self, node: Node, accel_noise: float, with_clock: bool,
                 base_frame: str = BASE_FRAME) -> None:
        qos = QoSProfile(depth=SENSOR_DEPTH)
        self._pub_js = node.create_publisher(JointState, 'joint_states', qos)
        self._pub_pose = node.create_publisher(PoseStamped, 'blade_pose', qos)
        self._pub_imu = node.create_publisher(Imu, 'blade_imu', qos)
        self._pub_clock = node.create_publisher(ClockMsg, '/clock', qos) if with_clock else None
        #: a :class:`frogleg_ros.execution.lag_trace.LagTrace` that slow publishes are marked in
        self.trace = None
        #: messages published per topic
        self.published = {'joint_states': 0, 'blade_pose': 0, 'blade_imu': 0, 'clock': 0}
        # serialized layouts of the published messages: only stamps and values change
        stamp = {'sec': ('header.stamp.sec', '<i4', 1),
                 'nanosec': ('header.stamp.nanosec', '<u4', 1)}
        js = JointState(name=list(JOINT_NAMES))
        self._js = RawLayout(js, {**stamp, 'position': ('position', '<f8', 4),
                                  'velocity': ('velocity', '<f8', 4)})
        pose = PoseStamped()
        pose.header.frame_id = base_frame
        pose.pose.orientation.w = 1.0
        self._pose = RawLayout(pose, {**stamp, 'x': ('pose.position.x', '<f8', 1),
                                      'y': ('pose.position.y', '<f8', 1),
                                      'qz': ('pose.orientation.z', '<f8', 1),
                                      'qw': ('pose.orientation.w', '<f8', 1)})
        imu = Imu()
        imu.header.frame_id = BLADE_FRAME
        imu.orientation_covariance[0] = -1.0       # orientation unknown
        imu.angular_velocity_covariance[0] = -1.0  # angular velocity unknown
        var = float(accel_noise) ** 2
        imu.linear_acceleration_covariance[0] = var
        imu.linear_acceleration_covariance[4] = var
        self._imu = RawLayout(imu, {**stamp, 'ax': ('linear_acceleration.x', '<f8', 1),
                                    'ay': ('linear_acceleration.y', '<f8', 1)})
        self._clock_layout = RawLayout(ClockMsg(), {'sec': ('clock.sec', '<i4', 1),
                                                    'nanosec': ('clock.nanosec', '<u4', 1)})

    def publish(self, stamps_ns: np.ndarray, motor: np.ndarray, motor_velocity: np.ndarray,
                m) -> None:
        """Publish the samples at ``stamps_ns`` [ns, ROS time]: commanded motor angles and
        velocities (N, 2) and the robot's
        :class:`~frogleg_ros.execution.simulated_robot.Measurements`."""
        n = stamps_ns.size
        if n == 1 and self._pub_clock is None:
            (q1, q2), (w1, w2) = m.retainer[0].tolist(), m.velocity[0].tolist()
            self.publish_one(int(stamps_ns[0]), motor[0].tolist(), motor_velocity[0].tolist(),
                             (q1, q2, w1, w2, float(m.r[0]), float(m.theta[0]),
                              float(m.accel_radial[0]), float(m.accel_tangential[0])))
            return
        sec, nsec = stamps_ns // _NS, stamps_ns % _NS
        js = self._js.batch(n)
        js['sec'], js['nanosec'] = sec, nsec
        js['position'][:, :2], js['position'][:, 2:] = motor, m.retainer
        js['velocity'][:, :2], js['velocity'][:, 2:] = motor_velocity, m.velocity
        pose = self._pose.batch(n)
        pose['sec'], pose['nanosec'] = sec, nsec
        pose['x'], pose['y'], pose['qz'], pose['qw'] = planar_pose(m.r, m.theta)
        imu = self._imu.batch(n)
        imu['sec'], imu['nanosec'] = sec, nsec
        imu['ax'], imu['ay'] = m.accel_radial, m.accel_tangential
        js_raw = self._js.messages(js)
        pose_raw = self._pose.messages(pose)
        imu_raw = self._imu.messages(imu)
        pub_js, pub_pose, pub_imu = (self._pub_js.publish, self._pub_pose.publish,
                                     self._pub_imu.publish)
        published = self.published
        if self._pub_clock is not None:
            # one /clock per batch, at its last sample's time, before the batch: no sample
            # is stamped after the clock, and the nodes on simulated time handle one clock
            # message per step instead of one per sample
            self._pub_clock.publish(self._clock_layout.message(int(sec[-1]), int(nsec[-1])))
            published['clock'] += 1
            for i in range(n):
                pub_js(js_raw[i])
                pub_pose(pose_raw[i])
                pub_imu(imu_raw[i])
        else:
            for i in range(n):
                pub_js(js_raw[i])
                pub_pose(pose_raw[i])
                pub_imu(imu_raw[i])
        published['joint_states'] += n
        published['blade_pose'] += n
        published['blade_imu'] += n

    def publish_one(self, stamp_ns: int, motor: list[float], motor_velocity: list[float],
                    sample: tuple[float, ...]) -> None:
        """One realtime sample from floats: the messages of :meth:`publish`, packed field by
        field (no numpy call per sample).

        :param stamp_ns: its stamp [ns, ROS time].
        :param motor: the commanded motor angles; :param motor_velocity: their rates.
        :param sample: :meth:`frogleg_ros.execution.simulated_robot.SimulatedRobot.step`'s (q1, q2,
            qdot1, qdot2, r, theta, accel_radial, accel_tangential).
        """
        sec, nsec = divmod(stamp_ns, _NS)
        q1, q2, w1, w2, r, theta, acc_r, acc_t = sample
        half = 0.5 * theta
        self.send_one(
            self._js.message(sec, nsec, motor[0], motor[1], q1, q2, motor_velocity[0],
                             motor_velocity[1], w1, w2),
            self._pose.message(sec, nsec, r * math.cos(theta), r * math.sin(theta),
                               math.sin(half), math.cos(half)),
            self._imu.message(sec, nsec, acc_r, acc_t))

    def send_one(self, js: bytes, pose: bytes, imu: bytes) -> None:
        """Publish one sample's serialized messages; a publish that blocks (the middleware
        holding the writer, e.g. to resend to a reader that lost samples) longer than
        :data:`SLOW_PUBLISH_NS` goes to :attr:`trace`."""
        start = time.monotonic_ns()
        self._pub_js.publish(js)
        self._pub_pose.publish(pose)
        self._pub_imu.publish(imu)
        end = time.monotonic_ns()
        if end - start > SLOW_PUBLISH_NS and self.trace is not None:
            self.trace.event(start, end, 'publish of one sample blocked')
        published = self.published
        published['joint_states'] += 1
        published['blade_pose'] += 1
        published['blade_imu'] += 1


def planar_pose(r, theta):
    """blade_pose's (x, y, qz, qw): the blade at radius r, direction theta (yaw), in
    frogleg_base; floats or arrays."""
    half = 0.5 * theta
    return r * np.cos(theta), r * np.sin(theta), np.sin(half), np.cos(half)
