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

"""Tests for frogleg_ros.compensation.fbs: Eq. 9 discretised to Eq. 10, the filtered basis and Eqs.
7-8.

References are independent of the module: ``scipy.signal.cont2discrete`` for the
discretisation, ``scipy.signal.lfilter`` and a plain Python loop over Eq. 10 for the filter,
dense matrix products for the structured normal equations.
"""

import gc

import numpy as np
import pytest
from scipy import signal, sparse
from scipy.integrate import solve_ivp

from frogleg_ros.compensation.fbs import (basis_matrix, discretize, fbs, FBSSettings, filter_ltv,
                                          filtered_basis, FilteredBasis, foh_coefficients,
                                          force_coefficients, forced_response, knot_vector,
                                          predict, zoh_coefficients)
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.planning.trajectory import chain, plan_move, sample

DT = 0.001
METHODS = ('zoh', 'foh')


@pytest.fixture(scope='module')
def model(repo_root) -> FrogLegModel:
    """The controller's model: Table 1 geometry with the identified K_r, B_r."""
    return FrogLegModel.from_params_file(repo_root / 'config' / 'frogleg.yaml',
                                         repo_root / 'config' / 'identified.yaml')


@pytest.fixture(scope='module')
def full_move(model):
    """The paper's 220 -> 580 mm extension: (reference, phi_d [rad], M_r(q_r,d) [kg m^2])."""
    traj = sample(plan_move(0.22, 0.58), DT, 0.5)
    return traj, model.half_angle(traj.position), model.effective_inertia(traj.position)


def k_b(model):
    return model.radial_stiffness, model.radial_damping


def continuous_reference(m, k, b, method):
    """Eq. 9 discretised by scipy: (b0, b1, b2), (1, a1, a2)."""
    num, den, _ = signal.cont2discrete(([b, k], [m, b, k]), DT, method=method)
    return np.ravel(num), np.ravel(den)


# ------------------------------------------------------------------ Eq. 9 -> Eq. 10
# M_r [kg m^2] with K_r = 152.94 N m/rad and B_r = 1.118 N m s/rad: the robot's range (damping
# ratio 0.17-0.20), a light and a heavy arm, a heavily damped one (zeta = 0.83), the critically
# damped value B^2/(4K) and over-damped ones (zeta = 4.5 and 32, where the complex w_d of the
# closed form becomes real hyperbolic functions).
INERTIAS = [
    pytest.param(0.0535, id='M_r at 220 mm'),
    pytest.param(0.0699, id='M_r near 400 mm'),
    pytest.param(0.5, id='heavy, zeta 0.06'),
    pytest.param(0.003, id='heavily damped, zeta 0.83'),
    pytest.param('critical', id='critically damped'),
    pytest.param('w_d 0.5', id='just over-damped, |w_d| = 0.5 rad/s'),
    pytest.param(1e-4, id='over-damped, zeta 4.5'),
    pytest.param(2e-6, id='over-damped, zeta 32'),
]


def _inertia(value, k, b):
    if value == 'critical':
        return b * b / (4.0 * k)
    if value == 'w_d 0.5':     # sigma^2 - K/M = 0.25 1/s^2: B^2/4 - K M - 0.25 M^2 = 0
        return (np.sqrt(k * k + 0.25 * b * b) - k) / 0.5
    return value


@pytest.mark.parametrize('m', INERTIAS)
def test_zoh_coefficients_are_scipy_zero_order_hold_of_eq9(model, m):
    k, b = k_b(model)
    m = _inertia(m, k, b)
    num, den = continuous_reference(m, k, b, 'zoh')
    a1, a2, b1, b2 = zoh_coefficients(m, k, b, DT)
    # the closed form loses a few digits to e^(-sigma h) cosh(w h) when over-damped
    np.testing.assert_allclose([1.0, a1, a2], den, rtol=0, atol=1e-13)
    np.testing.assert_allclose([0.0, b1, b2], num, rtol=0, atol=1e-13)


@pytest.mark.parametrize('m', INERTIAS)
def test_foh_coefficients_are_scipy_first_order_hold_of_eq9(model, m):
    k, b = k_b(model)
    m = _inertia(m, k, b)
    num, den = continuous_reference(m, k, b, 'foh')
    a1, a2, b0, b1, b2 = foh_coefficients(m, k, b, DT)
    np.testing.assert_allclose([1.0, a1, a2], den, rtol=0, atol=1e-13)
    np.testing.assert_allclose([b0, b1, b2], num, rtol=0, atol=1e-13)


