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

"""Goal -> reference: the maths of the ``trajectory_generator`` node, pure numpy (no rclpy).

doc/interfaces.md, "reference": :func:`goal_to_polar` turns the goal's x, y into (r, theta)
inside the workspace; :func:`plan_goal` plans it from where the last reference ends as a theta
move at the current radius, then an r move (zero-length parts skipped); :func:`reference_points`
gives one move's ``JointTrajectory`` points: the states at the ruckig phase boundaries (quintic
interpolation reproduces the jerk-limited profile exactly) and one point at rest
``settle_time`` after the motion end. :class:`Points` is the array form of a trajectory's
points, the reference's here and the command's in :mod:`frogleg_ros.compensation.feedforward`.
SI units: m, rad, s.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from frogleg_ros.core.messages import REFERENCE_JOINTS, to_time, trajectory_bytes
from frogleg_ros.core.robot_description import RobotDescription
from frogleg_ros.planning.trajectory import (ANGULAR_LIMITS, breakpoint_states, MotionLimits,
                                             plan_move, Profile1D, RADIAL_LIMITS)

__all__ = ['Move', 'PLANS_KEPT', 'PlannedBytes', 'Points', 'WORKSPACE_TOLERANCE', 'ZERO_MOVE',
           'goal_to_polar', 'plan_goal', 'planned_reference_bytes', 'planned_references',
           'reference_points']

#: Moves shorter than this (m or rad) are not made: a goal sent as x = r cos(theta), ...
#: comes back with r off by ~1e-16, which must not become a move.
ZERO_MOVE = 1e-9
#: A goal this far outside [r_min, r_max] (m) is rounding, not a mistake: it is clamped.
WORKSPACE_TOLERANCE = 1e-9
#: Plans :func:`planned_references` keeps (a handful of stations, every pair, both ways).
PLANS_KEPT = 64


class Points(NamedTuple):
    """Trajectory points as arrays: times from the start [s] and the joints' states.

    :ivar t: (K,) strictly increasing times from the trajectory start [s].
    :ivar p, v, a: (K, 2) positions, velocities, accelerations, joints in the order of
        :data:`~frogleg_ros.core.messages.REFERENCE_JOINTS` (reference) or
        :data:`~frogleg_ros.core.messages.COMMAND_JOINTS` (command).
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray


class Move(NamedTuple):
    """One reference move: one joint moves by ``profile``, the other stays at ``other``.

    :ivar joint: ``'blade_r'`` or ``'blade_theta'``, the joint that moves.
    :ivar profile: its jerk-limited rest-to-rest profile (m or rad).
    :ivar other: the constant value of the other joint (rad or m).
    """

    joint: str
    profile: Profile1D
    other: float

    @property
    def start(self) -> tuple[float, float]:
        """(r [m], theta [rad]) where the move starts."""
        return self._pair(self.profile.start)

    @property
    def end(self) -> tuple[float, float]:
        """(r [m], theta [rad]) where the move ends."""
        return self._pair(self.profile.goal)

    def _pair(self, value: float) -> tuple[float, float]:
        return (value, self.other) if self.joint == 'blade_r' else (self.other, value)


# ---------------------------------------------------------------------- goal -> reference
def goal_to_polar(x: float, y: float, description: RobotDescription) -> tuple[float, float]:
    """The blade goal (x, y) in ``frogleg_base`` as r = hypot(x, y), theta = atan2(y, x).

    :param x, y: goal of the blade reference point [m].
    :param description: the robot, for its workspace [r_min, r_max].
    :returns: (r [m], theta [rad], in (-pi, pi]).
    :raises ValueError: if x or y is not finite or r is outside the workspace.
    """
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f'goal x={x!r}, y={y!r} is not finite; send the blade centre in '
                         'frogleg_base in metres')
    r = math.hypot(x, y)
    d = description
    if not d.r_min - WORKSPACE_TOLERANCE <= r <= d.r_max + WORKSPACE_TOLERANCE:
        raise ValueError(f'goal r={r:.4g} m is outside the workspace [{d.r_min:g}, '
                         f'{d.r_max:g}] m; send a goal with hypot(x, y) in that range')
    return min(max(r, d.r_min), d.r_max), math.atan2(y, x)


def plan_goal(start: tuple[float, float], goal: tuple[float, float],
              radial: MotionLimits = RADIAL_LIMITS,
              angular: MotionLimits = ANGULAR_LIMITS) -> list[Move]:
    """Plan a goal from where the last reference ends: a theta move at the current r, then an
    r move, the order a wafer robot uses (it rotates retracted, then extends).

    :param start: (r [m], theta [rad]) at the end of the last reference.
    :param goal: (r [m], theta [rad]), e.g. from :func:`goal_to_polar`.
    :param radial: limits of r (m/s, m/s^2, m/s^3; Eq. 11 by default).
    :param angular: limits of theta (rad/s, rad/s^2, rad/s^3).
    :returns: zero, one or two moves; parts shorter than :data:`ZERO_MOVE` are skipped.
    :raises ValueError: if a position is not finite.
    :raises RuntimeError: if ruckig finds no profile.
    """
    r, theta = float(start[0]), float(start[1])
    moves = []
    if abs(goal[1] - theta) > ZERO_MOVE:
        moves.append(Move('blade_theta', plan_move(theta, float(goal[1]), angular), r))
        theta = float(goal[1])
    if abs(goal[0] - r) > ZERO_MOVE:
        moves.append(Move('blade_r', plan_move(r, float(goal[0]), radial), theta))
    return moves


