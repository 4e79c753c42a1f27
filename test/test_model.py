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

"""Tests for frogleg_ros.core.model: kinematics, Jacobians and the inertia matrix (Eqs. 2-5).

The references are independent of the module: body positions are rebuilt here from the geometry
in the module docstring and differentiated numerically, and the kinetic energy is summed body by
body from those finite-difference velocities.
"""

import math

import numpy as np
import pytest

from frogleg_ros.core.model import (blade_coordinates, FrogLegModel, motor_angles, payload_model,
                                    T, T_INV)
from frogleg_ros.core.robot_description import ConfigError, RobotDescription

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
# A payload given by its mass alone (a point mass), and one by its inertia alone: either makes
# it a body of its own.
POINT_MASS = DEFAULT.replace(payload_mass=0.128)
INERTIA_ONLY = DEFAULT.replace(payload_inertia=1.44e-3)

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


def body_energy(desc: RobotDescription, q: np.ndarray, qdot: np.ndarray) -> float:
    """Kinetic energy [J] of the bodies at q moving at qdot: sum m |v|^2 / 2 + I w^2 / 2.

    v and w by central differences of body_poses along q(t) = q + qdot t.
    """
    vel = (body_poses(desc, *(q + FD_STEP * qdot))
           - body_poses(desc, *(q - FD_STEP * qdot))) / (2 * FD_STEP)
    return sum(0.5 * m * (v[0] ** 2 + v[1] ** 2) + 0.5 * i * v[2] ** 2
               for v, (m, i) in zip(vel, body_inertias(desc)))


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
    with pytest.raises(ValueError, match=r"r = \[0\.9\] m is beyond the arm's reach; keep r in "
                                         r'\[0\.22, 0\.58\] m'):
        model.half_angle(0.9)


@pytest.mark.parametrize('r', [math.nan, math.inf, -math.inf])
def test_a_blade_position_that_is_not_a_number_is_refused_not_solved(r):
    with pytest.raises(ValueError, match='beyond the arm'):
        FrogLegModel().half_angle(r)


def test_the_refusal_names_the_positions_beyond_reach_and_at_most_three():
    model = FrogLegModel()
    with pytest.raises(ValueError, match=r'^r = \[0\.9\] m is beyond'):
        model.half_angle([0.3, 0.9, 0.4])
    with pytest.raises(ValueError, match=r'r = \[0\.9  0\.95 1\.  \] m is beyond'):
        model.half_angle([0.9, 0.95, 1.0, 1.1])


def test_the_straight_arm_is_the_edge_of_reach_not_beyond_it():
    # a = b, c = 0, d = 0: the straight arm puts the blade at r = a + b with phi = 0 exactly
    # (every number on the way is a power of two), the farthest reach, still reachable.
    straight = FrogLegModel(RobotDescription(upper_arm_length=0.25, forearm_length=0.25,
                                             wrist_half_spacing=0.0, blade_offset=0.0,
                                             r_min=0.15, r_max=0.45))
    assert straight.half_angle(0.5) == 0.0
    with pytest.raises(ValueError, match=r'r = \[0\.6\] m is beyond'):
        straight.half_angle([0.5, 0.6])


@pytest.mark.parametrize('method, arguments', [
    ('radial_position', 'phi'), ('radial_jacobian', 'phi'), ('radial_hessian', 'phi'),
    ('half_angle', 'r'), ('inertia_matrix_derivative', 'phi'), ('transformed_inertia', 'phi'),
    ('effective_inertia_at_phi', 'phi'), ('bar_inertia_terms', 'phi'),
    ('coriolis', 'q, qdot')])
