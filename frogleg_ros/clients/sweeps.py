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

import json
import math
import sys
import time
from typing import Any, Callable, Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core.diagnostics import COMMAND_STAMP, format_stamp, parse_stamp, START
from frogleg_ros.core.messages import arrays_to_trajectory, COMMAND_JOINTS
from frogleg_ros.core.model import blade_coordinates, FrogLegModel, motor_angles
from frogleg_ros.core.robot_description import ConfigError, default_params_file, RobotDescription
from frogleg_ros.estimation.identification import (analyse_sweep, eq6_bias, FIG4_POSES,
                                                   IDENTIFICATION_POSES, identify, simulated_sweep,
                                                   summarise, SweepSettings, write_params)
from frogleg_ros.estimation.sweep_timeline import MOVE_SETTLE, Segment, sweep_poses, timeline
from frogleg_ros.execution.simulated_robot import PlantParameters
from frogleg_ros.planning.trajectory import plan_move, RADIAL_LIMITS, sample
from frogleg_ros.ros.node import Diagnostics

__all__ = ['IdentifyClient', 'SWEEP_RETRIES', 'identification_report', 'identify_over_topics',
           'run_identification']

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


#: Over topics, a sweep whose blade_imu samples did not all arrive is done again this often.
SWEEP_RETRIES = 2


def _pair(vals, name):
    if vals is None:
        return None
    if len(vals) == 1:
        return (vals[0], vals[0])
    if len(vals) != 2:
        raise ConfigError(f'--{name} takes one or two values, got {len(vals)}')
    return tuple(vals)


def run_identification(params_file: str | None, output: str, *, source: str = 'topics',
                       estimator: str = 'fit', poses: Sequence[float] = IDENTIFICATION_POSES,
                       fig4_poses: Sequence[float] = FIG4_POSES, plot: str | None = None,
                       as_json: bool = False, settings: dict | None = None,
                       plant: dict | None = None, move_settle: float = MOVE_SETTLE,
                       timeout: float = 60.0, command_subscribers: int = 1,
                       ros_args: Sequence[str] = ()) -> int:
    """The ``identify`` tool's work: sweep at ``poses`` and ``fig4_poses``, estimate K_r and
    B_r (Eq. 6 and the fit of Eq. 9), write them to ``output`` and print the result (tables,
    or JSON); progress and errors go to stderr.

    :param params_file: the robot description (None: the installed config/frogleg.yaml).
    :param source: ``topics`` (the robot over ``command``, ``joint_states`` and ``blade_imu``)
        or ``simulate`` (the simulated robot in-process, built from ``plant``).
    :param settings: :class:`~frogleg_ros.estimation.identification.SweepSettings` fields.
    :param plant: :class:`~frogleg_ros.execution.simulated_robot.PlantParameters` fields
        for ``simulate`` (``stiffness`` and ``damping`` as one or two values).
    :param ros_args: ``--ros-args ...`` for rclpy (topics).
    :returns: the exit status: 0, 1 (the sweeps failed), 2 (bad input).
    """
    try:
        desc = RobotDescription.from_params_file(params_file or default_params_file())
        for r in list(poses) + list(fig4_poses):
            if not desc.in_workspace(r):
                raise ConfigError(f'pose r = {r:g} m is outside the workspace '
                                  f'[{desc.r_min:g}, {desc.r_max:g}] m; give poses in metres')
        settings = SweepSettings(**(settings or {}))
        if move_settle < 0:
            raise ConfigError(f'--move-settle {move_settle:g} s is negative; give the rest '
                              'after each move in seconds, e.g. 1.0')
        if source == 'topics' and settings.response != 'accelerometer':
            raise ConfigError('--response retainer needs --source simulate (over topics the '
                              'response is the blade accelerometer)')
        plant = dict(plant or {})
        for key, name in (('stiffness', 'plant-stiffness'), ('damping', 'plant-damping')):
            plant[key] = _pair(plant.get(key), name)
        plant = PlantParameters(description=desc, **plant)
    except (ConfigError, ValueError) as exc:
        print(f'identify: error: {exc}', file=sys.stderr)
        return 2
    model = FrogLegModel(desc)
    start = time.perf_counter()

    def progress(i, n, r):
        print(f'\ridentify: sweep {i + 1:2d}/{n} at r = {r * 1e3:5.1f} mm '
              f'({time.perf_counter() - start:5.1f} s)', end='', file=sys.stderr, flush=True)

    if source == 'simulate':
        ident = identify(model, simulated_sweep(plant, settings), settings, poses=poses,
                         fig4_poses=fig4_poses, estimator=estimator, progress=progress)
    else:
        try:
            ident = identify_over_topics(model, settings, poses, fig4_poses, progress, ros_args,
                                         estimator=estimator, timeout=timeout,
                                         command_subscribers=command_subscribers,
                                         move_settle=move_settle)
        except (TimeoutError, RuntimeError) as exc:
            print(f'\nidentify: error: {exc}', file=sys.stderr)
            return 1
    print(f'\ridentify: {len(ident.poses)} sweeps done in {time.perf_counter() - start:.1f} s'
          + ' ' * 20, file=sys.stderr)
    path = write_params(ident, output,
                        source='simulated robot' if source == 'simulate' else 'topics')
    result = ident.as_dict()
    result['output'] = str(path)
    k6_bias = [p.eq6_stiffness / p.fit_stiffness - 1 for p in ident.poses]
    result['eq6_vs_fit_percent'] = {'stiffness': 100 * float(np.mean(k6_bias)),
                                    'damping': 100 * (ident.eq6_damping / ident.fit_damping - 1)}
    if plot and ident.fig4:
        from frogleg_ros.analysis.plots import plot_fig4
        result['plot'] = str(plot_fig4(ident.fig4, plot))
    if as_json:
        print(json.dumps(result, indent=2))
        return 0
    print(identification_report(ident, model, result))
    return 0


