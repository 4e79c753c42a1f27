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

"""compensator node: blade references in, precompensated motor commands out.

Subscribes ``reference`` (joints ``blade_r``, ``blade_theta``) and publishes ``command``
(joints ``motor_1``, ``motor_2``), one message per reference with its ``header.stamp``, then an
OK status on ``/diagnostics`` with ``controller``, ``reference_stamp``, ``compute_ms`` and
``points`` (doc/interfaces.md). The controller (parameter ``controller``) is one of seven: LTV
FBS (the paper's Section 3), ``ltv_coriolis``, LTI FBS at ``lti_pose``, the input shapers
``zv``, ``zvd`` and ``ei``, or ``none``; the maths is :mod:`frogleg_ros.compensation.feedforward`
(and, for a reference that starts in motion, :mod:`frogleg_ros.compensation.replacement`).
K_r and B_r are the parameters ``radial_stiffness`` and ``radial_damping``, not set:
``identification_file``'s; set at run time (by hand, or by ``model_estimator``), the next command
uses them, as it uses ``payload_mass``. A malformed reference, or a command beyond the motors'
limits, is refused with an ERROR status and nothing is published. A command is published only once
``command`` has matched its subscribers (:mod:`frogleg_ros.ros.delivery`: a restarted plant,
or a restarted compensator, is still being discovered); it is held up to ``delivery_timeout``,
then refused with an ERROR naming ``reference_stamp`` and nothing moves.

A reference that starts in motion, stamped while the command of an earlier one runs (a stop or
a preemption), is commanded as a replacement (:mod:`frogleg_ros.compensation.running_commands`):
the command published for the running reference is spliced from that stamp on, compensated from the
state it leaves the blade in there (:func:`frogleg_ros.compensation.replacement.replace_command`,
with the controller that computed it), and the rest is published with the reference's stamp, a
point every control period; its status names the command it ``replaces``. A reference that starts
in motion with no running command to join, or whose stamp is off the running command's control
grid, is refused with the reason and the running command continues. Each command's running form
(its samples and the model's prediction under them) is computed right after it is published, so
a stop does not wait for it.

Run::

    ros2 run frogleg_ros compensator --ros-args --params-file config/frogleg.yaml \\
        -p controller:=lti -p lti_pose:=0.40
"""

from __future__ import annotations

from collections import OrderedDict
import dataclasses
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.compensation.command_cache import CommandCache
from frogleg_ros.compensation.controller import CompensatorController
from frogleg_ros.compensation.feedforward import (compensator_settings, identified_model,
                                                  sample_reference)
from frogleg_ros.compensation.motor_limits import MotorLimitError
from frogleg_ros.compensation.running_commands import (orphan_refusal, PublishedCommand,
                                                       PublishedCommands, replacement_points,
                                                       splice, warm_up)
from frogleg_ros.core.defaults import CONTROLLERS, DISCRETIZATIONS
from frogleg_ros.core.diagnostics import COMMAND_STAMP, format_stamp, parse_stamp, stamp_ns, START
from frogleg_ros.core.frames import base_frame_refusal, frame_refusal
from frogleg_ros.core.messages import (COMMAND_JOINTS, REFERENCE_JOINTS, trajectory_bytes,
                                       trajectory_to_arrays, TrajectoryError)
from frogleg_ros.core.model import FrogLegModel, payload_model
from frogleg_ros.core.robot_description import ConfigError
from frogleg_ros.core.wire import CdrError, HEADER_STAMP, header_stamp
from frogleg_ros.ros.delivery import HeldMessages, unmatched
from frogleg_ros.ros.node import (ChoiceValidator, COMMAND_STATUS, command_status_qos,
                                  ConfiguredNode, declare_robot_description, declare_table,
                                  Diagnostics, run)
from frogleg_ros.ros.parameters import COMPENSATOR
from frogleg_ros.ros.priority import normal_priority
from frogleg_ros.ros.sampling import spin_process

__all__ = ['Compensator', 'main']

#: How often held commands are looked at again [s].
_HOLD_PERIOD = 0.02

#: Parameters that may change at run time; validated together by compensator_settings.
_DYNAMIC = ('controller', 'lti_pose', 'degree', 'knot_spacing', 'discretization')


