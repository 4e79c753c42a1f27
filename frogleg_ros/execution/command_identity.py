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

"""A command's identity, so that the plant executes each command once.

The identity of a command is its ``header.stamp`` in integer nanoseconds: the compensator
gives a command the stamp of the reference it comes from, and trajectory_generator never
publishes two references with one stamp (each move starts at or after the end of the one
before, and every move lasts more than zero). So two commands with one nonzero stamp are the
same move twice (two compensators running, or a sender that retried), and the second is
dropped. A zero stamp means "start on arrival" and names nothing: such commands are never
taken for one another. Pure Python, no rclpy.
"""

from __future__ import annotations

from collections import OrderedDict

__all__ = ['ExecutedCommands', 'REMEMBERED']

#: How many accepted command stamps the plant remembers (a move every 0.1 s for ~100 s).
REMEMBERED = 1024


class ExecutedCommands:
    """The stamps of the last ``capacity`` accepted commands.

    :param capacity: how many to remember, >= 1.
    :raises ValueError: if ``capacity`` < 1.
    """

    def __init__(self, capacity: int = REMEMBERED) -> None:
        if capacity < 1:
            raise ValueError(f'capacity = {capacity!r} must be >= 1')
        self.capacity = capacity
        self._stamps: OrderedDict[int, None] = OrderedDict()

    def seen(self, stamp_ns: int) -> bool:
        """Whether a command with this (nonzero) stamp was accepted already."""
        return stamp_ns != 0 and stamp_ns in self._stamps

    def add(self, stamp_ns: int) -> None:
        """Remember an accepted command's stamp (a zero stamp is not remembered)."""
        if stamp_ns == 0:
            return
        self._stamps[stamp_ns] = None
        self._stamps.move_to_end(stamp_ns)
        while len(self._stamps) > self.capacity:
            self._stamps.popitem(last=False)

    def __len__(self) -> int:
        return len(self._stamps)
