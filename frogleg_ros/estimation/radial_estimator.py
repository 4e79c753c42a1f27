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

"""K_r, B_r and the payload from the moves the robot makes anyway (beyond the paper), pure numpy.

The paper identifies K_r and B_r once, from three sine sweeps (Eq. 6), and takes the inertia
from CAD (Eq. 2); a payload the model does not know, or a coupling that drifts, then costs
tens of micrometres of residual. This module fits the radial dynamics the model already has
to the samples of ordinary moves.

The equation. Eq. 1 in the coordinates of Eq. 3 (q_bar = T q, q_r = phi = (q1 - q2)/2), with
the Coriolis and centrifugal terms the paper drops from Eq. 5 (their derivation is in
:mod:`frogleg_ros.compensation.coriolis_feedforward`), is, for the radial row of Eq. 4:

    M_r phi'' + M_rt theta'' + 1/2 M_r' phi'^2 - 1/2 M_t' theta'^2
        = K_r (phi_d - phi) + B_r (phi_d' - phi')

with primes on M for d/dphi, phi_d = (motor_1 - motor_2)/2 the commanded and phi the measured
retainer half angle. Every entry of M_bar is linear in the payload mass m (Eq. 2: the payload
is one more body), ``M = M0(phi) + m P(phi)``, with M0 the model without payload and P the
entries per kilogram. So with ``e = phi_d - phi``

    K_r e + B_r e' - m g(t) = h0(t),
    g  = P_r phi'' + P_rt theta'' + 1/2 P_r' phi'^2 - 1/2 P_t' theta'^2,
    h0 = (the same with M0),

linear in (K_r, B_r, m): one least-squares row per sample.

Signals. Every signal (phi, phi_d, theta, the acceleration) passes the same zero-phase
low-pass filter (a Butterworth filter run forwards and backwards,
:func:`scipy.signal.sosfiltfilt`, padded with the rest the robot is in before and after a
move), and the derivatives are five-point central differences of the filtered signals (so each
derivative is that of the signal it goes with, and the filter acts on both sides of the
equation alike); differentiating noisy angles without it destroys the fit. The filter passes
the radial vibration (7-9 Hz) and the jerk-limited moves' content; its cutoff trades the angle
noise's second derivative against the filter's distortion of the products in the equation.

Instrument. The angle noise's second derivative is in the payload's column g, so plain least
squares would shrink the payload (and with it K_r and B_r, which the payload trades against).
When the move has the blade accelerometer's radial reading a (blade frame), the fit is by
instrumental variables: the instrument for g is g with phi'' from the accelerometer,
``a = r''(phi) phi'^2 + r'(phi) phi'' - r theta'^2`` (the blade reference point's radial
acceleration, as :class:`~frogleg_ros.execution.simulated_robot.SimulatedRobot` reports it), whose
noise is independent of the angles'. Without it the fit is least squares (at 5 urad of angle noise,
K_r about 1 % low from one full-range move, 0.2 % from the first three of Table 2's moves).

Across moves. Each move's normal equations ``Z^T A``, ``Z^T y`` (Z = A for least squares)
are weighted by the inverse of its residual variance times the residual's correlation time
(filtered samples are not independent) and accumulated with a forgetting factor per move
(:class:`RadialEstimator`), so the estimate follows a drift. Its covariance is the
instrumental-variable sandwich ``S_za^-1 S_zz S_za^-T`` of the same sums (``S_zz`` forgotten
with the factor squared); the standard deviations are the square roots of its diagonal. A
sudden change (a wafer picked up, a coupling that moved) is not a drift: mixed with the moves
before it, it would trade K_r against the payload far from both. So a move that the estimate
so far fits :data:`CHANGE_RATIO` times worse than the move fits itself restarts the sums.

Separability. At one pose the radial row is a single mass on a spring: only K_r / M_r and
B_r / M_r are determined, and (K_r, m) can be traded against each other along a line. The
moves separate them only if the ratio of the payload's inertia to the arm's changes along
them, i.e. if they span poses. :attr:`Estimate.separable` says whether they did (the
correlation of the K_r and payload estimates below :data:`MAX_CORRELATION`), and
:attr:`Estimate.excitation` says how well, in words; an estimate from moves that do not
separate them is returned with its (large) standard deviations and ``separable = False``, not
completed by a guess.

Unusable samples (gaps, NaN, a stuck accelerometer) are refused by
:func:`frogleg_ros.estimation.estimation_rules.samples_refusal`; :meth:`RadialEstimator.update`
raises its text as a ValueError. SI units: rad, s, N m/rad, N m s/rad, kg; stamps in int64 ns.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import linalg, signal

from frogleg_ros.core.defaults import FORGETTING
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.estimation.estimation_rules import samples_refusal
from frogleg_ros.estimation.samples import Estimate, MoveSamples

__all__ = ['CHANGE_RATIO', 'DEFAULT_CUTOFF', 'DEFAULT_FILTER_ORDER',
           'EDGE_SAMPLES', 'MAX_CORRELATION', 'RadialEstimator', 'move_regression']

#: Cutoff [Hz] and order of the Butterworth filter every signal passes (zero-phase, so the
#: order doubles): 25 Hz passes the 7-9 Hz vibration and the moves' jerk corners.
DEFAULT_CUTOFF = 25.0
DEFAULT_FILTER_ORDER = 4
#: Samples dropped at each end of a move (the filter's start-up) [samples].
EDGE_SAMPLES = 20
#: K_r and the payload count as separated when their estimates' correlation is below this
#: (single moves: 220-580 mm 0.998; 220-300 mm 0.996; 300-500 mm, through the middle where
#: the payload's share of M_r hardly changes, 0.99997; 390-410 mm 1 to six digits).
MAX_CORRELATION = 0.9995
#: A move the estimate so far fits this many times worse than the move fits itself is a change
#: of the arm (moves of an unchanged arm: 1.0-1.2; a 128 g wafer picked up: 260-1700; K_r
#: 2 % stiffer: 70-340).
CHANGE_RATIO = 4.0


def _payload_free(model: FrogLegModel) -> tuple[FrogLegModel, FrogLegModel]:
    """The arm without payload (M0) and with 1 kg (M0 + P), same offsets and inertia."""
    d = model.description
    return (FrogLegModel(d.replace(payload_mass=0.0, payload_inertia=0.0)),
            FrogLegModel(d.replace(payload_mass=1.0, payload_inertia=0.0)))


def move_regression(model: FrogLegModel, samples: MoveSamples, cutoff: float = DEFAULT_CUTOFF,
                    order: int = DEFAULT_FILTER_ORDER, accelerometer: bool = True,
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One move's rows: ``A @ (K_r, B_r, m) ~ y`` with instruments Z (the module docstring).

    :param model: the arm (its payload, if any, is ignored: M0 is the arm without it).
    :param samples: the move (checked by the caller).
    :param cutoff: the low-pass filter's cutoff [Hz]; :param order: its order.
    :param accelerometer: use ``accel_radial`` for the payload column's instrument when the
        move has it (else Z = A, least squares).
    :returns: (A (n, 3), y (n,), Z (n, 3), phi (n,)): the rows without the filter's start-up
        at each end, and their half angles [rad].
    :raises ValueError: if the move is too short or the cutoff above the Nyquist frequency.
    """
    n = len(samples)
    dt = float(samples.dt)
    if n < 4 * EDGE_SAMPLES:
        raise ValueError(f'a move of {n} samples is too short to filter: give at least '
                         f'{4 * EDGE_SAMPLES}')
    if not 0.0 < cutoff < 0.5 / dt:
        raise ValueError(f'cutoff = {cutoff!r} Hz must be in (0, {0.5 / dt:g}) Hz (Nyquist '
                         f'at the {dt * 1e3:g} ms period)')
    sos = signal.butter(order, cutoff, fs=1.0 / dt, output='sos')
    pad = min(n - 1, int(round(4.0 / (cutoff * dt))))

    def smooth(x: np.ndarray, deriv: int = 0) -> np.ndarray:
        # the same zero-phase filter for every signal, padded with the rest before and after
        y = signal.sosfiltfilt(sos, x, padtype='constant', padlen=pad)
        # derivatives of the filtered signal itself (five-point central differences)
        return signal.savgol_filter(y, 5, 4, deriv=deriv, delta=dt) if deriv else y

    phi_d = 0.5 * (samples.motor[:, 0] - samples.motor[:, 1])          # Eq. 3
    phi_m = 0.5 * (samples.retainer[:, 0] - samples.retainer[:, 1])
    theta_m = 0.5 * (samples.retainer[:, 0] + samples.retainer[:, 1])
    phi, phi_v, phi_a = smooth(phi_m), smooth(phi_m, 1), smooth(phi_m, 2)
    theta_v, theta_a = smooth(theta_m, 1), smooth(theta_m, 2)
    e, e_v = smooth(phi_d) - phi, smooth(phi_d, 1) - phi_v
    bare, per_kg = _payload_free(model)
    m0 = bare.bar_inertia_terms(phi)
    m1 = per_kg.bar_inertia_terms(phi)

    def radial_row(terms, acc: np.ndarray) -> np.ndarray:
        # the radial row of Eq. 4 with its velocity terms (module docstring)
        m_r, _, m_rt, dm_r, dm_t, _ = terms
        return m_r * acc + m_rt * theta_a + 0.5 * dm_r * phi_v ** 2 - 0.5 * dm_t * theta_v ** 2

    h0 = radial_row(m0, phi_a)
    g = radial_row(m1, phi_a) - h0
    keep = slice(EDGE_SAMPLES, n - EDGE_SAMPLES)
    a = np.column_stack([e, e_v, -g])[keep]
    z = a
    if accelerometer and samples.accel_radial is not None:
        # phi'' from a = r''(phi) phi'^2 + r'(phi) phi'' - r theta'^2 (blade frame, radial)
        acc = smooth(samples.accel_radial)
        phi_acc = (acc - model.radial_hessian(phi) * phi_v ** 2
                   + model.radial_position(phi) * theta_v ** 2) / model.radial_jacobian(phi)
        z = np.column_stack([e, e_v, radial_row(m0, phi_acc) - radial_row(m1, phi_acc)])[keep]
    return a, h0[keep], z, phi[keep]