@pytest.mark.parametrize('method', METHODS)
def test_vectorised_discretisation_equals_scipy_elementwise(model, method):
    k, b = k_b(model)
    m = np.array([0.0535, 0.0620, 0.0699, 0.003, 1e-4, 0.5])
    a1, a2, b0, b1, b2 = discretize(m, k, b, DT, method)
    assert a1.shape == m.shape
    # over-damped values among them take the complex w_d path; the coefficients stay real
    assert all(c.dtype == np.float64 for c in (a1, a2, b0, b1, b2))
    for i, mi in enumerate(m):
        num, den = continuous_reference(mi, k, b, method)
        np.testing.assert_allclose([1.0, a1[i], a2[i]], den, rtol=0, atol=1e-13)
        np.testing.assert_allclose([b0[i], b1[i], b2[i]], num, rtol=0, atol=1e-13)


@pytest.mark.parametrize('method', METHODS)
@pytest.mark.parametrize('m', [0.0535, 0.0699, 0.003, 1e-4])
def test_discrete_dc_gain_is_one_as_eq9_has_g_of_zero_one(model, method, m):
    k, b = k_b(model)
    a1, a2, b0, b1, b2 = discretize(m, k, b, DT, method)
    np.testing.assert_allclose((b0 + b1 + b2) / (1.0 + a1 + a2), 1.0, rtol=1e-12)


def test_zoh_step_response_is_the_sampled_continuous_step_response(model):
    # A step is piecewise constant, so the zero-order hold is exact at the samples:
    # y(t) = 1 - e^(-sigma t) (cos w_d t - sigma / w_d sin w_d t), sigma = B / 2M.
    k, b = k_b(model)
    m = 0.0620
    a1, a2, b1, b2 = zoh_coefficients(m, k, b, DT)
    n = 800
    y = signal.lfilter([0.0, b1, b2], [1.0, a1, a2], np.ones(n))
    t = np.arange(n) * DT
    sigma = b / (2.0 * m)
    wd = np.sqrt(k / m - sigma ** 2)
    exact = 1.0 - np.exp(-sigma * t) * (np.cos(wd * t) - sigma / wd * np.sin(wd * t))
    np.testing.assert_allclose(y, exact, rtol=0, atol=1e-12)


def test_predict_by_default_is_eq10_as_the_paper_writes_it(model):
    # predict's default hold is the zero-order hold, exact for a command that steps at one
    # sample and is held: the output is the continuous step response one period late.
    # Measured 3.8e-14 (the first-order hold misses it by 2.1e-2).
    k, b = k_b(model)
    m, n = 0.0620, 800
    command = np.ones(n)
    command[0] = 0.0
    t = (np.arange(n) - 1) * DT
    sigma = b / (2.0 * m)
    wd = np.sqrt(k / m - sigma ** 2)
    exact = np.where(t >= 0, 1.0 - np.exp(-sigma * t) * (np.cos(wd * t)
                                                         - sigma / wd * np.sin(wd * t)), 0.0)
    np.testing.assert_allclose(predict(command, m, k, b, DT), exact, rtol=0, atol=1e-12)


def test_discretize_by_default_is_the_zero_order_hold_of_eq10(model):
    k, b = k_b(model)
    a1, a2, b0, b1, b2 = discretize(0.0620, k, b, DT)
    assert b0 == 0.0
    assert (a1, a2, b1, b2) == zoh_coefficients(0.0620, k, b, DT)


@pytest.mark.parametrize('bad', [0.0, -0.06, np.nan, np.inf])
def test_non_physical_inertia_is_rejected(model, bad):
    k, b = k_b(model)
    for method in METHODS:
        with pytest.raises(ValueError, match='^M_r must be finite and > 0$'):
            discretize(np.array([0.06, bad]), k, b, DT, method)


def test_unknown_discretisation_is_rejected_by_name():
    with pytest.raises(ValueError, match="'tustin'"):
        discretize(0.06, 153.0, 1.12, DT, 'tustin')
    with pytest.raises(ValueError, match='zoh'):
        FBSSettings(discretization='tustin')


# ------------------------------------------------------------------ Eq. 5 driven by a force
@pytest.mark.parametrize('m', INERTIAS)
def test_force_coefficients_are_scipy_zero_order_hold_of_eq5(model, m):
    # H(s) = 1 / (M_r s^2 + B_r s + K_r): the retainer pushed by a force, not by the motors
    k, b = k_b(model)
    m = _inertia(m, k, b)
    num, den, _ = signal.cont2discrete(([1.0], [m, b, k]), DT, method='zoh')
    a1, a2, b1, b2 = force_coefficients(m, k, b, DT)
    np.testing.assert_allclose([1.0, a1, a2], np.ravel(den), rtol=0, atol=1e-13)
    # measured: within 3.5e-10 of the largest numerator term (M_r = 0.5, where b1 ~ 1e-6)
    num = np.ravel(num)
    np.testing.assert_allclose([0.0, b1, b2], num, rtol=0, atol=1e-9 * np.abs(num).max())
    # a constant force F deflects the spring by F / K_r
    np.testing.assert_allclose((b1 + b2) / (1.0 + a1 + a2), 1.0 / k, rtol=1e-9)


