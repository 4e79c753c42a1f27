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

"""The realtime sampling loop: a thread of a node's own, apart from its executor, as
ros2_control runs its update loop.

:class:`RealtimeSampler` calls ``step`` (with the node's lock held) whenever a sample is due,
sleeps until the next one is due, and catches up after a late wake-up by letting ``step`` do
all samples due at once. It asks for ``SCHED_FIFO`` at ``priority`` (ros2_control's
``thread_priority``; 0: normal scheduling) and, refused, warns and runs at normal priority. A
machine too slow for the period makes it give the CPU back one period in every
:data:`MAX_BEHIND` (a SCHED_FIFO thread that never sleeps starves the others) and warn once.
An exception in ``step`` ends the thread and shuts the node's context down, kept in
:attr:`RealtimeSampler.failure` for the executable to raise. :func:`spin_process` spins a
node's process; it raises the executor's thread to the node's ``executor_priority``, below the
sampling thread's (:func:`raise_executor`). The middleware's threads stay at normal priority.
"""

from __future__ import annotations

import ctypes
import gc
import resource
import sys
import threading
import time
from typing import Callable

import rclpy
from rclpy.node import Node

from frogleg_ros.execution.lag_trace import LagTrace
from frogleg_ros.ros.priority import raise_thread, realtime_refusal

__all__ = ['COLLECT_SLACK_NS', 'collect_young', 'lock_memory', 'MAX_BEHIND',
           'raise_executor', 'RealtimeSampler', 'SWITCH_INTERVAL', 'spin_process']

_NS = 1_000_000_000
_MCL_CURRENT, _MCL_FUTURE, _MCL_ONFAULT = 1, 2, 4   # <sys/mman.h>
_PR_SET_NAME = 15                                    # <linux/prctl.h>
#: After this many samples in a row found due at once (the machine cannot keep up), the
#: sampling thread sleeps one period anyway, so that at SCHED_FIFO it cannot take a CPU from
#: every other thread.
MAX_BEHIND = 100
#: The sampling thread collects the young generations (:func:`collect_young`) only when the
#: next sample is due at least this much later [ns].
COLLECT_SLACK_NS = 500_000
#: Python's default collection thresholds for generations 0 and 1.
GC_YOUNG, GC_MIDDLE = 700, 10
#: The interpreter's thread switch interval for a sampling process [s] (Python's default:
#: 5 ms), so the sampling thread waits at most about that long for the GIL.
SWITCH_INTERVAL = 2e-4


