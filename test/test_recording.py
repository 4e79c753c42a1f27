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

"""Tests for frogleg_ros.analysis.recording and frogleg_ros.analysis.bag_report on synthetic
recordings (no bag, no ROS graph): moves cut from references, sweeps found at the recorded sample
period, Table 2 scored with the same formula as the simulated experiment."""

import numpy as np
import pytest

from frogleg_ros.analysis.bag_report import estimate_timeline, replacements, ReportError, score
from frogleg_ros.analysis.recording import (cut_moves, estimates_from_recording, missing_samples,
                                            Recording, sweeps_from_recording)
from frogleg_ros.analysis.scoring import residual_rms
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.points import Points, StampedPoints
from frogleg_ros.estimation.identification import (chirp_command, identify_pose, simulated_sweep,
                                                   SweepSettings)
from frogleg_ros.execution.simulated_robot import PlantParameters

MODEL = FrogLegModel()
START, GOAL = 0.30, 0.50


def radial_reference(start_s: float) -> StampedPoints:
    """A 1 s linear r move 0.30 -> 0.50 m at theta = 0, then a 0.5 s tail at rest."""
    t = np.array([0.0, 1.0, 1.5])
    p = np.array([[START, 0.0], [GOAL, 0.0], [GOAL, 0.0]])
    return StampedPoints(start_s, Points(t, p, None, None))


def recording(controller_stamp: str = '1.000000000', shift: str | None = None) -> Recording:
    t = 1.0 + np.arange(1501) * 1e-3
    r = np.where(t < 2.0, START + (GOAL - START) * (t - 1.0), GOAL + 2e-6 * np.sin(40 * t))
    statuses = [{'controller': 'ltv', 'reference_stamp': controller_stamp}]
    if shift is not None:
        statuses.append({'command_stamp': '1.000000000', 'shift': shift})
    return Recording([radial_reference(1.0)], statuses, t, r, t.copy(), np.zeros_like(t))


def test_cut_moves_matches_controller_and_plant_shift_by_stamp():
    moves = cut_moves(recording(shift='0.250000000'))
    assert len(moves) == 1
    mv = moves[0]
    assert mv.controller == 'ltv' and mv.is_radial and mv.r == (START, GOAL)
    assert mv.start == pytest.approx(1.25) and mv.motion_end == pytest.approx(2.25)
    assert mv.end == pytest.approx(2.75)
    assert cut_moves(recording(controller_stamp='7.0'))[0].controller is None


def test_a_reference_recorded_twice_with_one_stamp_is_one_move():
    # trajectory_generator publishes a reference again (the same stamp) until the plant speaks
    # of its command (frogleg_ros/ros/delivery.py): the bag then holds copies of one move
    rec = recording(shift='0.250000000')
    rec.references.append(radial_reference(1.0))
    (move,) = cut_moves(rec)
    assert move.start == pytest.approx(1.25)


def test_score_uses_the_scoring_formula_of_the_experiment():
    rec = recording()
    result = score(rec, MODEL)
    rms, peak = residual_rms(rec.pose_t, rec.pose_r, GOAL, 2.0, 0.5)
    cell = result.results[(START, GOAL)]['ltv']
    assert cell.rms == rms and cell.peak == peak
    assert 1e-6 < rms < 2e-6


def test_score_refuses_controllers_that_were_not_recorded_with_its_own_error():
    with pytest.raises(ReportError, match=r"none of the controllers \['lti400'\]"):
        score(recording(), MODEL, controllers=['lti400'])


def test_score_without_blade_pose_says_what_to_record():
    rec = recording()
    rec.pose_t, rec.pose_r = np.array([]), np.array([])
    with pytest.raises(ReportError, match='blade_pose'):
        score(rec, MODEL)


