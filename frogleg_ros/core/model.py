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

"""The pose-dependent model of the frog-legged robot (paper Section 2), pure numpy.

Coordinates. ``q = (q1, q2)`` are the angles of the two outer magnet retainers; links 1 and 3
(the upper arms) rotate with them. The transformation of Eq. 3 is
``q_bar = T q`` with ``T = [[1/2, -1/2], [1/2, 1/2]]``, so ``q_r = phi = (q1 - q2)/2`` (half the
angle between the upper arms, which sets the radial position) and ``q_theta = theta =
(q1 + q2)/2`` (the direction of the blade).

Geometry, in the blade frame (x along theta, origin at the base centre O): elbows at
``a (cos phi, +-sin phi)``; forearms of length b from the elbows to wrist pivots at
``(r_w, +-c)``, so ``r_w = a cos phi + sqrt(b^2 - (a sin phi - c)^2)``; the blade reference
point (its centre of mass and the point whose radial position r the paper quotes) at
``(r_w + d, 0)``. The rigid-body model is invariant under rotation about O, so everything
depends on phi only.

Every function takes scalars or arrays (broadcast) and works in SI units.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path

import numpy as np

from frogleg_ros.core.robot_description import RobotDescription

__all__ = ['FrogLegModel', 'T', 'T_INV', 'LINK_NAMES', 'blade_coordinates', 'motor_angles',
           'payload_model']

#: Eq. 3: q_bar = T q.
T = np.array([[0.5, -0.5], [0.5, 0.5]])
T_INV = np.linalg.inv(T)


def motor_angles(phi, theta) -> np.ndarray:
    """Eq. 3 inverted: (motor_1, motor_2) = (theta + phi, theta - phi), shape (N, 2)."""
    phi, theta = np.broadcast_arrays(np.asarray(phi, float), np.asarray(theta, float))
    return np.stack([theta + phi, theta - phi], axis=-1)


def blade_coordinates(q) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 3: (phi, theta) = ((q1 - q2)/2, (q1 + q2)/2) from (..., 2) angles."""
    q = np.asarray(q, dtype=float)
    return 0.5 * (q[..., 0] - q[..., 1]), 0.5 * (q[..., 0] + q[..., 1])


#: Bodies of Eq. 2 in order; a payload, when present, is a sixth body fixed to the blade.
LINK_NAMES = ('upper_arm_1', 'forearm_1', 'upper_arm_2', 'forearm_2', 'blade')

_COMPLEX_STEP = 1e-30


@dataclass(frozen=True)
class _Kin:
    """Positions and phi-derivatives of the body reference points in the blade frame."""

    rw: np.ndarray
    drw: np.ndarray
    d2rw: np.ndarray
    dbeta2: np.ndarray  # d(forearm-1 angle)/d phi; forearm 2 is its mirror image


