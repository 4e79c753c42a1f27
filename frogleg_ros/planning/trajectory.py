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

"""Jerk-limited point-to-point reference moves, planned with ruckig.

The paper tracks rest-to-rest moves of the blade radius ``r`` under the limits of its Eq. 11
(200 mm/s, 3 m/s^2, 100 m/s^3). :func:`plan_move` asks ruckig for the time-optimal one-DOF
move and stores it as a :class:`Profile1D`: the times where the jerk changes and the state at
each of them. Between two breakpoints the jerk is constant, so the reference is exactly a
piecewise cubic and :meth:`Profile1D.evaluate` computes it in closed form, vectorised, without
calling back into ruckig.

:func:`sample` turns one profile into a uniformly sampled reference with a settle tail (what a
simulation or a 1 kHz controller consumes); :func:`chain` does the same for moves executed one
after another. :func:`breakpoint_states` gives the points a ``JointTrajectory`` has to carry:
quintic interpolation between states at the phase boundaries reproduces the profile exactly
(see :mod:`frogleg_ros.core.interpolation`).

Units are SI: metres (or radians) and seconds.
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
import ruckig

__all__ = [
    'ANGULAR_LIMITS',
    'BreakpointStates',
    'MotionLimits',
    'Profile1D',
    'RADIAL_LIMITS',
    'SampledTrajectory',
    'breakpoint_states',
    'chain',
    'plan_move',
    'profile_from_ruckig',
    'sample',
]

# More samples than this means dt is far too small for a reference of a few seconds.
_MAX_SAMPLES = 100_000_000
# Relative slack on duration / dt so a duration that is a whole number of steps, give or take
# rounding, does not gain an extra motion sample.
_STEP_ROUNDING = 1e-9
# Largest mismatch (m or rad) accepted between one move's goal and the next move's start.
_CHAIN_GAP = 1e-9


@dataclass(frozen=True)
class MotionLimits:
    """Symmetric kinematic limits for one degree of freedom.

    Units follow the coordinate: m, m/s, m/s^2, m/s^3 for the radius ``r``; rad, rad/s, ... for
    the angle ``theta``. An instance is validated on construction, so an invalid one cannot
    exist.

    :param max_velocity: largest speed, > 0.
    :param max_acceleration: largest magnitude of acceleration, > 0.
    :param max_jerk: largest magnitude of jerk, > 0.
    :raises ValueError: if a limit is not a positive finite number.
    """

    max_velocity: float
    max_acceleration: float
    max_jerk: float

    def __post_init__(self) -> None:
        """Reject limits that no planner could honour."""
        self.validate()

    def validate(self) -> None:
        """Check that every limit is a positive finite number.

        :raises ValueError: naming the first offending field and the allowed range.
        """
        for name in ('max_velocity', 'max_acceleration', 'max_jerk'):
            value = getattr(self, name)
            try:
                ok = math.isfinite(float(value)) and float(value) > 0.0
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError(
                    f'MotionLimits.{name}={value!r} is invalid: it must be a finite number in '
                    '(0, inf); pass the limit in SI units (e.g. m/s, m/s^2, m/s^3)')


#: Eq. 11 of the paper for the blade radius ``r``: 200 mm/s, 3 m/s^2, 100 m/s^3.
RADIAL_LIMITS = MotionLimits(max_velocity=0.2, max_acceleration=3.0, max_jerk=100.0)

#: Our defaults for the angle ``theta`` (rad/s, rad/s^2, rad/s^3). The paper moves only ``r``
#: and gives no limits for ``theta``; these are placeholders of a plausible size, not data.
ANGULAR_LIMITS = MotionLimits(max_velocity=1.0, max_acceleration=5.0, max_jerk=100.0)


def _readonly(values: ArrayLike) -> NDArray[np.float64]:
    """Return a float64 copy of ``values`` that cannot be written to."""
    out = np.array(values, dtype=np.float64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Profile1D:
    """A rest-to-rest jerk-limited move of one coordinate, exactly a piecewise cubic.

    Breakpoint ``i`` is at time ``breakpoints[i]`` (s, from the start of the move) with state
    ``(positions[i], velocities[i], accelerations[i])``; the jerk is ``jerks[i]`` on
    ``[breakpoints[i], breakpoints[i + 1])``. Only times where the jerk changes are kept:
    ruckig's zero-length phases are dropped and neighbouring phases of equal jerk merged.
    ``breakpoints`` always starts at 0 and ends at ``duration``; for a zero-length move it is
    the single time 0 and ``jerks`` is empty.

    ``eq=False`` because the fields are arrays, for which ``==`` is not a truth value; the
    arrays are read-only so the instance stays frozen in fact.

    :param start: position at t = 0 (m or rad).
    :param goal: position at t = ``duration`` (m or rad).
    :param duration: length of the move (s).
    :param breakpoints: increasing times from 0 to ``duration`` (s), shape (n + 1,).
    :param positions: position at each breakpoint, shape (n + 1,).
    :param velocities: velocity at each breakpoint, shape (n + 1,).
    :param accelerations: acceleration at each breakpoint, shape (n + 1,).
    :param jerks: jerk on each of the n intervals, shape (n,).
    :param limits: the limits the move was planned with.
    :raises ValueError: if the arrays do not describe a profile as above.
    """

    start: float
    goal: float
    duration: float
    breakpoints: NDArray[np.float64]
    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]
    accelerations: NDArray[np.float64]
    jerks: NDArray[np.float64]
    limits: MotionLimits

    def __post_init__(self) -> None:
        """Freeze the arrays and check that they fit together."""
        for name in ('breakpoints', 'positions', 'velocities', 'accelerations', 'jerks'):
            object.__setattr__(self, name, _readonly(getattr(self, name)))
        n = self.jerks.shape
        if self.jerks.ndim != 1 or any(
                getattr(self, name).shape != (n[0] + 1,)
                for name in ('breakpoints', 'positions', 'velocities', 'accelerations')):
            raise ValueError(
                'Profile1D needs 1-D breakpoints, positions, velocities and accelerations of '
                f'one element more than jerks (got jerks of shape {n}); build it with plan_move')
        if (self.breakpoints[0] != 0.0 or self.breakpoints[-1] != self.duration
                or np.any(np.diff(self.breakpoints) <= 0.0)):
            raise ValueError(
                'Profile1D.breakpoints must increase strictly from 0 to duration='
                f'{self.duration!r} s; build it with plan_move')

    def evaluate(
        self, t: ArrayLike,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Position, velocity and acceleration of the reference at times ``t``.

        Closed form from the breakpoint states. Before 0 the coordinate is at rest at
        ``start``; from ``duration`` on it is at rest at ``goal``.

        :param t: times from the start of the move (s), any shape.
        :returns: ``(p, v, a)``, each an array of the shape of ``t``.
        :raises ValueError: if a time is NaN.
        """
        t = np.asarray(t, dtype=np.float64)
        if np.isnan(t).any():
            raise ValueError('Profile1D.evaluate got NaN times; pass finite times in seconds')
        if self.jerks.size == 0:
            return (np.full(t.shape, self.goal), np.zeros(t.shape), np.zeros(t.shape))
        tc = np.clip(t, 0.0, self.duration)
        i = np.clip(np.searchsorted(self.breakpoints, tc, side='right') - 1,
                    0, self.jerks.size - 1)
        s = tc - self.breakpoints[i]
        p0, v0, a0, j = (self.positions[i], self.velocities[i], self.accelerations[i],
                         self.jerks[i])
        # Constant jerk: the same Horner forms ruckig integrates with.
        p = p0 + s * (v0 + s * (a0 / 2.0 + s * j / 6.0))
        v = v0 + s * (a0 + s * j / 2.0)
        a = a0 + s * j
        done = t >= self.duration
        return np.where(done, self.goal, p), np.where(done, 0.0, v), np.where(done, 0.0, a)


