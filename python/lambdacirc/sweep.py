"""Parameter sweeps: the asymptotics of a preset over many λ, in Rust, on threads, processes
or a cluster.

``sweep(preset, lams, n=...)`` gives, for every λ, the scalar fields of
``lc.asymptotics(op, p0, time)`` of the preset's operator, bit for bit, as numpy arrays. The
λ are cut into chunks; each chunk is one call into the Rust core, which spreads its λ over
rayon's threads with the GIL released. With ``executor`` (any
``concurrent.futures.Executor``: ``ThreadPoolExecutor``, ``ProcessPoolExecutor``,
``distributed.Client(...).get_executor()``, mpi4py's ``MPIPoolExecutor``) the chunks are
submitted to it and their results concatenated in order; each chunk then runs on one thread
of its worker (the executor provides the parallelism, and nested thread pools would
oversubscribe the cores).

λ = 0 has no eigenbasis and so no asymptotics: its row has ``defined`` False, formation and
convergence ``""``, NaN numbers and no dominant modes (−1), instead of failing the sweep.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
from typing import Any, Dict, List, Optional, Sequence

import numpy as np
import numpy.typing as npt

from ._core import _sweep
from ._executor import chunksize_arg, gather, submit, timeout_arg, workers

__all__ = ["sweep"]

# The labels behind the core's codes (the order of crate::dynamics::FORMATIONS and
# CONVERGENCES); code −1 ("no value") is the last entry, "".
FORMATIONS = ("point", "collinear", "regular_polygon", "ellipse", "spiral", "elliptic_spiral",
              "irregular")
CONVERGENCES = ("converges", "bounded", "diverges")
_FORMATION_LABELS = np.array(FORMATIONS + ("",))
_CONVERGENCE_LABELS = np.array(CONVERGENCES + ("",))
# The fields of one side (the asymptotics, and with prefix "arrival_" its arrival).
_FIELDS = ("formation", "rate", "rotation", "gap", "convergence", "dominant_modes")
# Without an executor, λ per call into the core: large enough that rayon's threads stay busy,
# small enough that Ctrl-C is seen between calls within a fraction of a second.
SERIAL_CHUNK = 4096
# With an executor and no chunksize: this many chunks per worker, so that uneven chunks and
# workers balance out while the per-task overhead stays small.
CHUNKS_PER_WORKER = 4


def _run_chunk(preset: str, lams: npt.ArrayLike, n: int, alpha: Optional[float],
               rotation: Optional[float], time: Optional[str], p0: Optional[npt.ArrayLike],
               offset: int, parallel: bool) -> Dict[str, npt.NDArray[Any]]:
    """One chunk in the core (module level, so that it pickles by reference for processes).
    The core's conversion copies arrays it cannot borrow (e.g. the misaligned buffers of
    Dask's zero-copy deserialisation)."""
    return _sweep(preset, lams, n, alpha=alpha, rotation=rotation, time=time,  # type: ignore[arg-type]
                  p0=p0, offset=offset, parallel=parallel)


def _concat(parts: Sequence[Dict[str, npt.NDArray[Any]]], count: int) -> Dict[str, npt.NDArray[Any]]:
    """The chunks' dicts as one, in order; the dominant modes padded to the widest chunk."""
    out: Dict[str, npt.NDArray[Any]] = {}
    for key in parts[0]:
        if key.endswith("dominant_modes"):
            width = max(p[key].shape[1] for p in parts)
            arr = np.full((count, width), -1, dtype=np.int64)
            row = 0
            for p in parts:
                a = p[key]
                arr[row:row + a.shape[0], :a.shape[1]] = a
                row += a.shape[0]
            out[key] = arr
        else:
            out[key] = np.concatenate([p[key] for p in parts])
    return out


def _labelled(raw: Dict[str, npt.NDArray[Any]], lams: npt.NDArray[Any]) -> Dict[str, npt.NDArray[Any]]:
    """The user's dict: λ first, the codes turned into labels."""
    out: Dict[str, npt.NDArray[Any]] = {"lam": lams, "defined": raw["defined"]}
    for prefix in ("", "arrival_"):
        for f in _FIELDS:
            v = raw[prefix + f]
            if f == "formation":
                v = _FORMATION_LABELS[v]  # code −1 picks the last label, ""
            elif f == "convergence":
                v = _CONVERGENCE_LABELS[v]
            out[prefix + f] = v
    out["has_arrival"] = raw["arrival_convergence"] >= 0
    return out


