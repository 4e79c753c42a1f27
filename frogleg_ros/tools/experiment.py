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

"""``ros2 run frogleg_ros experiment``: the paper's Table 2 on the simulated robot.

Identifies K_r and B_r on the simulated robot (three sine sweeps, as ``identify`` does) unless
``--identification FILE`` is given, then runs the moves under each controller and prints the
RMS residual vibration at the goal, the averages, and each controller's reduction against
the best LTI FBS and against no compensation. With ``--adapt`` each controller first makes the
``--warmup`` moves and keeps estimating K_r, B_r and the payload after every move
(:func:`frogleg_ros.analysis.simulated_experiment.run_adaptive_experiment`);
``--plant-stiffness-error`` and ``--payload-mass`` make the model wrong at the start,
``--angle-noise`` and ``--accel-noise`` switch the sensor noise on.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
import json
from pathlib import Path
import sys
import time

from frogleg_ros.analysis.scoring import PAPER_AVERAGES_UM, PAPER_MOVES
from frogleg_ros.analysis.simulated_experiment import (DEFAULT_CONTROLLERS, make_plant,
                                                       parse_moves, run_adaptive_experiment,
                                                       run_experiment)
from frogleg_ros.compensation.fbs import FBSSettings
from frogleg_ros.compensation.feedforward import ControllerSpec
from frogleg_ros.core.model import FrogLegModel, payload_model
from frogleg_ros.core.robot_description import ConfigError, default_params_file
from frogleg_ros.estimation.identification import identify, simulated_sweep, SweepSettings
from frogleg_ros.execution.simulated_robot import PlantParameters
from frogleg_ros.planning.trajectory import MotionLimits

__all__ = ['main', 'build_parser']


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    p = argparse.ArgumentParser(prog='experiment', description=__doc__.split('\n\n')[0])
    p.add_argument('--params-file', default=None,
                   help='robot description (default: the installed config/frogleg.yaml)')
    p.add_argument('--identification', default=None, metavar='YAML',
                   help='K_r, B_r from this file instead of identifying on the plant')
    p.add_argument('--moves', default=None,
                   help='moves as start:goal in m, e.g. 0.25:0.53,0.53:0.25 (default: the '
                        "paper's eight)")
    p.add_argument('--controllers', default=','.join(DEFAULT_CONTROLLERS),
                   help='comma-separated: ltv, ltv_coriolis, zv, zvd, ei, none, lti:<pose m> or '
                        'lti<mm> '
                        '(default: %(default)s)')
    p.add_argument('--plant', choices=('default', 'ideal'), default='default',
                   help='default: true robot with Coriolis terms, controlled with the '
                        "identified model; ideal: truth equals each controller's model "
                        '(with the velocity terms for ltv_coriolis)')
    p.add_argument('--payload-mass', type=float, default=0.0, metavar='KG',
                   help='payload at the blade of the true robot [kg] (a 300 mm wafer: 0.128); '
                        'K_r, B_r are identified without it')
    p.add_argument('--model-payload-mass', type=float, default=None, metavar='KG',
                   help="the payload the controllers' model assumes [kg] (default: the true "
                        'one; 0 with --payload-mass 0.128: a wafer the controller does not '
                        'know about)')
    p.add_argument('--plant-stiffness-error', type=float, default=0.0, metavar='E',
                   help="the true robot's couplings are (1 + E) times the identified ones "
                        '(e.g. -0.1: 10 %% softer than the model)')
    p.add_argument('--angle-noise', type=float, default=0.0, metavar='RAD',
                   help='std of the retainer-angle noise [rad] (e.g. 5e-6)')
    p.add_argument('--accel-noise', type=float, default=0.0, metavar='M/S2',
                   help='std of the blade accelerometer noise [m/s^2] (e.g. 0.05)')
    p.add_argument('--adapt', action='store_true',
                   help='estimate K_r, B_r and the payload after every move and rebuild the '
                        'controllers with them (frogleg_ros.estimation)')
    p.add_argument('--warmup', type=int, default=3, metavar='N',
                   help="with --adapt: moves made before the table, the first N of the paper's "
                        '(default: %(default)s)')
    p.add_argument('--json', action='store_true', help='print the results as JSON on stdout')
    p.add_argument('--plot', default=None, metavar='DIR',
                   help='write a Fig. 5-style PNG per move into DIR')
    p.add_argument('--max-velocity', type=float, default=0.2, help='[m/s] (Eq. 11)')
    p.add_argument('--max-acceleration', type=float, default=3.0, help='[m/s^2] (Eq. 11)')
    p.add_argument('--max-jerk', type=float, default=100.0, help='[m/s^3] (Eq. 11)')
    p.add_argument('--degree', type=int, default=FBSSettings.degree, help='B-spline degree')
    p.add_argument('--knot-spacing', type=float, default=FBSSettings.knot_spacing,
                   help='B-spline knot spacing [s] (default: %(default)s)')
    p.add_argument('--discretization', choices=('zoh', 'foh'), default='zoh',
                   help="Eq. 10 by zero-order hold (the paper's, default) or first-order hold")
    p.add_argument('--quiet', '-q', action='store_true', help='no progress display')
    add_stop_options(p)
    return p


def add_stop_options(p: argparse.ArgumentParser) -> None:
    """Stop and preempt scenarios (:mod:`frogleg_ros.analysis.stop_study`): a stop or a new goal
    requested mid-move instead of Table 2."""
    g = p.add_argument_group('stop and preempt scenarios')
    g.add_argument('--stop-at', default=None, metavar='FRACTIONS',
                   help='stop each move at these fractions of its duration, e.g. 0.25,0.5,0.75, '
                        "compensated by --controllers, beside the anchor's hold and constant "
                        'deceleration stops and an uncompensated ruckig stop')
    g.add_argument('--preempt-at', default=None, metavar='FRACTIONS',
                   help='send each move to another of the paper\'s stations at these fractions '
                        'of its duration')
    g.add_argument('--handoff-lead', type=float, default=None, metavar='S',
                   help='time from the request to the handoff [s] (default: 0.015)')


def main(args: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    opts = build_parser().parse_args(args)
    say = (lambda *a, **k: None) if opts.quiet else (
        lambda *a, **k: print(*a, file=sys.stderr, flush=True, **k))
    try:
        params = opts.params_file or default_params_file()
        base = FrogLegModel.from_params_file(params)
        moves = parse_moves(opts.moves) if opts.moves else list(PAPER_MOVES)
        specs = [ControllerSpec.parse(c) for c in opts.controllers.split(',') if c.strip()]
        limits = MotionLimits(opts.max_velocity, opts.max_acceleration, opts.max_jerk)
        settings = FBSSettings(degree=opts.degree, knot_spacing=opts.knot_spacing,
                               discretization=opts.discretization)
        true_plant = PlantParameters(description=base.description)
        if opts.identification:
            model = FrogLegModel.from_params_file(params, opts.identification)
            say(f'experiment: K_r = {model.radial_stiffness:.3f} N m/rad, B_r = '
                f'{model.radial_damping:.4f} N m s/rad from {opts.identification}')
        else:
            t0 = time.perf_counter()
            sweep = SweepSettings()
            ident = identify(base, simulated_sweep(true_plant, sweep), sweep)
            model = base.with_coupling(ident.radial_stiffness, ident.radial_damping)
            say(f'experiment: identified on the simulated robot in '
                f'{time.perf_counter() - t0:.1f} s: K_r = {model.radial_stiffness:.3f} N m/rad, '
                f'B_r = {model.radial_damping:.4f} N m s/rad (fit of Eq. 9 at 220/400/580 mm)')
        truth_payload = opts.payload_mass
        model_payload = truth_payload if opts.model_payload_mass is None \
            else opts.model_payload_mass
        model = payload_model(model, model_payload)
        true_plant = replace(
            true_plant, description=true_plant.description.replace(payload_mass=truth_payload),
            stiffness=tuple(k * (1.0 + opts.plant_stiffness_error)
                            for k in true_plant.stiffness),
            angle_noise=opts.angle_noise, accel_noise=opts.accel_noise)
        plant = make_plant(opts.plant, model, true_plant)
        if opts.adapt and opts.plant != 'default':
            raise ValueError('--adapt runs on the default plant; drop --plant ideal')
        if not 0 <= opts.warmup <= len(PAPER_MOVES):
            raise ValueError(f'--warmup {opts.warmup}: give 0 to {len(PAPER_MOVES)} moves')
    except (ConfigError, ValueError) as exc:
        print(f'experiment: error: {exc}', file=sys.stderr)
        return 2
    start = time.perf_counter()

    def progress(i, n, what):
        say(f'\rexperiment: {i + 1:3d}/{n} {what:<40}', end='')

    if opts.stop_at or opts.preempt_at:
        return run_stop_scenarios(opts, model, plant, moves, specs, limits, progress, say)

    history = None
    try:
        if opts.adapt:
            result, history = run_adaptive_experiment(model, plant, moves, specs,
                                                      PAPER_MOVES[:opts.warmup], limits,
                                                      settings, progress=progress)
        else:
            result = run_experiment(model, plant, moves, specs, limits, settings,
                                    plant_name=opts.plant, progress=progress)
    except ValueError as exc:
        say('')
        print(f'experiment: error: {exc}', file=sys.stderr)
        return 2
    say(f'\rexperiment: {len(moves) * len(specs)} runs in {time.perf_counter() - start:.1f} s'
        + ' ' * 40)
    out = result.as_dict()
    out['payload_mass_kg'] = {'plant': truth_payload, 'model': model_payload}
    if history is not None:
        out['adaptation'] = {key: [_adapted(row) for row in rows] for key, rows in
                             history.items()}
    if opts.plot:
        from frogleg_ros.analysis.plots import write_plots
        out['plots'] = write_plots(result, Path(opts.plot))
    if opts.json:
        print(json.dumps(out, indent=2))
        return 0
    print(result.table())
    if truth_payload or model_payload:
        print(f'payload at the blade: {truth_payload:g} kg on the robot, {model_payload:g} kg '
              "in the controllers' model")
    avg = result.averages_um()
    if 'ltv' in avg:
        print(f'\nPaper (hardware): LTV FBS {PAPER_AVERAGES_UM["ltv"]} um, uncompensated '
              f'{PAPER_AVERAGES_UM["none"]} um on average; LTV 65-73 % below the LTI FBS.')
    if history is not None:
        print(f'\nAdaptation: estimate after the {opts.warmup} warm-up move(s) and the last, '
              f'per controller (truth: K_r = {0.5 * sum(plant.stiffness):.2f} N m/rad, '
              f'B_r = {0.5 * sum(plant.damping):.4f} N m s/rad, payload {truth_payload:g} kg)')
        for key, rows in history.items():
            picks = [rows[opts.warmup - 1]] if opts.warmup else []
            for row in picks + [rows[-1]]:
                e = row.estimate
                if e is None:
                    print(f'  {key:<14} {row.refusal}')
                    continue
                print(f'  {key:<14} after {e.moves:2d} moves: K_r {e.radial_stiffness:.2f} +- '
                      f'{e.stiffness_std:.2f}, B_r {e.radial_damping:.4f} +- '
                      f'{e.damping_std:.4f}, payload {e.payload_mass * 1e3:.1f} +- '
                      f'{e.payload_std * 1e3:.1f} g' + (f' (not used: {row.refusal})'
                                                        if row.refusal else ''))
    for path in out.get('plots', []):
        print(f'plot: {path}')
    return 0


def _adapted(row) -> dict:
    """One adapted move, JSON-ready."""
    e = row.estimate
    return {'start_m': row.result.start, 'goal_m': row.result.goal,
            'rms_um': row.result.rms * 1e6,
            'used': dict(zip(('radial_stiffness', 'radial_damping', 'payload_mass'), row.used)),
            'estimate': None if e is None else {
                'radial_stiffness': e.radial_stiffness, 'stiffness_std': e.stiffness_std,
                'radial_damping': e.radial_damping, 'damping_std': e.damping_std,
                'payload_mass': e.payload_mass, 'payload_std': e.payload_std,
                'separable': e.separable, 'excitation': e.excitation},
            'refusal': row.refusal}


def run_stop_scenarios(opts, model, plant, moves, specs, limits, progress, say) -> int:
    """``--stop-at`` / ``--preempt-at``: the scenarios' tables (or JSON)."""
    from frogleg_ros.core.defaults import HANDOFF_LEAD
    from frogleg_ros.analysis.stop_study import run_stop_study
    studies = []
    start = time.perf_counter()
    try:
        for kind, text in (('stop', opts.stop_at), ('preempt', opts.preempt_at)):
            if not text:
                continue
            fractions = [float(x) for x in text.split(',') if x.strip()]
            studies.append(run_stop_study(
                model, plant, kind, moves, fractions, specs, limits=limits,
                lead=HANDOFF_LEAD if opts.handoff_lead is None else opts.handoff_lead,
                plant_name=opts.plant, progress=progress))
    except ValueError as exc:
        say('')
        print(f'experiment: error: {exc}', file=sys.stderr)
        return 2
    say(f'\rexperiment: scenarios in {time.perf_counter() - start:.1f} s' + ' ' * 40)
    if opts.json:
        print(json.dumps({s.kind: s.as_dict() for s in studies}, indent=2))
        return 0
    print('\n\n'.join(s.table() for s in studies))
    return 0


if __name__ == '__main__':
    sys.exit(main())
