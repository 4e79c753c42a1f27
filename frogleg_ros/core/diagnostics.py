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

"""The /diagnostics protocol between the nodes and the tools, pure Python.

Each node publishes one ``diagnostic_msgs/DiagnosticStatus`` per event (doc/interfaces.md,
"/diagnostics") with these keys; values are strings. Stamps are ROS times written as
``<sec>.<nanosec, 9 digits>``, exactly the ``header.stamp`` they name:
:func:`format_stamp` writes one from integer nanoseconds and :func:`parse_stamp` reads it back
to the same integer (a float would lose the nanoseconds of a wall-clock stamp).
"""

from __future__ import annotations

__all__ = ['COMMAND_STAMP', 'COMPUTE_MS', 'CONTROLLER', 'DURATION', 'ESTIMATE_KEYS', 'HANDOFF',
           'KIND', 'KIND_APPLIED', 'KIND_ESTIMATE', 'KIND_PREEMPT', 'KIND_STOP', 'KIND_SWEEP',
           'MOVES', 'PAYLOAD_MASS', 'POINTS', 'RADIAL_DAMPING', 'RADIAL_STIFFNESS', 'RADIUS',
           'REFERENCE_STAMP', 'REPLACES', 'REQUEST', 'SAMPLES', 'SHIFT', 'START', 'format_stamp',
           'parse_stamp', 'stamp_ns']

_NS = 1_000_000_000

#: compensator: the controller key (``ltv``, ``lti400``, ``none``) that handled a reference.
CONTROLLER = 'controller'
#: compensator: the ``header.stamp`` of the reference a status is about.
REFERENCE_STAMP = 'reference_stamp'
#: compensator: time to compute the command [ms].
COMPUTE_MS = 'compute_ms'
#: compensator, plant: points of the published or accepted command.
POINTS = 'points'
#: plant: the ``header.stamp`` of the command a status is about.
COMMAND_STAMP = 'command_stamp'
#: plant: when the command is executed (ROS time, a stamp).
START = 'start'
#: plant: how much later than its stamp the command is executed [s].
SHIFT = 'shift'
#: plant: the command's duration [s].
DURATION = 'duration'
#: identify: what a status announces, ``sweep`` (:data:`KIND_SWEEP`).
KIND = 'kind'
KIND_SWEEP = 'sweep'
#: identify: the sweep's pose r [m].
RADIUS = 'r'
#: identify: the sweep's samples.
SAMPLES = 'samples'
#: model_estimator: a status with an estimate (``kind``), and one that says it was applied.
KIND_ESTIMATE = 'estimate'
KIND_APPLIED = 'estimate_applied'
#: model_estimator: K_r [N m/rad], B_r [N m s/rad], the payload [kg] and their standard
#: deviations (the compensator's parameter names, and ``<name>_std``).
RADIAL_STIFFNESS = 'radial_stiffness'
RADIAL_DAMPING = 'radial_damping'
PAYLOAD_MASS = 'payload_mass'
ESTIMATE_KEYS = (RADIAL_STIFFNESS, RADIAL_DAMPING, PAYLOAD_MASS)
#: model_estimator: moves the estimate comes from.
MOVES = 'moves'
#: trajectory_generator: a stop (``kind`` :data:`KIND_STOP`) or a preemption
#: (:data:`KIND_PREEMPT`), when it was requested and its handoff instant (stamps).
KIND_STOP = 'stop'
KIND_PREEMPT = 'preempt'
REQUEST = 'request'
HANDOFF = 'handoff'
#: compensator, plant: the stamp of the command a replacement replaces.
REPLACES = 'replaces'


def stamp_ns(stamp) -> int:
    """A ``builtin_interfaces/Time`` (anything with ``sec`` and ``nanosec``) in nanoseconds."""
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def format_stamp(ns: int) -> str:
    """A ROS time [ns] as ``<sec>.<nanosec:09d>``, the ``sec``/``nanosec`` of its Time.

    :param ns: integer nanoseconds (negative: a Time with negative ``sec``).
    """
    sec, nanosec = divmod(int(ns), _NS)
    return f'{sec}.{nanosec:09d}'


def parse_stamp(text: str) -> int:
    """Read a stamp written by :func:`format_stamp` back to integer nanoseconds, exactly.

    Fewer than 9 fractional digits are read as decimals (``'12.5'`` is 12.5 s).

    :raises ValueError: if ``text`` is not ``<integer>[.<up to 9 digits>]``.
    """
    sec, _, frac = str(text).strip().partition('.')
    if not (sec.lstrip('-').isdigit() and (frac.isdigit() or not frac) and len(frac) <= 9):
        raise ValueError(f'stamp {text!r} is not <sec>.<nanosec>; write it with format_stamp')
    return int(sec) * _NS + int(frac.ljust(9, '0'))
