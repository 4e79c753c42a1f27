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

"""Does the plant node keep 1 kHz in realtime mode, publishing every sample on time?

Run from the repository root with ``python -m benchmarks.bench_plant_realtime [--duration 60]``.
The plant runs as its own process (``python -m frogleg_ros.nodes.plant --ros-args -p
mode:=realtime``, in a namespace of its own, discovery on loopback). This process subscribes
``joint_states``, ``blade_pose`` and ``blade_imu`` (raw, reading only the header stamps),
counts every message and checks that consecutive stamps are exactly one control period apart,
and for the first 60 % of the run sends ``command`` moves 220 <-> 580 mm (Eq. 11 limits, 0.5 s
settle) every 4 s. After ``--duration`` seconds from the run's start it stops the plant with
SIGINT and reads the summary line the plant prints.

Printed: the plant's own lag (how late after its due wall time a sample was published: max,
mean, p99, samples later than 2 ms), the receive latency seen here (receive time - stamp: the
lag plus the transport, over the run: from 0.1 s after every topic's first sample until the
plant is asked to stop; this process plans its moves before it takes any sample), samples
published per topic against the expected duration / period, messages received and stamp gaps
per topic, and the plant's CPU use. No asserts: the targets
(lag within 2 ms, every sample published) are for the reader to compare.

``--mode fast`` measures the fast mode instead: moves are sent back to back (each when the
previous one's end has been received), and it prints the speed-up over real time while
executing and while idle, and whether every sample reached the subscriber.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import re
import resource
import signal
import struct
import subprocess
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core.messages import arrays_to_trajectory, COMMAND_JOINTS
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.planning.trajectory import plan_move

__all__ = ['main', 'motor_command']

REPO_ROOT = Path(__file__).resolve().parent.parent
DT_NS = 1_000_000
TOPICS = {'joint_states': JointState, 'blade_pose': PoseStamped, 'blade_imu': Imu}
MOVE_PERIOD = 4.0        # s between move starts
MOVING_FRACTION = 0.6    # moves are sent during this first part of the run
MATCHING_SAMPLES = 100   # samples of every topic taken before the run starts
_HEADER = struct.Struct('<iI')   # after the 4-byte CDR encapsulation: stamp sec, nanosec


def motor_command(model: FrogLegModel, r_start: float, r_goal: float, start_ns: int,
                  settle: float = 0.5, spacing: float = 0.01) -> JointTrajectory:
    """The uncompensated motor command of an r move: the jerk-limited reference through
    inverse kinematics, as points (p, v, a) every ``spacing`` s and at the breakpoints."""
    profile = plan_move(r_start, r_goal)
    grid = np.arange(0.0, profile.duration, spacing)
    near = np.abs(grid[:, None] - profile.breakpoints[None, :]).min(axis=1) < 1e-3
    t = np.union1d(grid[~near], profile.breakpoints)
    r, rd, rdd = profile.evaluate(t)
    phi = model.half_angle(r)
    jac, hess = model.radial_jacobian(phi), model.radial_hessian(phi)
    phid = rd / jac
    phidd = (rdd - hess * phid**2) / jac
    t = np.append(t, profile.duration + settle)
    phi, phid, phidd = np.append(phi, phi[-1]), np.append(phid, 0.0), np.append(phidd, 0.0)
    msg = arrays_to_trajectory(0.0, COMMAND_JOINTS, t, np.stack([phi, -phi], 1),
                               np.stack([phid, -phid], 1), np.stack([phidd, -phidd], 1))
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(start_ns, 1_000_000_000)
    return msg


class StampChecker:
    """Counts raw messages of one topic and checks their stamps step by one period."""

    def __init__(self, clock) -> None:
        self.clock = clock
        self.count = 0
        self.first = None
        self.last = None
        self.gaps = 0          # places where the step is not one period
        self.missing = 0       # samples skipped over at those places
        self.backwards = 0
        self.latency = []      # receive time - stamp [ns], every message
        self.run_from = 0      # messages received before the run started (while matching)
        self.run_to = None     # messages received before the plant was asked to stop

    def __call__(self, data: bytes) -> None:
        sec, nsec = _HEADER.unpack_from(data, 4)
        stamp = sec * 1_000_000_000 + nsec
        self.latency.append(time.time_ns() - stamp)
        if self.last is not None:
            step = stamp - self.last
            if step != DT_NS:
                self.gaps += 1
                if step > DT_NS:
                    self.missing += step // DT_NS - 1
                else:
                    self.backwards += 1
        else:
            self.first = stamp
        self.last = stamp
        self.count += 1


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--host-baseline', type=float, default=0.0, metavar='SECONDS',
                   help='after the run, measure the host\'s own timer jitter this long '
                        '(benchmarks.host_timer; 0: skip)')
    p.add_argument('--duration', type=float, default=60.0,
                   help='seconds to run, from 0.1 s after every topic\'s first sample '
                   '(default 60)')
    p.add_argument('--mode', choices=('realtime', 'fast'), default='realtime',
                   help='fast: measure the speed-up while executing instead (moves back to '
                   'back, each sent when the previous one has ended)')
    p.add_argument('--nice', type=int, default=0,
                   help='niceness increment of the plant process (negative, as root: more '
                   'priority than the other load on the machine; default 0)')
    p.add_argument('--real-time-factor', type=float, default=0.0,
                   help='fast mode: the plant\'s real_time_factor (default 0: unlimited)')
    p.add_argument('--cpu-dma-latency', type=int, default=None, metavar='US',
                   help='hold /dev/cpu_dma_latency at US microseconds during the run '
                   '(benchmarks.host_timer.hold_cpu_dma_latency; default: leave it)')
    return p.parse_args(argv)


def _child_setup(nice: int) -> None:
    # a shell that started this benchmark in the background ignores SIGINT, and the child
    # would inherit that
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    if nice:
        os.nice(nice)


def _executor(context):
    try:
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    except ImportError:
        return SingleThreadedExecutor(context=context)


def main(argv=None) -> None:
    """Run the benchmark and print its figures."""
    from benchmarks.host_timer import hold_cpu_dma_latency
    opts = parse_args(argv)
    with hold_cpu_dma_latency(opts.cpu_dma_latency) as held:
        print(held, flush=True)
        _run(opts)


def _run(opts) -> None:
    ns = f'/bench_plant_rt{os.getpid()}'
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONPATH=os.pathsep.join(p for p in (str(REPO_ROOT),
                                                      os.environ.get('PYTHONPATH')) if p))
    env.setdefault('ROS_DOMAIN_ID', '82')
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                      ROS_DOMAIN_ID=env['ROS_DOMAIN_ID'])
    plant = subprocess.Popen(
        [sys.executable, '-m', 'frogleg_ros.nodes.plant', '--ros-args', '-p',
         f'mode:={opts.mode}', '-p', f'real_time_factor:={opts.real_time_factor}',
         '-r', f'__ns:={ns}'], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL, text=True,
        preexec_fn=lambda: _child_setup(opts.nice))
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node('bench_plant_realtime', namespace=ns, context=context)
    checkers = {name: StampChecker(node.get_clock()) for name in TOPICS}
    for name, msg_type in TOPICS.items():
        node.create_subscription(msg_type, name, checkers[name], QoSProfile(depth=1000),
                                 raw=True)
    diagnostics = []
    node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: diagnostics.extend(
        s for s in m.status if s.name == f'{ns}/plant'), 100)
    command = node.create_publisher(JointTrajectory, 'command', QoSProfile(depth=10))
    model = FrogLegModel()
    executor = _executor(context)
    executor.add_node(node)
    output = ('', '')
    goals = (0.58, 0.22)
    # both moves planned before any sample is taken, so that this subscriber does not stop
    # taking samples to plan one (tens of ms) while the plant publishes
    planned = [motor_command(model, goals[(k + 1) % 2], goals[k % 2], 0) for k in (0, 1)]
    try:
        deadline = time.monotonic() + 30.0
        # the first samples after a match come late while the reliable handshake ends
        while (min(c.count for c in checkers.values()) < MATCHING_SAMPLES
               or command.get_subscription_count() == 0):
            if time.monotonic() > deadline or plant.poll() is not None:
                raise RuntimeError('the plant did not start: ' + ''.join(plant.communicate()))
            executor.spin_once(timeout_sec=0.05)
        for checker in checkers.values():
            checker.run_from = checker.count
        t_start = time.monotonic()
        moves = 0
        fast = opts.mode == 'fast'
        end_ns = 0    # fast mode: when the last command ends (simulated time)
        while (elapsed := time.monotonic() - t_start) < opts.duration:
            if fast:
                due = (elapsed < MOVING_FRACTION * opts.duration
                       and checkers['joint_states'].last >= end_ns)
            else:
                due = (elapsed >= 1.0 + moves * MOVE_PERIOD
                       and elapsed < MOVING_FRACTION * opts.duration - MOVE_PERIOD + 1.0)
            if due:
                now_ns = (checkers['joint_states'].last if fast
                          else node.get_clock().now().nanoseconds)
                msg = planned[moves % 2]
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(
                    now_ns + 100 * DT_NS, 1_000_000_000)
                end_ns = now_ns + 100 * DT_NS + int(msg.points[-1].time_from_start.sec * 1e9
                                                    + msg.points[-1].time_from_start.nanosec)
                command.publish(msg)
                moves += 1
            executor.spin_once(timeout_sec=0.05)
        for checker in checkers.values():
            checker.run_to = checker.count
        plant.send_signal(signal.SIGINT)
        # keep taking (and counting) samples while the plant stops; its output is read aside
        exited = []
        reader = threading.Thread(target=_read_until_exit, args=(plant, exited), daemon=True)
        reader.start()
        while reader.is_alive():
            executor.spin_once(timeout_sec=0.01)
        if not exited:
            raise RuntimeError('the plant did not stop within 30 s of SIGINT')
        output = exited[0]
        drain = time.monotonic() + 1.0
        while time.monotonic() < drain:
            executor.spin_once(timeout_sec=0.05)
    finally:
        if plant.poll() is None:
            plant.kill()
            output = plant.communicate()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    report(opts, moves, checkers, diagnostics, output, usage)


def _read_until_exit(process: subprocess.Popen, into: list) -> None:
    """Append ``process``'s (stdout, stderr) to ``into`` once it exits (nothing after 30 s)."""
    try:
        into.append(process.communicate(timeout=30))
    except subprocess.TimeoutExpired:
        pass


