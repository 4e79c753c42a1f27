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

"""The compensator node against doc/interfaces.md, and the goal -> command pipeline, in-process.

Every test builds its nodes on a fresh rclpy Context with its own executor and spins in
bounded ``spin_once`` loops until what it waits for arrives. "Nothing was published" is shown
without waiting for silence: a refused reference is followed by a good one, and the first
command that arrives must be the good one's (one reliable publisher delivers in order).
"""

from __future__ import annotations

import math
import re
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from fake_arm import FakeArm
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_testing import graph_namespace
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
import yaml

from frogleg_ros.compensation.feedforward import (compensator_settings, FeedforwardController,
                                                  identified_model, sample_reference)
from frogleg_ros.core.interpolation import interpolate
from frogleg_ros.core.messages import (arrays_to_trajectory, COMMAND_JOINTS, REFERENCE_JOINTS,
                                       to_time, trajectory_to_arrays)
from frogleg_ros.core.robot_description import ConfigError, RobotDescription
from frogleg_ros.nodes.compensator import Compensator
from frogleg_ros.nodes.trajectory_generator import TrajectoryGenerator
from frogleg_ros.planning.reference import plan_goal, reference_points

TIMEOUT = 10.0   # s, upper bound of every wait; each ends as soon as its condition holds
DT = 0.001
MODEL = identified_model(RobotDescription())
STAMP = 12.25    # s, a reference start to see copied to the command


class Probe(Node):
    """Publishes goals and references; records references, commands and /diagnostics."""

    def __init__(self, **kwargs) -> None:
        super().__init__('probe', **kwargs)
        self.goal_pub = self.create_publisher(PoseStamped, 'goal', 10)
        self.reference_pub = self.create_publisher(JointTrajectory, 'reference', 10)
        self.references: list[JointTrajectory] = []
        self.commands: list[JointTrajectory] = []
        self.command_times: list[float] = []
        self.statuses: list[DiagnosticStatus] = []
        self.create_subscription(JointTrajectory, 'reference', self.references.append, 10)
        self.create_subscription(JointTrajectory, 'command', self._on_command, 10)
        self.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: self.statuses.extend(m.status), 100)

    def _on_command(self, msg: JointTrajectory) -> None:
        self.command_times.append(time.perf_counter())
        self.commands.append(msg)

    def errors(self) -> list[str]:
        return [s.message for s in self.statuses if s.level == DiagnosticStatus.ERROR]

    def oks(self) -> list[dict[str, str]]:
        """The compensator's OK statuses (not the arm's word on the commands it took)."""
        return [{kv.key: kv.value for kv in s.values} for s in self.statuses
                if s.level == DiagnosticStatus.OK and s.name.endswith('/compensator')]


@pytest.fixture
def graph():
    """A fresh context and executor; ``graph.add(node)`` spins it and destroys it after."""
    with graph_namespace(TIMEOUT) as g:
        yield g


def start(graph, **params):
    """A compensator with parameter overrides and a probe connected to it both ways."""
    comp = graph.add(Compensator(context=graph.ctx, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))
    probe = graph.add(Probe(context=graph.ctx))
    graph.spin_until(lambda: probe.reference_pub.get_subscription_count() >= 1
                     and comp.command_pub.get_subscription_count() >= 1, 'the match')
    return comp, probe


def reference(start=(0.22, 0.0), goal=(0.58, 0.0), stamp=STAMP) -> JointTrajectory:
    (move,) = plan_goal(start, goal)
    return arrays_to_trajectory(stamp, REFERENCE_JOINTS, *reference_points(move, 0.5))


def expected_samples(msg: JointTrajectory, controller='ltv', lti_pose=0.40):
    """What the paper's compensator computes from the reference's 1 kHz samples."""
    spec, settings = compensator_settings(MODEL, controller, lti_pose, 5, 0.02, 'zoh', DT)
    t, r, theta = sample_reference(trajectory_to_arrays(msg, REFERENCE_JOINTS).points, DT)
    return t, FeedforwardController(MODEL, spec, settings, DT).command(r, theta)


def replayed(cmd: JointTrajectory, t: np.ndarray) -> np.ndarray:
    """joint_trajectory_controller's quintic interpolation of the command at times t."""
    arr = trajectory_to_arrays(cmd, COMMAND_JOINTS).points
    return interpolate(arr.t, arr.p, arr.v, arr.a, t_query=t)[0]


