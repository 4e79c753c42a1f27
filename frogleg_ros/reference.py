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

"""Goals to blade references, blade references to motor commands: the maths of the
``trajectory_generator`` and ``compensator`` nodes, pure numpy (no rclpy).

Goal -> reference (doc/interfaces.md, "reference"): :func:`goal_to_polar` turns the goal's
x, y into (r, theta) inside the workspace; :func:`plan_goal` plans it from where the last
reference ends as a theta move at the current radius, then an r move (zero-length parts
skipped); :func:`reference_points` gives one move's ``JointTrajectory`` points: the states at
the ruckig phase boundaries (quintic interpolation reproduces the jerk-limited profile
exactly) and one point at rest ``settle_time`` after the motion end.

Reference -> command ("command"): :func:`sample_reference` samples the reference at the
control period as joint_trajectory_controller interpolates it; :func:`command_points` runs the
controller on the samples and returns points a quintic interpolation reproduces:

* ``ltv`` / ``lti``: the FBS command of each moving channel (q_r,d = phi and theta, Eqs. 7-10,
  exactly as :meth:`frogleg_ros.feedforward.Compensator.command` computes it) is a B-spline;
  the points are at its knots with its exact position, velocity and acceleration. Both
  channels of a reference share the knots (same duration, same spacing); a constant channel is
  constant. A piecewise polynomial of degree 3 to 5 that is C2 at its knots is its own quintic
  Hermite interpolant, so the points carry the spline exactly (degree 5 is the default).
* ``none``: inverse kinematics of the reference at its own points and every 10 ms in between,
  with phi's derivatives by the chain rule.

Motors: Eq. 3 inverted, ``motor_1 = theta + phi``, ``motor_2 = theta - phi``
(:func:`frogleg_ros.feedforward.motor_angles`), linear, so it maps velocities and
accelerations too. :func:`check_motor_limits` refuses a command beyond the motors' limits.

Point times are rounded to whole nanoseconds (what a ``builtin_interfaces/Duration`` holds)
*before* the states are evaluated, so a published point is exact at the time it carries.
SI units: m, rad, s.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.interpolate import BSpline

from frogleg_ros.fbs import FBSResult, FBSSettings
from frogleg_ros.feedforward import Compensator, ControllerSpec, motor_angles
from frogleg_ros.interpolation import interpolate
from frogleg_ros.messages import COMMAND_JOINTS, MAX_POINTS, REFERENCE_JOINTS, TrajectoryArrays
from frogleg_ros.model import FrogLegModel
from frogleg_ros.robot_description import ConfigError, default_params_file, RobotDescription
from frogleg_ros.trajectory import (ANGULAR_LIMITS, breakpoint_states, MotionLimits, plan_move,
                                    Profile1D, RADIAL_LIMITS)

__all__ = ['CONTROLLERS', 'DEGREES', 'MotorLimitError', 'Move', 'NONE_POINT_SPACING', 'Points',
           'WORKSPACE_TOLERANCE', 'ZERO_MOVE', 'check_motor_limits', 'command_points',
           'command_splines', 'compensator_settings', 'default_identification_file',
           'goal_to_polar', 'identified_model', 'plan_goal', 'reference_points',
           'sample_reference']

#: Moves shorter than this (m or rad) are not made: a goal sent as x = r cos(theta), ...
#: comes back with r off by ~1e-16, which must not become a move.
ZERO_MOVE = 1e-9
#: A goal this far outside [r_min, r_max] (m) is rounding, not a mistake: it is clamped.
WORKSPACE_TOLERANCE = 1e-9
#: Spacing of the ``none`` command's points between the reference's own points [s].
NONE_POINT_SPACING = 0.01
#: Controllers the compensator runs (``controller`` parameter).
CONTROLLERS = ('ltv', 'lti', 'none')
#: B-spline degrees whose command points reproduce the spline exactly (C2, degree <= 5).
DEGREES = (3, 5)
# Relative slack on span / dt, so a span of a whole number of periods gains no sample.
_STEP_ROUNDING = 1e-9
# Grid points of the `none` command this close to a reference point are dropped [s].
_MERGE = 1e-6


class MotorLimitError(ValueError):
    """A command needs more velocity or acceleration than the motors have; nothing is sent."""


class Points(NamedTuple):
    """Trajectory points as arrays: times from the start [s] and the joints' states.

    :ivar t: (K,) strictly increasing times from the trajectory start [s].
    :ivar p, v, a: (K, 2) positions, velocities, accelerations, joints in the order of
        :data:`~frogleg_ros.messages.REFERENCE_JOINTS` (reference) or
        :data:`~frogleg_ros.messages.COMMAND_JOINTS` (command).
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray


class Move(NamedTuple):
    """One reference move: one joint moves by ``profile``, the other stays at ``other``.

    :ivar joint: ``'blade_r'`` or ``'blade_theta'``, the joint that moves.
    :ivar profile: its jerk-limited rest-to-rest profile (m or rad).
    :ivar other: the constant value of the other joint (rad or m).
    """

    joint: str
    profile: Profile1D
    other: float

    @property
    def start(self) -> tuple[float, float]:
        """(r [m], theta [rad]) where the move starts."""
        return self._pair(self.profile.start)

    @property
    def end(self) -> tuple[float, float]:
        """(r [m], theta [rad]) where the move ends."""
        return self._pair(self.profile.goal)

    def _pair(self, value: float) -> tuple[float, float]:
        return (value, self.other) if self.joint == 'blade_r' else (self.other, value)


# ---------------------------------------------------------------------- goal -> reference
def goal_to_polar(x: float, y: float, description: RobotDescription) -> tuple[float, float]:
    """The blade goal (x, y) in ``frogleg_base`` as r = hypot(x, y), theta = atan2(y, x).

    :param x, y: goal of the blade reference point [m].
    :param description: the robot, for its workspace [r_min, r_max].
    :returns: (r [m], theta [rad], in (-pi, pi]).
    :raises ValueError: if x or y is not finite or r is outside the workspace.
    """
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f'goal x={x!r}, y={y!r} is not finite; send the blade centre in '
                         'frogleg_base in metres')
    r = math.hypot(x, y)
    d = description
    if not d.r_min - WORKSPACE_TOLERANCE <= r <= d.r_max + WORKSPACE_TOLERANCE:
        raise ValueError(f'goal r={r:.4g} m is outside the workspace [{d.r_min:g}, '
                         f'{d.r_max:g}] m; send a goal with hypot(x, y) in that range')
    return min(max(r, d.r_min), d.r_max), math.atan2(y, x)


def plan_goal(start: tuple[float, float], goal: tuple[float, float],
              radial: MotionLimits = RADIAL_LIMITS,
              angular: MotionLimits = ANGULAR_LIMITS) -> list[Move]:
    """Plan a goal from where the last reference ends: a theta move at the current r, then an
    r move, the order a wafer robot uses (it rotates retracted, then extends).

    :param start: (r [m], theta [rad]) at the end of the last reference.
    :param goal: (r [m], theta [rad]), e.g. from :func:`goal_to_polar`.
    :param radial: limits of r (m/s, m/s^2, m/s^3; Eq. 11 by default).
    :param angular: limits of theta (rad/s, rad/s^2, rad/s^3).
    :returns: zero, one or two moves; parts shorter than :data:`ZERO_MOVE` are skipped.
    :raises ValueError: if a position is not finite.
    :raises RuntimeError: if ruckig finds no profile.
    """
    r, theta = float(start[0]), float(start[1])
    moves = []
    if abs(goal[1] - theta) > ZERO_MOVE:
        moves.append(Move('blade_theta', plan_move(theta, float(goal[1]), angular), r))
        theta = float(goal[1])
    if abs(goal[0] - r) > ZERO_MOVE:
        moves.append(Move('blade_r', plan_move(r, float(goal[0]), radial), theta))
    return moves


def reference_points(move: Move, settle_time: float) -> Points:
    """The points of one move's reference message.

    The profile's breakpoints (phase boundaries) with the states of both joints, then one point
    at rest at motion end + ``settle_time``: ``t[-2]`` is the motion end, ``t[-1]`` the end of
    the settle tail.

    :param move: from :func:`plan_goal`.
    :param settle_time: length of the tail at rest [s], > 0.
    :returns: points in :data:`~frogleg_ros.messages.REFERENCE_JOINTS` order (r, theta).
    :raises ValueError: if ``settle_time`` is not finite and > 0.
    """
    if not (math.isfinite(settle_time) and settle_time > 0.0):
        raise ValueError(f'settle_time = {settle_time!r} s must be finite and > 0')
    b = breakpoint_states(move.profile)
    t = np.append(b.t, move.profile.duration + settle_time)
    moving = [np.append(b.position, move.profile.goal), np.append(b.velocity, 0.0),
              np.append(b.acceleration, 0.0)]
    still = [np.full(t.shape, float(move.other)), np.zeros(t.shape), np.zeros(t.shape)]
    col = REFERENCE_JOINTS.index(move.joint)
    p, v, a = ((np.column_stack([m, s]) if col == 0 else np.column_stack([s, m]))
               for m, s in zip(moving, still))
    return Points(t, p, v, a)


