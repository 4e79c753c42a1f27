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

"""LTV FBS that knows the velocity terms (controller ``ltv_coriolis``, beyond the paper).

Pure numpy.

The paper drops the Coriolis and centrifugal terms from Eq. 1. They are small for vibration but
not for a micrometre residual: on the simulated robot, which has them, they are most of LTV
FBS's residual. Along the desired trajectory they are a known input, so Eq. 8 can account for
their forced response.

Derivation. The model depends on phi = q_r only. In q_bar = (phi, theta) (Eq. 3) the kinetic
energy is ``T = q_bar_dot^T M_c(phi) q_bar_dot / 2`` with ``M_c = T^-T M T^-1``, and
``M_bar = T M T^-1 = T T^T M_c = M_c / 2`` (T T^T = I/2); the couplings' generalised forces
are ``T^-T tau = 2 K_bar (q_bar_d - q_bar) + 2 B_bar (...)``. Lagrange's equations,
``d/dt dT/dq_bar_dot - dT/dq_bar = Q``, divided by 2, give with primes for d/dphi and
``M_bar = [[M_r, M_rt], [M_rt, M_t]]``:

    r:      M_r phi'' + M_rt theta'' + 1/2 M_r' phi_dot^2 - 1/2 M_t' theta_dot^2 = Q_r
    theta:  M_t theta'' + M_rt phi'' + M_rt' phi_dot^2 + M_t' phi_dot theta_dot  = Q_theta

(the ``M_rt' phi_dot theta_dot`` terms of the r equation cancel). Eq. 5 is the r equation
without the terms beyond ``M_r phi''``. Moving them to the right-hand side as a force
``-f_r`` with

    f_r = 1/2 M_r' phi_dot^2 - 1/2 M_t' theta_dot^2 + M_rt theta''
    f_t = M_t' phi_dot theta_dot + M_rt' phi_dot^2 + M_rt phi''

and evaluating them along the desired trajectory (phi_d, theta_d), the approximation Eq. 9
already makes for M_r, each channel is the LTV system of Eq. 5 with one more, known input:

    M_r(q_r,d) q_r'' + B_r q_r' + K_r q_r = B_r q_c' + K_r q_c - f_r(t).

By superposition its output is ``G[q_c] + w`` with ``w = -H[f_r]``, H = 1/(M_r s^2 + B_r s +
K_r) the force response (:func:`frogleg_ros.compensation.fbs.forced_response`, discretised like Eq.
10). So Eq. 8 becomes ``gamma* = argmin || (q_r,d - w) - Psi~ gamma ||``: the same least squares
with the known forced response subtracted from the target
(:func:`frogleg_ros.compensation.fbs.fbs`'s ``known_response``). Psi~ is unchanged, so the cost
over ``ltv`` is one more banded filter pass and the inertia derivatives.

What it means for the two kinds of move:

* an r move (theta constant): ``f_r = 1/2 M_r' phi_dot^2``, the term the paper's Eq. 5 drops;
  ``f_t = M_rt' phi_dot^2 + M_rt phi''`` is zero for the symmetric arm (M_rt = 0) and non-zero
  only with a payload off the blade's axis;
* a theta move (r constant): ``f_r = -1/2 M_t' theta_dot^2`` is the centrifugal pull on the
  blade (M_t grows with r and r falls with phi, so M_t' < 0 and the force extends the arm);
  ltv_coriolis then commands the r channel too, although its reference is constant, and
  ``f_t = 0``.

The desired velocities and accelerations come from the samples by second-order central
differences (:func:`numpy.gradient`). A channel whose forced response is below
:data:`NEGLIGIBLE_RESPONSE` everywhere is treated as having none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frogleg_ros.compensation.fbs import fbs, FBSResult, FBSSettings, forced_response
from frogleg_ros.core.model import FrogLegModel

__all__ = ['NEGLIGIBLE_RESPONSE', 'VelocityFeedforward', 'velocity_feedforward',
           'coriolis_channels']

#: A forced response smaller than this everywhere [rad] (1e-13 m at the blade) is rounding.
NEGLIGIBLE_RESPONSE = 1e-12


@dataclass(frozen=True)
class VelocityFeedforward:
    """The velocity terms along a desired trajectory and their forced responses.

    :ivar m_r, m_t: (N,) M_r and M_theta at the desired pose [kg m^2].
    :ivar f_r, f_t: (N,) the forces of the module docstring [N m].
    :ivar w_r, w_t: (N,) their forced responses ``-H[f]`` from rest [rad].
    """

    m_r: np.ndarray
    m_t: np.ndarray
    f_r: np.ndarray
    f_t: np.ndarray
    w_r: np.ndarray
    w_t: np.ndarray


def velocity_feedforward(model: FrogLegModel, phi_d, theta_d, dt: float) -> VelocityFeedforward:
    """The velocity forces along (phi_d, theta_d) and each channel's forced response.

    :param model: the controller's model (M_bar(phi), K_r, B_r).
    :param phi_d: (N,) desired q_r [rad] sampled every ``dt``.
    :param theta_d: (N,) desired theta [rad] (or a scalar).
    :param dt: sample period [s].
    :returns: a :class:`VelocityFeedforward`.
    :raises ValueError: if there are fewer than 3 samples or a sample is not finite.
    """
    phi = np.asarray(phi_d, dtype=float)
    theta = np.broadcast_to(np.asarray(theta_d, dtype=float), phi.shape)
    if phi.ndim != 1 or phi.size < 3:
        raise ValueError(f'desired trajectory must be 1-D with >= 3 samples, got shape '
                         f'{phi.shape}')
    if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(theta))):
        raise ValueError('desired trajectory has non-finite samples; nothing was commanded')
    m_r, m_t, m_rt, dm_r, dm_t, dm_rt = model.bar_inertia_terms(phi)
    phi_v = np.gradient(phi, dt, edge_order=2)
    theta_v = np.gradient(theta, dt, edge_order=2)
    phi_a = np.gradient(phi_v, dt, edge_order=2)
    theta_a = np.gradient(theta_v, dt, edge_order=2)
    f_r = 0.5 * dm_r * phi_v ** 2 - 0.5 * dm_t * theta_v ** 2 + m_rt * theta_a
    f_t = dm_t * phi_v * theta_v + dm_rt * phi_v ** 2 + m_rt * phi_a
    k, b = model.radial_stiffness, model.radial_damping
    w_r = -forced_response(f_r, m_r, k, b, dt)
    w_t = -forced_response(f_t, m_t, k, b, dt)
    return VelocityFeedforward(m_r, m_t, f_r, f_t, w_r, w_t)


def coriolis_channels(model: FrogLegModel, phi_d, theta_d, dt: float,
                      settings: FBSSettings | None = None
                      ) -> tuple[FBSResult | np.ndarray, FBSResult | np.ndarray]:
    """Both channels of ``ltv_coriolis``: LTV FBS (M at the desired pose every step, Eq. 9)
    fitted to the desired trajectory minus the velocity terms' forced response.

    :param model: the controller's model; :param phi_d, theta_d: (N,) desired q_r, theta.
    :param dt: sample period [s]; :param settings: B-spline and solver settings.
    :returns: (r channel, theta channel): an :class:`~frogleg_ros.compensation.fbs.FBSResult`, or
    the
        desired samples for a channel that neither moves nor feels a velocity force.
    """
    phi = np.asarray(phi_d, dtype=float)
    theta = np.broadcast_to(np.asarray(theta_d, dtype=float), phi.shape).copy()
    v = velocity_feedforward(model, phi, theta, dt)
    k, b = model.radial_stiffness, model.radial_damping

    def channel(desired, inertia, known):
        forced = np.max(np.abs(known)) >= NEGLIGIBLE_RESPONSE
        if np.ptp(desired) == 0.0 and not forced:
            return desired
        return fbs(desired, inertia, k, b, dt, settings, known if forced else None)

    return channel(phi, v.m_r, v.w_r), channel(theta, v.m_t, v.w_t)
