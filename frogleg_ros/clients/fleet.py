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

"""Several robots on one machine: N namespaced suites, goals sent, each judged by the blade.

Suites ``/robot1`` ... ``/robotN`` each run a plant, a trajectory_generator and a compensator,
every node its own process, in the caller's ROS domain (``config/frogleg.yaml`` plus the
namespace). Once every suite is up, :func:`run_fleet` measures the processes' CPU over an idle
window, then sends each robot a goal every ``goal_period`` (alternating :data:`GOALS`, the
robots staggered over the period), and watches every robot's ``blade_pose`` the way an outside
client would: a goal is **reached** when, after it was sent and after the robot's previous
goal was reached, the blade comes within :data:`REACHED_TOLERANCE` of it (:class:`GoalJudge`).
It also counts the commands each plant said it executed on ``/diagnostics``, reads the
scheduling policy of every thread of every plant (:func:`thread_policies`), and can run
CPU-bound processes beside the fleet (:func:`cpu_hogs`).

Used by ``benchmarks/bench_fleet.py`` (figures) and ``test/test_fleet.py`` (every goal reached).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import tempfile
import time
from typing import Iterator, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile

from frogleg_ros.analysis.recording import decode_poses
from frogleg_ros.core.frames import BASE_FRAME
from frogleg_ros.ros.polled import NotByExecutor, take_raw

__all__ = ['FleetRun', 'GOALS', 'GoalJudge', 'KINDS', 'REACHED_TOLERANCE', 'cpu_hogs',
           'cpu_ticks', 'realtime_threads', 'run_fleet', 'start_suites', 'stop_suites',
           'summary_fields', 'thread_policies']

#: The node executables of one suite, in start order (plants last, so that their lag is not
#: the others' start).
KINDS = ('trajectory_generator', 'compensator', 'plant')
#: The goals each robot alternates between [m] (the paper's full range).
GOALS = (0.58, 0.22)
#: How close the blade must come to a goal to have reached it [m].
REACHED_TOLERANCE = 20e-6
_TICK = os.sysconf('SC_CLK_TCK')
_ROOT = Path(__file__).resolve().parent.parent.parent
_POLICIES = {getattr(os, n): n[6:] for n in ('SCHED_OTHER', 'SCHED_FIFO', 'SCHED_RR',
                                             'SCHED_BATCH', 'SCHED_IDLE') if hasattr(os, n)}


class GoalJudge:
    """Goals sent to one robot, in order, and which of them its blade reached.

    Goal ``j`` counts as reached by the first pose sample that arrives after it was sent and
    after goal ``j - 1`` was reached, within :data:`REACHED_TOLERANCE` of it: each goal needs
    a move of its own, so consecutive goals at different places cannot share one arrival.
    """

    def __init__(self, tolerance: float = REACHED_TOLERANCE) -> None:
        self.tolerance = tolerance
        #: (x, y) of each goal sent [m]
        self.goals: list[tuple[float, float]] = []
        #: how many of them were reached (they are reached in order)
        self.reached = 0

    def sent(self, x: float, y: float = 0.0) -> None:
        """A goal was just sent."""
        self.goals.append((float(x), float(y)))

    def poses(self, x, y) -> None:
        """Blade pose samples received (arrays of x, y [m], in order)."""
        tol = self.tolerance
        for px, py in zip(x.tolist(), y.tolist()):
            if self.reached >= len(self.goals):
                return
            gx, gy = self.goals[self.reached]
            if abs(px - gx) <= tol and abs(py - gy) <= tol:
                self.reached += 1

    @property
    def done(self) -> bool:
        """Every goal sent so far was reached."""
        return self.reached == len(self.goals)


@dataclass
class FleetRun:
    """What :func:`run_fleet` measured.

    :ivar sent, reached, executed: per robot (1..N): goals sent, goals the blade reached,
        commands the plant said it executed.
    :ivar cpu_idle, cpu_moving: per (robot, kind): share of one core over the idle window
        and over the window of goals.
    :ivar policies: per robot: its plant's threads as (name, policy, priority).
    :ivar outputs: per robot: what its plant printed (the summary line, late samples).
    :ivar load: the 1-minute load average at the end of the goals.
    :ivar problems: per robot: the ERROR and WARN statuses its nodes published on
        /diagnostics (name: message), in order, to explain a goal not reached.
    """

    sent: dict[int, int]
    reached: dict[int, int]
    executed: dict[int, int]
    cpu_idle: dict[tuple[int, str], float]
    cpu_moving: dict[tuple[int, str], float]
    policies: dict[int, list[tuple[str, str, int]]]
    outputs: dict[int, str] = field(default_factory=dict)
    load: float = 0.0
    problems: dict[int, list[str]] = field(default_factory=dict)

    @property
    def all_reached(self) -> bool:
        """Every goal of every robot was reached."""
        return all(self.reached[k] == self.sent[k] for k in self.sent)


def cpu_ticks(pid: int) -> int:
    """utime + stime of a process [clock ticks] (0 if it is gone)."""
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return 0
    fields = stat[stat.rindex(')') + 2:].split()
    return int(fields[11]) + int(fields[12])


def thread_policies(pid: int) -> list[tuple[str, str, int]]:
    """Every thread of process ``pid``: (name, scheduling policy, realtime priority)."""
    out = []
    for tid in sorted(os.listdir(f'/proc/{pid}/task'), key=int):
        try:
            name = Path(f'/proc/{pid}/task/{tid}/comm').read_text().strip()
            policy = os.sched_getscheduler(int(tid))
            priority = os.sched_getparam(int(tid)).sched_priority
        except OSError:
            continue   # the thread ended
        out.append((name, _POLICIES.get(policy, str(policy)), priority))
    return out


@contextlib.contextmanager
def cpu_hogs(n: int) -> Iterator[list[subprocess.Popen]]:
    """``n`` CPU-bound processes (a busy loop each, normal priority) while the block runs."""
    procs = [subprocess.Popen([sys.executable, '-c', 'while True: pass'],
                              stdin=subprocess.DEVNULL) for _ in range(n)]
    try:
        yield procs
    finally:
        for p in procs:
            p.kill()
            p.wait()


def start_suites(n: int, controller: str, env: dict, mode: str = 'realtime',
                 params_file: str | Path | None = None, sections: dict | None = None
                 ) -> dict[tuple[int, str], subprocess.Popen]:
    """The N suites' processes (``python -m frogleg_ros.nodes.<kind>``), plants last.

    :param sections: more parameters by node name (``{'plant': {'real_time_factor': 1.0}}``).
    """
    from frogleg_ros.tools.run_suite import write_overrides
    cfg = str(params_file or _ROOT / 'config' / 'frogleg.yaml')
    sim = mode == 'fast'
    base = {'compensator': {'controller': controller}, 'plant': {'mode': mode}}
    for name, values in (sections or {}).items():
        base.setdefault(name, {}).update(values)
    sections = {name: values for name, values in base.items() if values}
    overrides = write_overrides(Path(tempfile.mkdtemp()) / 'overrides.yaml', sections)
    procs = {}
    for kind in KINDS:
        for k in range(1, n + 1):
            args = ['--params-file', cfg, '--params-file', str(overrides),
                    '-r', f'__ns:=/robot{k}']
            if sim and kind != 'plant':
                args += ['-p', 'use_sim_time:=true']
            procs[(k, kind)] = subprocess.Popen(
                [sys.executable, '-m', f'frogleg_ros.nodes.{kind}', '--ros-args'] + args,
                env=env, stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE if kind == 'plant' else subprocess.DEVNULL,
                stderr=subprocess.DEVNULL, text=True)
    return procs


def stop_suites(procs: dict[tuple[int, str], subprocess.Popen], timeout: float = 30.0
                ) -> dict[int, str]:
    """SIGTERM to every process (SIGKILL after ``timeout``); the plants' stdout by robot."""
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    out = {}
    for (k, kind), p in procs.items():
        try:
            text, _ = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            text, _ = p.communicate()
        if kind == 'plant':
            out[k] = text or ''
    return out


