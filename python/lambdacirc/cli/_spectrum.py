"""``lambdacirc spectrum``: the eigenvalues, dominant modes and asymptotic summary of an
operator, as text or JSON."""

from __future__ import annotations

import cmath
import json

import numpy as np

import lambdacirc as lc

from .._format import asymptotics_dict, complex_pair, complex_text, jsonable
from ..scenario import random_polygon
from ._common import interruptible, operator_from_args
from ._exit import EXIT_OK

def run_spectrum(parser, args):
    op, tm, p0, desc = operator_from_args(parser, args)
    if p0 is None and args.seed is not None:
        p0 = random_polygon(op.n, args.seed)
    eig = np.asarray(interruptible(op.eigenvalues))
    try:
        a = interruptible(lc.asymptotics, op, p0=p0, time=tm)
    except ValueError as exc:
        a, err = None, str(exc)
    if args.json:
        out = {"operator": desc, "n": op.n, "lam": complex_pair(op.lam), "time": tm,
               "eigenvalues": [complex_pair(m) for m in eig],
               "asymptotics": None if a is None else asymptotics_dict(a)}
        if a is None:
            out["error"] = err
        print(json.dumps(jsonable(out), indent=1))
        return EXIT_OK
    print(f"{desc}, {tm} time")
    print(f"{'l':>3}  {'mu_l':>30}  {'|mu|':>10}  {'arg mu':>10}  {'Re mu':>10}")
    dom = set(a.dominant_modes) if a is not None else set()
    for l, m in enumerate(eig):
        mark = " *" if l in dom else ""
        print(f"{l:>3}  {complex_text(m, 8):>30}  {abs(m):10.6g}  {cmath.phase(m):10.6g}  "
              f"{m.real:10.6g}{mark}")
    if a is None:
        print(f"asymptotics: not available ({err})")
        return EXIT_OK

    def show(b, indent=""):
        rate_kind = "|μ| per step" if b.time == "discrete" else "Re μ per unit time"
        print(f"{indent}dominant modes: {list(b.dominant_modes)} (μ = "
              + ", ".join(complex_text(m, 6) for m in b.dominant_eigenvalues) + ")")
        print(f"{indent}next modes: {list(b.next_modes)}")
        print(f"{indent}rate: {b.rate:.8g} ({rate_kind}); rotation {b.rotation:.6g}; "
              f"gap: {'—' if b.gap is None else format(b.gap, '.6g')}")
        print(f"{indent}convergence: {b.convergence}; formation: {b.formation}")

    show(a)
    if a.limit is not None:
        lim = np.asarray(a.limit)
        if np.allclose(lim, lim[0]):
            print(f"fixed limit: every agent → {complex_text(lim[0], 8)}")
        else:
            print("fixed limit: " + ", ".join(complex_text(z, 6) for z in lim))
    if a.arrival is not None:
        print("arrival (P(t) − limit):")
        show(a.arrival, "  ")
    return EXIT_OK
