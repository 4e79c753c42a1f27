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

"""Every command the README and doc/ show exists and answers ``--help``.

The README's two commands (the main job and the tests), every ``python -m MODULE`` and every
``ros2 run frogleg_ros EXE`` in README.md and doc/*.md: a renamed module, executable or script
fails here, so the docs cannot drift from the code. The venv has no ``ros2`` CLI, so
``ros2 run frogleg_ros EXE`` is checked as ros2 run resolves it: EXE is one of setup.py's
EXECUTABLES and ``<prefix>/lib/frogleg_ros/EXE`` runs. The ``--help`` calls run side by side;
the ``python -m`` modules all in one interpreter, each as ``python -m`` runs it
(:func:`runpy.run_module` as ``__main__``): most of a module's ``--help`` is its imports
(numpy, scipy, rclpy), which one interpreter pays once instead of once a module.
"""

from concurrent.futures import ThreadPoolExecutor
import json
import os
from pathlib import Path
import re
import subprocess
import sys

import pytest
from test_ros2run import EXECUTABLES

REPO_ROOT = Path(__file__).resolve().parent.parent
DOCS = [REPO_ROOT / 'README.md'] + sorted((REPO_ROOT / 'doc').glob('*.md'))
#: The README's quick start: the main job and the tests.
README_COMMANDS = ('scripts/run_experiment.sh', 'scripts/run_tests.sh')

_PYTHON_M = re.compile(r'\bpython3?\s+-m\s+([A-Za-z_][\w.]*\w)')
_ROS2_RUN = re.compile(r'\bros2\s+run\s+frogleg_ros\s+([A-Za-z_]\w*)')
_SCRIPT = re.compile(r'(?<![\w/.])(scripts/[\w.-]+\.sh)\b')


def documented() -> dict[str, set[str]]:
    """The commands the docs show, by kind: ``python -m`` modules, ``ros2 run`` executables,
    ``scripts/`` files; each with the docs that show it."""
    found: dict[str, dict[str, set[str]]] = {'module': {}, 'ros2 run': {}, 'script': {}}
    for doc in DOCS:
        text = doc.read_text()
        name = doc.relative_to(REPO_ROOT).as_posix()
        for kind, pattern in (('module', _PYTHON_M), ('ros2 run', _ROS2_RUN),
                              ('script', _SCRIPT)):
            for match in pattern.finditer(text):
                found[kind].setdefault(match.group(1), set()).add(name)
    return found


FOUND = documented()
#: (kind, name) -> the command line that must answer --help, run from the repo root (the
#: modules' lines are what each stands for: they run together, :data:`_RUN_MODULES`).
COMMANDS = {
    **{('module', m): [sys.executable, '-m', m, '--help'] for m in FOUND['module']},
    **{('ros2 run', e): [str(Path(sys.prefix) / 'lib' / 'frogleg_ros' / e), '--help']
       for e in FOUND['ros2 run']},
    **{('script', s): ['bash', s, '--help'] for s in README_COMMANDS},
}

#: Run in a fresh interpreter with the modules' names as arguments: each as ``python -m NAME
#: --help`` runs it, its output and exit status as JSON on the last line.
_RUN_MODULES = r"""
import contextlib, io, json, runpy, sys, traceback
done = {}
for name in sys.argv[1:]:
    out, err, code = io.StringIO(), io.StringIO(), 0
    sys.argv = [name, '--help']
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            runpy.run_module(name, run_name='__main__', alter_sys=True)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (exc.code is not None)
        except BaseException:
            traceback.print_exc()
            code = 1
    done[name] = [code, out.getvalue(), err.getvalue()]
print(json.dumps(done))
"""


@pytest.fixture(scope='module')
def answers() -> dict[tuple[str, str], subprocess.CompletedProcess | Exception]:
    """Every command's ``--help``: the executables and scripts in parallel, and beside them
    the modules in one interpreter."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(REPO_ROOT), os.environ.get('PYTHONPATH')) if p))

    def run(argv):
        try:
            return subprocess.run(argv, cwd=REPO_ROOT, env=env, capture_output=True, text=True,
                                  timeout=120, stdin=subprocess.DEVNULL)
        except (OSError, subprocess.TimeoutExpired) as exc:
            return exc     # not there, or it ran instead of answering --help

    modules = sorted(m for kind, m in COMMANDS if kind == 'module')
    others = [key for key in COMMANDS if key[0] != 'module']
    with ThreadPoolExecutor(max_workers=4) as pool:
        together = pool.submit(run, [sys.executable, '-c', _RUN_MODULES, *modules])
        found = dict(zip(others, pool.map(run, [COMMANDS[key] for key in others])))
        done = together.result()
    if isinstance(done, Exception) or done.returncode != 0:
        found.update({('module', m): done if isinstance(done, Exception) else RuntimeError(
            f'the modules\' run failed:\n{done.stderr}') for m in modules})
        return found
    for m, (code, out, err) in json.loads(done.stdout.splitlines()[-1]).items():
        found[('module', m)] = subprocess.CompletedProcess(COMMANDS[('module', m)], code, out,
                                                           err)
    return found


def test_the_readme_shows_the_main_job_and_the_tests_and_each_doc_page_is_linked():
    readme = (REPO_ROOT / 'README.md').read_text()
    for command in README_COMMANDS:
        assert command in readme, f'README.md does not show {command}'
    for page in DOCS[1:]:
        assert f'doc/{page.name}' in readme, f'README.md does not link doc/{page.name}'


def test_the_docs_show_commands_at_all():
    # a pattern that stopped matching would pass every test below vacuously
    assert len(FOUND['module']) >= 10 and len(FOUND['ros2 run']) >= 3, FOUND


@pytest.mark.parametrize('script', sorted(FOUND['script']))
def test_every_script_the_docs_show_is_in_scripts(script):
    path = REPO_ROOT / script
    assert path.is_file() and os.access(path, os.X_OK), (
        f'{", ".join(sorted(FOUND["script"][script]))} show {script}, which is not an '
        'executable file')


@pytest.mark.parametrize('exe', sorted(FOUND['ros2 run']))
def test_every_ros2_run_executable_the_docs_show_is_declared(exe):
    assert exe in EXECUTABLES, (
        f'{", ".join(sorted(FOUND["ros2 run"][exe]))} show `ros2 run frogleg_ros {exe}`, '
        f'but setup.py declares only {sorted(EXECUTABLES)}')


@pytest.mark.parametrize('kind, name', sorted(COMMANDS), ids=lambda v: v)
def test_every_documented_command_answers_help(answers, kind, name):
    done = answers[(kind, name)]
    shown = {**FOUND['module'], **FOUND['ros2 run']}.get(name, {'README.md'})
    where = ', '.join(sorted(shown))
    assert not isinstance(done, Exception), f'{where}: {kind} {name}: {done}'
    assert done.returncode == 0, f'{where}: {kind} {name} --help failed:\n{done.stderr}'
    assert 'usage' in done.stdout.lower(), f'{where}: {kind} {name} --help:\n{done.stdout}'