def _force(t):
    """A smooth force [N m] that is still acting at the end of the record."""
    return np.sin(7.0 * t) + 0.5 * t


def _forced_reference(t, inertia, k, b):
    """M_r(t) q'' + B_r q' + K_r q = f(t) from rest, by scipy's 8th-order integrator."""
    def rhs(tt, x):
        return [x[1], (_force(tt) - b * x[1] - k * x[0]) / inertia(tt)]
    return solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0], t_eval=t, method='DOP853', rtol=1e-12,
                     atol=1e-15).y[0]


def test_forced_response_is_eq5_to_second_order_in_the_period(model):
    # The force held at the mean of each period's end samples: the error falls 4x when the
    # period halves. Measured with M_r = 0.06: 6.25e-7 rad at 2 ms, 1.56e-7 rad at 1 ms (the
    # response peaks at 7.5e-3 rad), a ratio of 4.00.
    k, b = k_b(model)
    errors = []
    for dt in (0.002, 0.001):
        t = np.arange(0.0, 0.4 + dt / 2, dt)
        q = forced_response(_force(t), 0.06, k, b, dt)
        ref = _forced_reference(t, lambda tt: 0.06, k, b)
        assert q.shape == t.shape and q[0] == 0.0
        errors.append(np.max(np.abs(q - ref)))
    assert errors[1] < 5e-7
    assert 3.5 < errors[0] / errors[1] < 4.5


def test_forced_response_is_causal_and_takes_a_force_given_as_integers(model):
    # the response up to a sample depends on the force up to that sample only: a record cut
    # short gives the same samples as the long one (the last period's hold included); and a
    # step of 1 N m written as integers is that step
    k, b = k_b(model)
    t = np.arange(401) * DT
    f = _force(t)
    long = forced_response(f, 0.06, k, b, DT)
    for n in (400, 250, 3):
        np.testing.assert_array_equal(forced_response(f[:n], 0.06, k, b, DT), long[:n])
    step = np.ones(200, dtype=int)
    step[:50] = 0
    np.testing.assert_array_equal(forced_response(step, 0.06, k, b, DT),
                                  forced_response(step.astype(float), 0.06, k, b, DT))


def test_forced_response_steps_with_each_samples_inertia(model):
    # M_r along the samples (as it varies along a move): each step with that step's M_r, the
    # same to the bit as a scalar when M_r is constant. Measured against the ODE with M_r(t):
    # 9.5e-7 rad at 1 ms (the frozen M_r per period makes it first order in the period).
    k, b = k_b(model)
    t = np.arange(401) * DT

    def inertia(tt):
        return 0.0535 + 0.04 * np.sin(3.0 * tt) ** 2
    q = forced_response(_force(t), inertia(t), k, b, DT)
    ref = _forced_reference(t, inertia, k, b)
    assert np.max(np.abs(q - ref)) < 3e-6
    assert np.array_equal(forced_response(_force(t), np.full(t.size, 0.06), k, b, DT),
                          forced_response(_force(t), 0.06, k, b, DT))


# ------------------------------------------------------------------ Eq. 10 as a filter
@pytest.mark.parametrize('method', METHODS)
@pytest.mark.parametrize('m', [0.0535, 0.0699, 0.003])
def test_constant_coefficient_filter_is_lfilter_on_random_inputs(model, method, m):
    k, b = k_b(model)
    a1, a2, b0, b1, b2 = discretize(m, k, b, DT, method)
    u = np.random.default_rng(7).standard_normal((1500, 4))
    expected = signal.lfilter([b0, b1, b2], [1.0, a1, a2], u, axis=0)
    np.testing.assert_allclose(filter_ltv(u, a1, a2, b1, b2, b0), expected, rtol=0,
                               atol=1e-12 * np.abs(expected).max())
    np.testing.assert_allclose(filter_ltv(u[:, 0], a1, a2, b1, b2, b0), expected[:, 0],
                               rtol=0, atol=1e-12 * np.abs(expected).max())


def test_filtering_no_columns_gives_no_columns(model):
    # an (N, 0) input once crashed the process: LAPACK's banded solve with no right-hand side
    a1, a2, b0, b1, b2 = discretize(0.0620, *k_b(model), DT, 'foh')
    for _ in range(3):
        assert filter_ltv(np.zeros((50, 0)), a1, a2, b1, b2, b0).shape == (50, 0)
    gc.collect()


