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

# Semantic mutants: plausible one-line bugs mutmut does not make. `scripts/run_mutation.sh
# --semantic` applies each (its `original` must occur exactly once in `file`) to a copy and runs
# the module's fast test files (scripts/run_mutation.sh's table, plus `tests:` if given): every
# one must be killed. Kinds: call dropped, bound scaled, sign flipped, comparison loosened,
# comparison tightened, term dropped, argument swapped.

# ---------------------------------------------------------------- scoring and the report
- name: peak-without-abs
  file: frogleg_ros/analysis/scoring.py
  kind: call dropped
  original: 'float(np.max(np.abs(resid)))'
  replacement: 'float(np.max(resid))'
  why: a move whose worst excursion is below the goal reports the peak above it (Table 2)
- name: rms-without-sqrt
  file: frogleg_ros/analysis/scoring.py
  kind: call dropped
  original: 'float(np.sqrt(np.mean(resid ** 2)))'
  replacement: 'float(np.mean(resid ** 2))'
  why: the figure of merit reported as a mean square (m^2) instead of an RMS (m)

# ---------------------------------------------------------------- the generator's arm checks
- name: running-r-window-tenfold-outward
  file: frogleg_ros/planning/arm_state.py
  kind: bound scaled
  original: '<= r <= max(r0, r1) + tol_r'
  replacement: '<= r <= max(r0, r1) + 10 * tol_r'
  why: the arm taken as running a reference while it is 10x the tolerance past its end
- name: running-theta-window-tenfold-outward
  file: frogleg_ros/planning/arm_state.py
  kind: bound scaled
  original: 'min(t0, t1) - tol_t <= theta'
  replacement: 'min(t0, t1) - 10 * tol_t <= theta'
  why: the same for theta, on the low side
- name: agrees-r-one-sided
  file: frogleg_ros/planning/arm_state.py
  kind: call dropped
  original: 'abs(a[0] - b[0]) <= self.rules.position_tolerance'
  replacement: 'a[0] - b[0] <= self.rules.position_tolerance'
  why: an arm at rest short of the plan's end (any distance inward) taken as where it should be
- name: agrees-theta-tenfold
  file: frogleg_ros/planning/arm_state.py
  kind: bound scaled
  original: 'abs(a[1] - b[1]) <= self.rules.angle_tolerance'
  replacement: 'abs(a[1] - b[1]) <= 10 * self.rules.angle_tolerance'
  why: a re-sync missed for an arm 10x the angle tolerance from the plan
- name: ended-reference-strict
  file: frogleg_ros/planning/arm_state.py
  kind: comparison tightened
  original: 'if r.end_ns <= now_ns]'
  replacement: 'if r.end_ns < now_ns]'
  why: a reference ending exactly now still counted as pending (a goal queued behind it)
- name: running-started-strict
  file: frogleg_ros/planning/arm_state.py
  kind: comparison tightened
  original: 'ref.start_ns <= state.stamp_ns]'
  replacement: 'ref.start_ns < state.stamp_ns]'
  why: a joint state stamped exactly at a reference's start does not confirm it
- name: lost-after-tenfold
  file: frogleg_ros/planning/arm_state.py
  kind: bound scaled
  original: 'lost_ns = int(round(self.rules.lost_after * _NS))'
  replacement: 'lost_ns = int(round(10 * self.rules.lost_after * _NS))'
  why: a reference the arm never moved for is taken as lost ten times later

# ---------------------------------------------------------------- the plant's rules and executor
- name: start-jump-without-abs
  file: frogleg_ros/execution/execution_rules.py
  kind: call dropped
  original: 'gap = float(np.max(np.abs(first_point - held)))'
  replacement: 'gap = float(np.max(first_point - held))'
  why: a command planned for an arm that is elsewhere accepted when the arm is ahead of it
- name: start-jump-tenfold
  file: frogleg_ros/execution/execution_rules.py
  kind: bound scaled
  original: 'if gap > MAX_START_JUMP and'
  replacement: 'if gap > 10 * MAX_START_JUMP and'
  why: a jump of up to 0.1 rad at a command's start accepted without a lead-in
- name: joint-limit-without-abs
  file: frogleg_ros/compensation/motor_limits.py
  kind: call dropped
  original: 'peak = np.max(np.abs(values), axis=0)'
  replacement: 'peak = np.max(values, axis=0)'
  why: a command whose velocity or acceleration exceeds the limit in the negative direction
    accepted
