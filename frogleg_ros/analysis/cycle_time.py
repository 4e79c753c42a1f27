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

"""What the controllers buy in cycle time: move-and-settle against Eq. 11 scaled, pure numpy.

The 220 -> 580 mm move and its reverse are planned with Eq. 11's velocity and with its
acceleration and jerk multiplied by each scale (optionally the velocity too); every controller
compensates them and the simulated robot runs them. A move's move-and-settle time is the
reference's motion time plus the settle time (:func:`frogleg_ros.analysis.settling.settle_time`, to
10 um). A command that needs
more than the motors can do (:data:`MOTOR_MAX_VELOCITY`, :data:`MOTOR_MAX_ACCELERATION`, the
compensator's defaults, checked on the 1 kHz samples) does not count. The headline is each
controller's shortest move-and-settle time over the scales (mean of the two directions), a
wafer robot's throughput figure.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from frogleg_ros.analysis.experiment import run_move
from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.execution.simulated_robot import PlantParameters
from frogleg_ros.planning.trajectory import MotionLimits, plan_move, RADIAL_LIMITS, sample

__all__ = ['SCALES', 'MOVES', 'CONTROLLERS', 'MOTOR_MAX_VELOCITY', 'MOTOR_MAX_ACCELERATION',
           'scaled_limits', 'motor_peaks', 'cycle_time_study', 'headline']

#: Multipliers of Eq. 11's acceleration and jerk.
SCALES = (1.0, 1.5, 2.0, 3.0)
#: The full-range extension and its retraction [m].
MOVES = ((0.22, 0.58), (0.58, 0.22))
CONTROLLERS = ('ltv', 'ltv_coriolis', 'zv', 'zvd', 'ei', 'lti220', 'lti400', 'lti580', 'none')
#: The compensator's default motor limits [rad/s], [rad/s^2].
MOTOR_MAX_VELOCITY = 5.0
MOTOR_MAX_ACCELERATION = 200.0


def scaled_limits(scale: float, base: MotionLimits = RADIAL_LIMITS,
                  velocity: bool = False) -> MotionLimits:
    """Eq. 11 with acceleration and jerk (and with ``velocity``, the velocity too) multiplied
    by ``scale``."""
    return MotionLimits(base.max_velocity * (scale if velocity else 1.0),
                        base.max_acceleration * scale, base.max_jerk * scale)


def motor_peaks(motor: np.ndarray, dt: float) -> tuple[float, float]:
    """Largest |velocity| [rad/s] and |acceleration| [rad/s^2] of (N, 2) motor samples."""
    v = np.diff(motor, axis=0) / dt
    a = np.diff(v, axis=0) / dt
    return float(np.max(np.abs(v))), float(np.max(np.abs(a)))


def cycle_time_study(model: FrogLegModel, plant: PlantParameters,
                     scales: Sequence[float] = SCALES, controllers: Sequence[str] = CONTROLLERS,
                     moves=MOVES, progress: Callable[[str], None] | None = None,
                     velocity: bool = False) -> list[dict]:
    """Move-and-settle time of every controller, move and scale.

    :param velocity: scale Eq. 11's velocity too (the 220-580 mm move is mostly at 0.2 m/s,
        so acceleration and jerk alone shorten it little).

    :returns: rows ``{'scale', 'start', 'goal', 'controller', 'motion_s', 'settle_s',
        'move_and_settle_s', 'rms_um', 'motor_velocity', 'motor_acceleration',
        'within_motor_limits'}``; ``settle_s`` and ``move_and_settle_s`` are None if the
        blade did not settle within the record.
    """
    rows = []
    comps = [FeedforwardController(model, c, dt=plant.dt) for c in controllers]
    for scale in scales:
        limits = scaled_limits(scale, velocity=velocity)
        for start, goal in moves:
            traj = sample(plan_move(start, goal, limits), plant.dt, 0.5)
            for comp in comps:
                if progress:
                    progress(f'{scale:g}x {start * 1e3:.0f}->{goal * 1e3:.0f} {comp.spec.key}')
                res = run_move(plant, comp, start, goal, limits)
                vel, acc = motor_peaks(comp.command(traj.position, 0.0), plant.dt)
                settle = res.settle
                rows.append({
                    'scale': scale, 'start': start, 'goal': goal, 'controller': comp.spec.key,
                    'motion_s': res.motion_end, 'settle_s': settle,
                    'move_and_settle_s': None if settle is None else res.motion_end + settle,
                    'rms_um': res.rms * 1e6, 'motor_velocity': vel, 'motor_acceleration': acc,
                    'within_motor_limits': vel <= MOTOR_MAX_VELOCITY
                    and acc <= MOTOR_MAX_ACCELERATION})
    return rows


def headline(rows: Sequence[dict]) -> dict[str, dict]:
    """Each controller's shortest mean (over the moves) move-and-settle time [s] and the
    scale that gives it, counting only scales where every move settled within the motors'
    limits. ``{key: {'move_and_settle_s': s or None, 'scale': x or None}}``."""
    out: dict[str, dict] = {}
    for key in dict.fromkeys(r['controller'] for r in rows):
        best = (None, None)
        for scale in dict.fromkeys(r['scale'] for r in rows):
            cells = [r for r in rows if r['controller'] == key and r['scale'] == scale]
            if all(c['move_and_settle_s'] is not None and c['within_motor_limits']
                   for c in cells):
                mean = float(np.mean([c['move_and_settle_s'] for c in cells]))
                if best[0] is None or mean < best[0]:
                    best = (mean, scale)
        out[key] = {'move_and_settle_s': best[0], 'scale': best[1]}
    return out
