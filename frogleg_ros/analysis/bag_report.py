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

"""The report of a recorded run (the ``report`` tool's work), pure numpy: Table 2, Fig. 4, the
stops and preemptions and the model timeline from a bag.

The moves of a :class:`~frogleg_ros.analysis.recording.Recording`
(:func:`~frogleg_ros.analysis.recording.cut_moves`) are scored as
:mod:`frogleg_ros.analysis.simulated_experiment` scores a simulated move
(:func:`frogleg_ros.analysis.scoring.residual_rms`: RMS of r - r_goal over the 0.5 s after the
reference reaches the goal). :func:`estimate_timeline` lists every recorded move with the model the
compensator used for it and model_estimator's estimate after it. A move replaced mid-way by a stop
or a preemption (a reference stamped before its end) did not reach its goal: it is left out of
Table 2, and :func:`replacements` scores what replaced it instead, against where the stop came to
rest or the new goal. :class:`BagReport` puts it together for a bag: the recording read, K_r
and B_r identified from its sweeps (Fig. 4), the moves scored, the replacements, the timeline,
the figures, as JSON or as the tables the tool prints.
"""

from __future__ import annotations

import json
from pathlib import Path
import sys
from typing import Sequence

import numpy as np

from frogleg_ros.analysis.recording import (cut_moves, estimates_from_recording, missing_samples,
                                            read_recording, RecordedMove, Recording, stamps_ns,
                                            sweeps_from_recording)
from frogleg_ros.analysis.scoring import ExperimentResult, MoveResult, PAPER_MOVES, residual_rms
from frogleg_ros.analysis.settling import settle_time
from frogleg_ros.bag import BagError
from frogleg_ros.compensation.feedforward import ControllerSpec, FeedforwardController
from frogleg_ros.core.diagnostics import (COMMAND_STAMP, format_stamp, HANDOFF, KIND,
                                          KIND_PREEMPT, KIND_STOP, KIND_SWEEP, parse_stamp,
                                          RADIUS, REFERENCE_STAMP, REQUEST, START)
from frogleg_ros.core.interpolation import interpolate
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.robot_description import ConfigError, default_params_file
from frogleg_ros.estimation.identification import IDENTIFICATION_POSES, summarise

__all__ = ['BagReport', 'estimate_timeline', 'replacements', 'report', 'score', 'ReportError']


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


