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

"""Whether the plant takes a received motor command: every rule in one pass, pure Python.

:meth:`CommandAdmission.judge` takes a decoded ``JointTrajectory`` and answers with one
verdict, checking in this order (the first that fails decides):

1. a copy of a command accepted before is dropped (:class:`Dropped`; its identity is its stamp,
   :mod:`frogleg_ros.execution.command_identity`);
2. a command in another frame (:func:`frogleg_ros.core.frames.frame_refusal`) or that is not a
   valid motor trajectory (:func:`frogleg_ros.core.messages.trajectory_to_arrays`) is refused
   (:class:`Refused`);
3. so is one that leaves the workspace (:func:`~frogleg_ros.execution.execution_rules.
   workspace_violation`), starts too far ahead of the plant's clock, is a replacement that
   arrives after its start while a command runs or does not join the running command
   (:mod:`frogleg_ros.execution.replacement_rules`), starts away from the motors, would make a
   command pending after it jump, or whose lead-in leaves the workspace
   (:mod:`frogleg_ros.execution.execution_rules`);
4. the rest is :class:`Accepted`: the caller schedules it on the
   :class:`~frogleg_ros.execution.command_executor.CommandExecutor`.

The costly parts (the spline, the workspace checks) run outside the lock the plant's sampling
thread waits on; only the checks against the clock and the executor hold it.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
import dataclasses
from dataclasses import dataclass
from typing import Protocol, TYPE_CHECKING

import numpy as np

from frogleg_ros.core.diagnostics import format_stamp, stamp_ns
from frogleg_ros.core.frames import frame_refusal
from frogleg_ros.core.interpolation import JointSpline
from frogleg_ros.core.messages import COMMAND_JOINTS, trajectory_to_arrays, TrajectoryError
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.points import Points, StampedPoints
from frogleg_ros.execution.command_executor import CommandExecutor, ScheduledTrajectory
from frogleg_ros.execution.command_identity import ExecutedCommands
from frogleg_ros.execution.execution_rules import (lead_in_violation, pending_start_refusal,
                                                   start_state_refusal, start_time_refusal,
                                                   WORKSPACE_MARGIN, workspace_phi_limits,
                                                   workspace_violation)
from frogleg_ros.execution.replacement_rules import (late_replacement_refusal,
                                                     replacement_state_refusal)

if TYPE_CHECKING:
    from trajectory_msgs.msg import JointTrajectory

__all__ = ['Accepted', 'CommandAdmission', 'Dropped', 'PlantClock', 'Refused']

_NS = 1_000_000_000


class PlantClock(Protocol):
    """The plant's clock as the admission reads it (read with the plant's lock held)."""

    def start_clock(self) -> None:
        """Start the clock if it has not started (a command may come before any sample)."""

    @property
    def sim_time(self) -> float:
        """The time of the last sample [s, from the first sample]."""

    @property
    def stamp_ns(self) -> int:
        """The ROS time of the last sample [ns]."""

    @property
    def start_time_ns(self) -> int:
        """The ROS time of the first sample [ns]."""


@dataclass(frozen=True)
class Dropped:
    """A copy of a command accepted before: executed once, this copy dropped (a warning).

    :ivar stamp: its ``header.stamp`` as text; :ivar reason: the warning's text.
    """

    stamp: str
    reason: str


@dataclass(frozen=True)
class Refused:
    """A command the plant does not execute (an error).

    :ivar stamp: its ``header.stamp`` as text; :ivar reason: why, and what to do.
    """

    stamp: str
    reason: str


@dataclass(frozen=True)
class Accepted:
    """A command to schedule.

    :ivar stamp: its ``header.stamp`` as text.
    :ivar trajectory: its points, ``start`` in the executor's time base [s].
    :ivar spline: ``JointSpline`` of its own points, for the executor.
    :ivar replacing: the running command it replaces from its start (what was pending after
        that start is to be dropped), or None.
    """

    stamp: str
    trajectory: StampedPoints
    spline: JointSpline
    replacing: ScheduledTrajectory | None


class CommandAdmission:
    """The plant's rules for a received command, applied in one pass.

    :param model: the plant's arm (the workspace; refusals state radii).
    :param base_frame: the frame commands must be in.
    :param max_points: the most points a command may have.
    :param dt: the control period [s] (the workspace checks' sampling).
    """

    def __init__(self, model: FrogLegModel, base_frame: str, max_points: int,
                 dt: float) -> None:
        self._model = model
        self._base_frame = base_frame
        self._max_points = max_points
        self._dt = dt
        self._executed = ExecutedCommands()
        #: (low, high) phi [rad] a command may reach (the workspace plus its margin)
        self.phi_limits = workspace_phi_limits(model, WORKSPACE_MARGIN)

    def judge(self, msg: JointTrajectory, executor: CommandExecutor, clock: PlantClock,
              lock: AbstractContextManager) -> Dropped | Refused | Accepted:
        """The verdict on one received command. An accepted command's stamp is remembered as
        executed: the caller schedules every command accepted.

        :param msg: the command as decoded (a ``JointTrajectory`` or
            :func:`frogleg_ros.core.wire.read_joint_trajectory`'s view of one).
        :param executor: the plant's executor; :param clock: the plant's clock.
        :param lock: held while the clock and the executor are read (the sampling thread
            changes them under it).
        """
        command_ns = stamp_ns(msg.header.stamp)
        stamp = format_stamp(command_ns)
        if self._executed.seen(command_ns):
            return Dropped(stamp, f'command stamped {stamp} s was accepted before (two '
                           'compensators, or sent twice): executed once, this copy dropped')
        refusal = frame_refusal(msg.header.frame_id, self._base_frame, 'command')
        if refusal:
            return Refused(stamp, refusal)
        try:
            received = trajectory_to_arrays(msg, COMMAND_JOINTS, self._max_points)
        except TrajectoryError as exc:
            return Refused(stamp, str(exc))
        traj = received.points
        # the costly part, built once for the check and the executor, before the lock
        spline = JointSpline(traj.t, traj.p, traj.v, traj.a)
        violation = workspace_violation(traj, self.phi_limits, self._model, self._dt, spline)
        if violation:
            return Refused(stamp, violation)
        with lock:   # the sampling thread reads the executor between these lines
            refusal, start, state, replacing = self._admit(traj, command_ns, stamp, spline,
                                                           executor, clock)
        # the lead-in's check builds a spline too: outside the lock. Only the plant's command
        # callback adds commands (the executor runs one at a time), so the state at the
        # start still holds.
        refusal = refusal or lead_in_violation(traj, state, self.phi_limits, self._model,
                                               self._dt)
        if refusal:
            return Refused(stamp, refusal)
        self._executed.add(command_ns)
        return Accepted(stamp, dataclasses.replace(received, start=start), spline, replacing)

    def _admit(self, traj: Points, command_ns: int, stamp: str, spline: JointSpline,
               executor: CommandExecutor, clock: PlantClock):
        """Check a validated command against the plant's clock and motor angles (with the lock
        held): (refusal or None, its start [s], the motors' (p, v, a) at that start, the
        running command it replaces or None)."""
        clock.start_clock()
        now = clock.sim_time
        start = now if command_ns == 0 else (command_ns - clock.start_time_ns) / _NS
        refusal = start_time_refusal(start, now, stamp, clock.stamp_ns / _NS)
        if refusal is None and start < now and executor.running_at(now) is not None:
            refusal = late_replacement_refusal(now - start, stamp)
        state = replacing = None
        if refusal is None:
            state = [x[0] for x in executor.state_at(np.array([max(start, now)]))]
            if float(traj.t[0]) == 0.0:
                replacing = executor.running_at(start)
            if replacing is not None:
                # a replacement from its first point: it must join what runs
                # (replacement_rules); what was pending after it is dropped, so it is not
                # checked against that
                refusal = replacement_state_refusal(
                    (traj.p[0], None if traj.v is None else traj.v[0],
                     None if traj.a is None else traj.a[0]), state)
            else:
                refusal = start_state_refusal(traj.p[0], state[0], float(traj.t[0]))
        if refusal is None and replacing is None:
            refusal = self._pending_refusal(traj, max(start, now), spline, executor, clock)
        return refusal, start, state, replacing

    @staticmethod
    def _pending_refusal(traj: Points, begin: float, spline: JointSpline,
                         executor: CommandExecutor, clock: PlantClock) -> str | None:
        """:func:`~frogleg_ros.execution.execution_rules.pending_start_refusal` against the
        command pending next after ``begin``, if any."""
        pending = executor.pending_after(begin)
        if pending is None:
            return None
        at = format_stamp(clock.start_time_ns + int(round(pending.requested_start * _NS)))
        return pending_start_refusal(traj, spline, begin, pending.start, pending.source.p[0],
                                     float(pending.source.t[0]), at)
