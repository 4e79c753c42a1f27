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
:mod:`frogleg_ros.coriolis_feedforward`), is, for the radial row of Eq. 4:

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
Savitzky-Golay smoothing filter (:func:`scipy.signal.savgol_filter`, one window and order),
and the derivatives are central differences of the smoothed signals (so each derivative is
the derivative of the signal it goes with, and the filter acts on both sides of the equation
alike); differentiating noisy angles without it destroys the fit. When the move has the
blade accelerometer's radial reading a (blade frame), phi'' is taken from it instead,
``a = r''(phi) phi'^2 + r'(phi) phi'' - r theta'^2`` (the blade reference point's radial
acceleration, as :class:`~frogleg_ros.simulated_robot.SimulatedRobot` reports it), smoothed by
the same filter. The first and last half window of a move are left out.

Across moves. Each move's normal equations are weighted by the inverse of its residual
variance times the residual's correlation time (filtered samples are not independent), and
accumulated with a forgetting factor per move (:class:`RadialEstimator`), so the estimate
follows a drift and its covariance is honest: the standard deviations are the square roots of
the diagonal of the inverse information matrix.

Separability. At one pose the radial row is a single mass on a spring: only K_r / M_r and
B_r / M_r are determined, and (K_r, m) can be traded against each other along a line. The
moves separate them only if the ratio of the payload's inertia to the arm's changes along
them, i.e. if they span poses. :attr:`Estimate.separable` says whether they did (the
correlation of the K_r and payload estimates below :data:`MAX_CORRELATION`), and
:attr:`Estimate.excitation` says how well, in words; an estimate from moves that do not
separate them is returned with its (large) standard deviations and ``separable = False``, not
completed by a guess.

Unusable samples (gaps, NaN, a stuck accelerometer) are refused by
:func:`frogleg_ros.estimation_rules.samples_refusal`; :meth:`RadialEstimator.update` raises
its text as a ValueError. SI units: rad, s, N m/rad, N m s/rad, kg; stamps in int64 ns.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from scipy import linalg, signal

from frogleg_ros.estimation_rules import samples_refusal
from frogleg_ros.model import FrogLegModel

__all__ = ['DEFAULT_FORGETTING', 'DEFAULT_WINDOW', 'DEFAULT_POLYORDER', 'MAX_CORRELATION',
           'MoveSamples', 'Estimate', 'RadialEstimator', 'move_regression']

#: Weight of the past per move: 0.9 forgets a move's information in about ten moves.
DEFAULT_FORGETTING = 0.9
#: Savitzky-Golay window [samples at the control period] and polynomial order of the filter
#: every signal passes.
DEFAULT_WINDOW = 41
DEFAULT_POLYORDER = 4
#: K_r and the payload count as separated when their estimates' correlation is below this.
MAX_CORRELATION = 0.99


@dataclass(frozen=True)
class MoveSamples:
    """The samples of one move, as joint_states and blade_imu carry them.

    :ivar t_ns: (N,) int64 sample stamps [ns].
    :ivar motor: (N, 2) commanded motor angles (``motor_1``, ``motor_2``) [rad].
    :ivar retainer: (N, 2) measured outer retainer angles (``retainer_1``, ``retainer_2``)
        [rad].
    :ivar accel_radial: (N,) blade radial acceleration in the blade frame [m/s^2], or None.
    :ivar dt: the control period [s] the samples should be spaced by.
    :raises ValueError: if the shapes or the period do not fit (NaN and gaps are the rules'
        business: :func:`~frogleg_ros.estimation_rules.samples_refusal`).
    """

    t_ns: np.ndarray
    motor: np.ndarray
    retainer: np.ndarray
    accel_radial: np.ndarray | None
    dt: float

    def __post_init__(self) -> None:
        t = np.asarray(self.t_ns)
        if t.ndim != 1 or not np.issubdtype(t.dtype, np.integer):
            raise ValueError(f't_ns must be a 1-D array of integer nanoseconds, got shape '
                             f'{t.shape} of {t.dtype}; convert stamps with sec * 10**9 + nanosec')
        n = t.size
        object.__setattr__(self, 't_ns', t.astype(np.int64))
        for name in ('motor', 'retainer'):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != (n, 2):
                raise ValueError(f'{name} must have shape ({n}, 2) (one row per stamp, joints '
                                 f'{name}_1, {name}_2), got {a.shape}')
            object.__setattr__(self, name, a)
        if self.accel_radial is not None:
            a = np.asarray(self.accel_radial, dtype=float)
            if a.shape != (n,):
                raise ValueError(f'accel_radial must have shape ({n},) (one per stamp) or be '
                                 f'None, got {a.shape}')
            object.__setattr__(self, 'accel_radial', a)
        if not (isinstance(self.dt, (int, float)) and math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f'dt = {self.dt!r} s must be the control period, finite and > 0')

    def __len__(self) -> int:
        return int(self.t_ns.size)

    @classmethod
    def from_measurements(cls, measurements, dt: float, accelerometer: bool = True,
                          t0_ns: int = 0) -> MoveSamples:
        """The samples of a :class:`~frogleg_ros.simulated_robot.Measurements` run.

        :param measurements: what :meth:`SimulatedRobot.run` returned (its ``t`` in s).
        :param accelerometer: keep its radial acceleration.
        :param t0_ns: stamp of t = 0 [ns].
        """
        t_ns = t0_ns + np.round(np.asarray(measurements.t) * 1e9).astype(np.int64)
        return cls(t_ns, measurements.motor, measurements.retainer,
                   measurements.accel_radial if accelerometer else None, dt)


