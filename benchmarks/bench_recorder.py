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

"""Does the recorder keep up with the plant's topics at 1 kHz and 5 kHz each, and at what CPU cost?

Run from the repository root with ``python -m benchmarks.bench_recorder``. For each rate R
(default 1000 and 5000 Hz) it starts two processes on loopback:

* a publisher (this module with ``publish``) sending ``joint_states`` (JointState, 4 joints),
  ``blade_pose`` (PoseStamped), ``blade_imu`` (Imu) and ``/clock`` (Clock), each at R Hz, i.e.
  4R messages/s, reliable, for ``--duration`` seconds once the recorder has subscribed to all
  four; it prints what it published as JSON lines. Its depth is 10 (``--depth``), harsher than
  the plant node's 1000: a reliable writer drops what a starved reader has not acknowledged
  once that many newer samples are queued;
* the recorder, ``python -m frogleg_ros.nodes.recorder`` (or ``--module``) on those topics.

When the publisher is done and the recorder has had a moment to drain, the recorder gets
SIGINT; the bag is then read with :class:`frogleg_ros.bag.BagReader`. Printed per topic:
published, recorded and lost counts, and the recording rate; also the CPU use of the recorder
and of the publisher while it published (of one core; over 100 % is more than one thread), and
the recorder's CPU time per recorded message (all its threads, the middleware's included, from
the first message published until it is stopped, divided by the messages in the bag). CPU per
message depends less on the machine's other load than wall times do, but not at all: a starved
recorder takes bigger batches, and a busy machine slows every instruction a little. ``--load N``
runs N busy-looping processes alongside, stand-ins for a plant simulation competing for the
CPUs. Nothing is asserted; the machine's other load shows in the figures, so compare runs made
side by side. ROS traffic stays on loopback (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) in
``ROS_DOMAIN_ID`` (default 73).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

__all__ = ['main', 'publish']

REPO_ROOT = Path(__file__).resolve().parent.parent
TOPICS = ['joint_states', 'blade_pose', 'blade_imu', '/clock']
JOINTS = ['motor_left', 'motor_right', 'elbow_left', 'elbow_right']
#: How long the recorder may take to subscribe before a run is given up, s.
DISCOVERY_TIMEOUT = 20.0
#: Time given to the recorder after the last message before it is stopped, s.
DRAIN = 2.0


def publish(rate: float, duration: float, depth: int = 10,
            discovery_timeout: float = DISCOVERY_TIMEOUT) -> None:
    """Publish the four topics at ``rate`` Hz each for ``duration`` s; print the counts as JSON.

    ``depth`` is the publishers' keep-last depth: a reliable writer drops what the reader has
    not acknowledged once that many newer samples are queued (when the recorder's DDS threads
    are kept off the CPU), whatever the recorder's own queue depth.

    Waits until every topic has a subscriber, then publishes on a deadline schedule (a late
    period is caught up at once, so the count is ``rate * duration`` unless this process is
    starved for longer than the run).
    """
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PoseStamped
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu, JointState

    rclpy.init()
    node = rclpy.create_node('bench_plant_publisher')
    qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
    joint_states = JointState(name=JOINTS, position=[0.1, -0.1, 1.2, -1.2],
                              velocity=[0.0] * 4, effort=[0.0] * 4)
    pose = PoseStamped()
    pose.header.frame_id = 'base_link'
    imu = Imu()
    imu.header.frame_id = 'blade'
    clock = Clock()
    stamped = [(node.create_publisher(JointState, 'joint_states', qos), joint_states),
               (node.create_publisher(PoseStamped, 'blade_pose', qos), pose),
               (node.create_publisher(Imu, 'blade_imu', qos), imu)]
    clock_publisher = node.create_publisher(Clock, '/clock', qos)
    publishers = [p for p, _ in stamped] + [clock_publisher]
    try:
        give_up = time.monotonic() + discovery_timeout
        while any(p.get_subscription_count() == 0 for p in publishers):
            if time.monotonic() > give_up:
                sys.exit('publisher: no recorder subscribed to all of '
                         f'{[p.topic_name for p in publishers]} within {discovery_timeout} s')
            time.sleep(0.05)
        time.sleep(0.5)  # let reliable matching settle on both sides
        period = 1.0 / rate
        n = int(round(rate * duration))
        begin = time.monotonic()   # CLOCK_MONOTONIC: comparable with the parent's clock
        print(json.dumps({'start': n, 'begin': begin, 'begin_wall_ns': time.time_ns()}),
              flush=True)
        for i in range(n):
            deadline = begin + i * period
            delay = deadline - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            sim_ns = i * 1_000_000  # a 1 kHz plant step per cycle, whatever the wall rate
            stamp = Time(sec=sim_ns // 1_000_000_000, nanosec=sim_ns % 1_000_000_000)
            for publisher, msg in stamped:
                msg.header.stamp = stamp
                publisher.publish(msg)
            clock.clock = stamp
            clock_publisher.publish(clock)
        elapsed = time.monotonic() - begin
        print(json.dumps({'counts': {p.topic_name: n for p in publishers},
                          'elapsed': elapsed}), flush=True)
        time.sleep(0.5)  # keep the writers alive while reliable resends finish
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far, s."""
    with open(f'/proc/{pid}/stat', encoding='ascii') as stat:
        fields = stat.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def run(rate: float, duration: float, workdir: Path, module: str, load: int = 0,
        depth: int = 10, show_log: bool = False) -> None:
    """One publisher/recorder run at ``rate`` Hz per topic; print the figures.

    :param load: busy-looping processes to run alongside (stand-ins for a plant simulation
        competing for the CPUs).
    """
    from frogleg_ros.bag import BagReader

    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO_ROOT), env.get('PYTHONPATH')) if p)
    output = Path(tempfile.mkdtemp(prefix=f'bag_{int(rate)}_load{load}_', dir=workdir)) / 'bag'
    recorder = subprocess.Popen(
        [sys.executable, '-m', module, '--ros-args', '-p', f'output:={output}',
         '-p', f'topics:=[{", ".join(TOPICS)}]'],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(load)]
    publisher = subprocess.Popen(
        [sys.executable, '-m', 'benchmarks.bench_recorder', 'publish', '--rate', str(rate),
         '--duration', str(duration), '--depth', str(depth)],
        env=env, cwd=REPO_ROOT, stdout=subprocess.PIPE, text=True)
    try:
        # the publisher's two JSON lines mark the start and the end of publishing: CPU use is
        # counted between them
        line = publisher.stdout.readline()
        cpu_before = _cpu_seconds(recorder.pid), _cpu_seconds(publisher.pid)
        wall_before = time.monotonic()
        if line:
            line = publisher.stdout.readline()
        wall = time.monotonic() - wall_before
        cpu = [(_cpu_seconds(p.pid) - before) / wall
               for p, before in zip((recorder, publisher), cpu_before)]
        load_average = os.getloadavg()[0]
        publisher.communicate(timeout=30)
        for hog in hogs:
            hog.kill()
            hog.wait()
        if publisher.returncode != 0 or not line:
            recorder.send_signal(signal.SIGINT)
            log, _ = recorder.communicate(timeout=30)
            print(f'R = {rate:g} Hz: publisher failed (exit {publisher.returncode}); '
                  f'recorder log:\n{log}')
            return
        published = json.loads(line)
        time.sleep(DRAIN)
        recorder_cpu_s = _cpu_seconds(recorder.pid) - cpu_before[0]
        recorder.send_signal(signal.SIGINT)
        log, _ = recorder.communicate(timeout=30)
    finally:
        for process in [publisher, recorder] + hogs:
            if process.poll() is None:
                process.kill()
                process.communicate()
    if recorder.returncode != 0:
        print(f'R = {rate:g} Hz: recorder exited with {recorder.returncode}:\n{log}')
        return
    if show_log:
        print(log)
    reader = BagReader(output)
    elapsed = published['elapsed']
    total_published = sum(published['counts'].values())
    total_recorded = 0
    print(f'R = {rate:g} Hz per topic, {total_published / elapsed:.0f} msg/s published for '
          f'{elapsed:.2f} s (publisher depth {depth}), {load} busy process(es) alongside; '
          f'CPU of one core: recorder {cpu[0]:.0%}, publisher {cpu[1]:.0%}; load average '
          f'{load_average:.1f} on {os.cpu_count()} CPUs')
    print(f'  {"topic":<16}{"published":>10}{"recorded":>10}{"lost":>8}{"recorded/s":>12}')
    for topic, sent in published['counts'].items():
        info = reader.topics.get(topic)
        got = info.message_count if info else 0
        total_recorded += got
        print(f'  {topic:<16}{sent:>10}{got:>10}{sent - got:>8}{got / elapsed:>12.0f}')
    print(f'  {"total":<16}{total_published:>10}{total_recorded:>10}'
          f'{total_published - total_recorded:>8}{total_recorded / elapsed:>12.0f}')
    per_message = recorder_cpu_s / total_recorded * 1e6 if total_recorded else float('nan')
    print(f'  recorder CPU per recorded message: {per_message:.1f} us '
          f'({recorder_cpu_s:.2f} s of CPU for {total_recorded} messages, {DRAIN:g} s idle '
          f'after publishing included)')


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark (or, with ``publish``, be its publisher process)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('mode', nargs='?', choices=['bench', 'publish'], default='bench')
    parser.add_argument('--rate', type=float, nargs='+', default=[1000.0, 5000.0],
                        help='messages per second per topic (publish: one value)')
    parser.add_argument('--duration', type=float, default=10.0, help='publishing time, s')
    parser.add_argument('--module', default='frogleg_ros.nodes.recorder',
                        help='recorder module to run with -m')
    parser.add_argument('--log', action='store_true', help="print the recorder's log")
    parser.add_argument('--depth', type=int, default=10,
                        help="the publishers' keep-last depth")
    parser.add_argument('--load', type=int, nargs='+', default=[0],
                        help='busy-looping processes competing for the CPUs (one run each)')
    args = parser.parse_args(argv)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', '73')
    if args.mode == 'publish':
        publish(args.rate[0], args.duration, args.depth)
        return
    print(f'{os.cpu_count()} CPUs; ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]}, '
          f'recorder: python -m {args.module}')
    with tempfile.TemporaryDirectory(prefix='bench_recorder_') as tmp:
        for load in args.load:
            for rate in args.rate:
                run(rate, args.duration, Path(tmp), args.module, load, args.depth, args.log)


if __name__ == '__main__':
    main()
