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

"""A stand-in for the arm in trajectory_generator tests: an ideal arm that executes every
reference exactly (or drops the ones it is told to) and publishes ``joint_states``."""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core.diagnostics import COMMAND_STAMP, format_stamp, stamp_ns
from frogleg_ros.core.interpolation import interpolate
from frogleg_ros.core.messages import REFERENCE_JOINTS, trajectory_to_arrays
from frogleg_ros.core.model import FrogLegModel, motor_angles

__all__ = ['FakeArm']

_NS = 1_000_000_000


class FakeArm(Node):
    """Publishes joint_states every ``period`` (node clock stamps): the motor angles of the
    reference in force, or of ``pose`` (r, theta) before any.

    Like the plant, it says on ``/diagnostics`` that it took each reference (an OK status with
    its ``command_stamp``; a WARN for a copy of one it took, which it executes once), so that
    trajectory_generator does not publish it again.

    :ivar drop: how many of the next references to ignore (a lost reference or command: its
        copies are lost too).
    :ivar publishing: set False to stop publishing (a dead driver).
    :ivar silent: set True to execute references without a word on ``/diagnostics`` (its
        statuses are lost).
    :ivar stall: how many of the next references to accept (its OK status) and then not
        execute (a plant that said yes and did not move).
    """

    def __init__(self, pose=(0.22, 0.0), period: float = 0.01, **kwargs: Any) -> None:
        super().__init__('fake_arm', **kwargs)
        self.model = FrogLegModel()
        self.pose = (float(pose[0]), float(pose[1]))
        self.drop = 0
        self.publishing = True
        self.silent = False
        self.stall = 0
        self.executed: list[int] = []    # stamps of the references executed
        self._refs: list[tuple[int, Any]] = []
        self.pub = self.create_publisher(JointState, 'joint_states', 10)
        self.status_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.dropped: set[int] = set()
        self.create_subscription(JointTrajectory, 'reference', self._on_reference, 10)
        self.create_timer(period, self._tick)

    def _on_reference(self, msg: JointTrajectory) -> None:
        stamp = stamp_ns(msg.header.stamp)
        if self.drop and stamp not in self.executed:
            self.drop -= 1
            self.dropped.add(stamp)
        if stamp in self.dropped:
            return
        copy = stamp in self.executed
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if copy else DiagnosticStatus.OK,
            name=self.get_fully_qualified_name(),
            message='a copy: executed once' if copy else 'command accepted',
            values=[KeyValue(key=COMMAND_STAMP, value=format_stamp(stamp))])
        if not self.silent:
            self.status_pub.publish(DiagnosticArray(status=[status]))
        if copy:
            return
        if self.stall:
            self.stall -= 1
            self.dropped.add(stamp)
            return
        self.executed.append(stamp)
        self._refs.append((stamp, trajectory_to_arrays(msg, REFERENCE_JOINTS).points))

    def state(self, now_ns: int) -> tuple[float, float, float, float]:
        """(r, theta, dr/dt, dtheta/dt) at ``now_ns``."""
        current = [(s, a) for s, a in self._refs if s <= now_ns]
        if not current:
            return (*self.pose, 0.0, 0.0)
        stamp, ref = current[-1]
        t = min((now_ns - stamp) / _NS, float(ref.t[-1]))
        p, v, _ = interpolate(ref.t, ref.p, ref.v, ref.a, t_query=np.array([t]))
        return float(p[0, 0]), float(p[0, 1]), float(v[0, 0]), float(v[0, 1])

    def _tick(self) -> None:
        if not self.publishing:
            return
        now = self.get_clock().now()
        r, theta, rd, thetad = self.state(now.nanoseconds)
        phi = self.model.half_angle(r)
        phid = rd / float(self.model.radial_jacobian(phi))
        msg = JointState()
        msg.header.stamp = now.to_msg()
        msg.name = ['motor_1', 'motor_2', 'retainer_1', 'retainer_2']
        q = motor_angles(phi, theta)
        qd = motor_angles(phid, thetad)
        msg.position = [float(q[0]), float(q[1]), float(q[0]), float(q[1])]
        msg.velocity = [float(qd[0]), float(qd[1]), float(qd[0]), float(qd[1])]
        self.pub.publish(msg)
