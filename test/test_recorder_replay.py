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

"""Tests for the recorder and replay nodes, in-process and launch-free.

Every test builds its nodes on a fresh rclpy Context with its own executor, spins in bounded
``spin_once`` loops until the condition it waits for holds, and tears everything down in
``finally``. The SIGTERM/SIGINT tests run the recorder as ``python -m`` in a subprocess.
"""

from __future__ import annotations

from contextlib import contextmanager
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Callable, Iterator

from bag_checks import check_bag, plain
from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader
import pytest
import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
import ros_testing
from ros_testing import ros_graph
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from frogleg_ros.bag import BagError, BagReader, BagWriter
from frogleg_ros.nodes.recorder import DEFAULT_TOPICS, FLUSH_PERIOD, Recorder
from frogleg_ros.nodes.replay import Replay
from frogleg_ros.ros.bag_topics import (MIN_PUBLISHER_DEPTH, MIN_SUBSCRIPTION_DEPTH, publisher_qos,
                                        qos_profile_from_dict, qos_profile_to_dict,
                                        subscription_qos)

REPO_ROOT = Path(__file__).resolve().parent.parent
N_MESSAGES = 50
TIMEOUT = 20.0  # s, upper bound of every wait; the waits end as soon as their condition holds
QOS = QoSProfile(depth=100)


def spin_until(executor: SingleThreadedExecutor, condition: Callable[[], bool], what: str,
               timeout: float = TIMEOUT) -> None:
    ros_testing.spin_until(executor, condition, what, timeout)


def decoded(path: Path, topic: str) -> list:
    """The messages on ``topic`` of the bag at ``path``, as rosbags decodes them (check_bag)."""
    return [plain(m) for m in check_bag(path).topics[topic].messages]


def make_joint_state(i: int) -> JointState:
    msg = JointState(name=['theta', 'r', 'phi'], position=[0.01 * i, 0.22 + 1e-3 * i, -0.5],
                     effort=[float(i)])
    msg.header.stamp.sec = i
    return msg


def make_pose(i: int) -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = 'blade' * (i % 4)
    msg.pose.position.x, msg.pose.orientation.w = 0.3 + 1e-3 * i, 1.0
    return msg


class Talker(Node):
    """Publishes JointState on ``joint_states`` and PoseStamped on ``blade_pose``."""

    def __init__(self, **kwargs) -> None:
        super().__init__('talker', **kwargs)
        self.joint_states = self.create_publisher(JointState, 'joint_states', QOS)
        self.blade_pose = self.create_publisher(PoseStamped, 'blade_pose', QOS)


def record_talker(tmp_path: Path, name: str) -> tuple[Path, dict[str, int]]:
    """Record N_MESSAGES of each Talker topic; returns the bag and the recorder's counts."""
    with ros_graph() as (context, executor):
        talker = Talker(context=context)
        recorder = Recorder(context=context, parameter_overrides=[
            Parameter('topics', value=['joint_states', 'blade_pose']),
            Parameter('output', value=str(tmp_path / name))])
        executor.add_node(talker)
        executor.add_node(recorder)
        spin_until(executor, lambda: not recorder.pending_topics, 'the recorder to subscribe')
        spin_until(executor, lambda: talker.joint_states.get_subscription_count() == 1
                   and talker.blade_pose.get_subscription_count() == 1, 'the match')
        for i in range(N_MESSAGES):
            talker.joint_states.publish(make_joint_state(i))
            talker.blade_pose.publish(make_pose(i))
            spin_until(executor, lambda: min(recorder.counts.values()) == i + 1,
                       f'message {i} to be recorded')
        counts = recorder.counts
    return tmp_path / name, counts


