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

"""Tests for the plant node, in-process and launch-free.

Every test builds its nodes on a fresh rclpy Context with its own executor and spins in
bounded ``spin_once`` loops until what it waits for has happened. The listener shares the
plant's executor, which serves one message per subscription per wait, so its queues are deep
enough to hold every message of a test, and tests that check every message run the fast mode at
a bounded ``real_time_factor``; the speed test reads the plant's own counters.
"""

from __future__ import annotations

import math
import os
import time
from typing import Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
import ros_testing
from ros_testing import ros_graph
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory
import yaml

from frogleg_ros.core.diagnostics import format_stamp
from frogleg_ros.core.interpolation import interpolate
from frogleg_ros.core.messages import arrays_to_trajectory, COMMAND_JOINTS
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.robot_description import ConfigError
from frogleg_ros.core.wire import RawLayout
from frogleg_ros.nodes.plant.node import Plant
from frogleg_ros.nodes.plant.streams import JOINT_NAMES
from frogleg_ros.planning.trajectory import plan_move, Profile1D

TIMEOUT = 30.0   # s, upper bound of every wait; the waits end as soon as their condition holds
DT = 0.001
DT_NS = 1_000_000
MODEL = FrogLegModel()
PHI0 = MODEL.half_angle(0.22)


def spin_until(executor: SingleThreadedExecutor, condition: Callable[[], bool], what: str,
               timeout: float = TIMEOUT) -> None:
    ros_testing.spin_until(executor, condition, what, timeout)


def stamp_ns(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


class Listener(Node):
    """Keeps every message the plant publishes (under ``prefix``)."""

    def __init__(self, prefix: str = '', clock: bool = False, sensors: bool = True,
                 **kwargs) -> None:
        super().__init__('listener', **kwargs)
        # Deeper than a test's messages: this executor takes one message per subscription per
        # wait, so while the plant publishes batches the backlog waits in the reader's queue.
        qos = QoSProfile(depth=10000)
        self.js: list[tuple[int, list[float], list[float], list[str]]] = []
        self.pose: list[tuple[int, str, float, float, float, float, float, float]] = []
        self.imu: list[tuple[int, str, float, float, float, float, float]] = []
        self.clock: list[int] = []
        self.diagnostics: list[DiagnosticStatus] = []
        if sensors:
            self.create_subscription(JointState, f'{prefix}/joint_states', self._on_js, qos)
            self.create_subscription(PoseStamped, f'{prefix}/blade_pose', self._on_pose, qos)
            self.create_subscription(Imu, f'{prefix}/blade_imu', self._on_imu, qos)
        if clock:
            self.create_subscription(Clock, '/clock', lambda m: self.clock.append(
                m.clock.sec * 1_000_000_000 + m.clock.nanosec), qos)
        self.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: self.diagnostics.extend(m.status), 100)
        self.command = self.create_publisher(JointTrajectory, f'{prefix}/command', 10)

    def _on_js(self, m: JointState) -> None:
        self.js.append((stamp_ns(m.header), list(m.position), list(m.velocity), list(m.name)))

    def _on_pose(self, m: PoseStamped) -> None:
        p, o = m.pose.position, m.pose.orientation
        self.pose.append((stamp_ns(m.header), m.header.frame_id, p.x, p.y, p.z, o.z, o.w,
                          o.x + o.y))

    def _on_imu(self, m: Imu) -> None:
        a = m.linear_acceleration
        self.imu.append((stamp_ns(m.header), m.header.frame_id, a.x, a.y, a.z,
                         m.orientation_covariance[0], m.angular_velocity_covariance[0]))

    def levels(self, level: bytes) -> list[DiagnosticStatus]:
        return [s for s in self.diagnostics if s.level == level and 'plant' in s.name]


def motor_move(r_start: float, r_goal: float, settle: float = 0.5, spacing: float = 0.01):
    """(t, p, v, a) of the motor command for a smooth r move at theta = 0.

    The jerk-limited reference (Eq. 11 limits) through inverse kinematics phi(r), motor angles
    theta +- phi, as points every ``spacing`` s and at the profile's breakpoints, then one
    point at rest ``settle`` s after the motion end.
    """
    return profile_points(plan_move(r_start, r_goal), settle, spacing)


