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

"""Crash-safe bags: splitting, metadata.yaml kept current, salvage and ``recover``.

A crash is made by copying a bag directory while its writer is still open (what ``kill -9``
leaves on disk: the flushed chunks, no summary, no footer) or by cutting a file short. The
results are read back with independent readers (rosbags, mcap's own reader).
"""

import json
from pathlib import Path
import shutil
import struct

from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from mcap.writer import Writer
import pytest
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import get_typestore, Stores
import yaml

from frogleg_ros.bag import (BagError, BagReader, BagWriter, message_definition,
                             normalize_qos_profiles, qos_profile_dict, type_description_hash)
from frogleg_ros.bag import reader as bag_reader
from frogleg_ros.bag import writer as bag_writer
from frogleg_ros.bag.reader import file_order
from frogleg_ros.bag.recovery import recover_bag, UNFINISHED_SUFFIX
from frogleg_ros.bag.salvage import salvage_mcap
from frogleg_ros.tools import recover as recover_tool
from frogleg_ros.tools import report as report_tool

NS = 1_000_000_000
T0 = 1_800_000_000 * NS   # wall-clock stamps, as a realtime recording has them
STRING = 'std_msgs/msg/String'
TOPICS = ['/a', '/b']
EXAMPLE_BAG = Path(__file__).resolve().parent.parent / 'bags' / 'example'


def cdr_string(text: str) -> bytes:
    """std_msgs/msg/String as CDR (little endian), no trailing padding."""
    data = text.encode() + b'\0'
    return b'\x00\x01\x00\x00' + struct.pack('<I', len(data)) + data


def write(bag: BagWriter, first: int, last: int) -> None:
    """Messages first..last-1, 1 ms apart, alternating over TOPICS; payload 'm<i>'."""
    for i in range(first, last):
        bag.write(TOPICS[i % 2], T0 + i * 1_000_000, cdr_string(f'm{i}'))


def open_bag(path: Path, **kwargs) -> BagWriter:
    bag = BagWriter(path, chunk_size=4096, **kwargs)
    for topic in TOPICS:
        bag.add_topic(topic, STRING, [qos_profile_dict()])
    return bag


def rosbags_payloads(path: Path) -> list[str]:
    """Every message of a bag read by rosbags, decoded, in log-time order."""
    store = get_typestore(Stores.ROS2_JAZZY)
    with RosbagsReader(path) as reader:
        return [store.deserialize_cdr(raw, conn.msgtype).data
                for conn, _, raw in reader.messages()]


def crashed_bag(tmp_path: Path, flushed: int, unflushed: int = 0, **split) -> Path:
    """What kill -9 leaves of a bag (its files as they are on disk): ``flushed`` messages
    flushed, then ``unflushed`` more written but not flushed (lost). The bag is
    ``tmp_path / 'crashed'``; its writer wrote (and closed) ``tmp_path / 'bag'``."""
    bag = open_bag(tmp_path / 'bag', **split)
    try:
        write(bag, 0, flushed)
        bag.flush()
        write(bag, flushed, flushed + unflushed)
        shutil.copytree(bag.path, tmp_path / 'crashed')
    finally:
        bag.close()
    return tmp_path / 'crashed'


def test_split_by_duration_lists_each_file_in_metadata_as_it_closes(tmp_path):
    bag = open_bag(tmp_path / 'bag', max_bag_duration_ns=NS)
    try:
        write(bag, 0, 2500)   # 2.5 s: files 0 and 1 are full, file 2 is open
        meta = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
        info = meta['rosbag2_bagfile_information']
        assert info['relative_file_paths'] == ['bag_0.mcap', 'bag_1.mcap']
        assert [f['message_count'] for f in info['files']] == [1000, 1000]
        assert info['files'][1]['starting_time']['nanoseconds_since_epoch'] == T0 + NS
        assert info['message_count'] == 2000
        # the closed files open as they are while the bag is still being written
        assert rosbags_payloads(tmp_path / 'bag') == [f'm{i}' for i in range(2000)]
        assert bag.closed_files == [tmp_path / 'bag' / 'bag_0.mcap',
                                    tmp_path / 'bag' / 'bag_1.mcap']
    finally:
        bag.close()
    info = BagReader(tmp_path / 'bag').metadata
    assert info['relative_file_paths'] == ['bag_0.mcap', 'bag_1.mcap', 'bag_2.mcap']
    assert info['message_count'] == 2500
    assert info['duration']['nanoseconds'] == 2499 * 1_000_000
    assert rosbags_payloads(tmp_path / 'bag') == [f'm{i}' for i in range(2500)]


