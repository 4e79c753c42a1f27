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

"""The delivery rule: a move is published only to subscribers its publisher has matched.

A reliable, volatile DDS writer delivers a sample to every reader it had matched when the sample
was written (it keeps the sample and resends it until that reader acknowledges it, also if the
reader side matches the writer a moment later); a reader it had not matched yet never gets it.
After a node restarts, its endpoints and its peers' take a moment to match, and what is
published in that moment is lost: measured, the first reference or command after 0-4 of 7
restarts. So trajectory_generator holds a goal (and plans it only then, so that its stamps are
fresh) and the compensator holds a command until the publisher is matched:

* to at least one subscription, and
* to every subscription the ROS graph lists on its topic with a QoS it can serve (a subscriber
  that is discovered but not matched yet, e.g. a compensator that just restarted while a
  recorder or an observer is already matched, holds the message too).

The wait is bounded by the node's ``delivery_timeout`` parameter; then the goal (the command) is
refused with an ERROR on ``/diagnostics`` that names the topic and what to check, and nothing
moves.

That rule cannot see a subscriber its node has not discovered at all yet: a trajectory_generator
restarted a moment ago can have matched an observer (or a recorder) and not know the
compensator yet (seen: 1 of 7 restarts). So the generator also waits for the plant's word on
each reference's command (a status on ``/diagnostics`` carrying its ``command_stamp``: accepted,
shifted, refused or dropped as a copy) and, without it, publishes the same reference again every
:data:`RESEND_PERIOD` (:class:`Redelivery`), for up to ``delivery_timeout`` after the first
time. A copy has the same stamp, which is the command's identity
(:mod:`frogleg_ros.execution.command_identity`): the plant executes the move once, however many
copies arrive. After that the reference is taken as lost (an ERROR names its stamp) and dropped
from the plan.

Volatile durability is kept on purpose: a node that starts later never receives a move
published before it was there, beyond those copies (a goal that was lost while the compensator
was down is not executed minutes later when it comes back, as it could be from a
transient-local history), and a volatile subscription matches every publisher (a
transient-local one would not match ``ros2 topic pub`` or a volatile recorder's replay).

This module is the rule and its bookkeeping, without rclpy: the counts come in as numbers and
callables. :mod:`frogleg_ros.ros.delivery` reads them from a node's graph.
"""

from __future__ import annotations

from collections import deque
from typing import Callable

__all__ = ['HeldMessages', 'RESEND_PERIOD', 'Redelivery', 'unmatched_reason']

#: How long [s, steady clock] a reference waits for the plant's word on its command before it
#: is published again: well above the compensator's compute time on a loaded machine (tens of
#: ms), so that in steady operation nothing is sent twice.
RESEND_PERIOD = 1.0


def unmatched_reason(topic: str, matched: int, listed: int,
                     compatible: Callable[[], int]) -> str | None:
    """Whether a publisher on ``topic`` may publish now (the rule above).

    :param matched: the subscriptions the publisher has matched.
    :param listed: the subscriptions the graph lists on the topic, whatever their QoS.
    :param compatible: counts those of them with a QoS the publisher can serve; called only
        when ``listed`` exceeds ``matched`` (reading each endpoint's QoS costs ~10x the counts).
    :returns: None when it is matched to at least one subscription and to every compatible one
        the graph lists, else why not (for the log and the refusal).
    """
    if matched >= 1 and matched >= listed:
        # every subscription the graph lists is matched, so every compatible one is
        return None
    if matched == 0:
        return f'{topic} has no matched subscription'
    known = compatible()
    if matched < known:
        return f'{topic} has matched {matched} of the {known} subscriptions the graph lists'
    return None


class HeldMessages:
    """Messages waiting, in order, for their publisher to match its subscribers.

    :param unmatched: why the publisher may not publish now, or None (:func:`unmatched_reason`
        on its graph).
    :param publish: publishes a message.
    :param now_ns: a steady clock in integer ns (the deadlines are on it).
    """

    def __init__(self, unmatched: Callable[[], str | None], publish: Callable[[object], None],
                 now_ns: Callable[[], int]) -> None:
        self.unmatched = unmatched
        self.publish = publish
        self.now_ns = now_ns
        #: (message, deadline ns, called after publishing, called on timeout with the reason)
        self._held: deque = deque()

    def __len__(self) -> int:
        return len(self._held)

    def offer(self, msg, timeout: float, published: Callable[[], None],
              expired: Callable[[str], None]) -> bool:
        """Publish ``msg`` now if the rule allows and nothing is held before it, else hold it
        for up to ``timeout`` s.

        :param published: called once the message is published.
        :param expired: called with the reason if the wait runs out (it is then dropped).
        :returns: whether ``msg`` is held (not yet published).
        """
        entry = (msg, self.now_ns() + round(timeout * 1e9), published, expired)
        self._held.append(entry)
        self.serve()
        return any(held is entry for held in self._held)

    def serve(self) -> None:
        """Publish the held messages while the rule allows; drop those whose wait ran out."""
        while self._held:
            msg, deadline, published, expired = self._held[0]
            reason = self.unmatched()
            if reason is None:
                self._held.popleft()
                self.publish(msg)
                published()
                continue
            if self.now_ns() < deadline:
                return
            self._held.popleft()
            expired(reason)


class Redelivery:
    """Messages published and not yet acknowledged, each republished (the same message) every
    ``period`` until it is, or until ``timeout`` after its first publication.

    :param publish: publishes a message.
    :param now_ns: a steady clock in integer ns.
    :param period: [s] between copies.
    """

    def __init__(self, publish: Callable[[object], None], now_ns: Callable[[], int],
                 period: float = RESEND_PERIOD) -> None:
        self.publish = publish
        self.now_ns = now_ns
        self.period_ns = round(period * 1e9)
        #: key -> [message, first publication ns, last publication ns, copies, timeout ns]
        self._pending: dict[int, list] = {}

    def __contains__(self, key: int) -> bool:
        return key in self._pending

    def __len__(self) -> int:
        return len(self._pending)

    def keys(self) -> frozenset[int]:
        """The keys of the messages awaiting acknowledgement."""
        return frozenset(self._pending)

    def sent(self, key: int, msg, timeout: float) -> None:
        """``msg`` (identity ``key``) was just published: await its acknowledgement."""
        now = self.now_ns()
        self._pending[key] = [msg, now, now, 1, round(timeout * 1e9)]

    def acknowledged(self, key: int) -> bool:
        """The receiver spoke of ``key``: stop republishing it. Returns whether it was
        pending."""
        return self._pending.pop(key, None) is not None

    def clear(self) -> None:
        """Stop republishing every pending message."""
        self._pending.clear()

    def copies(self, key: int) -> int:
        """How many times a pending message was published."""
        return self._pending[key][3]

    def serve(self) -> tuple[list[tuple[int, int, float]], list[int]]:
        """Republish what is due; give up on what ran out of time.

        :returns: (key, copies, seconds since the first) of each message given up on, and the
            keys republished now.
        """
        now = self.now_ns()
        expired, again = [], []
        for key, entry in list(self._pending.items()):
            msg, first, last, copies, timeout = entry
            if now - first >= timeout:
                del self._pending[key]
                expired.append((key, copies, (now - first) * 1e-9))
            elif now - last >= self.period_ns:
                self.publish(msg)
                entry[2], entry[3] = now, copies + 1
                again.append(key)
        return expired, again
