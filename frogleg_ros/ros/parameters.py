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

"""Every node's parameters, one table per node, pure Python: declared from here
(:func:`frogleg_ros.ros.node.declare_table`), listed in doc/interfaces.md and set in
config/frogleg.yaml (test/test_parameters.py checks that the three agree).

A bound or default given as a string names an attribute of the robot description
(:class:`~frogleg_ros.core.robot_description.RobotDescription`), e.g. ``'r_min'``: the node's own
description decides it. A default given as a function is computed when the node declares it
(the recorder's ``output`` is named for the time it starts). ``array_of=str`` makes a string
array: the default is a tuple of strings, or None to declare the type with no value (as the
replay's ``topics``: not set means every topic). ``value_type=float`` with a default of None
declares a double with no value (the compensator's ``radial_stiffness``: not set means the
identification file's). ``robot.*`` is declared from
:data:`~frogleg_ros.core.robot_description.PARAMETER_RANGES`; the recorder and replay have no robot
description.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import math
import time
from typing import Any

from frogleg_ros.core import defaults as d
from frogleg_ros.core.frames import BASE_FRAME
from frogleg_ros.core.messages import MAX_POINTS
from frogleg_ros.core.robot_description import PARAMETER_RANGES, RobotDescription

__all__ = ['BASE_FRAME', 'BUSY_POLICIES', 'CLOCK_FREQUENCY', 'COMPENSATOR',
           'DEFAULT_EXECUTOR_PRIORITY', 'DEFAULT_REALTIME_PRIORITY', 'FLUSH_PERIOD',
           'MODEL_ESTIMATOR', 'MODES', 'PLANT', 'Param',
           'RECORDED_TOPICS', 'RECORDER', 'REPLAY', 'SYNC_RULES', 'TABLES',
           'TRAJECTORY_GENERATOR', 'bag_directory_name']

#: trajectory_generator ``busy_policy``.
BUSY_POLICIES = ('queue', 'refuse', 'preempt')
#: the robot's base frame (``base_frame``): goals, references, commands and blade_pose are in it.
#: plant ``mode``.
MODES = ('realtime', 'fast')
#: plant ``realtime_priority`` (ros2_control's default thread priority).
DEFAULT_REALTIME_PRIORITY = 50
#: ``executor_priority`` of the nodes a stop passes through: below the plant's sampling thread.
DEFAULT_EXECUTOR_PRIORITY = 40


@dataclass(frozen=True)
class Param:
    """One parameter: its default, what it means, and what it may be.

    :ivar low, high: a numeric range (rclpy enforces it), or None.
    :ivar choices: the strings it may be, or None.
    :ivar read_only: fixed once the node runs.
    :ivar array_of: ``str`` for a string array (default a tuple of strings, or None: the type
        with no value), else None.
    :ivar value_type: ``float`` for a double whose default is None (the type with no value),
        else None.
    """

    default: Any
    description: str
    low: float | str | None = None
    high: float | str | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False
    array_of: type | None = None
    value_type: type | None = None

    def resolve(self, description: RobotDescription | None) -> Param:
        """This parameter with its default computed (a function's value, or the
        description's value of a default or bound named by attribute).

        :param description: the node's robot description; None for a node without one.
        :raises ValueError: if a bound or default names an attribute and there is no
            description.
        """
        def value(v):
            if not isinstance(v, str):
                return v
            if description is None:
                raise ValueError(f'{v!r} names a robot description attribute: declare this '
                                 'table with the robot description')
            return float(getattr(description, v))
        default = self.default
        if callable(default):
            default = default()
        elif (isinstance(default, str) and description is not None
              and hasattr(description, default)):
            default = value(default)
        return Param(default, self.description, value(self.low), value(self.high),
                     self.choices, self.read_only, self.array_of, self.value_type)


#: The parameters several nodes declare, each with its one default, range and read-only-ness;
#: a node's table takes them with :func:`shared`, saying what the value means to that node.
SHARED: dict[str, Param] = {
    # one key for every node in config/frogleg.yaml; the compensator's FBS and the trajectory
    # generator's handoff grid need >= 0.1 ms, so that bound holds for all
    'control_period': Param(0.001, 'the control period [s]', 1e-4, 0.1, read_only=True),
    'delivery_timeout': Param(5.0, 'how long a message waits for its publisher to match its '
                              'subscribers [s]', 0.0, 60.0),
    'base_frame': Param(BASE_FRAME, "the robot's base frame", read_only=True),
    'payload_mass': Param('payload_mass', 'payload (wafer) at the blade [kg]',
                          *PARAMETER_RANGES['payload_mass'][:2]),
    'max_points': Param(MAX_POINTS, 'most points of a trajectory', 2, 10_000_000,
                        read_only=True),
    'executor_priority': Param(DEFAULT_EXECUTOR_PRIORITY, 'SCHED_FIFO priority, 1-99, of the '
                               'thread that spins the node when it runs as its own process '
                               '(ros2 run; not in process); 0: normal scheduling. Without the '
                               'permission for it (root, CAP_SYS_NICE or an rtprio limit) the '
                               'node warns and runs at normal priority', 0, 99, read_only=True),
}


def shared(name: str, description: str) -> Param:
    """The shared parameter ``name`` (:data:`SHARED`) as a node declares it: its default,
    range and read-only-ness, with what it means to this node."""
    return replace(SHARED[name], description=description)


TRAJECTORY_GENERATOR: dict[str, Param] = {
    # r limits are Eq. 11
    'max_velocity': Param(0.2, 'largest blade r speed [m/s] (Eq. 11)', 0.001, 2.0),
    'max_acceleration': Param(3.0, 'largest blade r acceleration [m/s^2] (Eq. 11)', 0.001,
                              100.0),
    'max_jerk': Param(100.0, 'largest blade r jerk [m/s^3] (Eq. 11)', 0.001, 10000.0),
    'max_angular_velocity': Param(1.0, 'largest blade theta speed [rad/s]', 0.001, 20.0),
    'max_angular_acceleration': Param(5.0, 'largest blade theta acceleration [rad/s^2]', 0.001,
                                      500.0),
    'max_angular_jerk': Param(100.0, 'largest blade theta jerk [rad/s^3]', 0.001, 10000.0),
    'settle_time': Param(0.5, 'time at rest after each move, the last point of every reference '
                         '[s]', 0.001, 10.0),
    'start_delay': Param(0.2, 'a move starts this long after its goal arrives (or when the '
                         'previous reference ends, if later) [s]', 0.0, 10.0),
    'busy_policy': Param('queue', 'a goal arriving while a reference executes is queued '
                         '(planned from where the last reference ends), refused, or preempts '
                         'the running move from the handoff instant (doc/stopping.md)',
                         choices=BUSY_POLICIES),
    'handoff_lead': Param(d.HANDOFF_LEAD, 'a stop or preempting goal takes over the running '
                          'reference this long after it arrives (the first control sample at '
                          'or after): time for the compensator to fit the new command and '
                          'deliver it to the plant [s]', d.MIN_HANDOFF_LEAD,
                          d.MAX_HANDOFF_LEAD),
    'control_period': shared('control_period', "the compensator's control period: the grid a "
                                               'stop or preemption takes over on [s]'),
    'executor_priority': shared('executor_priority', 'SCHED_FIFO priority of the thread that '
                                'plans a stop or preemption (the service, goals, the plan), '
                                'so the replacement keeps its handoff_lead on a loaded machine; '
                                '1-99, 0: normal scheduling (doc/stopping.md)'),
    'state_wait': Param(5.0, 'a goal that arrives with no usable arm state (none yet, stale, '
                        'or the arm moving on another command) waits this long for one, then '
                        'is refused [s]', 0.0, 60.0),
    'delivery_timeout': shared('delivery_timeout', 'a goal is planned only once the reference '
                                                   'publisher has matched its subscribers '
                                                   '(frogleg_ros.ros.delivery); it waits this '
                                                   'long for them, then is refused and nothing '
                                                   'moves [s]'),
    'base_frame': shared('base_frame', "the robot's base frame: goals must be in it (or have an "
                                       'empty frame_id); references carry it'),
    # the rules of frogleg_ros.planning.arm_state (SyncRules), read-only
    'rest_velocity': Param(d.REST_VELOCITY, 'the arm is at rest when both motor speeds '
                           '(joint_states) stay below this [rad/s] ...', 1e-9, 10.0,
                           read_only=True),
    'rest_time': Param(d.REST_TIME, '... for this long [s]', 0.001, 10.0,
                       read_only=True),
    'state_timeout': Param(d.STATE_TIMEOUT, "joint_states older than this are not used: "
                           "the arm's driver is taken as gone [s]", 0.01, 60.0, read_only=True),
    'position_tolerance': Param(d.POSITION_TOLERANCE, 'at rest, a measured blade r this '
                                'far from the plan is a disagreement: re-sync [m]', 1e-9, 0.01,
                                read_only=True),
    'angle_tolerance': Param(d.ANGLE_TOLERANCE, 'the same for blade theta [rad]', 1e-9,
                             0.1, read_only=True),
    'lost_after': Param(d.LOST_AFTER, 'at rest this long while a reference should be '
                        'moving the arm: it was not executed, re-sync [s]', 0.01, 10.0,
                        read_only=True),
}
#: The trajectory_generator parameters that are :class:`~frogleg_ros.planning.arm_state.SyncRules`.
SYNC_RULES = ('rest_velocity', 'rest_time', 'state_timeout', 'position_tolerance',
              'angle_tolerance', 'lost_after')

_K = PARAMETER_RANGES['coupling_stiffness']
_B = PARAMETER_RANGES['coupling_damping']

COMPENSATOR: dict[str, Param] = {
    'control_period': shared('control_period', 'period of the command samples the FBS fit uses '
                                               '(Eq. 10) [s]'),
    'controller': Param(d.CONTROLLER, 'ltv: LTV FBS (M_r at the desired pose, every step); '
                        'ltv_coriolis: LTV FBS that also fits the velocity terms; lti: LTI FBS '
                        'at lti_pose; zv, zvd, ei: input shapers at the goal pose; none: the '
                        'reference itself', choices=d.CONTROLLERS),
    'lti_pose': Param(0.40, 'blade r whose dynamics the lti controller uses [m]', 'r_min',
                      'r_max'),
    'identification_file': Param('', 'params file with the identified K_r, B_r '
                                 '(model.radial_stiffness, model.radial_damping); empty: the '
                                 'installed config/identified.yaml', read_only=True),
    'degree': Param(d.DEGREE, 'B-spline degree of the command (Eq. 7); its points '
                    'reproduce it exactly for 3 to 5', d.DEGREES[0], d.DEGREES[1]),
    'knot_spacing': Param(d.KNOT_SPACING, 'spacing of the B-spline knots, also of '
                          'the command points [s]; at least 2 control periods', 0.001, 0.2),
    'discretization': Param(d.DISCRETIZATION, 'hold of Eq. 10: zoh (the paper) or foh (exact '
                            'for motors that move linearly between samples)',
                            choices=d.DISCRETIZATIONS),
    'max_points': shared('max_points', 'most points of a reference, and most control periods it '
                                       'may span'),
    'command_cache_size': Param(d.COMMAND_CACHE_SIZE, 'commands of recent references kept by '
                                'content, so a move seen before (a station to station move) is '
                                'commanded without solving Eq. 8 again; 0: off', 0, 4096,
                                read_only=True),
    'motor_max_velocity': Param(5.0, 'largest motor speed a command may need [rad/s]', 0.001,
                                1000.0, read_only=True),
    'motor_max_acceleration': Param(200.0, 'largest motor acceleration a command may need '
                                    '[rad/s^2]', 0.001, 1e6, read_only=True),
    'payload_mass': shared('payload_mass', 'payload (wafer) at the blade now [kg]; set it when a '
                                           'wafer is picked or placed: the next command uses it'),
    # K_r, B_r of Eq. 5: the identification file's at start; model_estimator may set them
    'radial_stiffness': Param(None, 'K_r of Eq. 5 [N m/rad]; not set: identification_file\'s '
                              '(model.radial_stiffness), set at start; the next command uses '
                              'a new value', *_K[:2], value_type=float),
    'radial_damping': Param(None, 'B_r of Eq. 5 [N m s/rad]; not set: identification_file\'s '
                            '(model.radial_damping), set at start; the next command uses a new '
                            'value', *_B[:2], value_type=float),
    'delivery_timeout': shared('delivery_timeout', 'a command is published only once the command '
                                                   'publisher has matched its subscribers '
                                                   '(frogleg_ros.ros.delivery); it is held this '
                                                   'long for them, then refused and nothing '
                                                   'moves [s]'),
    'base_frame': shared('base_frame', "the robot's base frame: references must be in it (or "
                                       'have an empty frame_id); commands carry it'),
    'executor_priority': shared('executor_priority', 'SCHED_FIFO priority of the thread that '
                                'computes the commands, a stop\'s or preemption\'s replacement '
                                'within its handoff_lead on a loaded machine; 1-99, 0: normal '
                                'scheduling (doc/stopping.md)'),
}

PLANT: dict[str, Param] = {
    'control_period': shared('control_period', 'period of the simulated control loop and of the '
                                               'sensor samples [s]'),
    'mode': Param('realtime', 'realtime: samples paced by the wall clock, stamped with the ROS '
                  'clock; fast: simulated time from 0, published on /clock, faster than real '
                  'time while a command runs', choices=MODES, read_only=True),
    'real_time_factor': Param(0.0, 'fast mode: largest speed-up over real time while a command '
                              'is active or pending (0: as fast as it can); idle, it runs at '
                              'real-time pace', 0.0, 1e4),
    'initial_r': Param(0.22, 'blade r at start, at rest [m]', 'r_min', 'r_max', read_only=True),
    'initial_theta': Param(0.0, 'blade theta at start [rad]', -2.0 * math.pi, 2.0 * math.pi,
                           read_only=True),
    **{f'coupling_stiffness_{i}': Param('coupling_stiffness', f'true stiffness of coupling {i} '
                                        '[N m/rad] (default: robot.coupling_stiffness); changes '
                                        'at run time (a drift) take effect from the next sample',
                                        _K[0], _K[1]) for i in (1, 2)},
    **{f'coupling_damping_{i}': Param('coupling_damping', f'true damping of coupling {i} '
                                      '[N m s/rad] (default: robot.coupling_damping); changes at '
                                      'run time take effect from the next sample', _B[0], _B[1])
       for i in (1, 2)},
    'coriolis': Param(True, 'simulate the Coriolis and centrifugal terms', read_only=True),
    'magnetic_law': Param(False, 'coupling torque (k/p) sin(p delta) (16 pole pairs) instead of '
                          'k delta', read_only=True),
    'position_noise': Param(0.0, 'std of the noise on blade r (blade_pose) [m]', 0.0, 0.01,
                            read_only=True),
    'accel_noise': Param(0.0, 'std of the noise on blade_imu linear_acceleration x, y [m/s^2]',
                         0.0, 100.0, read_only=True),
    'angle_noise': Param(0.0, 'std of the noise on the retainer angles (joint_states) [rad]',
                         0.0, 0.1, read_only=True),
    'seed': Param(0, 'seed of the noise generator', 0, 2**31 - 1, read_only=True),
    'payload_mass': shared('payload_mass', 'payload (wafer) at the blade of the true robot now '
                                           '[kg]; changes at run time (a wafer picked or placed) '
                                           'take effect from the next sample'),
    'realtime_priority': Param(DEFAULT_REALTIME_PRIORITY, 'realtime mode: SCHED_FIFO priority '
                               'of the sampling thread, 1-99 (0: normal scheduling); without '
                               'the permission for it (root, CAP_SYS_NICE or an rtprio limit) '
                               'the plant warns and runs at normal priority', 0, 99,
                               read_only=True),
    'max_points': shared('max_points', 'most points a command may have'),
    'base_frame': shared('base_frame', "the robot's base frame, blade_pose's frame_id"),
    'executor_priority': shared('executor_priority', 'realtime mode: SCHED_FIFO priority of '
                                'the thread that takes the commands, so a replacement is '
                                'taken before its handoff on a loaded machine; at most '
                                'realtime_priority - 1 (with realtime_priority 0: normal '
                                'scheduling); 0: normal scheduling (doc/stopping.md)'),
}

MODEL_ESTIMATOR: dict[str, Param] = {
    'control_period': shared('control_period', "period of the plant's samples (joint_states, "
                                               'blade_imu) [s]'),
    'apply': Param(False, 'set each estimate that passes the rules on the compensator '
                   '(radial_stiffness, radial_damping, payload_mass), between moves'),
    'compensator': Param('compensator', 'node name of the compensator whose model is estimated '
                         '(relative: in this namespace); its set_parameters service is used',
                         read_only=True),
    'settle_tail': Param(0.2, 'samples this long after a command\'s end belong to its move '
                         '(its settling) [s]', 0.0, 10.0, read_only=True),
    'forgetting': Param(d.FORGETTING, 'weight of the past per move, in (0, 1]; 1 never '
                        'forgets, 0.9 follows a drift over about ten moves', 0.01, 1.0,
                        read_only=True),
    'max_stiffness_std': Param(d.MAX_STIFFNESS_STD, 'largest relative std of K_r '
                               'applied', 1e-6, 10.0, read_only=True),
    'max_damping_std': Param(d.MAX_DAMPING_STD, 'largest relative std of B_r '
                             'applied', 1e-6, 10.0, read_only=True),
    'max_payload_std': Param(d.MAX_PAYLOAD_STD, 'largest std of the payload applied '
                             '[kg]', 1e-6, 10.0, read_only=True),
    'max_stiffness_step': Param(d.MAX_STIFFNESS_STEP, 'largest relative change of K_r '
                                'per update (a sensor fault looks like a huge one)', 1e-6,
                                10.0, read_only=True),
    'max_damping_step': Param(d.MAX_DAMPING_STEP, 'largest relative change of B_r '
                              'per update', 1e-6, 10.0, read_only=True),
    'max_payload_step': Param(d.MAX_PAYLOAD_STEP, 'largest change of the payload per '
                              'update [kg]', 1e-6, 100.0, read_only=True),
    'payload_departure': Param(d.PAYLOAD_DEPARTURE, 'an estimated payload this far from '
                               'the compensator\'s payload_mass two moves in a row is an ERROR '
                               '(a wafer lost or left); it is not applied [kg]', 1e-6, 100.0,
                               read_only=True),
    'service_timeout': Param(2.0, 'the compensator\'s answer to a set is awaited this long, '
                             'then the estimate is refused [s]', 0.01, 60.0),
}

#: recorder ``topics`` by default; relative names resolve under the node namespace.
#: ``/parameter_events``: when the compensator's model changed (report shows the estimates
#: model_estimator applied).
RECORDED_TOPICS = ('goal', 'reference', 'command', 'joint_states', 'blade_pose', 'blade_imu',
                   '/diagnostics', '/parameter_events')
#: recorder ``flush_period`` by default, s. A ``kill -9`` loses what was taken since the last
#: flush plus what waits in the subscription queues: with 0.25 s the loss stays under 0.5 s
#: at 4 topics x 1 kHz (benchmarks/bench_recorder_crash.py).
FLUSH_PERIOD = 0.25
#: replay ``clock``: ``/clock`` publishing frequency between messages, Hz (``ros2 bag play
#: --clock`` default).
CLOCK_FREQUENCY = 40.0


def bag_directory_name() -> str:
    """The recorder's default ``output``: ``bags/frogleg_<local date and time>`` (as
    ``ros2 bag record`` names its ``rosbag2_YYYY_MM_DD-HH_MM_SS``), computed when declared."""
    return time.strftime('bags/frogleg_%Y_%m_%d-%H_%M_%S')


#: how doc/interfaces.md shows it
bag_directory_name.shown = 'bags/frogleg_YYYY_MM_DD-HH_MM_SS'


RECORDER: dict[str, Param] = {
    'topics': Param(RECORDED_TOPICS, 'topics to record; relative names resolve under the node '
                    'namespace, remaps apply', read_only=True, array_of=str),
    'output': Param(bag_directory_name, 'bag directory to create (must not exist or be empty)',
                    read_only=True),
    'max_bag_duration': Param(0.0, 'split the bag into a new file after this many seconds of '
                              'messages (as ros2 bag record --max-bag-duration); 0: no split',
                              0.0, 1e9, read_only=True),
    'max_bag_size': Param(0, 'split the bag into a new file when one reaches this many bytes '
                          '(as ros2 bag record --max-bag-size); 0: no split', 0, 2**62,
                          read_only=True),
    'flush_period': Param(FLUSH_PERIOD, 'longest time between flushes to disk, s (what a crash '
                          'can lose)', 0.001, 10.0, read_only=True),
}

REPLAY: dict[str, Param] = {
    'bag': Param('', 'bag directory or .mcap file to play', read_only=True),
    'rate': Param(1.0, 'playback speed factor (2.0 = twice as fast)', 0.001, 1000.0,
                  read_only=True),
    'topics': Param(None, 'topics to play (as recorded, e.g. /joint_states); empty for all',
                    read_only=True, array_of=str),
    'loop': Param(False, 'start over at the end of the bag', read_only=True),
    'clock': Param(False, f'publish /clock from bag time ({CLOCK_FREQUENCY:g} Hz and before '
                   'every message)', read_only=True),
    'wait_for_subscribers': Param(False, 'hold playback until every topic has a subscriber',
                                  read_only=True),
}

#: node name -> its table.
TABLES = {'trajectory_generator': TRAJECTORY_GENERATOR, 'compensator': COMPENSATOR,
          'plant': PLANT, 'model_estimator': MODEL_ESTIMATOR, 'recorder': RECORDER,
          'replay': REPLAY}
