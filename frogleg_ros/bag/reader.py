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

"""Reading rosbag2 MCAP bags (no rclpy): :class:`BagReader`, over a bag directory or one
``.mcap`` file, refusing (or with ``recover=True`` salvaging, :mod:`frogleg_ros.bag.unfinished`) a
crashed recorder's bag: a file without its footer, or a file ``metadata.yaml`` does not list
(the one a splitting recorder was writing). The refusal names ``ros2 run frogleg_ros recover``."""

from __future__ import annotations

import heapq
import os
from pathlib import Path
from typing import Any, Iterable, Iterator

from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
import numpy as np
import yaml

from frogleg_ros.bag.format import BagError, MAGIC, TopicInfo
from frogleg_ros.bag.indexed import indexed_messages
from frogleg_ros.bag.qos import normalize_qos_profiles
from frogleg_ros.bag.unfinished import Salvage, salvage_mcap

__all__ = ['BagReader', 'file_order', 'recover_hint']


def recover_hint(path: str | os.PathLike) -> str:
    """What to do with a bag (or file) at ``path`` whose recorder did not finish it."""
    return (f'Make it a finished bag with `ros2 run frogleg_ros recover {path}` (keeps every '
            'readable message and says what was lost)')


def file_order(path: Path) -> tuple[int, str]:
    """Sort key of a bag's files: the split index of ``<name>_<N>.mcap``, then the name."""
    number = path.stem.rpartition('_')[2]
    return (int(number) if number.isdigit() else -1, path.name)


class _McapFile:
    """One MCAP file of a bag: its schemas, channels and counts, and a message iterator."""

    def __init__(self, path: Path, recover: bool, bag: Path | None = None) -> None:
        self.path = path
        self.hint = recover_hint(bag or path)
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.counts: dict[int, int] = {}
        self.salvaged: list[Message] | None = None
        self.summary = None     # mcap's summary, of a file not salvaged
        #: what salvage read and lost, if the file was salvaged
        self.salvage: Salvage | None = None
        try:
            size = path.stat().st_size
            with path.open('rb') as stream:
                head = stream.read(len(MAGIC))
                stream.seek(max(size - len(MAGIC), 0))
                tail = stream.read(len(MAGIC))
        except OSError as exc:
            raise BagError(f'cannot read {path}: {exc.strerror}') from None
        if head != MAGIC and not (recover and MAGIC.startswith(head)):
            if MAGIC.startswith(head):   # cut before the writer got its header out
                raise BagError(f'{path} is empty or cut short ({size} bytes): its writer did '
                               f'not close it. {self.hint}')
            raise BagError(f'{path} is not an MCAP file (bad magic): pass a rosbag2 MCAP bag; '
                           'convert sqlite3 bags with `ros2 bag convert`')
        if tail != MAGIC or size < 2 * len(MAGIC):
            if not recover:
                raise BagError(
                    f'{path} is not a finished MCAP file (no footer): its writer did not close '
                    f'it (crash or kill -9). {self.hint}')
            self._salvage()
            return
        try:
            with path.open('rb') as stream:
                summary = make_reader(stream).get_summary()
        except Exception as exc:  # noqa: BLE001 (mcap, struct, zstd errors on bad data)
            raise BagError(f'{path}: corrupt MCAP summary ({exc}). {self.hint}') from None
        if summary is None:
            # finished but written without a summary: scan it like a salvage
            self._salvage()
            return
        self.summary = summary
        self.schemas = dict(summary.schemas)
        self.channels = dict(summary.channels)
        if summary.statistics is not None:
            self.counts = dict(summary.statistics.channel_message_counts)
        else:
            self.counts = {}
            for _, channel, _ in self._iter_indexed(None):
                self.counts[channel.id] = self.counts.get(channel.id, 0) + 1

    def _salvage(self) -> None:
        """Read every readable record (:func:`frogleg_ros.bag_salvage.salvage_mcap`)."""
        try:
            self.salvage = salvage_mcap(self.path)
        except OSError as exc:
            raise BagError(f'cannot read {self.path}: {exc.strerror}') from None
        self.schemas = dict(self.salvage.schemas)
        self.channels = dict(self.salvage.channels)
        self.salvaged = self.salvage.messages
        self.counts = self.salvage.kept()

    def _iter_indexed(self, topics: list[str] | None
                      ) -> Iterator[tuple[Schema | None, Channel, Message]]:
        with self.path.open('rb') as stream:
            yield from make_reader(stream).iter_messages(topics=topics, log_time_order=True)

    def messages_by_topic(self, topics: set[str]) -> dict[str, tuple[np.ndarray, list[bytes]]]:
        """Each of ``topics``' messages as (log times [ns], data), in :meth:`messages`' order:
        through the message indexes where the file has them (:mod:`frogleg_ros.bag.indexed`),
        else from :meth:`messages`."""
        ids = {cid: ch.topic for cid, ch in self.channels.items() if ch.topic in topics}
        if self.salvaged is None:      # a finished file, with its summary
            try:
                with self.path.open('rb') as stream:
                    found = indexed_messages(stream, self.summary, ids)
            except Exception as exc:  # noqa: BLE001 (index, mcap, zstd errors on bad data)
                raise BagError(f'{self.path}: corrupt data ({exc}) in a finished file: a '
                               'chunk was damaged after it was written; restore the file '
                               'from a copy (`ros2 run frogleg_ros recover` keeps finished '
                               'files as they are)') from None
            if found is not None:
                return found
        times: dict[str, list[int]] = {t: [] for t in set(ids.values())}
        data: dict[str, list[bytes]] = {t: [] for t in times}
        for topic, _, log_time, payload in self.messages(topics):
            times[topic].append(log_time)
            data[topic].append(payload)
        return {t: (np.array(times[t], dtype=np.int64), data[t]) for t in times}

    def messages(self, topics: set[str] | None) -> Iterator[tuple[str, str, int, bytes]]:
        if self.salvaged is not None:
            for message in self.salvaged:
                channel = self.channels[message.channel_id]
                if topics is None or channel.topic in topics:
                    schema = self.schemas.get(channel.schema_id)
                    yield (channel.topic, schema.name if schema else '', message.log_time,
                           message.data)
            return
        try:
            for schema, channel, message in self._iter_indexed(
                    None if topics is None else sorted(topics)):
                yield (channel.topic, schema.name if schema else '', message.log_time,
                       message.data)
        except Exception as exc:  # noqa: BLE001 (mcap, zstd, struct errors on bad data)
            # the file has its summary: recover keeps it as it is, so the hint is not recover
            raise BagError(f'{self.path}: corrupt data ({exc}) in a finished file: a chunk '
                           'was damaged after it was written; restore the file from a copy '
                           '(`ros2 run frogleg_ros recover` keeps finished files as they are)'
                           ) from None