def reference_points(move: Move, settle_time: float) -> Points:
    """The points of one move's reference message.

    The profile's breakpoints (phase boundaries) with the states of both joints, then one point
    at rest at motion end + ``settle_time``: ``t[-2]`` is the motion end, ``t[-1]`` the end of
    the settle tail.

    :param move: from :func:`plan_goal`.
    :param settle_time: length of the tail at rest [s], > 0.
    :returns: points in :data:`~frogleg_ros.core.messages.REFERENCE_JOINTS` order (r, theta).
    :raises ValueError: if ``settle_time`` is not finite and > 0.
    """
    if not (math.isfinite(settle_time) and settle_time > 0.0):
        raise ValueError(f'settle_time = {settle_time!r} s must be finite and > 0')
    b = breakpoint_states(move.profile)
    t = np.append(b.t, move.profile.duration + settle_time)
    moving = [np.append(b.position, move.profile.goal), np.append(b.velocity, 0.0),
              np.append(b.acceleration, 0.0)]
    still = [np.full(t.shape, float(move.other)), np.zeros(t.shape), np.zeros(t.shape)]
    col = REFERENCE_JOINTS.index(move.joint)
    p, v, a = ((np.column_stack([m, s]) if col == 0 else np.column_stack([s, m]))
               for m, s in zip(moving, still))
    # a message carries whole ns: a phase shorter than that (ruckig plans some from a moving
    # state, of 1e-17 s) would give two points at one time; the first is kept (the state at
    # the other is the same to within the jerk times 1 ns)
    ns = np.round(t * 1e9)
    keep = np.insert(ns[1:] != ns[:-1], 0, True)
    if not keep.all():
        t, p, v, a = t[keep], p[keep], v[keep], a[keep]
    return Points(t, p, v, a)


@functools.lru_cache(maxsize=PLANS_KEPT)
def planned_references(start: tuple[float, float], goal: tuple[float, float],
                       radial: MotionLimits = RADIAL_LIMITS,
                       angular: MotionLimits = ANGULAR_LIMITS,
                       settle_time: float = 0.5) -> tuple[tuple[Move, Points], ...]:
    """:func:`plan_goal` and each move's :func:`reference_points`, kept for the last
    :data:`PLANS_KEPT` arguments asked (ruckig is deterministic, so a goal planned again from
    the same state with the same limits gives the same moves: a wafer handler's station to
    station moves are planned once). The points' arrays are read-only.

    :raises ValueError, RuntimeError: as :func:`plan_goal` and :func:`reference_points` (an
        error is not kept).
    """
    out = []
    for move in plan_goal(start, goal, radial, angular):
        points = reference_points(move, settle_time)
        for array in points:
            array.setflags(write=False)
        out.append((move, points))
    return tuple(out)


class PlannedBytes(NamedTuple):
    """One move of :func:`planned_reference_bytes`.

    :ivar move: the move; :ivar points: how many points its reference has.
    :ivar motion_end_ns, end_ns: when it reaches the goal and when its settle tail ends, from
        its start [ns] (its last two ``time_from_start``, as the message has them).
    :ivar data: its reference, a JointTrajectory in CDR stamped 0 (restamp it with
        :func:`frogleg_ros.core.wire.with_stamp`).
    """

    move: Move
    points: int
    motion_end_ns: int
    end_ns: int
    data: bytes


@functools.lru_cache(maxsize=PLANS_KEPT)
def planned_reference_bytes(start: tuple[float, float], goal: tuple[float, float],
                            radial: MotionLimits = RADIAL_LIMITS,
                            angular: MotionLimits = ANGULAR_LIMITS, settle_time: float = 0.5,
                            frame_id: str = '') -> tuple[PlannedBytes, ...]:
    """:func:`planned_references` with each reference written as a message's CDR bytes once,
    kept for the last :data:`PLANS_KEPT` arguments: a goal planned again is published
    without writing its points again (0.5 ms of the generator's CPU before each publish).

    :raises ValueError, RuntimeError: as :func:`planned_references`.
    """
    out = []
    for move, (t, p, v, a) in planned_references(start, goal, radial, angular, settle_time):
        data = trajectory_bytes(to_time(0.0), REFERENCE_JOINTS, t, p, v, a, frame_id=frame_id)
        motion_end, end = (int(x) for x in np.round(np.asarray(t[-2:]) * 1e9))
        out.append(PlannedBytes(move, len(t), motion_end, end, data))
    return tuple(out)
