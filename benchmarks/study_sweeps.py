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

"""How short may the identification sweeps be? (the main job's sweep length)

Run from the repository root with ``python -m benchmarks.study_sweeps [--json]``: for each
sweep setting (chirp length, settle after it, band) the whole identification timeline of the
main job (:func:`frogleg_ros.estimation.sweep_timeline.timeline`: 3 identification poses, then the
other 16 Fig. 4 poses, the moves between them and the rest after each move) is played on the
default simulated robot in-process, exactly as the plant node executes it, and analysed as
``identify`` does. It prints the simulated time of the timeline, K_r and B_r (fit of Eq. 9)
with their errors against the truth (the couplings' 153 N m/rad and 1.12 N m s/rad, Table 1),
and the largest Fig. 4 error (predicted against measured resonance, 19 poses). Simulation
numbers: the machine's load does not change them.
"""

import argparse
import json
import sys

from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.robot_description import default_params_file, RobotDescription
from frogleg_ros.estimation.identification import (analyse_sweep, FIG4_POSES, IDENTIFICATION_POSES,
                                                   summarise, SweepSettings)
from frogleg_ros.estimation.sweep_timeline import (MOVE_SETTLE, simulate_timeline, sweep_poses,
                                                   timeline)
from frogleg_ros.execution.simulated_robot import PlantParameters, SimulatedRobot

__all__ = ['main', 'CASES', 'run_case']

#: (duration [s], settle [s], f_start [Hz], f_stop [Hz], move settle [s]); the first is what
#: the main job used before (6 s of 3-15 Hz, 1.5 s settle).
CASES = ((6.0, 1.5, 3.0, 15.0, 1.0), (4.0, 1.0, 3.0, 15.0, 1.0), (3.0, 1.0, 3.0, 15.0, 1.0),
         (2.0, 1.0, 3.0, 15.0, 1.0), (2.0, 0.8, 4.0, 13.0, 1.0), (1.5, 0.8, 4.0, 13.0, 1.0),
         (1.0, 0.8, 4.0, 13.0, 1.0), (2.0, 0.8, 4.0, 13.0, 0.5))


def run_case(desc: RobotDescription, duration: float, settle: float, f_start: float,
             f_stop: float, move_settle: float = MOVE_SETTLE) -> dict:
    """One setting: the timeline's simulated time, K_r, B_r and the largest Fig. 4 error."""
    model = FrogLegModel(desc)
    settings = SweepSettings(duration=duration, settle=settle, f_start=f_start, f_stop=f_stop,
                             taper=min(SweepSettings.taper, duration / 4))
    poses = sweep_poses(IDENTIFICATION_POSES, FIG4_POSES)
    segments = timeline(model, poses, settings, start_r=0.22, move_settle=move_settle,
                        return_to=0.22)
    robot = SimulatedRobot(PlantParameters(description=desc), r=0.22)
    responses = simulate_timeline(robot, segments)
    sweeps = [s for s in segments if s.kind == 'sweep']
    results = {}
    for seg, y in zip(sweeps, responses):
        phi0 = float(model.half_angle(seg.r))
        results[seg.r] = analyse_sweep(model, seg.r, seg.dphi, y,
                                       float(model.radial_jacobian(phi0)), settings)
    ident = summarise(results, IDENTIFICATION_POSES, FIG4_POSES)
    k_true, b_true = desc.coupling_stiffness, desc.coupling_damping
    return {'duration_s': duration, 'settle_s': settle, 'band_hz': [f_start, f_stop],
            'move_settle_s': move_settle,
            'timeline_s': sum(s.motor.shape[0] for s in segments) * settings.dt,
            'radial_stiffness': ident.radial_stiffness, 'radial_damping': ident.radial_damping,
            'stiffness_error_percent': 100 * (ident.radial_stiffness / k_true - 1),
            'damping_error_percent': 100 * (ident.radial_damping / b_true - 1),
            'fig4_max_error_percent': max(abs(r['error_percent']) for r in ident.fig4)}


def main(args=None) -> int:
    """Print one row per setting."""
    p = argparse.ArgumentParser(prog='study_sweeps', description=__doc__.split('\n')[0])
    p.add_argument('--json', action='store_true', help='print the rows as JSON')
    opts = p.parse_args(args)
    desc = RobotDescription.from_params_file(default_params_file())
    rows = []
    for case in CASES:
        print(f'\rstudy_sweeps: {case}', end='', file=sys.stderr, flush=True)
        rows.append(run_case(desc, *case))
    print('', file=sys.stderr)
    if opts.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f'{"sweep [s]":>9} {"settle [s]":>10} {"band [Hz]":>10} {"move rest [s]":>13} '
          f'{"timeline [s]":>12} {"K_r":>8} {"err %":>7} {"B_r":>7} {"err %":>7} '
          f'{"Fig.4 max %":>11}')
    for r in rows:
        band = f'{r["band_hz"][0]:g}-{r["band_hz"][1]:g}'
        print(f'{r["duration_s"]:9.1f} {r["settle_s"]:10.1f} {band:>10} '
              f'{r["move_settle_s"]:13.1f} {r["timeline_s"]:12.1f} '
              f'{r["radial_stiffness"]:8.2f} {r["stiffness_error_percent"]:7.3f} '
              f'{r["radial_damping"]:7.4f} {r["damping_error_percent"]:7.3f} '
              f'{r["fig4_max_error_percent"]:11.3f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
