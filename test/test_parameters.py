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

"""config/frogleg.yaml, doc/interfaces.md and the parameters the nodes declare agree.

rclpy ignores a key in a params file that no node declares, so a misspelt key in
config/frogleg.yaml would silently leave its default in force: every key of a node's section
must be a parameter that node declares, with the node's default as its value; every node
declares exactly its table of :mod:`frogleg_ros.ros.parameters`, with the table's defaults; and the
tables of doc/interfaces.md ("Node parameters") are written from those tables and must be
current and list exactly what each node declares.
"""

from pathlib import Path
import re

import pytest
from rclpy.parameter import Parameter
import yaml

from frogleg_ros.bag import BagWriter
from frogleg_ros.compensation.feedforward import identified_model
from frogleg_ros.core.robot_description import RobotDescription
from frogleg_ros.nodes.compensator import Compensator
from frogleg_ros.nodes.model_estimator import ModelEstimator
from frogleg_ros.nodes.plant.node import Plant
from frogleg_ros.nodes.recorder import Recorder
from frogleg_ros.nodes.replay import Replay
from frogleg_ros.nodes.trajectory_generator import TrajectoryGenerator
from frogleg_ros.ros.parameters import TABLES
from frogleg_ros.tools import parameter_doc
from frogleg_ros.tools.parameter_doc import render
from ros_testing import ros_graph  # noqa: I100,I201 (the tests' own helper module)

ROOT = Path(__file__).resolve().parent.parent
CONFIG = yaml.safe_load((ROOT / 'config' / 'frogleg.yaml').read_text())
DOC = (ROOT / 'doc' / 'interfaces.md').read_text()
NODES = {'trajectory_generator': TrajectoryGenerator, 'compensator': Compensator,
         'plant': Plant, 'model_estimator': ModelEstimator, 'recorder': Recorder,
         'replay': Replay}
#: the nodes that declare the robot description (robot.*)
DESCRIBED = {'trajectory_generator', 'compensator', 'plant', 'model_estimator'}
#: what each run sets on its command line (a bag to write or to play), never in the file: the
#: fixture sets them, so they are not the defaults
PER_RUN = {'recorder': {'output'}, 'replay': {'bag'}}
#: rclpy's own, and the control period of the shared section
COMMON = {'use_sim_time', 'start_type_description_service', 'control_period'}
#: declared by rclpy itself
RCLPY = {'use_sim_time', 'start_type_description_service'}
#: declared with no value (the table's None), then set by the node from the identification file
_IDENTIFIED = identified_model(RobotDescription())
FROM_FILE = {'compensator': {'radial_stiffness': _IDENTIFIED.radial_stiffness,
                             'radial_damping': _IDENTIFIED.radial_damping}}


def _flatten(tree: dict, prefix: str = '') -> dict:
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f'{prefix}{key}.'))
        else:
            out[f'{prefix}{key}'] = value
    return out


def _declared(node) -> dict:
    """name -> value of every parameter a node declares (None: declared with no value)."""
    names = node.list_parameters([], 0).names
    return {name: node.get_parameter_or(name).value for name in names}


@pytest.fixture(scope='module')
def declared(tmp_path_factory) -> dict[str, dict]:
    tmp = tmp_path_factory.mktemp('parameters')
    with BagWriter(tmp / 'played') as bag:
        bag.add_topic('/a', 'std_msgs/msg/String')
    per_run = {'recorder': [Parameter('output', value=str(tmp / 'recorded'))],
               'replay': [Parameter('bag', value=str(tmp / 'played'))]}
    with ros_graph() as (context, _):
        nodes = {name: cls(context=context, parameter_overrides=per_run.get(name, []))
                 for name, cls in NODES.items()}
        try:
            return {name: _declared(node) for name, node in nodes.items()}
        finally:
            for node in nodes.values():
                if isinstance(node, Plant):
                    node.stop_sampling()
                node.destroy_node()


def test_the_config_file_has_a_section_for_every_node_and_no_other():
    sections = {key.rsplit('/', 1)[-1] for key in CONFIG if key != '/**'}
    assert sections == set(NODES)


@pytest.mark.parametrize('node_name', sorted(NODES))
def test_every_key_of_a_node_section_is_declared_with_that_default(declared, node_name):
    section = _flatten(CONFIG[f'/**/{node_name}']['ros__parameters'])
    params = declared[node_name]
    unknown = sorted(set(section) - set(params))
    assert not unknown, (f'config/frogleg.yaml /**/{node_name} sets {unknown}, which the node '
                         'does not declare (rclpy would ignore them)')
    per_run = sorted(set(section) & PER_RUN.get(node_name, set()))
    assert not per_run, f'config/frogleg.yaml /**/{node_name} sets {per_run}, which each run sets'

    for key, value in section.items():
        assert params[key] == value, f'{node_name}.{key}: file {value!r}, default {params[key]!r}'


def test_every_shared_key_is_declared_with_that_default(declared):
    shared = _flatten(CONFIG['/**']['ros__parameters'])
    for key, value in shared.items():
        users = [name for name, params in declared.items() if key in params]
        assert users, f'config/frogleg.yaml /** sets {key}, which no node declares'
        for name in users:
            assert declared[name][key] == pytest.approx(value), f'{name}.{key}'
    for name in DESCRIBED:   # the description is every robot node's
        assert {k for k in shared if k.startswith('robot.')} <= set(declared[name]), name
    for name in set(NODES) - DESCRIBED:
        assert not [k for k in declared[name] if k.startswith('robot.')], name


