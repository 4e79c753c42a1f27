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
wall clock, from publishing each goal to the arrival of the command it causes. Goals are sent
with busy_policy queue; each waits for the previous command so the compensator is idle.
These two station moves repeat, so after the first two the compensator's command cache
(``command_cache_size``) answers them; ``--moves new`` makes every goal a move never seen
(each 0.5 mm shorter), which times the FBS solve itself.

The command is taken as the plant takes it, raw (its CDR bytes, read afterwards with
:func:`frogleg_ros.core.wire.read_joint_trajectory`); ``--typed`` subscribes with the message type
instead, so the time also includes rclpy building this process's Python message of every
point (~0.5-1 ms for 121 points). It prints the load average before and after (the machine's
other work inflates wall times), the compensator's own ``compute_ms`` from /diagnostics, and
the CPU time of each stage of the path measured in this process (the same calls the nodes
make, ``time.thread_time``, so other processes' load inflates them less than wall times).

    python -m benchmarks.bench_latency [--goals 200] [--moves stations|new] [--typed]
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
TARGET_P95_MS = 5.0


def _stage_cpu(runs: int = 60) -> list[tuple[str, float, float]]:
    """CPU time [ms] (median, 95th percentile) of each stage between a goal and its command,
    run in this process with the nodes' calls and default parameters, alternating the
    benchmark's two moves."""
    from rclpy.serialization import deserialize_message, serialize_message
    from trajectory_msgs.msg import JointTrajectory

    from frogleg_ros.compensation.motor_limits import check_motor_limits
    from frogleg_ros.compensation.feedforward import (command_points, command_splines,
                                                      compensator_settings, identified_model,
                                                      sample_reference)
    from frogleg_ros.core.messages import (arrays_to_trajectory, COMMAND_JOINTS, REFERENCE_JOINTS,
                                           trajectory_bytes, trajectory_to_arrays)
    from frogleg_ros.planning.reference import goal_to_polar, plan_goal, reference_points
    from frogleg_ros.core.robot_description import RobotDescription
    from frogleg_ros.core.wire import read_joint_trajectory
    description = RobotDescription.from_params_file(ROOT / 'config' / 'frogleg.yaml')
    model = identified_model(description, ROOT / 'config' / 'identified.yaml')
    spec, settings = compensator_settings(model, 'ltv', 0.40, 5, 0.02, 'zoh', 0.001)
    times: dict[str, list[float]] = {}

    def timed(name, fn):
        begin = time.thread_time()
        out = fn()
        times.setdefault(name, []).append((time.thread_time() - begin) * 1e3)
        return out

    for i in range(runs + 5):
        start, goal = (0.22, 0.58) if i % 2 == 0 else (0.58, 0.22)
        polar = timed('generator: goal_to_polar', lambda: goal_to_polar(goal, 0.0, description))
        moves = timed('generator: plan_goal (ruckig)', lambda: plan_goal((start, 0.0), polar))
        points = timed('generator: reference_points', lambda: reference_points(moves[0], 0.5))
        msg = timed('generator: reference message', lambda: arrays_to_trajectory(
            0.0, REFERENCE_JOINTS, *points, frame_id='frogleg_base'))
        data = timed('generator: serialize (publish)', lambda: serialize_message(msg))
        got = timed('compensator: deserialize (take)',
                    lambda: deserialize_message(data, JointTrajectory))
        ref = timed('compensator: trajectory_to_arrays',
                    lambda: trajectory_to_arrays(got, REFERENCE_JOINTS).points)
        _, r, theta = timed('compensator:   sample_reference',
                            lambda: sample_reference(ref, 0.001))
        timed('compensator:   FBS (command_splines)',
              lambda: command_splines(model, r, theta, spec, settings, 0.001))
        cmd = timed('compensator: command_points (the two above + knots)',
                    lambda: command_points(model, ref, spec, settings, 0.001))
        timed('compensator: check_motor_limits', lambda: check_motor_limits(cmd, 5.0, 200.0))
        raw = timed('compensator: command bytes', lambda: trajectory_bytes(
            got.header.stamp, COMMAND_JOINTS, *cmd, frame_id='frogleg_base'))
        timed('plant: read_joint_trajectory', lambda: read_joint_trajectory(raw))
        timed('(--typed) deserialize the command',
              lambda: deserialize_message(raw, JointTrajectory))
    return [(name, float(np.median(v[5:])), float(np.percentile(v[5:], 95)))
            for name, v in times.items()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--goals', type=int, default=200,
                    help='goals timed (after two that warm the nodes up); a 95th percentile of '
                    '40 is their second largest, and it moved by 1.8 ms between runs a minute '
                    'apart, so the default takes it from the ten largest of 200')
    ap.add_argument('--controller', default='ltv')
    ap.add_argument('--moves', choices=('stations', 'new'), default='stations',
                    help='stations: back and forth between 220 and 580 mm, every move one the '
                    'compensator has seen (its command cache answers after the first two); '
                    'new: each goal 0.5 mm further in, a move never seen (nothing cached, the '
                    'B-spline basis built for a new length too)')
    ap.add_argument('--typed', action='store_true',
                    help='subscribe to the command with its message type (rclpy deserializes '
                    'it before the time is taken) instead of raw')
    opts = ap.parse_args()
    load_before = os.getloadavg()
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    env.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 100 + 1))
    os.environ.update(env)
    ns = f'/bench{os.getpid()}'
    cfg = str(ROOT / 'config' / 'frogleg.yaml')
    from frogleg_ros.clients.processes import write_overrides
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
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from rclpy.executors import SingleThreadedExecutor
    from trajectory_msgs.msg import JointTrajectory

    from frogleg_ros.core.wire import read_joint_trajectory
    rclpy.init()
    node = rclpy.create_node('bench_latency', namespace=ns)
    got = []
    compute_ms = []
    cached = []
    accepted = {}      # command stamp -> the plant's 'command accepted' status stamp [ns]

    def stamp_of(m) -> str:
        return f'{m.header.stamp.sec}.{m.header.stamp.nanosec:09d}'
    if opts.typed:
        node.create_subscription(JointTrajectory, 'command', lambda m: got.append(
            (time.perf_counter(), len(m.points), stamp_of(m))), 10)
    else:
        def on_command(data: bytes) -> None:
            arrived = time.perf_counter()
            m = read_joint_trajectory(data)
            got.append((arrived, len(m.points), stamp_of(m)))
        node.create_subscription(JointTrajectory, 'command', on_command, 10, raw=True)

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == f'{ns}/compensator':
                compute_ms.extend(float(kv.value) for kv in status.values
                                  if kv.key == 'compute_ms')
                cached.extend(kv.value == 'true' for kv in status.values if kv.key == 'cached')
            elif status.name == f'{ns}/plant' and status.message == 'command accepted':
                values = {kv.key: kv.value for kv in status.values}
                sec, nanosec = values['received'].split('.')
                accepted[values['command_stamp']] = (
                    int(sec) * 1_000_000_000 + int(nanosec),
                    msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 100)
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
        sent = []          # (goal published [ns, system clock], its command's stamp)
        cpu_before = None
        for i in range(opts.goals + 2):
            if i == 2:
                cpu_before = [_process_cpu(p.pid) for p in procs]
            msg = PoseStamped()
            msg.header.frame_id = 'frogleg_base'
            step = 0.0005 * i if opts.moves == 'new' else 0.0
            msg.pose.position.x = 0.58 - step if i % 2 == 0 else 0.22 + step
            msg.pose.orientation.w = 1.0
            n = len(got)
            t0 = time.perf_counter()
            t0_ns = time.time_ns()
            pub.publish(msg)
            deadline = time.monotonic() + 10
            while len(got) == n and time.monotonic() < deadline:
                ex.spin_once(timeout_sec=0.001)
            if len(got) == n:
                raise SystemExit(f'no command for goal {i}')
            if i >= 2:          # the first two warm the nodes up
                lat.append(got[-1][0] - t0)
                points.append(got[-1][1])
                sent.append((t0_ns, got[-1][2]))
        cpu_used = [_process_cpu(p.pid) - c for p, c in zip(procs, cpu_before)]
        end = time.monotonic() + 2.0      # the last command's /diagnostics statuses
        while time.monotonic() < end and (len(compute_ms) < opts.goals + 2 or any(
                stamp not in accepted for _, stamp in sent)):
            ex.spin_once(timeout_sec=0.01)
        load_after = os.getloadavg()
        lat_ms = np.array(lat) * 1e3
        how = 'typed subscription' if opts.typed else 'raw subscription, as the plant takes it'
        moves = ('between two stations, 220 <-> 580 mm' if opts.moves == 'stations' else
                 'each a new one, 220-580 mm shrinking by 0.5 mm a goal')
        hit = sum(cached[2:])
        print(f'goal -> first command ({opts.controller}, moves {moves}, {len(lat)} goals, '
              f'{int(np.median(points))} points per command, separate processes, {how}; '
              f'{hit} of {len(cached[2:])} commands from the compensator\'s cache):')
        print(f'  median {np.median(lat_ms):.1f} ms, 95th percentile '
              f'{np.percentile(lat_ms, 95):.1f} ms, max {lat_ms.max():.1f} ms '
              f'(target: 95th percentile <= {TARGET_P95_MS:g} ms)')
        for i, what in enumerate(('in the plant\'s command callback (its status\'s '
                                  '`received`', 'checked and scheduled by the plant (its '
                                  'status\'s stamp')):
            took = np.array([(accepted[stamp][i] - t0_ns) * 1e-6 for t0_ns, stamp in sent
                             if stamp in accepted])
            if took.size:
                print(f'  goal -> command {what}, the system clock, {took.size} of '
                      f'{len(sent)}): median {np.median(took):.1f} ms, 95th percentile '
                      f'{np.percentile(took, 95):.1f} ms, max {took.max():.1f} ms')
        if compute_ms:
            c = np.array(compute_ms[2:] or compute_ms)
            print(f'  compensator compute_ms (its callback, wall): median {np.median(c):.2f} ms, '
                  f'95th percentile {np.percentile(c, 95):.2f} ms')
        per_goal = ', '.join(f'{name} {used / len(lat) * 1e3:.2f} ms' for name, used in
                             zip(('plant', 'trajectory_generator', 'compensator'), cpu_used))
        print('  CPU time of each process while the goals ran, per goal (/proc; the plant '
              f'samples at 1 kHz throughout, the generator takes its joint_states): {per_goal}')
        print(f'  load average (1, 5, 15 min) before {_load(load_before)}, after '
              f'{_load(load_after)} on {os.cpu_count()} CPUs')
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
    print('CPU time per stage, in this process (ms, median and 95th percentile of 60):')
    for name, median, p95 in _stage_cpu():
        print(f'  {name:52s} {median:6.3f} {p95:6.3f}')


def _process_cpu(pid: int) -> float:
    """User + system CPU time [s] of a process so far, from /proc/<pid>/stat."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _load(values) -> str:
    return ' '.join(f'{v:.1f}' for v in values)


if __name__ == '__main__':
    main()
