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

A bag is a directory ``<dir>/`` holding ``metadata.yaml`` and one MCAP file
``<dir>/<dirname>_0.mcap``, laid out as ``rosbag2_storage_mcap`` on Jazzy lays it out, so that
``ros2 bag info/play``, rosbags and Foxglove open it:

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
:mod:`frogleg_ros.nodes.recorder` and :mod:`frogleg_ros.nodes.replay`.

Durability: :meth:`BagWriter.flush` ends the MCAP chunk in progress and fsyncs the file, so a
crash (power loss, ``kill -9``) loses only the messages written since the last flush. A crashed
file lacks its summary, footer and ``metadata.yaml``; :class:`BagReader` refuses it unless asked
to salvage it with ``recover=True`` (or use ``mcap recover``).
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import heapq
import json
import os
from pathlib import Path
import re
import sys
import threading
from typing import Any, Iterable, Iterator, Mapping, Sequence

from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, LIBRARY_IDENTIFIER, Writer
import yaml

__all__ = [
    'BagError',
    'BagReader',
    'BagWriter',
    'DEFAULT_CHUNK_SIZE',
    'INFINITE_DURATION_NS',
    'METADATA_VERSION',
    'ROS_DISTRO',
    'TopicInfo',
    'message_definition',
    'normalize_qos_profiles',
    'qos_profile_dict',
    'type_description_hash',
]

#: The ROS distribution whose rosbag2 conventions this module follows.
ROS_DISTRO = 'jazzy'
#: ``metadata.yaml`` version written by rosbag2 on Jazzy.
METADATA_VERSION = 9
#: Chunk size rosbag2_storage_mcap uses by default (mcap-cpp's default), bytes.
DEFAULT_CHUNK_SIZE = 768 * 1024
#: ``RMW_DURATION_INFINITE`` in nanoseconds; rmw reports it for unset deadlines and lifespans.
INFINITE_DURATION_NS = 2**63 - 1

_MAGIC = b'\x89MCAP0\r\n'
_SEPARATOR = '=' * 80 + '\n'
_LIBRARY = f'frogleg_ros.bag; {LIBRARY_IDENTIFIER}'
_COMPRESSION = {
    'zstd': CompressionType.ZSTD,
    'lz4': CompressionType.LZ4,
    'none': CompressionType.NONE,
    '': CompressionType.NONE,
}

# Field types in a .msg file: the first word of a line ("foo_msgs/Bar" in "foo_msgs/Bar[] bar").
# Same expression and primitive list as rosbag2_cpp's LocalMessageDefinitionSource, so the
# schema text (and hence any hash of it) matches what `ros2 bag record` writes.
_MSG_FIELD_TYPE_RE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string'})
_TYPE_NAME_RE = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:(msg)/)?([A-Za-z][A-Za-z0-9_]*)$')

# QoS policy names as rosbag2 >= version 9 writes them (rmw_qos_*_policy_to_str), and the
# integer encodings of versions <= 8 (the rmw enum values).
_QOS_POLICIES = {
    'history': ('system_default', 'keep_last', 'keep_all', 'unknown'),
    'reliability': ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available'),
    'durability': ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available'),
    'liveliness': ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown',
                   'best_available'),
}
_QOS_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
_QOS_KEYS = ('history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
             'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions')


class BagError(RuntimeError):
    """A bag cannot be written or read; the message says why and what to do."""


# --------------------------------------------------------------------------------------------
# Message definitions and type hashes
# --------------------------------------------------------------------------------------------

def _split_type_name(type_name: str) -> tuple[str, str]:
    """Split ``pkg/msg/Type`` (or ``pkg/Type``) into ``(pkg, Type)``.

    :raises ValueError: if the name is not a message type name.
    """
    match = _TYPE_NAME_RE.match(type_name)
    if match is None:
        raise ValueError(
            f'message type {type_name!r} is not of the form pkg/msg/Type '
            '(e.g. sensor_msgs/msg/JointState); services and actions cannot be bagged here')
    return match.group(1), match.group(3)


