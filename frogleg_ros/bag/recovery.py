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

"""Turn a crashed bag into a finished one (the ``recover`` executable's logic).

The counterpart of ``ros2 bag reindex`` and ``mcap recover`` for the bags
:class:`frogleg_ros.bag.BagWriter` writes. A recorder killed while writing leaves a bag
directory whose finished files (those of a split bag that were closed) are listed in
``metadata.yaml`` and whose last file has no summary, footer or listing (a bag that never split
has no ``metadata.yaml`` at all); or the user has only the bare ``.mcap`` file.
:func:`recover_bag`:

* keeps every finished file as it is (copied when writing elsewhere);
* rewrites every unfinished file with every readable message
  (:func:`frogleg_ros.bag.salvage.salvage_mcap`), its schemas and channels as they were, and a
  summary and ``rosbag2`` metadata record, so that any MCAP reader opens it; in place, the
  original is kept beside it as ``<name>.mcap.unfinished``;
* writes ``metadata.yaml`` listing every file, with per-topic counts;
* returns per file and per topic what it kept and what it knows was lost.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
import shutil
from typing import Any

from mcap.reader import make_reader
from mcap.writer import Writer
import yaml

from frogleg_ros.bag.format import BagError, dump_yaml, MAGIC
from frogleg_ros.bag.qos import normalize_qos_profiles
from frogleg_ros.bag.reader import BagReader, file_order
from frogleg_ros.bag.salvage import Salvage, salvage_mcap
from frogleg_ros.bag.writer import _COMPRESSION, _LIBRARY, bag_metadata, write_metadata_yaml

__all__ = ['FileRecovery', 'Recovery', 'recover_bag', 'UNFINISHED_SUFFIX']

#: Suffix of the original of a file rewritten in place.
UNFINISHED_SUFFIX = '.unfinished'


@dataclass
class FileRecovery:
    """One file of a recovered bag.

    :ivar source: the file it came from.
    :ivar path: the file in the recovered bag.
    :ivar was_finished: the source was a finished MCAP file, kept as it is.
    :ivar kept: messages in the recovered file, per topic.
    :ivar dropped: messages known to be lost, per topic (corrupt chunks, lost channels).
    :ivar tail_bytes: bytes cut off at the end of the source (messages not countable).
    :ivar corrupt_chunks: unreadable chunks of the source.
    :ivar stop: why reading the source stopped early ('' if it did not).
    """

    source: Path
    path: Path
    was_finished: bool
    kept: dict[str, int] = field(default_factory=dict)
    dropped: dict[str, int] = field(default_factory=dict)
    tail_bytes: int = 0
    corrupt_chunks: int = 0
    stop: str = ''


@dataclass
class Recovery:
    """What :func:`recover_bag` made.

    :ivar bag: the finished bag directory.
    :ivar files: per file, in order.
    :ivar metadata: the ``rosbag2_bagfile_information`` written to ``metadata.yaml``.
    """

    bag: Path
    files: list[FileRecovery]
    metadata: dict[str, Any]

    def kept_by_topic(self) -> dict[str, int]:
        """Messages in the recovered bag, per topic."""
        return _sum_counts(f.kept for f in self.files)

    def dropped_by_topic(self) -> dict[str, int]:
        """Messages known to be lost, per topic."""
        return _sum_counts(f.dropped for f in self.files)

    @property
    def tail_bytes(self) -> int:
        """Bytes cut off by the crash, all files."""
        return sum(f.tail_bytes for f in self.files)

    def summary_lines(self) -> list[str]:
        """A human-readable account: per file, then per topic kept and dropped."""
        lines = []
        for f in self.files:
            what = 'finished, kept as it is' if f.was_finished else 'unfinished, rewritten'
            line = f'{f.path.name}: {what}, {sum(f.kept.values())} messages'
            if not f.was_finished:
                line += f' (from {f.source.name}'
                if f.tail_bytes:
                    line += f'; {f.tail_bytes} bytes cut off at its end were unreadable'
                if f.corrupt_chunks:
                    line += f'; {f.corrupt_chunks} corrupt chunk(s)'
                line += ')'
            lines.append(line)
        kept, dropped = self.kept_by_topic(), self.dropped_by_topic()
        width = max([len(t) for t in list(kept) + list(dropped)] + [5])
        lines.append(f'{"topic":<{width}} {"kept":>9} {"dropped":>9}')
        for topic in sorted(set(kept) | set(dropped)):
            lines.append(f'{topic:<{width}} {kept.get(topic, 0):>9} {dropped.get(topic, 0):>9}')
        lines.append(f'{"total":<{width}} {sum(kept.values()):>9} {sum(dropped.values()):>9}')
        if self.tail_bytes:
            lines.append(f'plus {self.tail_bytes} unreadable bytes at the end of the unfinished '
                         'file(s): the records the crash cut off (their messages cannot be '
                         'counted)')
        return lines


def _sum_counts(counts) -> dict[str, int]:
    out: dict[str, int] = {}
    for mapping in counts:
        for key, n in mapping.items():
            out[key] = out.get(key, 0) + n
    return out


def _is_finished(path: Path) -> bool:
    """Whether an MCAP file ends with its magic and has a readable summary with statistics."""
    try:
        size = path.stat().st_size
        with path.open('rb') as stream:
            stream.seek(max(size - len(MAGIC), 0))
            if size < 2 * len(MAGIC) or stream.read(len(MAGIC)) != MAGIC:
                return False
            stream.seek(0)
            summary = make_reader(stream).get_summary()
    except Exception:  # noqa: BLE001 (mcap, struct, zstd errors on bad data)
        return False
    return summary is not None and summary.statistics is not None


def _sources(path: Path) -> tuple[list[Path], dict[str, Any] | None]:
    """The MCAP files of a bag (listed ones first, then unlisted ones) and its old metadata."""
    if not path.is_dir():
        return [path], None
    listed: list[Path] = []
    info = None
    meta_path = path / 'metadata.yaml'
    if meta_path.is_file():
        try:
            info = yaml.safe_load(meta_path.read_text(encoding='utf-8'))
            info = info['rosbag2_bagfile_information']
            listed = [path / rel for rel in info['relative_file_paths']]
        except (yaml.YAMLError, TypeError, KeyError, OSError):
            info, listed = None, []   # rebuilt from the files
    listed = [f for f in listed if f.is_file()]
    known = {f.resolve() for f in listed}
    unlisted = [f for f in sorted(path.glob('*.mcap'), key=file_order)
                if f.resolve() not in known]
    return listed + unlisted, info


def _topic_metadata(channel, schema) -> dict[str, Any]:
    try:
        qos = normalize_qos_profiles(channel.metadata.get('offered_qos_profiles'))
    except ValueError:
        qos = []
    return {'name': channel.topic, 'type': schema.name if schema is not None else '',
            'serialization_format': channel.message_encoding,
            'offered_qos_profiles': qos,
            'type_description_hash': channel.metadata.get('topic_type_hash', '')}


def _write_salvage(salvage: Salvage, target: Path, serialized_metadata: str) -> None:
    """Write the salvaged records as a finished MCAP file (zstd chunks, full summary)."""
    with target.open('xb') as stream:
        writer = Writer(stream, compression=_COMPRESSION['zstd'])
        writer.start(profile='ros2', library=_LIBRARY)
        schema_ids: dict[int, int] = {}
        for old_id, schema in sorted(salvage.schemas.items()):
            schema_ids[old_id] = writer.register_schema(schema.name, schema.encoding,
                                                        schema.data)
        channel_ids: dict[int, int] = {}
        for old_id, channel in sorted(salvage.channels.items()):
            channel_ids[old_id] = writer.register_channel(
                channel.topic, channel.message_encoding, schema_ids.get(channel.schema_id, 0),
                dict(channel.metadata))
        for message in salvage.messages:
            writer.add_message(channel_ids[message.channel_id], message.log_time, message.data,
                               message.publish_time, message.sequence)
        writer.add_metadata('rosbag2', {'serialized_metadata': serialized_metadata})
        writer.finish()
        stream.flush()
        os.fsync(stream.fileno())


def recover_bag(path: str | os.PathLike, output: str | os.PathLike | None = None
                ) -> Recovery:
    """Make a finished rosbag2 bag of a crashed one, keeping every readable message.

    :param path: a bag directory or one ``.mcap`` file.
    :param output: the bag directory to write; default: ``path`` itself for a directory
        (finished files stay, unfinished ones are rewritten and their originals kept as
        ``<name>.mcap.unfinished``), ``<stem>_recovered`` beside a file.
    :returns: what was kept and lost, per file and topic.
    :raises BagError: if there is no MCAP file, or ``output`` exists and is not empty.
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f'no bag at {path}: pass a bag directory or an .mcap file')
    sources, old_info = _sources(path)
    if not sources:
        raise BagError(f'{path} holds no .mcap file: nothing to recover')
    in_place = output is None and path.is_dir()
    if output is None:
        out_dir = path if in_place else path.parent / f'{path.stem}_recovered'
    else:
        out_dir = Path(output)
        in_place = out_dir.resolve() == path.resolve()
    if not in_place:
        if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
            raise BagError(f'{out_dir} exists and is not an empty directory: choose another '
                           'output directory (bags are never overwritten)')
        out_dir.mkdir(parents=True, exist_ok=True)

    # read everything first: the metadata record of each rewritten file names all files
    plans: list[tuple[Path, Path, Salvage | None]] = []
    entries: list[dict[str, Any]] = []
    topics: dict[str, dict[str, Any]] = {}
    counts: dict[str, int] = {}
    recovered: list[FileRecovery] = []
    for index, source in enumerate(sources):
        target = source if in_place else out_dir / f'{out_dir.name}_{index}.mcap'
        finished = _is_finished(source)
        salvage = None
        if finished:
            with source.open('rb') as stream:
                summary = make_reader(stream).get_summary()
            stats = summary.statistics
            by_channel = dict(stats.channel_message_counts)
            kept = {}
            for channel_id, channel in summary.channels.items():
                meta = _topic_metadata(channel, summary.schemas.get(channel.schema_id))
                topics.setdefault(channel.topic, meta)
                kept[channel.topic] = kept.get(channel.topic, 0) + by_channel.get(channel_id, 0)
            start, end, n = stats.message_start_time, stats.message_end_time, stats.message_count
            record = FileRecovery(source, target, True, kept)
        else:
            salvage = salvage_mcap(source)
            for channel in salvage.channels.values():
                meta = _topic_metadata(channel, salvage.schemas.get(channel.schema_id))
                topics.setdefault(channel.topic, meta)
            times = [m.log_time for m in salvage.messages]
            start, end, n = (min(times), max(times), len(times)) if times else (0, 0, 0)
            record = FileRecovery(source, target, False, salvage.kept_by_topic(),
                                  salvage.dropped_by_topic(), salvage.tail_bytes,
                                  salvage.corrupt_chunks, salvage.stop)
        for topic, k in record.kept.items():
            counts[topic] = counts.get(topic, 0) + k
        entries.append({'path': os.path.relpath(target, out_dir),
                        'starting_time': {'nanoseconds_since_epoch': int(start)},
                        'duration': {'nanoseconds': int(end - start)},
                        'message_count': int(n)})
        plans.append((source, target, salvage))
        recovered.append(record)
    custom = (old_info or {}).get('custom_data') or None
    metadata = bag_metadata(topics.values(), counts, entries, custom)
    serialized = dump_yaml(metadata)

    for source, target, salvage in plans:
        if salvage is None:
            if not in_place:
                shutil.copy2(source, target)
            continue
        tmp = target.with_name(f'.{target.name}.tmp')
        if tmp.exists():
            tmp.unlink()   # left by an earlier, interrupted recovery
        _write_salvage(salvage, tmp, serialized)
        if in_place:
            os.replace(source, source.with_name(source.name + UNFINISHED_SUFFIX))
        os.replace(tmp, target)
    write_metadata_yaml(out_dir, metadata)
    BagReader(out_dir)   # what was written opens as a finished bag
    return Recovery(out_dir, recovered, metadata)
