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

"""Table 2 from a recording (the bag report's scoring), on synthetic recordings whose answer
is known exactly: a blade that follows the reference and then rings by a residual we chose.

The figure of merit is the paper's (Section 4.3): the RMS of r - r_goal over the 0.5 s after
the reference reaches the goal (its second-to-last point, doc/interfaces.md), from when the
plant executed the move (the reference stamp plus the plant's shift of a late command).
"""

import numpy as np
import pytest

from frogleg_ros.analysis.bag_report import ReportError, score
from frogleg_ros.analysis.recording import cut_moves, Recording
from frogleg_ros.analysis.scoring import (_reduction_cell, ExperimentResult, MoveResult,
                                          residual_rms)
from frogleg_ros.compensation.feedforward import ControllerSpec, FeedforwardController
from frogleg_ros.core.interpolation import interpolate
from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.core.points import Points, StampedPoints

DT = 0.001          # the recorded sample period [s]
MOTION = 1.0        # the reference reaches the goal 1 s after its start
SETTLE = 0.5        # then rests for the settle tail (the Table 2 window)


@pytest.fixture(scope='module')
def model() -> FrogLegModel:
    return FrogLegModel()


def reference(start: float, r0: float, r1: float, theta: float = 0.0) -> StampedPoints:
    """A rest-to-rest r move: quintic from r0 to r1 in MOTION s, then SETTLE s at rest."""
    t = np.array([0.0, MOTION, MOTION + SETTLE])
    p = np.array([[r0, theta], [r1, theta], [r1, theta]])
    return StampedPoints(start, Points(t, p, np.zeros_like(p), np.zeros_like(p)))


def status(ref: StampedPoints, controller: str) -> dict:
    """The compensator's OK status for the command of ``ref``."""
    return {'controller': controller, 'reference_stamp': f'{ref.start:.9f}', '_name': 'c'}


def plant_status(ref: StampedPoints, shift: float) -> dict:
    """The plant's status for a command executed ``shift`` s after its stamp."""
    return {'command_stamp': f'{ref.start:.9f}', 'start': f'{ref.start + shift:.9f}',
            'shift': f'{shift:.9f}', '_name': 'p'}


def blade(refs, residuals, shifts=None, until=None):
    """Sampled blade radius: each reference, executed ``shift`` later, plus ``residual(tau)``
    (tau: time since the move reached the goal, the residual vanishes before it)."""
    shifts = shifts or [0.0] * len(refs)
    end = until or max(r.start + s + r.points.t[-1] for r, s in zip(refs, shifts)) + 0.1
    # samples every DT from 1 s before the first move, on its grid (stamps in whole periods)
    t = refs[0].start - 1.0 + np.arange(int(np.floor((end - refs[0].start + 1.0) / DT))) * DT
    r = np.full_like(t, refs[0].points.p[0, 0])
    for ref, res, shift in zip(refs, residuals, shifts):
        begin = ref.start + shift
        sel = t >= begin - 1e-9
        tau = t[sel] - begin
        pts = ref.points
        inside = np.clip(tau, 0.0, pts.t[-1])
        r[sel] = interpolate(pts.t, pts.p[:, 0], pts.v[:, 0], pts.a[:, 0], t_query=inside)[0]
        after = tau - pts.t[-2]
        r[sel] += np.where(after >= -1e-9, res(np.maximum(after, 0.0)), 0.0)
    return t, r


def recording(refs, statuses, residuals, shifts=None) -> Recording:
    t, r = blade(refs, residuals, shifts)
    return Recording(list(refs), list(statuses), t, r, t.copy(), np.zeros_like(t))


def window_rms(residual, window: float = SETTLE) -> float:
    """The RMS the report must give: the residual at the samples of [0, window], both ends."""
    tau = np.arange(0, int(round(window / DT)) + 1) * DT
    return float(np.sqrt(np.mean(residual(tau) ** 2)))


def ringing(amplitude: float, hz: float = 7.5, tau: float = 0.15):
    """A decaying ring at the arm's radial resonance (7-8 Hz, Fig. 4)."""
    return lambda x: amplitude * np.exp(-x / tau) * np.cos(2 * np.pi * hz * x)


