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

"""Tests for frogleg_ros.execution.pacing: the plant's lag statistics and fast-mode pacing
(no ROS)."""

import math

import pytest

from frogleg_ros.execution.pacing import FastPacer, LagStatistics

MS = 1_000_000


def test_lag_statistics_max_mean_p99_and_late_samples():
    lag = LagStatistics()
    assert lag.summary() == {'max': 0.0, 'mean': 0.0, 'p99': 0.0, 'late_2ms': 0.0}
    for i in range(99):
        lag.record(i * MS, i * MS + MS // 10, 1, MS)      # 0.1 ms late
    lag.record(500 * MS, 505 * MS, 10, MS)                # a batch of 10, 5 ms late
    s = lag.summary()
    assert s['max'] == pytest.approx(5e-3)
    assert s['mean'] == pytest.approx((99 * 1e-4 + 5e-3) / 100)
    assert s['p99'] == pytest.approx(1e-4)
    assert s['late_2ms'] == 4.0     # due at 500..503 ms, more than 2 ms before 505 ms


def test_fast_pacer_runs_idle_at_real_time_and_busy_at_the_factor():
    pacer = FastPacer(MS, batch=20)
    pacer.anchor(0)
    assert pacer.due(0, 0, busy=False, real_time_factor=3.0) == 0        # the phase starts
    assert pacer.due(5 * MS, 0, busy=False, real_time_factor=3.0) == 5
    assert pacer.due(5 * MS, 5, busy=True, real_time_factor=3.0) == 0    # a new phase
    assert pacer.due(7 * MS, 5, busy=True, real_time_factor=3.0) == 6
    assert pacer.due(30 * MS, 11, busy=True, real_time_factor=3.0) == 20   # at most a batch
    assert pacer.due(31 * MS, 31, busy=True, real_time_factor=0.0) == 20   # as fast as it can
    s = pacer.summary(41 * MS, 51)
    assert s['idle_sim'] == pytest.approx(5e-3) and s['idle_wall'] == pytest.approx(5e-3)
    assert s['idle_factor'] == pytest.approx(1.0)
    assert s['busy_sim'] == pytest.approx(46e-3) and s['busy_wall'] == pytest.approx(36e-3)
    assert math.isclose(s['busy_factor'], 46 / 36)
