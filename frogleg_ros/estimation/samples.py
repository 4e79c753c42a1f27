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

"""What an estimation of K_r, B_r and the payload reads and gives, pure numpy: the samples of
one move (:class:`MoveSamples`) and the estimate (:class:`Estimate`).

:mod:`frogleg_ros.estimation.radial_estimator` makes estimates from samples;
:mod:`frogleg_ros.estimation.estimation_rules` judges both.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

__all__ = ['Estimate', 'MoveSamples']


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
        business: :func:`~frogleg_ros.estimation.estimation_rules.samples_refusal`).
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
        """The samples of a :class:`~frogleg_ros.execution.simulated_robot.Measurements` run.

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
