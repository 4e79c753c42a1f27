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
* ``lti`` at a pose: the same with M_r and M_theta fixed at that pose (the paper's baselines).
* ``none``: the reference itself.

A direction whose reference is constant is passed through unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from frogleg_ros.fbs import fbs, FBSResult, FBSSettings
from frogleg_ros.model import FrogLegModel

__all__ = ['ControllerSpec', 'Compensator', 'motor_angles', 'blade_coordinates']


@dataclass(frozen=True)
class ControllerSpec:
    """Which feedforward controller: ``kind`` in ('ltv', 'lti', 'none'); ``lti_pose`` [m]."""

    kind: str = 'ltv'
    lti_pose: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ('ltv', 'lti', 'none'):
            raise ValueError(f"controller {self.kind!r} is unknown; use 'ltv', 'lti' (with a "
                             "pose) or 'none'")
        if self.kind == 'lti':
            if self.lti_pose is None or not math.isfinite(self.lti_pose):
                raise ValueError('an lti controller needs lti_pose, the blade position [m] '
                                 'whose dynamics it uses (e.g. lti:0.40)')
        elif self.lti_pose is not None:
            object.__setattr__(self, 'lti_pose', None)

    @classmethod
    def parse(cls, text: str) -> ControllerSpec:
        """``ltv``, ``none``, ``lti:0.40`` (metres) or ``lti400`` (millimetres)."""
        t = text.strip().lower()
        if t in ('ltv', 'none'):
            return cls(t)
        if t.startswith('lti'):
            rest = t[3:].lstrip(':@=_ ')
            try:
                value = float(rest)
            except ValueError:
                raise ValueError(f'controller {text!r}: give the LTI pose as lti:0.40 (m) or '
                                 'lti400 (mm)') from None
            return cls('lti', value / 1000.0 if value > 5 else value)
        raise ValueError(f"controller {text!r} is unknown; use ltv, none or lti:<pose in m>")

    @property
    def key(self) -> str:
        """Short name: ``ltv``, ``lti220``, ``none``."""
        return f'lti{self.lti_pose * 1e3:.0f}' if self.kind == 'lti' else self.kind

    @property
    def label(self) -> str:
        """Name as in the paper's Table 2."""
        if self.kind == 'ltv':
            return 'LTV FBS'
        if self.kind == 'lti':
            return f'LTI FBS ({self.lti_pose * 1e3:.0f} mm)'
        return 'uncompensated'


def motor_angles(phi, theta) -> np.ndarray:
    """Eq. 3 inverted: (motor_1, motor_2) = (theta + phi, theta - phi), shape (N, 2)."""
    phi, theta = np.broadcast_arrays(np.asarray(phi, float), np.asarray(theta, float))
    return np.stack([theta + phi, theta - phi], axis=-1)


def blade_coordinates(q) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 3: (phi, theta) = ((q1 - q2)/2, (q1 + q2)/2) from (..., 2) angles."""
    q = np.asarray(q, dtype=float)
    return 0.5 * (q[..., 0] - q[..., 1]), 0.5 * (q[..., 0] + q[..., 1])


class Compensator:
    """Blade reference (r, theta) -> precompensated motor angles.

    :param model: the controller's model (geometry, M_r(r), identified K_r and B_r).
    :param spec: the controller.
    :param settings: B-spline and solver settings.
    :param dt: control period [s].
    """

    def __init__(self, model: FrogLegModel, spec: ControllerSpec | str = 'ltv',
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
        tol = 1e-9
        if r.min() < d.r_min - tol or r.max() > d.r_max + tol:
            raise ValueError(f'reference r in [{r.min():.4f}, {r.max():.4f}] m leaves the '
                             f'workspace [{d.r_min:g}, {d.r_max:g}] m')
        phi_d = np.asarray(self.model.half_angle(r))
        if self.spec.kind == 'ltv':
            pose = r                         # M_r at q_r,d, every step (Eq. 9)
        else:
            pose = self.spec.lti_pose if self.spec.kind == 'lti' else float(r[0])

        def channel(desired: np.ndarray, inertia) -> FBSResult | np.ndarray:
            if self.spec.kind == 'none' or np.ptp(desired) == 0.0:
                return desired
            return fbs(desired, inertia(pose), self.model.radial_stiffness,
                       self.model.radial_damping, self.dt, self.settings)

        return (channel(phi_d, self.model.effective_inertia),
                channel(theta, self.model.theta_inertia))

    def command(self, r, theta) -> np.ndarray:
        """Motor angles (N, 2) [rad] for a blade reference sampled every ``dt``.

        :param r: (N,) radial position [m], starting and ending at rest.
        :param theta: (N,) direction [rad] (or a scalar).
        :raises ValueError: if r leaves the workspace or a sample is not finite.
        """
        phi_c, theta_c = (c.command if isinstance(c, FBSResult) else c
                          for c in self.channels(r, theta))
        return motor_angles(phi_c, theta_c)
