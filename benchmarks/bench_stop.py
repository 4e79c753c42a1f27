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

"""How fast a stop takes over, over the node processes: 50 stops of moves never seen before.

Run from the repository root with ``.venv/bin/python benchmarks/bench_stop.py [--stops 50]
[--mode realtime|fast] [--controller ltv] [--lead 0.015] [--executor-priority 40] [--seed 1]
[--fits 50]``.

1. In process (``--fits``, 0 to skip): the compensator's work for one replacement, as its
   ``_on_replacement`` does it, for stops at random instants of random moves (new lengths, so
   no basis is cached): the stop reference's samples, the splice into the running command
   (``running_commands.splice``, the FBS fit of ``replacement.replace_command``), its points
   and its message bytes. Median, p95 and max [ms]: the part of ``handoff_lead`` it takes.
2. Over the nodes (``frogleg_ros.clients.stops.run_stops``): one suite (trajectory_generator,
   compensator, plant, each its own process, plant realtime or ``--mode fast`` at
   ``real_time_factor`` 1), ``--stops`` goals at random radii each stopped by a call of
   ``trajectory_generator/stop`` at a random instant of its motion. Printed: the delay from the
   call to the stop's handoff instant (median, p95, max; target p95 <= 20 ms; of the attempt
   the plant took: a replacement that reaches the plant after its handoff is refused and the
   stop planned again with the lead doubled), the compensator's ``compute_ms`` (and its own
   ``cpu_ms``) for the replacements, how many the plant took and at which attempt, and how many
   stops had the blade at rest (within 20 um of where the stop rests) from the call + delay +
   the jerk-limited stopping time (``stopping.minimum_stop_time``) on; and the load average.

No asserts (a benchmark, not a test): test/test_stop_nodes.py checks the behaviour.
"""

from __future__ import annotations

import argparse
import os
import random
import time

import numpy as np

from frogleg_ros.clients.stops import REST_TOLERANCE, run_stops
from frogleg_ros.compensation.feedforward import FeedforwardController, sample_reference
from frogleg_ros.compensation.running_commands import PublishedCommand, replacement_points, splice
from frogleg_ros.core.messages import COMMAND_JOINTS, to_time, trajectory_bytes
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.planning.handoff import plan_handoff
from frogleg_ros.planning.reference import Move, reference_points
from frogleg_ros.planning.trajectory import plan_move, sample

__all__ = ['main']

_NS = 1_000_000_000
_MS = 1_000_000


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--stops', type=int, default=50, help='stops over the nodes (default 50; '
                   '0: only the in-process fits)')
    p.add_argument('--mode', choices=('realtime', 'fast'), default='realtime',
                   help="the plant's mode (default realtime; fast runs at real_time_factor 1)")
    p.add_argument('--controller', default='ltv', help="the compensator's controller (ltv)")
    p.add_argument('--lead', type=float, default=None,
                   help="trajectory_generator's handoff_lead [s] (default: its own, 0.015)")
    p.add_argument('--executor-priority', type=int, default=None,
                   help="the nodes' executor_priority (default: theirs, 40; 0: normal "
                   'scheduling)')
    p.add_argument('--seed', type=int, default=1, help='seed of the random goals and instants')
    p.add_argument('--fits', type=int, default=50,
                   help='in-process replacement fits to time first (default 50; 0: skip)')
    return p.parse_args(argv)


def _stats(values_ms) -> str:
    v = np.asarray(values_ms, dtype=float)
    return (f'median {np.median(v):.2f}, p95 {np.percentile(v, 95):.2f}, max {v.max():.2f} ms '
            f'(n = {v.size})')


