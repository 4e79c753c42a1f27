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

"""The experiment's operator: sends goals and switches the compensator's controller.

Used by ``run_suite``: for each controller it sets the running compensator's ``controller``
and ``lti_pose`` parameters (through its parameter service, validated there), then sends the
goals one after another, each once the previous reference's settle tail has run out (plus a
pause), so that every move starts with the arm at rest.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.diagnostics import COMMAND_STAMP, format_stamp, parse_stamp, stamp_ns
from frogleg_ros.feedforward import ControllerSpec
from frogleg_ros.messages import REFERENCE_JOINTS, to_seconds, trajectory_to_arrays

__all__ = ['SuiteClient', 'probe_discovery', 'run_goals']


class SuiteClient(Node):
    """Goals out; reference, command, joint_states and diagnostics in."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('suite', **kwargs)
        self.goal_pub = self.create_publisher(PoseStamped, 'goal', 10)
        self._subs = {
            'reference': self.create_subscription(JointTrajectory, 'reference', self._on_ref,
                                                  10),
            'command': self.create_subscription(JointTrajectory, 'command', self._on_cmd, 10),
            'joint_states': self.create_subscription(
                JointState, 'joint_states', self._on_js,
                QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)),
            '/diagnostics': self.create_subscription(DiagnosticArray, '/diagnostics',
                                                     self._on_diag, 100)}
        self.refs: list[tuple[float, float, float]] = []   # (start, end, goal r)
        self.commands = 0
        self.command_stamps: list[int] = []   # header.stamp [ns] of each command seen
        self.executed: set[int] = set()       # command stamps [ns] the plant reported taking
        self.now = None
        self.errors: list[str] = []
        self.params = AsyncParameterClient(self, 'compensator')
        self.executor_ = SingleThreadedExecutor(context=self.context)
        self.executor_.add_node(self)

    def _on_ref(self, msg: JointTrajectory) -> None:
        arr = trajectory_to_arrays(msg, REFERENCE_JOINTS)
        self.refs.append((arr.start, arr.start + arr.t[-1], float(arr.p[-1, 0])))

    def _on_cmd(self, msg: JointTrajectory) -> None:
        self.commands += 1
        self.command_stamps.append(stamp_ns(msg.header.stamp))

    def _on_js(self, msg: JointState) -> None:
        self.now = to_seconds(msg.header.stamp)

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.level == DiagnosticStatus.ERROR:
                self.errors.append(f'{st.name}: {st.message}')
                continue
            # the plant's OK ('command accepted') or WARN (shifted, jump) names the command
            for kv in st.values:
                if kv.key == COMMAND_STAMP:
                    self.executed.add(parse_stamp(kv.value))

    def matched(self) -> bool:
        """Every endpoint the goals need is up and matched with this node's: the goal reader
        (trajectory_generator), the reference and command writers (generator, compensator),
        joint_states (plant), the three nodes' /diagnostics writers, and, in the graph, the
        compensator's reference reader and the plant's command reader."""
        writers = {'reference': 1, 'command': 1, 'joint_states': 1, '/diagnostics': 3}
        return (self.now is not None and self.goal_pub.get_subscription_count() >= 1
                and all(self._subs[t].get_publisher_count() >= n for t, n in writers.items())
                and self.count_subscribers('reference') >= 2
                and self.count_subscribers('command') >= 2)

    def spin_until(self, cond: Callable[[], bool], what: str, timeout: float) -> None:
        """Spin until cond() (wall-clock timeout)."""
        deadline = time.monotonic() + timeout
        while not cond():
            if self.errors:
                raise RuntimeError(f'refused: {self.errors[-1]}')
            if time.monotonic() > deadline:
                raise TimeoutError(f'timed out after {timeout:.0f} s waiting for {what}')
            self.executor_.spin_once(timeout_sec=0.05)

    def probe_discovery(self, ros_args: list[str], timeout: float) -> None:
        """:func:`probe_discovery`, spinning this node meanwhile."""
        probe_discovery(ros_args, lambda: self.executor_.spin_once(timeout_sec=0.05), timeout)

    def set_controller(self, spec: ControllerSpec, timeout: float = 30.0) -> None:
        """Set the compensator's controller parameters; raises if refused."""
        if not self.params.wait_for_services(timeout_sec=timeout):
            raise TimeoutError('the compensator\'s parameter service did not appear')
        values = [Parameter('controller', value=spec.kind)]
        if spec.kind == 'lti':
            values.append(Parameter('lti_pose', value=float(spec.lti_pose)))
        fut = self.params.set_parameters(values)
        self.spin_until(fut.done, 'the compensator to accept its parameters', timeout)
        for res in fut.result().results:
            if not res.successful:
                raise RuntimeError(f'compensator refused {spec.key}: {res.reason}')

    def send_goal(self, r: float, pause: float, timeout: float = 120.0) -> None:
        """Send one goal and wait until its reference (and settle tail, + pause) is over."""
        n_refs, n_cmds = len(self.refs), len(self.command_stamps)
        msg = PoseStamped()
        msg.header.frame_id = 'frogleg_base'
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.pose.position.x = float(r)
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)
        self.spin_until(lambda: len(self.refs) > n_refs, f'the reference for r = {r:g} m',
                        timeout)
        # delivered, not hoped for: the plant reports the command it took by its stamp (a
        # command lost between the compensator and the plant ends the run here)
        self.spin_until(lambda: len(self.command_stamps) > n_cmds,
                        f'the compensator\'s command for r = {r:g} m', timeout)
        stamp = self.command_stamps[-1]
        self.spin_until(lambda: stamp in self.executed,
                        f'the plant to report taking the command stamped {format_stamp(stamp)}'
                        f' for r = {r:g} m (was it lost?)', timeout)
        end = self.refs[-1][1] + pause
        self.spin_until(lambda: self.now is not None and self.now >= end,
                        f'the move to r = {r:g} m to end', timeout)


