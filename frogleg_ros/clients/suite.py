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
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.feedforward import ControllerSpec
from frogleg_ros.messages import REFERENCE_JOINTS, to_seconds, trajectory_to_arrays

__all__ = ['SuiteClient', 'run_goals']


class SuiteClient(Node):
    """Goals out; reference, command, joint_states and diagnostics in."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('suite', **kwargs)
        self.goal_pub = self.create_publisher(PoseStamped, 'goal', 10)
        self.create_subscription(JointTrajectory, 'reference', self._on_ref, 10)
        self.create_subscription(JointTrajectory, 'command', self._on_cmd, 10)
        self.create_subscription(JointState, 'joint_states', self._on_js,
                                 QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 100)
        self.refs: list[tuple[float, float, float]] = []   # (start, end, goal r)
        self.commands = 0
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

    def _on_js(self, msg: JointState) -> None:
        self.now = to_seconds(msg.header.stamp)

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.level == DiagnosticStatus.ERROR:
                self.errors.append(f'{st.name}: {st.message}')

    def spin_until(self, cond: Callable[[], bool], what: str, timeout: float) -> None:
        """Spin until cond() (wall-clock timeout)."""
        deadline = time.monotonic() + timeout
        while not cond():
            if self.errors:
                raise RuntimeError(f'refused: {self.errors[-1]}')
            if time.monotonic() > deadline:
                raise TimeoutError(f'timed out after {timeout:.0f} s waiting for {what}')
            self.executor_.spin_once(timeout_sec=0.05)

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
        n_refs = len(self.refs)
        msg = PoseStamped()
        msg.header.frame_id = 'frogleg_base'
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.pose.position.x = float(r)
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)
        self.spin_until(lambda: len(self.refs) > n_refs, f'the reference for r = {r:g} m',
                        timeout)
        end = self.refs[-1][1] + pause
        self.spin_until(lambda: self.now is not None and self.now >= end,
                        f'the move to r = {r:g} m to end', timeout)


def run_goals(goals: Sequence[float], controllers: Sequence[str], ros_args: list[str],
              say: Callable[..., None], pause: float = 1.0, home: float = 0.22) -> int:
    """For each controller, home the arm and send the goals. Returns an exit status."""
    ctx = Context()
    rclpy.init(args=['suite', '--ros-args'] + ros_args, context=ctx)
    node = None
    try:
        node = SuiteClient(context=ctx)
        node.spin_until(lambda: node.now is not None, 'joint_states from the plant', 60.0)
        node.spin_until(lambda: node.count_subscribers('reference') >= 2
                        and node.count_publishers('command') >= 1,
                        'the compensator to subscribe to reference', 60.0)
        # This node sees the compensator; the compensator's command publisher and the plant's
        # subscription must also have matched, or the first command is lost. Give discovery
        # time to settle (measured: ~1-2 s for a freshly started process on a loaded machine).
        settle = time.monotonic() + 3.0
        node.spin_until(lambda: time.monotonic() > settle, 'discovery to settle', 10.0)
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
