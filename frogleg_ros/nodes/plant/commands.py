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

"""The plant's ``command`` topic: read each command, have it judged, schedule and report it.

:class:`PlantCommands` subscribes ``command`` raw and, for each message: reads it with
:mod:`frogleg_ros.core.wire` in Python (rclpy's conversion of a long message would hold the
interpreter lock for ms while the sampling thread waits; an encoding it does not read goes to
rclpy), has :class:`frogleg_ros.execution.admission.CommandAdmission` judge it in one pass
(a copy of a command accepted before is dropped with a WARN status; a command that breaks a
rule is refused with an ERROR status), and schedules an accepted one on the plant's
:class:`~frogleg_ros.execution.command_executor.CommandExecutor` with an OK status (WARN when
it is shifted or the motors jump). The scheduling holds the lock the sampling thread waits on.
Each callback's span goes to the sampling thread's trace
(:mod:`frogleg_ros.execution.lag_trace`), so a late sample can be matched with it.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core.diagnostics import format_stamp
from frogleg_ros.core.wire import CdrError, read_joint_trajectory
from frogleg_ros.execution.admission import CommandAdmission, Dropped, Refused
from frogleg_ros.execution.execution_rules import JUMP_WARNING

__all__ = ['PlantCommands']

_NS = 1_000_000_000


class PlantCommands:
    """The ``command`` subscription of ``plant`` (a :class:`frogleg_ros.nodes.plant.node.Plant`).

    :param plant: the node; its ``command_executor``, ``model``, ``lock``, clock
        (``sim_time``, ``stamp_ns``, ``start_time_ns``) and diagnostics are used.
    :param base_frame: the frame commands must be in.
    :param max_points: the most points a command may have.
    :param dt: the control period [s] (the workspace checks' sampling).
    """

    def __init__(self, plant, base_frame: str, max_points: int, dt: float) -> None:
        self._plant = plant
        self._admission = CommandAdmission(plant.model, base_frame, max_points, dt)
        #: (low, high) phi [rad] a command may reach (the workspace plus its margin)
        self.phi_limits = self._admission.phi_limits
        plant.create_subscription(JointTrajectory, 'command', self.on_command,
                                  QoSProfile(depth=10), raw=True)

    def on_command(self, data: bytes) -> None:
        """The subscription's callback: :meth:`_command`, its span marked in the trace."""
        start_ns = time.monotonic_ns()
        try:
            self._command(data, self._plant.get_clock().now().nanoseconds)
        finally:
            sampler = self._plant.sampler
            if sampler is not None:   # what a late sample may coincide with
                sampler.trace.event(start_ns, time.monotonic_ns(),
                                    f'command callback ({len(data)} bytes)')

    def _command(self, data: bytes, received_ns: int) -> None:
        plant = self._plant
        try:
            msg = read_joint_trajectory(data)
        except CdrError as exc:   # an encoding frogleg_ros.core.wire does not read: rclpy's
            try:
                msg = deserialize_message(data, JointTrajectory)
            except Exception:   # noqa: BLE001 (rclpy raises several kinds for bad data)
                plant.diagnostics.refuse('command', f'its data could not be read ({exc}); '
                                         'send a trajectory_msgs/msg/JointTrajectory')
                return
        verdict = self._admission.judge(msg, plant.command_executor, plant, plant.lock)
        stamp = verdict.stamp
        if isinstance(verdict, Dropped):
            plant.get_logger().warning(verdict.reason)
            plant.diagnostics.report(DiagnosticStatus.WARN, verdict.reason, command_stamp=stamp)
            return
        if isinstance(verdict, Refused):   # received, as in the OK status: how late it came
            plant.diagnostics.refuse('command', verdict.reason, command_stamp=stamp,
                                     received=format_stamp(received_ns))
            return
        replacing = verdict.replacing
        with plant.lock:
            now = plant.sim_time
            # a replacement replaces what was to follow the running command too (JTC)
            dropped = (plant.command_executor.drop_after(verdict.trajectory.start) if replacing
                       else [])
            scheduled = plant.command_executor.add(verdict.trajectory, now, verdict.spline)
        start_ns = plant.start_time_ns + int(round(scheduled.start * _NS))
        # start: when it is executed (ROS time); shift: how much later than its stamp
        # received: when the command reached this callback (the node's ROS clock), so its
        # sender can tell how long it took to get here
        values = dict(command_stamp=stamp, received=format_stamp(received_ns),
                      start=format_stamp(start_ns),
                      shift=f'{scheduled.start - scheduled.requested_start:.9f}',
                      points=len(msg.points), duration=f'{scheduled.duration:.6f}')
        if replacing:
            values['replaces'] = format_stamp(plant.start_time_ns + int(round(
                replacing.requested_start * _NS)))
        if dropped:
            values['dropped'] = ' '.join(format_stamp(plant.start_time_ns + int(round(
                d.requested_start * _NS))) for d in dropped)
        if scheduled.shifted:
            text = (f'command stamped {stamp} s arrived {now - scheduled.requested_start:.4f} s '
                    'after its start: executing it from now, shifted')
            plant.get_logger().warning(text)
            plant.diagnostics.report(DiagnosticStatus.WARN, text, **values)
        elif scheduled.jump > JUMP_WARNING:
            text = (f'command stamped {stamp} s starts {scheduled.jump:.4f} rad away from the '
                    'motor angles: the motors jump')
            plant.get_logger().warning(text)
            plant.diagnostics.report(DiagnosticStatus.WARN, text, **values)
        else:   # the status first: the sender waits for it. The line at DEBUG: an rclpy log
            # call costs ~0.3 ms of CPU (inspect), on this thread at SCHED_FIFO in realtime
            # mode; at INFO it raised bench_latency's p95 by 0.4-1.6 ms in four rounds
            plant.diagnostics.ok('command accepted', **values)
            plant.get_logger().debug(f'command stamped {stamp} s: {len(msg.points)} points, '
                                     f'{scheduled.duration:.3f} s')
