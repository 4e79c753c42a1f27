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

"""A ``trajectory_msgs/msg/JointTrajectory`` read from its serialized (CDR) bytes in Python.

Why not ``rclpy.serialization.deserialize_message``: it converts the whole message in one C
call that holds the interpreter lock, ~3 ms for 200 points, and the plant's sampling thread
cannot run in the meantime. This reader runs as ordinary Python bytecode, so the interpreter
switches threads while it reads (a lightweight object per point, ~0.3 ms for 200 points).

It reads the plain CDR that ROS 2 middlewares put on the wire (XCDR1, little or big endian,
and PLAIN_CDR2, whose 8-byte values align to 4): the 4-byte encapsulation header, then the
fields in order, each primitive aligned to its size counted from the end of the header (sequence
lengths are uint32; a sequence's elements are aligned only when it has any). The result has the
message's field names (``header.stamp.sec``, ``joint_names``, ``points[i].positions``, ...), so
:func:`frogleg_ros.messages.trajectory_to_arrays` takes it as it takes the message. Data it
cannot read (another encapsulation, cut short) raises :class:`CdrError`; the caller can then
fall back to rclpy's deserializer.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import struct

__all__ = ['CdrError', 'read_joint_trajectory', 'TrajectoryView', 'PointView', 'HeaderView',
           'TimeView']

#: encapsulation kind (second byte of the header) -> (little endian, largest alignment)
_ENCAPSULATIONS = {0x00: (False, 8), 0x01: (True, 8),     # CDR_BE, CDR_LE (XCDR1)
                   0x06: (False, 4), 0x07: (True, 4)}     # PLAIN_CDR2_BE, _LE


class CdrError(ValueError):
    """The bytes are not a JointTrajectory in a CDR encoding this reader knows."""


@dataclass
class TimeView:
    """builtin_interfaces Time or Duration."""

    sec: int = 0
    nanosec: int = 0


@dataclass
class HeaderView:
    """std_msgs Header."""

    stamp: TimeView = field(default_factory=TimeView)
    frame_id: str = ''


@dataclass
class PointView:
    """trajectory_msgs JointTrajectoryPoint (sequences as tuples of floats)."""

    positions: tuple[float, ...] = ()
    velocities: tuple[float, ...] = ()
    accelerations: tuple[float, ...] = ()
    effort: tuple[float, ...] = ()
    time_from_start: TimeView = field(default_factory=TimeView)


@dataclass
class TrajectoryView:
    """trajectory_msgs JointTrajectory, as read from CDR."""

    header: HeaderView = field(default_factory=HeaderView)
    joint_names: list[str] = field(default_factory=list)
    points: list[PointView] = field(default_factory=list)


class _Reader:
    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[0] != 0:
            raise CdrError('not CDR data: no encapsulation header')
        kind = _ENCAPSULATIONS.get(data[1])
        if kind is None:
            raise CdrError(f'encapsulation 0x{data[1]:02x} is not plain CDR')
        little, self.max_align = kind
        self.order = '<' if little else '>'
        self.data = memoryview(data)[4:]
        self.pos = 0
        e = self.order
        self.u32 = struct.Struct(e + 'I')
        self.time = struct.Struct(e + 'iI')
        self.doubles = {}

    def align(self, size: int) -> None:
        size = min(size, self.max_align)
        self.pos += -self.pos % size

    def uint32(self) -> int:
        self.align(4)
        (value,) = self.u32.unpack_from(self.data, self.pos)
        self.pos += 4
        return value

    def time_value(self) -> TimeView:
        self.align(4)
        sec, nanosec = self.time.unpack_from(self.data, self.pos)
        self.pos += 8
        return TimeView(sec, nanosec)

    def string(self) -> str:
        n = self.uint32()    # length with the terminating NUL
        if n == 0 or self.pos + n > len(self.data):
            raise CdrError('string runs past the end of the data')
        text = bytes(self.data[self.pos:self.pos + n - 1]).decode('utf-8')
        self.pos += n
        return text

    def float64s(self) -> tuple[float, ...]:
        n = self.uint32()
        if n == 0:
            return ()
        self.align(8)
        fmt = self.doubles.get(n)
        if fmt is None:
            fmt = self.doubles[n] = struct.Struct(f'{self.order}{n}d')
        values = fmt.unpack_from(self.data, self.pos)
        self.pos += 8 * n
        return values


def read_joint_trajectory(data: bytes) -> TrajectoryView:
    """Read a serialized JointTrajectory (the bytes a raw subscription delivers).

    :raises CdrError: if the bytes are not a JointTrajectory in plain CDR.
    """
    r = _Reader(data)
    try:
        stamp = r.time_value()
        header = HeaderView(stamp, r.string())
        names = [r.string() for _ in range(r.uint32())]
        count = r.uint32()
        if count > len(r.data):   # each point takes at least 4 bytes: a corrupt length
            raise CdrError(f'{count} points cannot fit in {len(data)} bytes')
        points = []
        append = points.append
        read, time_value = r.float64s, r.time_value
        for _ in range(count):
            append(PointView(read(), read(), read(), read(), time_value()))
    except (struct.error, UnicodeDecodeError) as exc:
        raise CdrError(f'JointTrajectory data cut short or corrupt: {exc}') from None
    return TrajectoryView(header, names, points)
