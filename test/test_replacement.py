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

from dataclasses import replace

import numpy as np
import pytest
from scipy.interpolate import BSpline

from frogleg_ros.analysis.scoring import residual_rms
from frogleg_ros.analysis.simulated_experiment import ideal_plant_for, make_plant
from frogleg_ros.compensation.fbs import FBSSettings, knot_vector, predict
from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.compensation.input_shaping import scheduled_shaper, shape_samples
from frogleg_ros.compensation.replacement import (command_state, free_response,
                                                  junction_coefficients, replace_command,
                                                  running_command)
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.execution.replacement_rules import replacement_refusal
from frogleg_ros.execution.simulated_robot import SimulatedRobot
from frogleg_ros.planning.stop_rules import handoff_index, joint_jumps
from frogleg_ros.planning.stopping import MovingState, plan_preempt, plan_stop
from frogleg_ros.planning.trajectory import ANGULAR_LIMITS, plan_move, sample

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


@pytest.mark.parametrize('degree', [2, 3, 7])
def test_junction_coefficients_for_other_degrees_set_what_their_fixed_coefficients_can(degree):
    # three coefficients at least (value, velocity, acceleration; for degree 2 the
    # acceleration is its highest derivative), degree 7 fixes 4 (the third derivative zero)
    s = FBSSettings(degree=degree)
    knots = knot_vector(0.5, s)
    lead = junction_coefficients(knots, degree, s.fixed, 0.7, -3.0)
    assert lead.shape == (s.fixed,)
    c = np.zeros(len(knots) - degree - 1)
    c[:s.fixed] = lead
    spline = BSpline(knots, c, degree)
    got = [spline(0.0, k) for k in range(s.fixed)]
    np.testing.assert_allclose(got, [0.0, 0.7, -3.0, 0.0][:s.fixed], atol=1e-9)


def test_command_state_is_the_five_point_difference_and_at_rest_at_the_end():
    dt = 0.001
    t = np.arange(50) * dt
    x = 0.2 + 0.5 * t - 1.5 * t ** 2 + 4.0 * t ** 3          # exact for a cubic
    for k in (2, 30, x.size - 3):
        v, a = command_state(x, k, dt)
        assert v == pytest.approx(0.5 - 3.0 * t[k] + 12.0 * t[k] ** 2, rel=1e-9)
        assert a == pytest.approx(-3.0 + 24.0 * t[k], rel=1e-6)
    assert command_state(x, x.size - 2, dt) == (0.0, 0.0)


def test_the_free_response_is_eq10_from_the_state_with_the_command_held():
    # Eq. 10 run from its two samples of history (y, u at -2, -1), the command at 0 after
    a1 = np.array([-1.9, -1.8, -1.7, -1.6, -1.5])
    a2 = np.array([0.95, 0.9, 0.85, 0.8, 0.75])
    b1 = np.array([0.03, 0.04, 0.05, 0.06, 0.07])
    b2 = np.array([0.02, 0.025, 0.03, 0.035, 0.04])
    y, u = [0.3, 0.5], [0.7, 1.1]                           # y[-2], y[-1]; u[-2], u[-1]
    want = []
    for k in range(5):
        yk = -a1[k] * y[-1] - a2[k] * y[-2] + b1[k] * u[-1] + b2[k] * u[-2]
        want.append(yk)
        y.append(yk)
        u.append(0.0)
    np.testing.assert_allclose(free_response((0.3, 0.5), (0.7, 1.1), a1, a2, b1, b2), want,
                               rtol=1e-12)
    for n in (1, 2):
        short = free_response((0.3, 0.5), (0.7, 1.1), a1[:n], a2[:n], b1[:n], b2[:n])
        np.testing.assert_allclose(short, want[:n], rtol=1e-12)


def test_a_running_command_held_longer_rests_at_its_last_sample(model):
    c = FeedforwardController(model, 'ltv')
    run = running_command(c, sample(plan_move(0.22, 0.40), c.dt, 0.3).position, 0.0)
    assert run.extended(run.r.size) is run and run.extended(run.r.size - 5) is run
    longer = run.extended(run.r.size + 1)
    assert longer.r.size == run.r.size + 1 and longer.dt == run.dt
    np.testing.assert_array_equal(longer.command[-1], run.command[-1])
    np.testing.assert_array_equal(longer.prediction[-1], run.prediction[-1])


@pytest.mark.parametrize('kind', ['zv', 'none'])
def test_a_shaped_commands_prediction_is_the_models_output_with_its_discretisation(
        model, kind):
    c = FeedforwardController(model, kind, FBSSettings(discretization='foh'))
    run = running_command(c, sample(plan_move(0.22, 0.40), c.dt, 0.3).position, 0.0)
    r = run.r
    want = predict(run.command[:, 0], model.effective_inertia(r), model.radial_stiffness,
                   model.radial_damping, c.dt, 'foh')
    np.testing.assert_allclose(run.prediction[:, 0], want, rtol=0, atol=1e-15)


