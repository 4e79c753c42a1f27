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

"""``ros2 run frogleg_ros identify``: sine-sweep identification of K_r, B_r and Fig. 4.

Sweeps the robot at 220, 400 and 580 mm (the paper's Section 4.2): over ROS topics by default
(``command`` out, ``joint_states`` and ``blade_imu`` in: the plant node or a real robot's
driver), or, with ``--source simulate``, the simulated robot in-process. It estimates K_r and
B_r with Eq. 6 and with the least-squares fit of Eq. 9, writes the chosen average to a params
file that the compensator loads, and compares measured with predicted resonance at the 19
poses 220:20:580 mm (Fig. 4) as a table and a PNG.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.robot_description import ConfigError, default_params_file, RobotDescription
from frogleg_ros.estimation.identification import (analyse_sweep, eq6_bias, FIG4_POSES,
                                                   IDENTIFICATION_POSES, identify, simulated_sweep,
                                                   summarise, SweepSettings, write_params)
from frogleg_ros.estimation.sweep_timeline import MOVE_SETTLE, sweep_poses, timeline
from frogleg_ros.execution.simulated_robot import PlantParameters

__all__ = ['main', 'build_parser', 'SWEEP_RETRIES']

#: Over topics, a sweep whose blade_imu samples did not all arrive is done again this often.
SWEEP_RETRIES = 2


def _floats(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(',') if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r}: expected comma-separated numbers') from None
    if not vals:
        raise argparse.ArgumentTypeError('expected at least one number')
    return vals


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    p = argparse.ArgumentParser(prog='identify', description=__doc__.split('\n\n')[0])
    p.add_argument('--params-file', default=None,
                   help='robot description (default: the installed config/frogleg.yaml)')
    p.add_argument('--output', '-o', default='identified.yaml',
                   help='params file to write K_r, B_r to (default: %(default)s)')
    p.add_argument('--estimator', choices=('fit', 'eq6'), default='fit',
                   help='which estimate becomes K_r, B_r (default: %(default)s)')
    p.add_argument('--poses', type=_floats, default=list(IDENTIFICATION_POSES),
                   help='identification poses in m (default: 0.22,0.40,0.58)')
    p.add_argument('--fig4-poses', type=_floats, default=list(FIG4_POSES),
                   help='Fig. 4 poses in m (default: 0.22:0.02:0.58); "none" is not allowed, '
                        'use --no-fig4')
    p.add_argument('--no-fig4', action='store_true', help='skip the 19-pose Fig. 4 sweeps')
    p.add_argument('--plot', default=None, metavar='PNG', help='write the Fig. 4 plot here')
    p.add_argument('--json', action='store_true', help='print the results as JSON on stdout')
    p.add_argument('--response', choices=('accelerometer', 'retainer'),
                   default='accelerometer', help='FRF output signal (default: %(default)s)')
    p.add_argument('--amplitude', type=float, default=1e-3, help='chirp amplitude [rad]')
    p.add_argument('--averages', type=int, default=1, help='sweeps averaged per pose')
    p.add_argument('--plant-stiffness', type=_floats, default=None, metavar='K1,K2',
                   help='true coupling stiffnesses of the simulated robot [N m/rad]')
    p.add_argument('--plant-damping', type=_floats, default=None, metavar='B1,B2',
                   help='true coupling damping of the simulated robot [N m s/rad]')
    p.add_argument('--magnetic-law', action='store_true',
                   help='simulate the sinusoidal magnetic coupling law (16 pole pairs)')
    p.add_argument('--accel-noise', type=float, default=0.0, help='accelerometer noise [m/s^2]')
    p.add_argument('--seed', type=int, default=0, help='noise seed')
    p.add_argument('--source', choices=('topics', 'simulate'), default='topics',
                   help='topics: sweep the robot over ROS topics (default); simulate: the '
                        'simulated robot in-process (the --plant-* options apply)')
    p.add_argument('--sweep-duration', type=float, default=SweepSettings.duration,
                   help='[s] (default: %(default)s)')
    p.add_argument('--f-start', type=float, default=SweepSettings.f_start, help='[Hz]')
    p.add_argument('--f-stop', type=float, default=SweepSettings.f_stop, help='[Hz]')
    p.add_argument('--settle', type=float, default=SweepSettings.settle,
                   help='rest after each sweep [s]')
    p.add_argument('--move-settle', type=float, default=MOVE_SETTLE,
                   help='topics: rest after each move between poses [s] (default: %(default)s)')
    p.add_argument('--timeout', type=float, default=60.0,
                   help='topics: longest wait for the robot [s]')
    p.add_argument('--command-subscribers', type=int, default=1,
                   help='topics: wait for this many subscribers of command (e.g. 2: the robot '
                        'and a recorder) before sweeping')
    return p


def _pair(vals, name):
    if vals is None:
        return None
    if len(vals) == 1:
        return (vals[0], vals[0])
    if len(vals) != 2:
        raise ConfigError(f'--{name} takes one or two values, got {len(vals)}')
    return tuple(vals)


def main(args: list[str] | None = None) -> int:
    """Entry point; returns the exit status. ROS arguments (``--ros-args ...``) go to rclpy."""
    argv = list(sys.argv[1:] if args is None else args)
    ros_args: list[str] = []
    if '--ros-args' in argv:
        i = argv.index('--ros-args')
        argv, ros_args = argv[:i], argv[i:]
    opts = build_parser().parse_args(argv)
    try:
        desc = RobotDescription.from_params_file(opts.params_file or default_params_file())
        for r in list(opts.poses) + ([] if opts.no_fig4 else list(opts.fig4_poses)):
            if not desc.r_min - 1e-9 <= r <= desc.r_max + 1e-9:
                raise ConfigError(f'pose r = {r:g} m is outside the workspace '
                                  f'[{desc.r_min:g}, {desc.r_max:g}] m; give poses in metres')
        settings = SweepSettings(amplitude=opts.amplitude, averages=opts.averages,
                                 response=opts.response, duration=opts.sweep_duration,
                                 f_start=opts.f_start, f_stop=opts.f_stop, settle=opts.settle)
        if opts.move_settle < 0:
            raise ConfigError(f'--move-settle {opts.move_settle:g} s is negative; give the rest '
                              'after each move in seconds, e.g. 1.0')
        if opts.source == 'topics' and opts.response != 'accelerometer':
            raise ConfigError('--response retainer needs --source simulate (over topics the '
                              'response is the blade accelerometer)')
        plant = PlantParameters(description=desc,
                                stiffness=_pair(opts.plant_stiffness, 'plant-stiffness'),
                                damping=_pair(opts.plant_damping, 'plant-damping'),
                                magnetic_law=opts.magnetic_law, accel_noise=opts.accel_noise,
                                seed=opts.seed)
    except (ConfigError, ValueError) as exc:
        print(f'identify: error: {exc}', file=sys.stderr)
        return 2
    model = FrogLegModel(desc)
    fig4_poses = [] if opts.no_fig4 else opts.fig4_poses
    start = time.perf_counter()

    def progress(i, n, r):
        print(f'\ridentify: sweep {i + 1:2d}/{n} at r = {r * 1e3:5.1f} mm '
              f'({time.perf_counter() - start:5.1f} s)', end='', file=sys.stderr, flush=True)

    if opts.source == 'simulate':
        ident = identify(model, simulated_sweep(plant, settings), settings, poses=opts.poses,
                         fig4_poses=fig4_poses, estimator=opts.estimator, progress=progress)
    else:
        try:
            ident = _identify_over_topics(model, settings, opts, fig4_poses, progress,
                                          ros_args)
        except (TimeoutError, RuntimeError) as exc:
            print(f'\nidentify: error: {exc}', file=sys.stderr)
            return 1
    print(f'\ridentify: {len(ident.poses)} sweeps done in {time.perf_counter() - start:.1f} s'
          + ' ' * 20, file=sys.stderr)
    path = write_params(ident, opts.output,
                        source='simulated robot' if opts.source == 'simulate' else 'topics')
    result = ident.as_dict()
    result['output'] = str(path)
    k6_bias = [p.eq6_stiffness / p.fit_stiffness - 1 for p in ident.poses]
    result['eq6_vs_fit_percent'] = {'stiffness': 100 * float(np.mean(k6_bias)),
                                    'damping': 100 * (ident.eq6_damping / ident.fit_damping - 1)}
    if opts.plot and ident.fig4:
        from frogleg_ros.analysis.plots import plot_fig4
        result['plot'] = str(plot_fig4(ident.fig4, opts.plot))
    if opts.json:
        print(json.dumps(result, indent=2))
        return 0
    _print_report(ident, model, result)
    return 0


def _identify_over_topics(model, settings, opts, fig4_poses, progress, ros_args):
    """The sweeps over the topics as one timeline (:mod:`frogleg_ros.estimation.sweep_timeline`),
    each analysed once it has run, while the next ones run."""
    import rclpy
    from rclpy.context import Context

    from frogleg_ros.clients.identify import IdentifyClient
    ctx = Context()
    rclpy.init(args=['identify'] + ros_args, context=ctx)
    node = None
    results: dict = {}
    wanted = [float(p) for p in opts.poses]

    def on_sweep(seg, y):
        phi0 = float(model.half_angle(seg.r))
        results[seg.r] = analyse_sweep(model, seg.r, seg.dphi, y,
                                       float(model.radial_jacobian(phi0)), settings)

    try:
        node = IdentifyClient(model, dt=settings.dt, timeout=opts.timeout,
                              command_subscribers=opts.command_subscribers, context=ctx)
        r0, theta = node.wait_for_robot()
        poses = sweep_poses(wanted, fig4_poses)
        for attempt in range(1 + SWEEP_RETRIES):
            todo = [r for r in poses if r not in results]
            if not todo:
                break
            if attempt:
                print(f'\nidentify: {"; ".join(node.lost)} (a busy machine?): sweeping '
                      f'{len(todo)} pose(s) again', file=sys.stderr)
                node.lost.clear()
            segments = timeline(model, todo, settings, start_r=r0, theta=theta,
                                move_settle=opts.move_settle, return_to=r0)
            node.play_timeline(segments, progress=progress, on_sweep=on_sweep)
        if node.lost:
            raise RuntimeError(f'identify: {"; ".join(node.lost)}, {SWEEP_RETRIES + 1} times: '
                               'the responses cannot be estimated (is the machine too busy, '
                               'or the plant too fast for it?)')
        return summarise(results, wanted, fig4_poses, opts.estimator)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _print_report(ident, model, result) -> None:
    print('Identification poses (H1 FRF of the radial response over the command):')
    print(f'{"r [mm]":>7} {"M_r [kg m^2]":>13} {"f_pk [Hz]":>10} {"M_pk":>7} '
          f'{"K eq6":>8} {"B eq6":>7} {"K fit":>8} {"B fit":>7}')
    idp = set(ident.identification_poses)
    for p in ident.poses:
        if p.r in idp:
            print(f'{p.r * 1e3:7.0f} {p.m_r:13.5f} {p.peak_frequency:10.3f} '
                  f'{p.peak_magnitude:7.3f} {p.eq6_stiffness:8.2f} {p.eq6_damping:7.4f} '
                  f'{p.fit_stiffness:8.2f} {p.fit_damping:7.4f}')
    print(f'Averages:  Eq. 6  K_r = {ident.eq6_stiffness:.2f} N m/rad, '
          f'B_r = {ident.eq6_damping:.4f} N m s/rad')
    print(f'           fit    K_r = {ident.fit_stiffness:.2f} N m/rad, '
          f'B_r = {ident.fit_damping:.4f} N m s/rad')
    bias = result['eq6_vs_fit_percent']
    m_mid = float(model.effective_inertia(0.4))
    kb, bb = eq6_bias(m_mid, ident.fit_stiffness, ident.fit_damping)
    print(f'Eq. 6 is {-bias["stiffness"]:.1f} % low on K_r and {-bias["damping"]:.1f} % low on '
          f'B_r against the fit (on an exact Eq. 9 FRF at 400 mm it is {-100 * kb:.1f} % and '
          f'{-100 * bb:.1f} % low: the FRF peak lies above the natural frequency).')
    print(f'Using {ident.estimator}: K_r = {ident.radial_stiffness:.3f} N m/rad, '
          f'B_r = {ident.radial_damping:.4f} N m s/rad -> {result["output"]}')
    if ident.fig4:
        print('\nFig. 4: resonance (peak of |FRF|) measured and predicted')
        print(f'{"r [mm]":>7} {"measured [Hz]":>14} {"predicted [Hz]":>15} {"error [%]":>10}')
        for row in ident.fig4:
            mark = ' x' if row['identification_pose'] else ''
            print(f'{row["r"] * 1e3:7.0f} {row["measured_peak_hz"]:14.3f} '
                  f'{row["predicted_peak_hz"]:15.3f} {row["error_percent"]:10.3f}{mark}')
        worst = max(abs(row['error_percent']) for row in ident.fig4)
        print(f'largest |error|: {worst:.3f} %  (x: identification pose)')
    if 'plot' in result:
        print(f'Fig. 4 plot: {result["plot"]}')


if __name__ == '__main__':
    sys.exit(main())
