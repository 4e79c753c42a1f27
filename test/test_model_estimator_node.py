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

"""The model_estimator node against doc/interfaces.md, in-process.

A stand-in plant (:class:`SensorPlayer`) publishes the samples of moves simulated beforehand
by :class:`~frogleg_ros.execution.simulated_robot.SimulatedRobot` on joint_states and blade_imu,
with the plant's status per move on /diagnostics, so that a test can drop samples or break the
accelerometer; the compensator is the real node (or a stand-in that refuses every set). Where
a test needs an estimate the rules accept or refuse for a stated reason, the estimator is
given (:class:`GivenEstimates`), fed by the same samples. The last test runs the real plant,
compensator and estimator. Every wait is a bounded spin until the status it waits for.
"""

from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
import pytest
from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_testing import graph_namespace
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.compensation.feedforward import identified_model
from frogleg_ros.core import diagnostics as diag
from frogleg_ros.core.messages import arrays_to_trajectory, REFERENCE_JOINTS
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.robot_description import RobotDescription
from frogleg_ros.estimation.samples import Estimate
from frogleg_ros.execution.simulated_robot import Measurements, PlantParameters, SimulatedRobot
from frogleg_ros.nodes.compensator import Compensator
from frogleg_ros.nodes.model_estimator import ModelEstimator
from frogleg_ros.nodes.plant.node import Plant
from frogleg_ros.planning.reference import plan_goal, reference_points

TIMEOUT = 20.0   # s, upper bound of every wait; each ends as soon as its condition holds
DT = 0.001
_NS = 1_000_000_000
MODEL = FrogLegModel()
IDENTIFIED = identified_model(RobotDescription())
T0_NS = 100 * _NS   # the first move's start


def move_motor(r0: float, r1: float, duration: float = 0.6, rest: float = 0.4) -> np.ndarray:
    """Motor angles (N, 2) of a quintic r move from r0 to r1 [m], then at rest."""
    t = np.arange(1, int(round((duration + rest) / DT)) + 1) * DT
    s = np.clip(t / duration, 0.0, 1.0)
    r = r0 + (r1 - r0) * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
    phi = MODEL.half_angle(r)
    return np.column_stack([phi, -phi])


def simulated_moves(stiffness: float = 153.0, n: int = 2) -> list[Measurements]:
    """Moves 0.22 -> 0.58 m and back on a simulated robot with the given couplings."""
    robot = SimulatedRobot(PlantParameters(stiffness=(stiffness, stiffness)), r=0.22)
    ends = [(0.22, 0.58), (0.58, 0.22)]
    return [robot.run(move_motor(*ends[i % 2])) for i in range(n)]


MOVES = simulated_moves()


class SensorPlayer(Node):
    """The plant's side of the graph for model_estimator: a status per move, then its samples
    (and a few after, so the move's settle tail is over); records /diagnostics."""

    def __init__(self, **kwargs) -> None:
        super().__init__('plant', **kwargs)
        self.js_pub = self.create_publisher(JointState, 'joint_states', 1000)
        self.imu_pub = self.create_publisher(Imu, 'blade_imu', 1000)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 100)
        self.statuses: list[DiagnosticStatus] = []
        self.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: self.statuses.extend(m.status), 100)
        self.next_ns = T0_NS
        self.sent = 0

    def executed(self, stamp_ns: int, start_ns: int, duration: float) -> None:
        st = DiagnosticStatus(level=DiagnosticStatus.OK, name=self.get_fully_qualified_name(),
                              message='command accepted')
        st.values = [KeyValue(key=k, value=v) for k, v in (
            (diag.COMMAND_STAMP, diag.format_stamp(stamp_ns)),
            (diag.START, diag.format_stamp(start_ns)), (diag.SHIFT, '0.000000000'),
            (diag.DURATION, f'{duration:.6f}'))]
        msg = DiagnosticArray(status=[st])
        self.diag_pub.publish(msg)

    def samples(self, t_ns, motor, retainer, accel) -> None:
        for k in range(len(t_ns)):
            sec, nanosec = divmod(int(t_ns[k]), _NS)
            js = JointState(name=['motor_1', 'motor_2', 'retainer_1', 'retainer_2'],
                            position=[*map(float, motor[k]), *map(float, retainer[k])])
            js.header.stamp.sec, js.header.stamp.nanosec = sec, nanosec
            imu = Imu()
            imu.header.stamp = js.header.stamp
            imu.linear_acceleration.x = float(accel[k])
            self.js_pub.publish(js)
            self.imu_pub.publish(imu)
            self.sent += 1

    def errors(self) -> list[DiagnosticStatus]:
        return [s for s in self.statuses if s.level == DiagnosticStatus.ERROR]

    def from_estimator(self, level=None) -> list[DiagnosticStatus]:
        return [s for s in self.statuses if s.name.endswith('/model_estimator')
                and (level is None or s.level == level)]


