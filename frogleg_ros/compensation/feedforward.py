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

"""Pose-dependent precompensation of blade references into motor commands, pure numpy.

A reference is the blade's radial position r(t) and direction theta(t) sampled every period.
The decoupled model of Eq. 5 gives each direction its own dynamics: r with M_r(r) and theta
with M_theta(r), both with the coupling's K_r and B_r. The compensator turns each direction's
desired retainer coordinate (q_r,d = phi from r by inverse kinematics, q_theta,d = theta) into
a precompensated command by FBS and maps the pair to the two motors with Eq. 3
(q = T^-1 q_bar: motor_1 = theta + phi, motor_2 = theta - phi).

Controllers:

* ``ltv``: LTV FBS, M_r evaluated at q_r,d at every step (the paper's Section 3). A theta move
  at constant r has constant theta dynamics, so it is LTI FBS at that r (beyond the paper,
  which compensates r only).
* ``ltv_coriolis``: LTV FBS whose fit (Eq. 8) also accounts for the Coriolis and centrifugal
  terms along the desired trajectory (beyond the paper;
  :mod:`frogleg_ros.compensation.coriolis_feedforward`).
* ``lti`` at a pose: the same with M_r and M_theta fixed at that pose (the paper's baselines).
* ``zv``, ``zvd``, ``ei``: the reference convolved with an input shaper designed at the goal
  pose's frequency and damping ratio (beyond the paper;
  :mod:`frogleg_ros.compensation.input_shaping`).
* ``none``: the reference itself.

A direction whose reference is constant is passed through unchanged.

Reference -> command (doc/interfaces.md, "command"): :func:`sample_reference` samples the
reference at the control period as joint_trajectory_controller interpolates it;
:func:`command_points` runs the controller on the samples and returns points a quintic
interpolation reproduces:

* ``ltv`` / ``lti``: the FBS command of each moving channel (q_r,d = phi and theta, Eqs. 7-10,
  exactly as :meth:`FeedforwardController.command` computes it) is a B-spline; the points are
  at its knots with its exact position, velocity and acceleration. Both channels of a
  reference share the knots (same duration, same spacing); a constant channel is constant. A
  piecewise polynomial of degree 3 to 5 that is C2 at its knots is its own quintic Hermite
  interpolant, so the points carry the spline exactly (degree 5 is the default).
* ``none``: inverse kinematics of the reference at its own points and every 10 ms in between,
  with phi's derivatives by the chain rule.

Point times are rounded to whole nanoseconds (what a ``builtin_interfaces/Duration`` holds)
*before* the states are evaluated, so a published point is exact at the time it carries.
:func:`compensator_settings` validates the compensator node's parameters together.
SI units: m, rad, s.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
import math
from pathlib import Path
from typing import Any, Callable

import numpy as np
from scipy.interpolate import BSpline

from frogleg_ros.compensation.coriolis_feedforward import coriolis_channels
from frogleg_ros.compensation.fbs import fbs, FBSResult, FBSSettings
from frogleg_ros.compensation.input_shaping import scheduled_shaper, shaped_channels, SHAPERS
from frogleg_ros.core.defaults import CONTROLLER, CONTROLLERS, DEGREES
from frogleg_ros.core.interpolation import interpolate, JointSpline
from frogleg_ros.core.messages import MAX_POINTS
from frogleg_ros.core.model import FrogLegModel, motor_angles
from frogleg_ros.core.points import Points, STEP_ROUNDING
from frogleg_ros.core.robot_description import (ConfigError, default_identification_file,
                                                load_identification, RobotDescription)

__all__ = ['ControllerSpec', 'FeedforwardController', 'NONE_POINT_SPACING', 'command_points',
           'command_splines', 'compensator_settings', 'identified_model', 'sample_reference']

#: Spacing of the ``none`` command's points between the reference's own points [s].
NONE_POINT_SPACING = 0.01
# Grid points of the `none` command this close to a reference point are dropped [s].
_MERGE = 1e-6


@dataclass(frozen=True)
class ControllerSpec:
    """Which feedforward controller: ``kind`` in
    :data:`~frogleg_ros.core.defaults.CONTROLLERS`; ``lti_pose`` [m]."""

    kind: str = CONTROLLER
    lti_pose: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in CONTROLLERS:
            raise ValueError(f"controller {self.kind!r} is unknown; use one of "
                             f"{list(CONTROLLERS)} (lti with a pose)")
        if self.kind == 'lti':
            if self.lti_pose is None or not math.isfinite(self.lti_pose):
                raise ValueError('an lti controller needs lti_pose, the blade position [m] '
                                 'whose dynamics it uses (e.g. lti:0.40)')
        elif self.lti_pose is not None:
            object.__setattr__(self, 'lti_pose', None)

    @classmethod
    def parse(cls, text: str) -> ControllerSpec:
        """``ltv``, ``ltv_coriolis``, ``zv``, ``zvd``, ``ei``, ``none``, ``lti:0.40`` (metres)
        or ``lti400`` (millimetres)."""
        t = text.strip().lower()
        if t in CONTROLLERS and t != 'lti':
            return cls(t)
        if t.startswith('lti'):
            rest = t[3:].lstrip(':@=_ ')
            try:
                value = float(rest)
            except ValueError:
                raise ValueError(f'controller {text!r}: give the LTI pose as lti:0.40 (m) or '
                                 'lti400 (mm)') from None
            return cls('lti', value / 1000.0 if value > 5 else value)
        raise ValueError(f"controller {text!r} is unknown; use ltv, ltv_coriolis, zv, zvd, "
                         "ei, none or lti:<pose in m>")

    @property
    def key(self) -> str:
        """Short name: ``ltv``, ``lti220``, ``none``."""
        return f'lti{self.lti_pose * 1e3:.0f}' if self.kind == 'lti' else self.kind

    @property
    def label(self) -> str:
        """Name as in the paper's Table 2."""
        if self.kind == 'ltv':
            return 'LTV FBS'
        if self.kind == 'ltv_coriolis':
            return 'LTV FBS + Coriolis'
        if self.kind in SHAPERS:
            return f'{self.kind.upper()} shaper'
        if self.kind == 'lti':
            return f'LTI FBS ({self.lti_pose * 1e3:.0f} mm)'
        return 'uncompensated'


