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

"""rosbag2 bags (MCAP storage) written and read without rosbag2_py or rclpy.

:mod:`.format` (the layout's constants, :class:`TopicInfo`, :class:`BagError`),
:mod:`.definitions` (message definitions, type hashes), :mod:`.qos` (offered QoS profiles as
rosbag2 stores them), :mod:`.writer` (:class:`BagWriter`, splitting by duration or size),
:mod:`.reader` (:class:`BagReader`), :mod:`.unfinished` (what a file its writer did not finish
still holds, which the reader salvages) and :mod:`.recovery` (a crashed bag rewritten as a
finished one from it: the work of ``tools/recover``, the ``recover`` executable).
The ROS side (rclpy QoS profiles, raw subscriptions) is :mod:`frogleg_ros.ros.bag_topics`.
"""

from frogleg_ros.bag.definitions import message_definition, type_description_hash
from frogleg_ros.bag.format import (BagError, DEFAULT_CHUNK_SIZE, INFINITE_DURATION_NS,
                                    METADATA_VERSION, ROS_DISTRO, TopicInfo)
from frogleg_ros.bag.qos import normalize_qos_profiles, qos_profile_dict
from frogleg_ros.bag.reader import BagReader
from frogleg_ros.bag.writer import BagWriter

__all__ = [
    'BagError', 'BagReader', 'BagWriter', 'DEFAULT_CHUNK_SIZE', 'INFINITE_DURATION_NS',
    'METADATA_VERSION', 'ROS_DISTRO', 'TopicInfo', 'message_definition',
    'normalize_qos_profiles', 'qos_profile_dict', 'type_description_hash',
]
