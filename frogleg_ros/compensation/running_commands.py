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

"""The commands the compensator has published, kept so a replacement can join them, pure.

A reference that starts in motion and whose stamp falls while the command of an earlier one
runs (after its start, before the end of its reference) replaces it from there: a stop or a
preemption (:mod:`frogleg_ros.planning.handoff`; a new move starts at rest). The compensator then
splices the new command into the one it published
(:func:`frogleg_ros.compensation.replacement.replace_command`), from the state that command leaves
the blade in at the handoff (the model's prediction under it, not a measurement), and publishes
the rest of the spliced command with the handoff as its stamp; the plant takes it as a
replacement (:func:`frogleg_ros.execution.replacement_rules.replacement_state_refusal`).

:class:`PublishedCommands` keeps the last few commands with what they were computed from (the
controller and the reference's samples); each one's :class:`~frogleg_ros.compensation.replacement.
RunningCommand` (command samples and the model's prediction) is computed once, on demand
(:meth:`PublishedCommand.running`), by the compensator right after publishing so that a stop
does not wait for it. :func:`splice` is the replacement, :func:`replacement_points` its
message's points. A reference that starts in motion with no command to join is refused
(:func:`orphan_refusal`).

Times: ROS time in integer nanoseconds, samples every ``dt_ns``; SI units (m, rad, s).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.compensation.replacement import command_state, replace_command, running_command
from frogleg_ros.compensation.replacement import RunningCommand
from frogleg_ros.core.model import motor_angles
from frogleg_ros.core.points import Points

__all__ = ['KEPT', 'PublishedCommand', 'PublishedCommands', 'orphan_refusal',
           'replacement_points', 'splice', 'warm_up']

#: Commands kept: the running one and the few queued behind it.
KEPT = 8
_NS = 1_000_000_000


@dataclass
class PublishedCommand:
    """One published command.

    :ivar origin_ns: when its samples start [ns]: its stamp, or later when the plant
        executes it late (shifted); that of the first command of one spliced by replacements.
    :ivar stamp_ns: its own stamp [ns]; :ivar end_ns: the end of its reference [ns].
    :ivar controller: the controller that computed it.
    :ivar r, theta: (N,) the reference's samples from ``origin_ns`` [m], [rad].
    """

    origin_ns: int
    stamp_ns: int
    end_ns: int
    controller: FeedforwardController
    r: np.ndarray
    theta: np.ndarray
    _running: RunningCommand | None = field(default=None, repr=False)
    #: the commands it dropped when it was added (stamped at or after it), put back if the
    #: plant refuses it
    replaced: tuple[PublishedCommand, ...] = field(default=(), repr=False)

    def running(self) -> RunningCommand:
        """Its command samples and the model's prediction under them (computed once: an FBS
        fit for the FBS controllers, a few ms)."""
        if self._running is None:
            self._running = running_command(self.controller, self.r, self.theta)
        return self._running


class PublishedCommands:
    """The last :data:`KEPT` commands published, in order of their stamps."""

    def __init__(self, size: int = KEPT) -> None:
        self.size = size
        self.commands: list[PublishedCommand] = []

    def add(self, command: PublishedCommand) -> None:
        """A command was published: it replaces those stamped at or after it (a replacement
        drops what was queued after its start, at the plant too)."""
        command.replaced = tuple(c for c in self.commands if c.stamp_ns >= command.stamp_ns)
        self.commands = [c for c in self.commands if c.stamp_ns < command.stamp_ns]
        self.commands.append(command)
        del self.commands[:-self.size]

    def executed(self, stamp_ns: int, start_ns: int) -> None:
        """The plant executes the command stamped ``stamp_ns`` from ``start_ns``: later than
        its stamp when it arrived late (shifted), and its samples run from there."""
        for command in self.commands:
            if command.stamp_ns == stamp_ns and command.origin_ns == stamp_ns != start_ns:
                shift = start_ns - stamp_ns
                command.origin_ns, command.end_ns = start_ns, command.end_ns + shift

    def refused(self, stamp_ns: int) -> bool:
        """The plant refused the command stamped ``stamp_ns``: it never ran, so a later stop
        must not join it; what it had replaced is put back. Returns whether it was kept."""
        for command in self.commands:
            if command.stamp_ns == stamp_ns:
                self.commands.remove(command)
                self.commands = sorted(self.commands + list(command.replaced),
                                       key=lambda c: c.stamp_ns)[-self.size:]
                return True
        return False

    def running_at(self, t_ns: int) -> PublishedCommand | None:
        """The command in force at ``t_ns``: the latest stamped before it whose reference has
        not ended, or None."""
        for command in reversed(self.commands):
            if command.stamp_ns < t_ns:
                return command if t_ns < command.end_ns else None
        return None


def orphan_refusal(velocity: np.ndarray | None, acceleration: np.ndarray | None,
                   stamp: str) -> str | None:
    """Why a reference whose first point is in motion (``velocity``, ``acceleration`` of its
    first point, or None) is refused when no command of this compensator runs at its stamp, or
    None if it starts at rest."""
    moving = any(x is not None and np.any(np.asarray(x) != 0.0)
                 for x in (velocity, acceleration))
    if not moving:
        return None
    return (f'it starts in motion at {stamp} s, but no command of this compensator runs then '
            'for it to replace (a stop or preemption joins the running command); nothing was '
            'commanded')


def splice(running: PublishedCommand, handoff_ns: int, dt_ns: int, r_new, theta_new
           ) -> tuple[RunningCommand, int]:
    """The running command with a new reference from ``handoff_ns`` on.

    :param running: the command in force at the handoff.
    :param handoff_ns: the new reference's stamp [ns]; :param dt_ns: the control period [ns].
    :param r_new, theta_new: (M,) the new reference's samples from the handoff [m], [rad].
    :returns: the spliced command (from ``running.origin_ns``) and the handoff sample h.
    :raises ValueError: if the handoff is not on the running command's grid, too early, or the
        new reference is refused by :func:`~frogleg_ros.compensation.replacement.replace_command`.
    """
    offset = handoff_ns - running.origin_ns
    h, off_grid = divmod(offset, dt_ns)
    if off_grid:
        raise ValueError(f'its stamp is {off_grid} ns off the running command\'s control grid '
                         f'({dt_ns / 1e6:g} ms from {running.origin_ns / _NS:.9f} s): set the '
                         'same control_period on trajectory_generator and the compensator')
    h = int(h)
    command = running.running()
    # the new command spans the new reference (its settle tail included), as any command
    # spans its reference: what the running command would have done after that is replaced
    # anyway, and a fit over it would cost time the handoff lead does not have
    n = h + np.shape(r_new)[0]
    if command.r.size > n > h:
        command = RunningCommand(command.r[:n], command.theta[:n], command.command[:n],
                                 command.prediction[:n], command.dt)
    return replace_command(running.controller, command, h, r_new, theta_new), h


def _motor_state(command: np.ndarray, k: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """Velocity and acceleration of (N, 2) channel samples at indices k, as
    :func:`~frogleg_ros.compensation.replacement.command_state` (five-point central differences; at
    rest within two samples of the end), mapped to the motors (Eq. 3)."""
    n = command.shape[0]
    inside = k + 2 < n
    v = np.zeros((k.size, 2))
    a = np.zeros((k.size, 2))
    ki = k[inside]
    m2, m1, x0, p1, p2 = (command[ki + d] for d in (-2, -1, 0, 1, 2))
    v[inside] = (m2 - 8.0 * m1 + 8.0 * p1 - p2) / (12.0 * dt)
    a[inside] = (-m2 + 16.0 * m1 - 30.0 * x0 + 16.0 * p1 - p2) / (12.0 * dt ** 2)
    return motor_angles(v[:, 0], v[:, 1]), motor_angles(a[:, 0], a[:, 1])


def replacement_points(running: RunningCommand, spliced: RunningCommand, h: int) -> Points:
    """The replacement command's points: every sample of ``spliced`` from h on, t from 0.

    Its first point carries the running command's state at h (what the plant compares it
    with; the spliced command joins it there in value, velocity and acceleration); the others
    carry the spliced samples' own, by central differences.

    :returns: points in :data:`~frogleg_ros.core.messages.COMMAND_JOINTS` order.
    """
    dt = spliced.dt
    k = np.arange(h, spliced.r.size)
    p = spliced.motor[h:]
    v, a = _motor_state(spliced.command, k, dt)
    v0, a0 = zip(*(command_state(running.command[:, i], h, dt) for i in range(2)))
    v[0] = motor_angles(v0[0], v0[1])
    a[0] = motor_angles(a0[0], a0[1])
    ns = np.arange(k.size, dtype=np.int64) * int(round(dt * _NS))
    return Points(ns / _NS, p, v, a)


def warm_up(controller: FeedforwardController) -> None:
    """Run one replacement of a short move through :func:`splice` and
    :func:`replacement_points`, so that the first stop of a process does not pay for the first
    calls of what they use (a cold stop took 80 ms, a warm one 2 ms, in trajectory_generator;
    the compensator's fit is the same kind of code)."""
    dt_ns = int(round(controller.dt * _NS))
    ramp, n = int(round(0.2 / controller.dt)), int(round(0.8 / controller.dt))
    # 10 mm in 0.2 s, then at rest (the shapers need the rest), replaced from mid-ramp by rest
    r = np.full(n, 0.31)
    r[:ramp] = 0.30 + 0.01 * np.sin(np.linspace(0.0, np.pi / 2.0, ramp)) ** 2
    running = PublishedCommand(0, 0, n * dt_ns, controller, r, np.zeros(n))
    h = ramp // 2
    spliced, _ = splice(running, h * dt_ns, dt_ns, np.full(n - h, r[h]), np.zeros(n - h))
    replacement_points(running.running(), spliced, h)
