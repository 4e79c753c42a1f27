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

"""rosbag2 (Jazzy) MCAP bags, written and read without rosbag2 or rclpy.

A bag is a directory ``<dir>/`` holding ``metadata.yaml`` and MCAP files
``<dir>/<dirname>_0.mcap`` (``_1``, ``_2``, ... when split by duration or size), laid out as
``rosbag2_storage_mcap`` on Jazzy lays it out, so that ``ros2 bag info/play``, rosbags and
Foxglove open it:

* MCAP header profile ``ros2``;
* one ``ros2msg`` schema per message type, named ``pkg/msg/Type``, whose text is the main
  ``.msg`` file followed, for every nested type, by a line of 80 ``=``, ``MSG: pkg/Type`` and
  that type's ``.msg`` text (rosbag2_cpp ``LocalMessageDefinitionSource``);
* one ``cdr`` channel per topic with the metadata ``offered_qos_profiles`` (a YAML list of QoS
  mappings, version-9 strings such as ``keep_last``) and ``topic_type_hash`` (``RIHS01_...``);
* a ``rosbag2`` metadata record with ``serialized_metadata``, a Statistics record and the usual
  summary indexes;
* ``metadata.yaml`` version 9 with ``ros_distro``, per-topic counts and type hashes.

Messages are stored as the CDR bytes they travelled in; this module never (de)serializes them.
The ROS side (turning rclpy QoS profiles into the mappings used here, raw subscriptions) lives in
:mod:`frogleg_ros.ros.bag_topics`, used by the recorder and replay nodes.

Durability: :meth:`BagWriter.flush` ends the MCAP chunk in progress and fsyncs the file, so a
crash (power loss, ``kill -9``) loses only the messages written since the last flush. A split
bag's finished files are listed in ``metadata.yaml`` as each closes, so they open as they are;
the file being written when the recorder died lacks its summary and footer, and is not listed
(a bag that never split has no ``metadata.yaml`` at all). :class:`~frogleg_ros.bag.BagReader`
refuses such a bag unless asked to salvage it with ``recover=True``
(:mod:`frogleg_ros.bag.unfinished`); the ``recover`` executable makes it a finished bag
(:mod:`frogleg_ros.bag.recovery`).
"""

from __future__ import annotations

import os
from pathlib import Path
import threading
from typing import Any, Iterable, Mapping, Sequence

from mcap.writer import CompressionType, LIBRARY_IDENTIFIER, Writer

from frogleg_ros.bag.definitions import message_definition, split_type_name, type_description_hash
from frogleg_ros.bag.format import (BagError, DEFAULT_CHUNK_SIZE, dump_yaml, METADATA_VERSION,
                                    ROS_DISTRO)
from frogleg_ros.bag.qos import normalize_qos_profiles

__all__ = ['BagWriter', 'bag_metadata', 'write_metadata_yaml']

_LIBRARY = f'frogleg_ros.bag; {LIBRARY_IDENTIFIER}'
_COMPRESSION = {
    'zstd': CompressionType.ZSTD,
    'lz4': CompressionType.LZ4,
    'none': CompressionType.NONE,
    '': CompressionType.NONE,
}


