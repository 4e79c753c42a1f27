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

"""The ROS side of bags, for the recorder and replay nodes: rclpy QoS profiles to and from the
mappings rosbag2 stores (:mod:`frogleg_ros.bag.qos`), the QoS to subscribe or publish a
recorded topic with (as rosbag2 adapts them), and message classes by type name.
"""

from __future__ import annotations

import importlib
from typing import Any

from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)

from frogleg_ros.bag import qos_profile_dict

__all__ = ['MIN_PUBLISHER_DEPTH', 'MIN_SUBSCRIPTION_DEPTH', 'import_message_type',
           'publisher_qos', 'qos_profile_from_dict', 'qos_profile_to_dict', 'subscription_qos']

#: Smallest subscription queue. The publisher's own depth (often 10) is too short when a 1 kHz
#: stream meets a Python callback that is busy compressing and fsyncing a chunk; 5000 is 2.5 s
#: of a 2 kHz topic.
MIN_SUBSCRIPTION_DEPTH = 5000
#: Smallest publisher history for a replayed topic: a replay burst (100 messages in one tick)
#: must fit so that none is overwritten before it is acknowledged (the graph reports recorded
#: publishers' depth as 0).
MIN_PUBLISHER_DEPTH = 100


def import_message_type(type_name: str) -> type:
    """Import the Python class of a message type.

    :param type_name: ``pkg/msg/Type``.
    :returns: the message class, e.g. :class:`sensor_msgs.msg.JointState`.
    :raises ValueError: if the name is malformed.
    :raises ImportError: if the interface package is not installed.
    """
    package, sep, name = type_name.partition('/msg/')
    if not sep or not package or not name or '/' in name:
        raise ValueError(f'{type_name!r} is not a message type of the form pkg/msg/Type')
    try:
        module = importlib.import_module(f'{package}.msg')
        return getattr(module, name)
    except (ImportError, AttributeError):
        raise ImportError(f'message type {type_name} is not importable: install the interface '
                          f'package {package} or source its setup file') from None


def qos_profile_to_dict(qos: QoSProfile) -> dict[str, Any]:
    """Turn an rclpy QoS profile into the mapping rosbag2 stores as ``offered_qos_profiles``.

    :param qos: e.g. ``TopicEndpointInfo.qos_profile`` of a publisher.
    :returns: see :func:`frogleg_ros.bag.qos_profile_dict`.
    """
    return qos_profile_dict(
        history=qos.history.name.lower(),
        depth=qos.depth,
        reliability=qos.reliability.name.lower(),
        durability=qos.durability.name.lower(),
        deadline_ns=qos.deadline.nanoseconds,
        lifespan_ns=qos.lifespan.nanoseconds,
        liveliness=qos.liveliness.name.lower(),
        liveliness_lease_duration_ns=qos.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=qos.avoid_ros_namespace_conventions,
    )


def subscription_qos(offers: list[QoSProfile]) -> QoSProfile:
    """Choose a subscription QoS that matches every offering publisher.

    As rosbag2's ``adapt_request_to_offers``: reliable only if all publishers are reliable,
    transient-local only if all are; deadline and liveliness left unspecified (compatible with
    any offer). Keep-last with the largest offered depth, at least
    :data:`MIN_SUBSCRIPTION_DEPTH`.

    :param offers: the publishers' QoS profiles (at least one).
    :returns: the profile to subscribe with.
    """
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offers)
    latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offers)
    depth = max([q.depth for q in offers] + [MIN_SUBSCRIPTION_DEPTH])
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _duration(value: dict[str, int]) -> Duration:
    return Duration(seconds=int(value['sec']), nanoseconds=int(value['nsec']))


def qos_profile_from_dict(profile: dict[str, Any]) -> QoSProfile:
    """Turn a stored ``offered_qos_profiles`` mapping into an rclpy QoS profile.

    History ``unknown`` (what the graph reports for remote publishers) becomes keep-last with a
    depth of at least :data:`MIN_PUBLISHER_DEPTH`; other ``unknown`` policies become the system
    default.

    :param profile: a version-9 mapping (see :func:`frogleg_ros.bag.normalize_qos_profiles`).
    :returns: the profile.
    """
    def policy(enum: Any, key: str) -> Any:
        name = profile[key]
        return enum.SYSTEM_DEFAULT if name == 'unknown' else enum[name.upper()]

    history = policy(HistoryPolicy, 'history')
    if history == HistoryPolicy.SYSTEM_DEFAULT:
        history = HistoryPolicy.KEEP_LAST
    return QoSProfile(
        history=history,
        depth=max(int(profile['depth']), MIN_PUBLISHER_DEPTH),
        reliability=policy(ReliabilityPolicy, 'reliability'),
        durability=policy(DurabilityPolicy, 'durability'),
        deadline=_duration(profile['deadline']),
        lifespan=_duration(profile['lifespan']),
        liveliness=policy(LivelinessPolicy, 'liveliness'),
        liveliness_lease_duration=_duration(profile['liveliness_lease_duration']),
        avoid_ros_namespace_conventions=bool(profile['avoid_ros_namespace_conventions']),
    )


def publisher_qos(profiles: list[dict[str, Any]]) -> QoSProfile:
    """Choose the QoS to replay a topic with, from its recorded publishers' offers.

    As rosbag2's ``adapt_offer_to_recorded_offers``: the recorded profile if all publishers
    agreed on the policies that matter for matching (reliability, durability, deadline,
    liveliness), else reliable, volatile, keep-last.

    :param profiles: the topic's ``offered_qos_profiles``.
    :returns: the profile to publish with.
    """
    keys = ('reliability', 'durability', 'deadline', 'liveliness', 'liveliness_lease_duration')
    if profiles and all({k: p[k] for k in keys} == {k: profiles[0][k] for k in keys}
                        for p in profiles):
        return qos_profile_from_dict(profiles[0])
    return QoSProfile(depth=MIN_PUBLISHER_DEPTH)
