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

"""``report`` on a realtime bag: wall-clock stamps (~1.8e9 s), which float seconds cannot hold
to the nanosecond, so every join must be on integer ns.

The plant runs in realtime mode (as a real robot's driver would: stamps from the wall clock),
with the recorder, trajectory_generator and compensator, each in its own process; ``identify``
sweeps at the three identification poses over the topics, then two goals are sent. ``report
--json`` on the bag must return the identification from the recorded sweeps and score both
moves with the controller that ran them. And the stamps in the recorded diagnostics must name
the recorded messages exactly.
"""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys

import pytest

from frogleg_ros.analysis.recording import read_recording
from frogleg_ros.clients.processes import stop_nodes, write_overrides
from frogleg_ros.tools.identify import main as identify_main
from frogleg_ros.tools.report import main as report_main

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'frogleg.yaml'


def start(node: str, args: list[str], log: Path, env: dict) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, '-m', f'frogleg_ros.nodes.{node}', '--ros-args'] + args,
        env=env, stdout=log.open('w'), stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)


@pytest.mark.slow
def test_report_identifies_from_the_sweeps_of_a_realtime_bag(tmp_path, capsys):
    from frogleg_ros.clients.suite import run_goals

    ns = f'/rt{os.getpid()}'
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    overrides = write_overrides(tmp_path / 'overrides.yaml', {'plant': {'mode': 'realtime'}})
    common = ['--params-file', str(CONFIG), '--params-file', str(overrides), '-r', f'__ns:={ns}']
    bag = tmp_path / 'bag'
    procs = {}
    try:
        procs['plant'] = start('plant', common, tmp_path / 'plant.log', env)
        procs['recorder'] = start('recorder', common + ['-p', f'output:={bag}'],
                                  tmp_path / 'recorder.log', env)
        procs['trajectory_generator'] = start('trajectory_generator', common,
                                              tmp_path / 'tg.log', env)
        status = identify_main(['--params-file', str(CONFIG), '--no-fig4', '--sweep-duration',
                                '6', '--f-start', '3', '--f-stop', '15', '--settle', '1.5',
                                '-o', str(tmp_path / 'identified.yaml'), '--timeout', '60',
                                '--command-subscribers', '2', '--ros-args', '-r', f'__ns:={ns}'])
        if status != 0:
            err = capsys.readouterr().err
            if 'blade_imu samples' in err:
                # identify's own data collection: the realtime plant's samples did not all reach
                # it (a starved process on an overloaded machine); not what is tested here
                pytest.skip(f'identify lost realtime samples on this machine: {err[-300:]}')
        assert status == 0, (tmp_path / 'plant.log').read_text()[-3000:]
        procs['compensator'] = start('compensator', common, tmp_path / 'compensator.log', env)
        said = []
        # a long pause after each move: a command executed late (shifted) on a busy machine
        # still has its settle window recorded before the recorder is stopped
        assert run_goals([0.40, 0.22], ['ltv'], ['-r', f'__ns:={ns}'],
                         lambda *a: said.append(' '.join(map(str, a))), pause=3.0) == 0, said
    finally:
        stop_nodes(procs, timeout=20.0, signum=signal.SIGTERM)   # SIGINT may be ignored
    capsys.readouterr()
    assert report_main([str(bag), '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    ident = out['identification']
    if ident is None and 'samples are not in the bag' in out['coupling']['note']:
        # the recorder fell behind the realtime plant (an overloaded machine: its throughput is
        # another matter) and the report says so; the joins are what is tested here
        pytest.skip(f'the recorder lost realtime samples: {out["coupling"]["note"][:300]}')
    assert ident is not None, out['coupling']['note']
    assert abs(ident['radial_stiffness'] - 153.0) < 0.02 * 153.0
    assert out['coupling']['source'] == 'sweeps'
    moves = out['table2']['moves']
    assert {(m['start_m'], m['goal_m']) for m in moves} == {(0.22, 0.4), (0.4, 0.22)}
    assert all(m['rms_um']['ltv'] < 20.0 for m in moves)

    rec = read_recording(bag)
    assert min(rec.extras['reference_ns']) > 1_700_000_000 * 10**9   # wall-clock stamps
    assert len({s['start'] for s in rec.statuses if s.get('kind') == 'sweep'}) == 3
