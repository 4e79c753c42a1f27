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

# Mutation testing (mutmut 3) of one core module against its own fast test files: every
# mutant (a one-token change to a function) must make a test fail. Not run in CI: it runs the
# module's tests once per mutant (minutes to an hour per module on 2 cores).
#
#   scripts/run_mutation.sh                 # list the modules and their test files
#   scripts/run_mutation.sh compensation/fbs  # mutate frogleg_ros/compensation/fbs.py
#   scripts/run_mutation.sh compensation/fbs --survivors  # ... and show the diff of every survivor
#   scripts/run_mutation.sh --semantic      # every mutant of test/semantic_mutants.yaml
#   scripts/run_mutation.sh --semantic --only NAME   # one of them
#   MUTATION_CHILDREN=1 scripts/run_mutation.sh core/model   # one test process at a time
#   MUTATION_TIMEOUT_MULTIPLIER=60 ...      # mutmut's timeout (default 15 x the tests' time)
#   (bag/writer and bag/reader: test_bag.py publishes its payloads over rclpy, loopback only)
#
# Each module runs in its own copy of the repo, .mutation/<module>/ (setup.cfg's [mutmut]
# section plus the module's only_mutate and test files): a second run retests only what
# changed. doc/testing.md lists the scores measured and the equivalent mutants.
#
# --semantic applies, one at a time in .mutation/semantic/, the bugs of
# test/semantic_mutants.yaml that mutmut does not make (a call such as abs dropped, a tolerance
# scaled by 10, a sign flipped in a physical term, <= as < on a stamp) and runs the mutated
# module's test files below (not the slow ones) against each: every one must be killed.
set -euo pipefail

root=$(cd -- "$(dirname -- "${BASH_SOURCE[0]}")/.." && pwd)