def plan_move(start: float, goal: float, limits: MotionLimits = RADIAL_LIMITS) -> Profile1D:
    """Plan the time-optimal jerk-limited move from ``start`` to ``goal``, both at rest.

    One DOF, offline ruckig, symmetric limits. A zero-length move has ``duration`` 0.

    :param start: initial position (m or rad).
    :param goal: final position (m or rad).
    :param limits: velocity, acceleration and jerk limits; defaults to Eq. 11.
    :returns: the move as a :class:`Profile1D`.
    :raises ValueError: if ``start`` or ``goal`` is not finite.
    :raises RuntimeError: if ruckig finds no trajectory.
    """
    for name, value in (('start', start), ('goal', goal)):
        if not math.isfinite(value):
            raise ValueError(
                f'plan_move {name}={value!r} is not finite; pass positions in metres '
                '(or radians) as finite floats')
    start, goal = float(start), float(goal)

    inp = ruckig.InputParameter(1)
    inp.current_position = [start]
    inp.current_velocity = [0.0]
    inp.current_acceleration = [0.0]
    inp.target_position = [goal]
    inp.target_velocity = [0.0]
    inp.target_acceleration = [0.0]
    inp.max_velocity = [limits.max_velocity]
    inp.max_acceleration = [limits.max_acceleration]
    inp.max_jerk = [limits.max_jerk]
    trajectory = ruckig.Trajectory(1)
    result = ruckig.Ruckig(1).calculate(inp, trajectory)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise RuntimeError(
            f'ruckig could not plan {start!r} -> {goal!r} with {limits}: {result}; check that '
            'the limits are in SI units and of a sensible size')

    profile = profile_from_ruckig(trajectory, start, goal, limits)
    if profile.velocities[0] != 0.0 or profile.accelerations[0] != 0.0:
        raise RuntimeError('ruckig planned a move from rest that does not start at rest; '
                           'this is a bug in plan_move, please report it')
    return profile


