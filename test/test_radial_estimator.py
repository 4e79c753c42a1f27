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

"""The estimator of K_r, B_r and the payload on the noisy simulated robot, and adaptation."""

from dataclasses import replace
import functools
import math
import re

import numpy as np
import pytest

from frogleg_ros.analysis.scoring import PAPER_MOVES
from frogleg_ros.analysis.simulated_experiment import run_adaptive, run_move_measured
from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.estimation.estimation_rules import estimate_refusal
from frogleg_ros.estimation.radial_estimator import (DEFAULT_CUTOFF, move_regression,
                                                     RadialEstimator)
from frogleg_ros.estimation.samples import Estimate, MoveSamples
from frogleg_ros.execution.simulated_robot import PlantParameters

MODEL = FrogLegModel()          # the controller's model: K_r 153, B_r 1.12, no payload
NOISE = {'angle_noise': 5e-6, 'accel_noise': 0.05}
CASES = {'K_r -10 %': (0.9, 0.0), 'K_r +10 %': (1.1, 0.0), '128 g wafer': (1.0, 0.128)}


def plant_for(case: str) -> PlantParameters:
    scale, payload = CASES[case]
    d = MODEL.description
    return PlantParameters(description=d.replace(payload_mass=payload),
                           stiffness=(d.coupling_stiffness * scale,) * 2, **NOISE)


@functools.lru_cache(maxsize=None)
def _measured(plant, start, goal, controller, seed):
    """A simulated move's measurements (no estimation code runs here), each simulated once:
    several tests estimate from the same moves."""
    comp = FeedforwardController(MODEL, controller, None, plant.dt)
    return run_move_measured(replace(plant, seed=seed), comp, start, goal)[1]


def move_samples(plant, start, goal, controller='ltv', seed=0):
    return MoveSamples.from_measurements(_measured(plant, start, goal, controller, seed),
                                         plant.dt)


@pytest.mark.parametrize('case', list(CASES))
def test_three_paper_moves_give_k_r_within_half_a_percent_b_r_5_percent_payload_5_g(case):
    plant = plant_for(case)
    est = RadialEstimator(MODEL)
    for i, (a, b) in enumerate(PAPER_MOVES[:3]):
        e = est.update(move_samples(plant, a, b, seed=i))
    truth = plant.model
    assert e.moves == 3 and e.separable, e.excitation
    np.testing.assert_allclose(e.radial_stiffness, truth.radial_stiffness, rtol=0.005)
    np.testing.assert_allclose(e.radial_damping, truth.radial_damping, rtol=0.05)
    np.testing.assert_allclose(e.payload_mass, plant.description.payload_mass, atol=0.005)
    # the stated standard deviations cover the error (a few sigma) and are not absurdly large
    assert abs(e.radial_stiffness - truth.radial_stiffness) < 5 * e.stiffness_std
    assert 0 < e.stiffness_std < 0.002 * truth.radial_stiffness
    assert 0 < e.payload_std < 0.002


def test_without_the_accelerometer_least_squares_is_still_within_half_a_percent():
    plant = plant_for('K_r +10 %')
    est = RadialEstimator(MODEL, accelerometer=False)
    for i, (a, b) in enumerate(PAPER_MOVES[:3]):
        e = est.update(move_samples(plant, a, b, seed=i))
    np.testing.assert_allclose(e.radial_stiffness, plant.model.radial_stiffness, rtol=0.005)
    np.testing.assert_allclose(e.payload_mass, 0.0, atol=0.005)