class FrogLegModel:
    """Kinematics and inertia of the frog-legged robot, and its decoupled radial dynamics.

    :param description: geometry and inertia (Table 1 by default).
    :param radial_stiffness: K_r of Eq. 5 [N m/rad]; defaults to the coupling stiffness
        (for two equal couplings K_bar = T K T^-1 = K, so K_r is the coupling stiffness).
    :param radial_damping: B_r of Eq. 5 [N m s/rad]; defaults to the coupling damping.
    """

    def __init__(self, description: RobotDescription | None = None, *,
                 radial_stiffness: float | None = None,
                 radial_damping: float | None = None) -> None:
        self.description = description if description is not None else RobotDescription()
        d = self.description
        self.radial_stiffness = float(d.coupling_stiffness if radial_stiffness is None
                                      else radial_stiffness)
        self.radial_damping = float(d.coupling_damping if radial_damping is None
                                    else radial_damping)
        if not (math.isfinite(self.radial_stiffness) and self.radial_stiffness > 0):
            raise ValueError(f'radial_stiffness = {radial_stiffness!r} N m/rad must be finite '
                             'and > 0')
        if not (math.isfinite(self.radial_damping) and self.radial_damping >= 0):
            raise ValueError(f'radial_damping = {radial_damping!r} N m s/rad must be finite '
                             'and >= 0')

    @classmethod
    def from_params_file(cls, path: str | Path, identification: str | Path | None = None
                         ) -> FrogLegModel:
        """Load the description from a params file, and K_r, B_r from an identification file.

        :param path: a ROS 2 params file with ``/**: ros__parameters: robot:``.
        :param identification: optional params YAML written by ``identify``
            (``/**: ros__parameters: model: radial_stiffness, radial_damping``).
        """
        desc = RobotDescription.from_params_file(path)
        if identification is None:
            return cls(desc)
        from frogleg_ros.core.robot_description import ConfigError, load_params_file
        ident = load_params_file(identification).get('model')
        if not isinstance(ident, dict) or not {'radial_stiffness', 'radial_damping'} <= set(ident):
            raise ConfigError(f'{identification}: expected /**: ros__parameters: model: '
                              '{radial_stiffness, radial_damping}; run `ros2 run frogleg_ros '
                              'identify` to write it')
        return cls(desc, radial_stiffness=ident['radial_stiffness'],
                   radial_damping=ident['radial_damping'])

    def with_coupling(self, radial_stiffness: float, radial_damping: float) -> FrogLegModel:
        """The same arm with other K_r and B_r (e.g. the identified ones)."""
        return FrogLegModel(self.description, radial_stiffness=radial_stiffness,
                            radial_damping=radial_damping)

    # ------------------------------------------------------------------ kinematics
    def _kin(self, phi):
        """Wrist position r_w(phi) and its derivatives (complex-safe for the complex step)."""
        d = self.description
        a, b, c = d.upper_arm_length, d.forearm_length, d.wrist_half_spacing
        s_phi, c_phi = np.sin(phi), np.cos(phi)
        g = a * s_phi - c            # wrist-to-elbow offset across the blade
        dg, d2g = a * c_phi, -a * s_phi
        s = np.sqrt(b * b - g * g)   # forearm projection along the blade
        ds = -g * dg / s
        d2s = -(dg * dg + g * d2g + ds * ds) / s
        rw = a * c_phi + s
        drw = -a * s_phi + ds
        d2rw = -a * c_phi + d2s
        # forearm-1 angle beta2 = atan2(-g, s); s^2 + g^2 = b^2
        dbeta2 = (g * ds - s * dg) / (b * b)
        return _Kin(rw, drw, d2rw, dbeta2)

    def radial_position(self, phi):
        """Blade reference point's radial position r [m] from the half angle phi [rad]."""
        return self._kin(np.asarray(phi, dtype=float)).rw + self.description.blade_offset

    def half_angle(self, r):
        """Inverse kinematics: the half angle phi [rad] that puts the blade at r [m].

        Closed form: ``2 a (r_w cos phi + c sin phi) = r_w^2 + a^2 + c^2 - b^2``, on the branch
        phi > atan2(c, r_w) (the arm folds as the blade retracts).

        :raises ValueError: if some r is beyond the arm's reach.
        """
        d = self.description
        a, b, c = d.upper_arm_length, d.forearm_length, d.wrist_half_spacing
        rw = np.asarray(r, dtype=float) - d.blade_offset
        big_r = np.hypot(rw, c)
        x = (rw * rw + a * a + c * c - b * b) / (2.0 * a * big_r)
        if np.any(~np.isfinite(x)) or np.any(np.abs(x) > 1.0):
            bad = np.asarray(r, dtype=float)[~(np.abs(x) <= 1.0)]
            raise ValueError(f'r = {bad.ravel()[:3]} m is beyond the arm\'s reach; keep r in '
                             f'[{d.r_min:g}, {d.r_max:g}] m')
        phi = np.arctan2(c, rw) + np.arccos(x)
        return phi if phi.ndim else float(phi)

    def radial_jacobian(self, phi):
        """dr/dphi [m/rad] at phi (negative: opening the arms retracts the blade)."""
        return self._kin(np.asarray(phi, dtype=float)).drw

    def radial_hessian(self, phi):
        """d^2 r/dphi^2 [m/rad^2] at phi."""
        return self._kin(np.asarray(phi, dtype=float)).d2rw

    # ------------------------------------------------------------------ Jacobians, Eq. 2
    def _bodies(self, phi):
        """Blade-frame reference points P, dP/dphi, and dbeta/dphi of every body, and inertia.

        :returns: list of (px, py, dpx, dpy, dbeta, mass, inertia).
        """
        d = self.description
        a, c = d.upper_arm_length, d.wrist_half_spacing
        k = self._kin(phi)
        zero = 0.0 * k.rw
        s_phi, c_phi = np.sin(phi), np.cos(phi)
        # forearm midpoints: half-way between elbow (a cos, +-a sin) and wrist (r_w, +-c)
        fx, fy = 0.5 * (a * c_phi + k.rw), 0.5 * (a * s_phi + c)
        dfx, dfy = 0.5 * (-a * s_phi + k.drw), 0.5 * a * c_phi
        bx = k.rw + d.blade_offset
        bodies = [
            (zero, zero, zero, zero, 1.0 + zero, d.upper_arm_mass, d.upper_arm_inertia),
            (fx, fy, dfx, dfy, k.dbeta2, d.forearm_mass, d.forearm_inertia),
            (zero, zero, zero, zero, -1.0 + zero, d.upper_arm_mass, d.upper_arm_inertia),
            (fx, -fy, dfx, -dfy, -k.dbeta2, d.forearm_mass, d.forearm_inertia),
            (bx, zero, k.drw, zero, zero, d.blade_mass, d.blade_inertia),
        ]
        if d.payload_mass > 0 or d.payload_inertia > 0:
            bodies.append((bx + d.payload_offset_x, zero + d.payload_offset_y, k.drw, zero,
                           zero, d.payload_mass, d.payload_inertia))
        return bodies

    @staticmethod
    def _jbar(px, py, dpx, dpy, dbeta):
        """Blade-frame Jacobian of one body w.r.t. (phi, theta): rows x, y, angle."""
        one = 1.0 + 0.0 * px
        return np.stack([np.stack([dpx, -py], -1), np.stack([dpy, px], -1),
                         np.stack([dbeta, one], -1)], -2)

    def link_jacobians(self, q1, q2):
        """Each body's Jacobian about its reference point, in the base frame, w.r.t. q.

        :returns: array (..., n_bodies, 3, 2): rows x, y [m/rad] and angle [rad/rad].
        """
        q1, q2 = np.broadcast_arrays(np.asarray(q1, float), np.asarray(q2, float))
        phi, theta = 0.5 * (q1 - q2), 0.5 * (q1 + q2)
        ct, st = np.cos(theta), np.sin(theta)
        rot = np.zeros(phi.shape + (3, 3))
        rot[..., 0, 0], rot[..., 0, 1], rot[..., 1, 0], rot[..., 1, 1] = ct, -st, st, ct
        rot[..., 2, 2] = 1.0
        out = []
        for px, py, dpx, dpy, dbeta, _, _ in self._bodies(phi):
            out.append(rot @ self._jbar(px, py, dpx, dpy, dbeta) @ T)
        return np.stack(out, -3)

    def _inertia_bar_congruent(self, phi):
        """Kinetic-energy matrix in (phi, theta): sum_i Jbar_i^T diag(m, m, I) Jbar_i."""
        total = 0.0
        for px, py, dpx, dpy, dbeta, m, inertia in self._bodies(phi):
            j = self._jbar(px, py, dpx, dpy, dbeta)
            w = np.array([m, m, inertia])
            total = total + np.einsum('...ki,k,...kj->...ij', j, w, j)
        return total

    def inertia_matrix_phi(self, phi):
        """M(q) of Eq. 2 as a function of phi alone (it does not depend on theta).

        :returns: array (..., 2, 2) [kg m^2].
        """
        return T.T @ self._inertia_bar_congruent(phi) @ T

    def inertia_matrix(self, q1, q2):
        """Eq. 2: M(q) = sum_i J_i^T diag(m_i, m_i, I_i) J_i, in retainer coordinates q.

        :returns: 2x2 (or (..., 2, 2)) symmetric positive definite [kg m^2].
        """
        phi = 0.5 * (np.asarray(q1, float) - np.asarray(q2, float))
        return self.inertia_matrix_phi(phi)

    def inertia_matrix_derivative(self, phi):
        """dM/dphi [kg m^2/rad] by the complex step (exact to rounding)."""
        phi = np.asarray(phi, dtype=float)
        h = _COMPLEX_STEP
        return np.imag(self.inertia_matrix_phi(phi + 1j * h)) / h

    def transformed_inertia(self, phi):
        """Eq. 4: M_bar = T M T^-1 (diagonally dominant for this symmetric arm)."""
        return T @ self.inertia_matrix_phi(np.asarray(phi, float)) @ T_INV

    @staticmethod
    def transformed_coupling(k1: float, k2: float):
        """Eq. 4: K_bar = T diag(k1, k2) T^-1 (the same for B_bar)."""
        return T @ np.diag([k1, k2]) @ T_INV

    # ------------------------------------------------------------------ decoupled dynamics
    def _bar_diagonal(self, phi):
        """(M_bar[0, 0], M_bar[1, 1]) at phi, directly.

        ``M_bar = T M T^-1 = T T^T M_c = M_c / 2`` where M_c = sum_i Jbar_i^T D_i Jbar_i is the
        kinetic-energy matrix in (phi, theta), because T T^T = I/2. So
        ``M_r = (1/2) sum_i (m_i |dP_i/dphi|^2 + I_i (dbeta_i/dphi)^2)`` and
        ``M_theta = (1/2) sum_i (m_i |P_i|^2 + I_i)``: a few array operations, fast enough to
        evaluate at every sample of a trajectory.
        """
        m_r = 0.0
        m_t = 0.0
        for px, py, dpx, dpy, dbeta, m, inertia in self._bodies(phi):
            m_r = m_r + m * (dpx * dpx + dpy * dpy) + inertia * dbeta * dbeta
            m_t = m_t + m * (px * px + py * py) + inertia
        return 0.5 * m_r, 0.5 * m_t

    def bar_inertia_terms(self, phi):
        """The entries of M_bar (Eq. 4) and their phi-derivatives, for the velocity terms.

        ``M_bar = M_c / 2`` (see :meth:`_bar_diagonal`), so its entries are
        ``M_r = (1/2) sum_i (m_i |dP_i/dphi|^2 + I_i beta_i'^2)``,
        ``M_theta = (1/2) sum_i (m_i |P_i|^2 + I_i)`` and the off-diagonal
        ``M_rtheta = (1/2) sum_i (m_i (P_i x dP_i/dphi) + I_i beta_i')`` (zero for the symmetric
        arm; a payload off the blade's axis makes it non-zero). The derivatives are complex
        steps of the same sums (exact to rounding).

        :param phi: half angle(s) q_r [rad].
        :returns: (M_r, M_theta, M_rtheta, dM_r/dphi, dM_theta/dphi, dM_rtheta/dphi)
            [kg m^2, kg m^2/rad], arrays shaped like phi.
        """
        z = np.asarray(phi, dtype=float) + 1j * _COMPLEX_STEP
        m_r = m_t = m_rt = 0.0
        for px, py, dpx, dpy, dbeta, m, inertia in self._bodies(z):
            m_r = m_r + m * (dpx * dpx + dpy * dpy) + inertia * dbeta * dbeta
            m_t = m_t + m * (px * px + py * py) + inertia
            m_rt = m_rt + m * (px * dpy - py * dpx) + inertia * dbeta
        vals = [0.5 * (v + 0.0 * z) for v in (m_r, m_t, m_rt)]   # shaped like phi
        return (*(v.real for v in vals), *(v.imag / _COMPLEX_STEP for v in vals))

    def effective_inertia(self, r):
        """Eq. 5: M_r(r) = M_bar[0, 0] at blade position r [m] -> [kg m^2]."""
        m = self._bar_diagonal(np.asarray(self.half_angle(r), dtype=float))[0]
        return m if np.ndim(r) else float(m)

    def effective_inertia_at_phi(self, phi):
        """Eq. 5's M_r at half angle(s) phi [rad] (``effective_inertia(r)`` at
        ``phi = half_angle(r)``, to the last bit) -> [kg m^2].

        The same sum as :meth:`_bar_diagonal` over the bodies in the same order, without the
        terms that are zero (upper arms: dP/dphi = 0, dbeta/dphi = +-1; blade and payload:
        dbeta/dphi = 0) and without M_theta: the LTV controller evaluates it at every sample
        of a move, where inverse kinematics has already given phi.
        """
        d = self.description
        phi = np.asarray(phi, dtype=float)
        a = d.upper_arm_length
        k = self._kin(phi)
        dfx, dfy = 0.5 * (-a * np.sin(phi) + k.drw), 0.5 * a * np.cos(phi)
        forearm = d.forearm_mass * (dfx * dfx + dfy * dfy)
        forearm_turn = d.forearm_inertia * k.dbeta2 * k.dbeta2
        blade = k.drw * k.drw
        m_r = np.full(phi.shape, d.upper_arm_inertia)           # upper arm 1
        m_r = m_r + forearm + forearm_turn                      # forearm 1
        m_r = m_r + d.upper_arm_inertia                         # upper arm 2
        m_r = m_r + forearm + forearm_turn                      # forearm 2, the mirror image
        m_r = m_r + d.blade_mass * blade
        if d.payload_mass > 0 or d.payload_inertia > 0:
            m_r = m_r + d.payload_mass * blade
        m = 0.5 * m_r
        return m if m.ndim else float(m)

    def theta_inertia(self, r):
        """The theta-direction counterpart of Eq. 5: M_theta(r) = M_bar[1, 1] [kg m^2]."""
        m = self._bar_diagonal(np.asarray(self.half_angle(r), dtype=float))[1]
        return m if np.ndim(r) else float(m)

    def natural_frequency(self, r):
        """Undamped radial natural frequency sqrt(K_r / M_r(r)) / (2 pi) [Hz]."""
        return np.sqrt(self.radial_stiffness / self.effective_inertia(r)) / (2.0 * np.pi)

    def theta_natural_frequency(self, r):
        """Undamped theta natural frequency sqrt(K_theta / M_theta(r)) / (2 pi) [Hz]."""
        return np.sqrt(self.radial_stiffness / self.theta_inertia(r)) / (2.0 * np.pi)

    def damping_ratio(self, r):
        """Radial damping ratio B_r / (2 sqrt(K_r M_r(r)))."""
        return self.radial_damping / (2.0 * np.sqrt(self.radial_stiffness
                                                    * self.effective_inertia(r)))

    # ------------------------------------------------------------------ rigid-body extras
    def coriolis(self, q, qdot):
        """Coriolis and centrifugal torques c(q, qdot) of the same rigid-body model.

        ``M(q) qddot + c(q, qdot) = tau``; with M depending on phi = w . q, w = (1/2, -1/2):
        ``c = (M' qdot)(w . qdot) - w (qdot^T M' qdot) / 2`` (Christoffel symbols).

        :param q: (..., 2) retainer angles [rad]; :param qdot: (..., 2) [rad/s].
        :returns: (..., 2) [N m].
        """
        q, qdot = np.asarray(q, float), np.asarray(qdot, float)
        phi = 0.5 * (q[..., 0] - q[..., 1])
        dm = self.inertia_matrix_derivative(phi)
        w = np.array([0.5, -0.5])
        phidot = qdot @ w
        mq = np.einsum('...ij,...j->...i', dm, qdot)
        quad = np.einsum('...i,...i->...', qdot, mq)
        return mq * phidot[..., None] - 0.5 * quad[..., None] * w

    def kinetic_energy(self, q, qdot):
        """T = qdot^T M(q) qdot / 2 [J]."""
        q, qdot = np.asarray(q, float), np.asarray(qdot, float)
        m = self.inertia_matrix(q[..., 0], q[..., 1])
        return 0.5 * np.einsum('...i,...ij,...j->...', qdot, m, qdot)

    def phi_range(self):
        """(phi at r_max, phi at r_min): the half angles spanning the workspace [rad]."""
        d = self.description
        return self.half_angle(d.r_max), self.half_angle(d.r_min)


def payload_model(model: FrogLegModel, mass: float) -> FrogLegModel:
    """The same arm and K_r, B_r with a payload of ``mass`` [kg] at the blade (the
    description's payload offsets and inertia): M_r(q_r) and M_theta change, the couplings do
    not.

    :raises ValueError: (a :class:`~frogleg_ros.core.robot_description.ConfigError`) if the mass is
        outside robot.payload_mass's range.
    """
    if isinstance(mass, bool) or not isinstance(mass, (int, float)):
        raise ValueError(f'payload_mass = {mass!r} is not a number; give the payload in kg')
    if float(mass) == model.description.payload_mass:
        return model
    return FrogLegModel(model.description.replace(payload_mass=float(mass)),
                        radial_stiffness=model.radial_stiffness,
                        radial_damping=model.radial_damping)
