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

"""``ros2 run frogleg_ros recover BAG``: make a crashed recorder's bag a finished bag.

The counterpart of ``ros2 bag reindex`` and ``mcap recover``: BAG is a bag directory (its
unfinished file is rewritten in place, the original kept as ``<name>.mcap.unfinished``, and
``metadata.yaml`` written) or one ``.mcap`` file (a new bag directory ``<stem>_recovered`` is
written beside it). Every readable message is kept; what was kept and what was lost is printed
per topic. The logic is :func:`frogleg_ros.bag.recovery.recover_bag`.
"""

from __future__ import annotations

import argparse
import json
import sys

from frogleg_ros.bag import BagError
from frogleg_ros.bag.recovery import recover_bag

__all__ = ['main']


def main(args: list[str] | None = None) -> int:
    """Entry point; returns the exit status (0 recovered, 2 error)."""
    p = argparse.ArgumentParser(prog='recover', description=__doc__.split('\n\n')[0])
    p.add_argument('bag', help='crashed bag directory or .mcap file')
    p.add_argument('-o', '--output', default=None, metavar='DIR',
                   help='write the finished bag here (default: in place for a directory, '
                        '<stem>_recovered beside a file)')
    p.add_argument('--json', action='store_true', help='print what was kept and lost as JSON')
    opts = p.parse_args(args)
    try:
        result = recover_bag(opts.bag, opts.output)
    except (BagError, OSError) as exc:
        print(f'recover: error: {exc}', file=sys.stderr)
        return 2
    if opts.json:
        print(json.dumps({
            'bag': str(result.bag),
            'kept': result.kept_by_topic(), 'dropped': result.dropped_by_topic(),
            'unreadable_tail_bytes': result.tail_bytes,
            'files': [{'path': str(f.path), 'source': str(f.source),
                       'was_finished': f.was_finished, 'kept': f.kept, 'dropped': f.dropped,
                       'tail_bytes': f.tail_bytes, 'corrupt_chunks': f.corrupt_chunks}
                      for f in result.files]}, indent=2))
        return 0
    print(f'recover: {opts.bag} -> finished bag {result.bag}')
    for line in result.summary_lines():
        print(f'  {line}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