@pytest.mark.parametrize('start, goal', [(0.39, 0.41), (0.35, 0.45)])
def test_a_short_move_near_one_pose_does_not_separate_k_r_from_the_payload_and_says_so(
        start, goal):
    est = RadialEstimator(MODEL)
    e = est.update(move_samples(plant_for('128 g wafer'), start, goal))
    assert not e.separable
    assert e.excitation.endswith(f': K_r and the payload are not separable (correlation '
                                 f'{e.correlation:+.5f}, 0.9995 or more): the moves fix only '
                                 'the natural frequency sqrt(K_r / M_r); move over a longer '
                                 'range of poses')
    assert abs(e.correlation) > 0.9995
    # what it does not know it does not pretend to know: the payload's std is huge
    assert e.payload_std > 0.05
    # and the rules do not let it replace the model in use, saying why
    assert 'not separable' in estimate_refusal(e, (153.0, 1.12, 0.0))


def _after_three_empty_moves():
    """An estimator after three of Table 2's moves of the empty arm (K_r -10 %), that arm and
    the same arm carrying a 128 g wafer."""
    est = RadialEstimator(MODEL)
    empty = plant_for('K_r -10 %')
    wafer = replace(empty, description=plant_for('128 g wafer').description)
    for i, (a, b) in enumerate(PAPER_MOVES[:3]):
        est.update(move_samples(empty, a, b, seed=i))
    return est, empty, wafer


def test_a_payload_picked_up_is_a_change_the_estimate_restarts_from():
    est, empty, wafer = _after_three_empty_moves()
    assert abs(est.estimate.payload_mass) < 0.005
    assert est.changes == 0
    for i, (a, b) in enumerate(PAPER_MOVES[:2]):
        e = est.update(move_samples(wafer, a, b, seed=10 + i))
        assert est.changes == 1 and e.moves == i + 1
        np.testing.assert_allclose(e.payload_mass, 0.128, atol=0.005)
        np.testing.assert_allclose(e.radial_stiffness, 137.7, rtol=0.005)
    assert 'since the arm changed' in e.excitation
    est.reset()
    assert est.estimate is None


def test_update_refuses_a_move_with_a_gap_with_the_rules_reason():
    s = move_samples(plant_for('K_r -10 %'), 0.22, 0.40)
    keep = np.r_[0:500, 510:len(s)]
    gap = MoveSamples(s.t_ns[keep], s.motor[keep], s.retainer[keep], s.accel_radial[keep],
                      s.dt)
    est = RadialEstimator(MODEL)
    with pytest.raises(ValueError, match='gap'):
        est.update(gap)
    assert est.estimate is None


def test_move_samples_checks_shapes_and_stamps():
    t = np.arange(10, dtype=np.int64) * 1_000_000
    ok = np.zeros((10, 2))
    with pytest.raises(ValueError, match=r'motor must have shape \(10, 2\)'):
        MoveSamples(t, np.zeros((9, 2)), ok, None, 0.001)
    with pytest.raises(ValueError, match='integer nanoseconds'):
        MoveSamples(t * 1e-9, ok, ok, None, 0.001)
    with pytest.raises(ValueError, match=r'accel_radial must have shape \(10,\)'):
        MoveSamples(t, ok, ok, np.zeros(3), 0.001)
    with pytest.raises(ValueError, match='control period'):
        MoveSamples(t, ok, ok, None, 0.0)
    with pytest.raises(ValueError, match='forgetting'):
        RadialEstimator(MODEL, forgetting=0.0)


@pytest.mark.parametrize('case', list(CASES))
def test_adaptation_after_three_paper_moves_brings_ltv_coriolis_to_2_um_and_ltv_to_3_um(case):
    plant = plant_for(case)
    sequence = list(PAPER_MOVES[:3]) + list(PAPER_MOVES)
    averages = {}
    for controller in ('ltv_coriolis', 'ltv'):
        rows = run_adaptive(MODEL, plant, sequence, controller)
        assert all(r.refusal is None for r in rows), [r.refusal for r in rows]
        averages[controller] = np.mean([r.result.rms for r in rows[3:]]) * 1e6
    assert averages['ltv_coriolis'] <= 2.0
    assert averages['ltv'] <= 3.0


