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

"""What a realtime process was doing when a sample came out late (pure Python, no rclpy).

:class:`LagTrace` keeps the last :data:`EVENTS_KEPT` events of the process with their
steady-clock start and end (``time.monotonic_ns``): the cyclic garbage collector's passes
(through :data:`gc.callbacks`, with their generation), command callbacks and whatever else the
caller marks with :meth:`LagTrace.event`. For each late iteration of the sampling loop (its
last sample out more than :data:`~frogleg_ros.execution.pacing.LATE_NS` after the first was due) it
keeps where the time went (the wake-up after the sleep, the wait for the lock, the step
itself, the thread's CPU time and context switches, :meth:`LateIteration.verdict`) and,
when printed, the events that overlapped it, so that a stall can be put down to a cause: a
step that overlaps a generation-2 collection is the collector; voluntary switches during a
command callback are the interpreter lock; no CPU time and no switch at all is a virtual CPU
the host did not run. :meth:`LagTrace.lines` formats them, one line per late iteration.
"""

from __future__ import annotations

import collections
import gc
import threading
import time

from frogleg_ros.execution.pacing import LATE_NS

__all__ = ['EVENTS_KEPT', 'LATE_KEPT', 'LagTrace', 'LateIteration', 'PHASE_BINS',
           'PHASE_PERIOD_NS']

#: Events (gc passes, callbacks) kept, the oldest dropped first.
EVENTS_KEPT = 16384
#: Late iterations kept with their events (more are only counted).
LATE_KEPT = 50
#: The period [ns] late iterations are placed in by when they were due (the default period of
#: Linux CFS bandwidth control, which a virtual machine's host may apply to its vCPUs: its
#: stalls come at one phase of every period), and the bins of that period.
PHASE_PERIOD_NS = 100_000_000
PHASE_BINS = 10


class LateIteration:
    """One late iteration of the sampling loop [ns, steady clock].

    :ivar due_ns: when its first sample was due (the loop meant to wake then).
    :ivar woke_ns: when the sleep returned and the thread ran again.
    :ivar locked_ns: when it had the lock.
    :ivar done_ns: when its last sample was out.
    :ivar samples: how many samples it published.
    :ivar cpu_ns: the thread's CPU time from going to sleep to ``done_ns`` [ns] (with the
        guest's steal accounting, time the host did not run the virtual CPU is not in it).
    :ivar voluntary: its voluntary context switches then (waits: the sleep, the interpreter
        lock, a mutex).
    :ivar involuntary: its involuntary ones (preempted by another thread of this machine).
    :ivar faults: its page faults then (minor and major: memory touched for the first time,
        or given back to the system and touched again, is mapped in the step's CPU time).
    :ivar slept: whether the loop slept before it; if not, ``woke_ns`` is when the previous
        step ended (before its first sample was due: the loop was held after that step and
        before it could sleep).
    """

    __slots__ = ('due_ns', 'woke_ns', 'locked_ns', 'done_ns', 'samples', 'cpu_ns',
                 'voluntary', 'involuntary', 'faults', 'slept')

    def __init__(self, due_ns: int, woke_ns: int, locked_ns: int, done_ns: int, samples: int,
                 cpu_ns: int, voluntary: int, involuntary: int, faults: int = 0,
                 slept: bool = True) -> None:
        self.due_ns, self.woke_ns, self.locked_ns = due_ns, woke_ns, locked_ns
        self.done_ns, self.samples = done_ns, samples
        self.cpu_ns, self.voluntary, self.involuntary = cpu_ns, voluntary, involuntary
        self.faults, self.slept = faults, slept

    @property
    def lag_ns(self) -> int:
        """How late its first sample was out [ns]."""
        return self.done_ns - self.due_ns

    def verdict(self) -> str:
        """Where the stall (from ``due_ns`` to ``done_ns``) went, from the thread's own
        accounting: ``preempted`` (involuntary switches: another thread of this machine
        ran), ``computing`` (CPU time at least half the stall), ``waited`` (a voluntary
        switch besides the sleep: the interpreter lock, the node's lock or a mutex), ``woke
        late`` (the sleep ended late, nothing else) or ``not running`` (in the step, with
        neither CPU time nor a switch: the virtual CPU itself did not run, the host's steal
        time)."""
        stall = self.done_ns - self.due_ns
        if self.involuntary > 0:
            return 'preempted'
        if self.cpu_ns >= 0.5 * stall:
            return 'computing'
        if self.voluntary > 1:
            return 'waited'
        if not self.slept:
            return 'held before its sleep'
        if self.woke_ns - self.due_ns >= 0.5 * stall:
            return 'woke late'
        return 'not running'


