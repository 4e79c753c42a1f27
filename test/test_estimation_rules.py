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

"""Each safeguard of the estimator refuses with its own reason."""

from dataclasses import replace

import numpy as np
import pytest

from frogleg_ros.estimation.estimation_rules import (estimate_refusal, EstimationBounds,
                                                     PayloadWatch, samples_refusal,
                                                     values_to_apply)
from frogleg_ros.estimation.samples import Estimate, MoveSamples

DT = 0.001
N = 1000
IN_USE = (153.0, 1.12, 0.0)


def samples(**changes) -> MoveSamples:
    t = np.arange(N, dtype=np.int64) * 1_000_000 + 5_000_000_000
    s = np.linspace(0.0, 1.0, N)
    phi = 0.9 - 0.3 * s ** 2
    motor = np.column_stack([phi, -phi])
    fields = {'t_ns': t, 'motor': motor, 'retainer': motor + 1e-4,
              'accel_radial': np.sin(10 * s), 'dt': DT}
    fields.update(changes)
    return MoveSamples(**fields)


def estimate(**changes) -> Estimate:
    fields = dict(radial_stiffness=150.0, radial_damping=1.1, payload_mass=0.01,
                  stiffness_std=0.2, damping_std=0.002, payload_std=0.001, moves=3,
                  separable=True, excitation='3 move(s) over r = 220-580 mm', correlation=0.99)
    fields.update(changes)
    return Estimate(**fields)


def test_good_samples_pass():
    assert samples_refusal(samples(), DT) is None


def test_missing_samples_a_gap_in_the_stamps_is_refused():
    s = samples()
    keep = np.r_[0:400, 410:N]
    gap = MoveSamples(s.t_ns[keep], s.motor[keep], s.retainer[keep], s.accel_radial[keep], DT)
    reason = samples_refusal(gap, DT)
    assert 'gap of 11.000 ms after sample 399' in reason and '10 missing' in reason


def test_stamps_that_go_backwards_are_refused():
    t = samples().t_ns.copy()
    t[500] = t[498]
    assert 'do not increase at sample 500' in samples_refusal(samples(t_ns=t), DT)


@pytest.mark.parametrize('name', ['retainer', 'motor', 'accel_radial'])
def test_nan_in_a_signal_is_refused_with_its_name(name):
    bad = getattr(samples(), name).copy()
    bad[123] = np.nan
    reason = samples_refusal(samples(**{name: bad}), DT)
    assert f'{name} is not finite' in reason and 'sample 123' in reason


def test_a_stuck_accelerometer_is_refused():
    reason = samples_refusal(samples(accel_radial=np.full(N, 0.37)), DT)
    assert 'accelerometer is stuck' in reason and '0.37' in reason
    assert samples_refusal(samples(accel_radial=None), DT) is None      # none is no fault


def test_too_few_samples_and_no_radial_move_are_refused():
    s = samples()
    short = MoveSamples(s.t_ns[:50], s.motor[:50], s.retainer[:50], None, DT)
    assert 'fewer than' in samples_refusal(short, DT)
    still = samples(motor=np.ones((N, 2)))
    assert 'no radial move' in samples_refusal(still, DT)


def test_a_good_estimate_passes():
    assert estimate_refusal(estimate(), IN_USE) is None


@pytest.mark.parametrize('changes, words', [
    (dict(separable=False, excitation='K_r and the payload are not separable'),
     'not separable'),
    (dict(stiffness_std=3.0), 'K_r = 150 N m/rad has a std of 2.00 %'),
    (dict(damping_std=0.5), 'B_r = 1.1 N m s/rad has a std of'),
    (dict(payload_std=0.05), 'payload = 10.0 g has a std of 50.0 g'),
    (dict(radial_stiffness=30.0, stiffness_std=0.01), "outside the robot's range [50, 400]"),
    (dict(radial_damping=-0.5, damping_std=0.001), "B_r = -0.5 N m s/rad is outside"),
    (dict(payload_mass=3.0), "payload = 3 kg is outside the robot's range"),
    (dict(radial_stiffness=300.0, stiffness_std=0.5), 'would step from 153 to 300'),
    (dict(payload_mass=1.0), 'payload would step from 0 to 1 kg (+1000 g'),
    (dict(radial_stiffness=float('nan')), 'not finite'),
])
def test_each_estimate_refusal_has_its_own_reason(changes, words):
    reason = estimate_refusal(estimate(**changes), IN_USE,
                              EstimationBounds(payload_range=(-0.02, 2.0)))
    assert reason is not None and words in reason, reason


