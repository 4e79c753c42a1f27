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

"""Tests for frogleg_ros.execution.simulated_robot: the plant of Eq. 1 with Coriolis terms, its
sensors.

Free oscillations are started by deflecting the retainers with set_state while the motors hold
still; the references are the model's natural frequency and damping ratio, conservation of
energy, a run with ten RK4 substeps, and the kinematics of a steadily rotating arm.
"""

import math

import numpy as np
import pytest

from frogleg_ros.core.model import FrogLegModel, payload_model
from frogleg_ros.core.robot_description import ConfigError, RobotDescription
from frogleg_ros.execution.simulated_robot import (dynamics, InertiaTable, PlantParameters,
                                                   SimulatedRobot)

MODEL = FrogLegModel()
DT = 0.001

POSES = [pytest.param(0.22, id='r=220mm'), pytest.param(0.40, id='r=400mm'),
         pytest.param(0.58, id='r=580mm')]
# Another arm than Table 1's default (a longer forearm, a wrist spacing): its kinematics and
# inertia, not the default's, must be the plant's.
OTHER_ARM = RobotDescription(upper_arm_length=0.3, forearm_length=0.4, wrist_half_spacing=0.02,
                             blade_offset=0.05, r_min=0.36, r_max=0.7)


def deflected_robot(params: PlantParameters, r: float, dphi: float, dtheta: float = 0.0
                    ) -> SimulatedRobot:
    """A robot at rest at r whose retainers are turned by (dphi, dtheta) against held motors."""
    robot = SimulatedRobot(params, r=r)
    q1, q2 = robot.motor
    robot.set_state([q1 + dphi + dtheta, q2 - dphi + dtheta, 0.0, 0.0], motor=[q1, q2])
    return robot


def hold(robot: SimulatedRobot, n: int) -> np.ndarray:
    """n samples of the motors standing still where they are."""
    return np.tile(robot.motor, (n, 1))