def profile_points(profile: Profile1D, settle: float = 0.5, spacing: float = 0.01):
    """:func:`motor_move` of any r profile, also one that starts in motion."""
    grid = np.arange(0.0, profile.duration, spacing)
    near = np.abs(grid[:, None] - profile.breakpoints[None, :]).min(axis=1) < 1e-3
    t = np.union1d(grid[~near], profile.breakpoints)
    r, rd, rdd = profile.evaluate(t)
    phi = MODEL.half_angle(r)
    jac = MODEL.radial_jacobian(phi)        # dr/dphi
    hess = MODEL.radial_hessian(phi)        # d2r/dphi2
    phid = rd / jac
    phidd = (rdd - hess * phid**2) / jac
    t = np.round(np.append(t, profile.duration + settle) * 1e9) / 1e9   # as the message has it
    phi, phid, phidd = np.append(phi, phi[-1]), np.append(phid, 0.0), np.append(phidd, 0.0)
    return (t, np.stack([phi, -phi], 1), np.stack([phid, -phid], 1),
            np.stack([phidd, -phidd], 1))


def command_msg(start_ns: int, t, p, v=None, a=None, joints=COMMAND_JOINTS) -> JointTrajectory:
    msg = arrays_to_trajectory(0.0, joints, t, p, v, a)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(start_ns, 1_000_000_000)
    return msg


def make_plant(context, mode='fast', **overrides) -> Plant:
    params = [Parameter('mode', value=mode)]
    params += [Parameter(k, value=v) for k, v in overrides.items()]
    return Plant(context=context, parameter_overrides=params)


def start(executor, plant: Plant, listener: Listener) -> None:
    """Spin until the listener hears the plant on every topic it subscribes."""
    executor.add_node(plant)
    executor.add_node(listener)
    spin_until(executor, lambda: listener.js and listener.pose and listener.imu,
               'the first samples')
    spin_until(executor, lambda: listener.command.get_subscription_count() == 1,
               'the plant to subscribe to command')


def arrays(listener: Listener):
    """The listener's samples from the first complete one on, as arrays."""
    js_t = np.array([m[0] for m in listener.js])
    pos = np.array([m[1] for m in listener.js])
    vel = np.array([m[2] for m in listener.js])
    pose_t = np.array([m[0] for m in listener.pose])
    pose = np.array([m[2:] for m in listener.pose])
    imu_t = np.array([m[0] for m in listener.imu])
    imu = np.array([m[2:5] for m in listener.imu])
    return js_t, pos, vel, pose_t, pose, imu_t, imu


# ---------------------------------------------------------------------- raw messages
def test_raw_layout_batches_deserialize_to_the_messages_they_stand_for():
    prototype = JointState(name=['a', 'bb', 'ccc'])
    prototype.header.frame_id = 'frame'
    prototype.effort = [7.0]
    layout = RawLayout(prototype, {'sec': ('header.stamp.sec', '<i4', 1),
                                   'nanosec': ('header.stamp.nanosec', '<u4', 1),
                                   'position': ('position', '<f8', 3)})
    rng = np.random.default_rng(1)
    batch = layout.batch(5)
    batch['sec'] = np.arange(5) + 1_700_000_000
    batch['nanosec'] = np.arange(5) * 123_456_789
    batch['position'] = rng.normal(size=(5, 3))
    for i, raw in enumerate(layout.messages(batch)):
        msg = deserialize_message(raw, JointState)
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1_700_000_000 + i,
                                                                    i * 123_456_789)
        assert msg.header.frame_id == 'frame' and msg.name == ['a', 'bb', 'ccc']
        assert list(msg.position) == batch['position'][i].tolist()
        assert list(msg.velocity) == [] and list(msg.effort) == [7.0]
        # one message packed field by field is the same bytes as the batch's
        assert layout.message(int(batch['sec'][i]), int(batch['nanosec'][i]),
                              *batch['position'][i].tolist()) == raw


def test_plant_messages_are_exactly_the_wire_cdr_that_strict_readers_accept():
    # serialize_message pads the end to 8 bytes; a bag of such messages fails rosbags
    typestore = pytest.importorskip('rosbags.typesys')
    store = typestore.get_typestore(typestore.Stores.ROS2_JAZZY)
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast')
        streams = plant.streams
        for layout, type_name in ((streams._js, 'sensor_msgs/msg/JointState'),
                                  (streams._pose, 'geometry_msgs/msg/PoseStamped'),
                                  (streams._imu, 'sensor_msgs/msg/Imu'),
                                  (streams._clock_layout, 'rosgraph_msgs/msg/Clock')):
            batch = layout.batch(2)
            for name in batch.dtype.names:
                batch[name] = 3
            for raw in layout.messages(batch):
                decoded = store.deserialize_cdr(raw, type_name)
                assert len(store.serialize_cdr(decoded, type_name)) == len(raw), type_name
        executor.add_node(plant)


