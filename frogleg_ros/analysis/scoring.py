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

"""Table 2's scoring, pure numpy: one figure of merit for the simulated and the recorded move.

The paper's figure of merit (Section 4.3): the RMS vibration-induced radial error of the
blade, r - r_goal, over the settle window from the instant the reference reaches the goal to
0.5 s after (:func:`residual_rms`). :class:`MoveResult` is one move under one controller,
:class:`ExperimentResult` the table; :mod:`frogleg_ros.analysis.experiment` fills it from the
in-process simulation and :mod:`frogleg_ros.analysis.report` from a recorded bag.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from frogleg_ros.compensation.feedforward import ControllerSpec
from frogleg_ros.core.model import FrogLegModel

__all__ = ['PAPER_MOVES', 'PAPER_AVERAGES_UM', 'MoveResult', 'ExperimentResult', 'residual_rms']

#: The paper's eight moves [m]: extensions, then retractions.
PAPER_MOVES = ((0.22, 0.40), (0.22, 0.58), (0.40, 0.58), (0.30, 0.50),
               (0.40, 0.22), (0.58, 0.22), (0.58, 0.40), (0.50, 0.30))
#: Averages the paper's Table 2 reports on hardware [um] (LTV FBS, uncompensated); the
#: paper's text gives LTV's reduction against the LTI baselines as 65-73 %.
PAPER_AVERAGES_UM = {'ltv': 36.2, 'none': 549.9}

#: Slack on the window's ends [s], so samples on its boundaries count.
_EDGE = 1e-9


def residual_rms(t: np.ndarray, r: np.ndarray, goal: float, motion_end: float,
                 window: float = 0.5) -> tuple[float, float]:
    """RMS and peak of r - r_goal over [motion_end, motion_end + window].

    :param t: (N,) sample times [s]; :param r: (N,) blade radius at those times [m].
    :param goal: the goal radius [m]; :param motion_end: when the reference reaches it [s].
    :param window: length of the settle window [s].
    :returns: (rms [m], peak |r - r_goal| [m]).
    """
    sel = (t >= motion_end - _EDGE) & (t <= motion_end + window + _EDGE)
    resid = r[sel] - goal
    return float(np.sqrt(np.mean(resid ** 2))), float(np.max(np.abs(resid)))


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
    settle: float | None = None
    delay: float = 0.0

    def summary(self) -> dict:
        """JSON-ready numbers (um, ms, s)."""
        return {'start_m': self.start, 'goal_m': self.goal, 'controller': self.controller,
                'rms_um': self.rms * 1e6, 'peak_um': self.peak * 1e6,
                'motion_end_s': self.motion_end, 'compute_ms': self.compute_time * 1e3,
                'settle_s': self.settle, 'delay_s': self.delay}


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

    def settle_s(self, move, key) -> float | None:
        """Settle time of one cell [s] (None: not settled within the record)."""
        return self.results[move][key].settle

    def delays_s(self) -> dict[str, float]:
        """Mean delay each controller adds over the moves [s]."""
        return {c.key: float(np.mean([self.results[m][c.key].delay for m in self.moves]))
                for c in self.controllers}

    def mean_settle_s(self) -> dict[str, float | None]:
        """Mean settle time per controller [s]; None if some move did not settle."""
        out = {}
        for c in self.controllers:
            values = [self.settle_s(m, c.key) for m in self.moves]
            out[c.key] = None if any(v is None for v in values) else float(np.mean(values))
        return out

    def reductions(self, reference: str = 'ltv') -> dict[str, float]:
        """Reduction of ``reference``'s average against each other controller [%]."""
        avg = self.averages_um()
        if reference not in avg:
            return {}
        return {k: 100.0 * (1.0 - avg[reference] / v) for k, v in avg.items()
                if k != reference and v > 0}

    def best_lti(self) -> str | None:
        """Key of the LTI FBS controller with the lowest average, or None if there is none."""
        avg = self.averages_um()
        keys = [c.key for c in self.controllers if c.kind == 'lti']
        return min(keys, key=lambda k: avg[k]) if keys else None

    def reductions_against(self, baseline: str) -> dict[str, float]:
        """Each other controller's reduction of the average against ``baseline``'s [%].

        A controller worse than the baseline has a negative reduction; the table prints it as
        a factor instead (:meth:`table`).
        """
        avg = self.averages_um()
        if baseline not in avg or avg[baseline] <= 0:
            return {}
        return {k: 100.0 * (1.0 - v / avg[baseline]) for k, v in avg.items() if k != baseline}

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
                                   for c in self.controllers},
                       'settle_s': {c.key: self.settle_s(m, c.key) for c in self.controllers},
                       'delay_s': {c.key: self.results[m][c.key].delay
                                   for c in self.controllers}}
                      for m in self.moves],
            'average_rms_um': self.averages_um(),
            'delay_s': self.delays_s(),
            'average_settle_s': self.mean_settle_s(),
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
        settle = self.mean_settle_s()
        lines.append(f'{"settle to 10 um [ms]":<22}' + ''.join(
            f'{"not settled":>{w}}' if settle[k] is None else f'{settle[k] * 1e3:>{w}.0f}'
            for k in keys))
        delay = self.delays_s()
        lines.append(f'{"added delay [ms]":<22}'
                     + ''.join(f'{delay[k] * 1e3:>{w}.0f}' for k in keys))
        for name, baseline in (('vs best LTI [%]', self.best_lti()),
                               ('vs uncompensated [%]', 'none')):
            red = self.reductions_against(baseline) if baseline else {}
            if red:
                lines.append(f'{name:<22}' + ''.join(
                    f'{_reduction_cell(red.get(k), avg[k], avg[baseline]):>{w}}' for k in keys))
        return '\n'.join(lines)


def _reduction_cell(reduction: float | None, average: float, baseline: float) -> str:
    """A reduction [%] as a table cell: empty for the baseline itself, and for a controller
    that is worse than the baseline the factor by which it is worse (never a negative
    reduction)."""
    if reduction is None:
        return ''
    if reduction >= 0.0:
        return f'{reduction:.1f}'
    factor = average / baseline
    return f'{factor:.1f}x worse' if factor >= 10.0 else f'{factor:.2f}x worse'
