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

"""The semantic mutants of test/semantic_mutants.yaml, each applied to a copy of the sources and
checked against its module's fast test files (run by ``scripts/run_mutation.sh --semantic``).

Each mutant is a bug mutmut does not make (a call such as ``abs`` dropped, a tolerance scaled
by 10, a sign flipped in a physical term, ``<=`` as ``<`` on a stamp): its ``original`` text
must occur exactly once in ``file`` (else the list is out of date and the run fails before any
test runs). A mutant is killed when a test fails (or the tests run longer than the timeout),
survives when they all pass. Exit status 0 only if every mutant is killed.

    python scripts/semantic_mutation.py COPY LIST MODULE=TESTS... [--only NAME] [--timeout S]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import subprocess
import sys
import time

import yaml

KINDS = ('call dropped', 'bound scaled', 'sign flipped', 'comparison loosened',
         'comparison tightened', 'term dropped', 'argument swapped')


def load(path: Path) -> list[dict]:
    """The mutants of ``path``, each checked for its fields."""
    mutants = yaml.safe_load(path.read_text())
    names = set()
    for i, m in enumerate(mutants):
        missing = {'name', 'file', 'kind', 'original', 'replacement', 'why'} - set(m)
        if missing:
            raise SystemExit(f'{path}: mutant {i} lacks {", ".join(sorted(missing))}')
        if m['kind'] not in KINDS:
            raise SystemExit(f"{path}: {m['name']}: kind {m['kind']!r} is not one of {KINDS}")
        if m['name'] in names:
            raise SystemExit(f"{path}: the name {m['name']!r} is used twice")
        if m['original'] == m['replacement']:
            raise SystemExit(f"{path}: {m['name']}: the replacement is the original")
        names.add(m['name'])
    return mutants


def tests_for(mutant: dict, tests: dict[str, list[str]]) -> list[str]:
    """The module's test files (scripts/run_mutation.sh's table) and the mutant's own."""
    module = mutant['file'].removeprefix('frogleg_ros/').removesuffix('.py')
    files = list(tests.get(module, ())) + list(mutant.get('tests', ()))
    if not files:
        raise SystemExit(f"{mutant['name']}: {mutant['file']} has no test files in "
                         "scripts/run_mutation.sh; name them under the mutant's 'tests:'")
    return list(dict.fromkeys(files))


def apply(copy: Path, root: Path, mutant: dict) -> Path:
    """Write the mutated file into ``copy``; fail unless the original occurs exactly once."""
    text = (root / mutant['file']).read_text()
    count = text.count(mutant['original'])
    if count != 1:
        raise SystemExit(f"{mutant['name']}: its original text occurs {count} times in "
                         f"{mutant['file']} (must be once): update test/semantic_mutants.yaml"
                         f"\n  original: {mutant['original']!r}")
    target = copy / mutant['file']
    target.write_text(text.replace(mutant['original'], mutant['replacement']))
    return target


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('copy', type=Path, help='a copy of the repository to mutate in')
    parser.add_argument('list', type=Path, help='the mutants (YAML)')
    parser.add_argument('tests', nargs='*', help='MODULE=TEST_FILE ... (space-separated)')
    parser.add_argument('--only', action='append', help='run only the mutant of this name')
    parser.add_argument('--timeout', type=float, default=600.0,
                        help='seconds; tests running longer count as a kill (a hang)')
    parser.add_argument('--nice', type=int, default=15)
    args = parser.parse_args()
    root = Path(__file__).resolve().parent.parent
    tests = {}
    for pair in args.tests:
        module, _, files = pair.partition('=')
        tests[module] = files.split()
    mutants = load(args.list)
    if args.only:
        unknown = set(args.only) - {m['name'] for m in mutants}
        if unknown:
            raise SystemExit(f'no mutant named {", ".join(sorted(unknown))}')
        mutants = [m for m in mutants if m['name'] in args.only]
    for m in mutants:          # every mutant applies before any test runs
        apply(args.copy, root, m)
        (args.copy / m['file']).write_text((root / m['file']).read_text())
    env = dict(os.environ)
    env.pop('PYTHONPATH', None)    # the copy's frogleg_ros, first on sys.path from its cwd
    where = subprocess.run(
        [sys.executable, '-c', 'import frogleg_ros; print(frogleg_ros.__file__)'],
        cwd=args.copy, env=env, capture_output=True, text=True, check=True)
    if not Path(where.stdout.strip()).resolve().is_relative_to(args.copy.resolve()):
        raise SystemExit(f'the copy imports frogleg_ros from {where.stdout.strip()}, not from '
                         f'{args.copy}: the mutants would not be tested')
    survived = []
    for m in mutants:
        files = tests_for(m, tests)
        target = apply(args.copy, root, m)
        start = time.monotonic()
        try:
            run = subprocess.run(['nice', '-n', str(args.nice), sys.executable, '-m', 'pytest',
                                  '-x', '-q', '-p', 'no:cacheprovider', '-m', 'not slow',
                                  *files], cwd=args.copy, env=env, capture_output=True,
                                 text=True, timeout=args.timeout)
            code = run.returncode
        except subprocess.TimeoutExpired:
            code = None
        finally:
            target.write_text((root / m['file']).read_text())
        seconds = time.monotonic() - start
        if code == 0:
            status = 'survived'
            survived.append(m['name'])
        elif code == 1 or code is None:
            status = 'killed' if code == 1 else 'killed (timeout)'
        else:
            tail = '\n'.join((run.stdout + run.stderr).splitlines()[-15:])
            raise SystemExit(f"{m['name']}: pytest exited with {code} (not a test failure): "
                             f'{" ".join(files)}\n{tail}')
        if code == 1:
            failed = [line.split(' ', 1)[1].split(' - ')[0] for line in run.stdout.splitlines()
                      if line.startswith('FAILED ')]
            by = f" by {failed[0]}" if failed else ''
        else:
            by = ''
        print(f"{status:9} {m['name']} ({m['kind']}, {m['file']}, {seconds:.0f} s){by}",
              flush=True)
    print(f'semantic mutants: {len(mutants) - len(survived)}/{len(mutants)} killed'
          + (f"; survived: {', '.join(survived)}" if survived else ''))
    return 1 if survived else 0


if __name__ == '__main__':
    sys.exit(main())