def _share_directory(package: str) -> Path:
    """Return the share directory of an installed ROS package.

    Looks in the ament index (``AMENT_PREFIX_PATH``) first, then in ``<sys.prefix>/share``, where
    pip-installed ROS packages (a venv) put their interface files.

    :raises BagError: if neither place has the package.
    """
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(package, print_warning=False))
    except Exception:  # noqa: BLE001 (not installed, AMENT_PREFIX_PATH unset, not found)
        pass
    fallback = Path(sys.prefix) / 'share' / package
    if fallback.is_dir():
        return fallback
    raise BagError(
        f'ROS package {package!r} not found in AMENT_PREFIX_PATH '
        f'({os.environ.get("AMENT_PREFIX_PATH", "unset")}) nor in {fallback.parent}: install '
        f'the package that provides it or source its setup file')


@functools.lru_cache(maxsize=None)
def _read_msg_file(package: str, type_base: str) -> str:
    path = _share_directory(package) / 'msg' / f'{type_base}.msg'
    try:
        return path.read_text(encoding='utf-8')
    except OSError as exc:
        raise BagError(
            f'no message definition {path} for {package}/msg/{type_base} ({exc.strerror}): '
            f'check the type name or install the interface package') from None


def _msg_dependencies(text: str, package: str) -> list[str]:
    """Nested types of one ``.msg`` text, as rosbag2 names them, sorted like a ``std::set``."""
    deps = set()
    for match in _MSG_FIELD_TYPE_RE.finditer(text):
        field_type = match.group(1)
        if field_type in _PRIMITIVE_TYPES:
            continue
        deps.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(deps)


@functools.lru_cache(maxsize=None)
def message_definition(type_name: str) -> str:
    """Return the full ``ros2msg`` definition text of a message type, as rosbag2 embeds it.

    The text is the type's ``.msg`` file, then for every nested type (depth first, each once) a
    newline, a line of 80 ``=``, a line ``MSG: pkg/Type`` and that type's ``.msg`` file.
    Definitions come from the installed ``share/<pkg>/msg/*.msg`` files and are cached.

    :param type_name: ``pkg/msg/Type``, e.g. ``sensor_msgs/msg/JointState``.
    :returns: the definition text.
    :raises ValueError: if ``type_name`` is not a message type name.
    :raises BagError: if a ``.msg`` file cannot be found.
    """
    package, base = _split_type_name(type_name)
    seen: set[str] = set()

    def append(pkg: str, name: str, depth: int) -> str:
        if depth <= 0:
            raise BagError(f'message definition of {type_name} nests too deeply (cycle?)')
        text = _read_msg_file(pkg, name)
        result = text
        for dep in _msg_dependencies(text, pkg):
            if dep in seen:
                continue
            seen.add(dep)
            dep_pkg, dep_name = _split_type_name(dep)
            result += '\n' + _SEPARATOR + f'MSG: {dep}\n' + append(dep_pkg, dep_name, depth - 1)
        return result

    return append(package, base, 50)


@functools.lru_cache(maxsize=None)
def type_description_hash(type_name: str) -> str:
    """Return the REP-2011 type hash (``RIHS01_<sha256>``) of a message type.

    Read from the ``share/<pkg>/msg/<Type>.json`` type description that rosidl installs (the
    value rclpy reports for a topic); if that file is missing, computed by rosbags from
    :func:`message_definition`.

    :param type_name: ``pkg/msg/Type``.
    :returns: the hash string, or ``''`` if it can be had from neither source.
    """
    package, base = _split_type_name(type_name)
    full_name = f'{package}/msg/{base}'
    try:
        path = _share_directory(package) / 'msg' / f'{base}.json'
        with path.open(encoding='utf-8') as stream:
            for entry in json.load(stream).get('type_hashes', []):
                if entry.get('type_name') == full_name:
                    return str(entry['hash_string'])
    except (BagError, OSError, ValueError, KeyError):
        pass
    try:
        from rosbags.typesys import get_types_from_msg, get_typestore, Stores
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(message_definition(full_name), full_name))
        return str(store.hash_rihs01(full_name))
    except Exception:  # noqa: BLE001 (rosbags missing or definition unparseable)
        return ''


