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

"""Compensating a reference that starts in motion: the command that replaces a running one.

A stop or a new goal (:mod:`frogleg_ros.planning.stopping`) replaces the running reference from a
handoff sample h on. The replacement command must join the running one there (motor position,
velocity and acceleration continuous, :mod:`frogleg_ros.execution.replacement_rules`) and bring
the blade onto the new reference from the state the running command has put it in. That state
comes from the model under the command already running (:attr:`RunningCommand.prediction`), not
from measurements.

FBS controllers (``ltv``, ``ltv_coriolis``, ``lti``). Eq. 10 is a recursion of order two, so
the blade's state at h is the model's last two outputs ``y[h-1], y[h-2]`` and the last two
commands ``u[h-1], u[h-2]``. In deviations from ``s = u[h]`` (Eq. 9 has unit gain at rest):

* its free response, with the command held at s, is the homogeneous recursion started by
  ``w[0] = -a1 y[-1] - a2 y[-2] + b1 u[-1] + b2 u[-2]``, ``w[1] = -a2 y[-1] + b2 u[-1]``;
* the command's junction: the first ``fixed`` B-spline coefficients (Eq. 7), which a clamped
  spline's value and first derivatives at its start depend on alone, are set so the command
  starts with the running command's value, velocity and acceleration at h (higher
  derivatives zero); their response through Eq. 10 is known too.

Both are subtracted from the target of Eq. 8 as ``ltv_coriolis`` subtracts the velocity
terms' forced response (:func:`frogleg_ros.compensation.fbs.fbs`'s ``known_response``), and Eq. 8
fits the remaining coefficients; the end is fixed at the new goal as for any move. For
``ltv_coriolis`` the velocity forces along the new reference are applied from the handoff on
(their response from rest); the running forces' last two samples, which the recursion would
also carry over, are left out (an approximation of the same kind as Eq. 9's).

Input shapers (``zv``, ``zvd``, ``ei``) are linear in the reference: the running command
``S_old * r_old`` continues and the change of reference from h on, ``r_new - r_old`` (zero
with its first two derivatives at h), is shaped by the new goal's shaper and added. ``none``
commands the new reference.

Units: m, rad, s; samples every ``dt`` on the running command's grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline

from frogleg_ros.compensation.coriolis_feedforward import NEGLIGIBLE_RESPONSE, velocity_feedforward
from frogleg_ros.compensation.fbs import (basis_matrix, discretize, fbs, FBSResult, filter_ltv,
                                          knot_vector, predict)
from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.compensation.input_shaping import scheduled_shaper, shape_samples, SHAPERS
from frogleg_ros.core.model import motor_angles

__all__ = ['RunningCommand', 'command_state', 'free_response', 'junction_coefficients',
           'replace_command', 'running_command']


@dataclass(frozen=True)
class RunningCommand:
    """A command the compensator published, channel by channel, sampled every ``dt`` from its
    start, with what its model predicts.

    :ivar r, theta: (N,) the blade reference it compensates [m], [rad].
    :ivar command: (N, 2) the (q_r, theta) command [rad].
    :ivar prediction: (N, 2) the model's output under it, (q_r, theta) [rad].
    :ivar dt: the control period [s].
    """

    r: np.ndarray
    theta: np.ndarray
    command: np.ndarray
    prediction: np.ndarray
    dt: float

    @property
    def motor(self) -> np.ndarray:
        """The motor angles (N, 2) [rad] (Eq. 3)."""
        return motor_angles(self.command[:, 0], self.command[:, 1])

    def extended(self, n: int) -> RunningCommand:
        """The same command held at its last sample to ``n`` samples (at rest there)."""
        extra = n - self.r.size
        if extra <= 0:
            return self

        def hold(x):
            return np.concatenate([x, np.repeat(x[-1:], extra, axis=0)])

        return RunningCommand(hold(self.r), hold(self.theta), hold(self.command),
                              hold(self.prediction), self.dt)


def _channel_arrays(controller: FeedforwardController, channel, desired, inertia
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(command, prediction) of one channel's result."""
    if isinstance(channel, FBSResult):
        return channel.command, channel.prediction
    m = controller.model
    return channel, predict(channel, inertia, m.radial_stiffness, m.radial_damping,
                            controller.dt, controller.settings.discretization)


def _inertias(controller: FeedforwardController, r: np.ndarray, phi_d: np.ndarray):
    """M_r and M_theta along the reference, as the controller's model uses them (Eq. 9)."""
    m = controller.model
    if controller.spec.kind == 'lti':
        pose = controller.spec.lti_pose
        return m.effective_inertia(pose), m.theta_inertia(pose)
    return m.effective_inertia_at_phi(phi_d), m.theta_inertia(r)