def test_split_by_size_keeps_files_near_the_limit(tmp_path):
    with open_bag(tmp_path / 'bag', max_bag_size=20_000) as bag:
        write(bag, 0, 3000)
    reader = BagReader(tmp_path / 'bag')
    assert len(reader.files) > 2
    for f in reader.files[:-1]:
        # a file is finished once it has reached the limit; its summary adds a little
        assert 20_000 <= f.stat().st_size < 20_000 + 4096 + 4000, f
    assert [m[3] for m in reader.messages()] == [cdr_string(f'm{i}') for i in range(3000)]


def test_a_file_is_finished_once_its_size_reaches_the_limit_exactly_and_never_left_empty(
        tmp_path):
    def file_counts(name, max_bag_size):
        # each message flushed: on disk, so the file's size is what the writer compares
        with BagWriter(tmp_path / name, max_bag_size=max_bag_size) as bag:
            bag.add_topic(TOPICS[0], STRING)
            for i in range(4):
                bag.write(TOPICS[0], T0 + i, cdr_string(f'm{i}'))
                bag.flush()
                sizes.append(bag.mcap_path.stat().st_size)
        return [f['message_count'] for f in BagReader(tmp_path / name).metadata['files']]

    sizes = []
    file_counts('measured', 0)
    # a limit of exactly the size after the first message: the second one starts a new file
    assert file_counts('exact', sizes[0]) == [1, 1, 1, 1]
    assert file_counts('one byte', 1) == [1, 1, 1, 1]    # a new file always takes a message
    assert file_counts('two messages', sizes[1]) == [2, 2]


def test_a_topic_without_messages_is_listed_with_none_also_after_recovery(tmp_path):
    bag = open_bag(tmp_path / 'bag')
    try:
        bag.add_topic('/quiet', STRING)       # declared, never published
        write(bag, 0, 40)
        bag.flush()
        shutil.copytree(bag.path, tmp_path / 'crashed')
    finally:
        bag.close()
    recover_bag(tmp_path / 'crashed')
    for name in ('bag', 'crashed'):
        info = BagReader(tmp_path / name).metadata
        assert {t['topic_metadata']['name']: t['message_count']
                for t in info['topics_with_message_count']} == {'/a': 20, '/b': 20, '/quiet': 0}
        assert info['message_count'] == 40
    # and a bag without any message starts at 0 and lasts 0 ns
    with BagWriter(tmp_path / 'empty') as empty:
        empty.add_topic('/quiet', STRING)
    info = BagReader(tmp_path / 'empty').metadata
    assert info['starting_time'] == {'nanoseconds_since_epoch': 0}
    assert info['duration'] == {'nanoseconds': 0} and info['message_count'] == 0


def test_split_limits_must_not_be_negative(tmp_path):
    with pytest.raises(ValueError, match='must be >= 0'):
        BagWriter(tmp_path / 'bag', max_bag_size=-1)


def test_crashed_split_bag_is_refused_with_the_recover_command_and_salvaged_on_request(
        tmp_path):
    crashed = crashed_bag(tmp_path, 2300, 100, max_bag_duration_ns=NS)
    with pytest.raises(BagError, match=r"does not list \['bag_2.mcap'\].*"
                                       rf"`ros2 run frogleg_ros recover {crashed}`"):
        BagReader(crashed)
    reader = BagReader(crashed, recover=True)
    assert reader.message_count == 2300
    assert [s.path.name for s in reader.salvaged] == ['bag_2.mcap']
    assert reader.salvaged[0].kept_by_topic() == {'/a': 150, '/b': 150}


def test_recover_in_place_keeps_every_flushed_message_and_rosbags_reads_it(tmp_path):
    crashed = crashed_bag(tmp_path, 2300, 100, max_bag_duration_ns=NS)
    closed_before = (crashed / 'bag_0.mcap').read_bytes()
    result = recover_bag(crashed)
    assert result.bag == crashed
    assert [(f.path.name, f.was_finished) for f in result.files] == [
        ('bag_0.mcap', True), ('bag_1.mcap', True), ('bag_2.mcap', False)]
    assert result.kept_by_topic() == {'/a': 1150, '/b': 1150}
    assert result.dropped_by_topic() == {}
    assert (crashed / 'bag_0.mcap').read_bytes() == closed_before   # finished files untouched
    assert (crashed / f'bag_2.mcap{UNFINISHED_SUFFIX}').is_file()  # the original is kept
    assert rosbags_payloads(crashed) == [f'm{i}' for i in range(2300)]
    info = BagReader(crashed).metadata
    assert info['relative_file_paths'] == ['bag_0.mcap', 'bag_1.mcap', 'bag_2.mcap']
    assert info['files'][2]['message_count'] == 300
    with (crashed / 'bag_2.mcap').open('rb') as stream:
        summary = make_reader(stream).get_summary()
    assert summary.statistics.message_count == 300
    assert {c.metadata['topic_type_hash'] for c in summary.channels.values()} == {
        t['topic_metadata']['type_description_hash']
        for t in info['topics_with_message_count']}
    # recovering again finds nothing to do
    again = recover_bag(crashed)
    assert all(f.was_finished for f in again.files)
    assert again.kept_by_topic() == result.kept_by_topic()


