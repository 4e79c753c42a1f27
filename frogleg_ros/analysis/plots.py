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

"""The paper's figures as PNG files (matplotlib, headless): Fig. 4 and Fig. 5-style plots, and
the studies beyond the paper (sensitivity, cycle time, adaptation)."""

from __future__ import annotations

from pathlib import Path
from typing import Collection, Mapping, Sequence

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

matplotlib.use('Agg')

__all__ = ['plot_fig4', 'plot_fig5', 'fig5_figure', 'plot_sensitivity', 'plot_cycle_time',
           'plot_adaptation']


def plot_fig4(rows: Sequence[Mapping], path: str | Path) -> Path:
    """Measured FRF peak and the model's predicted resonance against blade position.

    :param rows: Fig. 4 rows (``r``, ``measured_peak_hz``, ``predicted_peak_hz``,
        ``identification_pose``) as :func:`frogleg_ros.estimation.identification.identify` returns.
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
              window: float, path: str | Path,
              foreground: Collection[str] | None = None) -> Path:
    """Blade acceleration and position error against time for each controller on one move,
    and the error again zoomed on the RMS window.

    The error panel's scale is set by the largest excursion after the reference arrives (the
    shapers' and the uncompensated arm's, up to millimetres); the third panel shows only the
    RMS window at the scale of the ``foreground`` curves (the FBS controllers: a few um), with
    the other curves drawn lighter behind them.

    :param curves: controller label -> {'t': s, 'error': m, 'accel': m/s^2}.
    :param motion_end: time the reference reaches the goal [s]; :param window: RMS window [s].
    :param foreground: labels drawn in full and used for the zoomed scale (default: all).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = fig5_figure(title, curves, motion_end, window, foreground)
    fig.savefig(path)
    plt.close(fig)
    return path


def fig5_figure(title: str, curves: Mapping[str, Mapping[str, np.ndarray]], motion_end: float,
                window: float, foreground: Collection[str] | None = None) -> plt.Figure:
    """The figure :func:`plot_fig5` saves (three axes: acceleration, error, error in the RMS
    window), for the caller to save or inspect and close."""
    front = set(curves) if foreground is None else set(foreground) & set(curves)
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(7.5, 8.6), dpi=110,
                                        gridspec_kw={'height_ratios': [1.0, 1.0, 1.2]})
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    in_window = {}
    for i, (name, c) in enumerate(curves.items()):
        t = np.asarray(c['t'])
        err_um = np.asarray(c['error']) * 1e6
        style = {'color': colours[i % len(colours)], 'label': name}
        style.update({'lw': 1.4, 'zorder': 3} if name in front else
                     {'lw': 0.8, 'alpha': 0.35, 'zorder': 2})
        ax1.plot(t, c['accel'], **style)
        ax2.plot(t, err_um, **style)
        ax3.plot(t, err_um, **style)
        sel = (t >= motion_end) & (t <= motion_end + window)
        in_window[name] = float(np.max(np.abs(err_um[sel]))) if np.any(sel) else 0.0
    for ax in (ax1, ax2):
        ax.axvspan(motion_end, motion_end + window, color='0.9', zorder=0)
    for ax in (ax1, ax2, ax3):
        ax.grid(True, alpha=0.3)
    ax2.sharex(ax1)
    ax1.set_ylabel('blade radial accel. [m/s^2]')
    ax2.set_ylabel('radial error r - r_d [um]')
    ax2.set_xlabel('time [s] (shaded: RMS window)')
    lim = max((np.max(np.abs(np.asarray(c['error'])[np.asarray(c['t']) >= motion_end]))
               for c in curves.values()), default=1e-6) * 1e6
    ax2.set_ylim(-1.2 * lim, 1.2 * lim)
    zoom = max((in_window[name] for name in front), default=0.0)
    zoom = 1.3 * zoom if zoom > 0 else 1.3 * max(in_window.values(), default=1.0)
    zoom = max(zoom, 1e-3)  # a curve that is exactly zero still gets an axis
    margin = 0.02 * window
    ax3.set_xlim(motion_end - margin, motion_end + window + margin)
    ax3.set_ylim(-zoom, zoom)
    ax3.set_ylabel('radial error [um]')
    ax3.set_xlabel('time [s]: the RMS window only, at the scale of '
                   + (', '.join(n for n in curves if n in front) or 'the curves'))
    ax1.set_title(title)
    ax1.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    return fig


