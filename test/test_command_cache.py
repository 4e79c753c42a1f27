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

"""The command cache (frogleg_ros.compensation.command_cache): a move seen before gets the command
it got then, bit for bit; anything that would change the command (the reference's content, the
model, the controller, its settings, the control period) computes it again. ROS-free."""

from __future__ import annotations


import numpy as np
import pytest

from frogleg_ros.compensation.command_cache import CommandCache, reference_key
from frogleg_ros.compensation.controller import CompensatorController
from frogleg_ros.compensation.feedforward import (command_points, compensator_settings,
                                                  identified_model)
from frogleg_ros.core.model import payload_model
from frogleg_ros.core.points import Points
from frogleg_ros.core.robot_description import RobotDescription
from frogleg_ros.planning.reference import plan_goal, reference_points

DT = 0.001
MODEL = identified_model(RobotDescription())
SPEC, SETTINGS = compensator_settings(MODEL, 'ltv', 0.40, 5, 0.02, 'zoh', DT)


def reference(start=0.22, goal=0.58) -> Points:
    (move,) = plan_goal((start, 0.0), (goal, 0.0))
    return reference_points(move, 0.5)


class Counting:
    """How often the controllers made by :func:`controller` for it computed a command."""

    def __init__(self) -> None:
        self.calls = 0


class CountingController(CompensatorController):
    """A CompensatorController that counts its commands."""

    def __init__(self, counter, *args) -> None:
        super().__init__(*args)
        self.counter = counter

    def command(self, reference):
        if self.counter is not None:
            self.counter.calls += 1
        return super().command(reference)


_CONTROLLERS: dict = {}


def controller(counter, model=MODEL, spec=SPEC, settings=SETTINGS, dt=DT, max_points=10_000
               ) -> CompensatorController:
    """The one controller of these parts, as the compensator node keeps it: built again only
    when an object changes (a parameter change builds new ones) or a value does; its commands
    counted by ``counter`` (None: by whichever counted them last)."""
    key = (id(model), id(spec), id(settings), dt, max_points)
    if key not in _CONTROLLERS:
        _CONTROLLERS[key] = (CountingController(counter, model, spec, settings, dt, max_points),
                             (model, spec, settings))   # their ids stay taken
    made = _CONTROLLERS[key][0]
    if counter is not None:
        made.counter = counter
    return made


def test_a_move_seen_before_gets_the_same_command_without_computing_it():
    cache, compute = CommandCache(), Counting()
    first = cache.command(controller(compute), reference())
    # the same move planned again (new arrays, the same content; points carry no stamp)
    again = cache.command(controller(compute), reference())
    assert compute.calls == 1 and (cache.hits, cache.misses) == (1, 1)
    fresh = command_points(MODEL, reference(), SPEC, SETTINGS, DT, 10_000)
    for got, want in zip(again, fresh):
        np.testing.assert_array_equal(got, want)    # bit for bit
    assert all(a is b for a, b in zip(first, again))
    assert not any(a.flags.writeable for a in again)   # nobody can change what is kept


def test_another_move_or_one_changed_bit_is_computed():
    cache, compute = CommandCache(), Counting()
    ref = reference()
    cache.command(controller(compute), ref)
    back = cache.command(controller(compute), reference(0.58, 0.22))
    p = ref.p.copy()
    p[3, 0] = np.nextafter(p[3, 0], np.inf)        # one position one ulp further
    nudged = cache.command(controller(compute), ref._replace(p=p))
    assert compute.calls == 3
    assert back.p[0, 0] != nudged.p[0, 0]


def test_absent_velocities_are_not_zero_velocities():
    ref = reference()
    assert reference_key(ref) != reference_key(ref._replace(v=None))
    zeros = ref._replace(v=np.zeros_like(ref.v), a=None)
    assert reference_key(zeros) != reference_key(ref._replace(v=None, a=None))
    # the shape is part of it: the same numbers as one column or as two are different points
    flat = ref._replace(p=ref.p.reshape(-1, 1))
    assert reference_key(flat) != reference_key(ref)


