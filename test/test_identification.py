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

"""Tests for frogleg_ros.estimation.identification and the identify tool (Eq. 6, Eq. 9, Fig. 4).

The simulated robot's couplings are Table 1's (153 N m/rad, 1.12 N m s/rad), so identification
must give them back; the estimators are also checked on exact Eq. 9 responses.
"""

import json
from pathlib import Path
import warnings

import numpy as np
import pytest

from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.estimation.identification import (analyse_sweep, chirp_command, eq6, eq6_bias,
                                                   eq9_response, estimate_frf, FIG4_POSES, fit_frf,
                                                   FrequencyResponse, IDENTIFICATION_POSES,
                                                   identify, identify_pose, levy_estimate, peak,
                                                   PoseIdentification, predicted_resonance,
                                                   simulated_sweep, summarise, SweepSettings,
                                                   write_params)
from frogleg_ros.execution.simulated_robot import PlantParameters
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
    # M_pk = 1 exactly is no resonance either; any M_pk above it is one (a heavily damped
    # mode peaks barely above 1: B = M w_pk / sqrt(M_pk^2 - 1))
    with pytest.raises(ValueError, match=r'peak magnitude 1.000 <= 1: Eq. 6 needs a resonant'):
        eq6(m_r, 8.0, 1.0)
    w_pk = 2 * np.pi * 8.0
    np.testing.assert_allclose(eq6(m_r, 8.0, 1.5), [m_r * w_pk ** 2, m_r * w_pk / np.sqrt(1.25)],
                               rtol=1e-13)


@pytest.mark.parametrize('m_r', M_R_VALUES)
@pytest.mark.parametrize('k_r, b_r', [(K_TABLE1, B_TABLE1), (100.0, 0.4), (200.0, 2.5)])
def test_fit_recovers_k_and_b_from_an_exact_eq9_frf(m_r, k_r, b_r):
    f_n = np.sqrt(k_r / m_r) / (2 * np.pi)
    frf = exact_frf(m_r, k_r, b_r, f_max=40.0, df=0.05)
    k_fit, b_fit = fit_frf(frf, m_r, (0.4 * f_n, 2.5 * f_n))
    np.testing.assert_allclose([k_fit, b_fit], [k_r, b_r], rtol=1e-6)
    # Levy's linearisation is exact here too (measured: within 5e-16)
    np.testing.assert_allclose(levy_estimate(frf, m_r, (0.4 * f_n, 2.5 * f_n)), [k_r, b_r],
                               rtol=1e-12)


def test_the_refinement_of_the_fit_removes_levys_bias_on_the_simulated_robot(
        default_identification):
    """The simulated robot is not exactly Eq. 9 (two couplings, the r-theta terms): Levy's
    linearisation weights the error by |M s^2 + B s + K| and comes out biased, the nonlinear
    refinement of the error of H itself does not."""
    for pose in default_identification.poses:
        band = (1.5, min(27.0, 2.5 * pose.peak_frequency))
        k_levy, b_levy = levy_estimate(pose.frf, pose.m_r, band)
        # measured: K_r +0.47 .. +0.64 %, B_r -0.85 .. -1.15 % (the fit: within 0.05, 0.21 %)
        assert 0.003 < k_levy / K_TABLE1 - 1 < 0.009
        assert -0.016 < b_levy / B_TABLE1 - 1 < -0.006
        assert abs(pose.fit_stiffness / K_TABLE1 - 1) < 0.2 * abs(k_levy / K_TABLE1 - 1)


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


# ---------------------------------------------------------------------- the sweep's settings
SETTING_REFUSALS = [
    (dict(amplitude=0.0), r'amplitude = 0.0 rad must be in \(0, 0.05\]'),
    (dict(amplitude=0.0501), r'amplitude = 0.0501 rad'),
    (dict(f_start=0.0), r'band \[0.0, 30.0\] Hz must satisfy 0 < f_start < f_stop < '
                        r'Nyquist 500 Hz'),
    (dict(f_start=30.0), r'band \[30.0, 30.0\] Hz'),
    (dict(f_stop=500.0), r'band \[1.0, 500.0\] Hz .* Nyquist 500 Hz'),
    (dict(f_stop=250.0, dt=0.002), r'band \[1.0, 250.0\] Hz .* Nyquist 250 Hz'),
    (dict(taper=-0.1), r'taper = -0.1 s must be under half the duration'),
    (dict(taper=10.0), r'taper = 10.0 s must be under half'),
    (dict(settle=-0.001), '^sweep settle must be >= 0 s and averages an integer >= 1$'),
    (dict(averages=0), 'averages an integer >= 1'),
    (dict(averages=1.5), 'averages an integer >= 1'),
    (dict(response='encoder'), r"response = 'encoder'; use 'accelerometer' or 'retainer'"),
]


