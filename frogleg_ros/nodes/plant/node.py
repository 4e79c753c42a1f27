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

"""plant node: the simulated robot behind the ``command`` / sensor topics.

Subscribes ``command`` (joints ``motor_1``, ``motor_2``), executes it as
joint_trajectory_controller would (:class:`frogleg_ros.execution.command_executor.CommandExecutor`)
on
:class:`frogleg_ros.execution.simulated_robot.SimulatedRobot`, and publishes for every
control-period sample ``joint_states`` (commanded motor angles and the retainers), ``blade_pose``
and ``blade_imu``, each stamped with the sample's time (doc/interfaces.md). A malformed command, or
one whose half angle phi = (motor_1 - motor_2)/2 leaves the workspace widened by
:data:`~frogleg_ros.execution.execution_rules.WORKSPACE_MARGIN` (0.02 m each side of [r_min,
r_max]), is refused with an ERROR status and nothing is executed. A command whose nonzero
``header.stamp`` is that of one already accepted (two compensators running, or sent twice) is
dropped with a WARN: each command is executed once (:mod:`frogleg_ros.execution.command_identity`).
Commands are read, checked and scheduled by :class:`frogleg_ros.nodes.plant.commands.
PlantCommands`.

Two clocks (parameter ``mode``):

* ``realtime``: a sampling thread of the node's own, apart from the executor (as
  ros2_control runs its update loop), started when an executor first spins the node: sample
  k is due at ``t0 + k dt`` of steady wall time, the thread sleeps until then and simulates
  and publishes all samples due (so it catches up after a late wake-up). Stamps are
  ``t0 + k dt`` on the node's ROS clock. Commands and parameter requests are served by
  whatever executor spins the node, so parsing a long command does not hold up the samples.
  The thread asks for ``SCHED_FIFO`` at ``realtime_priority`` (as ros2_control's
  ``thread_priority``; 0: normal scheduling) and, refused, warns and runs at normal priority.
  :meth:`Plant.stop_sampling` ends it.
* ``fast``: simulated time starts at 0 and is published on ``/clock`` once per batch of
  samples (the batch's last sample time, before the batch's messages); the other nodes run
  with ``use_sim_time:=true`` (the plant is the time source and refuses it).
  While no command is active or pending the simulation advances at real-time pace, so timers
  elsewhere keep running and goals can arrive; while one is, it runs up to
  ``real_time_factor`` times real time (0: as fast as it can), in batches of at most
  :data:`FAST_BATCH` samples so that commands and parameter requests are served in between.

The executable (``main``) spins with :func:`frogleg_ros.ros.sampling.spin_process`: a short
thread switch interval and, in realtime mode, the memory locked and the cyclic garbage
collector run by the sampling thread between samples. Only the sampling thread runs at
``SCHED_FIFO``: the executor, the main thread and the middleware's threads stay at normal
priority, so a realtime plant cannot take the CPU from the nodes it serves.

Each batch of due samples is simulated by one :meth:`SimulatedRobot.run` call on the motor
angles that :meth:`CommandExecutor.motor_at` gives for all their times at once and published
pre-serialized (:class:`frogleg_ros.nodes.plant.streams.SensorStreams`); a single due sample
(the realtime plant's every step) goes the same way in floats, without numpy calls
(:meth:`CommandExecutor.motor_state_one`, :meth:`SimulatedRobot.step`). Late samples, and
what coincided with them, are printed after the summary (:mod:`frogleg_ros.execution.lag_trace`).
If the simulated arm leaves its modelled range (a violent command), the commands are dropped,
the arm is stopped where it is (ERROR status) and publishing goes on. On shutdown the node
prints one summary line to stdout (samples, messages per topic, lag in realtime mode,
speed-up in fast mode).

Run::

    ros2 run frogleg_ros plant --ros-args --params-file config/frogleg.yaml -p mode:=fast
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from typing import Any

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType

from frogleg_ros.core.frames import base_frame_refusal
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.robot_description import ConfigError
from frogleg_ros.execution.command_executor import CommandExecutor
from frogleg_ros.execution.pacing import FastPacer, LagStatistics
from frogleg_ros.execution.simulated_robot import PlantParameters, SimulatedRobot
from frogleg_ros.nodes.plant.commands import PlantCommands
from frogleg_ros.nodes.plant.streams import SensorStreams
from frogleg_ros.ros.node import (ChoiceValidator, ConfiguredNode, declare_robot_description,
                                  declare_table, Diagnostics, run)
from frogleg_ros.ros.parameters import MODES, PLANT
from frogleg_ros.ros.priority import plant_executor_priority
from frogleg_ros.ros.sampling import RealtimeSampler, spin_process

__all__ = ['Plant', 'main', 'FAST_BATCH']

#: The parameters of the true couplings, changeable at run time (a drift of the magnets).
_COUPLINGS = ('coupling_stiffness_1', 'coupling_stiffness_2', 'coupling_damping_1',
              'coupling_damping_2')
#: Most samples simulated per callback in fast mode before returning to the executor.
FAST_BATCH = 20
_NS = 1_000_000_000


class Plant(ConfiguredNode):
    """The simulated robot as a node.

    Parameters (read-only unless noted): ``mode`` (realtime | fast), ``real_time_factor``,
    ``payload_mass``, ``coupling_stiffness_1/2`` and ``coupling_damping_1/2`` (default: the
    description's; these four and the two before changeable at run time, from the next
    sample), ``initial_r``, ``initial_theta``, ``coriolis``, ``magnetic_law``,
    ``position_noise``, ``accel_noise``, ``angle_noise``, ``seed``, ``max_points``,
    ``control_period`` and ``robot.*``. Keyword arguments go to :class:`rclpy.node.Node`.

    :raises ParameterException: if a parameter is out of its range or choices.
    :raises ConfigError: if ``use_sim_time`` is set (the plant is the time source).
    """

    def __init__(self, node_name: str = 'plant', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)

    # -- set-up ------------------------------------------------------------------------------

    def _setup(self) -> None:
        d = declare_robot_description(self)
        v = declare_table(self, PLANT, d)
        dt, self.mode, self._rtf = v['control_period'], v['mode'], v['real_time_factor']
        r0, theta0, accel_noise = v['initial_r'], v['initial_theta'], v['accel_noise']
        self._priority, self._max_points = v['realtime_priority'], v['max_points']
        self._executor_priority = plant_executor_priority(
            v['executor_priority'], self._priority, self.mode == 'realtime')
        if self.get_parameter('use_sim_time').value:
            raise ConfigError('use_sim_time is true, but the plant is the time source: run it '
                              'without use_sim_time (mode:=fast publishes /clock for the '
                              'others)')
        self._choices = ChoiceValidator({'mode': MODES})
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)

        params = PlantParameters(description=d,
                                 stiffness=(v['coupling_stiffness_1'], v['coupling_stiffness_2']),
                                 damping=(v['coupling_damping_1'], v['coupling_damping_2']),
                                 coriolis=v['coriolis'], magnetic_law=v['magnetic_law'],
                                 position_noise=v['position_noise'],
                                 angle_noise=v['angle_noise'], accel_noise=accel_noise,
                                 seed=v['seed'], dt=dt)
        self.robot = SimulatedRobot(params, r=r0, theta=theta0)
        self.robot.set_payload(v['payload_mass'])
        self.model = FrogLegModel(d)
        self.command_executor = CommandExecutor(self.robot.motor)
        self._dt = dt
        self._dt_ns = int(round(dt * _NS))
        self._fast = self.mode == 'fast'
        #: the plant's /diagnostics status
        self.diagnostics = Diagnostics(self, command_status=True)

        if base_frame_refusal(v['base_frame']):
            raise ConfigError(base_frame_refusal(v['base_frame']))
        self.streams = SensorStreams(self, accel_noise, with_clock=self._fast,
                                     base_frame=v['base_frame'])
        self.sampler = None
        self.command_intake = PlantCommands(self, v['base_frame'], v['max_points'], dt)

        #: samples simulated and published so far (sample k has time k * control_period)
        self.samples = 0
        self.published = self.streams.published
        # the clock starts with the first timer callback (or command), so the time spent
        # between construction and spinning is not a backlog to catch up
        self._started = False
        self._t0_ns = 0 if self._fast else self.get_clock().now().nanoseconds
        self._steady0_ns = time.monotonic_ns()
        self.lag = LagStatistics()
        self._pacer = FastPacer(self._dt_ns, FAST_BATCH)
        self._pacer.anchor(self._steady0_ns)
        self._faults = 0
        #: commands arrive on the executor's thread, samples are simulated on the sampling
        #: thread (realtime mode): this guards the executor, the robot and the counters
        self.lock = threading.Lock()
        self._stopped = False
        self._timer = None
        if self._fast:
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            self._timer = self.create_timer(dt, self._step_fast, clock=steady)
        else:
            #: realtime mode: the sampling thread (None in fast mode)
            self.sampler = RealtimeSampler(self, self._dt_ns, self._priority,
                                           self._step_realtime, self.lock)
            self.streams.trace = self.sampler.trace
            # the thread starts when an executor first spins the node, so that what the
            # process does between construction and spinning (the executable's garbage
            # collection, a test's other nodes) neither delays samples nor is a backlog
            self._starter = self.create_timer(0.0, self._start_sampling)
        self.get_logger().info(
            f'{self.mode} mode, control period {dt * 1e3:g} ms, blade at r = {r0:g} m, '
            f'theta = {theta0:g} rad' + (f', real_time_factor {self._rtf:g}' if self._fast
                                         else ''))

    def _validate(self, params) -> SetParametersResult:
        result = self._choices(params)
        if not result.successful:
            return result
        for p in params:
            if p.name == 'use_sim_time' and p.value:
                return SetParametersResult(successful=False, reason='use_sim_time must stay '
                                           'false: the plant is the time source')
        return SetParametersResult(successful=True)

    def _apply(self, params) -> None:
        couplings = [p for p in params if p.name in _COUPLINGS]
        if couplings:
            k = tuple(self.get_parameter(f'coupling_stiffness_{i}').value for i in (1, 2))
            b = tuple(self.get_parameter(f'coupling_damping_{i}').value for i in (1, 2))
            with self.lock:     # the sampling thread advances the robot under it
                self.robot.set_couplings(k, b)
            self.get_logger().info(f'couplings: stiffness {k[0]:g}, {k[1]:g} N m/rad, damping '
                                   f'{b[0]:g}, {b[1]:g} N m s/rad')
        for p in params:
            if p.name == 'payload_mass':
                with self.lock:     # the sampling thread advances the robot under it
                    self.robot.set_payload(p.value)
                self.get_logger().info(f'payload_mass {p.value:g} kg')
            if p.name == 'real_time_factor':
                self._rtf = float(p.value)
                self._pacer.reset()    # re-anchor the pacing at the new speed
                self.get_logger().info(f'real_time_factor {self._rtf:g}')

    # -- what tests and benchmarks look at ---------------------------------------------------

    @property
    def realtime_priority(self) -> int:
        """The ``realtime_priority`` parameter (0: normal scheduling)."""
        return self._priority

    @property
    def executor_priority(self) -> int:
        """The SCHED_FIFO priority its executor's thread asks for in its own process
        (:func:`~frogleg_ros.ros.priority.plant_executor_priority`)."""
        return self._executor_priority

    @property
    def sim_time(self) -> float:
        """Time of the last published sample since the first sample time t0 [s]."""
        return self.samples * self._dt_ns / _NS

    @property
    def stamp_ns(self) -> int:
        """ROS time of the last published sample [ns] (t0 + k dt)."""
        return self._t0_ns + self.samples * self._dt_ns

    @property
    def start_time_ns(self) -> int:
        """t0 [ns]: the ROS time of sample 0 (0 in fast mode)."""
        return self._t0_ns

    def busy(self) -> bool:
        """Whether a command is active or pending at the last published sample."""
        return self.command_executor.busy(self.sim_time)

    @property
    def failure(self) -> BaseException | None:
        """The exception that ended the sampling thread, if one did."""
        return self.sampler.failure if self.sampler else None

    @property
    def priority_warning(self) -> str | None:
        """Why the sampling thread runs without its realtime priority, if it does."""
        return self.sampler.priority_warning if self.sampler else None

    @property
    def behind_warning(self) -> str | None:
        """Set once if the sampling thread could not keep up with the control period."""
        return self.sampler.behind_warning if self.sampler else None

    def lag_summary(self) -> dict[str, float]:
        """Realtime mode: how late samples were published after their due wall time [s]
        (:meth:`frogleg_ros.execution.pacing.LagStatistics.summary`)."""
        return self.lag.summary()

    def speed_summary(self) -> dict[str, float]:
        """Fast mode: simulated over wall time while busy and while idle."""
        return self._pacer.summary(time.monotonic_ns(), self.samples)

    def summary(self) -> str:
        """The one-line summary printed at shutdown."""
        counts = ' '.join(f'{k}={v}' for k, v in self.published.items())
        line = (f'plant summary: mode={self.mode} samples={self.samples} '
                f'sim_time={self.sim_time:.3f}s {counts}')
        if self._fast:
            s = self.speed_summary()
            line += (f' busy_real_time_factor={s["busy_factor"]:.2f} '
                     f'(sim {s["busy_sim"]:.3f}s in {s["busy_wall"]:.3f}s) '
                     f'idle_real_time_factor={s["idle_factor"]:.3f}')
        else:
            lag = self.lag_summary()
            line += (f' max_lag_ms={lag["max"] * 1e3:.3f} mean_lag_ms={lag["mean"] * 1e3:.3f}'
                     f' p99_lag_ms={lag["p99"] * 1e3:.1f} late_2ms={int(lag["late_2ms"])}')
        return line + (f' faults={self._faults}' if self._faults else '')

    # -- the clocks --------------------------------------------------------------------------

    def start_clock(self) -> None:
        """Start the plant's clock if it has not started (the first sample, or command)."""
        if not self._started:
            self._start_clock()

    def _start_clock(self) -> None:
        """Sample k is due k periods from now (fast mode: from the timer's last nominal
        call, so a callback on time finds its sample due); t0 is now on the ROS clock."""
        self._started = True
        now_ns = time.monotonic_ns()
        ros_ns = self.get_clock().now().nanoseconds
        late = 0
        if self._timer is not None:
            until = self._timer.time_until_next_call()
            # the timer's phase: it keeps calling at creation + k * period (steady clock)
            late = self._dt_ns - until if until is not None and 0 <= until <= self._dt_ns else 0
        self._steady0_ns = now_ns - late
        self._pacer.anchor(self._steady0_ns)
        if not self._fast:
            self._t0_ns = ros_ns - late

    def _start_sampling(self) -> None:
        self.destroy_timer(self._starter)
        if not self._stopped:
            self.sampler.start()

    def stop_sampling(self) -> None:
        """Stop simulating and publishing (realtime mode: end the sampling thread; fast
        mode: cancel the timer); the node stays in the graph. Idempotent."""
        self._stopped = True
        if self.sampler is not None:
            self.sampler.stop()
        if self._timer is not None:
            self._timer.cancel()

    def _step_realtime(self) -> int:
        """The sampling thread's step (lock held): the samples due; when the next is due."""
        if not self._started:
            self._start_clock()
        due = (time.monotonic_ns() - self._steady0_ns) // self._dt_ns
        n = due - self.samples
        if n > 0:
            first_due_ns = self._steady0_ns + (self.samples + 1) * self._dt_ns
            self._advance(n)
            self.lag.record(first_due_ns, time.monotonic_ns(), n, self._dt_ns)
        return self._steady0_ns + (self.samples + 1) * self._dt_ns

    def _step_fast(self) -> None:
        with self.lock:
            self._step_fast_locked()

    def _step_fast_locked(self) -> None:
        if not self._started:
            self._start_clock()
            return
        busy = self.command_executor.busy(self.sim_time)
        n = self._pacer.due(time.monotonic_ns(), self.samples, busy, self._rtf)
        if busy:   # do not run past the end at the busy pace
            end = self.command_executor.end_time
            n = min(n, max(1, math.ceil(end * _NS / self._dt_ns - 1e-6) - self.samples))
        if n > 0:
            self._advance(n)

    # -- simulate and publish ----------------------------------------------------------------

    def _advance(self, n: int) -> None:
        """Simulate the next ``n`` samples and publish them."""
        if n == 1 and not self._fast:
            self._advance_one()
        else:
            self._advance_arrays(n)

    def _advance_arrays(self, n: int) -> None:
        k0 = self.samples
        rel_ns = np.arange(k0 + 1, k0 + n + 1, dtype=np.int64) * self._dt_ns
        t = rel_ns / _NS
        ex = self.command_executor
        p, v, _ = ex.state_at(t)
        try:
            m = self.robot.run(p)
        except FloatingPointError as exc:
            m = self._fault(exc, t)
            p, v, _ = ex.state_at(t)
        try:
            self.streams.publish(rel_ns + self._t0_ns, p, v, m)
        except Exception:
            if self.context.ok():
                raise
            return   # SIGINT/SIGTERM shut the context down from the signal thread mid-batch
        self.samples = k0 + n
        ex.prune(float(t[-1]))

    def _advance_one(self) -> None:
        """The realtime plant's every sample: :meth:`_advance` (1) in floats, no numpy call
        (the same values; a fault goes the array way)."""
        k = self.samples + 1
        rel_ns = k * self._dt_ns
        t = rel_ns / _NS
        p, v = self.command_executor.motor_state_one(t)
        try:
            sample = self.robot.step(p[0], p[1])
        except FloatingPointError:   # the robot is unchanged: again, to _fault
            self._advance_arrays(1)
            return
        try:
            self.streams.publish_one(rel_ns + self._t0_ns, p, v, sample)
        except Exception:
            if self.context.ok():
                raise
            return   # SIGINT/SIGTERM shut the context down from the signal thread
        self.samples = k
        self.command_executor.prune(t)

    def _fault(self, exc: Exception, t: np.ndarray):
        """The simulated arm left its modelled range: drop the commands, hold, go on."""
        self._faults += 1
        q = self.robot.state[:2]
        phi = float(np.clip(0.5 * (q[0] - q[1]), *self.command_intake.phi_limits))
        d = self.model.description
        r = float(np.clip(self.model.radial_position(phi), d.r_min, d.r_max))
        self.robot.reset(r, 0.5 * float(q[0] + q[1]))
        self.command_executor.clear(hold=self.robot.motor)
        self.diagnostics.refuse('the running command', f'{exc}; the arm was stopped at '
                                f'r = {r:.4f} m and the commands dropped')
        return self.robot.run(self.command_executor.motor_at(t))

    def destroy_node(self) -> None:
        """Stop sampling, print the summary line, then destroy the node."""
        if getattr(self, 'lock', None) is not None:
            self.stop_sampling()
            lines = [self.summary()] + (self.sampler.trace.lines('plant late')
                                        if self.sampler else [])
            print('\n'.join(lines), file=sys.stdout, flush=True)
        super().destroy_node()


def _spin(node: Plant) -> None:
    """Spin the plant (:func:`frogleg_ros.ros.sampling.spin_process`); a failure of the
    sampling thread is raised here."""
    spin_process(node, realtime=node.mode == 'realtime', priority=node.executor_priority)
    if node.failure is not None:
        raise node.failure


def main(args: list[str] | None = None) -> None:
    """Run the plant until SIGINT or SIGTERM, then print its summary line.

    With Fast DDS the plant's publishers send from the middleware's own thread
    (``RMW_FASTRTPS_PUBLICATION_MODE=ASYNCHRONOUS`` unless the environment sets it): a
    synchronous publish to a subscriber in another process blocks for ~80 us, which at 3-4
    messages per sample is most of the 1 ms period; asynchronous, it costs ~15 us.
    """
    os.environ.setdefault('RMW_FASTRTPS_PUBLICATION_MODE', 'ASYNCHRONOUS')
    run(Plant, args, spin=_spin)


if __name__ == '__main__':
    main()