def test_raw_layout_refuses_a_field_of_variable_size():
    with pytest.raises(ValueError, match='fixed-size'):
        RawLayout(JointState(), {'frame': ('header.frame_id', '<f8', 1)})


# ---------------------------------------------------------------------- execution
def test_smooth_move_is_executed_like_jtc_and_the_coupling_deflects():
    t, p, v, a = motor_move(0.22, 0.40)
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', real_time_factor=2.0)
        listener = Listener(context=context)
        start(executor, plant, listener)
        cmd_start = plant.stamp_ns + 50 * DT_NS
        listener.command.publish(command_msg(cmd_start, t, p, v, a))
        end_ns = cmd_start + int(round(t[-1] * 1e9))
        spin_until(executor, lambda: min(len(listener.js), len(listener.pose), len(listener.imu))
                   and min(listener.js[-1][0], listener.pose[-1][0], listener.imu[-1][0])
                   >= end_ns + 20 * DT_NS, 'the move and its settle tail')
        js_t, pos, vel, pose_t, pose, imu_t, imu = arrays(listener)
        ok = listener.levels(DiagnosticStatus.OK)
        assert ok and ok[0].message == 'command accepted'
        assert not plant.busy()
        assert listener.js[0][3] == JOINT_NAMES

    # every sample, on all three topics, stamps exactly one control period apart
    for stamps in (js_t, pose_t, imu_t):
        assert np.all(np.diff(stamps) == DT_NS)
    n = min(js_t.size, pose_t.size, imu_t.size)
    assert js_t[0] == pose_t[0] == imu_t[0] == DT_NS and js_t[-1] > end_ns
    js_t, pos, vel, pose, imu = js_t[:n], pos[:n], vel[:n], pose[:n], imu[:n]

    # motor angles: the command's quintic interpolation at the stamps
    s = (js_t - cmd_start) / 1e9
    expected_p, expected_v, _ = interpolate(t, p, v, a, t_query=s)
    before = s < 0
    expected_p[before] = [PHI0, -PHI0]
    expected_v[before] = 0.0
    np.testing.assert_allclose(pos[:, :2], expected_p, rtol=0, atol=1e-9)
    np.testing.assert_allclose(vel[:, :2], expected_v, rtol=0, atol=1e-9)

    # the couplings deflect while the arm accelerates: retainers lag the motors
    moving = (s > 0) & (s < t[-2])
    deflection = np.abs(pos[:, 2:] - pos[:, :2])
    assert deflection[moving].max() > 1e-3       # about J a / k: milliradians
    assert deflection[before].max() < 1e-12      # at rest before: aligned

    # blade pose in frogleg_base, theta = 0; reaches the goal within the residual vibration
    r = np.hypot(pose[:, 0], pose[:, 1])
    np.testing.assert_allclose(pose[:, 2], 0.0)
    np.testing.assert_allclose(pose[:, 4], 1.0, atol=1e-9)   # yaw 0: qw = 1
    assert listener.pose[0][1] == 'frogleg_base'
    np.testing.assert_allclose(r[before], 0.22, atol=1e-9)
    error = np.abs(r - 0.40)
    tail = (s >= t[-2]) & (s <= t[-1])         # the settle tail: uncompensated, it rings
    assert 1e-4 < error[tail].max() < 5e-3
    assert error[tail & (s > t[-1] - 0.1)].max() < 0.5 * error[tail & (s < t[-2] + 0.1)].max()
    assert error[s > t[-1]].max() < 2e-4

    # blade_imu, frame blade: radial acceleration = d2r/dt2 (theta does not move)
    assert listener.imu[0][1] == 'blade' and listener.imu[0][5] == -1.0
    fd = (r[2:] - 2 * r[1:-1] + r[:-2]) / DT**2
    acc = imu[1:-1, 0]
    peak = np.abs(acc).max()
    assert peak > 2.0                       # the move accelerates at up to 3 m/s^2
    assert np.abs(fd - acc).max() < 0.05 * peak
    np.testing.assert_allclose(imu[:, 1], 0.0, atol=1e-9)


