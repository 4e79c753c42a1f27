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

"""The paper's figures as PNG files (matplotlib, headless): Fig. 4 and Fig. 5-style plots."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

matplotlib.use('Agg')

__all__ = ['plot_fig4', 'plot_fig5']


def plot_fig4(rows: Sequence[Mapping], path: str | Path) -> Path:
    """Measured FRF peak and the model's predicted resonance against blade position.

    :param rows: Fig. 4 rows (``r``, ``measured_peak_hz``, ``predicted_peak_hz``,
        ``identification_pose``) as :func:`frogleg_ros.identification.identify` returns.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    r = np.array([row['r'] for row in rows]) * 1e3
    meas = np.array([row['measured_peak_hz'] for row in rows])
    pred = np.array([row['predicted_peak_hz'] for row in rows])
    ident = np.array([bool(row['identification_pose']) for row in rows])
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=120)
    ax.plot(r, meas, 'o-', label='measured FRF peak (simulated robot)')
    ax.plot(r, pred, 's--', mfc='none', label='model (Eq. 9, identified K_r, B_r)')
    ax.plot(r[ident], meas[ident], 'kx', ms=10, mew=2, label='identification poses')
    ax.set_xlabel('blade position r [mm]')
    ax.set_ylabel('resonance frequency [Hz]')
    ax.set_title('Fig. 4: pose-dependent radial resonance')
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_fig5(title: str, curves: Mapping[str, Mapping[str, np.ndarray]], motion_end: float,
              window: float, path: str | Path) -> Path:
    """Blade position error and acceleration against time for each controller on one move.

    :param curves: controller -> {'t': s, 'error': m, 'accel': m/s^2}.
    :param motion_end: time the reference reaches the goal [s]; :param window: RMS window [s].
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7.5, 6.0), dpi=110, sharex=True)
    for name, c in curves.items():
        ax1.plot(c['t'], c['accel'], lw=0.9, label=name)
        ax2.plot(c['t'], np.asarray(c['error']) * 1e6, lw=0.9, label=name)
    for ax in (ax1, ax2):
        ax.axvspan(motion_end, motion_end + window, color='0.9', zorder=0)
        ax.grid(True, alpha=0.3)
    ax1.set_ylabel('blade radial accel. [m/s^2]')
    ax2.set_ylabel('radial error r - r_d [um]')
    ax2.set_xlabel('time [s] (shaded: RMS window)')
    lim = max((np.max(np.abs(np.asarray(c['error'])[np.asarray(c['t']) >= motion_end]))
               for c in curves.values()), default=1e-6) * 1e6
    ax2.set_ylim(-1.2 * lim, 1.2 * lim)
    ax1.set_title(title)
    ax1.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
