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

"""The package's layering, read from the imports (``ast``, nothing is imported).

The subpackages follow a goal's data: ``core`` (the ground floor) -> ``planning`` (goal ->
reference) -> ``compensation`` (reference -> command) -> ``execution`` (command -> motion) ->
``estimation`` (motion -> model) -> ``analysis`` (runs scored); ``bag`` stands on ``core``
alone; ``ros`` (what several nodes share), then ``nodes``, ``clients`` and ``tools`` on top.
A module imports only from its own subpackage and the ones before it (a tool imports no other
tool, a node no other node), no modules import each other in a loop, and rclpy (a ROS graph)
is imported only in ``ros``, ``nodes``, ``clients`` and ``tools``. A tool's module is named for
its executable and no library module has its name. The parameter tables (``ros.parameters``)
import ``core`` only.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / 'frogleg_ros'

#: The stages in order; each may import itself and the ones before it, and no later one.
STAGES = ('core', 'planning', 'compensation', 'execution', 'estimation', 'analysis')
#: What each subpackage may import besides itself.
ALLOWED = {stage: set(STAGES[:i]) for i, stage in enumerate(STAGES)}
ALLOWED['bag'] = {'core'}
ALLOWED['analysis'] |= {'bag'}
LIBRARY = set(STAGES) | {'bag'}
ALLOWED['ros'] = LIBRARY
ALLOWED['nodes'] = LIBRARY | {'ros'}
ALLOWED['clients'] = LIBRARY | {'ros'}
ALLOWED['tools'] = LIBRARY | {'ros', 'clients'}
#: Where rclpy may be imported; elsewhere only its byte-level deserializer (no ROS graph).
ROS_SIDE = {'ros', 'nodes', 'clients', 'tools'}
RCLPY_ANYWHERE = {'rclpy.serialization'}
#: Imports that break the rules, each to be removed (none may be added).
KNOWN: set[tuple[str, str]] = set()


def modules(root: Path) -> dict[str, Path]:
    """Every module under ``root`` (a package directory) by its dotted name."""
    out = {}
    for path in sorted(root.rglob('*.py')):
        parts = path.relative_to(root.parent).with_suffix('').parts
        if parts[-1] == '__init__':
            parts = parts[:-1]
        out['.'.join(parts)] = path
    return out


def imports(path: Path, known: set[str]) -> list[tuple[str, int]]:
    """The modules ``path`` imports (anywhere in it, also under ``TYPE_CHECKING``), with lines:
    package modules resolved to the module (``from pkg import mod`` is ``pkg.mod``), others
    by their full name."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            for a in node.names:
                full = f'{node.module}.{a.name}'
                out.append((full if full in known else node.module, node.lineno))
        elif isinstance(node, ast.ImportFrom):
            raise AssertionError(f'{path}:{node.lineno}: a relative import; write it absolute')
    return out


def subpackage(module: str) -> str:
    """``frogleg_ros.planning.trajectory`` -> ``planning``; the package itself -> ``''``."""
    parts = module.split('.')
    return parts[1] if len(parts) > 1 else ''


def violations(root: Path) -> list[str]:
    """Every broken rule of the layering in the package at ``root``, one line each."""
    mods = modules(root)
    name = root.name
    found = []
    graph = {m: set() for m in mods}
    for mod, path in mods.items():
        here = subpackage(mod)
        if here not in ALLOWED and mod != name:
            found.append(f'{mod}: not in a subpackage of the layering ({", ".join(ALLOWED)})')
            continue
        for target, line in imports(path, set(mods)):
            where = f'{path.relative_to(root.parent)}:{line}'
            if target.split('.')[0] == 'rclpy' and here not in ROS_SIDE and not any(
                    target == r or target.startswith(r + '.') for r in RCLPY_ANYWHERE):
                found.append(f'{where}: {mod} imports {target} outside {sorted(ROS_SIDE)}')
            if target.split('.')[0] != name:
                continue
            target = next((t for t in (target, target.rsplit('.', 1)[0]) if t in mods), target)
            graph[mod].add(target)
            there = subpackage(target)
            if (mod, target) in KNOWN:
                continue
            if here == 'tools' and there == 'tools' and mod != f'{name}.tools':
                found.append(f'{where}: {mod} imports another tool, {target}')
                continue
            if there == here:
                continue
            if here == 'nodes' and there == 'nodes':
                continue
            if there not in ALLOWED.get(here, set()):
                found.append(f'{where}: {mod} ({here}) imports {target} ({there}), a later '
                             'stage or a side it may not lean on')
        if here == 'nodes' and mod.count('.') > 1:
            own = '.'.join(mod.split('.')[:3])
            for target in graph[mod]:
                if subpackage(target) == 'nodes' and not target.startswith(own):
                    found.append(f'{mod} imports another node, {target}')
    found += [' -> '.join(c) + ': an import cycle' for c in cycles(graph)]
    tools = {m.rsplit('.', 1)[1] for m in mods if subpackage(m) == 'tools' and m.count('.') > 1}
    for mod in (m for m in mods if m.count('.') > 1):
        stem = mod.rsplit('.', 1)[1]
        if subpackage(mod) != 'tools' and stem in tools:
            found.append(f'{mod}: a library module named as the tool {name}.tools.{stem}')
    return found


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_package_follows_its_layering():
    assert violations(PACKAGE) == []


