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

"""frogleg_ros.analysis.bag_report's assembly (BagReport, report) on the shipped example bag:
what is read, scored and told, and the exit status of each way it can end (no ROS graph)."""

import json
from pathlib import Path

import pytest

from frogleg_ros.analysis.bag_report import BagReport, report, ReportError
from frogleg_ros.core.model import FrogLegModel

EXAMPLE = Path(__file__).resolve().parent.parent / 'bags' / 'example'


@pytest.fixture(scope='module')
def example():
    rep = BagReport.read(EXAMPLE, FrogLegModel())
    rep.score_moves()
    return rep


def test_a_bag_without_sweeps_is_scored_with_the_description_coupling(example):
    model = FrogLegModel()
    assert example.identification is None
    assert example.warnings == [] and example.notes == []
    out = example.as_dict()
    assert list(out) == ['bag', 'namespace', 'identification', 'coupling', 'table2']
    assert out['coupling']['source'] == 'robot description'
    assert out['coupling']['radial_stiffness'] == model.radial_stiffness
    assert example.coupling.startswith('not identified: the bag has no identification sweeps')


def test_the_text_is_the_coupling_line_then_table_2(example):
    lines = example.text().split('\n')
    assert lines[0] == f'K_r, B_r {example.coupling}'
    assert lines[1].startswith('Table 2: RMS')
    assert example.text() == f'K_r, B_r {example.coupling}\n{example.result.table()}'


def test_report_prints_the_same_json_as_the_report_gives(capsys, example):
    assert report(EXAMPLE, as_json=True) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out) == json.loads(json.dumps(example.as_dict()))
    assert captured.err == f'report: note: K_r, B_r {example.coupling}\n'


def test_report_prints_the_tables_and_no_note_without_json(capsys, example):
    assert report(EXAMPLE) == 0
    captured = capsys.readouterr()
    assert captured.out == example.text() + '\n' and captured.err == ''


def test_a_missing_bag_is_exit_status_2_with_the_reason(capsys, tmp_path):
    assert report(tmp_path / 'nothing') == 2
    assert capsys.readouterr().err.startswith('report: error: ')


def test_a_bag_with_nothing_to_score_is_exit_status_1(capsys, tmp_path, monkeypatch):
    def nothing(rec, model, window=0.5):
        raise ReportError('nothing scorable')
    monkeypatch.setattr('frogleg_ros.analysis.bag_report.score', nothing)
    assert report(EXAMPLE) == 1
    assert capsys.readouterr().err.endswith('report: error: nothing scorable\n')


def test_plots_are_written_and_listed(tmp_path, example):
    rep = BagReport.read(EXAMPLE, FrogLegModel())
    rep.score_moves()
    paths = rep.plot(tmp_path)
    assert paths and all(Path(p).is_file() for p in paths)
    assert rep.as_dict()['plots'] == paths
    assert rep.text().split('\n')[-len(paths):] == [f'plot: {p}' for p in paths]


# ---------------------------------------------------------------------- the two extra tables
# values a hair below a printed digit's rounding: a unit factor off by 1e-6 shows
STOP = {'move': (0.58, 0.30), 'kind': 'stop', 'attempts': 2, 'request': 1_385_000_000,
        'handoff': 1_400_000_000, 'rest': 0.40, 'controller': 'ltv', 'rms': 1.2349995e-6,
        'peak': 2.5e-6, 'blade_error': -0.4949997e-6, 'settle': 0.0125}
UNSCORED = {**STOP, 'move': (0.30, 0.58), 'kind': 'preempt', 'attempts': 1, 'request': None,
            'controller': None, 'rms': None, 'peak': None, 'blade_error': None, 'settle': None}


def test_a_stop_row_is_told_in_um_ms_and_stamps_and_a_missing_value_as_none_or_a_dash():
    from frogleg_ros.analysis.bag_report import _replacement_json, _replacement_table
    got = _replacement_json(STOP)
    assert got.keys() == {'move', 'kind', 'attempts', 'request', 'handoff', 'rest',
                          'controller', 'lead_ms', 'rms_um', 'peak_um', 'blade_error_um',
                          'settle_ms'}
    assert (got['request'], got['handoff']) == ('1.385000000', '1.400000000')
    assert got['lead_ms'] == pytest.approx(15.0, abs=1e-9)
    assert (got['rms_um'], got['peak_um'], got['blade_error_um'], got['settle_ms']) == \
        pytest.approx((1.2349995, 2.5, -0.4949997, 12.5), abs=1e-9)
    assert STOP['rms'] == 1.2349995e-6   # the row itself is left as it was
    none = _replacement_json(UNSCORED)
    assert [none[k] for k in ('request', 'lead_ms', 'rms_um', 'peak_um', 'blade_error_um',
                              'settle_ms')] == [None] * 6
    assert none['handoff'] == '1.400000000'
    assert _replacement_table([STOP, UNSCORED]).split('\n') == [
        'Stops and preemptions: RMS of r - rest over 0.5 s after the new reference rests, and '
        "the blade's last r - rest",
        '  move [mm]     kind try           handoff [s] lead [ms]  rest [mm]     ctrl  RMS [um] '
        'last [um]',
        ' 580-> 300     stop   2           1.400000000      15.0    400.000      ltv      1.23 '
        '    -0.49',
        ' 300-> 580  preempt   1           1.400000000         -    400.000        -         - '
        '        -']


ESTIMATE = {'radial_stiffness': 150.125, 'radial_stiffness_std': 1.5, 'radial_damping': 1.12345,
            'radial_damping_std': 0.0125, 'payload_mass': 0.1, 'payload_mass_std': 0.002,
            'applied': True, 'command_stamp_ns': 7}
MOVE = {'stamp_ns': 2_500_000_000, 'r': (0.58, 0.22), 'controller': 'ltv',
        'in_use': {'radial_stiffness': 152.94}, 'rms': 1.2349995e-6, 'estimate': ESTIMATE}
BARE = {**MOVE, 'controller': None, 'rms': None, 'estimate': None}


def test_a_timeline_row_is_told_with_its_stamp_and_estimate_and_a_missing_one_as_a_dash():
    from frogleg_ros.analysis.bag_report import _timeline_json, _timeline_table
    got = _timeline_json(MOVE)
    assert got == {'r': (0.58, 0.22), 'controller': 'ltv',
                   'in_use': {'radial_stiffness': 152.94}, 'rms': 1.2349995e-6,
                   'stamp': '2.500000000',
                   'estimate': {k: v for k, v in ESTIMATE.items() if k != 'command_stamp_ns'}}
    assert _timeline_json(BARE)['estimate'] is None
    not_applied = {**MOVE, 'estimate': {**ESTIMATE, 'applied': False}}
    assert _timeline_table([MOVE, BARE, not_applied]).split('\n') == [
        "Moves and model estimates (model_estimator; K_r used: the compensator's from "
        "/parameter_events, before the first change the report's K_r)",
        '      move stamp [s]      r [mm]     ctrl  K_r used  RMS [um]  estimate after: K_r, '
        'B_r, payload [kg] (+- std), applied',
        '         2.500000000  580-> 220      ltv    152.94      1.23  150.12 +- 1.50, 1.1235 '
        '+- 0.0125, 0.1000 +- 0.0020, applied',
        '         2.500000000  580-> 220        -    152.94         -  -',
        '         2.500000000  580-> 220      ltv    152.94      1.23  150.12 +- 1.50, 1.1235 '
        '+- 0.0125, 0.1000 +- 0.0020, not applied']
