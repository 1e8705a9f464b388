"""Both cores for independent work, with results that do not depend on the number of workers.

Two tools:

* :class:`RowPool` evaluates a batched row function (an (N, d) array in, one value per row
  out, for the objective and the violation of a search) over a batch split into chunks: this
  process takes the first, forked workers the others. The split depends on N only
  (:func:`chunk_bounds`), never on the number of workers, and with one worker the same chunks
  are evaluated one after the other, so a search gives byte-identical results on any number of
  workers.
* :func:`map_ordered` runs independent jobs (e.g. simulations) on this process and forked
  helpers and returns their results in job order (:func:`run_jobs` for argument-less jobs).
* :class:`Background` runs jobs in one forked process while this process does other work.

Workers are forked, so they inherit the functions (closures included) instead of receiving
them pickled; only arrays and results cross the process boundary. The number of workers is
``CADGEN_WORKERS`` if set, else the cores this process may use, at most MAX_WORKERS.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import queue
import resource
import signal
import time
from typing import Callable, Sequence

import numpy as np

MAX_WORKERS = 2
MAX_CHUNKS = 2  # a batch is split into at most this many chunks (one per worker: each call of
# the kinetic objective costs about 1.6 ms of fixed overhead) ...
MIN_CHUNK_ROWS = 32  # ... of at least this many rows



def default_workers() -> int:
    """CADGEN_WORKERS, else the usable cores (at most MAX_WORKERS); 1 inside a worker process
    (a pool's workers cannot have children of their own)."""
    if mp.current_process().daemon:
        return 1
    env = os.environ.get("CADGEN_WORKERS", "").strip()
    if env:
        try:
            return max(int(env), 1)
        except ValueError:
            return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not every platform has sched_getaffinity
        cores = os.cpu_count() or 1
    return max(1, min(cores, MAX_WORKERS))


def chunk_bounds(n_rows: int) -> list[tuple[int, int]]:
    """Row ranges of a batch of ``n_rows``: a function of n_rows only."""
    chunks = max(1, min(MAX_CHUNKS, math.ceil(n_rows / MIN_CHUNK_ROWS)))
    edges = [round(i * n_rows / chunks) for i in range(chunks + 1)]
    return [(a, b) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def _worker_init() -> None:
    """Forked workers drop the parent's signal handlers: SIGTERM (how a pool is shut down) ends
    them at once, and SIGINT is the parent's to handle (it cleans up and stops the pool)."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class RowPool:
    """Evaluate ``fn(X) -> tuple of (N,) arrays`` chunk by chunk, on ``workers`` processes.

    Chunk i of a batch goes to process i mod workers (process 0 is this one). Each helper is a
    forked process with its own pipe: this process writes a helper's chunks to its pipe, evaluates
    its own, then reads the helpers' results. No pool with handler threads: such a thread must
    win the GIL from this (busy) process's main thread before a chunk even leaves, which can take
    the interpreter's whole switch interval (5 ms, as long as a chunk's evaluation), so the helper
    started late and the two cores were hardly ever busy at once."""

    def __init__(self, fn: Callable[[np.ndarray], tuple], workers: int | None = None):
        self.fn = fn
        self.workers = default_workers() if workers is None else max(int(workers), 1)
        if mp.current_process().daemon:
            self.workers = 1
        self._helpers: list = []  # (process, connection)

    def __enter__(self) -> "RowPool":
        if self.workers > 1:
            ctx = mp.get_context("fork")
            try:
                for _ in range(self.workers - 1):
                    here, there = ctx.Pipe(duplex=True)
                    # The helper closes every pipe end of this process it inherited by the fork
                    # (its own pipe's and the earlier helpers'): else, once this process dies
                    # (SIGKILL), its pipe still has a writer and the helper waits for ever.
                    ours = [here, *(c for _p, c in self._helpers)]
                    proc = ctx.Process(target=_row_helper_main, args=(self.fn, there, ours), daemon=True)
                    proc.start()
                    there.close()
                    self._helpers.append((proc, here))
            except BaseException:
                self.close()
                raise
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        for proc, conn in self._helpers:
            try:
                conn.send(None)  # the helper's sign to end
            except OSError:
                pass
            conn.close()
        for proc, _conn in self._helpers:
            proc.join(timeout=1.0)
            if proc.is_alive():
                proc.terminate()
                proc.join()
        self._helpers = []

    def __call__(self, X: np.ndarray) -> tuple:
        parts = [X[a:b] for a, b in chunk_bounds(len(X))]
        procs = 1 + len(self._helpers)
        if procs == 1 or len(parts) == 1:
            results = [self.fn(p) for p in parts]
        else:
            sent = {}  # chunk index -> the helper that evaluates it
            for i in range(len(parts)):
                if i % procs:
                    conn = self._helpers[i % procs - 1][1]
                    conn.send(parts[i])
                    sent[i] = conn
            results = [None] * len(parts)
            for i in range(0, len(parts), procs):
                results[i] = self.fn(parts[i])
            failure = None
            for i, conn in sent.items():  # read every answer, so no pipe is left out of step
                try:
                    ok, out = conn.recv()
                except EOFError:
                    ok, out = False, RuntimeError("a row worker ended without its results")
                if ok:
                    results[i] = out
                elif failure is None:
                    failure = out
            if failure is not None:
                raise failure
        return tuple(np.concatenate([np.asarray(r[k], dtype=float) for r in results])
                     for k in range(len(results[0])))


def _send(conn, message: tuple, what: str) -> None:
    """Send a helper's (ok, payload) to its parent; a payload that does not pickle becomes an
    error that says what could not be sent, so the parent raises instead of waiting."""
    try:
        conn.send(message)
    except Exception as exc:  # an unpicklable result or error
        conn.send((False, RuntimeError(f"{what} could not be sent: {exc!r}")))


def _row_helper_main(fn: Callable, conn, inherited: Sequence = ()) -> None:
    """A RowPool helper: evaluate each chunk that arrives and send (True, result) or (False,
    error) back, until None (or the pipe's end: the parent closed it or died) arrives.
    ``inherited`` are the parent's pipe ends this fork copied; closed first, so that the parent's
    death is seen as the pipe's end."""
    for end in inherited:
        end.close()
    _worker_init()
    while True:
        try:
            X = conn.recv()
        except (EOFError, OSError):
            return
        if X is None:
            return
        try:
            message = (True, fn(X))
        except Exception as exc:  # handed to the parent, which raises it
            message = (False, exc)
        _send(conn, message, "a row chunk's result")


def map_ordered(fn: Callable, jobs: Sequence, workers: int | None = None) -> list:
    """[fn(job) for job in jobs], the jobs spread over ``workers`` processes; results in job order.

    This process is one of them: it forks ``workers - 1`` helpers, each helper takes one of the
    first jobs (so those, the slowest when the caller sorts them, start at once, and a job this
    process must not run itself, such as an OpenGL render, goes first), then every process takes
    the next job not yet taken until none is left. One process fewer than a pool with the caller
    waiting: less memory, and no core idle while the caller waits. The results do not depend on
    who ran which job. A job's error is raised here (the first by job order among those that
    failed in the helpers), after the helpers are stopped."""
    workers = default_workers() if workers is None else max(int(workers), 1)
    if workers <= 1 or mp.current_process().daemon or len(jobs) <= 1:
        return [fn(job) for job in jobs]
    jobs = list(jobs)
    ctx = mp.get_context("fork")
    helpers_n = min(workers, len(jobs)) - 1
    taken = ctx.Value("l", helpers_n)  # the next job not yet taken; helper h starts with job h
    done = ctx.Queue()  # a helper's put does not wait for this process to read
    helpers = [ctx.Process(target=_helper_main, args=(fn, jobs, h, taken, done), daemon=True)
               for h in range(helpers_n)]
    results: dict[int, tuple[bool, object]] = {}
    try:
        for helper in helpers:
            helper.start()
        while (i := _take(taken)) < len(jobs):
            results[i] = (True, fn(jobs[i]))
        while len(results) < len(jobs):
            try:
                i, ok, out = done.get(timeout=1.0)
            except queue.Empty:
                if not any(h.is_alive() for h in helpers) and done.empty():
                    codes = [h.exitcode for h in helpers]
                    raise RuntimeError(f"a worker ended without its results (exit codes {codes})") from None
                continue
            results[i] = (ok, out)
    finally:
        for helper in helpers:
            if helper.is_alive():
                helper.terminate()
            helper.join()
    for i in range(len(jobs)):
        ok, out = results[i]
        if not ok:
            raise out
    return [results[i][1] for i in range(len(jobs))]


def _take(taken) -> int:
    """The next job's index, taken atomically (shared by this process and its helpers)."""
    with taken.get_lock():
        i = taken.value
        taken.value = i + 1
    return i


def _helper_main(fn: Callable, jobs: list, first: int, taken, done) -> None:
    """A map_ordered helper: job ``first``, then the next job not yet taken, until none is left;
    sends (index, True, result) or (index, False, error) for each."""
    _worker_init()
    i = first
    while i < len(jobs):
        try:
            message = (i, True, fn(jobs[i]))
        except Exception as exc:  # handed to the parent, which raises it
            message = (i, False, exc)
        try:
            done.put(message)
        except Exception as exc:  # an unpicklable result or error: say what it was
            done.put((i, False, RuntimeError(f"job {i}'s result could not be sent: {exc!r}")))
        i = _take(taken)


def run_jobs(jobs: Sequence[Callable], workers: int | None = None) -> list:
    """[job() for job in jobs] on forked workers (see :func:`map_ordered`); only the jobs' indices
    cross the process boundary, so a job may hold anything (solids, closures). Put the slowest
    jobs first: a free worker takes the next one."""
    jobs = list(jobs)
    return map_ordered(lambda i: jobs[i](), list(range(len(jobs))), workers)


def _cpu_s() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    return own.ru_utime + own.ru_stime


class Background:
    """Jobs that run in one forked process while this process carries on with other work.

    ``results()`` waits for them and returns their results in job order (or raises the first
    job's error); ``wall_s`` and ``cpu_s`` are then the time from the start to the last job's end
    and the CPU the jobs used. This process keeps working, so the jobs get one process of the
    :func:`default_workers`; with a single worker (or inside a worker) they run at once, here.
    The process is a plain fork with a pipe (no pool): a pool's helper threads, alive while this
    process forks other workers, can leave those workers a lock that is never released. Use as a
    context manager, so that an error or an interrupt stops the process.

    ``nice`` (> 0) lowers the process's scheduling priority: work nothing waits for yet (the
    pictures only the report shows) then takes a core only when the pipeline's own processes
    leave it idle, instead of halving a search's share of the two cores."""

    def __init__(self, jobs: Sequence[Callable], workers: int | None = None, *, nice: int = 0):
        self._jobs = list(jobs)
        workers = default_workers() if workers is None else max(int(workers), 1)
        self._proc = self._conn = None
        self._t0 = time.perf_counter()
        self.wall_s = self.cpu_s = 0.0
        if workers < 2 or mp.current_process().daemon or not self._jobs:
            c0 = _cpu_s()
            self._results = [job() for job in self._jobs]
            self.wall_s, self.cpu_s = time.perf_counter() - self._t0, _cpu_s() - c0
            return
        ctx = mp.get_context("fork")
        self._conn, child = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=_background_main, args=(self._jobs, child, nice), daemon=True)
        self._proc.start()
        child.close()

    def __enter__(self) -> "Background":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def results(self) -> list:
        if self._proc is not None:
            try:
                ok, payload = self._conn.recv()
            except EOFError:
                raise RuntimeError(f"background worker ended without a result (exit code "
                                   f"{self._proc.exitcode})") from None
            finally:
                self.close()
            if not ok:
                raise payload
            self._results = [r for r, _end, _cpu in payload]
            self.wall_s = max(end for _r, end, _cpu in payload) - self._t0
            self.cpu_s = sum(cpu for _r, _end, cpu in payload)
        return self._results

    def close(self) -> None:
        if self._proc is not None:
            if self._proc.is_alive():
                self._proc.terminate()
            self._proc.join()
            self._conn.close()
            self._proc = self._conn = None


def _background_main(jobs: list, conn, nice: int = 0) -> None:
    """A Background's process: run the jobs in order, send (True, [(result, end, cpu)]) or
    (False, the first error). ``nice`` > 0 lowers its priority (os.nice)."""
    _worker_init()
    if nice > 0:
        os.nice(nice)
    try:
        out = []
        for job in jobs:
            c0 = _cpu_s()
            result = job()
            out.append((result, time.perf_counter(), _cpu_s() - c0))
        message = (True, out)
    except Exception as exc:  # handed to the parent, which raises it
        message = (False, exc)
    _send(conn, message, "background job result")
    conn.close()