class BagReport:
    """The report of one recorded bag, put together in the order the ``report`` tool tells it.

    :meth:`read` reads the bag and identifies K_r and B_r from its sweeps (when it holds all of
    :data:`~frogleg_ros.estimation.identification.IDENTIFICATION_POSES`);
    :meth:`score_moves` scores its moves and lists the model timeline; :meth:`plot` writes the
    figures; :meth:`as_dict` and :meth:`text` give the result as JSON or as tables.

    :ivar warnings: what the reader of the report must know (a bag its recorder did not
        finish, samples missing), one sentence each.
    :ivar identification: the identification from the recorded sweeps, or None.
    :ivar coupling: where the K_r and B_r used come from, in words.
    :ivar model: the model the moves are scored with (K_r, B_r identified, when they were).
    :ivar replacements: the stopped and preempted moves, as :func:`replacements` gives them.
    """

    def __init__(self, rec: Recording, model: FrogLegModel, bag: str) -> None:
        self.rec = rec
        self.model = model
        self.warnings: list[str] = []
        self.identification = None
        self.sweeps: dict = {}
        self.result: ExperimentResult | None = None
        self.timeline: list[dict] = []
        self.replacements: list[dict] = []
        #: what the reader should know about the report itself (e.g. why there is no Table 2)
        self.notes: list[str] = []
        self.plots: list[str] = []
        self._out: dict = {'bag': str(bag), 'namespace': rec.extras['namespace'] or '/'}

    @classmethod
    def read(cls, bag: str | Path, model: FrogLegModel, namespace: str | None = None
             ) -> BagReport:
        """Read ``bag`` (a rosbag2 directory or an ``.mcap`` file) and identify K_r, B_r from
        its sweeps.

        :param model: the robot description's model (its K_r, B_r are used when the bag has no
            identification sweeps).
        :param namespace: the suite's namespace, e.g. ``/robot1`` (default: the first found).
        :raises frogleg_ros.bag.BagError: if the bag cannot be read.
        :raises FileNotFoundError: if there is no bag at ``bag``.
        """
        report = cls(read_recording(bag, namespace), model, str(bag))
        report._check(bag)
        report._identify()
        return report

    def _check(self, bag) -> None:
        rec, out = self.rec, self._out
        salvaged = rec.extras.get('salvaged')
        if salvaged:
            out['salvaged'] = salvaged
            names = ', '.join(Path(f).name for f in salvaged['files'])
            self.warnings.append(
                f'{bag} was not finished by its recorder (crash?): read '
                f'{sum(salvaged["messages"].values())} messages salvaged from {names} '
                f'{salvaged["messages"]}; what it had not flushed is lost. '
                f'`ros2 run frogleg_ros recover {bag}` makes it a finished bag')
        lost = {what: missing_samples(rec, what) for what in ('pose', 'imu')}
        if any(lost.values()):
            out['missing_samples'] = lost
            self.warnings.append(
                f'{lost["pose"]} blade_pose and {lost["imu"]} blade_imu samples are missing '
                'between the first and the last recorded one (the recorder or the plant fell '
                'behind: in fast mode lower real_time_factor); the moves and sweeps they fall '
                'in are scored on what is left')

    def _identify(self) -> None:
        rec, out, model = self.rec, self._out, self.model
        sweeps = self.sweeps = sweeps_from_recording(rec, model)
        if all(r in sweeps for r in IDENTIFICATION_POSES):
            fig4 = sorted(r for r in sweeps)
            ident = self.identification = summarise(sweeps, IDENTIFICATION_POSES, fig4)
            self.model = model.with_coupling(ident.radial_stiffness, ident.radial_damping)
            out['identification'] = ident.as_dict()
            coupling = f'identified from the {len(sweeps)} recorded sweeps'
            if rec.extras.get('sweep_notes'):
                coupling += f' ({"; ".join(rec.extras["sweep_notes"])})'
                out['sweep_notes'] = rec.extras['sweep_notes']
        else:
            announced = len({(st.get(RADIUS), st.get(START)) for st in rec.statuses
                             if st.get(KIND) == KIND_SWEEP})
            found = sorted(round(r * 1e3, 1) for r in sweeps)
            why = ('the bag has no identification sweeps' if not announced else
                   f'of its {announced} identification sweep(s), {len(found)} could be read '
                   f'(at r = {found} mm) and the poses {[r * 1e3 for r in IDENTIFICATION_POSES]} '
                   'mm are needed; record command, blade_imu and /diagnostics during `identify`')
            problems = rec.extras.get('sweep_problems') or []
            if problems:
                why += f' ({"; ".join(problems)})'
            coupling = (f'not identified: {why}; using the robot description\'s K_r = '
                        f'{model.radial_stiffness:g} N m/rad, B_r = {model.radial_damping:g} '
                        'N m s/rad')
            out['identification'] = None
        self.coupling = coupling
        out['coupling'] = {'radial_stiffness': self.model.radial_stiffness,
                           'radial_damping': self.model.radial_damping,
                           'source': 'sweeps' if self.identification is not None
                           else 'robot description',
                           'note': coupling}

    def score_moves(self) -> None:
        """Score the recorded moves (Table 2) and list the model timeline.

        :raises ReportError: if nothing scorable was recorded and the bag had neither sweeps
            to identify from nor stops (with them, the report is their Fig. 4 or their table).
        """
        stops = self.replacements = replacements(self.rec, self.model)
        if stops:
            self._out['replacements'] = [_replacement_json(row) for row in stops]
        try:
            self.result = score(self.rec, self.model)
        except ReportError as exc:
            if self.identification is None and not stops:
                raise
            if stops:
                self.notes.append(f'no Table 2: {exc}')
            self.result = None
        if self.result is not None:
            self._out['table2'] = self.result.as_dict()
        # model_estimator's estimates and the compensator's model changes: only when recorded,
        # so the report of a bag without them is what it was
        self.timeline = estimate_timeline(self.rec, self.model)
        if self.timeline:
            self._out['model_timeline'] = [_timeline_json(row) for row in self.timeline]
            self._out['model_changes'] = [{**c, 'stamp': format_stamp(c['stamp_ns'])}
                                          for c in self.rec.extras.get('model_changes', [])]

    def plot(self, directory: Path) -> list[str]:
        """Write Fig. 5 per move and Fig. 4 (from the sweeps) as PNGs into ``directory``.

        :returns: the paths written.
        """
        from frogleg_ros.analysis.plots import plot_fig4, write_plots
        plots = []
        if self.result is not None:
            plots += write_plots(self.result, directory)
        ident = self.identification
        if ident is not None and ident.fig4:
            plots.append(str(plot_fig4(ident.fig4, directory / 'fig4.png')))
        self.plots = plots
        self._out['plots'] = plots
        return plots

    def as_dict(self) -> dict:
        """The report as JSON-ready data."""
        return self._out

    def text(self) -> str:
        """The report as the tables the tool prints."""
        lines = []
        ident = self.identification
        if ident is not None:
            for note in self.rec.extras.get('sweep_notes') or []:
                lines.append(f'note: {note}')
            lines.append(f'Identification from {len(self.sweeps)} recorded sweeps: K_r = '
                         f'{ident.radial_stiffness:.3f} N m/rad, B_r = '
                         f'{ident.radial_damping:.4f} N m s/rad')
            lines.append(f'{"r [mm]":>7} {"measured [Hz]":>14} {"predicted [Hz]":>15} '
                         f'{"error [%]":>10}')
            for row in ident.fig4:
                lines.append(f'{row["r"] * 1e3:7.0f} {row["measured_peak_hz"]:14.3f} '
                             f'{row["predicted_peak_hz"]:15.3f} {row["error_percent"]:10.3f}')
        else:
            lines.append(f'K_r, B_r {self.coupling}')
        if self.result is not None:
            lines.append(self.result.table())
        if self.replacements:
            lines.append(_replacement_table(self.replacements))
        if self.timeline:
            lines.append(_timeline_table(self.timeline))
        lines += [f'plot: {path}' for path in self.plots]
        return '\n'.join(lines)


