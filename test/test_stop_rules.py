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

"""frogleg_ros.planning.stop_rules on both sides of each bound, with the exact refusal texts (the
planning that uses them: test_stopping.py, test_replacement.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from frogleg_ros.core.defaults import MAX_HANDOFF_LEAD, MIN_HANDOFF_LEAD
from frogleg_ros.planning.stop_rules import (goal_refusal, handoff_index, joint_jumps,
                                             JUMP_SAMPLES, state_refusal, STATE_SLACK)

DT = 0.001


@pytest.mark.parametrize('lead', [MIN_HANDOFF_LEAD, MAX_HANDOFF_LEAD])
def test_the_handoff_lead_bounds_are_accepted(lead):
    assert handoff_index(0.0, DT, lead) == round(lead / DT)


@pytest.mark.parametrize('lead', [MIN_HANDOFF_LEAD * 0.999, MAX_HANDOFF_LEAD * 1.001,
                                  math.inf])
def test_a_lead_outside_its_bounds_is_refused_naming_them(lead):
    with pytest.raises(ValueError, match=r'^handoff lead = .* s is outside \[0\.002, 0\.2\] s; '
                       r'give the compensator and the delivery a few ms, not more than a '
                       r'prompt stop allows$'):
        handoff_index(0.1, DT, lead)


def test_the_handoff_is_the_first_sample_at_or_after_request_plus_lead():
    assert handoff_index(0.0, DT) == 15                     # the default lead, 15 ms
    assert handoff_index(0.0, 0.002, 0.004) == 2            # exactly on a sample: that one
    assert handoff_index(0.0001, 0.002, 0.004) == 3


@pytest.mark.parametrize('t_request', [-1e-9, math.nan, math.inf])
def test_a_request_time_before_the_start_or_not_finite_is_refused(t_request):
    with pytest.raises(ValueError, match=r'^request time = .* s must be finite and >= 0 \(from '
                       r"the running command's start\)$"):
        handoff_index(t_request, DT)


@pytest.mark.parametrize('dt', [0.0, -DT, math.nan, math.inf])
def test_a_control_period_not_finite_and_positive_is_refused(dt):
    with pytest.raises(ValueError, match=r'^control period dt = .* s must be finite and > 0$'):
        handoff_index(0.1, dt)


@pytest.mark.parametrize('v, a', [(0.2, 3.0), (-0.2, -3.0), (0.2 * (1 + STATE_SLACK), 0.0),
                                  (0.0, -3.0 * (1 + STATE_SLACK))])
def test_a_state_within_the_limits_either_way_is_accepted(v, a):
    assert state_refusal(v, a, 0.2, 3.0) is None


@pytest.mark.parametrize('v, a', [(-0.2 * (1 + 3 * STATE_SLACK), 0.0), (0.0, -3.01),
                                  (0.201, 0.0), (0.0, 3.01)])
def test_a_state_beyond_a_limit_either_way_is_refused_with_both_values(v, a):
    assert state_refusal(v, a, 0.2, 3.0) == (
        f'the state at the handoff (v = {v:.4g} m/s, a = {a:.4g} m/s^2) exceeds the limits '
        '(0.2 m/s, 3 m/s^2); plan with the limits the running move was planned with')


@pytest.mark.parametrize('v, a', [(math.nan, 0.0), (0.0, math.inf)])
def test_a_state_not_finite_is_refused(v, a):
    assert state_refusal(v, a, 0.2, 3.0) == ('the state at the handoff is not finite; the '
                                             'running reference is broken')


@pytest.mark.parametrize('goal', [0.22 - 1e-9, 0.58 + 1e-9])
def test_a_goal_on_the_workspace_edge_is_accepted(goal):
    assert goal_refusal(goal, 0.22, 0.58) is None


@pytest.mark.parametrize('goal', [0.22 - 2e-9, 0.58 + 2e-9])
def test_a_goal_past_the_workspace_edge_is_refused_naming_it(goal):
    assert goal_refusal(goal, 0.22, 0.58, 'stop\'s resting point') == (
        f"the stop's resting point r = {goal:.4f} m is outside the workspace [0.22, 0.58] m; "
        'the running move continues')


def test_a_goal_not_finite_is_refused_asking_for_metres():
    assert goal_refusal(math.nan, 0.22, 0.58) == ('the new goal r = nan is not finite; send a '
                                                  'radius in metres')


def test_joint_jumps_are_the_quintics_value_slope_and_curvature_at_the_start():
    t = np.arange(JUMP_SAMPLES) * DT
    running = np.zeros((JUMP_SAMPLES, 2))
    # a replacement that differs by a polynomial of degree <= 5: its jump is that polynomial's
    # value, slope and curvature at t = 0, each as a magnitude
    diff = np.stack([-1e-4 + 0.02 * t - 1.5 * t ** 2 + 7.0 * t ** 5,
                     3e-5 - 0.01 * t + 0.25 * t ** 2], axis=1)
    jumps = joint_jumps(running, diff, DT)
    np.testing.assert_allclose(jumps, [[1e-4, 3e-5], [0.02, 0.01], [3.0, 0.5]], rtol=1e-6)


@pytest.mark.parametrize('shape', [(JUMP_SAMPLES - 1, 2), (JUMP_SAMPLES + 1, 2)])
def test_joint_jumps_need_six_samples_of_each(shape):
    with pytest.raises(ValueError, match=r'^joint_jumps needs 6 samples of each command from '
                       r"the replacement's start, got \(" + str(shape[0])):
        joint_jumps(np.zeros(shape), np.zeros(shape), DT)
    with pytest.raises(ValueError, match='joint_jumps needs 6 samples'):
        joint_jumps(np.zeros((JUMP_SAMPLES, 2)), np.zeros((JUMP_SAMPLES, 3)), DT)
