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
:mod:`frogleg_ros.analysis.scoring` (the paper's figure of merit, as the bag report scores a
recorded move).

With adaptation (:func:`run_adaptive`, beyond the paper) each controller has its own
:class:`~frogleg_ros.estimation.radial_estimator.RadialEstimator`: after every move it is fed the
move's motor commands, retainer angles and blade accelerations, and an estimate the rules let
through (:func:`~frogleg_ros.estimation.estimation_rules.estimate_refusal`) rebuilds the controller
with the estimated K_r, B_r and payload for the next move.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import time
from typing import Callable, Sequence

import numpy as np

from frogleg_ros.analysis.scoring import ExperimentResult, MoveResult, PAPER_MOVES, residual_rms
from frogleg_ros.analysis.settling import settle_time
from frogleg_ros.compensation.fbs import FBSSettings
from frogleg_ros.compensation.feedforward import ControllerSpec, FeedforwardController
from frogleg_ros.core.model import FrogLegModel, payload_model
from frogleg_ros.estimation.estimation_rules import estimate_refusal, EstimationBounds
from frogleg_ros.estimation.radial_estimator import RadialEstimator
from frogleg_ros.estimation.samples import Estimate, MoveSamples
from frogleg_ros.execution.simulated_robot import Measurements, PlantParameters, SimulatedRobot
from frogleg_ros.planning.trajectory import MotionLimits, plan_move, RADIAL_LIMITS, sample

__all__ = ['AdaptedMove', 'DEFAULT_CONTROLLERS', 'SETTLE_RECORD', 'make_plant', 'ideal_plant_for',
           'run_move', 'run_move_measured', 'run_experiment', 'run_adaptive',
           'run_adaptive_experiment', 'parse_moves']

#: Table 2's controllers (the paper's five) and the ones beyond it, the order of the columns.
DEFAULT_CONTROLLERS = ('ltv', 'ltv_coriolis', 'zv', 'zvd', 'ei', 'lti220', 'lti400', 'lti580',
                       'none')