def report(bag: str | Path, params_file: str | None = None, namespace: str | None = None,
           plot: str | Path | None = None, as_json: bool = False) -> int:
    """The ``report`` tool's work: print the report of ``bag`` (tables, or JSON), warnings and
    errors on stderr.

    :param params_file: the robot description (None: the installed config/frogleg.yaml).
    :param plot: write the figures into this directory.
    :returns: the exit status: 0, 1 (nothing to report), 2 (the bag or the description
        cannot be read).
    """
    try:
        model = FrogLegModel.from_params_file(params_file or default_params_file())
        bag_report = BagReport.read(bag, model, namespace)
    except (BagError, ConfigError, FileNotFoundError) as exc:
        print(f'report: error: {exc}', file=sys.stderr)
        return 2
    for warning in bag_report.warnings:
        print(f'report: warning: {warning}', file=sys.stderr)
    if bag_report.identification is None and as_json:
        print(f'report: note: K_r, B_r {bag_report.coupling}', file=sys.stderr)
    try:
        bag_report.score_moves()
    except ReportError as exc:
        print(f'report: error: {exc}', file=sys.stderr)
        return 1
    for note in bag_report.notes:
        print(f'report: note: {note}', file=sys.stderr)
    if plot:
        bag_report.plot(Path(plot))
    if as_json:
        print(json.dumps(bag_report.as_dict(), indent=2))
    else:
        print(bag_report.text())
    return 0


