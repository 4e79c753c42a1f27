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

"""The interpolation's refusals, word for word: each says which input is wrong and what to
pass instead (joint_trajectory_controller's point semantics, doc/interfaces.md)."""

import math
import re

import numpy as np
import pytest

from frogleg_ros.core.interpolation import interpolate, JointSpline


def refusal(message: str):
    return pytest.raises(ValueError, match='^' + re.escape(message) + '$')


def test_knot_times_that_are_not_finite_are_refused():
    with refusal('t_knots contains NaN or inf; pass finite times in s'):
        interpolate([0.0, math.inf], [0.0, 1.0], t_query=[0.5])


def test_the_first_repeated_knot_time_is_named_with_its_neighbour():
    with refusal('t_knots must increase strictly, but t_knots[1]=1.0 s and t_knots[2]=1.0 s; '
                 'drop or merge repeated points'):
        interpolate([0.0, 1.0, 1.0, 2.0], [0.0, 1.0, 2.0, 3.0], t_query=[0.5])
    with refusal('t_knots must increase strictly, but t_knots[0]=2.0 s and t_knots[1]=1.5 s; '
                 'drop or merge repeated points'):
        interpolate([2.0, 1.5, 3.0], [0.0, 1.0, 2.0], t_query=[0.5])


def test_derivatives_of_the_wrong_shape_are_refused():
    with refusal('v has shape (3,) but p has (2,); give one value per knot and joint'):
        interpolate([0.0, 1.0], [0.0, 1.0], [0.0, 0.0, 0.0], t_query=[0.5])


@pytest.mark.parametrize('call', [
    lambda: interpolate([0.0, 1.0], [0.0, 1.0], t_query=[0.5, math.nan]),
    lambda: JointSpline(np.array([0.0, 1.0]), np.array([[0.0], [1.0]]))(np.array([math.nan])),
], ids=['interpolate', 'JointSpline'])
def test_query_times_that_are_nan_are_refused(call):
    with refusal('t_query contains NaN; pass times in s'):
        call()


def test_accelerations_without_velocities_are_refused_saying_what_to_give():
    with refusal('accelerations were given without velocities; joint_trajectory_controller '
                 'has no such spline: give velocities too, or drop the accelerations'):
        JointSpline(np.array([0.0, 1.0]), np.array([[0.0], [1.0]]), None,
                    np.array([[0.0], [0.0]]))


def test_a_spline_holds_its_last_point_long_after_the_end():
    spline = JointSpline(np.array([0.0, 1.0]), np.array([[0.0], [2.0]]))
    p, v, a = spline(np.array([1.0, 2.5, 1e6]))
    np.testing.assert_array_equal(p[:, 0], [2.0, 2.0, 2.0])
    np.testing.assert_array_equal(v[:, 0], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(a[:, 0], [0.0, 0.0, 0.0])
