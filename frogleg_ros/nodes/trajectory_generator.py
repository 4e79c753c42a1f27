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

"""trajectory_generator node: blade goals in, jerk-limited blade references out.

Subscribes ``goal`` (geometry_msgs/PoseStamped, the blade centre in ``frogleg_base``) and
publishes ``reference`` (trajectory_msgs/JointTrajectory, joints ``blade_r``, ``blade_theta``),
one message per move, as doc/interfaces.md specifies; the maths is
:mod:`frogleg_ros.reference`. A goal outside the workspace or not finite is refused with an
ERROR on ``/diagnostics``; with ``busy_policy: refuse`` so is a goal that arrives while a
reference is still executing.

Run::

    ros2 run frogleg_ros trajectory_generator --ros-args --params-file config/frogleg.yaml
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.duration import Duration
from rclpy.qos import QoSProfile
from rclpy.time import Time
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.messages import arrays_to_trajectory, REFERENCE_JOINTS
from frogleg_ros.parameters import BUSY_POLICIES, TRAJECTORY_GENERATOR
from frogleg_ros.reference import goal_to_polar, plan_goal, reference_points
from frogleg_ros.ros.node import (ChoiceValidator, ConfiguredNode, declare_robot_description,
                                  declare_table, Diagnostics, run)
from frogleg_ros.trajectory import MotionLimits

__all__ = ['TrajectoryGenerator', 'main']

#: The parameters that set the motion limits (Eq. 11 for r), validated together.
_LIMITS = ('max_velocity', 'max_acceleration', 'max_jerk', 'max_angular_velocity',
           'max_angular_acceleration', 'max_angular_jerk')


class TrajectoryGenerator(ConfiguredNode):
    """Plans each goal from where the last reference ends and publishes its moves.

    Parameters (:data:`frogleg_ros.parameters.TRAJECTORY_GENERATOR`): the limits in
    ``_LIMITS``, ``settle_time``, ``start_delay`` and ``busy_policy`` (all changeable at run
    time, validated), ``initial_r``, ``initial_theta`` (read-only) and the shared ``robot.*``.
    Keyword arguments go to :class:`rclpy.node.Node`.
    """

    def __init__(self, node_name: str = 'trajectory_generator', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)

    def _setup(self) -> None:
        self._description = d = declare_robot_description(self)
        values = declare_table(self, TRAJECTORY_GENERATOR, d)
        r0, theta0 = values['initial_r'], values['initial_theta']
        self._choices = ChoiceValidator({'busy_policy': BUSY_POLICIES})
        self.add_on_set_parameters_callback(self._validate)
        #: (r [m], theta [rad]) where the last reference ends, and when (node clock).
        self.end_state = (float(r0), float(theta0))
        self.end_time: Time | None = None
        self._diagnostics = Diagnostics(self)
        self.reference_pub = self.create_publisher(JointTrajectory, 'reference',
                                                   QoSProfile(depth=10))
        self.create_subscription(PoseStamped, 'goal', self._on_goal, QoSProfile(depth=10))

    def _limits(self, values: dict[str, float]) -> tuple[MotionLimits, MotionLimits]:
        return (MotionLimits(values['max_velocity'], values['max_acceleration'],
                             values['max_jerk']),
                MotionLimits(values['max_angular_velocity'], values['max_angular_acceleration'],
                             values['max_angular_jerk']))

    def _validate(self, params) -> SetParametersResult:
        result = self._choices(params)
        if not result.successful:
            return result
        values = {name: self.get_parameter(name).value for name in _LIMITS}
        values.update({p.name: p.value for p in params if p.name in _LIMITS})
        try:
            self._limits(values)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _on_goal(self, msg: PoseStamped) -> None:
        x, y = msg.pose.position.x, msg.pose.position.y
        if msg.header.frame_id not in ('', 'frogleg_base'):
            self.get_logger().warning(f'goal frame_id {msg.header.frame_id!r} is read as '
                                      'frogleg_base')
        try:
            goal = goal_to_polar(x, y, self._description)
        except ValueError as exc:
            self._diagnostics.refuse('goal', str(exc), x=x, y=y)
            return
        now = self.get_clock().now()
        busy = self.end_time is not None and now < self.end_time
        if busy and self.get_parameter('busy_policy').value == 'refuse':
            left = (self.end_time - now).nanoseconds * 1e-9
            self._diagnostics.refuse('goal', f'the arm is still executing a reference for '
                                     f'{left:.3f} s (busy_policy refuse)', x=x, y=y)
            return
        values = {name: self.get_parameter(name).value for name in _LIMITS}
        try:
            moves = plan_goal(self.end_state, goal, *self._limits(values))
        except (ValueError, RuntimeError) as exc:
            self._diagnostics.refuse('goal', str(exc), x=x, y=y)
            return
        if not moves:
            self.get_logger().info(f'goal r={goal[0]:.4f} m, theta={goal[1]:.4f} rad is where '
                                   'the last reference ends: nothing to do')
            return
        start = now + Duration(nanoseconds=round(
            self.get_parameter('start_delay').value * 1e9))
        if self.end_time is not None and self.end_time > start:
            start = self.end_time
        settle = self.get_parameter('settle_time').value
        for move in moves:
            points = reference_points(move, settle)
            ref = arrays_to_trajectory(0.0, REFERENCE_JOINTS, *points)
            ref.header.stamp = start.to_msg()    # exact ns; float seconds would round
            self.reference_pub.publish(ref)
            self.get_logger().info(
                f'reference {move.joint} {move.profile.start:.4f} -> {move.profile.goal:.4f} '
                f'in {move.profile.duration:.3f} s (+{settle:g} s settle), '
                f'{len(ref.points)} points, starts at {start.nanoseconds * 1e-9:.3f} s')
            start = start + Duration.from_msg(ref.points[-1].time_from_start)
            self.end_state = move.end
        self.end_time = start


def main(args: list[str] | None = None) -> None:
    """Run the trajectory generator until SIGINT or SIGTERM."""
    run(TrajectoryGenerator, args)


if __name__ == '__main__':
    main()
