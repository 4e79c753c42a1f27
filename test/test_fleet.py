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

"""Several robots on one machine reach every goal, judged by their blades
(frogleg_ros.clients.fleet): four realtime suites, every node its own process, ten goals each,
an outside client watching every blade_pose; and the judge itself."""

from __future__ import annotations

import numpy as np
import pytest

from frogleg_ros.clients.fleet import GoalJudge, realtime_threads, run_fleet


def test_a_goal_is_reached_only_by_an_arrival_of_its_own_in_order():
    judge = GoalJudge(tolerance=20e-6)
    judge.poses(np.array([0.58]), np.array([0.0]))      # before any goal: nothing
    judge.sent(0.58)
    judge.sent(0.22)
    judge.poses(np.array([0.40, 0.22, 0.58 - 30e-6]), np.zeros(3))   # 0.22 before 0.58
    assert judge.reached == 0
    judge.poses(np.array([0.58 - 19e-6, 0.22 + 19e-6]), np.array([0.0, 19e-6]))
    assert judge.reached == 2 and judge.done
    judge.sent(0.58)
    judge.poses(np.array([0.58]), np.array([25e-6]))    # off in y
    assert judge.reached == 2 and not judge.done


@pytest.mark.slow
def test_four_realtime_suites_on_one_machine_reach_every_goal():
    run = run_fleet(4, duration=30.0, goal_period=3.0, idle=2.0, goals=10, drain=30.0)
    assert run.sent == {k: 10 for k in range(1, 5)}
    assert run.reached == run.sent, (run.reached, run.executed, run.load, run.problems)
    for k, threads in run.policies.items():
        # realtime (when the machine allows SCHED_FIFO at all): the sampling thread and, below
        # it, the executor's (executor_priority); never the middleware's
        raised = {name: priority for name, policy, priority in threads
                  if name in realtime_threads(threads)}
        assert set(raised) <= {'plant_sampling', 'python'}, (k, threads)
        assert 'python' not in raised or raised['python'] < raised['plant_sampling'], (k, threads)
        assert len(realtime_threads(threads)) <= 2, (k, threads)