def test_recorder_stores_every_published_message_with_its_qos(tmp_path):
    bag, counts = record_talker(tmp_path, 'bag1')
    assert counts == {'/joint_states': N_MESSAGES, '/blade_pose': N_MESSAGES}
    checked = check_bag(bag)  # destroy_node closed it
    assert [plain(m) for m in checked.topics['/joint_states'].messages] == [
        plain(make_joint_state(i)) for i in range(N_MESSAGES)]
    assert [plain(m) for m in checked.topics['/blade_pose'].messages] == [
        plain(make_pose(i)) for i in range(N_MESSAGES)]
    assert checked.topics['/joint_states'].offered_qos_profiles[0]['reliability'] == 'reliable'
    reader = BagReader(bag)
    assert {t.name: t.type for t in reader.topics.values()} == {
        '/joint_states': 'sensor_msgs/msg/JointState',
        '/blade_pose': 'geometry_msgs/msg/PoseStamped'}
    js = [deserialize_message(m[3], JointState) for m in reader.messages(['/joint_states'])]
    assert js == [make_joint_state(i) for i in range(N_MESSAGES)]
    poses = [deserialize_message(m[3], PoseStamped) for m in reader.messages(['/blade_pose'])]
    assert poses == [make_pose(i) for i in range(N_MESSAGES)]
    qos = reader.topics['/joint_states'].offered_qos_profiles
    assert len(qos) == 1 and qos[0]['reliability'] == 'reliable'
    assert qos[0]['durability'] == 'volatile'
    assert reader.topics['/joint_states'].type_description_hash.startswith('RIHS01_')


def test_record_replay_rerecord_round_trip_is_byte_identical(tmp_path):
    first, _ = record_talker(tmp_path, 'first')
    with ros_graph() as (context, executor):
        recorder = Recorder(context=context, parameter_overrides=[
            Parameter('topics', value=['/joint_states', '/blade_pose']),
            Parameter('output', value=str(tmp_path / 'second'))])
        replay = Replay(context=context, parameter_overrides=[
            Parameter('bag', value=str(first)), Parameter('rate', value=2.0),
            Parameter('wait_for_subscribers', value=True)])
        executor.add_node(recorder)
        executor.add_node(replay)
        spin_until(executor, lambda: not recorder.pending_topics, 'the recorder to subscribe')
        spin_until(executor, replay.finished.done, 'the replay to finish')
        assert replay.finished.result() == 2 * N_MESSAGES
        spin_until(executor, lambda: sum(recorder.counts.values()) == 2 * N_MESSAGES,
                   'every replayed message to be recorded')
    assert decoded(tmp_path / 'second', '/blade_pose') == [
        plain(make_pose(i)) for i in range(N_MESSAGES)]
    original, again = BagReader(first), BagReader(tmp_path / 'second')
    for topic in ('/joint_states', '/blade_pose'):
        assert again.topics[topic].message_count == original.topics[topic].message_count
        assert again.topics[topic].type == original.topics[topic].type
        assert [m[3] for m in again.messages([topic])] == [
            m[3] for m in original.messages([topic])]


def test_recorder_in_a_namespace_records_the_namespaced_topics(tmp_path):
    with ros_graph() as (context, executor):
        robot = Talker(context=context, namespace='/robot1')
        other = Talker(context=context)  # /joint_states outside the namespace: not recorded
        recorder = Recorder(context=context, namespace='/robot1', parameter_overrides=[
            Parameter('topics', value=['joint_states', 'goal', '/diagnostics']),
            Parameter('output', value=str(tmp_path / 'ns'))])
        for node in (robot, other, recorder):
            executor.add_node(node)
        assert sorted(recorder.pending_topics + recorder.subscribed_topics) == [
            '/diagnostics', '/robot1/goal', '/robot1/joint_states']
        spin_until(executor, lambda: recorder.subscribed_topics == ['/robot1/joint_states'],
                   'the namespaced subscription')
        spin_until(executor, lambda: robot.joint_states.get_subscription_count() == 1, 'match')
        for i in range(10):
            other.joint_states.publish(make_joint_state(100 + i))
            robot.joint_states.publish(make_joint_state(i))
        spin_until(executor, lambda: recorder.counts['/robot1/joint_states'] == 10,
                   'the namespaced messages')
        assert recorder.counts == {'/robot1/joint_states': 10, '/robot1/goal': 0,
                                   '/diagnostics': 0}
    assert decoded(tmp_path / 'ns', '/robot1/joint_states') == [
        plain(make_joint_state(i)) for i in range(10)]
    reader = BagReader(tmp_path / 'ns')
    assert list(reader.topics) == ['/robot1/joint_states']
    assert [deserialize_message(m[3], JointState) for m in reader.messages()] == [
        make_joint_state(i) for i in range(10)]


