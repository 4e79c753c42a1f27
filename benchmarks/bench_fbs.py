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

"""Compute time and memory of LTV and LTI FBS (paper Section 3) for a move and a long chain.

Run from the repository root with ``python -m benchmarks.bench_fbs`` (the numbers quoted in
reviews come from ``OPENBLAS_NUM_THREADS=1 python -m benchmarks.bench_fbs``; with threadpoolctl
installed the benchmark limits BLAS to one thread itself, so both agree).

1. The paper's full-range extension, 220 -> 580 mm under Eq. 11 with a 0.5 s settle tail at
   1 kHz (2,398 samples): the median compute time of LTV FBS, including M_r evaluated at every
   sample (``FeedforwardController('ltv').command(r, 0.0)``), and of LTI FBS at 400 mm
   (``FeedforwardController('lti400')``), measured in the same loop, their ratio and the
   real-time factor, for the zero- and first-order hold; and of ``ltv_coriolis`` (LTV FBS that
   also fits the velocity terms) against LTV. Moves of the same length share the B-spline basis
   and its supports (cached); the time with nothing cached, as for a move of a new length, is
   printed too.
2. 30 back-and-forth full-range moves (about 72 s) compensated in one call with LTV FBS: the
   median time against one move's, and the peak memory of both (tracemalloc).

Prints numbers only, next to the targets, and the load average at the start and the end (the
times are wall times of this process: other work on the machine inflates them); no asserts.
"""

import argparse
import os
from pathlib import Path
import statistics
import time
import tracemalloc

import numpy as np

from frogleg_ros.compensation import fbs as fbs_module
from frogleg_ros.compensation.fbs import FBSSettings, knot_vector
from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.planning.trajectory import chain, plan_move, sample

__all__ = ['main']

CONFIG = Path(__file__).resolve().parent.parent / 'config'
DT = 0.001
SETTLE = 0.5
WARMUP = 5
RUNS = 60
CHAIN_MOVES = 30
CHAIN_RUNS = 5
TARGET_LTV_MS = 2.0
TARGET_RATIO = 2.0
TARGET_CORIOLIS_RATIO = 1.5
TARGET_CHAIN_RATIO = 40.0


def _limit_blas_threads():
    """Limit BLAS to one thread if threadpoolctl is importable; describe what is used."""
    try:
        from threadpoolctl import threadpool_info, threadpool_limits
    except ImportError:
        env = os.environ.get('OPENBLAS_NUM_THREADS', os.environ.get('OMP_NUM_THREADS'))
        return None, (f'BLAS threads: {env} (from the environment; threadpoolctl not installed)'
                      if env else 'BLAS threads: library default (threadpoolctl not installed; '
                      'set OPENBLAS_NUM_THREADS=1)')
    limiter = threadpool_limits(1)
    pools = [p for p in threadpool_info() if p.get('user_api') == 'blas']
    counts = sorted({p['num_threads'] for p in pools})
    libs = ', '.join(sorted({p.get('internal_api', '?') for p in pools}))
    return limiter, (f'BLAS threads: {", ".join(map(str, counts)) or "?"} ({libs}, limited by '
                     'threadpoolctl)')


def _median_time(fn, runs: int) -> float:
    times = []
    for _ in range(runs):
        begin = time.perf_counter()
        fn()
        times.append(time.perf_counter() - begin)
    return statistics.median(times)


def _interleaved_medians(fns, runs: int) -> tuple[list, list]:
    """Median wall time and median CPU time (this thread's) of each function, run alternately
    so that load affects all alike; on a loaded machine the CPU time is the steadier one."""
    times = [[] for _ in fns]
    cpu = [[] for _ in fns]
    for _ in range(runs):
        for fn, out, out_cpu in zip(fns, times, cpu):
            begin, begin_cpu = time.perf_counter(), time.thread_time()
            fn()
            out.append(time.perf_counter() - begin)
            out_cpu.append(time.thread_time() - begin_cpu)
    return [statistics.median(t) for t in times], [statistics.median(t) for t in cpu]


def _peak_memory(fn) -> int:
    """Peak traced allocation [bytes] while fn runs (numpy reports its buffers)."""
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def _check(value: float, target: float) -> str:
    return 'meets' if value <= target else 'MISSES'


def _load() -> str:
    return ' '.join(f'{v:.1f}' for v in os.getloadavg()) + f' on {os.cpu_count()} CPUs'


