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

"""Trajectory points as arrays, the form every stage hands on (pure numpy).

:class:`Points` are a trajectory's points from its start: the reference's (joints
:data:`~frogleg_ros.core.messages.REFERENCE_JOINTS`) as planning makes them, the command's
(:data:`~frogleg_ros.core.messages.COMMAND_JOINTS`) as compensation makes them, a received
``JointTrajectory``'s. :class:`StampedPoints` are a received trajectory
(:func:`~frogleg_ros.core.messages.trajectory_to_arrays`): its :class:`Points` with the
message's start stamp and frame. :func:`readonly` and :func:`readonly_points` freeze arrays
that are kept and shared; :data:`STEP_ROUNDING` is the slack every count of control periods
in a span takes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ['Points', 'STEP_ROUNDING', 'StampedPoints', 'readonly', 'readonly_points']

#: Relative slack on span / dt, so a span that is a whole number of control periods, give or
#: take rounding, gains no extra sample.
STEP_ROUNDING = 1e-9


class Points(NamedTuple):
    """Trajectory points as arrays: times from the trajectory's start [s] and the joints'
    states.

    :ivar t: (K,) strictly increasing times from the trajectory start [s].
    :ivar p: (K, J) positions, joints in the order of
        :data:`~frogleg_ros.core.messages.REFERENCE_JOINTS` (reference) or
        :data:`~frogleg_ros.core.messages.COMMAND_JOINTS` (command).
    :ivar v, a: (K, J) velocities and accelerations; None where a received trajectory gives
        none (planning and compensation always give both).
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray | None
    a: np.ndarray | None


@dataclass(frozen=True)
class StampedPoints:
    """A received trajectory: its points and its message's envelope.

    :ivar start: header stamp [s] (0: start on arrival); the plant's executor takes it in its
        own time base.
    :ivar points: the points, joints in the requested order.
    :ivar frame_id: header frame_id.
    """

    start: float
    points: Points
    frame_id: str = ''


def readonly(values: ArrayLike) -> NDArray[np.float64]:
    """Return a float64 copy of ``values`` that cannot be written to."""
    out = np.array(values, dtype=np.float64)
    out.setflags(write=False)
    return out


def readonly_points(points: Points) -> Points:
    """``points`` as float64 copies the caller cannot change (a missing v or a stays None)."""
    return Points(*(None if array is None else readonly(array) for array in points))
