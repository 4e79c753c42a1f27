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

"""The example bag shipped in bags/example: a real run of the node suite (run_suite, LTV FBS
and uncompensated, 220 -> 580 mm) that the checker, report and replay all take."""

import json
from pathlib import Path
import time

from bag_checks import check_bag
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from frogleg_ros.bag import BagReader
from frogleg_ros.nodes.recorder import Recorder
from frogleg_ros.nodes.replay import Replay
from frogleg_ros.tools.report import main as report_main

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / 'bags' / 'example'


def test_example_bag_passes_the_independent_checker():
    checked = check_bag(EXAMPLE)
    assert {name: topic.message_count for name, topic in checked.topics.items()} == {
        name: topic.message_count for name, topic in BagReader(EXAMPLE).topics.items()}
    assert checked.topics['/goal'].message_count == 3


def test_report_reads_table_2_from_the_example_bag(capsys):
    assert report_main([str(EXAMPLE), '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    (move,) = [m for m in out['table2']['moves'] if (m['start_m'], m['goal_m']) == (0.22, 0.58)]
    assert move['rms_um']['ltv'] < 5.0 < 100.0 < move['rms_um']['none']


def test_replay_of_the_example_bag_is_recorded_again_message_for_message(tmp_path):
    topics = ['/goal', '/reference', '/command']
    original = BagReader(EXAMPLE)
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        recorder = Recorder(context=ctx, parameter_overrides=[
            Parameter('topics', value=topics), Parameter('output', value=str(tmp_path / 'b'))])
        replay = Replay(context=ctx, parameter_overrides=[
            Parameter('bag', value=str(EXAMPLE)), Parameter('rate', value=50.0),
            Parameter('topics', value=topics), Parameter('wait_for_subscribers', value=True)])
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(recorder)
        ex.add_node(replay)
        expected = sum(original.topics[t].message_count for t in topics)
        deadline = time.monotonic() + 60
        while not (replay.finished.done() and sum(recorder.counts.values()) >= expected):
            assert time.monotonic() < deadline, 'replay did not finish'
            ex.spin_once(timeout_sec=0.05)
        recorder.destroy_node()
        replay.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    again = BagReader(tmp_path / 'b')
    for t in topics:
        assert [m[3] for m in again.messages([t])] == [m[3] for m in original.messages([t])]


def test_fig5_curves_from_the_example_bag_carry_the_accelerometer():
    from frogleg_ros.core.model import FrogLegModel
    from frogleg_ros.analysis.bag_report import score
    from frogleg_ros.analysis.recording import read_recording
    result = score(read_recording(EXAMPLE), FrogLegModel())
    cell = result.results[(0.22, 0.58)]
    # the blade decelerates at up to ~3 m/s^2 (Eq. 11), so the accelerometer must show it
    assert max(abs(cell[k].accel).max() for k in ('ltv', 'none')) > 2.0
    assert abs(cell['ltv'].error).max() < 1e-3


def test_recorded_trajectories_read_from_the_cdr_equal_rclpys(monkeypatch):
    """read_recording reads references and commands with frogleg_ros.core.wire; where that reader
    refuses an encoding, rclpy's deserializer reads them, to the same arrays."""
    import numpy as np

    from frogleg_ros.analysis import recording
    from frogleg_ros.core.wire import CdrError
    direct = recording.read_recording(EXAMPLE)
    calls = []

    def refuse(data):
        calls.append(len(data))
        raise CdrError('an encoding this reader does not take')

    monkeypatch.setattr(recording, 'read_joint_trajectory', refuse)
    through_rclpy = recording.read_recording(EXAMPLE)
    topics = BagReader(EXAMPLE).topics
    assert len(calls) == (topics['/reference'].message_count
                          + topics['/command'].message_count) == 6
    assert direct.extras['reference_ns'].tolist() == through_rclpy.extras['reference_ns'].tolist()
    pairs = list(zip(direct.references, through_rclpy.references, strict=True))
    pairs += [(direct.extras['commands'][k], through_rclpy.extras['commands'][k])
              for k in direct.extras['commands']]
    assert direct.extras['commands'].keys() == through_rclpy.extras['commands'].keys()
    for a, b in pairs:
        assert a.start == b.start and a.frame_id == b.frame_id
        for name in ('t', 'p', 'v', 'a'):
            x, y = getattr(a.points, name), getattr(b.points, name)
            assert (x is None) == (y is None) and (x is None or np.array_equal(x, y)), name


def test_recorded_moves_report_settle_time_and_delay():
    from frogleg_ros.analysis.bag_report import score
    from frogleg_ros.analysis.recording import read_recording
    from frogleg_ros.analysis.settling import SETTLE_BAND
    from frogleg_ros.core.model import FrogLegModel
    result = score(read_recording(EXAMPLE), FrogLegModel())
    cell = result.results[(0.22, 0.58)]
    assert cell['ltv'].delay == 0.0 and cell['none'].delay == 0.0
    ltv, none = cell['ltv'].settle, cell['none'].settle
    # LTV FBS is settled when the move ends (measured 0.0 s); the uncompensated arm rings at
    # its radial mode for 0.469 s more (measured 0.469333 s): the bag is fixed data,
    # so within one 1 ms sample
    assert ltv == 0.0
    assert none == pytest.approx(0.4693, abs=1e-3)
    err = cell['ltv'].error[cell['ltv'].t >= cell['ltv'].motion_end + ltv]
    assert abs(err).max() <= SETTLE_BAND
    assert 'settle_s' in result.as_dict()['moves'][0]
