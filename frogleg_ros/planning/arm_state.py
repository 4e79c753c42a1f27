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

"""Where a goal is planned from: the arm's measured state against the generator's plan.

Pure numpy (no rclpy); the ``trajectory_generator`` node feeds it ``joint_states`` and asks
:meth:`Planner.decide` where the next goal starts. The rules:

* **Measured state.** ``joint_states`` ``motor_1``, ``motor_2`` give the blade by Eq. 3,
  phi = (motor_1 - motor_2)/2, theta = (motor_1 + motor_2)/2, and r = r(phi) from the model's
  kinematics (:meth:`frogleg_ros.core.model.FrogLegModel.radial_position`).
* **Rest.** The arm is at rest when both motor speeds have stayed below ``rest_velocity``
  over the last ``rest_time`` of samples (or since the first sample, so a freshly started
  plant at rest counts at once). The state is usable while its last sample arrived less than
  ``state_timeout`` ago (steady clock); older, the arm's driver is taken as gone.
* **The plan.** Every published reference is remembered (its stamp, motion end, end, start
  and end poses) until it ends. While one is pending a goal is queued after the last one,
  planned from where it ends (once the plant, or the arm, has confirmed the last of them: a
  late command starts late, and so must the goal queued after it), unless the measured state
  shows the plan is wrong:
  - the arm has been at rest for ``lost_after`` while a reference should be moving: that
    reference (and every later one, planned from its end) was not executed: lost, refused
    or sent to a plant that restarted. Only a reference the plant (or the arm) has confirmed
    is judged so: one that nobody has spoken of yet may be late (the plant starts a late
    command on arrival and says so then), and the node's delivery timeout judges it;
  - the arm is at rest elsewhere than the plan says it waits (before a reference starts, or
    in its settle tail), by more than ``position_tolerance`` in r or ``angle_tolerance`` in
    theta.
  Then the plan is dropped and the goal planned from the measured state: a re-sync.
* **At rest, nothing pending.** The goal is planned from the measured state; if that is more
  than the tolerances from where the plan ended, it is a re-sync too (within them, from the
  plan's end exactly, so that goals chain without rounding).
* **No time yet** (ROS time 0: simulated time before the first ``/clock``): the goal waits
  as below; a reference stamped from it would start long before the plant's present.
* **No usable state, or the arm moving with nothing of ours pending** (another node commands
  it, or the generator restarted mid-move): the goal waits (the node bounds the wait by
  ``state_wait`` and then refuses it with the reason).
* **A late command.** The plant starts a command that arrives after its stamp on arrival
  instead, and says so (its status' ``start``); that reference's times move by the shift
  (:meth:`Planner.executed`), so the rules above and a goal queued after it use when it really
  runs.
* A refusal of one of our references (by the compensator) or of its command (by the plant),
  named by its stamp on ``/diagnostics``, drops it and every later one from the plan
  (:meth:`Planner.refused`); so does the clock going back (a fast-mode plant restarted,
  :meth:`Planner.observe_time`).
* **Nothing held is lost by a re-sync.** Every reference remembers the :class:`Goal` it was
  planned for; the references a re-sync drops are kept in :attr:`Planner.dropped`, so that
  the node plans their goals again from the measured state (all but the goal of a reference
  refused downstream or taken as lost, which is refused in its turn, by name), and so are the
  references whose
  time passed without the arm reaching where they end.
* **The arm's word.** A reference whose move the measured state shows running (the motors
  moving after its start, the blade between its start and end) is confirmed
  (:meth:`Planner.running`), as the plant's status would confirm it: a status that was lost
  does not make an executed move count as lost.

Times are integer nanoseconds: ROS times (stamps, the node clock) and, for staleness, a steady
clock. SI units: m, rad, rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Container, NamedTuple, Sequence

import numpy as np

from frogleg_ros.core.defaults import (ANGLE_TOLERANCE, LOST_AFTER, POSITION_TOLERANCE,
                                       REST_TIME, REST_VELOCITY, STATE_TIMEOUT)
from frogleg_ros.core.diagnostics import format_stamp
from frogleg_ros.core.model import blade_coordinates, FrogLegModel

__all__ = ['ArmState', 'Decision', 'Goal', 'PlannedReference', 'Planner', 'RestDetector',
           'SyncRules', 'arm_state', 'blade_pose', 'MOTOR_JOINTS']

#: The joint_states entries the blade pose follows from (Eq. 3).
MOTOR_JOINTS = ('motor_1', 'motor_2')
#: How many ended references the plan keeps until the arm is seen where they end.
MAX_ENDED = 32
_NS = 1_000_000_000


@dataclass(frozen=True)
class SyncRules:
    """The thresholds of the rules above (the node's parameters of the same names; their
    defaults in :mod:`frogleg_ros.core.defaults`).

    :ivar rest_velocity: largest motor speed at rest [rad/s].
    :ivar rest_time: how long the speeds must stay below it [s].
    :ivar state_timeout: oldest usable joint_states [s, steady clock].
    :ivar position_tolerance: largest |r measured - r planned| at rest that is not a
        disagreement [m].
    :ivar angle_tolerance: the same for theta [rad].
    :ivar lost_after: at rest this long while a reference should be moving: it was not
        executed [s].
    """

    rest_velocity: float = REST_VELOCITY
    rest_time: float = REST_TIME
    state_timeout: float = STATE_TIMEOUT
    position_tolerance: float = POSITION_TOLERANCE
    angle_tolerance: float = ANGLE_TOLERANCE
    lost_after: float = LOST_AFTER

    def __post_init__(self) -> None:
        for name in ('rest_velocity', 'rest_time', 'state_timeout', 'position_tolerance',
                     'angle_tolerance', 'lost_after'):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f'{name} = {value!r} must be finite and > 0')


class ArmState(NamedTuple):
    """One joint_states sample: the motor angles and speed.

    :ivar stamp_ns: its header.stamp [ns, ROS time]; :ivar received_ns: when it arrived
        [ns, steady clock].
    :ivar motors: (motor_1, motor_2) [rad]; :ivar speed: largest |motor velocity| [rad/s]
        (inf if the message has no velocities).
    """

    stamp_ns: int
    received_ns: int
    motors: tuple[float, float]
    speed: float


def arm_state(names: Sequence[str], positions: Sequence[float], velocities: Sequence[float],
              stamp_ns: int, received_ns: int) -> ArmState:
    """The motor angles and speed of one joint_states message.

    :param names, positions, velocities: the message's fields (velocities may be empty: the
        speed is then unknown and the arm never counts as at rest).
    :raises ValueError: if ``motor_1`` or ``motor_2`` is missing or not finite.
    """
    names = list(names)
    try:
        idx = [names.index(j) for j in MOTOR_JOINTS]
    except ValueError:
        raise ValueError(f'joint_states has names {names}; it needs {list(MOTOR_JOINTS)}') \
            from None
    if len(positions) != len(names):
        raise ValueError(f'joint_states has {len(positions)} positions for {len(names)} names')
    q = (float(positions[idx[0]]), float(positions[idx[1]]))
    if not (math.isfinite(q[0]) and math.isfinite(q[1])):
        raise ValueError(f'joint_states motor angles {list(q)} are not finite')
    speed = math.inf
    if len(velocities) == len(names):
        speed = max(abs(float(velocities[idx[0]])), abs(float(velocities[idx[1]])))
        if not math.isfinite(speed):
            speed = math.inf
    return ArmState(int(stamp_ns), int(received_ns), q, speed)


def blade_pose(model: FrogLegModel, motors: tuple[float, float]) -> tuple[float, float]:
    """(r [m], theta [rad]) of the blade for these motor angles: Eq. 3 and r(phi).

    :raises ValueError: if the angles put the blade beyond the arm's reach.
    """
    phi, theta = blade_coordinates(np.asarray(motors, dtype=float))
    with np.errstate(invalid='ignore'):
        r = float(model.radial_position(float(phi)))
    if not math.isfinite(r):
        raise ValueError(f'motor angles {list(motors)} put the blade beyond the arm\'s reach')
    return r, float(theta)


class RestDetector:
    """Whether the motors have stayed below ``rest_velocity`` over the last ``rest_time``.

    Feed every sample to :meth:`update`; a sample older than the last one (the arm's clock
    went back: its driver restarted) starts over.
    """

    def __init__(self, rules: SyncRules) -> None:
        self.rules = rules
        self._rest_time_ns = int(round(rules.rest_time * _NS))
        self.latest: ArmState | None = None
        self._first_ns: int | None = None
        #: stamp of the first sample of the current run below rest_velocity, or None
        self.rest_since_ns: int | None = None

    def update(self, state: ArmState) -> None:
        """Take one sample (in stamp order)."""
        if self.latest is not None and state.stamp_ns < self.latest.stamp_ns:
            self._first_ns = None
        if self._first_ns is None:
            self._first_ns = state.stamp_ns
            self.rest_since_ns = None
        if state.speed < self.rules.rest_velocity:
            if self.rest_since_ns is None:
                self.rest_since_ns = state.stamp_ns
        else:
            self.rest_since_ns = None
        self.latest = state

    @property
    def at_rest(self) -> bool:
        """Below rest_velocity for rest_time (or since the first sample)."""
        if self.latest is None or self.rest_since_ns is None:
            return False
        return (self.rest_since_ns == self._first_ns
                or self.latest.stamp_ns - self.rest_since_ns >= self._rest_time_ns)

    def rest_for_ns(self) -> int:
        """How long the arm has been at rest by its stamps [ns] (0: moving)."""
        if self.latest is None or self.rest_since_ns is None:
            return 0
        return self.latest.stamp_ns - self.rest_since_ns


class Goal(NamedTuple):
    """A blade goal as the generator holds it until its references are executed.

    :ivar r, theta: the goal in polar coordinates [m, rad].
    :ivar x, y: as it arrived, in the base frame [m] (for the log and refusals).
    :ivar arrival_ns: when it arrived, or was queued again after a re-sync [ns, steady clock].
    :ivar replans: how often a re-sync has queued it again.
    """

    r: float
    theta: float
    x: float
    y: float
    arrival_ns: int
    replans: int = 0

    def describe(self) -> str:
        """``goal x=..., y=... (r=..., theta=...)`` for log lines and refusals."""
        return (f'goal x={self.x:.4f} m, y={self.y:.4f} m (r={self.r:.4f} m, '
                f'theta={self.theta:.4f} rad)')


class PlannedReference(NamedTuple):
    """A published reference as the plan remembers it (ROS times, integer ns).

    :ivar stamp_ns: its header.stamp (when it starts, and its name on ``/diagnostics``);
        :ivar motion_end_ns: when it reaches the goal; :ivar end_ns: the end of its settle
        tail.
    :ivar start, end: (r [m], theta [rad]) where it starts and ends.
    :ivar shift_ns: how much later than its stamp the plant executes its command (a command
        that arrived late is started on arrival, :meth:`Planner.executed`); the two ends
        include it.
    :ivar goal: the goal it was planned for (None: not known, or a stop's).
    :ivar move: its :class:`~frogleg_ros.planning.reference.Move` (what a stop or a preemption of
    it
        is planned from), or None.
    :ivar kind: ``move``, ``stop`` or ``preempt`` (the references of a stop or a preemption).
    :ivar replaced: on the first reference of a stop or a preemption, the references it
        replaced as they were (the running one uncut, then those queued after it): put back
        if it is refused downstream, since the running command then continues.
    """

    stamp_ns: int
    motion_end_ns: int
    end_ns: int
    start: tuple[float, float]
    end: tuple[float, float]
    shift_ns: int = 0
    goal: Goal | None = None
    move: Any = None
    kind: str = 'move'
    replaced: tuple['PlannedReference', ...] = ()

    @property
    def start_ns(self) -> int:
        """When its command starts moving the arm [ns, ROS time]."""
        return self.stamp_ns + self.shift_ns


class Decision(NamedTuple):
    """Where the next goal starts.

    :ivar start: (r [m], theta [rad]) to plan from; None: wait (see ``reason``).
    :ivar not_before_ns: the earliest start (the end of the last pending reference) or None.
    :ivar resync: why the plan was dropped (a WARN to log and publish), or None.
    :ivar reason: why the goal waits (``start`` is None).
    :ivar confirming: it waits for the word on the last pending reference (bounded by that
        reference's delivery timeout, not by the wait for an arm state).
    """

    start: tuple[float, float] | None
    not_before_ns: int | None = None
    resync: str | None = None
    reason: str | None = None
    confirming: bool = False


class Planner:
    """The generator's plan (references published and not yet ended) and the rules that check
    it against the measured state.

    :param model: the arm's kinematics; :param rules: thresholds; :param initial: where the
        plan starts, or None (unknown: the first goal is planned from the measured state).
    """

    def __init__(self, model: FrogLegModel, rules: SyncRules,
                 initial: tuple[float, float] | None = None) -> None:
        self.model = model
        self.rules = rules
        self.rest = RestDetector(rules)
        self.references: list[PlannedReference] = []
        #: (r, theta) where the last reference ends (or ``initial``); None: unknown
        self.end_state = initial
        #: when the last reference ends [ns] or None
        self.end_ns: int | None = None
        #: references dropped from the plan, not executed, oldest first, until the node
        #: takes them (:meth:`take_dropped`) to plan their goals again
        self.dropped: list[PlannedReference] = []
        #: references whose time has passed since the arm was last seen at rest where the
        #: plan ends (at most :data:`MAX_ENDED`): a disagreement at rest drops those it shows
        #: were not executed
        self.ended: list[PlannedReference] = []
        self._last_now_ns: int | None = None

    # -- inputs ------------------------------------------------------------------------------

    def observe(self, state: ArmState) -> None:
        """A joint_states sample (:func:`arm_state`)."""
        self.rest.update(state)

    def observe_time(self, now_ns: int) -> str | None:
        """The node clock; if it went back (a fast-mode plant restarted its simulated time),
        the plan is dropped: returns why, else None."""
        if now_ns <= 0:
            return None   # not started (simulated time before the first /clock): no time yet
        last, self._last_now_ns = self._last_now_ns, now_ns
        if last is None or now_ns >= last:
            return None
        dropped = len(self.references)
        self._drop(0)
        self.end_ns = None
        return (f'the clock went back {(last - now_ns) / _NS:.3f} s (the time source '
                f'restarted?): dropped the plan ({dropped} references)')

    def published(self, ref: PlannedReference) -> None:
        """A reference was published (chained after the last one)."""
        self.references.append(ref)
        self.end_state = ref.end
        self.end_ns = ref.end_ns

    def executed(self, stamp_ns: int, start_ns: int) -> str | None:
        """The plant executes the command of the reference stamped ``stamp_ns`` from
        ``start_ns`` (its status ``start``): later than the stamp when the command arrived late
        and was started on arrival. That reference's ends move with it, and so does the plan's
        end if it is the last one, so a goal queued after it starts when it really ends. The
        references after it keep their stamps (they are published): the plant judges each
        of their commands against the shifted one.

        Returns what changed (for the log), or None (no shift, or none of ours).
        """
        for i, ref in enumerate(self.references):
            if ref.stamp_ns != stamp_ns:
                continue
            shift = int(start_ns) - ref.start_ns
            if shift <= 0:
                return None
            ref = self.references[i] = ref._replace(
                motion_end_ns=ref.motion_end_ns + shift, end_ns=ref.end_ns + shift,
                shift_ns=ref.shift_ns + shift)
            if i == len(self.references) - 1:
                self.end_ns = ref.end_ns
            return (f'the command of the reference stamped {format_stamp(stamp_ns)} s runs '
                    f'{ref.shift_ns / _NS:.3f} s late: the plan ends at '
                    f'{format_stamp(self.end_ns)} s')
        return None

    def refused(self, stamp_ns: int) -> str | None:
        """A reference of ours (or its command) was refused downstream: drop it and every
        later one. Returns what was dropped, or None if the stamp is none of ours.

        The first reference of a stop or a preemption puts back what it replaced (its
        :attr:`PlannedReference.replaced`): downstream the running command continues.
        """
        for i, ref in enumerate(self.references):
            if ref.stamp_ns == stamp_ns:
                n = len(self.references) - i
                self._drop(i)
                text = (f'the reference stamped {format_stamp(stamp_ns)} s was refused '
                        f'downstream: dropped it and the {n - 1} after it from the plan')
                if ref.replaced:
                    self._restore(ref.replaced)
                    text += (f'; the {ref.kind} did not happen: the running move and the '
                             f'{len(ref.replaced) - 1} references queued after it go on')
                return text
        return None

    def _restore(self, replaced: tuple[PlannedReference, ...]) -> None:
        """Put back the references a refused stop or preemption had replaced."""
        stamps = {ref.stamp_ns for ref in replaced}
        kept = [ref for ref in self.references if ref.stamp_ns not in stamps]
        self.references = sorted(kept + list(replaced), key=lambda ref: ref.stamp_ns)
        last = self.references[-1]
        self.end_state, self.end_ns = last.end, last.end_ns

    def replace(self, i: int, handoff_ns: int, pose: tuple[float, float]
                ) -> tuple[tuple[PlannedReference, ...], list[Goal]]:
        """A stop or a preemption takes over reference ``i`` at ``handoff_ns``, where its
        reference is at ``pose``: it ends there, and the references after it are dropped (not
        executed: the plant drops the commands pending after a replacement).

        :returns: the references replaced as they were (reference i, then the later ones),
            for :attr:`PlannedReference.replaced`; and the goals of the later references other
            than reference i's, each once, in order (the node reports each as dropped).
        """
        replaced = tuple(self.references[i:])
        running = replaced[0]
        self.references[i] = running._replace(
            motion_end_ns=min(running.motion_end_ns, handoff_ns), end_ns=handoff_ns, end=pose)
        del self.references[i + 1:]
        self.end_state, self.end_ns = pose, handoff_ns
        goals: list[Goal] = []
        for ref in replaced[1:]:
            if ref.goal is not None and ref.goal != running.goal and ref.goal not in goals:
                goals.append(ref.goal)
        return replaced, goals

    def _drop(self, i: int) -> None:
        """Forget references i.. (not executed), keeping them in :attr:`dropped`; the plan
        then ends where reference i starts."""
        if i < len(self.references):
            self.end_state = self.references[i].start
            self.end_ns = self.references[i - 1].end_ns if i else None
            self.dropped.extend(self.references[i:])
            del self.references[i:]

    def _drop_ended(self, measured: tuple[float, float]) -> None:
        """The arm rests elsewhere than the plan ends: the ended references after the last
        one whose end it agrees with were not executed."""
        done = max((i for i, ref in enumerate(self.ended) if self._agrees(measured, ref.end)),
                   default=-1)
        self.dropped.extend(self.ended[done + 1:])
        self.ended.clear()

    def take_dropped(self) -> list[Goal]:
        """The goals of the references dropped since the last call, each once, in order
        (a goal planned as several references, r then theta, is one goal)."""
        goals: list[Goal] = []
        for ref in self.dropped:
            if ref.goal is not None and ref.goal not in goals:
                goals.append(ref.goal)
        self.dropped.clear()
        return goals

    def running(self, state: ArmState, unconfirmed: Sequence[int]) -> int | None:
        """The stamp of the reference among ``unconfirmed`` whose move ``state`` shows
        running: the latest pending one that has started by the sample's stamp, with the
        motors moving and the blade between the reference's start and end (within the
        tolerances). None if no such reference.

        :param state: a joint_states sample (:func:`arm_state`).
        :param unconfirmed: stamps of the references the plant has said nothing of yet.
        """
        if state.speed < self.rules.rest_velocity or not unconfirmed:
            return None
        started = [ref for ref in self.references
                   if ref.stamp_ns in unconfirmed and ref.start_ns <= state.stamp_ns]
        if not started:
            return None
        ref = started[-1]
        try:
            r, theta = blade_pose(self.model, state.motors)
        except ValueError:
            return None
        tol_r, tol_t = self.rules.position_tolerance, self.rules.angle_tolerance
        (r0, t0), (r1, t1) = ref.start, ref.end
        if min(r0, r1) - tol_r <= r <= max(r0, r1) + tol_r \
                and min(t0, t1) - tol_t <= theta <= max(t0, t1) + tol_t:
            return ref.stamp_ns
        return None

    # -- the decision ------------------------------------------------------------------------

    def decide(self, now_ns: int, steady_now_ns: int,
               unconfirmed: Container[int] = frozenset()) -> Decision:
        """Where a goal arriving now starts (see the module's rules).

        :param now_ns: the node's ROS time; :param steady_now_ns: the steady clock.
        :param unconfirmed: stamps of the pending references that neither the plant nor the
            arm has confirmed yet: their commands may only be late (the plant shifts a late
            command and says so when it arrives), so the measured state does not drop them;
            the node's delivery timeout does.
        """
        rules = self.rules
        if now_ns <= 0:
            # ROS time 0: simulated time (use_sim_time) before the first /clock message; a
            # reference stamped from it would start long before the plant's present
            return Decision(None, reason='the ROS clock has not started (use_sim_time and no '
                            '/clock message yet): is the plant (the clock source) running?')
        state = self.rest.latest
        if state is None:
            return Decision(None, reason='no joint_states from the arm yet: is the plant (or '
                            'the robot driver) running under this namespace?')
        age = (steady_now_ns - state.received_ns) / _NS
        if age > rules.state_timeout:
            return Decision(None, reason=f'the last joint_states arrived {age:.2f} s ago (more '
                            f'than state_timeout {rules.state_timeout:g} s): is the plant (or '
                            'the robot driver) running?')
        try:
            measured = blade_pose(self.model, state.motors)
        except ValueError as exc:
            return Decision(None, reason=f'joint_states: {exc}')
        ended = [r for r in self.references if r.end_ns <= now_ns]
        if ended:
            # a confirmed reference was executed; only the others may turn out lost
            self.ended = (self.ended + [r for r in ended if r.stamp_ns in unconfirmed]
                          )[-MAX_ENDED:]
            self.references = [r for r in self.references if r.end_ns > now_ns]
        resync = None
        if self.references:
            resync = self._check_pending(now_ns, measured, unconfirmed)
            last = self.references[-1] if self.references else None
            if last is not None and last.stamp_ns in unconfirmed:
                # its command may start late (shifted on arrival): a goal queued at its
                # planned end would start before it ends, and the plant would refuse it
                return Decision(None, resync=resync, confirming=True, reason=(
                    f'waiting for the plant\'s word on the reference stamped '
                    f'{format_stamp(last.stamp_ns)} s, to queue after it where it really ends'))
            if self.references:
                return Decision(self.end_state, self.end_ns, resync=resync)
        if not self.rest.at_rest:
            return Decision(None, reason=f'the arm is moving (motor speed {state.speed:.3g} '
                            'rad/s) and no reference of this trajectory_generator is '
                            'executing: waiting for it to come to rest')
        if resync is None and self.end_state is not None \
                and not self._agrees(measured, self.end_state):
            resync = (f'the arm is at rest {self._gap(measured, self.end_state)} from where '
                      'the last reference ends')
            self._drop_ended(measured)
        self.ended.clear()
        if resync is None and self.end_state is not None:
            return Decision(self.end_state)
        self.end_state, self.end_ns = measured, None
        if resync is not None:
            resync = (f'{resync}: a reference or command was lost or refused, or a node '
                      f'restarted; re-synchronised to the measured r = {measured[0]:.6f} m, '
                      f'theta = {measured[1]:.6f} rad')
        return Decision(measured, resync=resync)

    def _check_pending(self, now_ns: int, measured: tuple[float, float],
                       unconfirmed: Container[int] = frozenset()) -> str | None:
        """Drop the pending references the measured state shows were not executed."""
        if not self.rest.at_rest:
            return None
        lost_ns = int(round(self.rules.lost_after * _NS))
        first = self.references[0]
        if first.stamp_ns in unconfirmed and now_ns >= first.start_ns:
            return None   # perhaps late: its command's word (or its timeout) decides
        if now_ns < first.start_ns:
            expected, what = first.start, 'the next reference starts'
        elif now_ns < first.motion_end_ns:
            if now_ns - first.start_ns >= lost_ns and self.rest.rest_for_ns() >= lost_ns:
                self._drop(0)
                return (f'the arm has been at rest for {self.rules.lost_after:g} s while the '
                        f'reference stamped {format_stamp(first.stamp_ns)} s should be moving it')
            return None
        else:
            expected, what = first.end, 'the executing reference ends'
        if self._agrees(measured, expected):
            return None
        gap = self._gap(measured, expected)
        self._drop(0)
        return f'the arm is at rest {gap} from where {what}'

    def _agrees(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        return (abs(a[0] - b[0]) <= self.rules.position_tolerance
                and abs(a[1] - b[1]) <= self.rules.angle_tolerance)

    @staticmethod
    def _gap(a: tuple[float, float], b: tuple[float, float]) -> str:
        return (f'{(a[0] - b[0]) * 1e3:+.3f} mm in r and {a[1] - b[1]:+.5f} rad in theta '
                f'(at r = {a[0]:.6f} m, theta = {a[1]:.6f} rad, planned r = {b[0]:.6f} m, '
                f'theta = {b[1]:.6f} rad)')
