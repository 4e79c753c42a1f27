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

"""The plant executes a command that replaces the running one from its start stamp on, and
refuses one that would jump or whose start has passed (frogleg_ros.planning.stop_rules)."""

from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
from ros_testing import ros_graph
from test_plant_node import (command_msg, DT_NS, Listener, make_plant, profile_points,
                             spin_until, start)

from frogleg_ros.planning.stopping import MovingState, plan_stop
from frogleg_ros.planning.trajectory import plan_move


def test_replacement_joining_the_running_command_stops_the_arm_and_jumps_or_late_are_refused():
    move = plan_move(0.22, 0.58)
    t_stop = 0.8                       # a point of the running command's grid: its state exact
    stop = plan_stop(MovingState.of(move, t_stop), workspace=(0.22, 0.58))
    ta, pa, va, aa = profile_points(move, 0.1)
    ts, ps, vs, as_ = profile_points(stop, 0.1)
    with ros_graph() as (context, executor):
        plant = make_plant(context, 'fast', real_time_factor=1.0)
        listener = Listener(context=context)
        start(executor, plant, listener)
        a_ns = plant.stamp_ns + 200 * DT_NS
        listener.command.publish(command_msg(a_ns, ta, pa, va, aa))
        spin_until(executor, lambda: listener.levels(DiagnosticStatus.OK), 'the move taken')
        s_ns = a_ns + int(t_stop * 1e9)
        # the same stop from the running position but at rest: a step in velocity
        listener.command.publish(command_msg(s_ns, ts, ps, vs * 0.0, as_ * 0.0))
        spin_until(executor, lambda: listener.levels(DiagnosticStatus.ERROR), 'the jump refused')
        listener.command.publish(command_msg(s_ns, ts, ps, vs, as_))
        spin_until(executor, lambda: len(listener.levels(DiagnosticStatus.OK)) == 2,
                   'the stop taken')
        spin_until(executor, lambda: plant.stamp_ns > s_ns + 30 * DT_NS, 'the stop under way')
        # a replacement whose start has passed, while the stop runs: refused
        late_ns = s_ns + 10 * DT_NS
        listener.command.publish(command_msg(late_ns, [0.0, 0.2], np.tile(ps[-1], (2, 1))))
        spin_until(executor, lambda: len(listener.levels(DiagnosticStatus.ERROR)) == 2,
                   'the late one refused')
        spin_until(executor, lambda: not plant.busy(), 'the end of the stop')
        np.testing.assert_allclose(plant.robot.motor, ps[-1], atol=1e-12)
        jump, late = listener.levels(DiagnosticStatus.ERROR)
    assert 'the replacement jumps in motor velocity' in jump.message
    assert 'the running command continues' in jump.message
    assert 'a replacement must arrive before its start' in late.message
    assert len(plant.commands.trajectories) <= 1
