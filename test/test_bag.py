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

"""Tests for frogleg_ros.bag: rosbag2 (Jazzy) MCAP bags written and read without rosbag2.

Bags are checked by bag_checks.check_bag and read back by independent readers (mcap's own
reader and rosbags). The CDR payloads are the bytes rclpy puts on the wire, taken from a raw
subscription: ``rclpy.serialization.serialize_message`` pads its output, which rosbags (and so
check_bag) rejects as trailing bytes.
"""

from pathlib import Path
import re
import shutil
import time

from bag_checks import check_bag, main as bag_checks_main, plain
from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import StreamReader
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from sensor_msgs.msg import JointState
import yaml

from frogleg_ros.bag import (BagError, BagReader, BagWriter, INFINITE_DURATION_NS,
                             message_definition, normalize_qos_profiles, qos_profile_dict,
                             type_description_hash)

N_MESSAGES = 50
SPIN_TIMEOUT = 10.0  # s, upper bound of every wait on the ROS graph

JOINT_STATES = '/joint_states'
BLADE_POSE = '/blade_pose'
JS_TYPE = 'sensor_msgs/msg/JointState'
POSE_TYPE = 'geometry_msgs/msg/PoseStamped'


def make_joint_state(i: int) -> JointState:
    msg = JointState(name=['theta', 'r', 'phi'], position=[0.01 * i, 0.22 + 0.001 * i, -0.5],
                     velocity=[0.1, 0.2, 0.3 * i])
    msg.header.stamp.sec, msg.header.stamp.nanosec = 100 + i, 1000 * i
    msg.header.frame_id = 'base'
    return msg


def make_pose(i: int) -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = 'blade' * (i % 3)  # varying length moves the CDR alignment
    msg.pose.position.x = 0.3 + 1e-3 * i
    msg.pose.orientation.z, msg.pose.orientation.w = 0.6, 0.8
    return msg


def wire_cdr(messages: list, topic: str) -> list[bytes]:
    """Publish messages in a fresh context and return the CDR bytes a raw subscription gets."""
    context = Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    try:
        node = rclpy.create_node('wire_cdr', context=context)
        executor.add_node(node)
        received: list[bytes] = []
        qos = QoSProfile(depth=len(messages))
        node.create_subscription(type(messages[0]), topic, received.append, qos, raw=True)
        publisher = node.create_publisher(type(messages[0]), topic, qos)
        deadline = time.monotonic() + SPIN_TIMEOUT
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        assert publisher.get_subscription_count() == 1, 'loopback subscription never matched'
        for msg in messages:
            publisher.publish(msg)
        while len(received) < len(messages) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        assert len(received) == len(messages)
        return received
    finally:
        executor.shutdown()
        rclpy.try_shutdown(context=context)


@pytest.fixture(scope='module')
def payloads() -> dict[str, list[bytes]]:
    """Wire CDR of N_MESSAGES JointState and PoseStamped messages, per topic."""
    return {JOINT_STATES: wire_cdr([make_joint_state(i) for i in range(N_MESSAGES)],
                                   JOINT_STATES),
            BLADE_POSE: wire_cdr([make_pose(i) for i in range(N_MESSAGES)], BLADE_POSE)}


def write_sample_bag(path: Path, payloads: dict[str, list[bytes]], **kwargs) -> BagWriter:
    """Two topics, interleaved, 10 ms apart from t = 1000 s; returns the closed writer."""
    t0 = 1000 * 10**9
    with BagWriter(path, **kwargs) as bag:
        bag.add_topic(JOINT_STATES, JS_TYPE, [qos_profile_dict(depth=100)])
        bag.add_topic(BLADE_POSE, POSE_TYPE, [qos_profile_dict(reliability='best_effort')])
        for i in range(N_MESSAGES):
            bag.write(JOINT_STATES, t0 + 10_000_000 * i, payloads[JOINT_STATES][i])
            bag.write(BLADE_POSE, t0 + 10_000_000 * i + 5_000_000, payloads[BLADE_POSE][i],
                      publish_time_ns=t0 + 10_000_000 * i)
    return bag


def test_wire_cdr_decodes_to_the_published_messages(payloads):
    for i, data in enumerate(payloads[JOINT_STATES]):
        assert deserialize_message(data, JointState) == make_joint_state(i)
    for i, data in enumerate(payloads[BLADE_POSE]):
        assert deserialize_message(data, PoseStamped) == make_pose(i)


