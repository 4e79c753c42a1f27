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

"""The goal -> command compute path's short cuts give what the long way gives.

Each fast path (issue 12.3) against the computation it replaces: M_r from phi against M_r from
r (to the bit), the cached supports of the FBS basis against fresh ones (to the bit), the FBS
solution against an SVD least squares of the dense Eq. 8, the command's CDR bytes written from
arrays against rclpy's serialization of the message, and the reference's sampled positions
against the full interpolation.
"""

from cdr_checks import rosbags_cdr
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from scipy.interpolate import BSpline
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.compensation import fbs as fbs_module
from frogleg_ros.compensation.fbs import discretize, fbs, FBSSettings, filter_ltv
from frogleg_ros.core.interpolation import JointSpline
from frogleg_ros.core.messages import arrays_to_trajectory, trajectory_bytes
from frogleg_ros.core.model import FrogLegModel, payload_model
from frogleg_ros.core.wire import read_joint_trajectory
from frogleg_ros.planning.trajectory import plan_move, sample

DT = 0.001


@pytest.fixture(scope='module')
def model(repo_root) -> FrogLegModel:
    return FrogLegModel.from_params_file(repo_root / 'config' / 'frogleg.yaml',
                                         repo_root / 'config' / 'identified.yaml')


@pytest.mark.parametrize('payload', [0.0, 0.128])
def test_inertia_from_phi_is_the_inertia_from_r_to_the_bit(model, payload):
    m = payload_model(model, payload)
    r = np.linspace(m.description.r_min, m.description.r_max, 1001)
    assert np.array_equal(m.effective_inertia_at_phi(m.half_angle(r)), m.effective_inertia(r))
    assert m.effective_inertia_at_phi(m.half_angle(0.4)) == m.effective_inertia(0.4)


def _accurate_fbs(phi, m_r, k, b, settings, knots):
    """Eq. 8 on the dense Psi~ (filter_ltv of every basis column) by an SVD least squares,
    which rounds like sqrt(cond) of the normal equations that fbs solves."""
    n = phi.size
    psi = BSpline.design_matrix(np.arange(n) * DT, knots, settings.degree).toarray()
    a1, a2, b0, b1, b2 = discretize(m_r, k, b, DT, settings.discretization)
    filtered = filter_ltv(psi, a1, a2, b1, b2, b0)
    fixed, n_c = settings.fixed, psi.shape[1]
    dev = phi - phi[0]
    target = dev - filtered[:, n_c - fixed:] @ np.full(fixed, dev[-1])
    free, *_ = np.linalg.lstsq(filtered[:, fixed:n_c - fixed], target, rcond=None)
    return phi[0] + np.concatenate([np.zeros(fixed), free, np.full(fixed, dev[-1])])


@pytest.mark.parametrize('move', [(0.22, 0.58), (0.58, 0.22), (0.30, 0.50), (0.58, 0.579)])
@pytest.mark.parametrize('method', ['zoh', 'foh'])
@pytest.mark.parametrize('degree, spacing', [(5, 0.02), (3, 0.01)])
def test_fbs_is_the_least_squares_of_eq8_to_rounding(model, move, method, degree, spacing):
    r = sample(plan_move(*move), DT, 0.5).position
    phi, m_r = model.half_angle(r), model.effective_inertia(r)
    settings = FBSSettings(degree=degree, knot_spacing=spacing, discretization=method)
    result = fbs(phi, m_r, model.radial_stiffness, model.radial_damping, DT, settings)
    expected = _accurate_fbs(phi, m_r, model.radial_stiffness, model.radial_damping, settings,
                             result.knots)
    # measured: at most 7.6e-11 rad (the code before the structured gram: 1.7e-10)
    np.testing.assert_allclose(result.coefficients, expected, rtol=0, atol=3e-10)


def test_cached_supports_carry_nothing_from_one_move_to_the_next(model):
    """Two moves of the same length share the cached basis and supports; the second one's
    command is the one computed with nothing cached."""
    k, b = model.radial_stiffness, model.radial_damping
    out, back = (sample(plan_move(*m), DT, 0.5).position for m in ((0.22, 0.58), (0.58, 0.22)))
    assert out.size == back.size
    fbs(model.half_angle(out), model.effective_inertia(out), k, b, DT)
    warm = fbs(model.half_angle(back), model.effective_inertia(back), k, b, DT)
    fbs_module._supports_cached.cache_clear()
    fbs_module._basis_cached.cache_clear()
    cold = fbs(model.half_angle(back), model.effective_inertia(back), k, b, DT)
    for name in ('command', 'prediction', 'coefficients', 'knots'):
        assert np.array_equal(getattr(warm, name), getattr(cold, name)), name


@pytest.mark.parametrize('n_joints', [1, 2, 3])
@pytest.mark.parametrize('n_points', [0, 1, 2, 121])
@pytest.mark.parametrize('frame_id', ['', 'frogleg_base'])
@pytest.mark.parametrize('derivatives', ['pva', 'pv', 'p'])
def test_trajectory_bytes_are_the_serialized_message(n_joints, n_points, frame_id, derivatives):
    rng = np.random.default_rng(n_joints * 1000 + n_points)
    t = np.sort(rng.uniform(0.0, 3.0, n_points))
    p = rng.standard_normal((n_points, n_joints))
    v = rng.standard_normal(p.shape) if 'v' in derivatives else None
    a = rng.standard_normal(p.shape) if 'a' in derivatives else None
    joints = [f'joint_{i}' for i in range(n_joints)]
    msg = arrays_to_trajectory(0.0, joints, t, p, v, a, frame_id=frame_id)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1_765_000_000, 123_456_789
    data = trajectory_bytes(msg.header.stamp, joints, t, p, v, a, frame_id=frame_id)
    assert data == rosbags_cdr(msg)
    assert deserialize_message(data, JointTrajectory) == msg
    view = read_joint_trajectory(data)
    assert [pt.positions for pt in view.points] == [tuple(row) for row in p.tolist()]


def test_sampled_reference_positions_are_the_interpolation_to_the_bit():
    profile = plan_move(0.22, 0.58)
    t = np.linspace(0.0, profile.duration, 9)
    states = profile.evaluate(t)
    p = np.column_stack([states[0], np.full(t.size, 0.3)])
    v = np.column_stack([states[1], np.zeros(t.size)])
    a = np.column_stack([states[2], np.zeros(t.size)])
    spline = JointSpline(t, p, v, a)
    query = np.arange(-5, 2500) * DT
    assert np.array_equal(spline.position(query), spline(query)[0])