def fit_times(n: int, controller: str, seed: int) -> list[float]:
    """The compensator's time for ``n`` replacements [ms] (module docstring, 1)."""
    rng = random.Random(seed)
    c = FeedforwardController(FrogLegModel(), controller, None, 0.001)
    times = []
    for _ in range(n):
        a, b = rng.uniform(0.22, 0.58), rng.uniform(0.22, 0.58)
        while abs(a - b) < 0.08:
            b = rng.uniform(0.22, 0.58)
        move = Move('blade_r', plan_move(a, b), 0.0)
        ref = sample(move.profile, 0.001, 0.5)
        running = PublishedCommand(0, 0, int(ref.t[-1] * _NS), c, ref.position,
                                   np.zeros_like(ref.position))
        running.running()   # the compensator computes it after publishing: not the stop's
        request = int(rng.uniform(0.1, 0.9) * move.profile.duration * _NS)
        plan = plan_handoff(move, 0, request, _MS, 0.015, workspace=(0.22, 0.58))
        points = reference_points(plan.moves[0], 0.5)
        t0 = time.perf_counter()
        _, r, theta = sample_reference(points, 0.001)
        spliced, h = splice(running, plan.handoff_ns, _MS, r, theta)
        cmd = replacement_points(running.running(), spliced, h)
        trajectory_bytes(to_time(0.0), COMMAND_JOINTS, *cmd)
        times.append((time.perf_counter() - t0) * 1e3)
    return times


def main(argv=None) -> None:
    """Time the fits, run the stops, print the figures."""
    opts = parse_args(argv)
    if opts.fits:
        times = fit_times(opts.fits, opts.controller, opts.seed)
        print(f'in process, the compensator\'s replacement ({opts.controller}, stops at random '
              f'instants of random moves): {_stats(times)}; load average '
              f'{os.getloadavg()[0]:.2f}', flush=True)
    if not opts.stops:
        return

    def progress(res) -> None:
        print(f'  goal {res.goal * 1e3:5.1f} mm, stop at {res.fraction:4.0%}: handoff '
              f'{res.delay * 1e3:5.1f} ms after the call, compute '
              f'{res.compute_ms if res.compute_ms is not None else float("nan"):5.2f} ms (CPU '
              f'{res.cpu_ms if res.cpu_ms is not None else float("nan"):5.2f}), '
              f'stop {res.stop_time * 1e3:5.1f} ms, '
              f'{"taken" if res.accepted else "NOT TAKEN"} (attempt {res.attempts}, the first '
              f'{res.first_delay * 1e3:.1f} ms after the call), blade within '
              f'{res.deviation * 1e6 if res.deviation is not None else float("nan"):6.2f} um '
              'of rest; first attempt ' + ', '.join(f'{k} {v:.2f}' for k, v in res.chain.items()),
              flush=True)

    print(f'{opts.stops} stops over the node processes ({opts.mode} plant, {opts.controller}):',
          flush=True)

    def started(policies) -> None:
        print('executor threads: ' + ', '.join(f'{kind} {policy} {priority}'
                                               for kind, (policy, priority) in policies.items()),
              flush=True)

    results, load = run_stops(opts.stops, opts.mode, opts.controller, opts.seed, opts.lead,
                              progress, opts.executor_priority, started)
    delays = [r.delay * 1e3 for r in results]
    computes = [r.compute_ms for r in results if r.compute_ms is not None]
    cpus = [r.cpu_ms for r in results if r.cpu_ms is not None]
    print(f'delay from the stop call to the handoff instant: {_stats(delays)} (target p95 <= '
          '20 ms)')
    if computes:
        print(f'compensator compute_ms for the replacements: {_stats(computes)}')
    if cpus:
        print(f'... of which its own CPU time: {_stats(cpus)}')
    for part in ('service', 'plan', 'to_compensator', 'compute', 'to_plant', 'slack'):
        values = [r.chain[part] for r in results if part in r.chain]
        if values:
            print(f'first attempt, {part}: {_stats(values)}')
    first = [r for r in results if r.accepted and r.attempts == 1]
    print(f'stops taken by the plant: {sum(r.accepted for r in results)} of {len(results)}, '
          f'{len(first)} at the first attempt (handoff_lead), the others planned again with '
          'the lead doubled')
    print(f'at rest (blade within {REST_TOLERANCE * 1e6:g} um of the stop\'s rest) from call + '
          f'delay + jerk-limited stopping time on: {sum(r.at_rest for r in results)} of '
          f'{len(results)}; worst {max(r.deviation or 0.0 for r in results) * 1e6:.2f} um')
    print(f'load average (1 min) {load:.2f} on {os.cpu_count()} CPUs')


if __name__ == '__main__':
    main()