@pytest.mark.parametrize('fault, words', [
    (lambda r: r + [1e-3, 0.0], "outside the robot's range"),         # retainer_1 offset
    (lambda r: np.vstack([r[:1], r[:1], r[:-2]]), "outside the robot's range"),   # 2 ms late
])
def test_a_retainer_sensor_fault_after_good_moves_is_refused_and_restarts_the_estimate(
        fault, words):
    plant = plant_for('K_r -10 %')
    est = RadialEstimator(MODEL)
    for i, (a, b) in enumerate(PAPER_MOVES[:2]):
        good = est.update(move_samples(plant, a, b, seed=i))
    s = move_samples(plant, 0.22, 0.58, seed=5)
    bad = est.update(MoveSamples(s.t_ns, s.motor, fault(s.retainer), s.accel_radial, s.dt))
    assert est.changes == 1                 # it does not fit the estimate so far at all
    reason = estimate_refusal(bad, good.values)
    assert reason is not None and words in reason, reason


@pytest.mark.slow
@pytest.mark.parametrize('case', ['K_r +10 %', '128 g wafer'])
def test_the_stated_standard_deviations_are_the_scatter_over_noise_draws(case):
    plant = plant_for(case)
    z_k, z_m = [], []
    for seed in range(12):
        e = RadialEstimator(MODEL).update(move_samples(plant, 0.22, 0.58, seed=100 + seed))
        z_k.append((e.radial_stiffness - plant.model.radial_stiffness) / e.stiffness_std)
        z_m.append((e.payload_mass - plant.description.payload_mass) / e.payload_std)
    # errors in units of their own std: about 1 if the std is honest (12 draws: 0.6-1.6)
    assert 0.5 < np.sqrt(np.mean(np.square(z_k))) < 2.0
    assert 0.5 < np.sqrt(np.mean(np.square(z_m))) < 2.0
    assert abs(np.mean(z_k)) < 1.0          # no bias beyond the scatter


@functools.lru_cache(maxsize=None)
def _theta_move(offset_y=0.0, forearm_mass=0.15):
    """A noiseless theta move 0 -> 1.5 rad at r = 0.5 m of a robot carrying 128 g (its centre
    ``offset_y`` [m] off the blade's axis), and that robot (K_r and B_r its couplings')."""
    from frogleg_ros.execution.simulated_robot import SimulatedRobot
    from frogleg_ros.planning.trajectory import ANGULAR_LIMITS, plan_move, sample
    d = MODEL.description.replace(payload_mass=0.128, payload_offset_y=offset_y,
                                  forearm_mass=forearm_mass)
    plant = PlantParameters(description=d)
    traj = sample(plan_move(0.0, 1.5, ANGULAR_LIMITS), plant.dt, 0.3)
    motor = FeedforwardController(MODEL, 'ltv', dt=plant.dt).command(
        np.full(traj.t.size, 0.5), traj.position)
    meas = SimulatedRobot(plant, r=0.5).run(motor[1:])
    return plant, MoveSamples.from_measurements(meas, plant.dt)


@pytest.fixture(scope='module')
def theta_move():
    return _theta_move()


@pytest.mark.parametrize('offset_y, forearm_mass', [(0.0, 0.15), (0.05, 0.25)])
def test_the_regression_of_a_theta_move_holds_with_the_robots_own_values(offset_y,
                                                                         forearm_mass):
    # the radial row with the centrifugal term of theta' and the payload's mass: residual
    # measured 2e-6 N m against a right-hand side of 0.03 N m; a payload off the blade's axis
    # couples theta'' into the radial row (M_rt), which the row carries; and the row is the
    # given robot's (heavier forearms than the default's)
    plant, s = _theta_move(offset_y, forearm_mass)
    a, y, z, phi = move_regression(FrogLegModel(plant.description), s)
    x = np.array([plant.model.radial_stiffness, plant.model.radial_damping, 0.128])
    assert np.sqrt(np.mean((a @ x - y) ** 2)) < 1e-3 * np.sqrt(np.mean(y ** 2))
    assert a.shape == z.shape == (len(s) - 40, 3) and phi.shape == y.shape
    # the accelerometer is the payload column's instrument by default
    assert not np.array_equal(z[:, 2], a[:, 2])
    np.testing.assert_allclose(z[:, 2], a[:, 2], rtol=0, atol=0.05 * np.max(np.abs(a[:, 2])))
    np.testing.assert_array_equal(move_regression(MODEL, s, accelerometer=False)[2],
                                  move_regression(MODEL, s, accelerometer=False)[0])


