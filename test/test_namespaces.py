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

"""Two namespaced suites (/robot1, /robot2) in one domain at once, without cross-talk.

Each namespace has its own trajectory_generator, compensator and plant (real-time mode), all
spun in-process by one executor. Each robot gets a different goal; each must move to its own
goal and see only its own references and commands.
"""

import time

from geometry_msgs.msg import PoseStamped
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.nodes.compensator import Compensator
from frogleg_ros.nodes.plant.node import Plant
from frogleg_ros.nodes.trajectory_generator import TrajectoryGenerator


def test_two_namespaced_suites_in_one_domain_do_not_hear_each_other():
    ctx = Context()
    rclpy.init(context=ctx)
    nodes = []
    try:
        for ns in ('/robot1', '/robot2'):
            nodes += [TrajectoryGenerator(namespace=ns, context=ctx),
                      Compensator(namespace=ns, context=ctx),
                      Plant(namespace=ns, context=ctx)]
        probe = rclpy.create_node('probe', context=ctx)
        nodes.append(probe)
        seen = {ns: {'reference': [], 'command': [], 'r': []} for ns in ('/robot1', '/robot2')}
        pubs = {}
        for ns in seen:
            for topic in ('reference', 'command'):
                probe.create_subscription(
                    JointTrajectory, f'{ns}/{topic}',
                    lambda m, ns=ns, topic=topic: seen[ns][topic].append(m), 10)
            probe.create_subscription(
                PoseStamped, f'{ns}/blade_pose',
                lambda m, ns=ns: seen[ns]['r'].append(np.hypot(m.pose.position.x,
                                                               m.pose.position.y)), 1000)
            pubs[ns] = probe.create_publisher(PoseStamped, f'{ns}/goal', 10)
        ex = SingleThreadedExecutor(context=ctx)
        for n in nodes:
            ex.add_node(n)

        def spin_until(cond, what, timeout=20.0):
            deadline = time.monotonic() + timeout
            while not cond():
                assert time.monotonic() < deadline, f'timed out waiting for {what}'
                ex.spin_once(timeout_sec=0.01)

        spin_until(lambda: all(probe.count_subscribers(f'{ns}/goal') == 1 for ns in pubs)
                   and all(seen[ns]['r'] for ns in seen), 'both suites')
        goals = {'/robot1': 0.30, '/robot2': 0.50}
        for ns, r in goals.items():
            msg = PoseStamped()
            msg.header.frame_id = 'frogleg_base'
            msg.pose.position.x = r
            msg.pose.orientation.w = 1.0
            pubs[ns].publish(msg)
        spin_until(lambda: all(len(seen[ns]['command']) == 1 for ns in seen), 'commands')
        # each move lasts about 2 s with its start delay and settle tail: let both finish
        t_end = time.monotonic() + 2.5
        spin_until(lambda: time.monotonic() > t_end and all(
            abs(seen[ns]['r'][-1] - r) < 50e-6 for ns, r in goals.items()), 'the moves', 15.0)
        for ns, r in goals.items():
            assert len(seen[ns]['reference']) == 1 and len(seen[ns]['command']) == 1
            ref = seen[ns]['reference'][0]
            assert abs(ref.points[-1].positions[0] - r) < 1e-12
            np.testing.assert_allclose(seen[ns]['r'][-1], r, atol=50e-6)
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown(context=ctx)
