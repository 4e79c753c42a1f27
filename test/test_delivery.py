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

"""The delivery rule (frogleg_ros/ros/delivery.py): trajectory_generator holds a goal and the
compensator a command until the publisher has matched its subscribers; after
``delivery_timeout`` the goal (command) is refused with an ERROR on /diagnostics and nothing is
published.

In-process, bounded waits on conditions. A subscriber that "is not there yet" is one created
later in the test (what a restarted compensator or plant is until discovery ends).
"""

from __future__ import annotations

from types import SimpleNamespace

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from fake_arm import FakeArm
from geometry_msgs.msg import PoseStamped
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from ros_testing import graph_namespace
from test_compensator_node import reference
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core import diagnostics
from frogleg_ros.nodes.compensator import Compensator
from frogleg_ros.nodes.trajectory_generator import TrajectoryGenerator
from frogleg_ros.ros.delivery import unmatched

TIMEOUT = 10.0   # s, upper bound of every wait; each ends as soon as its condition holds


@pytest.fixture
def graph():
    with graph_namespace(TIMEOUT) as g:
        yield g


class User(Node):
    """Publishes goals and references; records /diagnostics. Subscribes nothing else, so
    ``reference`` and ``command`` have no subscriber until :meth:`listen` adds one."""

    def __init__(self, **kwargs) -> None:
        super().__init__('user', **kwargs)
        self.goal_pub = self.create_publisher(PoseStamped, 'goal', 10)
        self.reference_pub = self.create_publisher(JointTrajectory, 'reference', 10)
        self.statuses: list[DiagnosticStatus] = []
        self.received: dict[str, list[JointTrajectory]] = {'reference': [], 'command': []}
        self.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: self.statuses.extend(m.status), 100)

    def listen(self, topic: str) -> None:
        self.create_subscription(JointTrajectory, topic, self.received[topic].append, 10)

    def goal(self, r: float) -> None:
        msg = PoseStamped()
        msg.header.frame_id = 'frogleg_base'
        msg.pose.position.x = r
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)

    def errors(self) -> list[DiagnosticStatus]:
        return [s for s in self.statuses if s.level == DiagnosticStatus.ERROR]

    def oks(self) -> list[DiagnosticStatus]:
        return [s for s in self.statuses if s.level == DiagnosticStatus.OK]