class FeedforwardController:
    """Blade reference (r, theta) -> precompensated motor angles.

    :param model: the controller's model (geometry, M_r(r), identified K_r and B_r).
    :param spec: the controller.
    :param settings: B-spline and solver settings.
    :param dt: control period [s].
    """

    def __init__(self, model: FrogLegModel, spec: ControllerSpec | str = CONTROLLER,
                 settings: FBSSettings | None = None, dt: float = 0.001) -> None:
        self.model = model
        self.spec = ControllerSpec.parse(spec) if isinstance(spec, str) else spec
        self.settings = settings or FBSSettings()
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f'dt = {dt!r} s must be > 0')
        self.dt = float(dt)
        d = model.description
        if self.spec.kind == 'lti' and not d.r_min <= self.spec.lti_pose <= d.r_max:
            raise ValueError(f'lti_pose = {self.spec.lti_pose:g} m is outside the workspace '
                             f'[{d.r_min:g}, {d.r_max:g}] m')

    def channels(self, r, theta) -> tuple[FBSResult | np.ndarray, FBSResult | np.ndarray]:
        """Each direction's FBS solution (Eqs. 7-10), or its desired samples where there is
        nothing to compensate (controller ``none``, or the direction does not move).

        :param r: (N,) radial position [m], starting and ending at rest.
        :param theta: (N,) direction [rad] (or a scalar).
        :returns: (r channel in phi = q_r, theta channel): an :class:`FBSResult` (its
            ``command`` and ``spline()``) or an (N,) array of q_r,d / q_theta,d.
        :raises ValueError: if r leaves the workspace or a sample is not finite.
        """
        r = np.asarray(r, dtype=float)
        theta = np.broadcast_to(np.asarray(theta, dtype=float), r.shape).copy()
        if r.ndim != 1 or r.size < 3:
            raise ValueError(f'reference must be 1-D with >= 3 samples, got shape {r.shape}')
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(theta))):
            raise ValueError('reference has non-finite samples; nothing was commanded')
        d = self.model.description
        if not d.in_workspace(r.min(), r.max()):
            raise ValueError(f'reference r in [{r.min():.4f}, {r.max():.4f}] m leaves the '
                             f'workspace [{d.r_min:g}, {d.r_max:g}] m')
        phi_d = np.asarray(self.model.half_angle(r))
        if self.spec.kind == 'ltv_coriolis':
            return coriolis_channels(self.model, phi_d, theta, self.dt, self.settings)
        if self.spec.kind in SHAPERS:
            return shaped_channels(self.model, self.spec.kind, phi_d, theta, float(r[-1]),
                                   self.dt)
        model = self.model
        if self.spec.kind == 'ltv':
            # M_r at q_r,d, every step (Eq. 9), from phi_d = half_angle(r) already solved
            radial = partial(model.effective_inertia_at_phi, phi_d)
            angular = partial(model.theta_inertia, r)
        else:
            pose = self.spec.lti_pose if self.spec.kind == 'lti' else float(r[0])
            radial = partial(model.effective_inertia, pose)
            angular = partial(model.theta_inertia, pose)

        def channel(desired: np.ndarray, inertia: Callable[[], Any]) -> FBSResult | np.ndarray:
            if self.spec.kind == 'none' or np.ptp(desired) == 0.0:
                return desired
            return fbs(desired, inertia(), model.radial_stiffness, model.radial_damping,
                       self.dt, self.settings)

        return channel(phi_d, radial), channel(theta, angular)

    def delay(self, r_goal: float, channel: str = 'r') -> float:
        """The delay this controller adds to a move of ``channel`` ending at ``r_goal`` [s]:
        a shaper's duration, 0 for FBS (its command ends when the reference does) and none."""
        if self.spec.kind not in SHAPERS:
            return 0.0
        return scheduled_shaper(self.model, self.spec.kind, r_goal, channel).duration

    def command(self, r, theta) -> np.ndarray:
        """Motor angles (N, 2) [rad] for a blade reference sampled every ``dt``.

        :param r: (N,) radial position [m], starting and ending at rest.
        :param theta: (N,) direction [rad] (or a scalar).
        :raises ValueError: if r leaves the workspace or a sample is not finite.
        """
        phi_c, theta_c = (c.command if isinstance(c, FBSResult) else c
                          for c in self.channels(r, theta))
        return motor_angles(phi_c, theta_c)