def eq10_loop(u, a1, a2, b0, b1, b2):
    """Eq. 10 one time step at a time with that step's coefficients, from rest."""
    y = np.zeros_like(u)
    for i in range(u.shape[0]):
        y[i] = b0[i] * u[i]
        if i >= 1:
            y[i] += -a1[i] * y[i - 1] + b1[i] * u[i - 1]
        if i >= 2:
            y[i] += -a2[i] * y[i - 2] + b2[i] * u[i - 2]
    return y


@pytest.mark.parametrize('method', METHODS)
def test_ltv_filter_is_eq10_stepped_with_each_rows_coefficients(model, full_move, method):
    k, b = k_b(model)
    _, _, m_r = full_move
    m_r = m_r[:600:3]                       # M_r changing fast: every third sample of the move
    coef = discretize(m_r, k, b, DT, method)
    u = np.random.default_rng(3).standard_normal(m_r.size)
    expected = eq10_loop(u, *coef)
    a1, a2, b0, b1, b2 = coef
    np.testing.assert_allclose(filter_ltv(u, a1, a2, b1, b2, b0), expected, rtol=0,
                               atol=1e-12 * np.abs(expected).max())


@pytest.mark.parametrize('duration, spacing, intervals', [
    (1.2, 0.02, 60), (2.4, 0.02, 120), (0.3, 0.1, 3), (1.21, 0.02, 61), (0.005, 0.02, 1)])
def test_knot_vector_is_clamped_with_the_spacing_or_just_under_it(duration, spacing, intervals):
    # a whole number of intervals (up to rounding: 0.3 / 0.1 = 2.9999999999999996) keeps the
    # spacing; otherwise one interval more, each a little shorter; never none
    settings = FBSSettings(knot_spacing=spacing)
    knots = knot_vector(duration, settings)
    p = settings.degree
    np.testing.assert_array_equal(knots[:p + 1], 0.0)
    np.testing.assert_array_equal(knots[-p - 1:], duration)
    inner = knots[p:-p]
    assert inner.size == intervals + 1
    np.testing.assert_allclose(np.diff(inner), duration / intervals, rtol=1e-12)


def move_basis(full_move, settings=FBSSettings()):
    traj, _, _ = full_move
    t = np.arange(traj.position.size) * DT
    return basis_matrix(t, knot_vector(t[-1], settings), settings.degree)


