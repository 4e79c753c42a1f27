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

"""Tests for frogleg_ros.core.diagnostics: stamps written and read back exactly."""

import pytest

from frogleg_ros.core.diagnostics import format_stamp, parse_stamp, stamp_ns


class _Time:
    def __init__(self, sec: int, nanosec: int) -> None:
        self.sec, self.nanosec = sec, nanosec


@pytest.mark.parametrize('ns', [0, 1, 999_999_999, 1_000_000_000, 1_765_432_109_876_543_210,
                                2**62 + 7, -1, -999_999_995])
def test_stamps_round_trip_exactly(ns):
    assert parse_stamp(format_stamp(ns)) == ns


def test_a_stamp_is_the_sec_and_nanosec_of_its_time():
    t = _Time(1_765_432_109, 5)
    assert format_stamp(stamp_ns(t)) == '1765432109.000000005'
    assert format_stamp(stamp_ns(_Time(-1, 5))) == '-1.000000005'
    assert parse_stamp('12.5') == 12_500_000_000 and parse_stamp('7') == 7_000_000_000


@pytest.mark.parametrize('text', ['', 'abc', '1.2.3', '1.0000000001', '1e9', '1.-5'])
def test_a_malformed_stamp_says_how_to_write_it(text):
    with pytest.raises(ValueError, match='format_stamp'):
        parse_stamp(text)
