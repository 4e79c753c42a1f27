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

"""The rosbag2 (Jazzy) bag layout's constants, :class:`TopicInfo` and :class:`BagError`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import yaml

__all__ = ['BagError', 'DEFAULT_CHUNK_SIZE', 'INFINITE_DURATION_NS', 'MAGIC', 'METADATA_VERSION',
           'ROS_DISTRO', 'TopicInfo', 'dump_yaml']

#: The ROS distribution whose rosbag2 conventions this module follows.
ROS_DISTRO = 'jazzy'
#: ``metadata.yaml`` version written by rosbag2 on Jazzy.
METADATA_VERSION = 9
#: Chunk size rosbag2_storage_mcap uses by default (mcap-cpp's default), bytes.
DEFAULT_CHUNK_SIZE = 768 * 1024
#: ``RMW_DURATION_INFINITE`` in nanoseconds; rmw reports it for unset deadlines and lifespans.
INFINITE_DURATION_NS = 2**63 - 1

#: The first bytes (and last) of an MCAP file.
MAGIC = b'\x89MCAP0\r\n'


class BagError(RuntimeError):
    """A bag cannot be written or read; the message says why and what to do."""


def dump_yaml(data: Any) -> str:
    """YAML as rosbag2 writes it (keys in order, block style)."""
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False)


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
