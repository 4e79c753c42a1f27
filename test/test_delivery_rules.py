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

"""Tests for frogleg_ros.core.delivery_rules without a ROS graph: when a held message may go, the
order and deadlines of held messages, and the republishing of unacknowledged ones (the nodes
over a graph: test_delivery.py)."""

from __future__ import annotations

import pytest

from frogleg_ros.core.delivery_rules import (HeldMessages, Redelivery, RESEND_PERIOD,
                                             unmatched_reason)


def _never() -> int:
    raise AssertionError('the QoS of each subscription was read where the counts decide')


@pytest.mark.parametrize('matched, listed, compatible, reason', [
    (0, 0, 0, '/ns/reference has no matched subscription'),
    (0, 1, 1, '/ns/reference has no matched subscription'),
    # an observer matched, a restarted compensator listed in the graph but not matched yet
    (1, 2, 2, '/ns/reference has matched 1 of the 2 subscriptions the graph lists'),
    (2, 3, 3, '/ns/reference has matched 2 of the 3 subscriptions the graph lists'),
    # a subscriber asking for transient_local never matches a volatile writer: not waited for
    (1, 2, 1, None),
    (1, 3, 0, None),
])
def test_a_publisher_waits_for_every_compatible_subscription_the_graph_lists(
        matched, listed, compatible, reason):
    assert unmatched_reason('/ns/reference', matched, listed, lambda: compatible) == reason


@pytest.mark.parametrize('matched, listed', [(1, 0), (1, 1), (2, 1), (2, 2)])
def test_no_qos_is_read_when_the_graph_lists_no_more_than_are_matched(matched, listed):
    assert unmatched_reason('/ns/command', matched, listed, _never) is None


def test_no_qos_is_read_when_nothing_is_matched():
    assert unmatched_reason('/ns/command', 0, 4, _never) == (
        '/ns/command has no matched subscription')


class Publisher:
    """The rule's answer, set by the test; what was published; a clock in ns."""

    def __init__(self, reason: str | None = None) -> None:
        self.reason = reason
        self.published: list = []
        self.events: list = []
        self.now = 0
        self.held = HeldMessages(lambda: self.reason, self.published.append, lambda: self.now)

    def offer(self, msg: str, timeout: float) -> bool:
        return self.held.offer(msg, timeout, lambda: self.events.append(('published', msg)),
                               lambda why: self.events.append(('expired', msg, why)))


def test_a_message_the_rule_lets_go_is_published_at_once_and_not_held():
    p = Publisher()
    assert p.offer('a', 1.0) is False
    assert p.published == ['a'] and p.events == [('published', 'a')] and len(p.held) == 0


def test_held_messages_go_in_order_once_the_rule_lets_them():
    p = Publisher('/ns/command has no matched subscription')
    assert p.offer('a', 1.0) is True
    p.now = 500_000_000
    assert p.offer('b', 1.0) is True
    assert p.published == [] and p.events == [] and len(p.held) == 2
    p.reason = None
    p.held.serve()
    assert p.published == ['a', 'b'] and p.events == [('published', 'a'), ('published', 'b')]
    assert len(p.held) == 0


def test_a_held_message_is_dropped_with_the_reason_when_its_wait_runs_out_to_the_ns():
    p = Publisher('/ns/command has matched 1 of the 2 subscriptions the graph lists')
    p.now = 3
    p.offer('a', 0.25)
    p.now = 250_000_000 + 2
    p.held.serve()
    assert len(p.held) == 1 and p.events == []
    p.now = 250_000_000 + 3
    p.held.serve()
    assert len(p.held) == 0 and p.published == []
    assert p.events == [('expired', 'a', p.reason)]


def test_only_the_messages_whose_wait_ran_out_are_dropped():
    p = Publisher('/ns/command has no matched subscription')
    p.offer('a', 1.0)
    p.now = 600_000_000
    p.offer('b', 1.0)
    p.now = 1_000_000_000
    p.held.serve()
    assert p.events == [('expired', 'a', p.reason)] and len(p.held) == 1
    p.reason = None
    p.held.serve()
    assert p.published == ['b']


def test_a_message_offered_behind_held_ones_is_held_until_they_go():
    p = Publisher('/ns/command has no matched subscription')
    p.offer('a', 1.0)
    p.now = 1_000_000_000       # a's wait has run out; b's starts now
    assert p.offer('b', 2.0) is True
    assert p.events == [('expired', 'a', p.reason)] and len(p.held) == 1


def test_redelivery_republishes_the_same_message_until_acknowledged_or_out_of_time():
    clock = [0]
    sent = []
    r = Redelivery(sent.append, lambda: clock[0], period=1.0)
    r.sent(7, 'ref7', timeout=2.5)
    r.sent(9, 'ref9', timeout=2.5)
    assert r.keys() == frozenset({7, 9}) and len(r) == 2 and 7 in r and r.copies(7) == 1
    clock[0] = 999_999_999
    assert r.serve() == ([], []) and sent == []       # not due yet
    clock[0] = 1_000_000_000
    assert r.serve() == ([], [7, 9]) and sent == ['ref7', 'ref9']
    assert r.acknowledged(9) and not r.acknowledged(9)   # the receiver spoke of 9
    assert r.keys() == frozenset({7})
    clock[0] = 1_999_999_999
    assert r.serve() == ([], [])                      # a period after the last copy, not the first
    clock[0] = 2_000_000_000
    assert r.serve() == ([], [7]) and sent == ['ref7', 'ref9', 'ref7'] and r.copies(7) == 3
    clock[0] = 2_499_999_999
    assert r.serve() == ([], []) and 7 in r
    clock[0] = 2_500_000_000
    assert r.serve() == ([(7, 3, 2.5)], []) and 7 not in r and len(r) == 0
    r.sent(11, 'ref11', timeout=2.5)
    r.clear()                                         # a re-sync: no more copies of anything
    clock[0] = 3_500_000_000
    assert r.serve() == ([], []) and 11 not in r


def test_redelivery_copies_every_resend_period_by_default():
    clock = [0]
    sent = []
    r = Redelivery(sent.append, lambda: clock[0])
    r.sent(1, 'ref', timeout=10.0)
    clock[0] = round(RESEND_PERIOD * 1e9) - 1
    assert r.serve() == ([], [])
    clock[0] = round(RESEND_PERIOD * 1e9)
    assert r.serve() == ([], [1]) and sent == ['ref']


def test_a_message_sent_again_under_its_key_starts_its_wait_again():
    clock = [0]
    r = Redelivery(lambda msg: None, lambda: clock[0], period=1.0)
    r.sent(5, 'old', timeout=1.5)
    clock[0] = 1_200_000_000
    r.sent(5, 'new', timeout=1.5)
    clock[0] = 2_000_000_000
    assert r.serve() == ([], []) and r.copies(5) == 1
    clock[0] = 2_700_000_000
    assert r.serve() == ([(5, 1, 1.5)], [])