def test_recover_a_bag_that_never_split_and_a_bare_file(tmp_path):
    crashed = crashed_bag(tmp_path, 500)
    assert not (crashed / 'metadata.yaml').exists()
    single = shutil.copy(crashed / 'bag_0.mcap', tmp_path / 'lone.mcap')
    result = recover_bag(single)
    assert result.bag == tmp_path / 'lone_recovered'
    assert rosbags_payloads(result.bag) == [f'm{i}' for i in range(500)]
    assert (tmp_path / 'lone.mcap').stat().st_size == (crashed / 'bag_0.mcap').stat().st_size
    recover_bag(crashed)
    assert rosbags_payloads(crashed) == [f'm{i}' for i in range(500)]
    with pytest.raises(BagError, match='not an empty directory'):
        recover_bag(crashed, tmp_path / 'lone_recovered')


def chunk_offsets(path: Path) -> list[tuple[int, int]]:
    """(start, end) byte offsets of the Chunk records of an MCAP file."""
    out = []
    with path.open('rb') as stream:
        reader = StreamReader(stream, emit_chunks=True)
        start = 8
        for record in reader.records:
            end = stream.tell()
            if isinstance(record, Chunk):
                out.append((start, end))
            start = end
    return out


def test_salvage_counts_a_corrupt_chunk_per_topic_and_keeps_the_rest(tmp_path):
    with open_bag(tmp_path / 'bag', compression='none') as bag:
        write(bag, 0, 1000)
    path = tmp_path / 'bag' / 'bag_0.mcap'
    chunks = chunk_offsets(path)
    assert len(chunks) > 3
    data = bytearray(path.read_bytes())
    start, end = chunks[1]
    data[end - 40:end - 30] = b'\xff' * 10   # inside the second chunk's messages: CRC fails
    cut = chunks[-1][0] + (chunks[-1][1] - chunks[-1][0]) // 2
    broken = tmp_path / 'broken.mcap'
    broken.write_bytes(bytes(data[:cut]))   # and cut in the middle of the last chunk
    salvage = salvage_mcap(broken)
    assert not salvage.finished
    assert salvage.corrupt_chunks == 1
    lost = salvage.dropped_by_topic()
    assert sum(lost.values()) > 0 and set(lost) == set(TOPICS)
    assert salvage.tail_bytes == len(data[:cut]) - chunks[-1][0]
    kept = [m.data for m in salvage.messages]
    assert len(kept) + sum(lost.values()) < 1000
    assert kept[0] == cdr_string('m0')
    assert set(kept) < {cdr_string(f'm{i}') for i in range(1000)}

    result = recover_bag(broken)
    assert result.dropped_by_topic() == lost
    lines = '\n'.join(result.summary_lines())
    assert 'corrupt chunk' in lines and 'bytes cut off' in lines
    assert len(rosbags_payloads(result.bag)) == len(kept)