def test_single_precision_input_is_computed_in_double_precision(method, arguments):
    # Computed in float32, r(phi) moves by up to 68 nm (measured): a tenth of the micrometre
    # residuals the compensator is scored on. Every entry point computes in float64 whatever
    # it is given, so a float32 array gives the float64 result of the same numbers.
    model = FrogLegModel(WAFER_OFFSET)
    phi = np.linspace(*model.phi_range(), 11).astype(np.float32)
    q = np.stack([0.3 + phi, 0.3 - phi], -1)
    given = {'phi': (phi,), 'r': (np.linspace(0.22, 0.58, 11, dtype=np.float32),),
             'q, qdot': (q, np.float32([0.7, -1.3]))}[arguments]
    single = np.asarray(getattr(model, method)(*given))
    double = np.asarray(getattr(model, method)(*(np.asarray(x, np.float64) for x in given)))
    assert single.dtype == np.float64
    np.testing.assert_array_equal(single, double)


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
                                  pytest.param(WAFER_OFFSET, id='offset wafer'),
                                  pytest.param(POINT_MASS, id='point mass'),
                                  pytest.param(INERTIA_ONLY, id='inertia only')])
@pytest.mark.parametrize('r, theta', POSES)
def test_inertia_matrix_is_twice_the_kinetic_energy_of_the_bodies(desc, r, theta):
    # T = sum 1/2 m |v|^2 + 1/2 I w^2 with v, w from finite differences along q(t) = q + qdot t.
    model = FrogLegModel(desc)
    q = np.array(retainer_angles(model, min(r, desc.r_max), theta))
    for qdot in ([1.0, -1.0], [1.0, 1.0], [0.7, -0.2], [-0.3, 1.1]):
        qdot = np.array(qdot)
        energy = body_energy(desc, q, qdot)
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


@pytest.mark.parametrize('k_r, b_r, refusal', [
    (0.0, 1.0, 'radial_stiffness = 0.0 N m/rad must be finite and > 0'),
    (-1.0, 1.0, 'radial_stiffness = -1.0 N m/rad must be finite and > 0'),
    (math.nan, 1.0, 'radial_stiffness = nan N m/rad must be finite and > 0'),
    (153.0, -0.1, r'radial_damping = -0.1 N m s/rad must be finite and >= 0'),
    (153.0, math.inf, r'radial_damping = inf N m s/rad must be finite and >= 0')])
def test_nonphysical_radial_stiffness_or_damping_is_rejected(k_r, b_r, refusal):
    with pytest.raises(ValueError, match=f'^{refusal}$'):
        FrogLegModel(radial_stiffness=k_r, radial_damping=b_r)


@pytest.mark.parametrize('k_r, b_r', [(0.5, 1.12), (153.0, 0.0), (153.0, 0.5)])
def test_a_soft_or_undamped_coupling_is_a_model(k_r, b_r):
    # robot.coupling_stiffness may be as low as 1e-3 N m/rad and the damping 0: any K_r > 0
    # and B_r >= 0 is a physical coupling (an undamped one never settles: zeta = 0).
    model = FrogLegModel(radial_stiffness=k_r, radial_damping=b_r)
    assert (model.radial_stiffness, model.radial_damping) == (k_r, b_r)
    np.testing.assert_allclose(model.damping_ratio(0.4),
                               b_r / (2 * math.sqrt(k_r * model.effective_inertia(0.4))),
                               rtol=1e-15)


def test_with_coupling_is_the_same_arm_with_other_k_r_and_b_r():
    arm = FrogLegModel(LONG_FOREARM)
    identified = arm.with_coupling(152.94, 1.118)
    assert identified.description == LONG_FOREARM
    assert (identified.radial_stiffness, identified.radial_damping) == (152.94, 1.118)
    assert (arm.radial_stiffness, arm.radial_damping) == (153.0, 1.12)
    with pytest.raises(ValueError, match='radial_damping = -1'):
        arm.with_coupling(152.94, -1.0)


