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

"""``ros2 run frogleg_ros report BAG``: Table 2, Fig. 4 and Fig. 5 from a recorded bag.

Reads a bag (rosbag2 directory or .mcap) recorded from the node suite: ``reference``,
``blade_pose``, ``blade_imu``, ``command`` and ``/diagnostics`` (any namespace), cuts it into
moves, and prints the RMS residual vibration at the goal per move and controller, as the
``experiment`` tool does on the in-process simulation. Identification sweeps in the bag (the
``identify`` tool's) give Fig. 4. When the bag has model_estimator's estimates or the
compensator's model changes (``/parameter_events``), every move is listed with the K_r in use,
its residual and the estimate after it.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys

from frogleg_ros.analysis.recording import missing_samples, read_recording, sweeps_from_recording
from frogleg_ros.analysis.report import estimate_timeline, replacements, ReportError, score
from frogleg_ros.bag import BagError
from frogleg_ros.core.diagnostics import format_stamp, KIND, KIND_SWEEP, RADIUS, START
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.robot_description import ConfigError, default_params_file
from frogleg_ros.estimation.identification import IDENTIFICATION_POSES, summarise

__all__ = ['main']


def main(args: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    p = argparse.ArgumentParser(prog='report', description=__doc__.split('\n\n')[0])
    p.add_argument('bag', help='rosbag2 directory or .mcap file')
    p.add_argument('--params-file', default=None, help='robot description')
    p.add_argument('--namespace', default=None, help='e.g. /robot1 (default: the first found)')
    p.add_argument('--plot', default=None, metavar='DIR', help='write Fig. 4 and Fig. 5 PNGs')
    p.add_argument('--json', action='store_true', help='print the results as JSON')
    opts = p.parse_args(args)
    try:
        model = FrogLegModel.from_params_file(opts.params_file or default_params_file())
        rec = read_recording(opts.bag, opts.namespace)
    except (BagError, ConfigError, FileNotFoundError) as exc:
        print(f'report: error: {exc}', file=sys.stderr)
        return 2
    out: dict = {'bag': str(opts.bag), 'namespace': rec.extras['namespace'] or '/'}
    salvaged = rec.extras.get('salvaged')
    if salvaged:
        out['salvaged'] = salvaged
        names = ', '.join(Path(f).name for f in salvaged['files'])
        print(f'report: warning: {opts.bag} was not finished by its recorder (crash?): read '
              f'{sum(salvaged["messages"].values())} messages salvaged from {names} '
              f'{salvaged["messages"]}; what it had not flushed is lost. '
              f'`ros2 run frogleg_ros recover {opts.bag}` makes it a finished bag',
              file=sys.stderr)
    lost = {what: missing_samples(rec, what) for what in ('pose', 'imu')}
    if any(lost.values()):
        out['missing_samples'] = lost
        print(f'report: warning: {lost["pose"]} blade_pose and {lost["imu"]} blade_imu samples '
              'are missing between the first and the last recorded one (the recorder or the '
              'plant fell behind: in fast mode lower real_time_factor); the moves and sweeps '
              'they fall in are scored on what is left', file=sys.stderr)
    sweeps = sweeps_from_recording(rec, model)
    ident = None
    if all(r in sweeps for r in IDENTIFICATION_POSES):
        fig4 = sorted(r for r in sweeps)
        ident = summarise(sweeps, IDENTIFICATION_POSES, fig4)
        model = model.with_coupling(ident.radial_stiffness, ident.radial_damping)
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
    out['coupling'] = {'radial_stiffness': model.radial_stiffness,
                       'radial_damping': model.radial_damping,
                       'source': 'sweeps' if ident is not None else 'robot description',
                       'note': coupling}
    if ident is None and opts.json:
        print(f'report: note: K_r, B_r {coupling}', file=sys.stderr)
    stops = replacements(rec, model)
    if stops:
        out['replacements'] = [_replacement_json(row) for row in stops]
    try:
        result = score(rec, model)
    except ReportError as exc:
        if ident is None and not stops:
            print(f'report: error: {exc}', file=sys.stderr)
            return 1
        if stops:
            print(f'report: note: no Table 2: {exc}', file=sys.stderr)
        result = None
    if result is not None:
        out['table2'] = result.as_dict()
    # model_estimator's estimates and the compensator's model changes: only when recorded,
    # so the report of a bag without them is what it was
    timeline = estimate_timeline(rec, model)
    if timeline:
        out['model_timeline'] = [_timeline_json(row) for row in timeline]
        out['model_changes'] = [{**c, 'stamp': format_stamp(c['stamp_ns'])}
                                for c in rec.extras.get('model_changes', [])]
    plots = []
    if opts.plot:
        from frogleg_ros.analysis.plots import plot_fig4
        from frogleg_ros.tools.experiment import write_plots
        if result is not None:
            plots += write_plots(result, Path(opts.plot))
        if ident is not None and ident.fig4:
            plots.append(str(plot_fig4(ident.fig4, Path(opts.plot) / 'fig4.png')))
        out['plots'] = plots
    if opts.json:
        print(json.dumps(out, indent=2))
        return 0
    if ident is not None:
        for note in rec.extras.get('sweep_notes') or []:
            print(f'note: {note}')
        print(f'Identification from {len(sweeps)} recorded sweeps: K_r = '
              f'{ident.radial_stiffness:.3f} N m/rad, B_r = {ident.radial_damping:.4f} N m s/rad')
        print(f'{"r [mm]":>7} {"measured [Hz]":>14} {"predicted [Hz]":>15} {"error [%]":>10}')
        for row in ident.fig4:
            print(f'{row["r"] * 1e3:7.0f} {row["measured_peak_hz"]:14.3f} '
                  f'{row["predicted_peak_hz"]:15.3f} {row["error_percent"]:10.3f}')
    else:
        print(f'K_r, B_r {coupling}')
    if result is not None:
        print(result.table())
    if stops:
        print(_replacement_table(stops))
    if timeline:
        print(_timeline_table(timeline))
    for path in plots:
        print(f'plot: {path}')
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


if __name__ == '__main__':
    sys.exit(main())
