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

"""What the controllers buy in cycle time (beyond the paper).

Run from the repository root with ``python -m benchmarks.study_cycle_time [--plot DIR]
[--json] [--velocity-too]``: 220 -> 580 mm and back with Eq. 11's acceleration and jerk
(``--velocity-too``: and velocity) scaled 1x, 1.5x, 2x and 3x, every controller, on the default
simulated robot: move-and-settle time to 10 um (:mod:`frogleg_ros.analysis.cycle_time`) and each
controller's shortest one. Simulation numbers: the
machine's load does not change them.
"""

import argparse
import json
from pathlib import Path
import sys

from frogleg_ros.analysis.cycle_time import cycle_time_study, headline
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.execution.simulated_robot import PlantParameters

__all__ = ['main']

CONFIG = Path(__file__).resolve().parent.parent / 'config'


def main(args=None) -> int:
    """Print the move-and-settle table and the headline; optionally plot and print JSON."""
    p = argparse.ArgumentParser(prog='study_cycle_time', description=__doc__.split('\n')[0])
    p.add_argument('--plot', metavar='DIR', help='write cycle_time.png into DIR')
    p.add_argument('--json', action='store_true', help='print the rows as JSON')
    p.add_argument('--velocity-too', action='store_true',
                   help="scale Eq. 11's velocity as well as its acceleration and jerk")
    opts = p.parse_args(args)
    model = FrogLegModel.from_params_file(CONFIG / 'frogleg.yaml', CONFIG / 'identified.yaml')
    plant = PlantParameters(description=model.description)

    def say(what):
        print(f'\rstudy_cycle_time: {what:<36}', end='', file=sys.stderr, flush=True)
    rows = cycle_time_study(model, plant, progress=say, velocity=opts.velocity_too)
    print('', file=sys.stderr)
    best = headline(rows)
    if opts.json:
        print(json.dumps({'rows': rows, 'headline': best}, indent=2))
    else:
        keys = list(best)
        scales = list(dict.fromkeys(r['scale'] for r in rows))
        print('move-and-settle to 10 um [s], mean of 220->580 and 580->220 (* beyond the '
              'motor limits, - not settled)')
        print(f'{"scale":<8}{"motion":>8}' + ''.join(f'{k:>13}' for k in keys))
        for s in scales:
            cells = {k: [r for r in rows if r['scale'] == s and r['controller'] == k]
                     for k in keys}
            motion = sum(c['motion_s'] for c in cells[keys[0]]) / len(cells[keys[0]])
            line = f'{s:<8g}{motion:>8.3f}'
            for k in keys:
                c = cells[k]
                if any(x['move_and_settle_s'] is None for x in c):
                    line += f'{"-":>13}'
                    continue
                mark = '' if all(x['within_motor_limits'] for x in c) else '*'
                line += f'{sum(x["move_and_settle_s"] for x in c) / len(c):>12.3f}{mark:1}'
            print(line)
        print(f'{"best":<16}' + ''.join(
            f'{"-":>13}' if b['move_and_settle_s'] is None
            else f'{b["move_and_settle_s"]:>8.3f}@{b["scale"]:<3g}' + ' '
            for b in best.values()))
    if opts.plot:
        from frogleg_ros.analysis.plots import plot_cycle_time
        name = 'cycle_time_velocity.png' if opts.velocity_too else 'cycle_time.png'
        scaled = "Eq. 11's velocity, acceleration and jerk" if opts.velocity_too else None
        path = plot_cycle_time(rows, Path(opts.plot) / name, *([scaled] if scaled else []))
        print(f'plot: {path}',
              file=sys.stderr if opts.json else sys.stdout)
    return 0


if __name__ == '__main__':
    sys.exit(main())
