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

"""The plant's pacing bookkeeping, pure Python: how late realtime samples were, and how fast
fast mode runs.

:class:`LagStatistics` keeps the realtime sampling thread's lag (how long after its due wall
time each batch of samples was out): maximum, mean over batches, a 0.1 ms histogram for the
99th percentile, and the samples later than 2 ms. :class:`FastPacer` decides how many samples
fast mode simulates per timer callback: as many as wall time since the phase's anchor allows
at the phase's rate (real time while idle, ``real_time_factor`` while a command runs; 0: as
fast as it can), at most a batch, and keeps the wall and simulated time of each phase.
Times are integer nanoseconds.
"""

from __future__ import annotations

import math

__all__ = ['FastPacer', 'LagStatistics', 'LATE_NS']

_NS = 1_000_000_000
#: Samples published more than this after they were due count as late [ns].
LATE_NS = 2_000_000
#: Lag histogram: 0.1 ms bins up to 100 ms.
_LAG_BIN = 1e-4
_LAG_BINS = 1001


class LagStatistics:
    """Lag of the realtime samples after their due wall time."""

    def __init__(self) -> None:
        self.max = 0.0
        self._hist = [0] * _LAG_BINS
        self._sum = 0.0
        self._batches = 0
        self.late_samples = 0

    def record(self, first_due_ns: int, done_ns: int, n: int, period_ns: int) -> None:
        """One batch of ``n`` samples, the first due at ``first_due_ns``, out at ``done_ns``."""
        lag = (done_ns - first_due_ns) / _NS
        self.max = max(self.max, lag)
        self._sum += lag
        self._batches += 1
        self._hist[min(int(lag / _LAG_BIN), _LAG_BINS - 1)] += 1
        # samples due more than 2 ms before the batch was out
        late = (done_ns - LATE_NS - first_due_ns) // period_ns + 1
        if late > 0:
            self.late_samples += min(late, n)

    def summary(self) -> dict[str, float]:
        """``max``, ``mean`` (over batches, the batch's first sample), ``p99`` (over batches,
        to 0.1 ms), ``late_2ms`` (samples published more than 2 ms after they were due) [s]."""
        total = sum(self._hist)
        p99 = 0.0
        if total:
            running = 0
            for i, count in enumerate(self._hist):
                running += count
                if running >= 0.99 * total:
                    p99 = i * _LAG_BIN
                    break
        return {'max': self.max, 'mean': self._sum / max(self._batches, 1), 'p99': p99,
                'late_2ms': float(self.late_samples)}


class FastPacer:
    """How many samples fast mode simulates now, and its speed per phase.

    :param period_ns: the control period [ns]; :param batch: most samples per call.
    """

    def __init__(self, period_ns: int, batch: int) -> None:
        self._period_ns = period_ns
        self._batch = batch
        self._pace: tuple[bool, float] | None = None     # (busy, rate) of the phase
        self._anchor = (0, 0)                             # (wall ns, sample) it started at
        self._totals = {True: [0, 0], False: [0, 0]}      # busy -> [wall ns, samples]

    def anchor(self, now_ns: int, samples: int = 0) -> None:
        """Start timing from ``now_ns`` at sample ``samples`` (the clock started)."""
        self._anchor = (now_ns, samples)

    def reset(self) -> None:
        """Re-anchor at the next call (the rate changed)."""
        self._pace = None

    def due(self, now_ns: int, samples: int, busy: bool, real_time_factor: float) -> int:
        """Samples to simulate now (may be <= 0), at most ``batch``.

        :param busy: whether a command is active or pending; :param real_time_factor: the
            busy rate (0: as fast as it can).
        """
        rate = (real_time_factor or math.inf) if busy else 1.0
        if self._pace != (busy, rate):
            if self._pace is not None:   # close the phase that ends
                wall0, k0 = self._anchor
                total = self._totals[self._pace[0]]
                total[0] += now_ns - wall0
                total[1] += samples - k0
            self._pace = (busy, rate)
            self._anchor = (now_ns, samples)
        if rate == math.inf:
            return self._batch
        wall0, k0 = self._anchor
        return min(k0 + int((now_ns - wall0) * rate) // self._period_ns - samples, self._batch)

    def summary(self, now_ns: int, samples: int) -> dict[str, float]:
        """Simulated over wall time while busy and while idle [s, -]."""
        totals = {k: list(v) for k, v in self._totals.items()}
        if self._pace is not None:   # the phase in progress
            wall0, k0 = self._anchor
            current = totals[self._pace[0]]
            current[0] += now_ns - wall0
            current[1] += samples - k0
        out = {}
        for busy, name in ((True, 'busy'), (False, 'idle')):
            wall_ns, n = totals[busy]
            out[f'{name}_sim'] = n * self._period_ns / _NS
            out[f'{name}_wall'] = wall_ns / _NS
            out[f'{name}_factor'] = n * self._period_ns / wall_ns if wall_ns else 0.0
        return out