def test_recover_executable_prints_kept_and_dropped_per_topic(tmp_path, capsys):
    crashed = crashed_bag(tmp_path, 40)
    assert recover_tool.main([str(crashed)]) == 0
    out = capsys.readouterr().out
    assert 'bag_0.mcap: unfinished, rewritten, 40 messages' in out
    assert any(line.split() == ['/a', '20', '0'] for line in out.splitlines())
    assert recover_tool.main([str(crashed), '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['kept'] == {'/a': 20, '/b': 20} and report['dropped'] == {}
    assert recover_tool.main([str(tmp_path / 'missing')]) == 2
    assert 'no bag at' in capsys.readouterr().err


def test_report_reads_a_crashed_bag_with_a_warning_and_the_salvaged_count(tmp_path, capsys):
    crashed = tmp_path / 'crashed'
    crashed.mkdir()
    source = EXAMPLE_BAG / 'bag_0.mcap'
    chunks = chunk_offsets(source)
    cut = chunks[-1][0] + 100   # the last chunk cut by the crash, no summary, no metadata.yaml
    (crashed / 'crashed_0.mcap').write_bytes(source.read_bytes()[:cut])
    status = report_tool.main([str(crashed), '--json'])
    captured = capsys.readouterr()
    assert 'was not finished by its recorder' in captured.err
    assert f'ros2 run frogleg_ros recover {crashed}' in captured.err
    out = json.loads(captured.out)
    assert sum(out['salvaged']['messages'].values()) == BagReader(
        crashed, recover=True).message_count > 0
    assert status == 0
    assert report_tool.main([str(EXAMPLE_BAG), '--json']) == 0
    finished = json.loads(capsys.readouterr().out)
    # the example's moves end before the cut: scored as from the finished bag
    assert out['table2']['average_rms_um'] == finished['table2']['average_rms_um']


def test_a_file_killed_before_its_header_was_written_is_recovered_empty(tmp_path):
    crashed = crashed_bag(tmp_path, 1500, max_bag_duration_ns=NS)
    (crashed / 'bag_1.mcap').write_bytes(b'\x89MC')   # what a kill at its opening leaves
    with pytest.raises(BagError, match='cut short.*ros2 run frogleg_ros recover'):
        BagReader(crashed / 'bag_1.mcap')
    assert BagReader(crashed, recover=True).message_count == 1000
    result = recover_bag(crashed)
    assert result.kept_by_topic() == {'/a': 500, '/b': 500}
    assert result.tail_bytes == 3
    assert rosbags_payloads(crashed) == [f'm{i}' for i in range(1000)]


def test_a_split_bag_is_read_in_log_time_order_across_its_files_with_each_type(tmp_path):
    # /c starts in the second file at a time before the first file's last message
    with open_bag(tmp_path / 'bag', max_bag_duration_ns=10) as bag:
        bag.add_topic('/c', 'std_msgs/msg/Header')
        bag.write('/a', T0, cdr_string('z0'))
        bag.write('/b', T0 + 9, cdr_string('a9'))
        bag.write('/a', T0 + 10, cdr_string('b10'))     # 10 ns after the first: a new file
        bag.write('/c', T0 + 5, b'\0\1\0\0' + bytes(12))
    reader = BagReader(tmp_path / 'bag')
    assert len(reader.files) == 2
    assert [(m[0], m[1], m[2] - T0) for m in reader.messages()] == [
        ('/a', STRING, 0), ('/c', 'std_msgs/msg/Header', 5), ('/b', STRING, 9), ('/a', STRING, 10)]
    # a crashed bag's salvaged messages carry their type too
    crashed = crashed_bag(tmp_path / 'other', 4)
    assert [m[1] for m in BagReader(crashed, recover=True).messages()] == [STRING] * 4
    assert reader.definition(STRING) == message_definition(STRING)
    assert reader.definition(STRING).endswith('\nstring data\n')
    with pytest.raises(KeyError) as unknown:
        reader.definition('std_msgs/msg/Bool')
    assert unknown.value.args[0] == (f"no schema 'std_msgs/msg/Bool' in {tmp_path / 'bag'}; "
                                     "types: ['std_msgs/msg/Header', 'std_msgs/msg/String']")


def test_a_channel_without_schema_or_metadata_takes_them_from_metadata_yaml(tmp_path):
    with BagWriter(tmp_path / 'bag') as bag:
        bag.add_topic('/a', STRING, [qos_profile_dict(depth=7)])
        bag.write('/a', T0, cdr_string('x'))
    # the file rewritten by a writer that records neither a schema nor channel metadata
    path = tmp_path / 'bag' / 'bag_0.mcap'
    path.unlink()
    with path.open('wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2', library='another writer')
        channel = writer.register_channel(topic='/a', message_encoding='cdr', schema_id=0)
        writer.add_message(channel, log_time=T0, data=cdr_string('x'), publish_time=T0)
        writer.finish()
    reader = BagReader(tmp_path / 'bag')
    topic = reader.topics['/a']
    assert (topic.type, topic.message_count) == (STRING, 1)
    assert topic.offered_qos_profiles == [qos_profile_dict(depth=7)]
    assert topic.type_description_hash == type_description_hash(STRING)
    assert [m[:3] for m in reader.messages()] == [('/a', '', T0)]   # the file names no type
    # and a file read alone (no metadata.yaml) gives what its own channel and schema record
    with BagWriter(tmp_path / 'plain') as bag:
        bag.add_topic('/a', STRING, [qos_profile_dict(depth=7)])
    alone = BagReader(bag.mcap_path).topics['/a']
    assert (alone.type, alone.offered_qos_profiles, alone.type_description_hash) == (
        STRING, [qos_profile_dict(depth=7)], type_description_hash(STRING))


# --- reading: the refusals by their text, the fallbacks when a file or metadata.yaml lacks a
# field, the order of a bag's files


def hint(path: Path) -> str:
    """The recover command every refusal of an unfinished bag ends with (written out here, not
    taken from the reader, so a changed text is caught)."""
    return (f'Make it a finished bag with `ros2 run frogleg_ros recover {path}` (keeps every '
            'readable message and says what was lost)')


def refusal(path: Path, **kwargs) -> str:
    with pytest.raises(BagError) as refused:
        BagReader(path, **kwargs)
    return str(refused.value)


def finished_bag(path: Path, n: int = 4) -> Path:
    with open_bag(path) as bag:
        write(bag, 0, n)
    return path


def test_each_refusal_of_the_reader_says_what_is_wrong_and_what_to_do(tmp_path):
    missing = tmp_path / 'missing'
    assert refusal(missing) == (f'no bag at {missing}: pass a rosbag2 bag directory (with '
                                'metadata.yaml) or an .mcap file')
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'not an mcap file at all')
    assert refusal(junk) == (f'{junk} is not an MCAP file (bad magic): pass a rosbag2 MCAP '
                             'bag; convert sqlite3 bags with `ros2 bag convert`')
    empty = tmp_path / 'empty'
    empty.mkdir()
    assert refusal(empty) == (f'{empty} holds neither metadata.yaml nor .mcap files: it is not '
                              'a rosbag2 MCAP bag')
    crashed = crashed_bag(tmp_path, 4)   # never split: no metadata.yaml yet
    assert refusal(crashed) == (f'{crashed} has no metadata.yaml: its recorder did not finish '
                                f'(crash?). {hint(crashed)}')

    bag = finished_bag(tmp_path / 'other')
    meta = bag / 'metadata.yaml'
    original = meta.read_text()
    meta.write_text('other_tool: 1\n')
    assert refusal(bag) == (
        f"{meta} is not rosbag2 metadata (KeyError('rosbag2_bagfile_information')): repair it "
        'with `ros2 bag reindex` or pass the .mcap file itself')
    meta.write_text(yaml.safe_dump({'rosbag2_bagfile_information': {
        'storage_identifier': 'sqlite3', 'relative_file_paths': ['other_0.db3']}}))
    assert refusal(bag) == (f"{bag} is a 'sqlite3' bag: only MCAP is supported; convert it "
                            'with `ros2 bag convert`')
    meta.write_text(original)
    (bag / 'other_0.mcap').rename(tmp_path / 'away.mcap')
    assert refusal(bag) == (f"{meta} lists 'other_0.mcap', which is missing: restore the file "
                            'or run `ros2 bag reindex`')
    # a listed file its writer never closed: the hint names the bag, not the file
    shutil.copy(crashed / 'bag_0.mcap', bag / 'other_0.mcap')
    assert refusal(bag) == (
        f'{bag / "other_0.mcap"} is not a finished MCAP file (no footer): its writer did not '
        f'close it (crash or kill -9). {hint(bag)}')


def test_a_file_of_only_its_opening_magic_is_unfinished_and_one_of_both_magics_corrupt(
        tmp_path):
    # what a kill right after the writer opened the file leaves: 8 bytes, the magic
    opened = tmp_path / 'opened.mcap'
    opened.write_bytes(b'\x89MCAP0\r\n')
    assert refusal(opened) == (f'{opened} is not a finished MCAP file (no footer): its writer '
                               f'did not close it (crash or kill -9). {hint(opened)}')
    assert BagReader(opened, recover=True).message_count == 0
    # the magic at both ends and nothing between: it claims to be finished, has no footer
    both = tmp_path / 'both.mcap'
    both.write_bytes(b'\x89MCAP0\r\n' * 2)
    assert refusal(both).startswith(f'{both}: corrupt MCAP summary (')
    assert refusal(both).endswith(f'). {hint(both)}')


def test_a_file_that_cannot_be_read_and_a_chunk_that_cannot_be_decoded_are_refused(
        tmp_path, monkeypatch):
    crashed = crashed_bag(tmp_path, 4)
    dangling = crashed / 'bag_1.mcap'
    dangling.symlink_to(tmp_path / 'gone.mcap')   # listed by glob, nothing behind it
    assert refusal(crashed, recover=True) == (
        f'cannot read {dangling}: No such file or directory')
    dangling.unlink()

    # the unfinished file removed while it is being salvaged (another process recovering it)
    real_salvage = bag_reader.salvage_mcap

    def salvage_after_removal(path):
        Path(path).rename(tmp_path / 'moved.mcap')
        return real_salvage(path)

    monkeypatch.setattr(bag_reader, 'salvage_mcap', salvage_after_removal)
    assert refusal(crashed, recover=True) == (
        f'cannot read {crashed / "bag_0.mcap"}: No such file or directory')
    monkeypatch.undo()

    # a finished file (summary intact) whose second chunk is overwritten: found while reading
    with open_bag(tmp_path / 'finished', compression='none') as bag:
        write(bag, 0, 1000)
    path = bag.mcap_path
    start, _ = chunk_offsets(path)[1]
    data = bytearray(path.read_bytes())
    data[start + 100:start + 110] = b'\xff' * 10
    path.write_bytes(bytes(data))
    reader = BagReader(tmp_path / 'finished')
    with pytest.raises(BagError) as corrupt:
        list(reader.messages())
    why, _, what_to_do = str(corrupt.value).partition(') in a finished file: ')
    assert why.startswith(f'{path}: corrupt data (') and what_to_do == (
        'a chunk was damaged after it was written; restore the file from a copy '
        '(`ros2 run frogleg_ros recover` keeps finished files as they are)')
    # as it says: recover finds the file finished (its summary is intact) and leaves it
    assert [f.was_finished for f in recover_bag(tmp_path / 'finished').files] == [True]
    assert path.read_bytes() == bytes(data)


def test_a_file_without_statistics_counts_its_messages_per_topic(tmp_path):
    path = tmp_path / 'plain.mcap'
    with path.open('wb') as stream:
        writer = Writer(stream, use_statistics=False)
        writer.start(profile='ros2', library='another writer')
        schema = writer.register_schema(STRING, 'ros2msg', message_definition(STRING).encode())
        channels = [writer.register_channel(topic, 'cdr', schema) for topic in TOPICS]
        for i in range(5):   # /a gets 3, /b 2
            writer.add_message(channels[i % 2], log_time=T0 + i, data=cdr_string(f'm{i}'),
                               publish_time=T0 + i)
        writer.finish()
    with path.open('rb') as stream:
        assert make_reader(stream).get_summary().statistics is None
    reader = BagReader(path)
    assert {t.name: t.message_count for t in reader.topics.values()} == {'/a': 3, '/b': 2}
    assert reader.message_count == 5
    assert [m[3] for m in reader.messages()] == [cdr_string(f'm{i}') for i in range(5)]


def schemaless_file(path: Path, finish: bool = True) -> Path:
    """One message on /a, a channel with neither schema nor metadata (another writer)."""
    with path.open('wb') as stream:
        writer = Writer(stream, use_chunking=False)
        writer.start(profile='ros2', library='another writer')
        channel = writer.register_channel(topic='/a', message_encoding='cdr', schema_id=0)
        writer.add_message(channel, log_time=T0, data=cdr_string('x'), publish_time=T0)
        writer.finish()
    if not finish:   # cut before its closing magic
        path.write_bytes(path.read_bytes()[:-8])
    return path


def test_a_file_read_alone_whose_channel_records_nothing_has_empty_type_qos_and_hash(tmp_path):
    reader = BagReader(schemaless_file(tmp_path / 'plain.mcap'))
    assert reader.metadata is None   # a bare file has no metadata.yaml
    topic = reader.topics['/a']
    assert (topic.type, topic.offered_qos_profiles, topic.type_description_hash,
            topic.serialization_format, topic.message_count) == ('', [], '', 'cdr', 1)
    # the same file unfinished, salvaged: its message has no type either
    cut = BagReader(schemaless_file(tmp_path / 'cut.mcap', finish=False), recover=True)
    assert [s.path for s in cut.salvaged] == [tmp_path / 'cut.mcap']
    assert list(cut.messages()) == [('/a', '', T0, cdr_string('x'))]


def test_metadata_yaml_without_storage_name_type_hash_or_topic_metadata_is_still_read(tmp_path):
    bag = finished_bag(tmp_path / 'bag')
    schemaless_file(bag / 'bag_0.mcap')   # rewritten by another writer
    meta = bag / 'metadata.yaml'
    info = yaml.safe_load(meta.read_text())
    body = info['rosbag2_bagfile_information']
    del body['storage_identifier']   # rosbag2 wrote none before it had several storages
    for entry in body['topics_with_message_count']:
        del entry['topic_metadata']['type_description_hash']   # before metadata version 8
    body['topics_with_message_count'].append({'message_count': 0})   # an entry naming nothing
    meta.write_text(yaml.safe_dump(info))
    reader = BagReader(bag)
    topic = reader.topics['/a']
    assert (topic.type, topic.offered_qos_profiles, topic.type_description_hash,
            topic.message_count) == (STRING, [qos_profile_dict()], '', 1)


def test_a_channel_whose_qos_is_malformed_is_refused_with_the_file_and_topic(tmp_path):
    bad = '- history: keep_last\n'
    with pytest.raises(ValueError) as why:
        normalize_qos_profiles(bad)
    path = tmp_path / 'bad_qos.mcap'
    with path.open('wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2', library='another writer')
        writer.register_channel(topic='/a', message_encoding='cdr', schema_id=0,
                                metadata={'offered_qos_profiles': bad})
        writer.finish()
    assert refusal(path) == f'{path}: topic /a: {why.value}'


def split_bag(path: Path, n_files: int) -> Path:
    """A bag split into n_files files, one message each (10 ns apart, the duration limit)."""
    with BagWriter(path, max_bag_duration_ns=10) as bag:
        bag.add_topic(TOPICS[0], STRING)
        for i in range(n_files):
            bag.write(TOPICS[0], T0 + 10 * i, cdr_string(f'm{i}'))
    return path


def test_a_bags_files_are_in_split_order_not_name_order(tmp_path):
    # names with '_' in the bag's name and split indices of two digits: name order differs
    bag = split_bag(tmp_path / 'test_run', 12)
    names = [f'test_run_{i}.mcap' for i in range(12)]
    assert sorted(names) != names
    assert [f.name for f in BagReader(bag).files] == names

    # metadata.yaml listing only the first 8 (the recorder stopped before it listed the rest)
    meta = bag / 'metadata.yaml'
    original = meta.read_text()
    info = yaml.safe_load(original)
    info['rosbag2_bagfile_information']['relative_file_paths'] = names[:8]
    meta.write_text(yaml.safe_dump(info))
    assert refusal(bag) == (
        f"{bag}: metadata.yaml does not list {names[8:]}, the file(s) its recorder was writing "
        f'when it stopped (crash?). {hint(bag)}')
    assert [f.name for f in BagReader(bag, recover=True).files] == names

    # without metadata.yaml: the files of the directory, a name without index first
    meta.unlink()
    shutil.copy(bag / names[0], bag / 'a.mcap')
    files = [f.name for f in BagReader(bag, recover=True).files]
    assert files == ['a.mcap'] + names
    assert file_order(Path('a.mcap')) < file_order(Path('test_run_0.mcap'))


# ---------------------------------------------------------------------- what recovery writes
def test_the_summary_names_each_file_then_each_topic_kept_and_dropped():
    from frogleg_ros.bag.recovery import FileRecovery, Recovery
    files = [FileRecovery(Path('in/b_0.mcap'), Path('out/b_0.mcap'), True, {'/a': 3}),
             FileRecovery(Path('in/b_1.mcap'), Path('out/b_1.mcap'), False, {'/a': 2, '/b': 1},
                          {'/b': 4}, tail_bytes=17, corrupt_chunks=2),
             FileRecovery(Path('in/b_2.mcap'), Path('out/b_2.mcap'), False, {'/b': 5})]
    assert Recovery(Path('out'), files, {}).summary_lines() == [
        'b_0.mcap: finished, kept as it is, 3 messages',
        'b_1.mcap: unfinished, rewritten, 3 messages (from b_1.mcap; 17 bytes cut off at its '
        'end were unreadable; 2 corrupt chunk(s))',
        'b_2.mcap: unfinished, rewritten, 5 messages (from b_2.mcap)',
        'topic      kept   dropped',
        '/a            5         0',
        '/b            6         4',
        'total        11         4',
        'plus 17 unreadable bytes at the end of the unfinished file(s): the records the crash '
        'cut off (their messages cannot be counted)']
    lost = Recovery(Path('out'), [FileRecovery(Path('x.mcap'), Path('y.mcap'), False, {},
                                               {'/long_topic': 2})], {})
    assert lost.summary_lines()[1:] == ['topic            kept   dropped',
                                        '/long_topic         0         2',
                                        'total               0         2']


def test_a_rewritten_file_is_a_zstd_ros2_file_with_the_bags_metadata_and_every_stamp(tmp_path):
    crashed = crashed_bag(tmp_path, 40)
    before = [(m.log_time, m.publish_time, m.sequence)
              for m in salvage_mcap(crashed / 'bag_0.mcap').messages]
    result = recover_bag(crashed)
    path = crashed / 'bag_0.mcap'
    with path.open('rb') as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        after = [(m.log_time, m.publish_time, m.sequence) for _, _, m in reader.iter_messages()]
        (meta,) = list(reader.iter_metadata())
    assert header.profile == 'ros2' and header.library == bag_writer._LIBRARY
    assert after == before and len(after) == 40
    assert meta.name == 'rosbag2'
    assert yaml.safe_load(meta.metadata['serialized_metadata']) == result.metadata
    with path.open('rb') as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    assert chunks and {c.compression for c in chunks} == {'zstd'}


def test_a_rewritten_channel_without_schema_keeps_schema_id_0(tmp_path):
    bag = tmp_path / 'bag'
    bag.mkdir()
    schemaless_file(bag / 'bag_0.mcap', finish=False)
    recover_bag(bag)
    with (bag / 'bag_0.mcap').open('rb') as stream:
        summary = make_reader(stream).get_summary()
    assert [c.schema_id for c in summary.channels.values()] == [0] and not summary.schemas


def test_recovery_keeps_the_custom_data_and_the_listed_order_of_metadata_yaml(tmp_path):
    bag = tmp_path / 'bag'
    with BagWriter(bag, max_bag_duration_ns=NS, custom_data={'robot': 'frog 7'}) as writer:
        for topic in TOPICS:
            writer.add_topic(topic, STRING, [qos_profile_dict()])
        write(writer, 0, 1500)
    (bag / 'bag_1.mcap').write_bytes((bag / 'bag_1.mcap').read_bytes()[:-8])   # unfinished
    result = recover_bag(bag)
    assert result.metadata['custom_data'] == {'robot': 'frog 7'}
    assert BagReader(bag).metadata['custom_data'] == {'robot': 'frog 7'}
    assert [f.was_finished for f in result.files] == [True, False]


def test_recovery_without_metadata_yaml_takes_the_files_in_split_order(tmp_path):
    bag = split_bag(tmp_path / 'test_run', 12)
    (bag / 'metadata.yaml').unlink()
    result = recover_bag(bag)
    assert [f.path.name for f in result.files] == [f'test_run_{i}.mcap' for i in range(12)]
    assert result.metadata['custom_data'] is None


def test_a_file_ending_in_magic_that_is_no_mcap_is_salvaged_not_taken_as_finished(tmp_path):
    bag = tmp_path / 'bag'
    bag.mkdir()
    magic = b'\x89MCAP0\r\n'
    (bag / 'bag_0.mcap').write_bytes(magic + b'\x00' * 40 + magic)
    result = recover_bag(bag)
    assert [f.was_finished for f in result.files] == [False]
    assert result.kept_by_topic() == {}


def test_recovery_elsewhere_copies_the_finished_files_and_counts_each_topic_over_files(tmp_path):
    crashed = crashed_bag(tmp_path, 2300, 100, max_bag_duration_ns=NS)
    out = tmp_path / 'a' / 'b' / 'out'                     # its parents made too
    result = recover_bag(crashed, out)
    assert result.bag == out and [f.source for f in result.files] == [
        crashed / 'bag_0.mcap', crashed / 'bag_1.mcap', crashed / 'bag_2.mcap']
    assert (out / 'out_0.mcap').read_bytes() == (crashed / 'bag_0.mcap').read_bytes()
    assert not list(crashed.glob(f'*{UNFINISHED_SUFFIX}'))   # the source is left as it was
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in result.metadata['topics_with_message_count']}
    assert counts == {'/a': 1150, '/b': 1150}
    last = result.metadata['files'][2]
    assert last['message_count'] == 300
    assert last['starting_time']['nanoseconds_since_epoch'] == T0 + 2000 * 1_000_000
    assert last['duration']['nanoseconds'] == 299 * 1_000_000
    assert rosbags_payloads(out) == [f'm{i}' for i in range(2300)]
    assert result.files[2].stop == salvage_mcap(crashed / 'bag_2.mcap').stop


