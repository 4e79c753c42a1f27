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

"""CPU cost of one realtime plant sample, idle and while a move executes, by section.

Run from the repository root with ``python -m benchmarks.bench_plant_step``. A plant node in
realtime mode is built in this process with its sampling thread stopped, a subscriber in the
same process takes its three sensor topics (so every publish goes to a matched reader), and
the step the sampling thread runs for one due sample (``Plant._advance(1)``) is called
``--samples`` times at rest and again while a 220 -> 580 mm move (uncompensated, as
bench_plant_realtime sends) executes. Printed per sample [us]: the median and p99 of the
whole step, and the median of its sections: the commanded motor state
(``CommandExecutor.motor_state_one``), the simulation (``SimulatedRobot.step``) and the
packing and publishing of the three messages. No ROS graph beyond this process; CPU time of the
middleware's own threads is not in these figures (bench_plant_realtime prints the process's).
"""

import argparse
import os
import statistics
import time

from benchmarks.bench_plant_realtime import motor_command, TOPICS
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message

from frogleg_ros.core.model import FrogLegModel
from frogleg_ros.nodes.plant.node import Plant

__all__ = ['main']


def _sections(plant: Plant, samples: int) -> dict[str, list[float]]:
    """Time ``samples`` one-sample steps (``Plant._advance(1)``), then the same number of
    steps again section by section, as ``Plant._advance_one`` runs them [us]."""
    out = {'step': [], 'state': [], 'simulate': [], 'publish': []}
    clock = time.perf_counter_ns
    for _ in range(samples):
        t0 = clock()
        plant._advance(1)
        out['step'].append((clock() - t0) / 1e3)
    dt_ns, t0_ns = 1_000_000, plant.start_time_ns
    for _ in range(samples):
        k = plant.samples + 1
        t = k * dt_ns / 1e9
        a = clock()
        p, v = plant.commands.motor_state_one(t)
        b = clock()
        sample = plant.robot.step(p[0], p[1])
        c = clock()
        plant.streams.publish_one(t0_ns + k * dt_ns, p, v, sample)
        d = clock()
        plant.samples = k
        plant.commands.prune(t)
        for name, ns in (('state', b - a), ('simulate', c - b), ('publish', d - c)):
            out[name].append(ns / 1e3)
    return out


def main(argv=None) -> None:
    """Run the benchmark and print its figures."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--samples', type=int, default=3000, help='samples per phase (3000)')
    opts = p.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    context = Context()
    rclpy.init(context=context)
    try:
        plant = Plant(context=context, parameter_overrides=[
            Parameter('mode', value='realtime'), Parameter('realtime_priority', value=0)])
        plant.stop_sampling()
        sub = rclpy.create_node('bench_plant_step_sub', context=context)
        for name, msg_type in TOPICS.items():
            sub.create_subscription(msg_type, name, lambda _: None, QoSProfile(depth=10),
                                    raw=True)
        plant._advance(10)   # warm up (the batch path) and start the clock
        idle = _sections(plant, opts.samples)
        msg = motor_command(FrogLegModel(), 0.22, 0.58, plant.stamp_ns + 1_000_000)
        plant.command_intake.on_command(bytes(serialize_message(msg)))
        if not plant.busy():
            raise RuntimeError('the move was not accepted; the plant said: see its log')
        moving = _sections(plant, min(opts.samples, 1200))   # the move lasts ~1.3 s
        for label, data in (('idle', idle), ('moving', moving)):
            step = np.asarray(data['step'])
            print(f'{label:6s}: step median {statistics.median(step):6.1f} us, p99 '
                  f'{np.percentile(step, 99):6.1f} us ({step.size} samples); sections '
                  + ', '.join(f'{k} {statistics.median(v):.1f}' for k, v in data.items()
                              if k != 'step') + ' us')
        sub.destroy_node()
        plant.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


if __name__ == '__main__':
    main()
