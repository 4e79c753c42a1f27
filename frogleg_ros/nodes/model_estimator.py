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

"""model_estimator node: K_r, B_r and the payload from the moves the robot makes anyway.

Subscribes ``joint_states`` and ``blade_imu`` (best effort, keep last 1000: it matches a
reliable or a best-effort publisher; read raw with :mod:`frogleg_ros.core.wire`), ``command`` and
``/diagnostics`` (the plant's OK or WARN status per command says when it is executed:
``command_stamp``, ``start``, ``shift``, ``duration``) and ``/parameter_events`` (the
compensator's radial_stiffness, radial_damping and payload_mass in use). After each executed
move, its samples (from its start to its end plus ``settle_tail``,
:mod:`frogleg_ros.estimation.move_windows`) update the estimate
(:class:`frogleg_ros.estimation.radial_estimator. RadialEstimator`), published on ``/diagnostics``
with its standard deviations and the moves it comes from (doc/interfaces.md, "model_estimator").

With ``apply: true`` an estimate that passes :func:`frogleg_ros.estimation.estimation_rules.
estimate_refusal` is set on the compensator (SetParameters on ``<compensator>/set_parameters``)
between moves, never while a move executes; the next command uses it. A payload that departs
from the compensator's ``payload_mass`` by more than ``payload_departure`` is not applied
(a wafer lost or left is for the operator to declare): after two moves in a row it is an
ERROR that says by how much (:class:`~frogleg_ros.estimation.estimation_rules.PayloadWatch`). Each
safeguard publishes its own text and applies nothing: a move with missing or unusable samples
(WARN, the estimate unchanged), an estimate the rules refuse (WARN), a compensator that does
not answer or refuses the values (ERROR).

Run::

    ros2 run frogleg_ros model_estimator --ros-args --params-file config/frogleg.yaml \\
        -p apply:=true
"""

from __future__ import annotations

import math
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import ParameterEvent, ParameterType
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.clock import Clock, ClockType
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core import diagnostics as diag
from frogleg_ros.core.messages import COMMAND_JOINTS, trajectory_to_arrays, TrajectoryError
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.wire import (CdrError, read_imu_acceleration, read_joint_state,
                                   read_joint_trajectory)
from frogleg_ros.estimation.estimation_rules import (estimate_refusal, EstimationBounds,
                                                     PayloadWatch, samples_refusal,
                                                     values_to_apply)
from frogleg_ros.estimation.move_windows import Move, MoveLog, SensorBuffer
from frogleg_ros.estimation.radial_estimator import RadialEstimator
from frogleg_ros.estimation.samples import Estimate
from frogleg_ros.ros.node import (ConfiguredNode, declare_robot_description, declare_table,
                                  Diagnostics, run)
from frogleg_ros.ros.parameters import MODEL_ESTIMATOR
from frogleg_ros.ros.sampling import spin_process

__all__ = ['ModelEstimator', 'main', 'SENSOR_QOS']

_NS = 1_000_000_000
#: The sensor subscriptions: best effort matches a reliable and a best-effort publisher; the
#: queue holds a second at 1 kHz, as the plant's publishers do (doc/interfaces.md).
SENSOR_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT,
                        history=HistoryPolicy.KEEP_LAST)
#: How often ended moves and waiting estimates are looked at [s, steady clock].
_TICK = 0.05
#: The compensator's parameters an estimate sets, in Estimate.values order.
_PARAMETERS = diag.ESTIMATE_KEYS