def test_the_regression_refuses_a_move_too_short_to_filter_and_a_cutoff_past_nyquist(
        theta_move):
    _, s = theta_move
    cut = MoveSamples(s.t_ns[:80], s.motor[:80], s.retainer[:80], s.accel_radial[:80], s.dt)
    assert move_regression(MODEL, cut)[0].shape == (40, 3)           # 4 x 20 edge samples
    short = MoveSamples(s.t_ns[:79], s.motor[:79], s.retainer[:79], None, s.dt)
    with pytest.raises(ValueError, match='^a move of 79 samples is too short to filter: give '
                       'at least 80$'):
        move_regression(MODEL, short)
    assert move_regression(MODEL, s, cutoff=499.0)[0].shape[0] == len(s) - 40
    for cutoff in (0.0, 500.0):
        with pytest.raises(ValueError, match=rf'^cutoff = {cutoff!r} Hz must be in \(0, 500\) '
                           r'Hz \(Nyquist at the 1 ms period\)$'):
            move_regression(MODEL, s, cutoff=cutoff)


@pytest.mark.parametrize('kwargs, text', [
    (dict(forgetting=1.5), r'^forgetting = 1\.5 must be in \(0, 1\] \(1: never forget, 0\.9: '
     r'about ten moves of memory\)$'),
    (dict(cutoff=0.0), r'^cutoff = 0\.0 Hz must be finite and > 0 \(25 Hz passes the '
     r'vibration\)$'),
    (dict(filter_order=2.5), r'^filter_order = 2\.5 must be an integer in \[1, 8\]$'),
    (dict(filter_order=0), r'^filter_order = 0 must be an integer in \[1, 8\]$'),
    (dict(filter_order=9), r'^filter_order = 9 must be an integer in \[1, 8\]$'),
    (dict(max_correlation=0.0), r'^max_correlation = 0\.0 must be in \(0, 1\)$'),
    (dict(max_correlation=1.0), r'^max_correlation = 1\.0 must be in \(0, 1\)$'),
    (dict(change_ratio=1.0), r'^change_ratio = 1\.0 must be finite and > 1$'),
    (dict(change_ratio=math.nan), r'^change_ratio = nan must be finite and > 1$'),
])
def test_each_estimator_setting_is_refused_outside_its_range_with_it(kwargs, text):
    with pytest.raises(ValueError, match=text):
        RadialEstimator(MODEL, **kwargs)


def test_the_settings_edges_are_accepted():
    est = RadialEstimator(MODEL, forgetting=1.0, filter_order=1, change_ratio=1.5)
    assert (est.forgetting, est.filter_order, est.change_ratio) == (1.0, 1, 1.5)
    assert RadialEstimator(MODEL, filter_order=8).filter_order == 8
    assert RadialEstimator(MODEL).max_gap == 1.5


def test_the_estimators_gap_bound_is_its_own_max_gap():
    s = move_samples(plant_for('K_r -10 %'), 0.22, 0.40)
    keep = np.r_[0:500, 502:len(s)]                # a gap of 3 periods
    gap = MoveSamples(s.t_ns[keep], s.motor[keep], s.retainer[keep], s.accel_radial[keep],
                      s.dt)
    assert RadialEstimator(MODEL, max_gap=3.5).update(gap).moves == 1


