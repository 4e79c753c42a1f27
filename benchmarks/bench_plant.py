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

"""Time to simulate 10 s of the robot at 1 kHz, and its accuracy against ten RK4 substeps.

Run from the repository root with ``python -m benchmarks.bench_plant``. The command is the
paper's full-range move and back, twice (220 -> 580 -> 220 mm, Eq. 11 limits, 0.5 s settle
after each move: 9.6 s, then rest to 10 s), sent to the motors uncompensated so the arm rings
after every move. Prints the median wall time of 5 runs, the real-time factor, and the largest
difference in blade position r from the same command simulated with ``substeps=10``.
"""

import argparse
import statistics
import time

import numpy as np

from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.execution.simulated_robot import PlantParameters, SimulatedRobot
from frogleg_ros.planning.trajectory import chain, plan_move

__all__ = ['main']

REPEATS = 5
DT = 0.001
DURATION = 10.0


def motor_command(model: FrogLegModel) -> np.ndarray:
    """(N, 2) motor angles [rad] for DURATION seconds of back-and-forth full-range moves."""
    out, back = plan_move(0.22, 0.58), plan_move(0.58, 0.22)
    reference = chain([out, back] * 2, dt=DT, settle_time=0.5)   # 9.588 s
    n = int(round(DURATION / DT))
    position = np.full(n + 1, reference.goal)                     # then rest at 220 mm
    position[:min(n + 1, reference.position.size)] = reference.position[:n + 1]
    # run() takes the samples at the ends of the periods: skip the one at t = 0
    phi = model.half_angle(position[1:])
    return np.stack([phi, -phi], axis=1)


def main(argv: list[str] | None = None) -> None:
    """Print the benchmark results."""
    argparse.ArgumentParser(description=__doc__.split('\n\n')[0]).parse_args(argv)
    model = FrogLegModel()
    motor = motor_command(model)
    begin = time.perf_counter()
    SimulatedRobot(PlantParameters(), r=0.22)
    setup = time.perf_counter() - begin

    times = []
    for _ in range(REPEATS):
        robot = SimulatedRobot(PlantParameters(), r=0.22)
        begin = time.perf_counter()
        fast = robot.run(motor)
        times.append(time.perf_counter() - begin)
    wall = statistics.median(times)

    reference_robot = SimulatedRobot(PlantParameters(substeps=10), r=0.22)
    begin = time.perf_counter()
    reference = reference_robot.run(motor)
    reference_wall = time.perf_counter() - begin

    print(f'command: 220 -> 580 -> 220 mm twice (Eq. 11 limits, 0.5 s settle) + rest, '
          f'{motor.shape[0]} samples at {1 / DT:g} Hz = {DURATION:g} s')
    print(f'robot construction (inertia table): {setup * 1e3:.1f} ms')
    print(f'simulate {DURATION:g} s, substeps=1, median of {REPEATS}: {wall:.3f} s '
          f'(real-time factor {DURATION / wall:.1f}x)')
    print(f'simulate {DURATION:g} s, substeps=10 (reference, 1 run): {reference_wall:.3f} s '
          f'(real-time factor {DURATION / reference_wall:.1f}x)')
    commanded = model.radial_position(0.5 * (motor[:, 0] - motor[:, 1]))
    error = np.max(np.abs(fast.r - reference.r))
    print(f'max |r - r_ref| vs substeps=10: {error * 1e6:.2e} um '
          f'(largest |r - r_commanded|: {np.max(np.abs(fast.r - commanded)) * 1e3:.2f} mm)')


if __name__ == '__main__':
    main()
