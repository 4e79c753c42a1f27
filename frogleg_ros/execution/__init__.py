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

"""Command -> motion (pure, no rclpy): the rules a command must pass (a replacement's too) and
the admission that applies them in one pass, its identity, the executor that samples it as
joint_trajectory_controller does, the simulated robot (Eq. 1 in full), and the plant's pacing
bookkeeping."""