def test_recorder_refuses_bad_configuration(tmp_path):
    (tmp_path / 'taken').mkdir()
    (tmp_path / 'taken' / 'x_0.mcap').write_bytes(b'')
    with ros_graph() as (context, _):
        with pytest.raises(FileExistsError, match='not empty'):
            Recorder(context=context, parameter_overrides=[
                Parameter('output', value=str(tmp_path / 'taken'))])
        with pytest.raises(InvalidParameterValueException):
            Recorder(context=context, parameter_overrides=[
                Parameter('output', value=str(tmp_path / 'new')),
                Parameter('flush_period', value=0.0)])
        with pytest.raises(ValueError, match='not a valid topic name'):
            Recorder(context=context, parameter_overrides=[
                Parameter('output', value=str(tmp_path / 'new')),
                Parameter('topics', value=['no spaces allowed'])])
    assert not (tmp_path / 'new').exists()


def test_recorder_defaults_are_self_describing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with ros_graph() as (context, executor):
        recorder = Recorder(context=context)
        executor.add_node(recorder)
        assert recorder.bag_path.startswith('bags/frogleg_')
        assert recorder.get_parameter('topics').value == DEFAULT_TOPICS
        assert recorder.get_parameter('flush_period').value == FLUSH_PERIOD == 0.25
        assert recorder.get_parameter('max_bag_duration').value == 0.0   # no split
        assert recorder.get_parameter('max_bag_size').value == 0
        assert sorted(recorder.counts) == sorted(
            '/' + t.lstrip('/') for t in DEFAULT_TOPICS)
        for name in ('topics', 'output', 'flush_period', 'max_bag_duration', 'max_bag_size'):
            descriptor = recorder.describe_parameter(name)
            assert descriptor.description and descriptor.read_only
    # nothing published: an empty, valid bag
    assert check_bag(tmp_path / recorder.bag_path).message_count == 0


def test_qos_survives_recording_and_replay_policies():
    offered = QoSProfile(depth=7, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         deadline=Duration(seconds=1, nanoseconds=500_000_000))
    stored = qos_profile_to_dict(offered)
    assert stored['history'] == 'keep_last' and stored['depth'] == 7
    assert stored['reliability'] == 'best_effort'
    assert stored['durability'] == 'transient_local'
    assert stored['deadline'] == {'sec': 1, 'nsec': 500_000_000}
    replayed = qos_profile_from_dict(stored)
    assert replayed.depth == MIN_PUBLISHER_DEPTH  # room for a whole burst
    assert (replayed.reliability, replayed.durability, replayed.deadline) == (
        offered.reliability, offered.durability, offered.deadline)
    assert publisher_qos([stored, stored]).reliability == ReliabilityPolicy.BEST_EFFORT
    reliable = qos_profile_to_dict(QoSProfile(depth=10))
    # publishers that disagree: rosbag2's fallback, reliable and volatile
    mixed = publisher_qos([stored, reliable])
    assert mixed.reliability == ReliabilityPolicy.RELIABLE
    assert mixed.durability == DurabilityPolicy.VOLATILE
    # subscribing: reliable / transient-local only if every publisher offers it
    request = subscription_qos([offered, QoSProfile(depth=10)])
    assert request.reliability == ReliabilityPolicy.BEST_EFFORT
    assert request.durability == DurabilityPolicy.VOLATILE
    assert request.depth == MIN_SUBSCRIPTION_DEPTH
    request = subscription_qos([QoSProfile(depth=5000)])
    assert request.reliability == ReliabilityPolicy.RELIABLE and request.depth == 5000


