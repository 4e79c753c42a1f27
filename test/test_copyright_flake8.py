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

"""Repository hygiene: the Apache-2.0 header on every source file, and flake8 (setup.cfg)."""

import os
from pathlib import Path

from conftest import FLAKE8, start_flake8
import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
# Not ours or not source: environments, build outputs, recorded bags.
SKIP_DIRS = {'.git', '.venv', '.pytest_cache', '__pycache__', 'build', 'install', 'log', 'out',
             'bags'}
SOURCE_SUFFIXES = {'.py', '.sh', '.yaml', '.yml', '.cfg', '.xml'}
LICENSE_LINES = ('Licensed under the Apache License, Version 2.0',
                 'SPDX-License-Identifier: Apache-2.0')


def _source_files() -> list[Path]:
    found = []
    for directory, subdirs, files in os.walk(REPO_ROOT):
        subdirs[:] = [d for d in subdirs if d not in SKIP_DIRS and not d.endswith('.egg-info')
                      and (d == '.ci' or not d.startswith('.'))]
        here = Path(directory)
        for name in files:
            path = here / name
            if (path.suffix in SOURCE_SUFFIXES or here.name == 'wrappers'
                    or path == REPO_ROOT / '.ci' / 'run'):
                found.append(path)
    return sorted(found)


def test_every_source_file_has_the_apache_header():
    missing = []
    for path in _source_files():
        head = '\n'.join(path.read_text(errors='replace').splitlines()[:20])
        if 'Copyright' not in head or not any(line in head for line in LICENSE_LINES):
            missing.append(str(path.relative_to(REPO_ROOT)))
    assert not missing, 'no Apache-2.0 header (copy frogleg_ros/__init__.py\'s): ' + \
        ', '.join(missing)


def test_flake8_is_clean():
    pytest.importorskip('flake8')
    # flake8 reads its settings (99 columns, google import order) from setup.cfg; the run
    # started when the tests were collected (conftest), or one of its own
    run = FLAKE8.pop('run', None) or start_flake8()
    try:
        out, _ = run.communicate(timeout=300)
    finally:
        if run.poll() is None:
            run.kill()
            run.communicate()
    assert run.returncode == 0, out