# ---------------------------------------------------------------------- the contract
@pytest.mark.parametrize('controller, lti_pose, key, atol', [
    ('ltv', 0.40, 'ltv', 1e-9),
    ('lti', 0.40, 'lti400', 1e-9),
    ('lti', 0.22, 'lti220', 1e-9),
    ('none', 0.40, 'none', 1e-8),     # inverse kinematics every 10 ms, not a polynomial
    ('ltv_coriolis', 0.40, 'ltv_coriolis', 1e-9),
    ('zvd', 0.40, 'zvd', 1e-6),       # shaped samples interpolate linearly between samples
])
@pytest.mark.parametrize('start_goal', [((0.22, 0.0), (0.58, 0.0)), ((0.3, 0.2), (0.3, 1.2))],
                         ids=['r move', 'theta move'])
def test_command_replays_the_compensator_samples_and_reports_its_controller(
        graph, controller, lti_pose, key, atol, start_goal):
    comp, probe = start(graph, controller=controller, lti_pose=lti_pose)
    ref = reference(*start_goal)
    probe.reference_pub.publish(ref)
    graph.spin_until(lambda: probe.commands and probe.oks(), 'the command and its status')
    (cmd,) = probe.commands
    assert list(cmd.joint_names) == list(COMMAND_JOINTS)
    assert cmd.header.stamp == ref.header.stamp
    assert all(len(p.positions) == len(p.velocities) == len(p.accelerations) == 2
               for p in cmd.points)
    t, expected = expected_samples(ref, controller, lti_pose)
    np.testing.assert_allclose(replayed(cmd, t), expected, rtol=0, atol=atol)
    # the same time span as the reference (up to the last 1 kHz sample)
    ref_end = ref.points[-1].time_from_start
    assert 0 <= cmd.points[-1].time_from_start.nanosec - ref_end.nanosec + 1e9 * (
        cmd.points[-1].time_from_start.sec - ref_end.sec) < DT * 1e9
    (status,) = probe.oks()
    assert status['controller'] == key
    assert status['reference_stamp'] == '12.250000000'
    assert int(status['points']) == len(cmd.points)
    assert float(status['compute_ms']) > 0
    ok = next(s for s in probe.statuses if s.level == DiagnosticStatus.OK)
    assert ok.name == '/compensator'


def test_ltv_command_points_are_at_the_knots_and_none_every_10_ms(graph):
    comp, probe = start(graph)
    probe.reference_pub.publish(reference())
    graph.spin_until(lambda: probe.commands, 'the ltv command')
    ltv = trajectory_to_arrays(probe.commands[0], COMMAND_JOINTS).points.t
    np.testing.assert_allclose(np.diff(ltv), np.diff(ltv)[0], atol=1e-9)   # uniform knots
    assert 0.019 < np.diff(ltv)[0] <= 0.02
    assert comp.set_parameters([Parameter('controller', value='none')])[0].successful
    probe.reference_pub.publish(reference())
    graph.spin_until(lambda: len(probe.commands) == 2, 'the none command')
    none = trajectory_to_arrays(probe.commands[1], COMMAND_JOINTS).points.t
    ref_t = trajectory_to_arrays(reference(), REFERENCE_JOINTS).points.t
    assert set(ref_t) <= set(none) and np.max(np.diff(none)) <= 0.01 + 1e-9


def test_params_file_sets_the_node_section(graph, config_path):
    comp = graph.add(Compensator(context=graph.ctx, cli_args=[
        '--ros-args', '--params-file', str(config_path)]))
    expected = dict(controller='ltv', lti_pose=0.40, identification_file='', degree=5,
                    knot_spacing=0.02, discretization='zoh', max_points=100000,
                    motor_max_velocity=5.0, motor_max_acceleration=200.0, control_period=0.001)
    assert {k: comp.get_parameter(k).value for k in expected} == expected
    shipped = yaml.safe_load((config_path.parent / 'identified.yaml').read_text())
    model = shipped['/**']['ros__parameters']['model']
    assert comp.get_parameter('robot.coupling_stiffness').value == 153.0
    assert comp.controller_key == 'ltv'
    assert (comp._model.radial_stiffness, comp._model.radial_damping) == (
        model['radial_stiffness'], model['radial_damping'])