class RealtimeSampler:
    """The sampling thread of ``node``.

    :param node: whose context and logger it uses.
    :param period_ns: the control period [ns].
    :param priority: SCHED_FIFO priority 1-99 (0: normal scheduling).
    :param step: called with ``lock`` held; simulates and publishes the samples due and
        returns the steady-clock time [ns] (``time.monotonic_ns``) the next one is due.
    :param lock: shared with whoever else touches what ``step`` touches.
    """

    def __init__(self, node: Node, period_ns: int, priority: int, step: Callable[[], int],
                 lock: threading.Lock) -> None:
        self._node = node
        self._period_ns = period_ns
        self._priority = priority
        self._step = step
        self._lock = lock
        self._stop = threading.Event()
        #: the thread, once started
        self.thread: threading.Thread | None = None
        #: the exception that ended the thread, if one did
        self.failure: BaseException | None = None
        #: why the thread runs without its realtime priority, if it does
        self.priority_warning: str | None = None
        #: set once if the thread could not keep up with the period
        self.behind_warning: str | None = None
        #: the late iterations and what coincided with them (gc passes, marked callbacks)
        self.trace = LagTrace()

    def start(self) -> None:
        """Start the thread (once; not after :meth:`stop`)."""
        if self.thread is None and not self._stop.is_set():
            self.trace.install_gc_callback()
            self.thread = threading.Thread(target=self._loop,
                                           name=f'{self._node.get_name()}_sampling',
                                           daemon=True)
            self.thread.start()

    def stop(self) -> None:
        """End the thread (waits up to 5 s for it). Idempotent."""
        self._stop.set()
        if self.thread is not None and self.thread is not threading.current_thread():
            self.thread.join(timeout=5.0)
        self.trace.uninstall_gc_callback()

    def _loop(self) -> None:
        """Sleep until the next sample is due, step, until :meth:`stop` or shutdown. A late
        iteration goes to :attr:`trace` with its wake-up, lock wait, step, and the thread's
        CPU time and context switches since it went to sleep."""
        _name_os_thread(f'{self._node.get_name()}_sampling')
        self._set_priority()
        context = self._node.context
        trace = self.trace
        trace.origin_ns = time.monotonic_ns()
        period, late_ns = self._period_ns, trace.late_ns
        clock = time.monotonic_ns
        behind = 0   # iterations in a row that found the next sample already due
        due_ns = woke_ns = clock()
        usage = _thread_usage()
        slept = True
        try:
            while not self._stop.is_set() and context.ok():
                with self._lock:
                    locked_ns = clock()
                    next_ns = self._step()
                done_ns = clock()
                ended = _thread_usage()
                if done_ns - due_ns > late_ns:
                    trace.iteration(due_ns, woke_ns, locked_ns, done_ns,
                                    max((next_ns - due_ns) // period, 0), usage, ended,
                                    slept)
                due_ns = next_ns
                if next_ns - done_ns > COLLECT_SLACK_NS:
                    collect_young()   # in the slack before the next sample, not in a step
                delay = next_ns - clock()
                if delay > 0:
                    behind = 0
                    usage, slept = _thread_usage(), True
                    time.sleep(delay / _NS)
                    woke_ns = clock()
                    continue
                # no sleep: traced (from this step's end) only if the sample was due after it
                woke_ns, slept, usage = done_ns, False, ended
                behind += 1
                if behind >= MAX_BEHIND:
                    # a machine too slow for the control period: give the CPU back for a
                    # period; the next iteration catches up in one batch
                    behind = 0
                    self._warn_behind()
                    usage, slept = _thread_usage(), True
                    time.sleep(period / _NS)
                    woke_ns = clock()
        except BaseException as exc:   # noqa: BLE001 (reported, and it ends the node)
            if not context.ok() or self._stop.is_set():
                return   # shut down mid-batch
            self.failure = exc
            self._node.get_logger().fatal(f'the sampling thread failed, stopping the '
                                          f'{self._node.get_name()}: {type(exc).__name__}: '
                                          f'{exc}')
            context.try_shutdown()

    def _warn_behind(self) -> None:
        if self.behind_warning is None:
            self.behind_warning = (
                f'the {self._node.get_name()} cannot keep up with control_period '
                f'{self._period_ns / 1e6:g} ms: {MAX_BEHIND} samples in a row were due before '
                'the previous one was out; samples are published late, in batches. Use a '
                'longer control_period, or mode:=fast')
            self._node.get_logger().warning(self.behind_warning)

    def _set_priority(self) -> None:
        """SCHED_FIFO at ``priority`` for the calling thread, or a warning."""
        error = raise_thread(self._priority)
        if error is not None:
            self.priority_warning = realtime_refusal(
                'the sampling thread', self._priority, error, 'realtime_priority',
                'samples may be published late')
            self._node.get_logger().warning(self.priority_warning)


def _name_os_thread(name: str) -> None:
    """Give the calling thread ``name`` (15 bytes at most) in the kernel's eyes, as ``top -H``,
    ``ps -L`` and ``/proc/<pid>/task/<tid>/comm`` show it (Python's thread names are its own)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_NAME, ctypes.c_char_p(name.encode()[:15]), 0, 0, 0)
    except (OSError, AttributeError):
        pass


def _thread_usage() -> tuple[int, int, int, int]:
    """The calling thread's (CPU time [ns], voluntary, involuntary context switches, page
    faults)."""
    u = resource.getrusage(resource.RUSAGE_THREAD)
    return (int((u.ru_utime + u.ru_stime) * 1e9), u.ru_nvcsw, u.ru_nivcsw,
            u.ru_minflt + u.ru_majflt)


def collect_young() -> None:
    """With automatic collection off (:func:`spin_process`), collect the youngest
    generations once they hold what Python's default thresholds would have collected at
    (700 new objects; every 10th pass also generation 1, every 100th all the unfrozen
    objects, so cyclic garbage is still freed). Objects made after start-up that
    live on (commands kept, statistics) are few, so the passes are short (the trace times
    them) and the oldest generation, frozen at start-up, is never scanned."""
    if gc.isenabled():
        return
    young, middle, old = gc.get_count()
    if young >= GC_YOUNG:
        gc.collect(2 if old >= GC_MIDDLE else 1 if middle >= GC_MIDDLE else 0)


def lock_memory() -> bool:
    """``mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT)``: the process's pages, once
    touched, stay in memory, so neither the sampling thread nor a thread holding the
    interpreter lock waits for a page to come back from disk (code pages of numpy, scipy or
    the middleware evicted while others load the machine). ONFAULT: nothing is faulted in
    ahead (thread stacks stay small). Refused (no CAP_IPC_LOCK, a low ``ulimit -l``), the
    process runs unlocked.

    :returns: whether the memory is locked.
    """
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.mlockall(_MCL_CURRENT | _MCL_FUTURE | _MCL_ONFAULT) == 0
    except (OSError, AttributeError):
        return False


def raise_executor(node: Node, priority: int) -> str | None:
    """Put the calling thread, the one that will spin ``node``'s executor, at SCHED_FIFO
    ``priority`` (the node's ``executor_priority``; 0: leave it) (:mod:`frogleg_ros.ros.priority`).

    :returns: None, or the warning logged when it was refused.
    """
    error = raise_thread(priority)
    if error is None:
        return None
    warning = realtime_refusal(
        f'the executor thread of {node.get_name()}', priority, error, 'executor_priority',
        "a stop's or preemption's replacement may reach the plant after its handoff (then "
        'planned again with a longer lead)')
    node.get_logger().warning(warning)
    return warning


def spin_process(node: Node, realtime: bool = False, priority: int = 0) -> None:
    """Spin with the events executor where rclpy has it (Jazzy: experimental): in fast mode
    its 1 kHz timer wakes within ~0.2 ms, where the wait-set executor's overhead makes a
    steady 1 kHz timer miss periods. In realtime mode the executor serves only commands and
    parameters (the sampling thread does the rest). The trajectory generator spins with it
    too: its 1 kHz joint_states cost about half as much CPU as with the wait-set executor.
    So does the compensator: a reference reaches its callback in ~0.5 ms where the wait-set
    executor took ~0.9 ms (median, bench_latency's goals, the plant in realtime mode).

    ``spin_once`` with a timeout, in a loop: the events executor's untimed ``spin_once``
    (what ``rclpy.spin`` calls) does not return when SIGINT/SIGTERM shut the context down.

    :param realtime: the process has a realtime sampling thread: the cyclic collector's
        passes are left to it (:func:`collect_young`, between samples) and the memory is
        locked (:func:`lock_memory`). The middleware's threads stay at normal priority
        whatever the sampling thread's is, so that a realtime plant never takes the CPU from
        the nodes it serves.
    :param priority: SCHED_FIFO priority for the thread that spins (this one), raised before
        the executor is built so that the executor's own timer thread inherits it
        (:func:`raise_executor`; 0: normal scheduling). The middleware's threads keep theirs.
    """
    # everything built so far lives as long as the process: keep it out of the cyclic
    # collector, whose full passes over it took ~10 ms (a late sample each time)
    gc.collect()
    gc.freeze()
    sys.setswitchinterval(SWITCH_INTERVAL)
    raise_executor(node, priority)
    if realtime:
        # a pass runs on whichever thread allocates, holding the interpreter lock: the
        # sampling thread runs them itself, between samples (collect_young)
        gc.disable()
        lock_memory()
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        rclpy.spin(node)
    else:
        executor = EventsExecutor(context=node.context)
        executor.add_node(node)
        try:
            while node.context.ok():
                executor.spin_once(timeout_sec=0.1)
        finally:
            executor.remove_node(node)
