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

"""The trajectory_generator node against doc/interfaces.md, in-process and launch-free.

Every test builds its nodes on a fresh rclpy Context with its own executor and spins in
bounded ``spin_once`` loops until what it waits for arrives. "Nothing was published" is shown
without waiting for silence: a refused goal is followed by a good one, and the first reference
that arrives must be the good one's (one reliable publisher delivers in order). The arm is
:class:`fake_arm.FakeArm`, which executes each reference exactly and publishes joint_states.
"""

from __future__ import annotations

import math
import re

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from fake_arm import FakeArm
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_testing import graph_namespace
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core.interpolation import interpolate
from frogleg_ros.core.messages import REFERENCE_JOINTS, trajectory_to_arrays
from frogleg_ros.nodes.trajectory_generator import TrajectoryGenerator
from frogleg_ros.planning.trajectory import ANGULAR_LIMITS, plan_move, RADIAL_LIMITS

TIMEOUT = 10.0   # s, upper bound of every wait; each ends as soon as its condition holds


class Probe(Node):
    """The user: publishes goals; records references and /diagnostics."""

    def __init__(self, **kwargs) -> None:
        super().__init__('probe', **kwargs)
        self.goal_pub = self.create_publisher(PoseStamped, 'goal', 10)
        self.references: list[JointTrajectory] = []
        self.statuses: list[DiagnosticStatus] = []
        self.create_subscription(JointTrajectory, 'reference', self.references.append, 10)
        self.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: self.statuses.extend(m.status), 100)

    def send(self, x: float, y: float = 0.0, frame: str = 'frogleg_base') -> None:
        msg = PoseStamped()
        msg.header.frame_id = frame
        msg.pose.position.x, msg.pose.position.y = float(x), float(y)
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)

    def errors(self) -> list[str]:
        return [s.message for s in self.statuses if s.level == DiagnosticStatus.ERROR]


@pytest.fixture
def graph():
    """A fresh context and executor; ``graph.add(node)`` spins it and destroys it after."""
    with graph_namespace(TIMEOUT) as g:
        yield g


def start(graph, pose=(0.22, 0.0), **params):
    """A generator with parameter overrides, a probe connected to it both ways and an arm at
    ``pose`` (r, theta) that it has heard from."""
    gen = graph.add(TrajectoryGenerator(context=graph.ctx, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))
    probe = graph.add(Probe(context=graph.ctx))
    graph.arm = graph.add(FakeArm(pose, context=graph.ctx))
    graph.spin_until(lambda: probe.goal_pub.get_subscription_count() >= 1
                     and gen.reference_pub.get_subscription_count() >= 2
                     and gen.planner.rest.at_rest, 'the match and the arm at rest')
    return gen, probe


def arrays(msg: JointTrajectory):
    return trajectory_to_arrays(msg, REFERENCE_JOINTS).points


def stamp(msg: JointTrajectory) -> int:
    """header.stamp in integer nanoseconds."""
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def end(msg: JointTrajectory) -> int:
    """When a reference ends (its last point), integer nanoseconds."""
    d = msg.points[-1].time_from_start
    return stamp(msg) + d.sec * 1_000_000_000 + d.nanosec


