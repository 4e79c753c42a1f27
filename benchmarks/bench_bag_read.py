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

"""How fast is a recorded bag read back: the message indexes against mcap's reader.

Run from the repository root with ``python -m benchmarks.bench_bag_read [BAG]`` (default: the
shipped example bag, ``bags/example``; a run's bag, ``bags/run_<time>/bag``, is what the main
job's report reads). For the topics the report needs (everything but ``joint_states``) and for
all topics, it times:

- ``BagReader.messages`` (``mcap``'s ``iter_messages`` underneath), grouped by topic;
- ``BagReader.messages_by_topic`` (the message indexes, :mod:`frogleg_ros.bag.indexed`);

and checks the two are equal, topic by topic. Then it times ``read_recording``, the report's
whole read (decoding included). Each time is the best of ``--repeat`` runs (default 3). Prints
the numbers, the per-message cost and the load average; no asserts.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import time

from frogleg_ros.analysis.recording import read_recording
from frogleg_ros.bag import BagReader

REPO_ROOT = Path(__file__).resolve().parent.parent


def _grouped(reader: BagReader, topics: list[str]) -> dict[str, tuple[list[int], list[bytes]]]:
    out: dict[str, tuple[list[int], list[bytes]]] = {}
    for topic, _, log_time, data in reader.messages(topics):
        times, datas = out.setdefault(topic, ([], []))
        times.append(log_time)
        datas.append(data)
    return out


def _best(fn, repeat: int) -> tuple[float, object]:
    best, result = float('inf'), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def main(argv=None) -> None:
    """Time the two ways of reading ``BAG`` and print them."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('bag', nargs='?', default=str(REPO_ROOT / 'bags' / 'example'))
    p.add_argument('--repeat', type=int, default=3, help='runs of each, the best is kept')
    opts = p.parse_args(argv)
    print(f'load average at the start: {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} '
          'CPUs')
    reader = BagReader(opts.bag)
    every = sorted(reader.topics)
    report = [t for t in every if not t.endswith('/joint_states')]
    for name, topics in (('the report\'s topics', report), ('all topics', every)):
        slow_s, slow = _best(lambda: _grouped(reader, topics), opts.repeat)
        fast_s, fast = _best(lambda: reader.messages_by_topic(topics), opts.repeat)
        n = sum(len(d) for _, d in slow.values())
        same = (set(slow) <= set(fast) and all(
            fast[t][0].tolist() == slow[t][0] and fast[t][1] == slow[t][1] for t in slow)
            and all(len(fast[t][1]) == 0 for t in set(fast) - set(slow)))
        print(f'{name} ({len(topics)}, {n:,} messages): mcap reader {slow_s:.3f} s '
              f'({slow_s / max(n, 1) * 1e6:.2f} us a message), message indexes {fast_s:.3f} s '
              f'({fast_s / max(n, 1) * 1e6:.2f} us), {slow_s / fast_s:.1f} x; '
              f'the same messages in the same order: {same}')
    read_s, _ = _best(lambda: read_recording(opts.bag), opts.repeat)
    print(f'read_recording (the report\'s read, decoding included): {read_s:.3f} s')
    print(f'load average at the end: {os.getloadavg()[0]:.2f}')


if __name__ == '__main__':
    main()