@pytest.mark.parametrize('method', METHODS)
def test_filtered_bspline_basis_of_a_fixed_model_is_lfilter_of_each_column(
        model, full_move, method):
    k, b = k_b(model)
    psi = move_basis(full_move)
    n = psi.shape[0]
    a1, a2, b0, b1, b2 = discretize(0.0620, k, b, DT, method)
    expected = signal.lfilter([b0, b1, b2], [1.0, a1, a2], psi.toarray(), axis=0)
    fb = FilteredBasis(psi, *(np.full(n, c) for c in (a1, a2, b1, b2, b0)))
    assert fb._dense is None, 'expected the structured (support + rank-2 tail) form'
    scale = np.abs(expected).max()
    np.testing.assert_allclose(fb.dense(), expected, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(filter_ltv(psi.toarray(), a1, a2, b1, b2, b0), expected,
                               rtol=0, atol=1e-12 * scale)


@pytest.fixture(scope='module', params=METHODS)
def ltv_basis(request, model, full_move):
    """(structured Psi~, dense filter_ltv Psi~) for M_r along the 220 -> 580 mm move."""
    k, b = k_b(model)
    _, _, m_r = full_move
    psi = move_basis(full_move)
    a1, a2, b0, b1, b2 = discretize(m_r, k, b, DT, request.param)
    fb = FilteredBasis(psi, a1, a2, b1, b2, b0)
    assert fb._dense is None, 'expected the structured (support + rank-2 tail) form'
    return fb, filter_ltv(psi.toarray(), a1, a2, b1, b2, b0)


def test_structured_ltv_basis_densifies_to_the_filtered_dense_basis(ltv_basis):
    fb, dense = ltv_basis
    np.testing.assert_allclose(fb.dense(), dense, rtol=0, atol=1e-12 * np.abs(dense).max())
    assert fb.dense().flags.f_contiguous, 'dense() documents a Fortran-ordered array'


def test_structured_gram_is_the_dense_normal_matrix(ltv_basis):
    fb, dense = ltv_basis
    expected = dense.T @ dense
    # measured 1.1e-12 of the largest entry: suffix sums over 2,400 rows, as in the product
    np.testing.assert_allclose(fb.gram(), expected, rtol=0,
                               atol=3e-12 * np.abs(expected).max())


def test_structured_products_are_the_dense_products(ltv_basis):
    fb, dense = ltv_basis
    rng = np.random.default_rng(11)
    gamma = rng.standard_normal(dense.shape[1])
    y = rng.standard_normal(dense.shape[0])
    np.testing.assert_allclose(fb.dot(gamma), dense @ gamma, rtol=0,
                               atol=1e-12 * np.abs(dense @ gamma).max())
    np.testing.assert_allclose(fb.tdot(y), dense.T @ y, rtol=0,
                               atol=1e-12 * np.abs(dense.T @ y).max())


def test_filtered_basis_function_is_filter_ltv_of_the_dense_basis(model, full_move):
    k, b = k_b(model)
    _, _, m_r = full_move
    psi = move_basis(full_move, FBSSettings(degree=3, knot_spacing=0.05))
    a1, a2, b0, b1, b2 = discretize(m_r, k, b, DT, 'foh')
    expected = filter_ltv(psi.toarray(), a1, a2, b1, b2, b0)
    np.testing.assert_allclose(filtered_basis(psi, a1, a2, b1, b2, b0), expected, rtol=0,
                               atol=1e-12 * np.abs(expected).max())


def _banded_basis(rng, n):
    """A sparse basis like a B-spline's (columns ordered by their first sample, supports
    overlapping) but with supports of 1-8 samples, one column on the first sample only and one
    on the last."""
    firsts = np.sort(np.concatenate([[0, n - 1], rng.integers(0, n, 20)]))
    lengths = rng.integers(1, 9, firsts.size)
    lengths[0] = 1
    rows, cols = [], []
    for j, (f, n_j) in enumerate(zip(firsts, lengths)):
        rows += range(f, min(n, f + n_j))
        cols += [j] * (min(n, f + n_j) - f)
    return sparse.csc_matrix((rng.uniform(0.1, 1.0, len(rows)), (rows, cols)),
                             shape=(n, firsts.size))


@pytest.mark.parametrize('method', METHODS)
def test_structured_filtering_holds_for_any_banded_basis(model, method):
    # Supports of any length down to one sample, and at the very last row, with M_r varying:
    # measured within 3e-13 of the largest entry for Psi~, its gram and both products.
    k, b = k_b(model)
    rng = np.random.default_rng(5)
    n = 300
    psi = _banded_basis(rng, n)
    a1, a2, b0, b1, b2 = discretize(0.0535 + 0.02 * np.sin(0.02 * np.arange(n)), k, b, DT,
                                    method)
    fb = FilteredBasis(psi, a1, a2, b1, b2, b0)
    assert fb._dense is None, 'expected the structured (support + rank-2 tail) form'
    dense = filter_ltv(psi.toarray(), a1, a2, b1, b2, b0)
    gamma, y = rng.standard_normal(psi.shape[1]), rng.standard_normal(n)
    for got, want in ((fb.dense(), dense), (fb.gram(), dense.T @ dense),
                      (fb.dot(gamma), dense @ gamma), (fb.tdot(y), dense.T @ y)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_filtered_basis_falls_back_to_dense_filtering_where_the_structure_fails(model, full_move):
    # An empty column has no support to start a tail from; with M_r = 1e-4 (over-damped,
    # sigma = 5,600 1/s) the free response h1, h2 underflows within 0.1 s of the 2.4 s move,
    # so no tail can be scaled from it. Both are filtered directly, to the same Psi~.
    k, b = k_b(model)
    psi = move_basis(full_move)
    n = psi.shape[0]
    holed = psi.tolil()
    holed[:, 40] = 0.0
    for basis, m in ((holed.tocsc(), 0.0620), (psi, 1e-4)):
        coefficients = discretize(np.full(n, m), k, b, DT, 'foh')
        a1, a2, b0, b1, b2 = coefficients
        fb = FilteredBasis(basis, a1, a2, b1, b2, b0)
        assert fb._dense is not None
        dense = filter_ltv(basis.toarray(), a1, a2, b1, b2, b0)
        assert np.array_equal(fb.dense(), dense)
        y = np.random.default_rng(2).standard_normal(n)
        np.testing.assert_allclose(fb.gram(), dense.T @ dense, rtol=1e-12)
        np.testing.assert_allclose(fb.tdot(y), dense.T @ y, rtol=1e-12)
    # no columns at all: an empty Psi~ with the basis's rows
    assert FilteredBasis(psi[:, :0], a1, a2, b1, b2, b0).dense().shape == (n, 0)


def test_filtered_basis_without_a_direct_term_is_eq10(model, full_move):
    # b0 left out is Eq. 10's zero-order hold (no direct term), structured or dense
    k, b = k_b(model)
    psi = move_basis(full_move)
    a1, a2, b0, b1, b2 = discretize(0.0620, k, b, DT, 'zoh')
    holed = psi.tolil()
    holed[:, 40] = 0.0
    for basis in (psi, holed.tocsc()):
        n = basis.shape[0]
        coef = [np.full(n, c) for c in (a1, a2, b1, b2)]
        expected = signal.lfilter([0.0, b1, b2], [1.0, a1, a2], basis.toarray(), axis=0)
        np.testing.assert_allclose(FilteredBasis(basis, *coef).dense(), expected, rtol=0,
                                   atol=1e-12 * np.abs(expected).max())


# ------------------------------------------------------------------ Eqs. 7-8
@pytest.fixture(scope='module', params=METHODS)
def ltv_solution(request, model, full_move):
    traj, phi, m_r = full_move
    k, b = k_b(model)
    settings = FBSSettings(discretization=request.param)
    return fbs(phi, m_r, k, b, DT, settings), settings


@pytest.mark.parametrize('method', METHODS)
def test_lti_model_gives_the_same_command_by_the_ltv_and_lti_paths(model, full_move, method):
    _, phi, m_r = full_move
    k, b = k_b(model)
    settings = FBSSettings(discretization=method)
    m0 = float(m_r[0])
    lti = fbs(phi, m0, k, b, DT, settings)
    ltv = fbs(phi, np.full(phi.size, m0), k, b, DT, settings)
    np.testing.assert_allclose(ltv.command, lti.command, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ltv.prediction, lti.prediction, rtol=1e-12, atol=1e-12)


def test_prediction_is_the_command_filtered_through_the_model(model, full_move, ltv_solution):
    # Psi~ gamma is Psi gamma through Eq. 10: the command reproduces its own prediction.
    _, _, m_r = full_move
    result, settings = ltv_solution
    k, b = k_b(model)
    np.testing.assert_allclose(
        predict(result.command, m_r, k, b, DT, settings.discretization), result.prediction,
        rtol=0, atol=1e-10)


@pytest.mark.parametrize('window, overlap', [(0.5, 0.005), (1.0, 0.25)])
def test_the_prediction_is_the_commands_output_however_it_is_windowed(
        model, full_move, window, overlap):
    # Windows far shorter than the 2.4 s move, down to an overlap under one knot interval:
    # such windows track badly (0.52 / 0.011 rad), but every committed coefficient's output is
    # carried to the end, so the prediction is still the command through the model (measured
    # 1.3e-13 / 1.5e-13 rad).
    _, phi, m_r = full_move
    k, b = k_b(model)
    result = fbs(phi, m_r, k, b, DT, FBSSettings(window=window, overlap=overlap))
    np.testing.assert_allclose(predict(result.command, m_r, k, b, DT), result.prediction,
                               rtol=0, atol=1e-11)


def test_command_spline_samples_are_the_command(ltv_solution):
    result, _ = ltv_solution
    t = np.arange(result.command.size) * DT
    np.testing.assert_allclose(result.spline()(t), result.command, rtol=0, atol=1e-12)
    # beyond its span the command is not defined (NaN), never an extrapolated polynomial
    assert np.all(np.isnan(result.spline()([-DT, t[-1] + DT])))


def test_model_output_tracks_the_desired_half_angle(full_move, ltv_solution):
    # Eq. 8 is a least-squares fit, not an exact inverse: measured with degree 5 and knots
    # every 20 ms (zoh / foh), |e| <= 4.2e-5 / 3.5e-5 rad during the motion, 2.5e-6 / 2.0e-6
    # rad in the first 0.1 s of the settle tail and 6.3e-9 / 5.1e-9 rad in its last 0.1 s
    # (the residual decays by about 5x every 0.1 s). RMS over the move 3.4e-6 / 2.8e-6 rad.
    traj, phi, _ = full_move
    result, _ = ltv_solution
    error = result.prediction - phi
    end = int(round(traj.motion_end / DT))
    assert np.max(np.abs(error[:end])) < 5e-5
    assert np.max(np.abs(error[end:end + 100])) < 3e-6
    assert np.max(np.abs(error[-100:])) < 1e-8
    assert np.sqrt(np.mean(error ** 2)) < 4e-6


def test_command_starts_and_ends_exactly_at_rest(full_move, ltv_solution):
    _, phi, _ = full_move
    result, settings = ltv_solution
    assert result.command[0] == phi[0]
    assert result.command[-1] == phi[-1]
    assert result.prediction[0] == phi[0]
    # the first and last degree // 2 + 1 coefficients are fixed: zero velocity and
    # acceleration at both ends, so the motors neither step nor jerk into motion
    spline = result.spline()
    t_end = (result.command.size - 1) * DT
    for order in (1, 2):
        d = spline.derivative(order)
        np.testing.assert_allclose([d(0.0), d(t_end)], [0.0, 0.0], rtol=0, atol=1e-9)


@pytest.mark.parametrize('method', METHODS)
def test_a_known_response_is_fitted_around_and_part_of_the_prediction(model, full_move, method):
    # A known torque on the retainer (a 0.05 N m sin^2 pulse over the move) deflects it by up
    # to 3.3e-4 rad; Eq. 8 then fits q_r,d minus that deflection, and the prediction is the
    # command through the model plus it. Measured (zoh / foh): prediction against
    # predict(command) + w 1.3e-13 rad; tracking 4.2e-5 / 3.5e-5 rad, as without the torque;
    # the command moves by 3.27e-4 rad to take the deflection out.
    _, phi, m_r = full_move
    k, b = k_b(model)
    settings = FBSSettings(discretization=method)
    t = np.arange(phi.size) * DT
    w = forced_response(0.05 * np.sin(np.pi * t / t[-1]) ** 2, m_r, k, b, DT)
    plain = fbs(phi, m_r, k, b, DT, settings)
    known = fbs(phi, m_r, k, b, DT, settings, known_response=w)
    np.testing.assert_allclose(known.prediction, predict(known.command, m_r, k, b, DT, method)
                               + w, rtol=0, atol=1e-12)
    assert known.command[0] == phi[0] and known.command[-1] == phi[-1]
    assert np.max(np.abs(known.prediction - phi)) <= 1.01 * np.max(np.abs(plain.prediction - phi))
    assert np.max(np.abs(known.command - plain.command)) > 0.9 * np.max(np.abs(w))
    for bad in (w[:-1], np.where(t > 0.3, np.nan, w)):
        with pytest.raises(ValueError, match='known_response'):
            fbs(phi, m_r, k, b, DT, settings, known_response=bad)


# A chain of 30 back-and-forth full-range moves, 72 s: longer than the default window (6 s),
# so it is solved in receding-horizon windows.
@pytest.fixture(scope='module')
def long_chain(model):
    out, back = plan_move(0.22, 0.58), plan_move(0.58, 0.22)
    traj = chain([out, back] * 15, DT, 0.5)
    return traj, model.half_angle(traj.position), model.effective_inertia(traj.position)


@pytest.mark.parametrize('method', METHODS)
def test_windowed_solve_equals_the_single_window_least_squares(model, method):
    # 12 moves (28.8 s, 5 windows), one Eq. 8 solve for the reference. Measured difference:
    # 2.8e-11 rad (the same 6e-11 rad on the 30-move chain, whose single-window solve takes
    # about 2 GB and 50 s because its free response underflows and Psi~ goes dense).
    out, back = plan_move(0.22, 0.58), plan_move(0.58, 0.22)
    traj = chain([out, back] * 6, DT, 0.5)
    phi, m_r = model.half_angle(traj.position), model.effective_inertia(traj.position)
    k, b = k_b(model)
    windowed = fbs(phi, m_r, k, b, DT, FBSSettings(discretization=method))
    single = fbs(phi, m_r, k, b, DT, FBSSettings(window=100.0, overlap=50.0,
                                                 discretization=method))
    np.testing.assert_allclose(windowed.command, single.command, rtol=0, atol=1e-9)
    np.testing.assert_allclose(windowed.prediction, single.prediction, rtol=0, atol=1e-9)


@pytest.mark.parametrize('method', METHODS)
def test_windowed_30_move_chain_tracks_as_well_as_one_move(model, long_chain, method):
    traj, phi, m_r = long_chain
    k, b = k_b(model)
    settings = FBSSettings(discretization=method)
    result = fbs(phi, m_r, k, b, DT, settings)
    worst_single = 0.0
    for start, goal in ((0.22, 0.58), (0.58, 0.22)):
        one = sample(plan_move(start, goal), DT, 0.5)
        phi_one = model.half_angle(one.position)
        fit = fbs(phi_one, model.effective_inertia(one.position), k, b, DT, settings)
        worst_single = max(worst_single, np.max(np.abs(fit.prediction - phi_one)))
    error = result.prediction - phi
    # measured (zoh): max 4.218e-5 rad on the chain against 4.211e-5 rad on the single
    # extension; RMS 1.9e-6 rad against 3.4e-6 rad (later moves start from the previous tail)
    assert np.max(np.abs(error)) <= 1.01 * worst_single
    assert np.sqrt(np.mean(error ** 2)) < 4e-6
    np.testing.assert_allclose(predict(result.command, m_r, k, b, DT, method),
                               result.prediction, rtol=0, atol=1e-10)
    assert result.command[0] == phi[0] and result.command[-1] == phi[-1]


@pytest.mark.parametrize('degree, spacing', [(2, 0.02), (3, 0.01), (4, 0.03), (5, 0.05)])
def test_command_ends_are_fixed_for_every_degree(model, full_move, degree, spacing):
    _, phi, m_r = full_move
    k, b = k_b(model)
    result = fbs(phi, m_r, k, b, DT, FBSSettings(degree=degree, knot_spacing=spacing))
    assert result.command[0] == phi[0] and result.command[-1] == phi[-1]
    spline = result.spline()
    t_end = (phi.size - 1) * DT
    for order in range(1, degree // 2 + 1):
        d = spline.derivative(order)
        np.testing.assert_allclose([d(0.0), d(t_end)], [0.0, 0.0], rtol=0, atol=1e-9)


@pytest.mark.parametrize('degree', [2, 3, 4, 5, 6])
def test_command_starts_and_ends_with_zero_acceleration_as_documented(model, full_move, degree):
    _, phi, m_r = full_move
    k, b = k_b(model)
    result = fbs(phi, m_r, k, b, DT, FBSSettings(degree=degree))
    d2 = result.spline().derivative(2)
    np.testing.assert_allclose([d2(0.0), d2((phi.size - 1) * DT)], [0.0, 0.0], rtol=0,
                               atol=1e-9)


def test_bad_desired_trajectories_are_rejected(model):
    k, b = k_b(model)
    with pytest.raises(ValueError, match='^desired trajectory has non-finite samples$'):
        fbs(np.array([0.0, np.nan, 1.0, 1.0]), 0.06, k, b, DT)
    with pytest.raises(ValueError, match='at least 3 samples'):
        fbs(np.array([0.0, 1.0]), 0.06, k, b, DT)
    with pytest.raises(ValueError, match='finer knot spacing'):
        fbs(np.linspace(0.0, 1.0, 20), 0.06, k, b, DT)
    for dt in (0.0, -DT, np.nan, np.inf):
        with pytest.raises(ValueError, match='period dt = .* s must be finite and > 0'):
            fbs(np.linspace(0.0, 1.0, 200), 0.06, k, b, dt)


def test_three_samples_at_rest_are_the_shortest_command(model):
    # knots as close as the samples: 3 samples give 7 coefficients, 3 fixed at each end and one
    # free; a robot at rest is commanded to stay where it is
    k, b = k_b(model)
    result = fbs(np.full(3, 0.8), 0.06, k, b, DT, FBSSettings(knot_spacing=DT))
    np.testing.assert_array_equal(result.command, np.full(3, 0.8))
    np.testing.assert_array_equal(result.prediction, np.full(3, 0.8))


def test_knots_closer_than_the_samples_leave_eq8_singular(model):
    # with 10 knots per sample most basis functions meet no sample: Eq. 8's normal equations
    # are singular, and the error says which system failed
    k, b = k_b(model)
    with pytest.raises(np.linalg.LinAlgError,
                       match=r'^1-th leading minor of the normal equations \(Eq. 8\) is not '
                             r'positive definite$'):
        fbs(np.linspace(0.0, 1.0, 200), 0.06, k, b, DT, FBSSettings(knot_spacing=DT / 10))


@pytest.mark.parametrize('kwargs, match', [
    (dict(degree=1), r'^FBS degree = 1 must be an integer in \[2, 9\]$'),
    (dict(degree=10), r'^FBS degree = 10 must be an integer in \[2, 9\]$'),
    (dict(degree=3.5), r'^FBS degree = 3.5 must be an integer in \[2, 9\]$'),
    (dict(knot_spacing=0.0), r'^FBS knot_spacing = 0.0 s must be in \[1e-4, 1\] s$'),
    (dict(knot_spacing=1.5), r'^FBS knot_spacing = 1.5 s must be in \[1e-4, 1\] s$'),
    (dict(knot_spacing=float('nan')), r'^FBS knot_spacing = nan s must be in \[1e-4, 1\] s$'),
    (dict(window=2.0, overlap=2.0),
     r'^FBS window = 2.0 s and overlap = 2.0 s must satisfy 0 < overlap < window$'),
    (dict(window=2.0, overlap=0.0),
     r'^FBS window = 2.0 s and overlap = 0.0 s must satisfy 0 < overlap < window$'),
    (dict(discretization='tustin'),
     r"^FBS discretization = 'tustin'; use 'zoh' \(Eq. 10\) or 'foh'$"),
])
def test_bad_settings_are_rejected_by_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FBSSettings(**kwargs)


@pytest.mark.parametrize('kwargs', [
    dict(degree=2), dict(degree=9), dict(knot_spacing=1e-4), dict(knot_spacing=1.0),
    dict(window=0.5, overlap=0.25), dict(window=2.0, overlap=1.5)])
def test_settings_at_the_ends_of_their_ranges_are_taken(kwargs):
    settings = FBSSettings(**kwargs)
    assert all(getattr(settings, name) == value for name, value in kwargs.items())