def test_a_strong_correlation_of_either_sign_is_not_separable():
    # the same short move with the payload's sign flipped in the normal equations (rho -> -rho)
    est = RadialEstimator(MODEL)
    e = est.update(move_samples(plant_for('128 g wafer'), 0.39, 0.41))
    assert e.correlation > 0.9995 and not e.separable
    flip = np.diag([1.0, 1.0, -1.0])
    est._s_za = flip @ est._s_za @ flip
    est._s_zy = flip @ est._s_zy
    est._s_zz = flip @ est._s_zz @ flip
    flipped = est._solve()
    assert flipped.correlation == pytest.approx(-e.correlation, abs=1e-12)
    assert not flipped.separable and 'not separable' in flipped.excitation


def test_the_rows_do_not_depend_on_how_long_the_rest_around_a_move_was_recorded():
    # the filter is padded with the rest before and after the move: 300 more samples of that
    # rest recorded on each side leave the move's rows as they are
    s = move_samples(plant_for('K_r +10 %'), *PAPER_MOVES[0], seed=0)
    n, extra = len(s), 300

    def rest(x):
        return np.concatenate([np.repeat(x[:1], extra, axis=0), x,
                               np.repeat(x[-1:], extra, axis=0)])
    longer = MoveSamples(np.arange(n + 2 * extra, dtype=np.int64) * 1_000_000, rest(s.motor),
                         rest(s.retainer), rest(s.accel_radial), s.dt)
    for short, long in zip(move_regression(MODEL, s), move_regression(MODEL, longer)):
        long = long[extra:extra + n - 40]
        np.testing.assert_allclose(short, long, rtol=0, atol=1e-6 * np.max(np.abs(long)))


def test_a_moves_estimate_and_standard_deviations_are_its_weighted_iv_sandwich():
    # the module docstring's recipe computed here from the move's rows: this move's own least
    # squares residual, its variance over n - 3 degrees of freedom times its integrated
    # correlation time (Bartlett weights up to 4 / (cutoff dt) lags), and the IV sandwich
    s = move_samples(plant_for('K_r +10 %'), *PAPER_MOVES[0], seed=0)
    a, y, z, _ = move_regression(MODEL, s)
    residual = y - a @ np.linalg.lstsq(a, y, rcond=None)[0]
    r = residual - residual.mean()
    max_lag = round(4.0 / (DEFAULT_CUTOFF * s.dt))
    lags = np.arange(1, max_lag + 1)
    autocorrelation = np.correlate(r, r, 'full')[r.size:r.size + max_lag] / (r @ r)
    tau = 1.0 + 2.0 * np.sum((1.0 - lags / (max_lag + 1.0)) * autocorrelation)
    assert 1.0 < tau < 2.0                                # measured 1.53 on this move
    variance = residual @ residual / (residual.size - 3) * tau
    inv = np.linalg.inv(z.T @ a / variance)
    cov = inv @ (z.T @ z / variance) @ inv.T
    e = RadialEstimator(MODEL).update(s)
    np.testing.assert_allclose(e.values, inv @ (z.T @ y) / variance, rtol=1e-9)
    np.testing.assert_allclose(e.stds, np.sqrt(np.diag(cov)), rtol=1e-9)
    assert e.correlation == pytest.approx(cov[0, 2] / np.sqrt(cov[0, 0] * cov[2, 2]), rel=1e-9)


def test_the_same_move_twice_keeps_the_estimate_and_shrinks_the_stds_as_the_forgetting_says():
    # sums (1 + lam) S_za and (1 + lam^2) S_zz: the sandwich shrinks by sqrt(1 + lam^2) / (1 + lam)
    s = move_samples(plant_for('K_r +10 %'), *PAPER_MOVES[0], seed=0)
    for lam in (0.9, 0.5):
        est = RadialEstimator(MODEL, forgetting=lam)
        once = est.update(s)
        twice = est.update(s)
        assert est.changes == 0 and twice.moves == 2
        np.testing.assert_allclose(twice.values, once.values, rtol=1e-9)
        np.testing.assert_allclose(twice.stds, np.multiply(once.stds,
                                                           math.sqrt(1 + lam ** 2) / (1 + lam)),
                                   rtol=1e-9)