def upward_crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times where y crosses zero upwards, linearly interpolated between samples."""
    i = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    return t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])


def cosine_move(r_start: float, r_goal: float, ramp: float, total: float) -> np.ndarray:
    """Motor samples of a rest-to-rest move in phi, (1 - cos) shaped over ``ramp`` seconds."""
    t = DT * np.arange(1, int(round(total / DT)) + 1)
    phi_a, phi_b = MODEL.half_angle(r_start), MODEL.half_angle(r_goal)
    s = np.clip(t / ramp, 0.0, 1.0)
    phi = phi_a + (phi_b - phi_a) * 0.5 * (1.0 - np.cos(np.pi * s))
    return np.stack([phi, -phi], axis=1)


def second_difference(y: np.ndarray) -> np.ndarray:
    """Central second difference of a 1 kHz signal, aligned with y[1:-1]."""
    return (y[2:] - 2.0 * y[1:-1] + y[:-2]) / DT ** 2


# ---------------------------------------------------------------------- conservation
# Two RK4 substeps: with one, RK4's own numerical dissipation already costs 0.7e-6 (radial mode,
# 7.4 Hz) to 2.5e-6 (theta mode, 10.4 Hz) of the energy in 5 s; it falls as h^5, so at two
# substeps it is under 1e-7 and the check sees the model's energy balance, not the integrator.
DEFLECTIONS = [pytest.param(0.02, 0.0, id='radial'),
               pytest.param(0.02, 0.01, id='radial+theta'),
               pytest.param(0.0, 0.005, id='theta')]


def test_couplings_changed_mid_run_keep_the_state_and_ring_at_the_new_stiffness():
    # both couplings 20 % stiffer from the next sample: the arm rings sqrt(1.2) times faster
    robot = deflected_robot(PlantParameters(damping=(0.0, 0.0)), 0.4, 1e-4)
    robot.run(hold(robot, 37))
    before = (list(robot.x), list(robot.motor), robot.time)
    k = 1.2 * RobotDescription().coupling_stiffness
    robot.set_couplings(stiffness=(k, k))
    assert (list(robot.x), list(robot.motor), robot.time) == before
    assert robot.params.stiffness == (k, k) and robot.params.damping == (0.0, 0.0)
    f_stiffer = MODEL.natural_frequency(0.4) * math.sqrt(1.2)
    np.testing.assert_allclose(ring_frequency(robot, 0.4, f_stiffer), f_stiffer, rtol=0.005)
    # the same values change nothing; a value out of range is refused and changes nothing
    params = robot.params
    robot.set_couplings(stiffness=(k, k), damping=(0.0, 0.0))
    assert robot.params is params
    with pytest.raises(ValueError, match='stiffness'):
        robot.set_couplings(stiffness=(k, float('nan')))
    with pytest.raises(ValueError, match='damping'):
        robot.set_couplings(damping=(-1.0, 0.0))
    assert robot.params is params


@pytest.mark.parametrize('magnetic_law', [False, True], ids=['linear coupling', 'magnetic law'])
@pytest.mark.parametrize('dphi, dtheta', DEFLECTIONS)
def test_undamped_arm_with_held_motors_conserves_energy(magnetic_law, dphi, dtheta):
    params = PlantParameters(damping=(0.0, 0.0), magnetic_law=magnetic_law, substeps=2)
    robot = deflected_robot(params, 0.4, dphi, dtheta)
    e0 = robot.energy()
    energies = []
    for _ in range(50):                                   # 5 s, energy every 0.1 s
        robot.run(hold(robot, 100))
        energies.append(robot.energy())
    assert robot.time == pytest.approx(5.0)
    np.testing.assert_allclose(np.array(energies) / e0, 1.0, rtol=0, atol=1e-6)


def test_without_coriolis_terms_the_arm_does_not_conserve_energy():
    # The control for the test above: M(q) qddot = tau alone is not Lagrangian (drift ~3e-3).
    params = PlantParameters(damping=(0.0, 0.0), coriolis=False, substeps=2)
    robot = deflected_robot(params, 0.4, 0.02, 0.01)
    e0 = robot.energy()
    drift = 0.0
    for _ in range(50):
        robot.run(hold(robot, 100))
        drift = max(drift, abs(robot.energy() / e0 - 1))
    assert drift > 1e-4


@pytest.mark.parametrize('pole_pairs', [16, 1])
def test_the_magnetic_coupling_torque_is_k_over_p_sin_p_delta(pole_pairs):
    # At rest the retainers accelerate as M(q)^-1 tau (Eq. 1 with qdot = 0: no damping, no
    # Coriolis torque); deflections of 50 and -20 mrad put p delta well into the softening
    # (sin(0.8) / 0.8 = 0.897 at 16 pole pairs). M(q) is the model's Eq. 2.
    params = PlantParameters(magnetic_law=True, pole_pairs=pole_pairs, stiffness=(150.0, 156.0))
    robot = SimulatedRobot(params, r=0.35, theta=0.2)
    q = np.array(robot.motor) + [0.05, -0.02]
    u = np.concatenate([robot.motor, [0.0, 0.0]])
    xdot = dynamics(0.0, [*q, 0.0, 0.0], u, params)
    p, delta = pole_pairs, np.array(robot.motor) - q
    tau = np.array([150.0, 156.0]) / p * np.sin(p * delta)
    # the table's M differs from Eq. 2 by 1e-12 relative (measured: 1.0e-12 on qddot)
    np.testing.assert_allclose(xdot[2:], np.linalg.solve(MODEL.inertia_matrix(*q), tau),
                               rtol=5e-12)


@pytest.mark.parametrize('magnetic_law', [False, True], ids=['linear coupling', 'magnetic law'])
def test_energy_is_the_couplings_potential_at_rest(magnetic_law):
    # the potential of the torque k delta is k delta^2 / 2, of (k/p) sin(p delta) it is
    # (k/p^2) (1 - cos(p delta)); nothing moves, so there is no kinetic energy
    params = PlantParameters(magnetic_law=magnetic_law, stiffness=(150.0, 156.0))
    robot = SimulatedRobot(params, r=0.35)
    motor = list(robot.motor)
    assert robot.energy() == 0.0
    robot.set_state([motor[0] + 0.05, motor[1] + 0.02, 0.0, 0.0], motor=motor)
    k, delta = np.array([150.0, 156.0]), np.array([0.05, 0.02])
    expected = (np.sum(k / 256.0 * (1.0 - np.cos(16.0 * delta))) if magnetic_law
                else np.sum(0.5 * k * delta ** 2))
    np.testing.assert_allclose(robot.energy(), expected, rtol=1e-14)   # measured 1.6e-15


# ---------------------------------------------------------------------- free vibration
def ring_frequency(robot: SimulatedRobot, r: float, f_model: float) -> float:
    """Frequency [Hz] of the blade's free oscillation about r over about 21 periods."""
    meas = robot.run(hold(robot, int(round(21.5 / f_model / DT))))
    crossings = upward_crossings(meas.t, meas.r - r)
    assert len(crossings) >= 20
    return (len(crossings) - 1) / (crossings[-1] - crossings[0])


