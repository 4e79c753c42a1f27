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

"""Motor-command execution as joint_trajectory_controller does it, vectorised over samples.

The plant receives ``command`` trajectories (joints ``motor_1``, ``motor_2``) and needs the
motor angles at every control-period sample. :class:`CommandExecutor` keeps the accepted
trajectories ordered by start time and answers, for an array of sample times at once, what the
motors are commanded to:

* trajectory ``i`` is in force from its start time until the next trajectory's start time (a
  newer trajectory supersedes the current one from its start on; one with the same start time
  replaces it), so pending trajectories wait their turn in order of start time;
* within a trajectory the points are interpolated as the controller does
  (:func:`frogleg_ros.core.interpolation.interpolate`: quintic with p, v, a; cubic with p, v;
  linear with p);
* a trajectory whose first point is later than its start (``time_from_start[0] > 0``) begins
  with a lead-in from the state the motors have at its start to the first point, with the same
  kind of spline (the controller interpolates from the state it holds when the trajectory
  takes over);
* before the first trajectory, and after a trajectory ends until the next one starts, the
  motors hold the last commanded position (initially the initial motor angles);
* a trajectory whose start is already past on arrival is started at the arrival time instead,
  shifted as a whole, and flagged (:attr:`ScheduledTrajectory.shifted`) so the caller can warn;
* a replacement (a trajectory that takes over from a running one, from its first point) drops
  the trajectories pending after its start (:meth:`CommandExecutor.drop_after`).

Times are seconds in the caller's time base (the plant uses seconds since its first sample
time, so that float seconds keep sub-nanosecond resolution). No ROS here; the node maps
``header.stamp`` into that time base (a zero stamp means "on arrival").

What a command must satisfy before it gets here (workspace, start state, motor limits) is
:mod:`frogleg_ros.execution.execution_rules`.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frogleg_ros.core.interpolation import JointSpline
from frogleg_ros.core.points import Points, StampedPoints

__all__ = ['CommandExecutor', 'ScheduledTrajectory']

_State = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


@dataclass(frozen=True, eq=False)
class ScheduledTrajectory:
    """A trajectory as the executor runs it.

    :ivar start: when it takes over [s] (the requested start, or the arrival time if that was
        already past).
    :ivar requested_start: the start the sender asked for [s].
    :ivar shifted: the requested start was past on arrival, so it starts on arrival instead.
    :ivar t: (K,) knot times from ``start`` [s]; ``t[0] == 0`` (a lead-in knot is prepended
        when the sender's first point is later than the start).
    :ivar p: (K, J) positions; :ivar v, a: (K, J) or None, as the sender gave them.
    :ivar source: the trajectory's points as received (its ``t`` without the lead-in).
    :ivar jump: largest |first point - motor state at start| [rad] of a trajectory without a
        lead-in: the step the motors take when it begins (0 for one planned from where the
        motors are).
    """

    start: float
    requested_start: float
    shifted: bool
    t: NDArray[np.float64]
    p: NDArray[np.float64]
    v: NDArray[np.float64] | None
    a: NDArray[np.float64] | None
    source: Points
    jump: float = 0.0
    #: the interpolation of (t, p, v, a), built on construction unless given
    spline: JointSpline | None = field(default=None, repr=False)

    @property
    def end(self) -> float:
        """When the last point is reached [s] (it is held after that)."""
        return self.start + float(self.t[-1])

    @property
    def duration(self) -> float:
        """From the start to the last point [s]."""
        return float(self.t[-1])

    def __post_init__(self) -> None:
        if self.spline is None:   # built once: every sample queries it
            object.__setattr__(self, 'spline', JointSpline(self.t, self.p, self.v, self.a))

    def state(self, s: NDArray[np.float64]) -> _State:
        """Interpolated (p, v, a) at times ``s`` from the start (``s >= 0``), shape (N, J)."""
        return self.spline(s)


class CommandExecutor:
    """Motor commands in force over time, from a queue of trajectories.

    :param initial: the motor angles held before any trajectory [rad], shape (J,).
    """

    def __init__(self, initial: ArrayLike) -> None:
        initial = np.array(initial, dtype=np.float64).reshape(-1)
        if initial.size == 0 or not np.all(np.isfinite(initial)):
            raise ValueError(f'initial motor angles {initial} must be finite, one per joint')
        self._hold = initial
        self._joints = initial.size
        self._trajectories: list[ScheduledTrajectory] = []
        self._starts: list[float] = []

    # -- what callers look at ----------------------------------------------------------------

    @property
    def trajectories(self) -> tuple[ScheduledTrajectory, ...]:
        """The trajectories still in force or pending, by start time."""
        return tuple(self._trajectories)

    @property
    def held_position(self) -> NDArray[np.float64]:
        """The position held before the first kept trajectory [rad]."""
        return self._hold.copy()

    @property
    def end_time(self) -> float | None:
        """When the last trajectory reaches its last point [s]; None with no trajectory."""
        return self._trajectories[-1].end if self._trajectories else None

    def pending_after(self, t: float) -> ScheduledTrajectory | None:
        """The first trajectory that takes over later than ``t`` (start > t), or None."""
        i = bisect.bisect_right(self._starts, t)
        return self._trajectories[i] if i < len(self._trajectories) else None

    def running_at(self, t: float) -> ScheduledTrajectory | None:
        """The trajectory in force at ``t`` that has not reached its last point as its sender
        planned it (a command starting at ``t`` replaces it from there on), or None.

        A trajectory that was shifted keeps its planned end (requested start + duration): a
        command stamped after that is the one that follows it, late, not a replacement.
        """
        i = bisect.bisect_right(self._starts, t) - 1
        if i < 0:
            return None
        traj = self._trajectories[i]
        if t >= min(traj.end, traj.requested_start + traj.duration):
            return None
        return traj

    def busy(self, t: float) -> bool:
        """Whether a trajectory is active (start <= t < end) or pending (start > t) at ``t``.

        A superseded trajectory ends where its successor starts, and the last trajectory has
        the latest start, so this is whether ``t`` is before the last trajectory's end.
        """
        return bool(self._trajectories) and t < self._trajectories[-1].end

    # -- commands ----------------------------------------------------------------------------

    def add(self, trajectory: StampedPoints, now: float,
            spline: JointSpline | None = None) -> ScheduledTrajectory:
        """Schedule a validated trajectory.

        :param trajectory: from :func:`frogleg_ros.core.messages.trajectory_to_arrays`, with
            ``start`` in this executor's time base [s].
        :param now: the arrival time [s]: a start before it is moved to it (flagged
            ``shifted``).
        :param spline: ``JointSpline(t, p, v, a)`` of the trajectory's own points, if the
            caller built it already (the plant does, before taking its lock): used as it is
            when the trajectory needs no lead-in.
        :returns: the trajectory as scheduled.
        :raises ValueError: if the arrays do not fit this executor's joints or are not a
            valid trajectory.
        """
        points = trajectory.points
        t = np.asarray(points.t, dtype=np.float64)
        p = np.asarray(points.p, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != self._joints or t.shape != (p.shape[0],) or t.size == 0:
            raise ValueError(f'trajectory has t {t.shape} and p {p.shape}; expected (K,) and '
                             f'(K, {self._joints}) with K >= 1')
        if t[0] < 0 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
            raise ValueError('time_from_start must be finite, >= 0 and strictly increasing')
        if not (math.isfinite(trajectory.start) and math.isfinite(now)):
            raise ValueError(f'start {trajectory.start!r} s and now {now!r} s must be finite')
        shifted = trajectory.start < now
        start = float(now if shifted else trajectory.start)
        if spline is None:
            spline = JointSpline(t, p, points.v, points.a)
        placeholder = ScheduledTrajectory(start, float(trajectory.start), shifted, t, p,
                                          points.v, points.a, points, spline=spline)
        i = bisect.bisect_left(self._starts, start)
        if i < len(self._starts) and self._starts[i] == start:
            del self._trajectories[i], self._starts[i]   # same start: the newer one wins
        self._trajectories.insert(i, placeholder)
        self._starts.insert(i, start)
        # this one's lead-in, and those of the later ones, depend on what runs before them
        for j in range(i, len(self._trajectories)):
            self._trajectories[j] = self._resolve(j)
        return self._trajectories[i]

    def drop_after(self, t: float) -> list[ScheduledTrajectory]:
        """Drop the trajectories pending after ``t`` (start > t), as a replacement starting
        at ``t`` does (joint_trajectory_controller replaces the whole trajectory from the new
        one's start on). Returns them, in order."""
        i = bisect.bisect_right(self._starts, t)
        dropped = self._trajectories[i:]
        del self._trajectories[i:], self._starts[i:]
        return dropped

    def clear(self, hold: ArrayLike | None = None) -> None:
        """Drop every trajectory and hold ``hold`` (default: the position held so far)."""
        if hold is not None:
            hold = np.array(hold, dtype=np.float64).reshape(-1)
            if hold.shape != (self._joints,) or not np.all(np.isfinite(hold)):
                raise ValueError(f'hold position {hold} must be {self._joints} finite angles')
            self._hold = hold
        self._trajectories.clear()
        self._starts.clear()

    def prune(self, t: float) -> None:
        """Forget what can no longer matter for queries at times >= ``t``.

        Superseded trajectories whose successor has started are dropped; a last trajectory
        that has ended becomes the held position.
        """
        trajs = self._trajectories
        while len(trajs) >= 2 and self._starts[1] <= t:
            del trajs[0], self._starts[0]
        if len(trajs) == 1 and trajs[0].end <= t:
            self._hold = trajs[0].p[-1].copy()
            del trajs[0], self._starts[0]

    # -- evaluation --------------------------------------------------------------------------

    def motor_at(self, t: ArrayLike) -> NDArray[np.float64]:
        """Commanded motor angles [rad] at the sample times ``t`` [s], shape (N, J)."""
        return self.state_at(t)[0]

    def state_at(self, t: ArrayLike) -> _State:
        """Commanded motor (p, v, a) at times ``t`` [s], each of shape (N, J).

        :param t: (N,) sample times, any order, finite.
        """
        t = np.asarray(t, dtype=np.float64).reshape(-1)
        if not np.all(np.isfinite(t)):
            raise ValueError('sample times must be finite')
        n = t.size
        if n == 1 and self._trajectories:   # the realtime plant's every sample: no masks
            i = bisect.bisect_right(self._starts, float(t[0])) - 1
            if i >= 0:
                traj = self._trajectories[i]
                return traj.state(t - traj.start)
        p = np.empty((n, self._joints))
        p[:] = self._hold
        v = np.zeros((n, self._joints))
        a = np.zeros((n, self._joints))
        if not self._trajectories or n == 0:
            return p, v, a
        index = np.searchsorted(np.asarray(self._starts), t, side='right') - 1
        first, last = int(index.min()), int(index.max())
        for i in range(max(first, 0), last + 1):
            mask = index == i
            if not mask.any():
                continue
            traj = self._trajectories[i]
            p[mask], v[mask], a[mask] = traj.state(t[mask] - traj.start)
        return p, v, a

    def motor_state_one(self, t: float) -> tuple[list[float], list[float]]:
        """Commanded motor ``(p, v)`` at one sample time ``t`` [s], one float per joint: the
        realtime plant's every sample, without numpy (the values equal
        ``state_at([t])``'s)."""
        if self._trajectories:
            i = bisect.bisect_right(self._starts, t) - 1
            if i >= 0:
                traj = self._trajectories[i]
                return traj.spline.at(t - traj.start)
        return self._hold.tolist(), [0.0] * self._joints

    def _state_before(self, i: int, time: float) -> _State:
        """(p, v, a) at ``time`` from the trajectories before index ``i`` (or the hold)."""
        if i == 0:
            zero = np.zeros(self._joints)
            return self._hold.copy(), zero, zero.copy()
        prev = self._trajectories[i - 1]
        p, v, a = prev.state(np.array([time - prev.start]))
        return p[0], v[0], a[0]

    def _resolve(self, i: int) -> ScheduledTrajectory:
        """Trajectory ``i`` with its lead-in from the state in force at its start."""
        traj = self._trajectories[i]
        src = traj.source
        t = np.asarray(src.t, dtype=np.float64)
        p = np.asarray(src.p, dtype=np.float64)
        v = None if src.v is None else np.asarray(src.v, dtype=np.float64)
        a = None if src.a is None or v is None else np.asarray(src.a, dtype=np.float64)
        p0, v0, a0 = self._state_before(i, traj.start)
        jump = 0.0
        spline = None
        if t[0] > 0.0:
            t = np.concatenate(([0.0], t))
            p = np.vstack((p0, p))
            v = None if v is None else np.vstack((v0, v))
            a = None if a is None else np.vstack((a0, a))
        else:   # its own points, so its own spline
            jump = float(np.max(np.abs(p[0] - p0)))
            spline = traj.spline
        return ScheduledTrajectory(traj.start, traj.requested_start, traj.shifted, t, p, v, a,
                                   src, jump, spline)