@pytest.mark.parametrize('change', ['model', 'controller', 'settings', 'dt', 'max_samples'])
def test_a_new_model_controller_or_setting_starts_the_cache_over(change):
    cache, compute = CommandCache(), Counting()
    ref = reference()
    args = dict(model=MODEL, spec=SPEC, settings=SETTINGS, dt=DT, max_samples=10_000)
    parts = [args[k] for k in ('model', 'spec', 'settings', 'dt', 'max_samples')]
    cache.command(controller(compute, *parts), ref)
    if change == 'model':     # a wafer picked: payload_mass set at run time
        args['model'] = payload_model(MODEL, 0.128)
    elif change == 'controller':
        args['spec'] = compensator_settings(MODEL, 'lti', 0.40, 5, 0.02, 'zoh', DT)[0]
    elif change == 'settings':
        args['settings'] = compensator_settings(MODEL, 'ltv', 0.40, 4, 0.02, 'zoh', DT)[1]
    elif change == 'dt':
        args['dt'] = 0.002
        args['settings'] = compensator_settings(MODEL, 'ltv', 0.40, 5, 0.02, 'zoh', 0.002)[1]
    else:
        args['max_samples'] = 9_999
    parts = [args[k] for k in ('model', 'spec', 'settings', 'dt', 'max_samples')]
    got = cache.command(controller(compute, *parts), ref)
    assert compute.calls == 2 and len(cache) == 1
    want = command_points(args['model'], ref, args['spec'], args['settings'], args['dt'],
                          args['max_samples'])
    for a, b in zip(got, want):
        np.testing.assert_array_equal(a, b)


def test_equal_but_new_settings_objects_are_taken_as_a_change():
    # a parameter change builds new objects even when the values come back the same: the cache
    # is keyed on the objects, so it never reuses a command across a reconfiguration
    cache, compute = CommandCache(), Counting()
    ref = reference()
    cache.command(controller(compute), ref)
    spec, settings = compensator_settings(MODEL, 'ltv', 0.40, 5, 0.02, 'zoh', DT)
    assert settings == SETTINGS
    cache.command(controller(compute, MODEL, spec, settings, DT, 10_000), ref)
    assert compute.calls == 2


def test_the_least_recently_used_command_is_dropped_first():
    cache, compute = CommandCache(size=2), Counting()
    a, b, c = reference(0.22, 0.58), reference(0.58, 0.22), reference(0.30, 0.50)
    for ref in (a, b, a, c):        # a used again after b, so b is the oldest when c comes
        cache.command(controller(compute), ref)
    assert compute.calls == 3 and len(cache) == 2
    cache.command(controller(compute), a)
    assert compute.calls == 3
    cache.command(controller(compute), b)
    assert compute.calls == 4


def test_size_zero_computes_every_command():
    cache, compute = CommandCache(size=0), Counting()
    for _ in range(3):
        cache.command(controller(compute), reference())
    assert compute.calls == 3 and len(cache) == 0 and cache.hits == 0


def test_a_refused_reference_is_not_kept():
    cache = CommandCache()
    ref = reference()
    outside = ref._replace(p=ref.p + np.array([0.5, 0.0]))   # beyond r_max

    compute = Counting()
    for _ in range(2):   # refused each time, with the module's own reason
        with pytest.raises(ValueError, match='workspace'):
            cache.command(controller(compute), outside)
    assert len(cache) == 0 and cache.hits == 0


def test_a_negative_size_is_refused_saying_what_to_use():
    with pytest.raises(ValueError, match='use 0 \\(off\\) or more'):
        CommandCache(size=-1)


