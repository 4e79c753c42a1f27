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

"""Motion -> model (pure numpy/scipy, no rclpy): K_r and B_r identified from sine sweeps
(Eq. 6, Section 4.2) and estimated from the moves the robot makes anyway, with the rules an
estimate must pass and the bookkeeping of which samples belong to which move."""
