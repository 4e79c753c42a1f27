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


"""Realtime scheduling for one thread of a node's process: ``SCHED_FIFO`` at a priority.

ros2_control raises its update loop's thread (``thread_priority``); frogleg_ros raises the
plant's sampling thread (``realtime_priority``, :mod:`frogleg_ros.ros.sampling`) and the
thread that runs a node's executor in its own process (``executor_priority``:
:func:`frogleg_ros.ros.sampling.spin_process`), the path a stop's replacement takes from the
service call to the plant. Every other thread (the middleware's) stays at normal
priority. A SCHED_FIFO thread runs until it blocks, before every normal thread: these
threads only handle messages and sleep between them, and work whose length grows with a
message (the compensator's fit of a new move) runs in :func:`normal_priority`. Without the
permission for it (root, ``CAP_SYS_NICE`` or an ``rtprio`` limit) the request is refused and
the thread runs at normal priority; :func:`realtime_refusal` says why and what to do.
"""

from __future__ import annotations

import contextlib
import os
from typing import Iterator

__all__ = ['normal_priority', 'plant_executor_priority', 'raise_thread',
           'realtime_refusal']


def raise_thread(priority: int) -> OSError | None:
    """Put the calling thread at ``SCHED_FIFO`` ``priority`` (1-99; 0: leave it as it is).

    :returns: None, or the error that refused it.
    """
    if not priority:
        return None
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError) as exc:   # AttributeError: no sched_* on this OS
        return exc if isinstance(exc, OSError) else OSError(str(exc))
    return None


def realtime_refusal(thread: str, priority: int, error: OSError, parameter: str,
                     consequence: str) -> str:
    """The warning for a refused :func:`raise_thread`.

    :param thread: which thread (``the sampling thread``); :param parameter: the parameter
        that asked for it; :param consequence: what runs late without it.
    """
    return (f'could not give {thread} SCHED_FIFO priority {priority} ({error}): '
            f'{consequence} while other processes load the CPUs. Allow it (run as root, or '
            'add "<user> - rtprio 99" to /etc/security/limits.conf and log in again), or set '
            f'{parameter}:=0 to run at normal priority without this warning')


def plant_executor_priority(executor: int, sampling: int, realtime: bool) -> int:
    """The SCHED_FIFO priority of a plant's executor thread: ``executor_priority``, below its
    sampling thread's ``realtime_priority`` (at most one less: the executor checks commands
    between the samples, and a long one must not make a sample late), in realtime mode only
    (in fast mode the executor's timer is the simulation, which may never sleep); 0: normal
    scheduling (also when the sampling thread has it)."""
    if not realtime or not sampling:
        return 0
    return max(0, min(executor, sampling - 1))


@contextlib.contextmanager
def normal_priority() -> Iterator[None]:
    """Run the block at normal scheduling when the calling thread is at SCHED_FIFO, then put
    it back: work whose length grows with a message (the compensator's FBS fit of a new move,
    its running form) must not hold a CPU from every normal thread for as long as it takes."""
    try:
        policy = os.sched_getscheduler(0)
    except (OSError, AttributeError):
        policy = None
    if policy != getattr(os, 'SCHED_FIFO', None):
        yield
        return
    priority = os.sched_getparam(0).sched_priority
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    try:
        yield
    finally:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
