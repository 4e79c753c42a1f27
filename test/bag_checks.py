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

"""Check a rosbag2 (Jazzy) MCAP bag with readers independent of frogleg_ros.bag.

:func:`check_bag` reads a bag with mcap's own readers (the stream, record by record, and the
seeking reader through the summary's index) and with rosbags (metadata.yaml, the ``ros2msg``
schemas and every CDR payload), asserts that they agree with each other and with rosbag2's
conventions, and returns what it read, so a test can compare the decoded messages with the
ones it published. It never imports frogleg_ros: a bug in the package's own reader or writer
cannot hide itself here.

From a checkout, with the test extra installed::

    python test/bag_checks.py bags/example
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
import re
import sys
from typing import Any

from mcap.reader import make_reader
from mcap.records import Channel, Footer, Header, Message, Schema
from mcap.stream_reader import StreamReader
import numpy as np
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
import yaml

__all__ = ['BagSummary', 'check_bag', 'plain', 'TopicSummary']

MAGIC = b'\x89MCAP0\r\n'
TYPE_NAME = re.compile(r'^[A-Za-z0-9_]+/msg/[A-Za-z0-9_]+$')
QOS_KEYS = {'history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
            'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions'}
QOS_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
METADATA_KEYS = ('version', 'storage_identifier', 'duration', 'starting_time', 'message_count',
                 'topics_with_message_count', 'compression_format', 'compression_mode',
                 'relative_file_paths', 'files', 'ros_distro')


@dataclass
class TopicSummary:
    """One topic as the independent readers found it.

    :param type: the message type, ``pkg/msg/Type``.
    :param offered_qos_profiles: the QoS mappings stored with the channel.
    :param log_times: every message's log time in nanoseconds, in log-time order.
    :param messages: every message decoded by rosbags, in log-time order.
    """

    type: str
    offered_qos_profiles: list[dict[str, Any]]
    log_times: list[int] = field(default_factory=list)
    messages: list[Any] = field(default_factory=list)

    @property
    def message_count(self) -> int:
        """The number of messages on the topic."""
        return len(self.messages)


@dataclass
class BagSummary:
    """What :func:`check_bag` read from a bag that passed every check.

    :param topics: topic name -> :class:`TopicSummary`.
    :param start_ns: the earliest log time (0 in a bag without messages).
    :param end_ns: the latest log time (0 in a bag without messages).
    :param files: the MCAP files read, in order.
    """

    topics: dict[str, TopicSummary]
    start_ns: int
    end_ns: int
    files: list[Path]

    @property
    def message_count(self) -> int:
        """The number of messages in the bag."""
        return sum(t.message_count for t in self.topics.values())


def plain(msg: Any) -> Any:
    """Turn a message (a rosbags dataclass or an rclpy message) into nested builtins.

    Fields become dict entries, arrays and sequences lists, numpy scalars Python numbers; so a
    message rosbags decoded compares equal to the rclpy message that was published.

    :param msg: a message, a field value, or a sequence of them.
    :returns: the same value built of dict, list, str, bool, int and float.
    """
    if hasattr(msg, 'get_fields_and_field_types'):  # rclpy
        return {name: plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if hasattr(msg, '__dataclass_fields__'):  # rosbags
        return {name: plain(getattr(msg, name)) for name in msg.__dataclass_fields__
                if not name.startswith('__')}  # not __msgtype__
    if isinstance(msg, str):
        return msg
    if isinstance(msg, (bytes, bytearray)):
        return list(msg)  # as rosbags' uint8 arrays
    if isinstance(msg, np.ndarray):
        return msg.tolist()
    if isinstance(msg, np.generic):
        return msg.item()
    try:
        return [plain(item) for item in msg]
    except TypeError:
        return msg


def check_qos_profiles(text: str, where: str) -> list[dict[str, Any]]:
    """Parse a channel's ``offered_qos_profiles`` as rosbag2 (metadata version 9) writes it."""
    profiles = yaml.safe_load(text) if text.strip() else []
    assert isinstance(profiles, list), f'{where}: offered_qos_profiles is not a YAML list'
    for i, profile in enumerate(profiles):
        assert isinstance(profile, dict), f'{where}: QoS profile {i} is not a mapping'
        missing = QOS_KEYS - profile.keys()
        assert not missing, f'{where}: QoS profile {i} lacks {sorted(missing)}'
        for key in QOS_DURATIONS:
            assert isinstance(profile[key], dict) and {'sec', 'nsec'} <= profile[key].keys(), (
                f'{where}: QoS profile {i}: {key} is {profile[key]!r}, not {{sec, nsec}}')
    return profiles


