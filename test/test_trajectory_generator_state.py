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

"""trajectory_generator plans from where the arm is, and refuses goals in other frames.

In-process, with :class:`fake_arm.FakeArm` as the arm (it executes references exactly, or
drops the ones it is told to, and publishes joint_states). Every wait is bounded on a
condition.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from fake_arm import FakeArm
import numpy as np
import pytest
from rclpy.parameter import Parameter
from ros_testing import graph_namespace
from test_trajectory_generator_node import arrays, end, Probe, stamp, start, TIMEOUT
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core import diagnostics
from frogleg_ros.core.messages import arrays_to_trajectory, COMMAND_JOINTS
from frogleg_ros.core.model import FrogLegModel, motor_angles
from frogleg_ros.nodes.compensator import Compensator
from frogleg_ros.nodes.plant.node import Plant
from frogleg_ros.nodes.trajectory_generator import TrajectoryGenerator


@pytest.fixture
def graph():
    """A fresh context and executor; ``graph.add(node)`` spins it and destroys it after."""
    with graph_namespace(TIMEOUT) as g:
        yield g


def warnings(probe: Probe) -> list[str]:
    return [s.message for s in probe.statuses if s.level == DiagnosticStatus.WARN]


def wait_for_end(graph, gen, probe) -> None:
    """Until the node clock is past the last reference's end."""
    last = end(probe.references[-1])
    graph.spin_until(lambda: gen.get_clock().now().nanoseconds > last, 'the reference to end')


# ---------------------------------------------------------------------- frames
@pytest.mark.parametrize('frame', ['world', 'map'])
def test_goal_in_another_frame_is_refused_and_publishes_no_reference(graph, frame):
    gen, probe = start(graph)
    probe.send(0.4, frame=frame)
    probe.send(0.3, frame='')                  # empty: the base frame
    graph.spin_until(lambda: probe.references and probe.errors(), 'a refusal and a reference')
    (error,) = probe.errors()
    assert f"frame_id '{frame}' is not the base frame 'frogleg_base'" in error
    (ref,) = probe.references
    np.testing.assert_allclose(arrays(ref).p[-1], [0.3, 0.0], atol=1e-12)   # the good one's
    assert ref.header.frame_id == 'frogleg_base'


def test_base_frame_parameter_names_the_frame_goals_must_be_in(graph):
    gen, probe = start(graph, base_frame='robot1_base')
    probe.send(0.4, frame='frogleg_base')
    probe.send(0.3, frame='robot1_base')
    graph.spin_until(lambda: probe.references and probe.errors(), 'a refusal and a reference')
    assert "not the base frame 'robot1_base'" in probe.errors()[0]
    assert probe.references[0].header.frame_id == 'robot1_base'
    np.testing.assert_allclose(arrays(probe.references[0]).p[-1], [0.3, 0.0], atol=1e-12)


# ---------------------------------------------------------------------- no arm state
def test_goal_with_no_arm_state_waits_state_wait_and_is_refused(graph):
    gen = graph.add(TrajectoryGenerator(context=graph.ctx, parameter_overrides=[
        Parameter('state_wait', value=0.3)]))
    probe = graph.add(Probe(context=graph.ctx))
    graph.spin_until(lambda: probe.goal_pub.get_subscription_count() >= 1
                     and gen.reference_pub.get_subscription_count() >= 1, 'the match')
    probe.send(0.4)
    graph.spin_until(lambda: probe.errors(), 'the refusal')
    assert 'no joint_states from the arm yet' in probe.errors()[0]
    assert 'waited 0.3 s' in probe.errors()[0]
    assert not probe.references and gen.end_state is None


def test_goal_before_the_first_arm_state_is_planned_when_it_arrives(graph):
    gen = graph.add(TrajectoryGenerator(context=graph.ctx))
    probe = graph.add(Probe(context=graph.ctx))
    graph.spin_until(lambda: probe.goal_pub.get_subscription_count() >= 1
                     and gen.reference_pub.get_subscription_count() >= 1, 'the match')
    probe.send(0.4)
    graph.add(FakeArm((0.3, 0.0), context=graph.ctx))
    graph.spin_until(lambda: probe.references, 'the reference')
    np.testing.assert_allclose(arrays(probe.references[0]).p[[0, -1], 0], [0.3, 0.4],
                               atol=1e-12)
    assert not probe.errors()


