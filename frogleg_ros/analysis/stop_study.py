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

"""Stops and changes of goal mid-move on the simulated robot, scored like Table 2.

A move of the paper runs, compensated; at a fraction of its duration a stop or a new goal is
requested. The handoff is :data:`~frogleg_ros.core.defaults.HANDOFF_LEAD` later
(:func:`~frogleg_ros.planning.stop_rules.handoff_index`); from there the new reference
(:mod:`frogleg_ros.planning.stopping`) is compensated from the running command's state
(:mod:`frogleg_ros.compensation.replacement`) and replaces the command.

Stops are compared with joint_trajectory_controller's two (the anchor) and an uncompensated
jerk-limited stop, each from the same running command at the same request:

* ``hold``: the motors hold their measured position from the next control sample (JTC's
  cancel: a step in velocity);
* ``decel``: the motors decelerate at a constant rate, the motor equivalent of Eq. 11's
  acceleration at that pose, from their velocity at the next sample (newer JTCs: a step in
  acceleration, not jerk-limited);
* ``ruckig``: ruckig's jerk-limited stop planned from the command's own state at the handoff
  (JTC's blending from the old desired state) and commanded as it is, uncompensated.

Scores, each stop against where it comes to rest (each preemption against its new goal): the
RMS residual over the ``window`` after the command (the stop reference) comes to rest, the
stopping time from the request to that instant, and the settle time after it
(:func:`frogleg_ros.analysis.settling.settle_time`). A preemption's motor command is also checked
for continuity across the handoff (:func:`frogleg_ros.planning.stop_rules.joint_jumps`).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Callable, Sequence

import numpy as np

from frogleg_ros.analysis.scoring import PAPER_MOVES, residual_rms
from frogleg_ros.analysis.settling import settle_time
from frogleg_ros.analysis.simulated_experiment import ideal_plant_for, SETTLE_RECORD
from frogleg_ros.compensation.feedforward import ControllerSpec, FeedforwardController
from frogleg_ros.compensation.replacement import command_state, replace_command, running_command
from frogleg_ros.core.defaults import HANDOFF_LEAD
from frogleg_ros.core.model import FrogLegModel, motor_angles
from frogleg_ros.execution.simulated_robot import PlantParameters, SimulatedRobot
from frogleg_ros.planning.stop_rules import handoff_index, joint_jumps, JUMP_SAMPLES
from frogleg_ros.planning.stopping import minimum_stop_time, MovingState, plan_preempt, plan_stop
from frogleg_ros.planning.trajectory import MotionLimits, plan_move, RADIAL_LIMITS, sample

__all__ = ['ANCHORS', 'STATIONS', 'STOP_FRACTIONS', 'ScenarioResult', 'StopStudy',
           'preempt_goal', 'run_stop_study']

#: When the stop or the new goal is requested, as fractions of the move's duration.
STOP_FRACTIONS = (0.25, 0.5, 0.75)
#: The paper's stations [m]: the ends of its eight moves.
STATIONS = (0.22, 0.30, 0.40, 0.50, 0.58)
#: The stops compared with the compensated one (module docstring), in the table's order.
ANCHORS = ('ruckig', 'hold', 'decel')
_LABELS = {'ruckig': 'ruckig, uncomp.', 'hold': 'JTC hold', 'decel': 'JTC const. decel'}
# Rest tail of a new reference, as long as Table 2's window plus shaper delays [s].
_TAIL = 0.6


def preempt_goal(move: tuple[float, float]) -> float:
    """The station a preemption of ``move`` sends the arm to: of the paper's stations other
    than the move's start and goal, the one farthest from the goal (a change of course, not a
    nudge)."""
    others = [s for s in STATIONS if not (math.isclose(s, move[0]) or math.isclose(s, move[1]))]
    return max(others, key=lambda s: (abs(s - move[1]), -s))


@dataclass
class ScenarioResult:
    """One stop or preemption under one method. Times [s], lengths [m], jumps in rad units.

    :ivar method: a controller's key (compensated) or one of :data:`ANCHORS`.
    :ivar t_request, t_handoff, t_rest: from the move's start [s].
    :ivar rest: where the command comes to rest (the new goal of a preemption) [m].
    :ivar optimum: the jerk-limited optimum stopping time from the state at the request [s].
    :ivar jumps: max over both motors of the position, velocity, acceleration jump at the
        handoff [rad, rad/s, rad/s^2].
    """

    kind: str
    move: tuple[float, float]
    fraction: float
    method: str
    label: str
    t_request: float
    t_handoff: float
    t_rest: float
    rest: float
    rms: float
    peak: float
    settle: float | None
    optimum: float
    jumps: tuple[float, float, float]

    @property
    def stop_time(self) -> float:
        """From the request to the command at rest [s]."""
        return self.t_rest - self.t_request

    def summary(self) -> dict:
        """JSON-ready numbers (um, ms)."""
        return {'kind': self.kind, 'start_m': self.move[0], 'goal_m': self.move[1],
                'fraction': self.fraction, 'method': self.method, 'rest_m': self.rest,
                'rms_um': self.rms * 1e6, 'peak_um': self.peak * 1e6,
                'stop_ms': self.stop_time * 1e3, 'optimum_ms': self.optimum * 1e3,
                'handoff_ms': (self.t_handoff - self.t_request) * 1e3,
                'settle_ms': None if self.settle is None else self.settle * 1e3,
                'jumps': {'position_rad': self.jumps[0], 'velocity_rad_s': self.jumps[1],
                          'acceleration_rad_s2': self.jumps[2]}}


@dataclass
class StopStudy:
    """All scenarios of one kind (``stop`` or ``preempt``)."""

    kind: str
    methods: list[tuple[str, str]]
    results: list[ScenarioResult]
    plant: str
    lead: float
    window: float = 0.5

    def cell(self, move, fraction, method) -> ScenarioResult:
        """One scenario."""
        for r in self.results:
            if r.move == tuple(move) and r.fraction == fraction and r.method == method:
                return r
        raise KeyError((move, fraction, method))

    def worst_um(self, method: str) -> float:
        """The largest RMS residual of one method [um]."""
        return max(r.rms for r in self.results if r.method == method) * 1e6

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {'kind': self.kind, 'plant': self.plant, 'handoff_lead_s': self.lead,
                'window_s': self.window,
                'methods': dict(self.methods),
                'scenarios': [r.summary() for r in self.results],
                'worst_rms_um': {k: self.worst_um(k) for k, _ in self.methods}}

    def table(self) -> str:
        """The table as text: per scenario and method RMS [um], stopping time and settle time
        [ms] (stops) or RMS at the new goal [um] and the largest acceleration jump (preempts).
        """
        keys = [k for k, _ in self.methods]
        w = 22
        if self.kind == 'stop':
            title = (f'Stops mid-move: RMS after the command rests over {self.window:g} s [um] / '
                     'stopping time from the request [ms] / settle to 10 um [ms]'
                     f' ({self.plant} plant, handoff lead {self.lead * 1e3:g} ms)')
        else:
            title = (f'Preemptions mid-move to another station: RMS at the new goal over '
                     f'{self.window:g} s [um] / '
                     'largest motor acceleration jump at the handoff [rad/s^2]'
                     f' ({self.plant} plant, handoff lead {self.lead * 1e3:g} ms)')
        lines = [title, f'{"move [mm] @ request":<26}' + ''.join(
            f'{label[:w - 2]:>{w}}' for _, label in self.methods)]
        seen = []
        for r in self.results:
            if (r.move, r.fraction) not in seen:
                seen.append((r.move, r.fraction))
        for move, fraction in seen:
            name = f'{move[0] * 1e3:.0f}-{move[1] * 1e3:.0f} @{fraction * 100:.0f}%'
            if self.kind == 'preempt':
                name += f' ->{self.cell(move, fraction, keys[0]).rest * 1e3:.0f}'
            cells = []
            for k in keys:
                c = self.cell(move, fraction, k)
                if self.kind == 'stop':
                    settle = '-' if c.settle is None else f'{c.settle * 1e3:.0f}'
                    cells.append(f'{c.rms * 1e6:.2f}/{c.stop_time * 1e3:.0f}/{settle}')
                else:
                    cells.append(f'{c.rms * 1e6:.2f}/{c.jumps[2]:.1e}')
            lines.append(f'{name:<26}' + ''.join(f'{x:>{w}}' for x in cells))
        lines.append(f'{"worst RMS [um]":<26}' + ''.join(
            f'{self.worst_um(k):>{w}.2f}' for k in keys))
        if self.kind == 'stop':
            mean_opt = np.mean([r.optimum for r in self.results if r.method == keys[0]])
            lines.append(f'{"mean stop time [ms]":<26}' + ''.join(
                f'{np.mean([r.stop_time for r in self.results if r.method == k]) * 1e3:>{w}.1f}'
                for k in keys))
            lines.append(f'jerk-limited optimum from the request: {mean_opt * 1e3:.1f} ms on '
                         'average (settle "-": not within 10 um in the record)')
        return '\n'.join(lines)


def _simulate(plant: PlantParameters, motor: np.ndarray, start: float, dt: float
              ) -> tuple[np.ndarray, np.ndarray]:
    """Run the command (its first sample is the robot at rest at ``start``) and hold its last
    sample for :data:`SETTLE_RECORD`; (t, r) at the ends of the periods."""
    robot = SimulatedRobot(plant, r=start)
    meas = robot.run(motor[1:])
    hold = robot.run(np.repeat(motor[-1:], int(round(SETTLE_RECORD / dt)), axis=0))
    return np.concatenate([meas.t, hold.t]), np.concatenate([meas.r, hold.r])


def _score(kind, move, fraction, method, label, plant, motor, running_motor, dt, t_request,
           h, t_rest, rest, optimum, window) -> ScenarioResult:
    t, r = _simulate(plant, motor, move[0], dt)
    rms, peak = residual_rms(t, r, rest, t_rest, window)
    settled = settle_time(t, r, rest, t_rest)
    n = JUMP_SAMPLES
    if h + n <= min(motor.shape[0], running_motor.shape[0]):
        jumps = joint_jumps(running_motor[h:h + n], motor[h:h + n], dt).max(axis=1)
    else:
        jumps = np.zeros(3)
    return ScenarioResult(kind, tuple(move), fraction, method, label, t_request, h * dt, t_rest,
                          rest, rms, peak, settled, optimum, tuple(float(x) for x in jumps))


def _anchor_motor(model: FrogLegModel, method: str, phi_c: np.ndarray, theta: float, k: int,
                  h: int, dt: float, limits: MotionLimits) -> tuple[np.ndarray, float, float]:
    """(motor samples, rest instant [s], rest radius [m]) of one anchor stop of the running
    r command ``phi_c`` [rad]: hold and decel act from sample k, ruckig from h."""
    if method == 'hold':
        phi = np.concatenate([phi_c[:k + 1], np.full(int(round(_TAIL / dt)), phi_c[k])])
        return motor_angles(phi, theta), k * dt, float(model.radial_position(phi_c[k]))
    if method == 'decel':
        v0, _ = command_state(phi_c, k, dt)
        rate = limits.max_acceleration / abs(float(model.radial_jacobian(phi_c[k])))
        stop = abs(v0) / rate
        s = np.arange(1, int(math.ceil(stop / dt)) + int(round(_TAIL / dt))) * dt
        s = np.minimum(s, stop)
        phi = np.concatenate([phi_c[:k + 1], phi_c[k] + v0 * s - math.copysign(rate, v0) * s * s
                              / 2.0])
        return motor_angles(phi, theta), k * dt + stop, float(model.radial_position(phi[-1]))
    # ruckig from the command's own state, mapped to r by the chain rule
    phi0 = phi_c[h]
    v, a = command_state(phi_c, h, dt)
    jac, hess = float(model.radial_jacobian(phi0)), float(model.radial_hessian(phi0))
    state = MovingState(float(model.radial_position(phi0)), jac * v, jac * a + hess * v * v)
    stop = plan_stop(state, limits, brake=True)
    ref = sample(stop, dt, _TAIL)
    phi = np.concatenate([phi_c[:h], np.asarray(model.half_angle(ref.position))])
    return motor_angles(phi, theta), h * dt + stop.duration, stop.goal


def run_stop_study(model: FrogLegModel, plant: PlantParameters, kind: str = 'stop',
                   moves: Sequence[tuple[float, float]] = PAPER_MOVES,
                   fractions: Sequence[float] = STOP_FRACTIONS,
                   controllers: Sequence[str | ControllerSpec] = ('ltv_coriolis',),
                   anchors: Sequence[str] = ANCHORS, limits: MotionLimits = RADIAL_LIMITS,
                   lead: float = HANDOFF_LEAD, window: float = 0.5, plant_name: str = 'default',
                   progress: Callable[[int, int, str], None] | None = None) -> StopStudy:
    """Stop (``kind='stop'``) or preempt (``'preempt'``, to :func:`preempt_goal`) each move at
    each fraction, compensated by each controller; stops also by each anchor.

    :param model: the controllers' model; :param plant: the simulated robot.
    :param fractions: request instants as fractions of each move's duration, in (0, 1).
    :param anchors: subset of :data:`ANCHORS` (stops only), run on the command of the first
        controller.
    :param lead: the handoff lead [s]; :param window: RMS window after rest [s].
    :param plant_name: ``'ideal'``: each controller runs on the plant equal to its model.
    :raises ValueError: on an unknown kind or anchor, a fraction outside (0, 1), a move out of
        the workspace.
    """
    if kind not in ('stop', 'preempt'):
        raise ValueError(f"scenario kind {kind!r}; use 'stop' or 'preempt'")
    for f in fractions:
        if not 0.0 < f < 1.0:
            raise ValueError(f'request at {f!r} of the move: give a fraction in (0, 1), e.g. '
                             '0.25,0.5,0.75')
    bad = [a for a in anchors if a not in ANCHORS]
    if bad:
        raise ValueError(f'anchors {bad} are unknown; use some of {list(ANCHORS)}')
    anchors = list(anchors) if kind == 'stop' else []
    specs = [c if isinstance(c, ControllerSpec) else ControllerSpec.parse(c)
             for c in controllers]
    comps = [FeedforwardController(model, s, None, plant.dt) for s in specs]
    d = model.description
    workspace = (d.r_min, d.r_max)
    dt = plant.dt
    methods = [(c.spec.key, c.spec.label) for c in comps] + [(a, _LABELS[a]) for a in anchors]
    results: list[ScenarioResult] = []
    total = len(moves) * len(fractions) * len(methods)
    i = 0
    for move in moves:
        profile = plan_move(move[0], move[1], limits)
        reference = sample(profile, dt, _TAIL)
        running = [running_command(c, reference.position, 0.0) for c in comps]
        for fraction in fractions:
            t_request = fraction * profile.duration
            h = handoff_index(t_request, dt, lead)
            k = int(math.ceil(t_request / dt - 1e-9))
            state = MovingState.of(profile, h * dt)
            request = MovingState.of(profile, t_request)
            optimum = minimum_stop_time(request.velocity, request.acceleration, limits)
            if kind == 'stop':
                new = plan_stop(state, limits, workspace)
            else:
                new = plan_preempt(state, preempt_goal(move), limits, workspace)
            new_ref = sample(new, dt, _TAIL)
            for c, run in zip(comps, running):
                if progress:
                    progress(i, total, f'{kind} {move[0] * 1e3:.0f}->{move[1] * 1e3:.0f} '
                                       f'@{fraction:.0%} {c.spec.label}')
                i += 1
                truth = ideal_plant_for(plant, c.spec) if plant_name == 'ideal' else plant
                spliced = replace_command(c, run, h, new_ref.position, 0.0)
                results.append(_score(
                    kind, move, fraction, c.spec.key, c.spec.label, truth, spliced.motor,
                    run.extended(spliced.r.size).motor, dt, t_request, h,
                    h * dt + new.duration, new.goal, optimum, window))
            for a in anchors:
                if progress:
                    progress(i, total, f'stop {move[0] * 1e3:.0f}->{move[1] * 1e3:.0f} '
                                       f'@{fraction:.0%} {_LABELS[a]}')
                i += 1
                truth = ideal_plant_for(plant, specs[0]) if plant_name == 'ideal' else plant
                motor, t_rest, rest = _anchor_motor(model, a, running[0].command[:, 0], 0.0,
                                                    k, h, dt, limits)
                results.append(_score(kind, move, fraction, a, _LABELS[a], truth, motor,
                                      running[0].motor, dt, t_request, h if a == 'ruckig'
                                      else k, t_rest, rest, optimum, window))
    return StopStudy(kind, methods, results, plant_name, lead, window)
