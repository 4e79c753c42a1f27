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

"""The wire format in one place: CDR read in Python, and messages pre-serialized for writing.

Reading: :func:`read_joint_trajectory`, a ``trajectory_msgs/msg/JointTrajectory`` from its
serialized (CDR) bytes in Python, :func:`read_joint_state` a
``sensor_msgs/msg/JointState`` (the trajectory generator's 1 kHz input) and
:func:`read_imu_acceleration` the stamp and planar acceleration of a ``sensor_msgs/msg/Imu``
(model_estimator's). Writing:
:class:`RawLayout`, a message type serialized once whose fixed-size fields (stamps, values)
are filled in per sample, for raw publishing; and
:func:`write_joint_trajectory`, a JointTrajectory's CDR bytes straight from arrays (building
the Python message of a 120-point command and serializing it costs ~1 ms; this ~0.05 ms).

Why not ``rclpy.serialization.deserialize_message``: it converts the whole message in one C
call that holds the interpreter lock, ~3 ms for 200 points, and the plant's sampling thread
cannot run in the meantime. This reader runs as ordinary Python bytecode, so the interpreter
switches threads while it reads. Where every point has the same lengths (what the compensator
and a controller send), the points after the first lie at the same alignment, and it reads
them at once, as columns of one numpy structured array over the bytes (:class:`PointColumns`:
~0.07 ms for 121 points, where a lightweight object per point took ~0.7 ms); other
trajectories get a list of :class:`PointView`.

It reads the plain CDR that ROS 2 middlewares put on the wire (XCDR1, little or big endian,
only; anything else, e.g. XCDR2's PLAIN_CDR2, raises :class:`CdrError` and goes to rclpy):
the 4-byte encapsulation header, then the
fields in order, each primitive aligned to its size counted from the end of the header (sequence
lengths are uint32; a sequence's elements are aligned only when it has any). The result has the
message's field names (``header.stamp.sec``, ``joint_names``, ``points[i].positions``, ...), so
:func:`frogleg_ros.core.messages.trajectory_to_arrays` takes it as it takes the message. Data it
cannot read (another encapsulation, cut short) raises :class:`CdrError`; the caller can then
fall back to rclpy's deserializer.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
import struct

import numpy as np

__all__ = ['CDR_LE', 'CdrError', 'HEADER_STAMP', 'HeaderView', 'JointStateView', 'PointColumns',
           'PointView', 'RawLayout', 'TimeView', 'TrajectoryView', 'header_stamp',
           'read_imu_acceleration', 'read_joint_state', 'read_joint_trajectory', 'with_stamp',
           'write_joint_trajectory']

#: encapsulation kind (second byte of the header) -> (little endian, largest alignment)
_ENCAPSULATIONS = {0x00: (False, 8), 0x01: (True, 8)}     # CDR_BE, CDR_LE (XCDR1)


class CdrError(ValueError):
    """The bytes are not a JointTrajectory in a CDR encoding this reader knows."""


#: Plain little-endian CDR's encapsulation header (XCDR1, options 0), what this module writes.
CDR_LE = b'\x00\x01\x00\x00'
#: Where a message that starts with a std_msgs/Header has its header.stamp (int32 sec, uint32
#: nanosec) in plain little-endian CDR: right after the 4-byte encapsulation.
HEADER_STAMP = slice(4, 12)
_STAMP = struct.Struct('<iI')


def header_stamp(data: bytes) -> tuple[int, int]:
    """(sec, nanosec) of the header.stamp of ``data``, a message that starts with a
    std_msgs/Header, in plain little-endian CDR.

    :raises CdrError: if ``data`` is not plain little-endian CDR.
    """
    if len(data) < HEADER_STAMP.stop or bytes(data[:4]) != CDR_LE:
        raise CdrError(f'{bytes(data[:4])!r} is not plain little-endian CDR (00 01 00 00)')
    return _STAMP.unpack_from(data, HEADER_STAMP.start)


def with_stamp(data: bytes, sec: int, nanosec: int) -> bytes:
    """``data`` (a message that starts with a std_msgs/Header, in plain little-endian CDR, as
    :func:`write_joint_trajectory` writes it) with its header.stamp set to (sec, nanosec):
    a reference planned before, restamped without writing its points again.

    :raises CdrError: if ``data`` is not plain little-endian CDR.
    :raises ValueError: if sec or nanosec does not fit builtin_interfaces/Time.
    """
    header_stamp(data)   # the checks: plain little-endian CDR, long enough
    if not (-2**31 <= sec < 2**31 and 0 <= nanosec < 1_000_000_000):
        raise ValueError(f'stamp ({sec}, {nanosec}) is not a builtin_interfaces/Time: sec '
                         'int32, nanosec in [0, 1e9)')
    out = bytearray(data)
    _STAMP.pack_into(out, HEADER_STAMP.start, sec, nanosec)
    return bytes(out)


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


class PointColumns(Sequence):
    """The points of a JointTrajectory that all have the same number of positions, velocities,
    accelerations and efforts (what a controller or the compensator sends), read at once into
    arrays (:func:`read_joint_trajectory`). Indexing gives a :class:`PointView`, as the list of
    an irregular trajectory does; :func:`frogleg_ros.core.messages.trajectory_to_arrays` takes the
    arrays themselves.

    :param positions, velocities, accelerations, effort: (points, values per point) float64.
    :param sec, nanosec: (points,) time_from_start.
    """

    def __init__(self, positions: np.ndarray, velocities: np.ndarray,
                 accelerations: np.ndarray, effort: np.ndarray, sec: np.ndarray,
                 nanosec: np.ndarray) -> None:
        self.positions = positions
        self.velocities = velocities
        self.accelerations = accelerations
        self.effort = effort
        self.sec = sec
        self.nanosec = nanosec

    def __len__(self) -> int:
        return len(self.sec)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        return PointView(tuple(self.positions[index].tolist()),
                         tuple(self.velocities[index].tolist()),
                         tuple(self.accelerations[index].tolist()),
                         tuple(self.effort[index].tolist()),
                         TimeView(int(self.sec[index]), int(self.nanosec[index])))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Sequence):
            return NotImplemented
        return list(self) == list(other)


@dataclass
class TrajectoryView:
    """trajectory_msgs JointTrajectory, as read from CDR."""

    header: HeaderView = field(default_factory=HeaderView)
    joint_names: list[str] = field(default_factory=list)
    #: a list, or :class:`PointColumns` where every point has the same lengths
    points: Sequence[PointView] = field(default_factory=list)


@dataclass
class JointStateView:
    """A sensor_msgs/msg/JointState read by :func:`read_joint_state` (its field names)."""

    header: HeaderView
    name: list[str]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]


class _Reader:
    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[0] != 0:
            raise CdrError('not CDR data: no encapsulation header')
        kind = _ENCAPSULATIONS.get(data[1])
        if kind is None:
            raise CdrError(f'encapsulation 0x{data[1]:02x} is not plain CDR (XCDR1)')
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
        points = _point_columns(r, count)
        if points is None:
            points = _point_list(r, count)
    except (struct.error, UnicodeDecodeError) as exc:
        raise CdrError(f'JointTrajectory data cut short or corrupt: {exc}') from None
    return TrajectoryView(header, names, points)


def _point_list(r: _Reader, count: int) -> list[PointView]:
    points = []
    append = points.append
    read, time_value = r.float64s, r.time_value
    for _ in range(count):
        append(PointView(read(), read(), read(), read(), time_value()))
    return points


def _point_columns(r: _Reader, count: int) -> PointColumns | None:
    """All ``count`` points at once, if they have the same lengths; else None, with ``r``
    where it was.

    The first point is read as :func:`_point_list` reads it: it may begin at another offset
    modulo 8 than the rest. From the second on every point begins at the same one
    (:func:`_points_dtype`), so they are rows of one structured array over the bytes.
    """
    if count < 3:
        return None
    begin = r.pos
    first = _point_list(r, 1)[0]
    values = (first.positions, first.velocities, first.accelerations, first.effort)
    counts = tuple(len(x) for x in values)
    unit, _ = _points_dtype(r.pos, counts, 1, r.order)
    rest = count - 1
    if len(r.data) < r.pos + rest * unit.itemsize:
        r.pos = begin
        return None
    table = np.frombuffer(r.data, unit, count=rest, offset=r.pos)
    if any(np.any(table[f'n{q}_0'] != n) for q, n in enumerate(counts)):
        r.pos = begin
        return None
    columns = []
    for q, (n, row) in enumerate(zip(counts, values)):
        column = np.empty((count, n))
        column[0] = row
        if n:
            column[1:] = table[f'd{q}_0']
        columns.append(column)
    sec = np.empty(count, np.int64)
    nanosec = np.empty(count, np.int64)
    sec[0], nanosec[0] = first.time_from_start.sec, first.time_from_start.nanosec
    sec[1:] = table['sec_0']
    nanosec[1:] = table['nanosec_0']
    return PointColumns(*columns, sec, nanosec)   # the last field: r.pos is not needed again


# ---------------------------------------------------------------------- writing
def read_joint_state(data: bytes) -> JointStateView:
    """Read a serialized JointState (the bytes a raw subscription delivers): for a 1 kHz
    subscriber, a few microseconds in Python where rclpy's conversion to a message object
    costs several times that.

    :raises CdrError: if the bytes are not a JointState in plain CDR.
    """
    r = _Reader(data)
    try:
        stamp = r.time_value()
        header = HeaderView(stamp, r.string())
        count = r.uint32()
        if count > len(r.data):
            raise CdrError(f'{count} names cannot fit in {len(data)} bytes')
        names = [r.string() for _ in range(count)]
        return JointStateView(header, names, r.float64s(), r.float64s(), r.float64s())
    except (struct.error, UnicodeDecodeError) as exc:
        raise CdrError(f'JointState data cut short or corrupt: {exc}') from None


#: doubles of a sensor_msgs/Imu before linear_acceleration: orientation (4), its covariance
#: (9), angular_velocity (3), its covariance (9)
_IMU_SKIP = 25


def read_imu_acceleration(data: bytes) -> tuple[int, int, float, float]:
    """Read a serialized Imu's header.stamp and linear_acceleration x, y (the blade's radial
    and tangential acceleration from the plant), the rest skipped.

    :returns: (sec, nanosec, x [m/s^2], y [m/s^2]).
    :raises CdrError: if the bytes are not an Imu in plain CDR.
    """
    r = _Reader(data)
    try:
        stamp = r.time_value()
        r.string()     # frame_id
        r.align(8)
        r.pos += 8 * _IMU_SKIP
        if r.pos + 16 > len(r.data):
            raise CdrError(f'Imu data cut short: {len(data)} bytes')
        x, y = struct.unpack_from(r.order + '2d', r.data, r.pos)
    except (struct.error, UnicodeDecodeError) as exc:
        raise CdrError(f'Imu data cut short or corrupt: {exc}') from None
    return stamp.sec, stamp.nanosec, x, y


class RawLayout:
    """A message type serialized once, whose fixed-size fields are filled in per sample.

    The prototype is serialized by rclpy with a distinct sentinel in every field named in
    ``fields``; the sentinels' byte offsets give a numpy structured dtype over the serialized
    bytes. A batch of N messages is then N copies of the prototype's bytes with those fields
    assigned as columns, and each message is published raw: no Python-to-C message conversion
    per sample, which is most of what publishing a message object costs. Only fields of fixed
    size can vary (the prototype fixes every string and sequence length).

    :param prototype: a message with the constant fields set (frame_id, names, covariances).
    :param fields: name -> (attribute path, numpy type, count); a path to a sequence
        attribute takes ``count`` elements, a scalar path count 1.
    """

    _SENTINEL_INT = 0x2BADC0DE

    def __init__(self, prototype, fields: dict[str, tuple[str, str, int]]) -> None:
        from rclpy.serialization import deserialize_message, serialize_message
        msg = deserialize_message(serialize_message(prototype), type(prototype))   # a copy
        sentinels = {}
        for i, (name, (path, kind, count)) in enumerate(fields.items()):
            if kind.endswith('f8'):
                values = [-12345.678 - 0.03125 * (8 * i + k) for k in range(count)]
            else:
                values = [self._SENTINEL_INT + 8 * i + k for k in range(count)]
            *parents, leaf = path.split('.')
            target = msg
            for p in parents:
                target = getattr(target, p)
            if isinstance(getattr(target, leaf), str):
                raise ValueError(f'{type(msg).__name__}.{path} is a string: only fixed-size '
                                 'fields can vary')
            setattr(target, leaf, values if count > 1 else values[0])
            sentinels[name] = np.array(values, dtype=kind).tobytes()
        data = _without_end_padding(serialize_message(msg), msg)
        names, formats, offsets = [], [], []
        for name, (path, kind, count) in fields.items():
            offset = data.find(sentinels[name])
            if offset < 0 or data.count(sentinels[name]) != 1:
                raise ValueError(f'{type(msg).__name__}.{path} not found once in its '
                                 'serialization: only fixed-size fields can vary')
            names.append(name)
            formats.append(kind if count == 1 else (kind, (count,)))
            offsets.append(offset)
        self.size = len(data)
        self.dtype = np.dtype({'names': names, 'formats': formats, 'offsets': offsets,
                               'itemsize': self.size})
        # every varying field is assigned in each batch, so the sentinels may stay in
        self.template = np.frombuffer(data, dtype=np.uint8)
        # one message: the fields packed by struct in the order of ``fields``
        self._data = data
        self._packers = [(struct.Struct(f'<{count}{np.dtype(kind).char}'), offset, count)
                         for (_, kind, count), offset in zip(fields.values(), offsets)]

    def batch(self, n: int) -> np.ndarray:
        """N copies of the prototype, as a structured array whose fields can be assigned."""
        out = np.empty(n, dtype=self.dtype)
        out.view(np.uint8).reshape(n, self.size)[:] = self.template
        return out

    def message(self, *values) -> bytes:
        """One serialized message, the varying fields given in the order of ``fields`` (a
        sequence field as that many values): for one sample, cheaper than :meth:`batch`."""
        buf = bytearray(self._data)
        k = 0
        for packer, offset, count in self._packers:
            packer.pack_into(buf, offset, *values[k:k + count])
            k += count
        return bytes(buf)

    def messages(self, batch: np.ndarray) -> list[bytes]:
        """The serialized messages of a filled batch, for ``publisher.publish``."""
        data = batch.tobytes()
        size = self.size
        return [data[i:i + size] for i in range(0, len(data), size)]


def _without_end_padding(data: bytes, msg) -> bytes:
    """``serialize_message`` pads the end of the CDR data to 8 bytes, which a publish on the
    wire does not and which strict readers refuse (rosbags: "CDR message size mismatch"): cut
    it to the shortest prefix that still deserializes to ``msg`` (a truncated field fails)."""
    from rclpy.serialization import deserialize_message
    size = len(data)
    while size > 4:
        try:
            if deserialize_message(data[:size - 1], type(msg)) != msg:
                break
        except Exception:    # noqa: BLE001 (rclpy raises RMWError for data cut short)
            break
        size -= 1
    return data[:size]


# ---------------------------------------------------------------------- JointTrajectory
def _point_offsets(start: int, counts: tuple[int, ...]) -> tuple[list[tuple[int, int]], int, int]:
    """Where a JointTrajectoryPoint's fields go when it starts at ``start`` (bytes from the end
    of the encapsulation header, a multiple of 4).

    :param counts: the lengths of positions, velocities, accelerations, effort.
    :returns: per sequence (offset of its length, offset of its first double), the offset of
        time_from_start and the end of the point.
    """
    pos = start
    sequences = []
    for n in counts:
        pos += -pos % 4
        length_at = pos
        pos += 4
        if n:
            pos += -pos % 8          # doubles align to 8 (XCDR1's largest alignment)
        sequences.append((length_at, pos))
        pos += 8 * n
    pos += -pos % 4
    return sequences, pos, pos + 8


def _points_dtype(start: int, counts: tuple[int, ...], n_points: int,
                  order: str = '<') -> tuple[np.dtype, int]:
    """A structured dtype over ``n_points`` consecutive points from ``start`` (fields
    ``n{q}_{i}`` the lengths, ``d{q}_{i}`` the doubles of sequence q of point i, ``sec_{i}``,
    ``nanosec_{i}``; byte ``order`` '<' or '>'), and the offset where they end.

    Points with the same lengths lie alike from the second on: after a non-empty sequence
    the offset is 0 mod 8 wherever the point began, and what follows it in the point is
    fixed, so every point ends at the same offset mod 8 (with every sequence empty, a point
    is 24 bytes). So the dtype of the second point, ``n_points`` 1, is every later one's.
    """
    names, formats, offsets = [], [], []
    pos = start
    for i in range(n_points):
        sequences, time_at, end = _point_offsets(pos, counts)
        for q, ((length_at, data_at), n) in enumerate(zip(sequences, counts)):
            names.append(f'n{q}_{i}')
            formats.append(order + 'u4')
            offsets.append(length_at - start)
            if n:
                names.append(f'd{q}_{i}')
                formats.append((order + 'f8', (n,)))
                offsets.append(data_at - start)
        names += [f'sec_{i}', f'nanosec_{i}']
        formats += [order + 'i4', order + 'u4']
        offsets += [time_at - start, time_at + 4 - start]
        pos = end
    return np.dtype({'names': names, 'formats': formats, 'offsets': offsets,
                     'itemsize': pos - start}), pos


def write_joint_trajectory(stamp: tuple[int, int], frame_id: str, joint_names, t_ns, p,
                           v=None, a=None) -> bytes:
    """A ``trajectory_msgs/msg/JointTrajectory`` as the CDR bytes a publisher sends (XCDR1,
    little endian, no padding after the last field), from arrays, for ``publish(bytes)``.

    The same bytes as :func:`frogleg_ros.core.messages.arrays_to_trajectory`'s message serialized
    (``test/test_fast_paths.py`` holds them equal), without building that message: the points
    are written as columns of a structured array. After the first point, every point starts
    at the same offset modulo 8, so the points repeat with one layout (:func:`_points_dtype`).

    :param stamp: header.stamp as (sec, nanosec).
    :param t_ns: (K,) time_from_start of the points [integer ns, >= 0].
    :param p: (K, J) positions; :param v, a: (K, J) velocities, accelerations, or None.
    :raises ValueError: if the shapes disagree.
    """
    p = np.asarray(p, dtype=float)
    t_ns = np.asarray(t_ns, dtype=np.int64)
    if p.ndim != 2 or t_ns.shape != p.shape[:1]:
        raise ValueError(f'positions {p.shape} and times {t_ns.shape} must be (K, J) and (K,)')
    names = list(joint_names)
    sequences = [p] + [None if x is None else np.asarray(x, dtype=float) for x in (v, a)]
    for x in sequences[1:]:
        if x is not None and x.shape != p.shape:
            raise ValueError(f'velocities/accelerations {x.shape} must be shaped like the '
                             f'positions {p.shape}')
    n_points, n_joints = p.shape
    counts = tuple(n_joints if x is not None else 0 for x in sequences) + (0,)   # no effort
    head = bytearray(CDR_LE)

    def u32(value: int) -> None:
        head.extend(b'\x00' * (-(len(head) - 4) % 4))
        head.extend(struct.pack('<I', value))

    def string(text: str) -> None:
        data = text.encode('utf-8') + b'\x00'
        u32(len(data))
        head.extend(data)

    head.extend(struct.pack('<iI', int(stamp[0]), int(stamp[1])))
    string(frame_id)
    u32(len(names))
    for name in names:
        string(name)
    u32(n_points)
    start = len(head) - 4
    # the first point, then the rest alike (_points_dtype)
    first, after_first = _points_dtype(start, counts, 1)
    unit, _ = _points_dtype(after_first, counts, 1)
    rest = max(n_points - 1, 0)
    size = start + (first.itemsize if n_points else 0) + rest * unit.itemsize
    out = np.zeros(4 + size, dtype=np.uint8)
    out[:len(head)] = np.frombuffer(bytes(head), dtype=np.uint8)
    sec, nanosec = t_ns // 1_000_000_000, t_ns % 1_000_000_000

    def fill(view: np.ndarray, rows: slice) -> None:
        for q, (x, n) in enumerate(zip(sequences + [None], counts)):
            view[f'n{q}_0'] = n
            if n:
                view[f'd{q}_0'] = x[rows]
        view['sec_0'] = sec[rows]
        view['nanosec_0'] = nanosec[rows]

    pos = 4 + start
    if n_points:
        fill(out[pos:pos + first.itemsize].view(first), slice(1))
        pos += first.itemsize
    if rest:
        fill(out[pos:pos + rest * unit.itemsize].view(unit), slice(1, None))
    return out.tobytes()
