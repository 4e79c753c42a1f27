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

"""The rules a motor command must satisfy before it is executed, pure numpy (no rclpy).

joint_trajectory_controller keeps its tolerances and validation apart from its execution; so
does this package. :mod:`frogleg_ros.execution.command_executor` executes what these rules let
through:

* workspace: the interpolated command keeps phi = (motor_1 - motor_2)/2 within the workspace
  [r_min, r_max] plus :data:`WORKSPACE_MARGIN` (:func:`workspace_phi_limits`,
  :func:`workspace_violation`; the plant);
* start time and start state: a command stamped more than :data:`MAX_START_AHEAD` ahead of the
  plant's clock, or whose first point is more than :data:`MAX_START_JUMP` from the motors
  (and not reached by a lead-in slower than :data:`MAX_LEAD_IN_SPEED`), is refused
  (:func:`start_time_refusal`, :func:`start_state_refusal`; the plant); a smaller jump than
  that but more than :data:`JUMP_WARNING` is executed with a warning.

The compensator's rule, that a command stays within the motors' limits before it is published,
is :mod:`frogleg_ros.compensation.motor_limits`.

SI units: m, rad, s.
"""

from __future__ import annotations

import math

import numpy as np

from frogleg_ros.core.interpolation import JointSpline
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.points import Points

__all__ = ['JUMP_WARNING', 'MAX_LEAD_IN_SPEED', 'MAX_START_AHEAD', 'MAX_START_JUMP',
           'WORKSPACE_MARGIN', 'lead_in_violation', 'pending_start_refusal',
           'start_state_refusal', 'start_time_refusal', 'workspace_phi_limits',
           'workspace_violation']

#: How far [m] beyond [r_min, r_max] a command may take the blade (vibration and overshoot of
#: a compensated command stay well inside it; the simulated arm's model reaches ~0.08 rad of
#: phi beyond the workspace, about 0.03 m).
WORKSPACE_MARGIN = 0.02
#: Points per segment at which :func:`workspace_violation` checks a sparse trajectory.
_SEGMENT_SAMPLES = 16
#: Control periods up to which :func:`workspace_violation` checks every one, however few the
#: points (20 s at 1 kHz: ~0.3 ms of positions; a full-range command, 2,400 periods over 121
#: points, costs a tenth of the per-segment check with its turning points).
_DENSE_SAMPLES = 20_000
#: A command starting further ahead than this [s] is refused: its sender's clock is not the
#: plant's (e.g. wall-clock stamps sent to a fast-mode plant whose time starts at 0).
MAX_START_AHEAD = 3600.0
#: A command whose first point is this far [rad] from the motors' angles at its start makes
#: the motors jump; it is executed, with a warning.
JUMP_WARNING = 1e-3
#: ... and one this far away, or whose lead-in to its first point would need the motors to
#: move faster than MAX_LEAD_IN_SPEED [rad/s], is refused: it was planned for an arm that is
#: somewhere else (joint_trajectory_controller's start-state tolerance plays this role).
MAX_START_JUMP = 0.01
MAX_LEAD_IN_SPEED = 5.0


# ---------------------------------------------------------------------- workspace
def workspace_phi_limits(model: FrogLegModel, margin: float = WORKSPACE_MARGIN,
                         ) -> tuple[float, float]:
    """The half angles phi = (m1 - m2)/2 [rad] a command may reach: the workspace
    [r_min - margin, r_max + margin] through inverse kinematics (clipped to the arm's reach).

    :returns: (phi at r_max + margin, phi at r_min - margin); phi falls as r grows.
    """
    d = model.description

    def phi(r: float, towards: float) -> float:
        # shrink the margin until the arm reaches it (a geometry with little spare reach)
        for fraction in (1.0, 0.5, 0.25, 0.0):
            try:
                return float(model.half_angle(r + fraction * (towards - r)))
            except ValueError:
                continue
        raise ValueError(f'r = {r:g} m is beyond the arm\'s reach')

    return phi(d.r_max, d.r_max + margin), phi(d.r_min, d.r_min - margin)


