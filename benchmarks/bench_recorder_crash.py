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

"""How much does ``kill -9`` of the recorder lose, at 4 topics x 1 kHz?

Run from the repository root with ``python -m benchmarks.bench_recorder_crash``. Each run starts
the recorder (``python -m frogleg_ros.nodes.recorder``, ``flush_period`` as given, optionally
splitting with ``max_bag_duration``) and :func:`benchmarks.bench_recorder.publish` in another
process: four topics at ``--rate`` Hz each, every message numbered by its header stamp (message
i is stamped i ms; ``/clock`` carries the same). At ``--kill-at`` seconds after publishing
began (plus a random part of a flush period, so that kills land anywhere in the flush cycle)
the recorder gets SIGKILL; the publisher goes on to the end. The bag is then read as a user
would after a crash, salvaged (:class:`frogleg_ros.bag.BagReader` with ``recover=True``, the
same salvage as ``ros2 run frogleg_ros recover``), and per topic printed: messages published
before the kill, recovered, lost among those, and the lost time (the kill time minus the
stamp of the last message recovered), split into how long that message took from its publisher
to the recorder's middleware (its log time is its receipt time) and how long from its receipt
to the kill (waiting in the recorder's queue, at most a drain period unless the recorder is
behind, then taken but not flushed yet: what ``flush_period`` bounds). Also the recorder's CPU
use (of one core) from the start of publishing to the kill and the load average. Nothing is
asserted; the machine's other load shows in the figures (a recorder starved of CPU falls
behind, and what is queued is lost with it).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import tempfile
import time

from benchmarks.bench_recorder import _cpu_seconds, REPO_ROOT, TOPICS

__all__ = ['main', 'run']


def _index(topic: str, data: bytes) -> int:
    """The message number of a benchmark message (its stamp in ms)."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu, JointState
    types = {'/joint_states': JointState, '/blade_pose': PoseStamped, '/blade_imu': Imu,
             '/clock': Clock}
    msg = deserialize_message(data, types[topic])
    stamp = msg.clock if topic == '/clock' else msg.header.stamp
    return (stamp.sec * 1_000_000_000 + stamp.nanosec) // 1_000_000


