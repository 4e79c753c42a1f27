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

"""A stop and a preemption mid-move through the node suite, in-process and launch-free.

trajectory_generator, compensator and a realtime plant on one executor with a probe that sends
goals, calls ``~/stop`` (service and topic) and watches ``reference``, ``command``,
``blade_pose`` and ``/diagnostics``. Each stop or preemption is judged by the simulated blade:
it must come to rest within 20 um of where the stop's plan (or the new goal) says. The handoff
lead is the longest allowed here, 200 ms (not the default 15 ms): the compensator's fit, the
plant's command callback and every other node's share one thread in this test, on a shared
machine (benchmarks/bench_stop.py measures the lead the node processes need).
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_testing import graph_namespace
from std_msgs.msg import Empty
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core.defaults import MAX_HANDOFF_LEAD
from frogleg_ros.core.diagnostics import stamp_ns
from frogleg_ros.core.messages import REFERENCE_JOINTS, trajectory_to_arrays
from frogleg_ros.nodes.compensator import Compensator
from frogleg_ros.nodes.plant.node import Plant
from frogleg_ros.nodes.trajectory_generator import TrajectoryGenerator
from frogleg_ros.planning.stop_rules import STOP_ATTEMPTS
from frogleg_ros.planning.stopping import MovingState, plan_stop
from frogleg_ros.planning.trajectory import plan_move

TIMEOUT = 20.0
LEAD = MAX_HANDOFF_LEAD
#: how close the blade must come to rest to where the stop or the new goal says [m]
BLADE_TOLERANCE = 20e-6
NS = 1_000_000_000


class Probe(Node):
    """Sends goals and stops; keeps references, commands, the blade radius and statuses."""

    def __init__(self, **kwargs) -> None:
        super().__init__('probe', **kwargs)
        self.goal_pub = self.create_publisher(PoseStamped, 'goal', 10)
        self.stop_pub = self.create_publisher(Empty, 'trajectory_generator/stop', 10)
        self.stop_client = self.create_client(Trigger, 'trajectory_generator/stop')
        self.references: list[JointTrajectory] = []
        self.commands: list[JointTrajectory] = []
        self.statuses: list[DiagnosticStatus] = []
        self.blade: list[tuple[int, float]] = []   # (stamp [ns], r [m])
        self.create_subscription(JointTrajectory, 'reference', self.references.append, 10)
        self.create_subscription(JointTrajectory, 'command', self.commands.append, 10)
        self.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: self.statuses.extend(m.status), 100)
        # the newest sample only: a backlog of 1 kHz callbacks would hold up the compensator,
        # which this executor serves too
        self.create_subscription(PoseStamped, 'blade_pose', self._on_pose,
                                 QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))

    def _on_pose(self, msg: PoseStamped) -> None:
        self.blade.append((stamp_ns(msg.header.stamp),
                           math.hypot(msg.pose.position.x, msg.pose.position.y)))

    def send(self, r: float, theta: float = 0.0, frame: str = 'frogleg_base') -> None:
        msg = PoseStamped()
        msg.header.frame_id = frame
        msg.pose.position.x, msg.pose.position.y = r * math.cos(theta), r * math.sin(theta)
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)

    def errors(self) -> list[str]:
        return [s.message for s in self.statuses if s.level == DiagnosticStatus.ERROR]

    def now_ns(self) -> int:
        """The blade's latest sample time [ns]."""
        return self.blade[-1][0] if self.blade else 0


@pytest.fixture
def suite():
    with graph_namespace(TIMEOUT) as g:
        yield g


def start(g, **generator):
    params = {'handoff_lead': LEAD, 'start_delay': 0.2, **generator}
    g.gen = g.add(TrajectoryGenerator(context=g.ctx, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))
    g.comp = g.add(Compensator(context=g.ctx))
    g.plant = g.add(Plant(context=g.ctx, parameter_overrides=[Parameter('mode',
                                                                        value='realtime')]))
    g.probe = probe = g.add(Probe(context=g.ctx))
    g.spin_until(lambda: probe.goal_pub.get_subscription_count() >= 1
                 and probe.stop_client.service_is_ready()
                 and probe.stop_pub.get_subscription_count() >= 1
                 and g.gen.reference_pub.get_subscription_count() >= 2
                 and g.comp.command_pub.get_subscription_count() >= 2
                 and len(probe.blade) > 10 and g.gen.planner.rest.at_rest, 'the suite')
    return probe


def call_stop(g) -> Trigger.Response:
    future = g.probe.stop_client.call_async(Trigger.Request())
    g.spin_until(future.done, 'the stop service to answer')
    return future.result()


def move_to(g, r: float, fraction: float) -> JointTrajectory:
    """Send a goal and spin until its reference has run ``fraction`` of its motion."""
    probe = g.probe
    n = len(probe.references)
    probe.send(r)
    g.spin_until(lambda: len(probe.references) > n, 'the reference')
    ref = probe.references[n]
    motion = trajectory_to_arrays(ref, REFERENCE_JOINTS).points.t[-2]
    at = stamp_ns(ref.header.stamp) + int(fraction * motion * NS)
    g.spin_until(lambda: probe.now_ns() >= at, f'{fraction:.0%} of the move')
    return ref


