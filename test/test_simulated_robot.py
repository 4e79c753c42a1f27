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

"""Tests for frogleg_ros.simulated_robot: the plant of Eq. 1 with Coriolis terms, its sensors.

Free oscillations are started by deflecting the retainers with set_state while the motors hold
still; the references are the model's natural frequency and damping ratio, conservation of
energy, a run with ten RK4 substeps, and the kinematics of a steadily rotating arm.
"""

import math

import numpy as np
import pytest

from frogleg_ros.model import FrogLegModel
from frogleg_ros.simulated_robot import dynamics, InertiaTable, PlantParameters, SimulatedRobot

MODEL = FrogLegModel()
DT = 0.001

POSES = [pytest.param(0.22, id='r=220mm'), pytest.param(0.40, id='r=400mm'),
         pytest.param(0.58, id='r=580mm')]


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


# ---------------------------------------------------------------------- free vibration
@pytest.mark.parametrize('r', POSES)
def test_free_undamped_oscillation_rings_at_the_model_natural_frequency(r):
    robot = deflected_robot(PlantParameters(damping=(0.0, 0.0)), r, 1e-4)
    f_model = MODEL.natural_frequency(r)
    n = int(round(21.5 / f_model / DT))                   # about 21 periods
    meas = robot.run(hold(robot, n))
    crossings = upward_crossings(meas.t, meas.r - r)
    assert len(crossings) >= 20
    f_measured = (len(crossings) - 1) / (crossings[-1] - crossings[0])
    # measured: within 1e-7 of the model at all three poses
    np.testing.assert_allclose(f_measured, f_model, rtol=0.005)


@pytest.mark.parametrize('r', POSES)
def test_coupling_damping_decays_free_oscillation_at_the_model_damping_ratio(r):
    robot = deflected_robot(PlantParameters(), r, 1e-3)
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
    np.testing.assert_allclose(np.std(first.r - quiet.r), 1e-6, rtol=0.1)
    np.testing.assert_allclose(np.std(first.accel_radial - quiet.accel_radial), 0.01, rtol=0.1)


@pytest.mark.parametrize('command', [
    pytest.param(np.zeros((5, 3)), id='three columns'),
    pytest.param(np.zeros(2), id='one sample as a vector'),
    pytest.param(np.zeros((5, 2, 1)), id='three dimensions'),
    pytest.param([[0.1, math.nan]], id='NaN'),
    pytest.param([[0.1, -0.1], [math.inf, 0.0]], id='inf'),
    pytest.param([['a', 'b']], id='text'),
])
def test_bad_motor_command_raises_and_leaves_the_robot_untouched(command):
    robot = deflected_robot(PlantParameters(), 0.4, 1e-3)
    robot.run(hold(robot, 10))
    before = (robot.state, list(robot.motor), robot.time, robot.energy())
    with pytest.raises(ValueError):
        robot.run(command)
    np.testing.assert_array_equal(robot.state, before[0])
    assert (list(robot.motor), robot.time, robot.energy()) == before[1:]


@pytest.mark.parametrize('r', [0.1, 0.7, math.nan])
def test_robot_cannot_start_outside_the_workspace(r):
    with pytest.raises(ValueError, match='outside the workspace'):
        SimulatedRobot(r=r)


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
    (dict(stiffness=(153.0, -1.0)), 'stiffness'),
    (dict(damping=(1.0,)), 'damping'),
    (dict(dt=0.0), 'dt'),
    (dict(substeps=0), 'substeps'),
    (dict(substeps=1.5), 'substeps'),
    (dict(pole_pairs=0), 'pole_pairs'),
    (dict(accel_noise=-0.1), 'accel_noise'),
])
def test_nonphysical_plant_parameters_are_rejected(changes, match):
    with pytest.raises(ValueError, match=match):
        PlantParameters(**changes)


def test_one_sample_at_a_time_reads_the_same_as_one_batch():
    # the realtime plant runs one sample per call, on the float path of the measurements
    rng = np.random.default_rng(8)
    batch, single = SimulatedRobot(r=0.3), SimulatedRobot(r=0.3)
    command = np.array(batch.motor) + np.cumsum(rng.normal(0.0, 1e-4, (300, 2)), axis=0)
    want = batch.run(command)
    got = [single.run(command[k:k + 1]) for k in range(len(command))]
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
    with pytest.raises(ValueError, match='non-finite'):
        robot.step(math.nan, 0.0)
    assert robot.x == before
