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

"""Tests for frogleg_ros.ros.node.run: short messages for configuration errors only."""

import pytest
import rclpy
from rclpy.node import Node

from frogleg_ros.robot_description import ConfigError
from frogleg_ros.ros.node import run


class _BuggyCallback(Node):
    def __init__(self) -> None:
        super().__init__('buggy')
        self.create_timer(0.0, self._tick)

    def _tick(self) -> None:
        raise ValueError('a bug in a callback')


def test_a_construction_error_exits_with_one_line_that_names_the_node():
    def factory():
        raise ConfigError('robot.forearm_length = 3 m is outside [0.1, 1] m')

    with pytest.raises(SystemExit) as exc:
        run(factory, args=[], name='demo')
    assert exc.value.code == 'demo: robot.forearm_length = 3 m is outside [0.1, 1] m'
    assert not rclpy.ok()


def test_a_bug_in_a_callback_keeps_its_traceback():
    with pytest.raises(ValueError, match='a bug in a callback') as exc:
        run(_BuggyCallback, args=[])
    assert exc.traceback[-1].name == '_tick'
    assert not rclpy.ok()


def test_a_node_error_while_spinning_is_one_line():
    class _Full(OSError):
        pass

    def spin(node):
        raise _Full('disk full; free space or set output to another disk')

    with pytest.raises(SystemExit) as exc:
        run(_BuggyCallback, args=[], spin=spin, errors=(_Full,))
    assert exc.value.code == 'buggy: disk full; free space or set output to another disk'