@pytest.mark.parametrize('kind', ['lti:0.40', 'ltv'])
def test_the_spliced_prediction_is_the_models_output_under_the_spliced_command(model, kind):
    c, run, h, new, spliced = _scenario(model, kind, 0.5, goal=0.30)
    pose = c.spec.lti_pose if c.spec.kind == 'lti' else None
    inertia = model.effective_inertia(pose if pose is not None else spliced.r)
    want = predict(spliced.command[:, 0], inertia, model.radial_stiffness,
                   model.radial_damping, c.dt, c.settings.discretization)
    np.testing.assert_allclose(spliced.prediction[h:, 0], want[h:], rtol=0, atol=1e-10)
    np.testing.assert_allclose(spliced.command[-1, 0], model.half_angle(0.30), rtol=0,
                               atol=1e-12)


def test_the_splice_lasts_as_long_as_the_running_command_or_the_new_reference(model):
    c, run, h, new, spliced = _scenario(model, 'ltv', 0.5, goal=0.30)
    ref = sample(new, c.dt, 0.6).position
    assert spliced.r.size == max(run.r.size, h + ref.size)
    short = replace_command(c, run, h, ref[:3].copy(), 0.0)
    assert short.r.size == run.r.size
    np.testing.assert_array_equal(short.r[h + 3:], ref[2])
    # one sample short of the running command's end, and a theta that moves: held at its last
    none = FeedforwardController(model, 'none')
    still = running_command(none, run.r, 0.0)
    m = run.r.size - h - 1
    one = replace_command(none, still, h, np.full(m, ref[0]), np.linspace(0.0, 0.2, m))
    assert one.r.size == run.r.size and one.theta[-1] == 0.2
    three = replace_command(none, still, h, np.full(3, ref[0]), [0.0, 0.1, 0.2])
    np.testing.assert_array_equal(three.theta[h + 2:], 0.2)


def test_each_refusal_of_a_replacement_names_its_bound(model):
    c, run, h, new, spliced = _scenario(model, 'ltv')
    ref = sample(new, c.dt, 0.6).position
    n = run.r.size
    for bad in (1, n):
        with pytest.raises(ValueError, match=rf'^handoff sample {bad} is outside the running '
                           rf'command \(2 \.\. {n - 1}\); a replacement must start while it '
                           'runs$'):
            replace_command(c, run, bad, ref, 0.0)
    for shape in ((2,), (3, 2)):
        with pytest.raises(ValueError, match=r'^the new reference must be 1-D with >= 3 '
                           r'samples, got shape \(' + ', '.join(map(str, shape))):
            replace_command(c, run, h, np.full(shape, ref[0]), 0.0)
    theta = np.zeros(ref.size)
    theta[5] = np.nan
    with pytest.raises(ValueError, match='^the new reference has non-finite samples; the '
                       'running command continues$'):
        replace_command(c, run, h, ref, theta)
    d = model.description
    with pytest.raises(ValueError, match=r'^the new reference r in \[0\.2200, 0\.2200\] m '
                       r'leaves the workspace \[0\.22, 0\.58\] m; the running command '
                       'continues$'):
        replace_command(c, run, h, np.full(5, d.r_min - 1e-6), 0.0)
    # the bounds themselves are inside: h = 2 and n - 1, three samples, r_max exactly
    none = FeedforwardController(model, 'none')
    still = running_command(none, run.r, 0.0)
    assert replace_command(none, still, 2, np.full(3, run.r[2]), 0.0).r.size == n
    assert replace_command(none, still, n - 1, np.full(3, run.r[-1]), 0.0).r.size == n + 2
    top = replace_command(c, run, h, np.linspace(ref[0], d.r_max, 400), 0.0)
    assert top.r.max() == d.r_max


def _theta_stop(model, kind):
    """A theta move 0 -> 1.2 rad at r = 0.40 m, stopped halfway (r stays)."""
    c = FeedforwardController(model, kind)
    profile = plan_move(0.0, 1.2, ANGULAR_LIMITS)
    theta = sample(profile, c.dt, 0.6).position
    run = running_command(c, np.full(theta.size, 0.40), theta)
    h = handoff_index(0.5 * profile.duration, c.dt)
    stop = sample(plan_stop(MovingState.of(profile, h * c.dt), ANGULAR_LIMITS), c.dt,
                  0.6).position
    return c, run, h, replace_command(c, run, h, np.full(stop.size, 0.40), stop), stop


