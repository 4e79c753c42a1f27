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


"""The nodes' realtime scheduling (frogleg_ros.ros.priority, ``executor_priority``): the thread
that spins a node in its own process runs at SCHED_FIFO ``executor_priority`` (below the plant's
sampling thread), or the node says why not and how to allow it."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys
import threading
import time

import pytest
from rclpy.parameter import Parameter
from ros_testing import ros_graph

from frogleg_ros.nodes.compensator import Compensator
from frogleg_ros.nodes.plant.node import Plant
from frogleg_ros.ros.parameters import DEFAULT_EXECUTOR_PRIORITY, DEFAULT_REALTIME_PRIORITY
from frogleg_ros.ros.priority import (normal_priority, plant_executor_priority, raise_thread,
                                      realtime_refusal)
from frogleg_ros.ros.sampling import raise_executor

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'frogleg.yaml'


def _fifo_allowed(priority: int) -> bool:
    """Whether this process may put a thread at SCHED_FIFO ``priority``."""
    return _in_thread(lambda: raise_thread(priority))[0] is None


def _in_thread(call):
    """(call's result, the thread's (policy, priority) after it), in a thread of its own."""
    out = []

    def run():
        result = call()
        out.extend([result, (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)])

    thread = threading.Thread(target=run)
    thread.start()
    thread.join()
    return out


def test_a_plants_executor_runs_below_its_sampling_thread_in_realtime_mode_only():
    assert 0 < DEFAULT_EXECUTOR_PRIORITY < DEFAULT_REALTIME_PRIORITY
    cases = {(40, 50, True): 40, (49, 50, True): 49, (50, 50, True): 49, (99, 50, True): 49,
             (40, 7, True): 6, (40, 1, True): 0, (40, 0, True): 0, (0, 50, True): 0,
             (40, 50, False): 0, (60, 50, False): 0}
    for (executor, sampling, realtime), raised in cases.items():
        assert plant_executor_priority(executor, sampling, realtime) == raised, \
            (executor, sampling, realtime)


def test_a_refusal_names_the_thread_the_error_and_both_ways_out():
    why = realtime_refusal('the executor thread of compensator', 40,
                           PermissionError(1, 'Operation not permitted'), 'executor_priority',
                           'a replacement may come late')
    assert why.startswith('could not give the executor thread of compensator SCHED_FIFO '
                          'priority 40 ([Errno 1] Operation not permitted): a replacement may '
                          'come late while other processes load the CPUs')
    assert '"<user> - rtprio 99" to /etc/security/limits.conf' in why
    assert why.endswith('or set executor_priority:=0 to run at normal priority without this '
                        'warning')


def test_a_refused_request_returns_its_error(monkeypatch):
    refusal = PermissionError(1, 'Operation not permitted')

    def refuse(*args):
        raise refusal

    monkeypatch.setattr(os, 'sched_setscheduler', refuse)
    assert raise_thread(7) is refusal
    # an OS without it (os.sched_setscheduler is Linux's): an OSError that says so
    monkeypatch.delattr(os, 'sched_setscheduler')
    error = raise_thread(7)
    assert type(error) is OSError and 'sched_setscheduler' in str(error)


def _policy():
    return os.sched_getscheduler(0), os.sched_getparam(0).sched_priority


def test_long_work_runs_at_normal_priority_and_the_thread_gets_its_own_back():
    if not _fifo_allowed(7):
        pytest.skip('this process may not use SCHED_FIFO')

    def work():
        seen = []
        raise_thread(7)
        with normal_priority():
            seen.append(_policy())
        seen.append(_policy())
        try:
            with normal_priority():
                raise ValueError('a fit that fails')
        except ValueError:
            seen.append(_policy())
        return seen

    seen, _ = _in_thread(work)
    assert seen == [(os.SCHED_OTHER, 0), (os.SCHED_FIFO, 7), (os.SCHED_FIFO, 7)]


def test_normal_priority_leaves_a_normal_thread_alone(monkeypatch):
    def work():
        with normal_priority():
            return _policy()

    assert _in_thread(work)[0] == (os.SCHED_OTHER, 0)
    calls = []
    monkeypatch.setattr(os, 'sched_setscheduler', lambda *a: calls.append(a))
    _in_thread(work)
    assert calls == []    # nothing asked of the kernel


def test_priority_0_leaves_the_thread_alone():
    result, (policy, _) = _in_thread(lambda: raise_thread(0))
    assert result is None and policy == os.SCHED_OTHER


def test_a_thread_is_raised_to_its_priority_or_told_why_not():
    result, (policy, value) = _in_thread(lambda: raise_thread(7))
    if _fifo_allowed(7):
        assert result is None and (policy, value) == (os.SCHED_FIFO, 7)
    else:
        assert isinstance(result, OSError) and policy == os.SCHED_OTHER


def test_a_refused_executor_priority_is_a_warning_that_says_how_to_allow_it(monkeypatch, caplog):
    def refuse(*args):
        raise PermissionError(1, 'Operation not permitted')

    monkeypatch.setattr(os, 'sched_setscheduler', refuse)
    with ros_graph() as (context, _):
        node = Compensator(context=context)
        try:
            warning, (policy, _) = _in_thread(lambda: raise_executor(node, 40))
            assert raise_executor(node, 0) is None    # 0 asks for nothing
        finally:
            node.destroy_node()
    assert policy == os.SCHED_OTHER
    assert 'the executor thread of compensator' in warning
    assert 'Operation not permitted' in warning and 'limits.conf' in warning
    assert 'executor_priority:=0' in warning


def test_a_plant_node_takes_its_executor_priority_from_its_parameters():
    with ros_graph() as (context, _):
        cases = [('realtime', 50, 40, 40), ('realtime', 7, 40, 6), ('realtime', 0, 40, 0),
                 ('fast', 50, 40, 0)]
        for mode, sampling, executor, raised in cases:
            plant = Plant(context=context, parameter_overrides=[
                Parameter('mode', value=mode), Parameter('realtime_priority', value=sampling),
                Parameter('executor_priority', value=executor)])
            try:
                assert plant.executor_priority == raised, (mode, sampling, executor)
            finally:
                plant.destroy_node()


@pytest.mark.slow
@pytest.mark.parametrize('name', ['compensator', 'trajectory_generator', 'plant'])
def test_a_node_in_its_own_process_spins_at_its_executor_priority(name, tmp_path):
    """The executable's main thread (the one that spins; its id is the process id) at
    SCHED_FIFO executor_priority once it spins, or at normal priority with the warning."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    log = tmp_path / 'node.log'
    overrides = tmp_path / 'overrides.yaml'    # after the config (a -p would not win over it)
    overrides.write_text(f'/**/{name}:\n  ros__parameters:\n    executor_priority: 7\n')
    with open(log, 'w') as out:
        proc = subprocess.Popen(
            [sys.executable, '-m', f'frogleg_ros.nodes.{name}', '--ros-args', '--params-file',
             str(CONFIG), '--params-file', str(overrides), '-r', f'__ns:=/prio_{os.getpid()}'],
            env=env, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    try:
        allowed = _fifo_allowed(7)
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and proc.poll() is None:
            spinning = 'warning' in log.read_text().lower() or \
                os.sched_getscheduler(proc.pid) == os.SCHED_FIFO
            if spinning:
                break
            time.sleep(0.2)
        assert proc.poll() is None, log.read_text()
        policy, value = os.sched_getscheduler(proc.pid), os.sched_getparam(proc.pid).sched_priority
        others = {int(t): os.sched_getscheduler(int(t))
                  for t in os.listdir(f'/proc/{proc.pid}/task') if int(t) != proc.pid}
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    if allowed:
        assert (policy, value) == (os.SCHED_FIFO, 7), log.read_text()
    else:
        assert policy == os.SCHED_OTHER and 'executor_priority:=0' in log.read_text()
    # the middleware's threads, started before it spins, keep normal scheduling
    assert os.SCHED_OTHER in others.values(), others