def test_identification_file_sets_k_r_and_b_r(graph, tmp_path):
    path = tmp_path / 'identified.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'model': {'radial_stiffness': 140.0, 'radial_damping': 1.0}}}}))
    comp = graph.add(Compensator(context=graph.ctx, parameter_overrides=[
        Parameter('identification_file', value=str(path))]))
    assert (comp._model.radial_stiffness, comp._model.radial_damping) == (140.0, 1.0)
    # not set, the parameters are set to the file's: what `ros2 param get` shows is in use
    assert comp.get_parameter('radial_stiffness').value == 140.0
    assert comp.get_parameter('radial_damping').value == 1.0


def test_radial_parameters_given_at_start_override_the_identification_file(graph):
    comp = graph.add(Compensator(context=graph.ctx, parameter_overrides=[
        Parameter('radial_stiffness', value=160.0)]))
    assert comp._model.radial_stiffness == 160.0
    assert comp._model.radial_damping == MODEL.radial_damping
    assert comp.get_parameter('radial_damping').value == MODEL.radial_damping


def test_missing_identification_file_stops_the_node_saying_what_to_fix(graph, tmp_path):
    with pytest.raises(ConfigError, match='not found'):
        Compensator(context=graph.ctx, parameter_overrides=[
            Parameter('identification_file', value=str(tmp_path / 'nowhere.yaml'))])


def test_unsafe_start_up_parameters_stop_the_node(graph):
    with pytest.raises(ValueError, match='two control periods'):
        Compensator(context=graph.ctx, parameter_overrides=[
            Parameter('knot_spacing', value=0.0015)])


# ---------------------------------------------------------------------- refusals
def _point(t: float, p, v=None, a=None) -> JointTrajectoryPoint:
    pt = JointTrajectoryPoint(positions=[float(x) for x in p])
    pt.velocities = [float(x) for x in v or []]
    pt.accelerations = [float(x) for x in a or []]
    pt.time_from_start.sec, pt.time_from_start.nanosec = int(t), int(round(t % 1 * 1e9))
    return pt


def bad_reference(kind: str) -> JointTrajectory:
    msg = reference()
    if kind == 'wrong joints':
        msg.joint_names = ['motor_1', 'motor_2']
    elif kind == 'duplicate joints':
        msg.joint_names = ['blade_r', 'blade_r']
    elif kind == 'no points':
        msg.points = []
    elif kind == 'times not increasing':
        msg.points[2].time_from_start = msg.points[1].time_from_start
    elif kind == 'times decreasing':
        msg.points = [msg.points[1], msg.points[0]] + list(msg.points[2:])
    elif kind == 'NaN position':
        msg.points[3].positions = [math.nan, 0.0]
    elif kind == 'inf velocity':
        msg.points[3].velocities = [0.0, math.inf]
    elif kind == 'NaN acceleration':
        msg.points[3].accelerations = [math.nan, 0.0]
    elif kind == 'point with one position':
        msg.points[1].positions = [0.3]
    elif kind == 'leaves the workspace':
        msg.points = [_point(0.0, [0.3, 0.0]), _point(1.0, [0.7, 0.0]), _point(1.5, [0.7, 0.0])]
    elif kind == 'beyond reach':
        msg.points = [_point(0.0, [0.3, 0.0]), _point(1.0, [0.95, 0.0]),
                      _point(1.5, [0.95, 0.0])]
    elif kind == 'spans too long':
        msg.points = [_point(0.0, [0.3, 0.0]), _point(200.0, [0.3, 0.0])]
    else:
        raise AssertionError(kind)
    return msg


@pytest.mark.parametrize('kind, reason', [
    ('wrong joints', r"joint_names \['motor_1', 'motor_2'\] must be exactly"),
    ('duplicate joints', 'joint_names'),
    ('no points', 'no points'),
    ('times not increasing', 'strictly increasing'),
    ('times decreasing', 'strictly increasing'),
    ('NaN position', 'non-finite positions'),
    ('inf velocity', 'non-finite velocities'),
    ('NaN acceleration', 'non-finite accelerations'),
    ('point with one position', '1 positions for 2 joints'),
    ('leaves the workspace', r'leaves the workspace \[0.22, 0.58\] m'),
    ('beyond reach', 'workspace'),
    ('spans too long', 'more than max_points = 100000'),
])
def test_malformed_reference_is_refused_with_a_diagnostic_and_commands_nothing(
        graph, kind, reason):
    comp, probe = start(graph)
    probe.reference_pub.publish(bad_reference(kind))
    probe.reference_pub.publish(reference(stamp=20.0))
    graph.spin_until(lambda: probe.commands and probe.errors(), 'the refusal and a command')
    (error,) = probe.errors()
    assert error.startswith('refused reference: ') and re.search(reason, error), error
    assert probe.commands[0].header.stamp == to_time(20.0)   # the good one, first


