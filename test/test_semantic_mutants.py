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

"""test/semantic_mutants.yaml stays applicable: each mutant's original text occurs exactly once
in its file, so ``scripts/run_mutation.sh --semantic`` mutates what the list says (the mutants
themselves are run by that script, not here)."""

from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
MUTANTS = yaml.safe_load((ROOT / 'test' / 'semantic_mutants.yaml').read_text())


def test_the_list_names_each_mutant_once_with_its_kind_and_why():
    names = [m['name'] for m in MUTANTS]
    assert len(names) == len(set(names))
    for m in MUTANTS:
        assert set(m) >= {'name', 'file', 'kind', 'original', 'replacement', 'why'}, m['name']
        assert m['original'] != m['replacement'], m['name']


@pytest.mark.parametrize('mutant', MUTANTS, ids=[m['name'] for m in MUTANTS])
def test_each_original_occurs_exactly_once_in_its_file(mutant):
    text = (ROOT / mutant['file']).read_text()
    assert text.count(mutant['original']) == 1, (
        f"{mutant['file']} no longer holds {mutant['original']!r} exactly once: update "
        'test/semantic_mutants.yaml')
