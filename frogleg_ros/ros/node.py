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

"""What every frogleg_ros node shares: typed parameters, the robot description, diagnostics,
and a Jazzy-correct ``main``."""

from __future__ import annotations

from pathlib import Path
import signal
import sys
import threading
from typing import Any, Callable, Mapping, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from frogleg_ros.core.diagnostics import COMMAND_STAMP, REFERENCE_STAMP
from frogleg_ros.core.robot_description import ConfigError, PARAMETER_RANGES, RobotDescription
from frogleg_ros.ros.parameters import Param

__all__ = ['declare', 'declare_robot_description', 'declare_table', 'COMMAND_STATUS',
           'COMMAND_STATUS_DEPTH', 'command_status_qos', 'Diagnostics', 'run', 'usage',
           'ChoiceValidator', 'ConfiguredNode']


class ConfiguredNode(Node):
    """A node that declares and checks its parameters in ``_setup`` and, if that fails, leaves
    the graph before the error propagates (never half-configured). Keyword arguments go to
    :class:`rclpy.node.Node`."""

    def __init__(self, node_name: str, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        try:
            self._setup()
        except BaseException:
            Node.destroy_node(self)
            raise

    def _setup(self) -> None:
        raise NotImplementedError


def declare(node: Node, name: str, default: Any, description: str, *,
            low: float | None = None, high: float | None = None, read_only: bool = False,
            choices: Sequence[str] | None = None) -> Any:
    """Declare a typed, self-describing parameter and return its value.

    Numeric ranges are enforced by rclpy (``floating_point_range`` / ``integer_range``), at
    start-up and at run time. ``choices`` are listed in the description and checked by
    :class:`ChoiceValidator` (register it with ``add_on_set_parameters_callback``).
    """
    desc = ParameterDescriptor(description=description, read_only=read_only)
    if choices:
        desc.additional_constraints = f'one of: {", ".join(choices)}'
    if low is not None and high is not None:
        typed = isinstance(default, Parameter.Type)   # declared with no value
        if not typed and (isinstance(default, bool) or not isinstance(default, (int, float))):
            raise TypeError(f'{name}: a range needs a numeric default (or its type)')
        if default is Parameter.Type.INTEGER or (not typed and isinstance(default, int)):
            desc.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=0)]
        else:
            desc.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                            to_value=float(high), step=0.0)]
    value = node.declare_parameter(name, default, desc).value
    if choices and value not in choices:
        raise ParameterException(f'{name} = {value!r}; use one of {list(choices)}', [name])
    return value


class ChoiceValidator:
    """An on-set-parameters callback refusing values outside a parameter's choices."""

    def __init__(self, choices: dict[str, Sequence[str]]) -> None:
        self.choices = choices

    def __call__(self, params) -> SetParametersResult:
        for p in params:
            allowed = self.choices.get(p.name)
            if allowed is not None and p.value not in allowed:
                return SetParametersResult(
                    successful=False, reason=f'{p.name} = {p.value!r}; use one of '
                    f'{list(allowed)}')
        return SetParametersResult(successful=True)


def declare_table(node: Node, table: Mapping[str, Param],
                  description: RobotDescription | None = None) -> dict[str, Any]:
    """Declare every parameter of a node's table (:mod:`frogleg_ros.ros.parameters`), in order.

    :param description: resolves bounds and defaults the table names by attribute; None for a
        node without a robot description (recorder, replay).
    :returns: name -> value (a string array as a list; one declared with no value: None).
    :raises ParameterException: if a value is out of its range or choices.
    """
    values = {}
    for name, param in table.items():
        p = param.resolve(description)
        default = p.default
        if p.array_of is str:
            # a string array: the type alone when there is no default (the value is not set)
            default = Parameter.Type.STRING_ARRAY if default is None else list(default)
        elif p.value_type is float and default is None:
            default = Parameter.Type.DOUBLE   # the type alone: not set

        values[name] = declare(node, name, default, p.description, low=p.low, high=p.high,
                               read_only=p.read_only, choices=p.choices)
    return values


def declare_robot_description(node: Node) -> RobotDescription:
    """Declare the shared ``robot.*`` parameters (read-only, ranged) and build the description.

    Their defaults are Table 1 and the default geometry; a params file's ``/**`` section sets
    them for every node (``--ros-args --params-file config/frogleg.yaml``).

    :raises ConfigError: if the values do not make a valid robot (unreachable workspace...).
    """
    values = {}
    defaults = RobotDescription()
    for key, (low, high, unit, what) in PARAMETER_RANGES.items():
        values[key] = declare(node, f'robot.{key}', float(getattr(defaults, key)),
                              f'{what} [{unit}]', low=low, high=high, read_only=True)
    return RobotDescription.from_mapping(values)