def test_reference_with_too_many_points_is_refused(graph):
    comp, probe = start(graph, max_points=5)
    probe.reference_pub.publish(reference())                  # 9 points
    graph.spin_until(lambda: probe.errors(), 'the refusal')
    assert re.search(r'has \d+ points, more than the 5 allowed', probe.errors()[0])
    assert not probe.commands


def test_command_beyond_the_motor_limits_is_refused(graph):
    comp, probe = start(graph, motor_max_velocity=0.05)
    probe.reference_pub.publish(reference())
    probe.reference_pub.publish(reference(start=(0.3, 0.0), goal=(0.30001, 0.0), stamp=30.0))
    graph.spin_until(lambda: probe.commands and probe.errors(), 'the refusal and a command')
    (error,) = probe.errors()
    assert error.startswith('refused command: motor_')
    assert re.search(r'velocity reaches 0\.\d+ rad/s, beyond motor_max_velocity = 0.05 rad/s',
                     error), error
    assert probe.commands[0].header.stamp == to_time(30.0)    # the small move, first


def test_acceleration_beyond_the_motor_limits_is_refused(graph):
    comp, probe = start(graph, motor_max_acceleration=1.0)
    probe.reference_pub.publish(reference())
    graph.spin_until(lambda: probe.errors(), 'the refusal')
    assert 'beyond motor_max_acceleration = 1 rad/s^2' in probe.errors()[0]
    assert not probe.commands


# ---------------------------------------------------------------------- run-time parameters
@pytest.mark.parametrize('name, value, reason', [
    ('controller', 'pid',
     r"controller = 'pid'; use one of \['ltv', 'ltv_coriolis', 'lti', 'zv', 'zvd', 'ei', "
     r"'none'\]"),
    ('discretization', 'tustin', 'discretization'),
    ('lti_pose', 0.7, 'lti_pose'),
    ('lti_pose', 0.1, 'lti_pose'),
    ('lti_pose', math.nan, 'lti_pose'),
    ('knot_spacing', 0.0015, r'finer than two control periods \(0.002 s\)'),
    ('knot_spacing', 0.5, 'knot_spacing'),
    ('knot_spacing', 0.0, 'knot_spacing'),
    ('degree', 6, 'degree'),
    ('degree', 2, 'degree'),
    ('motor_max_velocity', 50.0, 'read-only'),
    ('identification_file', '/tmp/x.yaml', 'read-only'),
    ('max_points', 10, 'read-only'),
    ('radial_stiffness', 0.0, 'radial_stiffness'),
    ('radial_stiffness', 2e6, 'radial_stiffness'),
    ('radial_stiffness', math.nan, 'radial_stiffness|K_r'),
    ('radial_damping', -0.5, 'radial_damping'),
])
def test_unsafe_run_time_parameter_is_refused_with_a_reason(graph, name, value, reason):
    comp = graph.add(Compensator(context=graph.ctx))
    before = comp.get_parameter(name).value
    (result,) = comp.set_parameters([Parameter(name, value=value)])
    assert not result.successful
    assert re.search(reason, result.reason), result.reason
    assert comp.get_parameter(name).value == before and comp.controller_key == 'ltv'


def test_payload_mass_set_at_run_time_is_used_by_the_next_command(graph):
    comp, probe = start(graph)
    for bad in (-0.1, 150.0):
        (result,) = comp.set_parameters([Parameter('payload_mass', value=bad)])
        assert not result.successful and comp.get_parameter('payload_mass').value == 0.0
    (result,) = comp.set_parameters([Parameter('payload_mass', value=0.128)])
    assert result.successful, result.reason
    ref = reference()
    probe.reference_pub.publish(ref)
    graph.spin_until(lambda: probe.commands and probe.oks(), 'the command')
    wafer = MODEL.__class__(MODEL.description.replace(payload_mass=0.128),
                            radial_stiffness=MODEL.radial_stiffness,
                            radial_damping=MODEL.radial_damping)
    spec, settings = compensator_settings(wafer, 'ltv', 0.40, 5, 0.02, 'zoh', DT)
    t, r, theta = sample_reference(trajectory_to_arrays(ref, REFERENCE_JOINTS).points, DT)
    expected = FeedforwardController(wafer, spec, settings, DT).command(r, theta)
    got = replayed(probe.commands[0], t)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    assert np.max(np.abs(got - expected_samples(ref)[1])) > 1e-5   # not the bare arm's


