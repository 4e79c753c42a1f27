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

"""Which samples belong to which executed move, pure numpy: model_estimator's bookkeeping.

:class:`SensorBuffer` keeps the last samples of joint_states (commanded motor angles and
retainer angles) and of blade_imu (the radial acceleration), each by its stamp, and gives the
samples of a time window as :class:`~frogleg_ros.estimation.samples.MoveSamples`: the
joint_states stamps in the window, with the acceleration of the same stamp (NaN where blade_imu has
none: the rules then refuse the move,
:func:`~frogleg_ros.estimation.estimation_rules.samples_refusal`).

:class:`MoveLog` keeps the moves the plant executes (its OK or WARN status per command:
``command_stamp``, ``start``, ``duration``; doc/interfaces.md) and says which have ended,
their settle tail included, by a time on the plant's clock (the latest sample stamp: the
robot's time, not this process's), and whether a move executes at a time (nothing is changed
in the compensator then). Stamps are int64 ns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frogleg_ros.estimation.samples import MoveSamples

__all__ = ['Move', 'MoveLog', 'SensorBuffer']


@dataclass(frozen=True)
class Move:
    """One executed command.

    :ivar command_stamp_ns: its ``header.stamp`` [ns] (its identity).
    :ivar start_ns: when the plant executes it [ns, plant time].
    :ivar end_ns: when its last point is reached [ns].
    :ivar shift_s: how much later than its stamp it was executed [s] (0: on time).
    """

    command_stamp_ns: int
    start_ns: int
    end_ns: int
    shift_s: float = 0.0


class MoveLog:
    """The moves the plant executes, oldest first.

    :param tail_ns: samples after a move's end that belong to it (its settling) [ns].
    :param keep: moves kept after they ended, to answer :meth:`executing` (and to drop a
        status repeated).
    """

    def __init__(self, tail_ns: int, keep: int = 64) -> None:
        if tail_ns < 0:
            raise ValueError(f'settle tail {tail_ns} ns must be >= 0')
        self.tail_ns = int(tail_ns)
        self._keep = int(keep)
        self._moves: list[Move] = []
        self._done: set[int] = set()

    def executed(self, move: Move) -> bool:
        """Note a move the plant said it executes; a command stamp seen before is ignored.

        :returns: whether it was new.
        """
        if move.end_ns < move.start_ns:
            raise ValueError(f'move {move.command_stamp_ns} ends at {move.end_ns} ns, before '
                             f'its start {move.start_ns} ns')
        if any(m.command_stamp_ns == move.command_stamp_ns for m in self._moves):
            return False
        self._moves.append(move)
        self._moves.sort(key=lambda m: m.start_ns)
        del self._moves[:-self._keep]
        self._done &= {m.command_stamp_ns for m in self._moves}
        return True

    def ended(self, now_ns: int) -> list[Move]:
        """The moves whose window (start to end plus the tail) is over at ``now_ns`` and that
        were not returned before, oldest first."""
        out = [m for m in self._moves
               if m.end_ns + self.tail_ns <= now_ns and m.command_stamp_ns not in self._done]
        self._done.update(m.command_stamp_ns for m in out)
        return out

    def executing(self, now_ns: int) -> bool:
        """Whether a move executes at ``now_ns`` (its start <= now < its end)."""
        return any(m.start_ns <= now_ns < m.end_ns for m in self._moves)

    def window(self, move: Move) -> tuple[int, int]:
        """(first, last) stamp [ns] of a move's samples, both included."""
        return move.start_ns, move.end_ns + self.tail_ns


class _Ring:
    """The last ``capacity`` rows of (stamp, values), in arrival order."""

    def __init__(self, capacity: int, width: int) -> None:
        self.t = np.zeros(capacity, dtype=np.int64)
        self.v = np.zeros((capacity, width))
        self.count = 0

    def add(self, t_ns: int, values) -> None:
        i = self.count % self.t.size
        self.t[i] = t_ns
        self.v[i] = values
        self.count += 1

    def rows(self) -> tuple[np.ndarray, np.ndarray]:
        """Every row held, oldest first."""
        n = self.t.size
        if self.count <= n:
            return self.t[:self.count], self.v[:self.count]
        i = self.count % n
        order = np.r_[i:n, 0:i]
        return self.t[order], self.v[order]


class SensorBuffer:
    """The last samples of joint_states and blade_imu.

    :param capacity: samples kept per topic (60 s at 1 kHz by default); a move longer than
        that loses its first samples (and is refused by the rules).
    :param dt: the control period [s], the samples' :attr:`MoveSamples.dt`.
    """

    def __init__(self, dt: float, capacity: int = 60_000) -> None:
        if capacity < 1:
            raise ValueError(f'capacity = {capacity} samples must be >= 1')
        self.dt = float(dt)
        self._joints = _Ring(capacity, 4)
        self._accel = _Ring(capacity, 1)
        #: the latest joint_states stamp [ns] (the plant's time), or None before the first
        self.latest_ns: int | None = None

    def add_joint_state(self, t_ns: int, motor_1: float, motor_2: float, retainer_1: float,
                        retainer_2: float) -> None:
        """One joint_states sample (commanded motor angles, retainer angles [rad])."""
        self._joints.add(t_ns, (motor_1, motor_2, retainer_1, retainer_2))
        if self.latest_ns is None or t_ns > self.latest_ns:
            self.latest_ns = t_ns

    def add_acceleration(self, t_ns: int, radial: float) -> None:
        """One blade_imu sample (radial acceleration in the blade frame [m/s^2])."""
        self._accel.add(t_ns, (radial,))

    def samples(self, first_ns: int, last_ns: int) -> MoveSamples:
        """The joint_states samples stamped in [first_ns, last_ns], in stamp order, with the
        acceleration of each stamp (NaN where blade_imu has none; None if it has none at all
        in the window)."""
        t, v = self._joints.rows()
        keep = (t >= first_ns) & (t <= last_ns)
        t, v = t[keep], v[keep]
        order = np.argsort(t, kind='stable')
        t, v = t[order], v[order]
        ta, va = self._accel.rows()
        inside = (ta >= first_ns) & (ta <= last_ns)
        accel = None
        if np.any(inside):
            ta, va = ta[inside], va[inside, 0]
            accel = np.full(t.size, np.nan)
            _, i_joint, i_accel = np.intersect1d(t, ta, assume_unique=False,
                                                 return_indices=True)
            accel[i_joint] = va[i_accel]
        return MoveSamples(t, v[:, :2], v[:, 2:], accel, self.dt)
