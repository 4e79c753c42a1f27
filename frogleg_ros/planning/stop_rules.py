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

"""The rules of a stop and of a preemption from a moving state, pure Python.

Where a stop or a new goal takes over a running move, and what is refused:

* the handoff instant is :data:`~frogleg_ros.core.defaults.HANDOFF_LEAD` (a bound in
  [:data:`~frogleg_ros.core.defaults.MIN_HANDOFF_LEAD`,
  :data:`~frogleg_ros.core.defaults.MAX_HANDOFF_LEAD`]) after the request, on the control grid
  (:func:`handoff_index`): time for the compensator to fit the new command and for the
  delivery to the plant before the running command reaches that instant;
* a stop or a preemption is planned from the running *reference's* state at the handoff; a
  state beyond the limits, a stop that would come to rest outside the workspace, or a new goal
  outside it is refused with the reason (:func:`state_refusal`, :func:`goal_refusal`), and the
  running move is left alone;
* the jump of a sampled command across the start of its replacement (:func:`joint_jumps`),
  what a stop study reports; the plant's rules for a replacement (it must join the running
  command and arrive before its start) are :mod:`frogleg_ros.execution.replacement_rules`.

SI units: m, rad, s; stamps and durations on the control grid are whole samples.
"""

from __future__ import annotations

import math

import numpy as np

from frogleg_ros.core.defaults import HANDOFF_LEAD, MAX_HANDOFF_LEAD, MIN_HANDOFF_LEAD

__all__ = ['JUMP_SAMPLES', 'STATE_SLACK', 'STOP_ATTEMPTS', 'goal_refusal', 'handoff_index',
           'joint_jumps', 'state_refusal']

#: Relative slack on the limits when a state is checked against them (rounding of samples).
STATE_SLACK = 1e-6
#: How often a stop or a preemption is planned in all when its replacement is refused
#: downstream (it reached the plant after its handoff), the lead doubled each time: 15, 30,
#: 60, 120, 200 ms from the default lead.
STOP_ATTEMPTS = 5


def handoff_index(t_request: float, dt: float, lead: float = HANDOFF_LEAD) -> int:
    """The control sample at which a stop or new goal takes over: the first at or after
    ``t_request + lead``.

    :param t_request: when the request arrives, from the running command's start [s].
    :param dt: control period [s]; :param lead: the handoff lead [s].
    :returns: the sample index k (the handoff instant is ``k dt``).
    :raises ValueError: if the lead is outside its bounds or a time is not finite.
    """
    if not (math.isfinite(lead) and MIN_HANDOFF_LEAD <= lead <= MAX_HANDOFF_LEAD):
        raise ValueError(f'handoff lead = {lead!r} s is outside [{MIN_HANDOFF_LEAD:g}, '
                         f'{MAX_HANDOFF_LEAD:g}] s; give the compensator and the delivery a '
                         'few ms, not more than a prompt stop allows')
    if not (math.isfinite(t_request) and t_request >= 0.0):
        raise ValueError(f'request time = {t_request!r} s must be finite and >= 0 (from the '
                         'running command\'s start)')
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f'control period dt = {dt!r} s must be finite and > 0')
    return int(math.ceil((t_request + lead) / dt - 1e-9))


def state_refusal(velocity: float, acceleration: float, max_velocity: float,
                  max_acceleration: float) -> str | None:
    """Why a stop or preemption cannot be planned from this state, or None.

    :param velocity: [m/s]; :param acceleration: [m/s^2] of the reference at the handoff.
    :param max_velocity, max_acceleration: the limits the new reference is planned with.
    """
    if not (math.isfinite(velocity) and math.isfinite(acceleration)):
        return 'the state at the handoff is not finite; the running reference is broken'
    if abs(velocity) > max_velocity * (1.0 + STATE_SLACK) or \
            abs(acceleration) > max_acceleration * (1.0 + STATE_SLACK):
        return (f'the state at the handoff (v = {velocity:.4g} m/s, a = {acceleration:.4g} '
                f'm/s^2) exceeds the limits ({max_velocity:g} m/s, {max_acceleration:g} m/s^2); '
                'plan with the limits the running move was planned with')
    return None


def goal_refusal(goal: float, r_min: float, r_max: float, what: str = 'new goal'
                 ) -> str | None:
    """Why a preempting goal (or a stop's resting point) is refused, or None.

    :param goal: the radius [m]; :param r_min, r_max: the workspace [m].
    :param what: what the radius is, for the message.
    """
    if not math.isfinite(goal):
        return f'the {what} r = {goal!r} is not finite; send a radius in metres'
    if not r_min - 1e-9 <= goal <= r_max + 1e-9:
        return (f'the {what} r = {goal:.4f} m is outside the workspace [{r_min:g}, {r_max:g}] '
                'm; the running move continues')
    return None


#: Samples from the start of a replacement that :func:`joint_jumps` reads.
JUMP_SAMPLES = 6
# The quintic through six samples at 0..5 (in periods): its value, slope and half curvature at
# 0 are these rows applied to the samples.
_QUINTIC_AT_START = np.linalg.inv(np.vander(np.arange(JUMP_SAMPLES, dtype=float),
                                            JUMP_SAMPLES, increasing=True))[:3]


def joint_jumps(running: np.ndarray, replacement: np.ndarray, dt: float) -> np.ndarray:
    """The jump of position, velocity and acceleration of a sampled command across the start
    of a replacement.

    Both hold the :data:`JUMP_SAMPLES` samples k .. k + 5 on the same grid from the
    replacement's start k: the running command's and the replacement's. Each state at k is the
    quintic through those samples (the segment joint_trajectory_controller interpolates), which
    is exact for a B-spline command of degree <= 5 between its knots, whatever its jerk and
    snap do at the join.

    :param running: (6, J) samples of the running command [rad].
    :param replacement: (6, J) samples of the replacement [rad].
    :returns: (3, J) |jump| of position [rad], velocity [rad/s], acceleration [rad/s^2].
    """
    a = np.asarray(running, dtype=float)
    b = np.asarray(replacement, dtype=float)
    if a.shape[0] != JUMP_SAMPLES or b.shape != a.shape:
        raise ValueError(f'joint_jumps needs {JUMP_SAMPLES} samples of each command from the '
                         f'replacement\'s start, got {a.shape} and {b.shape}')
    c = _QUINTIC_AT_START @ (b - a)
    return np.abs(c * np.array([1.0, 1.0 / dt, 2.0 / dt ** 2])[:, None])
