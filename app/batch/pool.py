"""The lab's worker processes: one pool that trials, learning runs and experiments share.

Each kind of job submits through a lane of its own (`WorkerPool.lane`, a
`concurrent.futures.Executor`); a worker that falls free takes the oldest task of the next
lane in turn, round robin. An experiment queues its hundreds of trials at once and a learning
run its K rollouts a period, minutes of work: a trial posted meanwhile waits for one task to
end, not for them all (a shared first-in first-out queue would starve it for the whole
experiment). Every task is small (one trial, one rollout), so a turn is short.

Each worker is a `multiprocessing` process of the spawn context (the server process has
threads; a forked child would inherit the engine thread's locks mid-step) that runs one task
at a time, sent over a pipe, and is watched by a thread of the pool's. A worker that dies
mid-task (killed, out of memory, a crash in native code) fails that task alone with
`WorkerDied`, its pid and exit code, and a new process takes its place for the next task;
the other workers' tasks run on. Stopping the pool terminates the workers, also one mid-task,
through the processes' own `terminate()`: all of it public API of the standard library.
(concurrent.futures' ProcessPoolExecutor has no public way to stop a task mid-run or to say
which worker died and how, and one death breaks it for every task in it.)
"""

from __future__ import annotations

import atexit
import collections
import multiprocessing
import signal
import threading
from collections.abc import Callable
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any

STOP_WAIT_S = 2.0  # how long stopping waits for each terminated worker


def exit_reason(code: int | None) -> str:
    """A process's exit code in words: "killed by SIGKILL", "exit code 1"."""
    if code is None:
        return "exit code unknown"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


class WorkerDied(RuntimeError):
    """A task's worker process ended before the task did: it died (`stopped` false) or the
    pool was stopped (`stopped` true)."""

    def __init__(self, pid: int | None, exitcode: int | None, stopped: bool) -> None:
        self.pid, self.exitcode, self.stopped = pid, exitcode, stopped
        self.reason = exit_reason(exitcode)
        why = "the pool was stopped" if stopped else self.reason
        super().__init__(f"the worker process (pid {pid}) running this task ended: {why}")


class TaskFuture(Future[Any]):
    """A task's future, which also says which worker process runs it (None while queued)."""

    worker_pid: int | None = None


def _serve(conn: Connection) -> None:
    """A worker process: run the tasks that come over the pipe, one at a time, until the
    pipe closes."""
    # Ctrl-C in a terminal reaches the whole process group: the server stops its workers.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            fn, args, kwargs = conn.recv()
        except (EOFError, OSError):
            return
        try:
            reply: tuple[bool, Any] = (True, fn(*args, **kwargs))
        except Exception as e:  # the task's own failure: the caller's future raises it
            reply = (False, e)
        try:
            conn.send(reply)
        except (EOFError, OSError):
            return
        except Exception as e:  # a result or exception that does not pickle
            conn.send((False, RuntimeError(f"{type(e).__name__}: {e}")))


@dataclass
class _Task:
    future: TaskFuture
    fn: Callable[..., Any]
    args: tuple[Any, ...]
    kwargs: dict[str, Any] = field(default_factory=dict)


class Lane(Executor):
    """Where one kind of job submits its tasks to the shared pool. Shutting a lane down
    does nothing: the pool's owner stops the workers."""

    def __init__(self, pool: WorkerPool, name: str) -> None:
        self.pool, self.name = pool, name

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> TaskFuture:
        return self.pool.submit_to(self.name, fn, *args, **kwargs)


