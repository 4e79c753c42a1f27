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

"""Time to plan and sample the paper's full-range move (220 -> 580 mm, Eq. 11 limits).

Run from the repository root with ``python -m benchmarks.bench_trajectory``. Prints the median
of 50 repetitions of plan + 1 kHz sampling with a 0.5 s settle tail, and of the 30-move
back-and-forth chain.
"""

import argparse
import statistics
import time

from frogleg_ros.planning.trajectory import chain, plan_move, sample

__all__ = ['main']

REPEATS = 50


def _median_seconds(work) -> float:
    """Median wall time of ``REPEATS`` calls of ``work`` (s)."""
    times = []
    for _ in range(REPEATS):
        begin = time.perf_counter()
        work()
        times.append(time.perf_counter() - begin)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> None:
    """Print the benchmark results."""
    argparse.ArgumentParser(description=__doc__.split('\n\n')[0]).parse_args(argv)
    trajectory = sample(plan_move(0.22, 0.58))
    single = _median_seconds(lambda: sample(plan_move(0.22, 0.58), dt=0.001, settle_time=0.5))
    print(f'220 -> 580 mm: duration {trajectory.motion_end:.6f} s, {trajectory.t.size} samples '
          f'to t = {trajectory.t[-1]:.3f} s')
    print(f'plan + sample, median of {REPEATS}: {single * 1e3:.3f} ms')

    def thirty_moves() -> None:
        out, back = plan_move(0.22, 0.58), plan_move(0.58, 0.22)
        chain([out, back] * 15, dt=0.001, settle_time=0.5)

    print(f'30 back-and-forth moves, plan + chain, median of {REPEATS}: '
          f'{_median_seconds(thirty_moves) * 1e3:.3f} ms')


if __name__ == '__main__':
    main()
