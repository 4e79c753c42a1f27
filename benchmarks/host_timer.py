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


"""The host's own timer jitter: what a 1 kHz loop with no ROS in it sees on this machine.

``python -m benchmarks.host_timer [--duration 30]`` runs one thread at ``SCHED_FIFO`` 60 (as
the plant's sampling thread, at 50, would be; normal priority without the permission) that
sleeps until each millisecond is due and measures how late it woke. It is the floor under
every realtime plant figure: a plant cannot publish a sample earlier than the host lets its
thread run. ``bench_plant_realtime`` and ``bench_fleet`` print it beside their own lag, with
``--host-baseline SECONDS``.

It also prints where in a 100 ms period (of the monotonic clock) the late wake-ups were due,
and the steal time the guest kernel counted (``/proc/stat``). On this machine (a Firecracker
VM, 2 vCPUs) the late wake-ups of a loop that needs a few percent of one CPU cluster at one
phase of every 100 ms, which is what CPU bandwidth control of the virtual machine on its host
(a CFS quota per 100 ms period) does when the quota runs out: every vCPU waits for the next
period, whatever runs inside. A stall that comes from inside the guest (a lock, the collector)
has no such phase.

``--spin`` runs a loop that never sleeps instead: it reads the clock over and over and counts
the holes between two reads, the time its thread was not running although it never gave up its
CPU. A hole there is not a late wake-up (no timer is involved) but the CPU taken from a running
thread, so it tells whether busy waiting for each sample, as some drivers do, would remove the
stalls. It runs at normal priority: at ``SCHED_FIFO`` (``--spin --fifo``) a thread that never
sleeps meets the kernel's RT throttling (``kernel.sched_rt_runtime_us``, 950 ms of each second),
one hole of about 50 ms every second.

``--cpu-dma-latency 0`` holds ``/dev/cpu_dma_latency`` at 0 us during the run (the kernel's PM
QoS request, as ``cyclictest`` makes by default): idle CPUs then poll instead of halting, so
a virtual CPU is not handed back to the host between samples. It is system-wide while held.
"""

from __future__ import annotations

import argparse
from contextlib import contextmanager
import os
import struct
import time
from typing import Iterator

__all__ = ['describe', 'describe_spin', 'hold_cpu_dma_latency', 'spin_holes', 'timer_jitter']

PERIOD_NS = 1_000_000
#: The period the late wake-ups' phases are counted in [ns] (CFS bandwidth control's default).
QUOTA_PERIOD_NS = 100_000_000
#: Phase bins of :data:`QUOTA_PERIOD_NS` in the histogram.
PHASE_BINS = 10
#: The shortest hole between two clock reads of the spin loop that it counts [ns].
HOLE_NS = 200_000