- name: shifted-at-its-own-start
  file: frogleg_ros/execution/command_executor.py
  kind: comparison loosened
  original: 'shifted = trajectory.start < now'
  replacement: 'shifted = trajectory.start <= now'
  why: a command arriving exactly at its start reported as shifted (late)
- name: superseded-strict
  file: frogleg_ros/execution/command_executor.py
  kind: comparison tightened
  original: 'while len(trajs) >= 2 and self._starts[1] <= t:'
  replacement: 'while len(trajs) >= 2 and self._starts[1] < t:'
  why: a trajectory that takes over exactly now not taken over by the query at its start
- name: executor-jump-without-abs
  file: frogleg_ros/execution/command_executor.py
  kind: call dropped
  original: 'jump = float(np.max(np.abs(p[0] - p0)))'
  replacement: 'jump = float(np.max(p[0] - p0))'
  why: the jump at a trajectory's start reported negative (or zero) when the arm is ahead

# ---------------------------------------------------------------- the plant and the model
- name: plant-damping-sign
  file: frogleg_ros/execution/simulated_robot.py
  kind: sign flipped
  original: 'tau1 = c.k1 * e1 + c.b1 * (vd1 - v1)'
  replacement: 'tau1 = c.k1 * e1 + c.b1 * (v1 - vd1)'
  why: the first coupling's damping pumps energy in instead of taking it out
- name: plant-coriolis-sign
  file: frogleg_ros/execution/simulated_robot.py
  kind: sign flipped
  original: 'tau1 -= a1 * phid - half_quad'
  replacement: 'tau1 += a1 * phid - half_quad'
  why: the Coriolis and centrifugal torque on the first retainer with the wrong sign
- name: model-coriolis-centrifugal-sign
  file: frogleg_ros/core/model.py
  kind: sign flipped
  original: 'return mq * phidot[..., None] - 0.5 * quad[..., None] * w'
  replacement: 'return mq * phidot[..., None] + 0.5 * quad[..., None] * w'
  why: the model's centrifugal term (Christoffel symbols) with the wrong sign

# ---------------------------------------------------------------- the feedforwards
- name: fbs-zoh-zero-sign
  file: frogleg_ros/compensation/fbs.py
  kind: sign flipped
  original: 'beta = e * (c + sigma * sinc)'
  replacement: 'beta = e * (c - sigma * sinc)'
  why: Eq. 9's damping zero (B_r s) with the wrong sign in the zero-order-hold coefficients
- name: coriolis-centrifugal-theta-sign
  file: frogleg_ros/compensation/coriolis_feedforward.py
  kind: sign flipped
  original: 'f_r = 0.5 * dm_r * phi_v ** 2 - 0.5 * dm_t * theta_v ** 2 + m_rt * theta_a'
  replacement: 'f_r = 0.5 * dm_r * phi_v ** 2 + 0.5 * dm_t * theta_v ** 2 + m_rt * theta_a'
  why: the radial row's centrifugal term of a theta motion with the wrong sign
- name: coriolis-response-sign
  file: frogleg_ros/compensation/coriolis_feedforward.py
  kind: sign flipped
  original: 'w_r = -forced_response(f_r, m_r, k, b, dt)'
  replacement: 'w_r = forced_response(f_r, m_r, k, b, dt)'
  why: the velocity forces' response added instead of taken out of the r channel
- name: coriolis-negligible-without-abs
  file: frogleg_ros/compensation/coriolis_feedforward.py
  kind: call dropped
  original: 'forced = np.max(np.abs(known)) >= NEGLIGIBLE_RESPONSE'
  replacement: 'forced = np.max(known) >= NEGLIGIBLE_RESPONSE'
  why: a channel whose velocity response is only negative taken as unforced
- name: shaper-damping-without-sqrt
  file: frogleg_ros/compensation/input_shaping.py
  kind: call dropped
  original: 'b / (2.0 * math.sqrt(k * m))'
  replacement: 'b / (2.0 * (k * m))'
  why: the shaper designed for zeta = B_r / (2 K_r M_r)

# ---------------------------------------------------------------- planning
- name: retraction-not-planned
  file: frogleg_ros/planning/reference.py
  kind: call dropped
  original: 'if abs(goal[0] - r) > ZERO_MOVE:'
  replacement: 'if goal[0] - r > ZERO_MOVE:'
  why: a goal nearer the centre than the arm planned as no radial move