def test_stale_arm_state_makes_a_goal_wait_then_be_refused(graph):
    gen, probe = start(graph, state_wait=0.2, state_timeout=0.1)
    graph.arm.publishing = False
    t0 = gen.get_clock().now().nanoseconds
    graph.spin_until(lambda: gen.get_clock().now().nanoseconds > t0 + 200_000_000,
                     'joint_states to go stale')
    probe.send(0.4)
    graph.spin_until(lambda: probe.errors(), 'the refusal')
    assert 'the last joint_states arrived' in probe.errors()[0]
    assert not probe.references


# ---------------------------------------------------------------------- plan from the arm
def test_first_goal_is_planned_from_the_measured_pose(graph):
    gen, probe = start(graph, pose=(0.45, -0.3))
    probe.send(0.3 * np.cos(-0.3), 0.3 * np.sin(-0.3))
    graph.spin_until(lambda: probe.references, 'the reference')
    np.testing.assert_allclose(arrays(probe.references[0]).p[[0, -1], 0], [0.45, 0.3],
                               atol=1e-12)
    np.testing.assert_allclose(arrays(probe.references[0]).p[:, 1], -0.3, atol=1e-12)
    assert not warnings(probe) and not probe.errors()


def test_a_lost_reference_is_noticed_at_rest_and_its_goal_planned_again_from_the_arm(graph):
    gen, probe = start(graph, settle_time=0.05, start_delay=0.0)
    graph.arm.drop = 1                         # the compensator was down: never executed
    probe.send(0.25)
    graph.spin_until(lambda: probe.references, 'the lost reference')
    wait_for_end(graph, gen, probe)
    probe.send(0.30)
    graph.spin_until(lambda: len(probe.references) == 3 and warnings(probe),
                     'the lost goal planned again, the next one after it, and the re-sync')
    # the lost goal first, from where the arm is, then the new one from its end
    np.testing.assert_allclose(arrays(probe.references[1]).p[[0, -1], 0], [0.22, 0.25],
                               atol=1e-12)
    np.testing.assert_allclose(arrays(probe.references[2]).p[[0, -1], 0], [0.25, 0.30],
                               atol=1e-12)
    (warning,) = warnings(probe)
    assert 're-synchronised' in warning and 'from where the last reference ends' in warning
    # and they are executed: the arm ends at the goal, and the plan agrees with it again
    graph.spin_until(lambda: len(graph.arm.executed) == 2, 'the arm to take them')
    wait_for_end(graph, gen, probe)
    probe.send(0.35)
    graph.spin_until(lambda: len(probe.references) == 4, 'a fourth reference')
    assert arrays(probe.references[3]).p[0, 0] == pytest.approx(0.30, abs=1e-12)
    assert len(warnings(probe)) == 1 and not probe.errors()


def test_a_lost_reference_is_noticed_while_it_should_be_moving_and_its_goal_kept(graph):
    gen, probe = start(graph, start_delay=0.0)
    graph.arm.stall = 1                        # accepted (its status), then never executed
    probe.send(0.58)                           # about 2 s of motion
    graph.spin_until(lambda: probe.references, 'the lost reference')
    t_lost = stamp(probe.references[0]) + 300_000_000
    graph.spin_until(lambda: gen.get_clock().now().nanoseconds > t_lost, 'lost_after')
    probe.send(0.30)
    graph.spin_until(lambda: len(probe.references) == 3 and warnings(probe),
                     'the lost goal again, the next reference and the re-sync')
    second, third = probe.references[1:]
    assert stamp(second) < end(probe.references[0])       # not queued after the lost one
    np.testing.assert_allclose(arrays(second).p[[0, -1], 0], [0.22, 0.58], atol=1e-12)
    np.testing.assert_allclose(arrays(third).p[[0, -1], 0], [0.58, 0.30], atol=1e-12)
    assert stamp(third) == end(second)                    # queued after it
    assert 'should be moving it' in warnings(probe)[0]
    assert not probe.errors()


