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

"""Goal to first command message, with the nodes in separate processes.

Starts plant (realtime mode: trajectory_generator plans from its joint_states),
trajectory_generator and compensator (LTV FBS) as processes, then publishes goals
alternating between 220 and 580 mm (full-range moves, ~2,400 samples each) and times, on the
wall clock, from publishing each goal to receiving the command it causes. Goals are sent
with busy_policy queue; each waits for the previous command so the compensator is idle.

    python -m benchmarks.bench_latency [--goals 40]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--goals', type=int, default=40)
    ap.add_argument('--controller', default='ltv')
    opts = ap.parse_args()
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    env.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 100 + 1))
    os.environ.update(env)
    ns = f'/bench{os.getpid()}'
    cfg = str(ROOT / 'config' / 'frogleg.yaml')
    from frogleg_ros.tools.run_suite import write_overrides
    import tempfile
    ov = write_overrides(Path(tempfile.mkdtemp()) / 'overrides.yaml',
                         {'compensator': {'controller': opts.controller},
                          'plant': {'mode': 'realtime'}})
    procs = [subprocess.Popen([sys.executable, '-m', f'frogleg_ros.nodes.{name}', '--ros-args',
                               '--params-file', cfg, '--params-file', str(ov),
                               '-r', f'__ns:={ns}'], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for name in ('plant', 'trajectory_generator', 'compensator')]
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.executors import SingleThreadedExecutor
    from trajectory_msgs.msg import JointTrajectory
    rclpy.init()
    node = rclpy.create_node('bench_latency', namespace=ns)
    got = []
    node.create_subscription(JointTrajectory, 'command',
                             lambda m: got.append((time.perf_counter(), len(m.points))), 10)
    pub = node.create_publisher(PoseStamped, 'goal', 10)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        deadline = time.monotonic() + 30
        while (node.count_subscribers('goal') < 1 or node.count_publishers('command') < 1):
            if time.monotonic() > deadline:
                raise SystemExit('nodes did not come up')
            ex.spin_once(timeout_sec=0.05)
        # matched here is not yet matched there: the compensator's command writer can take
        # 1-2 s to discover this subscriber, and a command sent before that is lost
        settle = time.monotonic() + 3.0
        while time.monotonic() < settle:
            ex.spin_once(timeout_sec=0.05)
        lat = []
        points = []
        for i in range(opts.goals + 2):
            msg = PoseStamped()
            msg.header.frame_id = 'frogleg_base'
            msg.pose.position.x = 0.58 if i % 2 == 0 else 0.22
            msg.pose.orientation.w = 1.0
            n = len(got)
            t0 = time.perf_counter()
            pub.publish(msg)
            deadline = time.monotonic() + 10
            while len(got) == n and time.monotonic() < deadline:
                ex.spin_once(timeout_sec=0.001)
            if len(got) == n:
                raise SystemExit(f'no command for goal {i}')
            if i >= 2:          # the first two warm the nodes up
                lat.append(got[-1][0] - t0)
                points.append(got[-1][1])
        lat_ms = np.array(lat) * 1e3
        print(f'goal -> first command ({opts.controller}, full-range moves, {len(lat)} goals, '
              f'{int(np.median(points))} points per command, separate processes):')
        print(f'  median {np.median(lat_ms):.1f} ms, 95th percentile '
              f'{np.percentile(lat_ms, 95):.1f} ms, max {lat_ms.max():.1f} ms '
              f'(target: 95th percentile < 50 ms)')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        for p in procs:
            p.send_signal(signal.SIGINT)
        for p in procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()


if __name__ == '__main__':
    main()
