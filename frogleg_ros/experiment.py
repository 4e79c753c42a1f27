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

"""The paper's experiment (Section 4.3, Table 2) on the simulated robot, pure numpy.

Each move is planned with ruckig under Eq. 11's limits, sampled at the control period with a
settle tail, precompensated by each controller and run on the simulated robot, and scored by
:mod:`frogleg_ros.scoring` (the paper's figure of merit, as the bag report scores a recorded
move).
"""

from __future__ import annotations

import time
from typing import Callable, Sequence

from frogleg_ros.fbs import FBSSettings
from frogleg_ros.feedforward import ControllerSpec, FeedforwardController
from frogleg_ros.model import FrogLegModel
from frogleg_ros.scoring import ExperimentResult, MoveResult, PAPER_MOVES, residual_rms
from frogleg_ros.simulated_robot import PlantParameters, SimulatedRobot
from frogleg_ros.trajectory import MotionLimits, plan_move, RADIAL_LIMITS, sample

__all__ = ['DEFAULT_CONTROLLERS', 'make_plant', 'run_move', 'run_experiment', 'parse_moves']

DEFAULT_CONTROLLERS = ('ltv', 'lti220', 'lti400', 'lti580', 'none')


def parse_moves(text: str) -> list[tuple[float, float]]:
    """``0.25:0.53,0.53:0.25`` -> [(0.25, 0.53), (0.53, 0.25)] (metres; mm if > 5)."""
    moves = []
    for part in text.split(','):
        if not part.strip():
            continue
        try:
            a, b = (float(v) for v in part.split(':'))
        except ValueError:
            raise ValueError(f'move {part!r}: write moves as start:goal in metres, e.g. '
                             '0.25:0.53,0.53:0.25') from None
        a, b = (v / 1000.0 if v > 5 else v for v in (a, b))
        moves.append((a, b))
    if not moves:
        raise ValueError('no moves given; e.g. --moves 0.25:0.53,0.53:0.25')
    return moves


def make_plant(kind: str, model: FrogLegModel, base: PlantParameters | None = None
               ) -> PlantParameters:
    """The simulated robot to run on.

    :param kind: ``'default'``: the true robot (``base``, Coriolis terms on), controlled with
        the identified model; ``'ideal'``: a robot whose truth equals the controller's model
        (couplings K_r, B_r, no Coriolis terms).
    """
    if kind == 'default':
        return base if base is not None else PlantParameters(description=model.description)
    if kind == 'ideal':
        return PlantParameters(description=model.description,
                               stiffness=(model.radial_stiffness,) * 2,
                               damping=(model.radial_damping,) * 2, coriolis=False)
    raise ValueError(f"plant {kind!r} is unknown; use 'default' or 'ideal'")


def run_move(plant: PlantParameters, compensator: FeedforwardController, start: float, goal: float,
             limits: MotionLimits = RADIAL_LIMITS, settle: float = 0.5, window: float = 0.5,
             theta: float = 0.0) -> MoveResult:
    """Plan, compensate and execute one radial move; measure the residual vibration.

    :param window: RMS window after the reference reaches the goal [s].
    """
    dt = compensator.dt
    traj = sample(plan_move(start, goal, limits), dt, max(settle, window))
    t0 = time.perf_counter()
    motor = compensator.command(traj.position, theta)
    compute = time.perf_counter() - t0
    robot = SimulatedRobot(plant, r=start, theta=theta)
    meas = robot.run(motor[1:])
    t = traj.t[1:]
    error = meas.r - traj.position[1:]
    rms, peak = residual_rms(t, meas.r, goal, traj.motion_end, window)
    return MoveResult(start, goal, compensator.spec.key, compensator.spec.label, rms, peak,
                      t, error, meas.accel_radial, traj.motion_end, window, compute)


def run_experiment(model: FrogLegModel, plant: PlantParameters,
                   moves: Sequence[tuple[float, float]] = PAPER_MOVES,
                   controllers: Sequence[str | ControllerSpec] = DEFAULT_CONTROLLERS,
                   limits: MotionLimits = RADIAL_LIMITS, settings: FBSSettings | None = None,
                   settle: float = 0.5, window: float = 0.5, plant_name: str = 'default',
                   progress: Callable[[int, int, str], None] | None = None
                   ) -> ExperimentResult:
    """Run every move under every controller on the simulated robot.

    :param model: the controllers' model (identified K_r, B_r).
    :param plant: the simulated robot's true parameters.
    :raises ValueError: if a move leaves the workspace or a controller is unknown.
    """
    specs = [c if isinstance(c, ControllerSpec) else ControllerSpec.parse(c)
             for c in controllers]
    d = model.description
    for a, b in moves:
        for v in (a, b):
            if not d.r_min - 1e-9 <= v <= d.r_max + 1e-9:
                raise ValueError(f'move {a:g}->{b:g} m: r = {v:g} m is outside the workspace '
                                 f'[{d.r_min:g}, {d.r_max:g}] m')
        if a == b:
            raise ValueError(f'move {a:g}->{b:g} m has no length; give distinct start and goal')
    comps = [FeedforwardController(model, s, settings, plant.dt) for s in specs]
    results: dict = {}
    n = len(moves) * len(comps)
    i = 0
    for m in moves:
        results[m] = {}
        for c in comps:
            if progress:
                progress(i, n, f'{m[0] * 1e3:.0f}->{m[1] * 1e3:.0f} mm {c.spec.label}')
            results[m][c.spec.key] = run_move(plant, c, m[0], m[1], limits, settle, window)
            i += 1
    return ExperimentResult(list(moves), specs, results, model, plant_name)
