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

"""The report's joins on integer ns at wall-clock times (~1.8e9 s), where float seconds are
~240 ns coarse: moves to their controller and to the plant's execution, and the selection of a
move's samples."""

import numpy as np

from frogleg_ros.analysis.bag_report import score
from frogleg_ros.analysis.recording import cut_moves, Recording, sweeps_from_recording
from frogleg_ros.core.diagnostics import format_stamp
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.points import Points, StampedPoints

WALL = 1_800_000_000_123_456_789   # ns: a realtime stamp
START, GOAL = 0.30, 0.50


def reference(start_ns: int) -> StampedPoints:
    t = np.array([0.0, 1.0, 1.5])
    p = np.array([[START, 0.0], [GOAL, 0.0], [GOAL, 0.0]])
    return StampedPoints(start_ns * 1e-9, Points(t, p, None, None))


def recording(stamps: list[int], statuses: list[dict], pose_ns=None, pose_r=None) -> Recording:
    pose_ns = np.zeros(0, dtype=np.int64) if pose_ns is None else pose_ns
    pose_r = np.zeros(0) if pose_r is None else pose_r
    rec = Recording([reference(s) for s in stamps], statuses, pose_ns * 1e-9, pose_r,
                    pose_ns * 1e-9, np.zeros(pose_ns.size))
    rec.extras.update(reference_ns=np.array(stamps, dtype=np.int64), pose_ns=pose_ns,
                      imu_ns=pose_ns)
    return rec


def test_moves_join_their_controller_and_shift_on_integer_ns_at_wall_clock_times():
    # two references 300 ns apart: float seconds (and microseconds) cannot tell them apart
    first, second = WALL, WALL + 300
    assert round(first * 1e-9 * 1e6) == round(second * 1e-9 * 1e6)
    statuses = [
        {'controller': 'ltv', 'reference_stamp': format_stamp(first)},
        {'controller': 'none', 'reference_stamp': format_stamp(second)},
        {'command_stamp': format_stamp(second), 'start': format_stamp(second + 7_000_001)},
        {'controller': 'lti400', 'reference_stamp': 'garbage'},   # ignored, not fatal
    ]
    moves = cut_moves(recording([first, second], statuses))
    assert [m.controller for m in moves] == ['ltv', 'none']
    assert [m.shift_ns for m in moves] == [0, 7_000_001]
    assert moves[1].start_ns == second + 7_000_001
    assert moves[1].end_ns == second + 7_000_001 + 1_500_000_000


def test_a_move_at_wall_clock_time_is_scored_from_its_exact_samples():
    # 1 kHz blade_pose from the reference's stamp; the residual at the goal is a 2 um sine
    pose_ns = WALL + 1_000_000 * np.arange(1501, dtype=np.int64)
    t = (pose_ns - WALL) * 1e-9
    r = np.where(t < 1.0, START + (GOAL - START) * t, GOAL + 2e-6 * np.sin(40 * t))
    rec = recording([WALL], [{'controller': 'ltv', 'reference_stamp': format_stamp(WALL)}],
                    pose_ns, r)
    cell = score(rec, FrogLegModel()).results[(START, GOAL)]['ltv']
    window = (t >= 1.0 - 1e-9) & (t <= 1.5 + 1e-9)
    assert window.sum() == 501   # every sample of the 0.5 s window, none lost to rounding
    assert cell.rms == float(np.sqrt(np.mean((r[window] - GOAL) ** 2)))
    assert cell.t[0] == 0.0 and cell.t[-1] == 1.5


def test_a_sweep_announced_twice_is_one_sweep_and_a_missing_command_is_said():
    status = {'kind': 'sweep', 'r': '0.400000', 'start': format_stamp(WALL), 'samples': '10'}
    rec = recording([], [status, dict(status)])
    rec.extras['commands'] = {}
    assert sweeps_from_recording(rec, FrogLegModel()) == {}
    assert rec.extras['sweep_problems'] == [
        f'sweep at r = 0.4 m: no command stamped {format_stamp(WALL)} was recorded']