def probe_discovery(ros_args: list[str], spin: Callable[[], None], timeout: float) -> None:
    """Wait until the plant, the recorder, the generator and the compensator have each
    discovered a participant that appeared after the compensator's endpoints were seen.

    Discovery is pairwise and only the two ends see a match: this node can see the
    compensator and the plant but not whether they have found each other (measured: with
    nothing after :meth:`SuiteClient.matched`, a compensator started just before the goals
    lost its first command in each of four runs of run_suite on a loaded machine; the
    fast-mode plant and the recorder answer discovery late; with a probe that only saw its
    own matches, once more in the full test suite at load average 30). A participant's
    announcements are handled in the order they arrive, so a node that has matched a probe
    participant created now has also handled the compensator's. Evidence from each node's
    own side: a joint_states sample (the plant's writer matched the probe) and an answer from
    the compensator's parameter service (the compensator matched it); and, seen by the
    probe, the compensator's command writer and the goal readers (generator, recorder). It
    publishes nothing. A command lost all the same is caught by :meth:`SuiteClient.send_goal`.

    :param ros_args: the ``--ros-args`` of the nodes' namespace (``-r __ns:=...``).
    :param spin: called while waiting (spins the caller's own node).
    :raises TimeoutError: if they have not after ``timeout`` s (wall clock).
    """
    ctx = Context()
    rclpy.init(args=['suite_probe', '--ros-args'] + ros_args, context=ctx)
    try:
        probe = rclpy.create_node('suite_probe', context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(probe)
        samples: list[bool] = []
        # a sample, not only a match seen here: the plant's writer has matched this reader
        probe.create_subscription(JointState, 'joint_states', lambda _m: samples.append(True),
                                  QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        command = probe.create_subscription(JointTrajectory, 'command', lambda _m: None,
                                            QoSProfile(depth=1))
        goal = probe.create_publisher(PoseStamped, 'goal', 10)
        # an answer, not only a service seen here: the compensator has matched this node
        params = probe.create_client(GetParameters, 'compensator/get_parameters')
        answer = None
        deadline = time.monotonic() + timeout
        while not (samples and answer is not None and answer.done()
                   and command.get_publisher_count() >= 1
                   and goal.get_subscription_count() >= 2):
            if time.monotonic() > deadline:
                raise TimeoutError(f'timed out after {timeout:.0f} s waiting for the nodes '
                                   'to discover a new participant')
            if answer is None and params.service_is_ready():
                answer = params.call_async(GetParameters.Request(names=['controller']))
            executor.spin_once(timeout_sec=0.02)
            spin()
    finally:
        rclpy.try_shutdown(context=ctx)


def run_goals(goals: Sequence[float], controllers: Sequence[str], ros_args: list[str],
              say: Callable[..., None], pause: float = 1.0, home: float = 0.22) -> int:
    """For each controller, home the arm and send the goals. Returns an exit status."""
    ctx = Context()
    rclpy.init(args=['suite', '--ros-args'] + ros_args, context=ctx)
    node = None
    try:
        node = SuiteClient(context=ctx)
        node.spin_until(lambda: node.now is not None, 'joint_states from the plant', 60.0)
        # no fixed wait for discovery: every endpoint matched with this node, then every node
        # caught up with the graph (probe_discovery), and each goal's command is confirmed by
        # the plant (send_goal), so a lost one fails the run instead of being slept away
        node.spin_until(node.matched, 'the generator, compensator and plant to match', 60.0)
        node.probe_discovery(ros_args, 60.0)
        for name in controllers:
            spec = ControllerSpec.parse(name)
            node.set_controller(spec)
            say(f'{spec.label}: {len(goals)} goals')
            last = node.refs[-1][2] if node.refs else home
            if abs(last - home) > 1e-9:
                node.send_goal(home, pause)
            for r in goals:
                node.send_goal(r, pause)
        return 0
    except (TimeoutError, RuntimeError) as exc:
        say(f'error: {exc}')
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)