# ---------------------------------------------------------------------- reference -> command
def _sample_count(t_end: float, dt: float, max_samples: int) -> int:
    """Samples at k dt covering [0, t_end]; refuses a span of more than ``max_samples``."""
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f'control period {dt!r} s must be finite and > 0')
    n = int(math.ceil(t_end / dt * (1.0 - STEP_ROUNDING))) + 1
    if n > max_samples:
        raise ValueError(f'reference spans {t_end:.6g} s, {n} samples at the {dt:g} s control '
                         f'period, more than max_points = {max_samples}; send shorter moves')
    return n


def sample_reference(reference: Points, dt: float, max_samples: int = MAX_POINTS,
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample a reference every ``dt`` from its start as joint_trajectory_controller would.

    Quintic, cubic or linear interpolation by what the points give
    (:func:`frogleg_ros.core.interpolation.interpolate`); before the first point its state is held.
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
    p = JointSpline(reference.t, reference.p, reference.v, reference.a).position(t)
    return t, p[:, 0].copy(), p[:, 1].copy()


def _check_workspace(model: FrogLegModel, r: np.ndarray) -> None:
    d = model.description
    if not np.all(np.isfinite(r)):
        raise ValueError('reference has non-finite samples; nothing was commanded')
    if not d.in_workspace(r.min(), r.max()):
        raise ValueError(f'reference r in [{r.min():.4f}, {r.max():.4f}] m leaves the '
                         f'workspace [{d.r_min:g}, {d.r_max:g}] m')


def command_splines(model: FrogLegModel, r, theta, spec: ControllerSpec,
                    settings: FBSSettings, dt: float) -> tuple[BSpline | float, BSpline | float]:
    """The FBS command of each channel as a spline of time, or a constant.

    :meth:`FeedforwardController.channels` as splines: q_r,d = half_angle(r) and theta
    filtered with M_r(pose) and M_theta(pose), pose = r at every step (``ltv``, Eq. 9) or
    ``spec.lti_pose`` (``lti``). Evaluated at k dt they give
    :meth:`~frogleg_ros.compensation.feedforward.FeedforwardController.command`'s samples.

    :param r, theta: (N,) reference samples at k dt [m], [rad], from rest to rest.
    :param spec: an ``ltv`` or ``lti`` controller.
    :returns: (phi_c, theta_c): a :class:`~scipy.interpolate.BSpline` on [0, (N-1) dt] for a
        moving channel, a float for a constant one.
    :raises ValueError: if the reference leaves the workspace, is too short for the knots, or
        the controller is ``none``.
    """
    if spec.kind not in ('ltv', 'ltv_coriolis', 'lti'):
        raise ValueError(f'command_splines needs an FBS controller, not {spec.kind!r}')
    r = np.asarray(r, dtype=float)
    if r.ndim != 1 or r.size < 3:
        raise ValueError(f'reference must be 1-D with >= 3 samples, got shape {r.shape}')
    _check_workspace(model, r)
    try:
        channels = FeedforwardController(model, spec, settings, dt).channels(r, theta)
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
    :func:`frogleg_ros.core.messages.to_seconds` reads back (sec + nanosec * 1e-9)."""
    ns = np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64)
    return (ns // 1_000_000_000) + (ns % 1_000_000_000) * 1e-9


def _inverse_kinematics_points(model: FrogLegModel, reference: Points,
                               spacing: float = NONE_POINT_SPACING) -> Points:
    """The reference mapped to the motors, at its points and every ``spacing`` in between."""
    t_ref = reference.t
    grid = np.arange(math.ceil(t_ref[0] / spacing - STEP_ROUNDING),
                     math.floor(t_ref[-1] / spacing + STEP_ROUNDING) + 1) * spacing
    grid = grid[(grid > t_ref[0]) & (grid < t_ref[-1])]
    if grid.size:      # then the reference has >= 2 points
        i = np.clip(np.searchsorted(t_ref, grid), 1, t_ref.size - 1)
        near = np.minimum(np.abs(grid - t_ref[i - 1]), np.abs(grid - t_ref[i]))
        grid = grid[near > _MERGE]
    t = _ns(np.union1d(t_ref, grid))
    phi, theta = _ik_states(model, reference, t)
    return Points(t, *(motor_angles(x, y) for x, y in zip(phi, theta)))


def _ik_states(model: FrogLegModel, reference: Points, t: np.ndarray):
    """((phi, dphi/dt, d2phi/dt2), (theta, ...)) of the reference at times t, held at rest
    outside its span; dphi/dt = rdot / r'(phi), d2phi/dt2 = (rddot - r''(phi) phidot^2) / r'."""
    t_ref = reference.t
    p, v, a = interpolate(t_ref, reference.p, reference.v, reference.a,
                          t_query=np.clip(t, t_ref[0], t_ref[-1]))
    outside = (t < t_ref[0]) | (t > t_ref[-1])
    v[outside] = 0.0
    a[outside] = 0.0
    r, r_dot, r_ddot = p[:, 0], v[:, 0], a[:, 0]
    _check_workspace(model, r)
    phi = np.asarray(model.half_angle(r), dtype=float)
    dr = np.asarray(model.radial_jacobian(phi), dtype=float)       # dr/dphi
    d2r = np.asarray(model.radial_hessian(phi), dtype=float)       # d2r/dphi2
    phi_dot = r_dot / dr
    phi_ddot = (r_ddot - d2r * phi_dot**2) / dr
    return (phi, phi_dot, phi_ddot), (p[:, 1], v[:, 1], a[:, 1])


def _shaped_points(model: FrogLegModel, reference: Points, kind: str,
                   spacing: float = NONE_POINT_SPACING) -> Points:
    """The reference shaped in (phi, theta) (:mod:`frogleg_ros.compensation.input_shaping`), at
    every shifted reference point and every ``spacing`` in between; it ends at rest when the last
    impulse's copy of the reference does (later than the reference if its rest tail is
    shorter than the shaper)."""
    t_ref, p_ref = reference.t, reference.p
    r_goal = float(p_ref[-1, 0])
    shapers = [scheduled_shaper(model, kind, r_goal, channel) if np.ptp(p_ref[:, i]) > 0
               else None for i, channel in enumerate(('r', 'theta'))]
    moving = [s for s in shapers if s is not None]
    if not moving:
        return _inverse_kinematics_points(model, reference, spacing)
    still = np.all(p_ref == p_ref[-1], axis=1)         # the trailing points at the goal
    rest = float(t_ref[len(still) - int(np.argmin(still[::-1]))])
    t_end = max(float(t_ref[-1]), rest + max(s.duration for s in moving))
    shifts = np.unique(np.concatenate([s.times for s in moving]))
    grid = np.arange(t_ref[0], t_end, spacing)
    t = _ns(np.unique(np.concatenate([grid, (t_ref[:, None] + shifts).ravel(), [t_end]])))
    t = t[(t >= t_ref[0]) & (t <= t_end + 5e-10)]
    t = t[np.concatenate([[True], np.diff(t) > _MERGE])]
    states = []
    for i, shaper in enumerate(shapers):
        if shaper is None:
            states.append(_ik_states(model, reference, t)[i])
            continue
        acc = [np.zeros(t.shape) for _ in range(3)]
        for ti, ai in zip(shaper.times, shaper.amplitudes):
            for k, x in enumerate(_ik_states(model, reference, t - ti)[i]):
                acc[k] += ai * x
        states.append(acc)
    return Points(t, *(motor_angles(x, y) for x, y in zip(*states)))


def command_points(model: FrogLegModel, reference: Points, spec: ControllerSpec,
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
    :returns: points in :data:`~frogleg_ros.core.messages.COMMAND_JOINTS` order.
    :raises ValueError: if the reference leaves the workspace, is too long or too short.
    """
    n = _sample_count(float(reference.t[-1]), dt, max_samples)
    if spec.kind == 'none':
        return _inverse_kinematics_points(model, reference)
    if spec.kind in SHAPERS:
        return _shaped_points(model, reference, spec.kind)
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


