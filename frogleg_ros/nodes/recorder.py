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

"""Recorder node: a small ``ros2 bag record`` for the frogleg topics, writing rosbag2 MCAP.

Each configured topic is resolved under the node namespace (so ``goal`` becomes
``/robot1/goal`` under ``/robot1``), its type is taken from the ROS graph once a publisher
appears, and it is subscribed raw with a QoS adapted to the publishers' offers, which are also
stored as the topic's ``offered_qos_profiles``. The log time of a message is when
the middleware received it (rmw's ``received_timestamp``, as ``ros2 bag record`` stores it), on
the node clock (under ``use_sim_time`` the receipt's age is taken off the simulated time when
the message is taken); the publish time and sequence number are the publisher's. The bag logic
is :class:`frogleg_ros.bag.BagWriter`; this node only feeds it.

Throughput: the subscriptions are not in the executor's wait set (their callback group never
lets an executor run them), so a message costs no executor wake-up. A timer takes every
:data:`DRAIN_PERIOD` whatever each subscription's queue holds (up to :data:`MAX_BATCH` per topic),
raw, and writes it as one batch in log-time order (:meth:`frogleg_ros.bag.BagWriter.write_batch`;
what was received while the topics were being taken waits for the next drain): the executor
work is per period, not per message. Queues hold at least
:data:`~frogleg_ros.ros.bag_qos.MIN_SUBSCRIPTION_DEPTH` messages, so a stall of the Python
thread (a chunk being compressed and fsynced, a busy CPU) is buffered rather than dropped. The
node works with any executor (an executor that ignores callback groups, such as rclpy 7.1's
``EventsExecutor``, calls the subscriptions' callbacks, which take the rest of the queue too);
:func:`main` spins a ``SingleThreadedExecutor``. Where the CPU goes: doc/performance.md
(``benchmarks/bench_recorder.py`` prints it per message).

Run::

    python -m frogleg_ros.nodes.recorder --ros-args -p output:=bags/run1 \\
        -p "topics:=[joint_states, blade_imu]"

SIGINT and SIGTERM end the spin and the bag is closed cleanly; a crash loses about the last
``flush_period`` seconds (and what was still queued). With ``max_bag_duration`` or
``max_bag_size`` the bag is split and ``metadata.yaml`` lists each file as it closes, so only the
file being written needs ``ros2 run frogleg_ros recover`` after a crash.
"""

from __future__ import annotations

import bisect
import inspect
from operator import itemgetter
import sys
import time
from typing import Any, Callable

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.subscription import Subscription

from frogleg_ros.bag import BagError, BagWriter
from frogleg_ros.ros.bag_qos import import_message_type, qos_profile_to_dict, subscription_qos
from frogleg_ros.ros.node import declare_table, run
from frogleg_ros.ros.parameters import FLUSH_PERIOD, RECORDED_TOPICS, RECORDER
from frogleg_ros.ros.polled import NotByExecutor, take_raw

__all__ = ['DEFAULT_TOPICS', 'DRAIN_PERIOD', 'FLUSH_PERIOD', 'MAX_BATCH', 'Recorder',
           'clamp_log_times', 'main']

#: Topics recorded by default; relative names resolve under the node namespace.
DEFAULT_TOPICS = list(RECORDED_TOPICS)
#: How often to look for publishers of topics not subscribed yet, s.
DISCOVERY_PERIOD = 0.2
#: How often the subscription queues are taken, s: one executor wake-up per period whatever the
#: message rate (a few hundred us of rclpy executor work each: about 2 % of a core at 50 Hz),
#: and a message waits about one to two periods before it is written (log times are receipt
#: times, so the period does not show in the bag).
DRAIN_PERIOD = 0.02
#: Most messages one drain takes from one topic's queue, so that under overload the flush timer
#: still gets its turn (about 7 ms of work per topic; 50,000 messages/s per topic at
#: :data:`DRAIN_PERIOD`).
MAX_BATCH = 1000


_log_time = itemgetter(1)