- name: chain-gap-without-abs
  file: frogleg_ros/planning/trajectory.py
  kind: call dropped
  original: 'if abs(gap) > _CHAIN_GAP:'
  replacement: 'if gap > _CHAIN_GAP:'
  why: a move starting short of where the previous one ended chained without a refusal

# ---------------------------------------------------------------- stopping and replacement
- name: stop-time-without-sqrt
  file: frogleg_ros/planning/stopping.py
  kind: call dropped
  original: 'peak = math.sqrt(jerk * v + a * a / 2.0)'
  replacement: 'peak = jerk * v + a * a / 2.0'
  why: the peak deceleration of a stop computed without the root
- name: stop-residual-without-abs
  file: frogleg_ros/planning/stopping.py
  kind: call dropped
  original: 'residual = v + a * abs(a) / (2.0 * jerk)'
  replacement: 'residual = v + a * a / (2.0 * jerk)'
  why: a braking arm's velocity after its deceleration ramps down with the wrong sign
- name: joint-jumps-without-abs
  file: frogleg_ros/planning/stop_rules.py
  kind: call dropped
  original: 'return np.abs(c * np.array([1.0, 1.0 / dt, 2.0 / dt ** 2])[:, None])'
  replacement: 'return c * np.array([1.0, 1.0 / dt, 2.0 / dt ** 2])[:, None]'
  why: a replacement whose command jumps downward at the handoff accepted
- name: replacement-position-tolerance-tenfold
  file: frogleg_ros/execution/replacement_rules.py
  kind: bound scaled
  original: 'REPLACEMENT_TOLERANCE = (1e-4, 1e-3, 0.5)'
  replacement: 'REPLACEMENT_TOLERANCE = (1e-3, 1e-3, 0.5)'
  why: a replacement 1 mrad off the running command at the handoff accepted
- name: state-speed-without-abs
  file: frogleg_ros/planning/stop_rules.py
  kind: call dropped
  original: 'if abs(velocity) > max_velocity * (1.0 + STATE_SLACK) or'
  replacement: 'if velocity > max_velocity * (1.0 + STATE_SLACK) or'
  why: a moving state faster than the limit inward (negative) taken as valid
- name: replacement-known-without-abs
  file: frogleg_ros/compensation/replacement.py
  kind: call dropped
  original: 'known = [x if np.max(np.abs(x)) >= NEGLIGIBLE_RESPONSE else None'
  replacement: 'known = [x if np.max(x) >= NEGLIGIBLE_RESPONSE else None'
  why: the replacement of an ltv_coriolis command ignores a negative velocity response

# ---------------------------------------------------------------- the model estimator
- name: estimation-centrifugal-sign
  file: frogleg_ros/estimation/radial_estimator.py
  kind: sign flipped
  original: '+ 0.5 * dm_r * phi_v ** 2 - 0.5 * dm_t * theta_v ** 2'
  replacement: '+ 0.5 * dm_r * phi_v ** 2 + 0.5 * dm_t * theta_v ** 2'
  why: the estimator's equation with the theta centrifugal term's sign flipped
- name: estimation-std-without-sqrt
  file: frogleg_ros/estimation/radial_estimator.py
  kind: call dropped
  original: 'std = np.sqrt(np.maximum(np.diag(cov), 0.0))'
  replacement: 'std = np.maximum(np.diag(cov), 0.0)'
  why: the estimate's standard deviations reported as variances
- name: estimation-correlation-without-abs
  file: frogleg_ros/estimation/radial_estimator.py
  kind: call dropped
  original: 'separable = abs(rho) < self.max_correlation'
  replacement: 'separable = rho < self.max_correlation'
  why: K_r and the payload taken as separable when they are strongly anti-correlated
- name: relative-step-without-abs
  file: frogleg_ros/estimation/estimation_rules.py
  kind: call dropped
  original: 'if abs(step) > b.max_relative_step[i]:'
  replacement: 'if step > b.max_relative_step[i]:'
  why: an estimate that drops K_r or B_r by any amount accepted
- name: payload-departure-without-abs
  file: frogleg_ros/estimation/estimation_rules.py
  kind: call dropped
  original: 'if abs(estimate.payload_mass - declared_payload) <= bounds.payload_departure:'
  replacement: 'if estimate.payload_mass - declared_payload <= bounds.payload_departure:'
  why: an estimated payload far below the declared one set on the compensator
- name: payload-floor-dropped
  file: frogleg_ros/estimation/estimation_rules.py
  kind: call dropped
  original: "values['payload_mass'] = max(0.0, estimate.payload_mass)"
  replacement: "values['payload_mass'] = estimate.payload_mass"
  why: a negative payload set on the compensator