def timer_jitter(duration: float, priority: int = 60) -> dict:
    """Wake-up lateness of a 1 kHz sleep loop for ``duration`` s.

    :returns: ``samples``, ``max_ms``, ``p99_ms``, ``late_2ms`` (woke more than 2 ms after
        due), ``late_1ms``, ``fifo`` (whether SCHED_FIFO was granted), ``phases`` (of the
        wake-ups more than 1 ms late, how many were due in each tenth of a 100 ms period of
        the monotonic clock) and ``steal_ms`` (steal time the kernel counted over all CPUs
        during the run, None where /proc/stat has none).
    """
    steal_before = _steal_ticks()
    with _fifo(priority) as fifo:
        start = time.monotonic_ns()
        due = start + PERIOD_NS
        lateness = []
        phases = [0] * PHASE_BINS
        while due - start < duration * 1e9:
            now = time.monotonic_ns()
            if due > now:
                time.sleep((due - now) * 1e-9)
            late = time.monotonic_ns() - due
            lateness.append(late)
            if late > 1_000_000:
                phases[(due % QUOTA_PERIOD_NS) * PHASE_BINS // QUOTA_PERIOD_NS] += 1
            due += PERIOD_NS
    lateness.sort()
    n = len(lateness)
    return {'samples': n, 'max_ms': lateness[-1] * 1e-6,
            'p99_ms': lateness[int(0.99 * n)] * 1e-6,
            'late_2ms': sum(1 for v in lateness if v > 2_000_000),
            'late_1ms': sum(1 for v in lateness if v > 1_000_000), 'fifo': fifo,
            'phases': phases, 'steal_ms': _steal_ms(steal_before)}


def spin_holes(duration: float, priority: int | None = None) -> dict:
    """Holes in a loop that never sleeps, reading the monotonic clock for ``duration`` s, at
    ``SCHED_FIFO`` ``priority`` (None: the normal priority it has).

    :returns: ``holes`` (gaps of more than :data:`HOLE_NS` between two reads), ``max_ms``,
        ``late_2ms`` and ``late_1ms`` (holes longer than that), ``lost_ms`` (all holes
        together), ``fifo``, ``phases`` (of the holes longer than 1 ms, how many began in each
        tenth of a 100 ms period of the monotonic clock) and ``steal_ms``, as
        :func:`timer_jitter`.
    """
    steal_before = _steal_ticks()
    holes = []
    phases = [0] * PHASE_BINS
    clock = time.monotonic_ns
    with _fifo(priority) as fifo:
        last = clock()
        end = last + int(duration * 1e9)
        while last < end:
            now = clock()
            if now - last > HOLE_NS:
                holes.append(now - last)
                if now - last > 1_000_000:
                    phases[(last % QUOTA_PERIOD_NS) * PHASE_BINS // QUOTA_PERIOD_NS] += 1
            last = now
    return {'holes': len(holes), 'max_ms': max(holes, default=0) * 1e-6,
            'late_2ms': sum(1 for v in holes if v > 2_000_000),
            'late_1ms': sum(1 for v in holes if v > 1_000_000),
            'lost_ms': sum(holes) * 1e-6, 'fifo': fifo, 'phases': phases,
            'steal_ms': _steal_ms(steal_before)}


@contextmanager
def _fifo(priority: int | None) -> Iterator[bool]:
    """This thread at ``SCHED_FIFO`` ``priority`` while in the context (None: left as it is);
    yields whether it runs at SCHED_FIFO (refused without the permission)."""
    if priority is None:
        yield False
        return
    try:
        previous = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError):
        yield False
        return
    try:
        yield True
    finally:
        os.sched_setscheduler(0, previous[0], previous[1])


@contextmanager
def hold_cpu_dma_latency(microseconds: int | None) -> Iterator[str]:
    """Hold the kernel's CPU wake-up latency request (``/dev/cpu_dma_latency``) at
    ``microseconds`` while in the context (None: leave it); yields a line saying what was
    held, or why not (it needs root)."""
    if microseconds is None:
        yield 'cpu_dma_latency: not held'
        return
    try:
        fd = os.open('/dev/cpu_dma_latency', os.O_WRONLY)
    except OSError as exc:
        yield f'cpu_dma_latency: not held ({exc.strerror}; it needs root)'
        return
    try:
        os.write(fd, struct.pack('i', microseconds))
        yield f'cpu_dma_latency: held at {microseconds} us during the run'
    finally:
        os.close(fd)   # the request ends when the file is closed


def _steal_ticks() -> int | None:
    """The steal time of all CPUs so far, in clock ticks (``/proc/stat``), or None."""
    try:
        with open('/proc/stat') as f:
            fields = f.readline().split()
        return int(fields[8])
    except (OSError, IndexError, ValueError):
        return None


def _steal_ms(before: int | None) -> float | None:
    after = _steal_ticks()
    if before is None or after is None:
        return None
    return (after - before) * 1e3 / os.sysconf('SC_CLK_TCK')


def describe(result: dict, duration: float) -> str:
    """One line for the benchmarks' output."""
    policy = 'SCHED_FIFO 60' if result['fifo'] else 'normal priority (SCHED_FIFO refused)'
    return (f'host timer baseline (a 1 kHz sleep loop, no ROS, {policy}, {duration:g} s): '
            f'woke late by max {result["max_ms"]:.3f} ms, p99 {result["p99_ms"]:.3f} ms; later '
            f'than 1 ms: {result["late_1ms"]}, later than 2 ms: {result["late_2ms"]} of '
            f'{result["samples"]}; those later than 1 ms by when they were due'
            + _phases_and_steal(result))


def describe_spin(result: dict, duration: float) -> str:
    """One line for :func:`spin_holes`."""
    policy = 'SCHED_FIFO 60' if result['fifo'] else 'normal priority'
    return (f'host spin loop (never sleeps, no ROS, {policy}, {duration:g} s): '
            f'{result["holes"]} holes over {HOLE_NS / 1e6:g} ms, {result["lost_ms"]:.1f} ms in '
            f'all, max {result["max_ms"]:.3f} ms; longer than 1 ms: {result["late_1ms"]}, '
            f'longer than 2 ms: {result["late_2ms"]}; those longer than 1 ms by when they '
            'began' + _phases_and_steal(result))


def _phases_and_steal(result: dict) -> str:
    """The end both lines share: the phase histogram and the steal time."""
    steal = 'n/a' if result['steal_ms'] is None else f'{result["steal_ms"]:.0f} ms'
    return (f' within a 100 ms period, tenths: {result["phases"]}; steal time counted: '
            f'{steal}')


def main(argv=None) -> None:
    """Measure and print the host's timer jitter."""
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--duration', type=float, default=30.0, help='seconds (default 30)')
    p.add_argument('--cpu-dma-latency', type=int, default=None, metavar='US',
                   help='hold /dev/cpu_dma_latency at US microseconds during the run (0: idle '
                   'CPUs poll instead of halting; default: leave it)')
    p.add_argument('--spin', action='store_true',
                   help='a loop that never sleeps: count the holes in its running instead of '
                   'how late a sleep ends (at normal priority)')
    p.add_argument('--fifo', action='store_true',
                   help='with --spin: spin at SCHED_FIFO 60 (shows the kernel\'s RT throttling)')
    opts = p.parse_args(argv)
    with hold_cpu_dma_latency(opts.cpu_dma_latency) as held:
        print(held)
        if opts.spin:
            print(describe_spin(spin_holes(opts.duration, 60 if opts.fifo else None),
                                opts.duration))
        else:
            print(describe(timer_jitter(opts.duration), opts.duration))
    print(f'load average at the end: {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} CPUs')


if __name__ == '__main__':
    main()
