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

"""How a stop or a new goal takes over the trajectory generator's running reference, pure.

The trajectory_generator node asks :func:`plan_handoff` when a stop is requested (``~/stop``)
or a goal arrives with ``busy_policy: preempt``:

* **The handoff instant.** The first sample of the running reference's control grid (its
  start + k ``control_period``, k >= :data:`MIN_HANDOFF_SAMPLES`) at or after the request plus
  ``handoff_lead`` (:func:`frogleg_ros.planning.stop_rules.handoff_index`). On that grid the
  compensator splices the new command into the one it published
  (:mod:`frogleg_ros.compensation.replacement`). A request before the running reference starts
  takes over :data:`MIN_HANDOFF_SAMPLES` into it: the plant executes a command's stamp once, so a
  pending command is not withdrawn, it is replaced.
* **The state there** is the running reference's (position, velocity, acceleration of the
  joint it moves), planned from, not the measured one (joint_trajectory_controller blends from
  its desired state too).
* **A stop** (:func:`frogleg_ros.planning.stopping.plan_stop`) brings that joint to rest as fast as
the
  running move's limits allow.
* **A preemption** to (r, theta): an r move that keeps theta is preempted to the new r
  (:func:`frogleg_ros.planning.stopping.plan_preempt`); a theta move is preempted to the new theta,
  then the new r is reached from rest, as any goal (rotate, then extend,
  :func:`frogleg_ros.planning.reference.plan_goal`); an r move to a goal in another direction stops
  first, then rotates and extends.
* A reference at rest at the handoff (its settle tail) is not taken over (no moves): nothing
  moves, so a stop has nothing to do and a new goal is planned after it as any goal. The node
  takes over the reference queued after it instead, as it starts, if there is one: so every
  replacement starts in motion, which is how the compensator tells it from a new move.
* A reference whose command the plant executes late (shifted: it reached the plant after its
  start) is taken over on the grid of when it runs (its stamp plus the shift, which the
  plant's status gives to the generator and the compensator alike).

Times: ROS time in integer nanoseconds; SI units (m, rad, s).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from frogleg_ros.planning.reference import Move, plan_goal, reference_points, ZERO_MOVE
from frogleg_ros.planning.stop_rules import goal_refusal, handoff_index
from frogleg_ros.planning.stopping import MovingState, plan_preempt, plan_stop
from frogleg_ros.planning.trajectory import (ANGULAR_LIMITS, MotionLimits, plan_move,
                                             RADIAL_LIMITS)

__all__ = ['HandoffPlan', 'MIN_HANDOFF_SAMPLES', 'handoff_sample', 'plan_handoff',
           'warm_up']

#: The earliest handoff, in control periods from the running reference's start: the
#: compensator's fit of Eq. 10 from a moving state needs the two samples before it.
MIN_HANDOFF_SAMPLES = 2
_NS = 1_000_000_000


class HandoffPlan(NamedTuple):
    """A stop or preemption of one running reference.

    :ivar handoff_ns: the handoff instant [ns, ROS time]: the first new reference's stamp.
    :ivar pose: (r [m], theta [rad]) of the running reference there.
    :ivar moving: whether the running reference moves there (else it is in its settle tail).
    :ivar moves: the new references' moves, in order: the first starts at ``pose`` in the
        running reference's state (a stop of no length from rest), the others from rest.
    """

    handoff_ns: int
    pose: tuple[float, float]
    moving: bool
    moves: tuple[Move, ...]

    @property
    def rest(self) -> tuple[float, float]:
        """(r, theta) where the new references end."""
        return self.moves[-1].end if self.moves else self.pose


def handoff_sample(start_ns: int, request_ns: int, dt_ns: int, lead: float) -> int:
    """The handoff's sample index on the grid ``start_ns + k dt_ns`` of a reference.

    :param start_ns: the reference's start [ns]; :param request_ns: the request [ns].
    :param dt_ns: the control period [ns]; :param lead: the handoff lead [s].
    :returns: k >= :data:`MIN_HANDOFF_SAMPLES`.
    :raises ValueError: if the lead is outside its bounds.
    """
    t_request = (request_ns - start_ns) / _NS
    if t_request >= 0.0:
        k = handoff_index(t_request, dt_ns / _NS, lead)
    else:   # before the reference starts (its start delay): the lead counts from the request
        handoff_index(0.0, dt_ns / _NS, lead)   # the lead's bounds
        k = math.ceil((t_request + lead) / (dt_ns / _NS) - 1e-9)
    return max(k, MIN_HANDOFF_SAMPLES)


def plan_handoff(move: Move, start_ns: int, request_ns: int, dt_ns: int, lead: float,
                 goal: tuple[float, float] | None = None,
                 radial: MotionLimits = RADIAL_LIMITS, angular: MotionLimits = ANGULAR_LIMITS,
                 workspace: tuple[float, float] | None = None) -> HandoffPlan:
    """Plan a stop (``goal`` None) or a preemption to ``goal`` of the running ``move``.

    :param move: the running reference's move; :param start_ns: when it starts [ns] (its
        stamp plus the plant's shift).
    :param request_ns: when the stop or new goal arrived [ns, the same clock].
    :param dt_ns: the control period [ns]; :param lead: the handoff lead [s].
    :param goal: (r [m], theta [rad]) of a preemption, or None for a stop.
    :param radial, angular: the limits of a preemption's new moves (a stop uses the limits the
        running move was planned with).
    :param workspace: (r_min, r_max) [m]: a stop that would rest, or a goal, outside it is
        refused.
    :returns: the plan (module docstring).
    :raises ValueError: if the lead is out of bounds, the state exceeds the limits, the goal or
        the stop's rest is outside the workspace, or ruckig finds no plan; the running move is
        then left alone.
    """
    k = handoff_sample(start_ns, request_ns, dt_ns, lead)
    t = k * dt_ns / _NS
    handoff_ns = start_ns + k * dt_ns
    profile = move.profile
    radial_move = move.joint == 'blade_r'
    moving = t < profile.duration
    state = MovingState.of(profile, t) if moving else MovingState(profile.goal)
    pose = (state.position, move.other) if radial_move else (move.other, state.position)
    space = workspace if radial_move else None

    def stop() -> Move:
        return Move(move.joint, plan_stop(state, profile.limits, space), move.other)

    if not moving:   # nothing to take over: the node says so, or queues the goal as any
        return HandoffPlan(handoff_ns, pose, False, ())
    if goal is None:
        return HandoffPlan(handoff_ns, pose, True, (stop(),))
    goal = (float(goal[0]), float(goal[1]))
    reason = goal_refusal(goal[0], *workspace) if workspace is not None else None
    if reason:
        raise ValueError(reason)
    if radial_move and abs(goal[1] - pose[1]) <= ZERO_MOVE:
        # the goal was judged against the workspace above
        moves = (Move('blade_r', plan_preempt(state, goal[0], radial), pose[1]),)
    elif radial_move:
        first = stop()
        moves = (first, *plan_goal(first.end, goal, radial, angular))
    else:
        first = Move('blade_theta', plan_preempt(state, goal[1], angular), pose[0])
        moves = (first, *plan_goal(first.end, goal, radial, angular))
    return HandoffPlan(handoff_ns, pose, moving, moves)


def warm_up(settle_time: float = 0.5) -> None:
    """Plan a stop and a preemption of a short move and write their references' points once,
    so that the first stop of a process does not pay for the first calls of what they use (in
    trajectory_generator a cold stop took 80 ms, a warm one 2 ms)."""
    move = Move('blade_r', plan_move(0.30, 0.31), 0.0)
    for goal in (None, (0.30, 0.0)):
        plan = plan_handoff(move, 0, 10 * _NS // 1000, _NS // 1000, 0.002, goal)
        for new in plan.moves:
            reference_points(new, settle_time)