def test_a_known_residual_is_scored_as_its_rms_over_the_half_second_window(model):
    ref = reference(2.0, 0.22, 0.58)
    res = ringing(300e-6)
    result = score(recording([ref], [status(ref, 'none')], [res]), model)
    cell = result.results[(0.22, 0.58)]['none']
    # the samples are those of the window itself, so the RMS is exact to rounding (measured
    # difference 1e-19 m)
    assert cell.rms == pytest.approx(window_rms(res), rel=1e-9, abs=1e-15)
    assert cell.peak == pytest.approx(300e-6, rel=1e-9)
    assert cell.motion_end == pytest.approx(MOTION, abs=1e-12)


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_the_peak_is_the_largest_excursion_from_the_goal_either_side(model, sign):
    # a move whose residual is below the goal throughout (sign -1): the peak is still its
    # largest distance from the goal, 200 um, not the excursion nearest above it
    ref = reference(2.0, 0.22, 0.58)

    def res(x):
        return sign * 200e-6 * np.exp(-x / 0.1)

    cell = score(recording([ref], [status(ref, 'none')], [res]), model).results[
        (0.22, 0.58)]['none']
    assert cell.peak == pytest.approx(200e-6, rel=1e-9)
    rms, peak = residual_rms(np.arange(0, 600) * DT, 0.58 + res(np.arange(0, 600) * DT),
                             0.58, 0.0, SETTLE)
    assert peak == pytest.approx(200e-6, rel=1e-9) and rms == pytest.approx(
        window_rms(res), rel=1e-9)


def test_the_window_starts_when_the_reference_reaches_the_goal_not_later(model):
    """A residual only in the first 0.1 s of the window: a window starting late misses it."""
    ref = reference(2.0, 0.22, 0.40)

    def res(x):
        return np.where(x < 0.1 - 1e-9, 10e-6, 0.0)

    cell = score(recording([ref], [status(ref, 'ltv')], [res]), model).results[
        (0.22, 0.40)]['ltv']
    # 100 of the window's 501 samples carry 10 um: sqrt(100/501) * 10 um = 4.468 um
    assert cell.rms == pytest.approx(10e-6 * np.sqrt(100 / 501), rel=1e-9)


def test_the_window_ends_half_a_second_after_the_goal_is_reached(model):
    """A residual that starts 0.5 s after the goal: only the window's last sample sees it."""
    ref = reference(2.0, 0.22, 0.40)

    def res(x):
        return np.where(x > 0.5 - 1e-9, 10e-6, 0.0)

    t, r = blade([ref], [res], until=2.0 + MOTION + SETTLE + 0.3)
    rec = Recording([ref], [status(ref, 'ltv')], t, r, t.copy(), np.zeros_like(t))
    cell = score(rec, model).results[(0.22, 0.40)]['ltv']
    assert cell.rms == pytest.approx(10e-6 * np.sqrt(1 / 501), rel=1e-9)


def test_a_command_the_plant_shifted_is_scored_from_when_it_was_executed(model):
    """The plant executed the late command 0.3 s after its stamp (doc/interfaces.md): the blade
    moves 0.3 s late, and the window must follow it."""
    ref = reference(2.0, 0.58, 0.22)
    res = ringing(50e-6)
    shift = 0.3
    rec = recording([ref], [status(ref, 'ltv'), plant_status(ref, shift)], [res], [shift])
    (mv,) = cut_moves(rec)
    assert mv.shift == pytest.approx(shift, abs=1e-12)
    assert mv.start == pytest.approx(2.0 + shift, abs=1e-12)
    cell = score(rec, model).results[(0.58, 0.22)]['ltv']
    assert cell.rms == pytest.approx(window_rms(res), rel=1e-9)
    # scored from the stamp instead, the window would hold the last 0.3 s of the motion, where
    # the blade is still up to ~40 mm from the goal: far more than 50 um
    unshifted = dict(plant_status(ref, shift), shift='0.0', start=f'{ref.start:.9f}')
    wrong = score(recording([ref], [status(ref, 'ltv'), unshifted], [res], [shift]), model)
    assert wrong.results[(0.58, 0.22)]['ltv'].rms > 1e-3


def test_a_recorded_move_carries_its_settle_time_and_the_delay_its_controller_adds(model):
    """20 um for the first 0.1 s after the goal, then none: settled 0.1 s after the reference
    arrives; the ZV shaper adds its own duration at the goal pose, LTV FBS nothing."""
    a = reference(2.0, 0.22, 0.40)
    back = reference(5.0, 0.40, 0.22)     # no controller's status: not scored
    c = reference(8.0, 0.22, 0.40)

    def res(x):
        return np.where(x < 0.1 - 1e-9, 20e-6, 0.0)

    result = score(recording([a, back, c], [status(a, 'zv'), status(c, 'ltv')],
                             [res, res, res]), model)
    zv, ltv = result.results[(0.22, 0.40)]['zv'], result.results[(0.22, 0.40)]['ltv']
    assert zv.settle == pytest.approx(0.1, abs=1e-9)
    assert ltv.settle == pytest.approx(0.1, abs=1e-9)
    assert zv.delay == FeedforwardController(model, 'zv').delay(0.40) > 0.05
    assert ltv.delay == 0.0


