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

"""The plant's ``command`` topic: read, check, schedule and report each command.

:class:`PlantCommands` subscribes ``command`` raw and, for each message: reads it with
:mod:`frogleg_ros.core.wire` in Python (rclpy's conversion of a long message would hold the
interpreter lock for ms while the sampling thread waits; an encoding it does not read goes to
rclpy), drops a copy of a command already accepted (:mod:`frogleg_ros.execution.command_identity`),
refuses one in another frame (:mod:`frogleg_ros.core.frames`) or that breaks a rule of
:mod:`frogleg_ros.execution.execution_rules` (workspace, start time, start state, lead-in; and the
start state of a command already pending after it) or of :mod:`frogleg_ros.planning.stop_rules` (a
replacement that jumps, or arrives after its start while a command runs) with an ERROR status, and
schedules the rest on the plant's :class:`~frogleg_ros.execution.command_executor.CommandExecutor`
with an OK status (WARN when it is shifted or the motors jump). The costly parts (the spline, the
workspace checks) run outside the lock the sampling thread waits on; only the short admission
and scheduling hold it. Each callback's span goes to the sampling
thread's trace (:mod:`frogleg_ros.execution.lag_trace`), so a late sample can be matched with it.
"""

from __future__ import annotations

import dataclasses
import time

from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core.diagnostics import format_stamp, stamp_ns
from frogleg_ros.core.frames import frame_refusal
from frogleg_ros.core.interpolation import JointSpline
from frogleg_ros.core.messages import COMMAND_JOINTS, trajectory_to_arrays, TrajectoryError
from frogleg_ros.core.wire import CdrError, read_joint_trajectory
from frogleg_ros.execution.command_identity import ExecutedCommands
from frogleg_ros.execution.execution_rules import (JUMP_WARNING, lead_in_violation,
                                                   pending_start_refusal, start_state_refusal,
                                                   start_time_refusal, WORKSPACE_MARGIN,
                                                   workspace_phi_limits, workspace_violation)
from frogleg_ros.planning.stop_rules import late_replacement_refusal, replacement_state_refusal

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
        self._base_frame = base_frame
        self._max_points = max_points
        self._dt = dt
        self._executed = ExecutedCommands()
        self.phi_limits = workspace_phi_limits(plant.model, WORKSPACE_MARGIN)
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
        command_ns = stamp_ns(msg.header.stamp)
        stamp = format_stamp(command_ns)
        if self._executed.seen(command_ns):
            # its identity is its stamp (frogleg_ros.execution.command_identity): executed once
            text = (f'command stamped {stamp} s was accepted before (two compensators, or '
                    'sent twice): executed once, this copy dropped')
            plant.get_logger().warning(text)
            plant.diagnostics.report(DiagnosticStatus.WARN, text, command_stamp=stamp)
            return
        refusal = frame_refusal(msg.header.frame_id, self._base_frame, 'command')
        if refusal:
            plant.diagnostics.refuse('command', refusal, command_stamp=stamp)
            return
        try:
            traj = trajectory_to_arrays(msg, COMMAND_JOINTS, self._max_points)
        except TrajectoryError as exc:
            plant.diagnostics.refuse('command', str(exc), command_stamp=stamp)
            return
        # the costly part, built once for the check and the executor, before the lock
        spline = JointSpline(traj.t, traj.p, traj.v, traj.a)
        violation = workspace_violation(traj, self.phi_limits, plant.model, self._dt, spline)
        if violation:
            plant.diagnostics.refuse('command', violation, command_stamp=stamp)
            return
        with plant.lock:   # the sampling thread reads the executor between these lines
            refusal, start, state, replacing = self._admit(traj, command_ns, stamp, spline)
        # the lead-in's check builds a spline too: outside the lock. Only this callback adds
        # commands (the executor runs one at a time), so the state at the start still holds.
        refusal = refusal or lead_in_violation(traj, state, self.phi_limits, plant.model,
                                               self._dt)
        if refusal:   # received: as in the OK status (a sender can tell how late it came)
            plant.diagnostics.refuse('command', refusal, command_stamp=stamp,
                                     received=format_stamp(received_ns))
            return
        with plant.lock:
            now = plant.sim_time
            # a replacement replaces what was to follow the running command too (JTC)
            dropped = plant.command_executor.drop_after(start) if replacing else []
            scheduled = plant.command_executor.add(dataclasses.replace(traj, start=start), now,
                                                   spline)
        self._executed.add(command_ns)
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

    def _admit(self, traj, stamp_ns: int, stamp: str, spline: JointSpline):
        """Check a validated command against the plant's clock and motor angles (with the lock
        held): (refusal or None, its start [s], the motors' (p, v, a) at that start, the
        running command it replaces or None)."""
        plant = self._plant
        plant.start_clock()
        now = plant.sim_time
        start = now if stamp_ns == 0 else (stamp_ns - plant.start_time_ns) / _NS
        refusal = start_time_refusal(start, now, stamp, plant.stamp_ns / _NS)
        if refusal is None and start < now and plant.command_executor.running_at(now) is not None:
            refusal = late_replacement_refusal(now - start, stamp)
        state = replacing = None
        if refusal is None:
            state = [x[0] for x in plant.command_executor.state_at(np.array([max(start, now)]))]
            if float(traj.t[0]) == 0.0:
                replacing = plant.command_executor.running_at(start)
            if replacing is not None:
                # a replacement from its first point: it must join what runs (stop_rules);
                # what was pending after it is dropped, so it is not checked against that
                refusal = replacement_state_refusal(
                    (traj.p[0], None if traj.v is None else traj.v[0],
                     None if traj.a is None else traj.a[0]), state)
            else:
                refusal = start_state_refusal(traj.p[0], state[0], float(traj.t[0]))
        if refusal is None and replacing is None:
            refusal = self._pending_refusal(traj, max(start, now), spline)
        return refusal, start, state, replacing

    def _pending_refusal(self, traj, begin: float, spline: JointSpline) -> str | None:
        """:func:`~frogleg_ros.execution.execution_rules.pending_start_refusal` against the command
        pending next after ``begin``, if any."""
        plant = self._plant
        pending = plant.command_executor.pending_after(begin)
        if pending is None:
            return None
        at = format_stamp(plant.start_time_ns + int(round(pending.requested_start * _NS)))
        return pending_start_refusal(traj, spline, begin, pending.start, pending.source.p[0],
                                     float(pending.source.t[0]), at)
