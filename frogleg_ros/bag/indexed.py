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

"""Reading chosen channels of a finished MCAP file through its message indexes.

``mcap``'s ``iter_messages`` takes every record of every chunk through Python. Here that is
about 10 us a message, whatever topics are asked for: the 737,000 messages the report
takes from a run's bag took 7.2 s (``benchmarks/bench_bag_read``). A finished file also
holds, after each chunk, one Message Index record per channel: the log time and the offset in
the uncompressed chunk of each of that channel's messages (MCAP specification, "Message
Index"). :func:`indexed_messages` reads those indexes and decompresses
each chunk once, with ``mcap``'s own chunk record and decompression. It then cuts every wanted
message's data out by its offset, checking all the record heads at once with numpy. No record
is parsed one by one.

The messages, and their order, are those of ``iter_messages(topics, log_time_order=True)``:
by log time, then by position in the file, as ``mcap``'s ordering breaks ties. A file whose
indexes do not account for every message its statistics count (or that has no statistics)
gives None: the caller reads it the slow way.
"""

from __future__ import annotations

from io import BytesIO
import struct
from typing import BinaryIO, Mapping

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Chunk
from mcap.stream_reader import get_chunk_data_stream
import numpy as np

__all__ = ['indexed_messages']

#: Every record starts with its opcode (1 byte) and its content's length (uint64).
_RECORD_HEAD = 9
#: A message's content before its data: channel id u16, sequence u32, log time and publish
#: time u64.
_MESSAGE_HEAD = 2 + 4 + 8 + 8
#: A Message Index record's head: opcode, length, channel id, byte length of its entries.
_INDEX_HEAD = struct.Struct('<BQHI')
#: A Message Index entry: log time, offset of the message's record in the uncompressed chunk.
_INDEX_ENTRY = np.dtype([('log_time', '<u8'), ('offset', '<u8')])


def indexed_messages(stream: BinaryIO, summary, topic_of: Mapping[int, str],
                     ) -> dict[str, tuple[np.ndarray, list[bytes]]] | None:
    """The messages of the channels ``topic_of`` names in the finished MCAP file ``stream``.

    :param summary: the file's ``mcap`` summary (``make_reader(stream).get_summary()``).
    :param topic_of: channel id -> topic; the channels of one topic are read as one.
    :returns: topic -> (log times [ns], data), in ``mcap``'s log-time order (a topic without
        messages: empty), or None if the file has no statistics or its message indexes miss
        a message the statistics count.
    :raises ValueError: if a chunk, an index or a message record is not what the index says
        (a damaged file); the text names the record's offset.
    """
    if summary.statistics is None:
        return None
    counts = summary.statistics.channel_message_counts
    counted = dict.fromkeys(topic_of, 0)
    pieces: dict[str, list[tuple[int, np.ndarray, np.ndarray, list[bytes]]]] = {
        topic: [] for topic in topic_of.values()}
    for chunk_index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        wanted = [cid for cid in topic_of if cid in chunk_index.message_index_offsets]
        if not wanted:
            continue
        data = _chunk_data(stream, chunk_index)
        for cid in wanted:
            times, records = _message_index(stream, chunk_index.message_index_offsets[cid], cid)
            counted[cid] += times.size
            pieces[topic_of[cid]].append((chunk_index.chunk_start_offset, times, records,
                                          _cut(data, records, times, cid, chunk_index)))
    if any(counts.get(cid, 0) != n for cid, n in counted.items()):
        return None    # indexes that do not cover every message: not for this reader
    return {topic: _in_order(p) for topic, p in pieces.items()}


def _in_order(pieces) -> tuple[np.ndarray, list[bytes]]:
    """Pieces of a topic (one per chunk and channel) as one, ordered as mcap orders messages:
    by log time, then by the chunk's offset, then by the record's offset in the chunk."""
    if not pieces:
        return np.zeros(0, dtype=np.int64), []
    times = np.concatenate([p[1] for p in pieces])
    chunks = np.repeat([p[0] for p in pieces], [p[1].size for p in pieces])
    records = np.concatenate([p[2] for p in pieces])
    data = [d for p in pieces for d in p[3]]
    order = np.lexsort((records, chunks, times))
    return times[order], [data[i] for i in order.tolist()]


def _chunk_data(stream: BinaryIO, chunk_index) -> bytes:
    """The uncompressed records of the chunk ``chunk_index`` points at."""
    stream.seek(chunk_index.chunk_start_offset)
    raw = stream.read(chunk_index.chunk_length)
    if raw[:1] != bytes([Opcode.CHUNK]):
        raise ValueError(f'no chunk record at offset {chunk_index.chunk_start_offset}')
    chunk = Chunk.read(ReadDataStream(BytesIO(raw[_RECORD_HEAD:])))
    records, size = get_chunk_data_stream(chunk)
    return records.read(size)


def _message_index(stream: BinaryIO, offset: int, channel_id: int,
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Log times and record offsets of the Message Index record at file ``offset``."""
    stream.seek(offset)
    head = stream.read(_INDEX_HEAD.size)
    if head[:1] != bytes([Opcode.MESSAGE_INDEX]):
        raise ValueError(f'no message index record at offset {offset}')
    _, length, cid, size = _INDEX_HEAD.unpack(head)
    if cid != channel_id or size % _INDEX_ENTRY.itemsize or length != size + 6:
        raise ValueError(f'the message index at offset {offset} is not channel '
                         f'{channel_id}\'s or is malformed')
    body = stream.read(size)
    if len(body) != size:
        raise ValueError(f'the message index at offset {offset} is cut short')
    entries = np.frombuffer(body, dtype=_INDEX_ENTRY)
    return entries['log_time'].astype(np.int64), entries['offset'].astype(np.int64)


def _cut(data: bytes, records: np.ndarray, times: np.ndarray, channel_id: int,
         chunk_index) -> list[bytes]:
    """The data of the message records at ``records`` in the uncompressed chunk ``data``,
    each checked to be a message of ``channel_id`` logged at its ``times`` entry."""
    buf = np.frombuffer(data, dtype=np.uint8)
    head = _RECORD_HEAD + _MESSAGE_HEAD
    bad = (records < 0) | (records > buf.size - head)
    if not bad.any():
        heads = buf[records[:, None] + np.arange(head)]
        length = heads[:, 1:9].copy().view('<u8')[:, 0]
        cid = heads[:, 9:11].copy().view('<u2')[:, 0]
        logged = heads[:, 15:23].copy().view('<u8')[:, 0].astype(np.int64)
        # a length past the chunk's end, clipped first so that it cannot overflow
        end = records + _RECORD_HEAD + np.minimum(length, buf.size).astype(np.int64)
        bad = ((heads[:, 0] != Opcode.MESSAGE) | (cid != channel_id)
               | (length < _MESSAGE_HEAD) | (end > buf.size) | (logged != times))
    if bad.any():
        first = int(records[np.argmax(bad)])
        raise ValueError(f'the chunk at offset {chunk_index.chunk_start_offset} has no message '
                         f'of channel {channel_id} at {first}, where its index points')
    starts = (records + head).tolist()
    return [data[s:e] for s, e in zip(starts, end.tolist())]