def main(argv: list[str] | None = None) -> None:
    """Print the benchmark results."""
    argparse.ArgumentParser(description=__doc__.split('\n\n')[0]).parse_args(argv)
    limiter, blas = _limit_blas_threads()
    print(blas)
    print(f'load average (1, 5, 15 min) at the start: {_load()} (other work inflates the times)')
    model = FrogLegModel.from_params_file(CONFIG / 'frogleg.yaml', CONFIG / 'identified.yaml')
    move = sample(plan_move(0.22, 0.58), DT, SETTLE)
    r = move.position
    length = move.t[-1] - move.t[0]
    print(f'move: 220 -> 580 mm, Eq. 11 limits, {move.motion_end:.3f} s motion + {SETTLE:g} s '
          f'settle = {length:.3f} s, {r.size} samples at {1 / DT:g} Hz; '
          f'degree {FBSSettings.degree}, knots every {FBSSettings.knot_spacing:g} s')

    single = {}
    for disc in ('zoh', 'foh'):
        settings = FBSSettings(discretization=disc)
        ltv = FeedforwardController(model, 'ltv', settings, DT)
        lti = FeedforwardController(model, 'lti400', settings, DT)
        cor = FeedforwardController(model, 'ltv_coriolis', settings, DT)
        fns = [lambda c=ltv: c.command(r, 0.0), lambda c=lti: c.command(r, 0.0),
               lambda c=cor: c.command(r, 0.0)]
        for fn in fns * WARMUP:
            fn()
        (t_ltv, t_lti, t_cor), (c_ltv, c_lti, c_cor) = _interleaved_medians(fns, RUNS)
        single[disc] = t_ltv
        print(f'[{disc}] LTV FBS (M_r at every sample): {t_ltv * 1e3:6.2f} ms median of {RUNS} '
              f'(target <= {TARGET_LTV_MS:g} ms: {_check(t_ltv * 1e3, TARGET_LTV_MS)}), '
              f'real-time factor {length / t_ltv:.0f}x; CPU {c_ltv * 1e3:.2f} ms')
        print(f'[{disc}] LTI FBS (400 mm):              {t_lti * 1e3:6.2f} ms median of {RUNS}, '
              f'real-time factor {length / t_lti:.0f}x; CPU {c_lti * 1e3:.2f} ms')
        print(f'[{disc}] LTV / LTI: {t_ltv / t_lti:.2f} (target <= {TARGET_RATIO:g}: '
              f'{_check(t_ltv / t_lti, TARGET_RATIO)})')
        print(f'[{disc}] LTV FBS + Coriolis (ltv_coriolis): {t_cor * 1e3:6.2f} ms median of '
              f'{RUNS}, {t_cor / t_ltv:.2f}x LTV (target <= {TARGET_CORIOLIS_RATIO:g}x: '
              f'{_check(t_cor / t_ltv, TARGET_CORIOLIS_RATIO)}); CPU {c_cor * 1e3:.2f} ms')

    # a move of a length not seen before: the B-spline basis and its supports are built too
    ltv = FeedforwardController(model, 'ltv', FBSSettings(), DT)

    def cold():
        fbs_module._basis_cached.cache_clear()
        fbs_module._supports_cached.cache_clear()
        ltv.command(r, 0.0)
    t_cold = _median_time(cold, RUNS // 4)
    print(f'[zoh] LTV FBS, nothing cached (a move of a new length): {t_cold * 1e3:6.2f} ms median '
          f'of {RUNS // 4}')

    out, back = plan_move(0.22, 0.58), plan_move(0.58, 0.22)
    long = chain([out, back] * (CHAIN_MOVES // 2), DT, SETTLE)
    ltv = FeedforwardController(model, 'ltv', FBSSettings(), DT)
    ltv.command(long.position, 0.0)
    t_chain = _median_time(lambda: ltv.command(long.position, 0.0), CHAIN_RUNS)
    ratio = t_chain / single['zoh']
    chain_length = long.t[-1] - long.t[0]
    print(f'chain: {CHAIN_MOVES} moves 220 <-> 580 mm, {chain_length:.1f} s, '
          f'{long.position.size} samples ({chain_length / length:.1f}x the move)')
    print(f'[zoh] LTV FBS chain: {t_chain * 1e3:.1f} ms median of {CHAIN_RUNS}, '
          f'real-time factor {chain_length / t_chain:.0f}x, {ratio:.1f}x the single move '
          f'(target <= {TARGET_CHAIN_RATIO:g}x: {_check(ratio, TARGET_CHAIN_RATIO)})')

    mem_single = _peak_memory(lambda: ltv.command(r, 0.0))
    mem_chain = _peak_memory(lambda: ltv.command(long.position, 0.0))
    print(f'peak memory (tracemalloc): single move {mem_single / 2 ** 20:.2f} MiB, chain '
          f'{mem_chain / 2 ** 20:.2f} MiB, ratio {mem_chain / mem_single:.1f}x for '
          f'{long.position.size / r.size:.1f}x the samples')
    s = FBSSettings()
    n_coef = len(knot_vector(chain_length, s)) - s.degree - 1
    dense = long.position.size * n_coef * np.dtype(float).itemsize
    print(f'memory stays linear in length: the chain is solved in windows of {s.window:g} s '
          f'overlapping by {s.overlap:g} s (FBSSettings defaults), each from structured normal '
          f'equations (banded support blocks plus rank-2 free-response tails), so no dense '
          f'N x n Psi-tilde is formed (for the chain it would be {long.position.size} x '
          f'{n_coef} = {dense / 2 ** 30:.1f} GiB)')
    print(f'load average (1, 5, 15 min) at the end: {_load()}')
    if limiter is not None:
        limiter.restore_original_limits()


if __name__ == '__main__':
    main()
