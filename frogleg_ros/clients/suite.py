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

"""The experiment's operator: sends goals and switches the compensator's controller.

Used by ``run_suite``: for each controller it sets the running compensator's ``controller``
and ``lti_pose`` parameters (through its parameter service, validated there), then sends the
goals one after another so that the robot never idles and every move still starts at rest:
each goal is sent :data:`AHEAD` before the previous reference reaches its goal (simulated
time), and the trajectory generator, run with ``start_delay`` = :data:`START_DELAY`, queues
it to start :data:`REST` after that instant. The compensator has the next command out while
the previous one runs, so in fast mode the plant runs at ``real_time_factor`` throughout.
Before switching controllers it waits until the plant accepted every command sent so far.
"""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys
import time
from typing import Any, Callable, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.analysis.simulated_experiment import DEFAULT_CONTROLLERS
from frogleg_ros.clients.processes import start_node, stop_nodes, write_overrides
from frogleg_ros.compensation.feedforward import ControllerSpec
from frogleg_ros.core.diagnostics import COMMAND_STAMP, parse_stamp, stamp_ns, START
from frogleg_ros.core.frames import BASE_FRAME
from frogleg_ros.core.messages import REFERENCE_JOINTS, trajectory_to_arrays
from frogleg_ros.core.robot_description import default_params_file
from frogleg_ros.estimation.identification import FIG4_POSES

__all__ = ['AHEAD', 'GENERATOR_LOST_AFTER', 'GOALS', 'NODES', 'REST', 'START_DELAY', 'SWEEP',
           'SuiteClient', 'probe_discovery', 'run_goals', 'run_suite', 'wait_for_subscriptions']

#: From a reference reaching its goal to the next move's start [s] (the previous run's 0.5 s
#: settle tail, 1 s pause and 0.2 s start delay): the residual vibration decays by
#: exp(-zeta omega t) with zeta omega >= 7.6 /s over the workspace, to < 1e-5 of itself, so
#: Table 2's cells do not depend on the previous move.
REST = 1.7
#: A goal is sent this long before the previous reference reaches its goal [s, simulated]:
#: the time the generator, the compensator and the plant have for it while the arm moves.
AHEAD = 0.8
#: The trajectory generator's ``start_delay`` for this protocol [s]: REST + AHEAD.
START_DELAY = REST + AHEAD
#: The trajectory generator's ``lost_after`` for this protocol [s, simulated] (default 0.2):
#: on a busy machine its joint_states lag its /clock by more than 0.2 s of fast-mode time, it
#: saw the arm still at rest after a reference's start, took the reference for lost and
#: re-planned the next goal from the wrong place.
GENERATOR_LOST_AFTER = 1.0
#: The first command not accepted by this long after its reference should have started
#: [s, simulated]: the reference was lost (the generator re-synchronises by then).
LOST_AFTER = GENERATOR_LOST_AFTER + 0.5


#: Goals from 220 mm covering the paper's eight moves (220-400, 220-580, 400-580, 300-500 and
#: back): every consecutive pair is a move; two extra moves (220->400 again, 400->300) position
#: the arm.
GOALS = (0.40, 0.22, 0.58, 0.22, 0.40, 0.58, 0.40, 0.30, 0.50, 0.30)
#: The suite's nodes.
NODES = ('plant', 'recorder', 'trajectory_generator', 'compensator')
#: The plant's topics the recorder must have subscribed before the sweeps start.
SENSOR_TOPICS = ('joint_states', 'blade_pose', 'blade_imu')
#: The identification sweeps (benchmarks/study_sweeps.py: a 2 s chirp of 3-15 Hz, 1 s of rest
#: after it and after each move between poses identifies K_r within 0.06 % and B_r within
#: 0.13 % of the truth and Fig. 4 within 0.07 % on the simulated robot, as well as the 6 s
#: sweeps with 1.5 s of rest did; 0.5 s of rest after the moves leaves 0.47 % in Fig. 4).
SWEEP = {'duration': 2.0, 'f_start': 3.0, 'f_stop': 15.0, 'settle': 1.0, 'move_settle': 1.0}


