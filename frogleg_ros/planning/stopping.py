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

"""A controlled stop and a change of goal from a moving state, planned with ruckig, pure.

Both take over the running reference at a handoff instant (:mod:`frogleg_ros.planning.stop_rules`)
from its state there, position, velocity and acceleration, which ruckig accepts as the
initial state of any plan:

* :func:`plan_stop`: the arm comes to rest as fast as the limits allow, jerk-limited: ruckig's
  velocity interface with target velocity and acceleration 0. It rests wherever that brings
  it; :func:`minimum_stop_time` is the same optimum in closed form, the check of it;
* :func:`plan_preempt`: the time-optimal jerk-limited move from that state to a new goal, at
  rest there.

Each returns a :class:`~frogleg_ros.planning.trajectory.Profile1D` that starts in motion (its first
breakpoint carries the handoff state) and ends at rest. A stop from rest is a profile of no
length.

Units are SI: metres (or radians) and seconds.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
import ruckig

from frogleg_ros.planning.stop_rules import goal_refusal, state_refusal
from frogleg_ros.planning.trajectory import (MotionLimits, Profile1D, profile_from_ruckig,
                                             RADIAL_LIMITS)

__all__ = ['MovingState', 'minimum_stop_time', 'plan_preempt', 'plan_stop']


@dataclass(frozen=True)
class MovingState:
    """The state a stop or preemption starts from (m, m/s, m/s^2, or rad, ...)."""

    position: float
    velocity: float = 0.0
    acceleration: float = 0.0

    @classmethod
    def of(cls, profile: Profile1D, t: float) -> MovingState:
        """The state of a planned reference at ``t`` from its start [s]."""
        p, v, a = profile.evaluate(np.array([t]))
        return cls(float(p[0]), float(v[0]), float(a[0]))

    @property
    def at_rest(self) -> bool:
        """Whether velocity and acceleration are both zero."""
        return self.velocity == 0.0 and self.acceleration == 0.0


def _check(state: MovingState, limits: MotionLimits) -> None:
    if not math.isfinite(state.position):
        raise ValueError(f'the handoff position {state.position!r} is not finite')
    reason = state_refusal(state.velocity, state.acceleration, limits.max_velocity,
                           limits.max_acceleration)
    if reason:
        raise ValueError(reason)


def _calculate(inp: ruckig.InputParameter, what: str) -> ruckig.Trajectory:
    trajectory = ruckig.Trajectory(1)
    result = ruckig.Ruckig(1).calculate(inp, trajectory)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise ValueError(f'ruckig could not plan the {what}: {result}; check the limits (SI '
                         'units) and the state at the handoff')
    return trajectory


def _input(state: MovingState, limits: MotionLimits) -> ruckig.InputParameter:
    inp = ruckig.InputParameter(1)
    inp.current_position = [state.position]
    inp.current_velocity = [state.velocity]
    inp.current_acceleration = [state.acceleration]
    inp.target_velocity = [0.0]
    inp.target_acceleration = [0.0]
    inp.max_velocity = [limits.max_velocity]
    inp.max_acceleration = [limits.max_acceleration]
    inp.max_jerk = [limits.max_jerk]
    return inp


def plan_stop(state: MovingState, limits: MotionLimits = RADIAL_LIMITS,
              workspace: tuple[float, float] | None = None, brake: bool = False) -> Profile1D:
    """The time-optimal jerk-limited stop from a moving state (ruckig's velocity interface).

    :param state: the reference's state at the handoff.
    :param limits: the limits of the running move (default Eq. 11).
    :param workspace: (r_min, r_max) [m]: a stop that would rest outside it is refused.
    :param brake: accept a state beyond the limits, which ruckig first brakes into them (a
        stop planned from a compensated command's state, not from a reference); default:
        refuse it.
    :returns: the stop, from ``state`` to rest; of no length if ``state`` is at rest.
    :raises ValueError: if the state exceeds the limits or the stop would leave the workspace.
    """
    if not brake:
        _check(state, limits)
    if state.at_rest:
        return Profile1D(state.position, state.position, 0.0, np.zeros(1),
                         np.full(1, state.position), np.zeros(1), np.zeros(1), np.zeros(0),
                         limits)
    inp = _input(state, limits)
    inp.control_interface = ruckig.ControlInterface.Velocity
    trajectory = _calculate(inp, 'stop')
    rest = float(trajectory.at_time(trajectory.duration)[0][0])
    if workspace is not None:
        reason = goal_refusal(rest, *workspace, what='stop\'s resting point')
        if reason:
            raise ValueError(reason)
    return profile_from_ruckig(trajectory, state.position, rest, limits)


def plan_preempt(state: MovingState, goal: float, limits: MotionLimits = RADIAL_LIMITS,
                 workspace: tuple[float, float] | None = None) -> Profile1D:
    """The time-optimal jerk-limited move from a moving state to ``goal``, at rest there.

    :param state: the reference's state at the handoff.
    :param goal: the new goal (m or rad).
    :param limits: the limits of the new move (default Eq. 11).
    :param workspace: (r_min, r_max) [m]: a goal outside it is refused.
    :returns: the new move, from ``state`` to rest at ``goal``.
    :raises ValueError: if the goal is refused or the state exceeds the limits.
    """
    if workspace is not None:
        reason = goal_refusal(goal, *workspace)
        if reason:
            raise ValueError(reason)
    elif not math.isfinite(goal):
        raise ValueError(f'the new goal {goal!r} is not finite')
    _check(state, limits)
    inp = _input(state, limits)
    inp.target_position = [float(goal)]
    trajectory = _calculate(inp, f'move to the new goal {goal!r}')
    return profile_from_ruckig(trajectory, state.position, float(goal), limits)


def minimum_stop_time(velocity: float, acceleration: float,
                      limits: MotionLimits = RADIAL_LIMITS) -> float:
    """The shortest time to bring (v, a) to rest under the jerk and acceleration limits.

    Closed form, independent of ruckig (the check of :func:`plan_stop`). Ramping the
    acceleration to zero at full jerk leaves ``v + a |a| / (2 J)``; if that is positive the
    optimum ramps the acceleration to ``a_p < 0`` and back (``a_p^2 = J v + a^2 / 2``, from
    the velocity the two ramps take away), holding ``a_p = -A`` in between when that bound is
    reached; a negative one is the mirror image.

    :param velocity: [m/s]; :param acceleration: [m/s^2], within the limits.
    :returns: the stopping time [s].
    """
    jerk, amax = limits.max_jerk, limits.max_acceleration
    v, a = float(velocity), float(acceleration)
    residual = v + a * abs(a) / (2.0 * jerk)
    if residual == 0.0:
        return abs(a) / jerk
    if residual < 0.0:
        v, a = -v, -a
    peak = math.sqrt(jerk * v + a * a / 2.0)
    if peak <= amax:
        return (a + peak) / jerk + peak / jerk
    cruise = (v + (a * a - amax * amax) / (2.0 * jerk) - amax * amax / (2.0 * jerk)) / amax
    return (a + amax) / jerk + cruise + amax / jerk