def _correlation_time(residual: np.ndarray, max_lag: int) -> float:
    """Integrated correlation time of a residual [samples] (Bartlett-weighted sum of its
    autocorrelation up to ``max_lag``), >= 1: how many samples count as one."""
    r = residual - residual.mean()
    var = float(r @ r)
    if var == 0.0:
        return 1.0
    lags = np.arange(1, min(max_lag, r.size - 1) + 1)
    ac = np.array([float(r[:-k] @ r[k:]) / var for k in lags])
    return max(1.0, 1.0 + 2.0 * float(np.sum((1.0 - lags / (max_lag + 1.0)) * ac)))


class RadialEstimator:
    """Recursive instrumental-variable least squares of (K_r, B_r, payload) over moves.

    :param model: the controller's model without payload (its description's payload mass is
        ignored; M0 is the arm without it). Its K_r, B_r are not used: the estimate is the
        data's alone.
    :param forgetting: weight of the past per move, in (0, 1]; 1 never forgets.
    :param cutoff, filter_order: the low-pass filter of every signal (:func:`move_regression`).
    :param accelerometer: use the blade accelerometer for the instrument when a move has it.
    :param max_correlation: K_r and the payload count as separated below this correlation.
    :param max_gap: a stamp step above this many periods is a gap (the rules).
    :param change_ratio: a move that the estimate so far fits this many times worse (residual
        sum of squares) than the move's own fit is a change of the arm: the moves before it
        are forgotten (:attr:`changes` counts them, :attr:`last_change_ratio` is the last
        move's ratio).
    :raises ValueError: on a forgetting factor or filter outside its range.
    """

    def __init__(self, model: FrogLegModel, *, forgetting: float = FORGETTING,
                 cutoff: float = DEFAULT_CUTOFF, filter_order: int = DEFAULT_FILTER_ORDER,
                 accelerometer: bool = True, max_correlation: float = MAX_CORRELATION,
                 max_gap: float = 1.5, change_ratio: float = CHANGE_RATIO) -> None:
        if not (math.isfinite(forgetting) and 0.0 < forgetting <= 1.0):
            raise ValueError(f'forgetting = {forgetting!r} must be in (0, 1] (1: never '
                             'forget, 0.9: about ten moves of memory)')
        if not (math.isfinite(cutoff) and cutoff > 0):
            raise ValueError(f'cutoff = {cutoff!r} Hz must be finite and > 0 (25 Hz passes '
                             'the vibration)')
        if not (int(filter_order) == filter_order and 1 <= filter_order <= 8):
            raise ValueError(f'filter_order = {filter_order!r} must be an integer in [1, 8]')
        if not 0.0 < max_correlation < 1.0:
            raise ValueError(f'max_correlation = {max_correlation!r} must be in (0, 1)')
        self.model = model
        self.forgetting = float(forgetting)
        self.cutoff = float(cutoff)
        self.filter_order = int(filter_order)
        self.accelerometer = bool(accelerometer)
        self.max_correlation = float(max_correlation)
        self.max_gap = float(max_gap)
        if not (math.isfinite(change_ratio) and change_ratio > 1.0):
            raise ValueError(f'change_ratio = {change_ratio!r} must be finite and > 1')
        self.change_ratio = float(change_ratio)
        self.reset()

    def reset(self) -> None:
        """Forget every move."""
        self._s_za = np.zeros((3, 3))
        self._s_zy = np.zeros(3)
        self._s_zz = np.zeros((3, 3))
        self._moves = 0
        self._phi_span = (math.inf, -math.inf)
        self.changes = 0
        self.last_change_ratio = math.nan
        self.estimate: Estimate | None = None

    def update(self, samples: MoveSamples) -> Estimate:
        """Add one move and return the estimate from every move so far.

        :raises ValueError: with the rules' reason if the samples are unusable
            (:func:`~frogleg_ros.estimation.estimation_rules.samples_refusal`) or the move is too
            short.
        """
        reason = samples_refusal(samples, samples.dt, max_gap=self.max_gap)
        if reason is not None:
            raise ValueError(reason)
        a, y, z, phi = move_regression(self.model, samples, self.cutoff, self.filter_order,
                                       self.accelerometer)
        # this move's own least-squares fit, for the residual's variance and correlation time
        scale = np.sqrt(np.sum(a * a, axis=0))
        scale[scale == 0.0] = 1.0
        coef, *_ = linalg.lstsq(a / scale, y, lapack_driver='gelsy')
        residual = y - (a / scale) @ coef
        tau = _correlation_time(residual, int(round(4.0 / (self.cutoff * samples.dt))))
        variance = float(residual @ residual) / max(residual.size - 3, 1) * tau
        weight = 1.0 / max(variance, float(np.finfo(float).tiny))
        self.last_change_ratio = math.nan
        if self.estimate is not None and np.all(np.isfinite(self.estimate.values)):
            # how much worse the estimate so far explains this move than the move itself
            misfit = y - a @ np.array(self.estimate.values)
            self.last_change_ratio = float(misfit @ misfit) / max(float(residual @ residual),
                                                                  float(np.finfo(float).tiny))
        if self.last_change_ratio > self.change_ratio:
            # the arm changed (a payload picked or placed, a coupling that moved): moves from
            # before it are a different arm, and mixing them would trade K_r against the payload
            self._s_za[:], self._s_zy[:], self._s_zz[:] = 0.0, 0.0, 0.0
            self._moves = 0
            self._phi_span = (math.inf, -math.inf)
            self.changes += 1
        lam = self.forgetting
        self._s_za = lam * self._s_za + weight * (z.T @ a)
        self._s_zy = lam * self._s_zy + weight * (z.T @ y)
        self._s_zz = lam * lam * self._s_zz + weight * (z.T @ z)
        self._moves += 1
        self._phi_span = (min(self._phi_span[0], float(phi.min())),
                          max(self._phi_span[1], float(phi.max())))
        self.estimate = self._solve()
        return self.estimate

    def _solve(self) -> Estimate:
        d = np.sqrt(np.abs(np.diag(self._s_za)))
        d[d == 0.0] = 1.0
        scaled = self._s_za / np.outer(d, d)
        cond = float(np.linalg.cond(scaled))
        if not cond < 1e14:
            nan = float('nan')
            return Estimate(nan, nan, nan, nan, nan, nan, self._moves, False,
                            f'{self._where()}: no information (the normal equations are '
                            'singular); make a radial move', 1.0)
        inv = linalg.inv(scaled) / np.outer(d, d)            # S_za^-1
        theta = inv @ self._s_zy
        cov = inv @ self._s_zz @ inv.T                       # the IV sandwich
        std = np.sqrt(np.maximum(np.diag(cov), 0.0))
        denom = std[0] * std[2]
        rho = float(np.clip(cov[0, 2] / denom, -1.0, 1.0)) if denom > 0 else 1.0
        separable = abs(rho) < self.max_correlation
        if separable:
            text = (f'{self._where()}: K_r and the payload separated (their correlation '
                    f'{rho:+.4f})')
        else:
            text = (f'{self._where()}: K_r and the payload are not separable (correlation '
                    f'{rho:+.5f}, {self.max_correlation:g} or more): the moves fix only the '
                    'natural frequency sqrt(K_r / M_r); move over a longer range of poses')
        return Estimate(float(theta[0]), float(theta[1]), float(theta[2]), float(std[0]),
                        float(std[1]), float(std[2]), self._moves, separable, text, rho)

    def _where(self) -> str:
        lo, hi = self._phi_span
        r_lo, r_hi = sorted(float(self.model.radial_position(p)) for p in (lo, hi))
        since = (f' since the arm changed ({self.changes} change(s) detected)' if self.changes
                 else '')
        return (f'{self._moves} move(s){since} over r = {r_lo * 1e3:.0f}-{r_hi * 1e3:.0f} mm '
                f'(phi span {math.degrees(hi - lo):.1f} deg)')