def test_message_definition_is_msg_text_then_each_nested_type_once():
    text = message_definition(POSE_TYPE)
    parts = text.split('\n' + '=' * 80 + '\n')
    assert parts[0].startswith('# A Pose with reference coordinate frame and timestamp')
    # depth first, dependencies of one file in std::set order, each type once
    assert [p.splitlines()[0] for p in parts[1:]] == [
        'MSG: geometry_msgs/Pose', 'MSG: geometry_msgs/Point', 'MSG: geometry_msgs/Quaternion',
        'MSG: std_msgs/Header', 'MSG: builtin_interfaces/Time']
    assert message_definition('geometry_msgs/PoseStamped') == text  # short form, cached


@pytest.mark.parametrize('type_name', [JS_TYPE, POSE_TYPE, 'sensor_msgs/msg/Imu',
                                       'diagnostic_msgs/msg/DiagnosticArray',
                                       'std_msgs/msg/String', 'rosgraph_msgs/msg/Clock'])
def test_definition_hash_matches_installed_type_description(type_name):
    # rosbags rebuilds the type from our text alone; its RIHS01 hash must be rosidl's
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(message_definition(type_name), type_name))
    assert store.hash_rihs01(type_name) == type_description_hash(type_name)
    assert type_description_hash(type_name).startswith('RIHS01_')


def test_message_definition_of_unknown_type_says_what_to_do():
    with pytest.raises(BagError, match='no message definition'):
        message_definition('std_msgs/msg/NoSuchType')
    with pytest.raises(BagError, match='install'):
        message_definition('no_such_pkg/msg/Thing')
    with pytest.raises(ValueError, match='pkg/msg/Type'):
        message_definition('std_srvs/srv/Trigger')


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_bag_passes_check_bag_and_reads_back_byte_identical(tmp_path, payloads, compression):
    bag = write_sample_bag(tmp_path / 'bag', payloads, compression=compression,
                           chunk_size=4096)  # several chunks
    assert bag.mcap_path == tmp_path / 'bag' / 'bag_0.mcap'
    checked = check_bag(tmp_path / 'bag')
    assert {name: (t.type, t.message_count) for name, t in checked.topics.items()} == {
        JOINT_STATES: (JS_TYPE, N_MESSAGES), BLADE_POSE: (POSE_TYPE, N_MESSAGES)}
    # rosbags decodes the stored CDR back to the messages that were published
    assert [plain(m) for m in checked.topics[JOINT_STATES].messages] == [
        plain(make_joint_state(i)) for i in range(N_MESSAGES)]
    assert [plain(m) for m in checked.topics[BLADE_POSE].messages] == [
        plain(make_pose(i)) for i in range(N_MESSAGES)]
    assert checked.topics[BLADE_POSE].offered_qos_profiles == [
        qos_profile_dict(reliability='best_effort')]
    assert (checked.start_ns, checked.end_ns) == (
        1000 * 10**9, 1000 * 10**9 + 10_000_000 * (N_MESSAGES - 1) + 5_000_000)

    reader = BagReader(tmp_path / 'bag')
    assert {name: (t.type, t.message_count) for name, t in reader.topics.items()} == {
        JOINT_STATES: (JS_TYPE, N_MESSAGES), BLADE_POSE: (POSE_TYPE, N_MESSAGES)}
    assert reader.topics[BLADE_POSE].offered_qos_profiles[0]['reliability'] == 'best_effort'
    ours = list(reader.messages())
    assert [m[0] for m in ours] == [JOINT_STATES, BLADE_POSE] * N_MESSAGES
    times = [m[2] for m in ours]
    assert times == sorted(times)
    for topic in (JOINT_STATES, BLADE_POSE):
        assert [m[3] for m in ours if m[0] == topic] == payloads[topic]
    assert [m[3] for m in reader.messages([BLADE_POSE])] == payloads[BLADE_POSE]

    # independent reader 1: mcap's own, straight from the file
    with open(bag.mcap_path, 'rb') as stream:
        mcap_reader = make_reader(stream)
        assert mcap_reader.get_header().profile == 'ros2'
        raw = [(c.topic, s.name, m.log_time, m.data) for s, c, m in mcap_reader.iter_messages()]
    assert raw == ours

    # independent reader 2: rosbags' rosbag2 reader, through metadata.yaml
    with RosbagsReader(tmp_path / 'bag') as rosbags_reader:
        assert rosbags_reader.message_count == 2 * N_MESSAGES
        got = [(c.topic, c.msgtype, t, bytes(d)) for c, t, d in rosbags_reader.messages()]
    assert sorted(got, key=lambda m: m[2]) == ours


