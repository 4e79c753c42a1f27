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

"""frogleg_ros.compensation.controller: the compensator's controller built once from its parts
turns a reference into the command command_points gives for those parts (no ROS)."""

import numpy as np
import pytest

from frogleg_ros.compensation.controller import CompensatorController
from frogleg_ros.compensation.feedforward import (command_points, compensator_settings,
                                                  identified_model)
from frogleg_ros.compensation.motor_limits import MotorLimitError
from frogleg_ros.core.points import Points
from frogleg_ros.core.robot_description import RobotDescription
from frogleg_ros.planning.reference import plan_goal, reference_points

DT = 0.001
MODEL = identified_model(RobotDescription())


def reference(start=0.22, goal=0.58) -> Points:
    (move,) = plan_goal((start, 0.0), (goal, 0.0))
    return reference_points(move, 0.5)


@pytest.mark.parametrize('kind', ['ltv', 'ltv_coriolis', 'lti', 'zv', 'none'])
def test_the_command_is_command_points_of_its_parts(kind):
    spec, settings = compensator_settings(MODEL, kind, 0.40, 5, 0.02, 'zoh', DT)
    controller = CompensatorController(MODEL, spec, settings, DT, 10_000)
    assert controller.key == spec.key and controller.feedforward.spec is spec
    assert (controller.model, controller.settings, controller.dt, controller.max_points) == (
        MODEL, settings, DT, 10_000)
    got = controller.command(reference())
    want = command_points(MODEL, reference(), spec, settings, DT, 10_000)
    for a, b in zip(got, want):
        np.testing.assert_array_equal(a, b)


def test_its_limits_are_the_ones_it_was_built_with():
    spec, settings = compensator_settings(MODEL, 'ltv', 0.40, 5, 0.02, 'zoh', DT)
    with pytest.raises(ValueError, match='more than max_points = 100'):
        CompensatorController(MODEL, spec, settings, DT, 100).command(reference())


def test_parts_that_make_no_controller_are_refused_when_it_is_built():
    spec, settings = compensator_settings(MODEL, 'ltv', 0.40, 5, 0.02, 'zoh', DT)
    with pytest.raises(ValueError, match='dt'):
        CompensatorController(MODEL, spec, settings, 0.0, 10_000)
    lti = spec.parse('lti:0.9')
    with pytest.raises(ValueError, match='outside the workspace'):
        CompensatorController(MODEL, lti, settings, DT, 10_000)


def test_a_command_beyond_the_motors_limits_is_refused_with_the_limit():
    spec, settings = compensator_settings(MODEL, 'ltv', 0.40, 5, 0.02, 'zoh', DT)
    fast = CompensatorController(MODEL, spec, settings, DT, 10_000, 5.0, 200.0)
    points = fast.command(reference())
    peak = float(np.max(np.abs(points.v)))
    slow = CompensatorController(MODEL, spec, settings, DT, 10_000, 0.5 * peak, 200.0)
    with pytest.raises(MotorLimitError, match='beyond motor_max_velocity'):
        slow.command(reference())
    with pytest.raises(MotorLimitError, match='beyond motor_max_velocity'):
        slow.check(points)
    CompensatorController(MODEL, spec, settings, DT, 10_000, peak, 200.0).check(points)
