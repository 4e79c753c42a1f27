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

"""A control period other than the default 1 ms, end to end through the nodes.

The FBS fit discretises the plant at the control period (Eq. 10), so the compensated command
depends on it: at 2 ms the LTV command of the 220 -> 580 mm move differs from the 1 ms one by
up to 2.3e-4 rad (measured). The compensator must fit at its ``control_period`` and the plant
must sample at its own; run together at 2 ms they must leave the residual vibration the
in-process experiment predicts at 2 ms.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from ros_testing import graph_namespace
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.analysis.simulated_experiment import run_move
from frogleg_ros.compensation.feedforward import (command_points, compensator_settings,
                                                  FeedforwardController, identified_model)
from frogleg_ros.core.interpolation import interpolate
from frogleg_ros.core.messages import (arrays_to_trajectory, COMMAND_JOINTS, REFERENCE_JOINTS,
                                       trajectory_to_arrays)
from frogleg_ros.core.points import Points
from frogleg_ros.core.robot_description import RobotDescription
from frogleg_ros.execution.simulated_robot import PlantParameters
from frogleg_ros.nodes.compensator import Compensator
from frogleg_ros.nodes.plant.node import Plant
from frogleg_ros.planning.reference import plan_goal, reference_points

TIMEOUT = 60.0   # s, upper bound of every wait; each ends as soon as its condition holds
DT = 0.002       # the control period under test (the default is 0.001)
MODEL = identified_model(RobotDescription())
SETTLE = 0.5


class Probe(Node):
    """Publishes a reference; keeps commands, blade poses and /diagnostics."""

    def __init__(self, **kwargs) -> None:
        super().__init__('probe', **kwargs)
        self.reference_pub = self.create_publisher(JointTrajectory, 'reference', 10)
        self.commands: list[JointTrajectory] = []
        self.pose: list[tuple[int, float]] = []
        self.statuses: list[DiagnosticStatus] = []
        self.create_subscription(JointTrajectory, 'command', self.commands.append, 10)
        self.create_subscription(PoseStamped, 'blade_pose', self._on_pose, QoSProfile(depth=10000))
        self.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: self.statuses.extend(m.status), 100)

    def _on_pose(self, m: PoseStamped) -> None:
        ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        self.pose.append((ns, float(np.hypot(m.pose.position.x, m.pose.position.y))))

    def plant_status(self) -> dict | None:
        for s in self.statuses:
            values = {kv.key: kv.value for kv in s.values}
            if 'plant' in s.name and 'command_stamp' in values:
                return values
        return None


def reference_arrays() -> Points:
    (move,) = plan_goal((0.22, 0.0), (0.58, 0.0))
    return reference_points(move, SETTLE)


def in_process_points(dt: float):
    spec, settings = compensator_settings(MODEL, 'ltv', 0.40, 5, 0.02, 'zoh', dt)
    return command_points(MODEL, reference_arrays(), spec, settings, dt)


@pytest.fixture
def graph():
    with graph_namespace(TIMEOUT) as g:
        yield g


def test_the_compensator_fits_the_command_at_its_control_period(graph):
    comp = graph.add(Compensator(context=graph.ctx, parameter_overrides=[
        Parameter('control_period', value=DT)]))
    probe = graph.add(Probe(context=graph.ctx))
    graph.spin_until(lambda: probe.reference_pub.get_subscription_count() >= 1
                     and comp.command_pub.get_subscription_count() >= 1, 'the match')
    probe.reference_pub.publish(arrays_to_trajectory(7.5, REFERENCE_JOINTS,
                                                     *reference_points(plan_goal(
                                                         (0.22, 0.0), (0.58, 0.0))[0], SETTLE)))
    graph.spin_until(lambda: probe.commands, 'the command')
    got = trajectory_to_arrays(probe.commands[0], COMMAND_JOINTS).points
    t = np.arange(0.0, got.t[-1], DT)
    replay = interpolate(got.t, got.p, got.v, got.a, t_query=t)[0]
    want = in_process_points(DT)
    other = in_process_points(0.001)
    # the node's command is the 2 ms fit itself (its points carry the B-spline; the replay
    # differs from the in-process points by at most 1.5e-10 rad, measured) ...
    np.testing.assert_allclose(replay, interpolate(want.t, want.p, want.v, want.a,
                                                   t_query=t)[0], rtol=0, atol=5e-10)
    # ... and not the 1 ms one, 2.3e-4 rad away
    gap = np.abs(replay - interpolate(other.t, other.p, other.v, other.a, t_query=t)[0]).max()
    assert gap > 1e-4


def test_compensator_and_plant_at_2_ms_leave_the_residual_the_experiment_predicts(graph):
    """reference -> compensator (2 ms) -> command -> plant (2 ms) -> blade_pose."""
    comp = graph.add(Compensator(context=graph.ctx, parameter_overrides=[
        Parameter('control_period', value=DT)]))
    graph.add(Plant(context=graph.ctx, parameter_overrides=[
        Parameter('mode', value='fast'), Parameter('real_time_factor', value=0.0),
        Parameter('control_period', value=DT)]))
    probe = graph.add(Probe(context=graph.ctx))
    # the compensator's command reaches the plant and the probe; the plant publishes
    graph.spin_until(lambda: probe.reference_pub.get_subscription_count() >= 1
                     and comp.command_pub.get_subscription_count() >= 2 and probe.pose,
                     'the nodes to match')
    ref = reference_arrays()
    # stamp 0: the plant executes the command from when it arrives
    probe.reference_pub.publish(arrays_to_trajectory(0.0, REFERENCE_JOINTS, ref.t, ref.p,
                                                     ref.v, ref.a))
    graph.spin_until(lambda: probe.plant_status() is not None, "the plant's status")
    status = probe.plant_status()
    start_ns = int(round(float(status['start']) * 1e9))
    motion_end_ns = start_ns + int(round(ref.t[-2] * 1e9))
    end_ns = motion_end_ns + int(round(SETTLE * 1e9))
    graph.spin_until(lambda: probe.pose[-1][0] >= end_ns, 'the end of the settle window')
    stamps = np.array([s for s, _ in probe.pose])
    r = np.array([v for _, v in probe.pose])
    # the plant samples every 2 ms
    assert set(np.diff(stamps).tolist()) == {int(DT * 1e9)}
    win = (stamps >= motion_end_ns) & (stamps <= end_ns)
    rms = float(np.sqrt(np.mean((r[win] - 0.58) ** 2)))
    expected = run_move(PlantParameters(description=MODEL.description, dt=DT),
                        FeedforwardController(MODEL, 'ltv', None, DT), 0.22, 0.58)
    # the experiment at 2 ms leaves 1.5497 um (1.5052 um at 1 ms); the node pipeline, the same
    # fit and integrator on the same samples, matches it to 1.2e-14 m (measured)
    assert rms == pytest.approx(expected.rms, rel=0, abs=1e-13)