def workspace_violation(trajectory: Points, phi_limits: tuple[float, float],
                        model: FrogLegModel | None = None, dt: float = 0.001,
                        spline: JointSpline | None = None) -> str | None:
    """Check that a motor command keeps phi = (m1 - m2)/2 within ``phi_limits``.

    The interpolated command is checked at its points and every ``dt`` in between (the
    samples the plant applies), so an overshooting spline between in-range points is caught;
    when that is more than :data:`_DENSE_SAMPLES` and more than :data:`_SEGMENT_SAMPLES` per
    segment (long, sparse trajectories), at that many evenly spaced points of each segment and
    at the segments' turning points of phi instead, so the check costs no more than the number
    of points warrants.

    :param trajectory: motor trajectory, joints (motor_1, motor_2).
    :param phi_limits: (low, high) [rad], from :func:`workspace_phi_limits`.
    :param model: to state the violation in blade radius r (optional).
    :param spline: ``JointSpline(t, p, v, a)`` of the trajectory, if the caller has it.
    :returns: None if it stays inside, else what is wrong, for the refusal message.
    """
    t = np.asarray(trajectory.t, dtype=np.float64)
    span = float(t[-1] - t[0])
    n = int(math.floor(span / dt)) + 1
    if n <= max(_SEGMENT_SAMPLES * max(t.size - 1, 1), _DENSE_SAMPLES):
        samples = np.concatenate((t, t[0] + dt * np.arange(n)))
    else:
        fractions = np.arange(1, _SEGMENT_SAMPLES + 1) / (_SEGMENT_SAMPLES + 1)
        inner = t[:-1, None] + np.diff(t)[:, None] * fractions[None, :]
        samples = np.concatenate((t, inner.ravel()))
    if spline is None:
        spline = JointSpline(t, trajectory.p, trajectory.v, trajectory.a)
    if samples.size < n:
        # sparse samples can step over a short overshoot (seen: 0.4 mrad below the limit for
        # 15 ms after a point with a velocity, between samples 30 ms apart): add the
        # segments' turning points of phi, where its extrema are
        samples = np.concatenate((samples, spline.combination_extrema((0.5, -0.5))))
    p = spline.position(samples)
    phi = 0.5 * (p[:, 0] - p[:, 1])
    low, high = phi_limits
    bad = (phi < low) | (phi > high)
    if not bad.any():
        return None
    i = int(np.argmax(bad))
    where = f'phi = {phi[i]:.4f} rad at time_from_start {samples[i]:.3f} s'
    if model is not None:
        d = model.description
        try:
            r = float(model.radial_position(phi[i]))
            where += f' (r = {r:.4f} m)'
        except (ValueError, FloatingPointError):
            pass
        span_r = f'; keep r in [{d.r_min:g}, {d.r_max:g}] m'
    else:
        span_r = ''
    return (f'the command leaves the workspace: {where}, outside [{low:.4f}, {high:.4f}] rad '
            f'(phi = (motor_1 - motor_2)/2){span_r}')


def lead_in_violation(trajectory: Points, state: tuple[np.ndarray, np.ndarray, np.ndarray],
                      phi_limits: tuple[float, float], model: FrogLegModel | None = None,
                      dt: float = 0.001) -> str | None:
    """Check the lead-in the executor adds before a command whose first point is later than
    its start (``time_from_start > 0``), as joint_trajectory_controller does: the spline from
    the motors' state at the start to the first point, with the command's derivatives.

    :func:`workspace_violation` checks the command's own points only; a lead-in that arrives
    at the first point with a velocity can overshoot the workspace between the two (seen: from
    r = 0.22 m to a first point inside, phi 1.561 rad against the limit 1.548 rad).

    :param trajectory: the validated motor command.
    :param state: the motors' (position, velocity, acceleration), each (J,), at its start.
    :param phi_limits: (low, high) [rad], from :func:`workspace_phi_limits`.
    :returns: None if the lead-in stays inside (or there is none), else the refusal's text.
    """
    t0 = float(trajectory.t[0])
    if t0 <= 0.0:
        return None
    p0, v0, a0 = (np.asarray(x, dtype=np.float64).reshape(1, -1) for x in state)
    v = None if trajectory.v is None else np.vstack((v0, trajectory.v[:1]))
    a = None if trajectory.a is None or v is None else np.vstack((a0, trajectory.a[:1]))
    lead_in = Points(np.array([0.0, t0]), np.vstack((p0, trajectory.p[:1])), v, a)
    violation = workspace_violation(lead_in, phi_limits, model, dt)
    if violation is None:
        return None
    return violation.replace('the command leaves', "the command's lead-in from the motors' "
                             'state to its first point leaves', 1)