def test_every_subpackage_says_what_it_owns():
    missing = [str(p.relative_to(PACKAGE.parent)) for p in sorted(PACKAGE.rglob('__init__.py'))
               if not ast.get_docstring(ast.parse(p.read_text()))]
    assert missing == []


def test_the_parameter_tables_read_their_defaults_from_the_ground_floor():
    # the tables every node declares from: defaults shared with a stage are in core
    # (frogleg_ros.core.defaults), so declaring parameters pulls in no stage's code
    mods = modules(PACKAGE)
    path = mods['frogleg_ros.ros.parameters']
    ours = [t for t, _ in imports(path, set(mods)) if t.split('.')[0] == 'frogleg_ros']
    assert ours and all(subpackage(t) == 'core' for t in ours), ours


def test_known_exceptions_still_exist():
    # an exception that is gone must leave KNOWN, so that it cannot come back unnoticed
    mods = modules(PACKAGE)
    edges = {(m, t) for m, p in mods.items() for t, _ in imports(p, set(mods))}
    assert KNOWN <= edges


def test_every_executable_is_a_tool_or_a_node():
    # what setup.py runs is named for the executable, under tools/ or nodes/
    setup = (PACKAGE.parent / 'setup.py').read_text()
    table = ast.literal_eval(setup[setup.index('EXECUTABLES = {') + len('EXECUTABLES = '):
                                   setup.index('}', setup.index('EXECUTABLES = {')) + 1])
    for exe, target in table.items():
        module = target.split(':')[0].split('.')
        assert module[1] in ('tools', 'nodes') and exe in module, (exe, target)


def _write(root: Path, files: dict[str, str]) -> Path:
    pkg = root / 'frogleg_ros'
    for rel, text in files.items():
        path = pkg / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return pkg


def test_a_clean_layering_passes(tmp_path):
    pkg = _write(tmp_path, {
        '__init__.py': '', 'core/__init__.py': '', 'core/model.py': 'import numpy\n',
        'planning/__init__.py': '',
        'planning/trajectory.py': 'from frogleg_ros.core import model\n',
        'nodes/__init__.py': '', 'nodes/plant/__init__.py': '',
        'nodes/plant/node.py': 'import rclpy\nfrom frogleg_ros.nodes.plant import commands\n',
        'nodes/plant/commands.py': 'from frogleg_ros.planning.trajectory import x\n',
    })
    assert violations(pkg) == []


@pytest.mark.parametrize('files, expected', [
    ({'core/model.py': 'from frogleg_ros.planning.trajectory import plan\n',
      'planning/trajectory.py': ''}, 'a later stage'),
    ({'planning/trajectory.py': 'from frogleg_ros.planning import reference\n',
      'planning/reference.py': 'import frogleg_ros.planning.trajectory\n'}, 'an import cycle'),
    ({'compensation/fbs.py': 'def f():\n    from rclpy.node import Node\n'}, 'outside'),
    ({'planning/trajectory.py': 'if TYPE_CHECKING:\n    from frogleg_ros.execution import x\n',
      'execution/x.py': ''}, 'a later stage'),
    ({'stray.py': ''}, 'not in a subpackage'),
    ({'nodes/plant/node.py': 'from frogleg_ros.nodes import compensator\n',
      'nodes/compensator.py': ''}, 'another node'),
    ({'bag/reader.py': 'from frogleg_ros.analysis import recording\n',
      'analysis/recording.py': ''}, 'a side it may not lean on'),
    ({'tools/run_suite.py': 'from frogleg_ros.tools.report import main\n',
      'tools/report.py': ''}, 'another tool'),
    ({'tools/report.py': '', 'analysis/report.py': ''}, 'named as the tool'),
    ({'clients/fleet.py': 'from frogleg_ros.tools.run_suite import x\n',
      'tools/run_suite.py': ''}, 'a side it may not lean on'),
])
def test_a_broken_rule_is_found(tmp_path, files, expected):
    pkg = _write(tmp_path, {'__init__.py': '', **files})
    found = violations(pkg)
    assert any(expected in line for line in found), found