def profile_from_ruckig(trajectory: 'ruckig.Trajectory', start: float, goal: float,
                        limits: MotionLimits) -> Profile1D:
    """A one-DOF ruckig trajectory as a :class:`Profile1D`, from any initial state.

    ruckig's brake pre-phases (planned when the initial state exceeds the limits) and its
    seven phases are kept in order; zero-length phases are dropped and neighbouring phases of
    equal jerk merged. The profile ends at rest at ``goal``.

    :param trajectory: a calculated one-DOF ruckig trajectory that ends at rest.
    :param start: its initial position; :param goal: its final position (m or rad).
    :param limits: the limits it was planned with.
    :returns: the trajectory as a :class:`Profile1D`.
    """
    (profile,), = trajectory.profiles
    phases = []     # (duration, jerk, p, v, a at the start of the phase)
    brake = profile.brake
    for k in range(len(brake.t)):
        if brake.t[k] > 0.0:
            phases.append((brake.t[k], brake.j[k], brake.p[k], brake.v[k], brake.a[k]))
    for k in range(len(profile.t)):
        phases.append((profile.t[k], profile.j[k], profile.p[k], profile.v[k], profile.a[k]))
    duration = float(trajectory.duration)
    # Keep phase k if it has length and its jerk differs from the phase kept before it.
    keep: list[int] = []
    ends = np.cumsum([ph[0] for ph in phases])      # sequential, as ruckig's t_sum
    previous_end = 0.0
    for k, phase in enumerate(phases):
        if ends[k] > previous_end:
            if not keep or phase[1] != phases[keep[-1]][1]:
                keep.append(k)
            previous_end = ends[k]
    starts = [0.0] + [float(ends[k - 1]) for k in keep[1:]]
    return Profile1D(
        start=start,
        goal=goal,
        duration=duration,
        breakpoints=np.array(starts + [duration] if keep else [0.0]),
        positions=np.array([phases[k][2] for k in keep] + [goal]),
        velocities=np.array([phases[k][3] for k in keep] + [0.0]),
        accelerations=np.array([phases[k][4] for k in keep] + [0.0]),
        jerks=np.array([phases[k][1] for k in keep]),
        limits=limits,
    )


@dataclass(frozen=True, eq=False)
class SampledTrajectory:
    """A reference sampled every ``dt`` seconds, one or more moves with settle tails.

    :param t: sample times (s), ``t0 + k * dt``, shape (N,).
    :param position: reference position (m or rad), shape (N,).
    :param velocity: reference velocity, shape (N,).
    :param acceleration: reference acceleration, shape (N,).
    :param dt: sample period (s).
    :param motion_end: time at which the reference reaches the (last) goal (s).
    :param goal: the (last) goal position.
    :param motion_ends: time at which each move reaches its goal (s), shape (moves,).
    :param goals: the goal of each move, shape (moves,).
    """

    t: NDArray[np.float64]
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    dt: float
    motion_end: float
    goal: float
    motion_ends: NDArray[np.float64]
    goals: NDArray[np.float64]

    def __post_init__(self) -> None:
        """Freeze the arrays."""
        for name in ('t', 'position', 'velocity', 'acceleration', 'motion_ends', 'goals'):
            object.__setattr__(self, name, _readonly(getattr(self, name)))


def _check_grid(dt: float, settle_time: float, t0: float) -> int:
    """Validate the sampling arguments and return the settle tail length in samples."""
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f'dt={dt!r} s must be finite and > 0, e.g. 0.001 for 1 kHz')
    if not (math.isfinite(settle_time) and settle_time >= 0.0):
        raise ValueError(f'settle_time={settle_time!r} s must be finite and >= 0')
    if not math.isfinite(t0):
        raise ValueError(f't0={t0!r} s must be finite')
    return round(settle_time / dt)


def _motion_steps(profile: Profile1D, dt: float) -> int:
    """Return ceil(duration / dt), the index of the first sample at the goal."""
    return math.ceil(profile.duration / dt * (1.0 - _STEP_ROUNDING))