def test_a_reference_nobody_confirms_is_lost_after_delivery_timeout_its_goal_refused_by_name(
        graph):
    # no word from the plant and no move: it may be late, so lost_after does not judge it,
    # and the next goal is not queued behind it (a late command ends late); after
    # delivery_timeout it is taken as lost, its goal refused by name, and the next goal
    # planned from where the arm is
    gen, probe = start(graph, start_delay=0.0, delivery_timeout=1.0, settle_time=0.05)
    graph.arm.drop = 1
    probe.send(0.58)
    probe.send(0.30)
    graph.spin_until(lambda: len(probe.references) == 1 and len(gen._waiting) == 1,
                     'the reference, and the next goal waiting for its word')
    t_lost = stamp(probe.references[0]) + 500_000_000
    graph.spin_until(lambda: gen.get_clock().now().nanoseconds > t_lost, 'lost_after twice')
    assert not warnings(probe) and len(gen.planner.references) == 1    # not yet
    graph.spin_until(lambda: len(probe.references) == 2, 'the next goal planned')
    lost, goal = probe.errors()
    assert 'taken as lost' in lost
    assert goal.startswith('refused goal x=0.5800 m') and 'was taken as lost' in goal
    np.testing.assert_allclose(arrays(probe.references[1]).p[[0, -1], 0], [0.22, 0.30],
                               atol=1e-12)
    graph.spin_until(lambda: graph.arm.executed, 'the arm to take it')


def test_goals_are_all_executed_when_every_status_of_the_arm_is_lost(graph):
    # the arm's word on each reference never arrives (a starved or unmatched status path):
    # joint_states showing each move running confirm it, so nothing is taken as lost
    gen, probe = start(graph, start_delay=0.0, settle_time=0.05, delivery_timeout=0.5)
    graph.arm.silent = True
    goals = [0.40, 0.30, 0.45]
    for x in goals:
        probe.send(x)
    # each reference is published again until its move runs (copies): count them by stamp
    graph.spin_until(lambda: len({stamp(r) for r in probe.references}) == len(goals),
                     'the references')
    last = max(end(r) for r in probe.references)
    graph.spin_until(lambda: gen.get_clock().now().nanoseconds > last, 'the last to end')
    t_after = gen.get_clock().now().nanoseconds + 700_000_000    # past delivery_timeout
    graph.spin_until(lambda: gen.get_clock().now().nanoseconds > t_after, 'the timeout')
    assert len(graph.arm.executed) == len(goals) == len({stamp(r) for r in probe.references})
    assert graph.arm.state(gen.get_clock().now().nanoseconds)[0] == pytest.approx(0.45,
                                                                                  abs=1e-9)
    assert not probe.errors() and not warnings(probe)
    assert not len(gen.redelivery)


def test_a_goal_while_a_reference_runs_is_queued_from_its_end(graph):
    gen, probe = start(graph, start_delay=0.0)
    probe.send(0.40)
    graph.spin_until(lambda: probe.references and graph.arm.executed, 'the first move')
    t_mid = stamp(probe.references[0]) + 300_000_000
    graph.spin_until(lambda: gen.get_clock().now().nanoseconds > t_mid, 'the move to run')
    probe.send(0.30)
    graph.spin_until(lambda: len(probe.references) == 2, 'the next reference')
    first, second = probe.references
    assert stamp(second) == end(first)
    np.testing.assert_allclose(arrays(second).p[[0, -1], 0], [0.40, 0.30], atol=1e-12)
    assert not warnings(probe)


def publish_refusal(probe: Probe, name: str, key: str, stamp_ns: int) -> None:
    msg = DiagnosticArray()
    msg.status = [DiagnosticStatus(level=DiagnosticStatus.ERROR, name=name,
                                   message='refused command: planned for an arm elsewhere',
                                   values=[KeyValue(key=key,
                                                    value=diagnostics.format_stamp(stamp_ns))])]
    probe.diag_pub.publish(msg)


