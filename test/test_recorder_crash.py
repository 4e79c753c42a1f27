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

"""``kill -9`` of a recorder process that splits its bag, then ``recover``.

The recorder runs as a process (``python -m frogleg_ros.nodes.recorder``) with a short
``max_bag_duration``; the test publishes numbered messages, waits (bounded) until every one is
on disk, kills the recorder with SIGKILL, and checks that the closed files open as they are,
that the bag is refused with the ``recover`` command, and that after ``recover`` an independent
reader (rosbags) reads every message in order. How much a crash loses at 4 x 1 kHz is measured
by ``benchmarks/bench_recorder_crash.py``, not here (no timing in tests).
"""

from __future__ import annotations

import os
from pathlib import Path
import signal
import subprocess
import sys

import pytest
import rclpy
from rclpy.qos import QoSProfile
from ros_testing import ros_graph, spin_until
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import get_typestore, Stores
from std_msgs.msg import String
import yaml

from frogleg_ros.bag import BagError, BagReader
from frogleg_ros.bag.recovery import recover_bag

REPO_ROOT = Path(__file__).resolve().parent.parent
TIMEOUT = 30.0   # s, bound of every wait; each ends as soon as its condition holds
N_MESSAGES = 300


def listed_files(bag: Path) -> list[str]:
    meta = bag / 'metadata.yaml'
    if not meta.is_file():
        return []
    return yaml.safe_load(meta.read_text())['rosbag2_bagfile_information'][
        'relative_file_paths']


def on_disk(bag: Path) -> int:
    """Messages readable from the bag as it is on disk now (finished files and salvage)."""
    try:
        return BagReader(bag, recover=True).message_count
    except BagError:
        return 0


def test_sigkill_of_a_splitting_recorder_leaves_a_bag_that_recover_finishes(tmp_path):
    output = tmp_path / 'bag'
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO_ROOT), env.get('PYTHONPATH')) if p)
    process = subprocess.Popen(
        [sys.executable, '-m', 'frogleg_ros.nodes.recorder', '--ros-args',
         '-p', f'output:={output}', '-p', 'topics:=[chatter]', '-p', 'flush_period:=0.05',
         '-p', 'max_bag_duration:=0.2'],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        with ros_graph() as (context, executor):
            node = rclpy.create_node('chatter', context=context)
            executor.add_node(node)
            publisher = node.create_publisher(String, 'chatter', QoSProfile(depth=1000))
            spin_until(executor, lambda: publisher.get_subscription_count() == 1,
                       'the recorder process to subscribe', TIMEOUT)
            sent = 0

            def publish_some() -> bool:
                # a few messages per spin, so that they span several 0.2 s files
                nonlocal sent
                for _ in range(3):
                    if sent < N_MESSAGES:
                        publisher.publish(String(data=f'hello {sent}'))
                        sent += 1
                return sent == N_MESSAGES and len(listed_files(output)) >= 2

            spin_until(executor, publish_some, 'two closed files', TIMEOUT)
            spin_until(executor, lambda: on_disk(output) == N_MESSAGES,
                       f'all {N_MESSAGES} messages on disk', TIMEOUT)
        process.send_signal(signal.SIGKILL)
        process.communicate(timeout=TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == -signal.SIGKILL

    closed = listed_files(output)
    mcaps = sorted(p.name for p in output.glob('*.mcap'))
    assert len(mcaps) == len(closed) + 1   # only the file being written is not listed
    store = get_typestore(Stores.ROS2_JAZZY)
    with RosbagsReader(output) as reader:   # the closed files open as they are
        early = [store.deserialize_cdr(raw, c.msgtype).data for c, _, raw in reader.messages()]
    assert early == [f'hello {i}' for i in range(len(early))] and early
    with pytest.raises(BagError, match='ros2 run frogleg_ros recover'):
        BagReader(output)

    result = recover_bag(output)
    assert sum(result.kept_by_topic().values()) == N_MESSAGES
    assert result.dropped_by_topic() == {}
    assert [f.was_finished for f in result.files] == [True] * len(closed) + [False]
    with RosbagsReader(output) as reader:
        assert reader.message_count == N_MESSAGES
        assert [store.deserialize_cdr(raw, c.msgtype).data
                for c, _, raw in reader.messages()] == [f'hello {i}' for i in range(N_MESSAGES)]
