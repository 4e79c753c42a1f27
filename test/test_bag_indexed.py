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

"""Reading topics through the message indexes (``BagReader.messages_by_topic``) gives what the
``mcap`` reader gives, in its order, or refuses a damaged file as it does."""

from __future__ import annotations

from pathlib import Path
import random
import shutil

from mcap.reader import make_reader
from mcap.writer import IndexType, Writer
import numpy as np
import pytest

from frogleg_ros.bag import BagError, BagReader, BagWriter
from frogleg_ros.bag.indexed import indexed_messages

POSE, IMU, JS = '/blade_pose', '/blade_imu', '/joint_states'
T0 = 1_765_800_000 * 10**9      # ns, a log time of these days: beyond a float's integers
TYPES = {POSE: 'geometry_msgs/msg/PoseStamped', IMU: 'sensor_msgs/msg/Imu',
         JS: 'sensor_msgs/msg/JointState'}
N = 400


def payload(rng: random.Random, topic: str, i: int) -> bytes:
    """CDR-like bytes whose length varies by topic and message, tagged with both."""
    body = f'{topic}:{i}:'.encode() + bytes(rng.randrange(256) for _ in range(rng.randrange(40)))
    return b'\x00\x01\x00\x00' + body


def records(seed: int) -> list[tuple[str, int, bytes]]:
    """Three topics whose log times go back now and then and repeat, within a topic and
    across topics: an order only log time plus position in the file decides."""
    rng = random.Random(seed)
    out = []
    for i in range(N):
        for topic in (POSE, IMU, JS):
            t = T0 + 10 * i + rng.choice((0, 0, 0, 3, -25, 10))
            out.append((topic, t, payload(rng, topic, i)))
        if i % 50 == 7:
            out.append((POSE, T0 + 10 * i, payload(rng, POSE, -i)))   # a tie in the topic
    return out


def write(path: Path, recs, **kwargs) -> Path:
    with BagWriter(path, **kwargs) as bag:
        for topic, type_name in TYPES.items():
            bag.add_topic(topic, type_name)
        for topic, t, data in recs:
            bag.write(topic, t, data)
    return path


def by_topic_the_slow_way(reader: BagReader, topics) -> dict[str, tuple[list[int], list]]:
    out: dict[str, tuple[list[int], list]] = {}
    for topic, _, log_time, data in reader.messages(topics):
        times, datas = out.setdefault(topic, ([], []))
        times.append(log_time)
        datas.append(data)
    return out


def assert_same(fast, slow) -> None:
    assert set(fast) == set(slow)
    for topic, (times, datas) in slow.items():
        assert fast[topic][0].dtype == np.int64
        assert fast[topic][0].tolist() == times, topic
        assert fast[topic][1] == datas, topic


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
@pytest.mark.parametrize('chunk_size', [300, 4096, 10**7])
def test_messages_by_topic_is_the_mcap_readers_order(tmp_path, compression, chunk_size):
    recs = records(chunk_size)
    path = write(tmp_path / 'bag', recs, compression=compression, chunk_size=chunk_size)
    reader = BagReader(path)
    for topics in ([POSE], [POSE, IMU], [POSE, IMU, JS, '/not_recorded']):
        assert_same(reader.messages_by_topic(topics), by_topic_the_slow_way(reader, topics))
    # the indexes read it (not the slow way), and give what mcap's own reader gives
    with (path / 'bag_0.mcap').open('rb') as stream:
        summary = make_reader(stream).get_summary()
        topic_of = {cid: c.topic for cid, c in summary.channels.items()}
        direct = indexed_messages(stream, summary, topic_of)
    assert direct is not None
    assert_same(direct, by_topic_the_slow_way(reader, list(TYPES)))
    with (path / 'bag_0.mcap').open('rb') as stream:
        own = [(c.topic, m.log_time, m.data) for _, c, m in
               make_reader(stream).iter_messages(topics=[IMU], log_time_order=True)]
    times, datas = reader.messages_by_topic([IMU])[IMU]
    assert list(zip([IMU] * len(datas), times.tolist(), datas)) == own
    assert len(own) == N


def test_a_split_bag_joins_its_files_in_log_time_order(tmp_path):
    path = write(tmp_path / 'bag', records(1), chunk_size=2000, max_bag_size=6000)
    reader = BagReader(path)
    assert len(reader.files) > 2
    topics = [POSE, IMU, JS]
    assert_same(reader.messages_by_topic(topics), by_topic_the_slow_way(reader, topics))