class SuiteClient(Node):
    """Goals out; reference, command, joint_states and diagnostics in."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('suite', **kwargs)
        self.goal_pub = self.create_publisher(PoseStamped, 'goal', 10)
        self.create_subscription(JointTrajectory, 'reference', self._on_ref, 10)
        self.create_subscription(JointTrajectory, 'command', self._on_cmd, 10)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 100)
        #: (start, motion end, end, goal r) of each reference [s, ROS time]
        self.refs: list[tuple[float, float, float, float]] = []
        #: header stamps of the references [ns], which their commands carry
        self.ref_stamps: list[int] = []
        self.commands = 0
        #: stamps [ns] of the commands the plant accepted
        self.accepted: set[int] = set()
        self.errors: list[str] = []
        self.params = AsyncParameterClient(self, 'compensator')
        self.executor_ = SingleThreadedExecutor(context=self.context)
        self.executor_.add_node(self)

    def _on_ref(self, msg: JointTrajectory) -> None:
        ref = trajectory_to_arrays(msg, REFERENCE_JOINTS)
        t, p = ref.points.t, ref.points.p
        self.refs.append((ref.start, ref.start + t[-2], ref.start + t[-1], float(p[-1, 0])))
        self.ref_stamps.append(stamp_ns(msg.header.stamp))

    def _on_cmd(self, msg: JointTrajectory) -> None:
        self.commands += 1

    @property
    def now(self) -> float:
        """The node's clock (simulated time from the plant's /clock) [s]."""
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.level == DiagnosticStatus.ERROR:
                self.errors.append(f'{st.name}: {st.message}')
                continue
            values = {kv.key: kv.value for kv in st.values}
            if COMMAND_STAMP in values and START in values:
                try:
                    self.accepted.add(parse_stamp(values[COMMAND_STAMP]))
                except ValueError:
                    continue

    def spin_until(self, cond: Callable[[], bool], what: str, timeout: float) -> None:
        """Spin until cond() (wall-clock timeout)."""
        deadline = time.monotonic() + timeout
        while not cond():
            if self.errors:
                raise RuntimeError(f'refused: {self.errors[-1]}')
            if time.monotonic() > deadline:
                raise TimeoutError(f'timed out after {timeout:.0f} s waiting for {what}')
            self.executor_.spin_once(timeout_sec=0.05)

    def probe_discovery(self, ros_args: list[str], timeout: float) -> None:
        """:func:`probe_discovery`, spinning this node meanwhile."""
        probe_discovery(ros_args, lambda: self.executor_.spin_once(timeout_sec=0.05), timeout)

    def set_controller(self, spec: ControllerSpec, timeout: float = 30.0) -> None:
        """Set the compensator's controller parameters; raises if refused."""
        if not self.params.wait_for_services(timeout_sec=timeout):
            raise TimeoutError('the compensator\'s parameter service did not appear')
        values = [Parameter('controller', value=spec.kind)]
        if spec.kind == 'lti':
            values.append(Parameter('lti_pose', value=float(spec.lti_pose)))
        fut = self.params.set_parameters(values)
        self.spin_until(fut.done, 'the compensator to accept its parameters', timeout)
        for res in fut.result().results:
            if not res.successful:
                raise RuntimeError(f'compensator refused {spec.key}: {res.reason}')

    def send_goal(self, r: float, timeout: float = 120.0) -> None:
        """Send one goal :data:`AHEAD` before the previous reference reaches its goal (at
        once if there is none) and wait for its reference."""
        n_refs = len(self.refs)
        if self.refs:
            due = self.refs[-1][1] - AHEAD
            self.spin_until(lambda: self.now >= due, f'simulated time {due:.3f} s', timeout)
        msg = PoseStamped()
        msg.header.frame_id = BASE_FRAME
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.pose.position.x = float(r)
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)
        self.spin_until(lambda: len(self.refs) > n_refs, f'the reference for r = {r:g} m',
                        timeout)

    def send_first_goal(self, r: float, tries: int = 3, timeout: float = 120.0) -> None:
        """Send the first goal and make sure its command reached the plant: a compensator
        that has just started may not have matched the generator's reference publisher yet
        (discovery), and then the reference is lost; the generator re-synchronises once the
        arm stays at rest past the reference's start, and the goal is sent again."""
        for _ in range(tries):
            self.send_goal(r, timeout)
            stamp, start = self.ref_stamps[-1], self.refs[-1][0]
            lost = start + LOST_AFTER
            self.spin_until(lambda: stamp in self.accepted or self.now >= lost,
                            'the plant to accept the first command', timeout)
            if stamp in self.accepted:
                return
            self.refs.pop()
            self.ref_stamps.pop()
        raise TimeoutError(f'the first {tries} references got no command to the plant: is '
                           'the compensator running in this namespace and domain?')

    def wait_accepted(self, timeout: float = 60.0) -> None:
        """Wait until the plant accepted a command for every reference so far (their stamps
        are the references')."""
        def done() -> bool:
            return all(stamp in self.accepted for stamp in self.ref_stamps)
        self.spin_until(done, 'the plant to accept the commands of every reference', timeout)

    def wait_until_done(self, pause: float = 0.0, timeout: float = 120.0) -> None:
        """Wait until the clock passes the end of the last reference, plus ``pause`` [s]."""
        if self.refs:
            end = max(ref[2] for ref in self.refs) + pause
            self.spin_until(lambda: self.now >= end, 'the last move to end', timeout)


