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

"""``ros2 run frogleg_ros report BAG``: Table 2, Fig. 4 and Fig. 5 from a recorded bag.

Reads a bag (rosbag2 directory or .mcap) recorded from the node suite: ``reference``,
``blade_pose``, ``blade_imu``, ``command`` and ``/diagnostics`` (any namespace), cuts it into
moves, and prints the RMS residual vibration at the goal per move and controller, as the
``experiment`` tool does on the in-process simulation. Identification sweeps in the bag (the
``identify`` tool's) give Fig. 4.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys

import numpy as np

from frogleg_ros.bag import BagError, BagReader
from frogleg_ros.identification import (analyse_sweep, IDENTIFICATION_POSES, summarise,
                                        SweepSettings)
from frogleg_ros.messages import COMMAND_JOINTS, REFERENCE_JOINTS, trajectory_to_arrays
from frogleg_ros.model import FrogLegModel
from frogleg_ros.report import Recording, ReportError, score
from frogleg_ros.robot_description import ConfigError, default_params_file

__all__ = ['main', 'read_recording']


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def read_recording(path: str | Path, namespace: str | None = None) -> Recording:
    """Decode the topics the report needs from a bag.

    :param namespace: only topics under this namespace (e.g. ``/robot1``); None: the
        namespace of the first ``reference`` topic found.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu
    from trajectory_msgs.msg import JointTrajectory

    reader = BagReader(path)
    topics = set(reader.topics)
    if namespace is None:
        refs = sorted(t for t in topics if t.endswith('/reference'))
        namespace = refs[0][:-len('/reference')] if refs else ''
    ns = namespace.rstrip('/')
    wanted = {f'{ns}/reference': 'reference', f'{ns}/blade_pose': 'pose',
              f'{ns}/blade_imu': 'imu', f'{ns}/command': 'command', '/diagnostics': 'diag'}
    refs, statuses, commands = [], [], {}
    pose_t, pose_r, imu_t, imu_a = [], [], [], []
    for topic, _, _, data in reader.messages(topics=[t for t in wanted if t in topics]):
        kind = wanted[topic]
        if kind == 'pose':
            m = deserialize_message(data, PoseStamped)
            pose_t.append(_ns(m.header.stamp))
            pose_r.append(np.hypot(m.pose.position.x, m.pose.position.y))
        elif kind == 'imu':
            m = deserialize_message(data, Imu)
            imu_t.append(_ns(m.header.stamp))
            imu_a.append(m.linear_acceleration.x)
        elif kind == 'reference':
            refs.append(trajectory_to_arrays(deserialize_message(data, JointTrajectory),
                                             REFERENCE_JOINTS))
        elif kind == 'command':
            m = deserialize_message(data, JointTrajectory)
            commands[_ns(m.header.stamp)] = m
        else:
            for st in deserialize_message(data, DiagnosticArray).status:
                d = {kv.key: kv.value for kv in st.values}
                d['_name'] = st.name
                statuses.append(d)
    imu_ns = np.array(imu_t, dtype=np.int64)
    rec = Recording(refs, statuses, np.array(pose_t) * 1e-9, np.array(pose_r), imu_ns * 1e-9,
                    np.array(imu_a))
    rec.extras['imu_ns'] = imu_ns       # exact stamps, to pick a sweep's samples
    rec.extras['commands'] = commands
    rec.extras['namespace'] = ns
    return rec


