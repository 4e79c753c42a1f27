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

"""The settle-time rule (beyond the paper's Table 2), pure numpy.

A move has settled when the blade stays within :data:`SETTLE_BAND` of its goal for the rest of
the record; its settle time is measured from the instant the reference reaches the goal (the
start of the paper's RMS window), so a controller that delays the command pays for the delay.
Move-and-settle time, the throughput figure, is the reference's motion time plus that.
"""

from __future__ import annotations

import numpy as np

__all__ = ['SETTLE_BAND', 'settle_time']

#: |r - r_goal| within which the blade counts as settled [m].
SETTLE_BAND = 10e-6


def settle_time(t, r, goal: float, motion_end: float, band: float = SETTLE_BAND
                ) -> float | None:
    """Time after ``motion_end`` until |r - goal| stays within ``band`` [s].

    :param t: (N,) sample times [s], increasing; :param r: (N,) blade positions [m].
    :param goal: r_goal [m]; :param motion_end: when the reference reaches the goal [s].
    :param band: the settle band [m].
    :returns: seconds (0 if the blade is inside the band from ``motion_end`` on), or None if
        it is still outside at the last sample (not settled within the record).
    :raises ValueError: if the record does not reach past ``motion_end``.
    """
    t = np.asarray(t, dtype=float)
    out = np.abs(np.asarray(r, dtype=float) - goal) > band
    if t.size == 0 or t[-1] <= motion_end:
        raise ValueError(f'the record ends at {t[-1] if t.size else float("nan"):.4f} s, not '
                         f'after the motion end {motion_end:.4f} s; record longer')
    if out[-1]:
        return None
    outside = np.flatnonzero(out)
    if outside.size == 0:
        return 0.0
    k = int(outside[-1]) + 1                # first sample of the final stretch inside
    return max(0.0, float(t[k]) - motion_end)