def run_fleet(n: int, duration: float = 30.0, goal_period: float = 3.0,
              controller: str = 'ltv', mode: str = 'realtime', idle: float = 5.0,
              drain: float = 20.0, goals: int | None = None, watch: bool = True,
              up_timeout: float | None = None) -> FleetRun:
    """Run N suites, send goals, judge each by the blade, stop the suites.

    :param duration: how long goals are sent [s] (or until ``goals`` per robot are sent).
    :param goal_period: seconds between two goals to one robot.
    :param idle: the idle window the CPU is measured over before the first goal [s].
    :param drain: after the last goal, how long to wait for the blades to reach it [s].
    :param goals: goals per robot (None: as many as ``duration`` allows).
    :param watch: subscribe every robot's blade_pose (an outside client); without it nothing
        is judged (``reached`` counts 0).
    :raises RuntimeError: if the suites do not come up.
    """
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONPATH=os.pathsep.join(p for p in (str(_ROOT), os.environ.get('PYTHONPATH'))
                                          if p))
    robots = range(1, n + 1)
    procs = start_suites(n, controller, env, mode)
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node('fleet_client', context=context)
    executed = {k: 0 for k in robots}
    judges = {k: GoalJudge() for k in robots}
    names = {f'/robot{k}/plant': k for k in robots}
    problems: dict[int, list[str]] = {k: [] for k in robots}
    robot_of = re.compile(r'/robot(\d+)/')

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for s in msg.status:
            k = names.get(s.name)
            # a scheduled command's status (OK, or WARN when shifted) carries its start
            if k and s.level != DiagnosticStatus.ERROR \
                    and any(kv.key == 'start' for kv in s.values):
                executed[k] += 1
            m = robot_of.match(s.name)
            if m and s.level in (DiagnosticStatus.WARN, DiagnosticStatus.ERROR) \
                    and int(m.group(1)) in problems:
                problems[int(m.group(1))].append(f'{s.name}: {s.message}')

    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 100)
    group = NotByExecutor()
    poses = ({k: node.create_subscription(PoseStamped, f'/robot{k}/blade_pose', lambda m: None,
                                          QoSProfile(depth=1000), raw=True,
                                          callback_group=group) for k in robots}
             if watch else {})
    goal_pubs = {k: node.create_publisher(PoseStamped, f'/robot{k}/goal', 10) for k in robots}
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def spin(timeout: float = 0.02) -> None:
        executor.spin_once(timeout_sec=timeout)
        for k, sub in poses.items():
            taken = take_raw(sub, PoseStamped, 5000)
            if taken:
                _, (x, y) = decode_poses([data for data, _ in taken])
                judges[k].poses(x, y)

    sent = {k: 0 for k in robots}
    try:
        deadline = time.monotonic() + (up_timeout or 60.0 + 15.0 * n)
        while not all(node.count_subscribers(f'/robot{k}/goal') >= 1
                      and node.count_publishers(f'/robot{k}/command') >= 1
                      and node.count_publishers(f'/robot{k}/joint_states') >= 1
                      for k in robots):
            dead = [key for key, p in procs.items() if p.poll() is not None]
            if dead or time.monotonic() > deadline:
                raise RuntimeError(f'the suites did not come up (exited: {dead})')
            spin(0.1)
        settle = time.monotonic() + 3.0    # matched here is not yet matched there
        while time.monotonic() < settle:
            spin()
        policies = {k: thread_policies(procs[(k, 'plant')].pid) for k in robots}
        cpu0 = {key: cpu_ticks(p.pid) for key, p in procs.items()}
        t0 = time.monotonic()
        while time.monotonic() - t0 < idle:
            spin()
        wall = time.monotonic() - t0
        cpu1 = {key: cpu_ticks(p.pid) for key, p in procs.items()}
        cpu_idle = {key: (cpu1[key] - cpu0[key]) / _TICK / wall for key in procs}
        t0 = time.monotonic()
        while True:
            elapsed = time.monotonic() - t0
            if elapsed >= duration or (goals is not None and all(sent[k] >= goals
                                                                 for k in robots)):
                break
            for k in robots:
                # robot k's goals every goal_period, robots spread over the period
                due = (elapsed - (k - 1) * goal_period / n) // goal_period + 1
                if sent[k] < due and (goals is None or sent[k] < goals):
                    msg = PoseStamped()
                    msg.header.frame_id = BASE_FRAME
                    msg.pose.position.x = GOALS[sent[k] % 2]
                    msg.pose.orientation.w = 1.0
                    goal_pubs[k].publish(msg)
                    judges[k].sent(GOALS[sent[k] % 2])
                    sent[k] += 1
            spin()
        end = time.monotonic() + drain
        while watch and time.monotonic() < end and not all(j.done for j in judges.values()):
            spin()
        wall = time.monotonic() - t0
        cpu2 = {key: cpu_ticks(p.pid) for key, p in procs.items()}
        cpu_moving = {key: (cpu2[key] - cpu1[key]) / _TICK / wall for key in procs}
        load = os.getloadavg()[0]
    finally:
        outputs = stop_suites(procs)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return FleetRun(sent, {k: judges[k].reached for k in robots}, executed, cpu_idle,
                    cpu_moving, policies, outputs, load, problems)


def summary_fields(text: str) -> dict[str, str] | None:
    """The ``plant summary`` line's ``key=value`` fields from a plant's output, or None."""
    line = next((ln for ln in text.splitlines() if ln.startswith('plant summary')), None)
    return None if line is None else dict(re.findall(r'(\w+)=([-\d.]+)', line))


def realtime_threads(policies: Sequence[tuple[str, str, int]]) -> list[str]:
    """The names of the threads that run at a realtime policy (FIFO or RR)."""
    return [name for name, policy, _ in policies if policy in ('FIFO', 'RR')]
