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

"""Tests for frogleg_ros.compensation.feedforward: blade references to precompensated motor
angles."""

import math

import numpy as np
import pytest
import yaml

from frogleg_ros.compensation import feedforward
from frogleg_ros.compensation.coriolis_feedforward import coriolis_channels
from frogleg_ros.compensation.fbs import fbs, FBSSettings, predict
from frogleg_ros.compensation.feedforward import (command_points, command_splines,
                                                  compensator_settings, ControllerSpec,
                                                  FeedforwardController, identified_model,
                                                  NONE_POINT_SPACING, sample_reference)
from frogleg_ros.compensation.input_shaping import scheduled_shaper, shaped_channels, SHAPERS
from frogleg_ros.core.interpolation import interpolate
from frogleg_ros.core.model import blade_coordinates, FrogLegModel, motor_angles
from frogleg_ros.core.points import Points
from frogleg_ros.core.robot_description import RobotDescription
from frogleg_ros.planning.reference import plan_goal, reference_points
from frogleg_ros.planning.trajectory import ANGULAR_LIMITS, plan_move, sample

DT = 0.001


@pytest.fixture(scope='module')
def model(repo_root) -> FrogLegModel:
    """The controller's model: Table 1 geometry with the identified K_r, B_r."""
    return FrogLegModel.from_params_file(repo_root / 'config' / 'frogleg.yaml',
                                         repo_root / 'config' / 'identified.yaml')


def radial_reference(start, goal):
    return sample(plan_move(start, goal), DT, 0.5).position


# ------------------------------------------------------------------ ControllerSpec
@pytest.mark.parametrize('text, expected', [
    ('ltv', ControllerSpec('ltv')),
    (' LTV ', ControllerSpec('ltv')),
    ('none', ControllerSpec('none')),
    ('lti400', ControllerSpec('lti', 0.4)),
    ('lti220', ControllerSpec('lti', 0.22)),
    ('lti:0.22', ControllerSpec('lti', 0.22)),
    ('lti:580', ControllerSpec('lti', 0.58)),
    ('lti@0.4', ControllerSpec('lti', 0.4)),
])
def test_controller_names_parse_with_poses_in_metres_or_millimetres(text, expected):
    assert ControllerSpec.parse(text) == expected


@pytest.mark.parametrize('text, match', [
    ('lti', 'lti:0.40'),
    ('lti:abc', 'lti:0.40'),
    ('lqr', 'unknown; use ltv, ltv_coriolis, zv, zvd, ei, none or lti'),
    ('', 'unknown'),
])
def test_bad_controller_names_say_what_to_write(text, match):
    with pytest.raises(ValueError, match=match):
        ControllerSpec.parse(text)


def test_lti_spec_needs_a_finite_pose():
    with pytest.raises(ValueError, match='needs lti_pose'):
        ControllerSpec('lti')
    with pytest.raises(ValueError, match='needs lti_pose'):
        ControllerSpec('lti', float('nan'))
    with pytest.raises(ValueError, match="'pid' is unknown"):
        ControllerSpec('pid')


@pytest.mark.parametrize('spec, key, label', [
    (ControllerSpec('ltv'), 'ltv', 'LTV FBS'),
    (ControllerSpec('lti', 0.22), 'lti220', 'LTI FBS (220 mm)'),
    (ControllerSpec('none'), 'none', 'uncompensated'),
])
def test_keys_and_table2_labels(spec, key, label):
    assert spec.key == key and spec.label == label
    assert ControllerSpec.parse(key) == spec


def test_lti_pose_outside_the_workspace_is_rejected(model):
    with pytest.raises(ValueError, match='outside the workspace'):
        FeedforwardController(model, 'lti:0.9')


# ------------------------------------------------------------------ FeedforwardController
def test_uncompensated_command_is_the_reference_itself(model):
    r = radial_reference(0.22, 0.58)
    q = FeedforwardController(model, 'none').command(r, 0.3)
    np.testing.assert_array_equal(q, motor_angles(model.half_angle(r), 0.3))


