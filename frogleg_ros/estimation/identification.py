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

"""Identification of K_r and B_r from sine sweeps (paper Eq. 6, Section 4.2), pure numpy/scipy.

A small chirp on the radial command q_r,d = phi_d about a pose excites the arm; the FRF of the
radial response over the command is estimated (H1, scipy.signal) from either the blade
accelerometer (as the paper does; it needs no retainer encoder) or the retainer angles. Two
estimators turn the FRF into K_r, B_r with the model's M_r at the pose:

* ``eq6``: Eq. 6 exactly as the paper writes it, which assumes the FRF peaks at the natural
  frequency. With the numerator zero of Eq. 9 and a damping ratio near 0.17-0.20 it does not,
  so Eq. 6 comes out low (see :func:`eq6_bias`).
* ``fit`` (the default): least squares of Eq. 9's frequency response, M_r known and K_r, B_r
  free, over the sweep band around the resonance (Levy's linearisation, then a nonlinear
  refinement weighted by coherence).

The per-pose values are averaged, as the paper does, over the poses swept (220, 400, 580 mm).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from scipy import optimize, signal

from frogleg_ros.core.model import FrogLegModel

__all__ = ['SweepSettings', 'FrequencyResponse', 'PoseIdentification', 'Identification',
           'chirp_command', 'estimate_frf', 'peak', 'eq6', 'levy_estimate', 'fit_frf',
           'eq9_response',
           'predicted_resonance', 'eq6_bias', 'identify_pose', 'identify', 'write_params',
           'simulated_sweep', 'analyse_sweep', 'summarise',
           'IDENTIFICATION_POSES', 'FIG4_POSES']

IDENTIFICATION_POSES = (0.22, 0.40, 0.58)
FIG4_POSES = tuple(np.round(np.arange(0.22, 0.5801, 0.02), 3))


@dataclass(frozen=True)
class SweepSettings:
    """The sine-sweep experiment.

    :param amplitude: chirp amplitude on q_r,d [rad] (1 mrad moves the blade about 0.5 mm).
    :param f_start: start frequency [Hz]; :param f_stop: stop frequency [Hz].
    :param duration: sweep duration [s]; :param taper: cosine ramp at each end [s].
    :param settle: rest after each sweep so the response dies out [s].
    :param averages: number of sweeps averaged by the H1 estimate.
    :param response: ``'accelerometer'`` (blade radial acceleration) or ``'retainer'``.
    :param dt: control period [s].
    """

    amplitude: float = 1e-3
    f_start: float = 1.0
    f_stop: float = 30.0
    duration: float = 20.0
    taper: float = 0.5
    settle: float = 2.5
    averages: int = 1
    response: str = 'accelerometer'
    dt: float = 0.001

    def __post_init__(self) -> None:
        if not 0 < self.amplitude <= 0.05:
            raise ValueError(f'sweep amplitude = {self.amplitude!r} rad must be in (0, 0.05]')
        if not 0 < self.f_start < self.f_stop < 0.5 / self.dt:
            raise ValueError(f'sweep band [{self.f_start}, {self.f_stop}] Hz must satisfy '
                             f'0 < f_start < f_stop < Nyquist {0.5 / self.dt:g} Hz')
        if not 0 <= 2 * self.taper < self.duration:
            raise ValueError(f'sweep taper = {self.taper!r} s must be under half the duration')
        if self.settle < 0 or int(self.averages) != self.averages or self.averages < 1:
            raise ValueError('sweep settle must be >= 0 s and averages an integer >= 1')
        if self.response not in ('accelerometer', 'retainer'):
            raise ValueError(f"sweep response = {self.response!r}; use 'accelerometer' or "
                             "'retainer'")


def chirp_command(settings: SweepSettings) -> np.ndarray:
    """The radial command deviation delta q_r,d [rad] of one sweep plus its settle time."""
    s = settings
    n_sweep = int(round(s.duration / s.dt))
    t = np.arange(n_sweep) * s.dt
    x = s.amplitude * signal.chirp(t, s.f_start, s.duration, s.f_stop, method='linear', phi=-90)
    if s.taper > 0:
        ramp = 0.5 - 0.5 * np.cos(np.pi * np.clip(t / s.taper, 0, 1))
        x *= ramp * ramp[::-1]
    return np.concatenate([x, np.zeros(int(round(s.settle / s.dt)))])


@dataclass
class FrequencyResponse:
    """An FRF estimate: frequency [Hz], complex H, coherence."""

    frequency: np.ndarray
    response: np.ndarray
    coherence: np.ndarray


def estimate_frf(command: np.ndarray, response: np.ndarray, dt: float, segment: int,
                 differentiate: int = 0, gain: float = 1.0) -> FrequencyResponse:
    """H1 = P_xy / P_xx over segments of ``segment`` samples (one sweep each), boxcar windows.

    Each segment holds one whole sweep that starts and ends at rest, so no window is needed and
    Y/X is free of leakage.

    :param differentiate: the response is the ``differentiate``-th derivative of what is
        wanted (2 for an accelerometer): H is divided by (j omega)^differentiate.
    :param gain: the response is ``gain`` times what is wanted (dr/dphi for the accelerometer).
    """
    kw = dict(fs=1.0 / dt, window='boxcar', nperseg=segment, noverlap=0, detrend=False)
    f, pxy = signal.csd(command, response, **kw)
    _, pxx = signal.welch(command, **kw)
    _, pyy = signal.welch(response, **kw)
    with np.errstate(divide='ignore', invalid='ignore'):
        h = pxy / pxx
        coh = np.abs(pxy) ** 2 / (pxx * pyy)
        if differentiate:
            h = h / (2j * np.pi * f) ** differentiate
        h = h / gain
    return FrequencyResponse(f, h, np.nan_to_num(coh))


def peak(frf: FrequencyResponse, band: tuple[float, float]) -> tuple[float, float]:
    """Peak frequency [Hz] and magnitude of |H| in ``band``, refined by a parabola through the
    largest bin and its neighbours."""
    f = frf.frequency
    sel = np.flatnonzero((f >= band[0]) & (f <= band[1]))
    mag = np.abs(frf.response[sel])
    i = int(np.argmax(mag))
    if i == 0 or i == len(sel) - 1:
        raise RuntimeError(f'the FRF peaks at the edge of the band {band} Hz: widen the sweep')
    y0, y1, y2 = mag[i - 1:i + 2]
    delta = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    df = f[1] - f[0]
    return float(f[sel[i]] + delta * df), float(y1 - 0.25 * (y0 - y2) * delta)


def eq9_response(frequency, m_r, k_r, b_r):
    """Eq. 9: G(j omega) = (B_r s + K_r) / (M_r s^2 + B_r s + K_r) at s = j 2 pi f."""
    s = 2j * np.pi * np.asarray(frequency, dtype=float)
    return (b_r * s + k_r) / (m_r * s * s + b_r * s + k_r)


def eq6(m_r: float, f_pk: float, m_pk: float) -> tuple[float, float]:
    """Eq. 6: K = M w_pk^2, B = M w_pk sqrt(1 / (M_pk^2 - 1))."""
    w = 2 * np.pi * f_pk
    if m_pk <= 1:
        raise ValueError(f'FRF peak magnitude {m_pk:.3f} <= 1: Eq. 6 needs a resonant peak')
    return float(m_r * w * w), float(m_r * w * np.sqrt(1.0 / (m_pk * m_pk - 1.0)))


def _band_bins(frf: FrequencyResponse, band: tuple[float, float]):
    """The finite bins in ``band`` (edges included): frequency, H, sqrt(coherence) weights."""
    f = frf.frequency
    sel = (f >= band[0]) & (f <= band[1]) & np.isfinite(frf.response)
    return f[sel], frf.response[sel], np.sqrt(np.clip(frf.coherence[sel], 1e-6, 1))


def levy_estimate(frf: FrequencyResponse, m_r: float, band: tuple[float, float]
                  ) -> tuple[float, float]:
    """Levy's linearisation of Eq. 9 (M_r known) over ``band``, weighted by coherence: (K_r,
    B_r), exact on an exact Eq. 9 FRF and the start of :func:`fit_frf`'s refinement."""
    f, h, w = _band_bins(frf, band)
    s = 2j * np.pi * f
    # H (M s^2 + B s + K) = B s + K  ->  K (H - 1) + B s (H - 1) = -H M s^2
    a = np.stack([h - 1, s * (h - 1)], axis=1)
    rhs = -h * m_r * s * s
    a_ri = np.concatenate([(w[:, None] * a).real, (w[:, None] * a).imag])
    b_ri = np.concatenate([(w * rhs).real, (w * rhs).imag])
    k0, b0 = np.linalg.lstsq(a_ri, b_ri, rcond=None)[0]
    return float(k0), float(b0)


