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
settle tail, precompensated by each controller and run on the simulated robot. The figure of
merit is the paper's: the RMS vibration-induced radial error of the blade, r - r_goal, over the
settle window from the instant the reference reaches the goal to 0.5 s after.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import time
from typing import Callable, Sequence

import numpy as np

from frogleg_ros.fbs import FBSSettings
from frogleg_ros.feedforward import ControllerSpec, FeedforwardController
from frogleg_ros.model import FrogLegModel
from frogleg_ros.simulated_robot import PlantParameters, SimulatedRobot
from frogleg_ros.trajectory import MotionLimits, plan_move, RADIAL_LIMITS, sample

__all__ = ['PAPER_MOVES', 'DEFAULT_CONTROLLERS', 'PAPER_AVERAGES_UM', 'MoveResult',
           'ExperimentResult', 'make_plant', 'run_move', 'run_experiment', 'parse_moves']

#: The paper's eight moves [m]: extensions, then retractions.
PAPER_MOVES = ((0.22, 0.40), (0.22, 0.58), (0.40, 0.58), (0.30, 0.50),
               (0.40, 0.22), (0.58, 0.22), (0.58, 0.40), (0.50, 0.30))
DEFAULT_CONTROLLERS = ('ltv', 'lti220', 'lti400', 'lti580', 'none')
#: Averages the paper's Table 2 reports on hardware [um] (LTV FBS, uncompensated); the
#: paper's text gives LTV's reduction against the LTI baselines as 65-73 %.
PAPER_AVERAGES_UM = {'ltv': 36.2, 'none': 549.9}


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


@dataclass
class MoveResult:
    """One move under one controller. Times [s], errors [m], accelerations [m/s^2]."""

    start: float
    goal: float
    controller: str
    label: str
    rms: float
    peak: float
    t: np.ndarray = field(repr=False)
    error: np.ndarray = field(repr=False)
    accel: np.ndarray = field(repr=False)
    motion_end: float = 0.0
    window: float = 0.5
    compute_time: float = 0.0

    def summary(self) -> dict:
        """JSON-ready numbers (um, ms)."""
        return {'start_m': self.start, 'goal_m': self.goal, 'controller': self.controller,
                'rms_um': self.rms * 1e6, 'peak_um': self.peak * 1e6,
                'motion_end_s': self.motion_end, 'compute_ms': self.compute_time * 1e3}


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
    sel = (t >= traj.motion_end - 1e-9) & (t <= traj.motion_end + window + 1e-9)
    resid = meas.r[sel] - goal
    return MoveResult(start, goal, compensator.spec.key, compensator.spec.label,
                      float(np.sqrt(np.mean(resid ** 2))), float(np.max(np.abs(resid))),
                      t, error, meas.accel_radial, traj.motion_end, window, compute)


@dataclass
class ExperimentResult:
    """Table 2: results[(start, goal)][controller key]."""

    moves: list[tuple[float, float]]
    controllers: list[ControllerSpec]
    results: dict
    model: FrogLegModel
    plant: str

    def rms_um(self, move, key) -> float:
        """RMS residual of one cell [um]."""
        return self.results[move][key].rms * 1e6

    def averages_um(self) -> dict[str, float]:
        """Average RMS over the moves per controller [um]."""
        return {c.key: float(np.mean([self.rms_um(m, c.key) for m in self.moves]))
                for c in self.controllers}

    def reductions(self, reference: str = 'ltv') -> dict[str, float]:
        """Reduction of ``reference``'s average against each other controller [%]."""
        avg = self.averages_um()
        if reference not in avg:
            return {}
        return {k: 100.0 * (1.0 - avg[reference] / v) for k, v in avg.items()
                if k != reference and v > 0}

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {
            'plant': self.plant,
            'model': {'radial_stiffness': self.model.radial_stiffness,
                      'radial_damping': self.model.radial_damping},
            'controllers': {c.key: c.label for c in self.controllers},
            'moves': [{'start_m': m[0], 'goal_m': m[1],
                       'rms_um': {c.key: self.rms_um(m, c.key) for c in self.controllers},
                       'peak_um': {c.key: self.results[m][c.key].peak * 1e6
                                   for c in self.controllers}}
                      for m in self.moves],
            'average_rms_um': self.averages_um(),
            'ltv_reduction_percent': self.reductions(),
            'paper_average_rms_um': PAPER_AVERAGES_UM,
        }

    def table(self) -> str:
        """Table 2 as text (um)."""
        keys = [c.key for c in self.controllers]
        labels = [c.label for c in self.controllers]
        w = max(12, *(len(lab) + 2 for lab in labels))
        lines = ['Table 2: RMS vibration-induced radial error at the goal, first 0.5 s '
                 f'after the reference arrives [um] ({self.plant} plant)',
                 f'{"move [mm]":<22}' + ''.join(f'{lab:>{w}}' for lab in labels)]
        for m in self.moves:
            kind = 'extension' if m[1] > m[0] else 'retraction'
            name = f'{kind} {m[0] * 1e3:.0f}-{m[1] * 1e3:.0f}'
            lines.append(f'{name:<22}' + ''.join(f'{self.rms_um(m, k):>{w}.2f}' for k in keys))
        avg = self.averages_um()
        lines.append(f'{"average":<22}' + ''.join(f'{avg[k]:>{w}.2f}' for k in keys))
        red = self.reductions()
        if red:
            lines.append(f'{"LTV reduction [%]":<22}' + ''.join(
                f'{"":>{w}}' if k == 'ltv' else f'{red[k]:>{w}.1f}' for k in keys))
        return '\n'.join(lines)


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
