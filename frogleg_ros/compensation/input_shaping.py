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

"""Input shaping, the usual industrial answer to vibration, as a peer of FBS (beyond the paper).

A shaper is a train of impulses ``A_i delta(t - t_i)`` (sum A_i = 1) convolved with the
reference: ``q_c(t) = sum_i A_i q_d(t - t_i)``. For a mode with natural frequency w_n and
damping ratio zeta, with ``w_d = w_n sqrt(1 - zeta^2)``, ``T_d = 2 pi / w_d`` and
``K = exp(-zeta pi / sqrt(1 - zeta^2))`` (Singer and Seering, 1990; Singhose, Seering and
Singer, 1994):

* ``zv``: zero vibration, ``A = (1, K) / (1 + K)`` at ``t = (0, T_d/2)``;
* ``zvd``: ZV-derivative (also zero slope of the vibration against frequency),
  ``A = (1, 2K, K^2) / (1 + K)^2`` at ``t = (0, T_d/2, T_d)``;
* ``ei``: extra-insensitive: the residual vibration at the design frequency is the tolerance
  V (5 % by default) instead of zero, which widens the band it suppresses. Undamped it is
  ``a = ((1 + v)/4, (1 - v)/2, (1 + v)/4)`` at ``(0, T_d/2, T_d)``; damping is taken in the
  way that makes ZV and ZVD exact, scaling impulse i by ``K^(2 t_i / T_d)``:
  ``A = (a_1, a_2 K, a_3 K^2) / N``. The residual at the design frequency (below) is then
  ``v K^2 / N``; ``v = V (1 + K)^2 / 4 / (K^2 - V (1 - K)^2 / 4)`` makes it V.

The residual vibration of an impulse train on the mode, relative to one unit impulse at the
last impulse time t_n (Singer and Seering's percentage vibration), is
``V(w) = e^(-zeta w t_n) |sum_i A_i e^(zeta w t_i) e^(j w sqrt(1 - zeta^2) t_i)|``
(:func:`residual_vibration`).

Scheduling. The frog-leg robot's mode moves with the pose, so each move's shaper is designed
at the goal pose: ``w_n = sqrt(K_r / M_r(r_goal))`` and ``zeta = B_r / (2 sqrt(K_r
M_r(r_goal)))`` for the r channel, M_theta(r) for theta (:func:`scheduled_shaper`). The
shaper delays the command by its last impulse time t_n (:attr:`Shaper.duration`), which is
what it costs: the reference arrives, the robot follows t_n later.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from frogleg_ros.core.model import FrogLegModel

__all__ = ['SHAPERS', 'EI_TOLERANCE', 'Shaper', 'design', 'residual_vibration',
           'scheduled_shaper', 'shape_samples', 'shaped_channels']

#: Shaper kinds, in order of robustness (and of delay).
SHAPERS = ('zv', 'zvd', 'ei')
#: Vibration tolerance of the EI shaper at its design frequency.
EI_TOLERANCE = 0.05


@dataclass(frozen=True)
class Shaper:
    """An impulse train: times [s] from 0 and amplitudes that sum to 1.

    :ivar kind: ``zv``, ``zvd`` or ``ei``; :ivar frequency: design natural frequency [Hz];
    :ivar damping_ratio: design zeta.
    """

    kind: str
    times: tuple[float, ...]
    amplitudes: tuple[float, ...]
    frequency: float
    damping_ratio: float

    @property
    def duration(self) -> float:
        """The delay the shaper adds: its last impulse time [s]."""
        return float(self.times[-1])


def design(kind: str, frequency: float, damping_ratio: float,
           tolerance: float = EI_TOLERANCE) -> Shaper:
    """A shaper for a mode of natural frequency ``frequency`` [Hz] and damping ratio zeta.

    :param kind: one of :data:`SHAPERS`.
    :param tolerance: V of the EI shaper (ignored by the others).
    :raises ValueError: on an unknown kind, a frequency <= 0 or zeta outside [0, 1).
    """
    if kind not in SHAPERS:
        raise ValueError(f'shaper {kind!r} is unknown; use one of {list(SHAPERS)}')
    if not (math.isfinite(frequency) and frequency > 0):
        raise ValueError(f'shaper frequency = {frequency!r} Hz must be finite and > 0')
    if not (math.isfinite(damping_ratio) and 0 <= damping_ratio < 1):
        raise ValueError(f'shaper damping ratio = {damping_ratio!r} must be in [0, 1) (an '
                         'over-damped mode does not ring)')
    if not 0 < tolerance < 1:
        raise ValueError(f'EI tolerance = {tolerance!r} must be in (0, 1), e.g. 0.05')
    root = math.sqrt(1.0 - damping_ratio ** 2)
    half = 0.5 / (frequency * root)                  # T_d / 2
    k = math.exp(-damping_ratio * math.pi / root)
    if kind == 'zv':
        amps, times = (1.0, k), (0.0, half)
    elif kind == 'zvd':
        amps, times = (1.0, 2.0 * k, k * k), (0.0, half, 2.0 * half)
    else:
        v = tolerance * (1.0 + k) ** 2 / 4.0 / (k * k - tolerance * (1.0 - k) ** 2 / 4.0)
        amps = ((1.0 + v) / 4.0, (1.0 - v) / 2.0 * k, (1.0 + v) / 4.0 * k * k)
        times = (0.0, half, 2.0 * half)
    total = sum(amps)
    return Shaper(kind, times, tuple(a / total for a in amps), float(frequency),
                  float(damping_ratio))


def residual_vibration(shaper: Shaper, frequency, damping_ratio: float | None = None):
    """Residual vibration of the shaper on a mode, relative to an unshaped impulse at t_n.

    :param frequency: natural frequency(ies) of the mode [Hz] (scalar or array).
    :param damping_ratio: the mode's zeta; default: the design's.
    :returns: V, shaped like ``frequency`` (0: no vibration left, 1: as much as unshaped).
    """
    zeta = shaper.damping_ratio if damping_ratio is None else float(damping_ratio)
    w = 2.0 * np.pi * np.asarray(frequency, dtype=float)
    t = np.asarray(shaper.times)
    a = np.asarray(shaper.amplitudes)
    sigma = zeta * w[..., None]
    wd = w[..., None] * math.sqrt(1.0 - zeta ** 2)
    s = np.sum(a * np.exp(sigma * (t - t[-1])) * np.exp(1j * wd * t), axis=-1)
    return np.abs(s)


def scheduled_shaper(model: FrogLegModel, kind: str, r_goal: float,
                     channel: str = 'r') -> Shaper:
    """The shaper designed at the goal pose's frequency and damping ratio (Eq. 5's model).

    :param model: the controller's model (M_r(r), M_theta(r), identified K_r and B_r).
    :param kind: one of :data:`SHAPERS`; :param r_goal: blade position at the goal [m].
    :param channel: ``'r'`` (M_r) or ``'theta'`` (M_theta).
    """
    if channel == 'r':
        m = model.effective_inertia(r_goal)
    elif channel == 'theta':
        m = model.theta_inertia(r_goal)
    else:
        raise ValueError(f"channel {channel!r}; use 'r' or 'theta'")
    k, b = model.radial_stiffness, model.radial_damping
    return design(kind, math.sqrt(k / m) / (2.0 * math.pi), b / (2.0 * math.sqrt(k * m)))


def shape_samples(samples, dt: float, shaper: Shaper) -> np.ndarray:
    """``sum_i A_i x(t - t_i)`` at the sample times of ``x``, which is held at its first value
    before it starts and interpolated linearly between samples.

    :param samples: (N,) x at k dt, at rest at its end for at least the shaper's duration.
    :param dt: sample period [s].
    :returns: (N,) the shaped samples.
    :raises ValueError: if x is still moving within ``duration`` of its end (the shaped
        command would be cut before it arrives).
    """
    x = np.asarray(samples, dtype=float)
    n = x.size
    lag = int(math.ceil(shaper.duration / dt - 1e-9))
    if lag >= n or np.ptp(x[n - 1 - lag:]) != 0.0:
        raise ValueError(f'the reference must rest for the {shaper.kind} shaper\'s '
                         f'{shaper.duration:.4f} s delay at its end; lengthen its settle tail')
    t = np.arange(n) * dt
    out = np.zeros(n)
    for ti, ai in zip(shaper.times, shaper.amplitudes):
        out += ai * np.interp(t - ti, t, x)          # np.interp holds x[0] before t = 0
    return out


def shaped_channels(model: FrogLegModel, kind: str, phi_d, theta_d, r_goal: float,
                    dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Both channels shaped, each by its own mode at the goal pose; a still channel as is.

    :param phi_d, theta_d: (N,) desired q_r and theta [rad] every ``dt``.
    :param r_goal: blade position at the goal [m].
    :returns: (shaped q_r, shaped theta), each (N,).
    """
    out = []
    for x, channel in ((phi_d, 'r'), (theta_d, 'theta')):
        x = np.asarray(x, dtype=float)
        out.append(x if np.ptp(x) == 0.0 else
                   shape_samples(x, dt, scheduled_shaper(model, kind, r_goal, channel)))
    return out[0], out[1]
