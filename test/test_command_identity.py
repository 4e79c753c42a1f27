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

"""frogleg_ros.execution.command_identity: what the plant remembers so it executes each command
once."""

from __future__ import annotations

import pytest

from frogleg_ros.execution.command_identity import ExecutedCommands


def test_executed_commands_remember_nonzero_stamps_up_to_capacity():
    seen = ExecutedCommands(capacity=2)
    assert not seen.seen(5)
    seen.add(5)
    seen.add(0)                          # "on arrival" names no command
    assert seen.seen(5) and not seen.seen(0) and len(seen) == 1
    seen.add(6)
    seen.add(7)
    assert not seen.seen(5) and seen.seen(6) and seen.seen(7)
    with pytest.raises(ValueError, match='capacity'):
        ExecutedCommands(0)


def test_a_plant_remembering_one_command_forgets_it_at_the_next():
    seen = ExecutedCommands(capacity=1)
    seen.add(1)                          # the smallest nonzero stamp names a command
    assert seen.seen(1)
    seen.add(2)
    assert not seen.seen(1) and seen.seen(2) and len(seen) == 1
    with pytest.raises(ValueError, match=r'^capacity = 0 must be >= 1$'):
        ExecutedCommands(0)


def test_a_command_seen_again_is_remembered_as_the_latest():
    seen = ExecutedCommands(capacity=2)
    for stamp in (5, 6, 5, 7):           # 5 again: 6 is now the oldest and goes first
        seen.add(stamp)
    assert seen.seen(5) and seen.seen(7) and not seen.seen(6)
