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

"""``python -m frogleg_ros.tools.parameter_doc [--check] [DOC]``: the parameter tables of
doc/interfaces.md, written from :mod:`frogleg_ros.ros.parameters`.

Each node's table sits between ``<!-- parameters: NODE -->`` and ``<!-- end parameters -->``
in the doc; this tool rewrites what is between them (``robot`` is the shared ``robot.*``
description). With ``--check`` it only says whether the doc is current (exit 1 if not);
test/test_parameters.py runs the same check.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import re
import sys

from frogleg_ros.core.robot_description import PARAMETER_RANGES, RobotDescription
from frogleg_ros.ros.parameters import Param, TABLES

__all__ = ['main', 'markdown_table', 'render', 'robot_table']

_BLOCK = re.compile(r'(<!-- parameters: ([a-z_]+) -->\n)(.*?)(<!-- end parameters -->)',
                    flags=re.S)
_TYPES = {bool: 'bool', int: 'integer', float: 'double', str: 'string'}


def _number(value) -> str:
    return f'{value:g}' if isinstance(value, float) else str(value)


def _cell(text: str) -> str:
    return text.replace('|', '\\|')


def _shown(default, kind: str) -> str:
    """A default as the doc shows it."""
    if callable(default):   # computed when the node declares it: its documented form
        return getattr(default, 'shown', f'{default.__name__}()')
    if default is None:
        return 'not set'
    if kind == 'string[]':
        return '[' + ', '.join(default) + ']'
    if kind == 'bool':
        return 'true' if default else 'false'
    return "''" if default == '' else _number(default)


def _row(name: str, param: Param) -> str:
    default = param.default
    if param.array_of is str:
        kind = 'string[]'
    elif param.value_type is not None:
        kind = _TYPES[param.value_type]
    else:
        kind = 'string' if callable(default) else _TYPES[type(default)]
    shown = _shown(default, kind)
    if param.choices:
        allowed = ' \\| '.join(param.choices)
    elif param.low is not None or param.high is not None:
        allowed = f'[{_number(param.low)}, {_number(param.high)}]'
    else:
        allowed = ''
    when = 'at start' if param.read_only else 'at run time'
    return f'| `{name}` | {kind} | {shown} | {allowed} | {when} | {_cell(param.description)} |'


def markdown_table(node_name: str, description: RobotDescription | None = None) -> str:
    """The markdown table of one node's parameters (bounds named by attribute resolved).

    :param description: resolves named bounds and defaults (default: Table 1's robot).
    :raises KeyError: if the node has no table.
    """
    description = description or RobotDescription()
    # a computed default is shown in its documented form, not computed
    rows = [_row(name, param if callable(param.default) else param.resolve(description))
            for name, param in TABLES[node_name].items()]
    head = ('| parameter | type | default | allowed | set | meaning |\n'
            '| --- | --- | --- | --- | --- | --- |\n')
    return head + '\n'.join(rows) + '\n'


def robot_table() -> str:
    """The markdown table of the shared, read-only ``robot.*`` description."""
    defaults = RobotDescription()
    rows = [f'| `robot.{key}` | double | {_number(float(getattr(defaults, key)))} | '
            f'[{_number(low)}, {_number(high)}] | {unit} | {_cell(what)} |'
            for key, (low, high, unit, what) in PARAMETER_RANGES.items()]
    head = ('| parameter | type | default | allowed | unit | meaning |\n'
            '| --- | --- | --- | --- | --- | --- |\n')
    return head + '\n'.join(rows) + '\n'


def render(doc: str) -> str:
    """``doc`` with every parameter block rewritten from the tables.

    :raises ValueError: if a block names a node with no table, or a table has no block.
    """
    seen = set()

    def block(match: re.Match) -> str:
        name = match.group(2)
        if name != 'robot' and name not in TABLES:
            raise ValueError(f'the doc has a parameter block for {name!r}, which has no table '
                             f'in frogleg_ros.ros.parameters (known: robot, {", ".join(TABLES)})')
        seen.add(name)
        body = robot_table() if name == 'robot' else markdown_table(name)
        return match.group(1) + body + match.group(4)

    out = _BLOCK.sub(block, doc)
    missing = sorted(set(TABLES) - seen)
    if missing:
        raise ValueError(f'the doc has no parameter block for {missing}; add '
                         f'"<!-- parameters: NAME -->" and "<!-- end parameters -->" lines')
    return out


def main(args: list[str] | None = None) -> int:
    """Entry point; returns 0 (written, or current with --check), 1 (stale), 2 (error)."""
    p = argparse.ArgumentParser(prog='parameter_doc', description=__doc__.split('\n\n')[0])
    p.add_argument('doc', nargs='?', type=Path,
                   default=Path(__file__).resolve().parents[2] / 'doc' / 'interfaces.md',
                   help='the interfaces doc (default: the source tree\'s doc/interfaces.md)')
    p.add_argument('--check', action='store_true', help='do not write; exit 1 if stale')
    opts = p.parse_args(args)
    try:
        text = opts.doc.read_text()
        new = render(text)
    except (OSError, ValueError) as exc:
        print(f'parameter_doc: error: {exc}', file=sys.stderr)
        return 2
    if opts.check:
        if new != text:
            print(f'parameter_doc: {opts.doc} is stale; run python -m '
                  'frogleg_ros.tools.parameter_doc', file=sys.stderr)
            return 1
        return 0
    if new != text:
        opts.doc.write_text(new)
        print(f'parameter_doc: rewrote {opts.doc}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