def fit_frf(frf: FrequencyResponse, m_r: float, band: tuple[float, float]
            ) -> tuple[float, float]:
    """Least-squares fit of Eq. 9 (M_r known) to the FRF over ``band``: returns (K_r, B_r).

    Starts from :func:`levy_estimate` and minimises the coherence-weighted error of H itself,
    K_r and B_r kept >= 0.
    """
    f, h, w = _band_bins(frf, band)
    k0, b0 = levy_estimate(frf, m_r, band)

    def residual(p):
        e = w * (eq9_response(f, m_r, p[0], p[1]) - h)
        return np.concatenate([e.real, e.imag])

    sol = optimize.least_squares(residual, [abs(k0), abs(b0)], x_scale=[abs(k0), abs(b0)],
                                 bounds=([0, 0], [np.inf, np.inf]))
    return float(sol.x[0]), float(sol.x[1])


def predicted_resonance(m_r, k_r, b_r):
    """Frequency [Hz] where |Eq. 9| is largest (closed form; vectorised over m_r).

    With y = K - M w^2 the stationarity condition of |G|^2 is
    ``B^2 y^2 - 2 K (M K + B^2) y + B^2 K^2 = 0``; the root with y < K gives the peak.
    """
    m_r = np.asarray(m_r, dtype=float)
    c = m_r * k_r + b_r * b_r
    y = k_r * (c - np.sqrt(c * c - b_r ** 4)) / (b_r * b_r) if b_r > 0 else 0.0 * m_r
    return np.sqrt((k_r - y) / m_r) / (2 * np.pi)


