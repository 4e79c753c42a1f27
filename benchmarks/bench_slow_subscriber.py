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

"""What a slow subscriber to the plant's 1 kHz sensor topics costs a realtime plant.

Run from the repository root with ``python -m benchmarks.bench_slow_subscriber
[--duration 20] [--delay 0.005]``. For each case (no subscriber; a reliable one; a best-effort
one) a realtime plant runs alone in its own process, with, beside it, a subscriber process to
``joint_states``, ``blade_pose`` and ``blade_imu`` (keep last 1000) whose callback takes
``--delay`` s per message, so it falls behind at once. Printed per case: the plant process's
CPU over ``--duration`` s, and its lag (its summary line: mean, p99, max, samples later than
2 ms). No asserts: the reader compares (doc/interfaces.md, QoS).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import subprocess
import sys
import time

from frogleg_ros.clients.fleet import cpu_ticks, summary_fields

__all__ = ['main']

ROOT = Path(__file__).resolve().parent.parent
_TICK = os.sysconf('SC_CLK_TCK')
_SUBSCRIBER = r'''
import sys, time
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
reliability = (ReliabilityPolicy.RELIABLE if sys.argv[1] == 'reliable'
               else ReliabilityPolicy.BEST_EFFORT)
delay = float(sys.argv[2])
rclpy.init()
node = rclpy.create_node('slow_subscriber')
for topic, kind in (('joint_states', JointState), ('blade_pose', PoseStamped),
                    ('blade_imu', Imu)):
    node.create_subscription(kind, topic, lambda m: time.sleep(delay),
                             QoSProfile(depth=1000, reliability=reliability))
try:
    rclpy.spin(node)
except BaseException:
    pass
'''


def measure(case: str, duration: float, delay: float) -> str:
    """One case: the plant's CPU and lag as a line."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    plant = subprocess.Popen(
        [sys.executable, '-m', 'frogleg_ros.nodes.plant', '--ros-args', '--params-file',
         str(ROOT / 'config' / 'frogleg.yaml'), '-p', 'mode:=realtime'], env=env,
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, text=True)
    sub = None
    if case != 'none':
        sub = subprocess.Popen([sys.executable, '-c', _SUBSCRIBER, case, str(delay)], env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               stdin=subprocess.DEVNULL)
    try:
        time.sleep(8.0)    # start-up and discovery
        c0, t0 = cpu_ticks(plant.pid), time.monotonic()
        time.sleep(duration)
        share = (cpu_ticks(plant.pid) - c0) / _TICK / (time.monotonic() - t0)
    finally:
        if sub is not None:
            sub.terminate()
            sub.wait()
        plant.terminate()
        out, _ = plant.communicate(timeout=30)
    f = summary_fields(out) or {}
    return (f'{case:>11}: plant {100 * share:.1f} % of a core; lag mean {f.get("mean_lag_ms")} '
            f'ms, p99 {f.get("p99_lag_ms")} ms, max {f.get("max_lag_ms")} ms, later than 2 ms: '
            f'{f.get("late_2ms")} of {f.get("samples")} samples')


def main(argv=None) -> None:
    """Measure the three cases in a row and print a line each."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--duration', type=float, default=20.0, help='seconds measured per case')
    p.add_argument('--delay', type=float, default=0.005,
                   help="the subscriber's time per message [s] (default 0.005)")
    opts = p.parse_args(argv)
    print(f'load average {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} CPUs')
    for case in ('none', 'reliable', 'best_effort'):
        print(measure(case, opts.duration, opts.delay), flush=True)


if __name__ == '__main__':
    main()
