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

"""Property-based tests (hypothesis) of the validators of goals, references and commands.

Whatever arrives, a message either passes validation and can be executed (planned,
compensated, scheduled, with every sample finite and inside the workspace), or is refused with
a ValueError that says what is wrong. Nothing else may happen: no other exception, no
non-finite sample, no command that leaves the workspace after the check passed.
"""

import math
import os

from hypothesis import event, given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
from trajectory_msgs.msg import JointTrajectory

from frogleg_ros.compensation.fbs import FBSSettings
from frogleg_ros.compensation.feedforward import command_points, ControllerSpec
from frogleg_ros.compensation.motor_limits import check_motor_limits, MotorLimitError
from frogleg_ros.core.messages import (arrays_to_trajectory, COMMAND_JOINTS, REFERENCE_JOINTS,
                                       trajectory_to_arrays, TrajectoryError)
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.execution.command_executor import CommandExecutor
from frogleg_ros.execution.execution_rules import (lead_in_violation, workspace_phi_limits,
                                                   workspace_violation)
from frogleg_ros.planning.reference import goal_to_polar, plan_goal, reference_points

MODEL = FrogLegModel()
D = MODEL.description
LIMITS = workspace_phi_limits(MODEL)
PHI0 = MODEL.half_angle(0.22)
MAX_POINTS = 8
# CI (CI=true) draws the same examples every run, so a landing never hangs on the luck of a
# draw; elsewhere every run draws new ones, which is how a developer finds new failures
SETTINGS = settings(max_examples=80, deadline=None, database=None,
                    derandomize=bool(os.environ.get('CI')),
                    suppress_health_check=[HealthCheck.too_slow])

# any float, the awkward ones included
ANY = st.floats(allow_nan=True, allow_infinity=True, width=64)
# radii around the workspace [0.22, 0.58] m, and some far outside it
RADII = st.one_of(st.floats(0.15, 0.65), ANY)


def refused(exc: Exception) -> bool:
    """A refusal that says something: a ValueError with a message of a few words."""
    return isinstance(exc, ValueError) and len(str(exc).split()) >= 3


# ---------------------------------------------------------------------- goals
@st.composite
def goals(draw):
    """(x, y): a blade radius around the workspace at any angle, or any two floats."""
    if draw(st.booleans()):
        r, theta = draw(st.floats(0.15, 0.65)), draw(st.floats(-math.pi, math.pi))
        return r * math.cos(theta), r * math.sin(theta)
    return draw(ANY), draw(st.one_of(st.floats(-0.7, 0.7), ANY))


@SETTINGS
@given(goal=goals())
def test_a_goal_is_planned_inside_the_workspace_or_refused_with_a_reason(goal):
    x, y = goal
    try:
        r, theta = goal_to_polar(x, y, D)
    except ValueError as exc:
        assert refused(exc)
        assert 'not finite' in str(exc) or 'outside the workspace' in str(exc)
        assert not (math.isfinite(x) and math.isfinite(y)
                    and D.r_min <= math.hypot(x, y) <= D.r_max)
        event('refused')
        return
    event('planned')
    assert D.r_min <= r <= D.r_max and -math.pi <= theta <= math.pi
    assert r == pytest.approx(math.hypot(x, y), abs=1e-9)
    for move in plan_goal((0.40, 0.0), (r, theta)):
        t, p, v, a = reference_points(move, 0.5)
        assert np.all(np.isfinite(p)) and np.all(np.diff(t) > 0)
        assert D.r_min - 1e-9 <= p[:, 0].min() and p[:, 0].max() <= D.r_max + 1e-9


# ---------------------------------------------------------------------- the whole chain
@SETTINGS
@given(start=st.tuples(st.floats(0.18, 0.62), st.floats(-3.0, 3.0)),
       goal=st.tuples(st.floats(0.18, 0.62), st.floats(-3.0, 3.0)),
       controller=st.sampled_from(['ltv', 'none', 'lti:0.3']))
def test_a_planned_reference_is_compensated_and_executed_or_refused_with_a_reason(
        start, goal, controller):
    """reference (as the generator plans it, from anywhere near the workspace) -> command
    (compensator) -> the plant's workspace check and executor."""
    for move in plan_goal(start, goal):
        msg = arrays_to_trajectory(0.0, REFERENCE_JOINTS, *reference_points(move, 0.3))
        ref = trajectory_to_arrays(msg, REFERENCE_JOINTS).points
        r = ref.p[:, 0]
        inside = D.r_min - 1e-9 <= r.min() and r.max() <= D.r_max + 1e-9
        try:
            points = command_points(MODEL, ref, ControllerSpec.parse(controller),
                                    FBSSettings(), 0.001)
            check_motor_limits(points, 5.0, 200.0)
        except ValueError as exc:
            assert refused(exc)
            # a move inside the workspace is never refused for leaving it
            assert not (inside and 'workspace' in str(exc)), str(exc)
            event(f'refused: {type(exc).__name__}')
            continue
        assert inside, 'a reference outside the workspace was compensated'
        cmd = trajectory_to_arrays(arrays_to_trajectory(0.0, COMMAND_JOINTS, *points),
                                   COMMAND_JOINTS)
        assert workspace_violation(cmd.points, LIMITS, MODEL) is None
        executor = CommandExecutor(cmd.points.p[0])
        executor.add(cmd, now=0.0)
        motors = executor.motor_at(np.arange(0.0, cmd.points.t[-1], 0.001))
        assert np.all(np.isfinite(motors))
        event('executed')


