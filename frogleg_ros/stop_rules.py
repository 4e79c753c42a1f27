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

* the handoff instant is :data:`HANDOFF_LEAD` (a bound in [:data:`MIN_HANDOFF_LEAD`,
  :data:`MAX_HANDOFF_LEAD`]) after the request, on the control grid
  (:func:`handoff_index`): time for the compensator to fit the new command and for the
  delivery to the plant before the running command reaches that instant;
* a stop or a preemption is planned from the running *reference's* state at the handoff; a
  state beyond the limits, a stop that would come to rest outside the workspace, or a new goal
  outside it is refused with the reason (:func:`state_refusal`, :func:`goal_refusal`), and the
  running move is left alone;
* a replacement command must join the running one at its start: motor position, velocity and
  acceleration within :data:`REPLACEMENT_TOLERANCE` (:func:`joint_jumps`,
  :func:`replacement_refusal`).

SI units: m, rad, s; stamps and durations on the control grid are whole samples.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ['HANDOFF_LEAD', 'MAX_HANDOFF_LEAD', 'MIN_HANDOFF_LEAD', 'REPLACEMENT_TOLERANCE',
           'STATE_SLACK', 'goal_refusal', 'handoff_index', 'joint_jumps',
           'replacement_refusal', 'state_refusal']

#: Default time from a stop or preempt request to the handoff instant [s]: the compensator's
#: fit of the new command (a few ms) and its delivery to the plant fit well inside it.
HANDOFF_LEAD = 0.015
#: Shortest lead accepted [s]: two control periods at 1 kHz.
MIN_HANDOFF_LEAD = 0.002
#: Longest lead accepted [s]: beyond it a stop is no longer prompt.
MAX_HANDOFF_LEAD = 0.2
#: Largest jump (position [rad], velocity [rad/s], acceleration [rad/s^2]) of the motor
#: command across the start of a replacement. The acceleration bound is a few percent of the
#: motors' acceleration in a move at Eq. 11's limits (~10 rad/s^2).
REPLACEMENT_TOLERANCE = (1e-6, 1e-3, 0.5)
#: Relative slack on the limits when a state is checked against them (rounding of samples).
STATE_SLACK = 1e-6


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


def joint_jumps(running: np.ndarray, replacement: np.ndarray, dt: float) -> np.ndarray:
    """The jump of position, velocity and acceleration of a command across a replacement.

    Both sequences are sampled every ``dt`` on the same grid; ``running`` holds the samples
    k - 1, k, k + 1 of the running command around the replacement's start k, ``replacement``
    the samples k - 1 (the running command's), k, k + 1 of the spliced command. The states are
    central differences at k, so a replacement that joins with continuous position, velocity
    and acceleration jumps by O(dt^2) of its jerk change.

    :param running: (3, J) samples of the running command [rad].
    :param replacement: (3, J) samples of the spliced command [rad].
    :returns: (3, J) |jump| of position [rad], velocity [rad/s], acceleration [rad/s^2].
    """
    a = np.asarray(running, dtype=float)
    b = np.asarray(replacement, dtype=float)

    def state(x):
        return np.stack([x[1], (x[2] - x[0]) / (2.0 * dt), (x[2] - 2.0 * x[1] + x[0]) / dt ** 2])

    return np.abs(state(b) - state(a))


def replacement_refusal(jumps: np.ndarray, tolerance=REPLACEMENT_TOLERANCE) -> str | None:
    """Why a replacement command is refused (it jumps), or None.

    :param jumps: (3, J) from :func:`joint_jumps`; :param tolerance: (position, velocity,
        acceleration) bounds.
    """
    names = (('position', 'rad'), ('velocity', 'rad/s'), ('acceleration', 'rad/s^2'))
    for (name, unit), row, bound in zip(names, np.asarray(jumps), tolerance):
        worst = float(np.max(row))
        if not worst <= bound:
            return (f'the replacement jumps in motor {name} by {worst:.3g} {unit} at its start '
                    f'(at most {bound:g}): plan it from the running command\'s state at that '
                    'instant; the running command continues')
    return None