def test_realtime_mode_stamps_are_the_ros_clock_and_every_sample_is_published():
    t, p, v, a = motor_move(0.22, 0.25, settle=0.1)
    before_ns = time.time_ns()
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'realtime')
        listener = Listener(context=context)
        start(executor, plant, listener)
        cmd_start = plant.stamp_ns + 50 * DT_NS
        listener.command.publish(command_msg(cmd_start, t, p, v, a))
        end_ns = cmd_start + int(round(t[-1] * 1e9))
        spin_until(executor, lambda: listener.imu and listener.imu[-1][0] > end_ns,
                   'the move')
        now_ns = plant.get_clock().now().nanoseconds
        plant.stop_sampling()   # let the listener drain its queues
        try:
            counts, lag, last_ns = dict(plant.published), plant.lag_summary(), plant.stamp_ns
            # the sampling thread publishes from construction on, so the listener hears
            # every sample from the first one after it matched
            spin_until(executor, lambda: all(m and m[-1][0] == last_ns for m in (
                listener.js, listener.pose, listener.imu)), 'the last samples')
        finally:
            plant.destroy_node()
        js_t, pos, *_ = arrays(listener)
    assert counts['clock'] == 0
    assert np.all(np.diff(js_t) == DT_NS)
    assert len(listener.js) == len(listener.pose) == len(listener.imu) == js_t.size
    first = (js_t[0] - plant.start_time_ns) // DT_NS
    assert js_t[0] == plant.start_time_ns + first * DT_NS and first >= 1
    assert js_t.size == counts['joint_states'] - first + 1
    # stamps follow the wall clock (the ROS clock is system time here): none before the plant
    # was made, none after the last was published (how late each is, benchmarks measure)
    assert before_ns <= plant.start_time_ns <= js_t[0] and js_t[-1] <= now_ns
    # every sample was published, and published after it was due
    assert lag['max'] >= lag['p99'] >= 0.0 and lag['mean'] >= 0.0
    s = (js_t - cmd_start) / 1e9
    inside = s >= 0
    np.testing.assert_allclose(pos[inside, :2], interpolate(t, p, v, a, t_query=s[inside])[0],
                               atol=1e-9)


def test_fast_mode_publishes_clock_once_per_batch_idle_and_busy():
    """The pace itself (real time when idle, real_time_factor while busy) is the pacer's
    (test_pacing.py, on a fake clock) and bench_plant's; here: /clock once per batch, at its
    last sample, so busy batches of several samples publish fewer clocks than samples."""
    t, p, v, a = motor_move(0.22, 0.40)
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', real_time_factor=0.0)
        listener = Listener(context=context, clock=True, sensors=False)
        executor.add_node(plant)
        executor.add_node(listener)
        spin_until(executor, lambda: len(listener.clock) > 10, '/clock')
        assert listener.clock[0] % DT_NS == 0 and listener.clock[0] < 1e9   # from 0

        idle_samples = plant.samples
        listener.command.publish(command_msg(plant.stamp_ns + 50 * DT_NS, t, p, v, a))
        spin_until(executor, plant.busy, 'the command')
        spin_until(executor, lambda: not plant.busy(), 'the end of the command')
        speed = plant.speed_summary()
        # the pacer counted the samples it ran busy and idle (simulated time, in periods)
        assert speed['busy_sim'] >= t[-1] - 1e-9 and speed['idle_sim'] >= idle_samples * DT
        assert plant.samples == plant.published['joint_states']
        # as fast as it can while busy: batches of up to FAST_BATCH samples, one clock each
        busy_samples = round(speed['busy_sim'] / DT)
        assert plant.published['clock'] <= plant.samples - busy_samples + busy_samples // 2
        assert all(c % DT_NS == 0 for c in listener.clock)   # each a sample's time
        assert np.all(np.diff(listener.clock) > 0)   # (the listener may miss some)
        assert listener.clock[-1] <= plant.stamp_ns


def test_command_stamped_in_the_past_starts_on_arrival_with_a_warning():
    t, p, v, a = motor_move(0.22, 0.25, settle=0.1)
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', real_time_factor=2.0)
        listener = Listener(context=context)
        start(executor, plant, listener)
        spin_until(executor, lambda: plant.sim_time > 0.3, 'some simulated time')
        sent_ns = time.time_ns()
        listener.command.publish(command_msg(plant.stamp_ns - 200 * DT_NS, t, p, v, a))
        spin_until(executor, lambda: listener.levels(DiagnosticStatus.WARN), 'the warning')
        heard_ns = time.time_ns()
        (warning,) = listener.levels(DiagnosticStatus.WARN)
        assert 'shifted' in warning.message
        values = {kv.key: kv.value for kv in warning.values}
        # when it reached the plant, on the plant node's clock (the system clock here)
        sec, nanosec = values['received'].split('.')
        assert sent_ns <= int(sec) * 1_000_000_000 + int(nanosec) <= heard_ns
        assert float(values['shift']) >= 0.2 and float(values['start']) > float(
            values['command_stamp'])
        (scheduled,) = plant.commands.trajectories
        assert scheduled.shifted and scheduled.start > scheduled.requested_start
        spin_until(executor, lambda: not plant.busy(), 'the end of the command')
        np.testing.assert_allclose(plant.robot.motor, p[-1], atol=1e-12)