def values(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def play(graph, player: SensorPlayer, estimator: ModelEstimator, meas: Measurements,
         drop=slice(0, 0), accel=None) -> str:
    """One move: the plant's status, then its samples in bursts (each spun until the
    estimator took it), then until the estimator has said something about the move.

    :param drop: samples not published (a lossy link).
    :param accel: the accelerometer readings to publish instead of the move's.
    :returns: the move's command stamp as the statuses write it.
    """
    n = len(meas.t)
    t_ns = player.next_ns + np.arange(n, dtype=np.int64) * int(DT * _NS)
    stamp_ns = t_ns[0] - 200_000_000
    duration = n * DT - 0.25   # the command's end: its tail (0.2 s) ends before the samples
    player.executed(int(stamp_ns), int(t_ns[0]), duration)
    stamp = diag.format_stamp(int(stamp_ns))
    graph.spin_until(lambda: estimator.moves.executing(int(t_ns[0])), 'the plant status')
    keep = np.ones(n, dtype=bool)
    keep[drop] = False
    a = meas.accel_radial if accel is None else accel
    for i in range(0, n, 100):
        idx = np.flatnonzero(keep[i:i + 100]) + i
        target = estimator.received['joint_states'] + idx.size
        player.samples(t_ns[idx], meas.motor[idx], meas.retainer[idx], a[idx])
        graph.spin_until(lambda: estimator.received['joint_states'] >= target, 'the samples')
    player.next_ns = int(t_ns[-1]) + 10 * int(DT * _NS)
    graph.spin_until(lambda: any(values(s).get(diag.COMMAND_STAMP) == stamp
                                 for s in player.from_estimator()), 'the estimate of the move')
    return stamp


def said(player: SensorPlayer, stamp: str, level=None) -> list[str]:
    """What the estimator said about the move stamped ``stamp``."""
    return [s.message for s in player.from_estimator(level)
            if values(s).get(diag.COMMAND_STAMP) == stamp]


class GivenEstimates:
    """An estimator that returns the estimates it is given, one per move (the samples still
    pass the node's checks first)."""

    def __init__(self, *estimates: Estimate) -> None:
        self.estimates = list(estimates)
        self.moves = 0

    def update(self, samples) -> Estimate:
        self.moves += 1
        return self.estimates.pop(0)


def estimate(k=160.0, b=1.15, m=0.0, k_std=0.1, b_std=0.001, m_std=0.001) -> Estimate:
    return Estimate(k, b, m, k_std, b_std, m_std, 2, True, 'given', 0.5)


class RefusingCompensator(Node):
    """A compensator stand-in whose parameters refuse every change."""

    def __init__(self, **kwargs) -> None:
        super().__init__('compensator', **kwargs)
        for name, value in zip(diag.ESTIMATE_KEYS, (152.94, 1.118, 0.0)):
            self.declare_parameter(name, value)
        self.add_on_set_parameters_callback(lambda params: SetParametersResult(
            successful=False, reason='the arm is being calibrated'))


@pytest.fixture
def graph():
    with graph_namespace(TIMEOUT) as g:
        yield g


def start(graph, apply=True, estimator=None, compensator=Compensator, namespace=None,
          **params):
    """A compensator, model_estimator (apply as given) and the sensor player, connected."""
    ns = {} if namespace is None else {'namespace': namespace}
    comp = graph.add(compensator(context=graph.ctx, **ns))
    est = graph.add(ModelEstimator(context=graph.ctx, estimator=estimator, parameter_overrides=[
        Parameter('apply', value=apply), *(Parameter(k, value=v) for k, v in params.items())],
        **ns))
    player = graph.add(SensorPlayer(context=graph.ctx, **ns))
    graph.spin_until(lambda: est.current is not None, "the compensator's values")
    graph.spin_until(lambda: player.js_pub.get_subscription_count() >= 1
                     and player.imu_pub.get_subscription_count() >= 1, 'the match')
    return comp, est, player


def radial(comp) -> tuple[float, float, float]:
    return tuple(comp.get_parameter(n).value for n in diag.ESTIMATE_KEYS)


# ---------------------------------------------------------------------- estimates, applied
@pytest.mark.parametrize('apply', [True, False], ids=['apply', 'no apply'])
def test_an_estimate_is_published_after_each_move_and_applied_between_moves_only_if_asked(
        graph, apply):
    comp, est, player = start(graph, apply, GivenEstimates(estimate(), estimate(k=161.0)))
    before = radial(comp)
    assert before == (IDENTIFIED.radial_stiffness, IDENTIFIED.radial_damping, 0.0)
    stamp = play(graph, player, est, MOVES[0])
    (status,) = [s for s in player.from_estimator(DiagnosticStatus.OK)
                 if values(s).get(diag.KIND) == diag.KIND_ESTIMATE]
    v = values(status)
    assert v[diag.COMMAND_STAMP] == stamp and v[diag.MOVES] == '2'
    assert float(v['radial_stiffness']) == 160.0 and float(v['radial_stiffness_std']) == 0.1
    assert float(v['payload_mass_std']) == 0.001 and v['separable'] == 'true'
    if apply:
        graph.spin_until(lambda: radial(comp)[0] == 160.0, 'the estimate applied')
        assert radial(comp) == (160.0, 1.15, 0.0)
        assert comp._model.radial_stiffness == 160.0    # the next command uses it
        graph.spin_until(lambda: any(values(s).get(diag.KIND) == diag.KIND_APPLIED
                                     for s in player.from_estimator()), 'the applied status')
        play(graph, player, est, MOVES[1])
        graph.spin_until(lambda: radial(comp)[0] == 161.0, 'the second estimate applied')
    else:
        play(graph, player, est, MOVES[1])
        assert radial(comp) == before and comp._model.radial_stiffness == before[0]
    assert not player.errors()


def test_an_estimate_waits_while_the_next_move_executes_and_is_applied_after_it(graph):
    comp, est, player = start(graph, True, GivenEstimates(estimate()))
    meas = MOVES[0]
    n = len(meas.t)
    # the next move starts within the first one's settle tail and lasts 0.5 s
    window_end = player.next_ns + int((n * DT - 0.25 + 0.2) * _NS)
    next_start = window_end - 20_000_000
    player.executed(next_start - 1, next_start, 0.5)
    stamp = play(graph, player, est, meas)
    assert said(player, stamp, DiagnosticStatus.OK)          # estimated ...
    for _ in range(10):                                      # ... and held: a move executes
        graph.executor.spin_once(timeout_sec=0.01)
    assert est.moves.executing(est.buffer.latest_ns)
    assert radial(comp)[0] == IDENTIFIED.radial_stiffness
    # the next move's samples (held at its last pose) until it has ended
    t_ns = player.next_ns + np.arange(600, dtype=np.int64) * int(DT * _NS)
    last = len(meas.t) - 1
    for i in range(0, 600, 100):
        target = est.received['joint_states'] + 100
        idx = [last] * 100
        player.samples(t_ns[i:i + 100], meas.motor[idx], meas.retainer[idx],
                       meas.accel_radial[idx])
        graph.spin_until(lambda: est.received['joint_states'] >= target, 'the samples')
    graph.spin_until(lambda: radial(comp)[0] == 160.0, 'the estimate applied after the move')
    assert not est.moves.executing(est.buffer.latest_ns)


def test_a_namespaced_estimator_hears_and_sets_only_its_own_namespace(graph):
    outsider = graph.add(Compensator(context=graph.ctx))      # at the root: left alone
    comp, est, player = start(graph, True, GivenEstimates(estimate()), namespace='/robot1')
    assert est.set_service == '/robot1/compensator/set_parameters'
    play(graph, player, est, MOVES[0])
    graph.spin_until(lambda: radial(comp)[0] == 160.0, 'the estimate applied under /robot1')
    assert radial(outsider)[0] == IDENTIFIED.radial_stiffness
    assert {s.name for s in player.from_estimator()} == {'/robot1/model_estimator'}


# ---------------------------------------------------------------------- safeguards
@pytest.mark.parametrize('fault, text', [
    ('dropped samples', 'gap of'),
    ('stuck accelerometer', 'accelerometer is stuck'),
    ('NaN accelerometer', 'accel_radial is not finite'),
])
def test_a_move_with_unusable_samples_is_refused_and_nothing_is_applied(graph, fault, text):
    given = GivenEstimates(estimate())
    comp, est, player = start(graph, True, given)
    meas = MOVES[0]
    accel = meas.accel_radial.copy()
    drop = slice(0, 0)
    if fault == 'dropped samples':
        drop = slice(300, 320)
    elif fault == 'stuck accelerometer':
        accel[:] = 0.5
    else:
        accel[400] = math.nan
    stamp = play(graph, player, est, meas, drop=drop, accel=accel)
    (message,) = said(player, stamp, DiagnosticStatus.WARN)
    assert text in message and 'the estimate is unchanged' in message
    assert given.moves == 0 and radial(comp)[0] == IDENTIFIED.radial_stiffness


@pytest.mark.parametrize('given, text', [
    (estimate(k_std=5.0), 'K_r = 160 N m/rad has a std of 3.12 %'),
    (estimate(k=220.0), 'K_r would step from 152.9 to 220 N m/rad (+43.8 %'),
    (estimate(k=45.0), "K_r = 45 N m/rad is outside the robot's range [50, 400]"),
], ids=['std', 'step', 'range'])
def test_an_estimate_the_rules_refuse_is_said_and_not_applied(graph, given, text):
    comp, est, player = start(graph, True, GivenEstimates(given))
    stamp = play(graph, player, est, MOVES[0])
    graph.spin_until(lambda: said(player, stamp, DiagnosticStatus.WARN), 'the refusal')
    warnings = said(player, stamp, DiagnosticStatus.WARN)
    assert len(warnings) == 1 and text in warnings[0] and 'nothing applied' in warnings[0]
    assert radial(comp) == (IDENTIFIED.radial_stiffness, IDENTIFIED.radial_damping, 0.0)


def test_a_compensator_that_refuses_the_set_is_an_error_and_nothing_changes(graph):
    comp, est, player = start(graph, True, GivenEstimates(estimate()),
                              compensator=RefusingCompensator)
    stamp = play(graph, player, est, MOVES[0])
    graph.spin_until(lambda: said(player, stamp, DiagnosticStatus.ERROR), 'the refusal')
    (message,) = said(player, stamp, DiagnosticStatus.ERROR)
    assert 'refused the estimate' in message and 'the arm is being calibrated' in message
    assert message.endswith('nothing applied')
    assert radial(comp) == (152.94, 1.118, 0.0) and est.current == (152.94, 1.118, 0.0)


def test_an_estimate_from_the_real_estimator_is_published_with_its_stds(graph):
    comp, est, player = start(graph, False)
    stamp = play(graph, player, est, MOVES[0])
    (status,) = [s for s in player.from_estimator(DiagnosticStatus.OK)
                 if values(s).get(diag.COMMAND_STAMP) == stamp]
    v = values(status)
    assert float(v['radial_stiffness']) == pytest.approx(153.0, rel=0.05)
    assert float(v['radial_stiffness_std']) > 0 and v[diag.MOVES] == '1'
    assert float(v['payload_mass']) == pytest.approx(0.0, abs=0.02)


# ---------------------------------------------------------------------- a wafer lost
def test_a_payload_departing_two_moves_in_a_row_is_an_error_that_says_by_how_much(graph):
    # the compensator carries a wafer (0.128 kg) the arm no longer has
    lost = [estimate(m=0.001), estimate(m=0.002)]
    comp, est, player = start(graph, True, GivenEstimates(*lost))
    assert comp.set_parameters([Parameter('payload_mass', value=0.128)])[0].successful
    graph.spin_until(lambda: est.current[2] == 0.128, 'the payload event')
    first = play(graph, player, est, MOVES[0])
    second = play(graph, player, est, MOVES[1])
    graph.spin_until(lambda: said(player, second, DiagnosticStatus.ERROR), 'the error')
    assert not said(player, first, DiagnosticStatus.ERROR)
    (message,) = said(player, second, DiagnosticStatus.ERROR)
    assert 'payload departs from the declared payload_mass = 0.128 kg' in message
    assert '(-126 g) for 2 moves in a row' in message
    # K_r, B_r are applied; the departed payload is the operator's to declare
    graph.spin_until(lambda: radial(comp)[0] == 160.0, 'K_r applied')
    assert radial(comp)[2] == 0.128


# ---------------------------------------------------------------------- with the real plant
class References(Node):
    """Publishes references to the compensator, stamped on the fast plant's clock."""

    def __init__(self, **kwargs) -> None:
        super().__init__('probe', **kwargs)
        self.pub = self.create_publisher(JointTrajectory, 'reference', 10)

    def move(self, plant: Plant, start: float, goal: float) -> int:
        """Publish the reference of a move of r from ``start`` to ``goal`` [m], starting 0.3 s
        after the plant's time now; returns its stamp [ns]."""
        stamp_ns = plant.stamp_ns + 300_000_000
        (move,) = plan_goal((start, 0.0), (goal, 0.0))
        self.pub.publish(arrays_to_trajectory(stamp_ns / _NS, REFERENCE_JOINTS,
                                              *reference_points(move, 0.5)))
        return stamp_ns


@pytest.mark.slow
def test_a_wafer_lost_on_the_arm_only_is_an_error_within_two_moves(graph):
    # the plant (the true arm) and the compensator both carry a wafer; then it falls off the
    # arm: the plant's payload_mass goes to 0, the compensator is not told
    wafer = [Parameter('payload_mass', value=0.128)]
    plant = graph.add(Plant(context=graph.ctx, parameter_overrides=[
        Parameter('mode', value='fast'), Parameter('real_time_factor', value=2.0), *wafer]))
    comp = graph.add(Compensator(context=graph.ctx, parameter_overrides=wafer))
    player = graph.add(SensorPlayer(context=graph.ctx))   # only its /diagnostics record
    refs = graph.add(References(context=graph.ctx))
    # the estimator on an executor of its own, drained every round: the graph's executor takes
    # one message per subscription per round, and the plant publishes up to 20 samples a round
    own = SingleThreadedExecutor(context=graph.ctx)
    est = ModelEstimator(context=graph.ctx)
    own.add_node(est)

    def until(condition, what, timeout=TIMEOUT):
        deadline = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < deadline, f'timed out waiting for {what}'
            graph.executor.spin_once(timeout_sec=0.001)
            taken = -1
            while taken != sum(est.received.values()):   # until its queues are empty
                taken = sum(est.received.values())
                for _ in range(4):
                    own.spin_once(timeout_sec=0.0)

    try:
        until(lambda: est.current == (*radial(comp)[:2], 0.128)
              and refs.pub.get_subscription_count() >= 1
              and comp.command_pub.get_subscription_count() >= 1, 'the graph')
        assert plant.set_parameters([Parameter('payload_mass', value=0.0)])[0].successful
        poses = [0.22, 0.58, 0.22]
        stamps = []
        for k in range(2):
            stamps.append(diag.format_stamp(refs.move(plant, poses[k], poses[k + 1])))
            until(lambda: said(player, stamps[-1]), f'the estimate of move {k + 1}', 60.0)
        until(lambda: said(player, stamps[1], DiagnosticStatus.ERROR), 'the error', 60.0)
    finally:
        own.remove_node(est)
        est.destroy_node()
        own.shutdown()
    assert not said(player, stamps[0], DiagnosticStatus.ERROR)
    (error,) = said(player, stamps[1], DiagnosticStatus.ERROR)
    assert 'payload departs from the declared payload_mass = 0.128 kg' in error
    assert 'for 2 moves in a row' in error and '(-128 g)' in error
