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

"""End to end: the node suite in separate processes over DDS (loopback), as run_suite runs it.

plant (fast mode, /clock), recorder, trajectory_generator and compensator each in a process
under a namespace of this test's own; the test sends goals, waits for the moves to end on the
simulated clock, stops everything with SIGINT, checks the bag with the independent checker
(bag_checks) and reads Table 2 back from it with the report tool.
"""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from bag_checks import check_bag
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.clients.processes import write_overrides
from frogleg_ros.clients.suite import probe_discovery
from frogleg_ros.core.diagnostics import COMMAND_STAMP, parse_stamp, stamp_ns
from frogleg_ros.core.messages import REFERENCE_JOINTS, to_seconds, trajectory_to_arrays
from frogleg_ros.tools.report import main as report_main

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'frogleg.yaml'


def _start(name, ns, extra, logs, overrides):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    log = open(logs / f'{name}.log', 'w')
    return subprocess.Popen([sys.executable, '-m', f'frogleg_ros.nodes.{name}', '--ros-args',
                             '--params-file', str(CONFIG), '--params-file', str(overrides),
                             '-r', f'__ns:={ns}'] + extra,
                            env=env, stdout=log, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL)


@pytest.mark.slow
def test_goals_through_the_node_processes_are_recorded_and_reported(tmp_path, capsys):
    ns = f'/e2e{os.getpid()}'
    bag = tmp_path / 'bag'
    sim = ['-p', 'use_sim_time:=true']
    # node sections of the params file beat a plain -p: override them with a second file
    ov = write_overrides(tmp_path / 'overrides.yaml',
                         {'plant': {'mode': 'fast', 'real_time_factor': 2.0}})
    procs = {
        'plant': _start('plant', ns, [], tmp_path, ov),
        'recorder': _start('recorder', ns, sim + ['-p', f'output:={bag}'], tmp_path, ov),
        'trajectory_generator': _start('trajectory_generator', ns, sim, tmp_path, ov),
        'compensator': _start('compensator', ns, sim, tmp_path, ov),
    }
    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node('e2e', namespace=ns, context=ctx,
                             parameter_overrides=[Parameter('use_sim_time', value=True)])
    refs, cmds, now, taken, errors = [], [], [], set(), []

    def on_diagnostics(msg):
        for st in msg.status:
            if st.level == DiagnosticStatus.ERROR:
                errors.append(st.message)
            taken.update(parse_stamp(kv.value) for kv in st.values if kv.key == COMMAND_STAMP)

    subs = [
        node.create_subscription(JointTrajectory, 'reference',
                                 lambda m: refs.append(trajectory_to_arrays(m, REFERENCE_JOINTS)),
                                 10),
        node.create_subscription(JointTrajectory, 'command', lambda m: cmds.append(m), 10),
        node.create_subscription(JointState, 'joint_states',
                                 lambda m: now.append(to_seconds(m.header.stamp)), 100),
        node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 100)]
    goal_pub = node.create_publisher(PoseStamped, 'goal', 10)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)

    def spin_until(cond, what, timeout=60.0):
        deadline = time.monotonic() + timeout
        while not cond():
            assert not errors, errors
            dead = [n for n, p in procs.items() if p.poll() is not None]
            assert not dead, f'{dead} exited: ' + ''.join(
                (tmp_path / f'{n}.log').read_text()[-2000:] for n in dead)
            assert time.monotonic() < deadline, (f'timed out waiting for {what} (references '
                                                 f'{len(refs)}, commands {len(cmds)}, '
                                                 f'joint_states {len(now)})')
            ex.spin_once(timeout_sec=0.05)

    try:
        # every node up, in the graph: goal (generator + recorder), reference (compensator +
        # recorder + this test), command (plant + recorder + this test), sensors (recorder);
        # matched with this node: its goal writer (generator + recorder), the reference,
        # command, joint_states writers and the three nodes' /diagnostics writers. No fixed
        # wait: each command is also confirmed by the plant's status below (a command lost
        # between two other processes fails the test, it is not hoped away).
        spin_until(lambda: now and node.count_subscribers('goal') >= 2
                   and node.count_subscribers('reference') >= 3
                   and node.count_subscribers('command') >= 3
                   and node.count_subscribers('blade_pose') >= 1
                   and node.count_subscribers('blade_imu') >= 1
                   and goal_pub.get_subscription_count() >= 2
                   and all(s.get_publisher_count() >= 1 for s in subs[:3])
                   and subs[3].get_publisher_count() >= 3, 'the nodes to come up', 120)
        # and each node has found the others, not only this one (clients/suite.py)
        probe_discovery(['-r', f'__ns:={ns}'], lambda: ex.spin_once(timeout_sec=0.05), 60.0)
        for r in (0.58, 0.40):
            msg = PoseStamped()
            msg.header.frame_id = 'frogleg_base'
            msg.pose.position.x = r
            msg.pose.orientation.w = 1.0
            n = len(refs)
            goal_pub.publish(msg)
            spin_until(lambda: len(refs) > n and len(cmds) > n, f'reference+command for {r}')
            stamp = stamp_ns(cmds[-1].header.stamp)
            spin_until(lambda: stamp in taken, f'the plant to report the command for {r}')
            end = refs[-1].start + refs[-1].points.t[-1] + 0.3
            spin_until(lambda: now[-1] >= end, f'the move to {r} to end')
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        for p in procs.values():
            p.send_signal(signal.SIGINT)
        for p in procs.values():
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()
    assert procs['recorder'].returncode == 0, (tmp_path / 'recorder.log').read_text()
    assert len(refs) == 2 and len(cmds) == 2
    check_bag(bag)
    capsys.readouterr()
    assert report_main([str(bag), '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    rms = {(m['start_m'], m['goal_m']): m['rms_um']['ltv'] for m in out['table2']['moves']}
    assert set(rms) == {(0.22, 0.58), (0.58, 0.40)}
    assert all(v < 5.0 for v in rms.values()), rms