# ---------------------------------------------------------------------- reference -> command
def _sample_count(t_end: float, dt: float, max_samples: int) -> int:
    """Samples at k dt covering [0, t_end]; refuses a span of more than ``max_samples``."""
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f'control period {dt!r} s must be finite and > 0')
    n = int(math.ceil(t_end / dt * (1.0 - _STEP_ROUNDING))) + 1
    if n > max_samples:
        raise ValueError(f'reference spans {t_end:.6g} s, {n} samples at the {dt:g} s control '
                         f'period, more than max_points = {max_samples}; send shorter moves')
    return n


def sample_reference(reference: TrajectoryArrays, dt: float, max_samples: int = MAX_POINTS,
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample a reference every ``dt`` from its start as joint_trajectory_controller would.

    Quintic, cubic or linear interpolation by what the points give
    (:func:`frogleg_ros.interpolation.interpolate`); before the first point its state is held.
    The samples are at ``k dt`` for k = 0 .. ceil(t_last / dt), so they cover the reference
    (the last one is at most one period after its last point, where it holds still).

    :param reference: the reference, joints in :data:`REFERENCE_JOINTS` order.
    :param dt: control period [s].
    :param max_samples: most samples accepted.
    :returns: (t [s], r [m], theta [rad]), each (N,).
    :raises ValueError: if ``dt`` is invalid or the span needs more than ``max_samples``.
    """
    n = _sample_count(float(reference.t[-1]), dt, max_samples)
    t = np.arange(n) * dt
    p, _, _ = interpolate(reference.t, reference.p, reference.v, reference.a, t_query=t)
    return t, p[:, 0].copy(), p[:, 1].copy()


def _check_workspace(model: FrogLegModel, r: np.ndarray) -> None:
    d = model.description
    if not np.all(np.isfinite(r)):
        raise ValueError('reference has non-finite samples; nothing was commanded')
    if r.min() < d.r_min - WORKSPACE_TOLERANCE or r.max() > d.r_max + WORKSPACE_TOLERANCE:
        raise ValueError(f'reference r in [{r.min():.4f}, {r.max():.4f}] m leaves the '
                         f'workspace [{d.r_min:g}, {d.r_max:g}] m')


def command_splines(model: FrogLegModel, r, theta, spec: ControllerSpec,
                    settings: FBSSettings, dt: float) -> tuple[BSpline | float, BSpline | float]:
    """The FBS command of each channel as a spline of time, or a constant.

    :meth:`frogleg_ros.feedforward.Compensator.channels` as splines: q_r,d = half_angle(r)
    and theta filtered with M_r(pose) and M_theta(pose), pose = r at every step (``ltv``,
    Eq. 9) or ``spec.lti_pose`` (``lti``). Evaluated at k dt they give
    :meth:`~frogleg_ros.feedforward.Compensator.command`'s samples.

    :param r, theta: (N,) reference samples at k dt [m], [rad], from rest to rest.
    :param spec: an ``ltv`` or ``lti`` controller.
    :returns: (phi_c, theta_c): a :class:`~scipy.interpolate.BSpline` on [0, (N-1) dt] for a
        moving channel, a float for a constant one.
    :raises ValueError: if the reference leaves the workspace, is too short for the knots, or
        the controller is ``none``.
    """
    if spec.kind not in ('ltv', 'lti'):
        raise ValueError(f'command_splines needs an ltv or lti controller, not {spec.kind!r}')
    r = np.asarray(r, dtype=float)
    if r.ndim != 1 or r.size < 3:
        raise ValueError(f'reference must be 1-D with >= 3 samples, got shape {r.shape}')
    _check_workspace(model, r)
    try:
        channels = Compensator(model, spec, settings, dt).channels(r, theta)
    except np.linalg.LinAlgError as exc:
        raise ValueError(f'the FBS fit (Eq. 8) failed: {exc}; use a coarser '
                         'knot_spacing') from None

    def as_spline(channel: FBSResult | np.ndarray) -> BSpline | float:
        if not isinstance(channel, FBSResult):
            return float(channel[0])     # a direction that does not move
        spline = channel.spline()
        spline.extrapolate = True    # points at ns-rounded times may overshoot the end by 0.5 ns
        return spline

    return as_spline(channels[0]), as_spline(channels[1])


def _state(channel: BSpline | float, t: np.ndarray) -> tuple[np.ndarray, ...]:
    if isinstance(channel, BSpline):
        return channel(t), channel(t, 1), channel(t, 2)
    return np.full(t.shape, channel), np.zeros(t.shape), np.zeros(t.shape)


def _ns(t: np.ndarray) -> np.ndarray:
    """Times rounded to whole nanoseconds, as a Duration carries them, in the float that
    :func:`frogleg_ros.messages.to_seconds` reads back (sec + nanosec * 1e-9)."""
    ns = np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64)
    return (ns // 1_000_000_000) + (ns % 1_000_000_000) * 1e-9


def _inverse_kinematics_points(model: FrogLegModel, reference: TrajectoryArrays,
                               spacing: float = NONE_POINT_SPACING) -> Points:
    """The reference mapped to the motors, at its points and every ``spacing`` in between."""
    t_ref = reference.t
    grid = np.arange(math.ceil(t_ref[0] / spacing - _STEP_ROUNDING),
                     math.floor(t_ref[-1] / spacing + _STEP_ROUNDING) + 1) * spacing
    grid = grid[(grid > t_ref[0]) & (grid < t_ref[-1])]
    if grid.size:      # then the reference has >= 2 points
        i = np.clip(np.searchsorted(t_ref, grid), 1, t_ref.size - 1)
        near = np.minimum(np.abs(grid - t_ref[i - 1]), np.abs(grid - t_ref[i]))
        grid = grid[near > _MERGE]
    t = _ns(np.union1d(t_ref, grid))
    p, v, a = interpolate(t_ref, reference.p, reference.v, reference.a, t_query=t)
    r, r_dot, r_ddot = p[:, 0], v[:, 0], a[:, 0]
    _check_workspace(model, r)
    phi = np.asarray(model.half_angle(r), dtype=float)
    dr = np.asarray(model.radial_jacobian(phi), dtype=float)       # dr/dphi
    d2r = np.asarray(model.radial_hessian(phi), dtype=float)       # d2r/dphi2
    phi_dot = r_dot / dr
    phi_ddot = (r_ddot - d2r * phi_dot**2) / dr
    return Points(t, motor_angles(phi, p[:, 1]), motor_angles(phi_dot, v[:, 1]),
                  motor_angles(phi_ddot, a[:, 1]))


def command_points(model: FrogLegModel, reference: TrajectoryArrays, spec: ControllerSpec,
                   settings: FBSSettings, dt: float, max_samples: int = MAX_POINTS) -> Points:
    """The command for a reference, as points quintic interpolation reproduces.

    ``ltv`` / ``lti``: at the knots of the FBS B-spline (:func:`command_splines`) with its
    exact p, v, a; the points span [0, (N-1) dt], the reference's samples. A reference that
    stands still is commanded as two points at rest (one if it is a single instant).
    ``none``: inverse kinematics at the reference's points and every
    :data:`NONE_POINT_SPACING` in between, dphi/dt = rdot / r'(phi) and
    d2phi/dt2 = (rddot - r''(phi) phidot^2) / r'(phi).

    :param model: the controller's model (description, K_r, B_r).
    :param reference: the reference, joints in :data:`REFERENCE_JOINTS` order.
    :param spec: the controller; :param settings: the B-spline settings.
    :param dt: control period [s]; :param max_samples: most samples of the reference's span.
    :returns: points in :data:`~frogleg_ros.messages.COMMAND_JOINTS` order.
    :raises ValueError: if the reference leaves the workspace, is too long or too short.
    """
    n = _sample_count(float(reference.t[-1]), dt, max_samples)
    if spec.kind == 'none':
        return _inverse_kinematics_points(model, reference)
    t, r, theta = sample_reference(reference, dt, max_samples)
    if np.ptp(r) == 0.0 and np.ptp(theta) == 0.0:
        _check_workspace(model, r)
        t = t[[0, -1]] if n > 1 else t
        zero = np.zeros((t.size, 2))
        return Points(t, np.repeat(motor_angles(model.half_angle(r[0]), theta[0])[None], t.size,
                                   axis=0), zero, zero.copy())
    phi_c, theta_c = command_splines(model, r, theta, spec, settings, dt)
    splines = [c for c in (phi_c, theta_c) if isinstance(c, BSpline)]
    knots = np.unique(splines[0].t)
    if len(splines) == 2 and not np.array_equal(knots, np.unique(splines[1].t)):
        raise ValueError('the r and theta commands have different knots; report this bug')
    tk = _ns(knots)
    (pp, pv, pa), (tp, tv, ta) = _state(phi_c, tk), _state(theta_c, tk)
    return Points(tk, motor_angles(pp, tp), motor_angles(pv, tv), motor_angles(pa, ta))


def check_motor_limits(points: Points, max_velocity: float, max_acceleration: float,
                       joints=COMMAND_JOINTS) -> None:
    """Refuse a command whose points need more than the motors can do.

    :param points: the command, from :func:`command_points`.
    :param max_velocity: largest |velocity| [rad/s]; :param max_acceleration: [rad/s^2].
    :raises MotorLimitError: naming the motor, the peak and the limit.
    """
    problems = []
    for what, values, limit, unit in (('velocity', points.v, max_velocity, 'rad/s'),
                                      ('acceleration', points.a, max_acceleration, 'rad/s^2')):
        peak = np.max(np.abs(values), axis=0)
        j = int(np.argmax(peak))
        if not peak[j] <= limit:
            problems.append(f'{joints[j]} {what} reaches {peak[j]:.4g} {unit}, beyond '
                            f'motor_max_{what} = {limit:g} {unit}')
    if problems:
        raise MotorLimitError('; '.join(problems) + '; slow the move down (trajectory_generator '
                              'limits) or use a coarser knot_spacing')


# ---------------------------------------------------------------------- configuration
def compensator_settings(model: FrogLegModel, controller: str, lti_pose: float, degree: int,
                         knot_spacing: float, discretization: str, dt: float,
                         ) -> tuple[ControllerSpec, FBSSettings]:
    """Validate the compensator's parameters together and build its controller and settings.

    :param controller: ``ltv``, ``lti`` or ``none``; :param lti_pose: the LTI pose [m], inside
        the workspace whatever the controller (so switching to ``lti`` later is safe).
    :param degree: B-spline degree, 3 to 5 (:data:`DEGREES`).
    :param knot_spacing: interior knot spacing [s], at least two control periods.
    :param discretization: ``zoh`` or ``foh``; :param dt: control period [s].
    :raises ValueError: saying which value is unsafe and what would be accepted.
    """
    if controller not in CONTROLLERS:
        raise ValueError(f'controller = {controller!r}; use one of {list(CONTROLLERS)}')
    d = model.description
    if not (math.isfinite(lti_pose) and d.r_min <= lti_pose <= d.r_max):
        raise ValueError(f'lti_pose = {lti_pose!r} m is outside the workspace [{d.r_min:g}, '
                         f'{d.r_max:g}] m')
    if not (isinstance(degree, int) and DEGREES[0] <= degree <= DEGREES[1]):
        raise ValueError(f'degree = {degree!r}: command points carry p, v and a, which '
                         f'reproduce a B-spline exactly only for degree {DEGREES[0]} to '
                         f'{DEGREES[1]}')
    if not (math.isfinite(knot_spacing) and knot_spacing >= 2.0 * dt):
        raise ValueError(f'knot_spacing = {knot_spacing!r} s is finer than two control periods '
                         f'({2.0 * dt:g} s): Eq. 8 would have about as many coefficients as '
                         'samples')
    settings = FBSSettings(degree=degree, knot_spacing=knot_spacing,
                           discretization=discretization)
    spec = ControllerSpec('lti', lti_pose) if controller == 'lti' else ControllerSpec(controller)
    Compensator(model, spec, settings, dt)      # its own checks (pose, period)
    return spec, settings


def default_identification_file() -> Path:
    """The shipped K_r, B_r: installed share/frogleg_ros/config/identified.yaml, else the
    source tree's config/identified.yaml.

    :raises ConfigError: if neither exists.
    """
    candidates = [Path(__file__).resolve().parent.parent / 'config' / 'identified.yaml']
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.insert(0, Path(get_package_share_directory('frogleg_ros')) / 'config'
                          / 'identified.yaml')
    except Exception:  # noqa: BLE001 - not installed in an ament prefix: use the source tree
        pass
    for c in candidates:
        if c.is_file():
            return c
    raise ConfigError('config/identified.yaml not found; set identification_file to the file '
                      '`ros2 run frogleg_ros identify` wrote')


def identified_model(description: RobotDescription, identification_file: str | Path = '',
                     ) -> FrogLegModel:
    """The controller's model: this description with the identified K_r and B_r (Eq. 5).

    :param identification_file: a params file written by ``identify``; empty: the shipped one
        (:func:`default_identification_file`).
    :raises ConfigError: if the file is missing or malformed, or K_r, B_r are not physical.
    """
    path = Path(identification_file) if str(identification_file) else \
        default_identification_file()
    try:
        ident = FrogLegModel.from_params_file(default_params_file(), identification=path)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:      # FrogLegModel refuses K_r <= 0, B_r < 0, NaN
        raise ConfigError(f'{path}: {exc}') from None
    return FrogLegModel(description, radial_stiffness=ident.radial_stiffness,
                        radial_damping=ident.radial_damping)