def sweep(preset: str, lams: npt.ArrayLike, *, n: int, alpha: Optional[float] = None,
          rotation: Optional[float] = None, time: Optional[str] = None,
          p0: Optional[npt.ArrayLike] = None, executor: Optional[cf.Executor] = None,
          chunksize: Optional[int] = None,
          timeout: Optional[float] = None) -> Dict[str, npt.NDArray[Any]]:
    """The asymptotics of ``preset`` ("darboux", "centroid_gathering" with ``alpha``, or
    "cyclic_pursuit" with ``rotation``, default 0) with ``n`` agents at every λ of ``lams``
    (a 1-D array of complex λ), in time ``time`` (default: the preset's own, discrete for
    Darboux and centroid gathering, continuous for cyclic pursuit) from ``p0`` (default: the
    generic amplitudes of ``lc.asymptotics``).

    Returns a dict of arrays of length ``len(lams)``: ``lam`` (complex), ``defined`` (False at
    λ = 0, which has no eigenbasis), and the fields of ``lc.asymptotics`` at each λ:
    ``formation`` and ``convergence`` (str, ``""`` where not defined), ``rate``,
    ``rotation``, ``gap`` (float, NaN where undefined or None), ``dominant_modes`` (int64,
    shape (len(lams), w), each row the modes in increasing order padded with −1, w the most of
    any row); ``has_arrival`` and the same six fields of the arrival (P(t) − limit) prefixed
    ``arrival_`` (``""``/NaN/−1 where there is none). Every value equals the per-λ
    ``lc.asymptotics`` bit for bit, on every path.

    ``executor``: any ``concurrent.futures.Executor``; the λ are cut into chunks of
    ``chunksize`` (default: about four chunks per worker) submitted to it and the results
    concatenated in order. Without it, the chunks run here, each on rayon's threads with the
    GIL released. ``chunksize``: any integer (numpy's too; TypeError for bool and float).
    Errors (ValueError/TypeError/MemoryError) name the index of the λ at which they happen;
    λ-independent errors (n, alpha, rotation, p0) are raised before any work.

    The wait for the executor is bounded: a failure of the executor itself (a worker killed
    more often than distributed retries it, the cluster closed, a broken process pool) is a
    RuntimeError (``lambdacirc._executor.ExecutorError``) naming the chunk and its λ range; so is a
    distributed cluster left with no workers for ``NO_WORKERS_GRACE`` (30) seconds while
    chunks are pending, and, with ``timeout`` (seconds, default None: no limit), no chunk
    finishing within ``timeout`` of the previous one. A task that is retried (distributed
    reruns the chunks of a lost worker) gives the serial results, bit for bit.
    """
    if preset not in ("darboux", "centroid_gathering", "cyclic_pursuit"):
        raise ValueError(f"unknown preset {preset!r} (expected one of darboux, "
                         "centroid_gathering, cyclic_pursuit)")
    try:
        lam = np.asarray(lams, dtype=complex)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"lams must be an array of complex numbers: {exc}") from None
    if lam.ndim != 1:
        raise ValueError(f"lams must be 1-D, got an array of shape {lam.shape}")
    lam = np.ascontiguousarray(lam)
    chunksize = chunksize_arg(chunksize)
    timeout = timeout_arg(timeout)
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise TypeError("executor must be a concurrent.futures.Executor (with submit), got "
                        f"{type(executor).__name__}")
    if p0 is not None:
        p0 = np.ascontiguousarray(p0, dtype=complex)
    alpha = None if alpha is None else float(alpha)
    rotation = None if rotation is None else float(rotation)
    count = lam.shape[0]
    # The λ-independent arguments are checked once, here, on one λ = 1: a bad n fails before
    # any task is sent.
    probe = _run_chunk(preset, np.ones(1, dtype=complex), n, alpha, rotation, time, p0, 0, False)
    if count == 0:
        return _labelled({k: v[:0] for k, v in probe.items()}, lam)
    if chunksize is None:
        per = SERIAL_CHUNK if executor is None else \
            math.ceil(count / (CHUNKS_PER_WORKER * workers(executor)))
        chunksize = max(1, per)
    starts = range(0, count, chunksize)
    parts: List[Dict[str, npt.NDArray[Any]]]
    if executor is None:
        parts = [_run_chunk(preset, lam[s:s + chunksize], n, alpha, rotation, time, p0, s, True)
                 for s in starts]
    else:
        cs = chunksize

        def describe(i: int) -> str:
            return f"chunk {i} (lams[{i * cs}:{min(count, (i + 1) * cs)}])"

        futures = submit(executor, [(_run_chunk, preset, lam[s:s + cs], n, alpha, rotation,
                                     time, p0, s, False) for s in starts], describe)
        parts = gather(futures, executor, timeout, describe)
    return _labelled(_concat(parts, count), lam)
