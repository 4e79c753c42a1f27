#!/usr/bin/env bash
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

# Set up (or bring up to date) the repo's .venv: the ROS 2 Jazzy wheels, frogleg_ros's Python
# dependencies and test tools (setup.py), and frogleg_ros itself as an editable install.
# Idempotent and quick when nothing changed: a stamp in .venv holds a hash of the files that
# decide what gets installed, and the install runs only when that hash changes.
# PYTHON=python3.11 scripts/bootstrap.sh picks the interpreter for a new .venv.
set -euo pipefail

root=$(cd -- "$(dirname -- "${BASH_SOURCE[0]}")/.." && pwd)
venv="$root/.venv"
ros_wheels=('ros-jazzy-rclpy[fastrtps]' ros-jazzy-common-interfaces ros-jazzy-rosgraph-msgs
            ros-jazzy-ament-index-python)

if [ ! -x "$venv/bin/python" ]; then
    echo "bootstrap: creating $venv" >&2
    "${PYTHON:-python3}" -m venv "$venv"
fi

# run_tests.sh and run_experiment.sh may start together: one pip at a time.
if command -v flock >/dev/null; then
    exec 9>"$venv/.bootstrap.lock"
    flock 9
fi

# Everything an install copies or reads: setup files, this script, and the data_files.
inputs=(setup.py setup.cfg package.xml scripts/bootstrap.sh resource wrappers config bags)
stamp=$(cd "$root" && { find "${inputs[@]}" -path 'bags/run_*' -prune -o -type f ! -name '.*' -print0 2>/dev/null || true; } \
        | LC_ALL=C sort -z | xargs -0 sha256sum | sha256sum | cut -d ' ' -f 1)
if [ "$(cat "$venv/.bootstrap.stamp" 2>/dev/null)" = "$stamp" ]; then
    exit 0
fi

echo "bootstrap: installing into $venv (takes a few minutes the first time)" >&2
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1
"$venv/bin/python" -m pip install -q "${ros_wheels[@]}" -e "${root}[test]"
echo "$stamp" >"$venv/.bootstrap.stamp"
echo "bootstrap: $venv is ready" >&2