class ModelEstimator(ConfiguredNode):
    """Estimates the compensator's K_r, B_r and payload from executed moves; applies them
    when ``apply`` is true.

    Parameters: ``apply`` and ``service_timeout`` (changeable at run time); ``compensator``,
    ``settle_tail``, ``forgetting``, the bounds (``max_*``, ``payload_departure``),
    ``control_period`` and ``robot.*`` (read-only). Keyword arguments go to
    :class:`rclpy.node.Node`.

    :param estimator: the estimator to use instead of a :class:`RadialEstimator` of the robot
        description (tests); it needs ``update(samples) -> Estimate``.
    :raises ParameterException: if a parameter is out of its range.
    """

    def __init__(self, node_name: str = 'model_estimator', *, estimator: Any = None,
                 **kwargs: Any) -> None:
        self._given_estimator = estimator
        super().__init__(node_name, **kwargs)

    def _setup(self) -> None:
        d = declare_robot_description(self)
        v = declare_table(self, MODEL_ESTIMATOR, d)
        self._dt = v['control_period']
        self.bounds = EstimationBounds(
            max_relative_std=(v['max_stiffness_std'], v['max_damping_std']),
            max_payload_std=v['max_payload_std'],
            max_relative_step=(v['max_stiffness_step'], v['max_damping_step']),
            max_payload_step=v['max_payload_step'], payload_departure=v['payload_departure'])
        #: the estimator (recursive over moves)
        self.estimator = self._given_estimator or RadialEstimator(FrogLegModel(d),
                                                                  forgetting=v['forgetting'])
        self.watch = PayloadWatch(self.bounds)
        self.buffer = SensorBuffer(self._dt)
        self.moves = MoveLog(int(round(v['settle_tail'] * _NS)))
        self.diagnostics = Diagnostics(self)
        ns = self.get_namespace()
        self._peers = ns if ns != '/' else ''
        name = v['compensator']
        if not name:
            raise ValueError("compensator is empty; give the compensator's node name, e.g. "
                             'compensator')
        self._compensator = name if name.startswith('/') else f'{self._peers}/{name}'
        self._set_client = self.create_client(SetParameters, f'{name}/set_parameters')
        self._get_client = self.create_client(GetParameters, f'{name}/get_parameters')
        #: the services' resolved names, for the statuses
        self.set_service = self.resolve_service_name(f'{name}/set_parameters')
        self._get_service = self.resolve_service_name(f'{name}/get_parameters')
        #: (K_r, B_r, payload) the compensator uses, None until it said
        self.current: tuple[float, float, float] | None = None
        self._asked = None
        #: command stamp [ns] -> its duration [ns], from ``command``
        self._durations: dict[int, int] = {}
        #: the latest estimate waiting to be applied between moves, with its move's stamp
        self._waiting: tuple[Estimate, str] | None = None
        self._in_flight = None
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        #: sensor samples taken (joint_states, blade_imu)
        self.received = {'joint_states': 0, 'blade_imu': 0}
        self.create_subscription(JointState, 'joint_states', self._on_joint_states, SENSOR_QOS,
                                 raw=True)
        self.create_subscription(Imu, 'blade_imu', self._on_imu, SENSOR_QOS, raw=True)
        self.create_subscription(JointTrajectory, 'command', self._on_command,
                                 QoSProfile(depth=10), raw=True)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                 QoSProfile(depth=100))
        self.create_subscription(ParameterEvent, '/parameter_events', self._on_parameter_event,
                                 QoSProfile(depth=100))
        self.create_timer(_TICK, self._tick, clock=self._steady)
        self.get_logger().info(f'estimating {self._compensator}\'s K_r, B_r and payload; '
                               f'apply: {str(v["apply"]).lower()}')

    # -- inputs ------------------------------------------------------------------------------

    def _on_joint_states(self, data: bytes) -> None:
        msg = _read(data, read_joint_state, JointState)
        try:
            i = [msg.name.index(j) for j in ('motor_1', 'motor_2', 'retainer_1', 'retainer_2')]
            p = msg.position
            values = (p[i[0]], p[i[1]], p[i[2]], p[i[3]])
        except (AttributeError, ValueError, IndexError):
            return   # unreadable, or not the plant's joints: a missing sample (a gap)
        self.received['joint_states'] += 1
        self.buffer.add_joint_state(diag.stamp_ns(msg.header.stamp), *values)

    def _on_imu(self, data: bytes) -> None:
        got = _read(data, read_imu_acceleration, Imu)
        if isinstance(got, Imu):
            got = (got.header.stamp.sec, got.header.stamp.nanosec, got.linear_acceleration.x)
        if got is None:
            return
        self.received['blade_imu'] += 1
        self.buffer.add_acceleration(got[0] * _NS + got[1], got[2])

    def _on_command(self, data: bytes) -> None:
        try:
            msg = read_joint_trajectory(data)
            points = trajectory_to_arrays(msg, COMMAND_JOINTS, 10_000_000).points
        except (CdrError, TrajectoryError, ValueError):
            return   # the plant refuses it too: no move
        self._durations[diag.stamp_ns(msg.header.stamp)] = int(round(float(points.t[-1]) * _NS))
        while len(self._durations) > 256:
            self._durations.pop(next(iter(self._durations)))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if (status.name.rpartition('/')[0] != self._peers
                    or status.level not in (DiagnosticStatus.OK, DiagnosticStatus.WARN)):
                continue
            values = {kv.key: kv.value for kv in status.values}
            if not {diag.COMMAND_STAMP, diag.START, diag.DURATION} <= set(values):
                continue   # not the plant's word on a command it executes
            try:
                stamp = diag.parse_stamp(values[diag.COMMAND_STAMP])
                start = diag.parse_stamp(values[diag.START])
                duration = self._durations.get(stamp)
                if duration is None:   # its command was not seen (this node started later)
                    duration = int(round(float(values[diag.DURATION]) * _NS))
                shift = float(values.get(diag.SHIFT, 0.0))
            except ValueError:
                continue
            self.moves.executed(Move(stamp, start, start + duration, shift))

    def _on_parameter_event(self, event: ParameterEvent) -> None:
        if event.node != self._compensator or self.current is None:
            return
        values = dict(zip(_PARAMETERS, self.current))
        for p in (*event.new_parameters, *event.changed_parameters):
            if p.name in values and p.value.type == ParameterType.PARAMETER_DOUBLE:
                values[p.name] = p.value.double_value
        current = tuple(values[n] for n in _PARAMETERS)
        if current[2] != self.current[2]:
            self.watch.reset()   # a payload declared: past departures say nothing of it
        self.current = current

    def _ask_current(self) -> None:
        """Ask the compensator for the values it uses (once it answers, parameter events keep
        them current)."""
        if self._asked is not None and not self._asked.done():
            return
        if not self._get_client.service_is_ready():
            return
        self._asked = self._get_client.call_async(GetParameters.Request(names=list(_PARAMETERS)))
        self._asked.add_done_callback(self._on_current)

    def _on_current(self, future) -> None:
        response = future.result()
        if response is None or self.current is not None:
            return
        got = [v.double_value if v.type == ParameterType.PARAMETER_DOUBLE else math.nan
               for v in response.values]
        if len(got) == 3 and all(math.isfinite(x) for x in got):
            self.current = tuple(got)

    # -- after each move ---------------------------------------------------------------------

    def _tick(self) -> None:
        if self.current is None:
            self._ask_current()
        now = self.buffer.latest_ns
        if now is None:
            return
        for move in self.moves.ended(now):
            self._estimate(move)
        self._serve_waiting(now)

    def _estimate(self, move: Move) -> None:
        """Update the estimate with one ended move, publish it, watch the payload, and keep
        it to apply if it may be."""
        stamp = diag.format_stamp(move.command_stamp_ns)
        samples = self.buffer.samples(*self.moves.window(move))
        refusal = samples_refusal(samples, self._dt)
        estimate = None
        if refusal is None:
            try:
                estimate = self.estimator.update(samples)
            except ValueError as exc:
                refusal = str(exc)
        if estimate is None:
            self._warn(f'{refusal}; the estimate is unchanged', command_stamp=stamp,
                       samples=len(samples))
            return
        self.diagnostics.ok(f'estimate after move {stamp}: K_r = '
                            f'{estimate.radial_stiffness:.4g} +- {estimate.stiffness_std:.2g} '
                            f'N m/rad, B_r = {estimate.radial_damping:.4g} +- '
                            f'{estimate.damping_std:.2g} N m s/rad, payload = '
                            f'{estimate.payload_mass:.4f} +- {estimate.payload_std:.4f} kg',
                            **_estimate_values(estimate), command_stamp=stamp,
                            samples=len(samples))
        if self.current is None:
            if self.get_parameter('apply').value:
                self._warn(f'estimate not applied: {self._compensator}\'s radial_stiffness, '
                           'radial_damping and payload_mass are not known (no answer on '
                           f'{self._get_service}); is the compensator running in this '
                           'namespace?', command_stamp=stamp)
            return
        lost = self.watch.update(estimate, self.current[2])
        if lost:
            self.get_logger().error(lost)
            self.diagnostics.report(DiagnosticStatus.ERROR, lost, command_stamp=stamp,
                                    **_estimate_values(estimate))
        if not self.get_parameter('apply').value:
            return
        refusal = estimate_refusal(estimate, self.current, self.bounds)
        if refusal:
            self._warn(f'{refusal}; nothing applied', command_stamp=stamp)
            return
        self._waiting = (estimate, stamp)   # a later estimate replaces one still waiting

    def _warn(self, text: str, **values: Any) -> None:
        self.get_logger().warning(text)
        self.diagnostics.report(DiagnosticStatus.WARN, text, **values)

    def _serve_waiting(self, now_ns: int) -> None:
        """Set the waiting estimate on the compensator once no move executes."""
        if self._in_flight is not None:
            future, deadline, stamp = self._in_flight
            if not future.done() and self._steady.now().nanoseconds > deadline:
                future.cancel()
                self._in_flight = None
                self.diagnostics.refuse('the estimate', f'{self.set_service} did not '
                                        'answer within service_timeout; nothing applied',
                                        command_stamp=stamp)
            return
        if self._waiting is not None and not self.get_parameter('apply').value:
            self._waiting = None   # apply was set false meanwhile
        if self._waiting is None or self.moves.executing(now_ns):
            return
        estimate, stamp = self._waiting
        self._waiting = None
        if not self._set_client.service_is_ready():
            self.diagnostics.refuse('the estimate', f'{self.set_service} is not '
                                    f'available: is {self._compensator} running? nothing '
                                    'applied', command_stamp=stamp)
            return
        values = values_to_apply(estimate, self.current[2], self.bounds)
        request = SetParameters.Request(parameters=[
            Parameter(n, value=float(x)).to_parameter_msg() for n, x in values.items()])
        future = self._set_client.call_async(request)
        timeout = self.get_parameter('service_timeout').value
        self._in_flight = (future, self._steady.now().nanoseconds + int(timeout * _NS), stamp)
        future.add_done_callback(lambda f: self._on_set(f, values, stamp))

    def _on_set(self, future, values: dict[str, float], stamp: str) -> None:
        """The compensator's answer. SetParameters sets each parameter on its own: the ones
        it took are in use even when it refused another, and the status says which."""
        self._in_flight = None
        if future.cancelled():
            return
        response = future.result()
        results = list(response.results) if response is not None else []
        if len(results) != len(values):
            self.diagnostics.refuse('the estimate', f'{self._compensator} answered '
                                    f'{len(results)} results for {len(values)} parameters; '
                                    'check its parameters with ros2 param get',
                                    command_stamp=stamp)
            return
        taken = {n: x for (n, x), r in zip(values.items(), results) if r.successful}
        refused = [f'{n}: {r.reason or "refused"}' for n, r in zip(values, results)
                   if not r.successful]
        current = dict(zip(_PARAMETERS, self.current))
        current.update(taken)
        self.current = tuple(current[n] for n in _PARAMETERS)
        if refused:
            kept = (f'; it took {", ".join(taken)}' if taken else '; nothing applied')
            self.diagnostics.refuse('the estimate', f'{self._compensator} refused it '
                                    f'({"; ".join(refused)}){kept}', command_stamp=stamp)
            return
        self.diagnostics.ok('estimate applied: ' + ', '.join(f'{n} = {x:.6g}'
                                                             for n, x in values.items()),
                            kind=diag.KIND_APPLIED, command_stamp=stamp,
                            **{n: f'{x:.9g}' for n, x in values.items()})