def edit_metadata(bag: Path, edit) -> None:
    """Apply ``edit`` to the rosbag2_bagfile_information of ``bag``'s metadata.yaml."""
    path = bag / 'metadata.yaml'
    info = yaml.safe_load(path.read_text())
    edit(info['rosbag2_bagfile_information'])
    path.write_text(yaml.safe_dump(info))


def topic_entry(info: dict, topic: str) -> dict:
    (entry,) = [t for t in info['topics_with_message_count']
                if t['topic_metadata']['name'] == topic]
    return entry


BREAKAGES = {
    'truncated': (lambda bag: (bag / 'bag_0.mcap').write_bytes(
        (bag / 'bag_0.mcap').read_bytes()[:-100]), 'not finalized'),
    'topic count': (lambda bag: edit_metadata(bag, lambda info: topic_entry(
        info, BLADE_POSE).update(message_count=N_MESSAGES + 1)),
        f'topic /blade_pose: message_count {N_MESSAGES + 1}, the files hold {N_MESSAGES}'),
    'total count': (lambda bag: edit_metadata(bag, lambda info: info.update(message_count=3)),
                    'message_count 3, the files hold 100'),
    'missing topic': (lambda bag: edit_metadata(bag, lambda info: info.update(
        topics_with_message_count=info['topics_with_message_count'][:1])), 'topics'),
    'type': (lambda bag: edit_metadata(bag, lambda info: topic_entry(
        info, JOINT_STATES)['topic_metadata'].update(type=POSE_TYPE)), 'type geometry_msgs'),
    'qos': (lambda bag: edit_metadata(bag, lambda info: topic_entry(
        info, JOINT_STATES)['topic_metadata']['offered_qos_profiles'][0].update(
            reliability='best_effort')), 'offered_qos_profiles differ'),
    'start': (lambda bag: edit_metadata(bag, lambda info: info['starting_time'].update(
        nanoseconds_since_epoch=0)), 'starting_time is not the first log time'),
    'duration': (lambda bag: edit_metadata(bag, lambda info: info['files'][0]['duration'].update(
        nanoseconds=1)), 'bag_0.mcap duration'),
    'files list': (lambda bag: edit_metadata(bag, lambda info: info.update(
        relative_file_paths=['other_0.mcap'])), 'relative_file_paths'),
    'no metadata': (lambda bag: (bag / 'metadata.yaml').unlink(), 'no metadata.yaml'),
}


@pytest.mark.parametrize('breakage', list(BREAKAGES))
def test_check_bag_finds_a_bag_that_disagrees_with_its_metadata(tmp_path, payloads, breakage):
    write_sample_bag(tmp_path / 'bag', payloads)
    check_bag(tmp_path / 'bag')
    damage, complaint = BREAKAGES[breakage]
    damage(tmp_path / 'bag')
    with pytest.raises(AssertionError, match=re.escape(complaint)):
        check_bag(tmp_path / 'bag')


def test_check_bag_finds_padded_cdr_and_time_going_back(tmp_path, payloads):
    with BagWriter(tmp_path / 'padded') as bag:
        bag.add_topic(JOINT_STATES, JS_TYPE)
        bag.write(JOINT_STATES, 1, payloads[JOINT_STATES][0] + bytes(8))
    with pytest.raises(AssertionError, match='does not decode as sensor_msgs/msg/JointState'):
        check_bag(tmp_path / 'padded')
    with BagWriter(tmp_path / 'back') as bag:
        bag.add_topic(JOINT_STATES, JS_TYPE)
        bag.write(JOINT_STATES, 2, payloads[JOINT_STATES][0])
        bag.write(JOINT_STATES, 1, payloads[JOINT_STATES][1])
    with pytest.raises(AssertionError, match='log time goes back from 2 to 1 ns'):
        check_bag(tmp_path / 'back')


