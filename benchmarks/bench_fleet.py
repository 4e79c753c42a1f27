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

"""How many realtime robots one machine hosts: N namespaced suites in one ROS domain.

Run from the repository root with ``python -m benchmarks.bench_fleet [--robots 1 2 4 6]
[--duration 40]``. For each N, suites ``/robot1`` ... ``/robotN`` start, each a plant in
realtime mode (``SCHED_FIFO`` at its ``realtime_priority``, as the executable sets it up), a
trajectory_generator and a compensator (LTV FBS), every node its own process, all in the
domain of ``ROS_DOMAIN_ID`` with discovery on this machine (``config/frogleg.yaml``, plus the
namespace). When every suite's goal subscriber and command publisher are up (and 3 s for the
writers to match), this process sends each robot a goal every ``--goal-period`` s (220 <->
580 mm, the robots staggered) for ``--duration`` s, then stops every node with SIGINT.

Printed per N: every plant's lag over its whole run (published - due on the wall clock: mean,
p99, max, samples later than 2 ms, from the summary line it prints at shutdown), the goals
sent and commands it executed, the CPU share of each kind of process (mean over the robots,
over the driven window), the load average, and then the largest N with no sample later than
2 ms. The host's own 1 kHz timer loop (benchmarks.host_timer, ``--host-baseline``) is measured
first: on this VM it stalls at one phase of every 100 ms, and each plant's late iterations are
counted by whether they were due in that tenth of the period; the last line is the largest N
whose plants had no late sample anywhere else (none of their own making). The plants' own
account of their late samples (when, where the time went, what coincided) is printed with
``--late``. No asserts: the reader compares (target: N >= 4).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import tempfile
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

__all__ = ['main']

ROOT = Path(__file__).resolve().parent.parent
KINDS = ('trajectory_generator', 'compensator', 'plant')
GOALS = (0.58, 0.22)
_TICK = os.sysconf('SC_CLK_TCK')


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--robots', type=int, nargs='+', default=[1, 2, 4, 6],
                   help='fleet sizes N to run, in order (default 1 2 4 6)')
    p.add_argument('--duration', type=float, default=40.0,
                   help='seconds of goals per N (default 40)')
    p.add_argument('--goal-period', type=float, default=3.0,
                   help='seconds between two goals to one robot (default 3)')
    p.add_argument('--controller', default='ltv', help="the compensators' controller (ltv)")
    p.add_argument('--host-baseline', type=float, default=20.0, metavar='SECONDS',
                   help='first measure the host\'s own timer jitter this long (0: skip)')
    p.add_argument('--late', action='store_true',
                   help="also print the plants' late-sample lines")
    return p.parse_args(argv)


def _cpu_ticks(pid: int) -> int:
    """utime + stime of a process [clock ticks] (0 if it is gone)."""
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return 0
    fields = stat[stat.rindex(')') + 2:].split()
    return int(fields[11]) + int(fields[12])


def start_suites(n: int, controller: str, env: dict) -> dict[tuple[int, str], subprocess.Popen]:
    """The N suites' processes; plants last, so that their lag is not the others' start."""
    cfg = str(ROOT / 'config' / 'frogleg.yaml')
    from frogleg_ros.tools.run_suite import write_overrides
    overrides = write_overrides(Path(tempfile.mkdtemp()) / 'overrides.yaml',
                                {'compensator': {'controller': controller},
                                 'plant': {'mode': 'realtime'}})
    procs = {}
    for kind in KINDS:
        for k in range(1, n + 1):
            procs[(k, kind)] = subprocess.Popen(
                [sys.executable, '-m', f'frogleg_ros.nodes.{kind}', '--ros-args',
                 '--params-file', cfg, '--params-file', str(overrides),
                 '-r', f'__ns:=/robot{k}'], env=env, stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE if kind == 'plant' else subprocess.DEVNULL,
                stderr=subprocess.DEVNULL, text=True,
                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    return procs


def stop(procs: dict) -> dict[int, str]:
    """SIGINT to every process; the plants' stdout by robot."""
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    out = {}
    for (k, kind), p in procs.items():
        try:
            text, _ = p.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            text, _ = p.communicate()
        if kind == 'plant':
            out[k] = text or ''
    return out


def drive(n: int, opts) -> dict:
    """Run one fleet of ``n`` robots; what each plant printed and the CPU per process."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONPATH=os.pathsep.join(p for p in (str(ROOT), os.environ.get('PYTHONPATH'))
                                          if p))
    procs = start_suites(n, opts.controller, env)
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node('bench_fleet', context=context)
    executed = {k: 0 for k in range(1, n + 1)}

    def on_diagnostics(msg):
        for s in msg.status:
            robot = re.fullmatch(r'/robot(\d+)/plant', s.name)
            # a scheduled command's status (OK, or WARN when shifted or jumping) has its start
            if robot and s.level != DiagnosticStatus.ERROR \
                    and any(kv.key == 'start' for kv in s.values):
                executed[int(robot.group(1))] += 1

    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 100)
    goals = {k: node.create_publisher(PoseStamped, f'/robot{k}/goal', 10)
             for k in range(1, n + 1)}
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    sent = {k: 0 for k in range(1, n + 1)}
    try:
        deadline = time.monotonic() + 60.0 + 15.0 * n
        while not all(node.count_subscribers(f'/robot{k}/goal') >= 1
                      and node.count_publishers(f'/robot{k}/command') >= 1
                      and node.count_publishers(f'/robot{k}/joint_states') >= 1
                      for k in range(1, n + 1)):
            dead = [key for key, p in procs.items() if p.poll() is not None]
            if dead or time.monotonic() > deadline:
                raise RuntimeError(f'the suites did not come up (exited: {dead})')
            executor.spin_once(timeout_sec=0.1)
        settle = time.monotonic() + 3.0    # matched here is not yet matched there
        while time.monotonic() < settle:
            executor.spin_once(timeout_sec=0.05)
        cpu0 = {key: _cpu_ticks(p.pid) for key, p in procs.items()}
        t0 = time.monotonic()
        while (elapsed := time.monotonic() - t0) < opts.duration:
            for k in range(1, n + 1):
                # robot k's goals every goal_period, robots spread over the period
                due = (elapsed - (k - 1) * opts.goal_period / n) // opts.goal_period + 1
                if sent[k] < due:
                    msg = PoseStamped()
                    msg.header.frame_id = 'frogleg_base'
                    msg.pose.position.x = GOALS[sent[k] % 2]
                    msg.pose.orientation.w = 1.0
                    goals[k].publish(msg)
                    sent[k] += 1
            executor.spin_once(timeout_sec=0.02)
        wall = time.monotonic() - t0
        cpu = {key: (_cpu_ticks(p.pid) - cpu0[key]) / _TICK / wall for key, p in procs.items()}
        load = os.getloadavg()[0]
    finally:
        outputs = stop(procs)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return {'outputs': outputs, 'cpu': cpu, 'sent': sent, 'executed': executed, 'load': load}


_PHASES = re.compile(r'late iterations by when they were due .*?: \[([\d, ]+)\]')


def _phases(text: str) -> list[int] | None:
    """The plant's late iterations per tenth of a 100 ms period (its 'plant late' line)."""
    m = _PHASES.search(text)
    return None if m is None else [int(v) for v in m.group(1).split(',')]


def report(n: int, run: dict, show_late: bool, host_tenth: int | None = None
           ) -> tuple[bool, bool]:
    """Print one fleet's figures: whether no plant had a sample later than 2 ms, and whether
    every plant's late iterations were due in the tenth of the 100 ms period where the host's
    own timer loop stalls (``host_tenth``, from benchmarks.host_timer; None: not measured)."""
    print(f'N = {n}: {n} robot(s), load average {run["load"]:.2f} (1 min) on '
          f'{os.cpu_count()} CPUs')
    clean = True
    host_only = host_tenth is not None
    for k in range(1, n + 1):
        text = run['outputs'].get(k, '')
        summary = next((line for line in text.splitlines()
                        if line.startswith('plant summary')), None)
        if summary is None:
            print(f'  /robot{k}: the plant printed no summary line')
            clean = False
            continue
        f = dict(re.findall(r'(\w+)=([-\d.]+)', summary))
        late = int(f['late_2ms'])
        clean = clean and late == 0
        phases = _phases(text) or [0] * 10
        elsewhere = sum(phases) - (phases[host_tenth] if host_tenth is not None else 0)
        host_only = host_only and elsewhere == 0
        where = '' if host_tenth is None else (
            f'; late iterations {sum(phases)}, {sum(phases) - elsewhere} of them due in the '
            f"host's stall tenth of the 100 ms period, {elsewhere} elsewhere")
        print(f'  /robot{k}: lag mean {f["mean_lag_ms"]} ms, p99 {f["p99_lag_ms"]} ms, max '
              f'{f["max_lag_ms"]} ms, later than 2 ms: {late} of {f["samples"]} samples; '
              f'goals {run["sent"][k]}, commands executed {run["executed"][k]}{where}')
        if show_late:
            for line in text.splitlines():
                if line.startswith('plant late'):
                    print('    ' + line)
    for kind in KINDS:
        shares = [share for (k, kk), share in run['cpu'].items() if kk == kind]
        print(f'  {kind}: {100 * sum(shares) / len(shares):.1f} % of a core each (mean of '
              f'{len(shares)})')
    print(f'  N = {n}: ' + ('no sample later than 2 ms' if clean else
                            'samples later than 2 ms'), flush=True)
    return clean, host_only


def main(argv=None) -> None:
    """Run the fleets and print their figures."""
    opts = parse_args(argv)
    host_tenth = None
    if opts.host_baseline > 0:
        from benchmarks.host_timer import describe, timer_jitter
        host = timer_jitter(opts.host_baseline)
        print(describe(host, opts.host_baseline), flush=True)
        if sum(host['phases']):
            host_tenth = max(range(len(host['phases'])), key=host['phases'].__getitem__)
    best = best_own = 0
    for n in opts.robots:
        clean, host_only = report(n, drive(n, opts), opts.late, host_tenth)
        if clean:
            best = max(best, n)
        if clean or host_only:
            best_own = max(best_own, n)
    print(f'largest N with no sample later than 2 ms: {best} (of {opts.robots})')
    if host_tenth is not None:
        print("largest N whose plants' late samples all came when the host's own timer loop "
              f'stalls (its tenth {host_tenth} of every 100 ms): {best_own} (not the target\'s '
              'count, which the host itself fails)')


if __name__ == '__main__':
    main()
