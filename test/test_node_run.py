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

import os
import signal
import time

import pytest
import rclpy
from rclpy.node import Node

from frogleg_ros.core.robot_description import ConfigError
from frogleg_ros.ros.node import _asks_for_help, run, usage


class _BuggyCallback(Node):
    def __init__(self) -> None:
        super().__init__('buggy')
        self.create_timer(0.0, self._tick)

    def _tick(self) -> None:
        raise ValueError('a bug in a callback')


@pytest.mark.parametrize('args', [['--help'], ['-h'], ['-h', '--ros-args', '-p', 'x:=1']])
def test_help_prints_the_usage_and_what_the_node_does_without_starting_it(args, capsys):
    def factory():
        raise AssertionError('--help must not build the node')

    run(factory, args=args, name='demo')
    out = capsys.readouterr().out
    assert out.startswith('usage: demo [--ros-args [--params-file FILE] [-p NAME:=VALUE] ')
    # the first paragraph of the module's docstring, and where the rest is
    assert 'Tests for frogleg_ros.ros.node.run' in out and 'doc/interfaces.md' in out
    assert not rclpy.ok()


def test_help_after_ros_args_is_not_the_nodes(capsys):
    assert not _asks_for_help(['--ros-args', '-p', 'x:=1', '--help'])
    assert _asks_for_help(['--help', '--ros-args'])
    assert usage(Node, 'plant').startswith('usage: plant [--ros-args')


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


def test_an_executor_error_after_a_signal_shut_the_context_down_is_a_clean_exit():
    # SIGTERM in the middle of the executor's work: rclpy's handler shuts the context down
    # and the executor raises RCLError ("the given context is not valid") instead of
    # ExternalShutdownException (seen in the recorder process: exit 1 after closing its bag).
    destroyed = []

    class _Node(Node):
        def __init__(self) -> None:
            super().__init__('interrupted')

        def destroy_node(self) -> None:
            destroyed.append(True)
            super().destroy_node()

    def spin(node):
        rclpy.shutdown()
        raise RuntimeError('failed to initialize wait set: the given context is not valid')

    run(_Node, args=[], spin=spin)
    assert destroyed == [True]
    assert not rclpy.ok()


def test_an_executor_error_while_the_context_is_up_keeps_its_traceback():
    def spin(node):
        raise RuntimeError('a real executor failure')

    with pytest.raises(RuntimeError, match='a real executor failure'):
        run(_BuggyCallback, args=[], spin=spin)
    assert not rclpy.ok()


def test_a_first_sigint_shuts_down_without_interrupting_the_running_callback():
    # Python's default SIGINT handler raised KeyboardInterrupt wherever the code was: inside a
    # bag write it left MCAP statistics one message ahead of the data (seen in the e2e test).
    finished = []

    def spin(node):
        os.kill(os.getpid(), signal.SIGINT)
        deadline = time.monotonic() + 0.3     # Python runs signal handlers between bytecodes
        while time.monotonic() < deadline:
            sum(range(100))
        finished.append(rclpy.ok())

    run(_BuggyCallback, args=[], spin=spin)
    assert finished == [False]              # the loop ran to its end; the context was shut down
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_second_sigint_interrupts_a_node_stuck_in_a_callback():
    finished = []

    def spin(node):
        os.kill(os.getpid(), signal.SIGINT)
        sum(range(100))                     # the first one handled (signals pending coalesce)
        os.kill(os.getpid(), signal.SIGINT)
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            sum(range(100))
        finished.append(True)

    run(_BuggyCallback, args=[], spin=spin)  # interrupted, then the usual clean exit
    assert finished == []
    assert not rclpy.ok()


def test_an_error_that_is_not_the_executor_s_keeps_its_traceback_after_a_signal():
    def spin(node):
        rclpy.shutdown()
        raise ValueError('a bug that happened to follow a signal')

    with pytest.raises(ValueError, match='a bug that happened to follow a signal'):
        run(_BuggyCallback, args=[], spin=spin)


class _Busy(Node):
    """A node whose timer callback runs most of the time (as the recorder's drain at 4 kHz):
    each tick busy-waits 20 ms and records whether the context was still up at its end."""

    def __init__(self) -> None:
        super().__init__('busy')
        self.ticks: list[bool] = []
        self.destroyed_with_context_up: list[bool] = []
        self.create_timer(0.001, self._tick)

    def _tick(self) -> None:
        if len(self.ticks) == 3:
            os.kill(os.getpid(), self.signal_to_send)
        deadline = time.monotonic() + 0.02
        while time.monotonic() < deadline:
            sum(range(100))
        self.ticks.append(rclpy.ok(context=self.context))

    def destroy_node(self) -> None:
        # a recorder closes its bag here: the context must still be up
        self.destroyed_with_context_up.append(rclpy.ok(context=self.context))
        super().destroy_node()


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_a_graceful_node_stops_on_a_signal_between_callbacks_and_is_destroyed_before_shutdown(
        signum):
    # rclpy's own handler shut the context down from the signal, under the running callback:
    # the recorder then died with SIGSEGV in rcl_guard_condition_get_options (2 of 4 stops)
    nodes = []

    def factory():
        node = _Busy()
        node.signal_to_send = signum
        nodes.append(node)
        return node

    term = signal.getsignal(signal.SIGTERM)
    run(factory, args=[], graceful=True)
    node = nodes[0]
    assert node.ticks and all(node.ticks)     # no callback saw the context shut down
    assert 4 <= len(node.ticks) <= 5          # the loop stopped after the running callback
    assert node.destroyed_with_context_up == [True]
    assert not rclpy.ok()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert signal.getsignal(signal.SIGTERM) is term
