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

"""Replay node: a small ``ros2 bag play`` for rosbag2 MCAP bags.

Publishes the recorded CDR bytes unchanged, on the recorded topic names, with the recorded types
and (where the publishers agreed) the recorded QoS, keeping the recorded spacing of log times
divided by ``rate``. With ``clock`` it also publishes ``/clock`` from bag time, like
``ros2 bag play --clock``, so nodes with ``use_sim_time`` follow the bag. Reading the bag is
:class:`frogleg_ros.bag.BagReader`; this node only paces and publishes.

Run::

    python -m frogleg_ros.nodes.replay --ros-args -p bag:=bags/run1 -p rate:=2.0

The process exits once the bag has been played (and reliable subscribers have acknowledged),
unless ``loop`` is set.
"""

from __future__ import annotations

from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg

from frogleg_ros.bag import BagError, BagReader
from frogleg_ros.ros.bag_qos import import_message_type, MIN_PUBLISHER_DEPTH, publisher_qos
from frogleg_ros.ros.node import declare_table, run
from frogleg_ros.ros.parameters import CLOCK_FREQUENCY, REPLAY

__all__ = ['Replay', 'main']

#: Scheduler tick, s: the timing resolution of the replay.
TICK_PERIOD = 0.001
#: Most messages published in one tick, so a late executor catches up without starving others;
#: a publisher's history holds a full burst (:data:`~frogleg_ros.ros.bag_qos.MIN_PUBLISHER_DEPTH`).
MAX_BURST = MIN_PUBLISHER_DEPTH
#: How long main() waits for reliable subscribers to acknowledge the last messages, s.
ACK_TIMEOUT = 2.0