def report(opts, moves, checkers, diagnostics, output, usage) -> None:
    duration = opts.duration
    stdout, stderr = output
    summary = next((line for line in stdout.splitlines() if line.startswith('plant summary')),
                   None)
    expected = int(round(duration * 1e9 / DT_NS))
    if opts.mode == 'fast':
        print(f'plant fast mode, real_time_factor {opts.real_time_factor:g}, {duration:g} s '
              f'of wall time, {moves} moves 220 <-> 580 mm back to back in the first '
              f'{MOVING_FRACTION:.0%}')
    else:
        print(f'plant realtime, 1 kHz, {duration:g} s ({expected} samples expected per '
              f'topic), {moves} moves 220 <-> 580 mm in the first {MOVING_FRACTION:.0%}'
              + (f', plant niceness {opts.nice:+d}' if opts.nice else ''))
    print(f'load average at the end: {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} '
          'CPUs')
    if opts.host_baseline > 0:
        from benchmarks.host_timer import describe, timer_jitter
        print(describe(timer_jitter(opts.host_baseline), opts.host_baseline))
    if summary is None:
        print('the plant printed no summary line; its stderr:\n' + stderr[-3000:])
        return
    fields = dict(re.findall(r'(\w+)=([-\d.]+)', summary))
    if opts.mode == 'fast':
        report_fast(fields, checkers, diagnostics, summary, usage)
        return
    print(f'plant lag (published - due, wall): max {fields["max_lag_ms"]} ms, mean '
          f'{fields["mean_lag_ms"]} ms, p99 {fields["p99_lag_ms"]} ms, samples later than '
          f'2 ms: {fields["late_2ms"]}')
    cpu = usage.ru_utime + usage.ru_stime
    print(f'plant ran {float(fields["sim_time"]):.3f} s simulated, CPU {cpu:.1f} s '
          f'({100 * cpu / max(float(fields["sim_time"]), 1e-9):.0f} % of one core)')
    for name, checker in checkers.items():
        published = int(fields.get(name, -1))
        lat = np.asarray(checker.latency[checker.run_from:checker.run_to]) / 1e6
        span = ((checker.last - checker.first) // DT_NS + 1) if checker.count else 0
        print(f'{name:12s}: published {published} (of the run: {span} in the received span, '
              f'{expected} expected in {duration:g} s); received {checker.count}, missing '
              f'{span - checker.count}, stamp gaps {checker.gaps} ({checker.missing} samples), '
              f'backwards {checker.backwards}; receive latency over the run (messages '
              f'{checker.run_from + 1}-{checker.run_to}) max {lat.max():.3f} ms (message '
              f'{checker.run_from + int(lat.argmax()) + 1}), p99 {np.percentile(lat, 99):.3f} '
              f'ms, median {np.median(lat):.3f} ms')
    levels = {DiagnosticStatus.OK: 'OK', DiagnosticStatus.WARN: 'WARN',
              DiagnosticStatus.ERROR: 'ERROR'}
    counts = {}
    for s in diagnostics:
        counts[levels.get(s.level, s.level)] = counts.get(levels.get(s.level, s.level), 0) + 1
    print(f'plant diagnostics: {counts or "none"}')
    print(summary)
    # the plant's own account of each late iteration: when (s from its first sample), where
    # the time went, and what else ran then (gc passes, command callbacks)
    late = [line for line in stdout.splitlines() if line.startswith('plant late')]
    print('\n'.join(late) if late else 'plant late: none')


def report_fast(fields, checkers, diagnostics, summary, usage) -> None:
    """Fast mode: the speed-up while busy, and whether the subscriber saw every sample."""
    print(f'while executing: {fields["busy_real_time_factor"]} x real time; idle: '
          f'{fields["idle_real_time_factor"]} x')
    for name, checker in checkers.items():
        span = ((checker.last - checker.first) // DT_NS + 1) if checker.count else 0
        print(f'{name:12s}: published {fields.get(name)}; received {checker.count} of the '
              f'{span} in the received span, stamp gaps {checker.gaps} ({checker.missing} '
              'samples)')
    cpu = usage.ru_utime + usage.ru_stime
    print(f'plant CPU {cpu:.1f} s; diagnostics: {len(diagnostics)}')
    print(summary)


if __name__ == '__main__':
    main()