def probe_discovery(ros_args: list[str], spin: Callable[[], None], timeout: float) -> None:
    """Wait until the plant, the recorder, the generator and the compensator have each
    discovered a participant that appeared after the compensator's endpoints were seen.

    Discovery is pairwise and only the two ends see a match: this node can see the
    compensator and the plant but not whether they have found each other (measured: with
    nothing after :meth:`SuiteClient.matched`, a compensator started just before the goals
    lost its first command in each of four runs of run_suite on a loaded machine; the
    fast-mode plant and the recorder answer discovery late; with a probe that only saw its
    own matches, once more in the full test suite at load average 30). A participant's
    announcements are handled in the order they arrive, so a node that has matched a probe
    participant created now has also handled the compensator's. Evidence from each node's
    own side: a joint_states sample (the plant's writer matched the probe) and an answer from
    the compensator's parameter service (the compensator matched it); and, seen by the
    probe, the compensator's command writer and the goal readers (generator, recorder). It
    publishes nothing. A command lost all the same is caught by :meth:`SuiteClient.send_goal`.

    :param ros_args: the ``--ros-args`` of the nodes' namespace (``-r __ns:=...``).
    :param spin: called while waiting (spins the caller's own node).
    :raises TimeoutError: if they have not after ``timeout`` s (wall clock).
    """
    ctx = Context()
    rclpy.init(args=['suite_probe', '--ros-args'] + ros_args, context=ctx)
    try:
        probe = rclpy.create_node('suite_probe', context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(probe)
        samples: list[bool] = []
        # a sample, not only a match seen here: the plant's writer has matched this reader
        probe.create_subscription(JointState, 'joint_states', lambda _m: samples.append(True),
                                  QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        command = probe.create_subscription(JointTrajectory, 'command', lambda _m: None,
                                            QoSProfile(depth=1))
        goal = probe.create_publisher(PoseStamped, 'goal', 10)
        # an answer, not only a service seen here: the compensator has matched this node
        params = probe.create_client(GetParameters, 'compensator/get_parameters')
        answer = None
        deadline = time.monotonic() + timeout
        while not (samples and answer is not None and answer.done()
                   and command.get_publisher_count() >= 1
                   and goal.get_subscription_count() >= 2):
            if time.monotonic() > deadline:
                raise TimeoutError(f'timed out after {timeout:.0f} s waiting for the nodes '
                                   'to discover a new participant')
            if answer is None and params.service_is_ready():
                answer = params.call_async(GetParameters.Request(names=['controller']))
            executor.spin_once(timeout_sec=0.02)
            spin()
    finally:
        rclpy.try_shutdown(context=ctx)


def wait_for_subscriptions(node_name: str, topics: Sequence[str], ros_args: list[str],
                           timeout: float) -> None:
    """Wait until the node ``node_name`` of the namespace subscribes every one of ``topics``
    (as the ROS graph lists it).

    The recorder subscribes a topic once it has seen a publisher of it, so a topic that the
    recorder has not discovered yet is not recorded: a sweep started then is missing from the
    bag (seen in the main job: the first sweep's 1652 of 3000 blade_imu samples, the plant
    discovered 3.4 s after it started).

    :param ros_args: the ``--ros-args`` of the nodes' namespace (``-r __ns:=...``).
    :raises TimeoutError: naming the topics not subscribed after ``timeout`` s (wall clock).
    """
    ctx = Context()
    rclpy.init(args=['suite_wait', '--ros-args'] + ros_args, context=ctx)
    try:
        node = rclpy.create_node('suite_wait', context=ctx)
        namespace = node.get_namespace()
        names = [node.resolve_topic_name(t) for t in topics]

        def missing() -> list[str]:
            return [t for t in names if not any(
                info.node_name == node_name and info.node_namespace == namespace
                for info in node.get_subscriptions_info_by_topic(t))]

        deadline = time.monotonic() + timeout
        while missing():
            if time.monotonic() > deadline:
                raise TimeoutError(
                    f'{namespace.rstrip("/")}/{node_name} has not subscribed to '
                    f'{", ".join(missing())} after {timeout:g} s: is it running in this '
                    'namespace and domain, and are their publishers (the plant) running?')
            time.sleep(0.02)   # the graph is updated by the middleware's threads
    finally:
        rclpy.try_shutdown(context=ctx)


def run_goals(goals: Sequence[float], controllers: Sequence[str], ros_args: list[str],
              say: Callable[..., None], home: float = 0.22, pause: float = 0.0) -> int:
    """For each controller, home the arm and send the goals. Returns an exit status.

    :param pause: how long to wait after the last reference ends before returning [s] (a
        command that came late ends later than its reference).

    The trajectory generator must run with ``start_delay`` = :data:`START_DELAY` and
    ``lost_after`` = :data:`GENERATOR_LOST_AFTER`.
    """
    ctx = Context()
    rclpy.init(args=['suite', '--ros-args'] + ros_args, context=ctx)
    node = None
    try:
        node = SuiteClient(context=ctx)
        node.spin_until(lambda: node.get_clock().now().nanoseconds > 0,
                        'the simulated clock from the plant', 60.0)
        node.spin_until(lambda: node.count_subscribers('reference') >= 2
                        and node.count_publishers('command') >= 1
                        and node.count_subscribers('goal') >= 2,
                        'the compensator to subscribe to reference', 60.0)
        if not node.params.wait_for_services(timeout_sec=60.0):
            raise TimeoutError('the compensator\'s parameter service did not appear')
        # every node has found the others, not only this one (no fixed wait for discovery);
        # a first command lost all the same is sent again (send_first_goal)
        node.probe_discovery(ros_args, 60.0)
        last = home
        for name in controllers:
            spec = ControllerSpec.parse(name)
            node.wait_accepted()
            node.set_controller(spec)
            say(f'{spec.label}: {len(goals)} goals')
            if abs(last - home) > 1e-9:
                node.send_goal(home)
            for r in goals:
                if node.refs:
                    node.send_goal(r)
                else:
                    node.send_first_goal(r)
            last = node.refs[-1][3]
        node.wait_accepted()
        node.wait_until_done(pause)
        return 0
    except (TimeoutError, RuntimeError) as exc:
        say(f'error: {exc}')
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def run_suite(out: str | Path = 'bags', *, params_file: str | None = None,
              controllers: Sequence[str] = DEFAULT_CONTROLLERS, real_time_factor: float = 4.0,
              fig4: bool = True, namespace: str = '', identification: str | None = None,
              goals: Sequence[float] | None = None) -> int:
    """The ``run_suite`` tool's work: the paper's experiment through the node suite, each node
    its own process (:data:`NODES`), recorded into ``<out>/run_<time>/bag`` and reported as
    ``report`` reports a bag; progress on stderr, the tables on stdout.

    :param controllers: controller keys, each set on the running compensator in turn.
    :param real_time_factor: the plant's speed-up in fast mode.
    :param fig4: also sweep the 19 poses of Fig. 4 (else the 3 identification poses only).
    :param identification: K_r, B_r from this file instead of the sweeps.
    :param goals: goal radii [m] from 0.22 (default: :data:`GOALS`).
    :returns: the exit status.
    """
    params = str(params_file or default_params_file())
    stamp = time.strftime('%Y_%m_%d-%H_%M_%S')
    run_dir = Path(out) / f'run_{stamp}'
    logs = run_dir / 'logs'
    logs.mkdir(parents=True, exist_ok=True)
    bag = run_dir / 'bag'
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    ns = ['-r', f'__ns:={namespace}'] if namespace else []
    sim = ['-p', 'use_sim_time:=true']
    ident_file = run_dir / 'identified.yaml'
    if identification:
        ident_file = Path(identification).resolve()
    goals = list(GOALS) if goals is None else list(goals)
    overrides = write_overrides(run_dir / 'overrides.yaml', {
        'plant': {'mode': 'fast', 'real_time_factor': float(real_time_factor)},
        'trajectory_generator': {'start_delay': START_DELAY,
                                 'lost_after': GENERATOR_LOST_AFTER},
        'compensator': {'identification_file': str(ident_file)}})
    common = ['--params-file', params, '--params-file', str(overrides)] + ns
    say = lambda *a: print('run_suite:', *a, file=sys.stderr, flush=True)  # noqa: E731
    procs: dict[str, subprocess.Popen] = {}
    t0 = time.monotonic()
    try:
        procs['plant'] = start_node('plant', common, logs, env)
        procs['recorder'] = start_node('recorder', common + sim + ['-p', f'output:={bag}'],
                                       logs, env)
        procs['trajectory_generator'] = start_node('trajectory_generator', common + sim, logs,
                                                   env)
        say(f'nodes started (logs in {logs})')
        # every recorded sensor topic subscribed before the sweeps (the recorder subscribes a
        # topic once it has discovered its publisher)
        try:
            wait_for_subscriptions('recorder', SENSOR_TOPICS, ns, 60.0)
        except TimeoutError as exc:
            say(f'error: {exc} (see the logs)')
            return 1
        if not identification:
            from frogleg_ros.clients.sweeps import run_identification
            say('identifying K_r, B_r by sine sweeps over the topics')
            status = run_identification(
                params, str(ident_file), settings=dict(
                    duration=SWEEP['duration'], f_start=SWEEP['f_start'],
                    f_stop=SWEEP['f_stop'], settle=SWEEP['settle']),
                move_settle=SWEEP['move_settle'], command_subscribers=2,
                plot=str(run_dir / 'plots' / 'fig4_identify.png'),
                fig4_poses=FIG4_POSES if fig4 else [], ros_args=['--ros-args'] + sim + ns)
            if status != 0:
                say('identification failed; see the logs')
                return 1
            say(f'identification done at {time.monotonic() - t0:.1f} s')
        # started after the sweeps: a process starting up (imports, discovery) while the plant
        # streams takes the CPU that the recorder needs on a busy machine
        procs['compensator'] = start_node('compensator', common + sim, logs, env)
        status = run_goals(goals, list(controllers), sim + ns, say)
        if status != 0:
            return status
    finally:
        stop_nodes(procs)
    say(f'experiment done in {time.monotonic() - t0:.1f} s; bag: {bag}')
    from frogleg_ros.analysis.bag_report import report
    return report(str(bag), params_file=params, plot=str(run_dir / 'plots'),
                  namespace=namespace or None)