def bag_metadata(topics: Iterable[Mapping[str, Any]], counts: Mapping[str, int],
                 files: Sequence[Mapping[str, Any]],
                 custom_data: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Build the ``rosbag2_bagfile_information`` of a bag (the body of ``metadata.yaml``).

    :param topics: per topic ``name``, ``type``, ``serialization_format``,
        ``offered_qos_profiles`` (version-9 mappings) and ``type_description_hash``.
    :param counts: messages per topic name.
    :param files: per MCAP file ``path`` (relative), ``starting_time``, ``duration`` and
        ``message_count``, as in ``metadata.yaml``'s ``files``.
    :param custom_data: string key/value pairs, or ``None``.
    :returns: the mapping; the bag's start and duration span its files' messages.
    """
    spans = [(f['starting_time']['nanoseconds_since_epoch'], f['duration']['nanoseconds'])
             for f in files if f['message_count']]
    start = min((s for s, _ in spans), default=0)
    end = max((s + d for s, d in spans), default=start)
    topics = list(topics)
    return {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': end - start},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(counts.get(t['name'], 0) for t in topics),
        'topics_with_message_count': [
            {'topic_metadata': dict(t), 'message_count': counts.get(t['name'], 0)}
            for t in topics],
        'compression_format': '',  # chunk compression is inside the MCAP file
        'compression_mode': '',
        'relative_file_paths': [f['path'] for f in files],
        'files': [dict(f) for f in files],
        'custom_data': dict(custom_data or {}) or None,
        'ros_distro': ROS_DISTRO,
    }


def write_metadata_yaml(directory: Path, metadata: Mapping[str, Any]) -> None:
    """Write ``<directory>/metadata.yaml`` atomically (temporary file, fsync, rename).

    :param metadata: the ``rosbag2_bagfile_information`` body.
    """
    tmp = directory / '.metadata.yaml.tmp'
    with tmp.open('w', encoding='utf-8') as out:
        out.write(dump_yaml({'rosbag2_bagfile_information': dict(metadata)}))
        out.flush()
        os.fsync(out.fileno())
    os.replace(tmp, directory / 'metadata.yaml')


class BagWriter:
    """Write a rosbag2 (Jazzy) MCAP bag directory.

    Creates ``<directory>/<dirname>_0.mcap`` at once. With ``max_bag_duration_ns`` or
    ``max_bag_size`` (as ``ros2 bag record --max-bag-duration/--max-bag-size``) the bag is split:
    when a message would make the current file span that long or grow that big, the file is
    finished and ``<dirname>_1.mcap`` (then ``_2``, ...) started, and ``metadata.yaml`` is
    rewritten to list the finished files, so after a crash only the file being written needs
    recovery. :meth:`close` finishes the last file and lists it. Use it as a context manager so
    the bag is finished even on an exception::

        with BagWriter('bags/run1') as bag:
            bag.add_topic('/joint_states', 'sensor_msgs/msg/JointState', [qos_profile_dict()])
            bag.write('/joint_states', t_ns, cdr_bytes)

    Methods are thread-safe (one lock), so a multi-threaded executor may call them.

    :param directory: bag directory; created (with parents) if missing.
    :param chunk_size: uncompressed MCAP chunk size in bytes at which a chunk is closed.
    :param compression: chunk compression, ``'zstd'``, ``'lz4'`` or ``'none'``.
    :param custom_data: string key/value pairs stored as ``custom_data`` in the metadata.
    :param max_bag_duration_ns: longest span of log times in one file, ns; 0: no limit.
    :param max_bag_size: size of one file, bytes: once its written chunks reach it, the next
        message starts a new file (the chunk in progress, up to ``chunk_size`` before
        compression, and the summary come on top, as in rosbag2); 0: no limit.
    :raises FileExistsError: if ``directory`` exists and is not an empty directory.
    :raises ValueError: on an unknown compression, a non-positive chunk size or a negative
        split limit.
    """

    def __init__(self, directory: str | os.PathLike, *, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 compression: str | None = 'zstd',
                 custom_data: Mapping[str, str] | None = None,
                 max_bag_duration_ns: int = 0, max_bag_size: int = 0) -> None:
        key = (compression or 'none').lower()
        if key not in _COMPRESSION:
            raise ValueError(f"compression {compression!r} is not one of 'zstd', 'lz4', 'none'")
        if chunk_size <= 0:
            raise ValueError(f'chunk_size {chunk_size} must be a positive number of bytes')
        if max_bag_duration_ns < 0 or max_bag_size < 0:
            raise ValueError(f'max_bag_duration_ns {max_bag_duration_ns} and max_bag_size '
                             f'{max_bag_size} must be >= 0 (0: do not split)')
        path = Path(directory)
        if path.exists():
            if not path.is_dir():
                raise FileExistsError(
                    f'{path} exists and is not a directory: choose another bag directory')
            if any(path.iterdir()):
                raise FileExistsError(
                    f'bag directory {path} already exists and is not empty: choose a new '
                    'directory name or move the old bag away (bags are never overwritten)')
        path.mkdir(parents=True, exist_ok=True)
        self._path = path
        self._base_name = path.resolve().name
        self._custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._lock = threading.Lock()
        self._chunk_size = chunk_size
        self._compression = _COMPRESSION[key]
        self._max_duration_ns = int(max_bag_duration_ns)
        self._max_size = int(max_bag_size)
        self._topics: dict[str, dict[str, Any]] = {}
        self._counts: dict[str, int] = {}
        #: the closed files, as metadata.yaml lists them
        self._closed_files: list[dict[str, Any]] = []
        self._closed = False
        self._open_file(0)

    def _open_file(self, index: int) -> None:
        """Start MCAP file ``<dirname>_<index>.mcap`` with every topic known so far."""
        self._file_name = f'{self._base_name}_{index}.mcap'
        self._stream = open(self._path / self._file_name, 'xb')  # noqa: SIM115 (closed later)
        self._writer = Writer(self._stream, chunk_size=self._chunk_size,
                              compression=self._compression)
        self._writer.start(profile='ros2', library=_LIBRARY)
        self._stream.flush()   # the header on disk at once: a crashed file is an MCAP file
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._file_first_ns: int | None = None
        self._file_last_ns: int | None = None
        self._file_count = 0
        for meta in self._topics.values():
            self._register_locked(meta)

    def _register_locked(self, meta: dict[str, Any]) -> None:
        type_name = meta['type']
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                name=type_name, encoding='ros2msg',
                data=message_definition(type_name).encode('utf-8'))
            self._schemas[type_name] = schema_id
        self._channels[meta['name']] = self._writer.register_channel(
            topic=meta['name'], message_encoding='cdr', schema_id=schema_id,
            metadata={'offered_qos_profiles': dump_yaml(meta['offered_qos_profiles']),
                      'topic_type_hash': meta['type_description_hash']})

    def _file_entry_locked(self) -> dict[str, Any]:
        start = self._file_first_ns if self._file_first_ns is not None else 0
        end = self._file_last_ns if self._file_last_ns is not None else start
        return {'path': self._file_name,
                'starting_time': {'nanoseconds_since_epoch': start},
                'duration': {'nanoseconds': end - start},
                'message_count': self._file_count}

    def _finish_file_locked(self, last: bool) -> None:
        """Close the current MCAP file (summary, ``rosbag2`` record) and list it in
        ``metadata.yaml``; unless ``last``, start the next file."""
        self._closed_files.append(self._file_entry_locked())
        metadata = self._metadata_locked(open_file=False)
        try:
            self._writer.add_metadata('rosbag2', {'serialized_metadata': dump_yaml(metadata)})
            self._writer.finish()
            self._stream.flush()
            os.fsync(self._stream.fileno())
        finally:
            self._stream.close()
        write_metadata_yaml(self._path, metadata)
        if not last:
            self._open_file(len(self._closed_files))

    def _should_split_locked(self, log_time_ns: int) -> bool:
        if self._file_count == 0:
            return False
        if (self._max_duration_ns and self._file_first_ns is not None
                and log_time_ns - self._file_first_ns >= self._max_duration_ns):
            return True
        # as rosbag2: the size on disk (the chunk in progress is not there yet)
        return bool(self._max_size and self._stream.tell() >= self._max_size)

    # -- properties --------------------------------------------------------------------------

    @property
    def path(self) -> Path:
        """The bag directory."""
        return self._path

    @property
    def mcap_path(self) -> Path:
        """The MCAP file being written (the last one once closed)."""
        return self._path / self._file_name

    @property
    def closed_files(self) -> list[Path]:
        """The finished MCAP files, those ``metadata.yaml`` lists, in order."""
        with self._lock:
            return [self._path / entry['path'] for entry in self._closed_files]

    @property
    def counts(self) -> dict[str, int]:
        """Messages written so far, per topic (a copy)."""
        with self._lock:
            return dict(self._counts)

    @property
    def message_count(self) -> int:
        """Messages written so far, all topics."""
        with self._lock:
            return sum(self._counts.values())

    @property
    def topics(self) -> list[str]:
        """Topics added so far, in order."""
        with self._lock:
            return list(self._topics)

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has run."""
        return self._closed

    # -- writing -----------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(f'bag {self._path} is closed: open a new BagWriter to write more')

    def add_topic(self, name: str, type_name: str,
                  offered_qos_profiles: str | Mapping | Sequence[Mapping] | None = None, *,
                  type_hash: str | None = None) -> None:
        """Declare a topic (an MCAP channel, and its type's schema on first use).

        Adding a topic again with the same type does nothing, as in rosbag2.

        :param name: fully qualified topic name (starts with ``/``).
        :param type_name: ``pkg/msg/Type``; its definition is read with
            :func:`message_definition`.
        :param offered_qos_profiles: the publishers' QoS, see :func:`normalize_qos_profiles`.
        :param type_hash: ``RIHS01_...`` as reported by the graph; default
            :func:`type_description_hash`.
        :raises ValueError: on a relative topic name, a type clash or malformed QoS.
        :raises BagError: if the bag is closed or the definition cannot be found.
        """
        if not name.startswith('/'):
            raise ValueError(f'topic {name!r} is not fully qualified: resolve it first '
                             f"(e.g. '/{name}' or with Node.resolve_topic_name)")
        package, base = split_type_name(type_name)
        type_name = f'{package}/msg/{base}'
        profiles = normalize_qos_profiles(offered_qos_profiles)
        message_definition(type_name)  # outside the lock (cached): raises BagError if unknown
        if not type_hash or not str(type_hash).startswith('RIHS'):
            type_hash = type_description_hash(type_name)
        with self._lock:
            self._check_open()
            known = self._topics.get(name)
            if known is not None:
                if known['type'] != type_name:
                    raise ValueError(f'topic {name} is already in the bag with type '
                                     f'{known["type"]}, not {type_name}: record one type per '
                                     'topic')
                return
            self._topics[name] = {
                'name': name, 'type': type_name, 'serialization_format': 'cdr',
                'offered_qos_profiles': profiles, 'type_description_hash': type_hash}
            self._register_locked(self._topics[name])
            self._counts[name] = 0

    def write(self, topic: str, log_time_ns: int, data: bytes | bytearray | memoryview,
              publish_time_ns: int | None = None, sequence: int = 0) -> None:
        """Append one serialized message.

        :param topic: a topic declared with :meth:`add_topic`.
        :param log_time_ns: receive time, ns (rosbag2's ``recv_timestamp``); keep it
            non-decreasing per topic.
        :param data: the message's CDR bytes, as a raw subscription delivers them.
        :param publish_time_ns: send time, ns; default ``log_time_ns``.
        :param sequence: publisher sequence number, 0 if unknown.
        :raises KeyError: if the topic was not added.
        :raises ValueError: on a negative time.
        :raises BagError: if the bag is closed.
        """
        if log_time_ns < 0:
            raise ValueError(f'log time {log_time_ns} ns is negative: pass ns since the epoch '
                             '(or since sim start)')
        publish = log_time_ns if publish_time_ns is None else publish_time_ns
        with self._lock:
            self._check_open()
            if topic not in self._channels:
                raise KeyError(f'topic {topic!r} is not in bag {self._path}: call add_topic() '
                               'first')
            if self._should_split_locked(log_time_ns):
                self._finish_file_locked(last=False)
            self._writer.add_message(channel_id=self._channels[topic], log_time=int(log_time_ns),
                                     data=bytes(data), publish_time=int(publish),
                                     sequence=int(sequence) & 0xFFFFFFFF)
            self._file_count += 1
            if self._file_first_ns is None or log_time_ns < self._file_first_ns:
                self._file_first_ns = int(log_time_ns)
            if self._file_last_ns is None or log_time_ns > self._file_last_ns:
                self._file_last_ns = int(log_time_ns)
            self._counts[topic] += 1

    def write_batch(
            self, records: Sequence[tuple[str, int, int, int, bytes | bytearray | memoryview]],
    ) -> None:
        """Append several serialized messages (what a recorder took in one go), in order.

        The same as calling :meth:`write` for each record, with the lock and the checks done
        once per batch rather than per message (a split still happens at the message that
        crosses the limit). Pass them in log-time order, so that the file is in that order too.

        :param records: ``(topic, log_time_ns, publish_time_ns, sequence, data)`` per message;
            see :meth:`write`.
        :raises KeyError: if a topic was not added (nothing of the batch is written).
        :raises ValueError: on a negative log time (nothing of the batch is written).
        :raises BagError: if the bag is closed.
        """
        if not records:
            return
        log_times = [r[1] for r in records]
        first, last = min(log_times), max(log_times)
        if first < 0:
            raise ValueError(f'log time {first} ns is negative: pass ns since the epoch '
                             '(or since sim start)')
        with self._lock:
            self._check_open()
            unknown = {r[0] for r in records} - self._channels.keys()
            if unknown:
                raise KeyError(f'topics {sorted(unknown)} are not in bag {self._path}: call '
                               'add_topic() first')
            counts = self._counts
            if self._max_duration_ns or self._max_size:
                for topic, log_time, publish_time, sequence, data in records:
                    if self._should_split_locked(log_time):
                        self._finish_file_locked(last=False)
                    self._writer.add_message(self._channels[topic], log_time, data,
                                             publish_time, sequence & 0xFFFFFFFF)
                    counts[topic] += 1
                    self._file_count += 1
                    if self._file_first_ns is None or log_time < self._file_first_ns:
                        self._file_first_ns = log_time
                    if self._file_last_ns is None or log_time > self._file_last_ns:
                        self._file_last_ns = log_time
                return
            add = self._writer.add_message
            channels = self._channels
            for topic, log_time, publish_time, sequence, data in records:
                add(channels[topic], log_time, data, publish_time, sequence & 0xFFFFFFFF)
                counts[topic] += 1
            self._file_count += len(records)
            if self._file_first_ns is None or first < self._file_first_ns:
                self._file_first_ns = first
            if self._file_last_ns is None or last > self._file_last_ns:
                self._file_last_ns = last

    def flush(self) -> None:
        """Make everything written so far durable.

        Ends the MCAP chunk in progress, writes it with its message indexes and fsyncs the file,
        so the data section is readable up to this point (by a stream reader, ``mcap recover``
        or ``BagReader(..., recover=True)``) even if the process dies before :meth:`close`.
        A crash loses the messages written after the last flush. Each flush ends a chunk, so
        flushing more often than every few hundred ms lowers the compression ratio.

        :raises BagError: if the bag is closed.
        """
        with self._lock:
            self._check_open()
            self._writer.flush()
            self._stream.flush()
            os.fsync(self._stream.fileno())

    def metadata(self) -> dict[str, Any]:
        """Return the bag's rosbag2 metadata as it stands (the body of ``metadata.yaml``)."""
        with self._lock:
            return self._metadata_locked()

    def _metadata_locked(self, open_file: bool = True) -> dict[str, Any]:
        files = list(self._closed_files)
        if open_file and not self._closed:
            files.append(self._file_entry_locked())
        return bag_metadata(self._topics.values(), self._counts, files, self._custom_data)

    def close(self) -> None:
        """Finish the bag: summary, Statistics, ``rosbag2`` metadata record, ``metadata.yaml``.

        Safe to call more than once; later calls do nothing.
        """
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._finish_file_locked(last=True)

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