def _read(data: bytes, reader, msg_type):
    """``reader(data)`` (:mod:`frogleg_ros.core.wire`); an encoding it does not read goes to
    rclpy's deserializer; None if neither reads it."""
    try:
        return reader(data)
    except CdrError:
        pass
    try:
        return deserialize_message(data, msg_type)
    except Exception:   # noqa: BLE001 (rclpy raises several kinds for bad data)
        return None


def _estimate_values(estimate: Estimate) -> dict[str, str]:
    """The status values of an estimate (doc/interfaces.md, "model_estimator")."""
    out = {diag.KIND: diag.KIND_ESTIMATE}
    for name, value, std in zip(_PARAMETERS, estimate.values, estimate.stds):
        out[name] = f'{value:.9g}'
        out[f'{name}_std'] = f'{std:.9g}'
    out[diag.MOVES] = str(estimate.moves)
    out['separable'] = str(bool(estimate.separable)).lower()
    out['excitation'] = estimate.excitation
    return out


def main(args: list[str] | None = None) -> None:
    """Run the model estimator until SIGINT or SIGTERM, with the events executor
    (:func:`~frogleg_ros.ros.sampling.spin_process`): the wait-set executor takes one message
    per subscription per round, too few for two 1 kHz topics beside the rest."""
    run(ModelEstimator, args, spin=spin_process)


if __name__ == '__main__':
    main()