def run(rate: float, duration: float, kill_at: float, flush_period: float,
        max_bag_duration: float, workdir: Path) -> dict:
    """One publisher/recorder run killed at ``kill_at`` s; returns the figures."""
    from frogleg_ros.bag import BagReader

    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO_ROOT), env.get('PYTHONPATH')) if p)
    output = Path(tempfile.mkdtemp(prefix='crash_', dir=workdir)) / 'bag'
    recorder = subprocess.Popen(
        [sys.executable, '-m', 'frogleg_ros.nodes.recorder', '--ros-args',
         '-p', f'output:={output}', '-p', f'topics:=[{", ".join(TOPICS)}]',
         '-p', f'flush_period:={flush_period}', '-p', f'max_bag_duration:={max_bag_duration}'],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    publisher = subprocess.Popen(
        [sys.executable, '-m', 'benchmarks.bench_recorder', 'publish', '--rate', str(rate),
         '--duration', str(duration), '--depth', '1000'],
        env=env, cwd=REPO_ROOT, stdout=subprocess.PIPE, text=True)
    try:
        line = publisher.stdout.readline()
        if not line:
            raise RuntimeError('the publisher did not start (no recorder subscribed?)')
        started = json.loads(line)
        begin, begin_wall_ns = started['begin'], started['begin_wall_ns']
        cpu_before = _cpu_seconds(recorder.pid)
        wall_before = time.monotonic()
        kill_time = begin + kill_at + random.uniform(0.0, flush_period)
        time.sleep(max(kill_time - time.monotonic(), 0.0))
        cpu = (_cpu_seconds(recorder.pid) - cpu_before) / (time.monotonic() - wall_before)
        killed, killed_wall_ns = time.monotonic(), time.time_ns()
        recorder.send_signal(signal.SIGKILL)
        recorder.wait(timeout=30)
        publisher.communicate(timeout=duration + 60)
    finally:
        for process in (publisher, recorder):
            if process.poll() is None:
                process.kill()
                process.communicate()
    published_by_kill = int((killed - begin) * rate) + 1   # messages 0..n-1 were due
    reader = BagReader(output, recover=True)
    found: dict[str, set[int]] = {t if t.startswith('/') else '/' + t: set() for t in TOPICS}
    taken: dict[str, dict[int, int]] = {topic: {} for topic in found}   # index -> log time
    for topic, _, log_ns, data in reader.messages():
        index = _index(topic, data)
        found[topic].add(index)
        taken[topic][index] = log_ns
    per_topic = {}
    for topic, indices in found.items():
        before = {i for i in indices if i < published_by_kill}
        last = max(before) if before else -1
        # the loss is the last recovered message's way to the recorder (publish to receipt,
        # its log time) plus the time from its receipt to the kill (queued, then not flushed)
        log_ns = taken[topic].get(last, killed_wall_ns)
        published_ns = begin_wall_ns + int(last * 1e9 / rate)
        per_topic[topic] = {
            'published_before_kill': published_by_kill,
            'recovered': len(before),
            'lost': published_by_kill - len(before),
            'lost_s': (published_by_kill - 1 - last) / rate,
            'unflushed_s': (killed_wall_ns - log_ns) * 1e-9,
            'delivery_s': (log_ns - published_ns) * 1e-9,
        }
    return {'kill_at_s': killed - begin, 'recorder_cpu': cpu, 'topics': per_topic,
            'files': [p.name for p in reader.files],
            'salvaged_files': [s.path.name for s in reader.salvaged]}


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rate', type=float, default=1000.0, help='messages/s per topic')
    parser.add_argument('--duration', type=float, default=6.0, help='publishing time, s')
    parser.add_argument('--kill-at', type=float, default=3.0,
                        help='SIGKILL this long after publishing began (plus up to one flush '
                             'period at random), s')
    parser.add_argument('--flush-period', type=float, nargs='+', default=[0.25],
                        help="the recorder's flush_period, s (one set of runs each)")
    parser.add_argument('--max-bag-duration', type=float, default=1.0,
                        help="the recorder's max_bag_duration, s (0: no split)")
    parser.add_argument('--runs', type=int, default=3, help='runs per flush period')
    args = parser.parse_args(argv)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', '73')
    print(f'{os.cpu_count()} CPUs; {len(TOPICS)} topics x {args.rate:g} Hz; SIGKILL about '
          f'{args.kill_at:g} s into publishing; max_bag_duration {args.max_bag_duration:g} s')
    with tempfile.TemporaryDirectory(prefix='bench_recorder_crash_') as tmp:
        for flush_period in args.flush_period:
            worst = 0.0
            for k in range(args.runs):
                result = run(args.rate, args.duration, args.kill_at, flush_period,
                             args.max_bag_duration, Path(tmp))
                lost_s = max(t['lost_s'] for t in result['topics'].values())
                lost = sum(t['lost'] for t in result['topics'].values())
                worst = max(worst, lost_s)
                print(f'flush_period {flush_period:g} s, run {k + 1}: killed at '
                      f'{result["kill_at_s"]:.3f} s; lost {lost} messages, at most '
                      f'{lost_s:.3f} s per topic; recorder CPU {result["recorder_cpu"]:.0%}; '
                      f'load average {os.getloadavg()[0]:.1f}; '
                      f'files {result["files"]} (salvaged {result["salvaged_files"]})')
                for topic, t in result['topics'].items():
                    print(f'    {topic:<16} published {t["published_before_kill"]:>6}  '
                          f'recovered {t["recovered"]:>6}  lost {t["lost"]:>5} '
                          f'({t["lost_s"]:.3f} s = {t["delivery_s"]:.3f} s to receipt + '
                          f'{t["unflushed_s"]:.3f} s received, not on disk)')
            print(f'flush_period {flush_period:g} s: worst loss {worst:.3f} s over '
                  f'{args.runs} runs')


if __name__ == '__main__':
    main()
