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

"""frogleg_ros.adaptation: the study's rows (what each case runs and records) and their
summary in numbers (the small study against the residuals: test_studies.py)."""

import pytest

from frogleg_ros.analysis.adaptation import (ACCEL_NOISE, adaptation_study, ANGLE_NOISE,
                                             CASES, CONTROLLERS, summary)
from frogleg_ros.core.model import FrogLegModel

MODEL = FrogLegModel(radial_stiffness=152.94, radial_damping=1.118)


def _estimate(k, b, m, refusal=None):
    return {'radial_stiffness': k, 'stiffness_std': 0.1, 'radial_damping': b,
            'damping_std': 0.01, 'payload_mass': m, 'payload_std': 0.001, 'separable': True,
            'refusal': refusal}


def _row(warmup=2):
    return {'case': 'x', 'warmup': warmup,
            'truth': {'radial_stiffness': 160.0, 'radial_damping': 1.25, 'payload_mass': 0.1},
            'with': {'ltv': [9.0, 7.0, 2.0, 4.0]}, 'without': {'ltv': [9.0, 8.0, 10.0, 20.0]},
            'exact': {'ltv': [1.0, 1.0, 0.5, 1.5]},
            'estimates': {'ltv': [None, _estimate(168.0, 1.0, 0.105), None,
                                  _estimate(1, 1, 1)]}}


def test_the_summary_averages_the_moves_after_the_warmup_and_compares_its_last_estimate():
    s = summary(_row(), 'ltv')
    assert (s['with_um'], s['without_um'], s['exact_um']) == (3.0, 15.0, 1.0)
    assert s['stiffness_error_percent'] == pytest.approx(5.0, rel=1e-12)
    assert s['damping_error_percent'] == pytest.approx(-20.0, rel=1e-12)
    assert s['payload_error_g'] == pytest.approx(5.0, rel=1e-9)


def test_without_a_warmup_or_an_estimate_after_it_the_summary_has_no_errors():
    for row in (_row(warmup=0), _row(warmup=1)):
        s = summary(row, 'ltv')
        assert s['stiffness_error_percent'] is None and s['damping_error_percent'] is None
        assert s['payload_error_g'] is None
    assert summary(_row(warmup=0), 'ltv')['with_um'] == 5.5


def test_the_study_defaults_are_the_documented_cases_controllers_and_noise():
    assert [c[0] for c in CASES] == ['K_r -10 %', 'K_r -5 %', 'K_r +5 %', 'K_r +10 %',
                                     '128 g wafer']
    assert CASES[-1][1:] == (0.0, 0.128) and CASES[0][1:] == (-0.10, 0.0)
    assert CONTROLLERS == ('ltv', 'ltv_coriolis')
    assert (ANGLE_NOISE, ACCEL_NOISE) == (5e-6, 0.05)


def test_a_wafer_case_records_its_truth_and_estimates_the_wafer_adapting_beats_not():
    said = []
    # the retainer-angle noise alone (no accelerometer noise): its spread shows in the estimate
    (row,) = adaptation_study(MODEL, (('wafer', 0.0, 0.128),), ('ltv',),
                              moves=((0.40, 0.22),), warmup=((0.22, 0.40),),
                              accel_noise=0.0, progress=said.append)
    assert said == ['wafer ltv']
    assert (row['case'], row['stiffness_error'], row['payload']) == ('wafer', 0.0, 0.128)
    assert row['truth'] == {'radial_stiffness': pytest.approx(MODEL.radial_stiffness),
                            'radial_damping': pytest.approx(MODEL.radial_damping),
                            'payload_mass': 0.128}
    assert row['moves'] == [(0.22, 0.40), (0.40, 0.22)] and row['warmup'] == 1
    for key in ('with', 'without', 'exact', 'estimates'):
        assert list(row[key]) == ['ltv'] and len(row[key]['ltv']) == 2
    first = row['estimates']['ltv'][0]
    assert set(first) == {'radial_stiffness', 'stiffness_std', 'radial_damping', 'damping_std',
                          'payload_mass', 'payload_std', 'separable', 'refusal'}
    assert first['refusal'] is None and first['separable']
    assert first['payload_mass'] == pytest.approx(0.128, abs=0.005)
    assert first['radial_stiffness'] == pytest.approx(MODEL.radial_stiffness, rel=0.005)
    # measured 0.22 N m/rad with 5 um of angle noise, 0.05 without
    assert first['stiffness_std'] > 0.1 and first['payload_std'] > 0
    s = summary(row, 'ltv')
    # the robot carries the wafer: the model without it leaves tens of um, the exact model a
    # few (measured 57, 4.2 adapting, 4.4 exact)
    assert s['with_um'] < s['without_um'] / 5 and 1.0 < s['exact_um'] < 10.0
    assert s['exact_um'] < s['with_um'] * 1.5
    # the same first move both ways (same model, same noise draw)
    assert row['with']['ltv'][0] == pytest.approx(row['without']['ltv'][0])
