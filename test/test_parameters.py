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
must be a parameter that node declares, with the node's default as its value, and the node's
bullet in doc/interfaces.md ("Node parameters") must name each of its parameters; and every
node declares exactly its table of :mod:`frogleg_ros.parameters`, with the table's defaults.
"""

from pathlib import Path
import re

import pytest
from rclpy.parameter import Parameter
import yaml

from frogleg_ros.bag import BagWriter
from frogleg_ros.nodes.compensator import Compensator
from frogleg_ros.nodes.plant import Plant
from frogleg_ros.nodes.recorder import Recorder
from frogleg_ros.nodes.replay import Replay
from frogleg_ros.nodes.trajectory_generator import TrajectoryGenerator
from frogleg_ros.parameters import TABLES
from frogleg_ros.robot_description import RobotDescription
from ros_testing import ros_graph  # noqa: I100,I201 (the tests' own helper module)

ROOT = Path(__file__).resolve().parent.parent
CONFIG = yaml.safe_load((ROOT / 'config' / 'frogleg.yaml').read_text())
DOC = (ROOT / 'doc' / 'interfaces.md').read_text()
NODES = {'trajectory_generator': TrajectoryGenerator, 'compensator': Compensator,
         'plant': Plant, 'recorder': Recorder, 'replay': Replay}
#: the nodes that declare the robot description (robot.*)
DESCRIBED = {'trajectory_generator', 'compensator', 'plant'}
#: what each run sets on its command line (a bag to write or to play), never in the file: the
#: fixture sets them, so they are not the defaults
PER_RUN = {'recorder': {'output'}, 'replay': {'bag'}}
#: rclpy's own, and the control period of the shared section
COMMON = {'use_sim_time', 'start_type_description_service', 'control_period'}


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


def _doc_section(node_name: str) -> str:
    section = DOC[DOC.index('## Node parameters'):]
    match = re.search(rf'^- {node_name}:(.*?)(?=^- |^#|\Z)', section, flags=re.M | re.S)
    assert match, f'doc/interfaces.md has no "- {node_name}:" bullet under Node parameters'
    return match.group(1)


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
        default = param.resolve(description).default
        if param.array_of is str and default is not None:
            default = list(default)
        assert params[name] == default, f'{node_name}.{name}'


@pytest.mark.parametrize('node_name', sorted(NODES))
def test_the_interfaces_doc_names_every_parameter_of_a_node(declared, node_name):
    text = _doc_section(node_name)
    named = set(re.findall(r'`([a-z_0-9]+)`', text))
    named |= {f'{n}_{i}' for n in re.findall(r'`([a-z_]+)_1/2`', text) for i in (1, 2)}
    own = {n for n in declared[node_name] if not n.startswith('robot.')} - COMMON
    assert not sorted(own - named), (f'doc/interfaces.md does not describe {node_name}\'s '
                                     f'{sorted(own - named)}')
    anywhere = {k for params in declared.values() for k in params}
    stale = sorted(n for n in named - own - COMMON if '_' in n and n not in anywhere
                   and not re.fullmatch(r'[a-z_]+_[12]', n) or n in anywhere - own - COMMON)
    assert not stale, f'doc/interfaces.md names {stale} for {node_name}, which it does not declare'


def test_a_table_entry_computes_its_default_when_resolved_and_needs_a_description_for_names():
    from frogleg_ros.parameters import Param
    calls = []
    param = Param(lambda: calls.append(1) or f'bags/run{len(calls)}', 'a computed default')
    first, second = param.resolve(None).default, param.resolve(None).default
    assert [first, second] == ['bags/run1', 'bags/run2']
    with pytest.raises(ValueError, match='robot description'):
        Param(0.3, 'a bound named by attribute', 'r_min', 1.0).resolve(None)
    resolved = Param(0.3, 'x', 'r_min', 1.0).resolve(RobotDescription())
    assert resolved.low == RobotDescription().r_min
