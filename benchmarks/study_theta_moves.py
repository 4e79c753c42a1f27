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

"""The centrifugal swing of the blade during theta moves, and ltv_coriolis against it.

Run from the repository root with ``python -m benchmarks.study_theta_moves``: 1.5 rad theta
moves (the trajectory generator's angular limits) at r = 0.30 and 0.58 m on the default
simulated robot (Coriolis terms on); for ltv, ltv_coriolis and none, the largest |r - r_0|
during the move and the RMS of r - r_0 over the 0.5 s after it. ltv passes the constant r
reference through; ltv_coriolis also commands r against the centrifugal force
(:mod:`frogleg_ros.compensation.coriolis_feedforward`). Simulation numbers.
"""

import argparse
from pathlib import Path

import numpy as np

from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.execution.simulated_robot import PlantParameters, SimulatedRobot
from frogleg_ros.planning.trajectory import ANGULAR_LIMITS, plan_move, sample

__all__ = ['main']

CONFIG = Path(__file__).resolve().parent.parent / 'config'
DT = 0.001


def main(argv: list[str] | None = None) -> None:
    """Print the table (um)."""
    argparse.ArgumentParser(description=__doc__.split('\n\n')[0]).parse_args(argv)
    model = FrogLegModel.from_params_file(CONFIG / 'frogleg.yaml', CONFIG / 'identified.yaml')
    traj = sample(plan_move(0.0, 1.5, ANGULAR_LIMITS), DT, 0.5)
    print(f'theta 0 -> 1.5 rad in {traj.motion_end:.3f} s ({ANGULAR_LIMITS}); r held constant')
    print(f'{"r [m]":<8}{"controller":<14}{"peak |r - r0| [um]":>20}{"RMS after [um]":>16}')
    for r0 in (0.30, 0.58):
        for key in ('ltv', 'ltv_coriolis', 'none'):
            comp = FeedforwardController(model, key, dt=DT)
            motor = comp.command(np.full(traj.t.shape, r0), traj.position)
            meas = SimulatedRobot(PlantParameters(description=model.description),
                                  r=r0).run(motor[1:])
            e = meas.r - r0
            after = traj.t[1:] >= traj.motion_end
            print(f'{r0:<8g}{key:<14}{np.max(np.abs(e)) * 1e6:>20.2f}'
                  f'{np.sqrt(np.mean(e[after] ** 2)) * 1e6:>16.3f}')


if __name__ == '__main__':
    main()