@pytest.mark.parametrize('spec', ['ltv', 'lti220', 'lti400', 'lti580', 'none'])
@pytest.mark.parametrize('start, goal', [(0.22, 0.58), (0.58, 0.40)])
def test_command_starts_and_ends_exactly_at_the_poses_motor_angles(model, spec, start, goal):
    r = radial_reference(start, goal)
    q = FeedforwardController(model, spec).command(r, -0.7)
    np.testing.assert_array_equal(q[0], motor_angles(model.half_angle(start), -0.7))
    np.testing.assert_array_equal(q[-1], motor_angles(model.half_angle(goal), -0.7))


def test_ltv_radial_command_is_fbs_with_m_r_at_the_desired_position(model):
    r = radial_reference(0.22, 0.58)
    q = FeedforwardController(model, 'ltv').command(r, 0.0)
    phi_c, theta_c = blade_coordinates(q)
    phi_d = model.half_angle(r)
    m_r = model.effective_inertia(r)                 # Eq. 9 at q_r,d, every step
    expected = fbs(phi_d, m_r, model.radial_stiffness, model.radial_damping, DT).command
    np.testing.assert_allclose(phi_c, expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(theta_c, 0.0, rtol=0, atol=1e-15)
    # and the model driven by it follows phi_d: |e| < 5e-5 rad (measured 4.2e-5)
    out = predict(phi_c, m_r, model.radial_stiffness, model.radial_damping, DT)
    assert np.max(np.abs(out - phi_d)) < 5e-5


@pytest.mark.parametrize('pose', [0.22, 0.40, 0.58])
def test_lti_radial_command_uses_m_r_at_its_pose(model, pose):
    r = radial_reference(0.30, 0.50)
    q = FeedforwardController(model, f'lti:{pose}').command(r, 0.0)
    expected = fbs(model.half_angle(r), model.effective_inertia(pose), model.radial_stiffness,
                   model.radial_damping, DT).command
    np.testing.assert_allclose(blade_coordinates(q)[0], expected, rtol=0, atol=1e-15)


@pytest.mark.parametrize('r0', [0.22, 0.40, 0.58])
def test_theta_move_at_constant_r_is_lti_fbs_with_m_theta_of_r(model, r0):
    # r does not change, so neither does M_theta(r): the ltv controller is LTI FBS at r0,
    # and the radial channel passes phi(r0) through.
    theta = sample(plan_move(0.0, 1.0, ANGULAR_LIMITS), DT, 0.5).position
    r = np.full(theta.size, r0)
    q = FeedforwardController(model, 'ltv').command(r, theta)
    phi_c, theta_c = blade_coordinates(q)
    expected = fbs(theta, model.theta_inertia(r0), model.radial_stiffness,
                   model.radial_damping, DT).command
    np.testing.assert_allclose(theta_c, expected, rtol=0, atol=1e-14)
    np.testing.assert_allclose(phi_c, model.half_angle(r0), rtol=0, atol=1e-15)
    assert not np.allclose(theta_c, theta, atol=1e-4), 'the theta move was not compensated'


def test_lti_theta_channel_uses_m_theta_at_the_lti_pose(model):
    theta = sample(plan_move(0.0, -0.5, ANGULAR_LIMITS), DT, 0.5).position
    q = FeedforwardController(model, 'lti220').command(np.full(theta.size, 0.5), theta)
    expected = fbs(theta, model.theta_inertia(0.22), model.radial_stiffness,
                   model.radial_damping, DT).command
    np.testing.assert_allclose(blade_coordinates(q)[1], expected, rtol=0, atol=1e-14)


def test_settings_and_period_reach_fbs(model):
    r = radial_reference(0.40, 0.58)
    settings = FBSSettings(degree=3, knot_spacing=0.01, discretization='foh')
    q = FeedforwardController(model, 'ltv', settings).command(r, 0.0)
    expected = fbs(model.half_angle(r), model.effective_inertia(r), model.radial_stiffness,
                   model.radial_damping, DT, settings).command
    np.testing.assert_allclose(blade_coordinates(q)[0], expected, rtol=0, atol=1e-15)


@pytest.mark.parametrize('r', [
    pytest.param(np.linspace(0.30, 0.70, 500), id='beyond r_max'),
    pytest.param(np.linspace(0.40, 0.10, 500), id='below r_min'),
])
def test_reference_outside_the_workspace_is_rejected(model, r):
    with pytest.raises(ValueError, match='leaves the workspace'):
        FeedforwardController(model, 'ltv').command(r, 0.0)


@pytest.mark.parametrize('r, theta', [
    pytest.param(np.r_[0.3, np.nan, 0.3], 0.0, id='nan r'),
    pytest.param(np.full(5, 0.3), np.r_[0.0, 0.0, np.inf, 0.0, 0.0], id='inf theta'),
])
def test_non_finite_reference_is_rejected(model, r, theta):
    with pytest.raises(ValueError, match='non-finite'):
        FeedforwardController(model, 'ltv').command(r, theta)


def test_bad_reference_shape_and_period_are_rejected(model):
    with pytest.raises(ValueError, match='>= 3 samples'):
        FeedforwardController(model).command(np.array([0.3, 0.3]), 0.0)
    with pytest.raises(ValueError, match='dt'):
        FeedforwardController(model, dt=0.0)


# ------------------------------------------------------------------ the spec's words
def test_a_spec_other_than_lti_keeps_no_pose():
    assert ControllerSpec('ltv', 0.4).lti_pose is None
    assert ControllerSpec('zv', 0.4) == ControllerSpec('zv')
    assert ControllerSpec('lti', 0.4).lti_pose == 0.4


def test_the_spec_errors_say_exactly_what_to_write():
    with pytest.raises(ValueError, match=r"^controller 'lti': give the LTI pose as lti:0\.40 "
                       r'\(m\) or lti400 \(mm\)$'):
        ControllerSpec.parse('lti')
    with pytest.raises(ValueError, match=r'^an lti controller needs lti_pose, the blade '
                       r'position \[m\] whose dynamics it uses \(e\.g\. lti:0\.40\)$'):
        ControllerSpec('lti')
    with pytest.raises(ValueError, match='^reference has non-finite samples; nothing was '
                       'commanded$'):
        FeedforwardController(FrogLegModel()).command(np.r_[0.3, np.nan, 0.3], 0.0)


# ------------------------------------------------------------------ the other controllers
def test_ltv_coriolis_is_the_coriolis_fit_with_the_controllers_settings_and_period(model):
    dt = 0.002
    r = sample(plan_move(0.22, 0.58), dt, 0.5).position
    settings = FBSSettings(degree=3, knot_spacing=0.03)
    got = FeedforwardController(model, 'ltv_coriolis', settings, dt).channels(r, 0.2)
    expected = coriolis_channels(model, model.half_angle(r), np.full(r.size, 0.2), dt, settings)
    np.testing.assert_array_equal(got[0].command, expected[0].command)
    np.testing.assert_array_equal(got[1], expected[1])


@pytest.mark.parametrize('kind', SHAPERS)
def test_a_shapers_command_is_the_reference_shaped_by_the_goal_poses_modes(model, kind):
    dt = 0.002
    ref = sample(plan_move(0.22, 0.58), dt, 0.5).position
    theta = sample(plan_move(0.0, 0.3, ANGULAR_LIMITS), dt, 2.0).position[:ref.size]
    assert theta.size == ref.size and theta[-1] == 0.3
    q = FeedforwardController(model, kind, dt=dt).command(ref, theta)
    phi_s, theta_s = shaped_channels(model, kind, model.half_angle(ref), theta, 0.58, dt)
    np.testing.assert_array_equal(q, motor_angles(phi_s, theta_s))


def test_the_delay_a_controller_adds_is_its_shapers_duration_for_that_channel(model):
    for kind in SHAPERS:
        c = FeedforwardController(model, kind)
        for channel in ('r', 'theta'):
            assert c.delay(0.3, channel) == scheduled_shaper(model, kind, 0.3, channel).duration
        assert c.delay(0.3) == c.delay(0.3, 'r') != c.delay(0.5)
    for kind in ('ltv', 'ltv_coriolis', 'lti:0.4', 'none'):
        assert FeedforwardController(model, kind).delay(0.3, 'theta') == 0.0


# ------------------------------------------------------------------ reference -> command
def _reference(t, r, theta=0.0):
    t = np.asarray(t, dtype=float)
    p = np.column_stack([np.broadcast_to(r, t.shape), np.broadcast_to(theta, t.shape)])
    return Points(t, p, None, None)


def test_a_reference_is_sampled_to_its_last_point_and_max_points_samples_are_allowed():
    ref = _reference([0.0, 0.6, 1.2], [0.3, 0.35, 0.35])
    t, r, theta = sample_reference(ref, 0.001)
    assert t.size == 1201 and t[-1] == pytest.approx(1.2, abs=1e-12)   # 1.2 s is on the grid
    assert sample_reference(ref, 0.001, max_samples=1201)[0].size == 1201
    with pytest.raises(ValueError, match=r'^reference spans 1\.2 s, 1201 samples at the 0\.001 s '
                       r'control period, more than max_points = 1200; send shorter moves$'):
        sample_reference(ref, 0.001, max_samples=1200)
    # the uncompensated command counts to the last point too, beyond the one before it
    with pytest.raises(ValueError, match='1201 samples'):
        command_points(FrogLegModel(), ref, ControllerSpec('none'), FBSSettings(), 0.001,
                       max_samples=1000)
    for dt in (0.0, -0.001, math.inf, math.nan):
        with pytest.raises(ValueError, match=rf'^control period {dt!r} s must be finite and > 0$'):
            sample_reference(ref, dt)


def test_a_reference_is_sampled_with_its_accelerations_quintic(model):
    (move,) = plan_goal((0.22, 0.0), (0.58, 0.0))
    points = reference_points(move, 0.5)
    ref = points
    t, r, theta = sample_reference(ref, 0.001)
    p, _, _ = interpolate(ref.t, ref.p, ref.v, ref.a, t_query=t)
    np.testing.assert_array_equal(np.column_stack([r, theta]), p)


def test_a_still_reference_is_two_points_at_rest_and_a_single_instant_one():
    model = FrogLegModel()
    rest = motor_angles(model.half_angle(0.3), 0.2)
    for ref, times in ((_reference([0.0, 0.5, 1.0], 0.3, 0.2), [0.0, 1.0]),
                       (_reference([0.0], 0.3, 0.2), [0.0])):
        pts = command_points(model, ref, ControllerSpec('ltv'), FBSSettings(), 0.001)
        assert pts.t.tolist() == times
        np.testing.assert_array_equal(pts.p, np.tile(rest, (len(times), 1)))
        np.testing.assert_array_equal(pts.v, np.zeros((len(times), 2)))
        np.testing.assert_array_equal(pts.a, np.zeros((len(times), 2)))


def test_command_splines_refusals_say_what_is_wrong(monkeypatch):
    model, settings = FrogLegModel(), FBSSettings()
    r = radial_reference(0.3, 0.4)
    with pytest.raises(ValueError, match="^command_splines needs an FBS controller, not 'zv'$"):
        command_splines(model, r, 0.0, ControllerSpec('zv'), settings, DT)
    with pytest.raises(ValueError, match=r'^reference must be 1-D with >= 3 samples, got shape '
                       r'\(2, 5\)$'):
        command_splines(model, np.full((2, 5), 0.3), 0.0, ControllerSpec('ltv'), settings, DT)
    with pytest.raises(ValueError, match='^reference has non-finite samples; nothing was '
                       'commanded$'):
        command_splines(model, np.r_[r, np.nan], 0.0, ControllerSpec('ltv'), settings, DT)

    def singular(*args, **kwargs):
        raise np.linalg.LinAlgError('Singular matrix')
    monkeypatch.setattr(feedforward, 'fbs', singular)
    with pytest.raises(ValueError, match=r'^the FBS fit \(Eq\. 8\) failed: Singular matrix; use '
                       'a coarser knot_spacing$'):
        command_splines(model, r, 0.0, ControllerSpec('ltv'), settings, DT)


def test_command_splines_are_the_controllers_command_at_its_period(model):
    dt = 0.002
    r = sample(plan_move(0.30, 0.50), dt, 0.5).position
    spec, settings = ControllerSpec('ltv'), FBSSettings(knot_spacing=0.02)
    phi_c, theta_c = command_splines(model, r, 0.1, spec, settings, dt)
    q = FeedforwardController(model, spec, settings, dt).command(r, 0.1)
    np.testing.assert_allclose(phi_c(np.arange(r.size) * dt), blade_coordinates(q)[0], rtol=0,
                               atol=1e-12)
    assert theta_c == 0.1


def test_command_points_of_a_move_whose_end_rounds_up_to_the_ns_are_finite():
    # 105 ms at 1 ms: the last knot 0.105 s reads back from whole ns as 0.10500000000000001 s,
    # past the spline's end (which the spline extrapolates to, not NaN)
    model = FrogLegModel()
    ref = _reference([0.0, 0.05, 0.105], [0.3, 0.3005, 0.301])
    pts = command_points(model, ref, ControllerSpec('ltv'), FBSSettings(knot_spacing=0.01),
                         0.001)
    assert pts.t[-1] > 0.105
    assert np.all(np.isfinite(pts.p)) and np.all(np.isfinite(pts.v)) and np.all(np.isfinite(pts.a))


def _planned(start, goal, settle):
    (move,) = plan_goal(start, goal)
    points = reference_points(move, settle)
    return move, points


def _chain_rule(model, p, v, a):
    """Motor p, v, a of blade states (r, theta) by inverse kinematics and the chain rule."""
    phi = model.half_angle(p[:, 0])
    dr, d2r = model.radial_jacobian(phi), model.radial_hessian(phi)
    phi_v = v[:, 0] / dr
    phi_a = (a[:, 0] - d2r * phi_v ** 2) / dr
    return (motor_angles(phi, p[:, 1]), motor_angles(phi_v, v[:, 1]),
            motor_angles(phi_a, a[:, 1]))


def test_the_none_command_carries_the_references_own_state_at_its_points_even_in_motion():
    # the rest of a move from 0.3 s on, in motion at its start: each of its points, the first
    # too, is the reference's state there (quintic, with its accelerations) mapped to the
    # motors, and so is every point in between
    model = FrogLegModel()
    profile = plan_move(0.22, 0.58)
    t = np.linspace(0.3, profile.duration, 10)
    p, v, a = (np.column_stack([x, np.full(t.size, 0.2)]) for x in profile.evaluate(t))
    v[:, 1] = a[:, 1] = 0.0
    ref = Points(t - 0.3, p, v, a)
    pts = command_points(model, ref, ControllerSpec('none'), FBSSettings(), 0.001)
    at = np.searchsorted(pts.t, ref.t - 1e-9)
    np.testing.assert_allclose(pts.t[at], ref.t, rtol=0, atol=5e-10)
    for got, want in zip((pts.p[at], pts.v[at], pts.a[at]), _chain_rule(model, p, v, a)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-8)    # at times rounded to ns
    assert abs(pts.v[0, 0]) > 0.1
    inside = (pts.t > 0.0) & (pts.t < ref.t[-1])
    state = interpolate(ref.t, p, v, a, t_query=pts.t[inside])
    for got, want in zip((pts.p[inside], pts.v[inside], pts.a[inside]),
                         _chain_rule(model, *state)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-8)


def test_grid_points_of_the_none_command_within_a_microsecond_of_a_reference_point_merge():
    ref = _reference([0.0, 0.0500004, 0.1000004], [0.3, 0.305, 0.31])
    pts = command_points(FrogLegModel(), ref, ControllerSpec('none'), FBSSettings(), 0.001)
    np.testing.assert_allclose(pts.t, [0.0, 0.01, 0.02, 0.03, 0.04, 0.0500004, 0.06, 0.07, 0.08,
                                       0.09, 0.1000004], rtol=0, atol=5e-10)
    ref = _reference([0.0099996, 0.05, 0.08], [0.3, 0.305, 0.31])      # a first point at 9.9996 ms
    pts = command_points(FrogLegModel(), ref, ControllerSpec('none'), FBSSettings(), 0.001)
    np.testing.assert_allclose(pts.t, [0.0099996, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08],
                               rtol=0, atol=5e-10)


@pytest.mark.parametrize('kind', SHAPERS)
def test_a_shaped_command_has_a_point_at_every_shifted_reference_point_and_ends_at_rest(kind):
    # a settle tail (0.05 s) shorter than the shaper: the command ends when the last impulse's
    # copy of the reference comes to rest, the goal's r shaper's duration after the motion
    model = FrogLegModel()
    move, ref = _planned((0.22, 0.3), (0.58, 0.3), 0.05)
    shaper = scheduled_shaper(model, kind, 0.58, 'r')
    assert shaper.duration > 0.05
    pts = command_points(model, ref, ControllerSpec(kind), FBSSettings(), 0.001)
    end = move.profile.duration + shaper.duration
    assert pts.t[0] == 0.0 and pts.t[-1] == pytest.approx(end, abs=1e-9)
    assert np.max(np.diff(pts.t)) <= NONE_POINT_SPACING + 1e-9
    shifted = (ref.t[:, None] + np.asarray(shaper.times)[None, :]).ravel()
    shifted = shifted[shifted <= end]
    assert np.all(np.min(np.abs(shifted[:, None] - pts.t[None, :]), axis=1) <= 5e-10)
    goal = motor_angles(model.half_angle(0.58), 0.3)
    np.testing.assert_allclose(pts.p[-1], goal, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pts.v[-1], 0.0, atol=1e-12)
    # a reference whose last point is its goal without a settle tail: the shaper of that point
    ref = _reference([0.0, 0.6, 1.2], [0.3, 0.32, 0.35])
    pts = command_points(model, ref, ControllerSpec(kind), FBSSettings(), 0.001)
    assert pts.t[-1] == pytest.approx(1.2 + scheduled_shaper(model, kind, 0.35, 'r').duration,
                                      abs=1e-9)


def test_a_still_reference_under_a_shaper_is_the_uncompensated_one():
    model, ref = FrogLegModel(), _reference([0.0, 0.5, 1.0], 0.3, 0.2)
    none = command_points(model, ref, ControllerSpec('none'), FBSSettings(), 0.001)
    for kind in SHAPERS:
        pts = command_points(model, ref, ControllerSpec(kind), FBSSettings(), 0.001)
        for got, want in zip(pts, none):
            np.testing.assert_array_equal(got, want)


def test_command_splines_of_a_still_three_sample_reference_are_its_constants():
    model = FrogLegModel()
    phi_c, theta_c = command_splines(model, np.full(3, 0.3), 0.2, ControllerSpec('ltv'),
                                     FBSSettings(), DT)
    assert (phi_c, theta_c) == (model.half_angle(0.3), 0.2)


def test_the_identified_model_is_the_description_with_the_shipped_identification(repo_root):
    shipped = yaml.safe_load((repo_root / 'config' / 'identified.yaml').read_text())
    model_params = shipped['/**']['ros__parameters']['model']
    model = identified_model(RobotDescription(blade_mass=0.2))
    assert model.description == RobotDescription(blade_mass=0.2)
    assert (model.radial_stiffness, model.radial_damping) == (
        model_params['radial_stiffness'], model_params['radial_damping'])


def test_compensator_settings_refuse_a_period_the_controller_refuses():
    with pytest.raises(ValueError, match=r'^dt = 0\.0 s must be > 0$'):
        compensator_settings(FrogLegModel(), 'ltv', 0.4, 5, 0.02, 'zoh', 0.0)
    with pytest.raises(ValueError, match=r'^knot_spacing = 0\.001 s is finer than two control '
                       r'periods \(0\.002 s\): Eq\. 8 would have about as many coefficients as '
                       'samples$'):
        compensator_settings(FrogLegModel(), 'ltv', 0.4, 5, 0.001, 'zoh', 0.001)