@pytest.mark.parametrize('kind', ['ltv', 'zvd', 'none'])
def test_a_theta_stop_keeps_the_still_r_channel_as_it_is_and_joins_the_theta_one(model, kind):
    c, run, h, spliced, stop = _theta_stop(model, kind)
    np.testing.assert_array_equal(spliced.theta[h:h + stop.size], stop)
    np.testing.assert_array_equal(spliced.theta[:h], run.theta[:h])
    assert spliced.dt == c.dt and run.dt == c.dt
    # r neither moves nor did: its command is the reference's half angle, exactly
    np.testing.assert_array_equal(spliced.command[h:, 0], run.command[h, 0])
    before = run.extended(spliced.r.size).motor[h:h + 6]
    assert replacement_refusal(joint_jumps(before, spliced.motor[h:h + 6], c.dt)) is None
    if kind == 'none':
        np.testing.assert_array_equal(spliced.command[h:h + stop.size, 1], stop)


def test_a_shaped_replacement_is_the_running_command_plus_the_shaped_change(model):
    # zv with the first-order hold: the change of reference from h on, shaped at the new
    # goal's theta mode, added to the running command; the prediction with that hold
    c = FeedforwardController(model, 'zv', FBSSettings(discretization='foh'))
    profile = plan_move(0.0, 1.2, ANGULAR_LIMITS)
    theta = sample(profile, c.dt, 0.6).position
    run = running_command(c, np.full(theta.size, 0.40), theta)
    h = handoff_index(0.5 * profile.duration, c.dt)
    stop = sample(plan_stop(MovingState.of(profile, h * c.dt), ANGULAR_LIMITS), c.dt,
                  0.6).position
    spliced = replace_command(c, run, h, np.full(stop.size, 0.40), stop)
    n = spliced.r.size
    change = np.zeros(n)
    change[h:] = spliced.theta[h:] - run.extended(n).theta[h:]
    shaped = shape_samples(change, c.dt, scheduled_shaper(model, 'zv', 0.40, 'theta'))
    np.testing.assert_allclose(spliced.command[h:, 1], run.extended(n).command[h:, 1]
                               + shaped[h:], rtol=0, atol=1e-15)
    want = predict(spliced.command[:, 1], model.theta_inertia(spliced.r),
                   model.radial_stiffness, model.radial_damping, c.dt, 'foh')
    np.testing.assert_allclose(spliced.prediction[h:, 1], want[h:], rtol=0, atol=1e-12)


def test_a_preemption_in_the_settle_tail_is_compensated_like_a_move(model):
    # the running command is at rest there: the new goal's channel moves all the same
    c = FeedforwardController(model, 'ltv')
    profile = plan_move(0.22, 0.40)
    run = running_command(c, sample(profile, c.dt, 0.6).position, 0.0)
    h = round((profile.duration + 0.3) / c.dt)
    new = sample(plan_move(0.40, 0.30), c.dt, 0.6).position
    spliced = replace_command(c, run, h, new, 0.0)
    inertia = model.effective_inertia(spliced.r)
    want = predict(spliced.command[:, 0], inertia, model.radial_stiffness,
                   model.radial_damping, c.dt, c.settings.discretization)
    np.testing.assert_allclose(spliced.prediction[h:, 0], want[h:], rtol=0, atol=1e-10)
    assert np.max(np.abs(spliced.command[h:, 0] - model.half_angle(spliced.r[h:]))) > 1e-5


def test_a_theta_stop_of_an_overdamped_arm_keeps_compensating_the_centrifugal_deflection():
    # overdamped (zeta >> 1): the centrifugal force pushes the blade out only, the velocity
    # response w_r is <= 0 throughout, and ltv_coriolis must still fit the r channel against
    # it after the handoff; measured 3.9 um peak (ltv, which has no such terms: 99 um)
    model = FrogLegModel(radial_stiffness=152.94, radial_damping=50.0)
    profile = plan_move(0.0, 1.5, ANGULAR_LIMITS)
    peaks = {}
    for kind in ('ltv_coriolis', 'ltv'):
        c = FeedforwardController(model, kind)
        theta = sample(profile, c.dt, 0.3).position
        run = running_command(c, np.full(theta.size, 0.58), theta)
        h = handoff_index(0.5 * profile.duration, c.dt)
        stop = sample(plan_stop(MovingState.of(profile, h * c.dt), ANGULAR_LIMITS), c.dt,
                      0.3).position
        spliced = replace_command(c, run, h, np.full(stop.size, 0.58), stop)
        robot = SimulatedRobot(replace(make_plant('ideal', model), coriolis=True), r=0.58)
        peaks[kind] = np.max(np.abs(robot.run(spliced.motor[1:]).r - 0.58))
    assert peaks['ltv'] > 50e-6 and peaks['ltv_coriolis'] < 10e-6
