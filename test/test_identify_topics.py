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

"""identify over ROS topics: sweeps on command, responses from blade_imu, against the plant
node in its own process (fast mode), as a real robot's driver would be."""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys

import pytest

from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.estimation.identification import analyse_sweep, SweepSettings
from frogleg_ros.estimation.sweep_timeline import simulate_timeline, timeline
from frogleg_ros.execution.simulated_robot import PlantParameters, SimulatedRobot
from frogleg_ros.tools.identify import main as identify_main
from frogleg_ros.tools.run_suite import write_overrides

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'frogleg.yaml'


@pytest.mark.slow
def test_identify_over_topics_recovers_the_coupling_of_the_plant_node(tmp_path, capsys):
    ns = f'/ident{os.getpid()}'
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    log = open(tmp_path / 'plant.log', 'w')
    # at most 4x real time, as the main job runs it: unbounded (0), the plant ran a sweep at
    # 11.8x and the next command, sent ahead, arrived 50 ms (of simulated time) late once on a
    # machine at load 6, which identify rightly refuses as a broken timeline
    ov = write_overrides(tmp_path / 'overrides.yaml',
                         {'plant': {'mode': 'fast', 'real_time_factor': 4.0}})
    plant = subprocess.Popen(
        [sys.executable, '-m', 'frogleg_ros.nodes.plant', '--ros-args', '--params-file',
         str(CONFIG), '--params-file', str(ov), '-r', f'__ns:={ns}'],
        env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    out = tmp_path / 'identified.yaml'
    try:
        status = identify_main(['--params-file', str(CONFIG), '--poses', '0.30',
                                '--no-fig4', '--sweep-duration', '3', '--f-start', '4',
                                '--f-stop', '14', '--settle', '1', '--json', '-o', str(out),
                                '--timeout', '60', '--ros-args', '-r', f'__ns:={ns}',
                                '-p', 'use_sim_time:=true'])
    finally:
        plant.send_signal(signal.SIGINT)
        try:
            plant.wait(20)
        except subprocess.TimeoutExpired:
            plant.kill()
    assert status == 0, (tmp_path / 'plant.log').read_text()[-3000:]
    result = json.loads(capsys.readouterr().out)
    # the plant's couplings are Table 1's: 153 N m/rad, 1.12 N m s/rad
    assert abs(result['fit']['radial_stiffness'] / 153.0 - 1) < 0.02
    assert abs(result['fit']['radial_damping'] / 1.12 - 1) < 0.10
    model = FrogLegModel.from_params_file(CONFIG, identification=out)
    assert model.radial_stiffness == pytest.approx(result['radial_stiffness'])
    # the same timeline (move 220 -> 300 mm, rest, sweep, move back) played in-process on the
    # simulated robot: the plant node executed the same samples with the same integrator
    desc = FrogLegModel.from_params_file(CONFIG).description
    settings = SweepSettings(duration=3.0, f_start=4.0, f_stop=14.0, settle=1.0)
    segments = timeline(FrogLegModel(desc), [0.30], settings, start_r=0.22, return_to=0.22)
    (y,) = simulate_timeline(SimulatedRobot(PlantParameters(description=desc), r=0.22),
                             segments)
    m = FrogLegModel(desc)
    pose = analyse_sweep(m, 0.30, segments[1].dphi, y,
                         float(m.radial_jacobian(m.half_angle(0.30))), settings)
    assert result['fit']['radial_stiffness'] == pytest.approx(pose.fit_stiffness, rel=1e-6)
    assert result['fit']['radial_damping'] == pytest.approx(pose.fit_damping, rel=1e-6)