def test_a_sensor_fault_looks_like_a_huge_step_and_says_so():
    reason = estimate_refusal(estimate(radial_stiffness=60.0, stiffness_std=0.1), IN_USE)
    assert 'sensor fault' in reason and '-60.8 %' in reason


def test_bounds_are_checked():
    with pytest.raises(ValueError, match='max_relative_std'):
        EstimationBounds(max_relative_std=(0.0, 0.1))
    with pytest.raises(ValueError, match='stiffness_range'):
        EstimationBounds(stiffness_range=(400.0, 50.0))
    with pytest.raises(ValueError, match='payload_departure'):
        EstimationBounds(payload_departure=-1.0)


def test_payload_watch_speaks_after_two_departures_in_a_row_with_the_difference():
    watch = PayloadWatch(EstimationBounds(payload_departure=0.02))
    wafer = estimate(payload_mass=0.128)
    assert watch.update(wafer, 0.0) is None                     # one departure: not yet
    text = watch.update(wafer, 0.0)
    assert 'payload departs from the declared payload_mass = 0 kg' in text
    assert '0.1280' in text and '+128 g' in text and '2 moves in a row' in text
    # back within the bound resets the run
    assert watch.update(estimate(payload_mass=0.01), 0.0) is None
    assert watch.update(wafer, 0.0) is None


def test_payload_watch_ignores_estimates_that_cannot_say_and_departures_not_in_a_row():
    watch = PayloadWatch()
    wafer = estimate(payload_mass=0.128)
    assert watch.update(wafer, 0.0) is None
    assert watch.update(estimate(payload_mass=0.0), 0.0) is None
    assert watch.update(wafer, 0.0) is None
    # a non-separable estimate neither counts nor breaks the run
    assert watch.update(replace(wafer, separable=False), 0.0) is None
    assert watch.update(wafer, 0.0) is not None
    assert watch.update(wafer, 0.128) is None                  # declared: no departure


@pytest.mark.parametrize('payload, declared, applied', [
    (0.01, 0.0, 0.01),       # within payload_departure: set
    (-0.005, 0.0, 0.0),      # a little below 0: set as 0
    (0.128, 0.0, None),      # departed: K_r and B_r only (the operator declares a wafer)
    (0.0, 0.128, None),      # the declared wafer is gone: not followed either
])
def test_values_to_apply_leave_a_departed_payload_to_the_operator(payload, declared, applied):
    got = values_to_apply(estimate(payload_mass=payload), declared, EstimationBounds())
    assert got['radial_stiffness'] == 150.0 and got['radial_damping'] == 1.1
    assert got.get('payload_mass') == applied


def test_the_refusal_texts_are_whole_and_say_what_to_check():
    b = EstimationBounds()
    assert estimate_refusal(estimate(radial_stiffness=float('inf')), IN_USE) == (
        'estimate refused: it is not finite; the moves gave no information')
    assert estimate_refusal(estimate(payload_mass=2.5), IN_USE, b) == (
        "estimate refused: payload = 2.5 kg is outside the robot's range [-0.02, 2] kg; check "
        'the sensors and the model')
    assert estimate_refusal(estimate(radial_stiffness=30.0, stiffness_std=0.01), IN_USE) == (
        "estimate refused: K_r = 30 N m/rad is outside the robot's range [50, 400]; check the "
        'sensors and the model')


@pytest.mark.parametrize('field, edge, outside', [
    ('radial_stiffness', 50.0, 49.99), ('radial_stiffness', 400.0, 400.01),
    ('radial_damping', 0.5, 0.499), ('radial_damping', 10.0, 10.01),
    ('payload_mass', -0.02, -0.0201), ('payload_mass', 2.0, 2.001)])
