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
late. :func:`sweeps_from_recording` finds the ``identify`` tool's sweeps in it (Fig. 4).
Times [s] (exact stamps [ns] in ``extras``), m, rad, m/s^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from frogleg_ros.bag import BagReader
from frogleg_ros.diagnostics import parse_stamp
from frogleg_ros.identification import analyse_sweep, PoseIdentification, SweepSettings
from frogleg_ros.messages import (COMMAND_JOINTS, REFERENCE_JOINTS, trajectory_to_arrays,
                                  TrajectoryArrays, TrajectoryError)
from frogleg_ros.model import FrogLegModel

__all__ = ['RecordedMove', 'Recording', 'cut_moves', 'read_recording', 'sweeps_from_recording']


@dataclass
class RecordedMove:
    """One reference message and the controller that ran it."""

    reference: TrajectoryArrays
    controller: str | None = None
    shift: float = 0.0

    @property
    def start(self) -> float:
        """Start time [s]: the reference's, plus the plant's shift if its command was late."""
        return self.reference.start + self.shift

    @property
    def motion_end(self) -> float:
        """Time the move reaches the goal [s]."""
        t = self.reference.t
        return self.start + (t[-2] if len(t) > 1 else t[-1])

    @property
    def end(self) -> float:
        """End of the settle tail [s]."""
        return self.start + self.reference.t[-1]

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
    """Decoded streams [s, m, rad, m/s^2]."""

    references: list[TrajectoryArrays]
    statuses: list[dict]
    pose_t: np.ndarray
    pose_r: np.ndarray
    imu_t: np.ndarray
    imu_a: np.ndarray
    extras: dict = field(default_factory=dict)


def cut_moves(rec: Recording) -> list[RecordedMove]:
    """One :class:`RecordedMove` per reference, with its controller when recorded.

    A command that reached the plant after its start time is executed late, shifted (the
    plant reports the shift); the move is then scored from when it was executed.
    """
    by_stamp, shifts = {}, {}
    for st in rec.statuses:
        try:
            if 'controller' in st and 'reference_stamp' in st:
                by_stamp[_microseconds(parse_stamp(st['reference_stamp']))] = st['controller']
            if 'command_stamp' in st and 'shift' in st:
                shifts[_microseconds(parse_stamp(st['command_stamp']))] = float(st['shift'])
        except ValueError:
            continue
    # a reference's stamp is matched to the microsecond: its start is float seconds
    return [RecordedMove(ref, by_stamp.get(round(ref.start * 1e6)),
                         shifts.get(round(ref.start * 1e6), 0.0)) for ref in rec.references]


def _microseconds(ns: int) -> int:
    return (ns + 500) // 1000


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def read_recording(path: str | Path, namespace: str | None = None) -> Recording:
    """Decode the topics the report needs from a bag (the message packages, not rclpy's
    graph: the only function here that needs ROS).

    :param namespace: only topics under this namespace (e.g. ``/robot1``); None: the
        namespace of the first ``reference`` topic found.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu
    from trajectory_msgs.msg import JointTrajectory

    reader = BagReader(path)
    topics = set(reader.topics)
    if namespace is None:
        refs = sorted(t for t in topics if t.endswith('/reference'))
        namespace = refs[0][:-len('/reference')] if refs else ''
    ns = namespace.rstrip('/')
    wanted = {f'{ns}/reference': 'reference', f'{ns}/blade_pose': 'pose',
              f'{ns}/blade_imu': 'imu', f'{ns}/command': 'command', '/diagnostics': 'diag'}
    refs, statuses, commands = [], [], {}
    pose_t, pose_r, imu_t, imu_a = [], [], [], []
    for topic, _, _, data in reader.messages(topics=[t for t in wanted if t in topics]):
        kind = wanted[topic]
        if kind == 'pose':
            m = deserialize_message(data, PoseStamped)
            pose_t.append(_ns(m.header.stamp))
            pose_r.append(np.hypot(m.pose.position.x, m.pose.position.y))
        elif kind == 'imu':
            m = deserialize_message(data, Imu)
            imu_t.append(_ns(m.header.stamp))
            imu_a.append(m.linear_acceleration.x)
        elif kind == 'reference':
            refs.append(trajectory_to_arrays(deserialize_message(data, JointTrajectory),
                                             REFERENCE_JOINTS))
        elif kind == 'command':
            m = deserialize_message(data, JointTrajectory)
            try:
                commands[_ns(m.header.stamp)] = trajectory_to_arrays(m, COMMAND_JOINTS)
            except TrajectoryError:
                continue        # not a motor command the plant would run: no sweep of it
        else:
            for st in deserialize_message(data, DiagnosticArray).status:
                d = {kv.key: kv.value for kv in st.values}
                d['_name'] = st.name
                statuses.append(d)
    imu_ns = np.array(imu_t, dtype=np.int64)
    rec = Recording(refs, statuses, np.array(pose_t) * 1e-9, np.array(pose_r), imu_ns * 1e-9,
                    np.array(imu_a))
    rec.extras['imu_ns'] = imu_ns       # exact stamps, to pick a sweep's samples
    rec.extras['commands'] = commands   # header stamp [ns] -> the command's arrays
    rec.extras['namespace'] = ns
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
        are left out.
    """
    results = {}
    executed = {}       # the plant's report of when it executed each command [ns]
    for st in rec.statuses:
        if 'command_stamp' in st and 'start' in st:
            try:
                executed[parse_stamp(st['command_stamp'])] = parse_stamp(st['start'])
            except ValueError:
                continue
    for st in rec.statuses:
        if st.get('kind') != 'sweep':
            continue
        r = float(st['r'])
        start_ns = parse_stamp(st['start'])
        n = int(st['samples'])
        arr = rec.extras['commands'].get(start_ns)
        if arr is None:
            continue
        start_ns = executed.get(start_ns, start_ns)
        if arr.t.size < 2:
            continue
        dt_ns = int(round(float(np.median(np.diff(arr.t))) * 1e9))
        phi = 0.5 * (arr.p[:, 0] - arr.p[:, 1])
        imu_ns = rec.extras['imu_ns']
        idx = np.searchsorted(imu_ns, start_ns + dt_ns * np.arange(n))
        if idx.size == 0 or idx[-1] >= imu_ns.size:
            continue
        if not np.array_equal(imu_ns[idx], start_ns + dt_ns * np.arange(n)):
            continue
        y = rec.imu_a[idx]
        results[r] = analyse_sweep(model, r, phi[:n] - phi[0], y,
                                   float(model.radial_jacobian(float(model.half_angle(r)))),
                                   SweepSettings(dt=dt_ns * 1e-9))
    return results
