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

import numpy as np
import pytest

from frogleg_ros.compensation.fbs import fbs, FBSSettings, predict
from frogleg_ros.compensation.feedforward import ControllerSpec, FeedforwardController
from frogleg_ros.core.model import blade_coordinates, FrogLegModel, motor_angles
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