def test_a_crashed_bag_read_with_recover_gives_what_messages_gives(tmp_path):
    # what kill -9 leaves: the files as they are on disk while the writer is still open
    with BagWriter(tmp_path / 'bag', chunk_size=2000) as bag:
        for topic, type_name in TYPES.items():
            bag.add_topic(topic, type_name)
        for topic, t, data in records(2)[:900]:
            bag.write(topic, t, data)
        bag.flush()
        shutil.copytree(bag.path, tmp_path / 'crashed')
    reader = BagReader(tmp_path / 'crashed', recover=True)
    assert reader.salvaged
    topics = [POSE, JS]
    fast = reader.messages_by_topic(topics)
    assert_same(fast, by_topic_the_slow_way(reader, topics))
    assert len(fast[POSE][1]) > 250


def test_a_topic_without_messages_is_empty_on_either_path(tmp_path):
    with BagWriter(tmp_path / 'bag', chunk_size=2000) as bag:
        for topic, type_name in TYPES.items():
            bag.add_topic(topic, type_name)
        for topic, t, data in records(6)[:300]:
            if topic != JS:
                bag.write(topic, t, data)
        bag.flush()
        shutil.copytree(bag.path, tmp_path / 'crashed')
    for reader in (BagReader(tmp_path / 'bag'), BagReader(tmp_path / 'crashed', recover=True)):
        times, datas = reader.messages_by_topic([JS, POSE])[JS]
        assert times.dtype == np.int64 and times.size == 0 and datas == []


def plain_mcap(path: Path, sent: dict[str, list[tuple[int, bytes]]], channels_per_topic=1,
               **writer_options) -> Path:
    """An MCAP file written by mcap's own writer: each topic's (log time, data) in turn, on
    ``channels_per_topic`` channels each (taking turns)."""
    with path.open('wb') as stream:
        writer = Writer(stream, chunk_size=500, **writer_options)
        writer.start(profile='ros2', library='test')
        schema = writer.register_schema('geometry_msgs/msg/PoseStamped', 'ros2msg', b'')
        ids = {topic: [writer.register_channel(topic, 'cdr', schema)
                       for _ in range(channels_per_topic)] for topic in sent}
        for topic, messages in sent.items():
            for i, (t, data) in enumerate(messages):
                writer.add_message(ids[topic][i % channels_per_topic], t, data, t)
        writer.finish()
    return path


def direct(path: Path):
    """What indexed_messages gives for every channel of the file."""
    with path.open('rb') as stream:
        summary = make_reader(stream).get_summary()
        return indexed_messages(stream, summary,
                                {cid: c.topic for cid, c in summary.channels.items()})


@pytest.mark.parametrize('options', [{'index_types': IndexType.CHUNK},
                                     {'use_statistics': False}],
                         ids=['no message indexes', 'no statistics'])
def test_a_file_the_indexes_cannot_account_for_is_read_the_slow_way(tmp_path, options):
    rng = random.Random(3)
    sent = [(T0 + 7 * i, payload(rng, POSE, i)) for i in range(200)]
    path = plain_mcap(tmp_path / 'plain.mcap', {POSE: sent}, **options)
    assert direct(path) is None
    times, datas = BagReader(path).messages_by_topic([POSE])[POSE]
    assert list(zip(times.tolist(), datas)) == sent


