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

"""Tests for frogleg_ros.core.robot_description: the shipped params files and their validation.

Every rejected configuration must say which key is wrong and what would be right.
"""

from pathlib import Path

import numpy as np
import pytest
import yaml

from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.robot_description import (ConfigError, load_params_file, PARAMETER_RANGES,
                                                RobotDescription)

CONFIG_DIR = Path(__file__).resolve().parent.parent / 'config'
FROGLEG_YAML = CONFIG_DIR / 'frogleg.yaml'
IDENTIFIED_YAML = CONFIG_DIR / 'identified.yaml'


def write_params(path: Path, robot=None, extra=None) -> Path:
    """A ROS 2 params file with ``/**: ros__parameters: robot: robot`` (and ``extra``)."""
    params = dict(extra or {})
    if robot is not None:
        params['robot'] = robot
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}))
    return path


def robot_section(**changes):
    """The default robot mapping with some keys changed (a value of None removes the key)."""
    robot = RobotDescription().as_dict()
    for key, value in changes.items():
        if value is None:
            robot.pop(key)
        else:
            robot[key] = value
    return robot


# ---------------------------------------------------------------------- shipped files
def test_shipped_params_file_is_the_default_description():
    assert RobotDescription.from_params_file(FROGLEG_YAML) == RobotDescription()


def test_shipped_params_file_holds_table_1():
    # Read with plain yaml, not the module's loader: the paper's Table 1 in SI units.
    robot = yaml.safe_load(FROGLEG_YAML.read_text())['/**']['ros__parameters']['robot']
    expected = dict(upper_arm_mass=2.35, upper_arm_inertia=17.97e-3, forearm_mass=0.15,
                    forearm_inertia=0.74e-3, blade_mass=0.17, blade_inertia=0.94e-3,
                    coupling_stiffness=153.0, coupling_damping=1.12)
    for key, value in expected.items():
        np.testing.assert_allclose(robot[key], value, rtol=1e-12, err_msg=key)


def test_model_from_params_file_uses_the_description_coupling_by_default():
    model = FrogLegModel.from_params_file(FROGLEG_YAML)
    assert model.description == RobotDescription()
    assert (model.radial_stiffness, model.radial_damping) == (153.0, 1.12)


def test_model_from_params_file_takes_k_r_and_b_r_from_the_identification():
    model = FrogLegModel.from_params_file(FROGLEG_YAML, identification=IDENTIFIED_YAML)
    identified = yaml.safe_load(IDENTIFIED_YAML.read_text())['/**']['ros__parameters']['model']
    assert model.radial_stiffness == identified['radial_stiffness']
    assert model.radial_damping == identified['radial_damping']
    # the shipped identification is the simulated robot's: close to Table 1
    np.testing.assert_allclose(model.radial_stiffness, 153.0, rtol=0.02)
    np.testing.assert_allclose(model.radial_damping, 1.12, rtol=0.1)


@pytest.mark.parametrize('identified', [None, {'radial_stiffness': 140.5, 'radial_damping': 0.9}])
def test_model_from_params_file_is_the_arm_the_file_describes(tmp_path, identified):
    # another arm than the default, with K_r and B_r from a file holding only those two keys
    arm = robot_section(upper_arm_length=0.3, forearm_length=0.4, wrist_half_spacing=0.02,
                        r_min=0.36, r_max=0.7, coupling_stiffness=120.0, coupling_damping=0.8)
    path = write_params(tmp_path / 'robot.yaml', arm)
    ident = None
    if identified is not None:
        ident = write_params(tmp_path / 'identified.yaml', extra={'model': identified})
    model = FrogLegModel.from_params_file(path, identification=ident)
    assert model.description == RobotDescription(**arm)
    expected = identified or {'radial_stiffness': 120.0, 'radial_damping': 0.8}
    assert (model.radial_stiffness, model.radial_damping) == (expected['radial_stiffness'],
                                                              expected['radial_damping'])


@pytest.mark.parametrize('model_section', [{'radial_stiffness': 150}, 'fit', None])
def test_identification_file_without_a_model_section_is_rejected(tmp_path, model_section):
    extra = {} if model_section is None else {'model': model_section}
    bad = write_params(tmp_path / 'identified.yaml', extra=extra)
    with pytest.raises(ConfigError, match=r'identified.yaml: expected /\*\*: ros__parameters: '
                                          r'model: \{radial_stiffness, radial_damping\}; run '
                                          r'`ros2 run frogleg_ros identify` to write it$'):
        FrogLegModel.from_params_file(FROGLEG_YAML, identification=bad)


def test_description_survives_a_round_trip_through_a_params_file(tmp_path):
    desc = RobotDescription(upper_arm_length=0.3, forearm_length=0.4, wrist_half_spacing=0.02,
                            r_min=0.36, r_max=0.7, payload_mass=0.128, payload_offset_x=0.01)
    path = write_params(tmp_path / 'robot.yaml', desc.as_dict())
    assert RobotDescription.from_params_file(path) == desc