@dataclass(frozen=True)
class Estimate:
    """K_r, B_r and the payload, with standard deviations and how well they were excited.

    :ivar radial_stiffness: K_r [N m/rad]; :ivar radial_damping: B_r [N m s/rad];
    :ivar payload_mass: m [kg] at the blade.
    :ivar stiffness_std, damping_std, payload_std: their standard deviations (same units).
    :ivar moves: how many moves contributed (before forgetting).
    :ivar separable: whether the moves so far separate K_r from the payload.
    :ivar excitation: how well they were excited, in words (for a log line or a diagnostic).
    :ivar correlation: correlation of the K_r and payload estimates (1: not separable).
    """

    radial_stiffness: float
    radial_damping: float
    payload_mass: float
    stiffness_std: float
    damping_std: float
    payload_std: float
    moves: int
    separable: bool
    excitation: str
    correlation: float = float('nan')

    @property
    def values(self) -> tuple[float, float, float]:
        """(K_r, B_r, payload)."""
        return self.radial_stiffness, self.radial_damping, self.payload_mass

    @property
    def stds(self) -> tuple[float, float, float]:
        """Their standard deviations."""
        return self.stiffness_std, self.damping_std, self.payload_std


def _payload_free(model: FrogLegModel) -> tuple[FrogLegModel, FrogLegModel]:
    """The arm without payload (M0) and with 1 kg (M0 + P), same offsets and inertia."""
    d = model.description
    return (FrogLegModel(d.replace(payload_mass=0.0, payload_inertia=0.0)),
            FrogLegModel(d.replace(payload_mass=1.0, payload_inertia=0.0)))


