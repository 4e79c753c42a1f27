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

"""The rules a replacement command satisfies at the plant, pure numpy (no rclpy).

A replacement is a command that starts while another runs, from its first point (a stop or a
preemption, :mod:`frogleg_ros.planning.stopping`; joint_trajectory_controller's trajectory
replacement, with a continuity check it does not make). The plant takes it only if:

* it joins the running command at its start: motor position, velocity and acceleration within
  :data:`REPLACEMENT_TOLERANCE` (:func:`replacement_state_refusal` on the plant's states;
  :func:`replacement_refusal` on jumps measured from sampled commands,
  :func:`frogleg_ros.planning.stop_rules.joint_jumps`);
* it arrives before its start (:func:`late_replacement_refusal`).

A refused replacement leaves the running command alone. SI units: rad, s.
"""

from __future__ import annotations

import numpy as np

__all__ = ['REPLACEMENT_TOLERANCE', 'late_replacement_refusal', 'replacement_refusal',
           'replacement_state_refusal']

#: Largest jump (position [rad], velocity [rad/s], acceleration [rad/s^2]) of the motor
#: command across the start of a replacement. The acceleration bound is a few percent of the
#: motors' acceleration in a move at Eq. 11's limits (~10 rad/s^2).
REPLACEMENT_TOLERANCE = (1e-4, 1e-3, 0.5)


def replacement_refusal(jumps: np.ndarray, tolerance=REPLACEMENT_TOLERANCE) -> str | None:
    """Why a replacement command is refused (it jumps), or None.

    :param jumps: (3, J) |jump| of position, velocity, acceleration (e.g. from
        :func:`frogleg_ros.planning.stop_rules.joint_jumps`); :param tolerance: (position,
        velocity, acceleration) bounds.
    """
    names = (('position', 'rad'), ('velocity', 'rad/s'), ('acceleration', 'rad/s^2'))
    for (name, unit), row, bound in zip(names, np.asarray(jumps), tolerance):
        worst = float(np.max(row))
        if not worst <= bound:
            return (f'the replacement jumps in motor {name} by {worst:.3g} {unit} at its start '
                    f'(at most {bound:g}): plan it from the running command\'s state at that '
                    'instant; the running command continues')
    return None


def replacement_state_refusal(first: tuple, running: tuple,
                              tolerance=REPLACEMENT_TOLERANCE) -> str | None:
    """Why a replacement command is refused at the plant, or None: its first point's state
    against the running command's state at its start.

    :param first: (p, v, a) of its first point, each (J,) [rad, rad/s, rad/s^2]; v or a None
        when the command does not give them (taken as 0).
    :param running: (p, v, a) of the running command at that instant, each (J,).
    :param tolerance: (position, velocity, acceleration) bounds.
    """
    p = np.asarray(first[0], dtype=float)
    jumps = np.stack([np.abs((np.zeros_like(p) if f is None else np.asarray(f, float))
                             - np.asarray(r, float)) for f, r in zip(first, running)])
    return replacement_refusal(jumps[:, None, :].reshape(3, -1), tolerance)


def late_replacement_refusal(late: float, stamp: str) -> str:
    """The refusal of a replacement whose start is ``late`` [s] past on arrival.

    :param stamp: its ``header.stamp`` as text.
    """
    return (f'command stamped {stamp} s would replace the running command from {late:.4f} s '
            'ago: a replacement must arrive before its start (plan it a handoff lead ahead); '
            'the running command continues')
