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

"""The suite's nodes as processes (``python -m frogleg_ros.nodes.<name>``): started with their
ROS arguments and a log file each, given per-node parameters by a params file, and stopped.
"""

from __future__ import annotations

from pathlib import Path
import signal
import subprocess
import sys
import time

__all__ = ['start_node', 'stop_nodes', 'write_overrides']


def start_node(name: str, ros_args: list[str], logs: Path, env: dict) -> subprocess.Popen:
    """Start node ``name`` with ``--ros-args`` ``ros_args``, its output in ``logs/<name>.log``."""
    log = open(logs / f'{name}.log', 'w')
    return subprocess.Popen([sys.executable, '-m', f'frogleg_ros.nodes.{name}', '--ros-args']
                            + ros_args, stdout=log, stderr=subprocess.STDOUT, env=env,
                            stdin=subprocess.DEVNULL)


def write_overrides(path: Path, sections: dict[str, dict]) -> Path:
    """A params file of node sections (``/**/<node>``) to pass after the main one.

    In ROS 2 a node-specific section of a params file takes precedence over a plain ``-p``
    (which applies to every node), so values that ``config/frogleg.yaml`` sets for a node are
    overridden by a later params file with the same keys.
    """
    import yaml
    doc = {f'/**/{node}': {'ros__parameters': values} for node, values in sections.items()}
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def stop_nodes(procs: dict[str, subprocess.Popen], timeout: float = 15.0,
               signum: int = signal.SIGINT) -> None:
    """``signum`` to every process still running, SIGKILL to those not gone after ``timeout``
    [s].

    :param signum: SIGINT, as Ctrl-C stops a node; SIGTERM for nodes that a program run in the
        background of a non-interactive shell started (they inherit its ignored SIGINT).
    """
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signum)
    deadline = time.monotonic() + timeout
    for name, p in procs.items():
        try:
            p.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
