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

"""In-process ROS graphs for the node tests: a fresh context and executor per test, bounded
spinning, and teardown of every node (doc/testing.md)."""

from contextlib import contextmanager
import time
from types import SimpleNamespace
from typing import Callable, Iterator

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

__all__ = ['ros_graph', 'spin_until', 'graph_namespace']


@contextmanager
def ros_graph() -> Iterator[tuple[Context, SingleThreadedExecutor]]:
    """A fresh context and executor; every node added to the executor is destroyed after."""
    context = Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    try:
        yield context, executor
    finally:
        for node in executor.get_nodes():
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)


def spin_until(executor: SingleThreadedExecutor, condition: Callable[[], bool], what: str,
               timeout: float, period: float = 0.01) -> None:
    """Serve callbacks until ``condition()`` holds; fail after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f'timed out after {timeout} s waiting for {what}'
        executor.spin_once(timeout_sec=period)


@contextmanager
def graph_namespace(timeout: float) -> Iterator[SimpleNamespace]:
    """:func:`ros_graph` as ``graph.ctx``, ``graph.executor``, ``graph.add(node)`` (spun, and
    destroyed after) and ``graph.spin_until(condition, what, timeout=...)``."""
    with ros_graph() as (context, executor):
        def add(node: Node) -> Node:
            executor.add_node(node)
            return node

        def until(condition: Callable[[], bool], what: str, timeout: float = timeout) -> None:
            spin_until(executor, condition, what, timeout, period=0.05)

        yield SimpleNamespace(ctx=context, executor=executor, add=add, spin_until=until)