def sample(
    profile: Profile1D, dt: float = 0.001, settle_time: float = 0.5, t0: float = 0.0,
) -> SampledTrajectory:
    """Sample one move every ``dt`` from its start through a settle tail.

    There are ``ceil(duration / dt) + round(settle_time / dt) + 1`` samples at
    ``t0 + k * dt``. Sample ``ceil(duration / dt)``, the last motion sample, and all after it
    are exactly the goal with zero velocity and acceleration.

    :param profile: the move, from :func:`plan_move`.
    :param dt: sample period (s), > 0.
    :param settle_time: length of the tail at rest after the move (s), >= 0.
    :param t0: time of the first sample (s).
    :returns: the sampled reference.
    :raises ValueError: if ``dt``, ``settle_time`` or ``t0`` is out of range.
    """
    return chain([profile], dt=dt, settle_time=settle_time, t0=t0)


def chain(
    profiles: Sequence[Profile1D], dt: float = 0.001, settle_time: float = 0.5,
    t0: float = 0.0,
) -> SampledTrajectory:
    """Sample moves executed one after another, each followed by its own settle tail.

    Move ``i + 1`` starts on the sample where the tail of move ``i`` ends, so all samples lie
    on one grid ``t0 + k * dt``. A single move gives the same samples as :func:`sample`.

    :param profiles: the moves in order; each must start where the one before it ends.
    :param dt: sample period (s), > 0.
    :param settle_time: length of the tail at rest after each move (s), >= 0.
    :param t0: time of the first sample (s).
    :returns: the sampled reference; ``motion_ends`` and ``goals`` list every move.
    :raises ValueError: if there are no profiles, consecutive moves do not meet, or ``dt``,
        ``settle_time`` or ``t0`` is out of range.
    """
    if len(profiles) == 0:
        raise ValueError('chain needs at least one profile; plan moves with plan_move')
    settle = _check_grid(dt, settle_time, t0)
    for i in range(1, len(profiles)):
        gap = profiles[i].start - profiles[i - 1].goal
        if abs(gap) > _CHAIN_GAP:
            raise ValueError(
                f'move {i} starts at {profiles[i].start!r} but move {i - 1} ends at '
                f'{profiles[i - 1].goal!r}; plan each move from the previous goal')
    steps = [_motion_steps(p, dt) for p in profiles]
    n = sum(steps) + settle * len(profiles) + 1
    if n > _MAX_SAMPLES:
        raise ValueError(f'{n} samples at dt={dt!r} s is too many; choose a larger dt')

    position = np.empty(n)
    velocity = np.empty(n)
    acceleration = np.empty(n)
    motion_ends = np.empty(len(profiles))
    first = 0
    for i, (profile, m) in enumerate(zip(profiles, steps)):
        motion_ends[i] = t0 + first * dt + profile.duration
        moving = slice(first, first + m)
        position[moving], velocity[moving], acceleration[moving] = profile.evaluate(
            np.arange(m) * dt)
        resting = slice(first + m, first + m + settle + 1)
        position[resting] = profile.goal
        velocity[resting] = 0.0
        acceleration[resting] = 0.0
        first += m + settle
    return SampledTrajectory(
        t=t0 + np.arange(n) * dt,
        position=position,
        velocity=velocity,
        acceleration=acceleration,
        dt=float(dt),
        motion_end=float(motion_ends[-1]),
        goal=profiles[-1].goal,
        motion_ends=motion_ends,
        goals=np.array([p.goal for p in profiles]),
    )


class BreakpointStates(NamedTuple):
    """States of a profile at its breakpoints, the points of a ``JointTrajectory``.

    Each field has shape (n + 1,) for a profile of n constant-jerk intervals.
    """

    #: Breakpoint times (s), offset by ``t0``.
    t: NDArray[np.float64]
    #: Position at each breakpoint (m or rad).
    position: NDArray[np.float64]
    #: Velocity at each breakpoint.
    velocity: NDArray[np.float64]
    #: Acceleration at each breakpoint.
    acceleration: NDArray[np.float64]


def breakpoint_states(profile: Profile1D, t0: float = 0.0) -> BreakpointStates:
    """Return the times and states at which the profile's jerk changes.

    Quintic interpolation between these points (joint_trajectory_controller's spline when
    positions, velocities and accelerations are all given) reproduces the piecewise-cubic
    profile exactly, since a cubic is its own quintic Hermite interpolant.

    :param profile: the move.
    :param t0: time of the move's start (s), added to every breakpoint.
    :returns: ``(t, position, velocity, acceleration)`` at the breakpoints, as new arrays.
    :raises ValueError: if ``t0`` is not finite.
    """
    if not math.isfinite(t0):
        raise ValueError(f't0={t0!r} s must be finite')
    return BreakpointStates(
        t=t0 + profile.breakpoints,
        position=profile.positions.copy(),
        velocity=profile.velocities.copy(),
        acceleration=profile.accelerations.copy(),
    )