def check_mcap(path: Path) -> dict[str, TopicSummary]:
    """Check one MCAP file of a rosbag2 bag; returns its topics with their decoded messages.

    :param path: the ``.mcap`` file.
    :returns: topic name -> :class:`TopicSummary`, messages in log-time order.
    :raises AssertionError: naming the file and the rule it breaks.
    """
    data = path.read_bytes()
    assert data[:8] == MAGIC, f'{path}: not an MCAP file (no leading magic)'
    assert data[-8:] == MAGIC, (
        f'{path}: not finalized (no trailing magic): the writer did not close it')

    # 1. the data section, record by record, in file order
    typestore = get_typestore(Stores.EMPTY)
    header, footer = None, None
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    stream_messages: list[Message] = []
    last_log_time: dict[int, int] = {}
    with path.open('rb') as stream:
        for record in StreamReader(stream, skip_magic=False).records:
            if isinstance(record, Header):
                header = record
            elif isinstance(record, Schema) and record.id not in schemas:
                schemas[record.id] = record
                where = f'{path}: schema {record.name!r}'
                assert record.encoding == 'ros2msg', f'{where}: encoding {record.encoding!r}'
                assert TYPE_NAME.match(record.name), f'{where}: name is not pkg/msg/Type'
                text = record.data.decode('utf-8')
                assert text.strip(), f'{where}: empty definition'
                typestore.register(get_types_from_msg(text, record.name))
            elif isinstance(record, Channel) and record.id not in channels:
                channels[record.id] = record
                where = f'{path}: channel {record.topic!r}'
                assert record.message_encoding == 'cdr', (
                    f'{where}: message_encoding {record.message_encoding!r}, not cdr')
                assert record.schema_id in schemas, (
                    f'{where}: schema {record.schema_id} is not defined before it')
                assert 'offered_qos_profiles' in record.metadata, (
                    f'{where}: no offered_qos_profiles metadata')
                check_qos_profiles(record.metadata['offered_qos_profiles'], where)
                type_hash = record.metadata.get('topic_type_hash')
                name = schemas[record.schema_id].name
                if type_hash:
                    assert type_hash == typestore.hash_rihs01(name), (
                        f'{where}: topic_type_hash {type_hash} is not the RIHS01 hash of the '
                        f'embedded definition of {name}, {typestore.hash_rihs01(name)}')
            elif isinstance(record, Message):
                assert record.channel_id in channels, (
                    f'{path}: a message on channel {record.channel_id}, never defined')
                topic = channels[record.channel_id].topic
                previous = last_log_time.get(record.channel_id, -1)
                assert record.log_time >= previous, (
                    f'{path}: {topic}: log time goes back from {previous} to '
                    f'{record.log_time} ns')
                last_log_time[record.channel_id] = record.log_time
                stream_messages.append(record)
            elif isinstance(record, Footer):
                footer = record
    assert header is not None and header.profile == 'ros2', (
        f'{path}: header profile {getattr(header, "profile", None)!r}, not ros2')
    assert footer is not None, f'{path}: no footer record'

    # 2. the summary and its index, through mcap's seeking reader
    with path.open('rb') as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None, (
            f'{path}: no summary with statistics')
        counted = dict(summary.statistics.channel_message_counts)
        for channel_id, channel in channels.items():
            n = sum(m.channel_id == channel_id for m in stream_messages)
            assert counted.get(channel_id, 0) == n, (
                f'{path}: statistics count {counted.get(channel_id, 0)} messages on '
                f'{channel.topic}, the file holds {n}')
        assert summary.statistics.message_count == len(stream_messages), (
            f'{path}: statistics message_count {summary.statistics.message_count}, the file '
            f'holds {len(stream_messages)}')
        assert not stream_messages or summary.chunk_indexes, f'{path}: no chunk index'
        indexed = [(c.topic, m.log_time, m.data) for _, c, m in
                   reader.iter_messages(log_time_order=True)]
    in_file = sorted((channels[m.channel_id].topic, m.log_time, m.data) for m in stream_messages)
    assert sorted(indexed) == in_file, (
        f'{path}: the index leads to other messages than the data section holds')
    assert [m[1] for m in indexed] == sorted(m[1] for m in indexed), (
        f'{path}: mcap reader returned messages out of log-time order')

    # 3. every payload decoded by rosbags, exactly to its end (per topic, file order is
    # log-time order, checked above, and keeps the order of messages with equal log times)
    topics = {c.topic: TopicSummary(
        schemas[c.schema_id].name, yaml.safe_load(c.metadata['offered_qos_profiles']) or [])
        for c in channels.values()}
    for record in stream_messages:
        topic = channels[record.channel_id].topic
        found = topics[topic]
        try:
            found.messages.append(typestore.deserialize_cdr(record.data, found.type))
        except Exception as exc:  # noqa: BLE001 (any rosbags failure is the finding)
            raise AssertionError(f'{path}: {topic}: message {found.message_count} at '
                                 f'{record.log_time} ns does not decode as {found.type} '
                                 f'({type(exc).__name__}: {exc})') from exc
        found.log_times.append(record.log_time)
    return topics