def plot_sensitivity(stiffness_rows: Sequence[Mapping], payload_rows: Sequence[Mapping],
                     path: str | Path) -> Path:
    """Average RMS residual against K_r error (left) and payload mismatch (right), log scale.

    :param stiffness_rows: :func:`frogleg_ros.analysis.sensitivity.stiffness_sweep` rows.
    :param payload_rows: :func:`frogleg_ros.analysis.sensitivity.payload_sweep` rows.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10.0, 4.2), dpi=110, sharey=True)
    for ax, rows, x_key, scale, label in (
            (ax1, stiffness_rows, 'error', 100.0, "K_r error of the controllers' model [%]"),
            (ax2, payload_rows, 'delta', 1e3, 'payload assumed minus true [g] (true: wafer)')):
        if not rows:
            continue
        x = np.array([r[x_key] for r in rows]) * scale
        for key in rows[0]['average_rms_um']:
            ax.semilogy(x, [r['average_rms_um'][key] for r in rows], 'o-', ms=3, label=key)
        ax.set_xlabel(label)
        ax.grid(True, which='both', alpha=0.3)
    ax1.set_ylabel('average RMS residual, Table 2 moves [um]')
    ax1.legend(fontsize=8)
    ax1.set_title('identification error')
    ax2.set_title('payload (wafer) mismatch')
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_cycle_time(rows: Sequence[Mapping], path: str | Path,
                    scaled: str = "Eq. 11's acceleration and jerk") -> Path:
    """Mean move-and-settle time (220 <-> 580 mm) against the Eq. 11 scale per controller;
    open markers where a command exceeds the motors' limits.

    :param rows: :func:`frogleg_ros.analysis.cycle_time.cycle_time_study` rows.
    :param scaled: what the scale multiplies (the x-axis label).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7.0, 4.4), dpi=110)
    scales = sorted({r['scale'] for r in rows})
    for key in dict.fromkeys(r['controller'] for r in rows):
        xs, ys, ok = [], [], []
        for s in scales:
            cells = [r for r in rows if r['controller'] == key and r['scale'] == s]
            if cells and all(c['move_and_settle_s'] is not None for c in cells):
                xs.append(s)
                ys.append(np.mean([c['move_and_settle_s'] for c in cells]))
                ok.append(all(c['within_motor_limits'] for c in cells))
        if not xs:
            continue
        line, = ax.plot(xs, ys, '-', lw=1, label=key)
        for x, y, good in zip(xs, ys, ok):
            ax.plot(x, y, 'o', color=line.get_color(), mfc=line.get_color() if good else 'none')
    ax.set_xlabel(f'{scaled}, multiple')
    ax.set_ylabel('move-and-settle to 10 um [s]')
    ax.set_title('220 <-> 580 mm, mean of both directions (open: beyond the motor limits)',
                 fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_adaptation(rows: Sequence[Mapping], path: str | Path,
                    controllers: Sequence[str] = ('ltv', 'ltv_coriolis')) -> Path:
    """Residual per move with (solid) and without (dotted) adaptation, one panel per
    controller, and the estimates' errors per move (K_r [%], payload [g], of the first
    controller's adapted run) with their standard deviations.

    :param rows: :func:`frogleg_ros.analysis.adaptation.adaptation_study` rows.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 2, figsize=(11.0, 7.6), dpi=110)
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    for ax, key in zip(axes[0], controllers):
        for c, row in zip(colours, rows):
            x = np.arange(1, len(row['moves']) + 1)
            ax.semilogy(x, row['with'][key], 'o-', color=c, ms=3, label=row['case'])
            ax.semilogy(x, row['without'][key], ':', color=c)
        ax.axvline(rows[0]['warmup'] + 0.5, color='k', lw=0.8)
        ax.set_title(f'{key}: adapting (solid), not adapting (dotted)')
        ax.set_xlabel('move (warm-up left of the line, then Table 2)')
        ax.grid(True, which='both', alpha=0.3)
    axes[0][0].set_ylabel('RMS residual at the goal [um]')
    axes[0][0].legend(fontsize=8)
    key = controllers[0]
    for ax, name, std, scale, unit in ((axes[1][0], 'radial_stiffness', 'stiffness_std', None,
                                        'K_r estimate - truth [%]'),
                                       (axes[1][1], 'payload_mass', 'payload_std', 1e3,
                                        'payload estimate - truth [g]')):
        for c, row in zip(colours, rows):
            est = row['estimates'][key]
            x = np.array([i + 1 for i, e in enumerate(est) if e is not None])
            v = np.array([e[name] for e in est if e is not None])
            s = np.array([e[std] for e in est if e is not None])
            truth = row['truth'][name]
            k = 100.0 / truth if scale is None else scale
            ax.errorbar(x, (v - truth) * k, yerr=s * k, fmt='o-', color=c, ms=3, capsize=2,
                        label=row['case'])
        ax.axhline(0.0, color='k', lw=0.8)
        ax.set_xlabel(f'move ({key}, adapting)')
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
    axes[1][0].set_title('K_r estimate after each move (+- 1 std)')
    axes[1][1].set_title('payload estimate after each move (+- 1 std)')
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