#: The namespaced topic on which the compensator and the plant also publish their word on
#: each reference and command (every status carrying a ``reference_stamp`` or
#: ``command_stamp``): the trajectory generator's confirmations travel on a path of the robot's
#: own, apart from the ``/diagnostics`` that every node of every robot shares.
COMMAND_STATUS = 'command_status'
#: How many of those statuses a late-matching subscriber still gets (transient local).
COMMAND_STATUS_DEPTH = 100


def command_status_qos() -> QoSProfile:
    """Reliable, transient local, keep last :data:`COMMAND_STATUS_DEPTH`: a subscriber that
    matches late (a restarted or starved trajectory_generator) still gets the recent
    statuses."""
    return QoSProfile(depth=COMMAND_STATUS_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL,
                      history=HistoryPolicy.KEEP_LAST)


class Diagnostics:
    """Publishes refusals and states on ``/diagnostics`` and logs them.

    :param command_status: also publish each status that names a reference or a command
        (its values carry ``reference_stamp`` or ``command_stamp``) on the namespaced
        :data:`COMMAND_STATUS` topic (:func:`command_status_qos`).
    """

    def __init__(self, node: Node, name: str | None = None, command_status: bool = False
                 ) -> None:
        self.node = node
        self.name = name or node.get_fully_qualified_name()
        self.pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.status_pub = (node.create_publisher(DiagnosticArray, COMMAND_STATUS,
                                                 command_status_qos())
                           if command_status else None)

    def report(self, level: bytes, message: str, **values: Any) -> None:
        """Publish one status (``DiagnosticStatus.OK``, ``WARN`` or ``ERROR``)."""
        msg = DiagnosticArray()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        st = DiagnosticStatus(level=level, name=self.name, message=message,
                              hardware_id='frogleg_ros')
        st.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
        msg.status = [st]
        self.pub.publish(msg)
        if self.status_pub is not None and (REFERENCE_STAMP in values
                                            or COMMAND_STAMP in values):
            self.status_pub.publish(msg)

    def refuse(self, what: str, reason: str, **values: Any) -> None:
        """Log an error and publish an ERROR status: ``what`` was refused because ``reason``."""
        text = f'refused {what}: {reason}'
        self.node.get_logger().error(text)
        self.report(DiagnosticStatus.ERROR, text, **values)

    def ok(self, message: str, **values: Any) -> None:
        """Publish an OK status."""
        self.report(DiagnosticStatus.OK, message, **values)


class _SecondInterruptOnly:
    """Python's SIGINT handler while a node runs: the first SIGINT only shuts the context down
    (rclpy's own handler does that, then calls this one), the second raises KeyboardInterrupt.

    Python's default handler raises KeyboardInterrupt at whatever bytecode runs when the signal
    lands: in the middle of a bag write, between the MCAP writer counting a message and adding
    it to its chunk, it left a bag whose statistics named one message more than it held.
    """

    def __init__(self) -> None:
        self.count = 0

    def __call__(self, signum: int, frame: object) -> None:
        self.count += 1
        if self.count > 1:
            raise KeyboardInterrupt
        # rclpy's handler, installed over this one by rclpy.init, has already shut the context
        # down; where rclpy installed its handler earlier in this process (tests), this one
        # replaced it and does that itself
        rclpy.try_shutdown()


class _StopRequest:
    """Python-level SIGINT/SIGTERM handler for :func:`spin_until_signal`: the first signal only
    asks the spin loop to stop (nothing is shut down under a running callback), a second SIGINT
    raises KeyboardInterrupt (to stop a node stuck in a callback)."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.interrupts = 0

    def __call__(self, signum: int, frame: object) -> None:
        if signum == signal.SIGINT:
            self.interrupts += 1
            if self.interrupts > 1:
                raise KeyboardInterrupt
        self.event.set()


def spin_until_signal(node: Node, stop: threading.Event) -> None:
    """Spin ``node`` on a single-threaded executor until ``stop`` is set (or the context is
    shut down), checking every 50 ms."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        while not stop.is_set() and node.context.ok():
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.remove_node(node)
        executor.shutdown(timeout_sec=1.0)


