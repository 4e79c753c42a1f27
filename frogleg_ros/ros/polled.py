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
"""

from __future__ import annotations

from typing import Any

from rclpy.callback_groups import CallbackGroup
from rclpy.subscription import Subscription

__all__ = ['NotByExecutor', 'take_raw']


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