class Replay(Node):
    """Play a rosbag2 MCAP bag back onto its topics.

    Parameters (read-only, :data:`frogleg_ros.ros.parameters.REPLAY`): ``bag`` (directory or
    ``.mcap``), ``rate`` (speed factor), ``topics`` (only these; empty for all), ``loop``,
    ``clock`` (publish ``/clock``),
    ``wait_for_subscribers`` (start once every topic has a subscriber). Keyword arguments go to
    :class:`rclpy.node.Node`. :attr:`finished` completes with the number of published messages
    when the bag has been played (never with ``loop``).

    :param node_name: the node name.
    :raises ValueError: if ``bag`` is empty or the topic filter matches nothing.
    :raises BagError: if the bag is missing, unfinished or corrupt.
    :raises ImportError: if a recorded message type is not installed.
    """

    def __init__(self, node_name: str = 'replay', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        try:
            self._setup()
        except BaseException:
            self.destroy_node()
            raise

    def _setup(self) -> None:
        values = declare_table(self, REPLAY)
        bag, self._rate, wanted = values['bag'], values['rate'], values['topics'] or []
        self._loop, clock = values['loop'], values['clock']
        self._wait = values['wait_for_subscribers']
        if not bag:
            raise ValueError("parameter 'bag' is empty: pass -p bag:=<bag directory or .mcap>")
        self._reader = BagReader(bag)
        recorded = self._reader.topics
        if wanted:
            names = {t if t.startswith('/') else '/' + t for t in wanted}
            missing = sorted(names - set(recorded))
            if missing:
                self.get_logger().warning(f'not in the bag, skipped: {missing}')
            self._topics = [t for t in recorded if t in names]
            if not self._topics:
                raise ValueError(f'none of topics {sorted(names)} is in {bag}; it has '
                                 f'{sorted(recorded)}')
        else:
            self._topics = list(recorded)
        self._topic_publishers: dict[str, Publisher] = {}
        for topic in self._topics:
            info = recorded[topic]
            self._topic_publishers[topic] = self.create_publisher(
                import_message_type(info.type), topic, publisher_qos(info.offered_qos_profiles))
        # reliable (matches every subscriber), a little history so close stamps are not dropped
        self._clock_publisher = (self.create_publisher(ClockMsg, '/clock', 10) if clock
                                 else None)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._counts = dict.fromkeys(self._topics, 0)
        self._passes = 0
        self._iterator = None
        self._next: tuple[str, str, int, bytes] | None = None
        self._bag_t0 = 0
        self._wall_t0 = 0
        self._last_clock_ns = -1
        self._last_clock_wall = 0
        self.finished = Future()
        self._timer = self.create_timer(TICK_PERIOD, self._tick, clock=self._steady)
        self.get_logger().info(
            f'playing {bag} ({self._reader.message_count} messages, {len(self._topics)} topics) '
            f'at rate {self._rate:g}' + (' in a loop' if self._loop else ''))

    @property
    def counts(self) -> dict[str, int]:
        """Messages published so far per topic (all passes)."""
        return dict(self._counts)

    @property
    def passes(self) -> int:
        """Completed passes through the bag."""
        return self._passes

    def _start_pass(self) -> bool:
        self._iterator = self._reader.messages(self._topics)
        self._next = next(self._iterator, None)
        if self._next is None:
            return False
        self._bag_t0 = self._next[2]
        self._wall_t0 = self._steady.now().nanoseconds
        return True

    def _publish_clock(self, bag_ns: int) -> None:
        if self._clock_publisher is None or bag_ns <= self._last_clock_ns:
            return
        self._last_clock_ns = bag_ns
        self._last_clock_wall = self._steady.now().nanoseconds
        msg = ClockMsg()
        msg.clock.sec, msg.clock.nanosec = divmod(bag_ns, 1_000_000_000)
        self._clock_publisher.publish(msg)

    def _finish(self) -> None:
        self._timer.cancel()
        total = sum(self._counts.values())
        self.get_logger().info(f'replay finished: {total} messages {self._counts}')
        if not self.finished.done():
            self.finished.set_result(total)

    def _tick(self) -> None:
        if self._iterator is None:
            if self._wait and any(p.get_subscription_count() == 0
                                  for p in self._topic_publishers.values()):
                return
            if not self._start_pass():
                self.get_logger().warning('nothing to play: the selected topics have no '
                                          'messages')
                self._finish()
                return
        now = self._steady.now().nanoseconds
        bag_now = self._bag_t0 + int((now - self._wall_t0) * self._rate)
        burst = 0
        while self._next is not None and self._next[2] <= bag_now and burst < MAX_BURST:
            topic, _, log_time, data = self._next
            self._publish_clock(log_time)
            self._topic_publishers[topic].publish(data)
            self._counts[topic] += 1
            burst += 1
            self._next = next(self._iterator, None)
        if self._clock_publisher is not None and (
                now - self._last_clock_wall >= 1e9 / CLOCK_FREQUENCY):
            # never run /clock past a message that is still due
            self._publish_clock(bag_now if self._next is None else min(bag_now, self._next[2]))
        if self._next is None:
            self._passes += 1
            if self._loop:
                self._last_clock_ns = -1
                self._start_pass()
            else:
                self._finish()

    def wait_for_acks(self, timeout_sec: float = ACK_TIMEOUT) -> bool:
        """Wait until reliable subscribers have acknowledged everything published.

        :param timeout_sec: time limit per publisher, s.
        :returns: whether every publisher was acknowledged in time.
        """
        timeout = Duration(nanoseconds=int(timeout_sec * 1e9))
        return all([p.wait_for_all_acked(timeout) for p in self._topic_publishers.values()])


def _play(node: Replay) -> None:
    rclpy.spin_until_future_complete(node, node.finished)
    if node.finished.done():
        node.wait_for_acks()


def main(args: list[str] | None = None) -> None:
    """Play a bag once (or forever with ``loop``); SIGINT and SIGTERM stop it.

    :param args: command line arguments for rclpy (``--ros-args ...``).
    """
    run(Replay, args, _play, name='replay', errors=(BagError, ImportError))


if __name__ == '__main__':
    main()