def sweeps_from_recording(rec: Recording, model: FrogLegModel, dt: float):
    """Per-pose identification results from the sweeps in a recording (r -> result)."""
    results = {}
    settings = SweepSettings(dt=dt)
    executed = {}       # the plant's report of when it executed each command
    for st in rec.statuses:
        if 'command_stamp' in st and 'start' in st:
            executed[round(float(st['command_stamp']), 6)] = float(st['start'])
    for st in rec.statuses:
        if st.get('kind') != 'sweep':
            continue
        r = float(st['r'])
        start_ns = int(round(float(st['start']) * 1e9))
        n = int(st['samples'])
        cmd = rec.extras['commands'].get(start_ns)
        if cmd is None:
            continue
        start_ns = int(round(executed.get(round(start_ns * 1e-9, 6), start_ns * 1e-9) * 1e9))
        arr = trajectory_to_arrays(cmd, COMMAND_JOINTS)
        phi = 0.5 * (arr.p[:, 0] - arr.p[:, 1])
        dt_ns = int(round(dt * 1e9))
        imu_ns = rec.extras['imu_ns']
        idx = np.searchsorted(imu_ns, start_ns + dt_ns * np.arange(n))
        if idx.size == 0 or idx[-1] >= imu_ns.size:
            continue
        if not np.array_equal(imu_ns[idx], start_ns + dt_ns * np.arange(n)):
            continue
        y = rec.imu_a[idx]
        results[r] = analyse_sweep(model, r, phi[:n] - phi[0], y,
                                   float(model.radial_jacobian(float(model.half_angle(r)))),
                                   settings)
    return results


def main(args: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    p = argparse.ArgumentParser(prog='report', description=__doc__.split('\n\n')[0])
    p.add_argument('bag', help='rosbag2 directory or .mcap file')
    p.add_argument('--params-file', default=None, help='robot description')
    p.add_argument('--namespace', default=None, help='e.g. /robot1 (default: the first found)')
    p.add_argument('--plot', default=None, metavar='DIR', help='write Fig. 4 and Fig. 5 PNGs')
    p.add_argument('--json', action='store_true', help='print the results as JSON')
    opts = p.parse_args(args)
    try:
        model = FrogLegModel.from_params_file(opts.params_file or default_params_file())
        rec = read_recording(opts.bag, opts.namespace)
    except (BagError, ConfigError, FileNotFoundError) as exc:
        print(f'report: error: {exc}', file=sys.stderr)
        return 2
    out: dict = {'bag': str(opts.bag), 'namespace': rec.extras['namespace'] or '/'}
    sweeps = sweeps_from_recording(rec, model, 0.001)
    ident = None
    if all(r in sweeps for r in IDENTIFICATION_POSES):
        fig4 = sorted(r for r in sweeps)
        ident = summarise(sweeps, IDENTIFICATION_POSES, fig4)
        model = model.with_coupling(ident.radial_stiffness, ident.radial_damping)
        out['identification'] = ident.as_dict()
    try:
        result = score(rec, model)
    except ReportError as exc:
        if ident is None:
            print(f'report: error: {exc}', file=sys.stderr)
            return 1
        result = None
    if result is not None:
        out['table2'] = result.as_dict()
    plots = []
    if opts.plot:
        from frogleg_ros.plots import plot_fig4
        from frogleg_ros.tools.experiment import write_plots
        if result is not None:
            plots += write_plots(result, Path(opts.plot))
        if ident is not None and ident.fig4:
            plots.append(str(plot_fig4(ident.fig4, Path(opts.plot) / 'fig4.png')))
        out['plots'] = plots
    if opts.json:
        print(json.dumps(out, indent=2))
        return 0
    if ident is not None:
        print(f'Identification from {len(sweeps)} recorded sweeps: K_r = '
              f'{ident.radial_stiffness:.3f} N m/rad, B_r = {ident.radial_damping:.4f} N m s/rad')
        print(f'{"r [mm]":>7} {"measured [Hz]":>14} {"predicted [Hz]":>15} {"error [%]":>10}')
        for row in ident.fig4:
            print(f'{row["r"] * 1e3:7.0f} {row["measured_peak_hz"]:14.3f} '
                  f'{row["predicted_peak_hz"]:15.3f} {row["error_percent"]:10.3f}')
    if result is not None:
        print(result.table())
    for path in plots:
        print(f'plot: {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