def test_without_the_accelerometer_setting_the_estimate_is_that_of_a_move_without_one():
    s = move_samples(plant_for('K_r +10 %'), *PAPER_MOVES[0], seed=0)
    bare = MoveSamples(s.t_ns, s.motor, s.retainer, None, s.dt)
    off = RadialEstimator(MODEL, accelerometer=False).update(s)
    assert off == RadialEstimator(MODEL).update(bare)
    assert off.values != RadialEstimator(MODEL).update(s).values


def test_the_excitation_names_the_moves_and_the_range_of_poses_they_span():
    s = move_samples(plant_for('K_r +10 %'), *PAPER_MOVES[0], seed=0)
    phi = move_regression(MODEL, s)[3]
    r = sorted(MODEL.radial_position(p) * 1e3 for p in (phi.min(), phi.max()))
    est = RadialEstimator(MODEL)
    assert math.isnan(est.last_change_ratio)
    e = est.update(s)
    assert e.excitation == (f'1 move(s) over r = {r[0]:.0f}-{r[1]:.0f} mm (phi span '
                            f'{math.degrees(phi.max() - phi.min()):.1f} deg): K_r and the payload '
                            f'separated (their correlation {e.correlation:+.4f})')
    assert math.isnan(est.last_change_ratio)         # nothing before it to compare with


def test_a_restart_after_a_change_forgets_everything_before_it():
    # a wafer picked up and put down again: two changes, each estimate from its own moves only
    est, empty, wafer = _after_three_empty_moves()
    picked = move_samples(wafer, *PAPER_MOVES[0], seed=10)
    e = est.update(picked)
    assert est.changes == 1 and est.last_change_ratio > est.change_ratio
    alone = RadialEstimator(MODEL).update(picked)
    assert (e.values, e.stds, e.moves) == (alone.values, alone.stds, 1)
    assert e.excitation == alone.excitation.replace(
        '1 move(s)', '1 move(s) since the arm changed (1 change(s) detected)')
    put_down = move_samples(empty, *PAPER_MOVES[0], seed=0)
    e = est.update(put_down)
    assert est.changes == 2
    assert e.values == RadialEstimator(MODEL).update(put_down).values


def test_an_estimator_without_information_says_so_and_gives_no_numbers():
    # the normal equations of no move are singular (a state update() cannot leave behind for
    # a move the rules accept, since the rules refuse a move without a radial command)
    e = RadialEstimator(MODEL)._solve()
    assert np.all(np.isnan(e.values)) and np.all(np.isnan(e.stds))
    assert e.moves == 0 and e.separable is False and e.correlation == 1.0
    assert e.excitation.endswith(': no information (the normal equations are singular); '
                                 'make a radial move')
    assert 'no information' in estimate_refusal(e, (153.0, 1.12, 0.0))


@pytest.fixture(scope='module')
def quiet_r_move():
    """A noiseless r move 0.22 -> 0.58 m of the model's own robot."""
    return move_samples(PlantParameters(description=MODEL.description), 0.22, 0.58)


def test_the_accelerometers_instrument_is_the_payload_column_in_an_r_move(quiet_r_move):
    # a = r''(phi) phi'^2 + r'(phi) phi'' - r theta'^2 solved for phi'': without noise the
    # instrument and the column agree to 1 % (measured 0.9 %, from the filtered derivatives)
    a, _, z, _ = move_regression(MODEL, quiet_r_move)
    np.testing.assert_allclose(z[:, 2], a[:, 2], rtol=0, atol=0.015 * np.max(np.abs(a[:, 2])))


