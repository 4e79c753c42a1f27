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

"""A recorded run as arrays, and the moves and sweeps in it, pure numpy.

:func:`read_recording` decodes the streams the report needs from a bag into a
:class:`Recording`. :func:`cut_moves` cuts it into moves, one per ``reference`` message: it
starts at its header stamp, reaches the goal at its second-to-last point and ends its settle
tail at the last one (doc/interfaces.md), each matched with the controller that compensated it
(the compensator's per-command diagnostics) and shifted when the plant executed its command
late. :func:`sweeps_from_recording` finds the ``identify`` tool's sweeps in it (Fig. 4), and
:func:`estimates_from_recording` model_estimator's estimates and the compensator's model
changes (``/parameter_events``).
Times [s] (exact stamps [ns] in ``extras``), m, rad, m/s^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from frogleg_ros.bag import BagReader
from frogleg_ros.core.diagnostics import (COMMAND_STAMP, CONTROLLER, ESTIMATE_KEYS, format_stamp,
                                          KIND, KIND_APPLIED, KIND_ESTIMATE, MOVES, parse_stamp,
                                          REFERENCE_STAMP, SHIFT, START)
from frogleg_ros.core.messages import (COMMAND_JOINTS, REFERENCE_JOINTS, trajectory_to_arrays,
                                       TrajectoryError)
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.points import Points, StampedPoints
from frogleg_ros.core.wire import CdrError, read_joint_trajectory
from frogleg_ros.estimation.identification import analyse_sweep, PoseIdentification, SweepSettings

__all__ = ['MAX_MISSING_SWEEP_FRACTION', 'RecordedMove', 'Recording', 'cut_moves',
           'decode_poses', 'estimates_from_recording', 'missing_samples', 'read_recording',
           'stamps_ns',
           'sweeps_from_recording']


@dataclass
class RecordedMove:
    """One reference message and the controller that ran it.

    :ivar stamp_ns: the reference's header stamp [ns] (exact: the key every join uses).
    :ivar shift_ns: how much later the plant executed it than stamped [ns].
    """

    reference: Points
    controller: str | None = None
    stamp_ns: int = 0
    shift_ns: int = 0

    @property
    def start_ns(self) -> int:
        """When it was executed [ns]: the reference's stamp plus the plant's shift."""
        return self.stamp_ns + self.shift_ns

    @property
    def shift(self) -> float:
        """The plant's shift [s]."""
        return self.shift_ns * 1e-9

    @property
    def start(self) -> float:
        """Start time [s] (for display; joins and selections use :attr:`start_ns`)."""
        return self.start_ns * 1e-9

    @property
    def motion_duration(self) -> float:
        """Time from the start until the move reaches the goal [s]."""
        t = self.reference.t
        return float(t[-2] if len(t) > 1 else t[-1])

    @property
    def motion_end(self) -> float:
        """Time the move reaches the goal [s]."""
        return self.start + self.motion_duration

    @property
    def end_ns(self) -> int:
        """End of the settle tail [ns]."""
        return self.start_ns + int(round(float(self.reference.t[-1]) * 1e9))

    @property
    def end(self) -> float:
        """End of the settle tail [s]."""
        return self.end_ns * 1e-9

    @property
    def r(self) -> tuple[float, float]:
        """(start, goal) radial positions [m]."""
        p = self.reference.p
        return float(p[0, 0]), float(p[-1, 0])

    @property
    def is_radial(self) -> bool:
        """True for an r move (theta constant)."""
        p = self.reference.p
        return abs(p[-1, 0] - p[0, 0]) > 1e-9


@dataclass
class Recording:
    """Decoded streams [s, m, rad, m/s^2]; the exact stamps [ns] are in ``extras``
    (``reference_ns``, ``pose_ns``, ``imu_ns``; see :func:`stamps_ns`)."""

    references: list[StampedPoints]
    statuses: list[dict]
    pose_t: np.ndarray
    pose_r: np.ndarray
    imu_t: np.ndarray
    imu_a: np.ndarray
    extras: dict = field(default_factory=dict)