def test_the_settle_time_counts_the_samples_after_the_reference_reaches_the_goal(model):
    """Outside the band only at the instant the reference arrives: settled at once."""
    ref = reference(2.0, 0.22, 0.40)

    def res(x):
        return np.where(x < 1e-9, 20e-6, 0.0)

    cell = score(recording([ref], [status(ref, 'ltv')], [res]), model).results[
        (0.22, 0.40)]['ltv']
    assert cell.settle == 0.0


def test_moves_are_matched_to_the_controller_that_compensated_them(model):
    a = reference(2.0, 0.22, 0.58)
    b = reference(5.0, 0.58, 0.22)
    c = reference(8.0, 0.22, 0.58)
    d = reference(11.0, 0.58, 0.22)
    rec = recording([a, b, c, d], [status(a, 'ltv'), status(b, 'ltv'), status(c, 'none'),
                                   status(d, 'none')],
                    [ringing(1e-6), ringing(2e-6), ringing(300e-6), ringing(400e-6)])
    result = score(rec, model)
    assert [s.key for s in result.controllers] == ['ltv', 'none']
    assert result.moves == [(0.22, 0.58), (0.58, 0.22)]
    for move, key, amp in (((0.22, 0.58), 'ltv', 1e-6), ((0.58, 0.22), 'ltv', 2e-6),
                           ((0.22, 0.58), 'none', 300e-6), ((0.58, 0.22), 'none', 400e-6)):
        expected = window_rms(ringing(amp))
        assert result.results[move][key].rms == pytest.approx(expected, rel=1e-9)
    # the LTV reduction against no compensation, from the two averages
    avg = result.averages_um()
    assert result.reductions()['none'] == pytest.approx(
        100 * (1 - avg['ltv'] / avg['none']), rel=1e-12)


def test_the_first_run_of_a_move_under_a_controller_is_the_one_reported(model):
    a = reference(2.0, 0.22, 0.58)
    b = reference(5.0, 0.58, 0.22)
    c = reference(8.0, 0.22, 0.58)
    rec = recording([a, b, c], [status(a, 'ltv'), status(b, 'ltv'), status(c, 'ltv')],
                    [ringing(1e-6), ringing(2e-6), ringing(9e-6)])
    result = score(rec, model, moves=[(0.22, 0.58)])
    assert result.moves == [(0.22, 0.58)]
    assert result.results[(0.22, 0.58)]['ltv'].rms == pytest.approx(
        window_rms(ringing(1e-6)), rel=1e-9)


def test_theta_moves_and_moves_without_a_controller_are_not_scored(model):
    turn = reference(2.0, 0.22, 0.22, theta=0.0)
    turn.points.p[1:, 1] = 0.5                                  # a theta move at r = 220 mm
    unknown = reference(5.0, 0.22, 0.40)                 # its controller was not recorded
    known = reference(8.0, 0.40, 0.58)
    rec = recording([turn, unknown, known], [status(turn, 'ltv'), status(known, 'ltv')],
                    [ringing(0.0)] * 3)
    result = score(rec, model)
    assert result.moves == [(0.40, 0.58)]


def test_a_move_whose_window_was_not_recorded_to_its_end_is_left_out(model):
    a = reference(2.0, 0.22, 0.58)
    b = reference(5.0, 0.58, 0.22)
    # the blade_pose stream stops 0.1 s before b's window ends
    t, r = blade([a, b], [ringing(1e-6), ringing(1e-6)], until=5.0 + MOTION + SETTLE - 0.1)
    rec = Recording([a, b], [status(a, 'ltv'), status(b, 'ltv')], t, r, t.copy(),
                    np.zeros_like(t))
    assert score(rec, model).moves == [(0.22, 0.58)]


def test_a_move_missing_under_one_controller_is_left_out_of_the_table(model):
    a = reference(2.0, 0.22, 0.58)
    b = reference(5.0, 0.58, 0.22)
    c = reference(8.0, 0.22, 0.58)
    rec = recording([a, b, c], [status(a, 'ltv'), status(b, 'ltv'), status(c, 'none')],
                    [ringing(1e-6)] * 3)
    result = score(rec, model)
    assert result.moves == [(0.22, 0.58)]
    assert set(result.results[(0.22, 0.58)]) == {'ltv', 'none'}