# ---------------------------------------------------------------------- the contract
def test_goal_changing_r_and_theta_is_a_theta_move_at_the_retracted_radius_then_an_r_move(
        graph):
    gen, probe = start(graph)
    sent = gen.get_clock().now().nanoseconds
    probe.send(0.5 * math.cos(1.0), 0.5 * math.sin(1.0))
    graph.spin_until(lambda: len(probe.references) == 2, 'two references')
    rot, ext = probe.references
    for msg in (rot, ext):
        assert list(msg.joint_names) == list(REFERENCE_JOINTS)
        assert all(len(p.positions) == len(p.velocities) == len(p.accelerations) == 2
                   for p in msg.points)
    a, b = arrays(rot), arrays(ext)
    # the theta move at r = initial_r, ruckig's time-optimal profile at the angular limits
    np.testing.assert_allclose(a.p[:, 0], 0.22, rtol=0, atol=1e-12)   # as measured
    np.testing.assert_allclose(a.p[[0, -2, -1], 1], [0.0, 1.0, 1.0], rtol=0, atol=1e-12)
    theta_profile = plan_move(0.0, 1.0, ANGULAR_LIMITS)
    np.testing.assert_allclose(a.t[-2], theta_profile.duration, atol=1e-9)
    # then the r move at the goal theta
    np.testing.assert_allclose(b.p[:, 1], 1.0, atol=1e-12)
    np.testing.assert_allclose(b.p[[0, -2, -1], 0], [0.22, 0.5, 0.5], atol=1e-12)
    r_profile = plan_move(0.22, 0.5, RADIAL_LIMITS)
    t = np.linspace(0.0, b.t[-1], 3001)
    p, v, _ = interpolate(b.t, b.p, b.v, b.a, t_query=t)
    np.testing.assert_allclose(p[:, 0], r_profile.evaluate(t)[0], atol=1e-10)
    assert np.abs(v[:, 0]).max() <= RADIAL_LIMITS.max_velocity * (1 + 1e-9)
    # settle tail: points[-2] is the motion end, points[-1] at rest settle_time later
    for arr in (a, b):
        np.testing.assert_allclose(arr.t[-1] - arr.t[-2], 0.5, atol=1e-9)
        np.testing.assert_array_equal(arr.v[-2:], 0.0)
        np.testing.assert_array_equal(arr.a[-2:], 0.0)
    # the first starts start_delay after the goal; the second when the first ends
    assert 0.05e9 <= stamp(rot) - sent < 0.05e9 + 2e9
    assert stamp(ext) == end(rot)
    assert gen.end_state == (0.5, 1.0) and gen.end_time.nanoseconds == end(ext)


def test_params_file_sets_the_node_section(graph, config_path):
    gen = graph.add(TrajectoryGenerator(context=graph.ctx, cli_args=[
        '--ros-args', '--params-file', str(config_path)]))
    expected = dict(max_velocity=0.2, max_acceleration=3.0, max_jerk=100.0,
                    max_angular_velocity=1.0, max_angular_acceleration=5.0,
                    max_angular_jerk=100.0, settle_time=0.5, start_delay=0.2,
                    busy_policy='queue', state_wait=5.0, base_frame='frogleg_base',
                    rest_velocity=1e-3, rest_time=0.05, state_timeout=0.5,
                    position_tolerance=1e-5, angle_tolerance=2e-5, lost_after=0.2)
    assert {k: gen.get_parameter(k).value for k in expected} == expected
    assert gen.get_parameter('robot.r_max').value == 0.58


def test_parameters_describe_themselves_with_ranges(graph):
    gen = graph.add(TrajectoryGenerator(context=graph.ctx))
    desc = gen.describe_parameter('max_velocity')
    assert 'm/s' in desc.description and desc.floating_point_range[0].from_value > 0
    tol = gen.describe_parameter('position_tolerance')
    assert tol.read_only and '[m]' in tol.description and (
        tol.floating_point_range[0].from_value, tol.floating_point_range[0].to_value) == (
        1e-9, 0.01)
    assert gen.describe_parameter('base_frame').read_only
    assert 'queue' in gen.describe_parameter('busy_policy').additional_constraints


def test_zero_length_goal_publishes_nothing(graph):
    gen, probe = start(graph, pose=(0.3, 0.4))
    probe.send(0.3 * math.cos(0.4), 0.3 * math.sin(0.4))     # where the arm is
    probe.send(0.4 * math.cos(0.4), 0.4 * math.sin(0.4))     # then a radial move
    graph.spin_until(lambda: probe.references, 'a reference')
    first = arrays(probe.references[0])
    np.testing.assert_allclose(first.p[-1], [0.4, 0.4], atol=1e-12)
    np.testing.assert_allclose(first.p[:, 1], 0.4, atol=1e-12)   # an r move only
    assert not probe.errors()


