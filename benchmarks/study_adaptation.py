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

"""Does adaptation recover the exact model's residual? (beyond the paper)

Run from the repository root with ``python -m benchmarks.study_adaptation [--plot DIR]
[--json] [--per-move]``: the simulated robot with its couplings' K_r -10, -5, +5, +10 % off the
identified model's, or with an undeclared 128 g wafer, sensor noise on (5 urad on the retainer
angles, 0.05 m/s^2 on the blade accelerometer); ltv and ltv_coriolis make the first three of
Table 2's moves, then all eight, with and without adaptation and with the exact model
(:func:`frogleg_ros.analysis.adaptation.adaptation_study`). Simulation numbers: the machine's load
does not change them.
"""

import argparse
import json
from pathlib import Path
import sys

from frogleg_ros.analysis.adaptation import adaptation_study, summary
from frogleg_ros.core.model import FrogLegModel

__all__ = ['main']

CONFIG = Path(__file__).resolve().parent.parent / 'config'


def _fmt(v, spec) -> str:
    return 'refused' if v is None else format(v, spec)


def summary_table(rows, controllers) -> str:
    """The averages over Table 2's moves and the estimate after the warm-up, per case."""
    lines = [f'{"case":<14}{"controller":<15}{"without [um]":>13}{"with [um]":>11}'
             f'{"exact [um]":>12}{"K_r err [%]":>13}{"B_r err [%]":>13}{"payload err [g]":>17}']
    for row in rows:
        for key in controllers:
            s = summary(row, key)
            lines.append(f'{row["case"]:<14}{key:<15}{s["without_um"]:>13.2f}'
                         f'{s["with_um"]:>11.2f}{s["exact_um"]:>12.2f}'
                         f'{_fmt(s["stiffness_error_percent"], "+.3f"):>13}'
                         f'{_fmt(s["damping_error_percent"], "+.2f"):>13}'
                         f'{_fmt(s["payload_error_g"], "+.2f"):>17}')
    return '\n'.join(lines)


def per_move_table(row, key) -> str:
    """One case and controller, move by move: residuals both ways and the estimate after."""
    t = row['truth']
    lines = [f'{row["case"]}, {key} (truth: K_r {t["radial_stiffness"]:.2f} N m/rad, B_r '
             f'{t["radial_damping"]:.4f} N m s/rad, payload {t["payload_mass"] * 1e3:.0f} g)',
             f'{"move [mm]":<19}{"without [um]":>13}{"with [um]":>11}{"K_r":>18}{"B_r":>20}'
             f'{"payload [g]":>16}']
    for i, (m, a, b, e) in enumerate(zip(row['moves'], row['without'][key], row['with'][key],
                                         row['estimates'][key])):
        tag = ' (warm-up)' if i < row['warmup'] else ''
        name = f'{m[0] * 1e3:.0f}-{m[1] * 1e3:.0f}{tag}'
        if e is None:
            est = f'{"samples refused":>54}'
        else:
            est = (f'{e["radial_stiffness"]:>10.2f} +-{e["stiffness_std"]:5.2f}'
                   f'{e["radial_damping"]:>11.4f} +-{e["damping_std"]:.4f}'
                   f'{e["payload_mass"] * 1e3:>9.1f} +-{e["payload_std"] * 1e3:4.1f}')
        lines.append(f'{name:<19}{a:>13.2f}{b:>11.2f}{est}')
    return '\n'.join(lines)


def main(args=None) -> int:
    """Print the summary (and per-move tables); optionally plot and print JSON."""
    p = argparse.ArgumentParser(prog='study_adaptation', description=__doc__.split('\n')[0])
    p.add_argument('--plot', metavar='DIR', help='write adaptation.png into DIR')
    p.add_argument('--json', action='store_true', help='print the rows as JSON')
    p.add_argument('--per-move', action='store_true',
                   help='also print every move of every case')
    opts = p.parse_args(args)
    model = FrogLegModel.from_params_file(CONFIG / 'frogleg.yaml', CONFIG / 'identified.yaml')

    def say(what):
        print(f'\rstudy_adaptation: {what:<30}', end='', file=sys.stderr, flush=True)
    rows = adaptation_study(model, progress=say)
    print('', file=sys.stderr)
    controllers = list(rows[0]['with'])
    if opts.json:
        print(json.dumps(rows, indent=2))
    else:
        print("Average RMS residual on Table 2's eight moves after three warm-up moves [um], "
              'default robot, sensor noise on; estimate after the warm-up minus the truth; '
              f'model K_r = {model.radial_stiffness:.2f} N m/rad, B_r = '
              f'{model.radial_damping:.4f} N m s/rad identified, no payload')
        print(summary_table(rows, controllers))
        if opts.per_move:
            for row in rows:
                for key in controllers:
                    print('\n' + per_move_table(row, key))
    if opts.plot:
        from frogleg_ros.analysis.plots import plot_adaptation
        print(f'plot: {plot_adaptation(rows, Path(opts.plot) / "adaptation.png")}',
              file=sys.stderr if opts.json else sys.stdout)
    return 0


if __name__ == '__main__':
    sys.exit(main())
