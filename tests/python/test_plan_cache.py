"""The FFT plan cache's knob: ``plan_cache_budget``, ``set_plan_cache_budget``
and ``plan_cache_bytes``. The cache stays under its budget over many sizes (in a subprocess,
with its own cache), eviction never changes a held operator's products (bit for bit), and a
bad budget raises ValueError or TypeError.
"""

import subprocess
import sys

import numpy as np
import pytest

import lambdacirc as lc


def test_plan_cache_budget():
    budget = lc.plan_cache_budget()
    assert budget == 64 << 20
    try:
        lc.LambdaCirculant(np.ones(4099)) @ np.ones(4099)
        assert 0 < lc.plan_cache_bytes() <= budget
        lc.set_plan_cache_budget(0)
        assert lc.plan_cache_bytes() == 0
        # A held operator keeps its plans through eviction.
        op = lc.LambdaCirculant(np.arange(1.0, 4100.0))
        y = op @ np.ones(4099)
        lc.set_plan_cache_budget(0)
        assert np.array_equal(op @ np.ones(4099), y)
        with pytest.raises(ValueError, match="must be ≥ 0 bytes, got -1"):
            lc.set_plan_cache_budget(-1)
        with pytest.raises(TypeError):
            lc.set_plan_cache_budget(1.5)
    finally:
        lc.set_plan_cache_budget(budget)


def test_many_sizes_stay_under_the_budget():
    # In a subprocess (its own cache): 1000 distinct N under a 4 MiB budget.
    code = (
        "import numpy as np, lambdacirc as lc\n"
        "lc.set_plan_cache_budget(4 << 20)\n"
        "for n in range(33, 4033, 4):\n"
        "    lc.LambdaCirculant(np.ones(n)) @ np.ones(n)\n"
        "    assert lc.plan_cache_bytes() <= 4 << 20\n"
        "print('ok')\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr
