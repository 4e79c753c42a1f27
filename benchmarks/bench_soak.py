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

"""Soak: many goals through the node processes in fast mode; does anything leak or drift?

Run from the repository root with ``python -m benchmarks.bench_soak [--goals 1000]``. Starts
the plant (fast mode, as fast as it can, publishing ``/clock``), trajectory_generator and
compensator, each in its own process, and sends goals one after another (cycling through
:data:`RADII`), each once the previous reference's settle tail is over on the simulated clock.
For every goal it checks, joined on the integer-ns stamps, that a reference was published, that
the plant executed its command (the plant's report names the reference's stamp) and how far the
blade is from the goal at the end of the settle tail. Printed: goals executed of sent, the worst
settle error, each node's resident memory (VmRSS) at the start, after the warm-up
(``--warmup`` goals) and at the end, and the change after the warm-up. The test suite runs a
short form (:func:`soak`, a few dozen goals). Nothing is asserted here.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time
from typing import Callable

from frogleg_ros.clients.processes import stop_nodes

REPO_ROOT = Path(__file__).resolve().parent.parent
CONFIG = REPO_ROOT / 'config' / 'frogleg.yaml'
NODES = ('plant', 'trajectory_generator', 'compensator')
#: Goal radii [m], cycled: every consecutive pair is a move of 40 to 360 mm (mostly short, so
#: that a thousand goals take minutes of simulated time, not hours).
RADII = (0.30, 0.26, 0.34, 0.28, 0.36, 0.32, 0.22, 0.58)

__all__ = ['RADII', 'SoakResult', 'main', 'rss_kib', 'soak', 'start_nodes']


def rss_kib(pid: int) -> int:
    """Resident set size of a process, KiB (VmRSS of /proc/<pid>/status)."""
    with open(f'/proc/{pid}/status', encoding='ascii') as status:
        for line in status:
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    raise RuntimeError(f'no VmRSS for process {pid}')


@dataclass
class SoakResult:
    """What a soak run saw.

    :ivar sent: goals sent.
    :ivar executed: goals whose command the plant executed and whose blade settled.
    :ivar settle_errors_m: per goal, |r - goal| at the end of its settle tail [m].
    :ivar rss_kib: per node, RSS at start, after the warm-up and at the end [KiB].
    :ivar alive: per node, whether its process was still running at the end.
    :ivar problems: what went wrong, per goal (missing reference, not executed, ...).
    """

    sent: int = 0
    executed: int = 0
    settle_errors_m: list[float] = field(default_factory=list)
    rss_kib: dict[str, list[int]] = field(default_factory=dict)
    alive: dict[str, bool] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)

    @property
    def worst_settle_error_m(self) -> float:
        """The largest settle error [m] (nan if none was measured)."""
        return max(self.settle_errors_m) if self.settle_errors_m else float('nan')

    def rss_change_after_warmup(self, node: str) -> float:
        """RSS at the end over RSS after the warm-up, minus 1."""
        values = self.rss_kib[node]
        return values[-1] / values[1] - 1.0


def start_nodes(workdir: Path, namespace: str, env: dict) -> dict[str, subprocess.Popen]:
    """Start :data:`NODES` as processes under ``namespace`` (plant in fast mode, as fast as
    it can; the others on its ``/clock``), logs in ``workdir``."""
    import yaml
    overrides = workdir / 'overrides.yaml'
    overrides.write_text(yaml.safe_dump({'/**/plant': {'ros__parameters': {
        'mode': 'fast', 'real_time_factor': 0.0}}}))
    common = ['--params-file', str(CONFIG), '--params-file', str(overrides),
              '-r', f'__ns:={namespace}']
    procs = {}
    for node in NODES:
        sim = [] if node == 'plant' else ['-p', 'use_sim_time:=true']
        procs[node] = subprocess.Popen(
            [sys.executable, '-m', f'frogleg_ros.nodes.{node}', '--ros-args'] + common + sim,
            env=env, stdout=(workdir / f'{node}.log').open('w'), stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL)
    return procs


def soak(goals: int, warmup: int = 10, namespace: str | None = None,
         say: Callable[[str], None] = lambda line: None, timeout: float = 60.0,
         workdir: Path | None = None, start_timeout: float = 180.0) -> SoakResult:
    """Send ``goals`` goals through freshly started node processes; see the module docstring.

    :param warmup: goals after which the "warm" RSS is taken.
    :param timeout: wall-clock bound of every wait for a goal, s.
    :param start_timeout: wall-clock bound of the wait for the nodes to start and match, s.
    :param workdir: where the node logs go (default: a temporary directory, removed).
    """
    if workdir is None:
        with tempfile.TemporaryDirectory(prefix='soak_') as tmp:
            return soak(goals, warmup, namespace, say, timeout, Path(tmp), start_timeout)
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    import numpy as np
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from trajectory_msgs.msg import JointTrajectory

    from frogleg_ros.core.diagnostics import COMMAND_STAMP, parse_stamp, stamp_ns, START

    namespace = namespace or f'/soak{os.getpid()}'
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO_ROOT), env.get('PYTHONPATH')) if p)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    result = SoakResult()
    procs = start_nodes(workdir, namespace, env)
    result.rss_kib = {name: [] for name in procs}
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node('soak', namespace=namespace, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    refs: list[tuple[int, int, float]] = []   # (stamp ns, end ns, goal r)
    executed: dict[int, int] = {}            # reference stamp -> when the plant executed it
    pose: list[tuple[int, float]] = []       # the last blade_pose (stamp ns, r)

    def on_ref(msg: JointTrajectory) -> None:
        t_end = msg.points[-1].time_from_start
        start = stamp_ns(msg.header.stamp)
        refs.append((start, start + stamp_ns(t_end), float(msg.points[-1].positions[0])))

    def on_diag(msg: DiagnosticArray) -> None:
        for st in msg.status:
            kv = {v.key: v.value for v in st.values}
            if COMMAND_STAMP in kv and START in kv:
                try:
                    executed[parse_stamp(kv[COMMAND_STAMP])] = parse_stamp(kv[START])
                except ValueError:
                    continue

    def on_pose(msg: PoseStamped) -> None:
        pose[:] = [(stamp_ns(msg.header.stamp), float(np.hypot(msg.pose.position.x,
                                                               msg.pose.position.y)))]

    node.create_subscription(JointTrajectory, 'reference', on_ref, QoSProfile(depth=100))
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, QoSProfile(depth=1000))
    node.create_subscription(PoseStamped, 'blade_pose', on_pose, QoSProfile(depth=1000))
    goal_pub = node.create_publisher(PoseStamped, 'goal', QoSProfile(depth=10))

    def spin_until(condition: Callable[[], bool], what: str, bound: float = timeout) -> bool:
        deadline = time.monotonic() + bound
        while not condition():
            if time.monotonic() > deadline:
                result.problems.append(f'timed out after {bound:g} s waiting for {what}')
                return False
            if any(p.poll() is not None for p in procs.values()):
                dead = [n for n, p in procs.items() if p.poll() is not None]
                result.problems.append(f'{dead} died while waiting for {what}')
                return False
            executor.spin_once(timeout_sec=0.01)
        return True

    def take_rss() -> None:
        for name, p in procs.items():
            result.rss_kib[name].append(rss_kib(p.pid))

    try:
        ready = spin_until(lambda: bool(pose) and node.count_subscribers('goal') >= 1
                           and node.count_subscribers('command') >= 1
                           and node.count_subscribers('reference') >= 2,
                           'the nodes to start and match', start_timeout)
        if ready:
            settle = time.monotonic() + 3.0   # let the other nodes' pairs match too
            spin_until(lambda: time.monotonic() > settle, 'discovery to settle')
            take_rss()
        for i in range(goals if ready else 0):
            if i == warmup:
                take_rss()
            r = RADII[i % len(RADII)]
            if abs(pose[0][1] - r) < 1e-6:
                r = RADII[(i + 1) % len(RADII)]
            n_refs = len(refs)
            msg = PoseStamped()
            msg.header.frame_id = 'frogleg_base'
            msg.pose.position.x = r
            msg.pose.orientation.w = 1.0
            goal_pub.publish(msg)
            result.sent += 1
            if not spin_until(lambda: len(refs) > n_refs, f'the reference of goal {i}'):
                break
            stamp, end, goal_r = refs[-1]
            if not spin_until(lambda: stamp in executed, f'the plant executing goal {i}'):
                result.problems[-1] += f' (r = {r:g} m): not executed'
                continue
            # a command that arrived late is executed from then (shifted): wait for its end
            end += executed[stamp] - stamp
            if not spin_until(lambda: pose[0][0] >= end, f'the end of goal {i}\'s move'):
                break
            result.settle_errors_m.append(abs(pose[0][1] - goal_r))
            result.executed += 1
            if (i + 1) % 100 == 0 or i + 1 == goals:
                say(f'{i + 1} goals, {result.executed} executed, worst settle error '
                    f'{result.worst_settle_error_m * 1e6:.2f} um')
        if ready:
            if len(result.rss_kib['plant']) < 2:
                take_rss()
            take_rss()
    finally:
        result.alive = {name: p.poll() is None for name, p in procs.items()}
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        # SIGTERM: run in the background of a non-interactive shell, the nodes ignore SIGINT
        stop_nodes(procs, timeout=20.0, signum=signal.SIGTERM)
    return result


def main(argv: list[str] | None = None) -> None:
    """Run the soak and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--goals', type=int, default=1000, help='goals to send')
    parser.add_argument('--warmup', type=int, default=50,
                        help='goals before the warm RSS is taken')
    args = parser.parse_args(argv)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', '74')
    begin = time.monotonic()
    result = soak(args.goals, args.warmup, say=lambda line: print(line, flush=True))
    print(f'{result.executed} of {result.sent} goals executed ({args.goals} asked) in '
          f'{time.monotonic() - begin:.0f} s; worst settle error '
          f'{result.worst_settle_error_m * 1e6:.2f} um')
    print(f'{"node":<22}{"RSS start":>12}{"after warm-up":>15}{"end":>12}{"change":>9}')
    for name, values in result.rss_kib.items():
        if len(values) >= 3:
            print(f'{name:<22}{values[0] / 1024:>9.1f} MiB{values[1] / 1024:>11.1f} MiB'
                  f'{values[2] / 1024:>8.1f} MiB{result.rss_change_after_warmup(name):>+9.1%}')
    print(f'nodes still running: {result.alive}')
    for problem in result.problems[:20]:
        print(f'problem: {problem}')


if __name__ == '__main__':
    main()
