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

"""Subscriptions no executor runs (frogleg_ros.ros.polled): their queue is taken, raw, in
order, by whoever calls take_raw (the recorder's drain); the wait-set executor never calls
their callback."""

from __future__ import annotations

import rclpy
from rclpy.qos import QoSProfile
from ros_testing import graph_namespace
from sensor_msgs.msg import JointState

from frogleg_ros.core.wire import read_joint_state
from frogleg_ros.ros.polled import NotByExecutor, take_raw

TIMEOUT = 10.0


def test_a_polled_subscription_is_taken_in_order_and_never_called_back():
    with graph_namespace(TIMEOUT) as graph:
        node = graph.add(rclpy.create_node('polled', context=graph.ctx))
        called = []
        sub = node.create_subscription(JointState, 'js', called.append, QoSProfile(depth=50),
                                       raw=True, callback_group=NotByExecutor())
        pub = node.create_publisher(JointState, 'js', QoSProfile(depth=50))
        graph.spin_until(lambda: pub.get_subscription_count() == 1, 'the match')
        for k in range(30):
            msg = JointState(name=['motor_1'], position=[float(k)])
            pub.publish(msg)
        taken = []
        graph.spin_until(lambda: taken.extend(take_raw(sub, JointState, 7)) or len(taken) >= 30,
                         'the 30 messages')
        assert not called                   # the executor spun all along
        assert [read_joint_state(data).position[0] for data, _ in taken] == list(range(30))
        assert all(info['received_timestamp'] > 0 for _, info in taken)
        assert take_raw(sub, JointState, 7) == []
