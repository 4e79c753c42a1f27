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

"""``ros2 run frogleg_ros run_suite``: the paper's whole experiment through the node suite.

Starts the plant (simulated robot, fast mode publishing /clock), the recorder, the trajectory
generator and the compensator, each in its own process, talking over DDS on this machine.
Identifies K_r and B_r by sine sweeps over the topics (3 poses, plus the 19 Fig. 4 poses),
then, for each controller (the paper's five and ltv_coriolis, zv, zvd, ei; set on the running
compensator through its
parameters), sends the paper's eight moves as goals. Everything is recorded into a bag under
``bags/``, which is then read back to print Table 2 and write the Fig. 4 and Fig. 5 plots, as
``report`` does for any bag.
"""

from __future__ import annotations

import argparse
import sys

from frogleg_ros.analysis.simulated_experiment import DEFAULT_CONTROLLERS
from frogleg_ros.clients.suite import run_suite

__all__ = ['main']


def main(args: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    ap = argparse.ArgumentParser(prog='run_suite', description=__doc__.split('\n\n')[0])
    ap.add_argument('--out', default='bags', help='where the run directory goes')
    ap.add_argument('--params-file', default=None, help='robot description and node params')
    ap.add_argument('--controllers', default=','.join(DEFAULT_CONTROLLERS))
    ap.add_argument('--real-time-factor', type=float, default=4.0,
                    help='plant speed-up while executing (fast mode); the recorder must keep '
                         'up with 4 topics at 1 kHz times this (default: %(default)s)')
    ap.add_argument('--no-fig4', action='store_true', help='identify at 3 poses only')
    ap.add_argument('--namespace', default='', help='run the suite under this namespace')
    ap.add_argument('--identification', default=None, metavar='YAML',
                    help='skip the sweeps and use K_r, B_r from this file')
    ap.add_argument('--goals', default=None,
                    help='comma-separated goal radii in m from 0.22 (default: the paper\'s '
                         'eight moves)')
    opts = ap.parse_args(args)
    try:
        goals = [float(g) for g in opts.goals.split(',')] if opts.goals else None
    except ValueError:
        print('run_suite: error: --goals takes comma-separated radii in m, e.g. 0.58,0.22',
              file=sys.stderr)
        return 2
    return run_suite(opts.out, params_file=opts.params_file,
                     controllers=[c.strip() for c in opts.controllers.split(',') if c.strip()],
                     real_time_factor=opts.real_time_factor, fig4=not opts.no_fig4,
                     namespace=opts.namespace, identification=opts.identification, goals=goals)


if __name__ == '__main__':
    sys.exit(main())