def test_an_estimate_on_the_edge_of_a_range_is_inside_it(field, edge, outside):
    # wide steps and stds, so that only the range decides
    b = EstimationBounds(max_relative_step=(10.0, 10.0), max_payload_step=5.0,
                         max_relative_std=(1.0, 1.0), max_payload_std=1.0,
                         damping_range=(0.5, 10.0))
    assert estimate_refusal(estimate(**{field: edge}), (150.0, 1.0, 0.0), b) is None
    assert 'outside the robot' in estimate_refusal(estimate(**{field: outside}),
                                                   (150.0, 1.0, 0.0), b)


def test_a_step_of_exactly_the_bound_is_accepted_and_from_zero_is_taken_as_absolute():
    b = EstimationBounds(max_relative_step=(0.25, 1.0), max_relative_std=(1.0, 1.0))
    assert estimate_refusal(estimate(radial_stiffness=125.0), (100.0, 1.1, 0.01), b) is None
    assert 'would step' in estimate_refusal(estimate(radial_stiffness=125.1),
                                            (100.0, 1.1, 0.01), b)
    # B_r in use 0: the step is taken against 1 N m s/rad
    assert estimate_refusal(estimate(radial_damping=0.9), (150.0, 0.0, 0.01), b) is None
    assert 'B_r would step from 0 to 1.1 N m s/rad (+110.0 %' in estimate_refusal(
        estimate(radial_damping=1.1), (150.0, 0.0, 0.01), b)


def test_the_payload_watch_text_is_whole_and_a_departure_of_exactly_the_bound_is_none():
    edge = PayloadWatch(EstimationBounds(payload_departure=0.25))   # 0.75 - 0.5: exact
    assert edge.update(estimate(payload_mass=0.75), 0.5) is None
    assert edge.update(estimate(payload_mass=0.75), 0.5) is None
    watch = PayloadWatch(EstimationBounds(payload_departure=0.02))
    wafer = estimate(payload_mass=0.128, payload_std=0.0015)
    watch.update(wafer, 0.0)
    assert watch.update(wafer, 0.0) == (
        'payload departs from the declared payload_mass = 0 kg: estimated 0.1280 +- 0.0015 kg '
        '(+128 g) for 2 moves in a row (bound 20 g); declare the payload that is on the blade '
        'or check for a wafer left on it')


def test_values_to_apply_compare_the_estimate_with_the_declared_payload_on_its_edge():
    b = EstimationBounds(payload_departure=0.25)
    assert values_to_apply(estimate(payload_mass=0.75), 0.5, b)['payload_mass'] == 0.75
    assert values_to_apply(estimate(payload_mass=0.1), 0.2, b)['payload_mass'] == 0.1
    assert 'payload_mass' not in values_to_apply(estimate(payload_mass=0.1), 0.4, b)


@pytest.mark.parametrize('changes, current, text', [
    (dict(radial_stiffness=300.0, stiffness_std=0.5), IN_USE,
     'estimate refused: K_r would step from 153 to 300 N m/rad (+96.1 %, more than 30 % per '
     'update): a sensor fault looks like this; check retainer and motor angles'),
    (dict(payload_mass=1.0, payload_std=0.001), (153.0, 1.12, 0.3),
     'estimate refused: the payload would step from 0.3 to 1 kg (+700 g, more than 500 g per '
     'update): a sensor fault looks like this; check blade_imu and the retainer angles'),
    (dict(stiffness_std=3.0), IN_USE,
     'estimate refused: K_r = 150 N m/rad has a std of 2.00 %, above 1 %; more moves over a '
     'longer range are needed, or the moves do not fit the model (a sensor fault)'),
    (dict(payload_mass=1.0, payload_std=0.05), (153.0, 1.12, 0.9),
     'estimate refused: payload = 1000.0 g has a std of 50.0 g, above 10 g; more moves over a '
     'longer range are needed, or the moves do not fit the model (a sensor fault)'),
    (dict(radial_damping=0.0), IN_USE,
     'estimate refused: B_r = 0 N m s/rad has a std of inf %, above 10 %; more moves over a '
     'longer range are needed, or the moves do not fit the model (a sensor fault)'),
])
def test_each_step_and_spread_refusal_in_full(changes, current, text):
    assert estimate_refusal(estimate(**changes), current) == text