# ---------------------------------------------------------------------- configuration
def compensator_settings(model: FrogLegModel, controller: str, lti_pose: float, degree: int,
                         knot_spacing: float, discretization: str, dt: float,
                         ) -> tuple[ControllerSpec, FBSSettings]:
    """Validate the compensator's parameters together and build its controller and settings.

    :param controller: ``ltv``, ``lti`` or ``none``; :param lti_pose: the LTI pose [m], inside
        the workspace whatever the controller (so switching to ``lti`` later is safe).
    :param degree: B-spline degree, 3 to 5 (:data:`~frogleg_ros.core.defaults.DEGREES`).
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
    FeedforwardController(model, spec, settings, dt)      # its own checks (pose, period)
    return spec, settings


def identified_model(description: RobotDescription, identification_file: str | Path = '',
                     ) -> FrogLegModel:
    """The controller's model: this description with the identified K_r and B_r (Eq. 5).

    Only the identification file is read: the description is the node's own, whatever params
    file it was started with.

    :param identification_file: a params file written by ``identify``; empty: the shipped one
        (:func:`~frogleg_ros.core.robot_description.default_identification_file`).
    :raises ConfigError: if the file is missing or malformed, or K_r, B_r are not physical.
    """
    k_r, b_r = load_identification(identification_file)
    try:
        return FrogLegModel(description, radial_stiffness=k_r, radial_damping=b_r)
    except (TypeError, ValueError) as exc:      # FrogLegModel refuses K_r <= 0, B_r < 0, NaN
        raise ConfigError(f'{identification_file or default_identification_file()}: '
                          f'{exc}') from None