@pytest.mark.parametrize('name, key', [
    ('/plant', diagnostics.COMMAND_STAMP),
    ('/compensator', diagnostics.REFERENCE_STAMP),
])
def test_a_refusal_downstream_drops_the_reference_from_the_plan(graph, name, key):
    gen, probe = start(graph, start_delay=1.0)
    probe.diag_pub = probe.create_publisher(DiagnosticArray, '/diagnostics', 10)
    graph.spin_until(lambda: probe.diag_pub.get_subscription_count() >= 2, 'the match')
    graph.arm.drop = 1
    probe.send(0.40)
    graph.spin_until(lambda: probe.references, 'the reference')
    # another robot's refusal of the same stamp is not ours: only the second one counts
    publish_refusal(probe, '/robot2' + name, key, stamp(probe.references[0]))
    publish_refusal(probe, name, key, stamp(probe.references[0]))
    graph.spin_until(lambda: warnings(probe), 'the re-sync')
    (warning,) = warnings(probe)
    assert 'was refused downstream' in warning and f'({name}: refused command' in warning
    assert gen.end_state == pytest.approx((0.22, 0.0)) and gen.end_time is None
    # the next goal is planned from where the arm is, at once
    probe.send(0.30)
    graph.spin_until(lambda: len(probe.references) == 2, 'the next reference')
    np.testing.assert_allclose(arrays(probe.references[1]).p[0, 0], 0.22, atol=1e-12)


def test_the_real_plant_refusing_a_command_is_seen_and_the_next_goal_executed(graph):
    """Another sender moves the arm after a goal was planned: the plant refuses its command
    (planned for an arm that is elsewhere), the generator drops the reference on the plant's
    ERROR, and the next goal is planned from where the arm is and executed."""
    gen = graph.add(TrajectoryGenerator(context=graph.ctx, parameter_overrides=[
        Parameter('start_delay', value=1.0), Parameter('settle_time', value=0.1)]))
    graph.add(Compensator(context=graph.ctx))
    plant = graph.add(Plant(context=graph.ctx, parameter_overrides=[
        Parameter('realtime_priority', value=0)]))
    probe = graph.add(Probe(context=graph.ctx))
    other = probe.create_publisher(JointTrajectory, 'command', 10)
    graph.spin_until(lambda: gen.planner.rest.at_rest and other.get_subscription_count() >= 1
                     and gen.reference_pub.get_subscription_count() >= 2, 'the suite')

    def plant_said(level, stamp_ns):
        text = diagnostics.format_stamp(stamp_ns)
        return [s for s in probe.statuses if s.name == '/plant' and s.level == level
                and any(kv.key == diagnostics.COMMAND_STAMP and kv.value == text
                        for kv in s.values)]

    # the other sender: 0.22 -> 0.25 m in 0.3 s, from 0.5 s from now (so the arm is still at
    # rest at 0.22 m when the goal is planned, and at 0.25 m when its command starts)
    model = FrogLegModel()
    motors = motor_angles(model.half_angle(np.array([0.22, 0.25])), 0.0)
    later = gen.get_clock().now().nanoseconds + 500_000_000
    command = arrays_to_trajectory(0.0, COMMAND_JOINTS, [0.0, 0.3], motors)
    command.header.stamp.sec, command.header.stamp.nanosec = divmod(later, 1_000_000_000)
    other.publish(command)
    graph.spin_until(lambda: plant_said(DiagnosticStatus.OK, later), 'the plant to take it')
    probe.send(0.40)
    graph.spin_until(lambda: probe.references, 'the reference')
    first = stamp(probe.references[0])
    assert first > later + 300_000_000
    graph.spin_until(lambda: plant_said(DiagnosticStatus.ERROR, first) and warnings(probe),
                     "the plant's refusal and the re-sync")
    assert 'planned for an arm that is elsewhere' in plant_said(DiagnosticStatus.ERROR,
                                                                first)[0].message
    assert 'was refused downstream' in warnings(probe)[0] and gen.end_time is None
    graph.spin_until(lambda: gen.planner.rest.at_rest and not plant.busy(), 'the arm at rest')
    probe.send(0.30)
    graph.spin_until(lambda: len(probe.references) == 2, 'the next reference')
    second = probe.references[1]
    np.testing.assert_allclose(arrays(second).p[[0, -1], 0], [0.25, 0.30], atol=1e-9)
    graph.spin_until(lambda: plant_said(DiagnosticStatus.OK, stamp(second))
                     or plant_said(DiagnosticStatus.WARN, stamp(second)), 'the plant to take it')
    assert not plant_said(DiagnosticStatus.ERROR, stamp(second))


