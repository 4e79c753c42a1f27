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

"""Tests for frogleg_ros.analysis.experiment and its CLI: the paper's Table 2 on the simulated
robot.

Two of the paper's moves keep the run short: the full-range extension 220 -> 580 mm, where
the 220 and 580 mm dynamics are alike, and the retraction 580 -> 400 mm, which ends where M_r
is largest (lowest resonance, Fig. 4), so the 220 and 580 mm LTI models are wrong at the goal.
"""

import json

import numpy as np
import pytest

from frogleg_ros.analysis.experiment import make_plant, parse_moves, run_experiment, run_move
from frogleg_ros.analysis.scoring import PAPER_MOVES
from frogleg_ros.compensation.feedforward import FeedforwardController
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.tools.experiment import main

MOVES = [(0.22, 0.58), (0.58, 0.40)]
LTI = ('lti220', 'lti400', 'lti580')
CONTROLLERS = ('ltv',) + LTI + ('none',)


@pytest.fixture(scope='module')
def identified(repo_root):
    return repo_root / 'config' / 'identified.yaml'


@pytest.fixture(scope='module')
def model(repo_root, identified) -> FrogLegModel:
    """The controllers' model: Table 1 geometry with the identified K_r, B_r."""
    return FrogLegModel.from_params_file(repo_root / 'config' / 'frogleg.yaml', identified)


@pytest.fixture(scope='module')
def table2(model):
    """Table 2 on the default plant (true couplings, Coriolis terms) for MOVES."""
    return run_experiment(model, make_plant('default', model), MOVES, CONTROLLERS)


@pytest.fixture(scope='module')
def table2_ideal(model):
    """The same on a plant whose truth is the controllers' model."""
    return run_experiment(model, make_plant('ideal', model), MOVES, ('ltv', 'none'),
                          plant_name='ideal')


def test_ltv_average_is_below_every_lti_average_by_at_least_the_papers_65_percent(table2):
    avg = table2.averages_um()
    reductions = table2.reductions()
    for key in LTI:
        assert avg['ltv'] < avg[key], (key, avg)
        assert reductions[key] >= 65.0, (key, reductions)
        np.testing.assert_allclose(reductions[key], 100.0 * (1.0 - avg['ltv'] / avg[key]),
                                   rtol=1e-12)


@pytest.mark.parametrize('move', MOVES)
def test_ltv_is_within_2um_of_the_best_lti_on_every_move(table2, move):
    best = min(table2.rms_um(move, key) for key in LTI)
    assert table2.rms_um(move, 'ltv') <= best + 2.0


@pytest.mark.parametrize('move', MOVES)
def test_uncompensated_move_rings_by_more_than_100um(table2, move):
    assert table2.rms_um(move, 'none') > 100.0
    assert table2.results[move]['none'].peak > table2.results[move]['none'].rms


@pytest.mark.parametrize('move', MOVES)
def test_ltv_on_the_ideal_plant_leaves_under_2um(table2_ideal, move):
    # only the least-squares fit of Eq. 8 is left: measured 0.25 and 0.32 um
    assert table2_ideal.rms_um(move, 'ltv') < 2.0
    assert table2_ideal.rms_um(move, 'none') > 100.0


def test_lti_models_at_the_other_end_of_the_arm_miss_the_400mm_goal(table2):
    # M_r at 400 mm is 30 % above M_r at 220 mm: 220 and 580 mm models ring at 400 mm
    move = (0.58, 0.40)
    assert table2.rms_um(move, 'lti400') < 0.1 * table2.rms_um(move, 'lti220')
    assert table2.rms_um(move, 'lti400') < 0.1 * table2.rms_um(move, 'lti580')


def test_results_serialise_with_the_table_and_averages(table2):
    out = json.loads(json.dumps(table2.as_dict()))
    assert set(out['average_rms_um']) == set(CONTROLLERS)
    assert len(out['moves']) == len(MOVES)
    np.testing.assert_allclose(out['average_rms_um']['ltv'], table2.averages_um()['ltv'],
                               rtol=1e-15)
    text = table2.table()
    assert 'extension 220-580' in text and 'retraction 580-400' in text
    # LTV's cell (the first) on the rows of reductions against the best LTI and none
    rows = {line[:22].strip(): line[22:].split() for line in text.split('\n')}
    assert float(rows['vs best LTI [%]'][0]) >= 65.0
    assert float(rows['vs uncompensated [%]'][0]) >= 99.0


def test_rms_residual_is_measured_over_the_half_second_after_the_reference_arrives(model):
    plant = make_plant('ideal', model)
    res = run_move(plant, FeedforwardController(model, 'none', dt=plant.dt), 0.30, 0.50)
    sel = (res.t >= res.motion_end - 1e-9) & (res.t <= res.motion_end + 0.5 + 1e-9)
    # error is r - r_ref, and r_ref is the goal after motion_end
    np.testing.assert_allclose(res.rms, np.sqrt(np.mean(res.error[sel] ** 2)), rtol=1e-12)
    np.testing.assert_allclose(res.peak, np.max(np.abs(res.error[sel])), rtol=1e-12)
    assert res.t[-1] >= res.motion_end + 0.5 - 1e-9