- name: move-window-closed-strict
  file: frogleg_ros/estimation/move_windows.py
  kind: comparison tightened
  original: 'if m.end_ns + self.tail_ns <= now_ns and'
  replacement: 'if m.end_ns + self.tail_ns < now_ns and'
  why: a move whose window closes exactly now not handed to the estimator

# ---------------------------------------------------------------- delivery
- name: held-deadline-inclusive
  file: frogleg_ros/core/delivery_rules.py
  kind: comparison loosened
  original: 'if self.now_ns() < deadline:'
  replacement: 'if self.now_ns() <= deadline:'
  why: a held message waits one tick past its delivery timeout
- name: redelivery-timeout-strict
  file: frogleg_ros/core/delivery_rules.py
  kind: comparison tightened
  original: 'if now - first >= timeout:'
  replacement: 'if now - first > timeout:'
  why: a reference republished once more at the exact end of its delivery timeout

# ---------------------------------------------------------------- handoff and feedforward
- name: handoff-before-start-lead-from-the-start
  file: frogleg_ros/planning/handoff.py
  kind: term dropped
  original: 'k = math.ceil((t_request + lead) / (dt_ns / _NS) - 1e-9)'
  replacement: 'k = math.ceil(lead / (dt_ns / _NS) - 1e-9)'
  why: a stop requested during a reference's start delay taken over a lead after its start,
    not a lead after the request (later than asked)
- name: handoff-same-direction-strict
  file: frogleg_ros/planning/handoff.py
  kind: comparison tightened
  original: 'abs(goal[1] - pose[1]) <= ZERO_MOVE'
  replacement: 'abs(goal[1] - pose[1]) < ZERO_MOVE'
  why: a goal at the running move's theta (to ZERO_MOVE, as plan_goal counts it) stops the arm
    and extends again instead of going straight there
- name: handoff-stop-ignores-the-workspace
  file: frogleg_ros/planning/handoff.py
  kind: term dropped
  original: 'space = workspace if radial_move else None'
  replacement: 'space = None'
  why: a radial stop that would rest outside the workspace planned instead of refused
- name: shaper-at-the-start-pose
  file: frogleg_ros/compensation/feedforward.py
  kind: argument swapped
  original: 'phi_d, theta, float(r[-1]),'
  replacement: 'phi_d, theta, float(r[0]),'
  why: the input shaper designed for the start pose's mode, not the goal's where it must settle
- name: sample-count-rounding-outward
  file: frogleg_ros/compensation/feedforward.py
  kind: sign flipped
  original: '(1.0 - STEP_ROUNDING)'
  replacement: '(1.0 + STEP_ROUNDING)'
  why: a reference ending on the control grid sampled one period past its end
- name: max-points-strict
  file: frogleg_ros/compensation/feedforward.py
  kind: comparison tightened
  original: 'if n > max_samples:'
  replacement: 'if n >= max_samples:'
  why: a reference of exactly max_points samples refused
- name: replacement-keeps-a-command-at-its-stamp
  file: frogleg_ros/compensation/running_commands.py
  kind: comparison tightened
  original: 'if c.stamp_ns >= command.stamp_ns)'
  replacement: 'if c.stamp_ns > command.stamp_ns)'
  why: a replacement stamped where a queued command was stamped does not count that one as
    replaced, so when the plant refuses the replacement that command is not put back and a
    later stop finds nothing to join
- name: command-in-force-at-its-end
  file: frogleg_ros/compensation/running_commands.py
  kind: comparison loosened
  original: 'return command if t_ns < command.end_ns else None'
  replacement: 'return command if t_ns <= command.end_ns else None'
  why: a stop at the instant a command's reference ends joined to it instead of the next one

# ---------------------------------------------------------------- realtime scheduling
- name: normal-priority-never-restored
  file: frogleg_ros/ros/priority.py
  kind: call dropped
  original: "    finally:\n        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))"
  replacement: "    finally:\n        pass"
  why: after its first new move the compensator's executor stays at normal priority, and a stop's replacement comes late on a loaded machine
- name: plant-executor-at-the-sampling-priority
  file: frogleg_ros/ros/priority.py
  kind: term dropped
  original: 'min(executor, sampling - 1)'
  replacement: 'min(executor, sampling)'
  why: the plant's executor at the sampling thread's priority checks a long command while a sample is due
