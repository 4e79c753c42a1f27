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

"""Tests for frogleg_ros.model: kinematics, Jacobians and the inertia matrix (Eqs. 2-5).

The references are independent of the module: body positions are rebuilt here from the geometry
in the module docstring and differentiated numerically, and the kinetic energy is summed body by
body from those finite-difference velocities.
"""

import math

import numpy as np
import pytest

from frogleg_ros.model import FrogLegModel, T, T_INV
from frogleg_ros.robot_description import RobotDescription

# Central differences: truncation ~h^2, rounding ~1e-16/h; both are far below the tolerances.
FD_STEP = 1e-6

DEFAULT = RobotDescription()
# a = b, c = 0: the wrist sits on the bisector and r_w = 2 a cos(phi) in closed form.
EQUAL_ARMS = RobotDescription(upper_arm_length=0.3, forearm_length=0.3, wrist_half_spacing=0.0,
                              blade_offset=0.05, r_min=0.15, r_max=0.6)
# Unequal links, both ways round, with a wrist spacing: the closed forms must not rely on a = b.
LONG_FOREARM = RobotDescription(upper_arm_length=0.3, forearm_length=0.4,
                                wrist_half_spacing=0.02, blade_offset=0.05, r_min=0.36,
                                r_max=0.7)
LONG_UPPER_ARM = RobotDescription(upper_arm_length=0.4, forearm_length=0.3,
                                  wrist_half_spacing=0.03, blade_offset=0.05, r_min=0.33,
                                  r_max=0.7)
# A 300 mm wafer (0.128 kg, a disc: I = m R^2 / 2) centred on the blade reference point.
WAFER = DEFAULT.replace(payload_mass=0.128, payload_inertia=0.5 * 0.128 * 0.15 ** 2)
WAFER_OFFSET = WAFER.replace(payload_offset_x=0.04, payload_offset_y=0.01)

GEOMETRIES = [
    pytest.param(DEFAULT, id='default arm'),
    pytest.param(EQUAL_ARMS, id='a=b, c=0'),
    pytest.param(LONG_FOREARM, id='a<b'),
    pytest.param(LONG_UPPER_ARM, id='a>b'),
]

POSES = [
    # (r [m], theta [rad]): the workspace ends, the middle, in between, several directions.
    pytest.param(0.22, 0.0, id='r=220mm'),
    pytest.param(0.31, 0.8, id='r=310mm theta=0.8'),
    pytest.param(0.40, -2.5, id='r=400mm theta=-2.5'),
    pytest.param(0.49, 1.7, id='r=490mm theta=1.7'),
    pytest.param(0.58, 3.0, id='r=580mm theta=3.0'),
]


def workspace_phis(model: FrogLegModel, n: int = 201) -> np.ndarray:
    """Half angles [rad] spanning the workspace r_max -> r_min."""
    lo, hi = model.phi_range()
    return np.linspace(lo, hi, n)


def retainer_angles(model: FrogLegModel, r: float, theta: float) -> tuple[float, float]:
    """(q1, q2) [rad] that put the blade at (r, theta): q = T^-1 (phi, theta)."""
    phi = model.half_angle(r)
    return theta + phi, theta - phi


def body_poses(desc: RobotDescription, q1: float, q2: float) -> np.ndarray:
    """Base-frame (x, y, angle) of every body's reference point, from the docstring geometry.

    Order as in LINK_NAMES (upper arm 1, forearm 1, upper arm 2, forearm 2, blade), then the
    payload when the description has one.
    """
    a, b, c, d = (desc.upper_arm_length, desc.forearm_length, desc.wrist_half_spacing,
                  desc.blade_offset)
    theta, phi = 0.5 * (q1 + q2), 0.5 * (q1 - q2)
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    r_w = a * math.cos(phi) + math.sqrt(b * b - (a * math.sin(phi) - c) ** 2)
    elbows = [a * np.array([math.cos(q1), math.sin(q1)]),
              a * np.array([math.cos(q2), math.sin(q2)])]
    wrists = [rot @ np.array([r_w, c]), rot @ np.array([r_w, -c])]
    out = []
    for q, elbow, wrist in zip((q1, q2), elbows, wrists):
        arm = wrist - elbow
        out.append([0.0, 0.0, q])  # the upper arm's reference point is the pivot O
        out.append([*(0.5 * (elbow + wrist)), math.atan2(arm[1], arm[0])])
    out.append([*(rot @ np.array([r_w + d, 0.0])), theta])
    if desc.payload_mass > 0 or desc.payload_inertia > 0:
        offset = np.array([r_w + d + desc.payload_offset_x, desc.payload_offset_y])
        out.append([*(rot @ offset), theta])
    return np.array(out)


