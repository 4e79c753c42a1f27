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

"""Fig. 5: the error panel at the scale of the largest excursion, and the RMS window zoomed to
the scale of the LTV controllers, with the baselines drawn lighter behind them."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from frogleg_ros.analysis.experiment import make_plant, run_experiment
from frogleg_ros.analysis.plots import fig5_figure
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.tools.experiment import write_plots

MOTION_END, WINDOW = 1.0, 0.5


def curve(amplitude_m: float) -> dict:
    """A decaying ringing of the given amplitude that starts when the reference arrives."""
    t = np.arange(0.0, 2.0, 1e-3)
    ring = np.where(t >= MOTION_END, np.cos(2 * np.pi * 8.0 * (t - MOTION_END)), 0.0)
    return {'t': t, 'error': amplitude_m * ring, 'accel': 0.1 * ring}


def test_fig5_zooms_the_rms_window_on_the_foreground_curves_and_lightens_the_rest():
    curves = {'LTV FBS': curve(3e-6), 'ZVD shaper': curve(2e-3)}
    fig = fig5_figure('move', curves, MOTION_END, WINDOW, foreground=['LTV FBS'])
    try:
        accel, error, zoom = fig.axes
        # the error panel holds the shaper's 2 mm, the zoomed one the LTV curve's 3 um
        assert error.get_ylim() == pytest.approx((-2400.0, 2400.0))
        assert zoom.get_ylim() == pytest.approx((-3.9, 3.9))
        low, high = zoom.get_xlim()
        assert low < MOTION_END < MOTION_END + WINDOW < high < MOTION_END + 1.1 * WINDOW
        for ax in (accel, error, zoom):
            alpha = {line.get_label(): line.get_alpha() for line in ax.get_lines()}
            assert alpha['LTV FBS'] is None and alpha['ZVD shaper'] < 0.5
    finally:
        plt.close(fig)


def test_fig5_without_a_foreground_draws_every_curve_in_full_at_the_largest_scale():
    curves = {'LTV FBS': curve(3e-6), 'uncompensated': curve(3e-4)}
    fig = fig5_figure('move', curves, MOTION_END, WINDOW)
    try:
        zoom = fig.axes[2]
        assert zoom.get_ylim() == pytest.approx((-390.0, 390.0))
        assert all(line.get_alpha() is None for line in zoom.get_lines())
    finally:
        plt.close(fig)


def test_the_experiments_plots_put_the_ltv_controllers_in_front(tmp_path, monkeypatch):
    model = FrogLegModel(radial_stiffness=152.94, radial_damping=1.118)
    result = run_experiment(model, make_plant('default', model), [(0.22, 0.40)],
                            ('ltv', 'lti400', 'none'))
    seen = {}

    def record(title, curves, motion_end, window, path, foreground=None):
        seen.update(title=title, labels=list(curves), foreground=foreground)
        return path

    monkeypatch.setattr('frogleg_ros.analysis.plots.plot_fig5', record)
    assert write_plots(result, tmp_path) == [str(tmp_path / 'fig5_220_400.png')]
    assert seen == {'title': '220 -> 400 mm',
                    'labels': ['LTV FBS', 'LTI FBS (400 mm)', 'uncompensated'],
                    'foreground': ['LTV FBS']}
