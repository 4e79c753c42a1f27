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

"""Subscriptions that no executor runs: a timer takes their queues.

Each message a subscription in an executor's wait set receives wakes the executor, and every
wake-up costs rclpy's wait-set rebuild (a few hundred us of CPU on this project's machines,
more than handling a small message). A topic that arrives at 1 kHz but is needed in batches
(the recorder's topics) is subscribed in the :class:`NotByExecutor` callback group instead,
and a timer calls :func:`take_raw` on it.

An executor that ignores callback groups (rclpy's ``EventsExecutor``, which the
trajectory_generator spins) would still run such a subscription. A node that needs only the
newest sample of a fast topic (the trajectory_generator's ``joint_states``: where the arm is,
whether it rests) holds a :class:`LatestSample` instead: the subscription belongs to a hidden
node of its own (``_<node>_latest``, in the same context and namespace) that no executor ever
spins, with a best-effort, keep-last-1 queue, so a message costs the middleware's receipt and
nothing in Python; the node's own timer calls :meth:`LatestSample.take` for the newest one.
"""

from __future__ import annotations

from typing import Any

import rclpy
from rclpy.callback_groups import CallbackGroup
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription

__all__ = ['LatestSample', 'NotByExecutor', 'take_raw']


class NotByExecutor(CallbackGroup):
    """A callback group that an executor never waits on or runs (rclpy's executors leave out
    of their wait set what ``can_execute`` refuses): its subscriptions' queues are taken by
    :func:`take_raw` instead."""

    def can_execute(self, entity: object) -> bool:
        return False

    def beginning_execution(self, entity: object) -> bool:
        return False

    def ending_execution(self, entity: object) -> None:
        pass


def take_raw(subscription: Subscription, msg_type: type, limit: int,
             ) -> list[tuple[bytes, dict[str, Any]]]:
    """Take up to ``limit`` queued messages of a raw subscription, oldest first.

    :returns: ``(data, info)`` per message: the serialized message and rmw's message info
        (``source_timestamp``, ``received_timestamp``, ``publication_sequence_number``, ...).
    """
    taken = []
    append = taken.append
    handle = subscription.handle
    with handle:
        take = handle.take_message
        for _ in range(limit):
            message = take(msg_type, True)
            if message is None:
                break
            append(message)
    return taken


class LatestSample:
    """The newest message of a fast topic, taken when asked, at no cost per message in Python.

    :param node: the node that owns the subscription in the graph's eyes: the topic is resolved
        with its namespace and remaps, and the hidden node is ``_<its name>_latest`` in its
        namespace and context (hidden: ``ros2 node list`` leaves it out unless ``-a``).
    :param msg_type: the topic's type; messages are taken raw (serialized).
    :param topic: the topic name, as ``node`` would subscribe it.

    Best effort and keep last 1: a best-effort reader matches reliable and best-effort
    publishers alike, and it keeps only the newest message.
    """

    def __init__(self, node: Node, msg_type: type, topic: str) -> None:
        self._msg_type = msg_type
        self.topic_name = node.resolve_topic_name(topic)
        self._node = rclpy.create_node(f'_{node.get_name()}_latest',
                                       namespace=node.get_namespace(), context=node.context,
                                       start_parameter_services=False, enable_rosout=False,
                                       use_global_arguments=False)
        qos = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.BEST_EFFORT)
        self.subscription = self._node.create_subscription(
            msg_type, self.topic_name, lambda _msg: None, qos, raw=True)

    def take(self) -> bytes | None:
        """The newest message received since the last call (serialized), or None."""
        taken = take_raw(self.subscription, self._msg_type, 4)
        return taken[-1][0] if taken else None

    def destroy(self) -> None:
        """Destroy the hidden node (and its subscription)."""
        self._node.destroy_node()
