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

"""The commands of recent references, kept by what the reference is (pure Python, no rclpy).

A wafer handler moves between the same stations all day: the trajectory generator plans the
same goal from the same start to the same reference, bit for bit (ruckig is deterministic), and
the feedforward of Eqs. 7-10 is a deterministic function of the reference, the model and the
controller's settings. :class:`CommandCache` keeps the last commands computed, by the
reference's content (its times from the start and its joint states, not its stamp, which only
says when it starts), so a move seen before is commanded without solving Eq. 8 again: the same
points, the same bytes.

A cached command is only reused while the controller
(:class:`~frogleg_ros.compensation.controller.CompensatorController`: the model, the
controller and its settings, the control period and the sample limit) is the very object it
was computed with: a parameter change builds a new one, and the cache starts over.

The compensator also keeps the command's bytes by the reference's bytes (:meth:`CommandCache.
stamped`): a JointTrajectory in little-endian CDR starts with its encapsulation (4 bytes) and
its header's stamp (8 bytes), so two references whose bytes differ only there are the same
reference starting at another time, and the command is the one sent before with the new stamp
in the same place: no message is read, no array built.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from frogleg_ros.core.defaults import COMMAND_CACHE_SIZE
from frogleg_ros.core.points import Points, readonly_points
from frogleg_ros.core.wire import CDR_LE, HEADER_STAMP

__all__ = ['CommandCache', 'reference_key']


def reference_key(reference: Points) -> bytes:
    """What a reference is, as bytes: its times from the start and its joint states (shape and
    values; absent velocities or accelerations differ from zeros), not its stamp or frame."""
    parts = []
    for array in (reference.t, reference.p, reference.v, reference.a):
        if array is None:
            parts.append(b'-')
            continue
        array = np.ascontiguousarray(array, dtype=np.float64)
        parts.append(repr(array.shape).encode() + array.tobytes())
    return b'|'.join(parts)


def _without_stamp(data: bytes) -> bytes:
    """A message's bytes but its header.stamp: what it is, whenever it starts."""
    return data[:HEADER_STAMP.start] + data[HEADER_STAMP.stop:]


class CommandCache:
    """The last ``size`` commands computed, least recently used dropped first.

    :param size: how many are kept; 0 keeps none (every command is computed).
    :raises ValueError: if ``size`` is negative.
    """

    def __init__(self, size: int = COMMAND_CACHE_SIZE) -> None:
        if size < 0:
            raise ValueError(f'command cache size = {size!r}; use 0 (off) or more')
        self.size = size
        self._controller = None
        self._entries: OrderedDict[bytes, Points] = OrderedDict()
        #: reference bytes but the stamp -> (command bytes, its point count)
        self._stamped: OrderedDict[bytes, tuple[bytes, int]] = OrderedDict()
        #: how many commands were reused and computed since the start
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._entries)

    def clear(self) -> None:
        """Forget every command kept."""
        self._entries.clear()
        self._stamped.clear()

    def _use(self, controller) -> None:
        """Start over unless ``controller`` is the one the kept commands were computed with."""
        if controller is not self._controller:
            self.clear()
            self._controller = controller

    def stamped(self, reference: bytes, controller) -> tuple[bytes, int] | None:
        """The command's bytes for a reference (its serialized JointTrajectory) whose bytes
        but its stamp are those of one commanded before with ``controller``: that command
        with this reference's stamp copied into its header, and its point count; None if
        none was (or the data is not little-endian plain CDR, or the cache is off).
        """
        self._use(controller)
        if self.size == 0 or len(reference) < HEADER_STAMP.stop or reference[:4] != CDR_LE:
            return None
        key = _without_stamp(reference)
        kept = self._stamped.get(key)
        if kept is None:
            return None
        self._stamped.move_to_end(key)
        self.hits += 1
        command, points = kept
        restamped = (command[:HEADER_STAMP.start] + reference[HEADER_STAMP]
                     + command[HEADER_STAMP.stop:])
        return restamped, points

    def keep_stamped(self, reference: bytes, command: bytes, points: int) -> None:
        """Keep ``command`` (bytes, ``points`` points), computed for ``reference`` (bytes)
        with the controller of the last :meth:`stamped` or :meth:`command` call, whose stamp
        it carries; not kept unless both are little-endian plain CDR."""
        if (self.size == 0 or self._controller is None or len(reference) < HEADER_STAMP.stop
                or reference[:4] != CDR_LE
                or command[:4] != CDR_LE or command[HEADER_STAMP] != reference[HEADER_STAMP]):
            return
        self._stamped[_without_stamp(reference)] = (command, points)
        while len(self._stamped) > self.size:
            self._stamped.popitem(last=False)

    def command(self, controller, reference: Points) -> Points:
        """``controller.command(reference)``, or the points it gave for the same reference
        content (read-only arrays).

        :param controller: a :class:`~frogleg_ros.compensation.controller.CompensatorController`
            (anything with ``command(reference) -> Points``); a new one starts the cache over.
        Whatever it raises is raised and nothing is kept.
        """
        self._use(controller)
        if self.size == 0:
            self.misses += 1
            return controller.command(reference)
        key = reference_key(reference)
        points = self._entries.get(key)
        if points is not None:
            self._entries.move_to_end(key)
            self.hits += 1
            return points
        points = readonly_points(controller.command(reference))
        self.misses += 1
        self._entries[key] = points
        while len(self._entries) > self.size:
            self._entries.popitem(last=False)
        return points