# ---------------------------------------------------------------------- trajectory messages
@st.composite
def trajectories(draw, joints, positions, rates):
    """A JointTrajectory: half of them well formed (the right joints, 1 to MAX_POINTS points,
    increasing times, finite values: each joint's from its strategy in ``positions``), the
    others malformed in any of the ways the validator checks (names, no or too many points,
    times, widths, non-finite values)."""
    joints = list(joints)
    if draw(st.booleans()):
        names = draw(st.sampled_from([joints, joints[::-1]]))
        n = draw(st.integers(1, MAX_POINTS))
        steps = draw(st.lists(st.floats(0.05, 1.0), min_size=n, max_size=n))
        t = np.cumsum(steps) - steps[0] + draw(st.sampled_from([0.0, 0.1]))
        width = len(joints)
        values, derivatives = list(positions), rates
    else:
        names = draw(st.one_of(st.just(joints), st.lists(st.sampled_from(joints + ['elbow']),
                                                         max_size=3)))
        n = draw(st.integers(0, MAX_POINTS + 2))
        t = np.array(draw(st.lists(st.one_of(st.floats(-1.0, 3.0), ANY), min_size=n,
                                   max_size=n)))
        width = draw(st.sampled_from([len(joints), len(joints) - 1]))
        values = [st.one_of(x, ANY) for x in positions]
        derivatives = st.one_of(rates, ANY)

    def column(strategies):
        return np.array([[draw(strategies[j]) for j in range(width)] for _ in range(n)]
                        ).reshape(n, width)

    kind = draw(st.sampled_from(['p', 'pv', 'pva']))
    p = column(values)
    v = column([derivatives] * width) if 'v' in kind else None
    a = column([derivatives] * width) if 'a' in kind else None
    msg = JointTrajectory()
    msg.joint_names = names
    if n:
        with np.errstate(invalid='ignore'):    # times a message cannot carry: 0 or 1e6 s
            times = np.nan_to_num(t, nan=0.0, posinf=1e6, neginf=0.0).clip(0.0, 1e6)
        msg.points = arrays_to_trajectory(0.0, joints, times, p, v, a).points
    return msg


def validated(msg, joints):
    """The validator's verdict: the arrays, or None after checking the refusal's reason."""
    try:
        return trajectory_to_arrays(msg, joints, MAX_POINTS)
    except TrajectoryError as exc:
        assert refused(exc)
        event('refused: malformed')
        return None


@SETTINGS
@given(msg=trajectories(REFERENCE_JOINTS, (st.floats(0.2, 0.6), st.floats(-4.0, 4.0)),
                        st.floats(-0.05, 0.05)),
       controller=st.sampled_from(['ltv', 'none']))
def test_a_reference_is_compensated_within_the_motor_limits_or_refused_with_a_reason(
        msg, controller):
    ref = validated(msg, REFERENCE_JOINTS)
    if ref is None:
        return
    ref = ref.points
    assert np.all(np.isfinite(ref.p)) and np.all(np.diff(ref.t) > 0) and ref.t[0] >= 0
    try:
        points = command_points(MODEL, ref, ControllerSpec(controller), FBSSettings(), 0.001,
                                max_samples=10_000)
        check_motor_limits(points, 5.0, 200.0)
    except MotorLimitError as exc:
        assert 'motor_max_' in str(exc)
        event('refused: motor limits')
        return
    except ValueError as exc:
        assert refused(exc)
        event('refused: ' + ('workspace' if 'workspace' in str(exc) else 'other'))
        return
    event('compensated')
    # executable: finite points the plant would accept into the workspace
    assert all(np.all(np.isfinite(x)) for x in points)
    assert D.r_min - 1e-9 <= ref.p[:, 0].min() and ref.p[:, 0].max() <= D.r_max + 1e-9


@SETTINGS
@given(msg=trajectories(COMMAND_JOINTS, (st.floats(0.7, 1.6), st.floats(-1.6, -0.7)),
                        st.floats(-2.0, 2.0)))
def test_a_command_is_executed_inside_the_workspace_or_refused_with_a_reason(msg):
    traj = validated(msg, COMMAND_JOINTS)
    if traj is None:
        return
    executor = CommandExecutor(np.array([PHI0, -PHI0]))
    # the plant's two workspace checks: the command's points, then its lead-in from the motors
    violation = (workspace_violation(traj.points, LIMITS, MODEL)
                 or lead_in_violation(traj.points,
                                      [x[0] for x in executor.state_at(np.zeros(1))],
                                      LIMITS, MODEL))
    if violation is not None:
        assert 'leaves the workspace' in violation
        event('refused: workspace')
        return
    event('executed')
    scheduled = executor.add(traj, now=0.0)
    t = np.arange(0.0, float(scheduled.t[-1]) + 0.01, 0.001)
    motors = executor.motor_at(t)
    assert np.all(np.isfinite(motors))
    phi = 0.5 * (motors[:, 0] - motors[:, 1])
    # the check samples every 1 ms as the plant does: no sample leaves the limits
    assert np.all(phi >= LIMITS[0] - 1e-12) and np.all(phi <= LIMITS[1] + 1e-12)
