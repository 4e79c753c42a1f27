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

"""Restarts and lost messages, with the nodes as separate processes over DDS (loopback).

plant, trajectory_generator and compensator each run in a process under a namespace of this
test's own; the test SIGKILLs and restarts each of them, at rest and during a move, loses a
reference (a goal sent while the compensator is down) and runs two compensators at once.
After each fault the next goal must settle: the blade (``blade_pose``) at the end of the
goal's reference (its settle tail, 0.5 s after the motion) within 20 um of the goal. The
numbers are printed (``pytest -s``).

Every wait is bounded and ends on a condition: a restarted node is up when it answers a
parameter request (a killed one's endpoints stay in the others' discovery caches, so seeing
its topics proves nothing), and each goal is followed until the plant reports its command
accepted and the blade reaches the end of its reference. Each goal is sent ONCE: a restarted
process's endpoints can take a moment longer to match the other processes than to answer this
test, and the nodes' delivery rule (:mod:`frogleg_ros.ros.delivery`: trajectory_generator holds
a goal, the compensator a command, until the publisher has matched its subscribers) is what
keeps the first move after a restart from being lost. The test's own goal publisher follows
the same rule, and after a trajectory_generator restart it also waits until it has matched a
new subscription (the killed generator's stays matched for a while).
"""

from __future__ import annotations

from collections import Counter, deque
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import pytest
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.context import Context
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.clients.processes import write_overrides
from frogleg_ros.core import diagnostics
from frogleg_ros.core.messages import REFERENCE_JOINTS, trajectory_to_arrays
from frogleg_ros.ros.delivery import unmatched

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'frogleg.yaml'
TOLERANCE = 20e-6    # m: the blade at the end of the next goal's reference
TIMEOUT = 90.0       # s: the longest any one wait may take (a loaded 2-core machine)
NS = 1_000_000_000
#: s of plant time after a command's start with no word on it from the plant: it was lost
LOST_AFTER = 10.0