def test_radial_stiffness_and_damping_set_at_run_time_are_used_by_the_next_command(graph):
    comp, probe = start(graph)
    ref = reference()
    probe.reference_pub.publish(ref)
    graph.spin_until(lambda: probe.commands, 'the first command')
    assert comp.set_parameters([Parameter('radial_stiffness', value=170.0),
                                Parameter('radial_damping', value=1.3)])[0].successful
    ref2 = reference(stamp=STAMP + 10.0)   # the same move: not the cached command
    probe.reference_pub.publish(ref2)
    graph.spin_until(lambda: len(probe.commands) == 2, 'the command after the change')
    stiffer = MODEL.__class__(MODEL.description, radial_stiffness=170.0, radial_damping=1.3)
    spec, settings = compensator_settings(stiffer, 'ltv', 0.40, 5, 0.02, 'zoh', DT)
    t, r, theta = sample_reference(trajectory_to_arrays(ref2, REFERENCE_JOINTS).points, DT)
    expected = FeedforwardController(stiffer, spec, settings, DT).command(r, theta)
    np.testing.assert_allclose(replayed(probe.commands[1], t), expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(replayed(probe.commands[0], t), expected_samples(ref)[1],
                               rtol=0, atol=1e-9)
    assert np.max(np.abs(expected - expected_samples(ref)[1])) > 1e-5   # a different command
    # with a payload set later, the new K_r, B_r stay
    assert comp.set_parameters([Parameter('payload_mass', value=0.128)])[0].successful
    assert (comp._model.radial_stiffness, comp._model.radial_damping) == (170.0, 1.3)


def test_a_move_seen_before_is_commanded_from_the_cache_stamped_for_its_own_start(graph):
    comp, probe = start(graph)
    for stamp in (STAMP, 40.0):           # the same move, planned again to start later
        probe.reference_pub.publish(reference(stamp=stamp))
    graph.spin_until(lambda: len(probe.commands) == 2 and len(probe.oks()) == 2,
                     'both commands and their statuses')
    first, again = probe.commands
    assert [s['cached'] for s in probe.oks()] == ['false', 'true']
    assert again.header.stamp == to_time(40.0) and first.header.stamp == to_time(STAMP)
    a, b = (trajectory_to_arrays(c, COMMAND_JOINTS).points for c in (first, again))
    for x, y in zip((a.t, a.p, a.v, a.a), (b.t, b.p, b.v, b.a)):
        np.testing.assert_array_equal(x, y)
    # a wafer picked: the next command of that move is computed for the new payload
    assert comp.set_parameters([Parameter('payload_mass', value=0.128)])[0].successful
    probe.reference_pub.publish(reference(stamp=60.0))
    graph.spin_until(lambda: len(probe.oks()) == 3, 'the third status')
    assert probe.oks()[2]['cached'] == 'false'
    c = trajectory_to_arrays(probe.commands[2], COMMAND_JOINTS).points
    assert np.max(np.abs(c.p - a.p)) > 1e-5


def test_reference_bytes_that_are_no_joint_trajectory_are_refused_saying_so(graph):
    comp, probe = start(graph)
    probe.reference_pub.publish(b'\x00\x01\x00\x00' + b'\xff' * 6)   # cut short
    probe.reference_pub.publish(reference())
    graph.spin_until(lambda: probe.commands, 'the good reference\'s command')
    (error,) = probe.errors()
    assert 'could not be read' in error and 'trajectory_msgs/msg/JointTrajectory' in error
    assert len(probe.commands) == 1


def test_command_cache_size_zero_computes_every_command(graph):
    comp, probe = start(graph, command_cache_size=0)
    for stamp in (STAMP, 40.0):
        probe.reference_pub.publish(reference(stamp=stamp))
    graph.spin_until(lambda: len(probe.oks()) == 2, 'both statuses')
    assert [s['cached'] for s in probe.oks()] == ['false', 'false']


def test_controller_switched_at_run_time_runs_the_next_reference(graph):
    comp, probe = start(graph)
    results = comp.set_parameters([Parameter('controller', value='lti'),
                                   Parameter('lti_pose', value=0.58),
                                   Parameter('knot_spacing', value=0.03),
                                   Parameter('discretization', value='foh'),
                                   Parameter('degree', value=4)])
    assert all(r.successful for r in results), [r.reason for r in results]
    assert comp.controller_key == 'lti580'
    probe.reference_pub.publish(reference())
    graph.spin_until(lambda: probe.commands and probe.oks(), 'the command')
    assert probe.oks()[0]['controller'] == 'lti580'
    spec, settings = compensator_settings(MODEL, 'lti', 0.58, 4, 0.03, 'foh', DT)
    t, r, theta = sample_reference(trajectory_to_arrays(reference(), REFERENCE_JOINTS).points, DT)
    expected = FeedforwardController(MODEL, spec, settings, DT).command(r, theta)
    np.testing.assert_allclose(replayed(probe.commands[0], t), expected, rtol=0, atol=1e-9)


# ---------------------------------------------------------------------- the pipeline
def pipeline(graph, namespace=None):
    kwargs = dict(context=graph.ctx, namespace=namespace) if namespace else dict(
        context=graph.ctx)
    gen = graph.add(TrajectoryGenerator(**kwargs))
    comp = graph.add(Compensator(**kwargs))
    probe = graph.add(Probe(**kwargs))
    graph.add(FakeArm(**kwargs))     # joint_states for the generator to plan from
    graph.spin_until(lambda: probe.goal_pub.get_subscription_count() >= 1
                     and gen.reference_pub.get_subscription_count() >= 3
                     and comp.command_pub.get_subscription_count() >= 1
                     and gen.planner.rest.at_rest, 'the match')
    return gen, comp, probe


def send_goal(probe: Probe, x: float, y: float = 0.0) -> float:
    msg = PoseStamped()
    msg.header.frame_id = 'frogleg_base'
    msg.pose.position.x, msg.pose.position.y = x, y
    msg.pose.orientation.w = 1.0
    sent = time.perf_counter()
    probe.goal_pub.publish(msg)
    return sent


def test_namespaced_pair_talks_only_under_its_namespace(graph):
    gen, comp, probe = pipeline(graph, '/robot1')
    outsider = graph.add(Probe(context=graph.ctx))       # the same topics at the root
    send_goal(probe, 0.4 * math.cos(0.5), 0.4 * math.sin(0.5))
    graph.spin_until(lambda: len(probe.commands) == 2, 'two commands under /robot1')
    assert [m.header.stamp for m in probe.commands] == [
        m.header.stamp for m in probe.references]
    graph.spin_until(lambda: '/robot1/compensator' in {s.name for s in probe.statuses},
                     "the compensator's status")
    # the arm (fake_arm) speaks of the commands it took, as the plant does
    assert {s.name for s in probe.statuses} <= {'/robot1/compensator', '/robot1/fake_arm'}
    for node, name in ((gen, 'trajectory_generator'), (comp, 'compensator')):
        topics = [t for t, _ in node.get_publisher_names_and_types_by_node(name, '/robot1')]
        topics += [t for t, _ in node.get_subscriber_names_and_types_by_node(name, '/robot1')]
        assert {t for t in topics if t not in ('/diagnostics', '/rosout',
                                               '/parameter_events')} <= {
            '/robot1/goal', '/robot1/reference', '/robot1/command', '/robot1/joint_states',
            '/robot1/command_status', '/robot1/trajectory_generator/stop'}
    assert outsider.goal_pub.get_subscription_count() == 0
    assert not outsider.references and not outsider.commands


def test_goal_to_command_latency_in_process(graph):
    gen, comp, probe = pipeline(graph)
    latencies = []
    for i, r in enumerate((0.58, 0.22, 0.58, 0.22, 0.58, 0.22)):
        sent = send_goal(probe, r)
        graph.spin_until(lambda: len(probe.commands) == i + 1, f'command {i}')
        latencies.append((probe.command_times[-1] - sent) * 1e3)
    compute = [float(s['compute_ms']) for s in probe.oks()]
    print(f'\ngoal -> command, in-process, full-range ltv moves: {np.round(latencies, 1)} ms '
          f'(median {np.median(latencies):.1f} ms; compensator compute median '
          f'{np.median(compute):.1f} ms)')
    assert len(probe.commands) == 6