# ---------------------------------------------------------------------- start time and state
def start_time_refusal(start: float, now: float, stamp: str, clock: float) -> str | None:
    """Refuse a command that starts too far ahead of the plant's clock.

    :param start: the command's start [s, the plant's time base]; :param now: the plant's time.
    :param stamp: its ``header.stamp`` as text; :param clock: the plant's clock [s, ROS time].
    :returns: None if it may start, else the refusal's text.
    """
    if start - now > MAX_START_AHEAD:
        return (f'header.stamp {stamp} s is {start - now:.0f} s ahead of the plant clock '
                f'({clock:.3f} s): does the sender use the plant\'s clock '
                '(use_sim_time:=true with a fast-mode plant)?')
    return None


def start_state_refusal(first_point: np.ndarray, held: np.ndarray,
                        lead_in: float) -> str | None:
    """Refuse a command planned for an arm that is elsewhere (a start-state tolerance).

    :param first_point: (2,) its first point's motor angles [rad].
    :param held: (2,) the motor angles at its start [rad].
    :param lead_in: its first point's ``time_from_start`` [s].
    :returns: None if it may start, else the refusal's text.
    """
    gap = float(np.max(np.abs(first_point - held)))
    if gap > MAX_START_JUMP and (lead_in <= 0.0 or gap / lead_in > MAX_LEAD_IN_SPEED):
        return (f'its first point is {gap:.4f} rad from the motor angles at its start (at '
                f'most {MAX_START_JUMP:g} rad, or a lead-in slower than '
                f'{MAX_LEAD_IN_SPEED:g} rad/s): it was planned for an arm that is '
                'elsewhere; plan from where the arm is')
    return None


def pending_start_refusal(trajectory: Points, spline, begin: float,
                          pending_start: float, pending_first: np.ndarray,
                          pending_lead_in: float, pending_stamp: str) -> str | None:
    """Refuse a command that would leave the motors away from where a command already pending
    after it starts: that one was checked against the motors as they were (the start-state
    rule of :func:`start_state_refusal`), and would jump when it takes over.

    :param trajectory: the new command, starting at ``begin`` [s]; :param spline: its
        ``JointSpline`` (of its own points).
    :param pending_start: when the pending command takes over [s, the same time base];
        :param pending_first: (2,) its first point's motor angles [rad]; :param
        pending_lead_in: its first point's ``time_from_start`` [s]; :param pending_stamp: its
        ``header.stamp`` as text.
    :returns: None if the pending command can start from where this one leaves the motors,
        else the refusal's text.
    """
    # where this command is when the pending one takes over (its first point during its
    # lead-in, its last point once it has ended)
    s = min(max(pending_start - begin, float(trajectory.t[0])), float(trajectory.t[-1]))
    there = spline.position(np.array([s]))[0]
    if start_state_refusal(pending_first, there, pending_lead_in) is None:
        return None
    gap = float(np.max(np.abs(pending_first - there)))
    return (f'it would leave the motors {gap:.4f} rad from the first point of the command '
            f'stamped {pending_stamp} s, which takes over {pending_start - begin:.3f} s after '
            f'its start (at most {MAX_START_JUMP:g} rad): that command would jump; end this '
            'one where the pending one starts, or stamp it after the pending one ends')
