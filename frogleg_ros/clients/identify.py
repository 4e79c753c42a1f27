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

"""The identification experiment over ROS topics: sweeps on ``command``, responses from
``joint_states`` and ``blade_imu``.

So the same tool identifies the simulated plant node and a real robot whose driver speaks these
topics. The maths (chirp, H1, Eq. 6, fit) is :mod:`frogleg_ros.estimation.identification`; this
node only moves the arm, plays each sweep as a command with one point per control period (positions
only: the motors move linearly between samples) and collects the accelerometer samples whose
stamps fall on the sweep's samples.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core.diagnostics import COMMAND_STAMP, format_stamp, parse_stamp, START
from frogleg_ros.core.messages import arrays_to_trajectory, COMMAND_JOINTS
from frogleg_ros.core.model import blade_coordinates, FrogLegModel, motor_angles
from frogleg_ros.estimation.sweep_timeline import Segment
from frogleg_ros.planning.trajectory import plan_move, RADIAL_LIMITS, sample
from frogleg_ros.ros.node import Diagnostics

__all__ = ['IdentifyClient']

#: blade_imu: deep enough for a second of fast mode at its highest speed-up (20 kHz)
SENSOR_QOS = QoSProfile(depth=20000, reliability=ReliabilityPolicy.RELIABLE)
#: joint_states: only the latest matters (where the arm is, what time it is)
STATE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
#: Most queued messages one callback takes after the one it was called with: an executor
#: wake-up per 1 kHz sample costs more than the sample's work (see nodes/recorder.py).
MAX_BATCH = 500
#: Commands of a timeline sent ahead of the plant's reports: fewer than the depth (10) of the
#: plant's command subscription, so none is overwritten there before it is taken.
COMMANDS_AHEAD = 2


class IdentifyClient(Node):
    """Drives sweeps through the robot's topics.

    :param model: the robot model (kinematics, to move between poses and scale the FRF).
    :param dt: control period [s]; :param timeout: longest wait for a response [s, wall].
    """

    def __init__(self, model: FrogLegModel, dt: float = 0.001, timeout: float = 60.0,
                 command_subscribers: int = 1, **kwargs: Any) -> None:
        super().__init__('identify', **kwargs)
        self.model = model
        self.dt = dt
        self.dt_ns = int(round(dt * 1e9))
        self.timeout = timeout
        self._cmd = self.create_publisher(JointTrajectory, 'command', 10)
        self._diag = Diagnostics(self)
        self._js_sub = self.create_subscription(JointState, 'joint_states', self._on_joints,
                                                STATE_QOS)
        self._imu_sub = self.create_subscription(Imu, 'blade_imu', self._on_imu, SENSOR_QOS)
        # the plant reports when it executed each command (later than stamped if it was late)
        self._executed: dict[int, int] = {}   # command stamp -> executed start [ns]
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 100)
        self._motor: tuple[float, float] | None = None
        self._last_ns: int | None = None
        self._window: tuple[int, int] | None = None
        self._samples: dict[int, float] = {}
        self._executor = None
        self._need_subscribers = command_subscribers
        self.home: float | None = None
        #: why sweeps of :meth:`play_timeline` were left out
        self.lost: list[str] = []

    # -- callbacks
    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            kv = {v.key: v.value for v in st.values}
            if COMMAND_STAMP in kv and START in kv:
                try:
                    self._executed[parse_stamp(kv[COMMAND_STAMP])] = parse_stamp(kv[START])
                except ValueError:
                    continue

    def _on_joints(self, msg: JointState) -> None:
        try:
            i1, i2 = msg.name.index('motor_1'), msg.name.index('motor_2')
        except ValueError:
            return
        self._motor = (msg.position[i1], msg.position[i2])
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if self._last_ns is None or ns > self._last_ns:
            self._last_ns = ns

    def _on_imu(self, msg: Imu) -> None:
        self._take_imu(msg)
        handle = self._imu_sub.handle
        with handle:
            for _ in range(MAX_BATCH):
                taken = handle.take_message(Imu, False)
                if taken is None:
                    break
                self._take_imu(taken[0])

    def _take_imu(self, msg: Imu) -> None:
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if self._last_ns is None or ns > self._last_ns:
            self._last_ns = ns
        if self._window is not None and self._window[0] <= ns <= self._window[1]:
            self._samples[ns] = msg.linear_acceleration.x

    # -- spinning
    def _spin_until(self, done, what: str, timeout: float) -> None:
        if self._executor is None:
            self._executor = SingleThreadedExecutor(context=self.context)
            self._executor.add_node(self)
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                raise TimeoutError(f'identify: no {what} within {timeout:.0f} s: is the plant '
                                   '(or the robot driver) running and publishing joint_states '
                                   'and blade_imu in this namespace and domain?')
            self._executor.spin_once(timeout_sec=0.05)

    def wait_for_robot(self) -> tuple[float, float]:
        """Wait for joint_states (and the command subscribers); returns the blade (r, theta).

        The first call remembers r as the pose to return to (:meth:`return_home`).
        """
        self._spin_until(lambda: self._motor is not None, 'joint_states', self.timeout)
        self._spin_until(lambda: self.count_subscribers('command') >= self._need_subscribers,
                         f'{self._need_subscribers} subscriber(s) of command', self.timeout)
        phi, theta = blade_coordinates(np.array(self._motor))
        r = float(self.model.radial_position(phi))
        if self.home is None:
            self.home = r
        return r, float(theta)

    def return_home(self) -> None:
        """Move back to where the first sweep found the arm (the robot is left as found)."""
        if self.home is not None:
            self.move_to(self.home)

    def _start_ns(self, lead: float = 2.0) -> int:
        # long enough to build, send and parse a sweep of ~10^4 points before it starts
        return self._last_ns + int(math.ceil(lead / self.dt)) * self.dt_ns

    def _play(self, motor: np.ndarray, start_ns: int, wall: float = 3.0) -> int:
        """Publish; returns when the robot executes it (the plant reports a late command's
        shifted start; a driver that does not report within ``wall`` s: as stamped)."""
        self._publish(motor, start_ns)
        try:
            self._spin_until(lambda: start_ns in self._executed, 'the plant\'s report', wall)
            return self._executed[start_ns]
        except TimeoutError:
            return start_ns

    def _publish(self, motor: np.ndarray, start_ns: int) -> None:
        t = np.arange(motor.shape[0]) * self.dt
        msg = arrays_to_trajectory(0.0, COMMAND_JOINTS, t, motor)
        # the stamp in integer ns: through float seconds it would be ~100 ns off at 1.8e9 s
        msg.header.stamp = Time(sec=start_ns // 1_000_000_000, nanosec=start_ns % 1_000_000_000)
        self._cmd.publish(msg)

    def _wait_past(self, end_ns: int, wall: float) -> None:
        self._spin_until(lambda: self._last_ns is not None and self._last_ns >= end_ns,
                         'joint_states past the end of the command', wall)

    def move_to(self, r: float, settle: float = 1.0) -> None:
        """Move the blade to r (jerk-limited, Eq. 11 limits) and let it settle."""
        r0, theta = self.wait_for_robot()
        if abs(r0 - r) < 1e-6:
            return
        traj = sample(plan_move(r0, r, RADIAL_LIMITS), self.dt, settle)
        motor = motor_angles(self.model.half_angle(traj.position), theta)
        start = self._play(motor, self._start_ns())
        self._wait_past(start + (motor.shape[0] - 1) * self.dt_ns,
                        self.timeout + traj.t[-1] * 20)

    def play_timeline(self, segments: Sequence[Segment], lead: float = 1.0,
                      progress: Callable[[int, int, float], None] | None = None,
                      on_sweep: Callable[[Segment, np.ndarray], None] | None = None
                      ) -> list[np.ndarray]:
        """Play a :func:`frogleg_ros.estimation.sweep_timeline.timeline` back to back; returns each
        sweep's radial acceleration per sample.

        The first command starts ``lead`` after the last sample seen; the others follow it
        back to back, each stamped one control period after the previous one's last point
        (from the start the plant reports for the first: later than stamped if it came late),
        at most :data:`COMMANDS_AHEAD` of them not yet reported by the plant, so the plant
        has the next ones queued and never idles (in fast mode it runs at
        ``real_time_factor`` throughout). Each sweep is
        announced on /diagnostics (``kind: sweep``, ``r``, ``start``: its command's stamp,
        ``samples``) before and after, as :meth:`sweep` does, so a report finds it in a bag.

        :param progress: called as progress(i, n, r) when sweep i has run.
        :param on_sweep: called with each sweep's segment and response once it has all
            arrived, while the next segments run.
        :raises TimeoutError: if the plant stops reporting or publishing.
        :raises RuntimeError: if the plant executed a command later than stamped (after the
            first). A sweep whose blade_imu samples did not all arrive is left out of the
            result and said in :attr:`lost`.
        """
        self.wait_for_robot()
        # from here the time is the sensors' stamps and where the arm is the timeline's: a
        # callback per joint_states sample would only take CPU from blade_imu's
        self.destroy_subscription(self._js_sub)
        self._js_sub = None
        n_sweeps = sum(1 for s in segments if s.kind == 'sweep')
        self._samples = {}
        stamp = self._start_ns(lead)
        total = sum(s.motor.shape[0] for s in segments)
        self._window = (stamp, stamp + total * self.dt_ns + int(30e9))
        starts: list[int] = []      # when the plant executes each segment [ns]
        stamps: list[int] = []      # each segment's command stamp [ns]
        out: list[np.ndarray] = []

        def finish(i: int) -> None:
            # segment i has run (the plant is past its last point)
            seg = segments[i]
            n = seg.motor.shape[0]
            self._wait_past(starts[i] + (n - 1) * self.dt_ns, self.timeout + n * self.dt * 20)
            executed = self._executed.get(stamps[i], stamps[i])
            if executed != starts[i]:
                raise RuntimeError(f'identify: the plant executed the command stamped '
                                   f'{format_stamp(stamps[i])} s at {format_stamp(executed)} s: '
                                   'it arrived late and the timeline is broken (a loaded '
                                   'machine? lower the plant\'s real_time_factor)')
            if seg.kind != 'sweep':
                return
            y = self._collect(seg, starts[i])
            if y is None:
                return
            # announced again: a recorder whose subscription had not yet matched this node's
            # /diagnostics writer (discovery is slow on a busy machine) lost the first one
            # (the same values)
            self._diag.ok('identification sweep done', kind='sweep', r=f'{seg.r:.6f}',
                          start=format_stamp(stamps[i]), samples=n)
            out.append(y)
            if on_sweep:
                on_sweep(seg, y)

        finished = 0

        def finish_ended(block: bool) -> None:
            nonlocal finished
            while finished < len(starts):
                end = starts[finished] + (segments[finished].motor.shape[0] - 1) * self.dt_ns
                if not block and (self._last_ns is None or self._last_ns < end):
                    return
                if segments[finished].kind == 'sweep' and progress:
                    progress(sum(seg.kind == 'sweep' for seg in segments[:finished]), n_sweeps,
                             segments[finished].r)
                finish(finished)
                finished += 1

        for i, seg in enumerate(segments):
            if seg.kind == 'sweep':
                self._diag.ok('identification sweep', kind='sweep', r=f'{seg.r:.6f}',
                              start=format_stamp(stamp), samples=seg.motor.shape[0])
            stamps.append(stamp)
            if i == 0:
                # the first may come late (shifted): the others follow the start it gets
                starts.append(self._play(seg.motor, stamp, wall=self.timeout))
            else:
                # at most COMMANDS_AHEAD waiting in the plant's subscription (depth 10)
                self._spin_until(lambda: sum(s not in self._executed for s in stamps[:-1])
                                 < COMMANDS_AHEAD, 'the plant\'s reports', self.timeout)
                self._publish(seg.motor, stamp)
                starts.append(stamp)
            stamp = starts[-1] + seg.motor.shape[0] * self.dt_ns
            finish_ended(block=False)   # analyse what has run while the rest is sent
        finish_ended(block=True)
        self._motor = None   # where the arm is now: from the next joint_states
        self._js_sub = self.create_subscription(JointState, 'joint_states', self._on_joints,
                                                STATE_QOS)
        self._window = None
        self._samples = {}
        return out

    def _collect(self, seg: Segment, start_ns: int) -> np.ndarray | None:
        """A sweep's blade_imu samples, from the ones kept since the timeline started; None
        if some did not arrive (blade_imu has passed its end: in order, they never will)."""
        n = seg.motor.shape[0]
        stamps = start_ns + self.dt_ns * np.arange(n)
        missing = sum(int(s) not in self._samples for s in stamps)
        if missing:
            self.lost.append(f'{missing} of the {n} blade_imu samples of the sweep at '
                             f'r = {seg.r:g} m did not arrive')
            return None
        return np.array([self._samples.pop(int(s)) for s in stamps])

    def sweep(self, r: float, dphi: np.ndarray) -> tuple[np.ndarray, float]:
        """Play delta q_r,d = dphi about pose r; returns the radial acceleration per sample.

        The runner signature of :func:`frogleg_ros.estimation.identification.identify`.
        """
        self.move_to(r)
        r_now, theta = self.wait_for_robot()
        phi0 = float(self.model.half_angle(r))
        motor = motor_angles(phi0 + dphi, theta)
        start = self._start_ns()
        n = motor.shape[0]
        self._samples = {}
        # collect generously; the samples are picked once the plant says when it started
        self._window = (start, start + (n - 1) * self.dt_ns + int(30e9))
        announce = dict(kind='sweep', r=f'{r:.6f}', start=format_stamp(start), samples=n)
        self._diag.ok('identification sweep', **announce)
        start = self._play(motor, start)
        end = start + (n - 1) * self.dt_ns
        self._wait_past(end, self.timeout + n * self.dt * 20)
        stamps = start + self.dt_ns * np.arange(n)
        self._spin_until(lambda: all(int(s) in self._samples for s in stamps[-3:]),
                         'blade_imu samples', 5.0)
        self._window = None
        missing = [s for s in stamps if int(s) not in self._samples]
        if missing:
            raise RuntimeError(f'identify: {len(missing)} of the sweep\'s {n} blade_imu samples '
                               'did not arrive; the response cannot be estimated')
        y = np.array([self._samples[int(s)] for s in stamps])
        # announced again: a recorder whose subscription had not yet matched this node's
        # /diagnostics writer (discovery is slow on a busy machine) lost the first one, and a
        # report needs it to find the sweep (the same values: a reader keeps one)
        self._diag.ok('identification sweep done', **announce)
        return y, float(self.model.radial_jacobian(phi0))
