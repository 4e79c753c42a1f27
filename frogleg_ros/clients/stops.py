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

"""Stops at random instants of random moves over the node processes, each judged by the blade.

:func:`run_stops` starts one suite (``/robot1``: trajectory_generator, compensator, plant, each
its own process, :func:`frogleg_ros.clients.fleet.start_suites`), then repeats: a goal at a
random radius (never the same move twice, so no command comes from the compensator's cache),
a wait until a random fraction of its motion has run, a call of
``trajectory_generator/stop`` (std_srvs/srv/Trigger). Each stop gives the delay from the call
to the handoff instant (the stop reference's stamp; of the attempt the plant took when a
replacement that came late was planned again), the compensator's time for the replacement
(its ``compute_ms`` and ``cpu_ms``), whether the plant took one, the jerk-limited
stopping time from the state at the handoff
(:func:`frogleg_ros.planning.stopping.minimum_stop_time`), and, from ``blade_pose``, the largest
distance of the blade from where the stop rests from the call + delay + that time on: at rest
there within :data:`REST_TOLERANCE`.

The call's time is the client's ROS clock (the system clock; with a ``fast`` plant, simulated
time from ``/clock``, the plant then run at ``real_time_factor`` 1 so that the 15 ms lead is
15 ms of wall time). Used by ``benchmarks/bench_stop.py``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import os
from pathlib import Path
import random
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.analysis.recording import decode_poses
from frogleg_ros.clients.fleet import start_suites, stop_suites, thread_policies
from frogleg_ros.core.diagnostics import COMMAND_STAMP, COMPUTE_MS, parse_stamp, REFERENCE_STAMP
from frogleg_ros.core.diagnostics import stamp_ns
from frogleg_ros.core.frames import BASE_FRAME
from frogleg_ros.core.messages import REFERENCE_JOINTS, trajectory_to_arrays
from frogleg_ros.core.wire import header_stamp
from frogleg_ros.planning.stop_rules import STOP_ATTEMPTS
from frogleg_ros.planning.stopping import minimum_stop_time
from frogleg_ros.planning.trajectory import RADIAL_LIMITS
from frogleg_ros.ros.node import COMMAND_STATUS, command_status_qos
from frogleg_ros.ros.polled import NotByExecutor, take_raw

__all__ = ['REST_TOLERANCE', 'StopResult', 'run_stops']

#: How close the blade must stay to where a stop rests, from its rest instant on [m].
REST_TOLERANCE = 20e-6
#: How long the blade is watched after a stop's rest instant [s].
WATCH = 0.3
_NS = 1_000_000_000
_ROOT = Path(__file__).resolve().parent.parent.parent


@dataclass
class StopResult:
    """One stop. Times [s] except where named; lengths [m].

    :ivar goal: the move's goal; :ivar fraction: of its motion when the stop was called.
    :ivar delay: from the call to the handoff instant.
    :ivar stop_time: the jerk-limited optimum from the state at the handoff.
    :ivar compute_ms: the compensator's time for the replacement [ms] (None: not heard).
    :ivar cpu_ms: its CPU time for it [ms] (the rest of compute_ms: other processes ran).
    :ivar accepted: the plant took the replacement command.
    :ivar deviation: the blade's largest |r - rest| from call + delay + stop_time over
        :data:`WATCH` (None: no samples).
    :ivar answer: the service's message.
    :ivar attempts: stop references published (a replacement that came late is planned
        again with the lead doubled).
    :ivar first_delay: from the call to the first attempt's handoff.
    :ivar chain: the first attempt's path from the call to the plant, in parts [ms]
        (``_Client.chain``).
    """

    goal: float
    fraction: float
    delay: float
    stop_time: float
    compute_ms: float | None
    cpu_ms: float | None
    accepted: bool
    deviation: float | None
    answer: str
    attempts: int = 1
    first_delay: float = 0.0
    chain: dict[str, float] = dataclasses.field(default_factory=dict)

    @property
    def at_rest(self) -> bool:
        """The blade stayed within :data:`REST_TOLERANCE` of the rest from its instant on."""
        return self.deviation is not None and self.deviation <= REST_TOLERANCE


class _Client:
    """The benchmark's node: goals, stops, and what comes back."""

    def __init__(self, ns: str, fast: bool) -> None:
        self.fast = fast
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('stop_bench', namespace=ns, context=self.context,
                                      parameter_overrides=[Parameter('use_sim_time',
                                                                     value=fast)])
        n = self.node
        self.references: list[JointTrajectory] = []
        self.statuses: list[DiagnosticStatus] = []
        self.poses: list[tuple[np.ndarray, np.ndarray]] = []
        n.create_subscription(JointTrajectory, 'reference', self.references.append, 10)
        n.create_subscription(DiagnosticArray, '/diagnostics',
                              lambda m: self.statuses.extend(m.status), 100)
        # the plant's and the compensator's word also on their own path (transient local: a
        # status this client missed while starved still arrives, as for the generator)
        n.create_subscription(DiagnosticArray, COMMAND_STATUS,
                              lambda m: self.statuses.extend(m.status), command_status_qos())
        # taken raw in bulk, not a callback per 1 kHz message
        self.pose_sub = n.create_subscription(PoseStamped, 'blade_pose', lambda m: None,
                                              QoSProfile(depth=1000), raw=True,
                                              callback_group=NotByExecutor())
        #: when each reference and command was published (rmw's source timestamp, the system
        #: clock), by header stamp [ns]: the chain from the call to the plant, in parts
        self.published: dict[str, dict[int, int]] = {'reference': {}, 'command': {}}
        self.raw = {topic: n.create_subscription(JointTrajectory, topic, lambda m: None,
                                                 QoSProfile(depth=100), raw=True,
                                                 callback_group=NotByExecutor())
                    for topic in self.published}
        self.goal_pub = n.create_publisher(PoseStamped, 'goal', 10)
        self.stop = n.create_client(Trigger, 'trajectory_generator/stop')
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(n)

    def spin(self, timeout: float = 0.01) -> None:
        self.executor.spin_once(timeout_sec=timeout)
        taken = take_raw(self.pose_sub, PoseStamped, 5000)
        if taken:
            t, (x, y) = decode_poses([data for data, _ in taken])
            self.poses.append((np.asarray(t, dtype=np.int64), np.hypot(x, y)))
            del self.poses[:-2000]
        for topic, sub in self.raw.items():
            for data, info in take_raw(sub, JointTrajectory, 100):
                sec, nanosec = header_stamp(data)
                self.published[topic].setdefault(sec * _NS + nanosec, info['source_timestamp'])

    def until(self, condition, what: str, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                raise RuntimeError(f'timed out after {timeout:g} s waiting for {what}')
            self.spin()

    def blade_ns(self) -> int:
        return int(self.poses[-1][0][-1]) if self.poses else 0

    def blade(self, since_ns: int) -> tuple[np.ndarray, np.ndarray]:
        t = np.concatenate([p[0] for p in self.poses]) if self.poses else np.zeros(0, int)
        r = np.concatenate([p[1] for p in self.poses]) if self.poses else np.zeros(0)
        keep = t >= since_ns
        return t[keep], r[keep]

    def send(self, r: float) -> None:
        msg = PoseStamped()
        msg.header.frame_id = BASE_FRAME
        msg.pose.position.x = float(r)
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)

    def status(self, key: str, stamp: int) -> list[DiagnosticStatus]:
        out = []
        for s in self.statuses:
            values = {kv.key: kv.value for kv in s.values}
            try:
                if key in values and parse_stamp(values[key]) == stamp:
                    out.append(s)
            except ValueError:
                continue
        return out

    def word(self, stamp: int) -> str | None:
        """``taken`` (the plant's OK), ``refused`` (an ERROR naming it) or None yet."""
        if any(s.level == DiagnosticStatus.OK for s in self.status(COMMAND_STAMP, stamp)):
            return 'taken'
        if any(s.level == DiagnosticStatus.ERROR for key in (COMMAND_STAMP, REFERENCE_STAMP)
               for s in self.status(key, stamp)):
            return 'refused'
        return None

    def settled(self, first: int) -> bool:
        """Whether the stop references from index ``first`` on are decided: one taken, or
        :data:`~frogleg_ros.planning.stop_rules.STOP_ATTEMPTS` refused."""
        words = [self.word(stamp_ns(ref.header.stamp)) for ref in self.references[first:]]
        return 'taken' in words or (len(words) >= STOP_ATTEMPTS
                                    and all(w == 'refused' for w in words))

    def chain(self, call_ns: int, handoff: int) -> dict[str, float]:
        """The path of one attempt from the call to the plant, in parts [ms] (those heard):
        ``service`` (the call to the generator's request instant), ``plan`` (to the reference's
        publish), ``to_compensator`` (its publish to the compensator's callback), ``compute``
        (the compensator's ``compute_ms``), ``to_plant`` (the command's publish to the plant's
        callback) and ``slack`` (from there to the handoff: below 0 the plant refuses it as
        late). ``service`` is on the ROS clock (with a ``fast`` plant simulated time), the
        others on the system clock (rmw's source timestamps, the compensator's own time, the
        plant's clock: it is the time source), and ``slack`` compares the stamp (ROS time) with
        it: with a ``fast`` plant ``plan`` and ``slack``, which would mix the two, are left
        out."""
        parts: dict[str, float] = {}
        request = next((_value(s, 'request') for s in self.status('handoff', handoff)), None)
        reference = self.published['reference'].get(handoff)
        command = self.published['command'].get(handoff)
        compute = next((_value(s, COMPUTE_MS) for s in self.status(REFERENCE_STAMP, handoff)
                        if _value(s, COMPUTE_MS) is not None), None)
        received = next((_value(s, 'received') for s in self.status(COMMAND_STAMP, handoff)
                         if _value(s, 'received') is not None), None)
        if request is not None:   # both the ROS clock (simulated time with a fast plant)
            parts['service'] = (parse_stamp(request) - call_ns) / 1e6
            if reference is not None and not self.fast:
                parts['plan'] = (reference - parse_stamp(request)) / 1e6
        if reference is not None and command is not None and compute is not None:
            parts['to_compensator'] = (command - reference) / 1e6 - float(compute)
            parts['compute'] = float(compute)
        if received is not None:   # the plant's clock: the system's (it is the time source)
            if command is not None:
                parts['to_plant'] = (parse_stamp(received) - command) / 1e6
            if not self.fast:
                parts['slack'] = (handoff - parse_stamp(received)) / 1e6
        return parts

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _value(status: DiagnosticStatus, key: str) -> str | None:
    """A status's value of ``key``, or None."""
    return next((kv.value for kv in status.values if kv.key == key), None)