def test_a_recording_without_blade_pose_is_refused_with_what_to_record(model):
    ref = reference(2.0, 0.22, 0.58)
    rec = Recording([ref], [status(ref, 'ltv')], np.array([]), np.array([]), np.array([]),
                    np.array([]))
    with pytest.raises(ReportError, match='blade_pose'):
        score(rec, model)


def test_a_recording_without_diagnostics_is_refused_with_what_to_record(model):
    ref = reference(2.0, 0.22, 0.58)
    rec = recording([ref], [], [ringing(1e-6)])
    with pytest.raises(ReportError, match='/diagnostics'):
        score(rec, model)


def test_a_recording_without_references_is_refused(model):
    t = np.arange(0, 1, DT)
    rec = Recording([], [], t, np.full_like(t, 0.3), t, np.zeros_like(t))
    with pytest.raises(ReportError, match='reference'):
        score(rec, model)


def test_malformed_status_values_are_ignored_not_fatal(model):
    ref = reference(2.0, 0.22, 0.58)
    bad = {'controller': 'ltv', 'reference_stamp': 'not a number'}
    bad_shift = {'command_stamp': f'{ref.start:.9f}', 'shift': 'soon'}
    rec = recording([ref], [bad, bad_shift, status(ref, 'ltv')], [ringing(3e-6)])
    (mv,) = cut_moves(rec)
    assert (mv.controller, mv.shift) == ('ltv', 0.0)


def test_fig5_curves_are_the_tracking_error_and_the_accelerometer_of_the_move(model):
    ref = reference(2.0, 0.22, 0.58)
    res = ringing(30e-6)
    t, r = blade([ref], [res])
    accel = np.sin(t)                       # any known signal: it is resampled unchanged
    rec = Recording([ref], [status(ref, 'ltv')], t, r, t.copy(), accel)
    cell = score(rec, model).results[(0.22, 0.58)]['ltv']
    np.testing.assert_allclose(cell.t, np.arange(0, int(round((MOTION + SETTLE) / DT)) + 1)
                               * DT, atol=1e-9)
    expected = np.where(cell.t >= MOTION - 1e-9, res(np.maximum(cell.t - MOTION, 0)), 0.0)
    # r - r_ref: exactly the residual we added (measured 5e-17 m)
    np.testing.assert_allclose(cell.error, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cell.accel, np.sin(cell.t + 2.0), atol=1e-12)


# ---------------------------------------------------------------------- what each cell holds
STAMP = 2.250000123     # a reference stamp with nanoseconds, as the plant's clock gives them


def test_a_cell_names_its_move_and_controller_and_the_table_its_model(model):
    ref = reference(STAMP, 0.22, 0.58)
    result = score(recording([ref], [status(ref, 'lti400')], [ringing(5e-6)]), model,
                   window=0.3)
    assert result.model is model and result.plant == 'recorded'
    assert [s.key for s in result.controllers] == ['lti400']
    cell = result.results[(0.22, 0.58)]['lti400']
    spec = ControllerSpec('lti', 0.4)
    assert (cell.start, cell.goal) == (0.22, 0.58)
    assert (cell.controller, cell.label) == ('lti400', spec.label)
    # a 0.3 s window: the RMS over its 301 samples
    assert cell.window == 0.3
    assert cell.rms == pytest.approx(window_rms(ringing(5e-6), 0.3), rel=1e-9)


def test_radii_are_matched_to_a_tenth_of_a_millimetre(model):
    """References planned from measured positions carry radii a few um off the nominal."""
    a = reference(STAMP, 0.22004, 0.57996)
    b = reference(STAMP + 3, 0.57996, 0.22004)
    rec = recording([a, b], [status(a, 'ltv'), status(b, 'ltv')], [ringing(1e-6)] * 2)
    assert score(rec, model).moves == [(0.22, 0.58), (0.58, 0.22)]
    # the moves asked for are rounded the same way
    assert score(rec, model, moves=[(0.58004, 0.22)]).moves == [(0.58, 0.22)]


def test_moves_not_recorded_fall_back_to_those_that_were(model):
    a = reference(STAMP, 0.22, 0.58)
    rec = recording([a], [status(a, 'ltv')], [ringing(1e-6)])
    assert score(rec, model, moves=[(0.30, 0.50)]).moves == [(0.22, 0.58)]