class Compensator(ConfiguredNode):
    """Turns each reference into a motor command with the configured controller.

    Parameters: ``controller``, ``lti_pose``, ``degree``, ``knot_spacing``, ``discretization``,
    ``payload_mass``, ``radial_stiffness`` and ``radial_damping`` (changeable at run time,
    validated; the last two, not set, are set at start to the identification file's);
    ``identification_file``,
    ``max_points``, ``command_cache_size``, ``motor_max_velocity``,
    ``motor_max_acceleration``, ``control_period``,
    ``delivery_timeout``,
    ``base_frame`` and ``robot.*`` (read-only). Keyword arguments go to :class:`rclpy.node.Node`.

    :raises ConfigError: if the identification file is missing or malformed.
    :raises ValueError: if the parameters do not make a safe controller.
    """

    def __init__(self, node_name: str = 'compensator', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)

    def _setup(self) -> None:
        d = declare_robot_description(self)
        values = declare_table(self, COMPENSATOR, d)
        #: the SCHED_FIFO priority its executor's thread asks for in its own process
        self.executor_priority = values['executor_priority']
        self._dt = values['control_period']
        self._dt_ns = int(round(self._dt * 1e9))
        #: the commands published, for a stop or preemption to join
        # (frogleg_ros.compensation.running_commands)
        self.published = PublishedCommands()
        #: the last references commanded, by content: their samples and running command
        self._moves: OrderedDict[bytes, PublishedCommand] = OrderedDict()
        self._controller_key: tuple = ()
        self._controller: CompensatorController | None = None
        ident = values['identification_file']
        self._max_points = values['max_points']
        #: the commands of recent references, by content (frogleg_ros.compensation.command_cache)
        self.command_cache = CommandCache(values['command_cache_size'])
        self._max_velocity = values['motor_max_velocity']
        self._max_acceleration = values['motor_max_acceleration']
        self._base_frame = values['base_frame']
        if base_frame_refusal(self._base_frame):
            raise ValueError(base_frame_refusal(self._base_frame))
        self._identified = self._radial_model(identified_model(d, ident), values)
        self._model = payload_model(self._identified, values['payload_mass'])
        self._choices = ChoiceValidator({'controller': CONTROLLERS,
                                         'discretization': DISCRETIZATIONS})
        self._spec, self._settings = self._configure({})
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        self._diagnostics = Diagnostics(self, command_status=True)
        self.command_pub = self.create_publisher(JointTrajectory, 'command', QoSProfile(depth=10))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        #: commands waiting for ``command`` to match its subscribers (frogleg_ros.ros.delivery)
        self.held = HeldMessages(self, self.command_pub, lambda: steady.now().nanoseconds)
        self.create_timer(_HOLD_PERIOD, self._serve_held, clock=steady)
        # the plant's word: a command it refused never ran, and no stop may join it
        self.create_subscription(DiagnosticArray, COMMAND_STATUS, self._on_status,
                                 command_status_qos())
        # raw: a reference seen before (but for its stamp) is commanded from its bytes
        self.create_subscription(JointTrajectory, 'reference', self._on_reference_data,
                                 QoSProfile(depth=10), raw=True)
        warm_up(self.controller().feedforward)   # the first stop's fit as fast as the others'
        self.get_logger().info(
            f'controller {self._spec.key}, K_r = {self._model.radial_stiffness:g} N m/rad, '
            f'B_r = {self._model.radial_damping:g} N m s/rad')

    def _radial_model(self, identified: FrogLegModel, values: dict[str, Any]) -> FrogLegModel:
        """The model with ``radial_stiffness`` and ``radial_damping`` where they are set;
        those not set are set here to the identification file's (``ros2 param get`` shows
        what the commands use).

        :raises ConfigError: if a set value does not make a model, or the file's is outside
            the parameter's range.
        """
        k_r = values['radial_stiffness']
        b_r = values['radial_damping']
        unset = [Parameter(name, value=value) for name, value, given in (
            ('radial_stiffness', identified.radial_stiffness, k_r),
            ('radial_damping', identified.radial_damping, b_r)) if given is None]
        for result in self.set_parameters(unset):
            if not result.successful:
                raise ConfigError(f'the identification file\'s {result.reason}; set '
                                  'radial_stiffness and radial_damping, or identify again')
        try:
            return FrogLegModel(identified.description,
                                radial_stiffness=identified.radial_stiffness if k_r is None
                                else k_r,
                                radial_damping=identified.radial_damping if b_r is None else b_r)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f'radial_stiffness, radial_damping: {exc}') from None

    def _with_radial(self, params) -> FrogLegModel:
        """The model (without payload) that ``params`` would make, or :attr:`_identified`.

        :raises ValueError: if the values do not make a model.
        """
        k_r, b_r = self._identified.radial_stiffness, self._identified.radial_damping
        for p in params:
            if p.name == 'radial_stiffness':
                k_r = p.value
            elif p.name == 'radial_damping':
                b_r = p.value
        if (k_r, b_r) == (self._identified.radial_stiffness, self._identified.radial_damping):
            return self._identified
        return FrogLegModel(self._identified.description, radial_stiffness=k_r,
                            radial_damping=b_r)

    def _configure(self, changes: dict[str, Any]):
        values = {name: self.get_parameter(name).value for name in _DYNAMIC}
        values.update(changes)
        return compensator_settings(self._model, dt=self._dt, **values)

    def _validate(self, params) -> SetParametersResult:
        result = self._choices(params)
        if not result.successful:
            return result
        try:
            identified = self._with_radial(params)
            for p in params:
                if p.name == 'payload_mass':
                    payload_model(identified, p.value)
            self._configure({p.name: p.value for p in params if p.name in _DYNAMIC})
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply(self, params) -> None:
        identified = self._with_radial(params)
        if identified is not self._identified:
            self._identified = identified
            self._model = payload_model(identified, self.get_parameter('payload_mass').value)
            self.get_logger().info(f'K_r = {identified.radial_stiffness:g} N m/rad, B_r = '
                                   f'{identified.radial_damping:g} N m s/rad')
        for p in params:
            if p.name == 'payload_mass':
                self._model = payload_model(self._identified, p.value)
                self.get_logger().info(f'payload_mass {p.value:g} kg: M_r(0.40 m) = '
                                       f'{self._model.effective_inertia(0.40):.5f} kg m^2')
        if any(p.name in _DYNAMIC for p in params):
            self._spec, self._settings = self._configure({})
            self.get_logger().info(f'controller {self._spec.key}, degree '
                                   f'{self._settings.degree}, knot_spacing '
                                   f'{self._settings.knot_spacing:g} s, '
                                   f'{self._settings.discretization}')

    @property
    def controller_key(self) -> str:
        """The running controller: ``ltv``, ``lti400``, ``none``."""
        return self._spec.key

    def _on_status(self, msg: DiagnosticArray) -> None:
        """The plant's word on a command: refused (it never ran), or executed from
        ``start`` (later than its stamp when it arrived late: a stop joins it on that grid)."""
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            try:
                stamp = parse_stamp(values[COMMAND_STAMP])
                if status.level == DiagnosticStatus.ERROR:
                    self.published.refused(stamp)
                elif START in values:
                    self.published.executed(stamp, parse_stamp(values[START]))
            except (KeyError, ValueError):
                continue

    def controller(self) -> CompensatorController:
        """The controller the next command is computed with (built again when the model,
        the controller or its settings change: a parameter change builds a new one)."""
        key = (self._model, self._spec, self._settings)
        if self._controller is None or any(a is not b for a, b in zip(key, self._controller_key)):
            self._controller = CompensatorController(
                self._model, self._spec, self._settings, self._dt, self._max_points,
                self._max_velocity, self._max_acceleration)
            self._controller_key = key
            self._moves.clear()
        return self._controller

    def _on_reference_data(self, data: bytes) -> None:
        t0 = time.perf_counter()
        spec = self._spec
        try:
            sec, nanosec = header_stamp(data)
            running = self.published.running_at(sec * 1_000_000_000 + nanosec)
        except CdrError:
            running = None
        kept = None if running is not None else self.command_cache.stamped(data, self.controller())
        if kept is not None:   # the same reference as one commanded before, another start
            cmd, n_points = kept
            stamp = format_stamp(sec * 1_000_000_000 + nanosec)
            self._send(cmd, stamp, spec, n_points, (time.perf_counter() - t0) * 1e3, True)
            self._keep(data, sec * 1_000_000_000 + nanosec, None)
            return
        try:
            msg = deserialize_message(data, JointTrajectory)
        except Exception as exc:   # noqa: BLE001 (rclpy raises several kinds for bad data)
            self._diagnostics.refuse('reference', f'its data could not be read ({exc}); send '
                                     'a trajectory_msgs/msg/JointTrajectory', controller=spec.key)
            return
        if running is not None and _starts_in_motion(msg):
            self._on_replacement(msg, running, t0)
            return
        self._on_reference(msg, data, t0)

    def _keep(self, data: bytes, stamp_ns: int, ref) -> None:
        """Keep the command just published for a stop or preemption to join, and compute its
        running command now (after the publish: a stop then need not wait for it).

        :param ref: its reference's points, or None for one commanded before (by content).
        """
        key = bytes(data[:HEADER_STAMP.start]) + bytes(data[HEADER_STAMP.stop:])
        controller = self.controller().feedforward
        known = self._moves.get(key)
        if known is None:
            if ref is None:
                return   # not kept: a cache of this size holds more than _moves (rare)
            _, r, theta = sample_reference(ref, self._dt, self._max_points)
            duration = int(round(float(ref.t[-1]) * 1e9))
            known = PublishedCommand(0, 0, duration, controller, r, theta)
            self._moves[key] = known
            while len(self._moves) > max(self.command_cache.size, 1):
                self._moves.popitem(last=False)
        self._moves.move_to_end(key)
        command = dataclasses.replace(known, origin_ns=stamp_ns, stamp_ns=stamp_ns,
                                      end_ns=stamp_ns + known.end_ns)
        self.published.add(command)
        try:
            with normal_priority():   # as long as the move: not at executor_priority
                known._running = command.running()
        except ValueError as exc:   # the command was computed from this reference: a bug
            self.get_logger().warning(f'the command stamped {format_stamp(stamp_ns)} s cannot '
                                      f'be replaced (no stop or preemption joins it): {exc}')

    def _on_replacement(self, msg: JointTrajectory, running: PublishedCommand,
                        t0: float) -> None:
        """A reference stamped while ``running`` runs: a stop or preemption. Its command is
        the running command spliced from the reference's stamp on (frogleg_ros.
        running_commands), stamped the same; refused, the running command continues."""
        cpu0 = time.thread_time()
        handoff_ns = stamp_ns(msg.header.stamp)
        stamp = format_stamp(handoff_ns)
        spec = running.controller.spec
        refusal = frame_refusal(msg.header.frame_id, self._base_frame, 'reference')
        values = dict(controller=spec.key, reference_stamp=stamp,
                      replaces=format_stamp(running.stamp_ns))
        if refusal:
            self._diagnostics.refuse('reference', refusal, **values)
            return
        try:
            ref = trajectory_to_arrays(msg, REFERENCE_JOINTS, self._max_points).points
            _, r, theta = sample_reference(ref, self._dt, self._max_points)
            spliced, h = splice(running, handoff_ns, self._dt_ns, r, theta)
            points = replacement_points(running.running(), spliced, h)
            self.controller().check(points)
        except MotorLimitError as exc:
            self._diagnostics.refuse('command', f'{exc}; the running command continues',
                                     **values)
            return
        except (TrajectoryError, ValueError) as exc:
            self._diagnostics.refuse('reference', f'{exc} (a replacement of the command stamped '
                                     f'{format_stamp(running.stamp_ns)} s); the running command '
                                     'continues', **values)
            return
        cmd = trajectory_bytes(msg.header.stamp, COMMAND_JOINTS, *points,
                               frame_id=self._base_frame)
        self.published.add(PublishedCommand(
            running.origin_ns, handoff_ns, handoff_ns + int(round(float(ref.t[-1]) * 1e9)),
            running.controller, spliced.r, spliced.theta, spliced))
        # its CPU time beside the wall time: how much of compute_ms other processes took
        self._send(cmd, stamp, spec, len(points.t), (time.perf_counter() - t0) * 1e3, False,
                   replaces=values['replaces'],
                   cpu_ms=f'{(time.thread_time() - cpu0) * 1e3:.3f}')

    def _on_reference(self, msg: JointTrajectory, data: bytes, t0: float) -> None:
        stamp = format_stamp(stamp_ns(msg.header.stamp))
        spec = self._spec
        refusal = frame_refusal(msg.header.frame_id, self._base_frame, 'reference')
        if refusal:
            self._diagnostics.refuse('reference', refusal, controller=spec.key,
                                     reference_stamp=stamp)
            return
        try:
            ref = trajectory_to_arrays(msg, REFERENCE_JOINTS, self._max_points).points
            refusal = orphan_refusal(None if ref.v is None else ref.v[0],
                                     None if ref.a is None else ref.a[0], stamp)
            if refusal:
                raise ValueError(refusal)
            hits = self.command_cache.hits
            # the FBS fit of a new move takes as long as the move is long: at normal priority
            # (executor_priority is for the stop's replacement, bounded by handoff_lead)
            with normal_priority():
                points = self.command_cache.command(self.controller(), ref)
        except MotorLimitError as exc:
            self._diagnostics.refuse('command', str(exc), controller=spec.key,
                                     reference_stamp=stamp)
            return
        except (TrajectoryError, ValueError) as exc:
            self._diagnostics.refuse('reference', str(exc), controller=spec.key,
                                     reference_stamp=stamp)
            return
        # the message's CDR bytes, written from the arrays (no Python message of every point)
        cmd = trajectory_bytes(msg.header.stamp, COMMAND_JOINTS, *points,
                               frame_id=self._base_frame)
        n_points = len(points.t)
        self.command_cache.keep_stamped(data, cmd, n_points)
        cached = self.command_cache.hits > hits
        self._send(cmd, stamp, spec, n_points, (time.perf_counter() - t0) * 1e3, cached)
        self._keep(data, stamp_ns(msg.header.stamp), ref)

    def _send(self, cmd: bytes, stamp: str, spec, n_points: int, compute_ms: float,
              cached: bool, **extra: str) -> None:
        """Publish a command now, or hold it until ``command`` matches its subscribers.

        :param extra: more values of its status (``replaces``: the stamp of the command it
            replaces).
        """

        def published() -> None:
            self.get_logger().debug(f'command for reference {stamp}: {spec.key}, '
                                    f'{n_points} points in {compute_ms:.1f} ms')
            self._diagnostics.ok('command published', controller=spec.key,
                                 reference_stamp=stamp, compute_ms=f'{compute_ms:.3f}',
                                 points=n_points, cached=str(cached).lower(), **extra)

        def expired(reason: str) -> None:
            topic = self.command_pub.topic_name
            self._diagnostics.refuse(
                'command', f'{reason} after {timeout:g} s (delivery_timeout): it was not '
                'published and nothing moves; check that the plant (the robot\'s driver) runs '
                f'in this namespace and subscribes {topic} with reliable, volatile QoS (ros2 '
                f'topic info -v {topic})', controller=spec.key, reference_stamp=stamp,
                topic=topic)

        timeout = self.get_parameter('delivery_timeout').value
        if self.held.offer(cmd, timeout, published, expired):
            # why, said after the offer: a command that can go is not kept waiting for the
            # graph query and the log call (~0.3 ms of CPU)
            reason = unmatched(self, self.command_pub) or 'commands before it are held'
            self.get_logger().info(f'command for reference {stamp} held: {reason}')

    def _serve_held(self) -> None:
        if len(self.held):
            self.held.serve()


def _starts_in_motion(msg: JointTrajectory) -> bool:
    """Whether a reference's first point has a velocity or an acceleration: a stop or a
    preemption (frogleg_ros.planning.handoff); a new move starts at rest."""
    if not msg.points:
        return False
    first = msg.points[0]
    return any(x != 0.0 for x in first.velocities) or any(x != 0.0 for x in first.accelerations)


def _spin(node: Compensator) -> None:
    """Spin in its own process, the executor's thread at ``executor_priority``
    (:func:`frogleg_ros.ros.sampling.spin_process`)."""
    spin_process(node, priority=node.executor_priority)


def main(args: list[str] | None = None) -> None:
    """Run the compensator until SIGINT or SIGTERM."""
    run(Compensator, args, spin=_spin)


if __name__ == '__main__':
    main()