#: How long the motors hold the goal after the command ends, to measure the settle time [s].
SETTLE_RECORD = 1.5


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
        (couplings K_r, B_r, no Coriolis terms; :func:`ideal_plant_for` gives the velocity
        terms back to a controller whose model has them).
    """
    if kind == 'default':
        return base if base is not None else PlantParameters(description=model.description)
    if kind == 'ideal':
        return PlantParameters(description=model.description,
                               stiffness=(model.radial_stiffness,) * 2,
                               damping=(model.radial_damping,) * 2, coriolis=False)
    raise ValueError(f"plant {kind!r} is unknown; use 'default' or 'ideal'")


def ideal_plant_for(plant: PlantParameters, spec: ControllerSpec) -> PlantParameters:
    """The ideal plant for one controller: truth equals *its* model, so ``ltv_coriolis``,
    whose model has the Coriolis and centrifugal terms, runs on the ideal plant with them."""
    return replace(plant, coriolis=True) if spec.kind == 'ltv_coriolis' else plant


def run_move(plant: PlantParameters, compensator: FeedforwardController, start: float, goal: float,
             limits: MotionLimits = RADIAL_LIMITS, settle: float = 0.5, window: float = 0.5,
             theta: float = 0.0) -> MoveResult:
    """Plan, compensate and execute one radial move; measure the residual vibration and the
    settle time (:func:`frogleg_ros.analysis.settling.settle_time`, the motors holding the goal for
    :data:`SETTLE_RECORD` after the command).

    :param window: RMS window after the reference reaches the goal [s].
    """
    return run_move_measured(plant, compensator, start, goal, limits, settle, window, theta)[0]


def run_move_measured(plant: PlantParameters, compensator: FeedforwardController, start: float,
                      goal: float, limits: MotionLimits = RADIAL_LIMITS, settle: float = 0.5,
                      window: float = 0.5, theta: float = 0.0
                      ) -> tuple[MoveResult, Measurements]:
    """:func:`run_move`, and the sensor readings of the move (command and settle tail, not the
    hold after it): what an estimator sees of the move."""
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
    hold = robot.run(np.repeat(motor[-1:], int(round(SETTLE_RECORD / dt)), axis=0))
    settled = settle_time(np.concatenate([t, hold.t]), np.concatenate([meas.r, hold.r]), goal,
                          traj.motion_end)
    return MoveResult(start, goal, compensator.spec.key, compensator.spec.label, rms, peak,
                      t, error, meas.accel_radial, traj.motion_end, window, compute,
                      settled, compensator.delay(goal)), meas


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
            truth = ideal_plant_for(plant, c.spec) if plant_name == 'ideal' else plant
            results[m][c.spec.key] = run_move(truth, c, m[0], m[1], limits, settle, window)
            i += 1
    return ExperimentResult(list(moves), specs, results, model, plant_name)


@dataclass(frozen=True)
class AdaptedMove:
    """One move of :func:`run_adaptive`.

    :ivar result: the move's score (its ``rms`` [m] is the residual).
    :ivar used: (K_r, B_r, payload) the controller used for this move.
    :ivar estimate: the estimate after the move (None if the samples were refused).
    :ivar refusal: why the estimate (or the samples) was not used, or None.
    """

    result: MoveResult
    used: tuple[float, float, float]
    estimate: Estimate | None
    refusal: str | None


def run_adaptive(model: FrogLegModel, plant: PlantParameters,
                 moves: Sequence[tuple[float, float]], controller: str | ControllerSpec,
                 limits: MotionLimits = RADIAL_LIMITS, settings: FBSSettings | None = None,
                 estimator: RadialEstimator | None = None,
                 bounds: EstimationBounds | None = None, accelerometer: bool = True,
                 settle: float = 0.5, window: float = 0.5, adapt: bool = True
                 ) -> list[AdaptedMove]:
    """Run moves one after the other under one controller, adapting its model after each.

    Move i runs on ``plant`` with noise seed ``plant.seed + i`` (a new draw each move). After
    it the estimator is fed the move's samples; an estimate that passes
    :func:`~frogleg_ros.estimation.estimation_rules.estimate_refusal` against the values in use
    replaces them (the payload clipped at 0) for the next move.

    :param model: the controllers' starting model (K_r, B_r and its description's payload).
    :param plant: the simulated robot's true parameters (noise included).
    :param estimator: default ``RadialEstimator(model)``; pass one to carry it over runs.
    :param accelerometer: give the estimator the blade accelerometer's readings.
    :param adapt: use the estimates; False: estimate alongside, keep the starting model (the
        comparison without adaptation, same moves and noise).
    :returns: one :class:`AdaptedMove` per move.
    """
    spec = controller if isinstance(controller, ControllerSpec) else ControllerSpec.parse(
        controller)
    est = estimator if estimator is not None else RadialEstimator(model)
    used = (model.radial_stiffness, model.radial_damping, model.description.payload_mass)
    out = []
    for i, (start, goal) in enumerate(moves):
        current = payload_model(model.with_coupling(used[0], used[1]), max(used[2], 0.0))
        comp = FeedforwardController(current, spec, settings, plant.dt)
        seed = None if plant.seed is None else plant.seed + i
        result, meas = run_move_measured(replace(plant, seed=seed), comp, start, goal, limits,
                                         settle, window)
        samples = MoveSamples.from_measurements(meas, plant.dt, accelerometer)
        try:
            estimate = est.update(samples)
        except ValueError as exc:
            out.append(AdaptedMove(result, used, None, str(exc)))
            continue
        refusal = estimate_refusal(estimate, used, bounds)
        out.append(AdaptedMove(result, used, estimate, refusal))
        if refusal is None and adapt:
            used = estimate.values
    return out


def run_adaptive_experiment(model: FrogLegModel, plant: PlantParameters,
                            moves: Sequence[tuple[float, float]] = PAPER_MOVES,
                            controllers: Sequence[str | ControllerSpec] = DEFAULT_CONTROLLERS,
                            warmup: Sequence[tuple[float, float]] = PAPER_MOVES[:3],
                            limits: MotionLimits = RADIAL_LIMITS,
                            settings: FBSSettings | None = None, accelerometer: bool = True,
                            progress: Callable[[int, int, str], None] | None = None,
                            ) -> tuple[ExperimentResult, dict[str, list[AdaptedMove]]]:
    """Table 2 with adaptation: per controller, ``warmup`` then ``moves`` by
    :func:`run_adaptive` (one estimator per controller, fed by its own moves); the table holds
    ``moves``.

    :returns: (the table, each controller's :class:`AdaptedMove` history, warm-up included).
    """
    specs = [c if isinstance(c, ControllerSpec) else ControllerSpec.parse(c)
             for c in controllers]
    sequence = list(warmup) + list(moves)
    results: dict = {m: {} for m in moves}
    history = {}
    for j, spec in enumerate(specs):
        if progress:
            progress(j, len(specs), f'{spec.label} ({len(sequence)} moves)')
        rows = run_adaptive(model, plant, sequence, spec, limits, settings,
                            accelerometer=accelerometer)
        history[spec.key] = rows
        for m, row in zip(moves, rows[len(warmup):]):
            results[m][spec.key] = row.result
    return ExperimentResult(list(moves), specs, results, model, 'default, adapted'), history