def body_inertias(desc: RobotDescription) -> list[tuple[float, float]]:
    """(mass, rotational inertia) of each body, in the order of body_poses."""
    upper = (desc.upper_arm_mass, desc.upper_arm_inertia)
    fore = (desc.forearm_mass, desc.forearm_inertia)
    out = [upper, fore, upper, fore, (desc.blade_mass, desc.blade_inertia)]
    if desc.payload_mass > 0 or desc.payload_inertia > 0:
        out.append((desc.payload_mass, desc.payload_inertia))
    return out


def numeric_jacobians(desc: RobotDescription, q1: float, q2: float) -> np.ndarray:
    """d(body poses)/dq by central differences: (n_bodies, 3, 2)."""
    cols = []
    for dq in (np.array([FD_STEP, 0.0]), np.array([0.0, FD_STEP])):
        plus = body_poses(desc, q1 + dq[0], q2 + dq[1])
        minus = body_poses(desc, q1 - dq[0], q2 - dq[1])
        cols.append((plus - minus) / (2 * FD_STEP))
    return np.stack(cols, -1)


# ---------------------------------------------------------------------- kinematics
def test_equal_links_without_wrist_spacing_put_the_wrist_at_2a_cos_phi():
    model = FrogLegModel(EQUAL_ARMS)
    phi = workspace_phis(model)
    np.testing.assert_allclose(model.radial_position(phi) - EQUAL_ARMS.blade_offset,
                               2 * 0.3 * np.cos(phi), rtol=0, atol=1e-15)


@pytest.mark.parametrize('desc', GEOMETRIES)
def test_inverse_kinematics_inverts_forward_kinematics_over_the_workspace(desc):
    model = FrogLegModel(desc)
    phi = workspace_phis(model, 1001)
    np.testing.assert_allclose(model.half_angle(model.radial_position(phi)), phi, rtol=0,
                               atol=1e-12)
    # and the other way round, from blade positions
    r = np.linspace(desc.r_min, desc.r_max, 1001)
    np.testing.assert_allclose(model.radial_position(model.half_angle(r)), r, rtol=0,
                               atol=1e-12)


@pytest.mark.parametrize('desc', GEOMETRIES)
def test_inverse_kinematics_closes_the_forearm_loop(desc):
    # The closed form solves |wrist - elbow| = b; check it against the loop itself.
    model = FrogLegModel(desc)
    for r in np.linspace(desc.r_min, desc.r_max, 13):
        q1, q2 = retainer_angles(model, r, 0.3)
        poses = body_poses(desc, q1, q2)
        np.testing.assert_allclose(np.hypot(*poses[4, :2]) - desc.blade_offset,
                                   r - desc.blade_offset, rtol=1e-12)