def test_a_sweep_missing_a_few_samples_is_interpolated_and_noted_more_is_left_out():
    from frogleg_ros.estimation.identification import chirp_command, simulated_sweep, SweepSettings
    from frogleg_ros.execution.simulated_robot import PlantParameters
    settings = SweepSettings(duration=8.0, settle=1.5)
    dphi = chirp_command(settings)
    y, _ = simulated_sweep(PlantParameters(), settings)(0.40, dphi)
    n = dphi.size
    phi0 = float(FrogLegModel().half_angle(0.40))
    grid = WALL + 1_000_000 * np.arange(n, dtype=np.int64)
    motors = np.column_stack([phi0 + dphi, -(phi0 + dphi)])
    command = StampedPoints(WALL * 1e-9, Points(np.arange(n) * 1e-3, motors, None, None))
    status = {'kind': 'sweep', 'r': '0.400000', 'start': format_stamp(WALL), 'samples': str(n)}
    for lost, kept in ((2, True), (n // 100, False)):
        keep = np.ones(n, dtype=bool)
        keep[n // 2:n // 2 + lost] = False
        rec = recording([], [status])
        rec.extras.update(imu_ns=grid[keep], commands={WALL: command})
        rec.imu_a = y[keep]
        found = sweeps_from_recording(rec, FrogLegModel())
        assert (0.4 in found) == kept
        assert len(rec.extras['sweep_notes' if kept else 'sweep_problems']) == 1


def _sweep(n_lost: int = 0, shift_ns: int = 0):
    """A chirp sweep at r = 0.40 m (4 s) commanded at WALL, executed shift_ns later, its
    blade_imu samples on the executed grid, n_lost of them missing mid-way."""
    from frogleg_ros.estimation.identification import (chirp_command, simulated_sweep,
                                                       SweepSettings)
    from frogleg_ros.execution.simulated_robot import PlantParameters
    settings = SweepSettings(duration=4.0, settle=1.0)
    dphi = chirp_command(settings)
    y, _ = simulated_sweep(PlantParameters(), settings)(0.40, dphi)
    n = dphi.size
    phi0 = float(FrogLegModel().half_angle(0.40))
    motors = np.column_stack([phi0 + dphi, -(phi0 + dphi)])
    command = StampedPoints(WALL * 1e-9, Points(np.arange(n) * 1e-3, motors, None, None))
    grid = WALL + shift_ns + 1_000_000 * np.arange(n, dtype=np.int64)
    keep = np.ones(n, dtype=bool)
    keep[n // 2:n // 2 + n_lost] = False
    status = {'kind': 'sweep', 'r': '0.400000', 'start': format_stamp(WALL), 'samples': str(n)}
    return command, grid[keep], y[keep], status


def test_a_sweep_is_read_on_the_grid_the_plant_executed_it_on():
    command, imu_ns, imu_a, status = _sweep(shift_ns=7_000_000)
    rec = recording([], [{'command_stamp': 'garbage', 'start': '1.0'},   # skipped, not fatal
                         {'command_stamp': format_stamp(WALL),
                          'start': format_stamp(WALL + 7_000_000)}, status])
    rec.extras.update(imu_ns=imu_ns, commands={WALL: command})
    rec.imu_a = imu_a
    assert set(sweeps_from_recording(rec, FrogLegModel())) == {0.4}
    assert rec.extras['sweep_problems'] == [] and rec.extras['sweep_notes'] == []


def test_every_sweep_is_analysed_or_its_problem_said_in_full():
    command, imu_ns, imu_a, status = _sweep()
    short = StampedPoints(100.0, Points(np.array([0.0]), np.zeros((1, 2)), None, None))
    statuses = [{'kind': 'sweep', 'r': 'x', 'start': format_stamp(WALL), 'samples': '10'},
                {'kind': 'sweep', 'r': '0.300000', 'start': '100.000000000', 'samples': '10'},
                {'kind': 'sweep', 'r': '0.500000', 'start': '200.000000000', 'samples': '10'},
                {'kind': 'sweep', 'r': '0.500000', 'start': '200.000000000', 'samples': '10'},
                status]
    rec = recording([], statuses)
    rec.extras.update(imu_ns=imu_ns, commands={WALL: command, 100 * 10**9: short})
    rec.imu_a = imu_a
    assert set(sweeps_from_recording(rec, FrogLegModel())) == {0.4}
    assert rec.extras['sweep_problems'] == [
        "a sweep status is unreadable (ValueError(\"could not convert string to float: 'x'\"))",
        'sweep at r = 0.3 m: its command has 1 point(s)',
        'sweep at r = 0.5 m: no command stamped 200.000000000 was recorded']
    two = StampedPoints(100.0, Points(np.array([0.0, 0.001]), np.zeros((2, 2)), None, None))
    rec = recording([], [statuses[1]])
    rec.extras.update(imu_ns=imu_ns, commands={100 * 10**9: two})
    sweeps_from_recording(rec, FrogLegModel())
    # two points are enough to read its period (the blade_imu samples are elsewhere)
    assert rec.extras['sweep_problems'] == [
        'sweep at r = 0.3 m: 10 of its 10 blade_imu samples are not in the bag']
