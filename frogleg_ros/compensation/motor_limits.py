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

"""The rule a motor command must satisfy before the compensator publishes it, pure numpy: within
the motors' velocity and acceleration limits (``motor_max_velocity``,
``motor_max_acceleration``); a command beyond them is refused and nothing is sent.
"""

from __future__ import annotations

import numpy as np

from frogleg_ros.core.messages import COMMAND_JOINTS
from frogleg_ros.core.points import Points

__all__ = ['MotorLimitError', 'check_motor_limits']


class MotorLimitError(ValueError):
    """A command needs more velocity or acceleration than the motors have; nothing is sent."""


def check_motor_limits(points: Points, max_velocity: float, max_acceleration: float,
                       joints=COMMAND_JOINTS) -> None:
    """Refuse a command whose points need more than the motors can do.

    :param points: the command, from :func:`command_points`.
    :param max_velocity: largest |velocity| [rad/s]; :param max_acceleration: [rad/s^2].
    :raises MotorLimitError: naming the motor, the peak and the limit.
    """
    problems = []
    for what, values, limit, unit in (('velocity', points.v, max_velocity, 'rad/s'),
                                      ('acceleration', points.a, max_acceleration, 'rad/s^2')):
        peak = np.max(np.abs(values), axis=0)
        j = int(np.argmax(peak))
        if not peak[j] <= limit:
            problems.append(f'{joints[j]} {what} reaches {peak[j]:.4g} {unit}, beyond '
                            f'motor_max_{what} = {limit:g} {unit}')
    if problems:
        raise MotorLimitError('; '.join(problems) + '; slow the move down (trajectory_generator '
                              'limits) or use a coarser knot_spacing')
