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

"""frogleg_ros.execution.replacement_rules on both sides of each bound, with the exact refusal
texts (the plant that applies them: test_admission.py, test_plant_replacement.py)."""

from __future__ import annotations

import numpy as np
import pytest

from frogleg_ros.execution.replacement_rules import (late_replacement_refusal,
                                                     replacement_refusal,
                                                     replacement_state_refusal,
                                                     REPLACEMENT_TOLERANCE)


@pytest.mark.parametrize('row, name, unit', [(0, 'position', 'rad'), (1, 'velocity', 'rad/s'),
                                             (2, 'acceleration', 'rad/s^2')])
def test_each_jump_is_accepted_at_its_bound_and_refused_above_it(row, name, unit):
    bound = REPLACEMENT_TOLERANCE[row]
    jumps = np.zeros((3, 2))
    jumps[row, 1] = bound
    assert replacement_refusal(jumps) is None
    jumps[row, 1] = bound * 1.01
    assert replacement_refusal(jumps) == (
        f'the replacement jumps in motor {name} by {bound * 1.01:.3g} {unit} at its start (at '
        f"most {bound:g}): plan it from the running command's state at that instant; the "
        'running command continues')


@pytest.mark.parametrize('row, jump', [(0, 2e-4), (1, 2e-3), (2, 1.0)])
def test_a_jump_of_twice_a_tenth_of_a_mrad_a_mrad_per_s_or_half_a_rad_per_s2_is_refused(
        row, jump):
    # the default bounds (1e-4 rad, 1e-3 rad/s, 0.5 rad/s^2), not only whatever they are set to
    jumps = np.zeros((3, 2))
    jumps[row, 0] = jump
    assert replacement_refusal(jumps) is not None
    jumps[row, 0] = jump / 2
    assert replacement_refusal(jumps) is None
    jumps[row, 0] = jump / 4
    assert replacement_refusal(jumps, tolerance=tuple(0.1 * b for b in REPLACEMENT_TOLERANCE)
                               ) is not None


def test_the_replacement_state_is_checked_per_joint_in_both_directions():
    running = (np.array([0.5, -0.5]), np.array([0.4, -0.4]), np.array([2.0, -2.0]))
    below = (running[0] - np.array([0.0, 2e-4]), running[1], running[2])
    assert 'motor position by 0.0002 rad' in replacement_state_refusal(below, running)
    assert replacement_state_refusal((running[0], running[1], None),
                                     (running[0], running[1], np.zeros(2))) is None


def test_a_late_replacement_names_its_stamp_and_how_late():
    assert late_replacement_refusal(0.01234, '12.000000000') == (
        'command stamped 12.000000000 s would replace the running command from 0.0123 s ago: '
        'a replacement must arrive before its start (plan it a handoff lead ahead); the running '
        'command continues')


def test_the_replacement_state_is_checked_against_the_tolerance_given():
    running = (np.array([0.5, -0.5]), np.zeros(2), np.zeros(2))
    first = (running[0] + 5e-5, np.zeros(2), np.zeros(2))
    assert replacement_state_refusal(first, running) is None
    assert 'motor position by 5e-05 rad' in replacement_state_refusal(
        first, running, tolerance=(1e-5, 1e-3, 0.5))