def test_the_cutoff_and_the_filter_accept_any_positive_cutoff_below_nyquist(quiet_r_move):
    assert move_regression(MODEL, quiet_r_move, cutoff=1.0)[0].shape[0] == len(quiet_r_move) - 40
    assert RadialEstimator(MODEL, cutoff=1.0).cutoff == 1.0


def test_move_samples_say_exactly_what_is_wrong_with_their_shapes_stamps_and_period():
    t = np.arange(10, dtype=np.int64) * 1_000_000
    ok = np.zeros((10, 2))
    for stamps, got in ((t * 1e-9, '(10,) of float64'), (t.reshape(2, 5), '(2, 5) of int64')):
        with pytest.raises(ValueError, match=rf'^t_ns must be a 1-D array of integer '
                           rf'nanoseconds, got shape {re.escape(got)}; convert stamps with '
                           r'sec \* 10\*\*9 \+ nanosec$'):
            MoveSamples(stamps, ok, ok, None, 0.001)
    for name, args, got in (('motor', (np.zeros((9, 2)), ok), '(9, 2)'),
                            ('retainer', (ok, np.zeros((10, 3))), '(10, 3)')):
        with pytest.raises(ValueError, match=rf'^{name} must have shape \(10, 2\) \(one row per '
                           rf'stamp, joints {name}_1, {name}_2\), got {re.escape(got)}$'):
            MoveSamples(t, *args, None, 0.001)
    with pytest.raises(ValueError, match=r'^accel_radial must have shape \(10,\) \(one per '
                       r'stamp\) or be None, got \(10, 1\)$'):
        MoveSamples(t, ok, ok, np.zeros((10, 1)), 0.001)
    for dt in (0.0, -0.001, math.inf, math.nan, '0.001'):
        with pytest.raises(ValueError, match=rf'^dt = {re.escape(repr(dt))} s must be the '
                           'control period, finite and > 0$'):
            MoveSamples(t, ok, ok, None, dt)


def test_move_samples_hold_int64_stamps_and_float_angles_whatever_they_were_given():
    s = MoveSamples(np.arange(3, dtype=np.int32), [[0, 1]] * 3, [[1, 0]] * 3, [0, 1, 2], 0.001)
    assert s.t_ns.dtype == np.int64 and len(s) == 3
    for x in (s.motor, s.retainer, s.accel_radial):
        assert x.dtype == np.float64
    np.testing.assert_array_equal(s.motor, [[0.0, 1.0]] * 3)
    np.testing.assert_array_equal(s.accel_radial, [0.0, 1.0, 2.0])


def test_move_samples_from_a_simulated_run_keep_its_stamps_from_t0_and_the_accelerometer():
    meas = _measured(plant_for('K_r +10 %'), *PAPER_MOVES[0], 'ltv', 0)
    s = MoveSamples.from_measurements(meas, 0.001, t0_ns=5_000_000_000)
    np.testing.assert_array_equal(s.t_ns, 5_000_000_000 + np.round(meas.t * 1e9).astype(np.int64))
    np.testing.assert_array_equal(s.motor, meas.motor)
    np.testing.assert_array_equal(s.retainer, meas.retainer)
    np.testing.assert_array_equal(s.accel_radial, meas.accel_radial)
    assert s.dt == 0.001
    bare = MoveSamples.from_measurements(meas, 0.002, accelerometer=False)
    assert bare.accel_radial is None and bare.t_ns[0] == round(meas.t[0] * 1e9)
    assert bare.dt == 0.002


def test_an_estimates_values_and_stds_are_its_three_numbers_in_order():
    e = Estimate(150.0, 1.1, 0.1, 0.5, 0.01, 0.002, 3, True, 'words', 0.5)
    assert e.values == (150.0, 1.1, 0.1) and e.stds == (0.5, 0.01, 0.002)
    assert math.isnan(Estimate(1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1, True, '').correlation)