def test_a_command_that_came_late_is_followed_from_where_it_really_ends(graph):
    """A compensator that takes a reference 0.9 s late (the CI failure of 2026-12-15: a
    compensator that had just started, a realtime plant): the plant starts its command on
    arrival and says so; the generator moves that reference by the shift, so the next goal is
    queued after where the arm really is, and the plant takes its command (before: queued at
    the unshifted end, the arm was 0.1068 rad short and the plant refused it)."""
    gen = graph.add(TrajectoryGenerator(context=graph.ctx, parameter_overrides=[
        Parameter('start_delay', value=0.2), Parameter('lost_after', value=0.2)]))
    plant = graph.add(Plant(context=graph.ctx, parameter_overrides=[
        Parameter('realtime_priority', value=0)]))
    probe = graph.add(Probe(context=graph.ctx))
    compensator = Compensator(context=graph.ctx)   # matched, but not spun until later
    graph.spin_until(lambda: gen.planner.rest.at_rest
                     and gen.reference_pub.get_subscription_count() >= 2
                     and compensator.command_pub.get_subscription_count() >= 1
                     and probe.goal_pub.get_subscription_count() >= 1, 'the suite')

    def plant_said(stamp_ns, *levels):
        text = diagnostics.format_stamp(stamp_ns)
        return [s for s in probe.statuses if s.name == '/plant' and s.level in levels
                and any(kv.key == diagnostics.COMMAND_STAMP and kv.value == text
                        for kv in s.values)]

    probe.send(0.40)
    graph.spin_until(lambda: probe.references, 'the first reference')
    first = probe.references[0]
    late = stamp(first) + 900_000_000
    graph.spin_until(lambda: gen.get_clock().now().nanoseconds > late, 'the compensator late')
    graph.add(compensator)
    graph.spin_until(lambda: plant_said(stamp(first), DiagnosticStatus.WARN), 'the shift')
    (shifted,) = plant_said(stamp(first), DiagnosticStatus.WARN)
    shift = int(round(float({kv.key: kv.value for kv in shifted.values}['shift']) * 1e9))
    assert shift >= 900_000_000 and 'shifted' in shifted.message
    graph.spin_until(lambda: gen.end_time.nanoseconds == end(first) + shift,
                     'the generator to move its plan by the shift')
    probe.send(0.22)
    # the generator published the first again while the plant said nothing of it (delivery)
    graph.spin_until(lambda: probe.references[-1] is not first
                     and stamp(probe.references[-1]) != stamp(first), 'the second reference')
    second = probe.references[-1]
    assert stamp(second) == end(first) + shift
    np.testing.assert_allclose(arrays(second).p[[0, -1], 0], [0.40, 0.22], atol=1e-12)
    graph.spin_until(lambda: plant_said(stamp(second), DiagnosticStatus.OK,
                                        DiagnosticStatus.WARN, DiagnosticStatus.ERROR),
                     "the plant's word on the second command")
    assert not plant_said(stamp(second), DiagnosticStatus.ERROR), probe.errors()
    assert not probe.errors()
    graph.spin_until(lambda: gen.get_clock().now().nanoseconds > end(second) + shift
                     and not plant.busy(), 'the second move to end')
    assert gen.planner.decide(gen.get_clock().now().nanoseconds,
                              gen._steady.now().nanoseconds).resync is None


def test_under_use_sim_time_a_goal_before_the_first_clock_waits_for_it(graph):
    """A generator restarted under use_sim_time planned before its first /clock message and
    stamped the reference 0.2 s, 18 s before the plant's present (CI, test_fault_recovery
    step 6); the goal now waits for the clock."""
    from rosgraph_msgs.msg import Clock as ClockMsg
    gen, probe = start(graph, use_sim_time=True, start_delay=0.2)
    clock_pub = probe.create_publisher(ClockMsg, '/clock', 10)
    graph.spin_until(lambda: clock_pub.get_subscription_count() >= 1, 'the /clock match')
    probe.send(0.30)
    graph.spin_until(lambda: gen._wait_reason and 'ROS clock has not started' in gen._wait_reason,
                     'the goal to wait for the clock')
    assert not probe.references
    msg = ClockMsg()
    msg.clock.sec = 50
    clock_pub.publish(msg)
    graph.spin_until(lambda: probe.references, 'the reference once the clock runs')
    assert stamp(probe.references[0]) == 50_200_000_000      # 50 s + start_delay
    np.testing.assert_allclose(arrays(probe.references[0]).p[[0, -1], 0], [0.22, 0.30],
                               atol=1e-12)
