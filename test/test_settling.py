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

"""The settle-time rule."""

import numpy as np
import pytest

from frogleg_ros.analysis.settling import SETTLE_BAND, settle_time


def test_settle_time_of_a_decaying_oscillation_is_when_it_last_leaves_the_band():
    t = np.arange(0.0, 2.0, 0.001)
    r = 0.4 + 1e-3 * np.exp(-5.0 * t) * np.cos(2 * np.pi * 8 * t)
    got = settle_time(t, r, 0.4, 0.0)
    outside = np.abs(r - 0.4) > SETTLE_BAND
    last = t[np.flatnonzero(outside)[-1]]
    assert got == pytest.approx(last + 0.001)
    # the envelope bounds it: 1e-3 e^(-5 t) = 1e-5 at t = ln(100)/5
    assert got <= np.log(100) / 5 + 0.001


def test_inside_from_the_start_is_zero_and_never_inside_is_none():
    t = np.linspace(0.0, 1.0, 11)
    assert settle_time(t, np.full(11, 0.3), 0.3, 0.2) == 0.0
    assert settle_time(t, np.full(11, 0.31), 0.3, 0.2) is None
    with pytest.raises(ValueError, match='record longer'):
        settle_time(t, np.full(11, 0.3), 0.3, 1.0)