def running_command(controller: FeedforwardController, r, theta) -> RunningCommand:
    """The command a controller computes for a reference from rest, with its prediction.

    :param controller: the compensator's controller; :param r, theta: (N,) the reference.
    :returns: the :class:`RunningCommand` (its ``motor`` is
        :meth:`~frogleg_ros.compensation.feedforward.FeedforwardController.command`'s).
    """
    r = np.asarray(r, dtype=float)
    theta = np.broadcast_to(np.asarray(theta, dtype=float), r.shape).copy()
    channels = controller.channels(r, theta)
    phi_d = np.asarray(controller.model.half_angle(r))
    m_r, m_t = _inertias(controller, r, phi_d)
    (cr, pr), (ct, pt) = (_channel_arrays(controller, c, d, m) for c, d, m in
                          zip(channels, (phi_d, theta), (m_r, m_t)))
    return RunningCommand(r, theta, np.stack([cr, ct], axis=1), np.stack([pr, pt], axis=1),
                          controller.dt)


def junction_coefficients(knots: np.ndarray, degree: int, fixed: int, velocity: float,
                          acceleration: float) -> np.ndarray:
    """The first ``fixed`` coefficients of a clamped B-spline (Eq. 7) that starts at 0 with
    ``velocity`` and ``acceleration`` (and zero higher derivatives up to order fixed - 1).

    At a clamped start the k-th derivative depends on the first k + 1 coefficients only, so
    the system is lower triangular.

    :param knots: the clamped knot vector [s]; :param degree: p; :param fixed: how many.
    :returns: (fixed,) coefficients [rad].
    """
    n_c = len(knots) - degree - 1
    a = np.zeros((fixed, fixed))
    for j in range(fixed):
        c = np.zeros(n_c)
        c[j] = 1.0
        spline = BSpline.construct_fast(knots, c, degree)
        for k in range(fixed):
            a[k, j] = spline(0.0, k) if k <= degree else 0.0
    target = np.zeros(fixed)
    target[1:3] = (velocity, acceleration)[:fixed - 1]
    return np.linalg.solve(a, target)


def free_response(history_y, history_u, a1, a2, b1, b2) -> np.ndarray:
    """The free response of Eq. 10 from its state, the command held at 0 from sample 0 on.

    :param history_y: (y[-2], y[-1]) the outputs before the start (deviations) [rad].
    :param history_u: (u[-2], u[-1]) the commands before the start (deviations) [rad].
    :param a1, a2, b1, b2: (N,) the coefficients of Eq. 10 from the start on.
    :returns: (N,) the response [rad].
    """
    (y2, y1), (u2, u1) = history_y, history_u
    n = np.shape(a1)[0]
    rhs = np.zeros(n)
    rhs[0] = -a1[0] * y1 - a2[0] * y2 + b1[0] * u1 + b2[0] * u2
    if n > 1:
        rhs[1] = -a2[1] * y1 + b2[1] * u1
    # the homogeneous recursion driven by the two initial terms: A w = rhs
    return filter_ltv(rhs, a1, a2, 0.0, 0.0, b0=1.0)


def command_state(x: np.ndarray, k: int, dt: float) -> tuple[float, float]:
    """Velocity and acceleration of command samples x at k by five-point central differences
    (error O(dt^4)); at rest within two samples of the end of the command.

    :param x: (N,) samples every ``dt``; :param k: the sample (>= 2).
    :returns: (velocity, acceleration) per s and s^2.
    """
    if k + 2 >= x.size:
        return 0.0, 0.0
    m2, m1, x0, p1, p2 = x[k - 2:k + 3]
    return ((m2 - 8.0 * m1 + 8.0 * p1 - p2) / (12.0 * dt),
            (-m2 + 16.0 * m1 - 30.0 * x0 + 16.0 * p1 - p2) / (12.0 * dt ** 2))