def test_only_the_controllers_asked_for_are_reported(model):
    a = reference(STAMP, 0.22, 0.58)
    b = reference(STAMP + 3, 0.22, 0.58)
    rec = recording([a, b], [status(a, 'ltv'), status(b, 'none')], [ringing(1e-6)] * 2)
    result = score(rec, model, controllers=['none'])
    assert [s.key for s in result.controllers] == ['none']
    assert set(result.results[(0.22, 0.58)]) == {'none'}


def test_a_repeated_move_does_not_stop_the_moves_after_it(model):
    refs = [reference(STAMP + 3 * i, r0, r1) for i, (r0, r1) in
            enumerate([(0.22, 0.58), (0.58, 0.22), (0.22, 0.58), (0.58, 0.40)])]
    rec = recording(refs, [status(r, 'ltv') for r in refs], [ringing(1e-6)] * 4)
    assert score(rec, model).moves == [(0.22, 0.58), (0.58, 0.22), (0.58, 0.40)]


def test_no_move_common_to_every_controller_is_refused_saying_so(model):
    a = reference(STAMP, 0.22, 0.58)
    b = reference(STAMP + 3, 0.58, 0.22)
    rec = recording([a, b], [status(a, 'ltv'), status(b, 'none')], [ringing(1e-6)] * 2)
    with pytest.raises(ReportError, match='^no move was recorded under every controller$'):
        score(rec, model)


def test_the_refusals_say_exactly_what_to_record(model):
    ref = reference(STAMP, 0.22, 0.58)
    empty = Recording([ref], [status(ref, 'ltv')], np.array([]), np.array([]), np.array([]),
                      np.array([]))
    with pytest.raises(ReportError) as no_pose:
        score(empty, model)
    assert str(no_pose.value) == ("the recording has no blade_pose messages: record the "
                                  "plant's blade_pose topic")
    with pytest.raises(ReportError) as no_status:
        score(recording([ref], [], [ringing(1e-6)]), model)
    assert str(no_status.value) == ('no compensated radial move with its controller was '
                                    'recorded: record reference, blade_pose and /diagnostics')


def test_statuses_with_only_some_of_the_keys_are_skipped(model):
    ref = reference(STAMP, 0.22, 0.58)
    partial = [{'controller': 'none'}, {'reference_stamp': f'{ref.start:.9f}'},
               {'command_stamp': f'{ref.start:.9f}'}, {'shift': '0.5'}]
    (mv,) = cut_moves(recording([ref], partial + [status(ref, 'ltv')], [ringing(1e-6)]))
    assert (mv.controller, mv.shift) == ('ltv', 0.0)


def test_stamps_are_joined_exactly_in_integer_nanoseconds(model):
    # issue 9: every join on integer ns; a stamp 198 ns off is another message's (the old
    # microsecond match would have taken it), the exact one is this move's
    ref = reference(STAMP, 0.22, 0.58)
    (mv,) = cut_moves(recording([ref], [status(ref, 'ltv'), plant_status(ref, 0.2)],
                                [ringing(1e-6)], [0.2]))
    assert (mv.controller, mv.shift) == ('ltv', pytest.approx(0.2, abs=1e-12))
    shifted = dict(plant_status(ref, 0.2), command_stamp='2.250000456')
    (mv,) = cut_moves(recording([ref], [dict(status(ref, 'ltv'),
                                             reference_stamp='2.250000321'), shifted],
                                [ringing(1e-6)], [0.2]))
    assert (mv.controller, mv.shift) == (None, 0.0)


def test_a_move_with_no_blade_samples_at_all_is_left_out(model):
    a = reference(STAMP, 0.22, 0.58)
    b = reference(STAMP + 5, 0.58, 0.22)
    # blade_pose stops before b starts
    t, r = blade([a], [ringing(1e-6)], until=STAMP + MOTION + SETTLE + 0.5)
    rec = Recording([a, b], [status(a, 'ltv'), status(b, 'ltv')], t, r, t.copy(),
                    np.zeros_like(t))
    assert score(rec, model).moves == [(0.22, 0.58)]


def test_without_the_accelerometer_the_fig5_curve_is_zero_and_table_2_unchanged(model):
    ref = reference(STAMP, 0.22, 0.58)
    t, r = blade([ref], [ringing(20e-6)])
    rec = Recording([ref], [status(ref, 'ltv')], t, r, np.array([]), np.array([]))
    cell = score(rec, model).results[(0.22, 0.58)]['ltv']
    assert not cell.accel.any() and cell.accel.shape == cell.t.shape
    assert cell.rms == pytest.approx(window_rms(ringing(20e-6)), rel=1e-9)


