# shellcheck shell=bash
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

# Sourced by run_tests.sh and run_experiment.sh: the environment for running frogleg_ros from
# the repo's .venv. ROS traffic stays on this machine, and each run gets its own ROS domain
# (unless ROS_DOMAIN_ID is set) so runs side by side do not hear each other.
_frogleg_venv=$(cd -- "$(dirname -- "${BASH_SOURCE[0]}")/../.venv" && pwd)
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# one BLAS thread: the matrices are small and 2 cores are shared (frogleg_ros/__init__.py)
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((RANDOM % 100 + 1))}"
# ament_index (get_package_share_directory, ros2 run's lookup) searches AMENT_PREFIX_PATH.
case ":${AMENT_PREFIX_PATH:-}:" in
    *":$_frogleg_venv:"*) ;;
    *) export AMENT_PREFIX_PATH="$_frogleg_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
esac
export PATH="$_frogleg_venv/bin:$PATH"
unset _frogleg_venv