def test_recovery_into_the_bag_itself_or_an_empty_directory_and_never_over_anything(tmp_path):
    crashed = crashed_bag(tmp_path, 40)
    result = recover_bag(crashed, crashed)                 # the same as in place
    assert result.bag == crashed and (crashed / f'bag_0.mcap{UNFINISHED_SUFFIX}').is_file()
    (tmp_path / 'empty').mkdir()
    assert recover_bag(crashed, tmp_path / 'empty').kept_by_topic() == {'/a': 20, '/b': 20}
    (tmp_path / 'file').write_text('x')
    for taken in (tmp_path / 'file', tmp_path / 'empty'):
        with pytest.raises(BagError, match=f'^{taken} exists and is not an empty directory: '
                           r'choose another output directory \(bags are never overwritten\)$'):
            recover_bag(crashed, taken)
    (tmp_path / 'nothing').mkdir()
    with pytest.raises(BagError, match=f'^{tmp_path / "nothing"} holds no .mcap file: nothing '
                       'to recover$'):
        recover_bag(tmp_path / 'nothing')


def test_an_empty_rewritten_file_is_listed_with_no_messages_from_time_0(tmp_path):
    crashed = crashed_bag(tmp_path, 1500, max_bag_duration_ns=NS)
    (crashed / 'bag_1.mcap').write_bytes(b'\x89MC')
    result = recover_bag(crashed)
    assert result.metadata['files'][1] == {
        'path': 'bag_1.mcap', 'starting_time': {'nanoseconds_since_epoch': 0},
        'duration': {'nanoseconds': 0}, 'message_count': 0}


def test_a_finished_file_counts_a_channel_without_messages_as_none_kept(tmp_path):
    bag = tmp_path / 'bag'
    bag.mkdir()
    with (bag / 'other.mcap').open('wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2', library='another writer')
        schema = writer.register_schema(STRING, 'ros2msg', message_definition(STRING).encode())
        a, _ = (writer.register_channel(topic, 'cdr', schema) for topic in TOPICS)
        writer.add_message(a, log_time=T0, data=cdr_string('x'), publish_time=T0)
        writer.finish()
    result = recover_bag(bag)
    assert result.files[0].was_finished and result.files[0].source == bag / 'other.mcap'
    assert result.kept_by_topic() == {'/a': 1, '/b': 0}