@pytest.mark.parametrize('node_name', sorted(NODES))
def test_every_node_declares_its_table_with_the_table_defaults(declared, node_name):
    params = declared[node_name]
    table = TABLES[node_name]
    own = {n for n in params if not n.startswith('robot.')} - COMMON
    assert own == set(table) - COMMON
    description = RobotDescription() if node_name in DESCRIBED else None
    for name, param in table.items():
        if name in PER_RUN.get(node_name, set()):
            continue
        if name in FROM_FILE.get(node_name, {}):
            assert param.default is None
            assert params[name] == FROM_FILE[node_name][name], f'{node_name}.{name}'
            continue
        default = param.resolve(description).default
        if param.array_of is str and default is not None:
            default = list(default)
        assert params[name] == default, f'{node_name}.{name}'


def test_the_interfaces_doc_tables_are_written_from_the_parameter_tables():
    assert render(DOC) == DOC, ('doc/interfaces.md\'s parameter tables are stale: run '
                                'python -m frogleg_ros.tools.parameter_doc')


@pytest.mark.parametrize('node_name', sorted(NODES))
def test_the_interfaces_doc_table_lists_exactly_what_the_node_declares(declared, node_name):
    block = DOC[DOC.index(f'<!-- parameters: {node_name} -->'):]
    block = block[:block.index('<!-- end parameters -->')]
    rows = re.findall(r'^\| `([a-z_0-9]+)` \| ([a-z\[\]]+) \| ([^|]*) \|', block,
                      flags=re.M)
    own = {n: v for n, v in declared[node_name].items() if not n.startswith('robot.')}
    assert {name for name, _, _ in rows} == set(own) - RCLPY
    kinds = {bool: 'bool', int: 'integer', float: 'double', str: 'string', list: 'string[]',
             type(None): 'string[]'}
    for name, kind, default in rows:
        value = own[name]
        assert kind == kinds[type(value)], name
        if name in PER_RUN.get(node_name, set()):
            continue        # the fixture set it
        if name in FROM_FILE.get(node_name, {}):
            assert default.strip() == 'not set', name
            continue        # the node set it from the identification file
        if isinstance(value, bool):
            shown = 'true' if value else 'false'
        elif isinstance(value, list):
            shown = '[' + ', '.join(value) + ']'
        elif value is None:
            shown = 'not set'
        else:
            shown = "''" if value == '' else value
        assert default.strip() == (f'{shown:g}' if isinstance(shown, float) else str(shown)), name


def test_the_robot_table_lists_every_robot_parameter_with_its_default(declared):
    block = DOC[DOC.index('<!-- parameters: robot -->'):]
    block = block[:block.index('<!-- end parameters -->')]
    rows = dict(re.findall(r'^\| `(robot\.[a-z_]+)` \| double \| ([^|]*) \|', block,
                           flags=re.M))
    robot = {n: v for n, v in declared['plant'].items() if n.startswith('robot.')}
    assert set(rows) == set(robot)
    for name, value in robot.items():
        assert float(rows[name]) == pytest.approx(value, rel=1e-5), name


def test_a_stale_doc_table_is_rewritten_and_the_check_fails_on_it(tmp_path):
    stale = DOC.replace('| `max_velocity` | double | 0.2 |', '| `max_velocity` | double | 0.3 |')
    assert stale != DOC and render(stale) == DOC
    path = tmp_path / 'interfaces.md'
    path.write_text(stale)
    assert parameter_doc.main(['--check', str(path)]) == 1
    assert path.read_text() == stale            # --check writes nothing
    assert parameter_doc.main([str(path)]) == 0
    assert path.read_text() == DOC
    assert parameter_doc.main(['--check', str(path)]) == 0


def test_a_doc_block_for_an_unknown_node_or_a_missing_block_is_an_error():
    with pytest.raises(ValueError, match="'planter'.*no table"):
        render(DOC.replace('<!-- parameters: plant -->', '<!-- parameters: planter -->'))
    start = DOC.index('<!-- parameters: compensator -->')
    end = DOC.index('<!-- end parameters -->', start) + len('<!-- end parameters -->')
    with pytest.raises(ValueError, match=r"no parameter block for \['compensator'\]"):
        render(DOC[:start] + DOC[end:])


def test_a_table_entry_computes_its_default_when_resolved_and_needs_a_description_for_names():
    from frogleg_ros.ros.parameters import Param
    calls = []
    param = Param(lambda: calls.append(1) or f'bags/run{len(calls)}', 'a computed default')
    first, second = param.resolve(None).default, param.resolve(None).default
    assert [first, second] == ['bags/run1', 'bags/run2']
    with pytest.raises(ValueError, match='robot description'):
        Param(0.3, 'a bound named by attribute', 'r_min', 1.0).resolve(None)
    resolved = Param(0.3, 'x', 'r_min', 1.0).resolve(RobotDescription())
    assert resolved.low == RobotDescription().r_min