def eq6_bias(m_r: float, k_r: float, b_r: float) -> tuple[float, float]:
    """Relative error of Eq. 6 on an exact Eq. 9 FRF: (K_eq6/K - 1, B_eq6/B - 1)."""
    f_pk = float(predicted_resonance(m_r, k_r, b_r))
    m_pk = float(abs(eq9_response(f_pk, m_r, k_r, b_r)))
    k6, b6 = eq6(m_r, f_pk, m_pk)
    return k6 / k_r - 1, b6 / b_r - 1


@dataclass
class PoseIdentification:
    """The result of one sweep: r [m], M_r [kg m^2], peak [Hz, -], both estimators' K_r, B_r."""

    r: float
    m_r: float
    peak_frequency: float
    peak_magnitude: float
    eq6_stiffness: float
    eq6_damping: float
    fit_stiffness: float
    fit_damping: float
    frf: FrequencyResponse | None = None

    def summary(self) -> dict:
        """Plain-number summary (no FRF arrays)."""
        d = asdict(self)
        d.pop('frf')
        return d


Plant = Callable[[float, np.ndarray], tuple[np.ndarray, float]]
"""A plant runner: (r, delta_phi_d per sample) -> (response per sample, dr/dphi at r)."""


def simulated_sweep(plant_params, settings: SweepSettings) -> Plant:
    """A sweep runner on the simulated robot (:mod:`frogleg_ros.execution.simulated_robot`)."""
    from frogleg_ros.execution.simulated_robot import SimulatedRobot

    def run(r: float, dphi: np.ndarray):
        robot = SimulatedRobot(plant_params, r=r)
        q1, q2 = robot.x[0], robot.x[1]
        meas = robot.run(np.stack([q1 + dphi, q2 - dphi], axis=1))
        if settings.response == 'accelerometer':
            y = meas.accel_radial
        else:
            y = 0.5 * (meas.retainer[:, 0] - meas.retainer[:, 1]) - 0.5 * (q1 - q2)
        return y, float(robot.model.radial_jacobian(0.5 * (q1 - q2)))

    return run


