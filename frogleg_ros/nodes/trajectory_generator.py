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

Subscribes ``goal`` (geometry_msgs/PoseStamped, the blade centre in ``base_frame``),
``joint_states`` (where the arm is) and ``/diagnostics`` (refusals of its references and their
commands downstream), and publishes ``reference`` (trajectory_msgs/JointTrajectory, joints
``blade_r``, ``blade_theta``, frame ``base_frame``), one message per move, as
doc/interfaces.md specifies. Each goal is planned from
the arm's measured state once it is at rest, or from the end of the pending references while
a move runs; the rules (rest, disagreement, re-sync) are :mod:`frogleg_ros.planning.arm_state`, the
planning :mod:`frogleg_ros.planning.reference`. A
re-sync is logged and published as a WARN on ``/diagnostics``, and the goals of the references
it dropped are planned again from the measured state, each logged (a goal is dropped only with
a refusal that names it). A goal in another frame, outside
the workspace or not finite is refused with an ERROR on ``/diagnostics``; with
``busy_policy: refuse`` so is a goal that arrives while a reference is still executing. With
no usable arm state (none yet, stale, or the arm moving on someone else's command) a goal
waits up to ``state_wait`` and is then refused with the reason. A goal is planned only once
``reference`` has matched its subscribers (:mod:`frogleg_ros.ros.delivery`), so that the move
is not lost while a restarted compensator is being discovered; it waits up to
``delivery_timeout`` for that, then is refused with an ERROR and nothing moves. The plant's word on
each command comes on the namespaced ``command_status`` (reliable, transient local: a status
sent while this node was starved or not yet matched still arrives) as well as on
``/diagnostics``; joint_states that show a reference's move running confirm it too. A
reference confirmed by neither (a subscriber not discovered yet) is published again, the same
message, until it is or ``delivery_timeout`` has passed (then it is taken as lost, ERROR, and
dropped from the plan, its goal planned again), or until a re-sync rebuilds the plan.

A stop (the service ``~/stop``, std_srvs/srv/Trigger, or an std_msgs/msg/Empty on the topic
``~/stop``, for scripts) and, with ``busy_policy: preempt``, a goal arriving while a reference
executes take over the running reference at the handoff instant, ``handoff_lead`` after the
request on the ``control_period`` grid (:mod:`frogleg_ros.planning.handoff`): the stop brings the
arm to rest jerk-limited as fast as the running move's limits allow, the preemption moves it on to
the new goal, each as a new reference stamped at the handoff whose first point is the running
reference's moving state there. Goals waiting or queued behind the running reference are
dropped, each refused by name; the stopped or preempted goal gets a WARN. A stop at rest, or
while a stop runs, publishes nothing and answers success with what the arm does. A preempting
goal that cannot be planned is refused with the reason and the running move goes on; so is a
stop or preemption of a reference refused downstream (its references are put back in the plan).

Run::

    ros2 run frogleg_ros trajectory_generator --ros-args --params-file config/frogleg.yaml
"""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Empty
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.core import diagnostics as diag
from frogleg_ros.core.defaults import MAX_HANDOFF_LEAD
from frogleg_ros.core.diagnostics import format_stamp
from frogleg_ros.core.frames import base_frame_refusal, frame_refusal
from frogleg_ros.core.messages import REFERENCE_JOINTS, to_time, trajectory_bytes
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.wire import CdrError, read_joint_state, with_stamp
from frogleg_ros.planning.arm_state import arm_state, Goal, PlannedReference, Planner, SyncRules
from frogleg_ros.planning.handoff import handoff_sample, HandoffPlan, plan_handoff
from frogleg_ros.planning.handoff import warm_up as handoff_warm_up
from frogleg_ros.planning.reference import goal_to_polar, planned_reference_bytes, reference_points
from frogleg_ros.planning.stop_rules import STOP_ATTEMPTS
from frogleg_ros.planning.trajectory import MotionLimits
from frogleg_ros.ros.delivery import Redelivery, RESEND_PERIOD, unmatched
from frogleg_ros.ros.node import (ChoiceValidator, COMMAND_STATUS, command_status_qos,
                                  ConfiguredNode, declare_robot_description, declare_table,
                                  Diagnostics, run)
from frogleg_ros.ros.parameters import BUSY_POLICIES, SYNC_RULES, TRAJECTORY_GENERATOR
from frogleg_ros.ros.polled import LatestSample
from frogleg_ros.ros.sampling import spin_process

__all__ = ['TrajectoryGenerator', 'main']

#: The parameters that set the motion limits (Eq. 11 for r), validated together.
_LIMITS = ('max_velocity', 'max_acceleration', 'max_jerk', 'max_angular_velocity',
           'max_angular_acceleration', 'max_angular_jerk')
#: How often waiting goals are looked at again [s].
_WAIT_PERIOD = 0.02
#: How often unacknowledged references are looked at [s].
_RESEND_CHECK = 0.1
#: How often a re-sync may queue the same goal again before it is refused.
MAX_REPLANS = 3


class TrajectoryGenerator(ConfiguredNode):
    """Plans each goal from where the arm is (or where the pending references end) and
    publishes its moves.

    Parameters (:data:`frogleg_ros.ros.parameters.TRAJECTORY_GENERATOR`): the limits in
    ``_LIMITS``, ``settle_time``, ``start_delay``, ``busy_policy``, ``handoff_lead``,
    ``state_wait`` and ``delivery_timeout``
    (changeable at run time, validated); ``base_frame``, ``control_period`` and the arm-state rules
    (:data:`~frogleg_ros.ros.parameters.SYNC_RULES`, read-only) and the shared ``robot.*``.
    Keyword arguments go to :class:`rclpy.node.Node`.
    """

    def __init__(self, node_name: str = 'trajectory_generator', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)

    def _setup(self) -> None:
        self._description = d = declare_robot_description(self)
        values = declare_table(self, TRAJECTORY_GENERATOR, d)
        #: the SCHED_FIFO priority its executor's thread asks for in its own process
        self.executor_priority = values['executor_priority']
        self.base_frame = values['base_frame']
        if base_frame_refusal(self.base_frame):
            raise ValueError(base_frame_refusal(self.base_frame))
        rules = SyncRules(**{name: values[name] for name in SYNC_RULES})
        self._choices = ChoiceValidator({'busy_policy': BUSY_POLICIES})
        self.add_on_set_parameters_callback(self._validate)
        self.planner = Planner(FrogLegModel(d), rules)
        self._workspace = (d.r_min, d.r_max)
        self._dt_ns = int(round(values['control_period'] * 1e9))
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        #: goals waiting for a usable arm state and for ``reference`` to match its subscribers
        self._waiting: list[Goal] = []
        self._diagnostics = Diagnostics(self)
        self.reference_pub = self.create_publisher(JointTrajectory, 'reference',
                                                   QoSProfile(depth=10))
        self.create_subscription(PoseStamped, 'goal', self._on_goal, QoSProfile(depth=10))
        # the newest joint_states only, taken by the 20 ms timer (raw, read by
        # frogleg_ros.core.wire): a callback per 1 kHz message was most of this node's CPU while
        # idle (frogleg_ros.ros.polled)
        self.joint_states = LatestSample(self, JointState, 'joint_states')
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                 QoSProfile(depth=100))
        # the same statuses of this namespace's compensator and plant, on a path of their own
        self.create_subscription(DiagnosticArray, COMMAND_STATUS, self._on_diagnostics,
                                 command_status_qos())
        self.create_timer(_WAIT_PERIOD, self._tick, clock=self._steady)
        #: references awaiting the plant's word on their command, by stamp
        self.redelivery = Redelivery(self.reference_pub.publish,
                                     lambda: self._steady.now().nanoseconds)
        self.create_timer(_RESEND_CHECK, self._redeliver, clock=self._steady)
        # a stop: the service answers, the topic (for scripts) does the same without an answer
        self.create_service(Trigger, '~/stop', self._on_stop_service)
        handoff_warm_up(values['settle_time'])   # the first stop as fast as the others
        self.create_subscription(Empty, '~/stop', lambda _: self.stop(), QoSProfile(depth=10))
        ns = self.get_namespace()
        self._peers = ns if ns != '/' else ''
        self._name = self.get_fully_qualified_name()
        self._bad_state: str | None = None
        self._wait_reason: str | None = None
        #: the first references of the stops and preemptions published, by stamp: which
        #: attempt each is, and the preempting goal
        self._attempts: dict[int, tuple[int, Goal | None]] = {}

    @property
    def end_state(self) -> tuple[float, float] | None:
        """(r [m], theta [rad]) where the last reference ends (or the arm was, at the last
        re-sync); None before the first goal."""
        return self.planner.end_state

    @property
    def end_time(self) -> Time | None:
        """When the last pending reference ends (node clock), or None."""
        end = self.planner.end_ns
        return None if end is None else Time(nanoseconds=end,
                                             clock_type=self.get_clock().clock_type)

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

    def destroy_node(self) -> None:
        """Destroy the hidden joint_states node too."""
        if getattr(self, 'joint_states', None) is not None:
            self.joint_states.destroy()
            self.joint_states = None
        super().destroy_node()

    # -- inputs ------------------------------------------------------------------------------

    def _tick(self) -> None:
        """Every :data:`_WAIT_PERIOD`: take the newest joint_states, then look at the waiting
        goals again."""
        data = self.joint_states.take() if self.joint_states is not None else None
        if data is not None:
            self._on_joint_states(data)
        if self._waiting:
            self._serve_waiting()

    def _on_joint_states(self, data: bytes) -> None:
        try:
            msg = read_joint_state(data)
        except CdrError:   # an encoding frogleg_ros.core.wire does not read: rclpy's
            try:
                msg = deserialize_message(data, JointState)
            except Exception as exc:   # noqa: BLE001 (rclpy raises several kinds)
                self._bad_state_warning(f'its data could not be read ({exc})')
                return
        try:
            state = arm_state(msg.name, msg.position, msg.velocity,
                              diag.stamp_ns(msg.header.stamp), self._steady.now().nanoseconds)
        except ValueError as exc:
            self._bad_state_warning(str(exc))
            return
        self.planner.observe(state)
        if len(self.redelivery):
            # the arm's word: a reference whose move joint_states show running was executed,
            # whether or not the plant's status on it arrives
            confirmed = self.planner.running(state, self.redelivery.keys())
            if confirmed is not None and self.redelivery.acknowledged(confirmed):
                self.get_logger().debug(f'the reference stamped {format_stamp(confirmed)} s '
                                        'is confirmed by joint_states: its move runs')

    def _bad_state_warning(self, why: str) -> None:
        if why != self._bad_state:   # once per kind of bad message, not at 1 kHz
            self._bad_state = why
            self.get_logger().warning(f'joint_states not used: {why}')

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.rpartition('/')[0] != self._peers or status.name == self._name:
                continue   # only the other nodes of this namespace
            values = {kv.key: kv.value for kv in status.values}
            if diag.COMMAND_STAMP in values:
                try:   # the plant's word on a command (any level): its reference arrived
                    stamp = diag.parse_stamp(values[diag.COMMAND_STAMP])
                except ValueError:
                    stamp = None
                if stamp is not None:
                    confirmed = self.redelivery.acknowledged(stamp)
                    self._executed(stamp, values.get(diag.START))
                    if confirmed and self._waiting:
                        self._serve_waiting()   # a goal may wait for this word
            if status.level != DiagnosticStatus.ERROR:
                continue   # below: refusals
            for key in (diag.REFERENCE_STAMP, diag.COMMAND_STAMP):
                try:
                    stamp = diag.parse_stamp(values[key])
                except (KeyError, ValueError):
                    continue
                self.redelivery.acknowledged(stamp)
                attempt = self._attempts.pop(stamp, None)
                dropped = self.planner.refused(stamp)
                why = f'{status.name}: {status.message}'
                if dropped and attempt is not None and attempt[0] < STOP_ATTEMPTS:
                    self.planner.take_dropped()   # its own references: planned again
                    self._again(*attempt, f'{dropped} ({why})')
                elif dropped:
                    self._resync(f'{dropped} ({why})', refused=f'its reference stamped '
                                 f'{format_stamp(stamp)} s was refused downstream ({why})')
                    if attempt is not None and attempt[1] is None:
                        self._diagnostics.refuse('stop', f'its replacement was refused '
                                                 f'{attempt[0]} times, the last: {why}; the '
                                                 'running move completes (raise handoff_lead '
                                                 'if the replacement arrives late)')
                break

    def _executed(self, stamp: int, start: str | None) -> None:
        """The plant accepted the command of the reference ``stamp``, starting at ``start``
        (later than the stamp: it came late and was shifted)."""
        if start is None:
            return
        try:
            start_ns = diag.parse_stamp(start)
        except ValueError:
            return
        moved = self.planner.executed(stamp, start_ns)
        if moved:
            self.get_logger().warning(moved)

    def _on_goal(self, msg: PoseStamped) -> None:
        x, y = msg.pose.position.x, msg.pose.position.y
        frame = msg.header.frame_id
        refusal = frame_refusal(frame, self.base_frame, 'goal')
        if refusal:
            self._diagnostics.refuse('goal', refusal, x=x, y=y, frame_id=frame)
            return
        try:
            goal = goal_to_polar(x, y, self._description)
        except ValueError as exc:
            self._diagnostics.refuse('goal', str(exc), x=x, y=y)
            return
        target = Goal(*goal, x, y, self._steady.now().nanoseconds)
        if self.get_parameter('busy_policy').value == 'preempt':
            now = self.get_clock().now().nanoseconds
            running = self._in_force(now) if now > 0 else None
            # a move that runs at the handoff; the last one in its settle tail: queue after it
            if running is not None \
                    and running[1] < self.planner.references[running[0]].motion_end_ns:
                self._preempt(target, *running, now)
                return
        self._waiting.append(target)
        self._serve_waiting()

    # -- stop and preemption (frogleg_ros.planning.handoff)
    # -------------------------------------------

    def _in_force(self, request_ns: int, lead: float | None = None) -> tuple[int, int] | None:
        """(index in the plan, handoff instant [ns]) of the reference a stop or preemption
        requested at ``request_ns`` takes over, or None when none runs then (nor later: the
        plan has ended).

        A reference in its settle tail then is taken over only if it is the last one (the
        arm is at rest: nothing moves); otherwise the one queued after it is, as it starts
        (:mod:`frogleg_ros.planning.handoff`): a replacement always starts in motion, which is
        how the compensator knows it."""
        lead = self.get_parameter('handoff_lead').value if lead is None else lead
        refs = self.planner.references
        for i, ref in enumerate(refs):
            if ref.move is None:
                continue
            handoff = ref.start_ns + handoff_sample(ref.start_ns, request_ns, self._dt_ns,
                                                    lead) * self._dt_ns
            if handoff < ref.motion_end_ns or (handoff < ref.end_ns and i == len(refs) - 1):
                return i, handoff
        return None

    def _on_stop_service(self, request: Trigger.Request, response: Trigger.Response
                         ) -> Trigger.Response:
        response.success, response.message = self.stop()
        return response

    def _drop_waiting(self, why: str) -> int:
        """Refuse every goal still waiting to be planned, by name."""
        waiting, self._waiting = self._waiting, []
        self._wait_reason = None
        for goal in waiting:
            self._diagnostics.refuse(goal.describe(), why, x=goal.x, y=goal.y)
        return len(waiting)

    def _lead(self, attempt: int) -> float:
        """The handoff lead of an attempt: ``handoff_lead``, doubled for each attempt before
        it, at most :data:`~frogleg_ros.core.defaults.MAX_HANDOFF_LEAD`."""
        return min(self.get_parameter('handoff_lead').value * 2 ** (attempt - 1),
                   MAX_HANDOFF_LEAD)

    def _again(self, attempt: int, goal: Goal | None, why: str) -> None:
        """A stop's or preemption's replacement was refused downstream (it reached the plant
        after its handoff: the machine was too busy for the lead), so the running move goes on:
        the stop (``goal`` None) or the preemption is planned again from now with the lead
        doubled, up to :data:`STOP_ATTEMPTS` attempts in all."""
        kind = 'stop' if goal is None else 'preemption'
        self.get_logger().warning(f'{why}: the {kind} is planned again (attempt {attempt + 1} '
                                  f'of {STOP_ATTEMPTS})')
        if goal is None:
            self.stop(attempt + 1)
            return
        now = self.get_clock().now().nanoseconds
        running = self._in_force(now, self._lead(attempt + 1))
        if running is not None and running[1] < self.planner.references[running[0]].motion_end_ns:
            self._preempt(goal, *running, now, attempt + 1)
        else:   # the move has ended meanwhile: the goal is planned as any
            self._waiting.append(goal)
            self._serve_waiting()

    def stop(self, attempt: int = 1) -> tuple[bool, str]:
        """Bring the arm to rest as fast as the running move's limits allow, jerk-limited,
        from the handoff instant (``~/stop``); goals queued or waiting are dropped, each
        refused by name. A stop whose replacement is refused downstream is planned again
        (:meth:`_again`).

        :param attempt: which attempt this is: its handoff lead is ``handoff_lead`` doubled
            for each attempt before it (at most :data:`~frogleg_ros.core.defaults.
            MAX_HANDOFF_LEAD`).
        :returns: (success, what happened): a stop at rest, or a stop while one runs, is a
            success that publishes nothing.
        """
        now = self.get_clock().now().nanoseconds
        lead = self._lead(attempt)
        waiting = self._drop_waiting('dropped: a stop was requested before it was planned '
                                     '(nothing of it moves)')
        dropped = f'; {waiting} waiting goals dropped' if waiting else ''
        running = self._in_force(now, lead) if now > 0 else None
        refs = self.planner.references
        if running is not None and refs[running[0]].kind == 'stop' \
                and running[0] == len(refs) - 1 and now < refs[running[0]].motion_end_ns:
            ref = refs[running[0]]
            text = (f'already stopping: the arm comes to rest at r = {ref.end[0]:.6f} m, theta '
                    f'= {ref.end[1]:.6f} rad at {format_stamp(ref.motion_end_ns)} s (stop '
                    f'reference stamped {format_stamp(ref.stamp_ns)} s){dropped}')
            return self._stopped(text, now)
        if running is None:
            return self._stopped('the arm is at rest (no reference of this trajectory_generator '
                                 f'executes): nothing to stop{dropped}', now)
        i, _ = running
        ref = refs[i]
        try:
            plan = plan_handoff(ref.move, ref.start_ns, now, self._dt_ns, lead,
                                workspace=self._workspace)
        except (ValueError, RuntimeError) as exc:
            plan, why = None, str(exc)
        if plan is None:
            self._diagnostics.refuse('stop', why, request=format_stamp(now))
            return False, f'refused stop: {why}'
        if not plan.moving:   # the last reference, in its settle tail
            return self._stopped(f'the arm is at rest: its reference rests at r = '
                                 f'{plan.pose[0]:.6f} m, theta = {plan.pose[1]:.6f} rad '
                                 f'(its settle tail ends at {format_stamp(ref.end_ns)} s): '
                                 f'nothing to stop{dropped}', now)
        n = self._publish_handoff(i, plan, 'stop', None)
        self._attempted(plan.handoff_ns, attempt, None)
        if ref.goal is not None:
            self._diagnostics.report(DiagnosticStatus.WARN, f'{ref.goal.describe()} stopped '
                                     'before it was reached', x=ref.goal.x, y=ref.goal.y)
        end = self.planner.references[-1]
        text = (f'stopping: handoff at {format_stamp(plan.handoff_ns)} s '
                f'({(plan.handoff_ns - now) * 1e-6:.1f} ms after the request), at rest at r = '
                f'{plan.rest[0]:.6f} m, theta = {plan.rest[1]:.6f} rad at '
                f'{format_stamp(end.motion_end_ns)} s'
                + (f'; {n} queued goals dropped' if n else '') + dropped)
        self.get_logger().info(text)
        self._diagnostics.ok(text, kind='stop', request=format_stamp(now),
                             handoff=format_stamp(plan.handoff_ns),
                             rest_at=format_stamp(end.motion_end_ns),
                             rest_r=f'{plan.rest[0]:.9f}', rest_theta=f'{plan.rest[1]:.9f}')
        return True, text

    def _stopped(self, text: str, now: int) -> tuple[bool, str]:
        """A stop that publishes nothing: logged and reported OK."""
        self.get_logger().info(text)
        self._diagnostics.ok(text, kind='stop', request=format_stamp(now))
        return True, text

    def _attempted(self, stamp_ns: int, attempt: int, goal: Goal | None) -> None:
        self._attempts[stamp_ns] = (attempt, goal)
        while len(self._attempts) > STOP_ATTEMPTS * 4:   # forget the oldest
            del self._attempts[next(iter(self._attempts))]

    def _preempt(self, goal: Goal, i: int, handoff_ns: int, now: int, attempt: int = 1
                 ) -> None:
        """``busy_policy: preempt``: ``goal`` replaces reference ``i`` (and what is queued
        after it) from the handoff; refused, the running move goes on (refused downstream:
        planned again, :meth:`_again`)."""
        ref = self.planner.references[i]
        values = {name: self.get_parameter(name).value for name in _LIMITS}
        try:
            plan = plan_handoff(ref.move, ref.start_ns, now, self._dt_ns, self._lead(attempt),
                                (goal.r, goal.theta), *self._limits(values),
                                workspace=self._workspace)
        except (ValueError, RuntimeError) as exc:
            plan, why = None, f'{exc}; the running move continues'
        if plan is None:
            self._diagnostics.refuse(goal.describe(), why, x=goal.x, y=goal.y)
            return
        self._drop_waiting(f'dropped: {goal.describe()} preempted the running move before it '
                           'was planned')
        self._publish_handoff(i, plan, 'preempt', goal)
        self._attempted(plan.handoff_ns, attempt, goal)
        text = (f'{goal.describe()} preempts the running move: handoff at '
                f'{format_stamp(plan.handoff_ns)} s '
                f'({(plan.handoff_ns - now) * 1e-6:.1f} ms after it arrived)')
        if ref.goal is not None and ref.goal != goal:
            self._diagnostics.report(DiagnosticStatus.WARN, f'{ref.goal.describe()} preempted '
                                     f'by {goal.describe()} before it was reached',
                                     x=ref.goal.x, y=ref.goal.y)
        self.get_logger().info(text)
        self._diagnostics.ok(text, kind='preempt', request=format_stamp(now),
                             handoff=format_stamp(plan.handoff_ns), x=goal.x, y=goal.y)

    def _publish_handoff(self, i: int, plan: HandoffPlan, kind: str, goal: Goal | None) -> int:
        """Cut the plan at the handoff and publish the new references; the goals queued
        behind the replaced reference are refused by name. Returns how many."""
        replaced, dropped = self.planner.replace(i, plan.handoff_ns, plan.pose)
        for ref in replaced:   # no copy of a replaced reference may be published again
            self.redelivery.acknowledged(ref.stamp_ns)
        settle = self.get_parameter('settle_time').value
        timeout = max(self.get_parameter('delivery_timeout').value, RESEND_PERIOD)
        now = self.get_clock().now().nanoseconds
        start_ns = plan.handoff_ns
        for j, move in enumerate(plan.moves):
            points = reference_points(move, settle)
            motion_end, end = (int(x) for x in np.round(np.asarray(points.t[-2:]) * 1e9))
            ref = trajectory_bytes(to_time(0.0), REFERENCE_JOINTS, *points,
                                   frame_id=self.base_frame)
            ref = with_stamp(ref, *divmod(start_ns, 1_000_000_000))
            self.planner.published(PlannedReference(
                start_ns, start_ns + motion_end, start_ns + end, move.start, move.end,
                goal=goal, move=move, kind=kind, replaced=replaced if j == 0 else ()))
            self.reference_pub.publish(ref)
            self.redelivery.sent(start_ns, ref, timeout + max(start_ns - now, 0) * 1e-9)
            start_ns += end
        for lost in dropped:
            self._diagnostics.refuse(lost.describe(), f'dropped by a {kind} before its move ran '
                                     '(nothing of it moves)', x=lost.x, y=lost.y)
        return len(dropped)

    # -- planning ----------------------------------------------------------------------------

    def _serve_waiting(self) -> None:
        """Plan the waiting goals, in order, while ``reference`` is matched and the arm state
        allows; refuse the first one whose wait ran out."""
        while self._waiting:
            goal = self._waiting[0]
            r, theta, x, y, arrival = goal[:5]
            waited = (self._steady.now().nanoseconds - arrival) * 1e-9
            undelivered = unmatched(self, self.reference_pub)
            if undelivered is not None:
                timeout = self.get_parameter('delivery_timeout').value
                if waited < timeout:
                    if undelivered != self._wait_reason:
                        self._wait_reason = undelivered
                        self.get_logger().info(f'goal r={r:.4f} m, theta={theta:.4f} rad '
                                               f'waits: {undelivered}')
                    return
                self._waiting.pop(0)
                self._wait_reason = None
                self._diagnostics.refuse(
                    'goal', f'{undelivered} after {timeout:g} s (delivery_timeout): nothing '
                    'was planned and nothing moves; check that the compensator runs in this '
                    f'namespace and subscribes {self.reference_pub.topic_name} with reliable, '
                    f'volatile QoS (ros2 topic info -v {self.reference_pub.topic_name})',
                    x=x, y=y, topic=self.reference_pub.topic_name)
                continue
            now = self.get_clock().now()
            jumped = self.planner.observe_time(now.nanoseconds)
            if jumped:
                self._resync(jumped)
            decision = self.planner.decide(now.nanoseconds, self._steady.now().nanoseconds,
                                           self.redelivery.keys())
            if decision.resync:
                self._resync(decision.resync)
                if self._waiting[0] is not goal:
                    continue   # goals the re-sync dropped come first, in their order
            if decision.start is None:
                if decision.confirming:
                    # bounded by the pending reference's delivery timeout; the wait for an arm
                    # state counts from its end
                    self._waiting[0] = goal._replace(arrival_ns=self._steady.now().nanoseconds)
                    if decision.reason != self._wait_reason:
                        self._wait_reason = decision.reason
                        self.get_logger().info(f'{goal.describe()} waits: {decision.reason}')
                    return
                if waited < self.get_parameter('state_wait').value:
                    if decision.reason != self._wait_reason:   # once, not every 20 ms
                        self._wait_reason = decision.reason
                        self.get_logger().info(f'goal r={r:.4f} m, theta={theta:.4f} rad '
                                               f'waits: {decision.reason}')
                    return
                self._waiting.pop(0)
                self._wait_reason = None
                wait = self.get_parameter('state_wait').value
                self._diagnostics.refuse('goal', f'{decision.reason} (waited {wait:g} s, '
                                         'state_wait)', x=x, y=y)
                continue
            self._waiting.pop(0)
            self._wait_reason = None
            self._plan(goal, decision.start, decision.not_before_ns, now)

    def _redeliver(self) -> None:
        """Publish again the references the plant has said nothing of; drop those it never
        did within ``delivery_timeout``."""
        if not len(self.redelivery):
            return
        expired, again = self.redelivery.serve()
        for stamp in again:
            self.get_logger().warning(
                f'reference stamped {format_stamp(stamp)} s published again (copy '
                f'{self.redelivery.copies(stamp) - 1}): the plant has said nothing of its '
                'command yet')
        for stamp, copies, waited in expired:
            text = format_stamp(stamp)
            self._diagnostics.refuse(
                'reference', f'the plant said nothing of the command of the reference stamped '
                f'{text} s in {waited:.1f} s (published {copies} times, delivery_timeout): '
                'taken as lost and dropped from the plan; check that the compensator and the '
                f'plant run in this namespace and match {self.reference_pub.topic_name} and '
                'command (ros2 topic info -v)', reference_stamp=text,
                topic=self.reference_pub.topic_name)
            dropped = self.planner.refused(stamp)
            if dropped:
                # its goal is refused by name (nobody ran it); the goals queued after it are
                # planned again from where the arm is
                self._resync(dropped, refused=f'its reference stamped {text} s was taken as '
                             f'lost: the plant said nothing of its command in {waited:.1f} s')

    def _resync(self, text: str, refused: str | None = None) -> None:
        """Publish the re-sync and queue the goals of the dropped references again, first
        and in their order, to be planned from the measured state.

        :param refused: why the first dropped reference's goal is refused instead (its
            reference or command was refused downstream, or taken as lost), or None.
        """
        # the plan is rebuilt from the arm: no copy of a reference published before may reach
        # it now (it would run against a plan that no longer expects it)
        self.redelivery.clear()
        self.get_logger().warning(text)
        self._diagnostics.report(DiagnosticStatus.WARN, f're-synchronised: {text}')
        goals = self.planner.take_dropped()
        if refused is not None and goals:
            first = goals.pop(0)
            self._diagnostics.refuse(first.describe(), refused, x=first.x, y=first.y)
        again = []
        now = self._steady.now().nanoseconds
        for goal in goals:
            if goal.replans + 1 > MAX_REPLANS:
                self._diagnostics.refuse(
                    goal.describe(), f'it was planned again {goal.replans} times after '
                    're-syncs and its move was still not executed; check the compensator and '
                    'the plant (ros2 topic info -v command)', x=goal.x, y=goal.y)
                continue
            goal = goal._replace(arrival_ns=now, replans=goal.replans + 1)
            self.get_logger().warning(f'{goal.describe()}: planned again from the measured '
                                      f'state after the re-sync (time {goal.replans})')
            again.append(goal)
        self._waiting[:0] = again

    def _plan(self, target: Goal, origin: tuple[float, float], not_before_ns: int | None,
              now: Time) -> None:
        goal, x, y = (target.r, target.theta), target.x, target.y
        if not_before_ns is not None and self.get_parameter('busy_policy').value == 'refuse':
            left = (not_before_ns - now.nanoseconds) * 1e-9
            self._diagnostics.refuse('goal', f'the arm is still executing a reference for '
                                     f'{left:.3f} s (busy_policy refuse)', x=x, y=y)
            return
        values = {name: self.get_parameter(name).value for name in _LIMITS}
        settle = self.get_parameter('settle_time').value
        try:
            moves = planned_reference_bytes((float(origin[0]), float(origin[1])),
                                            (float(goal[0]), float(goal[1])),
                                            *self._limits(values), settle, self.base_frame)
        except (ValueError, RuntimeError) as exc:
            self._diagnostics.refuse('goal', str(exc), x=x, y=y)
            return
        if not moves:
            self.get_logger().info(f'goal r={goal[0]:.4f} m, theta={goal[1]:.4f} rad is where '
                                   'the arm is (or the last reference ends): nothing to do')
            return
        start_ns = now.nanoseconds + round(self.get_parameter('start_delay').value * 1e9)
        if not_before_ns is not None and not_before_ns > start_ns:
            start_ns = not_before_ns
        timeout = max(self.get_parameter('delivery_timeout').value, RESEND_PERIOD)
        published = []
        for planned in moves:
            # the reference's CDR bytes, written once per plan, with this start as its stamp
            ref = with_stamp(planned.data, *divmod(start_ns, 1_000_000_000))
            self.planner.published(PlannedReference(
                start_ns, start_ns + planned.motion_end_ns, start_ns + planned.end_ns,
                planned.move.start, planned.move.end, goal=target, move=planned.move))
            self.reference_pub.publish(ref)
            # the plant's word comes on arrival; the arm's (joint_states) once the move runs:
            # a reference queued behind others is not lost before it could have started
            ahead = max(start_ns - now.nanoseconds, 0) * 1e-9
            self.redelivery.sent(start_ns, ref, timeout + ahead)
            published.append((planned.move, planned.points, start_ns))
            start_ns += planned.end_ns
        # at DEBUG, as the compensator's line per command: an rclpy log call costs ~0.3 ms of
        # CPU (it finds its caller through inspect), and at INFO this one raised bench_latency's
        # 95th percentile by ~1 ms (goals back to back: the next goal waited behind it, and it
        # took CPU from the compensator and the plant). Written after the callback instead
        # (from the 20 ms timer) it cost as much. The plant's 'command accepted' status on
        # /diagnostics reports each move.
        for move, n_points, start_ns in published:
            self.get_logger().debug(
                f'reference {move.joint} {move.profile.start:.4f} -> {move.profile.goal:.4f} '
                f'in {move.profile.duration:.3f} s (+{settle:g} s settle), '
                f'{n_points} points, starts at {start_ns * 1e-9:.3f} s')


def _spin(node: TrajectoryGenerator) -> None:
    """Spin in its own process, the executor's thread at ``executor_priority``
    (:func:`frogleg_ros.ros.sampling.spin_process`)."""
    spin_process(node, priority=node.executor_priority)


def main(args: list[str] | None = None) -> None:
    """Run the trajectory generator until SIGINT or SIGTERM."""
    run(TrajectoryGenerator, args, spin=_spin)


if __name__ == '__main__':
    main()
