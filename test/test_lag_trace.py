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

import gc

from frogleg_ros.execution.lag_trace import LagTrace, LATE_KEPT

MS = 1_000_000


def test_an_iteration_on_time_is_not_kept_and_a_late_one_is_with_what_overlapped_it():
    trace = LagTrace(origin_ns=0)
    trace.iteration(10 * MS, 10 * MS, 10 * MS, 11 * MS, 1, (0, 0, 0), (100, 1, 0))
    assert trace.late == [] and trace.late_count == 0
    trace.event(19 * MS, 24 * MS, 'command callback (900 bytes)')
    trace.event(1 * MS, 2 * MS, 'long before')
    trace.iteration(20 * MS, 20 * MS, 20 * MS, 25 * MS, 1, (0, 0, 0), (int(0.2 * MS), 2, 0))
    assert trace.late_count == 1
    (it,) = trace.late
    assert it.lag_ns == 5 * MS and it.verdict() == 'waited'
    assert [e[2] for e in trace.coinciding(it)] == ['command callback (900 bytes)']
    line = trace.lines()[0]
    assert 'at 0.020 s lag 5.00 ms' in line and 'command callback' in line
    assert 'long before' not in line


def test_the_verdict_tells_preempted_computing_woke_late_and_not_running_apart():
    def verdict(woke, cpu, voluntary, involuntary):
        trace = LagTrace(origin_ns=0)
        trace.iteration(0, woke, woke, 5 * MS, 1, (0, 0, 0), (cpu, voluntary, involuntary))
        return trace.late[0].verdict()

    assert verdict(0, 0, 1, 1) == 'preempted'
    assert verdict(0, 4 * MS, 1, 0) == 'computing'
    assert verdict(4 * MS, 0, 1, 0) == 'woke late'
    assert verdict(0, 0, 1, 0) == 'not running'


def test_a_catching_up_iteration_is_the_same_stall_and_only_the_first_ones_are_kept():
    trace = LagTrace(origin_ns=0)
    trace.iteration(10 * MS, 0, 0, 15 * MS, 4, (0, 0, 0), (0, 1, 0))   # did not sleep
    assert trace.late_count == 0
    for k in range(LATE_KEPT + 3):
        due = (k + 1) * 10 * MS
        trace.iteration(due, due, due, due + 3 * MS, 1, (0, 0, 0), (0, 1, 0))
    assert len(trace.late) == LATE_KEPT and trace.late_count == LATE_KEPT + 3
    assert '3 more late iterations not kept' in trace.lines()[-3]


def test_an_iteration_that_could_not_sleep_is_kept_if_its_sample_was_due_after_the_last_step():
    trace = LagTrace(origin_ns=0)
    # the previous step overran past this sample's due time: the same stall, catching up
    trace.iteration(10 * MS, 12 * MS, 12 * MS, 15 * MS, 4, (0, 0, 0, 0), (0, 0, 0, 0),
                    slept=False)
    assert trace.late_count == 0
    # the previous step ended at 19 ms, before this sample was due at 20 ms, yet the loop got
    # to it only at 24 ms: held between that step and its sleep (measured: the plant's lock
    # held 3.3 ms by a command callback)
    trace.iteration(20 * MS, 19 * MS, 24 * MS, 25 * MS, 1, (0, 0, 0, 2), (int(0.3 * MS), 1, 0, 9),
                    slept=False)
    (it,) = trace.late
    assert it.verdict() == 'held before its sleep' and it.faults == 7 and not it.slept
    line = trace.lines()[0]
    assert 'no sleep, the previous step ended -1.00 ms, lock wait 5.00 ms' in line
    assert '1 voluntary / 0 involuntary switches, 7 page faults: held before its sleep' in line
    # the verdicts that come first still do
    trace.iteration(40 * MS, 39 * MS, 39 * MS, 45 * MS, 1, (0, 0, 0, 0), (0, 1, 1, 0),
                    slept=False)
    assert trace.late[-1].verdict() == 'preempted'


def test_late_iterations_are_counted_by_their_phase_in_a_100_ms_period():
    # a host that stalls its virtual CPUs at one phase of every 100 ms period (CFS bandwidth
    # control) makes late iterations due at that phase; a stall of the process has no phase
    trace = LagTrace(origin_ns=0)
    for period in range(7):
        due = period * 100 * MS + 7 * MS          # 7 ms into each period: the first tenth
        trace.iteration(due, due + 3 * MS, due + 3 * MS, due + 4 * MS, 1, (0, 0, 0), (0, 1, 0))
    due = 5 * 100 * MS + 95 * MS                  # one in the last tenth
    trace.iteration(due, due, due, due + 3 * MS, 1, (0, 0, 0), (0, 1, 0))
    assert trace.phases == [7, 0, 0, 0, 0, 0, 0, 0, 0, 1]
    assert '[7, 0, 0, 0, 0, 0, 0, 0, 0, 1]' in trace.lines()[-2]
    on_time = LagTrace(origin_ns=0)
    on_time.iteration(7 * MS, 7 * MS, 7 * MS, 8 * MS, 1, (0, 0, 0), (0, 1, 0))
    assert on_time.phases == [0] * 10 and len(on_time.lines()) == 1   # only the gc line


def test_collector_passes_are_timed_while_installed():
    trace = LagTrace()
    trace.install_gc_callback()
    try:
        gc.collect(0)
    finally:
        trace.uninstall_gc_callback()
    gc.collect(0)
    assert trace.gc_passes == [1, 0, 0]
    assert 'gc passes per generation [1, 0, 0]' in trace.lines()[-1]
