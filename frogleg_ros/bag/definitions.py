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

"""Message definitions and type hashes as rosbag2 stores them, from the installed interface
files (no rclpy): :func:`message_definition` (the ``ros2msg`` schema text) and
:func:`type_description_hash` (``RIHS01_...``)."""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path
import re
import sys

from frogleg_ros.bag.format import BagError
from frogleg_ros.core.robot_description import share_directory

__all__ = ['message_definition', 'split_type_name', 'type_description_hash']

_SEPARATOR = '=' * 80 + '\n'

# Field types in a .msg file: the first word of a line ("foo_msgs/Bar" in "foo_msgs/Bar[] bar").
# Same expression and primitive list as rosbag2_cpp's LocalMessageDefinitionSource, so the
# schema text (and hence any hash of it) matches what `ros2 bag record` writes.
_MSG_FIELD_TYPE_RE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string'})
_TYPE_NAME_RE = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:(msg)/)?([A-Za-z][A-Za-z0-9_]*)$')


def split_type_name(type_name: str) -> tuple[str, str]:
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
    """The share directory of an installed ROS package (:func:`frogleg_ros.core.robot_description.
    share_directory`).

    :raises BagError: if it is not installed.
    """
    path = share_directory(package)
    if path is None:
        raise BagError(
            f'ROS package {package!r} not found in AMENT_PREFIX_PATH '
            f'({os.environ.get("AMENT_PREFIX_PATH", "unset")}) nor in {sys.prefix}/share: '
            'install the package that provides it or source its setup file')
    return path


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
    package, base = split_type_name(type_name)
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
            dep_pkg, dep_name = split_type_name(dep)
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
    package, base = split_type_name(type_name)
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
