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

"""ROS messages to and from arrays, with validation; message classes only, no rclpy.

``trajectory_msgs/msg/JointTrajectory`` carries both the reference (joints ``blade_r`` [m] and
``blade_theta`` [rad]) and the command (joints ``motor_1``, ``motor_2`` [rad]). Its points are
read as joint_trajectory_controller reads them: ``header.stamp`` is when the trajectory starts
(zero: on arrival) and each point's ``time_from_start`` is relative to it; between points the
interpolation is quintic when positions, velocities and accelerations are all given, cubic with
positions and velocities, linear with positions only (:mod:`frogleg_ros.core.interpolation`).
"""

from __future__ import annotations

import math
from typing import Sequence

from builtin_interfaces.msg import Duration, Time
import numpy as np
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from frogleg_ros.core.points import Points, StampedPoints
from frogleg_ros.core.wire import PointColumns, write_joint_trajectory

__all__ = ['REFERENCE_JOINTS', 'COMMAND_JOINTS', 'TrajectoryError', 'trajectory_to_arrays',
           'arrays_to_trajectory', 'trajectory_bytes', 'to_seconds', 'to_duration', 'to_time',
           'MAX_POINTS']

REFERENCE_JOINTS = ('blade_r', 'blade_theta')
COMMAND_JOINTS = ('motor_1', 'motor_2')
#: Longest trajectory accepted (points); a 60 s move at 1 kHz is 60,000.
MAX_POINTS = 100_000


class TrajectoryError(ValueError):
    """A trajectory message is malformed; nothing is executed."""


