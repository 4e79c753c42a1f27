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

"""The compensator's controller as one object, pure numpy: reference in, command points out.

:class:`CompensatorController` is built once from what a command depends on, the model (K_r,
B_r and the payload as set), the controller and its FBS settings, the control period and the
limits (the most points a reference may have, the motors' velocity and acceleration), and
turns a reference into its command (:func:`~frogleg_ros.compensation.feedforward.command_points`,
Eqs. 7-10), refused beyond the motors' limits
(:mod:`frogleg_ros.compensation.motor_limits`). The compensator node builds a new one when a
parameter changes; :class:`~frogleg_ros.compensation.command_cache.CommandCache` keeps
commands for the one they were computed with.
"""

from __future__ import annotations

from frogleg_ros.compensation.fbs import FBSSettings
from frogleg_ros.compensation.feedforward import (command_points, ControllerSpec,
                                                  FeedforwardController)
from frogleg_ros.compensation.motor_limits import check_motor_limits
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.points import Points

__all__ = ['CompensatorController']


class CompensatorController:
    """What the compensator computes its commands with.

    :param model: the model, with K_r, B_r and the payload in force.
    :param spec: the controller (``ltv``, ``lti`` at a pose, a shaper, ``none``, ...).
    :param settings: its FBS settings.
    :param dt: the control period [s]: the command's sample spacing.
    :param max_points: the most points a reference may have, and the most control periods it
        may span.
    :param max_velocity, max_acceleration: the motors' limits [rad/s, rad/s^2] a command must
        stay within (None: not checked).
    :raises ValueError: if they do not make a controller (an ``lti`` pose outside the
        workspace, a control period that is not > 0).
    """

    def __init__(self, model: FrogLegModel, spec: ControllerSpec, settings: FBSSettings,
                 dt: float, max_points: int, max_velocity: float | None = None,
                 max_acceleration: float | None = None) -> None:
        #: the same controller as a FeedforwardController (what a replacement splices with)
        self.feedforward = FeedforwardController(model, spec, settings, dt)
        self.model = model
        self.spec = spec
        self.settings = settings
        self.dt = float(dt)
        self.max_points = int(max_points)
        self.max_velocity = max_velocity
        self.max_acceleration = max_acceleration

    @property
    def key(self) -> str:
        """The controller's key: ``ltv``, ``lti400``, ``none``."""
        return self.spec.key

    def command(self, reference: Points) -> Points:
        """The command's points for ``reference`` (times from its start, motor angles).

        :raises ValueError: if the reference cannot be commanded (it leaves the workspace,
            spans more than ``max_points`` control periods), with the reason.
        :raises frogleg_ros.compensation.motor_limits.MotorLimitError: if the command needs
            more than the motors can do.
        """
        points = command_points(self.model, reference, self.spec, self.settings, self.dt,
                                self.max_points)
        self.check(points)
        return points

    def check(self, points: Points) -> None:
        """Refuse ``points`` (a command, or a replacement of one) beyond the motors' limits.

        :raises frogleg_ros.compensation.motor_limits.MotorLimitError: naming the motor, the
            peak and the limit.
        """
        if self.max_velocity is not None and self.max_acceleration is not None:
            check_motor_limits(points, self.max_velocity, self.max_acceleration)