@pytest.mark.parametrize('kind', ['p', 'pva'])
def test_the_tracking_error_follows_the_reference_as_its_points_are_interpolated(model, kind):
    """A reference through a point mid-move, moving there (v, a of r nonzero, of theta zero);
    positions only: linear interpolation, as joint_trajectory_controller does."""
    t = np.array([0.0, 0.5, MOTION, MOTION + SETTLE])
    p = np.array([[0.22, 0.0], [0.40, 0.0], [0.58, 0.0], [0.58, 0.0]])
    v = np.array([[0.0, 0.0], [0.6, 0.0], [0.0, 0.0], [0.0, 0.0]])
    a = np.array([[0.0, 0.0], [-1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    ref = (StampedPoints(STAMP, Points(t, p, v, a)) if kind == 'pva'
           else StampedPoints(STAMP, Points(t, p, None, None)))
    times = np.round(np.arange(0.0, STAMP + 2.0, DT), 9)
    tau = times - STAMP
    sel = tau >= -1e-9
    r = np.full_like(times, 0.22)
    pts = ref.points
    r[sel] = interpolate(pts.t, pts.p[:, 0], None if pts.v is None else pts.v[:, 0],
                         None if pts.a is None else pts.a[:, 0],
                         t_query=np.clip(tau[sel], 0, pts.t[-1]))[0]
    r[sel] += 1e-6 * np.sin(2 * np.pi * 7.5 * tau[sel])     # a known tracking error
    rec = Recording([ref], [status(ref, 'ltv')], times, r, times.copy(), np.zeros_like(times))
    cell = score(rec, model).results[(0.22, 0.58)]['ltv']
    # the error is the 1 um ring we added, to rounding (measured 1e-16 m)
    np.testing.assert_allclose(cell.error, 1e-6 * np.sin(2 * np.pi * 7.5 * cell.t), rtol=0,
                               atol=1e-12)


def test_asking_for_controllers_none_of_which_was_recorded_is_refused_with_the_recorded_ones(
        model):
    a = reference(STAMP, 0.22, 0.58)
    rec = recording([a], [status(a, 'ltv')], [ringing(1e-6)])
    with pytest.raises(ReportError) as refusal:
        score(rec, model, controllers=['lti220', 'none'])
    assert str(refusal.value) == ("none of the controllers ['lti220', 'none'] was recorded "
                                  "(recorded: ['ltv']); name recorded ones or leave "
                                  "controllers out")


# ---------------------------------------------------------------------- Table 2 from its cells
def cell(move, key, rms_um, settle=None, delay=0.0, peak_um=None) -> MoveResult:
    """A scored move whose numbers are given (um, s)."""
    spec = ControllerSpec.parse(key)
    peak = 3.0 * rms_um if peak_um is None else peak_um
    return MoveResult(move[0], move[1], spec.key, spec.label, rms_um * 1e-6, peak * 1e-6,
                      np.zeros(2), np.zeros(2), np.zeros(2), motion_end=1.0, settle=settle,
                      delay=delay)


TABLE_MOVES = [(0.22, 0.58), (0.58, 0.40)]
# (rms um, settle s, delay s) per move: LTV settles, the ZV shaper settles later and adds
# delay, the uncompensated 580 -> 400 mm move does not settle within its record (the means,
# 0.6 s and 65.45 ms, print as 600 and 65 ms, where a factor of 1.001 would round them up)
CELLS = {'ltv': [(0.3, 0.55, 0.0), (0.5, 0.65, 0.0)],
         'zv': [(0.6, 0.25, 0.0654), (1.0, 0.35, 0.0655)],
         'none': [(200.0, 0.40, 0.0), (400.0, None, 0.0)]}


def table(keys, model, cells=CELLS) -> ExperimentResult:
    results = {m: {k: cell(m, k, *cells[k][i]) for k in keys}
               for i, m in enumerate(TABLE_MOVES)}
    return ExperimentResult(list(TABLE_MOVES), [ControllerSpec.parse(k) for k in keys],
                            results, model, 'default')


def test_table_2_averages_each_controller_over_the_moves_and_compares_ltv_to_the_others(model):
    result = table(['ltv', 'zv', 'none'], model)
    assert result.rms_um((0.58, 0.40), 'zv') == pytest.approx(1.0, rel=1e-12)
    assert result.averages_um() == pytest.approx({'ltv': 0.4, 'zv': 0.8, 'none': 300.0},
                                                 rel=1e-12)
    # LTV's reduction: 1 - 0.4 / 0.8 and 1 - 0.4 / 300, never against itself
    assert result.reductions() == pytest.approx({'zv': 50.0, 'none': 100.0 * (1 - 0.4 / 300)},
                                                rel=1e-12)
    assert result.reductions('zv') == pytest.approx({'ltv': -100.0, 'none': 100.0 * (
        1 - 0.8 / 300)}, rel=1e-12)
    assert result.reductions('lti400') == {}
    assert result.delays_s() == pytest.approx({'ltv': 0.0, 'zv': 0.06545, 'none': 0.0},
                                              rel=1e-12)
    # a controller that did not settle on every move has no mean settle time
    settle = result.mean_settle_s()
    assert settle.pop('none') is None
    assert settle == pytest.approx({'ltv': 0.60, 'zv': 0.30}, rel=1e-12)
    assert result.settle_s((0.22, 0.58), 'none') == 0.40


def test_a_baseline_that_left_no_error_has_no_reduction_rather_than_a_division_by_zero(model):
    cells = {'ltv': CELLS['ltv'], 'none': [(0.0, 0.0, 0.0)] * 2,
             'zv': [(0.8, 0.1, 0.0), (0.8, 0.1, 0.0)]}
    result = table(['ltv', 'zv', 'none'], model, cells)
    # a baseline under 1 um still counts: 1 - 0.4 / 0.8
    assert result.reductions() == pytest.approx({'zv': 50.0}, rel=1e-12)


def test_table_2_as_text_names_each_move_and_gives_each_cell_in_its_unit(model):
    text = table(['ltv', 'zv', 'none'], model).table()

    def row(name, *cells):
        # a 22-character name column, then one column per controller two wider than its
        # longest label ('uncompensated': 15)
        return f'{name:<22}' + ''.join(f'{c:>15}' for c in cells)

    assert text.split('\n') == [
        'Table 2: RMS vibration-induced radial error at the goal, first 0.5 s after the '
        'reference arrives [um] (default plant)',
        row('move [mm]', 'LTV FBS', 'ZV shaper', 'uncompensated'),
        row('extension 220-580', '0.30', '0.60', '200.00'),
        row('retraction 580-400', '0.50', '1.00', '400.00'),
        row('average', '0.40', '0.80', '300.00'),
        row('settle to 10 um [ms]', '600', '300', 'not settled'),
        row('added delay [ms]', '0', '65', '0'),
        row('vs uncompensated [%]', '99.9', '99.7', '')]


def test_table_2_gives_each_controllers_reduction_against_the_best_lti_and_none(model):
    cells = {'ltv': CELLS['ltv'], 'zv': CELLS['zv'], 'none': CELLS['none'],
             # averages 8 and 4 um: lti400 is the best LTI, lti220 half as good
             'lti220': [(6.0, 0.3, 0.0), (10.0, 0.3, 0.0)],
             'lti400': [(3.0, 0.3, 0.0), (5.0, 0.3, 0.0)]}
    result = table(['ltv', 'zv', 'lti220', 'lti400', 'none'], model, cells)
    assert result.best_lti() == 'lti400'
    assert result.reductions_against('lti400') == pytest.approx(
        {'ltv': 90.0, 'zv': 80.0, 'lti220': -100.0, 'none': 100.0 * (1 - 300 / 4)},
        rel=1e-12)
    assert result.reductions_against('ltv_coriolis') == {}
    lines = result.table().split('\n')
    w = len('LTI FBS (220 mm)') + 2

    def row(name, *values):
        return f'{name:<22}' + ''.join(f'{v:>{w}}' for v in values)

    # worse than the baseline reads as a factor, never as a negative reduction; the
    # baseline's own cell is empty
    assert lines[-2:] == [
        row('vs best LTI [%]', '90.0', '80.0', '2.00x worse', '', '75.0x worse'),
        row('vs uncompensated [%]', '99.9', '99.7', '97.3', '98.7', '')]


@pytest.mark.parametrize('reduction, average, baseline, text', [
    (None, 1.0, 1.0, ''),            # the baseline's own cell
    (0.0, 4.0, 4.0, '0.0'),          # as good as the baseline: no reduction, not worse
    (0.5, 3.98, 4.0, '0.5'),
    (-100.0, 8.0, 4.0, '2.00x worse'),
    (-900.0, 40.0, 4.0, '10.0x worse'),  # from 10x on, one decimal
    (-950.0, 42.0, 4.0, '10.5x worse')])
def test_a_reduction_cell_is_a_percentage_or_how_many_times_worse(
        reduction, average, baseline, text):
    assert _reduction_cell(reduction, average, baseline) == text


def test_a_baseline_without_error_gives_no_reductions_and_one_under_1um_does(model):
    cells = {'ltv': [(0.25, 0.1, 0.0)] * 2, 'zv': [(0.5, 0.1, 0.0)] * 2,
             'none': [(0.0, 0.0, 0.0)] * 2}
    result = table(['ltv', 'zv', 'none'], model, cells)
    assert result.reductions_against('none') == {}
    assert result.reductions_against('zv') == pytest.approx({'ltv': 50.0, 'none': 100.0},
                                                            rel=1e-12)


def test_table_2_columns_are_at_least_12_characters_and_without_baselines_no_reduction(
        model):
    lines = table(['zv', 'none'], model).table().split('\n')
    assert [len(line) for line in lines[1:]] == [22 + 2 * 15] * 7
    assert not any(line.startswith('vs best LTI') for line in lines)
    short = table(['ltv', 'zv'], model).table().split('\n')
    assert short[1] == f'{"move [mm]":<22}' + f'{"LTV FBS":>12}{"ZV shaper":>12}'
    assert short[-1].startswith('added delay [ms]')
    assert not any(line.startswith('vs ') for line in short)


def test_table_2_as_json_carries_every_cell_the_averages_and_the_papers_figures(model):
    out = table(['ltv', 'none'], model).as_dict()

    def near(value):
        # um from m: a product, so equal to rounding (a factor 1.000001 is not)
        return pytest.approx(value, rel=1e-12)

    assert out == {
        'plant': 'default',
        'model': {'radial_stiffness': model.radial_stiffness,
                  'radial_damping': model.radial_damping},
        'controllers': {'ltv': 'LTV FBS', 'none': 'uncompensated'},
        'moves': [{'start_m': 0.22, 'goal_m': 0.58,
                   'rms_um': {'ltv': near(0.3), 'none': near(200.0)},
                   'peak_um': {'ltv': near(0.9), 'none': near(600.0)},
                   'settle_s': {'ltv': 0.55, 'none': 0.40},
                   'delay_s': {'ltv': 0.0, 'none': 0.0}},
                  {'start_m': 0.58, 'goal_m': 0.40,
                   'rms_um': {'ltv': near(0.5), 'none': near(400.0)},
                   'peak_um': {'ltv': near(1.5), 'none': near(1200.0)},
                   'settle_s': {'ltv': 0.65, 'none': None},
                   'delay_s': {'ltv': 0.0, 'none': 0.0}}],
        'average_rms_um': near({'ltv': 0.4, 'none': 300.0}),
        'delay_s': {'ltv': 0.0, 'none': 0.0},
        'average_settle_s': {'ltv': near(0.60), 'none': None},
        'ltv_reduction_percent': near({'none': 100.0 * (1 - 0.4 / 300)}),
        'paper_average_rms_um': {'ltv': 36.2, 'none': 549.9}}


def test_a_cells_summary_is_in_micrometres_milliseconds_and_seconds():
    result = cell((0.30, 0.50), 'zv', 2.5, settle=0.3, delay=0.07, peak_um=6.0)
    result.compute_time = 0.0042
    summary = result.summary()
    assert summary.pop('controller') == 'zv'
    assert summary == pytest.approx({
        'start_m': 0.30, 'goal_m': 0.50, 'rms_um': 2.5, 'peak_um': 6.0, 'motion_end_s': 1.0,
        'compute_ms': 4.2, 'settle_s': 0.3, 'delay_s': 0.07}, rel=1e-12)


def test_the_residual_is_scored_over_the_half_second_after_the_goal_both_ends_included():
    # r - r_goal: 9 um before the reference arrives at 1 s, then +-2 um through 1.5 s (the
    # samples at 1.0 and 1.5 s included), then 50 um after the window
    t = np.round(np.arange(0.0, 2.0, DT), 9)
    resid = np.where(t < 1.0, 9e-6, np.where(np.arange(t.size) % 2, 2e-6, -2e-6))
    resid[t > 1.5 + 1e-12] = 50e-6
    rms, peak = residual_rms(t, 0.40 + resid, 0.40, 1.0)
    assert rms == pytest.approx(2e-6, rel=1e-9) and peak == pytest.approx(2e-6, rel=1e-9)
    rms, peak = residual_rms(t, 0.40 + resid, 0.40, 1.0, window=0.6)
    assert peak == pytest.approx(50e-6, rel=1e-9)