#: Largest share of a sweep's blade_imu samples that may be missing from a bag (a recorder that
#: fell behind on a busy machine) and be interpolated; a sweep missing more is left out.
MAX_MISSING_SWEEP_FRACTION = 0.001


def stamps_ns(rec: Recording, what: str) -> np.ndarray:
    """The exact stamps [ns] of ``'pose'``, ``'imu'`` or ``'reference'`` samples: as read from
    the bag (``extras['<what>_ns']``), else from the float seconds (a synthetic recording)."""
    exact = rec.extras.get(f'{what}_ns')
    if exact is not None:
        return np.asarray(exact, dtype=np.int64)
    seconds = {'pose': rec.pose_t, 'imu': rec.imu_t,
               'reference': np.array([ref.start for ref in rec.references])}[what]
    return np.round(np.asarray(seconds, dtype=float) * 1e9).astype(np.int64)


def missing_samples(rec: Recording, what: str = 'pose') -> int:
    """How many samples of a 1-sample-per-period stream are missing between its first and last
    recorded stamp (a recorder or a plant that fell behind lost them; 0 for a complete
    record). The period is the most common spacing of the stamps.

    :param what: ``'pose'`` or ``'imu'`` (:func:`stamps_ns`).
    """
    ns = np.unique(stamps_ns(rec, what))
    if ns.size < 3:
        return 0
    steps = np.diff(ns)
    values, counts = np.unique(steps, return_counts=True)
    period = int(values[np.argmax(counts)])
    return int(np.sum(steps // period - 1))


def _stamp(status: dict, key: str) -> int | None:
    try:
        return parse_stamp(status[key]) if key in status else None
    except ValueError:
        return None


def cut_moves(rec: Recording) -> list[RecordedMove]:
    """One :class:`RecordedMove` per reference (copies of one, with its stamp, count once), with
    its controller when recorded.

    Every join is on integer ns: a reference's stamp with the compensator's
    ``reference_stamp``, the command's stamp (the reference's) with the plant's
    ``command_stamp``. A command that reached the plant after its start time is executed late,
    shifted (the plant reports when it started, ``start``, or by how much, ``shift``); the move
    is then scored from when it was executed.
    """
    by_stamp: dict[int, str] = {}
    shifts: dict[int, int] = {}
    for st in rec.statuses:
        reference = _stamp(st, REFERENCE_STAMP)
        if CONTROLLER in st and reference is not None:
            by_stamp[reference] = st[CONTROLLER]
        command, started = _stamp(st, COMMAND_STAMP), _stamp(st, START)
        if command is None:
            continue
        if started is not None:
            shifts[command] = started - command
        elif SHIFT in st:
            try:
                shifts[command] = int(round(float(st[SHIFT]) * 1e9))   # a duration: small
            except ValueError:
                continue
    moves, seen = [], set()
    for ref, ns in zip(rec.references, stamps_ns(rec, 'reference')):
        if int(ns) in seen:
            continue   # a copy trajectory_generator published again (one move: its stamp)
        seen.add(int(ns))
        moves.append(RecordedMove(ref.points, by_stamp.get(int(ns)), int(ns),
                                  shifts.get(int(ns), 0)))
    return moves


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


#: Offsets [bytes] after a stamped message's header (8-aligned) of the fields read: blade_pose's
#: position x, y; blade_imu's linear_acceleration x (after orientation, its covariance,
#: angular_velocity and its covariance: 4 + 9 + 3 + 9 float64).
_POSE_XY = (0, 8)
_IMU_AX = (200,)


def _decode_stamped(datas: list[bytes], msg_type, offsets: tuple[int, ...], values
                    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """Stamps [ns] and float64 fields of many serialized messages of one stamped type at once.

    Little-endian CDR: the 4-byte encapsulation, then header.stamp (int32 sec, uint32
    nanosec), header.frame_id (uint32 length, bytes), then the body, 8-aligned. Messages of
    the same length with the same frame_id share one layout and are read as one numpy array;
    the first of each such group is checked against rclpy's deserialization, and any group
    that does not match (another encoding) is deserialized message by message.

    :param offsets: of the float64 fields after the 8-aligned body start.
    :param values: message -> the same fields, for the check and the fallback.
    """
    from rclpy.serialization import deserialize_message
    n_fields = len(offsets)
    if not datas:
        return np.zeros(0, dtype=np.int64), tuple(np.zeros(0) for _ in range(n_fields))
    stamps = np.empty(len(datas), dtype=np.int64)
    fields = np.empty((n_fields, len(datas)))
    groups: dict[bytes, list[int]] = {}
    for i, d in enumerate(datas):
        # length and the bytes up to the end of frame_id's length field identify a layout
        groups.setdefault(bytes(d[:2]) + len(d).to_bytes(4, 'little') + bytes(d[12:16]),
                          []).append(i)
    for key, idx in groups.items():
        first = datas[idx[0]]
        size = len(first)
        ok = key[:2] == b'\x00\x01' and size >= 16
        if ok:
            name_len = int.from_bytes(first[12:16], 'little')
            body = 4 + ((8 + 4 + name_len + 7) // 8) * 8
            ok = body + max(offsets) + 8 <= size
        if ok:
            arr = np.frombuffer(b''.join(datas[i] for i in idx), dtype=np.uint8)
            arr = arr.reshape(len(idx), size)
            sec = arr[:, 4:8].copy().view('<i4')[:, 0].astype(np.int64)
            nsec = arr[:, 8:12].copy().view('<u4')[:, 0].astype(np.int64)
            got = [arr[:, body + o:body + o + 8].copy().view('<f8')[:, 0] for o in offsets]
            m = deserialize_message(first, msg_type)
            ok = (int(sec[0]) * 1_000_000_000 + int(nsec[0]) == _ns(m.header.stamp)
                  and all(float(g[0]) == v for g, v in zip(got, values(m))))
        if ok:
            stamps[idx] = sec * 1_000_000_000 + nsec
            for k in range(n_fields):
                fields[k, idx] = got[k]
            continue
        for i in idx:   # not the layout assumed: rclpy, one by one
            m = deserialize_message(datas[i], msg_type)
            stamps[i] = _ns(m.header.stamp)
            fields[:, i] = values(m)
    return stamps, tuple(fields)


def decode_poses(datas: list[bytes]) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Stamps [ns] and position x, y [m] of serialized geometry_msgs/PoseStamped messages
    (blade_pose), read at once."""
    from geometry_msgs.msg import PoseStamped
    return _decode_stamped(datas, PoseStamped, _POSE_XY,
                           lambda m: (m.pose.position.x, m.pose.position.y))


def _joint_trajectory(data: bytes):
    """A recorded JointTrajectory, its points read straight from the CDR (as the plant reads a
    command, :func:`frogleg_ros.core.wire.read_joint_trajectory`); rclpy's deserializer for an
    encoding that reader does not take (XCDR2)."""
    try:
        return read_joint_trajectory(data)
    except CdrError:
        from rclpy.serialization import deserialize_message
        from trajectory_msgs.msg import JointTrajectory
        return deserialize_message(data, JointTrajectory)


def _model_changes(datas: list[bytes], namespace: str) -> list[dict]:
    """The changes of the compensator model's parameters (radial_stiffness, radial_damping,
    payload_mass) in ``/parameter_events`` messages of nodes in ``namespace``: one dict per
    event, ``stamp_ns`` (the event's), ``node`` and the new values by name."""
    if not datas:
        return []
    from rcl_interfaces.msg import ParameterEvent, ParameterType
    from rclpy.serialization import deserialize_message
    out = []
    for data in datas:
        event = deserialize_message(data, ParameterEvent)
        if event.node.rpartition('/')[0] != namespace:
            continue
        values = {p.name: p.value.double_value for p in event.changed_parameters
                  if p.name in ESTIMATE_KEYS
                  and p.value.type == ParameterType.PARAMETER_DOUBLE}
        if values:
            out.append({'stamp_ns': _ns(event.stamp), 'node': event.node, **values})
    return out


def estimates_from_recording(rec: Recording) -> tuple[list[dict], list[dict]]:
    """model_estimator's estimates in a recording, and the compensator's model changes.

    :returns: (estimates, changes): one dict per ``kind: estimate`` status, oldest first,
        with ``command_stamp_ns`` (the move it followed), ``moves``, each of
        :data:`~frogleg_ros.core.diagnostics.ESTIMATE_KEYS` and its ``_std`` (floats), and
        ``applied`` (whether a change of the compensator's model to its values followed it);
        and :func:`read_recording`'s ``model_changes`` (``/parameter_events``).
    """
    changes = rec.extras.get('model_changes', [])
    ns = rec.extras.get('namespace', '')
    ours = [st for st in rec.statuses if st.get('_name', '').rpartition('/')[0] == ns]
    estimates = []
    for st in ours:
        if st.get(KIND) != KIND_ESTIMATE:
            continue
        try:
            e = {'command_stamp_ns': parse_stamp(st[COMMAND_STAMP]), 'moves': int(st[MOVES])}
            for name in ESTIMATE_KEYS:
                e[name] = float(st[name])
                e[f'{name}_std'] = float(st[f'{name}_std'])
        except (KeyError, ValueError):
            continue
        estimates.append(e)
    estimates.sort(key=lambda e: e['command_stamp_ns'])
    applied = {st.get(COMMAND_STAMP) for st in ours if st.get(KIND) == KIND_APPLIED}
    for e in estimates:
        e['applied'] = format_stamp(e['command_stamp_ns']) in applied
    return estimates, changes


def read_recording(path: str | Path, namespace: str | None = None) -> Recording:
    """Decode the topics the report needs from a bag (the message packages, not rclpy's
    graph: with :func:`_joint_trajectory`, the only functions here that need ROS).

    :param namespace: only topics under this namespace (e.g. ``/robot1``); None: the
        namespace of the first ``reference`` topic found.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu

    # a crashed recorder's bag is read as far as it is readable; the report warns with the counts
    reader = BagReader(path, recover=True)
    topics = set(reader.topics)
    if namespace is None:
        refs = sorted(t for t in topics if t.endswith('/reference'))
        namespace = refs[0][:-len('/reference')] if refs else ''
    ns = namespace.rstrip('/')
    wanted = {f'{ns}/reference': 'reference', f'{ns}/blade_pose': 'pose',
              f'{ns}/blade_imu': 'imu', f'{ns}/command': 'command', '/diagnostics': 'diag',
              '/parameter_events': 'params'}
    refs, ref_ns, statuses, commands = [], [], [], {}
    # each topic's messages at once, in log-time order (the bag's message indexes)
    found = reader.messages_by_topic(t for t in wanted if t in topics)
    data_of = {kind: found[topic][1] if topic in found else [] for topic, kind in wanted.items()}
    raw = {'pose': data_of['pose'], 'imu': data_of['imu']}   # decoded below, all at once
    for data in data_of['reference']:
        m = _joint_trajectory(data)
        refs.append(trajectory_to_arrays(m, REFERENCE_JOINTS))
        ref_ns.append(_ns(m.header.stamp))
    for data in data_of['command']:
        m = _joint_trajectory(data)
        try:
            commands[_ns(m.header.stamp)] = trajectory_to_arrays(m, COMMAND_JOINTS)
        except TrajectoryError:
            continue        # not a motor command the plant would run: no sweep of it
    for data in data_of['diag']:
        for st in deserialize_message(data, DiagnosticArray).status:
            d = {kv.key: kv.value for kv in st.values}
            d['_name'] = st.name
            d['_level'] = st.level[0] if isinstance(st.level, bytes) else int(st.level)
            statuses.append(d)
    changes = _model_changes(data_of['params'], ns)
    pose_ns, (x, y) = decode_poses(raw['pose'])
    imu_ns, (imu_a,) = _decode_stamped(raw['imu'], Imu, _IMU_AX,
                                       lambda m: (m.linear_acceleration.x,))
    rec = Recording(refs, statuses, pose_ns * 1e-9, np.hypot(x, y), imu_ns * 1e-9, imu_a)
    rec.extras['imu_ns'] = imu_ns       # exact stamps: joins and selections use these
    rec.extras['pose_ns'] = pose_ns
    rec.extras['reference_ns'] = np.array(ref_ns, dtype=np.int64)
    rec.extras['commands'] = commands   # header stamp [ns] -> the command as received
    rec.extras['namespace'] = ns
    if changes:
        rec.extras['model_changes'] = changes
    salvaged: dict[str, int] = {}
    for salvage in reader.salvaged:
        for topic, n in salvage.kept_by_topic().items():
            salvaged[topic] = salvaged.get(topic, 0) + n
    if reader.salvaged:
        rec.extras['salvaged'] = {'files': [str(s.path) for s in reader.salvaged],
                                  'messages': salvaged}
    return rec


def sweeps_from_recording(rec: Recording, model: FrogLegModel,
                          ) -> dict[float, PoseIdentification]:
    """Per-pose identification results from the sweeps in a recording.

    A sweep is the ``identify`` tool's /diagnostics status (``kind: sweep``, ``r``, ``start``,
    ``samples``), its command (found by stamp) and the ``blade_imu`` samples at the command's
    sample times. The sample period is the command's point spacing, so a sweep recorded at any
    control period is analysed at its own.

    :param rec: from :func:`read_recording` (``extras['commands']`` and ``extras['imu_ns']``).
    :param model: the robot, for the pose's Jacobian.
    :returns: r [m] -> the pose's identification; sweeps whose samples were not all recorded
        are left out, and why is appended to ``rec.extras['sweep_problems']``; a sweep that
        lacks at most :data:`MAX_MISSING_SWEEP_FRACTION` of its samples (none at its ends) has
        them interpolated, noted in ``rec.extras['sweep_notes']``.
    """
    results = {}
    problems = rec.extras.setdefault('sweep_problems', [])
    notes = rec.extras.setdefault('sweep_notes', [])
    seen: set[tuple[str | None, str | None]] = set()
    executed = {}       # the plant's report of when it executed each command [ns]
    for st in rec.statuses:
        if 'command_stamp' in st and 'start' in st:
            try:
                executed[parse_stamp(st['command_stamp'])] = parse_stamp(st['start'])
            except ValueError:
                continue
    for st in rec.statuses:
        if st.get('kind') != 'sweep' or (st.get('r'), st.get('start')) in seen:
            continue   # identify announces each sweep twice (before and after): one is enough
        seen.add((st.get('r'), st.get('start')))
        try:
            r = float(st['r'])
            start_ns = parse_stamp(st['start'])
            n = int(st['samples'])
        except (KeyError, ValueError) as exc:
            problems.append(f'a sweep status is unreadable ({exc!r})')
            continue
        command = rec.extras['commands'].get(start_ns)
        if command is None:
            problems.append(f'sweep at r = {r:g} m: no command stamped {st["start"]} was '
                            'recorded')
            continue
        start_ns = executed.get(start_ns, start_ns)
        arr = command.points
        if arr.t.size < 2:
            problems.append(f'sweep at r = {r:g} m: its command has {arr.t.size} point(s)')
            continue
        dt_ns = int(round(float(np.median(np.diff(arr.t))) * 1e9))
        phi = 0.5 * (arr.p[:, 0] - arr.p[:, 1])
        imu_ns = stamps_ns(rec, 'imu')
        grid = start_ns + dt_ns * np.arange(n)
        idx = np.minimum(np.searchsorted(imu_ns, grid), max(imu_ns.size - 1, 0))
        present = np.zeros(n, dtype=bool) if imu_ns.size == 0 else imu_ns[idx] == grid
        missing = n - int(np.count_nonzero(present))
        ends_present = bool(present[0] and present[-1])
        if missing > MAX_MISSING_SWEEP_FRACTION * n or (missing and not ends_present):
            problems.append(f'sweep at r = {r:g} m: {missing} of its {n} blade_imu samples '
                            'are not in the bag')
            continue
        y = rec.imu_a[idx]
        if missing:
            # a recorder that fell behind lost a few samples: filled in linearly, and said
            y = np.interp(grid, grid[present], y[present])
            notes.append(f'sweep at r = {r:g} m: {missing} of its {n} blade_imu samples were '
                         'not in the bag and were interpolated')
        results[r] = analyse_sweep(model, r, phi[:n] - phi[0], y,
                                   float(model.radial_jacobian(float(model.half_angle(r)))),
                                   SweepSettings(dt=dt_ns * 1e-9))
    return results
