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

"""Fuzz and soak over the node processes: bad input never moves the arm or kills a node.

The plant (fast mode), trajectory_generator and compensator run as processes
(:func:`benchmarks.bench_soak.start_nodes`). Malformed messages of every kind go to ``goal``,
``reference`` and ``command``: first one at a time, each of which must be refused with an ERROR
on ``/diagnostics`` by the node it went to, then all of them again in a burst as fast as they
can be published. Throughout, nothing goes downstream (no reference from a goal, no command from
a reference, no command executed), the motors do not move, and every node is still running at
the end. The soak's short form sends a few dozen goals through the same processes.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import signal
import time

from benchmarks.bench_soak import soak, start_nodes
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from frogleg_ros.clients.processes import stop_nodes
from frogleg_ros.core.messages import COMMAND_JOINTS, MAX_POINTS, REFERENCE_JOINTS

ROOT = Path(__file__).resolve().parent.parent
TIMEOUT = 30.0   # s, bound of every wait; each ends as soon as its condition holds
START_TIMEOUT = 180.0   # s, bound of the wait for three fresh node processes on a busy machine
BURST_ROUNDS = 20


def goal(x: float, y: float = 0.0, frame: str = 'frogleg_base') -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y = x, y
    msg.pose.orientation.w = 1.0
    return msg


def malformed_goals() -> dict[str, PoseStamped]:
    return {'nan x': goal(math.nan), 'inf y': goal(0.3, math.inf), '-inf x': goal(-math.inf),
            'outside the workspace': goal(2.0), 'at the centre': goal(0.0),
            'nan y': goal(0.3, math.nan), 'in the world frame': goal(0.3, frame='world'),
            'in the map frame': goal(0.3, frame='map')}


def trajectory(joints, times, positions, velocities=None, accelerations=None,
               frame: str = '') -> JointTrajectory:
    msg = JointTrajectory()
    msg.header.frame_id = frame
    msg.joint_names = list(joints)
    for i, t in enumerate(times):
        point = JointTrajectoryPoint()
        point.positions = [float(v) for v in positions[i]]
        if velocities is not None:
            point.velocities = [float(v) for v in velocities[i]]
        if accelerations is not None:
            point.accelerations = [float(v) for v in accelerations[i]]
        sec = math.floor(t)
        point.time_from_start = Duration(sec=int(sec), nanosec=int(round((t - sec) * 1e9)))
        msg.points.append(point)
    return msg


def malformed_trajectories(joints, at) -> dict[str, JointTrajectory]:
    """Every kind of bad trajectory for ``joints``, about the positions ``at``."""
    a, b = at
    p3 = [[a, b]] * 3
    t3 = [0.0, 0.1, 0.2]
    huge = MAX_POINTS + 1
    return {
        'no points': trajectory(joints, [], []),
        'no joint names': trajectory([], t3, p3),
        'wrong joints': trajectory(['left', 'right'], t3, p3),
        'one joint twice': trajectory([joints[0], joints[0]], t3, p3),
        'nan position': trajectory(joints, t3, [[a, b], [math.nan, b], [a, b]]),
        'inf position': trajectory(joints, t3, [[a, b], [a, math.inf], [a, b]]),
        'nan velocity': trajectory(joints, t3, p3, [[0, 0], [math.nan, 0], [0, 0]]),
        'inf acceleration': trajectory(joints, t3, p3, [[0, 0]] * 3,
                                       [[0, 0], [0, -math.inf], [0, 0]]),
        'accelerations without velocities': trajectory(joints, t3, p3, None, [[0, 0]] * 3),
        'velocities on one point only': trajectory(joints, t3, p3, [[0, 0], [], []]),
        'unsorted times': trajectory(joints, [0.0, 0.2, 0.1], p3),
        'duplicate times': trajectory(joints, [0.0, 0.1, 0.1], p3),
        'one position for two joints': trajectory(joints, t3, [[a]] * 3),
        'velocities of the wrong length': trajectory(joints, t3, p3, [[0.0]] * 3),
        f'{huge} points': trajectory(joints, [i * 1e-3 for i in range(huge)], [[a, b]] * huge),
        'the world frame': trajectory(joints, t3, p3, frame='world'),   # else executable
    }


class Fuzzer:
    """Publishes to the nodes, watches what comes out."""

    def __init__(self, context: Context, namespace: str, procs: dict) -> None:
        self.procs = procs
        self.node = rclpy.create_node('fuzzer', namespace=namespace, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        qos = QoSProfile(depth=1000)
        self.pubs = {'goal': self.node.create_publisher(PoseStamped, 'goal', qos),
                     'reference': self.node.create_publisher(JointTrajectory, 'reference', qos),
                     'command': self.node.create_publisher(JointTrajectory, 'command', qos)}
        self.received = {'reference': 0, 'command': 0}
        self.refusals: list[tuple[str, str]] = []   # (node name, message)
        self.others: list[str] = []                 # any non-ERROR status about work done
        self.first_motors: tuple[float, float] | None = None
        self.motor_drift = 0.0
        self.node.create_subscription(JointTrajectory, 'reference',
                                      lambda m: self._count('reference'), qos)
        self.node.create_subscription(JointTrajectory, 'command',
                                      lambda m: self._count('command'), qos)
        self.diagnostics = self.node.create_subscription(DiagnosticArray, '/diagnostics',
                                                         self._on_diag, qos)
        self.node.create_subscription(JointState, 'joint_states', self._on_joints, qos)

    def _count(self, topic: str) -> None:
        self.received[topic] += 1

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.level == DiagnosticStatus.ERROR and st.message.startswith('refused'):
                self.refusals.append((st.name, st.message))
            elif st.level != DiagnosticStatus.OK or 'start' in {v.key for v in st.values} or (
                    'published' in st.message):
                self.others.append(f'{st.name}: {st.message}')

    def _on_joints(self, msg: JointState) -> None:
        i1, i2 = msg.name.index('motor_1'), msg.name.index('motor_2')
        motors = (msg.position[i1], msg.position[i2])
        if self.first_motors is None:
            self.first_motors = motors
        self.motor_drift = max(self.motor_drift, *(abs(m - f) for m, f in
                                                   zip(motors, self.first_motors)))

    def spin_until(self, condition, what: str, timeout: float = TIMEOUT) -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            dead = [n for n, p in self.procs.items() if p.poll() is not None]
            assert not dead, f'{dead} died while waiting for {what}'
            assert time.monotonic() < deadline, f'timed out after {timeout} s waiting for {what}'
            self.executor.spin_once(timeout_sec=0.01)

    def refused_one_by_one(self, topic: str, messages: dict, node_name: str) -> None:
        for kind, msg in messages.items():
            before = len(self.refusals)
            self.pubs[topic].publish(msg)
            self.spin_until(lambda: len(self.refusals) > before,
                            f'the refusal of a {topic} with {kind}')
            name, text = self.refusals[-1]
            assert name.endswith(node_name), (kind, name, text)
            assert text.startswith(f'refused {topic}'), (kind, text)

    def burst(self, topic: str, messages: dict) -> int:
        """Publish every message BURST_ROUNDS times as fast as possible; returns how many."""
        small = [m for m in messages.values() if len(getattr(m, 'points', [])) < 1000]
        before = len(self.refusals)
        sent = 0
        for _ in range(BURST_ROUNDS):
            for msg in small:
                self.pubs[topic].publish(msg)
                sent += 1
        # the node answers what it took from its queue; wait until it has answered something
        # and then until the refusals stop coming (bounded)
        self.spin_until(lambda: len(self.refusals) > before, f'refusals of the {topic} burst')
        last, quiet = len(self.refusals), time.monotonic()
        while time.monotonic() - quiet < 1.0:
            self.executor.spin_once(timeout_sec=0.05)
            if len(self.refusals) != last:
                last, quiet = len(self.refusals), time.monotonic()
        return sent


@pytest.mark.slow
def test_malformed_goals_references_and_commands_are_refused_and_nothing_moves(tmp_path):
    namespace = f'/fuzz{os.getpid()}'
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(ROOT), env.get('PYTHONPATH')) if p)
    procs = start_nodes(tmp_path, namespace, env)
    context = Context()
    rclpy.init(context=context)
    try:
        fuzz = Fuzzer(context, namespace, procs)
        node = fuzz.node
        fuzz.spin_until(lambda: fuzz.first_motors is not None
                        and node.count_subscribers('goal') >= 1
                        and node.count_subscribers('reference') >= 2
                        and node.count_subscribers('command') >= 2,
                        'the nodes to start and match', START_TIMEOUT)
        # matched, not only discovered: each of the fuzzer's writers with its node's reader, and
        # the three nodes' /diagnostics writers with the fuzzer's reader
        fuzz.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in fuzz.pubs.values())
                        and fuzz.diagnostics.get_publisher_count() >= 3,
                        'the fuzzer and the nodes to match', START_TIMEOUT)

        fuzz.refused_one_by_one('goal', malformed_goals(), 'trajectory_generator')
        fuzz.burst('goal', malformed_goals())
        assert fuzz.received['reference'] == 0   # no goal made a reference

        references = malformed_trajectories(REFERENCE_JOINTS, (0.22, 0.0))
        fuzz.refused_one_by_one('reference', references, 'compensator')
        fuzz.burst('reference', references)
        assert fuzz.received['command'] == 0   # no reference made a command

        commands = malformed_trajectories(COMMAND_JOINTS, fuzz.first_motors)
        fuzz.refused_one_by_one('command', commands, 'plant')
        fuzz.burst('command', commands)

        assert fuzz.others == []   # nothing was published downstream or executed
        assert fuzz.motor_drift < 1e-9
        assert all(p.poll() is None for p in procs.values()), {
            n: p.poll() for n, p in procs.items()}
        fuzz.executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        stop_nodes(procs, timeout=20.0, signum=signal.SIGTERM)   # SIGINT may be ignored


@pytest.mark.slow
def test_soak_short_form_executes_every_goal_and_settles(tmp_path):
    result = soak(24, warmup=4, workdir=tmp_path)
    assert result.problems == []
    assert result.executed == result.sent == 24
    assert result.worst_settle_error_m < 20e-6
    assert all(result.alive.values()), result.alive
    assert all(len(v) == 3 for v in result.rss_kib.values())