def identify_pose(model: FrogLegModel, r: float, run: Plant, settings: SweepSettings,
                  band_factors: tuple[float, float] = (0.4, 2.5)) -> PoseIdentification:
    """Sweep at r, estimate the FRF and both estimators' K_r, B_r with the model's M_r(r)."""
    one = chirp_command(settings)
    dphi = np.tile(one, int(settings.averages))
    y, drdphi = run(r, dphi)
    return analyse_sweep(model, r, dphi, y, drdphi, settings, len(one), band_factors)


def analyse_sweep(model: FrogLegModel, r: float, dphi: np.ndarray, y: np.ndarray,
                  drdphi: float, settings: SweepSettings, segment: int | None = None,
                  band_factors: tuple[float, float] = (0.4, 2.5)) -> PoseIdentification:
    """FRF, peak and both estimators from a sweep's command deviation and response.

    :param dphi: delta q_r,d per sample [rad]; :param y: the response per sample
        (accelerometer [m/s^2] or retainer deviation [rad], as ``settings.response``);
    :param drdphi: dr/dphi at the pose (scales the accelerometer); :param segment: samples
        per sweep (default: all).
    """
    acc = settings.response == 'accelerometer'
    frf = estimate_frf(dphi, y, settings.dt, segment or len(dphi),
                       differentiate=2 if acc else 0, gain=drdphi if acc else 1.0)
    m_r = float(model.effective_inertia(r))
    f_guess = float(np.sqrt(model.radial_stiffness / m_r) / (2 * np.pi))
    band = (max(settings.f_start * 1.5, 0.3 * f_guess),
            min(settings.f_stop * 0.9, 3.0 * f_guess))
    f_pk, m_pk = peak(frf, band)
    k6, b6 = eq6(m_r, f_pk, m_pk)
    fit_band = (max(settings.f_start * 1.5, band_factors[0] * f_pk),
                min(settings.f_stop * 0.9, band_factors[1] * f_pk))
    kf, bf = fit_frf(frf, m_r, fit_band)
    return PoseIdentification(r, m_r, f_pk, m_pk, k6, b6, kf, bf, frf)


@dataclass
class Identification:
    """Averaged K_r, B_r (both estimators) over the identification poses, and Fig. 4."""

    poses: list[PoseIdentification]
    estimator: str
    radial_stiffness: float
    radial_damping: float
    eq6_stiffness: float
    eq6_damping: float
    fit_stiffness: float
    fit_damping: float
    fig4: list[dict]
    identification_poses: list[float]

    def as_dict(self) -> dict:
        """JSON-ready summary."""
        return {
            'estimator': self.estimator,
            'radial_stiffness': self.radial_stiffness, 'radial_damping': self.radial_damping,
            'eq6': {'radial_stiffness': self.eq6_stiffness, 'radial_damping': self.eq6_damping},
            'fit': {'radial_stiffness': self.fit_stiffness, 'radial_damping': self.fit_damping},
            'poses': [p.summary() for p in self.poses],
            'identification_poses': self.identification_poses,
            'fig4': self.fig4,
        }