def identify_over_topics(model: FrogLegModel, settings: SweepSettings, poses: Sequence[float],
                         fig4_poses: Sequence[float], progress, ros_args: Sequence[str], *,
                         estimator: str = 'fit', timeout: float = 60.0,
                         command_subscribers: int = 1, move_settle: float = MOVE_SETTLE):
    """The sweeps over the topics as one timeline (:mod:`frogleg_ros.estimation.sweep_timeline`),
    each analysed once it has run, while the next ones run.

    :returns: the :class:`~frogleg_ros.estimation.identification.Identification`.
    :raises TimeoutError: if the robot does not answer within ``timeout``.
    :raises RuntimeError: if sweeps lose their responses :data:`SWEEP_RETRIES` + 1 times.
    """
    ctx = Context()
    rclpy.init(args=['identify'] + list(ros_args), context=ctx)
    node = None
    results: dict = {}
    wanted = [float(p) for p in poses]

    def on_sweep(seg, y):
        phi0 = float(model.half_angle(seg.r))
        results[seg.r] = analyse_sweep(model, seg.r, seg.dphi, y,
                                       float(model.radial_jacobian(phi0)), settings)

    try:
        node = IdentifyClient(model, dt=settings.dt, timeout=timeout,
                              command_subscribers=command_subscribers, context=ctx)
        r0, theta = node.wait_for_robot()
        poses = sweep_poses(wanted, fig4_poses)
        for attempt in range(1 + SWEEP_RETRIES):
            todo = [r for r in poses if r not in results]
            if not todo:
                break
            if attempt:
                print(f'\nidentify: {"; ".join(node.lost)} (a busy machine?): sweeping '
                      f'{len(todo)} pose(s) again', file=sys.stderr)
                node.lost.clear()
            segments = timeline(model, todo, settings, start_r=r0, theta=theta,
                                move_settle=move_settle, return_to=r0)
            node.play_timeline(segments, progress=progress, on_sweep=on_sweep)
        if node.lost:
            raise RuntimeError(f'identify: {"; ".join(node.lost)}, {SWEEP_RETRIES + 1} times: '
                               'the responses cannot be estimated (is the machine too busy, '
                               'or the plant too fast for it?)')
        return summarise(results, wanted, fig4_poses, estimator)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def identification_report(ident, model: FrogLegModel, result: dict) -> str:
    """The identification as the tables ``identify`` prints: per pose, the averages, Eq. 6
    against the fit, the values used, and Fig. 4."""
    lines = ['Identification poses (H1 FRF of the radial response over the command):',
             f'{"r [mm]":>7} {"M_r [kg m^2]":>13} {"f_pk [Hz]":>10} {"M_pk":>7} '
             f'{"K eq6":>8} {"B eq6":>7} {"K fit":>8} {"B fit":>7}']
    idp = set(ident.identification_poses)
    for p in ident.poses:
        if p.r in idp:
            lines.append(f'{p.r * 1e3:7.0f} {p.m_r:13.5f} {p.peak_frequency:10.3f} '
                         f'{p.peak_magnitude:7.3f} {p.eq6_stiffness:8.2f} {p.eq6_damping:7.4f} '
                         f'{p.fit_stiffness:8.2f} {p.fit_damping:7.4f}')
    lines.append(f'Averages:  Eq. 6  K_r = {ident.eq6_stiffness:.2f} N m/rad, '
                 f'B_r = {ident.eq6_damping:.4f} N m s/rad')
    lines.append(f'           fit    K_r = {ident.fit_stiffness:.2f} N m/rad, '
                 f'B_r = {ident.fit_damping:.4f} N m s/rad')
    bias = result['eq6_vs_fit_percent']
    m_mid = float(model.effective_inertia(0.4))
    kb, bb = eq6_bias(m_mid, ident.fit_stiffness, ident.fit_damping)
    lines.append(f'Eq. 6 is {-bias["stiffness"]:.1f} % low on K_r and {-bias["damping"]:.1f} % '
                 f'low on B_r against the fit (on an exact Eq. 9 FRF at 400 mm it is '
                 f'{-100 * kb:.1f} % and {-100 * bb:.1f} % low: the FRF peak lies above the '
                 'natural frequency).')
    lines.append(f'Using {ident.estimator}: K_r = {ident.radial_stiffness:.3f} N m/rad, '
                 f'B_r = {ident.radial_damping:.4f} N m s/rad -> {result["output"]}')
    if ident.fig4:
        lines.append('\nFig. 4: resonance (peak of |FRF|) measured and predicted')
        lines.append(f'{"r [mm]":>7} {"measured [Hz]":>14} {"predicted [Hz]":>15} '
                     f'{"error [%]":>10}')
        for row in ident.fig4:
            mark = ' x' if row['identification_pose'] else ''
            lines.append(f'{row["r"] * 1e3:7.0f} {row["measured_peak_hz"]:14.3f} '
                         f'{row["predicted_peak_hz"]:15.3f} {row["error_percent"]:10.3f}{mark}')
        worst = max(abs(row['error_percent']) for row in ident.fig4)
        lines.append(f'largest |error|: {worst:.3f} %  (x: identification pose)')
    if 'plot' in result:
        lines.append(f'Fig. 4 plot: {result["plot"]}')
    return '\n'.join(lines)