def rest_of(g, ref: JointTrajectory, what: str) -> float:
    """Spin until the blade has had 0.3 s after ``ref``'s motion end; its last radius [m]."""
    arrays = trajectory_to_arrays(ref, REFERENCE_JOINTS).points
    end = stamp_ns(ref.header.stamp) + int(arrays.t[-2] * NS) + int(0.3 * NS)
    g.spin_until(lambda: g.probe.now_ns() >= end, what)
    return g.probe.blade[-1][1]


def accepted(probe: Probe, ref: JointTrajectory) -> list[DiagnosticStatus]:
    """The plant's OK statuses for the command of ``ref``."""
    stamp = ref.header.stamp
    text = f'{stamp.sec}.{stamp.nanosec:09d}'
    return [s for s in probe.statuses if s.message == 'command accepted'
            and any(kv.key == 'command_stamp' and kv.value == text for kv in s.values)]


def test_stop_mid_move_rests_where_the_jerk_limited_stop_from_the_handoff_says(suite):
    probe = start(suite)
    first = move_to(suite, 0.58, 0.4)
    answer = call_stop(suite)
    assert answer.success and answer.message.startswith('stopping'), answer.message
    suite.spin_until(lambda: len(probe.references) == 2, 'the stop reference')
    stop = probe.references[1]
    handoff = stamp_ns(stop.header.stamp) - stamp_ns(first.header.stamp)
    # the handoff is on the control grid, the stop planned from the reference's state there
    assert handoff % 1_000_000 == 0
    move = plan_move(0.22, 0.58)
    expected = plan_stop(MovingState.of(move, handoff / NS), workspace=(0.22, 0.58))
    points = trajectory_to_arrays(stop, REFERENCE_JOINTS).points
    assert points.v[0, 0] > 0.05        # it starts in motion
    np.testing.assert_allclose(points.p[-1, 0], expected.goal, rtol=0, atol=1e-12)
    np.testing.assert_allclose(points.t[-2], expected.duration, rtol=0, atol=1e-9)
    suite.spin_until(lambda: accepted(probe, stop), 'the plant to take the replacement')
    (status,) = accepted(probe, stop)
    assert {kv.key: kv.value for kv in status.values}['replaces'] == \
        f'{first.header.stamp.sec}.{first.header.stamp.nanosec:09d}'
    r = rest_of(suite, stop, 'the stop to settle')
    assert abs(r - expected.goal) < BLADE_TOLERANCE, (r, expected.goal)
    assert expected.goal < 0.58 - 0.01
    assert not probe.errors(), probe.errors()


def test_preempting_goal_mid_move_ends_at_the_new_goal(suite):
    probe = start(suite, busy_policy='preempt')
    move_to(suite, 0.58, 0.5)
    probe.send(0.30)
    suite.spin_until(lambda: len(probe.references) == 2, 'the preempting reference')
    new = probe.references[1]
    points = trajectory_to_arrays(new, REFERENCE_JOINTS).points
    assert points.v[0, 0] > 0.05 and points.p[-1, 0] == pytest.approx(0.30, abs=1e-12)
    suite.spin_until(lambda: accepted(probe, new), 'the plant to take the replacement')
    r = rest_of(suite, new, 'the new goal')
    assert abs(r - 0.30) < BLADE_TOLERANCE, r
    assert not probe.errors(), probe.errors()


def test_stop_at_rest_moves_nothing_and_a_second_stop_is_answered(suite):
    probe = start(suite)
    answer = call_stop(suite)
    assert answer.success and 'nothing to stop' in answer.message, answer.message
    first = move_to(suite, 0.50, 0.3)
    # the first stop by the topic (for scripts), the second by the service while it runs
    probe.stop_pub.publish(Empty())
    suite.spin_until(lambda: len(probe.references) == 2, 'the stop reference')
    answer = call_stop(suite)
    assert answer.success and answer.message.startswith('already stopping'), answer.message
    stop = probe.references[1]
    r = rest_of(suite, stop, 'the stop to settle')
    assert len(probe.references) == 2      # the stops at rest and while stopping: none more
    assert stamp_ns(stop.header.stamp) > stamp_ns(first.header.stamp)
    rest = trajectory_to_arrays(stop, REFERENCE_JOINTS).points.p[-1, 0]
    assert abs(r - rest) < BLADE_TOLERANCE
    answer = call_stop(suite)
    assert answer.success and 'nothing to stop' in answer.message, answer.message


