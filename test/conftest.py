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

"""Shared pytest setup: keep ROS on this machine, in a domain of this run's own."""

import os
from pathlib import Path
import subprocess
import sys
import zlib

import pytest

# Before any test imports rclpy: discovery stays on loopback, and a run picks its own domain
# (unless the caller chose one) so test runs side by side do not hear each other.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 100 + 1))
# ament_index finds this package's share/ (params, bags) and lib/ (executables) in the venv.
if sys.prefix not in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
    os.environ['AMENT_PREFIX_PATH'] = os.pathsep.join(
        p for p in (os.environ.get('AMENT_PREFIX_PATH'), sys.prefix) if p)

REPO_ROOT = Path(__file__).resolve().parent.parent


_RUN_DOMAIN = int(os.environ['ROS_DOMAIN_ID'])


@pytest.fixture(autouse=True, scope='module')
def _a_ros_domain_per_test_module(request):
    """Each test module in a domain of its own (derived from the run's).

    A destroyed participant can stay in other participants' discovery caches for a moment, so a
    node of one module (a plant publishing joint_states, say) was seen by the next module's
    recorder test. rcl reads ROS_DOMAIN_ID when a context is initialised, and subprocesses
    inherit it, so switching it per module isolates modules from each other.
    """
    offset = zlib.crc32(request.module.__name__.encode()) % 97
    os.environ['ROS_DOMAIN_ID'] = str((_RUN_DOMAIN + offset) % 101 + 1)
    yield
    os.environ['ROS_DOMAIN_ID'] = str(_RUN_DOMAIN)


def pytest_configure(config):
    config.addinivalue_line('markers', 'slow: takes more than a few seconds (-m "not slow")')


@pytest.fixture(scope='session')
def repo_root() -> Path:
    """The repository checkout the tests run from."""
    return REPO_ROOT


@pytest.fixture(scope='session')
def config_path(repo_root) -> Path:
    """The package's ROS 2 params file, config/frogleg.yaml."""
    return repo_root / 'config' / 'frogleg.yaml'


#: Test modules that kill and restart node processes and must observe them from a fresh pytest
#: process: run after a thousand other tests, the observer of test_fault_recovery's fast-mode
#: variant twice lost a restarted plant for 90 s (no parameter answer, or its command status
#: never heard), while the same module passed on its own every time.
FRESH_PROCESS_FIRST = ('test_fault_recovery',)


def pytest_collection_modifyitems(session, config, items):
    """Run :data:`FRESH_PROCESS_FIRST` before everything else (a stable sort)."""
    items.sort(key=lambda item: item.module.__name__.rsplit('.', 1)[-1]
               not in FRESH_PROCESS_FIRST)


#: The flake8 run of test_copyright_flake8's test_flake8_is_clean, started when the tests are
#: collected (:func:`pytest_collection_finish`): flake8 of the whole repository takes about
#: ten seconds of one core, which it spends on the second core beside the tests that run
#: before that one, instead of after them. None until started.
FLAKE8: dict[str, subprocess.Popen] = {}


def start_flake8() -> subprocess.Popen:
    """flake8 of the repository (settings from setup.cfg), its report on stdout."""
    return subprocess.Popen([sys.executable, '-m', 'flake8', '.'], cwd=REPO_ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            stdin=subprocess.DEVNULL)


def pytest_collection_finish(session):
    if any(item.name == 'test_flake8_is_clean' for item in session.items):
        try:
            import flake8  # noqa: F401
        except ImportError:
            return     # the test skips itself
        FLAKE8['run'] = start_flake8()


def pytest_sessionfinish(session, exitstatus):
    run = FLAKE8.pop('run', None)
    if run is not None and run.poll() is None:     # the test did not run (-x, a deselection)
        run.terminate()
        run.communicate()
