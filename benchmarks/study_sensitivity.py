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

"""How exact must the identification be? (beyond the paper)

Run from the repository root with ``python -m benchmarks.study_sensitivity [--plot DIR]
[--json]``: the average RMS residual on Table 2's moves (default simulated robot) of ltv,
ltv_coriolis, zv and lti400 with the controllers' K_r off by -20 % to +20 %
(:func:`frogleg_ros.analysis.sensitivity.stiffness_sweep`) and with a 0.128 kg wafer on the robot
and 0 to 0.256 kg in the model (:func:`frogleg_ros.analysis.sensitivity.payload_sweep`). Simulation
numbers: the machine's load does not change them.
"""

import argparse
import json
from pathlib import Path
import sys

from frogleg_ros.analysis.sensitivity import payload_sweep, stiffness_sweep
from frogleg_ros.core.model import FrogLegModel

__all__ = ['main']

CONFIG = Path(__file__).resolve().parent.parent / 'config'


def _table(rows, x_key, x_label, fmt) -> str:
    keys = list(rows[0]['average_rms_um'])
    lines = [f'{x_label:<24}' + ''.join(f'{k:>14}' for k in keys)]
    for r in rows:
        lines.append(f'{fmt(r[x_key]):<24}' + ''.join(f'{r["average_rms_um"][k]:>14.2f}'
                                                      for k in keys))
    return '\n'.join(lines)


def main(args=None) -> int:
    """Print both sweeps (um); optionally plot them and print JSON."""
    p = argparse.ArgumentParser(prog='study_sensitivity', description=__doc__.split('\n')[0])
    p.add_argument('--plot', metavar='DIR', help='write sensitivity.png into DIR')
    p.add_argument('--json', action='store_true', help='print the rows as JSON')
    opts = p.parse_args(args)
    model = FrogLegModel.from_params_file(CONFIG / 'frogleg.yaml', CONFIG / 'identified.yaml')

    def say(what):
        print(f'\rstudy_sensitivity: {what:<30}', end='', file=sys.stderr, flush=True)
    k_rows = stiffness_sweep(model, progress=say)
    p_rows = payload_sweep(model, progress=say)
    print('', file=sys.stderr)
    if opts.json:
        print(json.dumps({'stiffness': k_rows, 'payload': p_rows}, indent=2))
    else:
        print("Average RMS residual on Table 2's moves [um], default robot; "
              f'K_r = {model.radial_stiffness:.2f} N m/rad identified')
        print(_table(k_rows, 'error', 'K_r error', lambda e: f'{e * 100:+.0f} %'))
        print('\n0.128 kg wafer on the robot; the model assumes 0.128 kg + delta')
        print(_table(p_rows, 'delta', 'payload delta', lambda d: f'{d * 1e3:+.0f} g'))
    if opts.plot:
        from frogleg_ros.analysis.plots import plot_sensitivity
        print(f'plot: {plot_sensitivity(k_rows, p_rows, Path(opts.plot) / "sensitivity.png")}',
              file=sys.stderr if opts.json else sys.stdout)
    return 0


if __name__ == '__main__':
    sys.exit(main())
