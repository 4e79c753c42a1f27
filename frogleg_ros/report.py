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

"""Table 2, Fig. 4 and Fig. 5 from what a run recorded, pure numpy.

The recorded streams are turned into arrays by the ``report`` tool; here they are cut into
moves (one per ``reference`` message: it starts at its header stamp, reaches the goal at its
second-to-last point and ends its settle tail at the last one, doc/interfaces.md), each move is
matched with the controller that compensated it (the compensator's per-command diagnostics)
and scored as :mod:`frogleg_ros.experiment` scores a simulated move: RMS of r - r_goal over the
0.5 s after the reference reaches the goal.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from frogleg_ros.experiment import ExperimentResult, MoveResult, PAPER_MOVES
from frogleg_ros.feedforward import ControllerSpec
from frogleg_ros.interpolation import interpolate
from frogleg_ros.messages import TrajectoryArrays
from frogleg_ros.model import FrogLegModel

__all__ = ['RecordedMove', 'Recording', 'cut_moves', 'score', 'ReportError']


class ReportError(ValueError):
    """The recording lacks what the report needs."""


@dataclass
class RecordedMove:
    """One reference message and the controller that ran it."""

    reference: TrajectoryArrays
    controller: str | None = None
    shift: float = 0.0

    @property
    def start(self) -> float:
        """Start time [s]: the reference's, plus the plant's shift if its command was late."""
        return self.reference.start + self.shift

    @property
    def motion_end(self) -> float:
        """Time the move reaches the goal [s]."""
        t = self.reference.t
        return self.start + (t[-2] if len(t) > 1 else t[-1])

    @property
    def end(self) -> float:
        """End of the settle tail [s]."""
        return self.start + self.reference.t[-1]

    @property
    def r(self) -> tuple[float, float]:
        """(start, goal) radial positions [m]."""
        p = self.reference.p
        return float(p[0, 0]), float(p[-1, 0])

    @property
    def is_radial(self) -> bool:
        """True for an r move (theta constant)."""
        p = self.reference.p
        return abs(p[-1, 0] - p[0, 0]) > 1e-9


@dataclass
class Recording:
    """Decoded streams [s, m, rad, m/s^2]."""

    references: list[TrajectoryArrays]
    statuses: list[dict]
    pose_t: np.ndarray
    pose_r: np.ndarray
    imu_t: np.ndarray
    imu_a: np.ndarray
    extras: dict = field(default_factory=dict)


def cut_moves(rec: Recording) -> list[RecordedMove]:
    """One :class:`RecordedMove` per reference, with its controller when recorded.

    A command that reached the plant after its start time is executed late, shifted (the
    plant reports the shift); the move is then scored from when it was executed.
    """
    by_stamp, shifts = {}, {}
    for st in rec.statuses:
        try:
            if 'controller' in st and 'reference_stamp' in st:
                by_stamp[round(float(st['reference_stamp']), 6)] = st['controller']
            if 'command_stamp' in st and 'shift' in st:
                shifts[round(float(st['command_stamp']), 6)] = float(st['shift'])
        except ValueError:
            continue
    return [RecordedMove(ref, by_stamp.get(round(ref.start, 6)),
                         shifts.get(round(ref.start, 6), 0.0)) for ref in rec.references]


def score(rec: Recording, model: FrogLegModel, window: float = 0.5,
          moves: Sequence[tuple[float, float]] | None = None,
          controllers: Sequence[str] | None = None) -> ExperimentResult:
    """Table 2 from a recording.

    :param moves: (start, goal) pairs to report (default: the paper's eight, those recorded);
        for each controller the first recorded run of each move is used.
    :param controllers: controller keys to report (default: all recorded, in order).
    :raises ReportError: if nothing scorable was recorded.
    """
    if rec.pose_t.size == 0:
        raise ReportError('the recording has no blade_pose messages: record the plant\'s '
                          'blade_pose topic')
    runs: dict[str, dict[tuple[float, float], MoveResult]] = {}
    order: list[str] = []
    for mv in cut_moves(rec):
        if not mv.is_radial or mv.controller is None:
            continue
        key = (round(mv.r[0], 4), round(mv.r[1], 4))
        cell = runs.setdefault(mv.controller, {})
        if mv.controller not in order:
            order.append(mv.controller)
        if key in cell:
            continue
        result = _score_move(rec, mv, window)
        if result is not None:
            cell[key] = result
    if not runs:
        raise ReportError('no compensated radial move with its controller was recorded: '
                          'record reference, blade_pose and /diagnostics')
    keys = list(controllers) if controllers else order
    recorded = set.intersection(*(set(runs[k]) for k in keys if k in runs))
    wanted = [tuple(round(v, 4) for v in m) for m in (moves or PAPER_MOVES)]
    chosen = [m for m in wanted if m in recorded] or sorted(recorded)
    if not chosen:
        raise ReportError('no move was recorded under every controller')
    specs = [ControllerSpec.parse(k) for k in keys if k in runs]
    results = {m: {s.key: runs[s.key][m] for s in specs} for m in chosen}
    return ExperimentResult(chosen, specs, results, model, 'recorded')


def _score_move(rec: Recording, mv: RecordedMove, window: float) -> MoveResult | None:
    sel = (rec.pose_t >= mv.start - 1e-9) & (rec.pose_t <= mv.end + 1e-9)
    t = rec.pose_t[sel]
    if t.size == 0 or t[-1] < mv.motion_end + window - 2e-3:
        return None
    ref = mv.reference
    r_ref = interpolate(ref.t, ref.p[:, 0], None if ref.v is None else ref.v[:, 0],
                        None if ref.a is None else ref.a[:, 0], t_query=t - mv.start)[0]
    r = rec.pose_r[sel]
    start, goal = mv.r
    win = (t >= mv.motion_end - 1e-9) & (t <= mv.motion_end + window + 1e-9)
    resid = r[win] - goal
    isel = (rec.imu_t >= mv.start - 1e-9) & (rec.imu_t <= mv.end + 1e-9)
    acc = np.interp(t, rec.imu_t[isel], rec.imu_a[isel]) if isel.any() else np.zeros_like(t)
    spec = ControllerSpec.parse(mv.controller)
    return MoveResult(start, goal, spec.key, spec.label, float(np.sqrt(np.mean(resid ** 2))),
                      float(np.max(np.abs(resid))), t - mv.start, r - r_ref, acc,
                      mv.motion_end - mv.start, window)