def test_a_command_that_would_make_a_pending_one_jump_is_refused_and_the_pending_one_runs():
    # B was checked against the motors at rest at 0.22 m; A, stamped before it, would have
    # brought the arm to 0.30 m when B takes over: B's motors would jump by phi(0.22 m) -
    # phi(0.30 m) = 0.1740 rad
    tb, pb, vb, ab = motor_move(0.22, 0.25, settle=0.1)
    ta, pa, va, aa = motor_move(0.22, 0.30, settle=0.1)
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', real_time_factor=1.0)
        listener = Listener(context=context)
        start(executor, plant, listener)
        b_ns = plant.stamp_ns + 1000 * DT_NS
        listener.command.publish(command_msg(b_ns, tb, pb, vb, ab))
        spin_until(executor, lambda: listener.levels(DiagnosticStatus.OK), 'B taken')
        a_ns = plant.stamp_ns + 200 * DT_NS   # A ends before B's start, at 0.30 m
        listener.command.publish(command_msg(a_ns, ta, pa, va, aa))
        spin_until(executor, lambda: listener.levels(DiagnosticStatus.ERROR), 'A refused')
        (error,) = listener.levels(DiagnosticStatus.ERROR)
        # a hold at 0.22 m that ends before B: nothing jumps, taken
        hold = np.tile(pb[0], (2, 1))
        c_ns = plant.stamp_ns + 100 * DT_NS
        listener.command.publish(command_msg(c_ns, [0.0, 0.2], hold))
        spin_until(executor, lambda: len(listener.levels(DiagnosticStatus.OK)) == 2, 'C taken')
        assert len(plant.commands.trajectories) == 2
        spin_until(executor, lambda: not plant.busy(), 'the end of B')
        np.testing.assert_allclose(plant.robot.motor, pb[-1], atol=1e-12)
    assert error.message.startswith('refused command: it would leave the motors 0.1740 rad')
    assert f'the command stamped {format_stamp(b_ns)} s' in error.message
    assert 'that command would jump' in error.message
    assert error.message.endswith('or stamp it after the pending one ends')


# ---------------------------------------------------------------------- refusals
def _far(t, p, v, a):
    phi = MODEL.half_angle(np.linspace(0.22, 0.60, len(t)))   # 0.60 m > r_max + 0.02
    phi[-1] = MODEL.half_angle(0.605)
    return t, np.stack([phi, -phi], 1), None, None


BAD_COMMANDS = {
    'wrong joints': lambda t, p, v, a: dict(joints=('motor_1', 'motor_3')),
    'times not increasing': lambda t, p, v, a: dict(t=np.r_[t[:5], t[4], t[6:]]),
    'NaN': lambda t, p, v, a: dict(p=np.where(np.arange(len(t))[:, None] == 3, np.nan, p)),
    'too many points': lambda t, p, v, a: dict(t=np.arange(51) * 0.01, p=np.tile(p[0], (51, 1)),
                                               v=None, a=None),
    'out of workspace': lambda t, p, v, a: dict(zip('tpva', _far(t, p, v, a))),
    # planned for an arm at 0.30 m while it stands at 0.22 m: the motors would jump
    'starts away from the motors': lambda t, p, v, a: dict(
        zip('tpva', motor_move(0.30, 0.22, settle=0.1))),
}
REASONS = {'wrong joints': 'joint_names', 'times not increasing': 'strictly increasing',
           'NaN': 'non-finite', 'too many points': 'more than the 50 allowed',
           'out of workspace': 'leaves the workspace',
           'starts away from the motors': 'planned for an arm that is elsewhere'}


