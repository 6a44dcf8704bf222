"""Before/after comparison of lambdacirc's numerical outputs.

    python scripts/compare_outputs.py dump OUT.npz          (lambdacirc installed)
    python scripts/compare_outputs.py compare OLD.npz NEW.npz

``dump`` evaluates every quantity below (products, solves, spectra, powers, dynamics, Toeplitz
solves, preconditioners, ParaDiag, the paper figures' arrays, presets and sweep rows) on fixed
inputs and writes them to one .npz. ``compare`` prints one row per stored array: bit-identical,
or the largest relative difference against the quantity's tolerance, a dtype change
(complex128 → float64 with equal values is reported, not failed), a changed shape, string or
error; it exits 1 when anything differs beyond its tolerance or is missing.

The quantities are in ``scripts/compare_quantities.py``: each one small function
(``@quantity``) that calls the public API and returns a dict of arrays, so when a keyword or a
result type changes only that function changes. A call that raises is stored as its error message, so an error appearing or going
away is reported too.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any, Dict, List, Tuple

import numpy as np

from compare_quantities import QUANTITIES

NONE = "<None>"
ERROR = "<error> "


def _error(exc: BaseException) -> str:
    return f"{ERROR}{type(exc).__name__}: {exc}"


def _encode(v: Any) -> np.ndarray:
    """A value as an array np.savez can store without pickling."""
    if v is None:
        return np.array(NONE)
    if isinstance(v, str):
        return np.array(v)
    if hasattr(v, "first_row") and hasattr(v, "lam"):  # an operator: its defining data
        return np.asarray(v.first_row)
    if isinstance(v, (list, tuple)) and not v:
        return np.zeros(0)
    a = np.asarray(v)
    if a.dtype == object:
        return np.array(repr(v))
    return a


def dump(path: str) -> int:
    import lambdacirc as lc

    arrays: Dict[str, np.ndarray] = {"__meta__/version": np.array(lc.__version__),
                                     "__meta__/numpy": np.array(np.__version__)}
    for name, (f, _, _) in QUANTITIES.items():
        try:
            values = f()
        except Exception as exc:
            arrays[name] = np.array(_error(exc))
            print(f"{name}: {_error(exc)}", file=sys.stderr)
            continue
        for k, v in values.items():
            try:
                arrays[f"{name}/{k}"] = _encode(v)
            except Exception as exc:  # noqa: BLE001 - stored and reported by compare
                arrays[f"{name}/{k}"] = np.array(_error(exc))
        print(f"{name}: {len(values)} arrays", file=sys.stderr)
    np.savez_compressed(path, **arrays)
    print(f"{len(arrays)} arrays -> {path}", file=sys.stderr)
    return 0


def _tolerance(key: str) -> float:
    entry = QUANTITIES.get(key.split("/", 1)[0])
    return entry[1] if entry else 0.0


def _max_rel(a: np.ndarray, b: np.ndarray) -> float:
    """max|b − a| / max|a| over the finite entries (the ∞-norm relative difference; an array
    of zeros compared absolutely); inf when the non-finite entries differ."""
    a = a.astype(np.complex128).ravel()
    b = b.astype(np.complex128).ravel()
    fa, fb = np.isfinite(a), np.isfinite(b)
    if not np.array_equal(fa, fb):
        return math.inf
    nf = ~fa
    if nf.any():  # inf and nan entries must be the same (nan == nan here)
        same = (a[nf] == b[nf]) | (np.isnan(a[nf]) & np.isnan(b[nf]))
        if not same.all():
            return math.inf
    a, b = a[fa], b[fa]
    if a.size == 0:
        return 0.0
    scale = np.max(np.abs(a))
    diff = np.max(np.abs(b - a))
    return float(diff / scale) if scale > 0 else float(diff)


def _bit_identical(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def compare_one(key: str, a: np.ndarray, b: np.ndarray) -> Tuple[bool, str]:
    """(ok, the row's verdict) for one array of OLD (a) and NEW (b)."""
    if _bit_identical(a, b):
        return True, "bit-identical"
    text_a, text_b = a.dtype.kind == "U", b.dtype.kind == "U"
    if text_a or text_b:
        if text_a and text_b and a.shape == b.shape and np.array_equal(a, b):
            return True, "equal"
        return False, f"DIFFERS: {_show(a)} -> {_show(b)}"
    if a.shape != b.shape:
        return False, f"DIFFERS: shape {a.shape} -> {b.shape}"
    dtype = ""
    if a.dtype != b.dtype:
        dtype = f"dtype: {a.dtype} → {b.dtype}, "
    if a.dtype.kind in "biu" and b.dtype.kind in "biu":
        if np.array_equal(a, b):
            return True, f"{dtype}values equal"
        return False, f"{dtype}DIFFERS: integers {_show(a)} -> {_show(b)}"
    rel = _max_rel(a, b)
    tol = _tolerance(key)
    if rel == 0.0:
        return True, f"{dtype}values equal"
    verdict = f"{dtype}max rel. difference {rel:.2e} (tolerance {tol:.0e})"
    if rel <= tol:
        return True, verdict
    return False, "DIFFERS: " + verdict


def _show(a: np.ndarray) -> str:
    s = np.array2string(a, threshold=6, max_line_width=120) if a.ndim else str(a[()])
    return s if len(s) < 160 else s[:157] + "..."


def compare(old_path: str, new_path: str) -> int:
    old = np.load(old_path)
    new = np.load(new_path)
    bad = 0
    keys = [k for k in old.files if not k.startswith("__meta__/")]
    width = max((len(k) for k in keys), default=10)
    print(f"old: lambdacirc {old['__meta__/version']}, new: lambdacirc {new['__meta__/version']}")
    counts: Dict[str, int] = {}
    for k in keys:
        if k not in new.files:
            ok, verdict = False, "DIFFERS: missing in NEW"
        else:
            ok, verdict = compare_one(k, old[k], new[k])
        bad += not ok
        if not ok:
            tag = "beyond tolerance"
        elif verdict in ("bit-identical", "equal"):
            tag = "bit-identical"
        else:
            tag = "within tolerance" if "max rel." in verdict else "values equal"
        counts[tag] = counts.get(tag, 0) + 1
        if verdict.startswith("dtype:"):
            counts["of them with a dtype change"] = counts.get("of them with a dtype change", 0) + 1
        print(f"{k:<{width}}  {verdict}")
    for k in new.files:
        if k not in old.files and not k.startswith("__meta__/"):
            print(f"{k:<{width}}  new in NEW (not compared)")
    order = ["bit-identical", "values equal", "within tolerance", "beyond tolerance",
             "of them with a dtype change"]
    summary = ", ".join(f"{counts[k]} {k}" for k in order if k in counts)
    print(f"{len(keys)} arrays: {summary}")
    return 1 if bad else 0


def main(argv: List[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("dump", help="evaluate every quantity and write OUT.npz")
    d.add_argument("out")
    c = sub.add_parser("compare", help="compare two dumps; exit 1 on a difference")
    c.add_argument("old")
    c.add_argument("new")
    sub.add_parser("list", help="the quantities and their tolerances")
    a = p.parse_args(argv)
    if a.cmd == "dump":
        return dump(a.out)
    if a.cmd == "compare":
        return compare(a.old, a.new)
    for name, (_, tol, why) in QUANTITIES.items():
        print(f"{name:<26} tol {tol:.0e}  {why}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