class Suite:
    """The node processes, and an observer node in this process (goals out; references,
    commands, blade_pose and /diagnostics in)."""

    def __init__(self, tmp_path: Path, mode: str) -> None:
        self.tmp = tmp_path
        self.ns = f'/faults{os.getpid()}{mode}'
        self.fast = mode == 'fast'
        self.overrides = write_overrides(tmp_path / 'overrides.yaml', {
            'plant': {'mode': mode, 'realtime_priority': 0,
                      **({'real_time_factor': 3.0} if self.fast else {})}})
        self.procs: dict[str, subprocess.Popen] = {}
        self.ctx = Context()
        rclpy.init(context=self.ctx)
        extra = [Parameter('use_sim_time', value=True)] if self.fast else []
        self.node = rclpy.create_node('faults', namespace=self.ns, context=self.ctx,
                                      parameter_overrides=extra)
        self.refs: list = []          # (stamp ns, Points)
        self.commands: list[int] = []  # stamps
        self.pose: deque = deque(maxlen=5000)   # (stamp ns, x, y), the latest
        self.samples = 0
        self.status_from = 0     # statuses of the running plant start here
        self.statuses: list[DiagnosticStatus] = []
        self.node.create_subscription(JointTrajectory, 'reference', self._on_ref, 10)
        self.node.create_subscription(JointTrajectory, 'command', self._on_cmd, 10)
        self.node.create_subscription(PoseStamped, 'blade_pose', self._on_pose,
                                      QoSProfile(depth=1000))
        self.node.create_subscription(DiagnosticArray, '/diagnostics',
                                      lambda m: self.statuses.extend(m.status), 100)
        #: subscriptions the goal publisher has matched so far (a restarted generator's is new)
        self.goal_matches = 0
        self.matches_at_launch: dict[str, int] = {}
        self.goal_pub = self.node.create_publisher(
            PoseStamped, 'goal', 10, event_callbacks=PublisherEventCallbacks(
                matched=lambda info: setattr(self, 'goal_matches', info.total_count)))
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.results: list[tuple[str, float]] = []
        self.lost_stamp: int | None = None   # the reference of the goal lost in step 2

    # -- observing ---------------------------------------------------------------------------

    def _on_ref(self, msg: JointTrajectory) -> None:
        self.refs.append((diagnostics.stamp_ns(msg.header.stamp),
                          trajectory_to_arrays(msg, REFERENCE_JOINTS).points))

    def _on_cmd(self, msg: JointTrajectory) -> None:
        self.commands.append(diagnostics.stamp_ns(msg.header.stamp))

    def _on_pose(self, msg: PoseStamped) -> None:
        self.samples += 1
        self.pose.append((diagnostics.stamp_ns(msg.header.stamp),
                          msg.pose.position.x, msg.pose.position.y))

    def spin_until(self, cond, what: str, timeout: float = TIMEOUT, alive=True) -> None:
        deadline = time.monotonic() + timeout
        while not cond():
            if alive:
                dead = [n for n, p in self.procs.items() if p.poll() is not None]
                assert not dead, f'{dead} exited: ' + ''.join(
                    self.log(n)[-3000:] for n in dead)
            assert time.monotonic() < deadline, f'timed out after {timeout} s waiting for ' \
                f'{what}; references {len(self.refs)}, commands {len(self.commands)}'
            self.executor.spin_once(timeout_sec=0.02)

    def log(self, name: str) -> str:
        return (self.tmp / f'{name}.log').read_text(errors='replace')

    def accepted(self, stamp_ns: int) -> list[DiagnosticStatus]:
        """The plant's statuses about the command with this stamp."""
        key, value = diagnostics.COMMAND_STAMP, diagnostics.format_stamp(stamp_ns)
        return [s for s in self.statuses[self.status_from:] if s.name == f'{self.ns}/plant'
                and any(kv.key == key and kv.value == value for kv in s.values)]

    def lost_reported(self, stamp_ns: int) -> bool:
        """Whether trajectory_generator reported the reference with this stamp lost."""
        value = diagnostics.format_stamp(stamp_ns)
        return any(s.name == f'{self.ns}/trajectory_generator'
                   and s.level == DiagnosticStatus.ERROR and 'taken as lost' in s.message
                   and any(kv.key == diagnostics.REFERENCE_STAMP and kv.value == value
                           for kv in s.values) for s in self.statuses)

    def warnings(self, node: str) -> list[str]:
        return [s.message for s in self.statuses if s.name == f'{self.ns}/{node}'
                and s.level == DiagnosticStatus.WARN]

    # -- processes ---------------------------------------------------------------------------

    def start(self, *names: str, node: str | None = None) -> None:
        """Start node processes (``node``: the name of a single one, default the
        executable's) and wait until each answers a parameter request."""
        for name in names:
            self._launch(name, node or name)
        for name in names:
            self._wait_up(name, node or name)

    def _launch(self, name: str, node: str) -> None:
        env = dict(os.environ,
                   PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
        args = ['-p', 'use_sim_time:=true'] if self.fast and name != 'plant' else []
        self.matches_at_launch[node] = self.goal_matches
        with open(self.tmp / f'{node}.log', 'a') as log:
            self.procs[node] = subprocess.Popen(
                [sys.executable, '-m', f'frogleg_ros.nodes.{name}', '--ros-args',
                 '--params-file', str(CONFIG), '--params-file', str(self.overrides),
                 '-r', f'__ns:={self.ns}', '-r', f'__node:={node}'] + args,
                env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)

    def _wait_up(self, name: str, node: str) -> None:
        matches = self.matches_at_launch.pop(node, 0)
        client = self.node.create_client(GetParameters, f'{self.ns}/{node}/get_parameters')
        try:
            futures = []
            deadline = time.monotonic() + TIMEOUT
            asked = -math.inf
            while not any(f.done() for f in futures):
                assert time.monotonic() < deadline, f'{node} did not answer: {self.log(node)}'
                assert self.procs[node].poll() is None, self.log(node)
                # a request goes to the servers matched when it is sent (a killed one's
                # stays matched for a while): ask again until the new one answers
                if client.service_is_ready() and time.monotonic() > asked + 0.5:
                    asked = time.monotonic()
                    futures.append(client.call_async(
                        GetParameters.Request(names=['use_sim_time'])))
                self.executor.spin_once(timeout_sec=0.05)
        finally:
            self.node.destroy_client(client)
        if name == 'trajectory_generator':
            # the killed generator's subscription stays matched for a while: a goal is sent
            # once the new one's is matched too
            self.spin_until(lambda: self.goal_matches > matches,
                            "the goal publisher to match the new generator's subscription")
        if name == 'plant':
            # a fast-mode plant's time starts at 0 again: what the last one did must not be
            # taken for what this one does (stamps repeat)
            self.pose.clear()
            self.commands.clear()
            self.status_from = len(self.statuses)
            fresh = self.samples
            self.spin_until(lambda: self.samples > fresh + 10, 'the new plant\'s samples')

    def kill(self, node: str) -> None:
        """SIGKILL, as a crash."""
        proc = self.procs.pop(node)
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)

    def stop(self) -> None:
        for proc in self.procs.values():
            proc.send_signal(signal.SIGTERM)
        for proc in self.procs.values():
            try:
                proc.wait(20)
            except subprocess.TimeoutExpired:
                proc.kill()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)

    # -- goals -------------------------------------------------------------------------------

    def send(self, r: float, theta: float = 0.0) -> int:
        """Publish a goal; returns how many references had arrived before it."""
        msg = PoseStamped()
        msg.header.frame_id = 'frogleg_base'
        msg.pose.position.x, msg.pose.position.y = r * math.cos(theta), r * math.sin(theta)
        msg.pose.orientation.w = 1.0
        n = len(self.refs)
        self.spin_until(lambda: unmatched(self.node, self.goal_pub) is None,
                        'the goal publisher to match the generator')
        self.goal_pub.publish(msg)
        return n

    def reference_for(self, before: int, r: float, theta: float = 0.0):
        """Wait for the (last) reference of a goal sent after ``before`` references."""
        def found():
            return any(abs(a.p[-1, 0] - r) < 1e-9 and abs(a.p[-1, 1] - theta) < 1e-9
                       for _, a in self.refs[before:])
        self.spin_until(found, f'the reference to r = {r}, theta = {theta}')
        return next((s, a) for s, a in reversed(self.refs[before:])
                    if abs(a.p[-1, 0] - r) < 1e-9 and abs(a.p[-1, 1] - theta) < 1e-9)

    def settle(self, label: str, before: int, r: float, theta: float = 0.0) -> float:
        """Wait for the goal's move to end; returns and records the blade's error there."""
        stamp, ref = self.reference_for(before, r, theta)
        self.spin_until(lambda: self.accepted(stamp) or (
            self.pose and self.pose[-1][0] > stamp + LOST_AFTER * NS),
            f'the plant to take the command {stamp}')
        assert self.accepted(stamp), (
            f'{label}: the goal was lost: the plant said nothing of its command {stamp} '
            f'{LOST_AFTER} s after its start (the compensator '
            f'{"published" if stamp in self.commands else "never published"} it)')
        refused = [st.message for st in self.accepted(stamp)
                   if st.level == DiagnosticStatus.ERROR]
        assert not refused, f'{label}: the plant refused the command: {refused}'
        # when the plant executed it (later than its stamp if the command came late)
        start = max(diagnostics.parse_stamp(kv.value) for st in self.accepted(stamp)
                    for kv in st.values if kv.key == diagnostics.START)
        end = start + round(float(ref.t[-1]) * NS)
        self.spin_until(lambda: self.pose and self.pose[-1][0] >= end, f'the move to {r} to end')
        _, x, y = min(self.pose, key=lambda s: abs(s[0] - end))
        error = math.hypot(x - r * math.cos(theta), y - r * math.sin(theta))
        self.results.append((label, error))
        return error

    def move(self, label: str, r: float, theta: float = 0.0) -> float:
        """Send a goal once and return the blade's error at its end."""
        before = self.send(r, theta)
        return self.settle(label, before, r, theta)

    def mid_move(self, r: float) -> tuple[int, int]:
        """Send a goal and wait until its move is running on the plant: (before, stamp)."""
        before = self.send(r)
        stamp, _ = self.reference_for(before, r)
        self.spin_until(lambda: self.accepted(stamp), 'the plant to take the command')
        self.spin_until(lambda: self.pose and self.pose[-1][0] > stamp + 0.2 * NS,
                        'the move to run')
        return before, stamp