@pytest.mark.parametrize('case', sorted(BAD_COMMANDS))
def test_bad_command_is_refused_with_an_error_and_the_arm_does_not_move(case):
    t, p, v, a = motor_move(0.22, 0.30, settle=0.1)
    fields = dict(t=t, p=p, v=v, a=a)
    fields.update(BAD_COMMANDS[case](t, p, v, a))
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', real_time_factor=1.0,
                           max_points=50 if case == 'too many points' else 100_000)
        listener = Listener(context=context)
        start(executor, plant, listener)
        listener.command.publish(command_msg(plant.stamp_ns + 20 * DT_NS, **fields))
        spin_until(executor, lambda: listener.levels(DiagnosticStatus.ERROR), 'the refusal')
        last = plant.samples
        spin_until(executor, lambda: listener.js[-1][0] > plant.start_time_ns
                   + (last + 200) * DT_NS, 'more samples')
        (error,) = listener.levels(DiagnosticStatus.ERROR)
        assert not plant.commands.trajectories and not plant.busy()
        assert not listener.levels(DiagnosticStatus.OK)
    assert error.message.startswith('refused command') and REASONS[case] in error.message
    pos = np.array([m[1] for m in listener.js])
    np.testing.assert_allclose(pos, np.tile([PHI0, -PHI0, PHI0, -PHI0], (len(pos), 1)),
                               rtol=0, atol=1e-12)


def test_command_with_the_fast_plant_stamped_by_the_wall_clock_is_refused():
    t, p, v, a = motor_move(0.22, 0.25, settle=0.1)
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', real_time_factor=1.0)
        listener = Listener(context=context)
        start(executor, plant, listener)
        listener.command.publish(command_msg(time.time_ns(), t, p, v, a))
        spin_until(executor, lambda: listener.levels(DiagnosticStatus.ERROR), 'the refusal')
        assert 'use_sim_time' in listener.levels(DiagnosticStatus.ERROR)[0].message
        assert not plant.busy()


def test_arm_leaving_its_modelled_range_stops_it_with_an_error_and_publishing_goes_on():
    t, p, v, a = motor_move(0.22, 0.30, settle=0.1)
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', real_time_factor=1.0)
        listener = Listener(context=context)
        start(executor, plant, listener)
        run = plant.robot.run
        calls = []

        def failing_run(motor):
            calls.append(len(motor))
            if len(calls) == 1:
                raise FloatingPointError('phi = 1.7 rad left the arm\'s modelled range')
            return run(motor)

        listener.command.publish(command_msg(plant.stamp_ns + 20 * DT_NS, t, p, v, a))
        spin_until(executor, plant.busy, 'the command')
        plant.robot.run = failing_run
        spin_until(executor, lambda: listener.levels(DiagnosticStatus.ERROR), 'the error')
        assert 'modelled range' in listener.levels(DiagnosticStatus.ERROR)[0].message
        assert not plant.busy() and not plant.commands.trajectories
        n = plant.samples
        spin_until(executor, lambda: plant.samples > n + 50, 'more samples')
        js_t = [m[0] for m in listener.js]
    assert np.all(np.diff(js_t) == DT_NS)   # no sample lost to the fault


# ---------------------------------------------------------------------- namespaces
def test_namespaced_plant_publishes_and_listens_under_its_namespace():
    t, p, v, a = motor_move(0.22, 0.25, settle=0.1)
    with ros_graph() as (context, executor):
        plant = Plant(context=context, namespace='/robot1', parameter_overrides=[
            Parameter('mode', value='fast'), Parameter('real_time_factor', value=1.0)])
        listener = Listener('/robot1', context=context)
        start(executor, plant, listener)
        names = dict(plant.get_topic_names_and_types())
        for topic in ('joint_states', 'blade_pose', 'blade_imu', 'command'):
            assert f'/robot1/{topic}' in names and f'/{topic}' not in names
        assert '/clock' in names and '/robot1/clock' not in names
        listener.command.publish(command_msg(plant.stamp_ns + 20 * DT_NS, t, p, v, a))
        spin_until(executor, plant.busy, 'the command on /robot1/command')
        assert plant.get_fully_qualified_name() == '/robot1/plant'


# ---------------------------------------------------------------------- parameters
def test_params_file_configures_the_plant(config_path):
    section = yaml.safe_load(config_path.read_text())['/**/plant']['ros__parameters']
    with ros_graph() as (context, executor):
        plant = Plant(context=context, cli_args=['--ros-args', '--params-file',
                                                 str(config_path)])
        for name, value in section.items():
            assert plant.get_parameter(name).value == value, name
        assert plant.get_parameter('control_period').value == 0.001
        assert plant.get_parameter('robot.coupling_stiffness').value == 153.0
        assert plant.get_parameter('coupling_stiffness_1').value == 153.0   # the description's
        assert plant.robot.params.dt == 0.001
        executor.add_node(plant)


