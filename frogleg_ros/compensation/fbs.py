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

"""Filtered B-spline (FBS) feedforward, LTI and LTV (paper Section 3, Eqs. 7-10), pure numpy/scipy.

The command is a B-spline (Eq. 7), ``q_c = Psi gamma``, on a clamped uniform knot vector
(:class:`scipy.interpolate.BSpline`). Each basis function is filtered through the discrete
dynamics (Eq. 10), the zero-order-hold discretisation of Eq. 9 with M_r evaluated at the
desired position of each time step (the paper's approximation of q_r by q_r,d): row k of
Psi-tilde is

    psi~[k] = -a1[k] psi~[k-1] - a2[k] psi~[k-2] + b1[k] psi[k-1] + b2[k] psi[k-2],

i.e. each row is filtered "by only one timestep" with that step's coefficients. Eq. 8 then
gives gamma by least squares and Psi gamma is the command. LTI FBS is the same with M_r
fixed; with constant coefficients the recursion is exactly ``scipy.signal.lfilter``.

Speed. The recursion is a banded lower-triangular system ``A psi~ = B psi`` (bandwidth 2), so
all columns are filtered at once by one LAPACK banded triangular solve (``dtbtrs``) instead
of a Python loop over time steps. Eq. 8 is solved through its normal equations (Cholesky).

End conditions. Everything is computed in deviations from the start position, where the
filter's zero initial state is exact (the robot is at rest there). The first and last
``degree // 2 + 1`` coefficients are fixed to the start and the goal, so the command starts at
the current position and ends at the goal with zero velocity and acceleration (no step).

Long trajectories are solved in overlapping windows (receding horizon): each window solves
Eq. 8 for the coefficients it covers with the effect of all earlier, committed coefficients
carried over exactly (a two-sample state of the filter), and commits the first part. Memory is
bounded by the window, not the trajectory, and time grows linearly with length.
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import math

import numpy as np
from scipy import linalg
from scipy.interpolate import BSpline

from frogleg_ros.core.defaults import DEGREE, DISCRETIZATION, DISCRETIZATIONS, KNOT_SPACING

__all__ = ['FBSSettings', 'FBSResult', 'zoh_coefficients', 'foh_coefficients', 'discretize',
           'force_coefficients', 'forced_response', 'knot_vector', 'basis_matrix',
           'filter_ltv', 'BasisSupports', 'FilteredBasis', 'filtered_basis', 'fbs', 'predict']


@dataclass(frozen=True)
class FBSSettings:
    """B-spline and solver settings.

    :param degree: B-spline degree p (Eq. 7).
    :param knot_spacing: spacing of the uniform interior knots [s].
    :param window: length of a solve window [s]; trajectories up to ``window`` are solved in
        one piece (exactly Eq. 8).
    :param overlap: part of each window re-solved by the next one [s].
    :param discretization: ``'zoh'``, Eq. 10 as the paper writes it (zero-order hold), or
        ``'foh'``, the first-order (triangle) hold, which is exact for motors that move
        linearly between command samples (as the simulated robot's do); it adds a direct term
        b0 to Eq. 10.
    """

    degree: int = DEGREE
    knot_spacing: float = KNOT_SPACING
    window: float = 6.0
    overlap: float = 1.5
    discretization: str = DISCRETIZATION

    def __post_init__(self) -> None:
        if int(self.degree) != self.degree or not 2 <= self.degree <= 9:
            raise ValueError(f'FBS degree = {self.degree!r} must be an integer in [2, 9]')
        if not (math.isfinite(self.knot_spacing) and 1e-4 <= self.knot_spacing <= 1.0):
            raise ValueError(f'FBS knot_spacing = {self.knot_spacing!r} s must be in '
                             '[1e-4, 1] s')
        if not (math.isfinite(self.window) and self.window > 0 and 0 < self.overlap
                < self.window):
            raise ValueError(f'FBS window = {self.window!r} s and overlap = {self.overlap!r} s '
                             'must satisfy 0 < overlap < window')
        if self.discretization not in DISCRETIZATIONS:
            raise ValueError(f"FBS discretization = {self.discretization!r}; use 'zoh' (Eq. 10) "
                             "or 'foh'")

    @property
    def fixed(self) -> int:
        """Number of coefficients fixed at each end.

        At a clamped end the first k derivatives depend on the first k + 1 coefficients only,
        so three equal coefficients give zero velocity and acceleration (any degree >= 2), and
        ``degree // 2 + 1`` keeps higher degrees symmetric in how smoothly they start.
        """
        return max(3, self.degree // 2 + 1)


@dataclass
class FBSResult:
    """An FBS solution.

    :ivar command: (N,) the command samples q_c [rad].
    :ivar prediction: (N,) the model's predicted output Psi~ gamma (+ start) [rad].
    :ivar coefficients: gamma (+ start) [rad]; :ivar knots: the knot vector [s].
    """

    command: np.ndarray
    prediction: np.ndarray
    coefficients: np.ndarray
    knots: np.ndarray
    degree: int

    def spline(self) -> BSpline:
        """The command as a :class:`scipy.interpolate.BSpline` of time [s], NaN outside
        [0, (N - 1) dt] (it does not extrapolate)."""
        # construct_fast: the knots are fbs's own clamped vector, nothing to check
        return BSpline.construct_fast(self.knots, self.coefficients, self.degree,
                                      extrapolate=False)


def _poles(m, k: float, b: float, dt: float):
    """sigma, e^(-sigma h), cos(w_d h), sin(w_d h)/w_d for Eq. 9's poles -sigma +- j w_d, and
    the denominator of Eq. 10 they give (the same for both holds): a1 = -2 e^(-sigma h)
    cos(w_d h), a2 = e^(-2 sigma h).

    Real arithmetic when every M_r is under-damped (the robot's case); complex w_d otherwise
    (cos and sin/w_d stay real for imaginary w_d), with the limit h at w_d = 0.
    """
    m = np.asarray(m, dtype=float)
    if np.any(~np.isfinite(m)) or np.any(m <= 0):
        raise ValueError('M_r must be finite and > 0')
    sigma = b / (2.0 * m)
    wd2 = k / m - sigma * sigma
    e = np.exp(-sigma * dt)
    if np.all(wd2 > 0):
        wd = np.sqrt(wd2)
        c, sinc = np.cos(wd * dt), np.sin(wd * dt) / wd
    else:
        wd = np.sqrt(wd2.astype(complex))
        with np.errstate(invalid='ignore', divide='ignore'):
            sinc = np.where(np.abs(wd) > 1e-12,
                            (np.sin(wd * dt) / np.where(wd == 0, 1, wd)).real, dt)
        c = np.cos(wd * dt).real
    return sigma, e, c, sinc, -2.0 * e * c, e * e


def zoh_coefficients(m, k: float, b: float, dt: float):
    """Eq. 10 from Eq. 9 by zero-order hold: (a1, a2, b1, b2), vectorised over M_r.

    ``G(z) = (b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`` equals ``(1 - z^-1) Z{G(s)/s}``.
    With poles -sigma +- j w_d, the step response of Eq. 9 is
    ``1 - e^(-sigma t) (cos w_d t - sigma/w_d sin w_d t)``, which gives
    ``a1 = -2 e^(-sigma h) cos(w_d h)``, ``a2 = e^(-2 sigma h)``,
    ``beta = e^(-sigma h) (cos(w_d h) + sigma/w_d sin(w_d h))``, ``b1 = 1 + a1 + beta``,
    ``b2 = a2 - beta``. Over-damped values are handled through complex w_d.

    :param m: M_r [kg m^2] (scalar or array); :param k: K_r; :param b: B_r; :param dt: h [s].
    """
    sigma, e, c, sinc, a1, a2 = _poles(m, k, b, dt)
    beta = e * (c + sigma * sinc)
    return a1, a2, 1.0 + a1 + beta, a2 - beta


def foh_coefficients(m, k: float, b: float, dt: float):
    """Eq. 9 by first-order (triangle) hold: (a1, a2, b0, b1, b2), vectorised over M_r.

    ``G(z) = (z - 1)^2 / (h z) Z{G(s)/s^2}``. Since G(0) = 1 and G'(0) = 0,
    ``G(s)/s^2 = 1/s^2 - 1/((s + sigma)^2 + w_d^2)``, which gives
    ``G(z) = 1 - kappa (1 - z^-1)^2 / (1 + a1 z^-1 + a2 z^-2)`` with
    ``kappa = e^(-sigma h) sin(w_d h) / (w_d h)``: b0 = 1 - kappa, b1 = a1 + 2 kappa,
    b2 = a2 - kappa, and the same a1, a2 as the zero-order hold.
    """
    sigma, e, c, sinc, a1, a2 = _poles(m, k, b, dt)
    kappa = e * sinc / dt
    return a1, a2, 1.0 - kappa, a1 + 2.0 * kappa, a2 - kappa


def discretize(m, k: float, b: float, dt: float, method: str = 'zoh'):
    """Eq. 10's coefficients (a1, a2, b0, b1, b2) by ``'zoh'`` (b0 = 0) or ``'foh'``."""
    if method == 'zoh':
        a1, a2, b1, b2 = zoh_coefficients(m, k, b, dt)
        return a1, a2, np.zeros_like(a1), b1, b2
    if method == 'foh':
        return foh_coefficients(m, k, b, dt)
    raise ValueError(f"discretization {method!r}; use 'zoh' or 'foh'")


def force_coefficients(m, k: float, b: float, dt: float):
    """Eq. 5's response to a generalised force by zero-order hold: (a1, a2, b1, b2).

    ``H(s) = Q_r(s) / F(s) = 1 / (M_r s^2 + B_r s + K_r)``, the companion of Eq. 9 for a force
    (not a command) on the retainer. Its step response is
    ``(1/K_r) (1 - e^(-sigma t) (cos w_d t + sigma/w_d sin w_d t))`` (no zero, so the sign of
    the sine term is the opposite of Eq. 9's), which gives the same a1, a2 as
    :func:`zoh_coefficients` and, with ``beta = e^(-sigma h) (cos(w_d h) - sigma/w_d
    sin(w_d h))``, ``b1 = (1 + a1 + beta) / K_r``, ``b2 = (a2 - beta) / K_r``.
    """
    sigma, e, c, sinc, a1, a2 = _poles(m, k, b, dt)
    beta = e * (c - sigma * sinc)
    return a1, a2, (1.0 + a1 + beta) / k, (a2 - beta) / k


def forced_response(force: np.ndarray, m, k: float, b: float, dt: float) -> np.ndarray:
    """The retainer's response q(t) [rad] from rest to a force f(t) [N m] on Eq. 5.

    ``M_r(t) q'' + B_r q' + K_r q = f(t)`` by :func:`force_coefficients`, each step with that
    step's M_r (as Eq. 10 does). The force is held over each period at the mean of its two
    end samples, which makes the hold second-order accurate for a smooth force.

    :param force: (N,) samples at k dt [N m]; :param m: M_r per sample or a scalar.
    :returns: (N,) q at k dt, 0 at k = 0.
    """
    f = np.asarray(force, dtype=float)
    a1, a2, b1, b2 = force_coefficients(np.broadcast_to(m, f.shape), k, b, dt)
    held = np.empty_like(f)
    held[:-1] = 0.5 * (f[:-1] + f[1:])
    held[-1:] = f[-1:]
    return filter_ltv(held, a1, a2, b1, b2)


def knot_vector(duration: float, settings: FBSSettings) -> np.ndarray:
    """Clamped knot vector on [0, duration] with interior spacing close to knot_spacing."""
    p = settings.degree
    n_int = max(1, int(math.ceil(duration / settings.knot_spacing - 1e-9)))
    inner = np.linspace(0.0, duration, n_int + 1)
    return np.concatenate([np.zeros(p), inner, np.full(p, duration)])


@functools.lru_cache(maxsize=16)
def _basis_cached(n: int, dt: float, duration: float, degree: int, spacing: float):
    t = np.arange(n) * dt
    knots = knot_vector(duration, FBSSettings(degree=degree, knot_spacing=spacing))
    knots.setflags(write=False)
    return BSpline.design_matrix(t, knots, degree).tocsc(), knots


@functools.lru_cache(maxsize=8)
def _supports_cached(n: int, dt: float, duration: float, degree: int, spacing: float,
                     rows: tuple[int, int], cols: tuple[int, int]) -> BasisSupports:
    """The supports of one solve window's columns of the cached basis (single-window solves:
    every move of the same length has the same ones)."""
    psi, _ = _basis_cached(n, dt, duration, degree, spacing)
    return BasisSupports(psi[rows[0]:rows[1], cols[0]:cols[1]])


def basis_matrix(t: np.ndarray, knots: np.ndarray, degree: int):
    """Psi of Eq. 7: the sparse (CSR) B-spline design matrix at times t."""
    return BSpline.design_matrix(t, knots, degree)


def _tri_solve(a1, a2, rhs):
    """Solve A y = rhs, A unit lower banded with A[k, k-1] = a1[k], A[k, k-2] = a2[k]."""
    n = a1.shape[0]
    if rhs.shape[1] == 0:
        # nothing to solve for; scipy's dtbtrs with no right-hand side corrupts the heap
        # (SIGSEGV at the next garbage collection, scipy 1.17)
        return np.zeros(rhs.shape)
    ab = np.empty((3, n))
    ab[0] = 1.0
    ab[1, :-1] = a1[1:]
    ab[1, -1] = 0.0
    ab[2, :-2] = a2[2:]
    ab[2, -2:] = 0.0
    y, info = linalg.lapack.dtbtrs(ab, rhs, uplo='L', trans='N', diag='U')
    if info != 0:
        raise linalg.LinAlgError(f'banded solve failed (info={info})')
    return y


def _cholesky_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve the symmetric positive definite a x = b (Eq. 8's normal equations) by LAPACK's
    Cholesky (``dpotrf``, ``dpotrs``), what :func:`scipy.linalg.cho_solve` runs, called
    directly: for a 100 x 100 system scipy's checks cost as much as the factorisation."""
    c, info = linalg.lapack.dpotrf(a, lower=0, clean=0)
    if info != 0:
        raise linalg.LinAlgError(f'{info}-th leading minor of the normal equations (Eq. 8) '
                                 'is not positive definite')
    x, info = linalg.lapack.dpotrs(c, b, lower=0)
    if info != 0:
        raise linalg.LinAlgError(f'Cholesky solve failed (info={info})')
    return x


def filter_ltv(u: np.ndarray, a1, a2, b1, b2, b0=0.0) -> np.ndarray:
    """Filter columns of u through the LTV recursion of Eq. 10 from rest (zero state).

    ``y[k] = -a1[k] y[k-1] - a2[k] y[k-2] + b0[k] u[k] + b1[k] u[k-1] + b2[k] u[k-2]``
    (b0 = 0 in Eq. 10; non-zero for the first-order hold).

    :param u: (N,) or (N, n); the coefficient arrays have length N (or are scalars).
    """
    u = np.asarray(u, dtype=float)
    n = u.shape[0]
    a1, a2, b0, b1, b2 = (np.broadcast_to(np.asarray(x, float), (n,))
                          for x in (a1, a2, b0, b1, b2))
    cols = u.reshape(n, -1)
    rhs = b0[:, None] * cols
    rhs[1:] += b1[1:, None] * cols[:-1]
    rhs[2:] += b2[2:, None] * cols[:-2]
    return _tri_solve(np.ascontiguousarray(a1), np.ascontiguousarray(a2),
                      np.asfortranarray(rhs)).reshape(u.shape)


class BasisSupports:
    """Where each column of a sparse basis Psi is non-zero, and the index arrays that
    :class:`FilteredBasis` needs for it: everything about Psi-tilde that does not depend on
    the model's coefficients.

    It depends only on Psi (the knots and the sample times), so :func:`fbs` builds it once per
    basis and reuses it for every trajectory of the same length; only the coefficients of
    Eq. 10, i.e. M_r along the trajectory, change between moves.

    :param psi: (N, n) sparse basis (any scipy sparse format).
    """

    def __init__(self, psi) -> None:
        psi = psi.tocsc()
        psi.sort_indices()
        self.psi = psi
        n_rows, n_cols = psi.shape
        self.shape = (n_rows, n_cols)
        counts = np.diff(psi.indptr)
        #: False: some column is empty; FilteredBasis then filters the dense basis
        self.structured = bool(n_cols > 0 and counts.min() > 0)
        if not self.structured:
            return
        first = psi.indices[psi.indptr[:-1]]
        offsets = psi.indices - np.repeat(first, counts)
        lseg = int(offsets.max()) + 1 + 2     # the support and the filter's two-sample memory
        self.first, self.lseg, self.pad = first, lseg, lseg + 2
        self.n_ext = n_rows + self.pad
        v = np.zeros((n_cols, lseg + 2))  # v[j, i + 2] = psi[first_j + i, j]
        v[np.repeat(np.arange(n_cols), counts), offsets + 2] = psi.data
        self.v = v
        rows = first[:, None] + np.arange(lseg)[None, :]
        self.rows = rows
        #: support samples beyond the last row (flat indices into an (n, lseg) array)
        self.beyond = np.flatnonzero(rows >= n_rows)
        self.rows_clipped = np.minimum(rows, n_rows - 1)
        self.rows_flat = self.rows_clipped.ravel()
        e = first + lseg
        self.e = np.minimum(e, n_rows)
        # The gram's band, one diagonal offset d at a time: column i's padded row (2 lseg
        # samples) from shift = first[i + d] - first[i] on lines up with column i + d's
        # support; `diagonals` holds, per d, where those windows start in the flattened
        # padded rows and where their products go in G's lower triangle (flat indices).
        row0 = np.arange(n_cols) * (2 * lseg)
        diag = np.arange(n_cols)
        self.diagonals = []
        for d in range(n_cols):
            shift = first[d:] - first[:n_cols - d]
            if shift.min() >= lseg:
                break
            self.diagonals.append((d, row0[:n_cols - d] + np.minimum(shift, lseg),
                                   diag[d:] * n_cols + diag[:n_cols - d]))
        self.lower_mask = diag[:, None] >= diag[None, :]


class FilteredBasis:
    """Psi-tilde: the columns of a sparse basis Psi filtered by Eq. 10 from rest, in a
    structured form.

    A basis function is non-zero on a few knot intervals only; after its support (plus the two
    samples of the filter's memory) its filtered version is a free response of the LTV
    recursion, i.e. a combination ``alpha_j h1 + beta_j h2`` of two fundamental solutions
    shared by all columns. So Psi-tilde = S + T: S holds each column's support (filtered as one
    block-diagonal banded system, a few samples per column) and T the rank-2 tails. The normal
    equations of Eq. 8 then need no dense N x n matrix: ``S^T S`` is banded, and ``S^T T``,
    ``T^T T`` and ``T^T y`` come from suffix sums of h1, h2 (O(n^2 + N) work instead of
    O(N n^2)). :meth:`dense` gives the matrix itself (tests, small problems).

    If the free response decays below double precision within the rows (a very long window),
    it falls back to filtering the dense basis directly.

    :param psi: (N, n) sparse basis, or its :class:`BasisSupports` (built once, reused);
    :param a1, a2, b1, b2: (N,) coefficients of Eq. 10;
    :param b0: (N,) direct term (first-order hold), None for Eq. 10's zero.
    """

    def __init__(self, psi, a1, a2, b1, b2, b0=None) -> None:
        b0 = np.zeros_like(a1) if b0 is None else np.broadcast_to(b0, np.shape(a1))
        sup = psi if isinstance(psi, BasisSupports) else BasisSupports(psi)
        self.supports = sup
        n_rows, n_cols = self.shape = sup.shape
        self._dense = None
        if not sup.structured:
            self._dense = np.asfortranarray(filter_ltv(sup.psi.toarray(), a1, a2, b1, b2, b0))
            return
        first, lseg, pad, v = sup.first, sup.lseg, sup.pad, sup.v
        a1p, a2p, b0p, b1p, b2p = (np.concatenate([x, np.full(pad, x[-1])])
                                   for x in (a1, a2, b0, b1, b2))
        rows = sup.rows
        rhs = b1p[rows] * v[:, 1:-1] + b2p[rows] * v[:, :-2]
        if b0.any():     # the first-order hold's direct term (zero-order hold: none)
            rhs += b0p[rows] * v[:, 2:]
        # Fundamental solutions of the homogeneous recursion, h1 = (1, 0, ...) and
        # h2 = (0, 1, ...); with X(k) = [[h1(k), h2(k)], [h1(k-1), h2(k-1)]] the response to an
        # input r from rest is y[k] = h(k)^T sum_{i <= k} X(i)^-1 e1 r[i] (variation of
        # constants), so every support is a cumulative sum and every tail is
        # alpha_j h1 + beta_j h2 with (alpha_j, beta_j) the sum over the whole support.
        n_ext = sup.n_ext
        init = np.zeros((n_ext, 2))
        init[0, 0], init[1, 0], init[1, 1] = 1.0, a1p[1], 1.0
        h = _tri_solve(a1p[:n_ext], a2p[:n_ext], init)
        h1, h2 = h[:, 0], h[:, 1]
        wr = np.empty(n_ext)
        wr[0] = 1.0
        wr[1:] = h1[1:] * h2[:-1] - h2[1:] * h1[:-1]
        if not np.all(np.isfinite(wr)) or np.min(np.abs(wr)) < 1e-250:
            # the free response decays below double precision in this window: filter directly
            self._dense = np.asfortranarray(filter_ltv(sup.psi.toarray(), a1, a2, b1, b2, b0))
            return
        w1 = np.zeros(n_ext)
        w2 = np.zeros(n_ext)
        w1[1:], w2[1:] = h2[:-1] / wr[1:], -h1[:-1] / wr[1:]
        # an input at k = 0 (only with b0) starts the free response (1, -a1[1], ...)
        w1[0], w2[0] = 1.0, -a1p[1]
        c1 = np.cumsum(w1[rows] * rhs, axis=1)
        c2 = np.cumsum(w2[rows] * rhs, axis=1)
        h1_seg, h2_seg = h1[rows], h2[rows]
        seg = h1_seg * c1 + h2_seg * c2
        self.alpha, self.beta = c1[:, -1], c2[:, -1]
        seg.ravel()[sup.beyond] = 0.0      # support samples beyond the last row do not count
        self.first, self.e, self.lseg = first, sup.e, lseg
        self.seg, self.rows = seg, sup.rows_clipped
        self.h1, self.h2 = h[:n_rows, 0], h[:n_rows, 1]
        self._h_seg = h1_seg, h2_seg

    def _suffix(self, x: np.ndarray) -> np.ndarray:
        """Suffix sums s[m] = sum_{k >= m} x[k], with s[N] = 0."""
        out = np.zeros(x.shape[0] + 1)
        out[:-1] = np.cumsum(x[::-1])[::-1]
        return out

    def dense(self) -> np.ndarray:
        """Psi-tilde as a dense (N, n) Fortran-ordered array."""
        if self._dense is not None:
            return self._dense
        n_rows, n_cols = self.shape
        out = np.zeros((n_rows, n_cols), order='F')
        for j in range(n_cols):
            f, ej = int(self.first[j]), int(self.e[j])
            col = out[:, j]
            col[f:ej] = self.seg[j, :ej - f]
            np.multiply(self.h1[ej:], self.alpha[j], out=col[ej:])
            col[ej:] += self.beta[j] * self.h2[ej:]
        return out

    def dot(self, gamma: np.ndarray) -> np.ndarray:
        """Psi-tilde @ gamma."""
        if self._dense is not None:
            return self._dense @ gamma
        n_rows = self.shape[0]
        # bincount adds in the order of its input, as a loop over the supports would
        out = np.bincount(self.supports.rows_flat, (self.seg * gamma[:, None]).ravel(),
                          minlength=n_rows)
        ca = np.bincount(self.e, gamma * self.alpha, minlength=n_rows + 1)
        cb = np.bincount(self.e, gamma * self.beta, minlength=n_rows + 1)
        return out + self.h1 * np.cumsum(ca)[:-1] + self.h2 * np.cumsum(cb)[:-1]

    def tdot(self, y: np.ndarray) -> np.ndarray:
        """Psi-tilde^T @ y."""
        if self._dense is not None:
            return self._dense.T @ y
        y1, y2 = self._suffix(self.h1 * y), self._suffix(self.h2 * y)
        return ((self.seg * y[self.rows]).sum(axis=1) + self.alpha * y1[self.e]
                + self.beta * y2[self.e])

    def gram(self) -> np.ndarray:
        """Psi-tilde^T Psi-tilde (n, n).

        Column j is ``T_j = alpha_j h1 + beta_j h2`` from its first sample on, plus
        ``D_j = seg_j - T_j`` on its support only. For j <= i (so first_j <= first_i), column
        i is zero before first_i, hence ``G[i, j] = <psi~_i, D_j> + alpha_j <psi~_i, h1> +
        beta_j <psi~_i, h2>``: the first term is banded (D_j meets column i only where the
        supports overlap, and there psi~_i is seg_i), the rest is rank 2, with
        ``<psi~_i, h> = <seg_i, h> + (alpha_i, beta_i) . (suffix sums of h1 h, h2 h at e_i)``.
        """
        if self._dense is not None:
            return self._dense.T @ self._dense
        n_cols = self.shape[1]
        sup = self.supports
        seg, lseg = self.seg, self.lseg
        al, be = self.alpha, self.beta
        h1_seg, h2_seg = self._h_seg
        # D_j = seg_j - T_j on the support, padded with zeros (windows of it line up with
        # later supports)
        padded = np.zeros((n_cols, 2 * lseg))
        padded[:, :lseg] = seg - (al[:, None] * h1_seg + be[:, None] * h2_seg)
        # windows of lseg samples starting anywhere in the padded rows (a view, no copy)
        windows = np.lib.stride_tricks.as_strided(
            padded, (padded.size - lseg + 1, lseg), (padded.itemsize, padded.itemsize),
            writeable=False)
        # the banded part, one diagonal offset d at a time:
        # sum_l seg[i + d, l] D[i, l + shift] with shift = first[i + d] - first[i]
        lower = np.empty((n_cols, n_cols))
        band = [np.einsum('ij,ij->i', windows[start], seg[d:]) for d, start, _ in sup.diagonals]
        # <psi~_i, h1>, <psi~_i, h2>
        p11, p12, p22 = (self._suffix(self.h1 * self.h1), self._suffix(self.h1 * self.h2),
                         self._suffix(self.h2 * self.h2))
        e = self.e
        s1 = np.einsum('ij,ij->i', seg, h1_seg) + al * p11[e] + be * p12[e]
        s2 = np.einsum('ij,ij->i', seg, h2_seg) + al * p12[e] + be * p22[e]
        np.multiply.outer(s1, al, out=lower)
        lower += np.multiply.outer(s2, be)
        flat = lower.ravel()
        for values, (_, _, index) in zip(band, sup.diagonals):
            flat[index] += values
        return np.where(sup.lower_mask, lower, lower.T)


def filtered_basis(psi, a1, a2, b1, b2, b0=None) -> np.ndarray:
    """Psi-tilde as a dense array: every column of ``psi`` filtered by Eq. 10 from rest.

    Equal to ``filter_ltv(psi.toarray(), a1, a2, b1, b2, b0)``; see :class:`FilteredBasis`.
    """
    return FilteredBasis(psi, a1, a2, b1, b2, b0).dense()


def predict(command: np.ndarray, inertia, k: float, b: float, dt: float,
            discretization: str = 'zoh') -> np.ndarray:
    """The model's output for a command that starts at rest (Eqs. 9-10, LTV if inertia varies).

    :param command: (N,) command samples [rad]; :param inertia: M_r per sample or a scalar.
    """
    command = np.asarray(command, dtype=float)
    a1, a2, b0, b1, b2 = discretize(np.broadcast_to(inertia, command.shape), k, b, dt,
                                    discretization)
    return command[0] + filter_ltv(command - command[0], a1, a2, b1, b2, b0)


def fbs(desired: np.ndarray, inertia, k: float, b: float, dt: float,
        settings: FBSSettings | None = None,
        known_response: np.ndarray | None = None) -> FBSResult:
    """FBS command for a desired output that starts at rest (Eqs. 7-10).

    :param desired: (N,) q_r,d samples at t = k dt [rad]; it must start and end at rest.
    :param inertia: M_r [kg m^2]: an (N,) array evaluated at q_r,d (LTV FBS) or a scalar
        (LTI FBS).
    :param k: K_r [N m/rad]; :param b: B_r [N m s/rad]; :param dt: period [s].
    :param known_response: (N,) the model's output, from rest, to known inputs other than the
        command (e.g. :func:`forced_response` of the velocity forces) [rad]; the output is
        then ``Psi~ gamma + known_response`` and Eq. 8 fits
        ``q_r,d - known_response`` instead of q_r,d. None: zero (the paper's Eq. 8).
    :returns: the command, its prediction through the model (including ``known_response``)
        and the spline.
    :raises ValueError: on non-finite or too short input, or a period that is not > 0.
    """
    s = settings or FBSSettings()
    y_d = np.asarray(desired, dtype=float)
    n_s = y_d.shape[0]
    if y_d.ndim != 1 or n_s < 3:
        raise ValueError(f'desired trajectory must be 1-D with at least 3 samples, got shape '
                         f'{y_d.shape}')
    if not np.all(np.isfinite(y_d)):
        raise ValueError('desired trajectory has non-finite samples')
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f'period dt = {dt!r} s must be finite and > 0 (the control period)')
    m = np.broadcast_to(np.asarray(inertia, dtype=float), (n_s,))
    a1, a2, b0, b1, b2 = (np.ascontiguousarray(x)
                          for x in discretize(m, k, b, dt, s.discretization))
    start = y_d[0]
    dev = y_d - start
    goal = dev[-1]          # the command ends at the goal, where the robot rests
    if known_response is not None:
        w = np.asarray(known_response, dtype=float)
        if w.shape != y_d.shape or not np.all(np.isfinite(w)):
            raise ValueError(f'known_response must be {y_d.shape} finite samples like the '
                             f'desired trajectory, got shape {w.shape}')
        dev = dev - w
    t = np.arange(n_s) * dt
    duration = t[-1]
    p = s.degree
    n_c = len(knot_vector(duration, s)) - p - 1
    fixed = s.fixed
    if n_c < 2 * fixed + 1:
        raise ValueError(f'trajectory of {duration:.4f} s is too short for degree {p} with '
                         f'knot spacing {s.knot_spacing} s: use a finer knot spacing')
    # The basis depends only on the trajectory's length: moves of equal duration share it.
    basis_key = (n_s, float(dt), float(duration), p, float(s.knot_spacing))
    psi, knots = _basis_cached(*basis_key)
    gamma = np.zeros(n_c)
    gamma[n_c - fixed:] = goal
    # first sample of each basis function's support
    first_row = np.searchsorted(t, knots[:n_c], side='left')
    per_window = max(int(round(s.window / (duration / (n_c - p)))), 4 * fixed + 4) \
        if duration > 0 else n_c
    hop = max(1, int(round(per_window * (1.0 - s.overlap / s.window))))
    # known output: filtered committed (and end-fixed) columns, valid up to row `valid`
    known = np.zeros(n_s)
    valid = 0
    j0 = fixed
    end_fixed = np.arange(n_c - fixed, n_c)
    while True:
        j1 = min(n_c - fixed, j0 + per_window)
        last = j1 >= n_c - fixed
        cols = np.arange(j0, j1)
        if last:
            cols_all = np.concatenate([cols, end_fixed])
        else:
            cols_all = cols
        r0 = int(first_row[j0]) if j0 < n_c else n_s
        r1 = n_s if last else min(n_s, int(first_row[min(j1 + p + 1, n_c - 1)]) +
                                  int(round(s.overlap / dt)))
        # carry the committed columns' free response up to r1 (homogeneous LTV recursion;
        # nothing is committed before the first window)
        if valid == 0:
            valid = r1
        elif valid < r1:
            seg = slice(valid, r1)
            rhs = np.zeros(r1 - valid)
            if valid >= 1:
                rhs[0] -= a1[valid] * known[valid - 1]
                if r1 - valid > 1:
                    rhs[1] -= a2[valid + 1] * known[valid - 1]
            if valid >= 2:
                rhs[0] -= a2[valid] * known[valid - 2]
            known[seg] = _tri_solve(a1[seg], a2[seg], rhs[:, None])[:, 0]
            valid = r1
        rows = slice(r0, r1)
        # the window's columns are contiguous: j0 .. j1, and the end-fixed ones in the last
        c1 = n_c if last else j1
        if j0 == fixed and last:      # one window: its supports are the same for every move
            supports = _supports_cached(*basis_key, (r0, r1), (j0, c1))
        else:
            supports = BasisSupports(psi[r0:r1, j0:c1])
        fb = FilteredBasis(supports, a1[rows], a2[rows], b1[rows], b2[rows], b0[rows])
        target = dev[rows] - known[rows]
        gram = fb.gram()
        rhs = fb.tdot(target)
        nf = len(cols)
        if last:
            rhs = rhs[:nf] - gram[:nf, nf:] @ gamma[end_fixed]
        sol = _cholesky_solve(gram[:nf, :nf], rhs[:nf])
        if last:
            gamma[cols] = sol
            known[rows] += fb.dot(gamma[cols_all])
            break
        commit = np.zeros(len(cols_all))
        commit[:hop] = sol[:hop]
        gamma[cols[:hop]] = sol[:hop]
        known[rows] += fb.dot(commit)
        j0 += hop
    command = start + psi @ gamma
    if known_response is not None:
        known = known + w
    return FBSResult(command=command, prediction=start + known, coefficients=start + gamma,
                     knots=knots, degree=p)