def clamp_log_times(records: list[tuple[str, int, int, int, bytes]], floor_ns: int,
                    ) -> list[tuple[str, int, int, int, bytes]]:
    """Sorted bag records with every log time below ``floor_ns`` raised to it.

    :param records: ``(topic, log_time_ns, publish_time_ns, sequence, data)`` in log-time
        order.
    :returns: the same records, still in log-time order, none before ``floor_ns``.
    """
    below = bisect.bisect_left(records, floor_ns, key=_log_time)
    return [(t, floor_ns, p, q, d) for t, _, p, q, d in records[:below]] + records[below:]


class _TopicTap:
    """Takes one topic's queued messages, raw, as bag records.

    :meth:`take` is what the recorder's timer calls (it writes every topic's take as one batch
    in log-time order); :meth:`drain` takes and writes. The tap is also the subscription's
    callback, for executors that ignore callback groups: rclpy chooses how to call a callback
    from its signature, and with two parameters passes the message info too; its own executors
    then call ``tap(data, info)``, rclpy 7.1's ``EventsExecutor`` calls ``tap((data, info))``.
    ``__call__`` takes both, writes that message and drains the rest.

    :param bag: the bag to write to.
    :param topic: the resolved topic name.
    :param msg_type: the message class (for taking raw messages).
    """

    __signature__ = inspect.Signature([
        inspect.Parameter('data', inspect.Parameter.POSITIONAL_ONLY),
        inspect.Parameter('info', inspect.Parameter.POSITIONAL_ONLY)])

    def __init__(self, bag: BagWriter, topic: str, msg_type: type,
                 clock_offset: Callable[[], int]) -> None:
        self._bag = bag
        self._topic = topic
        self._msg_type = msg_type
        self._clock_offset = clock_offset
        #: the last log time written, ns: log times never go back within a topic
        self._last_ns = 0
        #: The subscription to drain; set once it exists.
        self.subscription: Subscription | None = None

    def __call__(self, *args: Any) -> None:
        data, info = args if len(args) == 2 else args[0]
        offset = self._clock_offset()
        self._bag.write_batch(self._records([(data, info)], offset) + self.take(offset))

    def drain(self, offset_ns: int) -> int:
        """Take up to :data:`MAX_BATCH` queued messages and write them.

        :param offset_ns: see :meth:`take`.
        :returns: how many messages were written.
        """
        records = self.take(offset_ns)
        self._bag.write_batch(records)
        return len(records)

    def take(self, offset_ns: int) -> list[tuple[str, int, int, int, bytes]]:
        """Take up to :data:`MAX_BATCH` queued messages.

        :param offset_ns: node clock minus system clock, ns (0 unless simulated time is
            active): the receipt stamps are system time.
        :returns: ``(topic, log_time_ns, publish_time_ns, sequence, data)`` per message, as
            :meth:`frogleg_ros.bag.BagWriter.write_batch` takes them, in log-time order.
        """
        subscription = self.subscription
        if subscription is None or self._bag.closed:
            return []
        return self._records(take_raw(subscription, self._msg_type, MAX_BATCH), offset_ns)

    def _records(self, taken: list[tuple[bytes, dict[str, int]]],
                 offset_ns: int) -> list[tuple[str, int, int, int, bytes]]:
        """Bag records of ``(data, info)`` pairs as rclpy's raw take returns them."""
        if not taken:
            return []
        topic = self._topic
        records = [(topic, info['received_timestamp'] + offset_ns, info['source_timestamp'],
                    info['publication_sequence_number'] or 0, data) for data, info in taken]
        floor = self._last_ns
        if offset_ns or records[0][1] < floor:
            # simulated time: receipt age taken off a clock that may run slower, pause or
            # start after the message; keep the topic's log times non-decreasing and >= 0
            clamped = []
            for _, log_ns, publish_ns, sequence, data in records:
                floor = max(floor, log_ns)
                clamped.append((topic, floor, publish_ns, sequence, data))
            records = clamped
        self._last_ns = records[-1][1]
        return records