# --------------------------------------------------------------------------------------------
# QoS profiles (the YAML mappings rosbag2 stores; no rclpy here)
# --------------------------------------------------------------------------------------------

def _duration_dict(nanoseconds: int) -> dict[str, int]:
    if nanoseconds < 0:
        raise ValueError(f'QoS duration {nanoseconds} ns is negative: use 0 (unspecified) or '
                         f'{INFINITE_DURATION_NS} (infinite)')
    sec, nsec = divmod(int(nanoseconds), 1_000_000_000)
    return {'sec': sec, 'nsec': nsec}


def qos_profile_dict(
    *,
    history: str = 'keep_last',
    depth: int = 10,
    reliability: str = 'reliable',
    durability: str = 'volatile',
    deadline_ns: int = INFINITE_DURATION_NS,
    lifespan_ns: int = INFINITE_DURATION_NS,
    liveliness: str = 'automatic',
    liveliness_lease_duration_ns: int = INFINITE_DURATION_NS,
    avoid_ros_namespace_conventions: bool = False,
) -> dict[str, Any]:
    """Build one QoS mapping in the form rosbag2 (metadata version 9) stores it.

    Policy values are the lower-case rmw names (``keep_last``, ``best_effort``,
    ``transient_local``, ``automatic``, ...); the defaults are those of ``rclcpp::QoS(10)`` as
    rmw reports them for a publisher.

    :returns: a mapping with the keys history, depth, reliability, durability, deadline,
        lifespan, liveliness, liveliness_lease_duration, avoid_ros_namespace_conventions;
        durations as ``{sec, nsec}``.
    :raises ValueError: on an unknown policy name or a negative depth or duration.
    """
    policies = {'history': history, 'reliability': reliability, 'durability': durability,
                'liveliness': liveliness}
    for key, value in policies.items():
        if value not in _QOS_POLICIES[key]:
            raise ValueError(f'QoS {key} {value!r} is not one of {list(_QOS_POLICIES[key])}')
    if depth < 0:
        raise ValueError(f'QoS depth {depth} is negative: use 0 for keep_all or a queue length')
    return {
        'history': history,
        'depth': int(depth),
        'reliability': reliability,
        'durability': durability,
        'deadline': _duration_dict(deadline_ns),
        'lifespan': _duration_dict(lifespan_ns),
        'liveliness': liveliness,
        'liveliness_lease_duration': _duration_dict(liveliness_lease_duration_ns),
        'avoid_ros_namespace_conventions': bool(avoid_ros_namespace_conventions),
    }


def _normalize_qos(entry: Any, index: int) -> dict[str, Any]:
    if not isinstance(entry, Mapping):
        raise ValueError(f'QoS profile {index} is {type(entry).__name__}, not a mapping')
    missing = [key for key in _QOS_KEYS if key not in entry]
    if missing:
        raise ValueError(f'QoS profile {index} lacks {missing}: build it with qos_profile_dict()')
    out: dict[str, Any] = {}
    for key in _QOS_KEYS:
        value = entry[key]
        if key in _QOS_POLICIES:
            names = _QOS_POLICIES[key]
            if isinstance(value, int) and not isinstance(value, bool):
                # metadata version <= 8 stored the rmw enum value
                if not 0 <= value < len(names):
                    raise ValueError(f'QoS profile {index}: {key} {value} is out of range')
                value = names[value]
            elif value not in names:
                raise ValueError(f'QoS profile {index}: {key} {value!r} is not one of '
                                 f'{list(names)}')
        elif key in _QOS_DURATIONS:
            if not (isinstance(value, Mapping) and {'sec', 'nsec'} <= value.keys()):
                raise ValueError(f'QoS profile {index}: {key} must be a mapping {{sec, nsec}}')
            value = {'sec': int(value['sec']), 'nsec': int(value['nsec'])}
        elif key == 'depth':
            value = int(value)
        else:
            value = bool(value)
        out[key] = value
    return out


