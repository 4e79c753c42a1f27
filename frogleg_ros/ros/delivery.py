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

"""The delivery rule on a node's ROS graph (the rule itself:
:mod:`frogleg_ros.core.delivery_rules`).

:func:`unmatched` reads the counts the rule needs from a publisher and its node's graph;
:class:`HeldMessages` holds messages for one publisher until the rule lets them go.
"""

from __future__ import annotations

from typing import Callable

from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import qos_check_compatible, QoSCompatibility

from frogleg_ros.core import delivery_rules
from frogleg_ros.core.delivery_rules import Redelivery, RESEND_PERIOD, unmatched_reason

__all__ = ['HeldMessages', 'RESEND_PERIOD', 'Redelivery', 'unmatched']


def unmatched(node: Node, publisher: Publisher) -> str | None:
    """Whether ``publisher`` may publish now
    (:func:`frogleg_ros.core.delivery_rules.unmatched_reason` on ``node``'s graph).

    :returns: None when it is matched to at least one subscription and to every one the graph
        lists with a compatible QoS, else why not (for the log and the refusal).
    """
    topic = publisher.topic_name

    def compatible() -> int:
        offered = publisher.qos_profile
        return sum(qos_check_compatible(offered, info.qos_profile)[0]
                   != QoSCompatibility.ERROR
                   for info in node.get_subscriptions_info_by_topic(topic))

    return unmatched_reason(topic, publisher.get_subscription_count(),
                            node.count_subscribers(topic), compatible)


class HeldMessages(delivery_rules.HeldMessages):
    """Messages waiting, in order, for ``publisher`` to match its subscribers on ``node``'s
    graph (:class:`frogleg_ros.core.delivery_rules.HeldMessages`).

    :param node: the publishing node (its graph is asked).
    :param publisher: the publisher they are for.
    :param now_ns: a steady clock in integer ns (the deadlines are on it).
    """

    def __init__(self, node: Node, publisher: Publisher, now_ns: Callable[[], int]) -> None:
        super().__init__(lambda: unmatched(node, publisher), publisher.publish, now_ns)
        self.node = node
        self.publisher = publisher