def test_ideal_plant_is_the_controller_model():
    m = FrogLegModel(radial_stiffness=150.0, radial_damping=1.0)
    plant = make_plant('ideal', m)
    assert plant.stiffness == (150.0, 150.0) and plant.damping == (1.0, 1.0)
    assert not plant.coriolis
    with pytest.raises(ValueError, match="'real'"):
        make_plant('real', m)


@pytest.mark.parametrize('text, expected', [
    ('0.25:0.53,530:250', [(0.25, 0.53), (0.53, 0.25)]),
    ('220:580', [(0.22, 0.58)]),
    (' 0.3:0.5 , ', [(0.3, 0.5)]),
])
def test_moves_parse_to_metres(text, expected):
    assert parse_moves(text) == expected


@pytest.mark.parametrize('text, match', [('0.25-0.53', 'start:goal'), (',', 'no moves'),
                                         ('0.2:0.3:0.4', 'start:goal')])
def test_bad_moves_say_how_to_write_them(text, match):
    with pytest.raises(ValueError, match=match):
        parse_moves(text)


@pytest.mark.parametrize('moves, match', [([(0.22, 0.9)], 'outside the workspace'),
                                          ([(0.3, 0.3)], 'no length')])
def test_run_experiment_refuses_impossible_moves(model, moves, match):
    with pytest.raises(ValueError, match=match):
        run_experiment(model, make_plant('ideal', model), moves, ('none',))


def test_paper_moves_are_four_extensions_then_their_retractions():
    assert len(PAPER_MOVES) == 8
    assert PAPER_MOVES[4:] == tuple((g, s) for s, g in PAPER_MOVES[:4])


# ------------------------------------------------------------------ CLI
def test_cli_json_shows_ltv_below_uncompensated(identified, capsys):
    code = main(['--moves', '0.25:0.53', '--controllers', 'ltv,none', '--identification',
                 str(identified), '--json', '-q'])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    out = json.loads(captured.out)
    avg = out['average_rms_um']
    assert set(avg) == {'ltv', 'none'}
    assert avg['ltv'] < avg['none']
    assert out['moves'][0]['start_m'] == 0.25 and out['moves'][0]['goal_m'] == 0.53
    np.testing.assert_allclose(out['model']['radial_stiffness'], 152.941662, rtol=1e-12)


def test_cli_table_is_printed_without_json(identified, capsys):
    code = main(['--moves', '300:500', '--controllers', 'ltv,lti400', '--identification',
                 str(identified), '--plant', 'ideal', '-q'])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert 'Table 2' in captured.out and 'ideal plant' in captured.out
    assert 'LTI FBS (400 mm)' in captured.out


@pytest.mark.parametrize('args, match', [
    (['--moves', '0.22:0.9'], 'outside the workspace'),
    (['--moves', '0.22-0.58'], 'start:goal'),
    (['--controllers', 'ltv,pid'], 'unknown'),
])
def test_cli_refuses_bad_input_with_status_2_and_a_message(identified, capsys, args, match):
    code = main(args + ['--identification', str(identified), '-q'])
    captured = capsys.readouterr()
    assert code == 2
    assert match in captured.err
    assert captured.out == ''


def test_cli_adapt_with_a_softer_plant_and_noise_learns_k_r_and_beats_the_fixed_model(
        identified, capsys):
    common = ['--moves', '0.25:0.53', '--controllers', 'ltv_coriolis', '--identification',
              str(identified), '--plant-stiffness-error', '-0.1', '--angle-noise', '5e-6',
              '--accel-noise', '0.05', '--json', '-q']
    assert main(common) == 0
    fixed = json.loads(capsys.readouterr().out)['average_rms_um']['ltv_coriolis']
    assert main(common + ['--adapt', '--warmup', '2']) == 0
    out = json.loads(capsys.readouterr().out)
    rows = out['adaptation']['ltv_coriolis']
    assert len(rows) == 3 and rows[0]['start_m'] == 0.22 and rows[0]['goal_m'] == 0.40
    # the warm-up's estimate is in use for the scored move: K_r of the robot, 0.9 * 153
    np.testing.assert_allclose(rows[2]['used']['radial_stiffness'], 0.9 * 153.0, rtol=0.005)
    assert rows[2]['estimate']['separable'] and rows[2]['refusal'] is None
    assert out['average_rms_um']['ltv_coriolis'] < 2.0 < 10.0 < fixed


def test_cli_adapt_refuses_the_ideal_plant(identified, capsys):
    assert main(['--adapt', '--plant', 'ideal', '--identification', str(identified),
                 '-q']) == 2
    assert 'default plant' in capsys.readouterr().err
