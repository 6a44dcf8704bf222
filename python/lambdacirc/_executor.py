"""Mapping chunks over any ``concurrent.futures.Executor`` (process pools, distributed's
``Client.get_executor()``): how many workers it has, the chunk size argument, and the results
in chunk order with the error of the first failed chunk, within a bounded wait. Shared by
``lambdacirc.sweep`` and ``lambdacirc.paradiag``."""

from __future__ import annotations

import concurrent.futures as cf
import math
import numbers
import operator
import os
import time
from typing import Any, Callable, List, Optional, Sequence

# A distributed cluster left without any worker for this many seconds while chunks are
# pending is an error: with no worker the scheduler keeps the tasks forever. The grace lets
# an adaptive cluster start its workers.
NO_WORKERS_GRACE = 30.0
# How often the wait looks at the executor's workers (seconds).
POLL = 0.5


class ExecutorError(RuntimeError):
    """The executor failed to run a chunk (its worker died, the cluster was closed, no worker
    is left, or the wait timed out); the message names the chunk."""


def workers(executor: cf.Executor) -> int:
    """The number of workers of ``executor`` as far as it says (concurrent.futures' pools,
    distributed's ClientExecutor), else the number of CPUs."""
    k = getattr(executor, "_max_workers", None)
    if isinstance(k, int) and k > 0:
        return k
    client = getattr(executor, "_client", None)
    if client is not None:
        try:
            k = sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values())
        except Exception:  # a client that cannot say: fall back on the CPU count
            k = 0
        if k > 0:
            return k
    return os.cpu_count() or 1


def chunksize_arg(chunksize: Any) -> Optional[int]:
    """``chunksize`` as a positive int (None stays None): any integral type
    (``operator.index``: int, numpy integers); TypeError for bool, float and other types,
    ValueError for values < 1."""
    if chunksize is None:
        return None
    if isinstance(chunksize, bool) or type(chunksize).__name__ == "bool_":
        raise TypeError("chunksize must be an integer, got a bool")
    try:
        k = operator.index(chunksize)
    except TypeError:
        raise TypeError(f"chunksize must be an integer, got {type(chunksize).__name__}") from None
    if k < 1:
        raise ValueError(f"chunksize must be a positive integer, got {k}")
    return k


def timeout_arg(timeout: Any) -> Optional[float]:
    """``timeout`` as seconds > 0 (None: no limit); TypeError for non-numbers and bool."""
    if timeout is None:
        return None
    if isinstance(timeout, bool) or not isinstance(timeout, numbers.Real):
        raise TypeError(f"timeout must be a number of seconds or None, got "
                        f"{type(timeout).__name__}")
    t = float(timeout)
    if not (t > 0) or math.isnan(t):
        raise ValueError(f"timeout must be > 0 seconds (or None), got {timeout!r}")
    return t


def _workerless(executor: Optional[cf.Executor]) -> Optional[bool]:
    """Whether a distributed executor's cluster has no worker (None: it cannot say, or it is
    not distributed's)."""
    client = getattr(executor, "_client", None)
    if client is None:
        return None
    try:
        return len(client.scheduler_info()["workers"]) == 0
    except Exception:  # the scheduler does not answer: the futures report that themselves
        return None


def submit(executor: cf.Executor, calls: Sequence[Sequence[Any]],
           describe: Callable[[int], str] = lambda i: f"chunk {i}") -> List["cf.Future[Any]"]:
    """``executor.submit(*call)`` for every call, in order. An executor that refuses a task
    (shut down, its client or cluster closed) is an :class:`ExecutorError` naming the chunk,
    chained to the executor's error; the tasks already submitted are cancelled."""
    futures: List["cf.Future[Any]"] = []
    for i, call in enumerate(calls):
        try:
            futures.append(executor.submit(*call))
        except Exception as e:
            for f in futures:
                f.cancel()
            raise ExecutorError(f"{describe(i)} could not be submitted to its executor: "
                                f"{type(e).__name__}: {e}") from e
    return futures


