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

"""Input shapers (zv, zvd, ei) against an independently integrated second-order mode."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from frogleg_ros.analysis.settling import settle_time
from frogleg_ros.analysis.simulated_experiment import make_plant, run_move
from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.compensation.input_shaping import (design, EI_TOLERANCE, residual_vibration,
                                                    scheduled_shaper, shape_samples,
                                                    shaped_channels, SHAPERS)
from frogleg_ros.core.model import FrogLegModel

MODEL = FrogLegModel(radial_stiffness=152.94, radial_damping=1.118)
F, ZETA = 8.0, 0.18


@pytest.mark.parametrize('kind', SHAPERS)
def test_impulses_sum_to_one_are_positive_and_ordered(kind):
    s = design(kind, F, ZETA)
    assert sum(s.amplitudes) == pytest.approx(1.0, abs=1e-15)
    assert all(a > 0 for a in s.amplitudes)
    assert s.times[0] == 0.0 and all(np.diff(s.times) > 0)
    t_d = 1.0 / (F * math.sqrt(1 - ZETA ** 2))
    assert s.duration == pytest.approx(t_d / 2 if kind == 'zv' else t_d, rel=1e-12)


def test_undamped_shapers_are_the_textbook_ones():
    assert design('zv', F, 0.0).amplitudes == pytest.approx((0.5, 0.5))
    assert design('zvd', F, 0.0).amplitudes == pytest.approx((0.25, 0.5, 0.25))
    v = EI_TOLERANCE
    assert design('ei', F, 0.0).amplitudes == pytest.approx(((1 + v) / 4, (1 - v) / 2,
                                                             (1 + v) / 4))


def _mode_residual(shaper, f_mode, zeta):
    """Amplitude of the residual oscillation after the last impulse, shaped / unshaped, of a
    step through w^2 / (s^2 + 2 zeta w s + w^2), integrated by scipy (not the formula)."""
    w = 2 * math.pi * f_mode
    sigma, wd = zeta * w, w * math.sqrt(1 - zeta ** 2)

    def run(times, amps):
        def rhs(t, x):
            u = sum(a for ti, a in zip(times, amps) if t >= ti)
            return [x[1], w * w * (u - x[0]) - 2 * zeta * w * x[1]]
        t_n = times[-1]
        t = np.linspace(t_n, t_n + 0.3, 600)
        x = [0.0, 0.0]
        edges = list(times) + [t[0]]
        for a, b in zip(edges[:-1], edges[1:]):        # integrate piece by piece (no jumps)
            if b > a:
                x = solve_ivp(rhs, (a, b), x, rtol=1e-11, atol=1e-13,
                              t_eval=None).y[:, -1]
        y = solve_ivp(rhs, (t[0], t[-1]), x, t_eval=t, rtol=1e-11, atol=1e-13).y[0] - 1.0
        # e^(-sigma (t - t_n)) (a cos wd t + b sin wd t), least squares: the amplitude at t_n
        basis = np.exp(-sigma * (t - t_n))[:, None] * np.column_stack([np.cos(wd * t),
                                                                       np.sin(wd * t)])
        return np.hypot(*np.linalg.lstsq(basis, y, rcond=None)[0])
    return run(shaper.times, shaper.amplitudes) / run((0.0,), (1.0,))


@pytest.mark.parametrize('kind', SHAPERS)
@pytest.mark.parametrize('f_mode', [F, 0.85 * F, 1.2 * F])
def test_residual_vibration_matches_an_integrated_mode(kind, f_mode):
    s = design(kind, F, ZETA)
    assert _mode_residual(s, f_mode, ZETA) == pytest.approx(
        float(residual_vibration(s, f_mode)), rel=1e-4, abs=1e-7)


def test_zv_and_zvd_cancel_the_design_mode_and_ei_leaves_its_tolerance():
    for kind in ('zv', 'zvd'):
        assert _mode_residual(design(kind, F, ZETA), F, ZETA) < 1e-6
    assert float(residual_vibration(design('ei', F, ZETA), F)) == pytest.approx(EI_TOLERANCE,
                                                                                rel=1e-12)


def test_robustness_grows_from_zv_to_zvd_and_ei():
    off = np.array([0.8 * F, 1.2 * F])
    zv, zvd, ei = (residual_vibration(design(k, F, ZETA), off) for k in SHAPERS)
    assert np.all(zvd < zv) and np.all(ei < zvd)
    # the ZVD's slope at the design frequency is zero
    s = design('zvd', F, ZETA)
    h = 1e-4 * F
    slope = (residual_vibration(s, F + h) - residual_vibration(s, F - h)) / (2 * h)
    assert abs(slope) < 1e-6


def test_shaper_is_scheduled_at_the_goal_pose():
    for r in (0.22, 0.40, 0.58):
        s = scheduled_shaper(MODEL, 'zv', r)
        assert s.frequency == pytest.approx(MODEL.natural_frequency(r), rel=1e-12)
        assert s.damping_ratio == pytest.approx(MODEL.damping_ratio(r), rel=1e-12)
        t = scheduled_shaper(MODEL, 'zv', r, 'theta')
        assert t.frequency == pytest.approx(MODEL.theta_natural_frequency(r), rel=1e-12)
    with pytest.raises(ValueError, match='channel'):
        scheduled_shaper(MODEL, 'zv', 0.4, 'z')


def test_bad_designs_and_short_tails_are_refused():
    with pytest.raises(ValueError, match='unknown'):
        design('zvdd', F, ZETA)
    with pytest.raises(ValueError, match='frequency'):
        design('zv', 0.0, ZETA)
    with pytest.raises(ValueError, match='damping ratio'):
        design('zv', F, 1.2)
    x = np.concatenate([np.linspace(0, 1, 100), np.ones(10)])
    with pytest.raises(ValueError, match='settle tail'):
        shape_samples(x, 0.001, design('zv', F, ZETA))


def test_shaped_samples_are_the_sum_of_delayed_copies():
    dt = 0.001
    x = np.concatenate([np.zeros(5), np.linspace(0, 1, 200), np.ones(300)])
    s = design('zvd', F, ZETA)
    y = shape_samples(x, dt, s)
    assert y[0] == 0 and y[-1] == pytest.approx(1.0, abs=1e-15)
    k = int(round(0.15 / dt))
    t = k * dt
    assert y[k] == pytest.approx(sum(a * np.interp(t - ti, np.arange(x.size) * dt, x)
                                     for ti, a in zip(s.times, s.amplitudes)))


def test_zv_on_the_ideal_plant_settles_after_its_delay_and_beats_none():
    plant = make_plant('ideal', MODEL)
    zv = run_move(plant, FeedforwardController(MODEL, 'zv'), 0.22, 0.58)
    none = run_move(plant, FeedforwardController(MODEL, 'none'), 0.22, 0.58)
    assert zv.delay == pytest.approx(scheduled_shaper(MODEL, 'zv', 0.58).duration)
    assert none.delay == 0.0
    # after the shaped command has arrived the mode it was designed for is gone
    late = zv.t >= zv.motion_end + zv.delay + 0.05
    late_none = none.t >= none.motion_end + 0.05
    assert np.max(np.abs(zv.error[late])) < 0.1 * np.max(np.abs(none.error[late_none]))
    assert zv.settle is not None and none.settle is not None and zv.settle < none.settle
    assert settle_time(zv.t, zv.error + 0.58, 0.58, zv.motion_end) is not None


@pytest.mark.parametrize('kind', SHAPERS)
@pytest.mark.parametrize('start, goal', [((0.22, 0.0), (0.58, 0.0)), ((0.3, 0.0), (0.3, 1.0))])
def test_command_points_reproduce_the_shaped_samples(kind, start, goal):
    # the compensator node's points (quintic interpolation) against Compensator.command
    from frogleg_ros.compensation.feedforward import (command_points, compensator_settings,
                                                      sample_reference)
    from frogleg_ros.planning.reference import plan_goal, reference_points
    from frogleg_ros.core.interpolation import interpolate
    ref = reference_points(plan_goal(start, goal)[-1], 0.5)
    spec, settings = compensator_settings(MODEL, kind, 0.4, 5, 0.02, 'zoh', 0.001)
    cmd = command_points(MODEL, ref, spec, settings, 0.001)
    t, r, theta = sample_reference(ref, 0.001)
    want = FeedforwardController(MODEL, kind).command(r, theta)
    got = interpolate(cmd.t, cmd.p, cmd.v, cmd.a, t_query=t)[0]
    assert np.max(np.abs(got - want)) < 1e-6       # rad; the samples interpolate linearly
    np.testing.assert_allclose(cmd.p[-1], want[-1], atol=1e-12)
    assert np.all(cmd.v[-1] == 0) and np.all(np.diff(cmd.t) > 0)


def test_each_design_bound_is_refused_on_its_edge_with_what_to_do():
    assert design('zv', 0.5, ZETA).frequency == 0.5           # any frequency above 0 Hz
    with pytest.raises(ValueError, match=r'^shaper damping ratio = 1\.0 must be in \[0, 1\) '
                       r'\(an over-damped mode does not ring\)$'):
        design('zv', F, 1.0)
    assert design('ei', F, ZETA, tolerance=0.99).kind == 'ei'
    for tolerance in (0.0, 1.0, 1.5):
        with pytest.raises(ValueError, match=r'^EI tolerance = .* must be in \(0, 1\), e\.g\. '
                           r'0\.05$'):
            design('ei', F, ZETA, tolerance=tolerance)


@pytest.mark.parametrize('kind', SHAPERS)
def test_a_design_keeps_its_kind(kind):
    assert design(kind, F, ZETA).kind == kind


def test_residual_vibration_over_frequencies_is_each_frequencys_own():
    s = design('zv', F, ZETA)
    f = np.array([0.7 * F, F, 1.3 * F])
    np.testing.assert_allclose(residual_vibration(s, f),
                               [float(residual_vibration(s, x)) for x in f], rtol=1e-12)


def test_residual_vibration_on_a_mode_damped_unlike_the_design():
    s = design('zv', F, 0.0)
    assert float(residual_vibration(s, F)) < 1e-12
    # the undamped design on a damped mode leaves what the integrated mode leaves
    assert float(residual_vibration(s, F, ZETA)) == pytest.approx(_mode_residual(s, F, ZETA),
                                                                  rel=1e-4)
    assert float(residual_vibration(s, F, ZETA)) > 0.05


def test_the_reference_must_rest_for_exactly_the_shapers_delay_at_its_end():
    dt = 0.001
    s = design('zv', 10.0, 0.0)                     # 0.05 s: exactly 50 samples
    lag = 50
    moving = np.linspace(0.0, 1.0, 20)
    # x[n - 1 - lag:] at rest: the last moving sample is lag + 1 samples before the end
    enough = np.concatenate([moving, np.ones(lag)])
    assert shape_samples(enough, dt, s)[-1] == pytest.approx(1.0, abs=1e-15)
    short = np.concatenate([moving, np.ones(lag - 1)])
    with pytest.raises(ValueError, match='settle tail'):
        shape_samples(short, dt, s)
    with pytest.raises(ValueError, match='settle tail'):
        shape_samples(np.ones(lag), dt, s)          # at rest but shorter than the delay


def test_a_still_channel_is_not_shaped_even_when_shorter_than_its_shaper():
    # at r = 0.58 the theta mode's ZVD (0.140 s) outlasts the r mode's (0.121 s)
    dt, n = 0.001, 130
    phi = np.concatenate([np.linspace(0.0, 0.01, 5), np.full(n - 5, 0.01)])
    theta = np.full(n, 0.3)
    shaped_phi, shaped_theta = shaped_channels(MODEL, 'zvd', phi, theta, 0.58, dt)
    assert np.array_equal(shaped_theta, theta)
    np.testing.assert_allclose(shaped_phi, shape_samples(
        phi, dt, scheduled_shaper(MODEL, 'zvd', 0.58)), rtol=0, atol=0)