def _fbs_from_state(controller: FeedforwardController, desired: np.ndarray, inertia,
                    old_u: np.ndarray, old_y: np.ndarray, h: int,
                    known: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """One FBS channel from the running command's state at h (module docstring).

    :returns: (command, prediction), (M,) from sample h on [rad].
    """
    m, s, dt = controller.model, controller.settings, controller.dt
    n = desired.size
    a1, a2, b0, b1, b2 = discretize(np.broadcast_to(inertia, (n,)), m.radial_stiffness,
                                    m.radial_damping, dt, s.discretization)
    start = float(old_u[h])
    velocity, acceleration = command_state(old_u, h, dt)
    w = free_response(old_y[h - 2:h] - start, old_u[h - 2:h] - start, a1, a2, b1, b2)
    knots = knot_vector((n - 1) * dt, s)
    lead = junction_coefficients(knots, s.degree, s.fixed, velocity, acceleration)
    psi = basis_matrix(np.arange(n) * dt, knots, s.degree)
    u_lead = psi[:, :s.fixed] @ lead
    w = w + filter_ltv(u_lead, a1, a2, b1, b2, b0)
    if known is not None:
        w = w + known
    target = desired.copy()
    # Sample 0 of the target is not fitted (the command's first coefficients are fixed), so
    # it carries the offset the command starts from.
    target[0] = start
    result = fbs(target, inertia, m.radial_stiffness, m.radial_damping, dt, s, w)
    return result.command + u_lead, result.prediction


def replace_command(controller: FeedforwardController, running: RunningCommand, h: int,
                    r_new, theta_new) -> RunningCommand:
    """The running command with a new reference from sample ``h`` on, compensated from the
    state the running command leaves the blade in (module docstring).

    :param controller: the controller that computed ``running`` (the same kind).
    :param running: the command executing; it may itself be a replacement.
    :param h: the handoff sample (>= 2), where the new reference starts.
    :param r_new, theta_new: (M,) the new reference from sample h on [m], [rad], its first
        sample the running reference's state at h, its end at rest.
    :returns: the spliced command: samples before h unchanged, from h on the new one, as long
        as the running command or the new reference, whichever ends later.
    :raises ValueError: if h is out of range or the new reference leaves the workspace.
    """
    r_new = np.asarray(r_new, dtype=float)
    theta_new = np.broadcast_to(np.asarray(theta_new, dtype=float), r_new.shape).copy()
    if not 2 <= h < running.r.size:
        raise ValueError(f'handoff sample {h} is outside the running command (2 .. '
                         f'{running.r.size - 1}); a replacement must start while it runs')
    if r_new.ndim != 1 or r_new.size < 3:
        raise ValueError(f'the new reference must be 1-D with >= 3 samples, got shape '
                         f'{r_new.shape}')
    d = controller.model.description
    if not (np.all(np.isfinite(r_new)) and np.all(np.isfinite(theta_new))):
        raise ValueError('the new reference has non-finite samples; the running command '
                         'continues')
    if r_new.min() < d.r_min - 1e-9 or r_new.max() > d.r_max + 1e-9:
        raise ValueError(f'the new reference r in [{r_new.min():.4f}, {r_new.max():.4f}] m '
                         f'leaves the workspace [{d.r_min:g}, {d.r_max:g}] m; the running '
                         'command continues')
    # the new reference rests at its end for as long as the running command lasts
    extra = running.r.size - h - r_new.size
    if extra > 0:
        r_new = np.concatenate([r_new, np.full(extra, r_new[-1])])
        theta_new = np.concatenate([theta_new, np.full(extra, theta_new[-1])])
    run = running.extended(h + r_new.size)
    kind, model, dt = controller.spec.kind, controller.model, controller.dt
    phi_new = np.asarray(model.half_angle(r_new))
    desired = (phi_new, theta_new)
    m_r, m_t = _inertias(controller, r_new, phi_new)
    if kind in ('none',) + SHAPERS:
        phi_old = np.asarray(model.half_angle(run.r))
        old_desired = (phi_old, run.theta)
        cmd = []
        for i, channel in enumerate(('r', 'theta')):
            change = np.zeros(run.r.size)
            change[h:] = desired[i] - old_desired[i][h:]
            if kind == 'none' or np.ptp(change) == 0.0:
                cmd.append(run.command[h:, i] + change[h:])
                continue
            shaper = scheduled_shaper(model, kind, float(r_new[-1]), channel)
            cmd.append(run.command[h:, i] + shape_samples(change, dt, shaper)[h:])
        # the model's output along the spliced reference, for a later replacement
        r_all = np.concatenate([run.r[:h], r_new])
        phi_all = np.asarray(model.half_angle(r_all))
        pred = [predict(np.concatenate([run.command[:h, i], cmd[i]]), inertia,
                        model.radial_stiffness, model.radial_damping, dt,
                        controller.settings.discretization)[h:]
                for i, inertia in enumerate(_inertias(controller, r_all, phi_all))]
    else:
        known: list[np.ndarray | None] = [None, None]
        if kind == 'ltv_coriolis':
            v = velocity_feedforward(model, phi_new, theta_new, dt)
            known = [x if np.max(np.abs(x)) >= NEGLIGIBLE_RESPONSE else None
                     for x in (v.w_r, v.w_t)]
        cmd, pred = [], []
        for i, inertia in enumerate((m_r, m_t)):
            moving = np.ptp(desired[i]) > 0.0 or np.ptp(run.command[h - 2:, i]) > 0.0
            if not moving and known[i] is None:
                cmd.append(desired[i])
                pred.append(desired[i])
                continue
            c, p = _fbs_from_state(controller, desired[i], inertia, run.command[:, i],
                                   run.prediction[:, i], h, known[i])
            cmd.append(c)
            pred.append(p)
    return RunningCommand(
        np.concatenate([run.r[:h], r_new]), np.concatenate([run.theta[:h], theta_new]),
        np.concatenate([run.command[:h], np.stack(cmd, axis=1)]),
        np.concatenate([run.prediction[:h], np.stack(pred, axis=1)]), dt)