def to_seconds(stamp) -> float:
    """builtin_interfaces Time or Duration -> seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def _split(seconds: float) -> tuple[int, int]:
    ns = int(round(seconds * 1e9))
    return ns // 1_000_000_000, ns % 1_000_000_000


def to_duration(seconds: float) -> Duration:
    """Seconds -> builtin_interfaces Duration."""
    sec, nsec = _split(seconds)
    return Duration(sec=sec, nanosec=nsec)


def to_time(seconds: float) -> Time:
    """Seconds -> builtin_interfaces Time."""
    sec, nsec = _split(seconds)
    return Time(sec=sec, nanosec=nsec)


#: as joint_trajectory_controller: no accelerations without velocities (they would be
#: silently dropped)
_ACCELERATIONS_WITHOUT_VELOCITIES = ('trajectory has accelerations but no velocities: send '
                                     'velocities with them, or neither')


def trajectory_to_arrays(msg: JointTrajectory, joints: Sequence[str],
                         max_points: int = MAX_POINTS) -> StampedPoints:
    """Validate a JointTrajectory and return its points as arrays, with its stamp and frame.

    :param joints: the expected joint names (any order in the message).
    :raises TrajectoryError: wrong joints, no points, too many points, times not strictly
        increasing, lengths that disagree, or non-finite values - with what to fix.
    """
    names = list(msg.joint_names)
    if sorted(names) != sorted(joints) or len(set(names)) != len(names):
        raise TrajectoryError(f'joint_names {names} must be exactly {list(joints)}')
    order = [names.index(j) for j in joints]
    n = len(msg.points)
    if n == 0:
        raise TrajectoryError('trajectory has no points')
    if n > max_points:
        raise TrajectoryError(f'trajectory has {n} points, more than the {max_points} allowed; '
                              'send fewer points (e.g. only the phase boundaries)')
    if isinstance(msg.points, PointColumns):
        t, p, v, a = _column_arrays(msg.points, order)
    else:
        t, p, v, a = _point_arrays(msg.points, order)
    for name, arr in (('time_from_start', t), ('positions', p), ('velocities', v),
                      ('accelerations', a)):
        if arr is not None and not np.all(np.isfinite(arr)):
            raise TrajectoryError(f'trajectory has non-finite {name}')
    if t[0] < 0 or (n > 1 and np.any(np.diff(t) <= 0)):
        raise TrajectoryError('time_from_start must be >= 0 and strictly increasing')
    start = to_seconds(msg.header.stamp)
    if not math.isfinite(start):
        raise TrajectoryError('header.stamp is not finite')
    return StampedPoints(start, Points(t, p, v, a), msg.header.frame_id)


def _column_arrays(points: PointColumns, order: list[int]):
    """:func:`_point_arrays` of points read at once (every point the same lengths, so the
    first point's lengths are every point's)."""
    nj = len(order)
    has_v, has_a = points.velocities.shape[1] > 0, points.accelerations.shape[1] > 0
    if has_a and not has_v:
        raise TrajectoryError(_ACCELERATIONS_WITHOUT_VELOCITIES)
    for name, values, needed in (('positions', points.positions, True),
                                 ('velocities', points.velocities, has_v),
                                 ('accelerations', points.accelerations, has_a)):
        if needed and values.shape[1] != nj:
            raise TrajectoryError(f'point 0 has {values.shape[1]} {name} for {nj} joints')
    t = points.sec + points.nanosec * 1e-9
    return (t, points.positions[:, order], points.velocities[:, order] if has_v else None,
            points.accelerations[:, order] if has_a else None)


def _point_arrays(points, order: list[int]):
    """time_from_start, positions, velocities and accelerations (None where no point has
    them) of JointTrajectoryPoints, joints in ``order``."""
    n, nj = len(points), len(order)
    t = np.empty(n)
    p = np.empty((n, nj))
    # as joint_trajectory_controller: velocities (accelerations) on every point or on none, and
    # no accelerations without velocities; anything else would be silently dropped here
    has_v = any(len(pt.velocities) for pt in points)
    has_a = any(len(pt.accelerations) for pt in points)
    if has_a and not has_v:
        raise TrajectoryError(_ACCELERATIONS_WITHOUT_VELOCITIES)
    v = np.empty((n, nj)) if has_v else None
    a = np.empty((n, nj)) if has_a else None
    for i, pt in enumerate(points):
        t[i] = to_seconds(pt.time_from_start)
        if len(pt.positions) != nj:
            raise TrajectoryError(f'point {i} has {len(pt.positions)} positions for {nj} '
                                  'joints')
        p[i] = [pt.positions[k] for k in order]
        if has_v:
            if len(pt.velocities) != nj:
                raise TrajectoryError(f'point {i} has {len(pt.velocities)} velocities for {nj} '
                                      'joints')
            v[i] = [pt.velocities[k] for k in order]
        if has_a:
            if len(pt.accelerations) != nj:
                raise TrajectoryError(f'point {i} has {len(pt.accelerations)} accelerations '
                                      f'for {nj} joints')
            a[i] = [pt.accelerations[k] for k in order]
    return t, p, v, a


def arrays_to_trajectory(start: float, joints: Sequence[str], t, p, v=None, a=None,
                         frame_id: str = '') -> JointTrajectory:
    """Build a JointTrajectory from arrays (K points, J joints).

    :param start: header stamp [s]; :param t: (K,) time_from_start [s];
    :param p, v, a: (K, J) positions, velocities, accelerations (v, a optional).
    """
    msg = JointTrajectory()
    msg.header.stamp = to_time(start)
    msg.header.frame_id = frame_id
    msg.joint_names = list(joints)
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float).tolist()
    v = None if v is None else np.asarray(v, dtype=float).tolist()
    a = None if a is None else np.asarray(a, dtype=float).tolist()
    ns = np.round(t * 1e9).astype(np.int64)
    secs, nsecs = (ns // 1_000_000_000).tolist(), (ns % 1_000_000_000).tolist()
    points = []
    for i in range(len(p)):
        pt = JointTrajectoryPoint()
        pt.positions = p[i]
        if v is not None:
            pt.velocities = v[i]
        if a is not None:
            pt.accelerations = a[i]
        pt.time_from_start = Duration(sec=secs[i], nanosec=nsecs[i])
        points.append(pt)
    msg.points = points
    return msg


def trajectory_bytes(stamp, joints: Sequence[str], t, p, v=None, a=None,
                     frame_id: str = '') -> bytes:
    """:func:`arrays_to_trajectory`'s message as the CDR bytes a publisher sends, written
    straight from the arrays (:func:`frogleg_ros.core.wire.write_joint_trajectory`), for
    ``publisher.publish(bytes)``: for a command of 120 points a twelfth of the time of
    building the message and serializing it.

    :param stamp: header.stamp, a builtin_interfaces Time (or anything with sec, nanosec).
    :param t: (K,) time_from_start [s], rounded to whole ns as :func:`arrays_to_trajectory`
        rounds them; :param p, v, a: (K, J) positions, velocities, accelerations.
    """
    ns = np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64)
    return write_joint_trajectory((stamp.sec, stamp.nanosec), frame_id, joints, ns, p, v, a)