def run_stops(stops: int = 50, mode: str = 'realtime', controller: str = 'ltv',
              seed: int | None = None, lead: float | None = None,
              progress=None, executor_priority: int | None = None, started=None
              ) -> tuple[list[StopResult], float]:
    """Start a suite, make ``stops`` random moves each stopped at a random instant.

    :param mode: the plant's (``fast``: at ``real_time_factor`` 1).
    :param lead: trajectory_generator's ``handoff_lead`` [s] (None: its default).
    :param executor_priority: the three nodes' ``executor_priority`` (None: their default).
    :param started: called once the suite is up with each node's executor thread's scheduling,
        ``{'compensator': ('FIFO', 40), ...}`` (the process's main thread spins it).
    :param progress: called with each :class:`StopResult` as it comes.
    :returns: the results and the 1-minute load average at the end.
    :raises RuntimeError: if the suite does not come up or a stop is not answered.
    """
    rng = random.Random(seed)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONPATH=os.pathsep.join(p for p in (str(_ROOT), os.environ.get('PYTHONPATH'))
                                          if p))
    generator = {} if lead is None else {'handoff_lead': lead}
    priority = {} if executor_priority is None else {'executor_priority': executor_priority}
    procs = start_suites(1, controller, env, mode, sections={
        'plant': {'mode': mode, 'real_time_factor': 1.0, **priority},
        'trajectory_generator': {**generator, **priority}, 'compensator': priority})
    client = _Client('/robot1', mode == 'fast')
    results: list[StopResult] = []
    try:
        client.until(lambda: client.node.count_subscribers('goal') >= 1
                     and client.node.count_publishers('command') >= 1
                     and client.stop.service_is_ready() and client.blade_ns() > 0,
                     'the suite to come up', 90.0)
        settle = time.monotonic() + 3.0   # matched here is not yet matched among the nodes
        while time.monotonic() < settle:
            client.spin()
        if started:
            started({kind: thread_policies(proc.pid)[0][1:]
                     for (_, kind), proc in procs.items()})
        r_now = 0.22
        while len(results) < stops:
            goal = r_now
            while abs(goal - r_now) < 0.08:
                goal = rng.uniform(0.22, 0.58)
            n = len(client.references)
            client.send(goal)
            client.until(lambda: len(client.references) > n, 'the reference', 10.0)
            ref = client.references[n]
            motion = float(trajectory_to_arrays(ref, REFERENCE_JOINTS).points.t[-2])
            fraction = rng.uniform(0.1, 0.9)
            at = stamp_ns(ref.header.stamp) + int(fraction * motion * _NS)
            client.until(lambda: client.blade_ns() >= at, 'the stop instant', 10.0)
            call_ns = client.node.get_clock().now().nanoseconds
            future = client.stop.call_async(Trigger.Request())
            client.until(future.done, 'the stop service to answer', 10.0)
            answer = future.result().message
            client.until(lambda: len(client.references) > n + 1, 'the stop reference', 5.0)
            # a stop whose replacement came late is planned again (STOP_ATTEMPTS in all)
            # (or the move ended before an attempt: then nothing more is planned)
            settle_by = time.monotonic() + 6.0
            client.until(lambda: client.settled(n + 1) or time.monotonic() > settle_by,
                         'the plant\'s word on the stop', 10.0)
            stops_sent = client.references[n + 1:]
            taken = [ref for ref in stops_sent
                     if client.word(stamp_ns(ref.header.stamp)) == 'taken']
            stop = taken[0] if taken else stops_sent[-1]
            first_delay = (stamp_ns(stops_sent[0].header.stamp) - call_ns) / _NS
            handoff = stamp_ns(stop.header.stamp)
            points = trajectory_to_arrays(stop, REFERENCE_JOINTS).points
            stop_time = minimum_stop_time(float(points.v[0, 0]), float(points.a[0, 0]),
                                          RADIAL_LIMITS)
            rest = float(points.p[-1, 0])
            rest_ns = handoff + int(round(stop_time * _NS))
            end = rest_ns + int(WATCH * _NS)
            client.until(lambda: client.blade_ns() >= end, 'the stop to rest', 10.0)
            _, r = client.blade(rest_ns)
            comp = client.status(REFERENCE_STAMP, handoff)
            compute, cpu = (next((float(_value(s, key)) for s in comp
                                  if _value(s, key) is not None), None)
                            for key in (COMPUTE_MS, 'cpu_ms'))
            result = StopResult(goal, fraction, (handoff - call_ns) / _NS, stop_time, compute,
                                cpu, bool(taken),
                                float(np.max(np.abs(r - rest))) if r.size else None, answer,
                                len(stops_sent), first_delay,
                                client.chain(call_ns, stamp_ns(stops_sent[0].header.stamp)))
            results.append(result)
            if progress:
                progress(result)
            r_now = rest if taken else goal
            # the stop reference's settle tail (or the move's), so the next goal starts at rest
            tail = (stamp_ns(stop.header.stamp) + int(float(points.t[-1]) * _NS) if taken else
                    stamp_ns(ref.header.stamp) + int(float(trajectory_to_arrays(
                        ref, REFERENCE_JOINTS).points.t[-1]) * _NS))
            client.until(lambda: client.blade_ns() >= tail, 'the settle tail', 10.0)
        load = os.getloadavg()[0]
    finally:
        client.close()
        stop_suites(procs)
    return results, load
