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

"""The study behind the B-spline defaults of FBSSettings: accuracy against compute time.

Run from the repository root with ``python -m benchmarks.study_knots`` (``--discretization
foh`` for the first-order hold). For every B-spline degree in (3, 4, 5) and interior knot
spacing in (10, 15, 20, 30, 40, 50) ms, LTV FBS with the identified model
(config/identified.yaml) compensates the paper's eight moves (Eq. 11 limits, 1 kHz) and
prints:

* the median LTV compute time of the 220 -> 580 mm move (M_r at every sample included),
* the RMS residual at the goal (0.5 s after the reference arrives, as in Table 2), averaged
  over the eight moves, on the ideal plant (truth = the controller's model, so only the
  least-squares fit of Eq. 8 is left) and on the default plant (true couplings, Coriolis
  terms),
* the largest tracking error |r - r_ref| during the motion on the ideal plant (any move),
* the command's acceleration at the start of the 220 -> 580 mm move, |phi_c''(0)|: FBS fixes
  ``degree // 2 + 1`` coefficients at each end, which zeroes it for degree >= 4 but not for
  degree 3, whose command starts with a step in acceleration.

The simulated motors move linearly between command samples, so with ``zoh`` (Eq. 10 as the
paper writes it) the model is half a sample off during the motion: at 0.2 m/s that alone is
about 100 um of tracking error while moving, and nothing at rest. ``--discretization foh``
removes it and shows the B-spline's own tracking error.

One BLAS thread (threadpoolctl, when installed) so the times compare with bench_fbs.
"""

import argparse
from pathlib import Path
import statistics
import time

import numpy as np

from frogleg_ros.analysis.experiment import make_plant, run_move
from frogleg_ros.analysis.scoring import PAPER_MOVES
from frogleg_ros.compensation.fbs import fbs, FBSSettings
from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.planning.trajectory import plan_move, sample

__all__ = ['main', 'study']

CONFIG = Path(__file__).resolve().parent.parent / 'config'
DEGREES = (3, 4, 5)
SPACINGS = (0.01, 0.015, 0.02, 0.03, 0.04, 0.05)
DT = 0.001
TIMING_RUNS = 25


def _time_ltv(comp: FeedforwardController, r: np.ndarray, runs: int) -> float:
    for _ in range(3):
        comp.command(r, 0.0)
    times = []
    for _ in range(runs):
        begin = time.perf_counter()
        comp.command(r, 0.0)
        times.append(time.perf_counter() - begin)
    return statistics.median(times)


def study(model: FrogLegModel, discretization: str = 'zoh', runs: int = TIMING_RUNS,
          degrees=DEGREES, spacings=SPACINGS) -> list[dict]:
    """One row per (degree, spacing): times [ms] and errors [um]."""
    plants = {'ideal': make_plant('ideal', model), 'default': make_plant('default', model)}
    timing_move = sample(plan_move(0.22, 0.58), DT, 0.5).position
    phi_d = model.half_angle(timing_move)
    m_r = model.effective_inertia(timing_move)
    rows = []
    for degree in degrees:
        for spacing in spacings:
            settings = FBSSettings(degree=degree, knot_spacing=spacing,
                                   discretization=discretization)
            comp = FeedforwardController(model, 'ltv', settings, DT)
            row = {'degree': degree, 'spacing_ms': spacing * 1e3,
                   'ltv_ms': _time_ltv(comp, timing_move, runs) * 1e3}
            spline = fbs(phi_d, m_r, model.radial_stiffness, model.radial_damping, DT,
                         settings).spline()
            row['start_accel'] = abs(float(spline.derivative(2)(0.0)))
            motion_peak = 0.0
            for name, plant in plants.items():
                rms = []
                for start, goal in PAPER_MOVES:
                    res = run_move(plant, comp, start, goal)
                    rms.append(res.rms)
                    if name == 'ideal':
                        moving = res.t < res.motion_end
                        motion_peak = max(motion_peak, float(np.max(np.abs(res.error[moving]))))
                row[f'{name}_rms_um'] = float(np.mean(rms)) * 1e6
            row['ideal_motion_peak_um'] = motion_peak * 1e6
            rows.append(row)
    return rows


def main(args=None) -> None:
    """Print the study's table."""
    p = argparse.ArgumentParser(prog='study_knots', description=__doc__.split('\n\n')[0])
    p.add_argument('--discretization', choices=('zoh', 'foh'), default='zoh')
    p.add_argument('--runs', type=int, default=TIMING_RUNS, help='timing runs per setting')
    opts = p.parse_args(args)
    limiter = None
    try:
        from threadpoolctl import threadpool_limits
        limiter = threadpool_limits(1)
    except ImportError:
        pass
    model = FrogLegModel.from_params_file(CONFIG / 'frogleg.yaml', CONFIG / 'identified.yaml')
    default = FBSSettings()
    print(f'LTV FBS ({opts.discretization}), identified K_r = {model.radial_stiffness:.3f} '
          f'N m/rad, B_r = {model.radial_damping:.4f} N m s/rad; the paper\'s 8 moves; '
          f'current default: degree {default.degree}, {default.knot_spacing * 1e3:g} ms')
    print(f'{"degree":>6} {"knots":>7} {"LTV time":>9} {"RMS at goal [um]":>20} '
          f'{"max |e| moving":>15} {"start accel":>14}')
    print(f'{"":>6} {"[ms]":>7} {"[ms]":>9} {"ideal":>9} {"default":>10} {"ideal [um]":>15} '
          f'{"[rad/s^2]":>14}')
    for row in study(model, opts.discretization, opts.runs):
        mark = ' <- default' if (row['degree'] == default.degree and abs(
            row['spacing_ms'] - default.knot_spacing * 1e3) < 1e-9) else ''
        print(f'{row["degree"]:>6d} {row["spacing_ms"]:>7.0f} {row["ltv_ms"]:>9.2f} '
              f'{row["ideal_rms_um"]:>9.3f} {row["default_rms_um"]:>10.3f} '
              f'{row["ideal_motion_peak_um"]:>15.2f} {row["start_accel"]:>14.3g}{mark}')
    if limiter is not None:
        limiter.restore_original_limits()


if __name__ == '__main__':
    main()
