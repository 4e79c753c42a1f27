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