# module (frogleg_ros/<path>.py) -> its fast, ROS-free test files (or single tests of a file
# whose other tests start rclpy; --deselect leaves out tests of seconds each that the others
# cover: a mutant runs every selected test that calls the function it mutates)
declare -A TESTS=(
    [analysis/adaptation]='test/test_adaptation.py test/test_studies.py'
    [analysis/recording]='test/test_scoring.py test/test_recording.py test/test_recording_stamps.py
        test/test_recording_read.py
        test/test_example_bag.py::test_report_reads_table_2_from_the_example_bag
        test/test_example_bag.py::test_fig5_curves_from_the_example_bag_carry_the_accelerometer
        test/test_example_bag.py::test_recorded_trajectories_read_from_the_cdr_equal_rclpys
        test/test_example_bag.py::test_recorded_moves_report_settle_time_and_delay'
    [analysis/bag_report]='test/test_scoring.py test/test_recording.py test/test_bag_report.py'
    [analysis/scoring]='test/test_scoring.py test/test_simulated_experiment.py'
    [bag/indexed]='test/test_bag_indexed.py'
    [bag/reader]='test/test_bag.py test/test_bag_recovery.py test/test_bag_indexed.py'
    [bag/recovery]='test/test_bag_recovery.py'
    [bag/writer]='test/test_bag.py test/test_bag_recovery.py'
    [compensation/coriolis_feedforward]='test/test_coriolis_feedforward.py'
    [compensation/fbs]='test/test_fbs.py test/test_fast_paths.py'
    [compensation/motor_limits]='test/test_refusals.py test/test_reference.py test/test_validators_property.py test/test_controller.py'
    [compensation/feedforward]='test/test_feedforward.py test/test_reference.py test/test_refusals.py
        test/test_input_shaping.py test/test_coriolis_feedforward.py'
    [compensation/input_shaping]='test/test_input_shaping.py'
    [compensation/replacement]='test/test_replacement.py'
    [compensation/running_commands]='test/test_running_commands.py test/test_handoff.py'
    [core/delivery_rules]='test/test_delivery_rules.py'
    [core/frames]='test/test_frames.py'
    [core/interpolation]='test/test_interpolation.py test/test_interpolation_refusals.py'
    [core/messages]='test/test_messages.py test/test_reference.py test/test_validators_property.py test/test_wire.py'
    [core/model]='test/test_model.py test/test_config.py'
    [core/wire]='test/test_wire.py test/test_fast_paths.py'
    [estimation/estimation_rules]='test/test_estimation_rules.py'
    [estimation/identification]='test/test_identification.py'
    [estimation/move_windows]='test/test_move_windows.py'
    [estimation/radial_estimator]='test/test_radial_estimator.py test/test_estimation_rules.py
        --deselect test/test_radial_estimator.py::test_adaptation_after_three_paper_moves'
    [estimation/samples]='test/test_radial_estimator.py test/test_estimation_rules.py
        test/test_move_windows.py
        --deselect test/test_radial_estimator.py::test_adaptation_after_three_paper_moves'
    [estimation/sweep_timeline]='test/test_sweep_timeline.py'
    [execution/admission]='test/test_admission.py'
    [execution/command_executor]='test/test_command_executor.py test/test_executor_contract.py test/test_validators_property.py'
    [execution/command_identity]='test/test_command_identity.py'
    [execution/execution_rules]='test/test_refusals.py test/test_command_executor.py test/test_validators_property.py'
    [execution/replacement_rules]='test/test_replacement_rules.py test/test_admission.py test/test_stopping.py test/test_replacement.py'
    [execution/simulated_robot]='test/test_simulated_robot.py'
    [planning/arm_state]='test/test_arm_state.py'
    [planning/handoff]='test/test_handoff.py'
    [planning/reference]='test/test_reference.py test/test_refusals.py test/test_validators_property.py
        test/test_handoff.py::test_stop_with_a_phase_shorter_than_a_nanosecond_gives_points_a_message_can_carry'
    [planning/stop_rules]='test/test_stop_rules.py test/test_stopping.py test/test_replacement.py'
    [planning/stopping]='test/test_stopping.py test/test_replacement.py'
    [planning/trajectory]='test/test_trajectory.py test/test_trajectory_contract.py'
    [ros/priority]='test/test_priority.py::test_a_plants_executor_runs_below_its_sampling_thread_in_realtime_mode_only
        test/test_priority.py::test_a_refusal_names_the_thread_the_error_and_both_ways_out
        test/test_priority.py::test_a_refused_request_returns_its_error
        test/test_priority.py::test_long_work_runs_at_normal_priority_and_the_thread_gets_its_own_back
        test/test_priority.py::test_normal_priority_leaves_a_normal_thread_alone
        test/test_priority.py::test_priority_0_leaves_the_thread_alone
        test/test_priority.py::test_a_thread_is_raised_to_its_priority_or_told_why_not'
)

# modules whose tests start rclpy (test_bag.py publishes its payloads): mutmut forks each
# mutant's test process from its own, which ran the tests before, and rclpy deadlocks in the
# fork (0 CPU, threads on a futex, counted as a timeout: a kill); a fork server that only
# collected the tests forks clean processes
declare -A ISOLATION=(
    [bag/writer]=forkserver
    [bag/reader]=forkserver
    [bag/indexed]=forkserver
)

# a fresh copy of the repo's sources and tests in $1 (what mutmut wrote there is kept)
copy_sources() {
    local sources=(frogleg_ros test config bags package.xml setup.py setup.cfg resource wrappers)
    mkdir -p "$1"
    (cd "$1" && rm -rf "${sources[@]}")
    tar -C "$root" --exclude=__pycache__ --exclude='bags/run_*' -cf - "${sources[@]}" \
        | tar -C "$1" -xf -
}

usage() {
    echo "usage: $0 MODULE [--survivors] [mutmut run arguments]" >&2
    echo "       $0 --semantic [--only NAME]... [--timeout S]" >&2
    echo "modules and the test files each is checked against:" >&2
    for m in $(printf '%s\n' "${!TESTS[@]}" | sort); do
        # shellcheck disable=SC2086  # one line: the words of the entry
        printf '  %-34s %s\n' "$m" "$(echo ${TESTS[$m]})" >&2
    done
}

