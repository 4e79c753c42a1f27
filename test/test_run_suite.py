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

"""The main job, ``run_suite``, short: two goals (220 -> 580 -> 220 mm) under LTV FBS and
without compensation, with the shipped identification file (no sweeps).

The nodes run in their own processes over DDS; the bag they record must pass the readers
that do not share frogleg_ros's code (mcap's and rosbags, test/bag_checks.py), and Table 2
read back from it must agree with the in-process experiment on the same moves: the same
controller, plant and integrator, so the residual vibration at the goal (Section 4.3) comes
out the same up to the plant's fast-mode pacing, which does not change the samples.
"""

import os
from pathlib import Path
import subprocess
import sys

from bag_checks import check_bag
import numpy as np
import pytest

from frogleg_ros.analysis.bag_report import score
from frogleg_ros.analysis.recording import read_recording, stamps_ns
from frogleg_ros.analysis.simulated_experiment import make_plant, run_experiment
from frogleg_ros.clients.suite import REST
from frogleg_ros.core.model import FrogLegModel

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'frogleg.yaml'
IDENTIFIED = ROOT / 'config' / 'identified.yaml'
MOVES = [(0.22, 0.58), (0.58, 0.22)]
CONTROLLERS = ('ltv', 'none')


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    """run_suite in a process of its own; returns (exit status, output, run directory)."""
    out = tmp_path_factory.mktemp('suite')
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    res = subprocess.run(
        [sys.executable, '-m', 'frogleg_ros.tools.run_suite', '--out', str(out),
         '--params-file', str(CONFIG), '--identification', str(IDENTIFIED),
         '--goals', '0.58,0.22', '--controllers', ','.join(CONTROLLERS),
         '--namespace', f'/suite{os.getpid()}'],
        env=env, capture_output=True, text=True, timeout=600, stdin=subprocess.DEVNULL)
    (run_dir,) = out.glob('run_*')
    return res, run_dir


def _messages(bag: Path, topic: str) -> list[bytes]:
    """The CDR bytes of every message of ``topic`` in the bag's MCAP files (mcap's reader)."""
    from mcap.reader import make_reader
    out = []
    for path in sorted(bag.glob('*.mcap')):
        with open(path, 'rb') as f:
            out += [message.data for _, channel, message in make_reader(f).iter_messages(
                topics=[topic])]
    return out


@pytest.mark.slow
def test_run_suite_records_a_bag_the_independent_readers_accept(run):
    res, run_dir = run
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    summary = check_bag(run_dir / 'bag')
    ns = f'/suite{os.getpid()}'
    # two goals per controller: two references and two commands under each controller. A
    # reference the plant said nothing of within 1 s is published again, the same message
    # with the same stamp (ros/delivery.py; seen on CI: the first reference to a compensator
    # that had just started); the bag records each copy, and the plant executes a stamp once
    assert summary.topics[f'{ns}/goal'].message_count == 2 * len(CONTROLLERS)
    copies = _messages(run_dir / 'bag', f'{ns}/reference')
    assert len(set(copies)) == 2 * len(CONTROLLERS)
    stamps = [data[4:12] for data in copies]       # header.stamp in the CDR bytes
    assert len(set(stamps)) == 2 * len(CONTROLLERS)   # a copy is the same message
    # both copies can reach the compensator (the first one late, once its reader matched:
    # seen in the same CI run); it commands the second from its cache, the same bytes
    commands = _messages(run_dir / 'bag', f'{ns}/command')
    assert len(set(commands)) == len({data[4:12] for data in commands}) == 2 * len(CONTROLLERS)
    # the plant's sensors at every 1 ms sample through the four 2.4 s moves at least (each
    # topic from when the recorder's subscription matched it)
    for topic in ('joint_states', 'blade_pose', 'blade_imu'):
        assert summary.topics[f'{ns}/{topic}'].message_count > 4 * 2400, topic
    assert 'Table 2' in res.stdout


