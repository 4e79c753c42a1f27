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

"""Table 2 from what a run recorded, pure numpy.

The moves of a :class:`~frogleg_ros.analysis.recording.Recording`
(:func:`~frogleg_ros.analysis.recording.cut_moves`) are scored as
:mod:`frogleg_ros.analysis.experiment` scores a simulated move
(:func:`frogleg_ros.analysis.scoring.residual_rms`: RMS of r - r_goal over the 0.5 s after the
reference reaches the goal). :func:`estimate_timeline` lists every recorded move with the model the
compensator used for it and model_estimator's estimate after it. A move replaced mid-way by a stop
or a preemption (a reference stamped before its end) did not reach its goal: it is left out of
Table 2, and :func:`replacements` scores what replaced it instead, against where the stop came to
rest or the new goal.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from frogleg_ros.analysis.recording import (cut_moves, estimates_from_recording, RecordedMove,
                                            Recording, stamps_ns)
from frogleg_ros.analysis.scoring import ExperimentResult, MoveResult, PAPER_MOVES, residual_rms
from frogleg_ros.analysis.settling import settle_time
from frogleg_ros.compensation.feedforward import ControllerSpec, FeedforwardController
from frogleg_ros.core.diagnostics import (COMMAND_STAMP, HANDOFF, KIND, KIND_PREEMPT,
                                          KIND_STOP, parse_stamp, REFERENCE_STAMP, REQUEST)
from frogleg_ros.core.interpolation import interpolate
from frogleg_ros.core.model import FrogLegModel

__all__ = ['estimate_timeline', 'replacements', 'score', 'ReportError']


class ReportError(ValueError):
    """The recording lacks what the report needs."""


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
    moves_cut = cut_moves(rec)
    refused = _refused(rec)
    replaced = {id(mv) for chain in _chains(moves_cut, refused) for mv in chain}
    for mv in moves_cut:
        if (not mv.is_radial or mv.controller is None or id(mv) in replaced
                or mv.stamp_ns in refused):   # refused downstream: it never ran
            continue
        key = (round(mv.r[0], 4), round(mv.r[1], 4))
        cell = runs.setdefault(mv.controller, {})
        if mv.controller not in order:
            order.append(mv.controller)
        if key in cell:
            continue
        result = _score_move(rec, mv, window, model)
        if result is not None:
            cell[key] = result
    if not runs:
        raise ReportError('no compensated radial move with its controller was recorded: '
                          'record reference, blade_pose and /diagnostics')
    keys = list(controllers) if controllers else order
    if not any(k in runs for k in keys):
        raise ReportError(f'none of the controllers {keys} was recorded (recorded: {order}); '
                          'name recorded ones or leave controllers out')
    recorded = set.intersection(*(set(runs[k]) for k in keys if k in runs))
    wanted = [tuple(round(v, 4) for v in m) for m in (moves or PAPER_MOVES)]
    chosen = [m for m in wanted if m in recorded] or sorted(recorded)
    if not chosen:
        raise ReportError('no move was recorded under every controller')
    specs = [ControllerSpec.parse(k) for k in keys if k in runs]
    results = {m: {s.key: runs[s.key][m] for s in specs} for m in chosen}
    return ExperimentResult(chosen, specs, results, model, 'recorded')


def _refused(rec: Recording) -> set[int]:
    """The stamps of the references (or their commands) refused downstream: never run."""
    out = set()
    for st in rec.statuses:
        if st.get('_level') == 2:   # DiagnosticStatus.ERROR
            for key in (REFERENCE_STAMP, COMMAND_STAMP):
                try:
                    out.add(parse_stamp(st[key]))
                except (KeyError, ValueError):
                    continue
    return out


def _chains(moves: Sequence[RecordedMove], refused: set[int] = frozenset()
            ) -> list[list[RecordedMove]]:
    """The moves that replaced others: each chain is a move and the references stamped
    before its (then their) end, in order; the last one is where the arm was sent. A
    reference refused downstream (a stop that came late, planned again) never ran: left out."""
    ordered = sorted((mv for mv in moves if mv.stamp_ns not in refused),
                     key=lambda mv: mv.start_ns)
    chains: list[list[RecordedMove]] = []
    for prev, mv in zip(ordered, ordered[1:]):
        if mv.start_ns < prev.end_ns:
            if chains and chains[-1][-1] is prev:
                chains[-1].append(mv)
            else:
                chains.append([prev, mv])
    return chains


def replacements(rec: Recording, model: FrogLegModel, window: float = 0.5) -> list[dict]:
    """Every move a stop or a preemption replaced, scored from what it was sent to.

    :returns: one dict per replaced move: ``move`` (start, goal) [m] as planned, ``kind``
        (``stop`` or ``preempt`` from trajectory_generator's status, else ``replaced``),
        ``request`` and ``handoff`` [ns] (None if not recorded; of the attempt that ran,
        ``attempts`` counting those refused before it), ``rest`` [m] (where the last
        replacement comes to rest), ``controller``, ``rms`` (RMS of r - rest over ``window``
        after the reference rests [m], None without the samples), ``peak`` and
        ``settle`` (as Table 2), ``blade_error`` (the blade's last recorded r - rest [m]).
    """
    requests: dict[int, tuple[str, int | None]] = {}
    for st in rec.statuses:
        if st.get(KIND) in (KIND_STOP, KIND_PREEMPT) and HANDOFF in st:
            try:
                requests[parse_stamp(st[HANDOFF])] = (
                    st[KIND], parse_stamp(st[REQUEST]) if REQUEST in st else None)
            except ValueError:
                continue
    pose_ns = stamps_ns(rec, 'pose')
    refused = _refused(rec)
    rows = []
    for chain in _chains(cut_moves(rec), refused):
        first, last = chain[0], chain[-1]
        kind, request = requests.get(chain[1].stamp_ns, ('replaced', None))
        # the attempts refused before it (a stop planned again with a longer lead)
        tried = [ns for ns in refused if first.stamp_ns < ns < chain[1].stamp_ns]
        result = _score_move(rec, last, window, model) if last.controller else None
        after = pose_ns >= last.start_ns
        rest = float(last.reference.p[-1, 0])
        rows.append({'move': first.r, 'kind': kind, 'request': request,
                     'attempts': len(tried) + 1,
                     'handoff': chain[1].stamp_ns, 'rest': rest, 'controller': last.controller,
                     'rms': None if result is None else result.rms,
                     'peak': None if result is None else result.peak,
                     'settle': None if result is None else result.settle,
                     'blade_error': float(rec.pose_r[after][-1] - rest) if after.any()
                     else None})
    return rows


def _score_move(rec: Recording, mv: RecordedMove, window: float,
                model: FrogLegModel) -> MoveResult | None:
    # select on integer ns, then work in seconds relative to the move's start (small floats)
    pose_ns, imu_ns = stamps_ns(rec, 'pose'), stamps_ns(rec, 'imu')
    sel = (pose_ns >= mv.start_ns) & (pose_ns <= mv.end_ns)
    t = (pose_ns[sel] - mv.start_ns) * 1e-9
    motion_end = mv.motion_duration
    if t.size == 0 or t[-1] < motion_end + window - 2e-3:
        return None
    ref = mv.reference
    r_ref = interpolate(ref.t, ref.p[:, 0], None if ref.v is None else ref.v[:, 0],
                        None if ref.a is None else ref.a[:, 0], t_query=t)[0]
    r = rec.pose_r[sel]
    start, goal = mv.r
    rms, peak = residual_rms(t, r, goal, motion_end, window)
    isel = (imu_ns >= mv.start_ns) & (imu_ns <= mv.end_ns)
    imu_t = (imu_ns[isel] - mv.start_ns) * 1e-9
    acc = np.interp(t, imu_t, rec.imu_a[isel]) if isel.any() else np.zeros_like(t)
    spec = ControllerSpec.parse(mv.controller)
    after = t > motion_end
    settled = settle_time(t[after], r[after], goal, motion_end) if after.any() else None
    delay = FeedforwardController(model, spec).delay(goal)   # what it added (shapers)
    return MoveResult(start, goal, spec.key, spec.label, rms, peak, t, r - r_ref, acc,
                      motion_end, window, settle=settled, delay=delay)


def estimate_timeline(rec: Recording, model: FrogLegModel, window: float = 0.5) -> list[dict]:
    """Every radial move of a recording, in time order, with the compensator model in force
    when it started (its ``/parameter_events``; before any: ``model``'s K_r, B_r), its
    residual, and model_estimator's estimate after it. Empty when the recording has neither
    estimates nor model changes.

    :returns: one dict per move: ``stamp_ns``, ``r`` (start, goal) [m], ``controller``,
        ``rms`` [m] (None: not enough samples), ``in_use`` (name -> value, what the
        compensator's parameter events set so far), and ``estimate`` (or None):
        :func:`~frogleg_ros.analysis.recording.estimates_from_recording`'s dict of the estimate
        that followed the move.
    """
    estimates, changes = estimates_from_recording(rec)
    if not estimates and not changes:
        return []
    by_move = {e['command_stamp_ns']: e for e in estimates}
    in_use = {'radial_stiffness': model.radial_stiffness,
              'radial_damping': model.radial_damping}
    rows = []
    pending = sorted(changes, key=lambda c: c['stamp_ns'])
    for mv in sorted(cut_moves(rec), key=lambda m: m.start_ns):
        if not mv.is_radial:
            continue
        while pending and pending[0]['stamp_ns'] <= mv.start_ns:
            c = pending.pop(0)
            in_use.update({k: v for k, v in c.items() if k not in ('stamp_ns', 'node')})
        result = _score_move(rec, mv, window, model) if mv.controller else None
        rows.append({'stamp_ns': mv.stamp_ns, 'r': mv.r, 'controller': mv.controller,
                     'rms': None if result is None else result.rms, 'in_use': dict(in_use),
                     'estimate': by_move.get(mv.stamp_ns)})
    return rows
