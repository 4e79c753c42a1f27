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

"""The rules an estimate of K_r, B_r and the payload must pass before it is used, pure numpy.

:mod:`frogleg_ros.estimation.radial_estimator` fits the radial row of Eqs. 4-5 to ordinary moves;
these rules decide what it may be fed and what of it may replace the model in use (as
:mod:`frogleg_ros.execution.execution_rules` does for motor commands). Each returns None or the
reason, a sentence for the log or the node's status:

* :func:`samples_refusal`: a move with too few samples, stamps that go backwards or leave a
  gap, NaN or infinite angles or accelerations, or a stuck accelerometer (constant readings)
  is not fitted;
* :func:`estimate_refusal`: an estimate whose moves do not separate K_r from the payload, that
  leaves the robot's ranges, that steps further than a bound from the value in use (a sensor
  fault looks like a huge change), or whose standard deviation is above a bound is not used
  (checked in that order, so a fault is named by its step rather than by its scatter);
* :class:`PayloadWatch`: when the estimated payload departs from the declared payload_mass by
  more than a bound for two moves in a row, says so and by how much (the estimator node
  publishes it as an ERROR).

The bounds are :class:`EstimationBounds`. SI units: N m/rad, N m s/rad, kg, s; stamps in
int64 ns.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from frogleg_ros.core.defaults import (MAX_DAMPING_STD, MAX_DAMPING_STEP, MAX_PAYLOAD_STD,
                                       MAX_PAYLOAD_STEP, MAX_STIFFNESS_STD, MAX_STIFFNESS_STEP,
                                       PAYLOAD_DEPARTURE)
from frogleg_ros.estimation.samples import Estimate, MoveSamples

__all__ = ['EstimationBounds', 'MIN_SAMPLES', 'STUCK_ACCELERATION', 'PayloadWatch',
           'estimate_refusal', 'samples_refusal', 'values_to_apply']

#: A move needs this many samples to be fitted (0.2 s at 1 kHz: two filter windows and more).
MIN_SAMPLES = 200
#: Accelerometer readings whose spread is below this [m/s^2] are a stuck sensor: even the
#: ADXL345's quantisation (0.04 m/s^2 at +-2 g) and a moving blade give more.
STUCK_ACCELERATION = 1e-9


@dataclass(frozen=True)
class EstimationBounds:
    """What an estimate must satisfy to be used (:func:`estimate_refusal`, :class:`PayloadWatch`).

    :ivar max_relative_std: largest std / value of (K_r, B_r) accepted.
    :ivar max_payload_std: largest payload std accepted [kg].
    :ivar max_relative_step: largest |new - in use| / in use of (K_r, B_r) per update.
    :ivar max_payload_step: largest |new - in use| of the payload per update [kg].
    :ivar stiffness_range: (low, high) K_r the robot can have [N m/rad].
    :ivar damping_range: (low, high) B_r [N m s/rad].
    :ivar payload_range: (low, high) payload [kg].
    :ivar payload_departure: |estimate - declared payload_mass| above this is a departure [kg].
    :raises ValueError: if a bound is not positive or a range is empty.
    """

    max_relative_std: tuple[float, float] = (MAX_STIFFNESS_STD, MAX_DAMPING_STD)
    max_payload_std: float = MAX_PAYLOAD_STD
    max_relative_step: tuple[float, float] = (MAX_STIFFNESS_STEP, MAX_DAMPING_STEP)
    max_payload_step: float = MAX_PAYLOAD_STEP
    stiffness_range: tuple[float, float] = (50.0, 400.0)
    damping_range: tuple[float, float] = (0.0, 10.0)
    payload_range: tuple[float, float] = (-0.02, 2.0)
    payload_departure: float = PAYLOAD_DEPARTURE

    def __post_init__(self) -> None:
        for name in ('max_relative_std', 'max_relative_step'):
            v = getattr(self, name)
            if len(v) != 2 or not all(math.isfinite(x) and x > 0 for x in v):
                raise ValueError(f'{name} = {v!r} must be two finite values > 0 (K_r, B_r)')
        for name in ('max_payload_std', 'max_payload_step', 'payload_departure'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f'{name} = {v!r} kg must be finite and > 0')
        for name in ('stiffness_range', 'damping_range', 'payload_range'):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f'{name} = {(lo, hi)!r} must be (low, high) with low < high')


def samples_refusal(samples: MoveSamples, dt: float, max_gap: float = 1.5,
                    min_samples: int = MIN_SAMPLES) -> str | None:
    """Why a move's samples cannot be fitted, or None.

    :param samples: the move.
    :param dt: the control period [s] the stamps should step by.
    :param max_gap: a stamp step of more than this many periods is a gap (missing samples).
    :param min_samples: fewest samples accepted.
    """
    n = len(samples)
    if n < min_samples:
        return (f'move refused: {n} samples, fewer than {min_samples}; record the whole move '
                'and its settling')
    steps = np.diff(samples.t_ns)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        return (f'move refused: stamps do not increase at sample {k + 1} ({int(steps[k])} ns '
                'step); give the samples in stamp order without repeats')
    limit = max_gap * dt * 1e9
    if np.any(steps > limit):
        k = int(np.argmax(steps > limit))
        missing = int(round(steps[k] / (dt * 1e9))) - 1
        return (f'move refused: a gap of {steps[k] * 1e-6:.3f} ms after sample {k} (about '
                f'{missing} missing at the {dt * 1e3:g} ms period); the fit needs every sample')
    for name in ('motor', 'retainer', 'accel_radial'):
        v = getattr(samples, name)
        if v is not None and not np.all(np.isfinite(v)):
            k = int(np.argmax(~np.all(np.isfinite(np.reshape(v, (n, -1))), axis=1)))
            return f'move refused: {name} is not finite (NaN or inf) at sample {k}'
    a = samples.accel_radial
    if a is not None and float(np.ptp(a)) <= STUCK_ACCELERATION:
        return (f'move refused: the accelerometer is stuck (accel_radial constant at '
                f'{float(a[0]):.6g} m/s^2 over {n} samples); check blade_imu')
    if float(np.ptp(samples.motor[:, 0] - samples.motor[:, 1])) == 0.0:
        return 'move refused: the motors made no radial move (phi_d constant); nothing to fit'
    return None


def estimate_refusal(estimate: Estimate, current: tuple[float, float, float],
                     bounds: EstimationBounds | None = None) -> str | None:
    """Why an estimate must not replace the (K_r, B_r, payload) in use, or None.

    :param estimate: the estimator's latest.
    :param current: (K_r [N m/rad], B_r [N m s/rad], payload [kg]) in use.
    :param bounds: the bounds (default :class:`EstimationBounds`).
    """
    b = bounds or EstimationBounds()
    values, stds = estimate.values, estimate.stds
    if not all(math.isfinite(v) for v in (*values, *stds)):
        return 'estimate refused: it is not finite; the moves gave no information'
    if not estimate.separable:
        return f'estimate refused: {estimate.excitation}'
    names = ('K_r', 'B_r')
    units = ('N m/rad', 'N m s/rad')
    for i, rng in enumerate((b.stiffness_range, b.damping_range)):
        if not rng[0] <= values[i] <= rng[1]:
            return (f'estimate refused: {names[i]} = {values[i]:.4g} {units[i]} is outside the '
                    f'robot\'s range [{rng[0]:g}, {rng[1]:g}]; check the sensors and the model')
    if not b.payload_range[0] <= values[2] <= b.payload_range[1]:
        return (f'estimate refused: payload = {values[2]:.4g} kg is outside the robot\'s range '
                f'[{b.payload_range[0]:g}, {b.payload_range[1]:g}] kg; check the sensors and '
                'the model')
    for i in range(2):
        ref = abs(current[i]) if current[i] else 1.0
        step = (values[i] - current[i]) / ref
        if abs(step) > b.max_relative_step[i]:
            return (f'estimate refused: {names[i]} would step from {current[i]:.4g} to '
                    f'{values[i]:.4g} {units[i]} ({step * 100:+.1f} %, more than '
                    f'{b.max_relative_step[i] * 100:g} % per update): a sensor fault looks '
                    'like this; check retainer and motor angles')
    step = values[2] - current[2]
    if abs(step) > b.max_payload_step:
        return (f'estimate refused: the payload would step from {current[2]:.4g} to '
                f'{values[2]:.4g} kg ({step * 1e3:+.0f} g, more than '
                f'{b.max_payload_step * 1e3:g} g per update): a sensor fault looks like this; '
                'check blade_imu and the retainer angles')
    for i in range(2):
        rel = stds[i] / abs(values[i]) if values[i] else math.inf
        if rel > b.max_relative_std[i]:
            return (f'estimate refused: {names[i]} = {values[i]:.4g} {units[i]} has a std of '
                    f'{rel * 100:.2f} %, above {b.max_relative_std[i] * 100:g} %; more moves '
                    'over a longer range are needed, or the moves do not fit the model (a sensor '
                    'fault)')
    if stds[2] > b.max_payload_std:
        return (f'estimate refused: payload = {values[2] * 1e3:.1f} g has a std of '
                f'{stds[2] * 1e3:.1f} g, above {b.max_payload_std * 1e3:g} g; more moves over '
                'a longer range are needed, or the moves do not fit the model (a sensor fault)')
    return None


class PayloadWatch:
    """Says when the estimated payload departs from the declared one two moves in a row.

    :param bounds: ``payload_departure`` is the bound [kg].
    """

    def __init__(self, bounds: EstimationBounds | None = None) -> None:
        self.bounds = bounds or EstimationBounds()
        self._departures = 0

    def reset(self) -> None:
        """Forget past departures (e.g. after the declared payload changed)."""
        self._departures = 0

    def update(self, estimate: Estimate, declared_payload: float) -> str | None:
        """One more move's estimate; returns the text after the second departure in a row.

        An estimate that does not separate K_r from the payload says nothing about the
        payload, so it neither counts as a departure nor breaks a run of them.

        :param estimate: the estimator's latest.
        :param declared_payload: robot.payload_mass in use [kg].
        """
        if not estimate.separable or not math.isfinite(estimate.payload_mass):
            return None
        diff = estimate.payload_mass - declared_payload
        if abs(diff) <= self.bounds.payload_departure:
            self._departures = 0
            return None
        self._departures += 1
        if self._departures < 2:
            return None
        return (f'payload departs from the declared payload_mass = {declared_payload:g} kg: '
                f'estimated {estimate.payload_mass:.4f} +- {estimate.payload_std:.4f} kg '
                f'({diff * 1e3:+.0f} g) for {self._departures} moves in a row (bound '
                f'{self.bounds.payload_departure * 1e3:g} g); declare the payload that is on '
                'the blade or check for a wafer left on it')


def values_to_apply(estimate: Estimate, declared_payload: float, bounds: EstimationBounds
                    ) -> dict[str, float]:
    """What of an estimate the rules let through to be set: K_r and B_r always; the payload
    only while it stays within ``payload_departure`` of the declared one (a departure is the
    operator's to declare, :class:`PayloadWatch` reports it), and never below 0 kg.

    :returns: ``{'radial_stiffness': ..., 'radial_damping': ..., ['payload_mass': ...]}``.
    """
    values = {'radial_stiffness': estimate.radial_stiffness,
              'radial_damping': estimate.radial_damping}
    if abs(estimate.payload_mass - declared_payload) <= bounds.payload_departure:
        values['payload_mass'] = max(0.0, estimate.payload_mass)
    return values