def gather(futures: List["cf.Future[Any]"], executor: Optional[cf.Executor] = None,
           timeout: Optional[float] = None,
           describe: Callable[[int], str] = lambda i: f"chunk {i}") -> List[Any]:
    """The results in order. On failure, the error of the first failed chunk in chunk order
    (every chunk before it is awaited, so the error is that of the first bad input whatever
    order chunks finish in); the others are cancelled.

    The chunk's own errors (ValueError, TypeError, MemoryError, LinAlgError, ...) are raised
    as they are; a failure of the executor itself (a cancelled future, distributed's
    KilledWorker or CommClosedError, a broken process pool) is raised as
    :class:`ExecutorError` naming the chunk (``describe(i)``) and chained to the cause. The
    wait is bounded: no chunk finished within ``timeout`` seconds of the previous one (None:
    no limit), or a distributed cluster without workers for ``NO_WORKERS_GRACE`` seconds,
    is an ExecutorError naming the first unfinished chunk."""
    try:
        _wait(futures, executor, timeout, describe, stop_at_failure=True)
        failed = [i for i, f in enumerate(futures) if _failed(f)]
        if failed:
            # Every chunk before the first failed one, so that the error is the first in
            # chunk order (the same bounded wait: those chunks may be stuck too).
            _wait(futures[:failed[0]], executor, timeout, describe, stop_at_failure=False)
            for i, f in enumerate(futures[:failed[0] + 1]):
                if _failed(f):
                    _raise(f, describe(i))
        return [_result(f, describe(i)) for i, f in enumerate(futures)]
    finally:
        for f in futures:
            f.cancel()


def _wait(futures: Sequence["cf.Future[Any]"], executor: Optional[cf.Executor],
          timeout: Optional[float], describe: Callable[[int], str],
          stop_at_failure: bool) -> None:
    """Until every future is done (or, with ``stop_at_failure``, one failed), looking every
    ``POLL`` seconds at the progress and at the executor's workers (see ``gather``)."""
    pending = set(futures)
    last = time.monotonic()
    idle_since: Optional[float] = None
    while pending:
        step = POLL if timeout is None else min(POLL, max(0.0, last + timeout - time.monotonic()))
        done, pending = cf.wait(pending, timeout=step, return_when=cf.FIRST_EXCEPTION)
        now = time.monotonic()
        if done:
            last = now
        if not pending or (stop_at_failure and any(_failed(f) for f in done)):
            return
        if timeout is not None and now - last >= timeout:
            i = _first_unfinished(futures)
            raise ExecutorError(f"{describe(i)} did not finish within timeout = {timeout:g} s "
                                "of the previous result (its executor made no progress)")
        if _workerless(executor):
            idle_since = now if idle_since is None else idle_since
            if now - idle_since >= NO_WORKERS_GRACE:
                i = _first_unfinished(futures)
                raise ExecutorError(
                    f"{describe(i)} cannot run: the executor's cluster has had no workers for "
                    f"{NO_WORKERS_GRACE:g} s (they retired or died); start workers or use "
                    "another executor")
        else:
            idle_since = None


def _failed(f: "cf.Future[Any]") -> bool:
    return f.done() and (f.cancelled() or f.exception() is not None)


def _first_unfinished(futures: Sequence["cf.Future[Any]"]) -> int:
    return next((i for i, f in enumerate(futures) if not f.done()), len(futures) - 1)


# The chunks' own errors: raised unchanged (their messages name the bad input).
_OWN = (ValueError, TypeError, ArithmeticError, MemoryError, LookupError, AssertionError)


def _raise(f: "cf.Future[Any]", what: str) -> None:
    if f.cancelled():
        raise ExecutorError(f"{what} was cancelled by its executor (was it shut down?)")
    e = f.exception()
    assert e is not None
    if isinstance(e, _OWN) or type(e).__module__.startswith("numpy"):
        raise e
    raise ExecutorError(f"{what} failed on its executor: {type(e).__name__}: {e}") from e


def _result(f: "cf.Future[Any]", what: str) -> Any:
    if _failed(f):
        _raise(f, what)
    return f.result()
