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

A cached command is only reused while the model, the controller and the settings are the very
objects it was computed with (a parameter change builds new ones, so the cache starts over),
and for the same control period and sample limit.

The compensator also keeps the command's bytes by the reference's bytes (:meth:`CommandCache.
stamped`): a JointTrajectory in little-endian CDR starts with its encapsulation (4 bytes) and
its header's stamp (8 bytes), so two references whose bytes differ only there are the same
reference starting at another time, and the command is the one sent before with the new stamp
in the same place: no message is read, no array built.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Callable

import numpy as np

from frogleg_ros.core.messages import TrajectoryArrays
from frogleg_ros.core.wire import CDR_LE, HEADER_STAMP
from frogleg_ros.planning.reference import Points

__all__ = ['CommandCache', 'DEFAULT_SIZE', 'reference_key']

#: Commands kept by default: the moves between a handful of stations, both ways.
DEFAULT_SIZE = 32


def reference_key(reference: TrajectoryArrays) -> bytes:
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


def _readonly(points: Points) -> Points:
    out = []
    for array in points:
        array = np.array(array, dtype=np.float64)   # a copy the caller cannot change
        array.setflags(write=False)
        out.append(array)
    return Points(*out)


class CommandCache:
    """The last ``size`` commands computed, least recently used dropped first.

    :param size: how many are kept; 0 keeps none (every command is computed).
    :raises ValueError: if ``size`` is negative.
    """

    def __init__(self, size: int = DEFAULT_SIZE) -> None:
        if size < 0:
            raise ValueError(f'command cache size = {size!r}; use 0 (off) or more')
        self.size = size
        self._context: tuple = ()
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

    def _use(self, model, spec, settings, dt: float, max_samples: int) -> None:
        """Start over unless these are the objects (and values) the kept commands used."""
        context = (model, spec, settings, float(dt), int(max_samples))
        if len(context) != len(self._context) or any(
                a is not b for a, b in zip(context[:3], self._context[:3])) or (
                context[3:] != self._context[3:]):
            self.clear()
            self._context = context

    def stamped(self, reference: bytes, model, spec, settings, dt: float,
                max_samples: int) -> tuple[bytes, int] | None:
        """The command's bytes for a reference (its serialized JointTrajectory) whose bytes
        but its stamp are those of one commanded before with these objects: that command
        with this reference's stamp copied into its header, and its point count; None if
        none was (or the data is not little-endian plain CDR, or the cache is off).
        """
        self._use(model, spec, settings, dt, max_samples)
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
        with the objects of the last :meth:`stamped` or :meth:`command` call, whose stamp it
        carries; not kept unless both are little-endian plain CDR."""
        if (self.size == 0 or not self._context or len(reference) < HEADER_STAMP.stop
                or reference[:4] != CDR_LE
                or command[:4] != CDR_LE or command[HEADER_STAMP] != reference[HEADER_STAMP]):
            return
        self._stamped[_without_stamp(reference)] = (command, points)
        while len(self._stamped) > self.size:
            self._stamped.popitem(last=False)

    def command(self, compute: Callable[..., Points], model, reference: TrajectoryArrays,
                spec, settings, dt: float, max_samples: int) -> Points:
        """``compute(model, reference, spec, settings, dt, max_samples)``, or the points it gave
        for the same reference content with these same objects (read-only arrays).

        Whatever ``compute`` raises is raised and nothing is kept.
        """
        self._use(model, spec, settings, dt, max_samples)
        if self.size == 0:
            self.misses += 1
            return compute(model, reference, spec, settings, dt, max_samples)
        key = reference_key(reference)
        points = self._entries.get(key)
        if points is not None:
            self._entries.move_to_end(key)
            self.hits += 1
            return points
        points = _readonly(compute(model, reference, spec, settings, dt, max_samples))
        self.misses += 1
        self._entries[key] = points
        while len(self._entries) > self.size:
            self._entries.popitem(last=False)
        return points