# ---------------------------------------------------------------------- refusals
@pytest.mark.parametrize('x, y, reason', [
    pytest.param(0.7, 0.0, r'outside the workspace \[0.22, 0.58\] m', id='beyond r_max'),
    pytest.param(0.1, -0.05, 'outside the workspace', id='inside r_min'),
    pytest.param(math.nan, 0.3, 'not finite', id='NaN'),
    pytest.param(0.3, math.inf, 'not finite', id='inf'),
])
def test_bad_goal_is_refused_with_a_diagnostic_and_moves_nothing(graph, x, y, reason):
    gen, probe = start(graph)
    probe.send(x, y)
    probe.send(0.3)
    graph.spin_until(lambda: probe.references and probe.errors(), 'the refusal and a reference')
    assert len(probe.errors()) == 1
    assert 'refused goal' in probe.errors()[0]
    assert any(re.search(reason, e) for e in probe.errors())
    status = next(s for s in probe.statuses if s.level == DiagnosticStatus.ERROR)
    assert status.name == '/trajectory_generator'
    np.testing.assert_allclose(arrays(probe.references[0]).p[-1], [0.3, 0.0], atol=1e-12)


def test_busy_policy_queue_starts_the_next_goal_when_the_last_reference_ends(graph):
    gen, probe = start(graph, busy_policy='queue')
    probe.send(0.58)
    probe.send(0.3)
    graph.spin_until(lambda: len(probe.references) == 2, 'two references')
    first, second = probe.references
    assert stamp(second) == end(first)
    np.testing.assert_allclose(arrays(second).p[0], [0.58, 0.0], atol=1e-12)   # planned from
    np.testing.assert_allclose(arrays(second).p[-1], [0.3, 0.0], atol=1e-12)   # the last end
    assert not probe.errors()


def test_busy_policy_refuse_refuses_a_goal_while_a_reference_executes(graph):
    gen, probe = start(graph, busy_policy='refuse', settle_time=0.01, start_delay=0.0)
    probe.send(0.23)                  # a 10 mm move: about 0.1 s with its tail
    probe.send(0.3)
    graph.spin_until(lambda: probe.references and probe.errors(), 'a reference and a refusal')
    assert 'busy_policy refuse' in probe.errors()[0]
    # once the reference has ended the next goal is taken, from where it ended
    graph.spin_until(lambda: gen.get_clock().now() >= gen.end_time, 'the reference to end')
    probe.send(0.4)
    graph.spin_until(lambda: len(probe.references) == 2, 'the next reference')
    np.testing.assert_allclose(arrays(probe.references[1]).p[[0, -1], 0], [0.23, 0.4],
                               atol=1e-12)
    assert len(probe.errors()) == 1


# ---------------------------------------------------------------------- run-time parameters
@pytest.mark.parametrize('name, value, reason', [
    ('max_velocity', -0.1, 'max_velocity'),
    ('max_velocity', math.nan, 'max_velocity'),
    ('max_angular_jerk', 0.0, 'max_angular_jerk'),
    ('settle_time', 0.0, 'settle_time'),
    ('busy_policy', 'sometimes',
     "busy_policy = 'sometimes'; use one of \\['queue', 'refuse', 'preempt'\\]"),
    ('handoff_lead', 0.5, 'handoff_lead'),
    ('base_frame', 'map', 'read-only'),
    ('rest_time', 1.0, 'read-only'),
    ('state_wait', -1.0, 'state_wait'),
    ('max_jerk', 'fast', 'Wrong parameter type'),
])
def test_unsafe_run_time_parameter_is_refused_with_a_reason(graph, name, value, reason):
    gen = graph.add(TrajectoryGenerator(context=graph.ctx))
    before = gen.get_parameter(name).value
    (result,) = gen.set_parameters([Parameter(name, value=value)])
    assert not result.successful
    assert re.search(reason, result.reason), result.reason
    assert gen.get_parameter(name).value == before


def test_limits_changed_at_run_time_shape_the_next_reference(graph):
    gen, probe = start(graph)
    results = gen.set_parameters([Parameter('max_velocity', value=0.1),
                                  Parameter('settle_time', value=0.2),
                                  Parameter('start_delay', value=0.0)])
    assert all(r.successful for r in results)
    probe.send(0.58)
    graph.spin_until(lambda: probe.references, 'a reference')
    ref = arrays(probe.references[0])
    t = np.linspace(0.0, ref.t[-1], 4001)
    _, v, _ = interpolate(ref.t, ref.p, ref.v, ref.a, t_query=t)
    np.testing.assert_allclose(np.abs(v[:, 0]).max(), 0.1, rtol=1e-9)
    np.testing.assert_allclose(ref.t[-1] - ref.t[-2], 0.2, atol=1e-9)