def identify(model: FrogLegModel, run: Plant, settings: SweepSettings | None = None,
             poses: Sequence[float] = IDENTIFICATION_POSES,
             fig4_poses: Sequence[float] = (), estimator: str = 'fit',
             progress: Callable[[int, int, float], None] | None = None) -> Identification:
    """Identify K_r, B_r at ``poses`` (averaged) and compare measured with predicted peaks.

    :param model: the controller's model (its M_r(r) is used; its K_r, B_r are not).
    :param run: the sweep runner (simulated robot or a real one).
    :param poses: identification poses [m]; :param fig4_poses: extra poses for Fig. 4 [m].
    :param estimator: ``'fit'`` (default) or ``'eq6'``: which average becomes K_r, B_r.
    :param progress: called as progress(i, n, r) before each sweep.
    """
    if estimator not in ('fit', 'eq6'):
        raise ValueError(f"estimator = {estimator!r}; use 'fit' or 'eq6'")
    settings = settings or SweepSettings()
    all_poses = list(dict.fromkeys([float(p) for p in poses]
                                   + [float(p) for p in fig4_poses]))
    results: dict[float, PoseIdentification] = {}
    for i, r in enumerate(all_poses):
        if progress:
            progress(i, len(all_poses), r)
        results[r] = identify_pose(model, r, run, settings)
    return summarise(results, poses, fig4_poses, estimator)


def summarise(results: dict[float, PoseIdentification], poses: Sequence[float],
              fig4_poses: Sequence[float] = (), estimator: str = 'fit') -> Identification:
    """Average the identification poses' estimates and build the Fig. 4 rows.

    :param results: per-pose results keyed by r [m], covering ``poses`` and ``fig4_poses``.
    """
    if estimator not in ('fit', 'eq6'):
        raise ValueError(f"estimator = {estimator!r}; use 'fit' or 'eq6'")
    missing = [p for p in list(poses) + list(fig4_poses) if float(p) not in results]
    if missing:
        raise ValueError(f'no sweep at r = {missing} m')
    all_poses = list(results)
    ident = [results[float(p)] for p in poses]
    k6 = float(np.mean([p.eq6_stiffness for p in ident]))
    b6 = float(np.mean([p.eq6_damping for p in ident]))
    kf = float(np.mean([p.fit_stiffness for p in ident]))
    bf = float(np.mean([p.fit_damping for p in ident]))
    k_r, b_r = (kf, bf) if estimator == 'fit' else (k6, b6)
    fig4 = []
    for r in [float(p) for p in fig4_poses]:
        res = results[r]
        pred = float(predicted_resonance(res.m_r, k_r, b_r))
        fig4.append({'r': r, 'measured_peak_hz': res.peak_frequency, 'predicted_peak_hz': pred,
                     'error_percent': 100 * (pred / res.peak_frequency - 1),
                     'identification_pose': r in [float(p) for p in poses]})
    return Identification([results[r] for r in all_poses], estimator, k_r, b_r, k6, b6, kf, bf,
                          fig4, [float(p) for p in poses])


def write_params(ident: Identification, path: str | Path, source: str = '') -> Path:
    """Write K_r, B_r as a ROS 2 params file the compensator loads (``model:`` section)."""
    import yaml
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {'/**': {'ros__parameters': {'model': {
        'radial_stiffness': round(ident.radial_stiffness, 6),
        'radial_damping': round(ident.radial_damping, 6),
        'estimator': ident.estimator,
        'identification_poses': [round(r, 6) for r in ident.identification_poses],
    }}}}
    header = ('# Copyright 2026 The frogleg_ros Authors\n# SPDX-License-Identifier: Apache-2.0\n'
              '#\n# K_r and B_r of Eq. 5 identified by `ros2 run frogleg_ros identify`'
              + (f' ({source})' if source else '') + '.\n')
    path.write_text(header + yaml.safe_dump(doc, sort_keys=False))
    return path