def test_payload_model_puts_the_mass_on_the_blade_and_keeps_the_couplings():
    # a point mass m at the blade reference point adds m (dr/dphi)^2 / 2 to M_r
    identified = FrogLegModel(LONG_FOREARM, radial_stiffness=152.94, radial_damping=1.118)
    loaded = payload_model(identified, 0.128)
    assert loaded.description == LONG_FOREARM.replace(payload_mass=0.128)
    assert (loaded.radial_stiffness, loaded.radial_damping) == (152.94, 1.118)
    r = np.linspace(LONG_FOREARM.r_min, LONG_FOREARM.r_max, 7)
    dr = identified.radial_jacobian(identified.half_angle(r))
    np.testing.assert_allclose(loaded.effective_inertia(r) - identified.effective_inertia(r),
                               0.5 * 0.128 * dr ** 2, rtol=1e-12)
    # the same payload again, or none on an arm without one, is the model itself
    assert payload_model(identified, 0) is identified
    assert payload_model(loaded, 0.128) is loaded
    unloaded = payload_model(loaded, 0.0)
    assert unloaded.description == LONG_FOREARM


@pytest.mark.parametrize('mass, error, refusal', [
    (-0.1, ConfigError, r'robot.payload_mass = -0.1 kg'), (101.0, ConfigError, 'payload_mass'),
    ('heavy', ValueError, r"^payload_mass = 'heavy' is not a number; give the payload in kg$"),
    (True, ValueError, r'^payload_mass = True is not a number'),
    (None, ValueError, r'^payload_mass = None is not a number')])
def test_a_payload_that_is_not_a_mass_in_range_is_refused(mass, error, refusal):
    with pytest.raises(error, match=refusal):
        payload_model(FrogLegModel(), mass)


# ---------------------------------------------------------------------- Eqs. 4-5 from energies
def bar_energies(desc: RobotDescription, phi: float) -> tuple[float, float, float]:
    """(M_r, M_theta, M_rtheta) of Eq. 4 from the bodies' kinetic energy at half angle phi.

    M_bar = T M T^-1 = M_c / 2, M_c the kinetic-energy matrix in (phi, theta), so M_r is the
    energy at phi_dot = 1 rad/s (qdot = T^-1 (1, 0) = (1, -1)), M_theta the energy at
    theta_dot = 1 rad/s (qdot = (1, 1)), and the cross term is what both at once add.
    """
    q = np.array([0.4 + phi, 0.4 - phi])
    m_r = body_energy(desc, q, np.array([1.0, -1.0]))
    m_t = body_energy(desc, q, np.array([1.0, 1.0]))
    both = body_energy(desc, q, np.array([2.0, 0.0]))
    return m_r, m_t, 0.5 * (both - m_r - m_t)


@pytest.mark.parametrize('desc', [pytest.param(DEFAULT, id='default'),
                                  pytest.param(LONG_UPPER_ARM, id='a>b'),
                                  pytest.param(WAFER_OFFSET, id='offset wafer')])
def test_bar_inertia_terms_are_the_kinetic_energies_and_their_derivatives(desc):
    model = FrogLegModel(desc)
    phi = workspace_phis(model, 9)
    m_r, m_t, m_rt, dm_r, dm_t, dm_rt = model.bar_inertia_terms(phi)
    expected = np.array([bar_energies(desc, p) for p in phi]).T
    # against the finite-difference energies: 7.4e-10 relative at most (measured), the cross
    # term within 2.1e-10 of M_theta
    np.testing.assert_allclose(m_r, expected[0], rtol=3e-9)
    np.testing.assert_allclose(m_t, expected[1], rtol=3e-9)
    np.testing.assert_allclose(m_rt, expected[2], rtol=0, atol=1e-9 * expected[1].max())
    # the complex-step derivatives against central differences: 3.2e-9 relative at most
    # (measured; d2r/dphi2 of the a > b arm near its singular pose), 1.8e-12 kg m^2/rad absolute
    h = FD_STEP
    ahead, behind = model.bar_inertia_terms(phi + h), model.bar_inertia_terms(phi - h)
    for k, got in enumerate((dm_r, dm_t, dm_rt)):
        np.testing.assert_allclose(got, (ahead[k] - behind[k]) / (2 * h), rtol=1e-8,
                                   atol=1e-10)
    assert m_r.shape == m_t.shape == dm_rt.shape == phi.shape


