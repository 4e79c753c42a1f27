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

"""Tests for frogleg_ros.identification and the identify tool (Eq. 6, Eq. 9, Fig. 4).

The simulated robot's couplings are Table 1's (153 N m/rad, 1.12 N m s/rad), so identification
must give them back; the estimators are also checked on exact Eq. 9 responses.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from frogleg_ros.identification import (eq6, eq6_bias, eq9_response, FIG4_POSES, fit_frf,
                                        FrequencyResponse, IDENTIFICATION_POSES, identify,
                                        peak, predicted_resonance, simulated_sweep,
                                        SweepSettings)
from frogleg_ros.model import FrogLegModel
from frogleg_ros.simulated_robot import PlantParameters
from frogleg_ros.tools.identify import main as identify_main

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'frogleg.yaml'
K_TABLE1, B_TABLE1 = 153.0, 1.12
#: how close the fit of Eq. 9 must come to the simulated couplings (see the first test)
FIT_K_RTOL, FIT_B_RTOL = 0.002, 0.005
MODEL = FrogLegModel()


def sweep_identification(plant=None, settings=None, fig4_poses=()):
    """identify() on the simulated robot at 220, 400 and 580 mm."""
    settings = settings or SweepSettings()
    return identify(MODEL, simulated_sweep(plant or PlantParameters(), settings), settings,
                    fig4_poses=fig4_poses)


@pytest.fixture(scope='module')
def default_identification():
    return sweep_identification()


def exact_frf(m_r, k_r, b_r, f_max=30.0, df=1e-3):
    """Eq. 9 sampled on a grid, with perfect coherence."""
    f = np.arange(df, f_max, df)
    return FrequencyResponse(f, eq9_response(f, m_r, k_r, b_r), np.ones_like(f))


# ---------------------------------------------------------------------- simulated sweeps
def test_fit_of_eq9_recovers_the_coupling_stiffness_and_damping(default_identification):
    ident = default_identification
    assert ident.identification_poses == list(IDENTIFICATION_POSES)
    # measured: K_r 152.94 N m/rad (-0.038 %), B_r 1.118 N m s/rad (-0.18 %); per pose
    # within 0.046 % and 0.205 %. The tolerances are about 2.5x that: Levy's linearisation
    # alone (no nonlinear refinement) is 0.47-0.64 % high on K_r and 0.85-1.16 % low on B_r.
    np.testing.assert_allclose(ident.fit_stiffness, K_TABLE1, rtol=FIT_K_RTOL)
    np.testing.assert_allclose(ident.fit_damping, B_TABLE1, rtol=FIT_B_RTOL)
    for pose in ident.poses:
        np.testing.assert_allclose(pose.fit_stiffness, K_TABLE1, rtol=FIT_K_RTOL)
        np.testing.assert_allclose(pose.fit_damping, B_TABLE1, rtol=FIT_B_RTOL)
    assert (ident.radial_stiffness, ident.radial_damping) == (ident.fit_stiffness,
                                                              ident.fit_damping)


def test_eq6_underestimates_the_stiffness_because_the_frf_peaks_above_resonance(
        default_identification):
    # Eq. 9's numerator zero moves the FRF peak away from sqrt(K/M): Eq. 6, which takes the
    # peak for the natural frequency, comes out low (measured: K_r 143.92, 5.9 % low).
    ident = default_identification
    shortfall = 1 - ident.eq6_stiffness / K_TABLE1
    assert 0.02 < shortfall < 0.10
    assert ident.eq6_damping < B_TABLE1
    for pose in ident.poses:
        # the FRF peak is below the undamped natural frequency here, and Eq. 6 at each pose
        # is off by what eq6_bias predicts from an exact Eq. 9 (measured: within 0.4 points)
        assert pose.peak_frequency < MODEL.natural_frequency(pose.r)
        k_bias, b_bias = eq6_bias(pose.m_r, K_TABLE1, B_TABLE1)
        np.testing.assert_allclose(pose.eq6_stiffness / K_TABLE1 - 1, k_bias, atol=0.01)
        np.testing.assert_allclose(pose.eq6_damping / B_TABLE1 - 1, b_bias, atol=0.01)


def test_fit_recovers_the_mean_stiffness_of_unequal_couplings():
    # K_bar = T diag(150, 156) T^-1: K_r is the mean, 153 N m/rad (the r-theta coupling that the
    # off-diagonal terms add does not bias the radial fit).
    # (measured: K_r -0.056 %, B_r -0.043 %; Levy alone: +0.58 %, -0.99 %)
    ident = sweep_identification(PlantParameters(stiffness=(150.0, 156.0)))
    np.testing.assert_allclose(ident.fit_stiffness, K_TABLE1, rtol=FIT_K_RTOL)
    np.testing.assert_allclose(ident.fit_damping, B_TABLE1, rtol=FIT_B_RTOL)


def test_retainer_encoders_and_blade_accelerometer_identify_the_same_coupling(
        default_identification):
    ident = sweep_identification(settings=SweepSettings(response='retainer'))
    # measured: the two sensors agree to 0.033 % on K_r and 0.19 % on B_r
    np.testing.assert_allclose(ident.fit_stiffness, default_identification.fit_stiffness,
                               rtol=0.001)
    np.testing.assert_allclose(ident.fit_damping, default_identification.fit_damping,
                               rtol=0.005)


@pytest.mark.slow
def test_model_predicts_the_measured_resonance_at_the_19_fig4_poses():
    ident = sweep_identification(fig4_poses=FIG4_POSES)
    assert len(ident.fig4) == 19
    np.testing.assert_allclose([row['r'] for row in ident.fig4], np.arange(0.22, 0.581, 0.02),
                               atol=1e-12)
    measured = np.array([row['measured_peak_hz'] for row in ident.fig4])
    predicted = np.array([row['predicted_peak_hz'] for row in ident.fig4])
    # measured: within 0.23 % (the FRF's bin is 0.044 Hz, the peak refined by a parabola)
    np.testing.assert_allclose(predicted, measured, rtol=0.005)
    # the identification poses are marked, and Fig. 4's shape holds: lowest mid-travel
    assert [row['r'] for row in ident.fig4 if row['identification_pose']] == [0.22, 0.4, 0.58]
    assert 0.34 <= ident.fig4[int(np.argmin(measured))]['r'] <= 0.44


# ---------------------------------------------------------------------- exact Eq. 9
M_R_VALUES = [pytest.param(0.0535, id='M_r at 220mm'), pytest.param(0.0699, id='M_r at 400mm')]


@pytest.mark.parametrize('m_r', M_R_VALUES)
def test_eq6_on_an_exact_eq9_frf_has_the_bias_eq6_bias_states(m_r):
    frf = exact_frf(m_r, K_TABLE1, B_TABLE1, df=1e-4)
    f_pk, m_pk = peak(frf, (2.0, 20.0))
    k6, b6 = eq6(m_r, f_pk, m_pk)
    k_bias, b_bias = eq6_bias(m_r, K_TABLE1, B_TABLE1)
    np.testing.assert_allclose(k6 / K_TABLE1 - 1, k_bias, rtol=0, atol=1e-6)
    np.testing.assert_allclose(b6 / B_TABLE1 - 1, b_bias, rtol=0, atol=1e-6)
    assert k_bias < -0.02 and b_bias < 0


def test_eq6_is_exact_for_a_peak_at_the_natural_frequency():
    # Eq. 6 inverted by hand: w_pk^2 = K/M and M_pk^2 = 1 + (M w_pk / B)^2.
    m_r, k_r, b_r = 0.06, 150.0, 1.0
    w = np.sqrt(k_r / m_r)
    k6, b6 = eq6(m_r, w / (2 * np.pi), np.sqrt(1 + (m_r * w / b_r) ** 2))
    np.testing.assert_allclose([k6, b6], [k_r, b_r], rtol=1e-13)
    with pytest.raises(ValueError, match='resonant peak'):
        eq6(m_r, 8.0, 0.9)


@pytest.mark.parametrize('m_r', M_R_VALUES)
@pytest.mark.parametrize('k_r, b_r', [(K_TABLE1, B_TABLE1), (100.0, 0.4), (200.0, 2.5)])
def test_fit_recovers_k_and_b_from_an_exact_eq9_frf(m_r, k_r, b_r):
    f_n = np.sqrt(k_r / m_r) / (2 * np.pi)
    frf = exact_frf(m_r, k_r, b_r, f_max=40.0, df=0.05)
    k_fit, b_fit = fit_frf(frf, m_r, (0.4 * f_n, 2.5 * f_n))
    np.testing.assert_allclose([k_fit, b_fit], [k_r, b_r], rtol=1e-6)


@pytest.mark.parametrize('b_r', [0.3, B_TABLE1, 3.0])
def test_predicted_resonance_is_the_maximum_of_the_eq9_magnitude(b_r):
    m_r = np.linspace(0.05, 0.075, 6)
    f = np.arange(1.0, 20.0, 1e-5)
    brute = np.array([f[np.argmax(np.abs(eq9_response(f, m, K_TABLE1, b_r)))] for m in m_r])
    np.testing.assert_allclose(predicted_resonance(m_r, K_TABLE1, b_r), brute, rtol=0,
                               atol=2e-5)


def test_predicted_resonance_without_damping_is_the_natural_frequency():
    m_r = np.array([0.0535, 0.0699])
    np.testing.assert_allclose(predicted_resonance(m_r, K_TABLE1, 0.0),
                               np.sqrt(K_TABLE1 / m_r) / (2 * np.pi), rtol=1e-15)


# ---------------------------------------------------------------------- the identify tool
def test_identify_tool_writes_a_params_file_the_model_loads(tmp_path, capsys):
    out = tmp_path / 'identified.yaml'
    status = identify_main(['--source', 'simulate', '--params-file', str(CONFIG), '--no-fig4',
                            '--json', '-o', str(out)])
    assert status == 0
    result = json.loads(capsys.readouterr().out)
    model = FrogLegModel.from_params_file(CONFIG, identification=out)
    assert model.radial_stiffness == pytest.approx(result['radial_stiffness'], rel=1e-6)
    assert model.radial_damping == pytest.approx(result['radial_damping'], rel=1e-6)
    np.testing.assert_allclose(model.radial_stiffness, K_TABLE1, rtol=FIT_K_RTOL)
    np.testing.assert_allclose(model.radial_damping, B_TABLE1, rtol=FIT_B_RTOL)
    for estimator in ('eq6', 'fit'):
        assert set(result[estimator]) == {'radial_stiffness', 'radial_damping'}
    assert result['estimator'] == 'fit'
    assert result['radial_stiffness'] == result['fit']['radial_stiffness']
    assert result['eq6']['radial_stiffness'] < result['fit']['radial_stiffness']
    assert [p['r'] for p in result['poses']] == [0.22, 0.4, 0.58]
    assert result['fig4'] == []
    assert 'Apache-2.0' in out.read_text()


def test_identify_tool_rejects_a_pose_outside_the_workspace(tmp_path, capsys):
    out = tmp_path / 'identified.yaml'
    status = identify_main(['--source', 'simulate', '--params-file', str(CONFIG), '--poses',
                            '0.22,0.9,0.58', '--no-fig4', '-o', str(out)])
    assert status == 2
    err = capsys.readouterr().err
    assert 'outside the workspace' in err and '0.9' in err
    assert not out.exists()
