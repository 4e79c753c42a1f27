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

"""A payload (wafer) at the blade: the model, the simulated robot and the experiment's options."""

import json
from pathlib import Path

import numpy as np
import pytest

from frogleg_ros.core.model import FrogLegModel, payload_model
from frogleg_ros.core.robot_description import ConfigError
from frogleg_ros.execution.simulated_robot import PlantParameters, SimulatedRobot
from frogleg_ros.tools import experiment

MODEL = FrogLegModel(radial_stiffness=152.94, radial_damping=1.118)
WAFER = 0.128
IDENTIFIED = Path(__file__).resolve().parent.parent / 'config' / 'identified.yaml'


def test_a_point_mass_at_the_blade_adds_m_r_prime_squared_over_two_to_m_r():
    # independent of Eq. 2's bookkeeping: a point mass m at r(phi) adds m (dr/dphi)^2 / 2 to
    # M_r = M_c[0, 0] / 2 and m r^2 / 2 to M_theta
    loaded = payload_model(MODEL, WAFER)
    assert loaded.radial_stiffness == MODEL.radial_stiffness
    assert loaded.radial_damping == MODEL.radial_damping
    r = np.linspace(0.22, 0.58, 7)
    phi = MODEL.half_angle(r)
    dr = MODEL.radial_jacobian(phi)
    np.testing.assert_allclose(loaded.effective_inertia(r) - MODEL.effective_inertia(r),
                               0.5 * WAFER * dr ** 2, rtol=1e-12)
    np.testing.assert_allclose(loaded.theta_inertia(r) - MODEL.theta_inertia(r),
                               0.5 * WAFER * r ** 2, rtol=1e-12)
    assert payload_model(MODEL, 0.0) is MODEL
    with pytest.raises(ConfigError, match='payload_mass'):
        payload_model(MODEL, -0.1)
    with pytest.raises(ValueError, match='not a number'):
        payload_model(MODEL, 'heavy')


def test_simulated_robot_takes_the_wafer_mid_run_and_keeps_its_state():
    robot = SimulatedRobot(PlantParameters(), r=0.4)
    robot.run(np.tile(robot.motor, (5, 1)))
    before = robot.state
    robot.set_payload(WAFER)
    np.testing.assert_array_equal(robot.state, before)
    assert robot.params.description.payload_mass == WAFER
    # the loaded arm rings at the lower frequency: free oscillation from a coupling offset
    truth = FrogLegModel()                         # the robot's own coupling, 153 N m/rad
    for mass, want in ((0.0, truth.natural_frequency(0.4)),
                       (WAFER, payload_model(truth, WAFER).natural_frequency(0.4))):
        bot = SimulatedRobot(PlantParameters(damping=(0.0, 0.0), coriolis=False), r=0.4)
        bot.set_payload(mass)
        q1, q2, _, _ = bot.state
        bot.set_state([q1 + 1e-5, q2 - 1e-5, 0.0, 0.0], motor=[q1, q2])
        r = bot.run(np.tile([q1, q2], (2000, 1))).r
        crossings = np.flatnonzero(np.diff(np.sign(r - r.mean())) != 0)
        f = (len(crossings) - 1) / 2 / ((crossings[-1] - crossings[0]) * 0.001)
        assert f == pytest.approx(want, rel=2e-3)
    with pytest.raises(ConfigError, match='payload_mass'):
        robot.set_payload(1e3)


def test_experiment_runs_with_a_wafer_known_and_unknown(capsys):
    args = ['--identification', str(IDENTIFIED), '--moves', '0.22:0.58',
            '--controllers', 'ltv', '--json', '-q', '--payload-mass', str(WAFER)]
    assert experiment.main(args) == 0
    known = json.loads(capsys.readouterr().out)
    assert experiment.main(args + ['--model-payload-mass', '0']) == 0
    unknown = json.loads(capsys.readouterr().out)
    assert known['payload_mass_kg'] == {'plant': WAFER, 'model': WAFER}
    assert unknown['payload_mass_kg'] == {'plant': WAFER, 'model': 0.0}
    assert known['average_rms_um']['ltv'] < 5.0 < unknown['average_rms_um']['ltv']