def test_mode_outside_its_choices_is_refused():
    with ros_graph() as (context, executor):
        with pytest.raises(ParameterException, match='realtime'):
            make_plant(context, 'warp')


@pytest.mark.parametrize('name, value', [('initial_r', 0.7), ('real_time_factor', -1.0),
                                         ('control_period', 0.0), ('accel_noise', -0.1)])
def test_parameter_out_of_its_range_is_refused_at_start(name, value):
    with ros_graph() as (context, executor):
        with pytest.raises(ParameterException):
            make_plant(context, 'fast', **{name: value})


def test_run_time_parameter_changes_are_validated():
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', real_time_factor=2.0)
        executor.add_node(plant)
        assert not plant.set_parameters([Parameter('real_time_factor', value=-1.0)])[0].successful
        assert not plant.set_parameters([Parameter('mode', value='realtime')])[0].successful
        assert not plant.set_parameters([Parameter('use_sim_time', value=True)])[0].successful
        assert not plant.set_parameters([Parameter('initial_r', value=0.3)])[0].successful
        assert plant.set_parameters([Parameter('real_time_factor', value=5.0)])[0].successful
        assert plant.get_parameter('real_time_factor').value == 5.0 and plant._rtf == 5.0
        assert plant.mode == 'fast'


def test_payload_mass_changes_the_true_arm_at_run_time():
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast')
        executor.add_node(plant)
        before = plant.robot.state
        assert not plant.set_parameters([Parameter('payload_mass', value=-1.0)])[0].successful
        assert plant.set_parameters([Parameter('payload_mass', value=0.128)])[0].successful
        assert plant.robot.params.description.payload_mass == 0.128
        np.testing.assert_array_equal(plant.robot.state, before)
        wafer = MODEL.description.replace(payload_mass=0.128)
        assert plant.robot.model.effective_inertia(0.4) == pytest.approx(
            FrogLegModel(wafer).effective_inertia(0.4), rel=1e-12)


def test_coupling_drift_set_at_run_time_changes_the_true_arm_and_keeps_its_state():
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast')
        executor.add_node(plant)
        before = plant.robot.state
        for name, value in (('coupling_stiffness_1', 0.0), ('coupling_damping_2', -0.1)):
            assert not plant.set_parameters([Parameter(name, value=value)])[0].successful
        assert plant.robot.params.stiffness == (153.0, 153.0)
        assert plant.set_parameters([Parameter('coupling_stiffness_1', value=170.0),
                                     Parameter('coupling_damping_2', value=1.5)])[0].successful
        assert plant.robot.params.stiffness == (170.0, 153.0)
        assert plant.robot.params.damping == (1.12, 1.5)
        np.testing.assert_array_equal(plant.robot.state, before)


def test_coupling_drift_reaches_a_running_realtime_plant_under_its_lock():
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'realtime', realtime_priority=0)
        executor.add_node(plant)
        spin_until(executor, lambda: plant.samples > 20, 'samples')
        assert plant.set_parameters([Parameter('coupling_stiffness_2', value=140.0)])[0].successful
        n = plant.samples
        spin_until(executor, lambda: plant.samples > n + 20, 'samples after the change')
        assert plant.robot.params.stiffness == (153.0, 140.0)
        assert plant.failure is None


def test_use_sim_time_is_refused_because_the_plant_is_the_time_source():
    with ros_graph() as (context, executor):
        with pytest.raises(ConfigError, match='time source'):
            make_plant(context, 'fast', use_sim_time=True)


def test_initial_pose_and_true_plant_parameters_are_applied():
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', initial_r=0.40, initial_theta=0.5,
                           coupling_stiffness_1=140.0, coupling_damping_2=1.5,
                           coriolis=False, seed=7)
        assert plant.robot.params.stiffness == (140.0, 153.0)
        assert plant.robot.params.damping == (1.12, 1.5)
        assert not plant.robot.params.coriolis and plant.robot.params.seed == 7
        phi = MODEL.half_angle(0.40)
        np.testing.assert_allclose(plant.robot.motor, [0.5 + phi, 0.5 - phi])
        np.testing.assert_allclose(plant.commands.motor_at([0.0])[0], plant.robot.motor)
        assert math.isclose(MODEL.radial_position(0.5 * (plant.robot.motor[0]
                                                         - plant.robot.motor[1])), 0.40)