def check_bag(path: str | Path) -> BagSummary:
    """Check a rosbag2 bag directory (metadata.yaml and its .mcap files) or one .mcap file.

    Asserts that the files are finished MCAP with profile ``ros2``, ``ros2msg`` schemas that
    rosbags parses (and whose RIHS01 hash is the channel's ``topic_type_hash``), ``cdr``
    channels with offered QoS, per-topic log times that never go back, statistics and an index
    that agree with the data section, and payloads that rosbags decodes with no byte left over.
    For a directory, also that metadata.yaml agrees with the files (counts, topics, types, QoS,
    type hashes, time range, files list) and that rosbags' rosbag2 reader reads the same
    messages through it.

    :param path: the bag directory or ``.mcap`` file.
    :returns: the :class:`BagSummary` of what the independent readers read.
    :raises AssertionError: naming the file and the rule it breaks.
    """
    path = Path(path)
    assert path.exists(), f'{path}: no such bag'
    if path.is_file():
        topics = check_mcap(path)
        return _summary(topics, [path])

    metadata_path = path / 'metadata.yaml'
    assert metadata_path.is_file(), f'{path}: no metadata.yaml; ros2 bag cannot open it'
    info = yaml.safe_load(metadata_path.read_text())['rosbag2_bagfile_information']
    missing = [key for key in METADATA_KEYS if key not in info]
    assert not missing, f'{metadata_path}: lacks {missing}'
    assert info['version'] == 9, f'{metadata_path}: version {info["version"]}, Jazzy writes 9'
    assert info['storage_identifier'] == 'mcap', (
        f'{metadata_path}: storage_identifier {info["storage_identifier"]!r}, not mcap')
    files = [path / rel for rel in info['relative_file_paths']]
    assert files, f'{metadata_path}: relative_file_paths is empty'
    assert [f['path'] for f in info['files']] == info['relative_file_paths'], (
        f'{metadata_path}: files {[f["path"] for f in info["files"]]} != relative_file_paths '
        f'{info["relative_file_paths"]}')

    topics: dict[str, TopicSummary] = {}
    for file_path, file_info in zip(files, info['files']):
        assert file_path.is_file(), f'{metadata_path}: lists {file_path.name}, which is missing'
        in_file = check_mcap(file_path)
        times = [t for topic in in_file.values() for t in topic.log_times]
        count = sum(topic.message_count for topic in in_file.values())
        assert file_info['message_count'] == count, (
            f'{metadata_path}: files says {file_info["message_count"]} messages in '
            f'{file_path.name}, it holds {count}')
        if times:
            assert file_info['starting_time']['nanoseconds_since_epoch'] == min(times), (
                f'{metadata_path}: {file_path.name} starting_time is not its first log time '
                f'{min(times)}')
            assert file_info['duration']['nanoseconds'] == max(times) - min(times), (
                f'{metadata_path}: {file_path.name} duration is not {max(times) - min(times)}')
        for name, topic in in_file.items():
            known = topics.setdefault(name, TopicSummary(topic.type, topic.offered_qos_profiles))
            assert known.type == topic.type, f'{path}: {name} changes type between files'
            known.log_times += topic.log_times
            known.messages += topic.messages
    summary = _summary(topics, files)

    declared = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(declared) == set(topics), (
        f'{metadata_path}: topics {sorted(declared)}, the files have {sorted(topics)}')
    for name, entry in declared.items():
        meta, found = entry['topic_metadata'], topics[name]
        where = f'{metadata_path}: topic {name}'
        assert entry['message_count'] == found.message_count, (
            f'{where}: message_count {entry["message_count"]}, the files hold '
            f'{found.message_count}')
        assert meta['type'] == found.type, f'{where}: type {meta["type"]}, files {found.type}'
        assert meta['serialization_format'] == 'cdr', f'{where}: serialization_format not cdr'
        assert meta['offered_qos_profiles'] == found.offered_qos_profiles, (
            f'{where}: offered_qos_profiles differ from the channel metadata')
        assert meta.get('type_description_hash', '').startswith('RIHS01_'), (
            f'{where}: no RIHS01 type_description_hash')
    assert info['message_count'] == summary.message_count, (
        f'{metadata_path}: message_count {info["message_count"]}, the files hold '
        f'{summary.message_count}')
    if summary.message_count:
        assert info['starting_time']['nanoseconds_since_epoch'] == summary.start_ns, (
            f'{metadata_path}: starting_time is not the first log time {summary.start_ns}')
        assert info['duration']['nanoseconds'] == summary.end_ns - summary.start_ns, (
            f'{metadata_path}: duration is not {summary.end_ns - summary.start_ns} ns')
    else:
        assert info['duration']['nanoseconds'] == 0, f'{metadata_path}: duration of no message'

    # rosbags' own rosbag2 reader, through metadata.yaml, reads the same messages
    with RosbagsReader(path) as bag:
        assert bag.message_count == summary.message_count, (
            f'{path}: rosbags counts {bag.message_count} messages, mcap {summary.message_count}')
        per_topic: dict[str, list[int]] = defaultdict(list)
        for connection, log_time, _ in bag.messages():
            assert connection.msgtype == topics[connection.topic].type, (
                f'{path}: rosbags reads {connection.topic} as {connection.msgtype}')
            per_topic[connection.topic].append(log_time)
    for name, topic in topics.items():
        assert sorted(per_topic.get(name, [])) == topic.log_times, (
            f'{path}: rosbags reads other {name} messages than mcap')
    return summary


def _summary(topics: dict[str, TopicSummary], files: list[Path]) -> BagSummary:
    times = [t for topic in topics.values() for t in topic.log_times]
    return BagSummary(topics, min(times, default=0), max(times, default=0), files)


def main(argv: list[str]) -> int:
    """Check the bags named on the command line; print one line per topic."""
    if not argv:
        print('usage: python test/bag_checks.py BAG [BAG...]  (a bag directory or .mcap file)')
        return 2
    for arg in argv:
        try:
            summary = check_bag(arg)
        except AssertionError as exc:
            print(f'FAIL {exc}')
            return 1
        print(f'OK {arg}: {summary.message_count} messages, '
              f'{summary.start_ns} .. {summary.end_ns} ns')
        for name, topic in summary.topics.items():
            print(f'  {name:<30} {topic.type:<40} {topic.message_count:>7}')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