def write_timed_bag(path: Path, n: int, period_ns: int, t0_ns: int) -> None:
    """Two String topics /a and /b, /b half a period after /a."""
    with ros_graph() as (context, executor):
        node = rclpy.create_node('wire', context=context)
        executor.add_node(node)
        wire: list[bytes] = []
        node.create_subscription(String, 'wire', wire.append, QOS, raw=True)
        publisher = node.create_publisher(String, 'wire', QOS)
        spin_until(executor, lambda: publisher.get_subscription_count() == 1, 'loopback')
        for i in range(2 * n):
            publisher.publish(String(data=f'message {i}'))
        spin_until(executor, lambda: len(wire) == 2 * n, 'loopback messages')
    with BagWriter(path) as bag:
        bag.add_topic('/a', 'std_msgs/msg/String')
        bag.add_topic('/b', 'std_msgs/msg/String')
        for i in range(n):
            bag.write('/a', t0_ns + i * period_ns, wire[2 * i])
            bag.write('/b', t0_ns + i * period_ns + period_ns // 2, wire[2 * i + 1])


def test_replay_publishes_clock_from_bag_time_and_filters_topics(tmp_path):
    t0, period, n = 1_000 * 10**9, 10_000_000, 40
    write_timed_bag(tmp_path / 'timed', n, period, t0)
    with ros_graph() as (context, executor):
        listener = rclpy.create_node('listener', context=context)
        got_a, got_b, clock = [], [], []
        listener.create_subscription(String, '/a', got_a.append, QOS)
        listener.create_subscription(String, '/b', got_b.append, QOS)
        listener.create_subscription(
            Clock, '/clock', lambda m: clock.append(m.clock.sec * 10**9 + m.clock.nanosec),
            QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT))
        replay = Replay(context=context, parameter_overrides=[
            Parameter('bag', value=str(tmp_path / 'timed')), Parameter('rate', value=4.0),
            Parameter('topics', value=['a']), Parameter('clock', value=True),
            Parameter('wait_for_subscribers', value=True)])
        executor.add_node(listener)
        executor.add_node(replay)
        spin_until(executor, lambda: replay._clock_publisher.get_subscription_count() == 1,
                   '/clock to match')
        start = time.monotonic()
        spin_until(executor, replay.finished.done, 'the replay to finish')
        elapsed = time.monotonic() - start
        spin_until(executor, lambda: len(got_a) == n, 'every /a message')
        end = t0 + (n - 1) * period
        spin_until(executor, lambda: clock and clock[-1] == end, '/clock at the last message')
        assert replay.counts == {'/a': n}
    assert got_b == []
    assert [m.data for m in got_a] == [f'message {2 * i}' for i in range(n)]
    # 0.39 s of bag time at rate 4 takes about 0.1 s; not less (the pacing works)
    assert elapsed >= (n - 1) * period / 4 / 1e9 * 0.9
    assert clock == sorted(clock) and len(set(clock)) == len(clock)
    assert clock[0] >= t0


def test_replay_loops_when_asked(tmp_path):
    write_timed_bag(tmp_path / 'timed', 5, 1_000_000, 10**9)
    with ros_graph() as (context, executor):
        replay = Replay(context=context, parameter_overrides=[
            Parameter('bag', value=str(tmp_path / 'timed')), Parameter('rate', value=10.0),
            Parameter('loop', value=True)])
        executor.add_node(replay)
        spin_until(executor, lambda: replay.passes >= 3, 'three passes')
        assert not replay.finished.done()
        assert replay.counts['/a'] >= 15