# ---------------------------------------------------------------------- the sampling thread
def _sampling_thread_id(plant: Plant, executor) -> int:
    spin_until(executor,
               lambda: plant.sampler.thread is not None and plant.sampler.thread.native_id,
               'the sampling thread to start')
    return plant.sampler.thread.native_id


@pytest.mark.parametrize('priority', [7, 0])
def test_realtime_sampling_thread_runs_at_its_fifo_priority_or_says_why_not(priority):
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'realtime', realtime_priority=priority)
        executor.add_node(plant)
        tid = _sampling_thread_id(plant, executor)
        spin_until(executor, lambda: plant.samples > 10, 'samples')
        try:
            policy, value = os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority
        finally:
            plant.stop_sampling()
            plant.stop_sampling()    # idempotent
        assert not plant.sampler.thread.is_alive()
        plant.destroy_node()
    if priority == 0:   # 0 leaves the scheduling alone
        assert policy == os.SCHED_OTHER and plant.priority_warning is None
    elif _fifo_allowed(priority):   # this process may: the thread must run at the priority
        assert (policy, value) == (os.SCHED_FIFO, priority) and plant.priority_warning is None
    else:   # no permission here (not root, no rtprio limit): normal scheduling, and a warning
        assert policy == os.SCHED_OTHER and 'realtime_priority:=0' in plant.priority_warning


def _fifo_allowed(priority: int) -> bool:
    """Whether this process may put a thread at SCHED_FIFO ``priority`` (asked of the kernel
    with a thread of the test's own, put back to normal scheduling after)."""
    import threading
    result = []

    def probe():
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except PermissionError:
            result.append(False)
        else:
            result.append(True)
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))

    thread = threading.Thread(target=probe)
    thread.start()
    thread.join()
    return result[0]


def test_refused_realtime_priority_is_a_warning_that_says_how_to_allow_it(monkeypatch):
    def refuse(*args):
        raise PermissionError(1, 'Operation not permitted')

    monkeypatch.setattr(os, 'sched_setscheduler', refuse)
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'realtime')
        executor.add_node(plant)
        spin_until(executor, lambda: plant.samples > 10, 'samples at normal priority')
        plant.destroy_node()
    assert 'Operation not permitted' in plant.priority_warning
    assert 'limits.conf' in plant.priority_warning


def test_a_failing_sampling_thread_stops_the_plant_and_keeps_its_error():
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'realtime', realtime_priority=0)

        def broken(motor):
            raise RuntimeError('simulated fault')

        plant.robot.run = broken
        executor.add_node(plant)
        end = time.monotonic() + TIMEOUT
        with pytest.raises(ExternalShutdownException):   # spinning starts the thread
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.01)
        assert not context.ok(), 'the context was not shut down'
        assert isinstance(plant.failure, RuntimeError)
        plant.destroy_node()


def test_command_data_that_cannot_be_read_is_refused():
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', real_time_factor=1.0)
        listener = Listener(context=context)
        start(executor, plant, listener)
        listener.command.publish(b'\x00\x01\x00\x00' + b'\xff' * 6)   # cut short
        spin_until(executor, lambda: listener.levels(DiagnosticStatus.ERROR), 'the refusal')
        (error,) = listener.levels(DiagnosticStatus.ERROR)
        assert not plant.commands.trajectories
    assert 'could not be read' in error.message and 'JointTrajectory' in error.message


def test_a_plant_that_cannot_keep_up_still_publishes_every_sample_and_says_so():
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'realtime', realtime_priority=0)
        run, step = plant.robot.run, plant.robot.step

        def slow(motor):   # 1.5 periods of work per call, whatever the batch
            time.sleep(1.5 * DT)
            return run(motor)

        def slow_one(n1, n2):   # the same for a one-sample step
            time.sleep(1.5 * DT)
            return step(n1, n2)

        plant.robot.run, plant.robot.step = slow, slow_one
        listener = Listener(context=context)
        start(executor, plant, listener)
        spin_until(executor, lambda: plant.behind_warning is not None, 'the warning')
        plant.stop_sampling()
        last_ns = plant.stamp_ns
        spin_until(executor, lambda: listener.js and listener.js[-1][0] == last_ns,
                   'the last sample')
        plant.destroy_node()
    js_t = np.array([m[0] for m in listener.js])
    assert np.all(np.diff(js_t) == DT_NS)   # late, in batches, but none missing
    assert 'cannot keep up with control_period 1 ms' in plant.behind_warning
