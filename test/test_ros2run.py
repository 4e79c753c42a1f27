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

"""`ros2 run frogleg_ros <exe>` finds every executable that setup.py declares.

ros2 run looks up the package's prefix in the ament index (AMENT_PREFIX_PATH) and runs
`<prefix>/lib/frogleg_ros/<exe>`. In the venv these are setup.py's wrappers/ (pip puts console
scripts in bin/), so the tests also check that the wrappers match the entry points.
"""

import ast
from importlib.metadata import distribution
import importlib.util
import os
from pathlib import Path
import subprocess
import sys

from ament_index_python.packages import get_package_prefix
import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent


def _setup_executables() -> dict[str, str]:
    """Read the EXECUTABLES literal (exe -> 'module:function') from setup.py."""
    tree = ast.parse((REPO_ROOT / 'setup.py').read_text())
    for node in tree.body:
        if (isinstance(node, ast.Assign) and len(node.targets) == 1
                and getattr(node.targets[0], 'id', None) == 'EXECUTABLES'):
            return ast.literal_eval(node.value)
    raise AssertionError('setup.py has no EXECUTABLES = {...} literal')


EXECUTABLES = _setup_executables()


@pytest.fixture
def venv_prefix(monkeypatch) -> Path:
    """The prefix ros2 run finds for frogleg_ros when AMENT_PREFIX_PATH is this venv."""
    monkeypatch.setenv('AMENT_PREFIX_PATH', sys.prefix)
    return Path(get_package_prefix('frogleg_ros'))


def test_console_scripts_match_setup_py():
    installed = {ep.name: ep.value for ep in distribution('frogleg_ros').entry_points
                 if ep.group == 'console_scripts'}
    assert installed == EXECUTABLES, 'the install is stale: run scripts/bootstrap.sh'


@pytest.mark.parametrize('exe', sorted(EXECUTABLES))
def test_wrapper_runs_the_entry_point(exe):
    module, function = EXECUTABLES[exe].split(':')
    text = (REPO_ROOT / 'wrappers' / exe).read_text()
    assert f'exe={exe}\n' in text and f'module={module}\n' in text and function == 'main'


@pytest.mark.parametrize('exe', sorted(EXECUTABLES))
def test_ros2_run_finds_executable(venv_prefix, exe):
    path = venv_prefix / 'lib' / 'frogleg_ros' / exe
    assert path.is_file(), f'{path} is missing: run scripts/bootstrap.sh'
    assert os.access(path, os.X_OK), f'{path} is not executable'


def test_identify_help_through_lib_wrapper(venv_prefix):
    module = EXECUTABLES['identify'].split(':')[0]
    assert importlib.util.find_spec(module) is not None, f'{module} is missing'
    done = subprocess.run([str(venv_prefix / 'lib' / 'frogleg_ros' / 'identify'), '--help'],
                          capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith('usage: identify'), done.stdout