def values(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


# ---------------------------------------------------------------------- the rule
def _fake(matched: int, durabilities: list[DurabilityPolicy]):
    publisher = SimpleNamespace(topic_name='/ns/reference', qos_profile=QoSProfile(depth=10),
                                get_subscription_count=lambda: matched)
    infos = [SimpleNamespace(qos_profile=QoSProfile(depth=10, durability=d))
             for d in durabilities]
    node = SimpleNamespace(get_subscriptions_info_by_topic=lambda topic: infos,
                           count_subscribers=lambda topic: len(infos))
    return node, publisher


@pytest.mark.parametrize('matched, listed, reason', [
    (0, [], '/ns/reference has no matched subscription'),
    (0, [DurabilityPolicy.VOLATILE], '/ns/reference has no matched subscription'),
    # an observer matched, a restarted compensator listed in the graph but not matched yet
    (1, [DurabilityPolicy.VOLATILE] * 2,
     '/ns/reference has matched 1 of the 2 subscriptions the graph lists'),
    (2, [DurabilityPolicy.VOLATILE] * 2, None),
    (2, [DurabilityPolicy.VOLATILE], None),     # the graph not told yet of one it matched
    # a subscriber asking for transient_local never matches a volatile writer: not waited for
    (1, [DurabilityPolicy.VOLATILE, DurabilityPolicy.TRANSIENT_LOCAL], None),
])
def test_unmatched_counts_the_compatible_subscriptions_the_graph_lists(matched, listed, reason):
    assert unmatched(*_fake(matched, listed)) == reason


@pytest.mark.parametrize('matched, listed', [(1, 1), (2, 1), (2, 2)])
def test_unmatched_reads_no_qos_when_the_graph_lists_no_more_than_are_matched(matched, listed):
    # the fast path: every listed subscription matched, so every compatible one is
    node, publisher = _fake(matched, [DurabilityPolicy.VOLATILE] * listed)
    node.get_subscriptions_info_by_topic = None   # calling it would raise
    assert unmatched(node, publisher) is None


def test_unmatched_on_a_real_graph(graph):
    node = graph.add(Node('talker', context=graph.ctx))
    pub = node.create_publisher(JointTrajectory, 'reference', 10)
    assert unmatched(node, pub) == '/reference has no matched subscription'
    other = graph.add(Node('listener', context=graph.ctx))
    other.create_subscription(JointTrajectory, 'reference', lambda m: None,
                              QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    graph.spin_until(lambda: len(node.get_subscriptions_info_by_topic('/reference')) == 1,
                     'the graph to list the incompatible subscription')
    assert unmatched(node, pub) == '/reference has no matched subscription'
    other.create_subscription(JointTrajectory, 'reference', lambda m: None, 10)
    graph.spin_until(lambda: unmatched(node, pub) is None, 'the match')
    assert pub.get_subscription_count() == 1


# ---------------------------------------------------------------------- trajectory_generator
def generator_without_compensator(graph, **params):
    """A generator, an arm at rest at 0.22 m that it hears from, and a user; nobody subscribes
    ``reference`` (the arm's subscription is removed: a compensator not yet discovered)."""
    gen = graph.add(TrajectoryGenerator(context=graph.ctx, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))
    user = graph.add(User(context=graph.ctx))
    arm = graph.add(FakeArm((0.22, 0.0), context=graph.ctx))
    for sub in list(arm.subscriptions):
        if sub.topic_name == '/reference':
            arm.destroy_subscription(sub)
    graph.spin_until(lambda: user.goal_pub.get_subscription_count() >= 1
                     and gen.planner.rest.at_rest, 'the goal match and the arm at rest')
    graph.spin_until(lambda: not gen.get_subscriptions_info_by_topic('/reference'),
                     "the arm's reference subscription to leave the graph")
    return gen, user


def test_a_goal_is_held_until_reference_is_matched_and_planned_then(graph):
    gen, user = generator_without_compensator(graph)
    user.goal(0.40)
    graph.spin_until(lambda: gen._waiting, 'the goal to be held')
    held_at = gen.get_clock().now().nanoseconds
    assert gen.end_state is None          # nothing planned while it is held
    user.listen('reference')              # the compensator is discovered
    graph.spin_until(lambda: user.received['reference'], 'the reference')
    (ref,) = user.received['reference']
    assert ref.points[-1].positions[0] == pytest.approx(0.40, abs=1e-12)
    # planned when it was released: its start is start_delay after that, not after the goal
    start = diagnostics.stamp_ns(ref.header.stamp)
    assert start >= held_at + 200_000_000
    assert not user.errors()


def test_a_goal_whose_reference_never_matches_is_refused_and_nothing_moves(graph):
    gen, user = generator_without_compensator(graph, delivery_timeout=0.3)
    user.goal(0.40)
    graph.spin_until(lambda: user.errors(), 'the refusal')
    (error,) = user.errors()
    assert error.name == '/trajectory_generator'
    assert error.message.startswith('refused goal: /reference has no matched subscription '
                                    'after 0.3 s (delivery_timeout): nothing was planned')
    assert 'check that the compensator runs' in error.message
    assert values(error)['topic'] == '/reference'
    assert gen.end_state is None and not gen._waiting
    # the refused goal is gone: once a compensator is there, the next goal's reference is the
    # first and only one
    user.listen('reference')
    graph.spin_until(lambda: unmatched(gen, gen.reference_pub) is None, 'the match')
    user.goal(0.30)
    graph.spin_until(lambda: user.received['reference'], 'the reference')
    (ref,) = user.received['reference']
    assert ref.points[-1].positions[0] == pytest.approx(0.30, abs=1e-12)


def test_delivery_timeout_is_a_validated_run_time_parameter(graph):
    gen = graph.add(TrajectoryGenerator(context=graph.ctx))
    comp = graph.add(Compensator(context=graph.ctx))
    for node in (gen, comp):
        assert node.get_parameter('delivery_timeout').value == 5.0
        assert node.set_parameters([Parameter('delivery_timeout', value=1.5)])[0].successful
        result = node.set_parameters([Parameter('delivery_timeout', value=-1.0)])[0]
        assert not result.successful
        assert node.get_parameter('delivery_timeout').value == 1.5


# ---------------------------------------------------------------------- compensator
def compensator_without_plant(graph, **params):
    comp = graph.add(Compensator(context=graph.ctx, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))
    user = graph.add(User(context=graph.ctx))
    graph.spin_until(lambda: user.reference_pub.get_subscription_count() >= 1,
                     'the reference match')
    return comp, user


def test_a_command_is_held_until_command_is_matched(graph):
    comp, user = compensator_without_plant(graph)
    ref = reference()
    user.reference_pub.publish(ref)
    graph.spin_until(lambda: len(comp.held) == 1, 'the command to be held')
    assert not user.oks()                 # "command published" is said when it is
    user.listen('command')                # the plant is discovered
    graph.spin_until(lambda: user.received['command'] and user.oks(), 'the command')
    (cmd,) = user.received['command']
    assert cmd.header.stamp == ref.header.stamp
    assert values(user.oks()[0])['reference_stamp'] == diagnostics.format_stamp(
        diagnostics.stamp_ns(ref.header.stamp))
    assert len(comp.held) == 0 and not user.errors()


def test_a_command_that_never_matches_is_refused_naming_its_reference(graph):
    comp, user = compensator_without_plant(graph, delivery_timeout=0.3)
    first, second = reference(stamp=12.25), reference(stamp=20.5)
    user.reference_pub.publish(first)
    graph.spin_until(lambda: user.errors(), 'the refusal')
    (error,) = user.errors()
    assert error.name == '/compensator'
    assert error.message.startswith('refused command: /command has no matched subscription '
                                    'after 0.3 s (delivery_timeout): it was not published')
    assert 'check that the plant' in error.message
    v = values(error)
    assert v['topic'] == '/command' and v['reference_stamp'] == '12.250000000'
    assert len(comp.held) == 0
    # the refused command is dropped, not published late: the plant's first is the next one
    user.listen('command')
    graph.spin_until(lambda: unmatched(comp, comp.command_pub) is None, 'the match')
    user.reference_pub.publish(second)
    graph.spin_until(lambda: user.received['command'], 'the command')
    (cmd,) = user.received['command']
    assert cmd.header.stamp == second.header.stamp


# ---------------------------------------------------------------------- copies until acknowledged
def test_an_unacknowledged_reference_is_published_again_then_reported_lost(graph):
    # nobody says anything of the reference's command (no plant): the generator sends copies
    gen, user = generator_without_compensator(graph, delivery_timeout=2.5)
    user.listen('reference')
    graph.spin_until(lambda: unmatched(gen, gen.reference_pub) is None, 'the match')
    user.goal(0.40)
    graph.spin_until(lambda: user.errors(), 'the report of the lost reference')
    refs = user.received['reference']
    assert len(refs) >= 2                              # the first and a copy 1 s later
    assert all(ref == refs[0] for ref in refs)         # the same message, the same stamp
    stamp = diagnostics.format_stamp(diagnostics.stamp_ns(refs[0].header.stamp))
    (error,) = user.errors()
    assert f'the reference stamped {stamp} s' in error.message
    assert 'taken as lost and dropped from the plan' in error.message
    assert values(error)['reference_stamp'] == stamp
    graph.spin_until(lambda: any('re-synchronised' in s.message for s in user.statuses
                                 if s.level == DiagnosticStatus.WARN), 'the re-sync')
    assert len(gen.redelivery) == 0 and not gen.planner.references


def test_a_reference_the_plant_spoke_of_is_not_published_again(graph):
    gen = graph.add(TrajectoryGenerator(context=graph.ctx))
    user = graph.add(User(context=graph.ctx))
    user.listen('reference')
    arm = graph.add(FakeArm((0.22, 0.0), context=graph.ctx))    # acknowledges like the plant
    graph.spin_until(lambda: user.goal_pub.get_subscription_count() >= 1
                     and unmatched(gen, gen.reference_pub) is None
                     and gen.planner.rest.at_rest, 'the matches and the arm at rest')
    user.goal(0.40)
    graph.spin_until(lambda: arm.executed and len(gen.redelivery) == 0,
                     "the arm's word on the reference")
    assert len(user.received['reference']) == 1