def test_one_topic_on_two_channels_is_one_log_time_order(tmp_path):
    rng = random.Random(5)
    # equal times on both channels, and times going back: the order is time, then position
    sent = [(T0 + (i // 3) * 5 - (20 if i % 17 == 0 else 0), payload(rng, POSE, i))
            for i in range(300)]
    path = plain_mcap(tmp_path / 'two.mcap', {POSE: sent, IMU: sent[:10]},
                      channels_per_topic=2)
    found = direct(path)
    assert found is not None
    with path.open('rb') as stream:
        own = [(m.log_time, m.data) for _, _, m in
               make_reader(stream).iter_messages(topics=[POSE], log_time_order=True)]
    assert list(zip(found[POSE][0].tolist(), found[POSE][1])) == own
    assert own != sent and sorted(own, key=lambda m: m[0]) == own


def test_an_empty_message_at_a_chunks_end_and_a_topic_without_messages(tmp_path):
    sent = {POSE: [(T0 + i, b'\x00\x01\x00\x00' + bytes(i)) for i in range(40)] + [(T0 + 99, b'')]}
    path = plain_mcap(tmp_path / 'empty.mcap', sent)
    found = direct(path)
    assert found is not None
    assert found[POSE][1][-1] == b'' and list(zip(found[POSE][0].tolist(), found[POSE][1])) \
        == sent[POSE]
    bag = write(tmp_path / 'bag', [(IMU, T0, b'\x00\x01\x00\x00')])   # POSE and JS: none
    with (bag / 'bag_0.mcap').open('rb') as stream:
        summary = make_reader(stream).get_summary()
        ids = {c.topic: cid for cid, c in summary.channels.items()}
        got = indexed_messages(stream, summary, {ids[POSE]: POSE, ids[IMU]: IMU})
    assert got is not None
    assert got[POSE][0].dtype == np.int64 and got[POSE][0].tolist() == [] and got[POSE][1] == []
    assert got[IMU][0].tolist() == [T0]


def damage(path: Path, channel_topic: str, what: str) -> int:
    """Break one thing of the first chunk with ``channel_topic`` in an uncompressed file, in
    place; returns that chunk's uncompressed size."""
    mcap = path / 'bag_0.mcap'
    with mcap.open('rb') as stream:
        summary = make_reader(stream).get_summary()
    ids = {c.topic: cid for cid, c in summary.channels.items()}
    chunk = min((c for c in summary.chunk_indexes if ids[channel_topic] in
                 c.message_index_offsets), key=lambda c: c.chunk_start_offset)
    data = bytearray(mcap.read_bytes())
    index_at = chunk.message_index_offsets[ids[channel_topic]]
    first_offset = index_at + 15 + 8       # the first entry's record offset
    first_record = int.from_bytes(data[first_offset:first_offset + 8], 'little')
    # Chunk content: start, end, size (u64 each), crc u32, compression (u32 length + ''),
    # records (u64 length, then the records)
    record = chunk.chunk_start_offset + 9 + 8 * 3 + 4 + 4 + 8 + first_record
    size = chunk.uncompressed_size
    if what == 'chunk':
        data[chunk.chunk_start_offset] = 0x05
    elif what == 'index':
        data[index_at] = 0x05
    elif what == 'index channel':
        data[index_at + 9] ^= 0x7F
    elif what == 'index entries':     # 15 bytes of entries, and the record's length to match
        data[index_at + 1:index_at + 9] = (6 + 15).to_bytes(8, 'little')
        data[index_at + 11:index_at + 15] = (15).to_bytes(4, 'little')
    elif what == 'opcode':
        data[record] = 0x03
    elif what == 'channel':
        data[record + 9] ^= 0x7F
    elif what == 'log time':
        data[record + 15] ^= 0x01
    elif what == 'offset far':
        data[first_offset:first_offset + 8] = (10**6).to_bytes(8, 'little')
    elif what == 'offset near the end':     # the second entry: the refusal names it
        data[first_offset + 16:first_offset + 24] = (size - 10).to_bytes(8, 'little')
    elif what == 'index past the end':
        data[index_at + 1:index_at + 9] = (6 + 16 * 10**6).to_bytes(8, 'little')
        data[index_at + 11:index_at + 15] = (16 * 10**6).to_bytes(4, 'little')
    elif what == 'length too long':
        data[record + 1:record + 9] = (size - first_record).to_bytes(8, 'little')
    elif what == 'length too short':
        data[record + 1:record + 9] = (21).to_bytes(8, 'little')
    elif what == 'length huge':
        data[record + 1:record + 9] = (2**64 - 3).to_bytes(8, 'little')
    mcap.write_bytes(bytes(data))
    return size


NO_MESSAGE = (r'the chunk at offset \d+ has no message of channel \d+ at \d+, where its '
              'index points')


@pytest.mark.parametrize('what, why', [
    ('chunk', r'no chunk record at offset \d+'),
    ('index', r'no message index record at offset \d+'),
    ('index channel', r'the message index at offset \d+ is not channel \d+\'s or is malformed'),
    ('index entries', r'the message index at offset \d+ is not channel \d+\'s or is malformed'),
    ('index past the end', r'the message index at offset \d+ is cut short'),
    ('opcode', NO_MESSAGE), ('channel', NO_MESSAGE), ('log time', NO_MESSAGE),
    ('offset far', NO_MESSAGE), ('offset near the end', NO_MESSAGE.replace(r'at \d+', 'at S')),
    ('length too long', NO_MESSAGE), ('length too short', NO_MESSAGE),
    ('length huge', NO_MESSAGE)])
def test_a_damaged_finished_file_is_refused_with_what_to_do(tmp_path, what, why):
    path = write(tmp_path / 'bag', records(4), compression='none', chunk_size=3000)
    assert len(BagReader(path).messages_by_topic([IMU])[IMU][1]) == N
    size = damage(path, IMU, what)
    why = why.replace('at S', f'at {size - 10}')
    with pytest.raises(BagError, match=rf'bag_0\.mcap: corrupt data \({why}\) in a finished '
                                       'file: a chunk was damaged after it was written; '
                                       r'restore the file from a copy \(`ros2 run frogleg_ros '
                                       r'recover` keeps finished files as they are\)$'):
        BagReader(path).messages_by_topic([IMU])
    # where the chunk's records still frame (only IMU's index or a log time was changed),
    # the other topic reads as mcap's reader reads it
    if what.startswith(('index', 'offset', 'log time')):
        assert_same(BagReader(path).messages_by_topic([POSE]),
                    by_topic_the_slow_way(BagReader(path), [POSE]))