class LagTrace:
    """Events of a process and the late iterations of its sampling loop.

    :param origin_ns: the steady-clock time that printed times count from [ns].
    :param late_ns: an iteration whose samples are out more than this after the first was
        due is late [ns].
    """

    def __init__(self, origin_ns: int | None = None, late_ns: int = LATE_NS) -> None:
        self.origin_ns = time.monotonic_ns() if origin_ns is None else origin_ns
        self.late_ns = late_ns
        self._events: collections.deque = collections.deque(maxlen=EVENTS_KEPT)
        self._gc_start: dict[int, int] = {}
        #: late iterations kept (at most :data:`LATE_KEPT`, the first ones)
        self.late: list[LateIteration] = []
        #: late iterations seen, kept or not
        self.late_count = 0
        #: late iterations seen by when they were due within :data:`PHASE_PERIOD_NS` of the
        #: steady clock, in :data:`PHASE_BINS` bins
        self.phases = [0] * PHASE_BINS
        #: gc passes seen per generation, and the longest of each [ns]
        self.gc_passes = [0, 0, 0]
        self.gc_longest_ns = [0, 0, 0]
        self._installed = False

    # -- recording ---------------------------------------------------------------------------

    def install_gc_callback(self) -> None:
        """Time every pass of the cyclic garbage collector (idempotent)."""
        if not self._installed:
            gc.callbacks.append(self._on_gc)
            self._installed = True

    def uninstall_gc_callback(self) -> None:
        """Stop timing the collector's passes (idempotent)."""
        if self._installed:
            gc.callbacks.remove(self._on_gc)
            self._installed = False

    def _on_gc(self, phase: str, info: dict) -> None:
        now = time.monotonic_ns()
        if phase == 'start':
            self._gc_start[threading.get_ident()] = now
            return
        start = self._gc_start.pop(threading.get_ident(), now)
        generation = int(info.get('generation', 0))
        self.gc_passes[generation] += 1
        self.gc_longest_ns[generation] = max(self.gc_longest_ns[generation], now - start)
        self._events.append((start, now, f'gc generation {generation} on '
                             f'{threading.current_thread().name} '
                             f'({info.get("collected", 0)} collected)'))

    def event(self, start_ns: int, end_ns: int, what: str) -> None:
        """Something that ran from ``start_ns`` to ``end_ns`` (steady clock) [ns]."""
        self._events.append((start_ns, end_ns, what))

    def iteration(self, due_ns: int, woke_ns: int, locked_ns: int, done_ns: int,
                  samples: int, before: tuple[int, ...], after: tuple[int, ...],
                  slept: bool = True) -> None:
        """One iteration of the sampling loop; kept if it was late (see the class), unless it
        found its sample already due when the previous step ended (the same stall, catching
        up: its samples are counted by the caller's lag statistics, not here).

        :param woke_ns: when its sleep ended; with ``slept`` False (no sleep: the sample was
            due when the loop got to it), when the previous step ended: kept if the sample
            was due only after that, so the loop was held between that step and its sleep.
        :param before: the thread's (CPU time [ns], voluntary, involuntary context switches[,
            page faults]) before it went to sleep (or at the previous step's end);
            :param after: the same at ``done_ns``.
        """
        if done_ns - due_ns <= self.late_ns or (woke_ns < due_ns) == slept:
            return
        self.late_count += 1
        self.phases[(due_ns % PHASE_PERIOD_NS) * PHASE_BINS // PHASE_PERIOD_NS] += 1
        if len(self.late) < LATE_KEPT:
            # (CPU time, voluntary, involuntary switches[, page faults])
            cpu, voluntary, involuntary, *faults = (b - a for a, b in zip(before, after))
            self.late.append(LateIteration(due_ns, woke_ns, locked_ns, done_ns, samples, cpu,
                                           voluntary, involuntary, sum(faults), slept))

    def coinciding(self, it: LateIteration) -> list[tuple[int, int, str]]:
        """The events kept that overlapped ``it`` (from one late bound before it was due),
        including those that ended after it."""
        since = it.due_ns - self.late_ns
        return [e for e in list(self._events) if e[1] >= since and e[0] <= it.done_ns]

    # -- reading -----------------------------------------------------------------------------

    def lines(self, prefix: str = 'late') -> list[str]:
        """One line per late iteration kept, times in s from ``origin_ns`` and ms, and one
        line on the collector's passes."""
        out = []
        origin = self.origin_ns
        for it in self.late:
            woke = 'woke' if it.slept else 'no sleep, the previous step ended'
            parts = [f'{prefix}: at {(it.due_ns - origin) / 1e9:.3f} s lag '
                     f'{it.lag_ns / 1e6:.2f} ms ({it.samples} samples): {woke} '
                     f'{(it.woke_ns - it.due_ns) / 1e6:+.2f} ms, lock wait '
                     f'{(it.locked_ns - it.woke_ns) / 1e6:.2f} ms, step '
                     f'{(it.done_ns - it.locked_ns) / 1e6:.2f} ms',
                     f'CPU {it.cpu_ns / 1e6:.2f} ms, {it.voluntary} voluntary / '
                     f'{it.involuntary} involuntary switches, {it.faults} page faults: '
                     f'{it.verdict()}']
            events = self.coinciding(it)
            if events:
                parts.append('during: ' + '; '.join(
                    f'{what} {(start - origin) / 1e9:.3f} s +{(end - start) / 1e6:.2f} ms'
                    for start, end, what in events))
            else:
                parts.append('nothing else recorded')
            out.append(', '.join(parts))
        if self.late_count > len(self.late):
            out.append(f'{prefix}: {self.late_count - len(self.late)} more late iterations '
                       'not kept')
        if self.late_count:
            out.append(f'{prefix}: late iterations by when they were due within a '
                       f'{PHASE_PERIOD_NS / 1e6:g} ms period of the steady clock, in '
                       f'{PHASE_BINS} bins: {self.phases} (a stall the host repeats every '
                       '100 ms shows as one cluster)')
        out.append(f'{prefix}: gc passes per generation {self.gc_passes}, longest '
                   + ' / '.join(f'{ns / 1e6:.2f}' for ns in self.gc_longest_ns) + ' ms')
        return out