if [ $# -eq 0 ] || [ "$1" = -h ] || [ "$1" = --help ]; then
    usage
    exit 2
fi
module=$1
shift
if [ "$module" = --semantic ]; then
    "$root/scripts/bootstrap.sh"
    # shellcheck source=scripts/env.sh
    source "$root/scripts/env.sh"
    work="$root/.mutation/semantic"
    copy_sources "$work"
    pairs=()
    for m in "${!TESTS[@]}"; do
        pairs+=("$m=${TESTS[$m]}")
    done
    exec "$root/.venv/bin/python" "$root/scripts/semantic_mutation.py" "$work" \
        "$root/test/semantic_mutants.yaml" "${pairs[@]}" --nice "${MUTATION_NICE:-15}" "$@"
fi
if [ -z "${TESTS[$module]+x}" ]; then
    echo "run_mutation: unknown module '$module'" >&2
    usage
    exit 2
fi
show_survivors=0
if [ "${1:-}" = --survivors ]; then
    show_survivors=1
    shift
fi

"$root/scripts/bootstrap.sh"
# shellcheck source=scripts/env.sh
source "$root/scripts/env.sh"
if ! "$root/.venv/bin/python" -c 'import mutmut' 2>/dev/null; then
    echo "run_mutation: installing the mutation extra (mutmut)" >&2
    PIP_DISABLE_PIP_VERSION_CHECK=1 "$root/.venv/bin/python" -m pip install -q -e "${root}[mutation]"
fi

# A copy of the repo's sources and tests for this module; mutmut writes mutants/ inside it.
work="$root/.mutation/$module"
copy_sources "$work"
{
    echo "only_mutate = frogleg_ros/$module.py"
    # a test slower than its timeout counts as a kill: on a loaded machine raise it
    if [ -n "${MUTATION_TIMEOUT_MULTIPLIER:-}" ]; then
        echo "timeout_multiplier = $MUTATION_TIMEOUT_MULTIPLIER"
    fi
    if [ -n "${ISOLATION[$module]:-}" ]; then
        echo "process_isolation = ${ISOLATION[$module]}"
    fi
    echo "pytest_add_cli_args_test_selection ="
    for t in ${TESTS[$module]}; do
        echo "    $t"
    done
} >>"$work/setup.cfg"

cd "$work"
# mutmut puts mutants/ first on the tests' sys.path; a PYTHONPATH would shadow it
unset PYTHONPATH
nice -n "${MUTATION_NICE:-15}" "$root/.venv/bin/mutmut" run \
    --max-children "${MUTATION_CHILDREN:-1}" "$@" || true
"$root/.venv/bin/python" - "$module" <<'EOF'
import collections
import json
import pathlib
import sys

from mutmut.stats import status_by_exit_code

module = sys.argv[1]
meta = pathlib.Path(f'mutants/frogleg_ros/{module}.py.meta')
codes = json.loads(meta.read_text())['exit_code_by_key']
by_status = collections.defaultdict(list)
for name, code in codes.items():
    by_status[status_by_exit_code[code]].append(name)
killed = len(by_status['killed']) + len(by_status['timeout'])
total = len(codes)
print(f'{module}: {killed}/{total} killed ({100.0 * killed / max(total, 1):.1f} %); '
      + ', '.join(f'{len(v)} {k}' for k, v in sorted(by_status.items()) if k != 'killed'))
for status in ('survived', 'no tests', 'suspicious', 'not checked'):
    for name in sorted(by_status[status]):
        print(f'  {status}: {name}')
EOF
if [ "$show_survivors" = 1 ]; then
    "$root/.venv/bin/mutmut" results 2>/dev/null | awk -F: '/: survived/ {print $1}' \
        | while read -r name; do "$root/.venv/bin/mutmut" show "$name"; done
fi