def _asks_for_help(argv: list[str]) -> bool:
    """``-h`` or ``--help`` among the node's own arguments (those before ``--ros-args``)."""
    own = argv[:argv.index('--ros-args')] if '--ros-args' in argv else argv
    return '-h' in own or '--help' in own


def usage(factory: Callable[[], Node], name: str | None = None) -> str:
    """What ``<node> --help`` prints: how to pass ROS arguments, and what the node does (the
    first paragraph of its module's docstring).

    :param factory: the node class (or a callable defined in the node's module).
    :param name: the executable's name (default: the program's, from ``sys.argv[0]``).
    """
    prog = name or Path(sys.argv[0]).stem or 'node'
    module = sys.modules.get(getattr(factory, '__module__', ''))
    doc = (getattr(module, '__doc__', None) or '').strip()
    what = ' '.join(doc.split('\n\n')[0].split())
    return (f'usage: {prog} [--ros-args [--params-file FILE] [-p NAME:=VALUE] '
            '[-r __ns:=/NAMESPACE] ...]\n\n'
            f'{what}\n\n'
            'Topics, parameters and refusals: doc/interfaces.md; on a running node '
            f'`ros2 param describe /{prog} NAME`.')


def run(factory: Callable[[], Node], args: list[str] | None = None,
        spin: Callable[[Node], None] | None = None, *, name: str | None = None,
        errors: tuple[type[BaseException], ...] = (), graceful: bool = False) -> None:
    """Jazzy-correct main: init, spin until SIGINT/SIGTERM, destroy, shut down.

    SIGINT and SIGTERM both shut the context down, so the spin ends with
    ExternalShutdownException and the node is destroyed (a recorder closes its bag there); a
    first SIGINT never raises KeyboardInterrupt in the middle of a callback, a second one does
    (to stop a node stuck in one).
    A configuration error while the node is built (a bad parameter, a missing file, or one of
    ``errors``) exits with status 1 and a one-line message, prefixed with ``name``, that says
    what to fix. While it spins, only ``errors`` (the node's own errors, which say what to do)
    are that short: anything else is a bug and keeps its traceback, unless the context is
    already shut down (a signal arrived in the middle of the executor's work).
    """
    if _asks_for_help(sys.argv[1:] if args is None else list(args)):
        print(usage(factory, name))
        return
    main_thread = threading.current_thread() is threading.main_thread()
    graceful = graceful and main_thread and spin is None
    if graceful:
        # no rclpy signal handler: it shuts the context down from the signal, under whatever
        # callback runs, and the executor then wakes a guard condition already finalized (a
        # recorder draining at 4 kHz died with SIGSEGV in rcl_guard_condition_get_options in
        # 2 of 4 stops); here the signal only stops the loop, then the node is destroyed (the
        # bag closed) and the context shut down, in that order, on this thread
        request = _StopRequest()
        previous = signal.signal(signal.SIGINT, request)
        previous_term = signal.signal(signal.SIGTERM, request)

        def spin(node: Node) -> None:
            spin_until_signal(node, request.event)
        options = SignalHandlerOptions.NO
    else:
        if main_thread:
            previous = signal.signal(signal.SIGINT, _SecondInterruptOnly())
        options = SignalHandlerOptions.ALL
    rclpy.init(args=args, signal_handler_options=options)
    node = None
    failure = None
    label = name or 'frogleg_ros'
    try:
        try:
            node = factory()
        except (ConfigError, ParameterException, ValueError, OSError, *errors) as exc:
            failure = f'{label}: {exc}'
        else:
            label = name or node.get_name()
            (spin or rclpy.spin)(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except errors as exc:
        failure = f'{label}: {exc}'
    except (RuntimeError, AttributeError):
        if rclpy.ok():
            raise
        # The signal handler shut the context down while the executor was past its ok() check
        # (building its wait set, taking a message): rclpy raises RCLError or RuntimeError
        # there instead of ExternalShutdownException, or, when a callback was running,
        # AttributeError from its handler waking the guard condition that shutdown set to None
        # (rclpy 7.1 executors.py `gc.trigger()`). That is the shutdown asked for.
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        if main_thread:
            signal.signal(signal.SIGINT, previous)
        if graceful:
            signal.signal(signal.SIGTERM, previous_term)
    if failure:
        sys.exit(failure)
