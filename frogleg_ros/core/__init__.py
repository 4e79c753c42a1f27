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

"""The ground floor every stage stands on (pure numpy, no rclpy): the robot description and
the pose-dependent model (Eq. 1-5), the frame rule, trajectory points as arrays and as
messages, how points are interpolated, the wire format, the /diagnostics protocol, and the
defaults a stage shares with the node parameters."""