@pytest.mark.parametrize('kwargs, match', SETTING_REFUSALS, ids=[
    ','.join(f'{k}={v}' for k, v in kwargs.items()) for kwargs, _ in SETTING_REFUSALS])
def test_a_sweep_setting_beyond_its_limit_is_refused_with_the_limit(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SweepSettings(**kwargs)


@pytest.mark.parametrize('kwargs', [
    dict(amplitude=0.05), dict(f_start=29.9), dict(f_stop=499.0), dict(taper=0.0),
    dict(taper=9.99), dict(settle=0.0), dict(averages=3), dict(response='retainer'),
], ids=lambda d: ','.join(f'{k}={v}' for k, v in d.items()))
def test_a_sweep_setting_at_or_inside_its_limit_is_accepted(kwargs):
    settings = SweepSettings(**kwargs)
    for key, value in kwargs.items():
        assert getattr(settings, key) == value


# ---------------------------------------------------------------------- the chirp
def test_the_chirp_is_a_linear_sine_sweep_tapered_at_both_ends_then_rest():
    """delta q_r,d = A sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T))) times a sin^2 ramp over the
    taper at each end, then settle / dt zeros: the sweep starts and ends at rest."""
    s = SweepSettings(duration=4.0, taper=0.5, settle=1.5, f_start=2.0, f_stop=12.0)
    x = chirp_command(s)
    n = 4000
    assert x.shape == (n + 1500,)
    np.testing.assert_array_equal(x[n:], 0.0)
    t = np.arange(n) * s.dt
    sweep = s.amplitude * np.sin(2 * np.pi * (2.0 * t + 10.0 / (2 * 4.0) * t * t))
    to_end = t[-1] - t
    envelope = (np.sin(0.5 * np.pi * np.minimum(t / 0.5, 1.0)) ** 2
                * np.sin(0.5 * np.pi * np.minimum(to_end / 0.5, 1.0)) ** 2)
    np.testing.assert_allclose(x[:n], sweep * envelope, rtol=0, atol=1e-12 * s.amplitude)
    assert np.max(np.abs(x)) == pytest.approx(s.amplitude, rel=1e-3)


def test_an_untapered_chirp_starts_at_zero_going_up():
    s = SweepSettings(duration=2.0, taper=0.0, settle=0.0, f_start=5.0, f_stop=10.0)
    x = chirp_command(s)
    t = np.arange(2000) * s.dt
    np.testing.assert_allclose(
        x, s.amplitude * np.sin(2 * np.pi * (5.0 * t + 5.0 / 4.0 * t * t)), rtol=0,
        atol=1e-12 * s.amplitude)
    assert x[0] == pytest.approx(0.0, abs=1e-15) and x[1] > 0


# ---------------------------------------------------------------------- the H1 estimate
def test_h1_averages_the_segments_cross_spectra_and_the_coherence_shows_their_spread():
    """Two segments, the same command, responses x and 3 x: H1 = (1 + 3) / 2 = 2, coherence
    |P_xy|^2 / (P_xx P_yy) = 16 / (4 * 5) = 0.8; responses x and -x: H1 = 0, coherence 0."""
    x = np.random.default_rng(3).standard_normal(256)
    command = np.concatenate([x, x])
    frf = estimate_frf(command, np.concatenate([x, 3 * x]), 0.001, 256)
    np.testing.assert_allclose(frf.frequency, np.arange(129) / 0.256, rtol=1e-12)
    np.testing.assert_allclose(frf.response, 2.0, rtol=1e-9)
    np.testing.assert_allclose(frf.coherence, 0.8, rtol=1e-9)
    frf = estimate_frf(command, np.concatenate([x, -x]), 0.001, 256)
    np.testing.assert_allclose(frf.response, 0.0, atol=1e-9)
    np.testing.assert_allclose(frf.coherence, 0.0, atol=1e-9)


@pytest.mark.parametrize('offset', [0.0, 0.3], ids=['no-offset', 'offset'])
def test_h1_of_an_accelerometer_undoes_the_double_derivative_and_the_gain(offset):
    """y = g d^2x/dt^2 exactly (by FFT on a periodic x), plus the accelerometer's constant
    offset: with differentiate=2 and gain g, H = 1 at every frequency but 0 Hz, where it is not
    finite (0 / 0, or the offset / 0), silently."""
    dt, n, gain = 0.002, 500, 0.37
    x = np.random.default_rng(4).standard_normal(n)
    jw = 2j * np.pi * np.fft.rfftfreq(n, dt)
    y = gain * np.fft.irfft(jw ** 2 * np.fft.rfft(x), n) + offset
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        frf = estimate_frf(x, y, dt, n, differentiate=2, gain=gain)
        raw = estimate_frf(x, y, dt, n)
    assert not np.isfinite(frf.response[0]) and np.isfinite(frf.coherence[0])
    np.testing.assert_allclose(frf.response[1:], 1.0, rtol=1e-9)
    np.testing.assert_allclose(frf.coherence[1:], 1.0, rtol=1e-9)
    np.testing.assert_allclose(raw.response[1:], gain * jw[1:] ** 2, rtol=1e-9)


# ---------------------------------------------------------------------- the peak
def parabola_frf(centre=3.03, top=5.0):
    """|H| = top - (f - centre)^2 on a 0.1 Hz grid: the parabola through three bins is exact."""
    f = np.arange(0.0, 10.0, 0.1)
    return FrequencyResponse(f, (top - (f - centre) ** 2) * np.exp(1j * f), np.ones_like(f))


def test_the_peak_between_bins_is_found_by_the_parabola_through_its_neighbours():
    f_pk, m_pk = peak(parabola_frf(), (1.0, 5.0))
    assert f_pk == pytest.approx(3.03, abs=1e-12)
    assert m_pk == pytest.approx(5.0, abs=1e-12)


def test_the_band_includes_both_edge_bins_and_a_peak_on_an_edge_is_refused():
    frf = parabola_frf()
    f = frf.frequency
    # the largest bin (3.0 Hz) next to either end of the band: inside, so refined
    assert peak(frf, (f[29], f[40]))[0] == pytest.approx(3.03, abs=1e-12)
    assert peak(frf, (f[20], f[31]))[0] == pytest.approx(3.03, abs=1e-12)
    with pytest.raises(RuntimeError, match=r'peaks at the edge of the band \(3.1, 5.0\) Hz: '
                                           'widen the sweep'):
        peak(frf, (3.1, 5.0))
    with pytest.raises(RuntimeError, match='edge of the band'):
        peak(frf, (1.0, 2.95))


# ---------------------------------------------------------------------- the fit of Eq. 9
@pytest.mark.parametrize('edge', [0, 1], ids=['low-edge', 'high-edge'])
def test_the_fit_band_includes_its_edge_bins(edge):
    """A bin 50 % off exactly at either edge of the band moves the fit; one just outside it
    does not."""
    m_r = 0.0699
    frf = exact_frf(m_r, K_TABLE1, B_TABLE1, f_max=40.0, df=0.05)
    band = (frf.frequency[60], frf.frequency[400])
    exact = [K_TABLE1, B_TABLE1]
    outside = frf.response.copy()
    outside[[59, 401]] *= 1.5
    fit = fit_frf(FrequencyResponse(frf.frequency, outside, frf.coherence), m_r, band)
    np.testing.assert_allclose(fit, exact, rtol=1e-6)
    frf.response[[60, 400][edge]] *= 1.5
    fit = fit_frf(frf, m_r, band)
    assert np.max(np.abs(np.array(fit) / exact - 1)) > 1e-5   # measured: 4.6e-5, 2.7e-5


def test_the_fit_skips_bins_that_are_not_finite():
    m_r = 0.0699
    frf = exact_frf(m_r, K_TABLE1, B_TABLE1, f_max=40.0, df=0.05)
    frf.response[[100, 150, 200]] = [np.nan, np.inf, np.nan]
    k_fit, b_fit = fit_frf(frf, m_r, (3.0, 20.0))
    np.testing.assert_allclose([k_fit, b_fit], [K_TABLE1, B_TABLE1], rtol=1e-6)


def test_the_fit_weighs_each_bins_squared_error_by_its_coherence():
    """Every other bin from a wrong FRF (K 20 % higher), the others true: the fitted K is, to
    first order, the coherence-weighted mean, 20 % * c / (1 + c) high for coherence c on the
    wrong bins: 10 % for c = 1, 0.198 % for c = 0.01; c = 0 counts as 1e-6 (the floor)."""
    m_r = 0.0699
    true = exact_frf(m_r, K_TABLE1, B_TABLE1, f_max=40.0, df=0.05)
    wrong = eq9_response(true.frequency, m_r, 1.2 * K_TABLE1, B_TABLE1)
    odd = np.arange(true.frequency.size) % 2 == 1
    mixed = np.where(odd, wrong, true.response)

    def k_error(c, estimator=fit_frf):
        frf = FrequencyResponse(true.frequency, mixed, np.where(odd, c, 1.0))
        return estimator(frf, m_r, (3.0, 20.0))[0] / K_TABLE1 - 1

    # measured: +10.005 %, +0.171 %, +1.7e-7
    assert k_error(1.0) == pytest.approx(0.10, abs=0.002)
    assert k_error(0.01) == pytest.approx(0.00198, abs=0.0005)
    assert 0 < k_error(0.0) < 5e-7
    # Levy's start weighs them the same way (measured: +10.58 %, +0.222 %, +2.2e-7)
    assert k_error(1.0, levy_estimate) == pytest.approx(0.10, abs=0.008)
    assert k_error(0.01, levy_estimate) == pytest.approx(0.00198, abs=0.0005)
    assert 0 < k_error(0.0, levy_estimate) < 5e-7


# ---------------------------------------------------------------------- averaging and Fig. 4
def fake_pose(r, k6, b6, kf, bf, m_r=0.06, f_pk=8.0):
    return PoseIdentification(r, m_r, f_pk, 3.0, k6, b6, kf, bf, frf=exact_frf(m_r, kf, bf))


def fake_results():
    return {0.22: fake_pose(0.22, 140.0, 1.00, 150.0, 1.10, m_r=0.0535, f_pk=8.7),
            0.3: fake_pose(0.3, 0.0, 0.0, 0.0, 0.0, m_r=0.064, f_pk=7.9),
            0.4: fake_pose(0.4, 144.0, 1.03, 153.0, 1.12, m_r=0.0699, f_pk=7.5),
            0.58: fake_pose(0.58, 148.0, 1.06, 156.0, 1.14, m_r=0.0535, f_pk=8.6)}


@pytest.mark.parametrize('estimator, k_r, b_r', [('fit', 153.0, 1.12), ('eq6', 144.0, 1.03)])
def test_the_estimates_are_averaged_over_the_identification_poses_only(estimator, k_r, b_r):
    """The paper averages K_r, B_r over 220, 400 and 580 mm; a Fig. 4 pose (300 mm, with zeros
    here) is compared with the prediction but never enters the average."""
    ident = summarise(fake_results(), IDENTIFICATION_POSES, (0.22, 0.3), estimator)
    assert ident.estimator == estimator
    assert (ident.radial_stiffness, ident.radial_damping) == (pytest.approx(k_r),
                                                              pytest.approx(b_r))
    assert (ident.fit_stiffness, ident.fit_damping) == (pytest.approx(153.0),
                                                        pytest.approx(1.12))
    assert (ident.eq6_stiffness, ident.eq6_damping) == (pytest.approx(144.0),
                                                        pytest.approx(1.03))
    assert [p.r for p in ident.poses] == [0.22, 0.3, 0.4, 0.58]
    assert ident.identification_poses == [0.22, 0.4, 0.58]
    # Fig. 4: the resonance the averaged K_r, B_r predict at each pose's M_r, against the peak
    assert [row['r'] for row in ident.fig4] == [0.22, 0.3]
    assert [row['identification_pose'] for row in ident.fig4] == [True, False]
    for row, m_r, measured in zip(ident.fig4, (0.0535, 0.064), (8.7, 7.9)):
        predicted = float(predicted_resonance(m_r, k_r, b_r))
        assert row['measured_peak_hz'] == measured
        assert row['predicted_peak_hz'] == pytest.approx(predicted, rel=1e-12)
        assert row['error_percent'] == pytest.approx(100 * (predicted / measured - 1),
                                                     rel=1e-12)


def test_averaging_refuses_a_pose_without_a_sweep_and_an_unknown_estimator():
    with pytest.raises(ValueError, match=r'no sweep at r = \[0.5\] m'):
        summarise(fake_results(), (0.22, 0.5))
    with pytest.raises(ValueError, match=r'no sweep at r = \[0.35\] m'):
        summarise(fake_results(), (0.22,), (0.35,))
    with pytest.raises(ValueError, match=r"estimator = 'levy'; use 'fit' or 'eq6'"):
        summarise(fake_results(), (0.22,), estimator='levy')
    with pytest.raises(ValueError, match=r"estimator = 'levy'; use 'fit' or 'eq6'"):
        identify(MODEL, None, estimator='levy')


def test_the_summary_is_plain_numbers_and_names_both_estimators():
    ident = summarise(fake_results(), IDENTIFICATION_POSES, (0.3,), 'eq6')
    d = ident.as_dict()
    json.dumps(d)   # JSON-ready: no arrays
    assert d['estimator'] == 'eq6'
    assert (d['radial_stiffness'], d['radial_damping']) == (ident.eq6_stiffness,
                                                            ident.eq6_damping)
    assert d['eq6'] == {'radial_stiffness': ident.eq6_stiffness,
                        'radial_damping': ident.eq6_damping}
    assert d['fit'] == {'radial_stiffness': ident.fit_stiffness,
                        'radial_damping': ident.fit_damping}
    assert d['identification_poses'] == [0.22, 0.4, 0.58]
    assert d['fig4'] == ident.fig4 and len(d['fig4']) == 1
    pose = fake_results()[0.4]
    assert d['poses'][2] == pose.summary()
    assert pose.summary() == {'r': 0.4, 'm_r': 0.0699, 'peak_frequency': 7.5,
                              'peak_magnitude': 3.0, 'eq6_stiffness': 144.0,
                              'eq6_damping': 1.03, 'fit_stiffness': 153.0, 'fit_damping': 1.12}


@pytest.mark.parametrize('source', ['', 'simulated robot'], ids=['no-source', 'source'])
def test_the_params_file_holds_the_chosen_estimate_for_the_compensator(tmp_path, source):
    import yaml
    results = fake_results()
    results[0.2200004] = results.pop(0.22)
    ident = summarise(results, (0.2200004, 0.4, 0.58), estimator='eq6')
    ident.radial_stiffness, ident.radial_damping = 144.12345678, 1.0312345678
    kwargs = {'source': source} if source else {}
    out = write_params(ident, tmp_path / 'new' / 'dir' / 'identified.yaml', **kwargs)
    assert out == tmp_path / 'new' / 'dir' / 'identified.yaml'
    text = out.read_text()
    assert yaml.safe_load(text) == {'/**': {'ros__parameters': {'model': {
        'radial_stiffness': 144.123457, 'radial_damping': 1.031235, 'estimator': 'eq6',
        'identification_poses': [0.22, 0.4, 0.58]}}}}   # to the micrometre, like K_r, B_r
    header = [line for line in text.splitlines() if line.startswith('#')]
    assert header[:2] == ['# Copyright 2026 The frogleg_ros Authors',
                          '# SPDX-License-Identifier: Apache-2.0']
    assert header[-1] == ('# K_r and B_r of Eq. 5 identified by `ros2 run frogleg_ros identify`'
                          + (f' ({source})' if source else '') + '.')
    # the key order a reader sees: stiffness, damping, then how they were found
    assert list(yaml.safe_load(text)['/**']['ros__parameters']['model']) == [
        'radial_stiffness', 'radial_damping', 'estimator', 'identification_poses']


# ---------------------------------------------------------------------- sweeps on the robot
def test_the_simulated_sweep_at_rest_reports_no_response_and_the_pose_jacobian():
    """With no command deviation the arm stays at r: zero acceleration, zero retainer
    deviation, and dr/dphi of the pose for the accelerometer's scale."""
    for response in ('accelerometer', 'retainer'):
        run = simulated_sweep(PlantParameters(), SweepSettings(response=response))
        y, drdphi = run(0.4, np.zeros(200))
        assert y.shape == (200,)
        np.testing.assert_allclose(y, 0.0, atol=1e-9)
        phi = float(MODEL.half_angle(0.4))
        assert drdphi == pytest.approx(float(MODEL.radial_jacobian(phi)), rel=1e-12)


def test_identify_sweeps_each_pose_once_reports_progress_and_uses_the_chosen_estimator():
    settings = SweepSettings()
    swept = []
    sweep = simulated_sweep(PlantParameters(), settings)

    def run(r, dphi):
        swept.append(r)
        return sweep(r, dphi)

    calls = []
    ident = identify(MODEL, run, settings, poses=(0.22, 0.58), fig4_poses=(0.58, 0.4),
                     estimator='eq6', progress=lambda i, n, r: calls.append((i, n, r)))
    assert swept == [0.22, 0.58, 0.4]
    assert calls == [(0, 3, 0.22), (1, 3, 0.58), (2, 3, 0.4)]
    assert ident.estimator == 'eq6'
    assert (ident.radial_stiffness, ident.radial_damping) == (ident.eq6_stiffness,
                                                              ident.eq6_damping)
    assert [row['r'] for row in ident.fig4] == [0.58, 0.4]
    assert [row['identification_pose'] for row in ident.fig4] == [True, False]


def test_averaged_sweeps_are_cut_into_one_segment_per_sweep():
    """averages=2 runs the chirp twice; H1 takes one segment per sweep, so the FRF's bins are
    1 / (duration + settle) apart, and accelerometer noise lowers the coherence."""
    settings = SweepSettings(averages=2)
    plant = PlantParameters(accel_noise=0.05, seed=1)
    pose = identify_pose(MODEL, 0.4, simulated_sweep(plant, settings), settings)
    np.testing.assert_allclose(np.diff(pose.frf.frequency), 1 / 22.5, rtol=1e-9)
    # measured: K_r -0.069 %, B_r -0.16 %; coherence down to 0.9952 between 3 and 20 Hz (a
    # single segment's coherence is 1 whatever the noise)
    np.testing.assert_allclose(pose.fit_stiffness, K_TABLE1, rtol=0.003)
    np.testing.assert_allclose(pose.fit_damping, B_TABLE1, rtol=0.006)
    in_band = (pose.frf.frequency > 3) & (pose.frf.frequency < 20)
    assert np.min(pose.frf.coherence[in_band]) < 0.999


def retainer_sweep(settings, r, garbage):
    """The command and an exact Eq. 9 retainer response (by FFT, MODEL's couplings) plus
    ``garbage(f)`` times the command in frequency: what a sensor shows that the model does not
    explain."""
    x = chirp_command(settings)
    f = np.fft.rfftfreq(x.size, settings.dt)
    g = eq9_response(f, float(MODEL.effective_inertia(r)), MODEL.radial_stiffness,
                     MODEL.radial_damping)
    return x, np.fft.irfft((g + garbage(f)) * np.fft.rfft(x), x.size)


def test_the_sweep_analysis_looks_only_inside_the_swept_band():
    """The peak and the fit keep to 1.5 f_start .. 0.9 f_stop (the tapered ends of the chirp
    are left out): a response that is wrong outside 6 .. 13.5 Hz gives the exact K_r, B_r."""
    settings = SweepSettings(f_start=4.0, f_stop=15.0, response='retainer')
    x, y = retainer_sweep(settings, 0.4, lambda f: np.where((f < 5.95) | (f > 13.55), 5.0, 0))
    pose = analyse_sweep(MODEL, 0.4, x, y, 1.0, settings)
    np.testing.assert_allclose([pose.fit_stiffness, pose.fit_damping],
                               [MODEL.radial_stiffness, MODEL.radial_damping], rtol=1e-6)
    m_r = float(MODEL.effective_inertia(0.4))
    f_pk = float(predicted_resonance(m_r, MODEL.radial_stiffness, MODEL.radial_damping))
    assert pose.peak_frequency == pytest.approx(f_pk, rel=1e-4)


def test_the_peak_and_the_fit_keep_to_their_bands_around_the_resonance():
    """With the default wide sweep the peak is sought in 0.3 .. 3 times the model's natural
    frequency and Eq. 9 fitted over 0.4 .. 2.5 times the peak's: wrong outside those, right
    inside, the estimates are the exact ones."""
    settings = SweepSettings(response='retainer')
    m_r = float(MODEL.effective_inertia(0.4))
    f_n = np.sqrt(MODEL.radial_stiffness / m_r) / (2 * np.pi)
    f_pk = float(predicted_resonance(m_r, MODEL.radial_stiffness, MODEL.radial_damping))

    def garbage(f):
        outside_peak_band = (f < 0.3 * f_n * 0.99) | (f > 3.0 * f_n * 1.01)
        outside_fit_band = (f < 0.4 * f_pk * 0.99) | (f > 2.5 * f_pk * 1.01)
        return np.where(outside_peak_band, 100.0, np.where(outside_fit_band, 0.5, 0.0))

    x, y = retainer_sweep(settings, 0.4, garbage)
    pose = analyse_sweep(MODEL, 0.4, x, y, 1.0, settings)
    np.testing.assert_allclose([pose.fit_stiffness, pose.fit_damping],
                               [MODEL.radial_stiffness, MODEL.radial_damping], rtol=1e-6)
    # the peak of the exact response, refined between bins 1 / 22.5 s apart (measured: 1.5e-5
    # low; Eq. 6 then within 2.9e-5 of eq6_bias); a fit band 2 % wider moves K_r by 4e-4
    assert pose.peak_frequency == pytest.approx(f_pk, rel=1e-4)
    k_bias, b_bias = eq6_bias(m_r, MODEL.radial_stiffness, MODEL.radial_damping)
    assert pose.eq6_stiffness / MODEL.radial_stiffness - 1 == pytest.approx(k_bias, abs=1e-4)
    assert pose.eq6_damping / MODEL.radial_damping - 1 == pytest.approx(b_bias, abs=1e-4)
    assert (pose.r, pose.m_r) == (0.4, m_r)
    peak_magnitude = abs(eq9_response(f_pk, m_r, MODEL.radial_stiffness, MODEL.radial_damping))
    assert pose.peak_magnitude == pytest.approx(peak_magnitude, rel=1e-4)


def test_identify_pose_fits_over_the_band_it_is_given():
    """A response wrong between 2 and 2.5 times the resonance: the default fit band (0.4 .. 2.5
    f_pk) takes it in, a band to 1.8 f_pk leaves it out and gives the exact K_r, B_r."""
    settings = SweepSettings(response='retainer')
    m_r = float(MODEL.effective_inertia(0.4))
    f_pk = float(predicted_resonance(m_r, MODEL.radial_stiffness, MODEL.radial_damping))
    x, y = retainer_sweep(settings, 0.4,
                          lambda f: np.where((f > 2.0 * f_pk) & (f < 2.45 * f_pk), 0.5, 0))
    exact = [MODEL.radial_stiffness, MODEL.radial_damping]
    narrow = identify_pose(MODEL, 0.4, lambda r, dphi: (y, 1.0), settings, (0.4, 1.8))
    np.testing.assert_allclose([narrow.fit_stiffness, narrow.fit_damping], exact, rtol=1e-6)
    default = identify_pose(MODEL, 0.4, lambda r, dphi: (y, 1.0), settings)
    assert abs(default.fit_stiffness / MODEL.radial_stiffness - 1) > 1e-4


def test_a_sweep_from_a_higher_frequency_is_fitted_from_1_5_times_its_start():
    """f_start = 4 Hz: the fit takes 6 .. 13.5 Hz around the 7.3 Hz resonance and gives Table
    1's couplings; from 10 Hz (above the peak) it would be 0.4 % high on K_r, 1 % low on B_r."""
    settings = SweepSettings(f_start=4.0, f_stop=15.0)
    pose = identify_pose(MODEL, 0.4, simulated_sweep(PlantParameters(), settings), settings)
    # measured: K_r -0.046 %, B_r -0.13 %
    np.testing.assert_allclose(pose.fit_stiffness, K_TABLE1, rtol=FIT_K_RTOL)
    np.testing.assert_allclose(pose.fit_damping, B_TABLE1, rtol=FIT_B_RTOL)
