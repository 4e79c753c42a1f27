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

"""The frame rule: what a goal, a reference and a command must be expressed in.

The suite works in one frame, the robot's base frame (REP 105's ``base_link`` of this robot,
default ``frogleg_base``, the parameter ``base_frame`` of every node): goals are blade positions
in it, references and commands carry it, ``blade_pose`` is published in it. A message in any
other frame (``world``, ``map``) is refused and nothing moves, because executing it as if it
were in the base frame would send the blade somewhere else; the sender transforms it first
(tf2). An empty ``frame_id`` means the base frame, as a bare JointTrajectory has none.
"""

from __future__ import annotations

__all__ = ['BASE_FRAME', 'frame_refusal']

#: The default base frame.
BASE_FRAME = 'frogleg_base'


def frame_refusal(frame_id: str, base_frame: str, what: str) -> str | None:
    """Whether a message's frame is acceptable.

    :param frame_id: the message's ``header.frame_id``.
    :param base_frame: the robot's base frame (the node's ``base_frame`` parameter).
    :param what: the message, for the text (``'goal'``, ``'reference'``, ``'command'``).
    :returns: None if ``frame_id`` is empty or the base frame, else the refusal's reason.
    """
    if frame_id in ('', base_frame):
        return None
    return (f'its frame_id {frame_id!r} is not the base frame {base_frame!r}; send the {what} '
            f'in {base_frame} (or with an empty frame_id), transformed there by the sender')