@pytest.mark.slow
def test_run_suite_table_2_agrees_with_the_in_process_experiment(run):
    res, run_dir = run
    assert res.returncode == 0, res.stderr[-3000:]
    model = FrogLegModel.from_params_file(CONFIG, IDENTIFIED)
    recorded = score(read_recording(run_dir / 'bag'), model, moves=MOVES)
    expected = run_experiment(model, make_plant('default', model), MOVES, CONTROLLERS)
    assert recorded.moves == MOVES
    for move in MOVES:
        for key in CONTROLLERS:
            # measured: the cells agree to 3.5e-6 um (uncompensated) and 2e-8 um (LTV): the
            # same command samples and integrator; what differs is the bag's float64 x, y
            assert recorded.rms_um(move, key) == pytest.approx(expected.rms_um(move, key),
                                                               rel=0, abs=2e-5), (move, key)


@pytest.mark.slow
def test_run_suite_starts_each_move_rest_after_the_previous_one_reached_its_goal(run):
    """The goals are sent ahead, queued by the generator: each move starts at least REST after
    the previous reference reached its goal, so it starts at rest (the cells above agree
    with the in-process experiment, whose moves start at rest)."""
    res, run_dir = run
    assert res.returncode == 0, res.stderr[-3000:]
    rec = read_recording(run_dir / 'bag')
    # each reference once (a copy published again has the same stamp, test above)
    starts, first = np.unique(stamps_ns(rec, 'reference'), return_index=True)
    refs = [rec.references[i] for i in first]
    assert len(refs) == 2 * len(CONTROLLERS)
    for prev, ref, start, start_prev in zip(refs, refs[1:], starts[1:], starts):
        motion_end_ns = start_prev + round(prev.points.t[-2] * 1e9)
        # less only by how far the generator's simulated clock was behind the client's when
        # the goal arrived (a few fast-mode batches; 0.1 s leaves the cells unchanged)
        assert start - motion_end_ns >= round((REST - 0.1) * 1e9)


# ---------------------------------------------------------------------- before the sweeps
def test_the_wait_for_the_recorders_subscriptions_ends_once_it_has_them_or_names_the_missing():
    import threading

    import rclpy
    from rclpy.context import Context
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import Imu, JointState

    from frogleg_ros.clients.suite import wait_for_subscriptions

    ns = f'/wait{os.getpid()}'
    ctx = Context()
    rclpy.init(args=['--ros-args', '-r', f'__ns:={ns}'], context=ctx)
    try:
        recorder = rclpy.create_node('recorder', context=ctx)
        other = rclpy.create_node('trajectory_generator', context=ctx)
        other.create_subscription(Imu, 'blade_imu', lambda m: None, QoSProfile(depth=1))
        recorder.create_subscription(JointState, 'joint_states', lambda m: None, 1)
        # blade_imu subscribed by another node only: not the recorder's
        with pytest.raises(TimeoutError, match=f'{ns}/recorder has not subscribed to '
                           f'{ns}/blade_imu after 0.3 s'):
            wait_for_subscriptions('recorder', ['joint_states', 'blade_imu'],
                                   ['-r', f'__ns:={ns}'], 0.3)
        # the recorder subscribes it a moment later (it has discovered the publisher)
        later = threading.Timer(0.2, lambda: recorder.create_subscription(
            Imu, 'blade_imu', lambda m: None, 1))
        later.start()
        wait_for_subscriptions('recorder', ['joint_states', 'blade_imu'],
                               ['-r', f'__ns:={ns}'], 30.0)
        later.join()
        # another namespace's recorder is not this one's
        with pytest.raises(TimeoutError, match='/other/recorder has not subscribed'):
            wait_for_subscriptions('recorder', ['joint_states'], ['-r', '__ns:=/other'], 0.3)
    finally:
        rclpy.try_shutdown(context=ctx)