@pytest.mark.parametrize('r', POSES)
def test_free_undamped_oscillation_rings_at_the_model_natural_frequency(r):
    robot = deflected_robot(PlantParameters(damping=(0.0, 0.0)), r, 1e-4)
    f_model = MODEL.natural_frequency(r)
    # measured: within 1e-7 of the model at all three poses
    np.testing.assert_allclose(ring_frequency(robot, r, f_model), f_model, rtol=0.005)


def test_another_arm_is_simulated_with_its_own_kinematics_and_inertia():
    # OTHER_ARM's M_r at 500 mm is not the default arm's: 9.16 Hz there against 7.79 Hz
    other = FrogLegModel(OTHER_ARM)
    robot = SimulatedRobot(PlantParameters(description=OTHER_ARM, damping=(0.0, 0.0)), r=0.5)
    phi = other.half_angle(0.5)
    np.testing.assert_allclose(robot.state, [phi, -phi, 0.0, 0.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.run(hold(robot, 1)).r, 0.5, rtol=0, atol=1e-15)
    q1, q2 = robot.motor
    robot.set_state([q1 + 1e-4, q2 - 1e-4, 0.0, 0.0], motor=[q1, q2])
    f_model = other.natural_frequency(0.5)
    # measured: 7e-8 below the model
    np.testing.assert_allclose(ring_frequency(robot, 0.5, f_model), f_model, rtol=3e-7)
    assert abs(f_model - MODEL.natural_frequency(0.5)) > 0.1 * f_model


def test_a_payload_taken_mid_run_keeps_the_state_and_lowers_the_frequency():
    # a 0.128 kg wafer on OTHER_ARM's blade: from the next sample the arm rings at the loaded
    # model's frequency, 8.38 Hz instead of 9.16 Hz (measured: 7e-8 below it)
    params = PlantParameters(description=OTHER_ARM, damping=(0.0, 0.0))
    robot = SimulatedRobot(params, r=0.5)
    q1, q2 = robot.motor
    robot.set_state([q1 + 1e-4, q2 - 1e-4, 0.0, 0.0], motor=[q1, q2])
    robot.run(hold(robot, 37))
    before = (list(robot.x), list(robot.motor), robot.time)
    robot.set_payload(0.128)
    assert (list(robot.x), list(robot.motor), robot.time) == before
    assert robot.params.description == OTHER_ARM.replace(payload_mass=0.128)
    assert robot.model.description == OTHER_ARM.replace(payload_mass=0.128)
    loaded = payload_model(FrogLegModel(OTHER_ARM), 0.128).natural_frequency(0.5)
    assert loaded < 0.95 * FrogLegModel(OTHER_ARM).natural_frequency(0.5)
    np.testing.assert_allclose(ring_frequency(robot, 0.5, loaded), loaded, rtol=3e-7)
    # the same mass again changes nothing; a mass out of range is refused and changes nothing
    params = robot.params
    robot.set_payload(0.128)
    assert robot.params is params
    with pytest.raises(ConfigError, match='payload_mass'):
        robot.set_payload(-1.0)
    assert robot.params is params


@pytest.mark.parametrize('magnetic_law', [False, True], ids=['linear coupling', 'magnetic law'])
@pytest.mark.parametrize('r', POSES)
def test_coupling_damping_decays_free_oscillation_at_the_model_damping_ratio(r, magnetic_law):
    # 1 mrad: p delta = 0.016 rad, where the magnetic law is linear to 4e-5
    robot = deflected_robot(PlantParameters(magnetic_law=magnetic_law), r, 1e-3)
    meas = robot.run(hold(robot, 800))
    y = meas.r - r
    i = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:]) & (y[1:-1] > 0)) + 1
    y0, y1, y2 = y[i - 1], y[i], y[i + 1]                 # parabola through each maximum
    shift = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    peaks = y1 - 0.25 * (y0 - y2) * shift
    assert len(peaks) >= 5
    decrement = math.log(peaks[0] / peaks[4]) / 4
    zeta = MODEL.damping_ratio(r)
    # measured: within 1e-4 of 2 pi zeta / sqrt(1 - zeta^2)
    np.testing.assert_allclose(decrement, 2 * np.pi * zeta / np.sqrt(1 - zeta ** 2), rtol=0.01)


# ---------------------------------------------------------------------- accuracy
@pytest.mark.parametrize('r_start, r_goal', [(0.30, 0.50), (0.50, 0.30)],
                         ids=['extend 300->500mm', 'retract 500->300mm'])
