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
import sys

from frogleg_ros.clients.sweeps import run_identification
from frogleg_ros.estimation.identification import FIG4_POSES, IDENTIFICATION_POSES, SweepSettings
from frogleg_ros.estimation.sweep_timeline import MOVE_SETTLE

__all__ = ['main', 'build_parser']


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


def main(args: list[str] | None = None) -> int:
    """Entry point; returns the exit status. ROS arguments (``--ros-args ...``) go to rclpy."""
    argv = list(sys.argv[1:] if args is None else args)
    ros_args: list[str] = []
    if '--ros-args' in argv:
        i = argv.index('--ros-args')
        argv, ros_args = argv[:i], argv[i:]
    opts = build_parser().parse_args(argv)
    return run_identification(
        opts.params_file, opts.output, source=opts.source, estimator=opts.estimator,
        poses=opts.poses, fig4_poses=[] if opts.no_fig4 else opts.fig4_poses, plot=opts.plot,
        as_json=opts.json, settings=dict(
            amplitude=opts.amplitude, averages=opts.averages, response=opts.response,
            duration=opts.sweep_duration, f_start=opts.f_start, f_stop=opts.f_stop,
            settle=opts.settle),
        plant=dict(stiffness=opts.plant_stiffness, damping=opts.plant_damping,
                   magnetic_law=opts.magnetic_law,
                   accel_noise=opts.accel_noise, seed=opts.seed),
        move_settle=opts.move_settle, timeout=opts.timeout,
        command_subscribers=opts.command_subscribers, ros_args=ros_args)


if __name__ == '__main__':
    sys.exit(main())