def test_replay_refuses_missing_unfinished_or_unset_bags(tmp_path):
    bag = BagWriter(tmp_path / 'crashed')
    bag.add_topic('/a', 'std_msgs/msg/String')
    bag.flush()  # never closed: no footer, no metadata.yaml
    try:
        with ros_graph() as (context, _):
            with pytest.raises(BagError, match='no bag at'):
                Replay(context=context, parameter_overrides=[
                    Parameter('bag', value=str(tmp_path / 'missing'))])
            with pytest.raises(BagError, match='not a finished MCAP file'):
                Replay(context=context, parameter_overrides=[
                    Parameter('bag', value=str(bag.mcap_path))])
            with pytest.raises(BagError, match='no metadata.yaml'):
                Replay(context=context, parameter_overrides=[
                    Parameter('bag', value=str(tmp_path / 'crashed'))])
            with pytest.raises(ValueError, match="'bag' is empty"):
                Replay(context=context)
    finally:
        bag.close()
    with ros_graph() as (context, _):
        with pytest.raises(ValueError, match=r"none of topics \['/nope'\]"):
            Replay(context=context, parameter_overrides=[
                Parameter('bag', value=str(tmp_path / 'crashed')),
                Parameter('topics', value=['/nope'])])


def messages_in(path: Path) -> int:
    """Messages readable from a (possibly unfinished) MCAP file, as a crash would leave it."""
    found = 0
    if not path.is_file():
        return 0
    with path.open('rb') as stream:
        try:
            for record in StreamReader(stream, skip_magic=False).records:
                found += isinstance(record, Message)
        except Exception:  # noqa: BLE001 (an unfinished file ends mid-record)
            pass
    return found


def chatter_20(context: Context, executor: SingleThreadedExecutor, recorders: int,
               what: str) -> None:
    """Publish 'hello 0' .. 'hello 19' on /chatter once ``recorders`` subscriptions matched."""
    node = rclpy.create_node('chatter', context=context)
    executor.add_node(node)
    publisher = node.create_publisher(String, 'chatter', QOS)
    spin_until(executor, lambda: publisher.get_subscription_count() == recorders, what)
    for i in range(20):
        publisher.publish(String(data=f'hello {i}'))