def test_one_substep_tracks_ten_substeps_to_a_tenth_of_a_micron(r_start, r_goal):
    # A fast (0.5 s) cosine-ramp move, then 4.5 s of ringing down.
    motor = cosine_move(r_start, r_goal, 0.5, 5.0)
    fast = SimulatedRobot(PlantParameters(), r=r_start).run(motor)
    reference = SimulatedRobot(PlantParameters(substeps=10), r=r_start).run(motor)
    # measured: 2e-10 m
    np.testing.assert_allclose(fast.r, reference.r, rtol=0, atol=1e-7)
    # the move did happen and vibrated: the blade lags the command by millimetres on the way
    commanded = MODEL.radial_position(0.5 * (motor[:, 0] - motor[:, 1]))
    assert np.max(np.abs(fast.r - commanded)) > 1e-3
    np.testing.assert_allclose(fast.r[-1], r_goal, atol=1e-9)


@pytest.mark.parametrize('theta0', [0.0, 0.7])
def test_radial_command_on_the_symmetric_arm_leaves_the_blade_direction_alone(theta0):
    robot = SimulatedRobot(PlantParameters(), r=0.30, theta=theta0)
    meas = robot.run(cosine_move(0.30, 0.50, 0.5, 2.0) + theta0)
    np.testing.assert_allclose(meas.theta, theta0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(meas.accel_tangential, 0.0, atol=1e-9)


def test_unequal_couplings_turn_the_blade_during_a_radial_move():
    # K_bar = T diag(150, 156) T^-1 has off-diagonal terms: r and theta couple (measured 3e-5).
    robot = SimulatedRobot(PlantParameters(stiffness=(150.0, 156.0)), r=0.30)
    meas = robot.run(cosine_move(0.30, 0.50, 0.5, 2.0))
    assert np.max(np.abs(meas.theta)) > 1e-5


# ---------------------------------------------------------------------- accelerometer
@pytest.mark.parametrize('r', POSES)
def test_accelerometer_reads_the_second_derivative_of_r_in_free_oscillation(r):
    robot = deflected_robot(PlantParameters(damping=(0.0, 0.0)), r, 1e-3)
    meas = robot.run(hold(robot, 1000))
    accel = meas.accel_radial[1:-1]
    # measured: 2e-4 of the peak (the second difference's own error, (omega dt)^2 / 12)
    np.testing.assert_allclose(second_difference(meas.r), accel, rtol=0,
                               atol=1e-3 * np.max(np.abs(accel)))


@pytest.mark.parametrize('r', POSES)
def test_accelerometer_reads_the_second_derivative_of_r_in_forced_oscillation(r):
    # Driven at resonance with Table 1's damping, after the start transient has died out.
    robot = SimulatedRobot(PlantParameters(), r=r)
    q1, q2 = robot.motor
    t = DT * np.arange(1, 4001)
    dphi = 2e-4 * np.sin(2 * np.pi * MODEL.natural_frequency(r) * t)
    meas = robot.run(np.stack([q1 + dphi, q2 - dphi], axis=1))
    accel = meas.accel_radial[1:-1][2000:]
    # The motors move piecewise linearly, so the damping torque b (qdot_d - qdot), and with it
    # the acceleration, jumps at each sample; the sensor reads the value just before the jump,
    # the second difference their mean: 0.3-0.4 % of the peak apart (0.02 % without damping).
    np.testing.assert_allclose(second_difference(meas.r)[2000:], accel, rtol=0,
                               atol=0.01 * np.max(np.abs(accel)))


@pytest.mark.parametrize('rate', [1.0, 3.0], ids=['1 rad/s', '3 rad/s'])
@pytest.mark.parametrize('r', POSES)
def test_steadily_rotating_arm_feels_only_centripetal_acceleration(r, rate):
    # Steady rotation at a constant rate: the centrifugal term of c(q, qdot) pulls the blade
    # out, so the motors lead the retainers by the coupling deflection that balances it:
    # c = -w rate^2 S / 2 with S = dM11 + 2 dM12 + dM22 and w = (1/2, -1/2), against the
    # couplings' 2 k (phi_m - phi) w.
    phi = MODEL.half_angle(r)
    dm = MODEL.inertia_matrix_derivative(phi)
    phi_motor = phi - rate ** 2 * (dm[0, 0] + 2 * dm[0, 1] + dm[1, 1]) / (4 * 153.0)
    robot = SimulatedRobot(PlantParameters(), r=r)
    robot.set_state([phi, -phi, rate, rate], motor=[phi_motor, -phi_motor])
    t = DT * np.arange(1, 2001)
    meas = robot.run(np.stack([phi_motor + rate * t, -phi_motor + rate * t], axis=1))
    np.testing.assert_allclose(meas.theta, rate * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(meas.r, r, rtol=0, atol=1e-11)
    np.testing.assert_allclose(meas.accel_tangential, 0.0, atol=1e-9)
    np.testing.assert_allclose(meas.accel_radial, -meas.r * rate ** 2, rtol=1e-8)


# ---------------------------------------------------------------------- sensors, inputs
NOISY = dict(position_noise=1e-6, angle_noise=1e-6, accel_noise=0.01)


def noisy_run(seed):
    robot = SimulatedRobot(PlantParameters(seed=seed, **NOISY), r=0.4)
    return robot.run(cosine_move(0.40, 0.41, 0.2, 0.5))


def test_sensor_noise_is_reproducible_from_its_seed():
    first, again, other = noisy_run(3), noisy_run(3), noisy_run(4)
    for name in ('r', 'retainer', 'accel_radial', 'accel_tangential'):
        np.testing.assert_array_equal(getattr(first, name), getattr(again, name))
        assert not np.array_equal(getattr(first, name), getattr(other, name))
    quiet = SimulatedRobot(PlantParameters(), r=0.4).run(cosine_move(0.40, 0.41, 0.2, 0.5))
    # noise is added to the readings, not to the plant: the true states agree
    np.testing.assert_array_equal(first.velocity, quiet.velocity)
    # 500 draws each: the sample std is within 3 % of sigma (1 sigma), 10 % is 3 sigma
    np.testing.assert_allclose(np.std(first.r - quiet.r), 1e-6, rtol=0.1)
    np.testing.assert_allclose(np.std(first.retainer - quiet.retainer), 1e-6, rtol=0.1)
    np.testing.assert_allclose(np.std(first.accel_radial - quiet.accel_radial), 0.01, rtol=0.1)
    np.testing.assert_allclose(np.std(first.accel_tangential - quiet.accel_tangential), 0.01,
                               rtol=0.1)


READINGS = {'position_noise': ('r',), 'angle_noise': ('retainer',),
            'accel_noise': ('accel_radial', 'accel_tangential')}


@pytest.mark.parametrize('noise', list(READINGS))
@pytest.mark.parametrize('one_sample', [False, True], ids=['run', 'step'])
def test_each_sensor_noise_alone_reaches_its_own_readings_only(noise, one_sample):
    motor = cosine_move(0.40, 0.41, 0.2, 0.5)
    readings = ('r', 'retainer', 'accel_radial', 'accel_tangential')

    def read(params):
        robot = SimulatedRobot(params, r=0.4)
        if not one_sample:
            meas = robot.run(motor)
            return {name: getattr(meas, name) for name in readings}
        steps = np.array([robot.step(*m) for m in motor.tolist()])
        return dict(zip(readings, (steps[:, 4], steps[:, :2], steps[:, 6], steps[:, 7])))

    quiet = read(PlantParameters())
    noisy = read(PlantParameters(**{noise: NOISY[noise]}))
    for name in readings:
        if name in READINGS[noise]:
            np.testing.assert_allclose(np.std(noisy[name] - quiet[name]), NOISY[noise],
                                       rtol=0.1, err_msg=name)
        else:
            np.testing.assert_array_equal(noisy[name], quiet[name], err_msg=name)


NON_FINITE = r'^motor command has non-finite values; nothing was applied$'


@pytest.mark.parametrize('command, refusal', [
    pytest.param(np.zeros((5, 3)), r'^motor command must have shape \(N, 2\), got \(5, 3\)$',
                 id='three columns'),
    pytest.param(np.zeros(2), r'must have shape \(N, 2\), got \(2,\)$',
                 id='one sample as a vector'),
    pytest.param(np.zeros((5, 2, 1)), r'got \(5, 2, 1\)$', id='three dimensions'),
    pytest.param([[0.1, math.nan]], NON_FINITE, id='NaN'),
    pytest.param([[0.1, -0.1], [math.inf, 0.0]], NON_FINITE, id='inf'),
    pytest.param([['a', 'b']], 'could not convert', id='text'),
])
def test_bad_motor_command_raises_and_leaves_the_robot_untouched(command, refusal):
    robot = deflected_robot(PlantParameters(), 0.4, 1e-3)
    robot.run(hold(robot, 10))
    before = (robot.state, list(robot.motor), robot.time, robot.energy())
    with pytest.raises(ValueError, match=refusal):
        robot.run(command)
    np.testing.assert_array_equal(robot.state, before[0])
    assert (list(robot.motor), robot.time, robot.energy()) == before[1:]


@pytest.mark.parametrize('r', [0.1, 0.7, math.nan, 0.22 - 2e-9, 0.58 + 2e-9])
def test_robot_cannot_start_outside_the_workspace(r):
    with pytest.raises(ValueError, match=r'^initial r = .* m is outside the workspace '
                                         r'\[0\.22, 0\.58\] m$'):
        SimulatedRobot(r=r)


@pytest.mark.parametrize('r', [0.22 - 1e-9, 0.22, 0.58, 0.58 + 1e-9])
def test_a_start_at_either_end_of_the_workspace_is_allowed_1_nm_of_rounding(r):
    robot = SimulatedRobot(r=r)
    np.testing.assert_allclose(robot.run(hold(robot, 1)).r, r, rtol=0, atol=1e-15)


def test_the_robot_starts_and_resets_at_rest_mid_travel_facing_theta_0():
    # the documented defaults: r = 0.4 m, theta = 0, motors on the retainers
    phi = MODEL.half_angle(0.4)
    robot = SimulatedRobot()
    np.testing.assert_array_equal(robot.state, [phi, -phi, 0.0, 0.0])
    robot.run(cosine_move(0.40, 0.45, 0.2, 0.3))
    robot.reset()
    np.testing.assert_array_equal(robot.state, [phi, -phi, 0.0, 0.0])
    assert (robot.motor, robot.time, robot.energy()) == ([phi, -phi], 0.0, 0.0)


def test_set_state_without_motors_puts_them_on_the_retainers():
    # the couplings unloaded: only the kinetic energy of the given rates is left
    robot = SimulatedRobot(r=0.4)
    x = [1.2, -0.3, 0.5, -0.5]
    robot.set_state(x)
    assert robot.motor == [1.2, -0.3]
    m = MODEL.inertia_matrix(1.2, -0.3)
    # the table's M against Eq. 2: 3e-14 apart here (measured)
    np.testing.assert_allclose(robot.energy(), 0.5 * np.array(x[2:]) @ m @ x[2:], rtol=2e-13)
    assert robot.run(hold(robot, 2)).r.shape == (2,)


def test_an_empty_command_reads_nothing_and_changes_nothing():
    robot = deflected_robot(PlantParameters(), 0.4, 1e-3)
    robot.run(hold(robot, 10))
    before = (list(robot.x), list(robot.motor), robot.time)
    meas = robot.run(np.zeros((0, 2)))
    assert meas.t.shape == meas.r.shape == meas.accel_tangential.shape == (0,)
    assert meas.retainer.shape == meas.motor.shape == (0, 2)
    assert (list(robot.x), list(robot.motor), robot.time) == before


# ---------------------------------------------------------------------- internals
def test_inertia_table_reproduces_eq2_to_1e_12():
    model = FrogLegModel()
    table = InertiaTable(model)
    phis = np.random.default_rng(11).uniform(*model.phi_range(), 500)
    got = np.array([table(phi) for phi in phis])
    m = model.inertia_matrix_phi(phis)
    dm = model.inertia_matrix_derivative(phis)

    def as_matrices(entries):
        return np.stack([np.stack([entries[:, 0], entries[:, 1]], -1),
                         np.stack([entries[:, 1], entries[:, 2]], -1)], -2)

    def relative_error(entries, exact):
        return np.linalg.norm(as_matrices(entries) - exact, axis=(1, 2)) / np.linalg.norm(
            exact, axis=(1, 2))

    # relative to the matrix norm: m12 itself passes close to zero (measured 6e-13, 1e-9)
    assert relative_error(got[:, :3], m).max() < 1e-12
    assert relative_error(got[:, 3:], dm).max() < 1e-8
    with pytest.raises(FloatingPointError, match='left the arm'):
        table(table.phi_max + 0.01)


def rk4_with_dynamics(params, x, motor_from, motor_to):
    """One control period of classical RK4 on dynamics(), the motors moving linearly."""
    x = np.asarray(x, dtype=float)
    motor_from, motor_to = np.asarray(motor_from, float), np.asarray(motor_to, float)
    rate = (motor_to - motor_from) / params.dt
    h = params.dt / params.substeps

    def f(t, state):
        return dynamics(t, state, np.concatenate([motor_from + rate * t, rate]), params)

    for j in range(params.substeps):
        t = j * h
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@pytest.mark.parametrize('substeps', [1, 3])
@pytest.mark.parametrize('magnetic_law', [False, True], ids=['linear coupling', 'magnetic law'])
def test_simulated_robot_steps_the_same_dynamics_function(substeps, magnetic_law):
    params = PlantParameters(substeps=substeps, magnetic_law=magnetic_law,
                             stiffness=(150.0, 156.0), damping=(1.0, 1.3))
    robot = SimulatedRobot(params, r=0.35, theta=0.2)
    x = np.array(robot.state) + [0.01, -0.004, 0.3, -0.7]
    motor = np.array(robot.motor)
    robot.set_state(x, motor=motor)
    target = motor + [0.002, -0.001]
    meas = robot.run([target])
    expected = rk4_with_dynamics(params, x, motor, target)
    np.testing.assert_allclose(robot.state, expected, rtol=1e-13, atol=1e-15)
    # and the accelerometer reads the dynamics' acceleration through the blade kinematics
    rate = (target - motor) / params.dt
    xdot = dynamics(0.0, robot.state, np.concatenate([target, rate]), params)
    np.testing.assert_array_equal(xdot[:2], robot.state[2:])
    phi = 0.5 * (robot.state[0] - robot.state[1])
    phid, thetad = 0.5 * (xdot[0] - xdot[1]), 0.5 * (xdot[0] + xdot[1])
    phidd, thetadd = 0.5 * (xdot[2] - xdot[3]), 0.5 * (xdot[2] + xdot[3])
    r = MODEL.radial_position(phi)
    dr, d2r = MODEL.radial_jacobian(phi), MODEL.radial_hessian(phi)
    np.testing.assert_allclose(meas.accel_radial[0], d2r * phid ** 2 + dr * phidd
                               - r * thetad ** 2, rtol=1e-12)
    np.testing.assert_allclose(meas.accel_tangential[0], 2 * dr * phid * thetad + r * thetadd,
                               rtol=1e-12)


def test_dynamics_is_time_invariant_and_in_equilibrium_at_rest():
    params = PlantParameters()
    robot = SimulatedRobot(params, r=0.45, theta=-1.0)
    x = robot.state
    u = np.concatenate([robot.motor, [0.0, 0.0]])
    np.testing.assert_array_equal(dynamics(0.0, x, u, params), 0.0)
    x2 = x + [1e-3, -2e-3, 0.1, 0.2]
    np.testing.assert_array_equal(dynamics(0.0, x2, u, params), dynamics(12.5, x2, u, params))


@pytest.mark.parametrize('changes, match', [
    (dict(stiffness=(153.0, -1.0)),
     r'^plant stiffness = \(153\.0, -1\.0\) must be two finite values >= 0\.001$'),
    (dict(stiffness=(153.0, 0.0009)), r'^plant stiffness = .* >= 0\.001$'),
    (dict(damping=(1.0,)), r'^plant damping = \(1\.0,\) must be two finite values >= 0$'),
    (dict(dt=0.0), r'^plant dt = 0\.0 s must be in \[1e-5, 0\.1\] s$'),
    (dict(dt=0.2), r'^plant dt = 0\.2 s'),
    (dict(dt=9e-6), r'^plant dt = 9e-06 s'),
    (dict(substeps=0), r'^plant substeps = 0 must be an integer in \[1, 1000\]$'),
    (dict(substeps=1001), r'^plant substeps = 1001 '),
    (dict(substeps=1.5), r'^plant substeps = 1\.5 '),
    (dict(pole_pairs=0), r'^plant pole_pairs = 0 must be an integer >= 1$'),
    (dict(accel_noise=-0.1), r'^plant accel_noise = -0\.1 must be finite and >= 0$'),
])
def test_nonphysical_plant_parameters_are_rejected(changes, match):
    with pytest.raises(ValueError, match=match):
        PlantParameters(**changes)


@pytest.mark.parametrize('changes', [
    dict(stiffness=(0.5, 0.001)), dict(damping=(0.0, 0.0)), dict(dt=1e-5), dict(dt=0.1),
    dict(substeps=1000), dict(pole_pairs=1, magnetic_law=True)])
def test_plant_parameters_at_the_ends_of_their_ranges_are_a_plant(changes):
    # the bounds are inclusive, as the refusals say: a 10 us or a 100 ms period, 1000 substeps,
    # a single pole pair, a coupling as soft as robot.coupling_stiffness allows (1e-3 N m/rad)
    params = PlantParameters(**changes)
    for name, value in changes.items():
        assert getattr(params, name) == value


def test_one_sample_at_a_time_reads_the_same_as_one_batch():
    # the realtime plant runs one sample per call, on the float path of the measurements
    rng = np.random.default_rng(8)
    batch, single = SimulatedRobot(r=0.3), SimulatedRobot(r=0.3)
    command = np.array(batch.motor) + np.cumsum(rng.normal(0.0, 1e-4, (300, 2)), axis=0)
    want = batch.run(command)
    # one sample a call, then two and three (the batch path on short batches)
    cuts = [*range(0, 100), *range(100, 200, 2), *range(200, 300, 3), 300]
    got = [single.run(command[a:b]) for a, b in zip(cuts[:-1], cuts[1:])]
    # (t accumulates one period per call, so it differs in the last bits)
    np.testing.assert_allclose(np.concatenate([m.t for m in got]), want.t, rtol=1e-12)
    for name in ('motor', 'retainer', 'velocity', 'r', 'theta', 'accel_radial',
                 'accel_tangential'):
        np.testing.assert_array_equal(np.concatenate([getattr(m, name) for m in got]),
                                      getattr(want, name), err_msg=name)


def test_inertia_table_refuses_phi_just_below_its_range():
    table = InertiaTable(FrogLegModel())
    with pytest.raises(FloatingPointError, match='left the arm'):
        table(table.phi0 - 0.5 * table.h)
    table(table.phi0)   # its first node is inside


def test_inertia_table_spans_the_workspace_and_80_mrad_beyond_either_end():
    # an overshoot of up to 0.08 rad (4.6 degrees) past the workspace is simulated, a larger one
    # is refused with the range in the message
    model = FrogLegModel()
    table = InertiaTable(model)
    lo, hi = model.phi_range()
    assert table.phi0 == lo - 0.08
    assert -1e-12 <= table.phi_max - (hi + 0.08) < table.h
    last = table.phi_max - 0.5 * table.h                  # inside the last interval
    # measured: 2.0e-12 relative (m12), 5e-13 (m11, m22)
    exact = model.inertia_matrix_phi(last)
    np.testing.assert_allclose(table(last)[:3], [exact[0, 0], exact[0, 1], exact[1, 1]],
                               rtol=1e-11)
    with pytest.raises(FloatingPointError, match=(
            rf"^phi = {table.phi_max + 0.5 * table.h:.4f} rad left the arm's modelled range "
            rf"\[{lo - 0.08:.3f}, {table.phi_max:.3f}\] rad: the simulated robot was driven "
            'out of its workspace$')):
        table(table.phi_max + 0.5 * table.h)


@pytest.mark.parametrize('noise', [0.0, 1e-3])
def test_a_one_sample_step_in_floats_equals_run_of_one_sample_bit_for_bit(noise):
    params = PlantParameters(position_noise=noise, angle_noise=noise, accel_noise=noise, seed=3)
    batch, single = SimulatedRobot(params, r=0.3), SimulatedRobot(params, r=0.3)
    rng = np.random.default_rng(1)
    m1, m2 = batch.motor
    for k in range(300):
        n1, n2 = m1 + 5e-4 * k + 2e-3 * rng.standard_normal(), m2 - 5e-4 * k
        m = batch.run(np.array([[n1, n2]]))
        expected = (*m.retainer[0], *m.velocity[0], m.r[0], m.theta[0], m.accel_radial[0],
                    m.accel_tangential[0])
        assert single.step(n1, n2) == tuple(float(x) for x in expected)
    assert (single.x, single.motor, single.time) == (batch.x, batch.motor, batch.time)


def test_a_one_sample_step_refuses_a_non_finite_command_and_leaves_the_state():
    robot = SimulatedRobot(PlantParameters(), r=0.4)
    before = list(robot.x)
    with pytest.raises(ValueError, match=NON_FINITE):
        robot.step(math.nan, 0.0)
    assert robot.x == before


@pytest.mark.parametrize('noise', [0.0, 1e-5])
def test_a_step_at_rest_on_its_fixed_point_gives_what_integrating_gives_bit_for_bit(noise):
    # after a move the vibration decays until the step leaves the state as it was; from then
    # on step() skips the integration, and nothing it returns or draws changes
    params = PlantParameters(angle_noise=noise, accel_noise=10 * noise, position_noise=noise)
    memo, plain = SimulatedRobot(params, r=0.22), SimulatedRobot(params, r=0.22)
    model = FrogLegModel()
    phi = model.half_angle(np.linspace(0.22, 0.30, 400))
    held = (float(phi[-1]), float(-phi[-1]))
    for robot in (memo, plain):
        robot.run(np.stack([phi, -phi], -1))
    fixed = 0
    for k in range(8000):
        plain._rest = None                      # integrates every step
        a, b = memo.step(*held), plain.step(*held)
        assert a == b and memo.x == plain.x
        fixed += memo._rest is not None
    assert fixed > 1000                         # the fixed point was reached and used
    # a new command leaves it at once
    assert memo.step(held[0] + 1e-3, held[1] - 1e-3) == plain.step(held[0] + 1e-3,
                                                                   held[1] - 1e-3)
    assert memo._rest is None