def test_stop_drops_the_queued_goal_by_name(suite):
    probe = start(suite, busy_policy='queue')
    move_to(suite, 0.58, 0.0)
    probe.send(0.40)
    suite.spin_until(lambda: len(probe.references) == 2, 'the queued reference')
    at = stamp_ns(probe.references[0].header.stamp) + int(0.5 * NS)
    suite.spin_until(lambda: probe.now_ns() >= at, 'mid-move')
    answer = call_stop(suite)
    assert answer.success and '1 queued goals dropped' in answer.message, answer.message
    # the attempt the plant takes (a stall of the shared process, e.g. a 200 ms gc pass, can
    # make the first late: it is then planned again from the running move)
    suite.spin_until(lambda: any(accepted(probe, ref) for ref in probe.references[2:]),
                     'the plant to take the stop')
    (stop,) = [ref for ref in probe.references[2:] if accepted(probe, ref)]
    r = rest_of(suite, stop, 'the stop to settle')
    rest = trajectory_to_arrays(stop, REFERENCE_JOINTS).points.p[-1, 0]
    assert abs(r - rest) < BLADE_TOLERANCE and abs(r - 0.40) > 1e-3
    dropped = [e for e in probe.errors() if 'goal x=0.4000' in e]
    assert dropped and all('dropped by a stop' in e for e in dropped), probe.errors()
    # the queued goal's command was dropped at the plant too: the arm stays at the stop
    queued = stamp_ns(probe.references[1].header.stamp)
    end = queued + int(1.0 * NS)
    suite.spin_until(lambda: probe.now_ns() >= end, 'past the queued move')
    assert abs(probe.blade[-1][1] - rest) < BLADE_TOLERANCE


@pytest.mark.parametrize('goal, frame, reason', [
    (0.70, 'frogleg_base', 'outside the workspace'),
    (0.30, 'map', 'frame'),
])
def test_refused_preempting_goal_leaves_the_running_move_alone(suite, goal, frame, reason):
    probe = start(suite, busy_policy='preempt')
    first = move_to(suite, 0.58, 0.3)
    probe.send(goal, frame=frame)
    suite.spin_until(lambda: probe.errors(), 'the refusal')
    (error,) = probe.errors()
    assert reason in error, error
    r = rest_of(suite, first, 'the running move to end')
    assert len(probe.references) == 1
    assert abs(r - 0.58) < BLADE_TOLERANCE


def test_stop_whose_replacement_arrives_late_is_planned_again_with_a_longer_lead(suite):
    # 2 ms: the compensator's fit alone takes longer, so the first replacement comes late
    probe = start(suite, handoff_lead=0.002)
    first = move_to(suite, 0.58, 0.3)
    answer = call_stop(suite)
    assert answer.success, answer.message
    suite.spin_until(lambda: len(probe.references) >= 3, 'the stop planned again')
    late, again = probe.references[1:3]
    assert stamp_ns(again.header.stamp) > stamp_ns(late.header.stamp)
    suite.spin_until(lambda: any('a replacement must arrive before its start' in e
                                 for e in probe.errors()), "the plant's refusal")
    # then stopped (2, 4, 8, 16 or 32 ms of lead) or, refused each time, the move completes
    suite.spin_until(lambda: probe.now_ns() >= stamp_ns(first.header.stamp) + int(2.5 * NS),
                     'the move or the stop to end')
    refs = list({stamp_ns(ref.header.stamp): ref for ref in probe.references[1:]}.values())
    assert len(refs) <= STOP_ATTEMPTS   # distinct stamps: a copy published again is one
    taken = [ref for ref in refs if accepted(probe, ref)]
    r = probe.blade[-1][1]
    if taken:
        rest = trajectory_to_arrays(taken[-1], REFERENCE_JOINTS).points.p[-1, 0]
        assert abs(r - rest) < BLADE_TOLERANCE
    else:
        assert len(refs) == STOP_ATTEMPTS
        assert any(f'refused {STOP_ATTEMPTS} times' in e for e in probe.errors())
        assert abs(r - 0.58) < BLADE_TOLERANCE


def test_preemption_whose_replacement_arrives_late_is_planned_again(suite):
    probe = start(suite, busy_policy='preempt', handoff_lead=0.002)
    move_to(suite, 0.58, 0.3)
    probe.send(0.30)
    suite.spin_until(lambda: len(probe.references) >= 3, 'the preemption planned again')
    suite.spin_until(lambda: any(accepted(probe, ref) for ref in probe.references[1:])
                     or any('refused goal x=0.3000' in e for e in probe.errors()),
                     'the plant to take one, or the goal refused')
    taken = [ref for ref in probe.references[1:] if accepted(probe, ref)]
    if taken:   # at 4, 8, 16 or 32 ms of lead
        r = rest_of(suite, taken[-1], 'the new goal')
        assert abs(r - 0.30) < BLADE_TOLERANCE, r
    else:      # refused each time: the running move completes (a copy published again, of
        # a reference nobody had confirmed yet, has the same stamp)
        assert len({stamp_ns(ref.header.stamp) for ref in probe.references}) == 1 + STOP_ATTEMPTS
