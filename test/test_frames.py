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

"""Tests for frogleg_ros.core.frames: the base frame or an empty frame_id, nothing else."""

import pytest

from frogleg_ros.core.frames import BASE_FRAME, frame_refusal


@pytest.mark.parametrize('frame', ['', BASE_FRAME])
def test_the_base_frame_or_an_empty_frame_id_is_accepted(frame):
    assert frame_refusal(frame, BASE_FRAME, 'goal') is None


@pytest.mark.parametrize('frame', ['world', 'map', 'frogleg_base ', 'Frogleg_base',
                                   '/frogleg_base'])
def test_any_other_frame_is_refused_naming_both_frames_and_what_to_do(frame):
    reason = frame_refusal(frame, BASE_FRAME, 'reference')
    assert reason == (f"its frame_id {frame!r} is not the base frame 'frogleg_base'; send the "
                      'reference in frogleg_base (or with an empty frame_id), transformed there '
                      'by the sender')


def test_a_robot_with_another_base_frame_refuses_the_default_one():
    assert frame_refusal('robot1_base', 'robot1_base', 'command') is None
    assert 'is not the base frame' in frame_refusal(BASE_FRAME, 'robot1_base', 'command')