def test_the_flush_period_is_how_long_taken_messages_may_wait_for_the_disk(tmp_path):
    # Two recorders take the same 20 messages: one flushing every 50 ms, one every 10 s (the
    # longest allowed). The first has them on disk (a crash loses nothing) while the second,
    # created before it, still has none there: each flushes on its own period, not on one of
    # the recorder's own (both at 5 s, the one created first would flush first). Nothing is
    # timed: the slow one is looked at the moment the fast one has flushed, well inside its
    # first 10 s (this exchange is in-process, no discovery between processes).
    with ros_graph() as (context, executor):
        slow = Recorder(context=context, parameter_overrides=[
            Parameter('output', value=str(tmp_path / 'slow')),
            Parameter('topics', value=['chatter']), Parameter('flush_period', value=10.0)])
        fast = Recorder(context=context, parameter_overrides=[
            Parameter('output', value=str(tmp_path / 'fast')),
            Parameter('topics', value=['chatter']), Parameter('flush_period', value=0.05)])
        executor.add_node(slow)
        executor.add_node(fast)
        chatter_20(context, executor, 2, 'both recorders to subscribe')
        spin_until(executor, lambda: slow.counts.get('/chatter') == 20
                   and fast.counts.get('/chatter') == 20, 'both recorders to take all 20')
        spin_until(executor, lambda: messages_in(tmp_path / 'fast' / 'fast_0.mcap') == 20,
                   'the 50 ms recorder to flush')
        assert (tmp_path / 'slow' / 'slow_0.mcap').is_file()
        assert messages_in(tmp_path / 'slow' / 'slow_0.mcap') == 0


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT], ids=['SIGTERM', 'SIGINT'])
def test_signal_to_recorder_process_closes_a_valid_bag(tmp_path, signum):
    output = tmp_path / 'bag'
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO_ROOT), env.get('PYTHONPATH')) if p)
    process = subprocess.Popen(
        [sys.executable, '-m', 'frogleg_ros.nodes.recorder', '--ros-args',
         '-p', f'output:={output}', '-p', 'topics:=[chatter]', '-p', 'flush_period:=0.05'],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        with ros_graph() as (context, executor):
            chatter_20(context, executor, 1, 'the recorder process to subscribe')
            # the recorder flushes every 50 ms: wait until all 20 are on disk
            spin_until(executor, lambda: messages_in(output / 'bag_0.mcap') == 20,
                       'the recorder to flush')
        process.send_signal(signum)
        log, _ = process.communicate(timeout=TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 0, log
    assert 'closed' in log
    assert [m['data'] for m in decoded(output, '/chatter')] == [f'hello {i}' for i in range(20)]
    reader = BagReader(output)
    assert reader.topics['/chatter'].message_count == 20
    assert [deserialize_message(m[3], String).data for m in reader.messages()] == [
        f'hello {i}' for i in range(20)]


# -- throughput: batches, executors -----------------------------------------------------------

def executor_types() -> list:
    """The executors a Recorder must work with: rclpy's own, and its EventsExecutor if any."""
    from rclpy.executors import MultiThreadedExecutor
    types = [pytest.param(SingleThreadedExecutor, id='SingleThreaded'),
             pytest.param(MultiThreadedExecutor, id='MultiThreaded')]
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        types.append(pytest.param(None, id='Events', marks=pytest.mark.skip(
            reason='this rclpy has no rclpy.experimental.EventsExecutor')))
    else:
        types.append(pytest.param(EventsExecutor, id='Events'))
    return types


@contextmanager
def ros_graph_with(executor_type) -> Iterator[tuple[Context, object, list[Node]]]:
    """As ros_graph, with an executor of the given type; restores the signal handlers after.

    The EventsExecutor handles SIGINT/SIGTERM itself (and leaves SIG_DFL behind): put pytest's
    handlers back so a later Ctrl-C still reaches pytest.
    """
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    context = Context()
    rclpy.init(context=context)
    executor = executor_type(context=context)
    nodes = []
    try:
        yield context, executor, nodes
    finally:
        executor.shutdown()  # first: the EventsExecutor holds the nodes' handles
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        del executor
        for signum, handler in handlers.items():
            signal.signal(signum, handler)


def mcap_messages(path: Path) -> list[Message]:
    """Every Message record of a finished bag's MCAP file, in file order."""
    with (path / f'{path.name}_0.mcap').open('rb') as stream:
        return [r for r in StreamReader(stream).records if isinstance(r, Message)]


@pytest.mark.parametrize('executor_type', executor_types())
def test_recorder_keeps_publish_time_and_sequence_under_every_executor(tmp_path, executor_type):
    with ros_graph_with(executor_type) as (context, executor, nodes):
        talker = Talker(context=context)
        recorder = Recorder(context=context, parameter_overrides=[
            Parameter('topics', value=['joint_states']),
            Parameter('output', value=str(tmp_path / 'bag'))])
        nodes += [talker, recorder]
        executor.add_node(talker)
        executor.add_node(recorder)
        spin_until(executor, lambda: talker.joint_states.get_subscription_count() == 1
                   and not recorder.pending_topics, 'the recorder to subscribe')
        before = time.time_ns()
        for i in range(N_MESSAGES):
            talker.joint_states.publish(make_joint_state(i))
        spin_until(executor, lambda: recorder.counts['/joint_states'] == N_MESSAGES,
                   'every message to be recorded')
    assert decoded(tmp_path / 'bag', '/joint_states') == [
        plain(make_joint_state(i)) for i in range(N_MESSAGES)]
    records = mcap_messages(tmp_path / 'bag')
    assert [deserialize_message(r.data, JointState) for r in records] == [
        make_joint_state(i) for i in range(N_MESSAGES)]
    # the publisher's sequence numbers and send times, not defaults
    assert [r.sequence for r in records] == list(range(1, N_MESSAGES + 1))
    assert all(before <= r.publish_time <= r.log_time for r in records)


def test_recorder_takes_a_burst_in_order_with_each_message_s_receipt_time(tmp_path):
    from frogleg_ros.nodes.recorder import MAX_BATCH
    n = 2 * MAX_BATCH + 7   # more than two drains' worth
    with ros_graph() as (context, executor):
        talker = Talker(context=context)
        recorder = Recorder(context=context, parameter_overrides=[
            Parameter('topics', value=['joint_states', 'blade_pose']),
            Parameter('output', value=str(tmp_path / 'burst'))])
        executor.add_node(talker)
        executor.add_node(recorder)
        spin_until(executor, lambda: talker.joint_states.get_subscription_count() == 1
                   and talker.blade_pose.get_subscription_count() == 1
                   and not recorder.pending_topics, 'the recorder to subscribe')
        # far more than the publisher's depth of 100, all queued before the recorder runs
        for i in range(n):
            talker.joint_states.publish(make_joint_state(i))
            if i < 300:
                talker.blade_pose.publish(make_pose(i))
        spin_until(executor, lambda: recorder.counts == {'/joint_states': n, '/blade_pose': 300},
                   'the burst to be recorded')
    records = mcap_messages(tmp_path / 'burst')
    channels = {}
    with (tmp_path / 'burst' / 'burst_0.mcap').open('rb') as stream:
        for _, channel, message in make_reader(stream).iter_messages(log_time_order=False):
            channels[channel.id] = channel.topic
    by_topic = {topic: [r for r in records if channels[r.channel_id] == topic]
                for topic in ('/joint_states', '/blade_pose')}
    assert [r.sequence for r in by_topic['/joint_states']] == list(range(1, n + 1))
    assert [r.sequence for r in by_topic['/blade_pose']] == list(range(1, 301))
    # the file is in log-time order across the topics, as rosbag2 writes it
    log_times = [r.log_time for r in records]
    assert log_times == sorted(log_times)
    # receipt times, one per message, not one per drain (a drain takes at most MAX_BATCH)
    assert len(set(log_times)) > n // 2
    assert all(r.publish_time <= r.log_time for r in records)


class FakeHandle:
    """A raw subscription handle holding queued ``(data, info)`` pairs, as rclpy takes them."""

    def __init__(self, queued: list) -> None:
        self.queued = list(queued)

    def __enter__(self) -> 'FakeHandle':
        return self

    def __exit__(self, *exc_info: object) -> None:
        pass

    def take_message(self, msg_type: type, raw: bool):
        assert raw
        return self.queued.pop(0) if self.queued else None


class FakeSubscription:
    def __init__(self, queued: list) -> None:
        self.handle = FakeHandle(queued)


def tap_over(tmp_path: Path, queued: list):
    """A recorder tap of ``/joint_states`` over a fake queue, writing to a new bag."""
    from frogleg_ros.nodes.recorder import _TopicTap
    bag = BagWriter(tmp_path / 'bag')
    bag.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    tap = _TopicTap(bag, '/joint_states', JointState, lambda: 0)
    tap.subscription = FakeSubscription(queued)
    return bag, tap


def queued_message(i: int, received_ns: int) -> tuple[bytes, dict[str, int]]:
    from rclpy.serialization import serialize_message
    return serialize_message(make_joint_state(i)), {
        'source_timestamp': received_ns - 1000, 'received_timestamp': received_ns,
        'publication_sequence_number': i + 1, 'reception_sequence_number': i + 1}


def test_a_drain_takes_at_most_max_batch_messages_of_a_topic(tmp_path):
    from frogleg_ros.nodes.recorder import MAX_BATCH
    n = 2 * MAX_BATCH + 3
    bag, tap = tap_over(tmp_path, [queued_message(i, 10**9 + i) for i in range(n)])
    with bag:
        assert [tap.drain(0), tap.drain(0), tap.drain(0), tap.drain(0)] == [
            MAX_BATCH, MAX_BATCH, 3, 0]
    records = mcap_messages(tmp_path / 'bag')
    assert [(r.log_time, r.publish_time, r.sequence) for r in records] == [
        (10**9 + i, 10**9 + i - 1000, i + 1) for i in range(n)]


def test_simulated_time_log_times_are_receipts_on_the_node_clock_never_going_back(tmp_path):
    # receipts at system times 1000.2, 1010, 1020 s with the simulated clock 1000.5 s behind
    # (the first came before simulated time 0), then 1011.5 s behind (a clock that runs slower
    # than the system's): receipt 1030 s would go back to 18.5 s, 1040 s is at 28.5 s
    s = 10**9
    first = [queued_message(i, t) for i, t in enumerate([1000 * s + s // 5, 1010 * s, 1020 * s])]
    bag, tap = tap_over(tmp_path, first)
    with bag:
        tap.drain(-int(1000.5 * s))
        tap.subscription.handle.queued = [queued_message(3, 1030 * s), queued_message(4, 1040 * s)]
        tap.drain(-int(1011.5 * s))
    assert [r.log_time for r in mcap_messages(tmp_path / 'bag')] == [
        0, int(9.5 * s), int(19.5 * s), int(19.5 * s), int(28.5 * s)]


def test_clamp_log_times_raises_only_what_is_below_the_floor():
    from frogleg_ros.nodes.recorder import clamp_log_times
    records = [('/a', 5, 0, 1, b''), ('/b', 7, 0, 1, b''), ('/a', 9, 0, 2, b'')]
    assert [r[1] for r in clamp_log_times(records, 8)] == [8, 8, 9]
    assert clamp_log_times(records, 0) == records
    assert [r[:4] for r in clamp_log_times(records, 8)] == [
        ('/a', 8, 0, 1), ('/b', 8, 0, 1), ('/a', 9, 0, 2)]


def test_under_simulated_time_the_file_stays_in_log_time_order_across_topics(tmp_path):
    # two topics drained twice; the simulated clock's offset falls by 30 ms between the
    # drains (/clock waiting for its next batch), so /blade_pose's second-drain receipt maps
    # before /joint_states' first-drain one: it is written at that time instead
    from types import SimpleNamespace

    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message

    from frogleg_ros.nodes.recorder import _TopicTap, Recorder
    s = 10**9
    bag = BagWriter(tmp_path / 'bag')
    bag.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    bag.add_topic('/blade_pose', 'geometry_msgs/msg/PoseStamped')
    joints = _TopicTap(bag, '/joint_states', JointState, lambda: 0)
    joints.subscription = FakeSubscription([queued_message(0, 100 * s)])
    pose = _TopicTap(bag, '/blade_pose', PoseStamped, lambda: 0)
    pose.subscription = FakeSubscription([])
    offsets = [-90 * s, -90 * s - 30_000_000]
    rec = SimpleNamespace(_taps=[joints, pose], _bag=bag, _held=[], _written_ns=0,
                          _clock_offset=lambda: offsets.pop(0))
    with bag:
        Recorder._drain(rec)                      # /joint_states at 10 s
        pose.subscription.handle.queued = [(serialize_message(PoseStamped()), {
            'source_timestamp': 0, 'received_timestamp': 100 * s + 10_000_000,
            'publication_sequence_number': 1, 'reception_sequence_number': 1})]
        Recorder._drain(rec)                      # 10.01 s - 0.03 s would be 9.98 s
    records = mcap_messages(tmp_path / 'bag')
    assert [r.log_time for r in records] == [10 * s, 10 * s]
    assert rec._written_ns == 10 * s


def test_subscription_depth_is_the_largest_offer_above_the_minimum():
    offers = [QoSProfile(depth=10), QoSProfile(depth=MIN_SUBSCRIPTION_DEPTH + 1)]
    assert subscription_qos(offers).depth == MIN_SUBSCRIPTION_DEPTH + 1
    assert MIN_SUBSCRIPTION_DEPTH >= 2000  # a second of a 2 kHz topic
