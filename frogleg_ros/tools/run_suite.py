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

"""``ros2 run frogleg_ros run_suite``: the paper's whole experiment through the node suite.

Starts the plant (simulated robot, fast mode publishing /clock), the recorder, the trajectory
generator and the compensator, each in its own process, talking over DDS on this machine.
Identifies K_r and B_r by sine sweeps over the topics (3 poses, plus the 19 Fig. 4 poses),
then, for each controller (the paper's five and ltv_coriolis, zv, zvd, ei; set on the running
compensator through its
parameters), sends the paper's eight moves as goals. Everything is recorded into a bag under
``bags/``, which is then read back to print Table 2 and write the Fig. 4 and Fig. 5 plots, as
``report`` does for any bag.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from frogleg_ros.analysis.experiment import DEFAULT_CONTROLLERS
from frogleg_ros.clients.suite import GENERATOR_LOST_AFTER, START_DELAY
from frogleg_ros.core.robot_description import default_params_file

__all__ = ['main', 'GOALS']

#: Goals from 220 mm covering the paper's eight moves (220-400, 220-580, 400-580, 300-500 and
#: back): every consecutive pair is a move; two extra moves (220->400 again, 400->300) position
#: the arm.
GOALS = (0.40, 0.22, 0.58, 0.22, 0.40, 0.58, 0.40, 0.30, 0.50, 0.30)
NODES = ('plant', 'recorder', 'trajectory_generator', 'compensator')
#: The plant's topics the recorder must have subscribed before the sweeps start.
SENSOR_TOPICS = ('joint_states', 'blade_pose', 'blade_imu')
#: The identification sweeps (benchmarks/study_sweeps.py: a 2 s chirp of 3-15 Hz, 1 s of rest
#: after it and after each move between poses identifies K_r within 0.06 % and B_r within
#: 0.13 % of the truth and Fig. 4 within 0.07 % on the simulated robot, as well as the 6 s
#: sweeps with 1.5 s of rest did; 0.5 s of rest after the moves leaves 0.47 % in Fig. 4).
SWEEP = {'duration': 2.0, 'f_start': 3.0, 'f_stop': 15.0, 'settle': 1.0, 'move_settle': 1.0}


def _start(name: str, ros_args: list[str], logs: Path, env: dict) -> subprocess.Popen:
    log = open(logs / f'{name}.log', 'w')
    return subprocess.Popen([sys.executable, '-m', f'frogleg_ros.nodes.{name}', '--ros-args']
                            + ros_args, stdout=log, stderr=subprocess.STDOUT, env=env,
                            stdin=subprocess.DEVNULL)


def write_overrides(path: Path, sections: dict[str, dict]) -> Path:
    """A params file of node sections (``/**/<node>``) to pass after the main one.

    In ROS 2 a node-specific section of a params file takes precedence over a plain ``-p``
    (which applies to every node), so values that ``config/frogleg.yaml`` sets for a node are
    overridden by a later params file with the same keys.
    """
    import yaml
    doc = {f'/**/{node}': {'ros__parameters': values} for node, values in sections.items()}
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _stop(procs: dict[str, subprocess.Popen], timeout: float = 15.0) -> None:
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    deadline = time.monotonic() + timeout
    for name, p in procs.items():
        try:
            p.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def main(args: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    ap = argparse.ArgumentParser(prog='run_suite', description=__doc__.split('\n\n')[0])
    ap.add_argument('--out', default='bags', help='where the run directory goes')
    ap.add_argument('--params-file', default=None, help='robot description and node params')
    ap.add_argument('--controllers', default=','.join(DEFAULT_CONTROLLERS))
    ap.add_argument('--real-time-factor', type=float, default=4.0,
                    help='plant speed-up while executing (fast mode); the recorder must keep '
                         'up with 4 topics at 1 kHz times this (default: %(default)s)')
    ap.add_argument('--no-fig4', action='store_true', help='identify at 3 poses only')
    ap.add_argument('--namespace', default='', help='run the suite under this namespace')
    ap.add_argument('--identification', default=None, metavar='YAML',
                    help='skip the sweeps and use K_r, B_r from this file')
    ap.add_argument('--goals', default=None,
                    help='comma-separated goal radii in m from 0.22 (default: the paper\'s '
                         'eight moves)')
    opts = ap.parse_args(args)
    params = str(opts.params_file or default_params_file())
    stamp = time.strftime('%Y_%m_%d-%H_%M_%S')
    run_dir = Path(opts.out) / f'run_{stamp}'
    logs = run_dir / 'logs'
    logs.mkdir(parents=True, exist_ok=True)
    bag = run_dir / 'bag'
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    ns = ['-r', f'__ns:={opts.namespace}'] if opts.namespace else []
    sim = ['-p', 'use_sim_time:=true']
    ident_file = run_dir / 'identified.yaml'
    if opts.identification:
        ident_file = Path(opts.identification).resolve()
    try:
        goals = [float(g) for g in opts.goals.split(',')] if opts.goals else list(GOALS)
    except ValueError:
        print('run_suite: error: --goals takes comma-separated radii in m, e.g. 0.58,0.22',
              file=sys.stderr)
        return 2
    overrides = write_overrides(run_dir / 'overrides.yaml', {
        'plant': {'mode': 'fast', 'real_time_factor': float(opts.real_time_factor)},
        'trajectory_generator': {'start_delay': START_DELAY,
                                 'lost_after': GENERATOR_LOST_AFTER},
        'compensator': {'identification_file': str(ident_file)}})
    common = ['--params-file', params, '--params-file', str(overrides)] + ns
    say = lambda *a: print('run_suite:', *a, file=sys.stderr, flush=True)  # noqa: E731
    procs: dict[str, subprocess.Popen] = {}
    t0 = time.monotonic()
    try:
        procs['plant'] = _start('plant', common, logs, env)
        procs['recorder'] = _start('recorder', common + sim + ['-p', f'output:={bag}'],
                                   logs, env)
        procs['trajectory_generator'] = _start('trajectory_generator', common + sim, logs,
                                               env)
        say(f'nodes started (logs in {logs})')

        from frogleg_ros.clients.suite import run_goals, wait_for_subscriptions
        # every recorded sensor topic subscribed before the sweeps (the recorder subscribes a
        # topic once it has discovered its publisher)
        try:
            wait_for_subscriptions('recorder', SENSOR_TOPICS, ns, 60.0)
        except TimeoutError as exc:
            say(f'error: {exc} (see the logs)')
            return 1
        if not opts.identification:
            from frogleg_ros.tools.identify import main as identify_main
            ident_args = ['--params-file', params, '-o', str(ident_file),
                          '--sweep-duration', str(SWEEP['duration']),
                          '--f-start', str(SWEEP['f_start']), '--f-stop', str(SWEEP['f_stop']),
                          '--settle', str(SWEEP['settle']),
                          '--move-settle', str(SWEEP['move_settle']),
                          '--command-subscribers', '2',
                          '--plot', str(run_dir / 'plots' / 'fig4_identify.png')]
            if opts.no_fig4:
                ident_args.append('--no-fig4')
            say('identifying K_r, B_r by sine sweeps over the topics')
            status = identify_main(ident_args + ['--ros-args'] + sim + ns)
            if status != 0:
                say('identification failed; see the logs')
                return 1
            say(f'identification done at {time.monotonic() - t0:.1f} s')
        # started after the sweeps: a process starting up (imports, discovery) while the plant
        # streams takes the CPU that the recorder needs on a busy machine
        procs['compensator'] = _start('compensator', common + sim, logs, env)
        status = run_goals(goals, [c.strip() for c in opts.controllers.split(',')
                                   if c.strip()], sim + ns, say)
        if status != 0:
            return status
    finally:
        _stop(procs)
    say(f'experiment done in {time.monotonic() - t0:.1f} s; bag: {bag}')
    from frogleg_ros.tools.report import main as report_main
    return report_main([str(bag), '--params-file', params, '--plot', str(run_dir / 'plots')]
                       + (['--namespace', opts.namespace] if opts.namespace else []))


if __name__ == '__main__':
    sys.exit(main())