@pytest.mark.parametrize('desc', GEOMETRIES)
def test_radial_jacobian_and_hessian_are_the_derivatives_of_r(desc):
    model = FrogLegModel(desc)
    phi = workspace_phis(model)
    h = FD_STEP
    fd1 = (model.radial_position(phi + h) - model.radial_position(phi - h)) / (2 * h)
    fd2 = (model.radial_jacobian(phi + h) - model.radial_jacobian(phi - h)) / (2 * h)
    # relative: near r_min of the a > b arm the forearm nears its singular pose (d2r ~ -40 m)
    np.testing.assert_allclose(model.radial_jacobian(phi), fd1, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(model.radial_hessian(phi), fd2, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize('desc', GEOMETRIES)
def test_opening_the_arms_retracts_the_blade_monotonically(desc):
    model = FrogLegModel(desc)
    phi = workspace_phis(model, 2001)
    assert np.all(np.diff(model.radial_position(phi)) < 0)
    assert np.all(model.radial_jacobian(phi) < 0)


def test_blade_beyond_reach_is_rejected_by_the_inverse_kinematics():
    model = FrogLegModel()
    with pytest.raises(ValueError, match='beyond the arm'):
        model.half_angle(0.9)


# ---------------------------------------------------------------------- Jacobians
@pytest.mark.parametrize('desc', [pytest.param(DEFAULT, id='default'),
                                  pytest.param(LONG_UPPER_ARM, id='a>b'),
                                  pytest.param(WAFER_OFFSET, id='offset wafer')])
@pytest.mark.parametrize('r, theta', POSES)
def test_link_jacobians_are_the_derivatives_of_the_body_poses(desc, r, theta):
    model = FrogLegModel(desc)
    q1, q2 = retainer_angles(model, min(max(r, desc.r_min), desc.r_max), theta)
    np.testing.assert_allclose(model.link_jacobians(q1, q2), numeric_jacobians(desc, q1, q2),
                               rtol=0, atol=1e-8)


@pytest.mark.parametrize('r, theta', POSES)
def test_upper_arms_turn_with_their_own_retainer_only(r, theta):
    model = FrogLegModel()
    jac = model.link_jacobians(*retainer_angles(model, r, theta))
    np.testing.assert_array_equal(jac[0, 2], [1.0, 0.0])   # upper arm 1: angle = q1
    np.testing.assert_array_equal(jac[2, 2], [0.0, 1.0])   # upper arm 2: angle = q2
    # their reference point is the pivot O, which does not move
    np.testing.assert_allclose(jac[[0, 2], :2], 0.0, atol=1e-15)


def test_link_jacobians_broadcast_over_poses():
    model = FrogLegModel()
    phi = workspace_phis(model, 7)
    theta = np.linspace(-1.0, 2.0, 7)
    stacked = model.link_jacobians(theta + phi, theta - phi)
    assert stacked.shape == (7, 5, 3, 2)
    for k in range(7):
        np.testing.assert_allclose(stacked[k], model.link_jacobians(theta[k] + phi[k],
                                                                    theta[k] - phi[k]),
                                   rtol=0, atol=1e-15)


# ---------------------------------------------------------------------- Eq. 2
def test_inertia_matrix_is_symmetric_positive_definite_over_the_workspace():
    model = FrogLegModel()
    phi, theta = np.meshgrid(workspace_phis(model, 101), np.linspace(-np.pi, np.pi, 9))
    m = model.inertia_matrix(theta + phi, theta - phi)
    np.testing.assert_allclose(m, np.swapaxes(m, -1, -2), rtol=0, atol=1e-16)
    assert np.all(np.linalg.eigvalsh(m) > 0)


@pytest.mark.parametrize('r, theta', POSES)
def test_eq2_from_the_base_frame_jacobians_does_not_depend_on_theta(r, theta):
    # Eq. 2 summed here from link_jacobians in the base frame: the rotation about O must cancel.
    model = FrogLegModel()
    weights = [np.diag([m, m, i]) for m, i in body_inertias(DEFAULT)]

    def eq2(q1, q2):
        return sum(j.T @ w @ j for j, w in zip(model.link_jacobians(q1, q2), weights))

    q1, q2 = retainer_angles(model, r, theta)
    reference = model.inertia_matrix(q1, q2)
    np.testing.assert_allclose(eq2(q1, q2), reference, rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(eq2(q1 - theta, q2 - theta), reference, rtol=1e-13, atol=1e-16)


@pytest.mark.parametrize('desc', [pytest.param(DEFAULT, id='default'),
                                  pytest.param(WAFER, id='wafer'),
                                  pytest.param(WAFER_OFFSET, id='offset wafer')])
@pytest.mark.parametrize('r, theta', POSES)
def test_inertia_matrix_is_twice_the_kinetic_energy_of_the_bodies(desc, r, theta):
    # T = sum 1/2 m |v|^2 + 1/2 I w^2 with v, w from finite differences along q(t) = q + qdot t.
    model = FrogLegModel(desc)
    q = np.array(retainer_angles(model, min(r, desc.r_max), theta))
    for qdot in ([1.0, -1.0], [1.0, 1.0], [0.7, -0.2], [-0.3, 1.1]):
        qdot = np.array(qdot)
        vel = (body_poses(desc, *(q + FD_STEP * qdot))
               - body_poses(desc, *(q - FD_STEP * qdot))) / (2 * FD_STEP)
        energy = sum(0.5 * m * (v[0] ** 2 + v[1] ** 2) + 0.5 * i * v[2] ** 2
                     for v, (m, i) in zip(vel, body_inertias(desc)))
        m_q = model.inertia_matrix(*q)
        np.testing.assert_allclose(0.5 * qdot @ m_q @ qdot, energy, rtol=1e-8)
        np.testing.assert_allclose(model.kinetic_energy(q, qdot), energy, rtol=1e-8)


def test_mirror_symmetric_arm_has_equal_diagonal_and_m_r_equal_m11_minus_m12():
    model = FrogLegModel()
    r = np.linspace(0.22, 0.58, 37)
    m = model.inertia_matrix_phi(model.half_angle(r))
    np.testing.assert_allclose(m[:, 0, 0], m[:, 1, 1], rtol=1e-14)
    # Eq. 5: M_r = (T M T^-1)[0, 0] = (M11 + M22)/2 - M12 = M11 - M12 here
    np.testing.assert_allclose(model.effective_inertia(r), m[:, 0, 0] - m[:, 0, 1], rtol=1e-13)
    np.testing.assert_allclose(model.theta_inertia(r), m[:, 0, 0] + m[:, 0, 1], rtol=1e-13)
    assert isinstance(model.effective_inertia(0.4), float)


def test_transformed_inertia_decouples_r_and_theta_for_the_symmetric_arm():
    # Eq. 4: M_bar = T M T^-1. The paper calls it diagonally dominant; by mirror symmetry the
    # off-diagonal terms vanish (to rounding) for this arm.
    model = FrogLegModel()
    phi = workspace_phis(model)
    m_bar = model.transformed_inertia(phi)
    scale = np.abs(m_bar).max()
    np.testing.assert_allclose(m_bar[:, 0, 1], 0.0, atol=1e-15 * scale)
    np.testing.assert_allclose(m_bar[:, 1, 0], 0.0, atol=1e-15 * scale)
    np.testing.assert_allclose(m_bar, T @ model.inertia_matrix_phi(phi) @ T_INV, rtol=1e-14)
    # equal couplings: K_bar = K (Eq. 4), so K_r is the coupling stiffness
    np.testing.assert_allclose(model.transformed_coupling(153.0, 153.0), 153.0 * np.eye(2),
                               rtol=1e-15)


def test_inertia_matrix_derivative_matches_finite_differences():
    model = FrogLegModel(WAFER_OFFSET)
    phi = workspace_phis(model, 51)
    h = FD_STEP
    fd = (model.inertia_matrix_phi(phi + h) - model.inertia_matrix_phi(phi - h)) / (2 * h)
    np.testing.assert_allclose(model.inertia_matrix_derivative(phi), fd, rtol=0, atol=1e-10)


@pytest.mark.parametrize('r, theta', POSES)
def test_coriolis_torque_is_the_christoffel_formula(r, theta):
    # c_i = sum_jk G_ijk qdot_j qdot_k, G_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2,
    # with dM/dq_k from finite differences of M(q1, q2).
    model = FrogLegModel()
    q = np.array(retainer_angles(model, r, theta))
    h = FD_STEP
    dm = np.stack([(model.inertia_matrix(*(q + h * e)) - model.inertia_matrix(*(q - h * e)))
                   / (2 * h) for e in np.eye(2)])          # dm[k, i, j] = dM_ij / dq_k
    gamma = 0.5 * (np.einsum('kij->ijk', dm) + np.einsum('jik->ijk', dm)
                   - np.einsum('ijk->ijk', dm))
    for qdot in ([1.0, -1.0], [1.0, 1.0], [2.0, -0.5], [-0.3, 1.1]):
        qdot = np.array(qdot)
        expected = np.einsum('ijk,j,k->i', gamma, qdot, qdot)
        np.testing.assert_allclose(model.coriolis(q, qdot), expected, rtol=0, atol=1e-9)


def test_coriolis_torques_do_no_work():
    # qdot . (Mdot qdot / 2 - c) = 0: the skew-symmetry property of a Lagrangian system.
    model = FrogLegModel()
    rng = np.random.default_rng(7)
    phi = rng.uniform(*model.phi_range(), 50)
    theta = rng.uniform(-np.pi, np.pi, 50)
    q = np.stack([theta + phi, theta - phi], -1)
    qdot = rng.normal(size=(50, 2))
    mdot = model.inertia_matrix_derivative(phi) * (0.5 * (qdot[:, 0] - qdot[:, 1]))[:, None, None]
    power = (0.5 * np.einsum('ni,nij,nj->n', qdot, mdot, qdot)
             - np.einsum('ni,ni->n', qdot, model.coriolis(q, qdot)))
    np.testing.assert_allclose(power, 0.0, atol=1e-15)


def test_natural_frequency_is_lowest_mid_travel_and_alike_at_both_ends():
    # The designed shape of Fig. 4 (measured: 8.511 Hz at 220 mm, 7.447 Hz at 400 mm,
    # 8.442 Hz at 580 mm; the minimum, 7.436 Hz, is at 380 mm).
    model = FrogLegModel()
    r = np.linspace(0.22, 0.58, 361)
    f = model.natural_frequency(r)
    assert 0.36 <= r[np.argmin(f)] <= 0.42
    f_near, f_mid, f_far = model.natural_frequency(np.array([0.22, 0.40, 0.58]))
    np.testing.assert_allclose(f_near, f_far, rtol=0.02)
    assert f_mid < 0.9 * min(f_near, f_far)
    np.testing.assert_allclose([f_near, f_mid, f_far], [8.511, 7.447, 8.442], atol=1e-3)
    np.testing.assert_allclose(f, np.sqrt(153.0 / model.effective_inertia(r)) / (2 * np.pi),
                               rtol=1e-15)


@pytest.mark.parametrize('wafer', [pytest.param(WAFER, id='centred'),
                                   pytest.param(WAFER_OFFSET, id='offset')])
def test_a_wafer_on_the_blade_lowers_every_natural_frequency(wafer):
    bare, loaded = FrogLegModel(), FrogLegModel(wafer)
    r = np.linspace(0.22, 0.58, 37)
    assert np.all(loaded.natural_frequency(r) < bare.natural_frequency(r))
    assert np.all(loaded.theta_natural_frequency(r) < bare.theta_natural_frequency(r))
    # the wafer adds at least its translational inertia along r: m (dr/dq_r)^2 / 2
    phi = bare.half_angle(r)
    added = loaded.effective_inertia(r) - bare.effective_inertia(r)
    assert np.all(added >= 0.5 * 0.128 * bare.radial_jacobian(phi) ** 2 * (1 - 1e-12))


def test_damping_ratio_is_b_over_twice_sqrt_k_m():
    model = FrogLegModel()
    r = np.linspace(0.22, 0.58, 19)
    zeta = model.damping_ratio(r)
    np.testing.assert_allclose(zeta, 1.12 / (2 * np.sqrt(153.0 * model.effective_inertia(r))),
                               rtol=1e-15)
    # Table 1's coupling is well under-damped everywhere (0.171 to 0.196).
    assert np.all((zeta > 0.15) & (zeta < 0.2))


@pytest.mark.parametrize('k_r, b_r', [(0.0, 1.0), (-1.0, 1.0), (math.nan, 1.0), (153.0, -0.1),
                                      (153.0, math.inf)])
def test_nonphysical_radial_stiffness_or_damping_is_rejected(k_r, b_r):
    with pytest.raises(ValueError, match='radial_'):
        FrogLegModel(radial_stiffness=k_r, radial_damping=b_r)
