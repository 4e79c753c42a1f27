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

"""How many robots one machine hosts: N namespaced suites, every goal judged by the blade.

Run from the repository root with ``python -m benchmarks.bench_fleet [--robots 1 2 4]
[--duration 30] [--runs 5] [--hogs 2]``. For each N, :func:`frogleg_ros.clients.fleet.run_fleet`
starts suites ``/robot1`` ... ``/robotN`` (a plant in realtime mode, or ``--mode fast``, a
trajectory_generator and a compensator, every node its own process), measures their CPU over
an idle window, sends each robot a goal every ``--goal-period`` s (580 <-> 220 mm, the robots
staggered) for ``--duration`` s, and watches every robot's blade_pose as an outside client: a
goal counts as reached when the blade comes within 20 um of it. ``--hogs K`` runs K CPU-bound
processes beside the fleet.

Printed per run: the thread policies of each plant (only its sampling thread should be
realtime), each plant's lag (its summary line), the goals sent, reached (blade) and executed
(the plant's statuses), the CPU share of each kind of process idle and while moving (mean over
the robots), the load average; then how many runs had every goal of every robot reached. The
host's own 1 kHz timer loop (benchmarks.host_timer, ``--host-baseline``) can be measured
first. No asserts: the reader compares (target: every goal reached, one realtime thread per
plant, trajectory_generator idle <= 5 % of a core); test/test_fleet.py asserts the goals.
"""

from __future__ import annotations

import argparse
import os

from frogleg_ros.clients.fleet import cpu_hogs, KINDS, realtime_threads, run_fleet, summary_fields

__all__ = ['main']


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--robots', type=int, nargs='+', default=[1, 2, 4],
                   help='fleet sizes N to run, in order (default 1 2 4)')
    p.add_argument('--duration', type=float, default=30.0,
                   help='seconds of goals per run (default 30: 10 goals per robot)')
    p.add_argument('--goal-period', type=float, default=3.0,
                   help='seconds between two goals to one robot (default 3)')
    p.add_argument('--runs', type=int, default=1, help='runs per N, in a row (default 1)')
    p.add_argument('--hogs', type=int, default=0,
                   help='CPU-bound processes to run beside the fleet (default 0)')
    p.add_argument('--mode', choices=('realtime', 'fast'), default='realtime',
                   help="the plants' mode (default realtime)")
    p.add_argument('--idle', type=float, default=5.0,
                   help='seconds of idle CPU measurement before the goals (default 5)')
    p.add_argument('--no-watch', action='store_true',
                   help="do not subscribe the robots' blade_pose (nothing is judged)")
    p.add_argument('--controller', default='ltv', help="the compensators' controller (ltv)")
    p.add_argument('--host-baseline', type=float, default=0.0, metavar='SECONDS',
                   help="first measure the host's own timer jitter this long (default 0: skip)")
    p.add_argument('--late', action='store_true',
                   help="also print the plants' late-sample lines")
    return p.parse_args(argv)


def report(n: int, i: int, run, show_late: bool) -> None:
    """Print one run's figures."""
    print(f'N = {n}, run {i}: load average {run.load:.2f} (1 min) on {os.cpu_count()} CPUs')
    for k in sorted(run.sent):
        f = summary_fields(run.outputs.get(k, '')) or {}
        lag = (f'lag mean {f["mean_lag_ms"]} ms, p99 {f["p99_lag_ms"]} ms, max '
               f'{f["max_lag_ms"]} ms, later than 2 ms: {f["late_2ms"]} of {f["samples"]}'
               if 'max_lag_ms' in f else 'no lag figures (fast mode, or no summary line)')
        rt = realtime_threads(run.policies.get(k, []))
        print(f'  /robot{k}: goals sent {run.sent[k]}, reached {run.reached[k]} (blade), '
              f'executed {run.executed[k]} (statuses); {lag}')
        print(f'    plant threads: {len(run.policies.get(k, []))}, realtime: {len(rt)} '
              f'({", ".join(rt) or "none"})')
        problems = run.problems.get(k, [])
        if problems and run.reached[k] < run.sent[k]:
            print(f'    {len(problems)} WARN/ERROR statuses, the first: '
                  + ' | '.join(p[:160] for p in problems[:3]))
        if show_late:
            for line in run.outputs.get(k, '').splitlines():
                if line.startswith('plant late'):
                    print('    ' + line)
    for kind in KINDS:
        idle = [v for (k, kk), v in run.cpu_idle.items() if kk == kind]
        moving = [v for (k, kk), v in run.cpu_moving.items() if kk == kind]
        print(f'  {kind}: {100 * sum(idle) / len(idle):.1f} % of a core idle, '
              f'{100 * sum(moving) / len(moving):.1f} % moving (mean of {len(idle)})')
    print(f'  every goal reached: {"yes" if run.all_reached else "NO"}', flush=True)


def main(argv=None) -> None:
    """Run the fleets and print their figures."""
    opts = parse_args(argv)
    if opts.host_baseline > 0:
        from benchmarks.host_timer import describe, timer_jitter
        print(describe(timer_jitter(opts.host_baseline), opts.host_baseline), flush=True)
    with cpu_hogs(opts.hogs):
        if opts.hogs:
            print(f'{opts.hogs} CPU-bound processes run beside the fleet', flush=True)
        for n in opts.robots:
            good = 0
            for i in range(1, opts.runs + 1):
                run = run_fleet(n, opts.duration, opts.goal_period, opts.controller, opts.mode,
                                opts.idle, watch=not opts.no_watch)
                report(n, i, run, opts.late)
                good += run.all_reached
            print(f'N = {n}: every goal reached in {good} of {opts.runs} runs', flush=True)


if __name__ == '__main__':
    main()
