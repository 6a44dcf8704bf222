"""The installed lambdacirc imports from site-packages, reports Cargo.toml's version, and one
product matches numpy's dense product:

    python scripts/check_install.py PATH/TO/Cargo.toml

Run from a directory outside the source tree (so that the import finds the installed copy).
"""

import re
import sys

import numpy as np

import lambdacirc as lc

cargo = open(sys.argv[1], encoding="utf-8").read()
version = re.search(r'^version\s*=\s*"([^"]+)"', cargo, re.M).group(1)
assert lc.__version__ == version, (lc.__version__, version)
assert "site-packages" in lc.__file__, lc.__file__

n, lam = 64, -0.75 + 0.5j
rng = np.random.default_rng(19)
m = rng.standard_normal(n) + 1j * rng.standard_normal(n)
x = rng.standard_normal(n) + 1j * rng.standard_normal(n)
j, k = np.indices((n, n))
dense = m[(k - j) % n] * np.where(k < j, lam, 1.0)
y = lc.LambdaCirculant(m, lam=lam) @ x
ref = dense @ x
# Both are sums of 64 terms of size ~1: an FFT product and the dense one agree to a few
# hundred ulps of the largest entry.
err = np.max(np.abs(y - ref)) / np.max(np.abs(ref))
assert err < 1e-13, err
print(f"   lambdacirc {lc.__version__} from {lc.__file__}: op @ x matches dense (rel. err {err:.1e})")