class WorkerPool:
    """`workers` spawned processes and the lanes of tasks they take turns over.

    Args:
        workers: processes, started on the first tasks and kept.
    """

    def __init__(self, workers: int = 1) -> None:
        if workers < 1:
            raise ValueError(f"workers: {workers}; at least 1")
        self.workers = workers
        self._ctx = multiprocessing.get_context("spawn")
        self._cond = threading.Condition()
        self._lanes: dict[str, collections.deque[_Task]] = {}
        self._last = ""  # the lane served last
        self._procs: dict[int, Any] = {}  # each slot's live process
        self._closing = False
        self._threads = [
            threading.Thread(target=self._slot, args=(i,), daemon=True, name=f"worker-{i}")
            for i in range(workers)
        ]
        for t in self._threads:
            t.start()
        # Workers are not daemons (a task may start processes of its own): stop them before
        # multiprocessing's exit hook would wait on them forever.
        atexit.register(self.shutdown)

    def lane(self, name: str) -> Lane:
        """The executor for one kind of job; lanes take turns in the order first named."""
        with self._cond:
            self._lanes.setdefault(name, collections.deque())
        return Lane(self, name)

    def submit_to(
        self, lane: str, fn: Callable[..., Any], /, *args: Any, **kwargs: Any
    ) -> TaskFuture:
        """Queue fn(*args, **kwargs) in a lane; it runs in a worker process (fn, its
        arguments and its result must pickle)."""
        fut = TaskFuture()
        with self._cond:
            if self._closing:
                raise RuntimeError("workers: the pool is stopped")
            self._lanes.setdefault(lane, collections.deque()).append(_Task(fut, fn, args, kwargs))
            self._cond.notify()
        return fut

    def pids(self) -> list[int]:
        """The live worker processes' pids."""
        with self._cond:
            return [p.pid for p in self._procs.values() if p.is_alive()]

    def _next(self) -> _Task | None:
        """The next task to run, the lanes taking turns; None once the pool stops."""
        with self._cond:
            while not self._closing:
                names = list(self._lanes)
                start = names.index(self._last) + 1 if self._last in self._lanes else 0
                for name in names[start:] + names[:start]:
                    if self._lanes[name]:
                        self._last = name
                        return self._lanes[name].popleft()
                self._cond.wait()
            return None

    def _start(self, slot: int) -> tuple[Any, Connection] | None:
        """A new worker process for a slot; None once the pool stops (under the lock, so
        that stopping sees every process started)."""
        with self._cond:
            if self._closing:
                return None
            mine, theirs = self._ctx.Pipe()
            proc = self._ctx.Process(target=_serve, args=(theirs,), name=f"grasplab-worker-{slot}")
            proc.start()
            theirs.close()  # the parent keeps its end only: EOF here once the worker dies
            self._procs[slot] = proc
            return proc, mine

    def _slot(self, slot: int) -> None:
        """One worker's keeper: hand it a task, wait for the result or its death."""
        proc: Any = None
        conn: Connection | None = None
        while (task := self._next()) is not None:
            fut = task.future
            if fut.cancelled():
                continue
            if proc is None or conn is None or not proc.is_alive():  # also one died idle
                if conn is not None:
                    conn.close()
                    proc.join(STOP_WAIT_S)
                started = self._start(slot)
                if started is None:
                    fut.cancel()
                    break
                proc, conn = started
            fut.worker_pid = proc.pid  # before it says running: a running task has its pid
            if not fut.set_running_or_notify_cancel():  # cancelled meanwhile
                fut.worker_pid = None
                continue
            if self._run(task, proc, conn):
                continue
            conn.close()
            proc.join(STOP_WAIT_S)
            with self._cond:
                stopped = self._closing
            fut.set_exception(WorkerDied(proc.pid, proc.exitcode, stopped))
            proc = conn = None
        if conn is not None:
            conn.close()  # the worker reads EOF and ends

    def _run(self, task: _Task, proc: Any, conn: Connection) -> bool:
        """Run one task in the worker; False if the worker ended before answering."""
        try:
            conn.send((task.fn, task.args, task.kwargs))
        except (EOFError, OSError):
            return False
        except Exception as e:  # the task does not pickle: the worker never saw it
            task.future.set_exception(e)
            return True
        wait([conn, proc.sentinel])
        try:
            ok, value = conn.recv() if conn.poll() else (None, None)
        except (EOFError, OSError):
            return False
        except Exception as e:  # the reply did not unpickle here
            task.future.set_exception(e)
            return True
        if ok is None:
            return False
        if ok:
            task.future.set_result(value)
        else:
            task.future.set_exception(value)
        return True

    def shutdown(self) -> None:
        """Cancel the queued tasks and stop the workers, also those mid-task (their tasks
        fail with WorkerDied, `stopped`)."""
        with self._cond:
            if self._closing:
                return
            self._closing = True
            for q in self._lanes.values():
                while q:
                    q.popleft().future.cancel()
            self._cond.notify_all()
            procs = list(self._procs.values())
        atexit.unregister(self.shutdown)
        for p in procs:
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(STOP_WAIT_S)
        for t in self._threads:
            t.join(STOP_WAIT_S)
