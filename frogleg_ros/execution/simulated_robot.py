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

"""The simulated robot: Eq. 1 in full, both joints coupled, with its own "true" parameters.

It stands in for the hardware. It integrates

    M(q) qddot + c(q, qdot) = tau(q_d - q, qdot_d - qdot)

with M(q) of Eq. 2 (the full 2x2 matrix, not the decoupled Eq. 5), the Coriolis and centrifugal
terms c of the same rigid-body model (on by default: the paper leaves them out, a real arm has
them), and per-coupling stiffness and damping (asymmetry allowed). The coupling torque is either
linear, ``k_i delta + b_i delta_dot``, or the magnetic law ``tau_max sin(p delta)`` with
``p`` pole pairs and ``tau_max p = k_i`` (stiffness that softens with amplitude, the paper's
ref. [18]), plus the damping.

The motors are ideal: each control period the two motor angles are given, and between samples
they move linearly (first-order hold), so the motor velocity is the sample difference over the
period. Integration is classical Runge-Kutta 4 with ``substeps`` steps per period; M(phi) and
dM/dphi are tabulated once on a fine grid of phi (exact values and complex-step derivatives of
:class:`FrogLegModel`) and interpolated by cubic Hermite polynomials, so the integrated system is
the Lagrangian system of the interpolated inertia (it conserves energy) and M differs from
Eq. 2 by less than 1e-12 relative.

Each period it reports what the robot's sensors read: the retainer angles, the blade's radial
position r and direction theta (the distance sensor), and the radial and tangential
acceleration of the blade reference point in the blade frame (an accelerometer on the blade,
like the paper's ADXL345), with optional seeded Gaussian noise.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace
import math

import numpy as np

from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.robot_description import RobotDescription

__all__ = ['PlantParameters', 'SimulatedRobot', 'Measurements', 'dynamics', 'InertiaTable']


@dataclass(frozen=True)
class PlantParameters:
    """The simulated robot's true parameters (kept apart from any controller's model).

    :param description: geometry and link inertia of the true arm.
    :param stiffness: (k1, k2) [N m/rad] of the two couplings; None: the description's.
    :param damping: (b1, b2) [N m s/rad]; None: the description's.
    :param coriolis: include the Coriolis and centrifugal terms.
    :param magnetic_law: coupling torque ``(k/p) sin(p delta)`` instead of ``k delta``.
    :param pole_pairs: p of the magnetic law (the paper's coupling has 16).
    :param position_noise: std of the distance sensor noise on r [m].
    :param angle_noise: std of the retainer-angle noise [rad].
    :param accel_noise: std of the accelerometer noise [m/s^2].
    :param seed: seed of the noise generator.
    :param dt: control period [s].
    :param substeps: RK4 steps per control period.
    """

    description: RobotDescription = field(default_factory=RobotDescription)
    stiffness: tuple[float, float] | None = None
    damping: tuple[float, float] | None = None
    coriolis: bool = True
    magnetic_law: bool = False
    pole_pairs: int = 16
    position_noise: float = 0.0
    angle_noise: float = 0.0
    accel_noise: float = 0.0
    seed: int | None = 0
    dt: float = 0.001
    substeps: int = 1

    def __post_init__(self) -> None:
        d = self.description
        if self.stiffness is None:
            object.__setattr__(self, 'stiffness', (d.coupling_stiffness,) * 2)
        if self.damping is None:
            object.__setattr__(self, 'damping', (d.coupling_damping,) * 2)
        for name, vals, low in (('stiffness', self.stiffness, 1e-3),
                                ('damping', self.damping, 0.0)):
            if len(vals) != 2 or not all(math.isfinite(v) and v >= low for v in vals):
                raise ValueError(f'plant {name} = {vals!r} must be two finite values >= {low:g}')
        if not (math.isfinite(self.dt) and 1e-5 <= self.dt <= 0.1):
            raise ValueError(f'plant dt = {self.dt!r} s must be in [1e-5, 0.1] s')
        if int(self.substeps) != self.substeps or not 1 <= self.substeps <= 1000:
            raise ValueError(f'plant substeps = {self.substeps!r} must be an integer in [1, 1000]')
        if int(self.pole_pairs) != self.pole_pairs or self.pole_pairs < 1:
            raise ValueError(f'plant pole_pairs = {self.pole_pairs!r} must be an integer >= 1')
        for name in ('position_noise', 'angle_noise', 'accel_noise'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f'plant {name} = {v!r} must be finite and >= 0')

    @property
    def model(self) -> FrogLegModel:
        """The true arm as a :class:`FrogLegModel` (mean coupling as K_r, B_r)."""
        return FrogLegModel(self.description, radial_stiffness=0.5 * sum(self.stiffness),
                            radial_damping=0.5 * sum(self.damping))


class InertiaTable:
    """M(phi) (entries m11, m12, m22) on a uniform grid, cubic Hermite in between.

    Node values are Eq. 2 and node slopes are exact complex-step derivatives; the interpolant's
    own derivative is used for the Coriolis terms so the integrated system stays Lagrangian.
    """

    def __init__(self, model: FrogLegModel, margin: float = 0.08, step: float = 1e-3) -> None:
        lo, hi = model.phi_range()
        self.phi0 = lo - margin
        self.h = step
        n = int(math.ceil((hi + margin - self.phi0) / step)) + 1
        self.phi_max = self.phi0 + (n - 1) * step
        grid = self.phi0 + step * np.arange(n)
        m = model.inertia_matrix_phi(grid)
        dm = model.inertia_matrix_derivative(grid)
        self.n = n
        # node values and slopes (per step) of m11, m12, m22; per interval, (y0, y1, d0, d1)
        # of the three in one tuple, for one lookup a call
        v11, v12, v22 = (m[:, i, j].tolist() for i, j in ((0, 0), (0, 1), (1, 1)))
        s11, s12, s22 = ((step * dm[:, i, j]).tolist() for i, j in ((0, 0), (0, 1), (1, 1)))
        self._rows = [(v11[i], v11[i + 1], s11[i], s11[i + 1], v12[i], v12[i + 1], s12[i],
                       s12[i + 1], v22[i], v22[i + 1], s22[i], s22[i + 1])
                      for i in range(n - 1)]
        self._inv_h = 1.0 / step

    def __call__(self, phi: float) -> tuple[float, float, float, float, float, float]:
        """(m11, m12, m22, dm11, dm12, dm22) at phi (derivatives w.r.t. phi)."""
        u = (phi - self.phi0) * self._inv_h
        i = int(u)
        if i < 0 or i >= self.n - 1 or u < 0.0:
            raise FloatingPointError(
                f'phi = {phi:.4f} rad left the arm\'s modelled range [{self.phi0:.3f}, '
                f'{self.phi_max:.3f}] rad: the simulated robot was driven out of its workspace')
        s = u - i
        s2 = s * s
        s3 = s2 * s
        h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
        g00, g10, g11 = 6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, 3 * s2 - 2 * s
        inv_h = self._inv_h
        a0, a1, ad0, ad1, b0, b1, bd0, bd1, c0, c1, cd0, cd1 = self._rows[i]
        return (h00 * a0 + h10 * ad0 + h01 * a1 + h11 * ad1,
                h00 * b0 + h10 * bd0 + h01 * b1 + h11 * bd1,
                h00 * c0 + h10 * cd0 + h01 * c1 + h11 * cd1,
                (g00 * (a0 - a1) + g10 * ad0 + g11 * ad1) * inv_h,
                (g00 * (b0 - b1) + g10 * bd0 + g11 * bd1) * inv_h,
                (g00 * (c0 - c1) + g10 * cd0 + g11 * cd1) * inv_h)


class _Coefficients:
    """Everything the right-hand side needs, flattened to floats for speed."""

    def __init__(self, params: PlantParameters) -> None:
        self.table = InertiaTable(FrogLegModel(params.description))
        self.k1, self.k2 = (float(v) for v in params.stiffness)
        self.b1, self.b2 = (float(v) for v in params.damping)
        self.coriolis = bool(params.coriolis)
        self.p = float(params.pole_pairs) if params.magnetic_law else 0.0


def _rhs(c: _Coefficients, q1, q2, v1, v2, qd1, qd2, vd1, vd2):
    """Eq. 1 with Coriolis terms: returns (qddot1, qddot2)."""
    m11, m12, m22, d11, d12, d22 = c.table(0.5 * (q1 - q2))
    e1, e2 = qd1 - q1, qd2 - q2
    if c.p:
        tau1 = c.k1 / c.p * math.sin(c.p * e1) + c.b1 * (vd1 - v1)
        tau2 = c.k2 / c.p * math.sin(c.p * e2) + c.b2 * (vd2 - v2)
    else:
        tau1 = c.k1 * e1 + c.b1 * (vd1 - v1)
        tau2 = c.k2 * e2 + c.b2 * (vd2 - v2)
    if c.coriolis:
        # c = (M' qdot)(w . qdot) - w (qdot^T M' qdot)/2, w = (1/2, -1/2)
        a1 = d11 * v1 + d12 * v2
        a2 = d12 * v1 + d22 * v2
        phid = 0.5 * (v1 - v2)
        half_quad = 0.25 * (v1 * a1 + v2 * a2)
        tau1 -= a1 * phid - half_quad
        tau2 -= a2 * phid + half_quad
    det = m11 * m22 - m12 * m12
    return (m22 * tau1 - m12 * tau2) / det, (m11 * tau2 - m12 * tau1) / det


def dynamics(t: float, x, u, params: PlantParameters | _Coefficients) -> np.ndarray:
    """The plant's state derivative, ``f(t, x, u, params) -> xdot``.

    :param t: time [s] (the plant is time-invariant; kept for the common signature).
    :param x: state (q1, q2, qdot1, qdot2) [rad, rad/s].
    :param u: motor angles and velocities (qd1, qd2, qddot1, qddot2) [rad, rad/s].
    :param params: the plant parameters.
    :returns: (qdot1, qdot2, qddot1, qddot2).
    """
    c = params if isinstance(params, _Coefficients) else _Coefficients(params)
    a1, a2 = _rhs(c, *(float(v) for v in x), *(float(v) for v in u))
    return np.array([float(x[2]), float(x[3]), a1, a2])


@dataclass
class Measurements:
    """Per-period sensor readings, arrays of length N (the instants k*dt, k = 1..N).

    :ivar t: time [s]; :ivar motor: (N, 2) motor angles commanded [rad];
    :ivar retainer: (N, 2) retainer angles q [rad]; :ivar r: blade radial position [m];
    :ivar theta: blade direction [rad]; :ivar accel_radial, accel_tangential: blade
    acceleration in the blade frame [m/s^2]; :ivar velocity: (N, 2) retainer rates [rad/s].
    """

    t: np.ndarray
    motor: np.ndarray
    retainer: np.ndarray
    velocity: np.ndarray
    r: np.ndarray
    theta: np.ndarray
    accel_radial: np.ndarray
    accel_tangential: np.ndarray


class SimulatedRobot:
    """The simulated frog-legged robot, advanced one control period at a time.

    :param params: true parameters of the simulated robot.
    :param r: initial blade radial position [m] (at rest, couplings unloaded).
    :param theta: initial blade direction [rad].
    """

    def __init__(self, params: PlantParameters | None = None, r: float = 0.4,
                 theta: float = 0.0) -> None:
        self.params = params if params is not None else PlantParameters()
        self.model = FrogLegModel(self.params.description)
        self._c = _Coefficients(self.params)
        self._rng = np.random.default_rng(self.params.seed)
        #: (coefficients, motor 1, motor 2, state, outputs) of a step whose state is a fixed
        #: point with the motors held (:meth:`step` then skips the integration), or None
        self._rest: tuple | None = None
        self.reset(r, theta)

    def reset(self, r: float = 0.4, theta: float = 0.0) -> None:
        """Put the robot at rest at (r, theta), motors aligned with the retainers."""
        d = self.params.description
        if not (math.isfinite(r) and d.r_min - 1e-9 <= r <= d.r_max + 1e-9):
            raise ValueError(f'initial r = {r!r} m is outside the workspace [{d.r_min:g}, '
                             f'{d.r_max:g}] m')
        phi = float(self.model.half_angle(r))
        q1, q2 = theta + phi, theta - phi
        self.time = 0.0
        self.x = [q1, q2, 0.0, 0.0]
        self.motor = [q1, q2]

    def set_payload(self, mass: float) -> None:
        """Put a payload of ``mass`` [kg] at the blade (the description's payload offsets and
        inertia), e.g. a wafer picked or placed; the state (angles, rates, motors) is kept,
        so from the next sample the arm moves with the new M(q).

        :raises ValueError: if the mass is outside the description's allowed range.
        """
        if float(mass) == self.params.description.payload_mass:
            return
        d = self.params.description.replace(payload_mass=float(mass))     # validated
        self.params = replace(self.params, description=d)
        self.model = FrogLegModel(d)
        self._c = _Coefficients(self.params)

    def set_couplings(self, stiffness: tuple[float, float] | None = None,
                      damping: tuple[float, float] | None = None) -> None:
        """Give the couplings new stiffness (k1, k2) [N m/rad] and/or damping (b1, b2)
        [N m s/rad], e.g. a drift of the magnets; the state (angles, rates, motors) is kept, so
        from the next sample the arm moves with the new couplings.

        :param stiffness: the new (k1, k2); None: unchanged.
        :param damping: the new (b1, b2); None: unchanged.
        :raises ValueError: if a value is not finite or below its bound (nothing changes).
        """
        p = self.params
        new = replace(p, stiffness=tuple(float(v) for v in stiffness) if stiffness is not None
                      else p.stiffness,
                      damping=tuple(float(v) for v in damping) if damping is not None
                      else p.damping)     # validated
        if (new.stiffness, new.damping) == (p.stiffness, p.damping):
            return
        # the inertia table does not depend on the couplings: a copy with the new ones, cheap
        # enough to make under the realtime plant's lock
        c = copy.copy(self._c)
        c.k1, c.k2 = new.stiffness
        c.b1, c.b2 = new.damping
        self.params, self._c = new, c

    @property
    def state(self) -> np.ndarray:
        """(q1, q2, qdot1, qdot2)."""
        return np.array(self.x)

    def set_state(self, x, motor=None) -> None:
        """Set (q1, q2, qdot1, qdot2) and the motor angles (default: the retainer angles)."""
        self.x = [float(v) for v in x]
        self.motor = [float(v) for v in (motor if motor is not None else x[:2])]

    def energy(self) -> float:
        """Kinetic plus coupling potential energy [J] (for the conservation check)."""
        q1, q2, v1, v2 = self.x
        m11, m12, m22, *_ = self._c.table(0.5 * (q1 - q2))
        kin = 0.5 * (m11 * v1 * v1 + 2 * m12 * v1 * v2 + m22 * v2 * v2)
        e = (self.motor[0] - q1, self.motor[1] - q2)
        c = self._c
        if c.p:
            pot = sum(k / c.p ** 2 * (1 - math.cos(c.p * ei)) for k, ei in zip((c.k1, c.k2), e))
        else:
            pot = 0.5 * (c.k1 * e[0] ** 2 + c.k2 * e[1] ** 2)
        return kin + pot

    def run(self, motor) -> Measurements:
        """Apply a sequence of motor-angle samples, one per control period.

        :param motor: (N, 2) motor angles [rad] at the ends of the next N periods; the motors
            move linearly from the previous sample to each one.
        :returns: the sensor readings at the end of each period.
        :raises ValueError: on a non-finite or badly shaped command.
        """
        motor = np.asarray(motor, dtype=float)
        if motor.ndim != 2 or motor.shape[1] != 2:
            raise ValueError(f'motor command must have shape (N, 2), got {motor.shape}')
        if not np.all(np.isfinite(motor)):
            raise ValueError('motor command has non-finite values; nothing was applied')
        n = motor.shape[0]
        out_q = np.empty((n, 2))
        out_v = np.empty((n, 2))
        out_a = np.empty((n, 2))
        period = self._period
        state = self.x
        m1, m2 = self.motor
        for k, (n1, n2) in enumerate(motor.tolist()):
            state, acc = period(state, m1, m2, n1, n2)
            m1, m2 = n1, n2
            out_q[k] = state[0], state[1]
            out_v[k] = state[2], state[3]
            out_a[k] = acc
        self.x = state
        self.motor = [m1, m2]
        t = self.time + self.params.dt * np.arange(1, n + 1)
        self.time = float(t[-1]) if n else self.time
        return self._measure(t, motor, out_q, out_v, out_a)

    def step(self, n1: float, n2: float) -> tuple[float, ...]:
        """One control period to the motor angles (n1, n2) [rad], in floats: the realtime
        plant's every sample, without :meth:`run`'s arrays (the values, and the noise drawn,
        equal ``run([[n1, n2]])``'s).

        At rest on a fixed point of the integration (the motors held and the state left
        exactly as it was by the previous step, as a decayed vibration leaves it a few
        seconds after a move) the step is not integrated again: its outputs are the last
        ones, bit for bit what integrating would give.

        :returns: (q1, q2, qdot1, qdot2, r, theta, accel_radial, accel_tangential) at the end
            of the period (the retainers, their rates, the blade; noise as in :meth:`run`).
        :raises ValueError: on a non-finite command.
        """
        if not (math.isfinite(n1) and math.isfinite(n2)):
            raise ValueError('motor command has non-finite values; nothing was applied')
        m1, m2 = self.motor
        rest = self._rest
        if rest is not None and rest[0] is self._c and n1 == m1 == rest[1] \
                and n2 == m2 == rest[2] and self.x == rest[3]:
            # at rest on a fixed point of the step (motors held, and the last step left the
            # state exactly as it was): the same inputs give the same outputs, to the bit
            q1, q2, v1, v2, r, theta, acc_r, acc_t = rest[4]
        else:
            state, (a1, a2) = self._period(self.x, m1, m2, n1, n2)
            q1, q2, v1, v2 = state
            theta = 0.5 * (q1 + q2)
            r, acc_r, acc_t = self._blade(0.5 * (q1 - q2), 0.5 * (v1 - v2), 0.5 * (v1 + v2),
                                          0.5 * (a1 - a2), 0.5 * (a1 + a2))
            r, acc_r, acc_t = float(r), float(acc_r), float(acc_t)
            self._rest = ((self._c, n1, n2, state, (q1, q2, v1, v2, r, theta, acc_r, acc_t))
                          if n1 == m1 and n2 == m2 and state == self.x else None)
            self.x = state
        self.motor = [n1, n2]
        self.time = self.time + self.params.dt * 1.0
        p = self.params
        if p.position_noise or p.angle_noise or p.accel_noise:
            # the draws of run(1): r, then q (1, 2), then the two accelerations
            e = self._rng.standard_normal(5).tolist()
            r += p.position_noise * e[0]
            q1, q2 = q1 + p.angle_noise * e[1], q2 + p.angle_noise * e[2]
            acc_r += p.accel_noise * e[3]
            acc_t += p.accel_noise * e[4]
        return q1, q2, v1, v2, r, theta, acc_r, acc_t

    def _period(self, state, m1: float, m2: float, n1: float, n2: float):
        """RK4 over one control period (``substeps`` steps) with the motors moving linearly
        from (m1, m2) to (n1, n2): the new state [q1, q2, qdot1, qdot2] and the retainer
        accelerations at its end."""
        c = self._c
        dt = self.params.dt
        sub = int(self.params.substeps)
        h = dt / sub
        q1, q2, v1, v2 = state
        rhs = _rhs
        vd1, vd2 = (n1 - m1) / dt, (n2 - m2) / dt
        for j in range(sub):
            t0 = j * h
            a1, a2 = m1 + vd1 * t0, m2 + vd2 * t0
            hh = 0.5 * h
            k1a, k1b = rhs(c, q1, q2, v1, v2, a1, a2, vd1, vd2)
            ma, mb = a1 + vd1 * hh, a2 + vd2 * hh
            k2a, k2b = rhs(c, q1 + hh * v1, q2 + hh * v2, v1 + hh * k1a, v2 + hh * k1b,
                           ma, mb, vd1, vd2)
            k3a, k3b = rhs(c, q1 + hh * (v1 + hh * k1a), q2 + hh * (v2 + hh * k1b),
                           v1 + hh * k2a, v2 + hh * k2b, ma, mb, vd1, vd2)
            k4a, k4b = rhs(c, q1 + h * (v1 + hh * k2a), q2 + h * (v2 + hh * k2b),
                           v1 + h * k3a, v2 + h * k3b, a1 + vd1 * h, a2 + vd2 * h, vd1, vd2)
            h6 = h / 6.0
            q1 += h * v1 + h * h6 * (k1a + k2a + k3a)
            q2 += h * v2 + h * h6 * (k1b + k2b + k3b)
            v1 += h6 * (k1a + 2 * k2a + 2 * k3a + k4a)
            v2 += h6 * (k1b + 2 * k2b + 2 * k3b + k4b)
        return [q1, q2, v1, v2], rhs(c, q1, q2, v1, v2, n1, n2, vd1, vd2)

    def _measure(self, t, motor, q, v, a) -> Measurements:
        """Sensor readings from the states: kinematics of the blade reference point."""
        if t.size == 1:
            # one sample (the realtime plant's every call): the same formulas on floats, which
            # costs a tenth of numpy's per-call overhead on 1-element arrays
            (q1, q2), (v1, v2), (a1, a2) = q[0].tolist(), v[0].tolist(), a[0].tolist()
            theta = 0.5 * (q1 + q2)
            r, acc_r, acc_t = self._blade(0.5 * (q1 - q2), 0.5 * (v1 - v2), 0.5 * (v1 + v2),
                                          0.5 * (a1 - a2), 0.5 * (a1 + a2))
            theta, r, acc_r, acc_t = (np.array([float(x)]) for x in (theta, r, acc_r, acc_t))
        else:
            theta = 0.5 * (q[:, 0] + q[:, 1])
            r, acc_r, acc_t = self._blade(0.5 * (q[:, 0] - q[:, 1]), 0.5 * (v[:, 0] - v[:, 1]),
                                          0.5 * (v[:, 0] + v[:, 1]), 0.5 * (a[:, 0] - a[:, 1]),
                                          0.5 * (a[:, 0] + a[:, 1]))
        p = self.params
        if p.position_noise or p.angle_noise or p.accel_noise:
            rng = self._rng
            r = r + p.position_noise * rng.standard_normal(r.shape)
            q = q + p.angle_noise * rng.standard_normal(q.shape)
            acc_r = acc_r + p.accel_noise * rng.standard_normal(r.shape)
            acc_t = acc_t + p.accel_noise * rng.standard_normal(r.shape)
        return Measurements(t=t, motor=motor.copy(), retainer=q, velocity=v, r=r, theta=theta,
                            accel_radial=acc_r, accel_tangential=acc_t)

    def _blade(self, phi, phid, thetad, phidd, thetadd):
        """Blade r and its blade-frame (radial, tangential) acceleration, floats or arrays."""
        kin = self.model._kin(phi)
        r = kin.rw + self.params.description.blade_offset
        # blade-frame acceleration of the point (r(phi), 0) rotating with theta
        acc_r = kin.d2rw * phid ** 2 + kin.drw * phidd - r * thetad ** 2
        acc_t = 2.0 * kin.drw * phid * thetad + r * thetadd
        return r, acc_r, acc_t
