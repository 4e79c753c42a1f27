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

"""The identification timeline (frogleg_ros.estimation.sweep_timeline): moves and sweeps back to
back, joining at rest, and identified in-process as the main job identifies over the topics."""

from pathlib import Path

import numpy as np
import pytest

from frogleg_ros.core.model import blade_coordinates, FrogLegModel
from frogleg_ros.estimation.identification import (analyse_sweep, chirp_command, summarise,
                                                   SweepSettings)
from frogleg_ros.estimation.sweep_timeline import (MOVE_SETTLE, simulate_timeline, sweep_poses,
                                                   timeline)
from frogleg_ros.execution.simulated_robot import PlantParameters, SimulatedRobot
from frogleg_ros.planning.trajectory import MotionLimits, plan_move, RADIAL_LIMITS

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'frogleg.yaml'
SETTINGS = SweepSettings(duration=2.0, settle=1.0, f_start=3.0, f_stop=15.0)


@pytest.fixture(scope='module')
def model():
    return FrogLegModel.from_params_file(CONFIG)


def test_identification_poses_come_first_and_each_pose_once():
    order = sweep_poses([0.22, 0.4, 0.58], [0.22, 0.24, 0.4, 0.56])
    assert order == [0.22, 0.4, 0.58, 0.24, 0.56]


def test_segments_join_at_rest_where_the_previous_one_left_the_motors(model):
    segs = timeline(model, [0.40, 0.30], SETTINGS, start_r=0.22, theta=0.1, return_to=0.22)
    kinds = [(s.kind, s.r) for s in segs]
    assert kinds == [('move', 0.40), ('sweep', 0.40), ('move', 0.30), ('sweep', 0.30),
                     ('move', 0.22)]
    assert np.allclose(segs[0].motor[0], np.array([0.1, 0.1]) + np.array([1, -1])
                       * float(model.half_angle(0.22)))
    for a, b in zip(segs, segs[1:]):
        np.testing.assert_array_equal(a.motor[-1], b.motor[0])
    for s in segs:
        assert np.allclose(blade_coordinates(s.motor)[1], 0.1)   # theta held
        # at rest at both ends: the last two points equal
        np.testing.assert_array_equal(s.motor[-1], s.motor[-2])
    sweep = segs[1]
    assert sweep.motor.shape[0] == chirp_command(SETTINGS).size
    np.testing.assert_allclose(blade_coordinates(sweep.motor)[0],
                               float(model.half_angle(0.40)) + sweep.dphi)
    # a move ends at its pose after move_settle at rest
    r_end = model.radial_position(blade_coordinates(segs[2].motor[-1])[0])
    assert float(r_end) == pytest.approx(0.30, abs=1e-12)


def test_a_sweep_at_the_start_pose_needs_no_move(model):
    segs = timeline(model, [0.22], SETTINGS, start_r=0.22, return_to=0.22)
    assert [s.kind for s in segs] == ['sweep']


def test_negative_move_settle_is_refused(model):
    with pytest.raises(ValueError, match='move_settle'):
        timeline(model, [0.3], SETTINGS, start_r=0.22, move_settle=-1.0)


def test_the_played_timeline_identifies_the_simulated_robot(model):
    """Two-second sweeps after the moves' rest: K_r, B_r of Table 1 (153, 1.12) within 0.2 %
    and the resonance within 0.1 % (benchmarks/study_sweeps.py has the whole table)."""
    poses = [0.22, 0.40, 0.58]
    segs = timeline(model, poses, SETTINGS, start_r=0.22, return_to=0.22)
    robot = SimulatedRobot(PlantParameters(description=model.description), r=0.22)
    responses = simulate_timeline(robot, segs)
    assert len(responses) == 3
    results = {}
    for seg, y in zip([s for s in segs if s.kind == 'sweep'], responses):
        assert y.shape == seg.dphi.shape and np.all(np.isfinite(y))
        results[seg.r] = analyse_sweep(model, seg.r, seg.dphi, y,
                                       float(model.radial_jacobian(model.half_angle(seg.r))),
                                       SETTINGS)
    ident = summarise(results, poses, poses)
    assert ident.radial_stiffness == pytest.approx(153.0, rel=2e-3)
    assert ident.radial_damping == pytest.approx(1.12, rel=2e-3)
    assert max(abs(r['error_percent']) for r in ident.fig4) < 0.1


def radial_positions(model, segment):
    return np.asarray(model.radial_position(blade_coordinates(segment.motor)[0]))


@pytest.mark.parametrize('limits, move_settle', [
    (RADIAL_LIMITS, None), (MotionLimits(max_velocity=0.1, max_acceleration=1.0,
                                         max_jerk=50.0), 0.3), (RADIAL_LIMITS, 0.0)],
    ids=['defaults', 'slower-0.3s', 'no-rest'])
def test_a_move_keeps_to_its_limits_and_rests_move_settle_at_the_pose(
        model, limits, move_settle):
    """The 180 mm move to the pose is jerk-limited: its top radial speed is the limit's (it is
    long enough to reach it), on the sweep's control period, then at rest for move_settle
    (default MOVE_SETTLE) before the sweep."""
    settings = SweepSettings(duration=2.0, settle=1.0, f_start=3.0, f_stop=15.0, dt=0.002)
    kwargs = {} if move_settle is None else {'move_settle': move_settle}
    move = timeline(model, [0.40], settings, start_r=0.22, limits=limits, **kwargs)[0]
    assert move.kind == 'move' and move.dphi is None
    r = radial_positions(model, move)
    speed = np.diff(r) / settings.dt
    # measured: the top speed within 0.05 % of the limit on a 2 ms grid
    assert np.max(speed) == pytest.approx(limits.max_velocity, rel=0.005)
    assert np.min(speed) > -1e-9
    rest = round((MOVE_SETTLE if move_settle is None else move_settle) / settings.dt)
    duration = plan_move(0.22, 0.40, limits).duration
    # the pose is reached within one period of the planned duration, then held rest periods
    arrived = r.size - rest - 1
    np.testing.assert_allclose(r[arrived:], 0.40, rtol=0, atol=1e-12)
    assert abs(r[arrived - 1] - 0.40) > 1e-9
    assert abs(arrived * settings.dt - duration) <= settings.dt


def test_averaged_sweeps_play_the_chirp_back_to_back_at_theta_zero(model):
    settings = SweepSettings(duration=2.0, settle=1.0, f_start=3.0, f_stop=15.0, averages=2)
    segs = timeline(model, [0.30], settings, start_r=0.30)
    assert [s.kind for s in segs] == ['sweep']
    one = chirp_command(settings)
    np.testing.assert_array_equal(segs[0].dphi, np.concatenate([one, one]))
    phi, theta = blade_coordinates(segs[0].motor)
    np.testing.assert_allclose(phi, float(model.half_angle(0.30)) + segs[0].dphi, atol=1e-15)
    np.testing.assert_array_equal(theta, 0.0)


def test_a_pose_within_a_nanometre_needs_no_move_and_one_a_micrometre_away_does(model):
    near = timeline(model, [0.22 + 5e-10], SETTINGS, start_r=0.22, return_to=0.22 + 4e-10)
    assert [s.kind for s in near] == ['sweep']
    far = timeline(model, [0.22 + 1e-6], SETTINGS, start_r=0.22, return_to=0.22)
    assert [s.kind for s in far] == ['move', 'sweep', 'move']
