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

import numpy as np
import pytest

from frogleg_ros.analysis.experiment import run_adaptive, run_move_measured
from frogleg_ros.analysis.scoring import PAPER_MOVES
from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.estimation.estimation_rules import estimate_refusal
from frogleg_ros.estimation.radial_estimator import move_regression, RadialEstimator
from frogleg_ros.estimation.samples import MoveSamples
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
    assert 'not separable' in e.excitation and 'natural frequency' in e.excitation
    assert abs(e.correlation) > 0.9995
    # what it does not know it does not pretend to know: the payload's std is huge
    assert e.payload_std > 0.05
    # and the rules do not let it replace the model in use, saying why
    assert 'not separable' in estimate_refusal(e, (153.0, 1.12, 0.0))


def test_a_payload_picked_up_is_a_change_the_estimate_restarts_from():
    est = RadialEstimator(MODEL)
    empty = plant_for('K_r -10 %')
    wafer = replace(empty, description=plant_for('128 g wafer').description)
    for i, (a, b) in enumerate(PAPER_MOVES[:3]):
        est.update(move_samples(empty, a, b, seed=i))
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


@pytest.fixture(scope='module')
def theta_move():
    """A noiseless theta move 0 -> 1.5 rad at r = 0.5 m of a robot carrying 128 g, and that
    robot (K_r and B_r its couplings')."""
    from frogleg_ros.execution.simulated_robot import SimulatedRobot
    from frogleg_ros.planning.trajectory import ANGULAR_LIMITS, plan_move, sample
    d = MODEL.description.replace(payload_mass=0.128)
    plant = PlantParameters(description=d)
    traj = sample(plan_move(0.0, 1.5, ANGULAR_LIMITS), plant.dt, 0.3)
    motor = FeedforwardController(MODEL, 'ltv', dt=plant.dt).command(
        np.full(traj.t.size, 0.5), traj.position)
    meas = SimulatedRobot(plant, r=0.5).run(motor[1:])
    return plant, MoveSamples.from_measurements(meas, plant.dt)


def test_the_regression_of_a_theta_move_holds_with_the_robots_own_values(theta_move):
    # the radial row with the centrifugal term of theta' and the payload's mass: residual
    # measured 2e-6 N m against a right-hand side of 0.03 N m
    plant, s = theta_move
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
