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

"""The defaults, bounds and choices that a library module and a node parameter share, pure
Python.

Each is defined here once, named as its parameter (``handoff_lead`` is :data:`HANDOFF_LEAD`):
the module that uses it (a dataclass field's or a keyword's default) and the parameter
table that declares it (:mod:`frogleg_ros.ros.parameters`) both read it from here, so the
table need not import the stages for their defaults. SI units: m, rad, s, kg.
"""

from __future__ import annotations

__all__ = ['ANGLE_TOLERANCE', 'COMMAND_CACHE_SIZE', 'CONTROLLER', 'CONTROLLERS', 'DEGREE',
           'DEGREES', 'DISCRETIZATION', 'DISCRETIZATIONS', 'FORGETTING', 'HANDOFF_LEAD',
           'KNOT_SPACING',
           'LOST_AFTER', 'MAX_DAMPING_STD', 'MAX_DAMPING_STEP', 'MAX_HANDOFF_LEAD',
           'MAX_PAYLOAD_STD', 'MAX_PAYLOAD_STEP', 'MAX_STIFFNESS_STD', 'MAX_STIFFNESS_STEP',
           'MIN_HANDOFF_LEAD', 'PAYLOAD_DEPARTURE', 'POSITION_TOLERANCE', 'REST_TIME',
           'REST_VELOCITY', 'STATE_TIMEOUT']

# ---------------------------------------------------------------------- planning
# where the arm is (frogleg_ros.planning.arm_state.SyncRules; trajectory_generator)
#: Largest motor speed at rest [rad/s].
REST_VELOCITY = 1e-3
#: How long the motor speeds must stay below :data:`REST_VELOCITY` [s].
REST_TIME = 0.05
#: Oldest usable joint_states [s, steady clock].
STATE_TIMEOUT = 0.5
#: Largest |r measured - r planned| at rest that is not a disagreement [m].
POSITION_TOLERANCE = 1e-5
#: The same for theta [rad].
ANGLE_TOLERANCE = 2e-5
#: At rest this long while a reference should be moving the arm: it was not executed [s].
LOST_AFTER = 0.2

# a stop or preemption's handoff (frogleg_ros.planning.stop_rules; trajectory_generator)
#: Default time from a stop or preempt request to the handoff instant [s]: the compensator's
#: fit of the new command (a few ms) and its delivery to the plant fit well inside it.
HANDOFF_LEAD = 0.015
#: Shortest lead accepted [s]: two control periods at 1 kHz.
MIN_HANDOFF_LEAD = 0.002
#: Longest lead accepted [s]: beyond it a stop is no longer prompt.
MAX_HANDOFF_LEAD = 0.2

# ---------------------------------------------------------------------- compensation
# (frogleg_ros.compensation.feedforward, fbs, command_cache; compensator)
#: Controllers the compensator runs (``controller``).
CONTROLLERS = ('ltv', 'ltv_coriolis', 'lti', 'zv', 'zvd', 'ei', 'none')
#: The default controller (``controller``): LTV FBS, the paper's.
CONTROLLER = 'ltv'
#: Discretizations of Eq. 7 (``discretization``; :func:`frogleg_ros.compensation.fbs.discretize`).
DISCRETIZATIONS = ('zoh', 'foh')
#: The default discretization: Eq. 10 as the paper writes it (zero-order hold).
DISCRETIZATION = 'zoh'
#: B-spline degrees whose command points reproduce the spline exactly (C2, degree <= 5).
DEGREES = (3, 5)
#: B-spline degree p of the command (Eq. 7).
DEGREE = 5
#: Spacing of the uniform interior knots [s].
KNOT_SPACING = 0.02
#: Commands kept by default: the moves between a handful of stations, both ways.
COMMAND_CACHE_SIZE = 32

# ---------------------------------------------------------------------- estimation
# (frogleg_ros.estimation.radial_estimator, estimation_rules.EstimationBounds; model_estimator)
#: Weight of the past per move: 0.9 forgets a move's information in about ten moves.
FORGETTING = 0.9
#: Largest std / value of K_r and of B_r in an estimate that is used.
MAX_STIFFNESS_STD = 0.01
MAX_DAMPING_STD = 0.1
#: Largest payload std in an estimate that is used [kg].
MAX_PAYLOAD_STD = 0.01
#: Largest |new - in use| / in use of K_r and of B_r per update.
MAX_STIFFNESS_STEP = 0.3
MAX_DAMPING_STEP = 1.0
#: Largest |new - in use| of the payload per update [kg].
MAX_PAYLOAD_STEP = 0.5
#: |estimate - declared payload_mass| above this is a departure [kg].
PAYLOAD_DEPARTURE = 0.02
