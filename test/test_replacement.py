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

"""A command that replaces a running one from a moving state
(frogleg_ros.compensation.replacement).

The physics checked: the replacement joins the running command with continuous motor
position, velocity and acceleration, and the blade follows the new reference from the state
the running command left it in, so it rests where the new reference does.
"""

import numpy as np
import pytest
from scipy.interpolate import BSpline

from frogleg_ros.analysis.experiment import ideal_plant_for, make_plant
from frogleg_ros.analysis.scoring import residual_rms
from frogleg_ros.compensation.fbs import FBSSettings, knot_vector
from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.compensation.replacement import (junction_coefficients, replace_command,
                                                  running_command)
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.execution.simulated_robot import SimulatedRobot
from frogleg_ros.planning.stop_rules import handoff_index, joint_jumps, replacement_refusal
from frogleg_ros.planning.stopping import MovingState, plan_preempt, plan_stop
from frogleg_ros.planning.trajectory import plan_move, sample

WORKSPACE = (0.22, 0.58)


@pytest.fixture(scope='module')
def model(repo_root) -> FrogLegModel:
    return FrogLegModel.from_params_file(repo_root / 'config' / 'frogleg.yaml',
                                         repo_root / 'config' / 'identified.yaml')


def _scenario(model, kind, fraction=0.5, move=(0.22, 0.58), goal=None):
    c = FeedforwardController(model, kind)
    profile = plan_move(*move)
    run = running_command(c, sample(profile, c.dt, 0.6).position, 0.0)
    h = handoff_index(fraction * profile.duration, c.dt)
    state = MovingState.of(profile, h * c.dt)
    new = plan_stop(state, workspace=WORKSPACE) if goal is None else \
        plan_preempt(state, goal, workspace=WORKSPACE)
    spliced = replace_command(c, run, h, sample(new, c.dt, 0.6).position, 0.0)
    return c, run, h, new, spliced


def _residual(model, c, move, spliced, new, h):
    plant = ideal_plant_for(make_plant('ideal', model), c.spec)
    robot = SimulatedRobot(plant, r=move[0])
    meas = robot.run(spliced.motor[1:])
    return residual_rms(meas.t, meas.r, new.goal, h * c.dt + new.duration, 0.5)[0]


@pytest.mark.parametrize('kind', ['ltv_coriolis', 'ltv'])
def test_compensated_stop_from_a_moving_state_rests_within_2um_on_the_ideal_plant(model, kind):
    c, run, h, new, spliced = _scenario(model, kind)
    assert _residual(model, c, (0.22, 0.58), spliced, new, h) < 2e-6


def test_compensated_preempt_rests_at_the_new_goal_within_1um_on_the_ideal_plant(model):
    c, run, h, new, spliced = _scenario(model, 'ltv_coriolis', 0.25, (0.58, 0.40), 0.22)
    assert _residual(model, c, (0.58, 0.40), spliced, new, h) < 1e-6


@pytest.mark.parametrize('kind', ['ltv_coriolis', 'ltv', 'lti:0.40', 'none', 'zvd', 'ei'])
def test_every_controller_joins_the_running_command_without_a_jump(model, kind):
    c, run, h, new, spliced = _scenario(model, kind, 0.75, goal=0.30)
    np.testing.assert_array_equal(spliced.motor[:h], run.motor[:h])
    before = run.extended(spliced.r.size).motor[h:h + 6]
    assert replacement_refusal(joint_jumps(before, spliced.motor[h:h + 6], c.dt)) is None
    # and it rests at the new goal
    np.testing.assert_allclose(model.radial_position(spliced.command[-1, 0]), 0.30, atol=1e-9)


def test_a_stop_after_a_preemption_joins_the_spliced_command(model):
    c, run, h, new, spliced = _scenario(model, 'ltv_coriolis', 0.25, goal=0.50)
    h2 = h + 80
    state = MovingState.of(new, (h2 - h) * c.dt)
    stop = plan_stop(state, workspace=WORKSPACE)
    again = replace_command(c, spliced, h2, sample(stop, c.dt, 0.6).position, 0.0)
    before = spliced.extended(again.r.size).motor[h2:h2 + 6]
    assert replacement_refusal(joint_jumps(before, again.motor[h2:h2 + 6], c.dt)) is None
    assert _residual(model, c, (0.22, 0.58), again, stop, h2) < 2e-6


def test_replacement_outside_the_running_command_or_the_workspace_is_refused(model):
    c, run, h, new, spliced = _scenario(model, 'ltv')
    ref = sample(new, c.dt, 0.6).position
    with pytest.raises(ValueError, match='outside the running command'):
        replace_command(c, run, run.r.size + 5, ref, 0.0)
    with pytest.raises(ValueError, match='leaves the workspace'):
        replace_command(c, run, h, ref + 0.3, 0.0)


def test_junction_coefficients_give_the_clamped_spline_its_start_velocity_and_acceleration():
    s = FBSSettings()
    knots = knot_vector(0.5, s)
    lead = junction_coefficients(knots, s.degree, s.fixed, 0.7, -3.0)
    c = np.zeros(len(knots) - s.degree - 1)
    c[:s.fixed] = lead
    spline = BSpline(knots, c, s.degree)
    np.testing.assert_allclose([spline(0.0), spline(0.0, 1), spline(0.0, 2)], [0.0, 0.7, -3.0],
                               atol=1e-12)


def test_first_order_hold_discretisation_compensates_a_stop_as_well(model):
    c = FeedforwardController(model, 'ltv', FBSSettings(discretization='foh'))
    profile = plan_move(0.58, 0.40)
    run = running_command(c, sample(profile, c.dt, 0.6).position, 0.0)
    h = handoff_index(0.5 * profile.duration, c.dt)
    new = plan_stop(MovingState.of(profile, h * c.dt), workspace=WORKSPACE)
    spliced = replace_command(c, run, h, sample(new, c.dt, 0.6).position, 0.0)
    assert _residual(model, c, (0.58, 0.40), spliced, new, h) < 2e-6