def test_a_payload_step_is_the_difference_from_the_one_in_use_and_equal_bounds_pass():
    assert estimate_refusal(estimate(payload_mass=0.4), (153.0, 1.12, 0.3)) is None
    b = EstimationBounds(max_payload_step=0.5, max_relative_std=(0.5, 0.5),
                         max_payload_std=0.25, max_relative_step=(1.0, 1.0))
    assert estimate_refusal(estimate(payload_mass=0.75, payload_std=0.25, radial_stiffness=100.0,
                                     stiffness_std=50.0), (100.0, 1.1, 0.25), b) is None


def test_bounds_of_zero_and_empty_ranges_are_refused():
    with pytest.raises(ValueError, match=r'^max_payload_std = 0\.0 kg must be finite and > 0$'):
        EstimationBounds(max_payload_std=0.0)
    with pytest.raises(ValueError, match=r'^damping_range = \(1\.0, 1\.0\) must be \(low, '
                       r'high\) with low < high$'):
        EstimationBounds(damping_range=(1.0, 1.0))


def test_a_reset_watch_forgets_a_departure_and_its_text_gives_the_difference_in_grams():
    watch = PayloadWatch(EstimationBounds(payload_departure=0.02))
    heavy = estimate(payload_mass=1.0)
    assert watch.update(heavy, 0.0) is None
    watch.reset()
    assert watch.update(heavy, 0.0) is None                   # the first again, after reset
    assert '(+1000 g) for 2 moves in a row' in watch.update(heavy, 0.0)


@pytest.mark.parametrize('edit, text', [
    (lambda s: MoveSamples(s.t_ns[:199], s.motor[:199], s.retainer[:199], None, DT),
     'move refused: 199 samples, fewer than 200; record the whole move and its settling'),
    (lambda s: samples(t_ns=np.r_[s.t_ns[:500], s.t_ns[499], s.t_ns[501:]]),
     'move refused: stamps do not increase at sample 500 (0 ns step); give the samples in '
     'stamp order without repeats'),
    (lambda s: samples(t_ns=np.r_[s.t_ns[:500], s.t_ns[500:] + 1_000_000]),
     'move refused: a gap of 2.000 ms after sample 499 (about 1 missing at the 1 ms period); '
     'the fit needs every sample'),
    (lambda s: samples(accel_radial=np.r_[0.0, np.full(N - 1, 1e-9)]),   # ptp: the bound
     'move refused: the accelerometer is stuck (accel_radial constant at 0 m/s^2 over 1000 '
     'samples); check blade_imu'),
    (lambda s: samples(motor=np.ones((N, 2))),
     'move refused: the motors made no radial move (phi_d constant); nothing to fit'),
])
def test_each_samples_refusal_in_full(edit, text):
    assert samples_refusal(edit(samples()), DT) == text


def test_the_samples_bounds_themselves_pass():
    s = samples()
    assert samples_refusal(MoveSamples(s.t_ns[:200], s.motor[:200], s.retainer[:200], None,
                                       DT), DT) is None                  # exactly 200
    close = s.t_ns.copy()
    close[500:] -= close[500] - close[499] - 1                # a 1 ns step: still increasing
    assert samples_refusal(samples(t_ns=close), DT) is None
    late = np.r_[s.t_ns[:500], s.t_ns[500:] + 500_000]        # 1.5 periods: not a gap
    assert samples_refusal(samples(t_ns=late), DT) is None


def test_the_refusal_names_the_first_bad_step_after_good_close_ones():
    t = samples().t_ns.copy()
    t[100:] -= t[100] - t[99] - 1              # a 1 ns step at sample 100: in order
    t[300] = t[299]                            # a repeat at 300
    assert 'do not increase at sample 300 (0 ns step)' in samples_refusal(samples(t_ns=t), DT)
    t = samples().t_ns.copy()
    t[100:] += 500_000                         # 1.5 periods at sample 100: no gap
    t[300:] += 2_000_000                       # a gap at 300
    assert 'a gap of 3.000 ms after sample 299 (about 2 missing' in samples_refusal(
        samples(t_ns=t), DT)
