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

"""What can be read from an MCAP file that its writer did not finish (a crash, ``kill -9``).

An unfinished file has its data section up to the last record the writer got to the operating
system, and no summary or footer. :func:`salvage_mcap` reads it with mcap's
:class:`~mcap.stream_reader.StreamReader` record by record until the first record that cannot be
read (the one the crash cut off), keeps every message of every readable chunk, and counts what
is lost: the messages of a chunk whose data is corrupt (their number per channel is in the
message indexes that follow the chunk), messages on a channel whose Channel record was never
written, and the bytes of the cut-off tail (the messages inside are not countable).

Pure: no rclpy, no rosbag2 conventions (those are in the rest of :mod:`frogleg_ros.bag`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path

from mcap.records import Channel, Chunk, Footer, Message, MessageIndex, Schema
from mcap.stream_reader import breakup_chunk, StreamReader

__all__ = ['Salvage', 'salvage_mcap']


@dataclass
class Salvage:
    """What :func:`salvage_mcap` read from one MCAP file.

    :ivar path: the file.
    :ivar schemas: Schema records by id.
    :ivar channels: Channel records by id.
    :ivar messages: the readable messages, in log-time order (file order among equal times).
    :ivar finished: whether the file ended with its footer (nothing was lost).
    :ivar dropped: messages known to be lost, per channel id (corrupt chunks; messages on a
        channel id with no Channel record are under that id too).
    :ivar corrupt_chunks: chunks whose data could not be read.
    :ivar tail_bytes: bytes at the end that did not form a complete record (cut by the crash).
    :ivar stop: why the scan stopped before the footer ('' if it reached it).
    """

    path: Path
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    finished: bool = False
    dropped: dict[int, int] = field(default_factory=dict)
    corrupt_chunks: int = 0
    tail_bytes: int = 0
    stop: str = ''

    def kept(self) -> dict[int, int]:
        """Readable messages per channel id."""
        counts: dict[int, int] = {}
        for message in self.messages:
            counts[message.channel_id] = counts.get(message.channel_id, 0) + 1
        return counts

    def topic_of(self, channel_id: int) -> str:
        """The topic of a channel id, or ``'<channel N>'`` if its Channel record was lost."""
        channel = self.channels.get(channel_id)
        return channel.topic if channel is not None else f'<channel {channel_id}>'

    def kept_by_topic(self) -> dict[str, int]:
        """Readable messages per topic."""
        out: dict[str, int] = {}
        for channel_id, n in self.kept().items():
            topic = self.topic_of(channel_id)
            out[topic] = out.get(topic, 0) + n
        return out

    def dropped_by_topic(self) -> dict[str, int]:
        """Messages known to be lost, per topic."""
        out: dict[str, int] = {}
        for channel_id, n in self.dropped.items():
            topic = self.topic_of(channel_id)
            out[topic] = out.get(topic, 0) + n
        return out


def salvage_mcap(path: str | os.PathLike) -> Salvage:
    """Read every readable message of an MCAP file, finished or not.

    :param path: the ``.mcap`` file.
    :returns: the :class:`Salvage`; messages sorted by log time.
    :raises OSError: if the file cannot be opened.
    """
    path = Path(path)
    result = Salvage(path)
    size = path.stat().st_size
    messages: list[Message] = []
    orphans: list[Message] = []
    good_end = 0
    chunk_lost = False   # the last chunk was unreadable: its message indexes count the loss
    with path.open('rb') as stream:
        reader = StreamReader(stream, skip_magic=False, emit_chunks=True,
                              record_size_limit=max(size, 1))
        try:
            for record in reader.records:
                good_end = stream.tell()
                if isinstance(record, Chunk):
                    try:
                        inner = breakup_chunk(record, validate_crc=True)
                    except Exception as exc:  # noqa: BLE001 (zstd, lz4, CRC, struct errors)
                        result.corrupt_chunks += 1
                        result.stop = result.stop or f'corrupt chunk ({exc})'
                        chunk_lost = True
                        continue
                    chunk_lost = False
                    for item in inner:
                        _take(result, item, messages)
                elif isinstance(record, MessageIndex):
                    if chunk_lost:
                        result.dropped[record.channel_id] = (
                            result.dropped.get(record.channel_id, 0) + len(record.records))
                elif isinstance(record, Footer):
                    result.finished = True
                else:
                    chunk_lost = False
                    _take(result, record, messages)
        except Exception as exc:  # noqa: BLE001 (a cut record shows up as many error types)
            result.stop = f'{type(exc).__name__} at byte {good_end} of {size}'
        if result.finished:
            good_end = size
    result.tail_bytes = max(size - good_end, 0)
    for message in messages:
        if message.channel_id in result.channels:
            result.messages.append(message)
        else:
            orphans.append(message)
    for message in orphans:
        result.dropped[message.channel_id] = result.dropped.get(message.channel_id, 0) + 1
    result.messages.sort(key=lambda m: m.log_time)   # stable: file order among equal times
    return result


def _take(result: Salvage, record: object, messages: list[Message]) -> None:
    if isinstance(record, Schema):
        result.schemas.setdefault(record.id, record)
    elif isinstance(record, Channel):
        result.channels.setdefault(record.id, record)
    elif isinstance(record, Message):
        messages.append(record)