def normalize_qos_profiles(profiles: str | Mapping | Sequence[Mapping] | None
                           ) -> list[dict[str, Any]]:
    """Turn offered QoS profiles in any rosbag2 spelling into a list of version-9 mappings.

    :param profiles: a YAML string (as in a channel's ``offered_qos_profiles``), one mapping, a
        sequence of mappings, or ``None``/``''`` for none. Integer policies (metadata version
        <= 8) are translated to their names.
    :returns: a new list of mappings with the keys of :func:`qos_profile_dict`.
    :raises ValueError: if the profiles are malformed.
    """
    if profiles is None:
        return []
    if isinstance(profiles, (str, bytes)):
        text = profiles.decode() if isinstance(profiles, bytes) else profiles
        try:
            profiles = yaml.safe_load(text) if text.strip() else []
        except yaml.YAMLError as exc:
            raise ValueError(f'offered_qos_profiles is not YAML: {exc}') from None
        if profiles is None:
            return []
    if isinstance(profiles, Mapping):
        profiles = [profiles]
    if not isinstance(profiles, Sequence):
        raise ValueError('offered_qos_profiles must be a YAML list of QoS mappings, got '
                         f'{type(profiles).__name__}')
    return [_normalize_qos(entry, i) for i, entry in enumerate(profiles)]


def _dump_yaml(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False)