class BagReader:
    """Read a rosbag2 MCAP bag: a bag directory or a bare ``.mcap`` file.

    :param path: bag directory (``metadata.yaml`` + MCAP files; a directory without
        ``metadata.yaml`` is read from its ``*.mcap`` files) or one ``.mcap`` file.
    :param recover: read unfinished files (a crashed recorder) up to their first broken record
        instead of refusing them.
    :raises BagError: if the path is missing, not an MCAP bag, unfinished (without
        ``recover``) or corrupt.
    """

    def __init__(self, path: str | os.PathLike, *, recover: bool = False) -> None:
        self._path = Path(path)
        self._metadata: dict[str, Any] | None = None
        if not self._path.exists():
            raise BagError(f'no bag at {self._path}: pass a rosbag2 bag directory (with '
                           'metadata.yaml) or an .mcap file')
        if self._path.is_dir():
            files = self._files_of_directory(recover)
        else:
            files = [self._path]
        self._files = [_McapFile(f, recover, self._path) for f in files]
        self._topics = self._collect_topics()

    def _files_of_directory(self, recover: bool) -> list[Path]:
        meta_path = self._path / 'metadata.yaml'
        if not meta_path.is_file():
            files = sorted(self._path.glob('*.mcap'), key=file_order)
            if not files:
                raise BagError(f'{self._path} holds neither metadata.yaml nor .mcap files: '
                               'it is not a rosbag2 MCAP bag')
            if not recover:
                raise BagError(f'{self._path} has no metadata.yaml: its recorder did not '
                               f'finish (crash?). {recover_hint(self._path)}')
            return files
        try:
            info = yaml.safe_load(meta_path.read_text(encoding='utf-8'))
            info = info['rosbag2_bagfile_information']
            relative = list(info['relative_file_paths'])
        except (yaml.YAMLError, TypeError, KeyError, OSError) as exc:
            raise BagError(f'{meta_path} is not rosbag2 metadata ({exc!r}): repair it with '
                           '`ros2 bag reindex` or pass the .mcap file itself') from None
        if info.get('storage_identifier', 'mcap') != 'mcap':
            raise BagError(f'{self._path} is a {info.get("storage_identifier")!r} bag: only '
                           'MCAP is supported; convert it with `ros2 bag convert`')
        self._metadata = info
        files = []
        for rel in relative:
            f = self._path / rel
            if not f.is_file():
                raise BagError(f'{meta_path} lists {rel!r}, which is missing: restore the file '
                               'or run `ros2 bag reindex`')
            files.append(f)
        listed = {f.resolve() for f in files}
        unlisted = [f for f in sorted(self._path.glob('*.mcap'), key=file_order)
                    if f.resolve() not in listed]
        if unlisted:
            if not recover:
                raise BagError(
                    f'{self._path}: metadata.yaml does not list {[f.name for f in unlisted]}, '
                    'the file(s) its recorder was writing when it stopped (crash?). '
                    f'{recover_hint(self._path)}')
            files += unlisted
        return files

    def _collect_topics(self) -> dict[str, TopicInfo]:
        from_meta: dict[str, dict[str, Any]] = {}
        for entry in (self._metadata or {}).get('topics_with_message_count') or []:
            meta = entry.get('topic_metadata', {})
            from_meta[meta.get('name')] = meta
        found: dict[str, dict[str, Any]] = {}
        for mcap_file in self._files:
            for channel_id, channel in mcap_file.channels.items():
                schema = mcap_file.schemas.get(channel.schema_id)
                entry = found.setdefault(channel.topic, {
                    'name': channel.topic,
                    'type': schema.name if schema else from_meta.get(channel.topic, {}).get(
                        'type', ''),
                    'serialization_format': channel.message_encoding,
                    'offered_qos_profiles': None,
                    'type_description_hash': channel.metadata.get('topic_type_hash', ''),
                    'message_count': 0,
                })
                if entry['offered_qos_profiles'] is None:
                    qos = channel.metadata.get('offered_qos_profiles')
                    if qos is None:
                        qos = from_meta.get(channel.topic, {}).get('offered_qos_profiles')
                    try:
                        entry['offered_qos_profiles'] = normalize_qos_profiles(qos)
                    except ValueError as exc:
                        raise BagError(f'{mcap_file.path}: topic {channel.topic}: {exc}'
                                       ) from None
                if not entry['type_description_hash']:
                    entry['type_description_hash'] = from_meta.get(channel.topic, {}).get(
                        'type_description_hash', '') or ''
                entry['message_count'] += mcap_file.counts.get(channel_id, 0)
        return {name: TopicInfo(**entry) for name, entry in found.items()}

    @property
    def path(self) -> Path:
        """The path the reader was opened with."""
        return self._path

    @property
    def files(self) -> list[Path]:
        """The MCAP files of the bag, in order."""
        return [f.path for f in self._files]

    @property
    def salvaged(self) -> list[Salvage]:
        """What was read (and lost) from each unfinished file, read with ``recover=True``;
        empty for a finished bag."""
        return [f.salvage for f in self._files if f.salvage is not None]

    @property
    def metadata(self) -> dict[str, Any] | None:
        """The ``rosbag2_bagfile_information`` of ``metadata.yaml``, or ``None``."""
        return self._metadata

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Topics by name."""
        return dict(self._topics)

    @property
    def message_count(self) -> int:
        """Messages in the bag (after salvage, what could be read)."""
        return sum(t.message_count for t in self._topics.values())

    def definition(self, type_name: str) -> str:
        """Return the embedded definition text of a message type.

        :raises KeyError: if no schema of that name is in the bag.
        """
        for mcap_file in self._files:
            for schema in mcap_file.schemas.values():
                if schema.name == type_name:
                    return schema.data.decode('utf-8')
        raise KeyError(f'no schema {type_name!r} in {self._path}; types: '
                       f'{sorted({t.type for t in self._topics.values()})}')

    def messages(self, topics: Iterable[str] | None = None
                 ) -> Iterator[tuple[str, str, int, bytes]]:
        """Iterate over messages in log-time order (file order among equal times).

        :param topics: only these topic names; ``None`` for all.
        :returns: an iterator of ``(topic, type_name, log_time_ns, cdr_bytes)``.
        :raises BagError: if a file turns out to be corrupt while reading.
        """
        wanted = None if topics is None else set(topics)
        streams = [f.messages(wanted) for f in self._files]
        if len(streams) == 1:
            return streams[0]
        return heapq.merge(*streams, key=lambda item: item[2])

    def messages_by_topic(
            self, topics: Iterable[str]) -> dict[str, tuple[np.ndarray, list[bytes]]]:
        """The messages of ``topics``, all at once: topic -> (log times [ns], data), each in
        the order :meth:`messages` gives that topic's (log time, file order among equal
        times). Far faster than :meth:`messages` on finished files (no record is parsed one
        by one, :mod:`frogleg_ros.bag.indexed`). A topic not in the bag is left out.

        :raises BagError: if a file turns out to be corrupt while reading.
        """
        wanted = set(topics)
        parts: dict[str, list[tuple[np.ndarray, list[bytes]]]] = {}
        for mcap_file in self._files:
            for topic, got in mcap_file.messages_by_topic(wanted).items():
                parts.setdefault(topic, []).append(got)
        result = {}
        for topic, pieces in parts.items():
            if len(pieces) == 1:       # one file: already in order
                result[topic] = pieces[0]
                continue
            times = np.concatenate([p[0] for p in pieces])
            data = [d for p in pieces for d in p[1]]
            order = np.argsort(times, kind='stable')   # ties: the earlier file first
            result[topic] = (times[order], [data[i] for i in order.tolist()])
        return result

    def __iter__(self) -> Iterator[tuple[str, str, int, bytes]]:
        return self.messages()

    def close(self) -> None:
        """Nothing to release: files are opened per iteration. Kept for symmetry."""

    def __enter__(self) -> 'BagReader':
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