@pytest.fixture(params=['realtime', 'fast'])
def suite(request, tmp_path):
    s = Suite(tmp_path, request.param)
    try:
        s.start('plant', 'trajectory_generator', 'compensator')
        yield s
    finally:
        s.stop()
        print(f'\n{request.param} plant: blade error at the end of each goal after a fault:')
        for label, error in s.results:
            print(f'  {label:60s} {error * 1e6:8.3f} um')
        # what the delivery rule did (frogleg_ros/ros/delivery.py), from the nodes' logs
        logs = {n: s.log(n) for n in ('trajectory_generator', 'compensator', 'compensator_b')
                if (tmp_path / f'{n}.log').exists()}
        gen = logs.get('trajectory_generator', '')
        copies = Counter(stamp for stamp, _ in s.refs)
        lost = copies.pop(s.lost_stamp, 1) - 1
        again = {stamp: n - 1 for stamp, n in copies.items() if n > 1}
        print(f"  goals held for reference to match: {gen.count('waits: /')}; commands held "
              f"for command to match: {sum(log.count(' held: ') for log in logs.values())}; "
              f'references published again: {lost} of the goal lost in step 2, '
              f'{sum(again.values())} of {len(again)} references after a restart')


@pytest.mark.slow
def test_every_fault_is_followed_by_a_goal_that_settles(suite):
    s = suite
    # 1. a normal move
    assert s.move('1 normal move to 0.30 m', 0.30) < TOLERANCE
    # 2. compensator killed, a goal lost, compensator back, a goal
    s.kill('compensator')
    lost = s.send(0.36)
    stamp, _ = s.reference_for(lost, 0.36)      # planned and published: nobody executes it
    s.lost_stamp = stamp
    # the generator publishes it again until delivery_timeout, then reports it lost: the
    # compensator comes back after that, so this goal never runs
    s.spin_until(lambda: s.lost_reported(stamp), 'the generator to report the goal lost')
    s.start('compensator')
    assert s.move('2 compensator killed, goal lost, back: to 0.40 m', 0.40) < TOLERANCE
    assert any('re-synchronised' in w for w in s.warnings('trajectory_generator'))
    # 3. trajectory_generator and 4. plant (its arm starts at initial_r again) killed at rest,
    # then each of the three killed during a move (after its command reached the plant)
    faults = [(None, 'trajectory_generator', 0.33, 'at rest'), (None, 'plant', 0.30, 'at rest'),
              (0.40, 'compensator', 0.35, 'mid-move'),
              (0.45, 'trajectory_generator', 0.38, 'mid-move'),
              (0.50, 'plant', 0.30, 'mid-move')]
    for step, (moving_to, node, goal, when) in enumerate(faults, start=3):
        if moving_to is not None:
            s.mid_move(moving_to)
        s.kill(node)
        s.start(node)
        assert s.move(f'{step} {node} killed {when}, back: to {goal} m', goal) < TOLERANCE

    # two compensators: each reference's command arrives twice and is executed once (until
    # the new one has matched the generator and the plant, only one command arrives: goals
    # go on until one reference's command has come twice)
    s.start('compensator', node='compensator_b')
    for r in (0.42, 0.32) * 4:
        before = s.send(r)
        stamp, _ = s.reference_for(before, r)
        s.spin_until(lambda: s.accepted(stamp) or (s.pose and s.pose[-1][0] > stamp + 2 * NS),
                     'the plant\'s word on the command')
        # both copies and the plant's word on each, or 2 s of plant time for the second (the
        # word on the first alone, waited for before, would end this wait before the second
        # copy came)
        s.spin_until(lambda: (s.commands.count(stamp) == 2 and len(s.accepted(stamp)) == 2) or (
            s.pose and s.pose[-1][0] > stamp + 2 * NS), 'the plant\'s word on each copy')
        if s.commands.count(stamp) == 2 and len(s.accepted(stamp)) == 2:
            break
        s.settle(f'8 two compensators, one command arrived: to {r} m', before, r)
    else:
        pytest.fail('no command arrived twice from two compensators')
    # one copy executed (OK, or a WARN if it came late and was shifted), the other dropped
    said = s.accepted(stamp)
    assert not [st for st in said if st.level == DiagnosticStatus.ERROR], said
    assert sum('executed once, this copy dropped' in st.message for st in said) == 1, said
    assert s.settle(f'8 two compensators, both commands arrived: to {r} m', before, r) \
        < TOLERANCE
