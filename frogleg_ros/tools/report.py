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
``identify`` tool's) give Fig. 4. When the bag has model_estimator's estimates or the
compensator's model changes (``/parameter_events``), every move is listed with the K_r in use,
its residual and the estimate after it.
"""

from __future__ import annotations

import argparse
import sys

from frogleg_ros.analysis.bag_report import report

__all__ = ['main']


def main(args: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    p = argparse.ArgumentParser(prog='report', description=__doc__.split('\n\n')[0])
    p.add_argument('bag', help='rosbag2 directory or .mcap file')
    p.add_argument('--params-file', default=None, help='robot description')
    p.add_argument('--namespace', default=None, help='e.g. /robot1 (default: the first found)')
    p.add_argument('--plot', default=None, metavar='DIR', help='write Fig. 4 and Fig. 5 PNGs')
    p.add_argument('--json', action='store_true', help='print the results as JSON')
    opts = p.parse_args(args)
    return report(opts.bag, opts.params_file, opts.namespace, opts.plot, opts.json)


if __name__ == '__main__':
    sys.exit(main())