# --------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag, as rosbag2's ``TopicInformation``.

    :param name: fully qualified topic name, e.g. ``/joint_states``.
    :param type: message type, ``pkg/msg/Type``.
    :param serialization_format: always ``cdr`` here.
    :param offered_qos_profiles: the recorded publishers' QoS mappings (version-9 form).
    :param type_description_hash: ``RIHS01_...`` or ``''``.
    :param message_count: messages on this topic.
    """

    name: str
    type: str
    serialization_format: str
    offered_qos_profiles: list[dict[str, Any]]
    type_description_hash: str
    message_count: int


class BagWriter:
    """Write a rosbag2 (Jazzy) MCAP bag directory.

    Creates ``<directory>/<dirname>_0.mcap`` at once; ``metadata.yaml`` appears at
    :meth:`close`. Use it as a context manager so the bag is finished even on an exception::

        with BagWriter('bags/run1') as bag:
            bag.add_topic('/joint_states', 'sensor_msgs/msg/JointState', [qos_profile_dict()])
            bag.write('/joint_states', t_ns, cdr_bytes)

    Methods are thread-safe (one lock), so a multi-threaded executor may call them.

    :param directory: bag directory; created (with parents) if missing.
    :param chunk_size: uncompressed MCAP chunk size in bytes at which a chunk is closed.
    :param compression: chunk compression, ``'zstd'``, ``'lz4'`` or ``'none'``.
    :param custom_data: string key/value pairs stored as ``custom_data`` in the metadata.
    :raises FileExistsError: if ``directory`` exists and is not an empty directory.
    :raises ValueError: on an unknown compression or a non-positive chunk size.
    """

    def __init__(self, directory: str | os.PathLike, *, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 compression: str | None = 'zstd',
                 custom_data: Mapping[str, str] | None = None) -> None:
        key = (compression or 'none').lower()
        if key not in _COMPRESSION:
            raise ValueError(f"compression {compression!r} is not one of 'zstd', 'lz4', 'none'")
        if chunk_size <= 0:
            raise ValueError(f'chunk_size {chunk_size} must be a positive number of bytes')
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
        self._file_name = f'{path.resolve().name}_0.mcap'
        self._custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._lock = threading.Lock()
        self._stream = open(path / self._file_name, 'xb')  # noqa: SIM115 (closed in close())
        self._writer = Writer(self._stream, chunk_size=chunk_size,
                              compression=_COMPRESSION[key])
        self._writer.start(profile='ros2', library=_LIBRARY)
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, dict[str, Any]] = {}
        self._channels: dict[str, int] = {}
        self._counts: dict[str, int] = {}
        self._first_ns: int | None = None
        self._last_ns: int | None = None
        self._closed = False

    # -- properties --------------------------------------------------------------------------

    @property
    def path(self) -> Path:
        """The bag directory."""
        return self._path

    @property
    def mcap_path(self) -> Path:
        """The MCAP file inside the bag directory."""
        return self._path / self._file_name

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
        package, base = _split_type_name(type_name)
        type_name = f'{package}/msg/{base}'
        profiles = normalize_qos_profiles(offered_qos_profiles)
        definition = message_definition(type_name)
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
            schema_id = self._schemas.get(type_name)
            if schema_id is None:
                schema_id = self._writer.register_schema(
                    name=type_name, encoding='ros2msg', data=definition.encode('utf-8'))
                self._schemas[type_name] = schema_id
            self._channels[name] = self._writer.register_channel(
                topic=name, message_encoding='cdr', schema_id=schema_id,
                metadata={'offered_qos_profiles': _dump_yaml(profiles),
                          'topic_type_hash': type_hash})
            self._topics[name] = {
                'name': name, 'type': type_name, 'serialization_format': 'cdr',
                'offered_qos_profiles': profiles, 'type_description_hash': type_hash}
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
            channel = self._channels.get(topic)
            if channel is None:
                raise KeyError(f'topic {topic!r} is not in bag {self._path}: call add_topic() '
                               'first')
            self._writer.add_message(channel_id=channel, log_time=int(log_time_ns),
                                     data=bytes(data), publish_time=int(publish),
                                     sequence=int(sequence) & 0xFFFFFFFF)
            self._counts[topic] += 1
            if self._first_ns is None or log_time_ns < self._first_ns:
                self._first_ns = int(log_time_ns)
            if self._last_ns is None or log_time_ns > self._last_ns:
                self._last_ns = int(log_time_ns)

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

    def _metadata_locked(self) -> dict[str, Any]:
        total = sum(self._counts.values())
        start = self._first_ns if self._first_ns is not None else 0
        duration = (self._last_ns - start) if self._last_ns is not None else 0
        return {
            'version': METADATA_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': total,
            'topics_with_message_count': [
                {'topic_metadata': dict(meta), 'message_count': self._counts[name]}
                for name, meta in self._topics.items()],
            'compression_format': '',  # chunk compression is inside the MCAP file
            'compression_mode': '',
            'relative_file_paths': [self._file_name],
            'files': [{
                'path': self._file_name,
                'starting_time': {'nanoseconds_since_epoch': start},
                'duration': {'nanoseconds': duration},
                'message_count': total,
            }],
            'custom_data': dict(self._custom_data) or None,
            'ros_distro': ROS_DISTRO,
        }

    def close(self) -> None:
        """Finish the bag: summary, Statistics, ``rosbag2`` metadata record, ``metadata.yaml``.

        Safe to call more than once; later calls do nothing.
        """
        with self._lock:
            if self._closed:
                return
            self._closed = True
            metadata = self._metadata_locked()
            try:
                self._writer.add_metadata('rosbag2',
                                          {'serialized_metadata': _dump_yaml(metadata)})
                self._writer.finish()
                self._stream.flush()
                os.fsync(self._stream.fileno())
            finally:
                self._stream.close()
            tmp = self._path / '.metadata.yaml.tmp'
            with tmp.open('w', encoding='utf-8') as out:
                out.write(_dump_yaml({'rosbag2_bagfile_information': metadata}))
                out.flush()
                os.fsync(out.fileno())
            os.replace(tmp, self._path / 'metadata.yaml')

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


# --------------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------------

class _McapFile:
    """One MCAP file of a bag: its schemas, channels and counts, and a message iterator."""

    def __init__(self, path: Path, recover: bool) -> None:
        self.path = path
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.counts: dict[int, int] = {}
        self.salvaged: list[Message] | None = None
        try:
            size = path.stat().st_size
            with path.open('rb') as stream:
                head = stream.read(len(_MAGIC))
                stream.seek(max(size - len(_MAGIC), 0))
                tail = stream.read(len(_MAGIC))
        except OSError as exc:
            raise BagError(f'cannot read {path}: {exc.strerror}') from None
        if head != _MAGIC:
            raise BagError(f'{path} is not an MCAP file (bad magic): pass a rosbag2 MCAP bag; '
                           'convert sqlite3 bags with `ros2 bag convert`')
        if tail != _MAGIC or size < 2 * len(_MAGIC):
            if not recover:
                raise BagError(
                    f'{path} is not a finished MCAP file (no footer): its writer did not close '
                    'it (crash or kill -9). Read what was flushed with BagReader(path, '
                    'recover=True) or repair it with `mcap recover`')
            self._salvage()
            return
        try:
            with path.open('rb') as stream:
                summary = make_reader(stream).get_summary()
        except Exception as exc:  # noqa: BLE001 (mcap, struct, zstd errors on bad data)
            raise BagError(f'{path}: corrupt MCAP summary ({exc}); repair it with `mcap '
                           'recover` or read it with BagReader(path, recover=True)') from None
        if summary is None:
            # finished but written without a summary: scan it like a salvage
            self._salvage()
            return
        self.schemas = dict(summary.schemas)
        self.channels = dict(summary.channels)
        if summary.statistics is not None:
            self.counts = dict(summary.statistics.channel_message_counts)
        else:
            self.counts = {}
            for _, channel, _ in self._iter_indexed(None):
                self.counts[channel.id] = self.counts.get(channel.id, 0) + 1

    def _salvage(self) -> None:
        """Scan the data section record by record and keep what precedes the first bad one."""
        messages: list[Message] = []
        try:
            with self.path.open('rb') as stream:
                for record in StreamReader(stream, skip_magic=False).records:
                    if isinstance(record, Schema):
                        self.schemas.setdefault(record.id, record)
                    elif isinstance(record, Channel):
                        self.channels.setdefault(record.id, record)
                    elif isinstance(record, Message) and record.channel_id in self.channels:
                        messages.append(record)
        except Exception:  # noqa: BLE001 (truncation shows up as many error types)
            pass
        messages.sort(key=lambda m: m.log_time)  # stable: file order within equal times
        self.salvaged = messages
        self.counts = {}
        for message in messages:
            self.counts[message.channel_id] = self.counts.get(message.channel_id, 0) + 1

    def _iter_indexed(self, topics: list[str] | None
                      ) -> Iterator[tuple[Schema | None, Channel, Message]]:
        with self.path.open('rb') as stream:
            yield from make_reader(stream).iter_messages(topics=topics, log_time_order=True)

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
            raise BagError(f'{self.path}: corrupt data ({exc}); repair it with `mcap recover` '
                           'or read it with BagReader(path, recover=True)') from None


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
        self._files = [_McapFile(f, recover) for f in files]
        self._topics = self._collect_topics()

    def _files_of_directory(self, recover: bool) -> list[Path]:
        meta_path = self._path / 'metadata.yaml'
        if not meta_path.is_file():
            files = sorted(self._path.glob('*.mcap'))
            if not files:
                raise BagError(f'{self._path} holds neither metadata.yaml nor .mcap files: '
                               'it is not a rosbag2 MCAP bag')
            if not recover:
                raise BagError(f'{self._path} has no metadata.yaml: its recorder did not '
                               'finish (crash?). Read it with BagReader(path, recover=True) or '
                               'pass the .mcap file itself')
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

    def __iter__(self) -> Iterator[tuple[str, str, int, bytes]]:
        return self.messages()

    def close(self) -> None:
        """Nothing to release: files are opened per iteration. Kept for symmetry."""

    def __enter__(self) -> 'BagReader':
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
