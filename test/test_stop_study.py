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

"""Stops and preemptions mid-move on the simulated robot, scored like Table 2
(frogleg_ros.analysis.stop_study, the experiment tool's --stop-at / --preempt-at)."""

import json

import pytest

from frogleg_ros.analysis.scoring import PAPER_MOVES
from frogleg_ros.analysis.simulated_experiment import make_plant
from frogleg_ros.analysis.stop_study import ANCHORS, preempt_goal, run_stop_study, STOP_FRACTIONS
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.execution.replacement_rules import REPLACEMENT_TOLERANCE
from frogleg_ros.planning.stopping import MovingState, plan_stop
from frogleg_ros.planning.trajectory import plan_move
from frogleg_ros.tools.experiment import main


@pytest.fixture(scope='module')
def model(repo_root) -> FrogLegModel:
    return FrogLegModel.from_params_file(repo_root / 'config' / 'frogleg.yaml',
                                         repo_root / 'config' / 'identified.yaml')


def _check_stops(study, model):
    for r in study.results:
        if r.method == 'ltv_coriolis':
            assert r.rms < 2e-6, r.summary()
            # the stop takes the jerk-limited optimum from the handoff state, nothing more
            profile = plan_move(*r.move)
            state = MovingState.of(profile, r.t_handoff)
            assert r.t_rest - r.t_handoff == pytest.approx(plan_stop(state).duration, abs=1e-9)
            assert r.stop_time <= r.optimum + (r.t_handoff - r.t_request) + 1e-9
        else:
            # the anchors and the uncompensated stop ring by far more
            assert r.rms > 100e-6, r.summary()


def _check_preempts(study):
    for r in study.results:
        assert r.rms < 1e-6, r.summary()
        assert all(j <= t for j, t in zip(r.jumps, REPLACEMENT_TOLERANCE)), r.summary()


def test_compensated_stop_of_one_move_leaves_under_2um_and_the_anchors_ring(model):
    study = run_stop_study(model, make_plant('default', model), 'stop', [(0.58, 0.40)], (0.5,))
    assert [k for k, _ in study.methods] == ['ltv_coriolis'] + list(ANCHORS)
    _check_stops(study, model)
    assert 'JTC hold' in study.table()


@pytest.mark.slow
def test_stops_at_25_50_75_percent_of_the_papers_eight_moves_leave_under_2um(model):
    study = run_stop_study(model, make_plant('default', model), 'stop', PAPER_MOVES,
                           STOP_FRACTIONS)
    assert len(study.results) == 8 * 3 * 4
    _check_stops(study, model)


@pytest.mark.slow
def test_preemptions_at_25_50_75_percent_rest_within_1um_of_the_new_station_and_join(model):
    study = run_stop_study(model, make_plant('default', model), 'preempt', PAPER_MOVES,
                           STOP_FRACTIONS)
    _check_preempts(study)


def test_preemption_goes_to_another_station_far_from_the_goal():
    for move in PAPER_MOVES:
        goal = preempt_goal(move)
        assert goal not in move and 0.22 <= goal <= 0.58
    assert preempt_goal((0.22, 0.58)) == 0.30
    assert preempt_goal((0.58, 0.40)) == 0.22


def test_bad_scenarios_are_refused_with_what_to_give(model):
    plant = make_plant('default', model)
    with pytest.raises(ValueError, match='fraction in'):
        run_stop_study(model, plant, 'stop', [(0.22, 0.40)], (1.2,))
    with pytest.raises(ValueError, match='anchors'):
        run_stop_study(model, plant, 'stop', [(0.22, 0.40)], (0.5,), anchors=('brake',))
    with pytest.raises(ValueError, match="use 'stop' or 'preempt'"):
        run_stop_study(model, plant, 'halt')


def test_experiment_tool_runs_a_preemption_and_prints_json(repo_root, capsys):
    code = main(['--identification', str(repo_root / 'config' / 'identified.yaml'),
                 '--moves', '0.58:0.40', '--controllers', 'ltv_coriolis', '--preempt-at', '0.5',
                 '--json', '-q'])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    (scenario,) = out['preempt']['scenarios']
    assert scenario['rest_m'] == 0.22 and scenario['rms_um'] < 1.0
    assert main(['--identification', str(repo_root / 'config' / 'identified.yaml'),
                 '--moves', '0.58:0.40', '--stop-at', '0.5', '--handoff-lead', '0.5', '-q']) == 2