def _replacement_json(row: dict) -> dict:
    out = dict(row)
    for key in ('request', 'handoff'):
        out[key] = None if row[key] is None else format_stamp(row[key])
    out['lead_ms'] = (None if row['request'] is None
                      else (row['handoff'] - row['request']) * 1e-6)
    for key in ('rms', 'peak', 'blade_error'):
        out[f'{key}_um'] = None if row[key] is None else row[key] * 1e6
        del out[key]
    out['settle_ms'] = None if row['settle'] is None else row['settle'] * 1e3
    del out['settle']
    return out


def _replacement_table(rows: list[dict]) -> str:
    """Per stopped or preempted move: where it was going, where it was sent, how it rested."""
    lines = ['Stops and preemptions: RMS of r - rest over 0.5 s after the new reference rests, '
             'and the blade\'s last r - rest',
             f'{"move [mm]":>11} {"kind":>8} {"try":>3} {"handoff [s]":>21} {"lead [ms]":>9} '
             f'{"rest [mm]":>10} {"ctrl":>8} {"RMS [um]":>9} {"last [um]":>9}']
    for row in rows:
        r0, r1 = row['move']
        lead = '-' if row['request'] is None else f'{(row["handoff"] - row["request"]) * 1e-6:.1f}'
        rms = '-' if row['rms'] is None else f'{row["rms"] * 1e6:.2f}'
        last = '-' if row['blade_error'] is None else f'{row["blade_error"] * 1e6:+.2f}'
        lines.append(f'{r0 * 1e3:4.0f}->{r1 * 1e3:4.0f} {row["kind"]:>8} {row["attempts"]:>3} '
                     f'{format_stamp(row["handoff"]):>21} {lead:>9} {row["rest"] * 1e3:10.3f} '
                     f'{row["controller"] or "-":>8} {rms:>9} {last:>9}')
    return '\n'.join(lines)


def _timeline_json(row: dict) -> dict:
    out = {k: v for k, v in row.items() if k not in ('stamp_ns', 'estimate')}
    out['stamp'] = format_stamp(row['stamp_ns'])
    e = row['estimate']
    out['estimate'] = None if e is None else {
        **{k: v for k, v in e.items() if k != 'command_stamp_ns'}}
    return out


def _timeline_table(rows: list[dict]) -> str:
    """Per move: the K_r in use, the residual, and model_estimator's estimate after it."""
    lines = ['Moves and model estimates (model_estimator; K_r used: the compensator\'s from '
             '/parameter_events, before the first change the report\'s K_r)',
             f'{"move stamp [s]":>20} {"r [mm]":>11} {"ctrl":>8} {"K_r used":>9} '
             f'{"RMS [um]":>9}  estimate after: K_r, B_r, payload [kg] (+- std), applied']
    for row in rows:
        r0, r1 = row['r']
        rms = '-' if row['rms'] is None else f'{row["rms"] * 1e6:.2f}'
        e = row['estimate']
        est = '-' if e is None else (
            f'{e["radial_stiffness"]:.2f} +- {e["radial_stiffness_std"]:.2f}, '
            f'{e["radial_damping"]:.4f} +- {e["radial_damping_std"]:.4f}, '
            f'{e["payload_mass"]:.4f} +- {e["payload_mass_std"]:.4f}, '
            f'{"applied" if e["applied"] else "not applied"}')
        lines.append(f'{format_stamp(row["stamp_ns"]):>20} {r0 * 1e3:4.0f}->{r1 * 1e3:4.0f} '
                     f'{row["controller"] or "-":>8} '
                     f'{row["in_use"]["radial_stiffness"]:9.2f} {rms:>9}  {est}')
    return '\n'.join(lines)