@pytest.mark.parametrize('dt', [0.001, 0.002])
def test_sweeps_are_analysed_at_the_recorded_sample_period(dt):
    settings = SweepSettings(dt=dt, duration=8.0, settle=1.5)
    r = 0.40
    run = simulated_sweep(PlantParameters(dt=dt), settings)
    dphi = chirp_command(settings)
    y, _ = run(r, dphi)
    phi0 = float(MODEL.half_angle(r))
    start_ns = 10_000_000_000
    dt_ns = int(round(dt * 1e9))
    n = dphi.size
    motors = np.column_stack([phi0 + dphi, -(phi0 + dphi)])
    command = StampedPoints(start_ns * 1e-9, Points(np.arange(n) * dt, motors, None, None))
    rec = Recording([], [{'kind': 'sweep', 'r': f'{r:.6f}', 'start': '10.000000000',
                          'samples': str(n)}],
                    np.array([]), np.array([]), (start_ns + dt_ns * np.arange(n)) * 1e-9, y)
    rec.extras['imu_ns'] = start_ns + dt_ns * np.arange(n, dtype=np.int64)
    rec.extras['commands'] = {start_ns: command}
    found = sweeps_from_recording(rec, MODEL)
    direct = identify_pose(MODEL, r, run, settings)
    assert set(found) == {r}
    assert found[r].peak_frequency == pytest.approx(direct.peak_frequency, rel=1e-9)
    assert found[r].fit_stiffness == pytest.approx(direct.fit_stiffness, rel=1e-6)


def test_sweep_whose_samples_were_not_all_recorded_is_left_out():
    settings = SweepSettings(duration=4.0, settle=1.0)
    n = chirp_command(settings).size
    command = StampedPoints(10.0, Points(np.arange(n) * 1e-3, np.zeros((n, 2)), None, None))
    imu_ns = 10_000_000_000 + 1_000_000 * np.arange(n // 2, dtype=np.int64)
    rec = Recording([], [{'kind': 'sweep', 'r': '0.400000', 'start': '10.000000000',
                          'samples': str(n)}], np.array([]), np.array([]), imu_ns * 1e-9,
                    np.zeros(imu_ns.size))
    rec.extras.update(imu_ns=imu_ns, commands={10_000_000_000: command})
    assert sweeps_from_recording(rec, MODEL) == {}


def test_missing_samples_counts_the_gaps_between_the_first_and_the_last_stamp():
    ns = np.arange(2000, dtype=np.int64) * 1_000_000 + 5_000_000_000
    kept = np.delete(ns, np.r_[100:1100, 1500])   # the recorder lost 1000 and then 1
    rec = Recording([], [], kept * 1e-9, np.zeros(kept.size), ns * 1e-9, np.zeros(ns.size),
                    extras={'pose_ns': kept, 'imu_ns': ns})
    assert missing_samples(rec, 'pose') == 1001
    assert missing_samples(rec, 'imu') == 0


# ---------------------------------------------------------------------- model estimates
def _estimate_status(stamp: str, k: float, name: str = '/model_estimator') -> dict:
    return {'_name': name, 'kind': 'estimate', 'command_stamp': stamp, 'moves': '3',
            'radial_stiffness': f'{k}', 'radial_stiffness_std': '0.05',
            'radial_damping': '1.12', 'radial_damping_std': '0.001',
            'payload_mass': '0.001', 'payload_mass_std': '0.0005'}


def test_the_timeline_lists_each_move_with_the_model_in_use_and_the_estimate_after_it():
    rec = recording()
    rec.statuses += [_estimate_status('1.000000000', 170.0),
                     {'_name': '/model_estimator', 'kind': 'estimate_applied',
                      'command_stamp': '1.000000000'},
                     _estimate_status('1.000000000', 999.0, name='/robot2/model_estimator')]
    # radial_stiffness set before the move (0.5 s), then after it (3 s)
    rec.extras['model_changes'] = [
        {'stamp_ns': 500_000_000, 'node': '/compensator', 'radial_stiffness': 160.0},
        {'stamp_ns': 3_000_000_000, 'node': '/compensator', 'radial_stiffness': 170.0}]
    (row,) = estimate_timeline(rec, MODEL)
    assert row['stamp_ns'] == 1_000_000_000 and row['r'] == (START, GOAL)
    assert row['in_use']['radial_stiffness'] == 160.0
    assert row['in_use']['radial_damping'] == MODEL.radial_damping
    assert row['rms'] == score(rec, MODEL).results[(START, GOAL)]['ltv'].rms
    e = row['estimate']
    assert (e['radial_stiffness'], e['radial_stiffness_std'], e['moves']) == (170.0, 0.05, 3)
    assert e['applied'] and e['command_stamp_ns'] == 1_000_000_000     # not /robot2's


def test_a_recording_without_estimates_or_model_changes_has_no_timeline():
    assert estimate_timeline(recording(), MODEL) == []
    assert estimates_from_recording(recording()) == ([], [])


def test_model_changes_are_read_from_the_recorded_parameter_events(tmp_path):
    from rcl_interfaces.msg import Parameter, ParameterEvent, ParameterType, ParameterValue
    from rclpy.serialization import serialize_message

    from frogleg_ros.bag import BagWriter
    from frogleg_ros.analysis.recording import read_recording

    def event(node, stamp_s, **values):
        e = ParameterEvent(node=node)
        e.stamp.sec = stamp_s
        e.changed_parameters = [Parameter(name=k, value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=v)) for k, v in values.items()]
        return serialize_message(e)

    with BagWriter(tmp_path / 'bag') as bag:
        bag.add_topic('/parameter_events', 'rcl_interfaces/msg/ParameterEvent')
        # another namespace's event first: skipped, and the events after it still read
        bag.write('/parameter_events', 1, event('/robot2/compensator', 6, radial_damping=1.0))
        bag.write('/parameter_events', 2, event('/compensator', 7, radial_stiffness=160.0,
                                                payload_mass=0.0, lti_pose=0.3))
        bag.write('/parameter_events', 3, event('/plant', 8, coupling_stiffness_1=170.0))
    rec = read_recording(tmp_path / 'bag', namespace='')
    assert rec.extras['model_changes'] == [{'stamp_ns': 7_000_000_000, 'node': '/compensator',
                                            'radial_stiffness': 160.0, 'payload_mass': 0.0}]


