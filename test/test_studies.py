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

"""The sensitivity and cycle-time studies (small versions) and their plots."""

import numpy as np
import pytest

from frogleg_ros.analysis.adaptation import adaptation_study, summary
from frogleg_ros.analysis.cycle_time import cycle_time_study, headline, motor_peaks, scaled_limits
from frogleg_ros.analysis.experiment import run_experiment
from frogleg_ros.analysis.plots import plot_adaptation, plot_cycle_time, plot_sensitivity
from frogleg_ros.analysis.sensitivity import payload_sweep, stiffness_sweep
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.execution.simulated_robot import PlantParameters
from frogleg_ros.planning.trajectory import RADIAL_LIMITS

MODEL = FrogLegModel(radial_stiffness=152.94, radial_damping=1.118)
MOVE = ((0.22, 0.58),)


def test_stiffness_sweep_is_the_experiment_with_k_r_scaled_and_grows_with_the_error():
    rows = stiffness_sweep(MODEL, (-0.1, 0.0), ('ltv', 'lti400'), MOVE)
    plant = PlantParameters(description=MODEL.description)
    exact = run_experiment(MODEL, plant, MOVE, ('ltv', 'lti400')).averages_um()
    assert rows[1]['average_rms_um'] == pytest.approx(exact, rel=1e-12)
    assert rows[0]['radial_stiffness'] == pytest.approx(0.9 * MODEL.radial_stiffness)
    assert rows[0]['average_rms_um']['ltv'] > 5 * rows[1]['average_rms_um']['ltv']


def test_payload_sweep_known_wafer_beats_unknown_wafer():
    rows = payload_sweep(MODEL, 0.128, (-0.128, 0.0), ('ltv',), MOVE)
    assert rows[0]['model_payload'] == 0.0 and rows[1]['model_payload'] == 0.128
    assert rows[1]['average_rms_um']['ltv'] < rows[0]['average_rms_um']['ltv'] / 5
    with pytest.raises(ValueError, match='negative mass'):
        payload_sweep(MODEL, 0.1, (-0.2,), ('ltv',), MOVE)


def test_scaled_limits_and_motor_peaks():
    lim = scaled_limits(2.0)
    assert (lim.max_velocity, lim.max_acceleration, lim.max_jerk) == (
        RADIAL_LIMITS.max_velocity, 2 * RADIAL_LIMITS.max_acceleration,
        2 * RADIAL_LIMITS.max_jerk)
    assert scaled_limits(2.0, velocity=True).max_velocity == 2 * RADIAL_LIMITS.max_velocity
    t = np.arange(0, 1, 0.001)
    motor = np.column_stack([0.5 * 3.0 * t ** 2, -0.5 * 3.0 * t ** 2])    # 3 rad/s^2
    v, a = motor_peaks(motor, 0.001)
    assert v == pytest.approx(3.0 * t[-1], rel=1e-3) and a == pytest.approx(3.0, rel=1e-9)


def test_cycle_time_headline_is_the_shortest_settled_mean(tmp_path):
    plant = PlantParameters(description=MODEL.description)
    rows = cycle_time_study(MODEL, plant, (1.0, 2.0), ('ltv_coriolis', 'none'))
    assert len(rows) == 2 * 2 * 2
    for r in rows:
        assert r['move_and_settle_s'] == pytest.approx(r['motion_s'] + r['settle_s'])
        assert r['within_motor_limits']
    best = headline(rows)
    for key in ('ltv_coriolis', 'none'):
        means = {s: np.mean([r['move_and_settle_s'] for r in rows
                             if r['controller'] == key and r['scale'] == s]) for s in (1, 2)}
        assert best[key]['move_and_settle_s'] == pytest.approx(min(means.values()))
    assert best['ltv_coriolis']['move_and_settle_s'] < best['none']['move_and_settle_s']
    # a cell beyond the motor limits does not count
    for r in rows:
        if r['scale'] == 2.0 and r['controller'] == 'none':
            r['within_motor_limits'] = False
    assert headline(rows)['none']['scale'] == 1.0
    assert plot_cycle_time(rows, tmp_path / 'c.png').stat().st_size > 1000
    k_rows = [{'error': e, 'average_rms_um': {'ltv': 1.0 + abs(e)}} for e in (-0.1, 0, 0.1)]
    p_rows = [{'delta': d, 'average_rms_um': {'ltv': 1.0 + abs(d)}} for d in (-0.1, 0, 0.1)]
    assert plot_sensitivity(k_rows, p_rows, tmp_path / 's.png').stat().st_size > 1000


def test_adaptation_study_recovers_the_residual_and_reports_the_estimates_against_the_truth():
    rows = adaptation_study(MODEL, (('K_r +5 %', 0.05, 0.0),), ('ltv_coriolis',),
                            moves=((0.40, 0.22),), warmup=((0.22, 0.40),))
    (row,) = rows
    assert row['truth']['radial_stiffness'] == pytest.approx(1.05 * MODEL.radial_stiffness)
    assert len(row['with']['ltv_coriolis']) == len(row['without']['ltv_coriolis']) == 2
    # the first move is the same both ways (same model, same noise); after it they part
    assert row['with']['ltv_coriolis'][0] == pytest.approx(row['without']['ltv_coriolis'][0])
    s = summary(row, 'ltv_coriolis')
    assert s['with_um'] < 1.0 < 10.0 < s['without_um']
    assert s['exact_um'] < 1.0
    assert abs(s['stiffness_error_percent']) < 0.5 and abs(s['payload_error_g']) < 5.0
    assert row['estimates']['ltv_coriolis'][0]['separable']


def test_plot_adaptation_writes_a_png(tmp_path):
    est = {'radial_stiffness': 150.0, 'stiffness_std': 0.1, 'radial_damping': 1.1,
           'damping_std': 0.001, 'payload_mass': 0.001, 'payload_std': 0.001,
           'separable': True, 'refusal': None}
    row = {'case': 'K_r -2 %', 'moves': [(0.22, 0.58), (0.58, 0.22)], 'warmup': 1,
           'truth': {'radial_stiffness': 150.1, 'radial_damping': 1.1, 'payload_mass': 0.0},
           'with': {'ltv': [20.0, 1.0], 'ltv_coriolis': [20.0, 0.3]},
           'without': {'ltv': [20.0, 20.0], 'ltv_coriolis': [20.0, 20.0]},
           'exact': {'ltv': [1.0, 1.0], 'ltv_coriolis': [0.3, 0.3]},
           'estimates': {'ltv': [est, None], 'ltv_coriolis': [est, est]}}
    path = plot_adaptation([row], tmp_path / 'a' / 'adaptation.png')
    assert path.exists() and path.read_bytes()[:4] == b'\x89PNG'