def test_node_section_is_merged_over_the_shared_section(tmp_path):
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump({
        '/**': {'ros__parameters': {'robot': robot_section(), 'control_period': 0.001}},
        'compensator': {'ros__parameters': {'control_period': 0.002, 'robot': {'r_max': 0.5}}},
    }))
    shared = load_params_file(path)
    merged = load_params_file(path, 'compensator')
    assert shared['control_period'] == 0.001 and shared['robot']['r_max'] == 0.58
    assert merged['control_period'] == 0.002 and merged['robot']['r_max'] == 0.5
    assert merged['robot']['r_min'] == 0.22          # merged key by key, not replaced
    assert RobotDescription.from_mapping(merged['robot']).r_max == 0.5


# ---------------------------------------------------------------------- rejected values
BAD_ROBOTS = [
    # (changes to the default robot section, substrings the message must contain)
    pytest.param(dict(blade_mass=-0.1), ['robot.blade_mass', '[0, 100] kg'], id='negative mass'),
    pytest.param(dict(forearm_inertia=None), ['missing', 'robot.forearm_inertia', '[0, 10]'],
                 id='missing key'),
    pytest.param(dict(blade_masss=0.17), ['unknown', 'blade_masss'], id='unknown key'),
    pytest.param(dict(r_max=0.75), ['robot.r_max', 'cannot be reached', '0.7494'],
                 id='r_max beyond reach'),
    pytest.param(dict(r_min=0.15), ['robot.r_min', 'cannot be reached', '0.1918'],
                 id='r_min nearer than the folded arm'),
    pytest.param(dict(r_min=0.5, r_max=0.4), ['robot.r_min', 'below robot.r_max'],
                 id='r_min above r_max'),
    pytest.param(dict(r_min=0.4, r_max=0.4), ['robot.r_min', 'below robot.r_max'],
                 id='r_min equal to r_max'),
    pytest.param(dict(upper_arm_length='long'), ['robot.upper_arm_length', 'not a number',
                                                 '[0.01, 2]'], id='non-numeric'),
    pytest.param(dict(coupling_stiffness=True), ['robot.coupling_stiffness', 'not a number'],
                 id='boolean'),
    pytest.param(dict(coupling_damping=float('nan')), ['robot.coupling_damping',
                                                       '[0, 10000]'], id='NaN'),
    pytest.param(dict(coupling_stiffness=0.0), ['robot.coupling_stiffness', '[0.001, 1e+06]'],
                 id='zero stiffness'),
    pytest.param(dict(blade_mass=0.0), ['robot.blade_mass', '> 0'], id='massless blade'),
]


@pytest.mark.parametrize('changes, expected', BAD_ROBOTS)
def test_bad_robot_description_is_rejected_naming_the_key_and_the_range(tmp_path, changes,
                                                                        expected):
    path = write_params(tmp_path / 'robot.yaml', robot_section(**changes))
    with pytest.raises(ConfigError) as raised:
        RobotDescription.from_params_file(path)
    for text in expected:
        assert text in str(raised.value)
    # the model refuses it the same way
    with pytest.raises(ConfigError):
        FrogLegModel.from_params_file(path)


@pytest.mark.parametrize('key', sorted(PARAMETER_RANGES))
def test_every_key_has_its_range_enforced(key):
    low, high, unit, _ = PARAMETER_RANGES[key]
    with pytest.raises(ConfigError, match=f'robot.{key} ') as raised:
        RobotDescription(**{key: high + 1.0})
    assert f'[{low:g}, {high:g}]' in str(raised.value)
    with pytest.raises(ConfigError, match=f'robot.{key} '):
        RobotDescription(**{key: low - 1.0})


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)


# ---------------------------------------------------------------------- rejected files
def test_missing_params_file_is_rejected(tmp_path):
    with pytest.raises(ConfigError, match='not found'):
        RobotDescription.from_params_file(tmp_path / 'nowhere.yaml')


def test_params_file_without_a_robot_section_is_rejected(tmp_path):
    path = write_params(tmp_path / 'params.yaml', extra={'control_period': 0.001})
    with pytest.raises(ConfigError, match='no robot description'):
        RobotDescription.from_params_file(path)


@pytest.mark.parametrize('text, match', [
    pytest.param('- just\n- a list\n', 'expected a ROS 2 params file', id='a list'),
    pytest.param('/**: {ros__parameters: [unclosed\n', 'not valid YAML', id='broken YAML'),
    pytest.param('/**:\n  robot: {}\n', 'no ros__parameters', id='no ros__parameters'),
    pytest.param('/**:\n  ros__parameters:\n    robot: 3\n', 'expected a mapping',
                 id='robot is not a mapping'),
])
def test_malformed_params_file_is_rejected(tmp_path, text, match):
    path = tmp_path / 'params.yaml'
    path.write_text(text)
    with pytest.raises(ConfigError, match=match):
        RobotDescription.from_params_file(path)
