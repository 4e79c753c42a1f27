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

"""The nodes' documented refusals (doc/interfaces.md), each probed on both sides of its limit.

The plant refuses a command whose first point is more than 0.01 rad from the motor angles at
its start unless the lead-in to it is slower than 5 rad/s (like joint_trajectory_controller's
start tolerance), or that would leave the motors more than that from the first point of a
command pending after it, and a command that leaves the workspace (plus its 20 mm margin) at
either end. The recorder flushes at its ``flush_period`` (what a crash can lose).
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
import pytest
from rclpy.parameter import Parameter
from ros_testing import ros_graph
from test_plant_node import (command_msg, DT_NS, Listener, make_plant, MODEL, motor_move,
                             spin_until)

from frogleg_ros.execution.execution_rules import MAX_LEAD_IN_SPEED, MAX_START_JUMP
from frogleg_ros.nodes.recorder import Recorder

PHI0 = MODEL.half_angle(0.22)


def lead_in_command(gap_r: float, speed: float):
    """A move planned from r = 0.22 + gap_r (the arm stands at 0.22 m) whose first point comes
    ``gap / speed`` s after the start, so the lead-in to it runs at ``speed`` rad/s."""
    t, p, v, a = motor_move(0.22 + gap_r, 0.30, settle=0.1)
    gap = abs(float(p[0, 0]) - PHI0)
    return gap, (t + gap / speed, p, v, a)


def plant_and_listener(context, executor, **params):
    """A fast plant and a listener of its /diagnostics that can command it, matched."""
    plant = make_plant(context, 'fast', real_time_factor=0.0, **params)
    listener = Listener(context=context, sensors=False)
    executor.add_node(plant)
    executor.add_node(listener)
    spin_until(executor, lambda: listener.command.get_subscription_count() == 1,
               'the plant to subscribe to command')
    return plant, listener


def send(executor, plant, listener, fields):
    listener.command.publish(command_msg(plant.stamp_ns + 20 * DT_NS, *fields))
    spin_until(executor, lambda: any('command_stamp' in {kv.key for kv in s.values}
                                     for s in listener.diagnostics if 'plant' in s.name),
               "the plant's status for the command")


@pytest.mark.parametrize('factor', [1.25, 0.8])
def test_a_lead_in_faster_than_the_limit_is_refused_and_a_slower_one_executed(factor):
    speed = MAX_LEAD_IN_SPEED * factor
    gap, fields = lead_in_command(0.01, speed)
    assert gap > MAX_START_JUMP         # 0.024 rad: beyond the start tolerance
    with ros_graph() as (context, executor):
        plant, listener = plant_and_listener(context, executor)
        send(executor, plant, listener, fields)
        errors = listener.levels(DiagnosticStatus.ERROR)
        if factor > 1:
            (error,) = errors
            assert 'planned for an arm that is elsewhere' in error.message
            assert f'lead-in slower than {MAX_LEAD_IN_SPEED:g} rad/s' in error.message
            assert not plant.commands.trajectories
        else:
            assert not errors
            end = plant.start_time_ns + int(round(fields[0][-1] * 1e9)) + 30 * DT_NS
            spin_until(executor, lambda: plant.stamp_ns > end, 'the end of the move')
            # the motors went where the command ends (0.30 m): the lead-in was executed
            motors = plant.commands.motor_at(np.array([plant.sim_time]))[0]
            np.testing.assert_allclose(motors, fields[1][-1], rtol=0, atol=1e-12)


@pytest.mark.parametrize('gap_r, refused', [(0.001, False), (0.01, True)])
def test_a_first_point_away_from_the_motors_with_no_lead_in_is_refused_beyond_001_rad(
        gap_r, refused):
    t, p, v, a = motor_move(0.22 + gap_r, 0.30, settle=0.1)     # first point at t = 0
    with ros_graph() as (context, executor):
        plant, listener = plant_and_listener(context, executor)
        send(executor, plant, listener, (t, p, v, a))
        errors = listener.levels(DiagnosticStatus.ERROR)
        assert bool(errors) == refused
        if not refused:   # 0.0049 rad: a jump within the tolerance, executed with a warning
            (warn,) = listener.levels(DiagnosticStatus.WARN)
            assert 'the motors jump' in warn.message


@pytest.mark.parametrize('gap, refused', [(0.0099, False), (0.0101, True)])
def test_a_command_leaving_the_motors_away_from_a_pending_one_is_refused_beyond_001_rad(
        gap, refused):
    # B (0.22 -> 0.25 m, first point at t = 0) is pending 2 s ahead; A, stamped before it, holds
    # the motors `gap` rad from B's first point when B takes over
    tb, pb, vb, ab = motor_move(0.22, 0.25, settle=0.1)
    phi = np.array([PHI0, PHI0 - gap])
    a_points = np.stack([phi, -phi], 1)
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', real_time_factor=1.0)
        listener = Listener(context=context, sensors=False)
        executor.add_node(plant)
        executor.add_node(listener)
        spin_until(executor, lambda: listener.command.get_subscription_count() == 1,
                   'the plant to subscribe to command')
        listener.command.publish(command_msg(plant.stamp_ns + 2000 * DT_NS, tb, pb, vb, ab))
        spin_until(executor, lambda: listener.levels(DiagnosticStatus.OK), 'B taken')
        listener.command.publish(command_msg(plant.stamp_ns + 100 * DT_NS, [0.0, 0.2],
                                             a_points))
        spin_until(executor, lambda: len(listener.diagnostics) >= 2, "the word on A")
        errors = listener.levels(DiagnosticStatus.ERROR)
        assert bool(errors) == refused
        assert len(plant.commands.trajectories) == (1 if refused else 2)
    if refused:
        assert f'leave the motors {gap:.4f} rad from the first point' in errors[0].message


@pytest.mark.parametrize('r_goal', [0.195, 0.605], ids=['r_min side', 'r_max side'])
def test_the_plant_refuses_a_command_leaving_either_end_of_the_workspace(r_goal):
    t, p, v, a = motor_move(0.22 if r_goal < 0.4 else 0.58, r_goal, settle=0.1)
    with ros_graph() as (context, executor):
        plant, listener = plant_and_listener(context, executor,
                                             initial_r=0.22 if r_goal < 0.4 else 0.58)
        send(executor, plant, listener, (t, p, v, a))
        (error,) = listener.levels(DiagnosticStatus.ERROR)
    assert 'leaves the workspace' in error.message and 'keep r in [0.22, 0.58] m' in error.message


@pytest.mark.parametrize('v2, refused', [(3.0, True), (0.0, False)])
def test_the_plant_refuses_a_lead_in_that_overshoots_the_workspace(v2, refused):
    # the arm at r = 0.22 m; one point inside, 1 s later, reached with motor_2 at v2 rad/s:
    # at 3 rad/s the lead-in swings phi beyond its limit (test_refusals states the numbers)
    fields = (np.array([1.0]), np.array([[1.0, -1.5]]), np.array([[0.0, v2]]))
    with ros_graph() as (context, executor):
        plant, listener = plant_and_listener(context, executor)
        send(executor, plant, listener, fields)
        errors = listener.levels(DiagnosticStatus.ERROR)
        assert bool(errors) == refused
        assert bool(plant.commands.trajectories) != refused
    if refused:
        assert "lead-in from the motors' state to its first point leaves the workspace" in \
            errors[0].message


@pytest.mark.parametrize('period', [0.05, 0.3])
def test_the_recorder_flushes_at_its_flush_period(tmp_path, period):
    """The flush timer runs at the parameter's period, not at a fixed one: the period bounds
    what a crash can lose."""
    with ros_graph() as (context, executor):
        recorder = Recorder(context=context, parameter_overrides=[
            Parameter('output', value=str(tmp_path / 'bag')),
            Parameter('topics', value=['chatter']),
            Parameter('flush_period', value=period)])
        executor.add_node(recorder)
        assert recorder._flush_timer.timer_period_ns == int(round(period * 1e9))
        recorder.close_bag()
