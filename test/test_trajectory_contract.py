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

"""The trajectory module's contract beyond the profiles' shape: its defaults (1 kHz samples,
the paper's 0.5 s settle window, Section 4.3), the samples of a chain's settle tails, and its
refusals word for word."""

import math
import re

import numpy as np
import pytest

from frogleg_ros.planning.trajectory import chain, MotionLimits, plan_move, RADIAL_LIMITS, sample


def refusal(message: str, kind=ValueError):
    return pytest.raises(kind, match='^' + re.escape(message) + '$')


def test_samples_default_to_1_khz_with_a_half_second_settle_tail():
    move = plan_move(0.22, 0.40)
    for traj in (sample(move), chain([move])):
        assert traj.dt == 0.001
        np.testing.assert_allclose(np.diff(traj.t), 0.001, rtol=0, atol=1e-12)
        # the tail: the first sample at the goal and 500 more, 0.5 s
        at_goal = traj.t >= traj.motion_end - 1e-12
        assert at_goal.sum() == 501 and np.all(traj.position[at_goal] == 0.40)


def test_every_move_of_a_chain_rests_at_its_goal_through_its_settle_tail():
    moves = [plan_move(0.22, 0.40), plan_move(0.40, 0.30)]
    traj = chain(moves, settle_time=0.1)
    # at the goal of the first move from when it arrives for 0.1 s, then the second starts
    first_end = moves[0].duration
    resting = (traj.t >= first_end - 1e-9) & (traj.t <= first_end + 0.1 + 1e-9)
    np.testing.assert_array_equal(traj.position[resting], 0.40)
    assert traj.position[-1] == 0.30
    np.testing.assert_array_equal(traj.position[traj.t >= traj.t[-1] - 0.1 + 1e-9], 0.30)


@pytest.mark.parametrize('name, start, goal', [('start', math.nan, 0.3),
                                               ('goal', 0.3, math.inf)])
def test_a_move_between_positions_that_are_not_finite_is_refused(name, start, goal):
    value = start if name == 'start' else goal
    with refusal(f'plan_move {name}={value!r} is not finite; pass positions in metres '
                 '(or radians) as finite floats'):
        plan_move(start, goal)


def test_limits_that_are_not_positive_are_refused_naming_the_field():
    with refusal('MotionLimits.max_velocity=0.0 is invalid: it must be a finite number in '
                 '(0, inf); pass the limit in SI units (e.g. m/s, m/s^2, m/s^3)'):
        MotionLimits(0.0, 3.0, 100.0).validate()


def test_a_chain_of_moves_that_do_not_meet_is_refused_naming_them():
    with refusal('move 1 starts at 0.3 but move 0 ends at 0.4; plan each move from the '
                 'previous goal'):
        chain([plan_move(0.22, 0.40), plan_move(0.30, 0.50)])
    with refusal('chain needs at least one profile; plan moves with plan_move'):
        chain([])


def test_a_gap_of_a_nanometre_between_moves_is_allowed():
    chain([plan_move(0.22, 0.40), plan_move(0.40 + 0.9e-9, 0.50)])


def test_the_limits_plan_the_move_they_are_given():
    slow = MotionLimits(0.1, 3.0, 100.0)
    assert plan_move(0.22, 0.58, slow).limits == slow
    assert plan_move(0.22, 0.58).limits == RADIAL_LIMITS
    assert plan_move(0.22, 0.58, slow).duration > plan_move(0.22, 0.58).duration