# ---------------------------------------------------------------------- by the bytes
def serialized(stamp_s: float, start=0.22, goal=0.58, frame='frogleg_base') -> bytes:
    from frogleg_ros.core.messages import REFERENCE_JOINTS, to_time, trajectory_bytes
    (move,) = plan_goal((start, 0.0), (goal, 0.0))
    return trajectory_bytes(to_time(stamp_s), REFERENCE_JOINTS, *reference_points(move, 0.5),
                            frame_id=frame)


def command_for(reference: bytes) -> bytes:
    """The command bytes a compensator writes for it, stamped as it is."""
    from rclpy.serialization import deserialize_message
    from trajectory_msgs.msg import JointTrajectory

    from frogleg_ros.core.messages import (COMMAND_JOINTS, REFERENCE_JOINTS, trajectory_bytes,
                                           trajectory_to_arrays)
    from frogleg_ros.core.wire import read_joint_trajectory
    msg = deserialize_message(reference, JointTrajectory)
    points = command_points(MODEL, trajectory_to_arrays(msg, REFERENCE_JOINTS).points, SPEC,
                            SETTINGS, DT, 10_000)
    assert read_joint_trajectory(reference).header.stamp.sec == msg.header.stamp.sec
    return trajectory_bytes(msg.header.stamp, COMMAND_JOINTS, *points, frame_id='frogleg_base')


def test_a_reference_whose_bytes_differ_only_in_the_stamp_gets_the_command_restamped():
    cache = CommandCache()
    first = serialized(3.0)
    command = command_for(first)
    assert cache.stamped(first, controller(None)) is None
    cache.keep_stamped(first, command, 121)
    later = serialized(17.5)
    got, points = cache.stamped(later, controller(None))
    assert points == 121 and cache.hits == 1
    assert got == command_for(later)     # what computing it again writes, byte for byte
    assert got != command


def kept_once() -> tuple[CommandCache, bytes]:
    """A cache that commanded one reference (stamped 3 s) and answers it stamped 4 s."""
    cache = CommandCache()
    first = serialized(3.0)
    assert cache.stamped(first, controller(None)) is None
    cache.keep_stamped(first, command_for(first), 121)
    assert cache.stamped(serialized(4.0), controller(None)) is not None
    return cache, first


def test_another_frame_move_or_encoding_is_not_taken_from_the_bytes():
    cache, first = kept_once()
    for other in (serialized(4.0, frame='world'), serialized(4.0, goal=0.5),
                  b'\x00\x00\x00\x00' + serialized(4.0)[4:],      # big-endian header
                  first[:10]):                                   # cut short
        assert cache.stamped(other, controller(None)) is None
    # a big-endian reference is never kept (its stamp bytes are not the command's)
    big = b'\x00\x00\x00\x00' + first[4:]
    cache.keep_stamped(big, command_for(first), 121)
    assert cache.stamped(big, controller(None)) is None


def test_the_bytes_are_forgotten_with_a_new_model_and_with_size_zero():
    cache, first = kept_once()
    wafer = payload_model(MODEL, 0.128)
    assert cache.stamped(serialized(5.0), controller(None, wafer)) is None
    assert cache.stamped(serialized(5.0), controller(None)) is None   # gone
    off = CommandCache(size=0)
    assert off.stamped(first, controller(None)) is None
    off.keep_stamped(first, command_for(first), 121)
    assert off.stamped(serialized(5.0), controller(None)) is None


def test_the_bytes_keep_the_last_size_references():
    cache = CommandCache(size=1)
    a, b = serialized(1.0), serialized(2.0, 0.58, 0.22)
    assert cache.stamped(a, controller(None)) is None
    fresh = CommandCache()     # kept only with the objects of a call before: none here
    fresh.keep_stamped(a, command_for(a), 121)
    assert not fresh._stamped
    cache.keep_stamped(a, command_for(a), 121)
    cache.keep_stamped(b, command_for(b), 121)
    assert cache.stamped(serialized(3.0), controller(None)) is None
    assert cache.stamped(serialized(3.0, 0.58, 0.22), controller(None)) is not None
