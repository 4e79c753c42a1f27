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

"""ltv_coriolis: the velocity terms, their forced response and the fit that uses them."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from frogleg_ros.analysis.experiment import ideal_plant_for, make_plant, run_move
from frogleg_ros.compensation.coriolis_feedforward import coriolis_channels, velocity_feedforward
from frogleg_ros.compensation.fbs import (fbs, FBSResult, FBSSettings, filter_ltv,
                                          forced_response, zoh_coefficients)
from frogleg_ros.compensation.feedforward import ControllerSpec, FeedforwardController
from frogleg_ros.core.model import FrogLegModel, T, T_INV
from frogleg_ros.execution.simulated_robot import SimulatedRobot
from frogleg_ros.planning.trajectory import ANGULAR_LIMITS, plan_move, sample

DT = 0.001
MODEL = FrogLegModel(radial_stiffness=152.94, radial_damping=1.118)
WAFER = MODEL.description.replace(payload_mass=0.128, payload_offset_y=0.02)


@pytest.mark.parametrize('description', [MODEL.description, WAFER])
def test_bar_inertia_terms_are_eq4_and_its_derivative(description):
    model = FrogLegModel(description)
    phi = np.linspace(*model.phi_range(), 7)
    m_r, m_t, m_rt, dm_r, dm_t, dm_rt = model.bar_inertia_terms(phi)
    m_bar = model.transformed_inertia(phi)                       # T M T^-1, Eq. 4
    dm_bar = T @ model.inertia_matrix_derivative(phi) @ T_INV
    for got, want in ((m_r, m_bar[:, 0, 0]), (m_t, m_bar[:, 1, 1]), (m_rt, m_bar[:, 0, 1]),
                      (dm_r, dm_bar[:, 0, 0]), (dm_t, dm_bar[:, 1, 1]),
                      (dm_rt, dm_bar[:, 0, 1])):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)


def test_symmetric_arm_has_no_inertial_coupling_and_an_off_axis_payload_has_some():
    phi = np.linspace(*MODEL.phi_range(), 5)
    assert np.max(np.abs(MODEL.bar_inertia_terms(phi)[2])) < 1e-15
    assert np.min(np.abs(FrogLegModel(WAFER).bar_inertia_terms(phi)[2])) > 1e-5


def test_forced_response_matches_an_ode_solver():
    # M q'' + B q' + K q = f for a smooth force pulse, against scipy's adaptive integrator
    m, k, b = 0.02, 150.0, 1.1
    t = np.arange(0.0, 0.6, DT)
    f = np.where(t < 0.2, np.sin(np.pi * t / 0.2) ** 2, 0.0)
    q = forced_response(f, m, k, b, DT)

    def rhs(tt, x):
        ff = np.sin(np.pi * tt / 0.2) ** 2 if tt < 0.2 else 0.0
        return [x[1], (ff - b * x[1] - k * x[0]) / m]
    ref = solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-13,
                    max_step=DT).y[0]
    assert np.max(np.abs(ref)) > 1e-3
    assert np.max(np.abs(q - ref)) < 2e-3 * np.max(np.abs(ref))


def _moving_state(phi, phi_v, theta, theta_v):
    q = np.stack([theta + phi, theta - phi], -1)
    qdot = np.stack([theta_v + phi_v, theta_v - phi_v], -1)
    return q, qdot


@pytest.mark.parametrize('description', [MODEL.description, WAFER])
@pytest.mark.parametrize('kind', ['r', 'theta'])
def test_velocity_forces_are_the_christoffel_terms(description, kind):
    # f of the module docstring against FrogLegModel.coriolis (c = (M' qdot)(w . qdot) - ...)
    # mapped to q_bar (T^-T c / 2), plus the M_rt coupling of the other axis's acceleration
    model = FrogLegModel(description)
    t = np.arange(0.0, 0.3, DT)
    s = 0.5 - 0.5 * np.cos(np.pi * t / 0.3)
    lo, hi = model.phi_range()
    if kind == 'r':
        phi, theta = lo + (hi - lo) * s, np.full(t.shape, 0.3)
    else:
        phi, theta = np.full(t.shape, 0.5 * (lo + hi)), 1.2 * s
    v = velocity_feedforward(model, phi, theta, DT)
    phi_v = np.gradient(phi, DT, edge_order=2)
    theta_v = np.gradient(theta, DT, edge_order=2)
    phi_a = np.gradient(phi_v, DT, edge_order=2)
    theta_a = np.gradient(theta_v, DT, edge_order=2)
    q, qdot = _moving_state(phi, phi_v, theta, theta_v)
    c_bar = 0.5 * np.einsum('ji,...j->...i', T_INV, model.coriolis(q, qdot))
    m_rt = model.transformed_inertia(phi)[:, 0, 1]
    want_r = c_bar[:, 0] + m_rt * theta_a
    want_t = c_bar[:, 1] + m_rt * phi_a
    scale = max(np.max(np.abs(want_r)), np.max(np.abs(want_t)))
    assert scale > 1e-3
    np.testing.assert_allclose(v.f_r, want_r, atol=1e-10 * scale)
    np.testing.assert_allclose(v.f_t, want_t, atol=1e-10 * scale)
    if kind == 'theta' and description is MODEL.description:
        # centrifugal only (no M_rt): pushes phi down, i.e. extends the arm
        assert np.all(v.f_r >= 0) and np.max(v.f_r) > 1e-3


def test_fbs_known_response_shifts_the_fit_and_the_prediction():
    r = sample(plan_move(0.22, 0.58), DT, 0.5).position
    phi = np.asarray(MODEL.half_angle(r))
    m = MODEL.effective_inertia(r)
    k, b = MODEL.radial_stiffness, MODEL.radial_damping
    w = 1e-4 * np.sin(np.linspace(0, 3 * np.pi, r.size)) ** 2
    plain = fbs(phi, m, k, b, DT)
    known = fbs(phi, m, k, b, DT, known_response=w)
    assert known.command[0] == phi[0] and known.command[-1] == pytest.approx(phi[-1], abs=1e-15)
    # the model's output is G[command] + w, and it tracks phi as well as plain FBS does
    a1, a2, b1, b2 = zoh_coefficients(m, k, b, DT)
    out = phi[0] + filter_ltv(known.command - phi[0], a1, a2, b1, b2) + w
    np.testing.assert_allclose(known.prediction, out, atol=1e-12)
    err_plain = np.sqrt(np.mean((plain.prediction - phi) ** 2))
    err_known = np.sqrt(np.mean((out - phi) ** 2))
    assert err_known < 2 * err_plain + 1e-9
    assert np.max(np.abs(known.command - plain.command)) > 1e-5
    with pytest.raises(ValueError, match='known_response'):
        fbs(phi, m, k, b, DT, known_response=w[:-1])


def test_without_velocity_forces_ltv_coriolis_is_ltv():
    # theta constant and phi constant: nothing moves, nothing to compensate
    phi = np.full(50, 0.8)
    r_ch, t_ch = coriolis_channels(MODEL, phi, 0.1, DT)
    assert not isinstance(r_ch, FBSResult) and not isinstance(t_ch, FBSResult)


def _residual(plant, key, start, goal):
    return run_move(plant, FeedforwardController(MODEL, key, dt=DT), start, goal).rms


def test_ltv_coriolis_on_a_plant_with_only_the_velocity_terms():
    # the ideal plant (Eq. 5's K_r, B_r on both couplings) plus the Coriolis terms: the only
    # thing ltv's model lacks is what ltv_coriolis adds
    plant = ideal_plant_for(make_plant('ideal', MODEL), ControllerSpec('ltv_coriolis'))
    assert plant.coriolis
    for start, goal in ((0.22, 0.58), (0.58, 0.22)):
        ltv = _residual(plant, 'ltv', start, goal)
        cor = _residual(plant, 'ltv_coriolis', start, goal)
        assert ltv > 1.0e-6 and cor < 0.5e-6 and cor < ltv / 3
    # and without them ltv_coriolis is as good as ltv on its own ideal plant
    ideal = make_plant('ideal', MODEL)
    assert _residual(plant, 'ltv_coriolis', 0.22, 0.58) < \
        _residual(ideal, 'ltv', 0.22, 0.58) + 0.15e-6


def test_theta_move_centrifugal_deflection_is_compensated():
    traj = sample(plan_move(0.0, 1.5, ANGULAR_LIMITS), DT, 0.3)
    r0 = 0.58
    peaks = {}
    for key in ('ltv', 'ltv_coriolis'):
        comp = FeedforwardController(MODEL, key, dt=DT)
        phi_c, _ = comp.channels(np.full(traj.t.shape, r0), traj.position)
        assert isinstance(phi_c, FBSResult) == (key == 'ltv_coriolis')
        motor = comp.command(np.full(traj.t.shape, r0), traj.position)
        robot = SimulatedRobot(replace(make_plant('ideal', MODEL), coriolis=True), r=r0)
        peaks[key] = np.max(np.abs(robot.run(motor[1:]).r - r0))
    assert peaks['ltv'] > 20e-6            # the blade swings out by tens of um
    assert peaks['ltv_coriolis'] < peaks['ltv'] / 100


def test_each_channels_known_response_is_minus_the_forced_response_of_its_force():
    # w = -H[f] (the module docstring): the r channel's and the theta channel's, each with its
    # own inertia
    model = FrogLegModel(WAFER)
    t = np.arange(0.0, 0.3, DT)
    s = 0.5 - 0.5 * np.cos(np.pi * t / 0.3)
    lo, hi = model.phi_range()
    v = velocity_feedforward(model, lo + (hi - lo) * s, 1.2 * s, DT)
    k, b = model.radial_stiffness, model.radial_damping
    for w, f, m in ((v.w_r, v.f_r, v.m_r), (v.w_t, v.f_t, v.m_t)):
        assert np.max(np.abs(w)) > 1e-9
        np.testing.assert_allclose(w, -forced_response(f, m, k, b, DT), rtol=0, atol=0)


def test_the_fit_uses_the_settings_it_is_given():
    r = sample(plan_move(0.22, 0.58), DT, 0.5).position
    phi = np.asarray(MODEL.half_angle(r))
    settings = FBSSettings(knot_spacing=0.05)
    r_ch, _ = coriolis_channels(MODEL, phi, 0.1, DT, settings)
    v = velocity_feedforward(MODEL, phi, 0.1, DT)
    want = fbs(phi, v.m_r, MODEL.radial_stiffness, MODEL.radial_damping, DT, settings, v.w_r)
    np.testing.assert_array_equal(r_ch.knots, want.knots)
    np.testing.assert_allclose(r_ch.command, want.command, rtol=0, atol=1e-15)
    default, _ = coriolis_channels(MODEL, phi, 0.1, DT)
    assert default.knots.size != r_ch.knots.size


def test_velocity_feedforward_takes_three_samples_and_refuses_fewer_or_2d_with_the_shape():
    v = velocity_feedforward(MODEL, np.full(3, 0.8), np.zeros(3), DT)
    assert v.f_r.shape == (3,)
    for phi in (np.full(2, 0.8), np.full((3, 3), 0.8)):
        with pytest.raises(ValueError, match=r'^desired trajectory must be 1-D with >= 3 '
                           r'samples, got shape \(' + ', '.join(map(str, phi.shape))):
            velocity_feedforward(MODEL, phi, 0.0, DT)


@pytest.mark.parametrize('bad', ['phi', 'theta'])
def test_a_non_finite_sample_in_either_channel_is_refused_and_nothing_is_commanded(bad):
    phi, theta = np.full(10, 0.8), np.zeros(10)
    (phi if bad == 'phi' else theta)[4] = np.nan
    with pytest.raises(ValueError, match='^desired trajectory has non-finite samples; nothing '
                       'was commanded$'):
        velocity_feedforward(MODEL, phi, theta, DT)


def test_a_still_channel_is_fitted_when_its_known_response_is_only_negative():
    # overdamped (zeta >> 1): the centrifugal force of a theta move only pushes phi one way,
    # so w_r = -H[f_r] <= 0 throughout; the r channel must still be fitted against it
    model = FrogLegModel(radial_stiffness=152.94, radial_damping=50.0)
    traj = sample(plan_move(0.0, 1.5, ANGULAR_LIMITS), DT, 0.3)
    phi = np.full(traj.t.shape, float(model.half_angle(0.58)))
    v = velocity_feedforward(model, phi, traj.position, DT)
    assert np.max(v.w_r) <= 0.0 and np.min(v.w_r) < -1e-9
    r_ch, _ = coriolis_channels(model, phi, traj.position, DT)
    assert isinstance(r_ch, FBSResult)
