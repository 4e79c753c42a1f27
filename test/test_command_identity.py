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