def test_stopped_move_is_left_out_of_table2_and_scored_against_where_the_stop_rests():
    # the 0.30 -> 0.50 move of 1 s, replaced at 1.4 s by a stop that rests at 0.40 m at 1.5 s
    stop = StampedPoints(1.4, Points(np.array([0.0, 0.1, 0.6]),
                                     np.array([[0.38, 0.0], [0.40, 0.0], [0.40, 0.0]]), None,
                                     None))
    t = 1.0 + np.arange(1501) * 1e-3
    r = np.where(t < 1.4, START + (GOAL - START) * (t - 1.0),
                 np.where(t < 1.5, 0.38 + 0.2 * (t - 1.4), 0.40 + 1e-6 * np.sin(40 * t)))
    statuses = [{'controller': 'ltv', 'reference_stamp': '1.000000000'},
                {'controller': 'ltv', 'reference_stamp': '1.400000000'},
                {'kind': 'stop', 'request': '1.385000000', 'handoff': '1.400000000'}]
    rec = Recording([radial_reference(1.0), stop], statuses, t, r, t.copy(), np.zeros_like(t))
    (row,) = replacements(rec, MODEL)
    assert row['move'] == (START, GOAL) and row['kind'] == 'stop' and row['rest'] == 0.40
    assert row['handoff'] - row['request'] == 15_000_000
    assert row['rms'] == pytest.approx(1e-6 / np.sqrt(2), rel=0.05)
    assert abs(row['blade_error']) <= 1e-6
    with pytest.raises(ReportError):     # the stopped move is not a Table 2 move
        score(rec, MODEL)
