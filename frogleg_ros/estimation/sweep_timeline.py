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

"""The identification experiment as one timeline of commands, pure numpy.

The sweeps of Section 4.2 (Eq. 6) at several poses are played as a chain of commands, each
starting one control period after the previous one's last point, so that the robot is never
idle between them: a jerk-limited move to the next pose (Eq. 11 limits) and a rest of
``move_settle``, then the chirp about that pose (:func:`frogleg_ros.estimation.identification.
chirp_command`, with its own settle), then the next move, and at the end a move back to
where the arm started. Every command is on the control-period grid, positions only (the motors
move linearly between samples), and starts and ends at rest, so its first point is where the
previous one left the motors.

:func:`timeline` builds the segments; :func:`simulate_timeline` plays them in-process on the
simulated robot exactly as the plant node executes them, for studies and tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from frogleg_ros.core.model import FrogLegModel, motor_angles
from frogleg_ros.estimation.identification import chirp_command, SweepSettings
from frogleg_ros.planning.trajectory import MotionLimits, plan_move, RADIAL_LIMITS, sample

__all__ = ['MOVE_SETTLE', 'Segment', 'timeline', 'simulate_timeline', 'sweep_poses']

#: Rest after each move between poses before its sweep starts [s]: the move's residual
#: vibration (tens of um after a 20 mm move) decays by exp(-zeta omega t), ~1e-4 at 1 s.
MOVE_SETTLE = 1.0


@dataclass(frozen=True)
class Segment:
    """One command of the timeline.

    :param kind: ``'move'`` or ``'sweep'``.
    :param r: the pose the segment ends at (a move) or sweeps about (a sweep) [m].
    :param motor: (N, 2) motor angles [rad], one per control period from the segment's start.
    :param dphi: a sweep's delta q_r,d per sample [rad] (None for a move).
    """

    kind: str
    r: float
    motor: np.ndarray
    dphi: np.ndarray | None = None


def sweep_poses(poses: Sequence[float], fig4_poses: Sequence[float] = ()) -> list[float]:
    """The poses in the order they are swept: the identification poses first (so K_r, B_r are
    known before the Fig. 4 sweeps end), then the other Fig. 4 poses, each once [m]."""
    return list(dict.fromkeys([float(p) for p in poses] + [float(p) for p in fig4_poses]))


def timeline(model: FrogLegModel, poses: Sequence[float], settings: SweepSettings,
             start_r: float, theta: float = 0.0, move_settle: float = MOVE_SETTLE,
             limits: MotionLimits = RADIAL_LIMITS, return_to: float | None = None
             ) -> list[Segment]:
    """Moves and sweeps through ``poses``, starting with the blade at rest at ``start_r``.

    :param model: the robot model (r <-> phi).
    :param poses: sweep poses in order [m]; :param settings: the sweep (dt, chirp, settle).
    :param theta: the blade direction held throughout [rad].
    :param move_settle: rest after each move [s]; :param limits: r limits of the moves.
    :param return_to: where to move at the end (None: no move; default use: ``start_r``).
    :returns: the segments; consecutive ones join at rest at the same motor angles.
    :raises ValueError: if ``move_settle`` is negative.
    """
    if move_settle < 0:
        raise ValueError(f'move_settle = {move_settle!r} s must be >= 0')
    dt = settings.dt
    chirp = np.tile(chirp_command(settings), int(settings.averages))
    out: list[Segment] = []
    r_prev = float(start_r)

    def move(r: float) -> None:
        traj = sample(plan_move(r_prev, r, limits), dt, move_settle)
        out.append(Segment('move', r, motor_angles(model.half_angle(traj.position), theta)))

    for r in poses:
        r = float(r)
        if abs(r - r_prev) > 1e-9:
            move(r)
        phi0 = float(model.half_angle(r))
        out.append(Segment('sweep', r, motor_angles(phi0 + chirp, theta), chirp))
        r_prev = r
    if return_to is not None and abs(float(return_to) - r_prev) > 1e-9:
        move(float(return_to))
    return out


def simulate_timeline(robot, segments: Sequence[Segment]) -> list[np.ndarray]:
    """Play the segments on ``robot`` (a
    :class:`~frogleg_ros.execution.simulated_robot.SimulatedRobot` at rest where the first segment
    starts) back to back, as the plant node does: segment i + 1 starts one period after segment i's
    last point, the motors holding that point.

    :returns: per sweep segment, in order, the blade radial acceleration at its samples
        (sample k at the segment's start + k dt) [m/s^2].
    """
    motor = np.concatenate([s.motor for s in segments])
    # the first point is where the motors are: one period held there, then the rest, so
    # that meas[j] is the state at motor[j]'s time, as the plant's sample at that stamp
    accel = robot.run(motor).accel_radial
    out, k = [], 0
    for s in segments:
        n = s.motor.shape[0]
        if s.kind == 'sweep':
            out.append(accel[k:k + n])
        k += n
    return out