class Recorder(Node):
    """Record topics into a rosbag2 MCAP bag.

    Parameters (read-only, :data:`frogleg_ros.ros.parameters.RECORDER`): ``topics`` (string array),
    ``output`` (bag directory), ``flush_period`` (s), ``max_bag_duration`` (s) and
    ``max_bag_size`` (bytes) to split the bag (0: never). Keyword arguments go to
    :class:`rclpy.node.Node`.

    :param node_name: the node name.
    :raises FileExistsError: if ``output`` is an existing non-empty directory.
    :raises ValueError: if a topic name is invalid.
    """

    def __init__(self, node_name: str = 'recorder', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        try:
            self._setup()
        except BaseException:
            bag = getattr(self, '_bag', None)
            if bag is not None:
                bag.close()
            Node.destroy_node(self)
            raise

    def _setup(self) -> None:
        values = declare_table(self, RECORDER)
        topics, output = values['topics'], values['output']
        max_duration, max_size = values['max_bag_duration'], values['max_bag_size']
        self._flush_period = values['flush_period']
        self._pending: dict[str, None] = {}
        for name in topics:
            try:
                self._pending[self.resolve_topic_name(name)] = None
            except Exception as exc:  # noqa: BLE001 (rclpy raises several name errors)
                raise ValueError(f'topics: {name!r} is not a valid topic name ({exc})') from None
        if not self._pending:
            raise ValueError('topics is empty: list at least one topic to record')
        self._bag = BagWriter(output, max_bag_duration_ns=int(round(max_duration * 1e9)),
                              max_bag_size=int(max_size))
        self._ros_clock = self.get_clock()
        self._flushed_count = 0   # messages written when the bag was last flushed
        self._subscribed: list[str] = []
        self._taps: list[_TopicTap] = []
        #: records taken but received after the last drain began, written by the next one
        self._held: list[tuple[str, int, int, int, bytes]] = []
        #: the last log time written across the topics, ns (simulated time: see _drain)
        self._written_ns = 0
        self._not_by_executor = NotByExecutor()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._discovery_timer = self.create_timer(DISCOVERY_PERIOD, self._discover,
                                                  clock=steady)
        self._drain_timer = self.create_timer(DRAIN_PERIOD, self._drain, clock=steady)
        self._flush_timer = self.create_timer(self._flush_period, self._flush, clock=steady)
        self.get_logger().info(
            f'recording {list(self._pending)} into {self._bag.path} '
            f'(flush every {self._flush_period:g} s)')
        self._discover()

    # -- what tests and benchmarks look at ---------------------------------------------------

    @property
    def bag_path(self) -> str:
        """The bag directory being written."""
        return str(self._bag.path)

    @property
    def counts(self) -> dict[str, int]:
        """Messages recorded so far per resolved topic name (0 until subscribed)."""
        counts = dict.fromkeys(self._pending, 0)
        counts.update(self._bag.counts)
        return counts

    @property
    def subscribed_topics(self) -> list[str]:
        """Topics whose publishers were found and which are being recorded."""
        return list(self._subscribed)

    @property
    def pending_topics(self) -> list[str]:
        """Topics still waiting for a publisher."""
        return list(self._pending)

    # -- work --------------------------------------------------------------------------------

    def _discover(self) -> None:
        """Subscribe to every pending topic that has a publisher by now."""
        if not self._pending or self._bag.closed:
            return
        types_by_name = dict(self.get_topic_names_and_types())
        for topic in list(self._pending):
            types = types_by_name.get(topic)
            publishers = self.get_publishers_info_by_topic(topic) if types else []
            if not publishers:
                continue
            type_name = publishers[0].topic_type
            if len(set(types)) > 1:
                self.get_logger().warning(
                    f'{topic} is published with several types {types}: recording {type_name}')
            offers = [p.qos_profile for p in publishers if p.topic_type == type_name]
            try:
                msg_type = import_message_type(type_name)
                type_hash = str(publishers[0].topic_type_hash)
                self._bag.add_topic(topic, type_name, [qos_profile_to_dict(q) for q in offers],
                                    type_hash=type_hash if type_hash.startswith('RIHS') else None)
            except (ImportError, ValueError, BagError) as exc:
                self.get_logger().error(f'not recording {topic}: {exc}')
                del self._pending[topic]
                continue
            tap = _TopicTap(self._bag, topic, msg_type, self._clock_offset)
            # no QoS event handlers: in a wait set, an event of a Fast DDS subscription wakes
            # the executor on every message of its topic too (a wake-up per message again)
            tap.subscription = self.create_subscription(
                msg_type, topic, tap, subscription_qos(offers), raw=True,
                callback_group=self._not_by_executor,
                event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
            self._taps.append(tap)
            del self._pending[topic]
            self._subscribed.append(topic)
            self.get_logger().info(f'subscribed to {topic} [{type_name}]')
        if not self._pending:
            self._discovery_timer.cancel()

    def _clock_offset(self) -> int:
        """Node clock minus system clock, ns: 0 unless simulated time is active."""
        clock = self._ros_clock
        if not clock.ros_time_is_active:
            return 0
        return clock.now().nanoseconds - time.time_ns()

    def _drain(self) -> None:
        """Take and write what every subscription's queue holds."""
        if not self._taps or self._bag.closed:
            return
        offset = self._clock_offset()
        # the topics are taken one after the other: a message received after this instant may
        # be taken from one topic and not yet from another, so it waits for the next drain
        # (everything received before it is in its queue already); the file stays in log-time
        # order across topics. Not under simulated time: a paused clock would hold everything
        cutoff = time.time_ns()
        records = self._held
        for tap in self._taps:
            records += tap.take(offset)
        records.sort(key=_log_time)   # sorted runs: the held ones and each topic's
        if offset:
            # each drain maps receipts onto the simulated clock with its own offset, which
            # falls while /clock waits for its next batch: a drain's first records can land
            # before the previous drain's last of another topic; they are written at that
            # time instead, so the file stays in log-time order across topics
            records = clamp_log_times(records, self._written_ns)
        due = (bisect.bisect_right(records, cutoff, key=_log_time) if not offset
               else len(records))
        self._held = records[due:]
        if due:
            self._written_ns = max(self._written_ns, records[due - 1][1])
        self._bag.write_batch(records[:due])

    def _flush(self) -> None:
        if self._bag.closed:
            return
        count = self._bag.message_count
        if count != self._flushed_count:
            self._flushed_count = count
            self._bag.flush()

    def close_bag(self) -> None:
        """Finish the bag (idempotent); recording stops."""
        if self._bag.closed:
            return
        if self.context.ok():
            self._drain()   # what arrived since the last drain (not after a signal: no context)
        self._bag.write_batch(self._held)
        self._held = []
        self._bag.close()
        message = f'closed {self._bag.path}: {self._bag.message_count} messages {self._bag.counts}'
        if self.context.ok():
            self.get_logger().info(message)
        else:
            # after SIGINT/SIGTERM the context is gone and the node logger would complain that
            # it cannot publish to /rosout; the console still gets the line
            print(f'[INFO] [{self.get_logger().name}]: {message}', file=sys.stderr, flush=True)

    def destroy_node(self) -> None:
        """Close the bag, then destroy the node."""
        try:
            self.close_bag()
        finally:
            super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Run the recorder until SIGINT or SIGTERM, then close the bag.

    :param args: command line arguments for rclpy (``--ros-args ...``).
    """
    # rclpy.spin uses a SingleThreadedExecutor: the EventsExecutor of rclpy 7.1.6 takes about
    # a third of its CPU time per message, but twice in about 100 starts it never fired the
    # node's timers (the recorder never subscribed), and its spin() never returns.
    # graceful: the signal stops the spin loop and the bag is closed before the context is
    # shut down (see frogleg_ros.ros.node.run)
    run(Recorder, args, name='recorder', errors=(BagError,), graceful=True)


if __name__ == '__main__':
    main()