def test_bag_checks_command_prints_each_topic_or_the_rule_broken(tmp_path, payloads, capsys):
    write_sample_bag(tmp_path / 'bag', payloads)
    assert bag_checks_main([str(tmp_path / 'bag')]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f'OK {tmp_path / "bag"}: {2 * N_MESSAGES} messages')
    assert f'{BLADE_POSE} ' in out and f'{JS_TYPE} ' in out
    (tmp_path / 'bag' / 'metadata.yaml').unlink()
    assert bag_checks_main([str(tmp_path / 'bag')]) == 1
    out = capsys.readouterr().out
    assert out.startswith('FAIL ') and 'no metadata.yaml' in out
    assert bag_checks_main([]) == 2


def test_metadata_yaml_is_rosbag2_version_9(tmp_path, payloads):
    bag = write_sample_bag(tmp_path / 'run', payloads)
    info = yaml.safe_load((tmp_path / 'run' / 'metadata.yaml').read_text())
    info = info['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['ros_distro'] == 'jazzy'
    assert info['relative_file_paths'] == ['run_0.mcap']
    assert info['message_count'] == 2 * N_MESSAGES
    assert info['starting_time'] == {'nanoseconds_since_epoch': 1000 * 10**9}
    last = 1000 * 10**9 + 10_000_000 * (N_MESSAGES - 1) + 5_000_000
    assert info['duration'] == {'nanoseconds': last - 1000 * 10**9}
    assert info['files'] == [{'path': 'run_0.mcap',
                              'starting_time': {'nanoseconds_since_epoch': 1000 * 10**9},
                              'duration': info['duration'], 'message_count': 2 * N_MESSAGES}]
    assert info['compression_format'] == '' and info['compression_mode'] == ''
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    meta = topics[JOINT_STATES]['topic_metadata']
    assert topics[JOINT_STATES]['message_count'] == N_MESSAGES
    assert meta['type'] == JS_TYPE and meta['serialization_format'] == 'cdr'
    assert meta['type_description_hash'] == type_description_hash(JS_TYPE)
    assert meta['offered_qos_profiles'] == [qos_profile_dict(depth=100)]
    assert meta['offered_qos_profiles'][0]['deadline'] == {'sec': 9223372036,
                                                           'nsec': 854775807}
    assert bag.metadata() == info
    # the same metadata is in the MCAP file, as rosbag2_storage_mcap stores it
    with open(bag.mcap_path, 'rb') as stream:
        records = [r for r in make_reader(stream).iter_metadata() if r.name == 'rosbag2']
    assert len(records) == 1
    assert yaml.safe_load(records[0].metadata['serialized_metadata']) == info


def test_channel_metadata_carries_qos_yaml_list_and_type_hash(tmp_path, payloads):
    bag = write_sample_bag(tmp_path / 'bag', payloads)
    with open(bag.mcap_path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    channels = {c.topic: c for c in summary.channels.values()}
    qos = yaml.safe_load(channels[BLADE_POSE].metadata['offered_qos_profiles'])
    assert qos == [qos_profile_dict(reliability='best_effort')]
    assert channels[JOINT_STATES].metadata['topic_type_hash'] == type_description_hash(JS_TYPE)
    schemas = {s.name: s for s in summary.schemas.values()}
    assert schemas[JS_TYPE].encoding == 'ros2msg'
    assert schemas[JS_TYPE].data.decode() == message_definition(JS_TYPE)
    assert summary.statistics.message_count == 2 * N_MESSAGES


def test_flush_makes_messages_readable_before_close(tmp_path, payloads):
    bag = BagWriter(tmp_path / 'bag', chunk_size=10**9)  # only flush() ends a chunk
    try:
        bag.add_topic(JOINT_STATES, JS_TYPE, [qos_profile_dict()])

        def messages_on_disk() -> list[bytes]:
            found = []
            with open(bag.mcap_path, 'rb') as stream:
                try:
                    for record in StreamReader(stream, skip_magic=False).records:
                        if isinstance(record, Message):
                            found.append(record.data)
                except Exception:  # noqa: BLE001 (the unfinished file ends mid-stream)
                    pass
            return found

        for i in range(20):
            bag.write(JOINT_STATES, 1000 + i, payloads[JOINT_STATES][i])
        assert messages_on_disk() == []  # still in the open chunk
        bag.flush()
        assert messages_on_disk() == payloads[JOINT_STATES][:20]
        for i in range(20, 30):
            bag.write(JOINT_STATES, 1000 + i, payloads[JOINT_STATES][i])
        assert messages_on_disk() == payloads[JOINT_STATES][:20]  # a crash loses only these
        bag.flush()
        assert messages_on_disk() == payloads[JOINT_STATES][:30]

        # what a crash leaves behind: refused by default, salvaged on request
        crashed = tmp_path / 'crashed.mcap'
        shutil.copy(bag.mcap_path, crashed)
        with pytest.raises(BagError, match='not a finished MCAP file.*frogleg_ros recover'):
            BagReader(crashed)
        with pytest.raises(BagError, match='no metadata.yaml'):
            BagReader(tmp_path / 'bag')
        salvaged = BagReader(crashed, recover=True)
        assert salvaged.topics[JOINT_STATES].message_count == 30
        assert [m[3] for m in salvaged.messages()] == payloads[JOINT_STATES][:30]
    finally:
        bag.close()
    assert [m[3] for m in BagReader(tmp_path / 'bag').messages()] == payloads[JOINT_STATES][:30]


def test_writer_refuses_non_empty_directory_and_accepts_empty_one(tmp_path):
    (tmp_path / 'old').mkdir()
    (tmp_path / 'old' / 'metadata.yaml').write_text('precious')
    with pytest.raises(FileExistsError, match='not empty: choose a new directory'):
        BagWriter(tmp_path / 'old')
    assert (tmp_path / 'old' / 'metadata.yaml').read_text() == 'precious'
    (tmp_path / 'file').write_text('x')
    with pytest.raises(FileExistsError, match='not a directory'):
        BagWriter(tmp_path / 'file')
    (tmp_path / 'empty').mkdir()
    with BagWriter(tmp_path / 'empty') as bag:
        bag.add_topic(JOINT_STATES, JS_TYPE)
    assert check_bag(tmp_path / 'empty').topics[JOINT_STATES].message_count == 0
    assert BagReader(tmp_path / 'empty').topics[JOINT_STATES].message_count == 0


def test_writer_misuse_errors_say_what_to_do(tmp_path, payloads):
    with BagWriter(tmp_path / 'bag') as bag:
        with pytest.raises(ValueError, match="not fully qualified.*'/joint_states'"):
            bag.add_topic('joint_states', JS_TYPE)
        bag.add_topic(JOINT_STATES, JS_TYPE)
        bag.add_topic(JOINT_STATES, JS_TYPE)  # again, same type: nothing happens
        with pytest.raises(ValueError, match='one type per topic'):
            bag.add_topic(JOINT_STATES, POSE_TYPE)
        with pytest.raises(KeyError, match='add_topic'):
            bag.write(BLADE_POSE, 0, payloads[BLADE_POSE][0])
        with pytest.raises(ValueError, match='negative'):
            bag.write(JOINT_STATES, -1, payloads[JOINT_STATES][0])
        with pytest.raises(ValueError, match='lacks'):
            bag.add_topic(BLADE_POSE, POSE_TYPE, [{'history': 'keep_last'}])
        with pytest.raises(ValueError, match="'zstd', 'lz4', 'none'"):
            BagWriter(tmp_path / 'other', compression='bz2')
    with pytest.raises(BagError, match='closed'):
        bag.write(JOINT_STATES, 0, payloads[JOINT_STATES][0])
    bag.close()  # idempotent


def test_reader_returns_log_time_order_across_overlapping_chunks(tmp_path, payloads):
    # file order differs from log-time order across topics (allowed by MCAP and check_bag)
    with BagWriter(tmp_path / 'bag', chunk_size=256) as bag:
        bag.add_topic(JOINT_STATES, JS_TYPE)
        bag.add_topic(BLADE_POSE, POSE_TYPE)
        for i in range(N_MESSAGES):
            bag.write(JOINT_STATES, 2 * i, payloads[JOINT_STATES][i])
        for i in range(N_MESSAGES):
            bag.write(BLADE_POSE, 2 * i + 1, payloads[BLADE_POSE][i])
    checked = check_bag(tmp_path / 'bag')
    assert checked.topics[BLADE_POSE].log_times == list(range(1, 2 * N_MESSAGES, 2))
    for path in (tmp_path / 'bag', bag.mcap_path):
        messages = list(BagReader(path).messages())
        assert [m[2] for m in messages] == list(range(2 * N_MESSAGES))
        assert [m[3] for m in messages[1::2]] == payloads[BLADE_POSE]


def test_reader_refuses_what_is_not_a_bag(tmp_path):
    with pytest.raises(BagError, match='no bag at'):
        BagReader(tmp_path / 'missing')
    (tmp_path / 'junk.mcap').write_bytes(b'not an mcap file at all')
    with pytest.raises(BagError, match='not an MCAP file'):
        BagReader(tmp_path / 'junk.mcap')
    (tmp_path / 'emptydir').mkdir()
    with pytest.raises(BagError, match='neither metadata.yaml nor .mcap'):
        BagReader(tmp_path / 'emptydir')
    (tmp_path / 'sqlite').mkdir()
    (tmp_path / 'sqlite' / 'metadata.yaml').write_text(yaml.safe_dump(
        {'rosbag2_bagfile_information': {'storage_identifier': 'sqlite3',
                                         'relative_file_paths': ['sqlite_0.db3']}}))
    with pytest.raises(BagError, match='ros2 bag convert'):
        BagReader(tmp_path / 'sqlite')


def test_reader_refuses_a_corrupt_summary(tmp_path, payloads):
    bag = write_sample_bag(tmp_path / 'bag', payloads)
    data = bytearray(bag.mcap_path.read_bytes())
    # Footer = opcode, length, summary_start (u64), summary_offset_start, crc; then magic
    footer = len(data) - 8 - 29
    data[footer + 9:footer + 17] = (len(data) * 2).to_bytes(8, 'little')
    bag.mcap_path.write_bytes(bytes(data))
    with pytest.raises(BagError, match='corrupt MCAP summary.*ros2 run frogleg_ros recover'):
        BagReader(tmp_path / 'bag')


def test_qos_profiles_normalize_from_yaml_and_version_8_integers():
    v8 = ('- history: 1\n  depth: 5\n  reliability: 2\n  durability: 1\n'
          '  deadline: {sec: 0, nsec: 0}\n  lifespan: {sec: 0, nsec: 0}\n  liveliness: 1\n'
          '  liveliness_lease_duration: {sec: 0, nsec: 0}\n'
          '  avoid_ros_namespace_conventions: false\n')
    assert normalize_qos_profiles(v8) == [qos_profile_dict(
        depth=5, reliability='best_effort', durability='transient_local', deadline_ns=0,
        lifespan_ns=0, liveliness_lease_duration_ns=0)]
    assert normalize_qos_profiles(None) == normalize_qos_profiles('') == []
    one = qos_profile_dict(history='unknown', depth=0)
    assert normalize_qos_profiles(one) == [one]
    assert qos_profile_dict()['lifespan'] == {'sec': INFINITE_DURATION_NS // 10**9,
                                              'nsec': INFINITE_DURATION_NS % 10**9}
    with pytest.raises(ValueError, match='reliability'):
        qos_profile_dict(reliability='sometimes')
    with pytest.raises(ValueError, match='not a mapping'):
        normalize_qos_profiles(['keep_last'])


@pytest.mark.parametrize('split', [{}, {'max_bag_duration_ns': 200_000_000}],
                         ids=['one file', 'split by duration'])
def test_write_batch_writes_what_write_does(tmp_path, payloads, split):
    t0 = 1000 * 10**9
    records = []
    for i in range(N_MESSAGES):
        records.append((JOINT_STATES, t0 + 10_000_000 * i, t0 + 10_000_000 * i - 1000, i + 1,
                        payloads[JOINT_STATES][i]))
        records.append((BLADE_POSE, t0 + 10_000_000 * i + 5_000_000, t0 + 10_000_000 * i, 0,
                        payloads[BLADE_POSE][i]))
    for name, write in (('one_by_one', lambda bag: [
            bag.write(t, log, data, publish, seq) for t, log, publish, seq, data in records]),
            ('batches', lambda bag: [bag.write_batch(records[k:k + 7])
                                     for k in range(0, len(records), 7)])):
        with BagWriter(tmp_path / name, **split) as bag:
            bag.add_topic(JOINT_STATES, JS_TYPE)
            bag.add_topic(BLADE_POSE, POSE_TYPE)
            write(bag)
        check_bag(tmp_path / name)
    one, batched = (yaml.safe_load((tmp_path / n / 'metadata.yaml').read_text())
                    for n in ('one_by_one', 'batches'))
    for info in (one, batched):
        for f in info['rosbag2_bagfile_information']['files']:
            f['path'] = f['path'].split('_')[-1]   # the files are named for their directory
        info['rosbag2_bagfile_information']['relative_file_paths'] = None
    assert one == batched
    assert len(one['rosbag2_bagfile_information']['files']) == (3 if split else 1)  # 0.5 s

    def messages(name: str) -> list:
        files = sorted((tmp_path / name).glob('*.mcap'))
        return [(c.topic, m.log_time, m.publish_time, m.sequence, m.data) for f in files
                for _, c, m in make_reader(f.open('rb')).iter_messages()]
    assert messages('batches') == messages('one_by_one') == records


def test_write_batch_refuses_an_unknown_topic_or_negative_time_and_writes_nothing(tmp_path):
    with BagWriter(tmp_path / 'bag') as bag:
        bag.add_topic(JOINT_STATES, JS_TYPE)
        with pytest.raises(KeyError, match="'/nope'.*add_topic"):
            bag.write_batch([(JOINT_STATES, 1, 1, 0, b'\0\1\0\0'), ('/nope', 2, 2, 0, b'')])
        with pytest.raises(ValueError, match='negative'):
            bag.write_batch([(JOINT_STATES, 1, 1, 0, b'\0\1\0\0'), (JOINT_STATES, -1, 0, 0, b'')])
        assert bag.message_count == 0


def test_write_refusals_say_what_to_pass_and_log_time_zero_is_sim_start(tmp_path):
    with BagWriter(tmp_path / 'bag') as bag:
        bag.add_topic(JOINT_STATES, JS_TYPE)
        with pytest.raises(KeyError) as unknown:
            bag.write('/nope', 2, b'')
        assert unknown.value.args[0] == (f"topic '/nope' is not in bag {tmp_path / 'bag'}: "
                                         'call add_topic() first')
        with pytest.raises(ValueError) as negative:
            bag.write(JOINT_STATES, -1, b'')
        assert str(negative.value) == ('log time -1 ns is negative: pass ns since the epoch '
                                       '(or since sim start)')
        with pytest.raises(KeyError) as unknown:
            bag.write_batch([('/nope', 2, 2, 0, b''), ('/also_not', 3, 3, 0, b'')])
        assert unknown.value.args[0] == (f"topics ['/also_not', '/nope'] are not in bag "
                                         f'{tmp_path / "bag"}: call add_topic() first')
        with pytest.raises(ValueError) as negative:
            bag.write_batch([(JOINT_STATES, -5, 0, 0, b'')])
        assert str(negative.value) == ('log time -5 ns is negative: pass ns since the epoch '
                                       '(or since sim start)')
        # under simulated time the first messages are logged at 0 ns
        bag.write_batch([(JOINT_STATES, 0, 0, 0, b'\0\1\0\0')])
        bag.write(JOINT_STATES, 0, b'\0\1\0\0')
    assert BagReader(tmp_path / 'bag').topics[JOINT_STATES].message_count == 2


def test_writer_settings_are_refused_with_their_values_and_custom_data_is_kept_as_strings(
        tmp_path):
    refusals = [({'compression': 'bz2'}, "compression 'bz2' is not one of 'zstd', 'lz4', 'none'"),
                ({'chunk_size': 0}, 'chunk_size 0 must be a positive number of bytes'),
                ({'max_bag_duration_ns': -1}, 'max_bag_duration_ns -1 and max_bag_size 0 must '
                 'be >= 0 (0: do not split)'),
                ({'max_bag_size': -2}, 'max_bag_duration_ns 0 and max_bag_size -2 must be >= 0 '
                 '(0: do not split)')]
    for kwargs, text in refusals:
        with pytest.raises(ValueError) as refusal:
            BagWriter(tmp_path / 'refused', **kwargs)
        assert str(refusal.value) == text
    assert not (tmp_path / 'refused').exists()      # nothing is created
    # compression by name in any case, or None for none; custom data as strings
    for name, compression in (('upper', 'LZ4'), ('plain', None)):
        with BagWriter(tmp_path / name, compression=compression, chunk_size=1,
                       custom_data={'run': 3} if name == 'upper' else None) as bag:
            bag.add_topic(JOINT_STATES, JS_TYPE)
            bag.write(JOINT_STATES, 5, b'\0\1\0\0')
        with open(bag.mcap_path, 'rb') as stream:
            chunks = [r for r in StreamReader(stream, emit_chunks=True).records
                      if isinstance(r, Chunk)]
        assert {c.compression for c in chunks} == {'lz4' if compression else ''}
    assert BagReader(tmp_path / 'upper').metadata['custom_data'] == {'run': '3'}
    # a bag directory is created with its parents
    with BagWriter(tmp_path / 'runs' / 'today' / 'bag') as bag:
        bag.add_topic(JOINT_STATES, JS_TYPE)
    assert (tmp_path / 'runs' / 'today' / 'bag' / 'metadata.yaml').is_file()
    assert BagReader(tmp_path / 'plain').metadata['custom_data'] is None


def test_a_message_keeps_its_publish_time_and_sequence_and_the_writer_reports_what_it_wrote(
        tmp_path):
    with BagWriter(tmp_path / 'bag') as bag:
        assert bag.path == tmp_path / 'bag' and not bag.closed
        bag.add_topic(JOINT_STATES, 'sensor_msgs/JointState', type_hash='RIHS01_given')
        bag.add_topic(BLADE_POSE, POSE_TYPE, type_hash='not a hash')
        bag.write(JOINT_STATES, 10, b'\0\1\0\0')                  # published when logged
        bag.write(JOINT_STATES, 20, b'\0\1\0\0', publish_time_ns=15, sequence=2**32 + 7)
        bag.write(BLADE_POSE, 30, b'\0\1\0\0', sequence=9)
        assert bag.counts == {JOINT_STATES: 2, BLADE_POSE: 1} and bag.message_count == 3
        assert bag.topics == [JOINT_STATES, BLADE_POSE] and bag.closed_files == []
        # the metadata as it stands lists the file being written
        assert bag.metadata()['files'] == [
            {'path': 'bag_0.mcap', 'starting_time': {'nanoseconds_since_epoch': 10},
             'duration': {'nanoseconds': 20}, 'message_count': 3}]
    assert bag.closed and bag.closed_files == [tmp_path / 'bag' / 'bag_0.mcap']
    with open(bag.mcap_path, 'rb') as stream:
        messages = [(c.topic, m.log_time, m.publish_time, m.sequence)
                    for _, c, m in make_reader(stream).iter_messages()]
    # the sequence is MCAP's uint32: the publisher's counter modulo 2**32
    assert messages == [(JOINT_STATES, 10, 10, 0), (JOINT_STATES, 20, 15, 7),
                        (BLADE_POSE, 30, 30, 9)]
    topics = BagReader(tmp_path / 'bag').topics
    assert topics[JOINT_STATES].type == JS_TYPE
    assert topics[JOINT_STATES].type_description_hash == 'RIHS01_given'
    assert topics[BLADE_POSE].type_description_hash == type_description_hash(POSE_TYPE)


def test_topics_of_one_type_share_its_schema_and_the_file_names_its_writer(tmp_path):
    with BagWriter(tmp_path / 'bag') as bag:
        bag.add_topic('/left/joint_states', JS_TYPE)
        bag.add_topic('/right/joint_states', JS_TYPE)
        bag.add_topic(BLADE_POSE, POSE_TYPE)
    with open(bag.mcap_path, 'rb') as stream:
        reader = make_reader(stream)
        header, summary = reader.get_header(), reader.get_summary()
    assert header.profile == 'ros2' and header.library.startswith('frogleg_ros.bag; ')
    assert sorted(s.name for s in summary.schemas.values()) == [POSE_TYPE, JS_TYPE]
    channels = {c.topic: c.schema_id for c in summary.channels.values()}
    assert channels['/left/joint_states'] == channels['/right/joint_states']
    # a file without messages starts at 0 and lasts 0 ns
    assert BagReader(tmp_path / 'bag').metadata['files'] == [
        {'path': 'bag_0.mcap', 'starting_time': {'nanoseconds_since_epoch': 0},
         'duration': {'nanoseconds': 0}, 'message_count': 0}]