def move_regression(model: FrogLegModel, samples: MoveSamples, window: int = DEFAULT_WINDOW,
                    polyorder: int = DEFAULT_POLYORDER, accelerometer: bool = True,
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One move's least-squares rows: ``A @ (K_r, B_r, m) ~ y`` (the module docstring).

    :param model: the arm (its payload, if any, is ignored: M0 is the arm without it).
    :param samples: the move (checked by the caller).
    :param window, polyorder: the Savitzky-Golay filter of every signal.
    :param accelerometer: take phi'' from ``accel_radial`` when the move has it.
    :returns: (A (n, 3), y (n,), phi (n,)): the interior rows and their half angles.
    :raises ValueError: if the move is shorter than two filter windows.
    """
    n = len(samples)
    if n < 200:
        raise ValueError(f'a move of {n} samples is too short to filter: give at least '
                         f'{2 * window} samples (two Savitzky-Golay windows)')
    dt = float(samples.dt)

    def smooth(x: np.ndarray, deriv: int = 0) -> np.ndarray:
        y = signal.savgol_filter(x, window, polyorder, mode='interp')
        for _ in range(deriv):
            y = np.gradient(y, dt, edge_order=2)
        return y

    phi_d = 0.5 * (samples.motor[:, 0] - samples.motor[:, 1])          # Eq. 3
    phi_m = 0.5 * (samples.retainer[:, 0] - samples.retainer[:, 1])
    theta_m = 0.5 * (samples.retainer[:, 0] + samples.retainer[:, 1])
    phi, phi_v = smooth(phi_m), smooth(phi_m, 1)
    theta_v, theta_a = smooth(theta_m, 1), smooth(theta_m, 2)
    e, e_v = smooth(phi_d) - phi, smooth(phi_d, 1) - phi_v
    if accelerometer and samples.accel_radial is not None:
        # a = r''(phi) phi'^2 + r'(phi) phi'' - r theta'^2 (blade frame, radial)
        acc = smooth(samples.accel_radial)
        phi_a = (acc - model.radial_hessian(phi) * phi_v ** 2
                 + model.radial_position(phi) * theta_v ** 2) / model.radial_jacobian(phi)
    else:
        phi_a = smooth(phi_m, 2)
    bare, per_kg = _payload_free(model)
    m0 = bare.bar_inertia_terms(phi)
    m1 = per_kg.bar_inertia_terms(phi)

    def radial_row(terms) -> np.ndarray:
        m_r, _, m_rt, dm_r, dm_t, _ = terms
        return (m_r * phi_a + m_rt * theta_a + 0.5 * dm_r * phi_v ** 2
                - 0.5 * dm_t * theta_v ** 2)

    h0 = radial_row(m0)
    g = radial_row(m1) - h0
    edge = window
    keep = slice(edge, n - edge)
    a = np.column_stack([e, e_v, -g])[keep]
    return a, h0[keep], phi[keep]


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
    """Recursive least squares of (K_r, B_r, payload) over moves, with forgetting.

    :param model: the controller's model without payload (its description's payload mass is
        ignored; M0 is the arm without it). Its K_r, B_r are not used: the estimate is the
        data's alone.
    :param forgetting: weight of the past per move, in (0, 1]; 1 never forgets.
    :param window, polyorder: the Savitzky-Golay filter (:func:`move_regression`).
    :param accelerometer: take phi'' from the blade accelerometer when a move has it.
    :param max_correlation: K_r and the payload count as separated below this correlation.
    :param max_gap: a stamp step above this many periods is a gap (the rules).
    :raises ValueError: on a forgetting factor or filter outside its range.
    """

    def __init__(self, model: FrogLegModel, *, forgetting: float = DEFAULT_FORGETTING,
                 window: int = DEFAULT_WINDOW, polyorder: int = DEFAULT_POLYORDER,
                 accelerometer: bool = True, max_correlation: float = MAX_CORRELATION,
                 max_gap: float = 1.5) -> None:
        if not (math.isfinite(forgetting) and 0.0 < forgetting <= 1.0):
            raise ValueError(f'forgetting = {forgetting!r} must be in (0, 1] (1: never '
                             'forget, 0.9: about ten moves of memory)')
        if not (int(window) == window and window % 2 == 1 and polyorder + 2 <= window):
            raise ValueError(f'window = {window!r} must be an odd number of samples above '
                             f'polyorder + 1 = {polyorder + 1}')
        if not 2 <= polyorder <= 6:
            raise ValueError(f'polyorder = {polyorder!r} must be in [2, 6] (second '
                             'derivatives need at least 2)')
        self.model = model
        self.forgetting = float(forgetting)
        self.window = int(window)
        self.polyorder = int(polyorder)
        self.accelerometer = bool(accelerometer)
        self.max_correlation = float(max_correlation)
        self.max_gap = float(max_gap)
        self.reset()

    def reset(self) -> None:
        """Forget every move."""
        self._info = np.zeros((3, 3))
        self._rhs = np.zeros(3)
        self._moves = 0
        self._phi_span = (math.inf, -math.inf)
        self.estimate: Estimate | None = None

    def update(self, samples: MoveSamples) -> Estimate:
        """Add one move and return the estimate from every move so far.

        :raises ValueError: with the rules' reason if the samples are unusable
            (:func:`~frogleg_ros.estimation_rules.samples_refusal`) or the move is too short.
        """
        reason = samples_refusal(samples, samples.dt, max_gap=self.max_gap)
        if reason is not None:
            raise ValueError(reason)
        a, y, phi = move_regression(self.model, samples, self.window, self.polyorder,
                                    self.accelerometer)
        # this move's own fit, for the residual's variance and correlation time
        scale = np.sqrt(np.sum(a * a, axis=0))
        scale[scale == 0.0] = 1.0
        coef, *_ = linalg.lstsq(a / scale, y, lapack_driver='gelsy')
        residual = y - (a / scale) @ coef
        dof = max(residual.size - 3, 1)
        tau = _correlation_time(residual, 4 * self.window)
        variance = float(residual @ residual) / dof * tau
        if not variance > 0.0:
            variance = float(np.finfo(float).tiny)
        lam = self.forgetting
        self._info = lam * self._info + (a.T @ a) / variance
        self._rhs = lam * self._rhs + (a.T @ y) / variance
        self._moves += 1
        self._phi_span = (min(self._phi_span[0], float(phi.min())),
                          max(self._phi_span[1], float(phi.max())))
        self.estimate = self._solve()
        return self.estimate

    def _solve(self) -> Estimate:
        d = np.sqrt(np.diag(self._info))
        d[d == 0.0] = 1.0
        scaled = self._info / np.outer(d, d)
        cov = linalg.pinvh(scaled) / np.outer(d, d)      # the inverse information
        theta = cov @ self._rhs
        std = np.sqrt(np.maximum(np.diag(cov), 0.0))
        denom = std[0] * std[2]
        rho = float(cov[0, 2] / denom) if denom > 0 else 1.0
        separable = bool(abs(rho) < self.max_correlation
                         and np.linalg.cond(scaled) < 1e12)
        span = np.degrees(self._phi_span[1] - self._phi_span[0])
        r_lo, r_hi = sorted(float(self.model.radial_position(p)) for p in self._phi_span)
        where = (f'{self._moves} move(s) over r = {r_lo * 1e3:.0f}-{r_hi * 1e3:.0f} mm '
                 f'(phi span {span:.1f} deg)')
        if separable:
            text = (f'{where}: K_r and the payload separated (their correlation '
                    f'{rho:+.3f})')
        else:
            text = (f'{where}: K_r and the payload are NOT separable (correlation '
                    f'{rho:+.4f}): the moves fix only the natural frequency '
                    'sqrt(K_r / M_r); move over a longer range of poses')
        return Estimate(float(theta[0]), float(theta[1]), float(theta[2]),
                        float(std[0]), float(std[1]), float(std[2]), self._moves, separable,
                        text, rho)