def test_only_an_off_axis_payload_couples_r_and_theta():
    phi = np.linspace(*FrogLegModel().phi_range(), 5)
    assert np.max(np.abs(FrogLegModel().bar_inertia_terms(phi)[2])) < 1e-15
    assert np.max(np.abs(FrogLegModel().bar_inertia_terms(phi)[5])) < 1e-14
    # a wafer 10 mm off the axis: M_rtheta = -m y0 (dr/dphi) / 2 (0.26e-3 to 0.34e-3 kg m^2)
    m_rt = FrogLegModel(WAFER_OFFSET).bar_inertia_terms(phi)[2]
    np.testing.assert_allclose(m_rt, 0.5 * 0.128 * -0.01 * FrogLegModel().radial_jacobian(phi),
                               rtol=1e-12)


@pytest.mark.parametrize('desc', [pytest.param(DEFAULT, id='default'),
                                  pytest.param(LONG_FOREARM, id='a<b'),
                                  pytest.param(WAFER_OFFSET, id='offset wafer')])
def test_the_whole_arm_turning_about_o_has_the_theta_inertia_and_frequency(desc):
    # Turning everything about O at 1 rad/s stores M_theta; a turn delta twists both couplings
    # by delta (theta stiffness 2 K), against 2 M_theta: f_theta = sqrt(K / M_theta) / 2 pi.
    model = FrogLegModel(desc)
    r = np.linspace(desc.r_min, desc.r_max, 7)
    energy = np.array([bar_energies(desc, p)[1] for p in model.half_angle(r)])
    # 1.7e-10 relative at most (measured)
    np.testing.assert_allclose(model.theta_inertia(r), energy, rtol=1e-9)
    np.testing.assert_allclose(model.theta_natural_frequency(r),
                               np.sqrt(2 * 153.0 / (2 * energy)) / (2 * np.pi), rtol=1e-9)
    assert isinstance(model.theta_inertia(0.4), float)
    assert model.theta_inertia(0.4) == model.theta_inertia(np.array([0.4]))[0]


@pytest.mark.parametrize('desc', [pytest.param(d, id=i) for d, i in (
    (DEFAULT, 'default'), (LONG_UPPER_ARM, 'a>b'), (EQUAL_ARMS, 'a=b, c=0'),
    (WAFER, 'wafer'), (WAFER_OFFSET, 'offset wafer'), (POINT_MASS, 'point mass'),
    (INERTIA_ONLY, 'inertia only'))])
def test_effective_inertia_from_phi_is_the_one_from_r_to_the_last_bit(desc):
    # The LTV controller's fast path: the same sum over the same bodies, exactly.
    model = FrogLegModel(desc)
    r = np.linspace(desc.r_min, desc.r_max, 101)
    phi = model.half_angle(r)
    assert np.array_equal(model.effective_inertia_at_phi(phi), model.effective_inertia(r))
    assert model.effective_inertia_at_phi(phi[40]) == model.effective_inertia(r[40])
    assert isinstance(model.effective_inertia_at_phi(phi[40]), float)
    assert model.effective_inertia_at_phi(phi.reshape(1, -1, 1)).shape == (1, 101, 1)


# ------------------------------------------------------------------ Eq. 3
def test_motor_angles_invert_eq3():
    phi = np.array([0.3, 0.9, 1.2])
    theta = np.array([-1.0, 0.0, 2.5])
    q = motor_angles(phi, theta)
    np.testing.assert_allclose(q, np.stack([theta + phi, theta - phi], axis=1), rtol=1e-15)
    back = blade_coordinates(q)
    np.testing.assert_allclose(back[0], phi, rtol=1e-15)
    np.testing.assert_allclose(back[1], theta, rtol=0, atol=1e-15)
