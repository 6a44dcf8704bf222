"""Shared pytest configuration for the Python test suite.

The numpy/scipy references (reference.py) make thousands of small BLAS/LAPACK calls.
With OpenBLAS's default thread pool, on a loaded machine with few cores, each small zgemv
can cost ~10 ms of thread hand-off instead of microseconds, which made the suite several
times slower. The references are single-threaded by nature, so pin BLAS to one thread
(before numpy is imported; an explicit setting in the environment wins). lambdacirc's own
parallelism (rayon) is unaffected.

The `dask_client` fixture is the one local Dask cluster (two worker processes) that the
executor tests of lc.sweep and lc.paradiag share; it is started once per session, on first use.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


import pytest  # noqa: E402  (after the BLAS settings above)


@pytest.fixture(scope="session")
def dask_client():
    """A client of a local Dask cluster of two single-threaded worker processes; the tests
    that use it are skipped when dask.distributed is not installed."""
    distributed = pytest.importorskip(
        "distributed", reason="dask.distributed is not installed (the test extras install it)")
    # The dashboard on a free port (dashboard_address=None still takes 8787).
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0")
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()
