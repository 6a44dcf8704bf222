"""Shared pytest configuration for the Python test suite.

The numpy/scipy references (reference.py) make thousands of small BLAS/LAPACK calls.
With OpenBLAS's default thread pool, on a loaded machine with few cores, each small zgemv
can cost ~10 ms of thread hand-off instead of microseconds, which made the suite several
times slower. The references are single-threaded by nature, so pin BLAS to one thread
(before numpy is imported; an explicit setting in the environment wins). lambdacirc's own
parallelism (rayon) is unaffected.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
