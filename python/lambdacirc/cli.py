"""The ``lambdacirc`` command-line tool (also ``python -m lambdacirc``).

Subcommands
-----------
figures    every figure of Oggier & Bruckstein's paper + summary.md / summary.json (prediction
           from the spectrum vs what the simulation shows); exit 1 if one case disagrees
simulate   one run of a preset or a custom first row; writes .png/.svg/.pdf (three panels),
           .gif (animation), .csv (step,agent,x,y) or .npz (t, positions)
spectrum   eigenvalues, dominant modes and the asymptotic summary (text or --json)
phase-map  limiting formation over a grid of complex λ, shaded by the rate

Positions are complex numbers x + iy. Plotting needs matplotlib (``pip install lambdacirc[plot]``);
the numerical work is done by the Rust core through the ``lambdacirc`` bindings.

Errors and exit status
----------------------
Every argument is checked by its argparse ``type=`` (integers and finite numbers in range,
``--lam``/``--row`` by :func:`parse_complex`, output paths writable with a supported extension),
and how the arguments combine is checked before any work; both are usage errors (exit 2, the
message names the argument and its value). So is a run whose arrays would not fit: the bytes it
holds (trajectory, figure points, GIF frames, operator) are computed from the arguments and
compared with :func:`memory_budget` (physical memory, or ``ulimit -v`` when smaller). A run
whose positions leave the double range (the core refuses the trajectory) is a usage error too,
reported before anything is written, with the steps that fit. ``main``
is the one place that reports errors raised during a run:

====  ===========================================================================
0     success
1     ``figures``: a spectral prediction disagrees with the simulation
2     usage error (argparse), decided before any work
3     I/O error while writing the results (disk full, permission): one line on stderr
4     out of memory during the run (``MemoryError``): one line on stderr
130   interrupted (Ctrl-C, SIGINT): ``lambdacirc: interrupted`` and no traceback
====  ===========================================================================
"""

from __future__ import annotations

import argparse
import ast
import cmath
import csv
import json
import math
import operator
import os
import re
import sys
import time

import numpy as np

import lambdacirc as lc

FORMATIONS = ("point", "collinear", "regular_polygon", "ellipse", "spiral", "elliptic_spiral", "irregular")

# ----------------------------------------------------------------------------------------------
# small utilities
# ----------------------------------------------------------------------------------------------


class Progress:
    """A tiny progress bar on stderr; silent unless stderr is a terminal (and not ``quiet``)."""

    def __init__(self, total, label="", quiet=False, stream=None, width=28):
        self.stream = stream if stream is not None else sys.stderr
        try:
            tty = self.stream.isatty()
        except (AttributeError, ValueError):
            tty = False
        self.enabled = bool(tty and not quiet and total > 0)
        self.total = max(int(total), 1)
        self.label = label
        self.width = width
        self.done = 0
        self.t0 = time.monotonic()
        self._last = -1.0
        self._draw(force=True)

    def update(self, k=1, label=None):
        """Advance by ``k`` items (optionally changing the label)."""
        self.done = min(self.total, self.done + k)
        if label is not None:
            self.label = label
        self._draw()

    def _draw(self, force=False):
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and self.done < self.total and now - self._last < 0.05:
            return
        self._last = now
        frac = self.done / self.total
        fill = int(round(frac * self.width))
        bar = "#" * fill + "-" * (self.width - fill)
        msg = f"\r{self.label[:40]:<40} [{bar}] {self.done}/{self.total} {now - self.t0:5.1f}s"
        self.stream.write(msg)
        self.stream.flush()

    def close(self):
        """Finish the bar (newline)."""
        if self.enabled:
            self.done = self.total
            self._draw(force=True)
            self.stream.write("\n")
            self.stream.flush()
        self.enabled = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}
_UNOPS = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_NAMES = {"pi": math.pi, "e": math.e, "i": 1j, "j": 1j}
_FUNCS = {"exp": cmath.exp, "sqrt": cmath.sqrt, "cos": cmath.cos, "sin": cmath.sin,
          "cis": lambda x: cmath.exp(1j * x), "polar": lambda r, t: r * cmath.exp(1j * t)}
# ln of the largest finite double (≈ 709.78): the bound of a power's log-magnitude
_LOG_MAX = math.log(sys.float_info.max)
# The longest number text accepted: bounds the parse tree (and the evaluation's recursion).
MAX_NUMBER_CHARS = 1000


def _log_abs(z):
    """ln|z| without overflow in |z| (components up to the largest double); −inf for 0."""
    a, b = abs(z.real), abs(z.imag)
    hi, lo = max(a, b), min(a, b)
    if hi == 0:
        return -math.inf
    return math.log(hi) + 0.5 * math.log1p((lo / hi) ** 2)


def _bounded(v, text):
    """Every intermediate value must be a finite double, or an int within the double range:
    then each step is a float operation or a big-int one on at most 1024 bits, so no
    expression can run long or take memory (``9**9**9`` is refused, not computed)."""
    if isinstance(v, int):
        if abs(v) > sys.float_info.max:  # int–float comparison is exact in Python
            raise ValueError(f"{text!r} exceeds the double range (about 1.8e308)")
        return v
    c = complex(v)
    if not (math.isfinite(c.real) and math.isfinite(c.imag)):
        raise ValueError(f"{text!r} exceeds the double range (about 1.8e308)")
    return v


def _power(a, b, text):
    """``a ** b``, refused before it is computed when |a**b| = exp(Re b·ln|a| − Im b·arg a)
    exceeds the largest double (the magnitude comes from the operands alone)."""
    ca, cb = complex(a), complex(b)
    if ca != 0:
        log_mag = cb.real * _log_abs(ca) - cb.imag * cmath.phase(ca)
        if log_mag > _LOG_MAX:
            raise ValueError(f"{text!r} exceeds the double range: a power has magnitude "
                             f"about e^{log_mag:.4g} (the largest double is e^{_LOG_MAX:.5g})")
    return a ** b


def parse_complex(text):
    """Parse a complex number: ``1``, ``-0.5``, ``1+2j``, ``2i``, ``i``, ``exp(1j*pi/4)/2``,
    ``polar(0.5, pi/4)``. Only numbers, + − * / **, ``pi e i j`` and ``exp sqrt cos sin cis polar``
    are allowed. The result and every intermediate value must be finite doubles (powers are
    bounded from their operands before they are computed); the text has at most
    ``MAX_NUMBER_CHARS`` characters. Raises ValueError."""
    s = str(text).strip()
    if not s:
        raise ValueError("empty number")
    if len(s) > MAX_NUMBER_CHARS:
        raise ValueError(f"a number of {len(s)} characters (at most {MAX_NUMBER_CHARS})")
    try:
        val = complex(s.replace("i", "j").replace(" ", ""))
    except ValueError:
        val = None
    if val is None:
        src = s.replace("^", "**")
        # "2i" / "0.5i" -> "2j" for the expression parser
        src = re.sub(r"(?<![A-Za-z_])(\d+(?:\.\d*)?|\.\d+)i\b", r"\1j", src)
        try:
            tree = ast.parse(src, mode="eval")
        except (SyntaxError, RecursionError, MemoryError) as exc:
            raise ValueError(f"cannot parse {text!r} as a complex number") from exc

        def ev(node):
            if isinstance(node, ast.Expression):
                return ev(node.body)
            if (isinstance(node, ast.Constant) and isinstance(node.value, (int, float, complex))
                    and not isinstance(node.value, bool)):
                return _bounded(node.value, text)
            if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
                a, b = ev(node.left), ev(node.right)
                if isinstance(node.op, ast.Pow):
                    return _bounded(_power(a, b, text), text)
                return _bounded(_BINOPS[type(node.op)](a, b), text)
            if isinstance(node, ast.UnaryOp) and type(node.op) in _UNOPS:
                return _UNOPS[type(node.op)](ev(node.operand))
            if isinstance(node, ast.Name) and node.id in _NAMES:
                return _NAMES[node.id]
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id in _FUNCS and not node.keywords):
                return _bounded(_FUNCS[node.func.id](*[ev(a) for a in node.args]), text)
            raise ValueError(f"cannot parse {text!r} as a complex number")

        try:
            val = complex(ev(tree))
        except OverflowError as exc:
            raise ValueError(f"{text!r} exceeds the double range (about 1.8e308)") from exc
        except (TypeError, ZeroDivisionError, RecursionError) as exc:
            raise ValueError(f"cannot parse {text!r} as a complex number: {exc}") from exc
    if not (math.isfinite(val.real) and math.isfinite(val.imag)):
        raise ValueError(f"{text!r} is not finite")
    return val


def parse_row(text):
    """Parse a comma-separated first row, e.g. ``"0.5,0.5,0,0"`` or ``"1+2j, 0, -1"``."""
    parts = [p for p in str(text).replace(";", ",").split(",")]
    if len(parts) < 1 or any(not p.strip() for p in parts):
        raise ValueError(f"{text!r}: expected comma-separated numbers")
    vals = []
    for k, p in enumerate(parts):
        try:
            vals.append(parse_complex(p))
        except ValueError as exc:
            raise ValueError(f"{text!r}: entry {k}: {exc}") from None
    return np.array(vals, dtype=complex)


def read_positions(path):
    """Read a CSV of positions with columns x,y (a header line is optional)."""
    xs = []
    with open(path, newline="") as fh:
        for i, row in enumerate(csv.reader(fh)):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) < 2:
                raise ValueError(f"{path}: line {i + 1}: expected two columns x,y")
            try:
                x, y = float(row[0]), float(row[1])
            except ValueError:
                if i == 0:  # header
                    continue
                raise ValueError(f"{path}: line {i + 1}: not numbers: {row}") from None
            if not (math.isfinite(x) and math.isfinite(y)):
                raise ValueError(f"{path}: line {i + 1}: not finite: {row}")
            xs.append(complex(x, y))
    if not xs:
        raise ValueError(f"{path}: no positions")
    return np.array(xs, dtype=complex)


def random_polygon(n, seed):
    """The initial configuration used everywhere: p0 = x + i·y, x, y standard normal
    (``numpy.random.default_rng(seed)``, x drawn first, then y)."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n)
    y = rng.standard_normal(n)
    return x + 1j * y


def _c(z):
    """JSON form of a complex number: [re, im]."""
    z = complex(z)
    return [float(z.real), float(z.imag)]


def _fmt_c(z, digits=6):
    z = complex(z)
    if abs(z.imag) < 10 ** (-digits - 3) * max(1.0, abs(z)):
        return f"{z.real:.{digits}g}"
    if abs(z.real) < 10 ** (-digits - 3) * max(1.0, abs(z)):
        return f"{z.imag:.{digits}g}i"
    return f"{z.real:.{digits}g}{z.imag:+.{digits}g}i"


def _jsonable(v):
    if isinstance(v, complex):
        return _c(v)
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.complexfloating):
        return _c(v)
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return [_jsonable(x) for x in v.tolist()]
    return v


def asymptotics_dict(a):
    """A JSON-friendly dict of a ``lambdacirc.Asymptotics`` object (recursively for arrival)."""
    d = {
        "time": a.time,
        "dominant_modes": list(a.dominant_modes),
        "dominant_eigenvalues": [_c(m) for m in a.dominant_eigenvalues],
        "next_modes": list(a.next_modes),
        "rate": float(a.rate),
        "rotation": float(a.rotation),
        "gap": None if a.gap is None else float(a.gap),
        "convergence": a.convergence,
        "formation": a.formation,
        "fit": _jsonable(dict(a.fit)),
        "configuration": [_c(z) for z in np.asarray(a.configuration)],
        "limit": None if a.limit is None else [_c(z) for z in np.asarray(a.limit)],
    }
    d["arrival"] = None if a.arrival is None else asymptotics_dict(a.arrival)
    return d


# ----------------------------------------------------------------------------------------------
# the paper's cases and the prediction-vs-simulation check
# ----------------------------------------------------------------------------------------------

_E1 = cmath.exp(1j * math.pi / 4) / 2
_E5 = cmath.exp(1j * (math.pi / 4 + math.pi)) / 2
# (value, plain text, mathtext, filename token)
_PAPER_LAMBDAS = [
    (1.0, "1", r"1", "1"),
    (0.1, "0.1", r"0.1", "0.1"),
    (-1.0, "-1", r"-1", "-1"),
    (1j, "i", r"i", "i"),
    (-1j, "-i", r"-i", "-i"),
    (_E1, "e^{iπ/4}/2", r"\frac{1}{2}e^{i\pi/4}", "0.5e_i0.25pi"),
    (_E5, "e^{i(π/4+π)}/2", r"\frac{1}{2}e^{i(\pi/4+\pi)}", "0.5e_i1.25pi"),
]
PAPER_LAMBDA_VALUES = [v for v, *_ in _PAPER_LAMBDAS]


def paper_cases(alpha=0.1):
    """The 14 cases of the paper's figures: 7 generalised-Darboux runs (100 iterations) and
    7 centroid-gathering runs with α = ``alpha`` (λ = 0.5 with 1000 iterations, else 100)."""
    cases = []
    for v, txt, tex, tok in _PAPER_LAMBDAS:
        cases.append(dict(preset="darboux", lam=complex(v), lam_text=txt, lam_tex=tex,
                          alpha=None, iterations=100, name=f"darboux_lambda_{tok}"))
    cent = [_PAPER_LAMBDAS[0], (0.5, "0.5", r"0.5", "0.5")] + _PAPER_LAMBDAS[2:]
    for v, txt, tex, tok in cent:
        cases.append(dict(preset="centroid", lam=complex(v), lam_text=txt, lam_tex=tex,
                          alpha=alpha, iterations=1000 if txt == "0.5" else 100,
                          name=f"centroid_alpha{alpha:g}_lambda_{tok}"))
    return cases


def make_operator(preset, n, lam=1.0, alpha=0.1, rotation=0.0, row=None):
    """Build the operator of a preset ("darboux", "centroid", "pursuit") or of a custom row."""
    if row is not None:
        return lc.LambdaCirculant(np.asarray(row, dtype=complex), lam=complex(lam))
    if preset == "darboux":
        return lc.presets.darboux(n, complex(lam))
    if preset == "centroid":
        return lc.presets.centroid_gathering(n, float(alpha), complex(lam))
    if preset == "pursuit":
        return lc.presets.cyclic_pursuit(n, complex(lam), float(rotation))
    raise ValueError(f"unknown preset {preset!r}")


def _geo_rate(devs):
    """Geometric-mean growth factor per step of ‖devs[t]‖ (rows = consecutive steps)."""
    norms = np.linalg.norm(devs, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        logs = np.log(norms[1:] / norms[:-1])
    logs = logs[np.isfinite(logs)]
    if logs.size == 0:
        return float("nan")
    return float(math.exp(np.mean(logs)))


def _classify(points, rtol):
    """``lc.classify`` of ``points / ‖points‖`` (a similarity, so the label is unchanged; the
    Rust classifier also rescales internally, so tiny configurations such as ‖P‖ ~ 1e-128 —
    centroid gathering λ = 0.5 after 1000 steps — are labelled correctly either way)."""
    z = np.asarray(points, dtype=complex)
    nz = np.linalg.norm(z)
    return lc.classify(z / nz if nz > 0 and math.isfinite(nz) else z, rtol=rtol)


# The most steps check_case simulates (it bounds the memory of one figures case).
FIGURES_MAX_STEPS = 200_000


def check_case(op, p0, iterations, settle=1e-8, last=10, max_steps=FIGURES_MAX_STEPS):
    """Compare the spectral prediction with the simulated trajectory (discrete time).

    Prediction: ``a = lc.asymptotics(op, "discrete", p0)``; when ``a.arrival`` exists (a fixed
    limit L = ``a.limit``, e.g. λ = 1) the predicted formation/rate are those of the arrival
    P(t) − L, otherwise those of ``a`` itself with L = 0.

    Observation: the simulation is run for ``T = max(iterations, ceil(log(settle)/log(gap)))``
    steps so that the non-dominant part (which decays like gap^t relative to the dominant one)
    is below ``settle``. The deviation D(t) = P(t) − L is taken from ``lc.trajectory`` when L = 0;
    when there is a fixed limit it is computed by modal evolution (``lc.evolve_modes`` keeping
    every mode except ``a.dominant_modes``), because subtracting L from the float64 trajectory
    destroys D(t) by cancellation. Measured rate = geometric mean of ‖D(t+1)‖/‖D(t)‖ over the
    last ``last`` steps; measured formation = ``lc.classify(D(T)/‖D(T)‖, rtol)`` with
    rtol = max(1e-6, 10·gap^T) (the shape's distance from the limiting one is O(gap^T)).

    Returns ``(row, extras)``: ``row`` is the JSON-able summary, ``extras`` holds arrays for
    plotting (``traj`` for the paper's iterations, ``deviations`` for panel 3 or None).
    """
    n = op.n
    a = lc.asymptotics(op, "discrete", p0)
    fixed = a.arrival is not None and a.limit is not None
    pred = a.arrival if fixed else a
    L = np.asarray(a.limit, dtype=complex) if fixed else np.zeros(n, dtype=complex)
    keep = [l for l in range(n) if l not in set(a.dominant_modes)]
    gap = pred.gap
    if gap is not None and 0.0 < gap < 1.0:
        need = int(math.ceil(math.log(settle) / math.log(gap)))
    else:
        need = 0  # no gap (all remaining modes tie) or gap 0: the shape is exact at once
    T = int(min(max(iterations, need, last), max_steps))

    def deviation(t):
        if fixed:
            return np.asarray(lc.evolve_modes(op, p0, t, keep=keep, time="discrete"))
        return np.asarray(lc.evolve(op, p0, t, time="discrete"))

    if fixed:
        devs = np.array([deviation(t) for t in range(T - last, T + 1)])
    else:
        devs = np.asarray(lc.trajectory(op, p0, steps=T, time="discrete"))[-(last + 1):] - L
    rate_obs = _geo_rate(devs)
    gT = 0.0 if not gap else float(gap) ** T
    rtol = max(1e-6, 10.0 * gT)
    label_obs, fit_obs = _classify(devs[-1], rtol)

    # informational: the state at the paper's number of iterations
    dev_paper = deviation(iterations)
    rest = [l for l in keep if l not in set(pred.dominant_modes)] if fixed else \
        [l for l in range(n) if l not in set(pred.dominant_modes)]
    nd = np.linalg.norm(dev_paper)
    if rest and nd > 0:  # the non-dominant part, by modal evolution (no cancellation)
        outside = float(np.linalg.norm(lc.evolve_modes(op, p0, iterations, keep=rest,
                                                       time="discrete")) / nd)
    else:
        outside = 0.0
    g_paper = 0.0 if not gap else float(gap) ** iterations
    label_paper, _ = _classify(dev_paper, max(1e-6, 10.0 * g_paper))

    rate_pred = float(pred.rate)
    rate_ok = bool(math.isfinite(rate_obs) and abs(rate_obs - rate_pred) <= 1e-3 * max(abs(rate_pred), 1e-300))
    form_ok = label_obs == pred.formation
    limit_point = None
    if fixed:
        limit_point = _c(L[0]) if np.allclose(L, L[0], rtol=0, atol=1e-12 * max(1, abs(L[0]))) else None

    row = {
        "predicted": {
            "dominant_modes": list(a.dominant_modes),
            "dominant_eigenvalues": [_c(m) for m in a.dominant_eigenvalues],
            "rate": float(a.rate),
            "rotation": float(a.rotation),
            "gap": None if a.gap is None else float(a.gap),
            "convergence": a.convergence,
            "formation_of_limit": a.formation,
            "fixed_limit": fixed,
            "limit_point": limit_point,
            "limit": [_c(z) for z in L] if fixed else None,
            "arrival": None if not fixed else {
                "dominant_modes": list(pred.dominant_modes),
                "dominant_eigenvalues": [_c(m) for m in pred.dominant_eigenvalues],
                "rate": float(pred.rate),
                "rotation": float(pred.rotation),
                "gap": None if pred.gap is None else float(pred.gap),
                "formation": pred.formation,
            },
            "formation": pred.formation,
            "compared_rate": rate_pred,
        },
        "observed": {
            "steps": T,
            "steps_note": (f"simulated {T} steps (> the figure's {iterations}) so that gap^T < "
                           f"{settle:g}" if T > iterations else f"simulated the figure's {T} steps"),
            "deviation_method": ("modal evolution lc.evolve_modes(keep=non-dominant modes) "
                                 "= P(t) − limit without cancellation" if fixed
                                 else "lc.trajectory, limit point 0"),
            "rate": rate_obs,
            "rate_window": last,
            "formation": label_obs,
            "classify_rtol": rtol,
            "fit": _jsonable(dict(fit_obs)),
            "at_paper_iterations": {
                "iterations": iterations,
                "fraction_outside_dominant_modes": outside,
                "formation": label_paper,
            },
        },
        "rate_agrees": rate_ok,
        "formation_agrees": form_ok,
        "agree": bool(rate_ok and form_ok),
    }
    k = 5
    traj = np.asarray(lc.trajectory(op, p0, steps=iterations, time="discrete"))
    devs_fig = (np.array([deviation(t) for t in range(max(0, iterations - k + 1), iterations + 1)])
                if fixed else None)
    return row, {"traj": traj, "deviations": devs_fig, "limit": L if fixed else None}


def _case_title(case, n, iterations):
    if case["preset"] == "darboux":
        head = "Generalised Darboux / cyclic pursuit"
        par = rf"$\lambda = {case['lam_tex']}$"
    else:
        head = "Centroid gathering"
        par = rf"$\alpha = {case['alpha']:g}$, $\lambda = {case['lam_tex']}$"
    return f"{head}: {par}, N = {n}, {iterations} iterations"


def _summary_md(rows, meta):
    lines = [
        "# lambdacirc figures: spectral prediction vs simulation",
        "",
        f"N = {meta['n']}, p0 = x + i·y with x, y standard normal "
        f"(numpy default_rng(seed={meta['seed']}), x drawn first). Discrete time.",
        "",
        "* **Predicted**: `lc.asymptotics(op, \"discrete\", p0)`. When it has a fixed limit "
        "(`.arrival` present, e.g. λ = 1) the limit point and the *arrival* (P(t) − limit) are "
        "reported, and the arrival formation/rate are the ones compared.",
        "* **Observed**: D(t) = P(t) − L (L = the fixed limit, else 0), simulated for "
        "T = max(iterations, ⌈log 1e-8 / log gap⌉) steps so the non-dominant part is < 1e-8 "
        "(the figures still show the paper's iterations). For a fixed limit, D(t) comes from modal "
        "evolution (`lc.evolve_modes`, keep = all modes except the dominant ones), since "
        "P(t) − L computed from the float64 trajectory is destroyed by cancellation.",
        "* Observed rate = geometric mean of ‖D(t+1)‖/‖D(t)‖ over the last 10 steps; observed "
        "formation = `lc.classify(D(T)/‖D(T)‖, rtol)` with rtol = max(1e-6, 10·gap^T) (the shape settles "
        "like gap^t). D(T) is divided by its norm first (a similarity; the label does not depend on "
        "scale).",
        "* agree = same formation label and |rate_obs − rate_pred| ≤ 1e-3·rate_pred. "
        "'outside@T' = fraction of D at the paper's iterations outside the dominant modes.",
        "",
        "| figure | preset | λ | α | iter. | dominant modes | limit | predicted formation | "
        "predicted rate | gap | observed steps | observed rate | observed formation | "
        "outside@T | agree |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p, o = r["predicted"], r["observed"]
        if p["fixed_limit"]:
            lp = p["limit_point"]
            lim = (_fmt_c(complex(*lp), 4) if lp else "fixed (non-constant)")
            modes = f"{p['dominant_modes']} → arrival {p['arrival']['dominant_modes']}"
            form = f"{p['formation_of_limit']} → arrival {p['formation']}"
            gap = p["arrival"]["gap"]
        else:
            lim = "0"
            modes = str(p["dominant_modes"])
            form = p["formation"]
            gap = p["gap"]
        gap_s = "—" if gap is None else f"{gap:.4g}"
        lines.append(
            f"| {r['file']} | {r['preset']} | {r['lambda_text']} | "
            f"{'—' if r['alpha'] is None else format(r['alpha'], 'g')} | {r['iterations']} | "
            f"{modes} | {lim} | {form} | {p['compared_rate']:.6g} | {gap_s} | {o['steps']} | "
            f"{o['rate']:.6g} | {o['formation']} | "
            f"{o['at_paper_iterations']['fraction_outside_dominant_modes']:.2g} | "
            f"{'yes' if r['agree'] else '**NO**'} |")
    n_ok = sum(r["agree"] for r in rows)
    lines += ["", f"{n_ok}/{len(rows)} cases agree.", ""]
    return "\n".join(lines)


def figures_numerics(cases, n=7, seed=0):
    """The numerical part of :func:`run_figures`: ``[(case, row, extras)]`` from
    :func:`check_case` for each case (raises the core's ValueError, e.g. when a trajectory
    overflows), computed before any file is written."""
    p0 = random_polygon(n, seed)
    out = []
    for case in cases:
        op = make_operator(case["preset"], n, lam=case["lam"], alpha=case["alpha"] or 0.0)
        try:
            row, ex = check_case(op, p0, case["iterations"], max_steps=FIGURES_MAX_STEPS)
        except (ValueError, OverflowError) as exc:
            raise type(exc)(f"case {case['name']} ({case['iterations']} iterations): {exc}") from exc
        out.append((case, row, ex))
    return out


def run_figures(out, n=7, seed=0, fmt="png", quiet=False, dpi=100, cases=None, results=None):
    """Write every figure + summary.md + summary.json into ``out``; return the summary rows.
    ``results``: the :func:`figures_numerics` of ``cases`` when already computed."""
    from . import plot as lplot

    _pyplot_agg()
    import matplotlib.pyplot as plt

    cases = paper_cases() if cases is None else cases
    p0 = random_polygon(n, seed)
    if results is None:
        results = figures_numerics(cases, n=n, seed=seed)
    os.makedirs(out, exist_ok=True)
    rows = []
    with Progress(len(cases), "figures", quiet=quiet) as bar:
        for case, row, ex in results:
            bar.update(0, label=case["name"])
            fname = f"{case['name']}.{fmt}"
            fig = lplot.three_panel(ex["traj"], title=_case_title(case, n, case["iterations"]),
                                    limit=ex["limit"], deviations=ex["deviations"], last=5)
            fig.savefig(os.path.join(out, fname), dpi=dpi)
            plt.close(fig)
            rows.append({
                "file": fname, "preset": case["preset"], "lambda": _c(case["lam"]),
                "lambda_text": case["lam_text"], "alpha": case["alpha"], "n": n,
                "iterations": case["iterations"], "seed": seed, **row,
            })
            bar.update(1)
    meta = {"n": n, "seed": seed, "p0": [_c(z) for z in p0], "format": fmt}
    with open(os.path.join(out, "summary.json"), "w") as fh:
        json.dump(_jsonable({"meta": meta, "rows": rows}), fh, indent=1)
    with open(os.path.join(out, "summary.md"), "w") as fh:
        fh.write(_summary_md(rows, meta))
    return rows


def _pyplot_agg():
    try:
        import matplotlib
    except ImportError:  # the argument checks report this first; exit as a usage error
        print("lambdacirc: plotting needs matplotlib (pip install 'lambdacirc[plot]')",
              file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")


# ----------------------------------------------------------------------------------------------
# phase map
# ----------------------------------------------------------------------------------------------

# The largest --res (grid points per axis) and the phase map's figure size in inches.
MAX_PHASE_MAP_RES = 2000
PHASE_MAP_FIGSIZE = (7.2, 6)

_FORMATION_COLOURS = {
    "point": (0.55, 0.55, 0.55),
    "collinear": (0.12, 0.47, 0.71),
    "regular_polygon": (0.17, 0.63, 0.17),
    "ellipse": (1.00, 0.50, 0.05),
    "spiral": (0.58, 0.40, 0.74),
    "elliptic_spiral": (0.89, 0.47, 0.76),
    "irregular": (0.55, 0.34, 0.29),
}


def phase_map_data(preset, n, alpha, re_min, re_max, im_min, im_max, res, quiet=False):
    """The phase-map grid: for each λ = re + i·im the formation of
    ``lc.asymptotics(op, "discrete")`` (of its arrival when present), the corresponding rate,
    the main rate and convergence. λ = 0 points get ``None`` (no modal decomposition)."""
    res_re, res_im = res
    re = np.linspace(re_min, re_max, res_re)
    im = np.linspace(im_min, im_max, res_im)
    labels = [[None] * res_re for _ in range(res_im)]
    rate = np.full((res_im, res_re), np.nan)
    main_rate = np.full((res_im, res_re), np.nan)
    conv = [[None] * res_re for _ in range(res_im)]
    skipped = []
    with Progress(res_im, "phase map", quiet=quiet) as bar:
        for i, y in enumerate(im):
            for j, x in enumerate(re):
                lam = complex(x, y)
                if lam == 0:
                    skipped.append([float(x), float(y)])
                    continue
                op = make_operator(preset, n, lam=lam, alpha=alpha)
                a = lc.asymptotics(op, "discrete")
                pred = a.arrival if a.arrival is not None else a
                labels[i][j] = pred.formation
                rate[i, j] = pred.rate
                main_rate[i, j] = a.rate
                conv[i][j] = a.convergence
            bar.update(1)
    return {"preset": preset, "n": n, "alpha": alpha if preset == "centroid" else None,
            "re": re.tolist(), "im": im.tolist(), "labels": labels,
            "rate": rate, "main_rate": main_rate, "convergence": conv, "skipped_lambda_zero": skipped}


def plot_phase_map(data, path, dpi=100):
    """Render phase-map data (see :func:`phase_map_data`) to an image file."""
    _pyplot_agg()
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    re, im = np.array(data["re"]), np.array(data["im"])
    rate = np.asarray(data["rate"], dtype=float)
    img = np.ones((len(im), len(re), 3))
    finite = np.isfinite(rate)
    if finite.any():
        lr = np.log(np.where(finite, np.maximum(rate, 1e-300), 1.0))
        lo, hi = np.percentile(lr[finite], [2, 98])
        shade = np.clip((lr - lo) / (hi - lo), 0, 1) if hi > lo else np.ones_like(lr)
    else:
        shade = np.ones_like(rate)
    for i in range(len(im)):
        for j in range(len(re)):
            lab = data["labels"][i][j]
            if lab is None:
                img[i, j] = (0, 0, 0)
                continue
            c = np.array(_FORMATION_COLOURS.get(lab, (0, 0, 0)))
            f = 0.35 + 0.65 * shade[i, j]  # darker = faster (smaller rate)
            img[i, j] = c * f + (1 - f) * 0.0
    dx = (re[1] - re[0]) / 2 if len(re) > 1 else 0.5
    dy = (im[1] - im[0]) / 2 if len(im) > 1 else 0.5
    fig, ax = plt.subplots(figsize=PHASE_MAP_FIGSIZE)
    ax.imshow(img, origin="lower", extent=(re[0] - dx, re[-1] + dx, im[0] - dy, im[-1] + dy),
              interpolation="nearest", aspect="equal")
    main = np.asarray(data["main_rate"], dtype=float)
    if len(re) > 2 and len(im) > 2 and np.isfinite(main).sum() > 4:
        mr = np.where(np.isfinite(main), main, 1.0)
        if mr.min() < 1 < mr.max():
            ax.contour(re, im, mr, levels=[1.0], colors="white", linewidths=0.8, linestyles="--")
    th = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(th), np.sin(th), color="black", linewidth=1.0, label="|λ| = 1")
    pl = np.array(PAPER_LAMBDA_VALUES + [0.5])
    ax.plot(pl.real, pl.imag, "*", color="yellow", mec="black", markersize=11, label="paper's λ")
    for x, y in data["skipped_lambda_zero"]:
        ax.plot([x], [y], "x", color="red", markersize=8)
    ax.set_xlim(re[0] - dx, re[-1] + dx)
    ax.set_ylim(im[0] - dy, im[-1] + dy)
    present = sorted({l for row in data["labels"] for l in row if l is not None},
                     key=FORMATIONS.index)
    handles = [Patch(color=_FORMATION_COLOURS[l], label=l) for l in present]
    if data["skipped_lambda_zero"]:
        handles.append(Patch(color="black", label="λ = 0 (skipped)"))
    h2, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + h2, loc="upper left", fontsize=7, framealpha=0.85)
    ax.set_xlabel("Re λ")
    ax.set_ylabel("Im λ")
    name = "generalised Darboux" if data["preset"] == "darboux" else f"centroid gathering α = {data['alpha']:g}"
    ax.set_title(f"Limiting formation, {name}, N = {data['n']}\n"
                 "(arrival formation when the limit is a fixed point; brightness ∝ log rate, "
                 "dashed: rate = 1)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------------------------
# exit codes, argument types, work sizes
# ----------------------------------------------------------------------------------------------

EXIT_OK = 0
EXIT_DISAGREE = 1  # figures: a spectral prediction disagrees with its simulation
EXIT_USAGE = 2  # argparse's code: a bad argument, decided before any work
EXIT_IO = 3  # an I/O error while writing the results (disk full, permission, ...)
EXIT_MEMORY = 4  # the run needed more memory than it could get (after the size checks passed)
EXIT_INTERRUPTED = 130  # Ctrl-C (SIGINT): 128 + 2, the shell's convention

EXIT_CODES_EPILOG = (
    "exit status:\n"
    f"  {EXIT_OK}    success\n"
    f"  {EXIT_DISAGREE}    figures: a spectral prediction disagrees with the simulation\n"
    f"  {EXIT_USAGE}    usage error: a bad argument, or a run whose arrays would exceed the "
    "physical memory (or ulimit -v when smaller); decided before any work\n"
    f"  {EXIT_IO}    I/O error while writing the results (disk full, permission denied, ...)\n"
    f"  {EXIT_MEMORY}    out of memory during the run\n"
    f"  {EXIT_INTERRUPTED}  interrupted (Ctrl-C)")


class _Formatter(argparse.HelpFormatter):
    """argparse's formatter, but each line of a description/epilog is wrapped on its own, and
    an indented line ("  2    usage error: ...") wraps under its second column (so the
    exit-status table keeps its rows)."""

    def _fill_text(self, text, width, indent):
        import textwrap

        out = []
        for line in text.splitlines():
            col = re.match(r"\s+\S+\s+", line) if line[:1].isspace() else None
            out.append(textwrap.fill(line.strip(), width,
                                     initial_indent=indent + line[:len(line) - len(line.lstrip())],
                                     subsequent_indent=indent + " " * (col.end() if col else 0)))
        return "\n".join(out)


def _int_type(low, name, high=None):
    """An argparse ``type=``: an integer in ``low..high`` (no upper bound when ``high`` is None)."""
    def conv(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if v < low or (high is not None and v > high):
            raise argparse.ArgumentTypeError(f"must be {name}, got {v}")
        return v

    conv.__name__ = name
    return conv


positive_int = _int_type(1, "a positive integer")
nonneg_int = _int_type(0, "a non-negative integer")
agents_int = _int_type(2, "an integer >= 2")  # a preset needs two agents
res_int = _int_type(1, f"an integer in 1..{MAX_PHASE_MAP_RES}", MAX_PHASE_MAP_RES)
# matplotlib cannot render text below a few dpi (FreeType: "invalid ppem value" at dpi ≤ 3)
dpi_int = _int_type(10, "an integer >= 10")


def _float_type(name, ok):
    """An argparse ``type=``: a finite float with ``ok(v)``."""
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not (math.isfinite(v) and ok(v)):
            raise argparse.ArgumentTypeError(f"must be {name}, got {text!r}")
        return v

    conv.__name__ = name
    return conv


finite_float = _float_type("a finite number", lambda v: True)
positive_float = _float_type("a positive finite number", lambda v: v > 0)
nonneg_float = _float_type("a non-negative finite number", lambda v: v >= 0)


def complex_arg(text):
    """An argparse ``type=``: :func:`parse_complex`."""
    try:
        return parse_complex(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def row_arg(text):
    """An argparse ``type=``: :func:`parse_row`."""
    try:
        return parse_row(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _check_writable_file(path):
    """Raise ArgumentTypeError unless ``path`` can be created or overwritten: not a directory,
    and its parent an existing, writable directory."""
    if os.path.isdir(path):
        raise argparse.ArgumentTypeError(f"{path!r} is a directory; give a file name")
    parent = os.path.dirname(path) or "."
    if not os.path.isdir(parent):
        why = "is not a directory" if os.path.lexists(parent) else "does not exist"
        raise argparse.ArgumentTypeError(f"cannot write {path!r}: {parent!r} {why}")
    if not os.access(parent, os.W_OK | os.X_OK) or (os.path.lexists(path)
                                                    and not os.access(path, os.W_OK)):
        raise argparse.ArgumentTypeError(f"cannot write {path!r}: permission denied")


def writable_file(text):
    """An argparse ``type=``: a file path that can be written (see ``_check_writable_file``)."""
    _check_writable_file(text)
    return text


def writable_dir(text):
    """An argparse ``type=``: a directory that exists and is writable, or can be created
    (``os.makedirs``): its nearest existing ancestor is a writable directory."""
    if os.path.isdir(text):
        if not os.access(text, os.W_OK | os.X_OK):
            raise argparse.ArgumentTypeError(f"cannot write into {text!r}: permission denied")
        return text
    if os.path.lexists(text):
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not a directory")
    anc = os.path.dirname(os.path.abspath(text))
    while not os.path.lexists(anc):
        anc = os.path.dirname(anc)
    if not os.path.isdir(anc):
        raise argparse.ArgumentTypeError(f"cannot create {text!r}: {anc!r} is not a directory")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"cannot create {text!r} in {anc!r}: permission denied")
    return text


def _have_matplotlib():
    import importlib.util

    return importlib.util.find_spec("matplotlib") is not None


def output_file(extensions, plot_extensions=(), allow_empty=False):
    """An argparse ``type=``: a writable file whose extension is one of ``extensions`` (a tuple
    of ".ext", or a callable returning it, evaluated when the argument is parsed); those in
    ``plot_extensions`` (or all when it is ``True``) need matplotlib. ``allow_empty``: "" means
    no file."""
    def conv(text):
        if allow_empty and text == "":
            return text
        exts = extensions() if callable(extensions) else extensions
        ext = os.path.splitext(text)[1].lower()
        if ext not in exts:
            raise argparse.ArgumentTypeError(
                f"unsupported extension {ext or '(none)'!r} in {text!r}; use " + " ".join(exts))
        if (plot_extensions is True or ext in plot_extensions) and not _have_matplotlib():
            raise argparse.ArgumentTypeError(
                f"writing {text!r} needs matplotlib (pip install 'lambdacirc[plot]')")
        _check_writable_file(text)
        return text

    conv.__name__ = "output file"
    return conv


def _image_extensions():
    """The extensions matplotlib's savefig can write (e.g. .png .pdf .svg .jpg), or a default
    list when matplotlib is missing (the missing package is then reported)."""
    try:
        from matplotlib.backend_bases import FigureCanvasBase
    except ImportError:
        return (".png", ".svg", ".pdf")
    return tuple(sorted("." + e for e in FigureCanvasBase.get_supported_filetypes()))


SIMULATE_EXTENSIONS = (".png", ".svg", ".pdf", ".gif", ".csv", ".npz")


def memory_budget():
    """The bytes a run may hold: the machine's physical memory, or the process's address-space
    limit (``ulimit -v``) when that is smaller. ``None`` where the platform reports neither."""
    budget = None
    try:
        budget = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        pass
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY and soft > 0:
            budget = soft if budget is None else min(budget, soft)
    except (ImportError, OSError, ValueError):
        pass
    return budget


def _fmt_bytes(b):
    b = float(b)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if b < 1024 or unit == "EiB":
            return f"{b:.0f} {unit}" if unit == "B" else f"{b:.1f} {unit}"
        b /= 1024


# Bytes a run holds per agent besides its trajectory: the operator with its scratch and FFT
# plans (at most 32 complex per entry, tests/alloc) and the few N-vectors of the asymptotics.
OPERATOR_BYTES_PER_AGENT = 1024
# Bytes matplotlib holds per plotted point of a trajectory figure (its float copies, the
# Line2D path and the transformed path at draw time; measured 67 B per point at 7e6 points).
FIGURE_BYTES_PER_POINT = 80


def _check_size(parser, what, nbytes, hint):
    """``parser.error`` when ``nbytes`` (an int or inf) exceeds :func:`memory_budget`; the
    message says what needs the memory and ``hint`` what to do instead."""
    budget = memory_budget()
    if budget is None:
        budget = 2 ** 63  # unknown memory: still refuse what no machine can address
    if nbytes > budget:
        size = "more than 8 EiB" if not nbytes < 2.0 ** 63 else _fmt_bytes(nbytes)
        parser.error(f"{what} needs {size}, more than this machine's memory "
                     f"({_fmt_bytes(budget)}); {hint}")


def _raster_check(parser, figsize, dpi, what):
    """A raster image of ``figsize`` inches at ``dpi``: matplotlib's Agg renders at most
    65535 pixels per side, and holds 4 bytes per pixel."""
    w, h = (int(math.ceil(s * dpi)) for s in figsize)
    if max(w, h) > 65535:
        parser.error(f"--dpi {dpi}: {what} would be {w} x {h} pixels; matplotlib renders at most "
                     f"65535 per side, so use --dpi <= {int(65535 // max(figsize))}")
    _check_size(parser, f"--dpi {dpi}: {what} of {w} x {h} pixels", 4 * w * h, "use a smaller --dpi")


def _growth_hint(op, tm, p0):
    """Why and when the positions overflow double precision: the dominant eigenvalue (|μ| per
    step, or Re μ per unit time) and the largest |p0| give the time the run can last."""
    eig = np.asarray(op.eigenvalues())
    start = float(np.max(np.abs(p0))) if len(p0) else 0.0
    room = _LOG_MAX - (math.log(start) if start > 0 else 0.0)
    if tm == "discrete":
        rho = float(np.max(np.abs(eig)))
        if rho > 1:
            return (f"the dominant |μ| is {rho:.4g} per step, so the positions leave the double "
                    f"range after about {room / math.log(rho):.3g} steps")
    else:
        rate = float(np.max(eig.real))
        if rate > 0:
            return (f"the dominant Re μ is {rate:.4g} per unit time, so the positions leave the "
                    f"double range after about t = {room / rate:.4g}")
    return "use a shorter run"


# ----------------------------------------------------------------------------------------------
# argument parsing
# ----------------------------------------------------------------------------------------------


def _add_operator_args(p, presets=("darboux", "centroid", "pursuit")):
    p.add_argument("--preset", choices=presets, default=None,
                   help="built-in interaction (default darboux unless --row is given)")
    p.add_argument("--row", type=row_arg, default=None,
                   help='custom first row, comma-separated, complex allowed: "0.5,0.5,0,0", "1+2j,0,-1"')
    p.add_argument("--lam", type=complex_arg, default="1",
                   help='the factor λ (complex: "-1", "i", "1+2j", "exp(1j*pi/4)/2")')
    p.add_argument("--alpha", type=finite_float, default=0.1,
                   help="α of centroid gathering (default 0.1)")
    p.add_argument("--rotation", type=finite_float, default=0.0,
                   help="rotation θ of cyclic pursuit (radians)")
    p.add_argument("--n", type=positive_int, default=None, help="number of agents N (default 7)")
    p.add_argument("--time", choices=("discrete", "continuous"), default=None,
                   help="time model (default: continuous for pursuit, discrete otherwise)")
    p.add_argument("--seed", type=nonneg_int, default=None,
                   help="seed of the random initial polygon (default 0)")
    p.add_argument("--positions", default=None, help="CSV file of initial positions (columns x,y)")


def build_parser():
    """The argparse parser of the ``lambdacirc`` command. Every argument's value is checked by
    its ``type=`` (numbers finite and in range, output paths writable with a supported
    extension), so a bad value is a usage error (exit 2) before any work."""
    parser = argparse.ArgumentParser(
        prog="lambdacirc", formatter_class=_Formatter, epilog=EXIT_CODES_EPILOG,
        description="λ-factor circulant swarm dynamics: the paper's figures, simulations, spectra "
                    "and phase maps (Oggier & Bruckstein, 'On cyclic and nearly cyclic multiagent "
                    "interactions in the plane').")
    parser.add_argument("--version", action="version", version=f"lambdacirc {lc.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    parser.subparsers = {}
    common = dict(formatter_class=_Formatter, epilog=EXIT_CODES_EPILOG)

    f = sub.add_parser("figures", help="all figures of the paper + summary.md/summary.json",
                       description="Regenerate every figure of the paper (N agents, random "
                                   "initial polygon) and check the spectral prediction against the "
                                   "simulation; exit 1 if a case disagrees.", **common)
    f.add_argument("--out", type=writable_dir, default="figures",
                   help="output directory (default ./figures)")
    f.add_argument("--n", type=agents_int, default=7, help="number of agents (default 7)")
    f.add_argument("--seed", type=nonneg_int, default=0, help="seed of the initial polygon (default 0)")
    f.add_argument("--format", choices=("png", "svg", "pdf"), default="png")
    f.add_argument("--dpi", type=dpi_int, default=100)
    f.add_argument("--alpha", type=finite_float, default=0.1,
                   help="α of the centroid cases (default 0.1)")
    f.add_argument("--quiet", action="store_true", help="no progress bar")

    s = sub.add_parser("simulate", help="simulate one run and write a figure, GIF, CSV or NPZ",
                       description="Simulate a preset or a custom first row. Output by extension "
                                   "of --out: .png/.svg/.pdf (three-panel figure), .gif (animation), "
                                   ".csv (step,agent,x,y), .npz (arrays t, positions).", **common)
    _add_operator_args(s)
    s.add_argument("--steps", type=nonneg_int, default=None, help="number of steps (default 100)")
    s.add_argument("--t-end", type=nonneg_float, default=None, help="continuous time: final time")
    s.add_argument("--dt", type=positive_float, default=None,
                   help="continuous time: sampling step (default 0.1; discrete: 1)")
    s.add_argument("--out", type=output_file(SIMULATE_EXTENSIONS, (".png", ".svg", ".pdf", ".gif")),
                   default=None, help="output file (.png .svg .pdf .gif .csv .npz); "
                                      "without it, a short text summary is printed")
    s.add_argument("--fps", type=positive_int, default=20, help="GIF frames per second")
    s.add_argument("--last", type=positive_int, default=5, help="steps shown rescaled in panel 3")
    s.add_argument("--dpi", type=dpi_int, default=100)
    s.add_argument("--quiet", action="store_true", help="no progress bar")

    sp = sub.add_parser("spectrum", help="eigenvalues, dominant modes and asymptotics",
                        description="Eigenvalues, dominant modes and the asymptotic summary "
                                    "(lc.asymptotics; generic p0 unless --seed/--positions).",
                        **common)
    _add_operator_args(sp)
    sp.add_argument("--json", action="store_true", help="print JSON instead of text")

    pm = sub.add_parser("phase-map", help="limiting formation over a grid of complex λ",
                        description="Colour a grid of complex λ by the limiting formation of "
                                    "lc.asymptotics(op, 'discrete') (of the arrival when the limit "
                                    "is a fixed point), shaded by the rate. λ = 0 is skipped.",
                        **common)
    pm.add_argument("--preset", choices=("darboux", "centroid"), default="darboux")
    pm.add_argument("--alpha", type=finite_float, default=0.1)
    pm.add_argument("--n", type=agents_int, default=7)
    pm.add_argument("--re-min", type=finite_float, default=-1.5)
    pm.add_argument("--re-max", type=finite_float, default=1.5)
    pm.add_argument("--im-min", type=finite_float, default=-1.5)
    pm.add_argument("--im-max", type=finite_float, default=1.5)
    pm.add_argument("--res", type=res_int, default=121,
                    help=f"grid points per axis, at most {MAX_PHASE_MAP_RES} (default 121)")
    pm.add_argument("--out", type=output_file(_image_extensions, True, allow_empty=True),
                    default="phase_map.png",
                    help='image file (default phase_map.png; "" for none)')
    pm.add_argument("--json", type=writable_file, default=None, metavar="PATH",
                    help="also write the grid as JSON")
    pm.add_argument("--dpi", type=dpi_int, default=100)
    pm.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.subparsers.update({"figures": f, "simulate": s, "spectrum": sp, "phase-map": pm})
    return parser


def _operator_from_args(parser, args):
    """Check how the operator arguments combine; return (op, time, p0 or None, description)."""
    lam, row = args.lam, args.row
    if row is not None and args.preset is not None:
        parser.error("give either --preset or --row, not both")
    p0 = None
    if args.positions is not None:
        if args.seed is not None:
            parser.error("give either --seed or --positions, not both")
        try:
            p0 = read_positions(args.positions)
        except (OSError, ValueError) as exc:
            parser.error(f"bad --positions: {exc}")
    if row is not None:
        n = len(row)
        if args.n is not None and args.n != n:
            parser.error(f"--n {args.n} does not match the {n} entries of --row")
    elif p0 is not None:
        n = len(p0)
        if args.n is not None and args.n != n:
            parser.error(f"--n {args.n} does not match the {n} positions of --positions")
    else:
        n = 7 if args.n is None else args.n
    if p0 is not None and len(p0) != n:
        parser.error(f"--positions has {len(p0)} agents but the operator has N = {n}")
    preset = None if row is not None else (args.preset or "darboux")
    if preset is not None and n < 2:
        parser.error(f"--n must be at least 2 for the {preset} preset, got {n}")
    _check_size(parser, f"--n {n}: the operator", n * OPERATOR_BYTES_PER_AGENT, "use a smaller --n")
    try:
        op = make_operator(preset, n, lam=lam, alpha=args.alpha, rotation=args.rotation, row=row)
    except (ValueError, TypeError) as exc:
        parser.error(f"cannot build the operator: {exc}")
    tm = args.time or ("continuous" if preset == "pursuit" else "discrete")
    if preset is not None:
        desc = {"darboux": "generalised Darboux", "centroid": f"centroid gathering α = {args.alpha:g}",
                "pursuit": f"cyclic pursuit θ = {args.rotation:g}"}[preset]
    else:
        desc = "row (" + ", ".join(_fmt_c(z, 4) for z in row) + ")"
    desc += f", λ = {_fmt_c(lam, 4)}, N = {n}"
    return op, tm, p0, desc


def _interruptible(fn, *args, **kw):
    """``fn(*args, **kw)`` in a worker thread while the main thread waits: the core releases
    the GIL during long calls but does not poll for signals, so without this Ctrl-C would act
    only when the call returns (measured: 127 s for a 2e7-step trajectory). The result is the
    same call's; its exception is re-raised here."""
    import threading

    box = {}

    def work():
        try:
            box["value"] = fn(*args, **kw)
        except BaseException as exc:  # handed to the main thread, which reports it
            box["error"] = exc

    worker = threading.Thread(target=work, name="lambdacirc-work", daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(0.25)  # a signal interrupts the wait; KeyboardInterrupt leaves here
    if "error" in box:
        raise box["error"]
    return box["value"]


def _worker_alive():
    """Whether an :func:`_interruptible` worker is still running (after Ctrl-C)."""
    import threading

    return any(t.name == "lambdacirc-work" and t.is_alive() for t in threading.enumerate())


def _operator_args_text(args):
    """The operator arguments as given, e.g. "--preset centroid --alpha 1e+308 --lam 1" (for
    messages about the run they define)."""
    if args.row is not None:
        parts = ["--row " + ",".join(_fmt_c(z, 6) for z in args.row)]
    else:
        preset = args.preset or "darboux"
        parts = [f"--preset {preset}"]
        if preset == "centroid":
            parts.append(f"--alpha {args.alpha:g}")
        if preset == "pursuit":
            parts.append(f"--rotation {args.rotation:g}")
    parts.append(f"--lam {_fmt_c(args.lam, 6)}")
    return " ".join(parts)


def _simulate_plan(parser, args, tm, n):
    """Check how the simulate arguments combine and that the run fits in memory, before any
    work: return (steps, dt, ext)."""
    if tm == "discrete":
        if args.t_end is not None:
            parser.error("--t-end is for --time continuous; use --steps in discrete time")
        if args.dt is not None and args.dt != 1:
            parser.error("--dt is for --time continuous")
        steps = 100 if args.steps is None else args.steps
        dt = 1.0
        what = f"--steps {steps}"
        hint = "use fewer --steps"
    else:
        dt = 0.1 if args.dt is None else args.dt
        if args.t_end is not None:
            if args.steps is not None:
                parser.error("give either --steps or --t-end, not both")
            ratio = args.t_end / dt  # may be inf (t_end = 1e300, dt = 1e-10)
            steps = int(round(ratio)) if ratio < 2.0 ** 62 else math.inf
            what = f"--t-end {args.t_end:g} with --dt {dt:g} ({ratio:.4g} samples)"
            hint = "use a smaller --t-end or a larger --dt"
        else:
            steps = 100 if args.steps is None else args.steps
            what = f"--steps {steps}"
            hint = "use fewer --steps"
    ext = None if args.out is None else os.path.splitext(args.out)[1].lower()
    frames = steps + 1
    # the trajectory (16 B per agent and step) and its times (8 B per step), held at once
    nbytes = frames * (16 * n + 8)
    if ext in (".png", ".svg", ".pdf"):
        nbytes += frames * n * FIGURE_BYTES_PER_POINT
        if ext == ".png":
            from . import plot as lplot

            _raster_check(parser, lplot.THREE_PANEL_FIGSIZE, args.dpi, "the figure")
    elif ext == ".gif":
        from . import plot as lplot

        nbytes += lplot.animation_bytes(frames)
        hint += ", or write .csv/.npz (a GIF holds every frame in memory)"
    else:
        hint += ", or call lc.evolve(op, p0, t) in Python for the times you need"
    _check_size(parser, f"{what}: a run of {frames:.6g} configurations of N = {n}", nbytes, hint)
    return steps, dt, ext


def _cmd_simulate(parser, args):
    op, tm, p0, desc = _operator_from_args(parser, args)
    n = op.n
    if p0 is None:
        p0 = random_polygon(n, 0 if args.seed is None else args.seed)
    steps, dt, ext = _simulate_plan(parser, args, tm, n)

    t = np.arange(steps + 1) * dt
    try:
        traj = np.asarray(_interruptible(lc.trajectory, op, p0, steps=steps, time=tm, dt=dt))
    except (ValueError, OverflowError) as exc:  # the positions leave the double range
        what = f"--steps {steps}" if args.t_end is None else f"--t-end {args.t_end:g}"
        parser.error(f"{what} with {_operator_args_text(args)}: {exc}; "
                     f"{_growth_hint(op, tm, p0)}")
    try:
        a = _interruptible(lc.asymptotics, op, tm, p0)
    except ValueError:
        a = None  # λ = 0: no modal decomposition

    if args.out is None:
        print(f"{desc}, {tm} time, {steps} steps" + (f" (dt = {dt:g})" if tm == "continuous" else ""))
        print("final positions:")
        for k, z in enumerate(traj[-1]):
            print(f"  {k}: {z.real: .6g} {z.imag: .6g}")
        if a is not None:
            form = a.arrival.formation if a.arrival is not None else a.formation
            print(f"predicted: dominant modes {list(a.dominant_modes)}, rate {a.rate:.6g}, "
                  f"{a.convergence}, formation {form}")
        return EXIT_OK

    if ext == ".csv":
        with open(args.out, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["step", "agent", "x", "y"])
            for s_, cfg in enumerate(traj):
                for k, z in enumerate(cfg):
                    w.writerow([s_, k, repr(float(z.real)), repr(float(z.imag))])
    elif ext == ".npz":
        np.savez(args.out, t=t, positions=traj)
    else:
        _pyplot_agg()
        from . import plot as lplot

        if ext == ".gif":
            with Progress(traj.shape[0], "animation", quiet=args.quiet) as bar:
                lplot.animate(traj, args.out, fps=args.fps,
                              progress_callback=lambda i, _n: bar.update(1))
        else:
            import matplotlib.pyplot as plt

            limit, devs = None, None
            k = max(1, min(args.last, traj.shape[0]))
            if a is not None and a.limit is not None:
                limit = np.asarray(a.limit)
                keep = [l for l in range(n) if l not in set(a.dominant_modes)]
                devs = np.array([lc.evolve_modes(op, p0, float(tt) if tm == "continuous" else int(round(tt)),
                                                 keep=keep, time=tm) for tt in t[-k:]])
            unit = "steps" if tm == "discrete" else f"samples, dt = {dt:g}"
            fig = lplot.three_panel(traj, title=f"{desc}, {tm} time, {steps} {unit}",
                                    limit=limit, deviations=devs, last=k)
            fig.savefig(args.out, dpi=args.dpi)
            plt.close(fig)
    return EXIT_OK


def _cmd_spectrum(parser, args):
    op, tm, p0, desc = _operator_from_args(parser, args)
    if p0 is None and args.seed is not None:
        p0 = random_polygon(op.n, args.seed)
    eig = np.asarray(_interruptible(op.eigenvalues))
    try:
        a = _interruptible(lc.asymptotics, op, tm, p0)
    except ValueError as exc:
        a, err = None, str(exc)
    if args.json:
        out = {"operator": desc, "n": op.n, "lam": _c(op.lam), "time": tm,
               "eigenvalues": [_c(m) for m in eig],
               "asymptotics": None if a is None else asymptotics_dict(a)}
        if a is None:
            out["error"] = err
        print(json.dumps(_jsonable(out), indent=1))
        return EXIT_OK
    print(f"{desc}, {tm} time")
    print(f"{'l':>3}  {'mu_l':>30}  {'|mu|':>10}  {'arg mu':>10}  {'Re mu':>10}")
    dom = set(a.dominant_modes) if a is not None else set()
    for l, m in enumerate(eig):
        mark = " *" if l in dom else ""
        print(f"{l:>3}  {_fmt_c(m, 8):>30}  {abs(m):10.6g}  {cmath.phase(m):10.6g}  {m.real:10.6g}{mark}")
    if a is None:
        print(f"asymptotics: not available ({err})")
        return EXIT_OK

    def show(b, indent=""):
        rate_kind = "|μ| per step" if b.time == "discrete" else "Re μ per unit time"
        print(f"{indent}dominant modes: {list(b.dominant_modes)} (μ = "
              + ", ".join(_fmt_c(m, 6) for m in b.dominant_eigenvalues) + ")")
        print(f"{indent}next modes: {list(b.next_modes)}")
        print(f"{indent}rate: {b.rate:.8g} ({rate_kind}); rotation {b.rotation:.6g}; "
              f"gap: {'—' if b.gap is None else format(b.gap, '.6g')}")
        print(f"{indent}convergence: {b.convergence}; formation: {b.formation}")

    show(a)
    if a.limit is not None:
        lim = np.asarray(a.limit)
        if np.allclose(lim, lim[0]):
            print(f"fixed limit: every agent → {_fmt_c(lim[0], 8)}")
        else:
            print("fixed limit: " + ", ".join(_fmt_c(z, 6) for z in lim))
    if a.arrival is not None:
        print("arrival (P(t) − limit):")
        show(a.arrival, "  ")
    return EXIT_OK


def _cmd_phase_map(parser, args):
    for ax in ("re", "im"):
        lo, hi = getattr(args, f"{ax}_min"), getattr(args, f"{ax}_max")
        if not lo < hi:
            parser.error(f"need --{ax}-min < --{ax}-max, got --{ax}-min {lo:g} --{ax}-max {hi:g}")
        if not math.isfinite(hi - lo):  # np.linspace would step by inf and give NaN
            parser.error(f"--{ax}-min {lo:g} --{ax}-max {hi:g}: the range's width overflows "
                         "double precision; use a narrower range")
    _check_size(parser, f"--n {args.n}: the operator", args.n * OPERATOR_BYTES_PER_AGENT,
                "use a smaller --n")
    if args.out and os.path.splitext(args.out)[1].lower() not in (".svg", ".svgz", ".pdf", ".eps",
                                                                    ".ps", ".pgf"):
        _raster_check(parser, PHASE_MAP_FIGSIZE, args.dpi, "the phase map")
    # every λ of the grid lies in the rectangle: its corners (the largest |λ|) are tried first,
    # so an operator the core refuses there is a usage error before the grid is computed
    for x in (args.re_min, args.re_max):
        for y in (args.im_min, args.im_max):
            lam = complex(x, y)
            if lam == 0:
                continue
            try:
                lc.asymptotics(make_operator(args.preset, args.n, lam=lam, alpha=args.alpha),
                               "discrete")
            except (ValueError, OverflowError) as exc:
                parser.error(f"at the corner λ = {_fmt_c(lam)} of the --re/--im range: {exc}")
    data = phase_map_data(args.preset, args.n, args.alpha, args.re_min, args.re_max,
                          args.im_min, args.im_max, (args.res, args.res), quiet=args.quiet)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(_jsonable(data), fh)
    if args.out:
        plot_phase_map(data, args.out, dpi=args.dpi)
    return EXIT_OK


def _cmd_figures(parser, args):
    from . import plot as lplot

    if not _have_matplotlib():
        parser.error("figures needs matplotlib (pip install 'lambdacirc[plot]')")
    # each case holds at most FIGURES_MAX_STEPS + 1 configurations (check_case's max_steps)
    _check_size(parser, f"--n {args.n}: a case of up to {FIGURES_MAX_STEPS} steps",
                (FIGURES_MAX_STEPS + 1) * args.n * 16 + args.n * OPERATOR_BYTES_PER_AGENT,
                "use a smaller --n")
    if args.format == "png":
        _raster_check(parser, lplot.THREE_PANEL_FIGSIZE, args.dpi, "each figure")
    cases = paper_cases(args.alpha)
    try:
        results = figures_numerics(cases, n=args.n, seed=args.seed)
    except (ValueError, OverflowError) as exc:
        parser.error(f"--alpha {args.alpha:g}, --n {args.n}: {exc}")
    rows = run_figures(args.out, n=args.n, seed=args.seed, fmt=args.format, quiet=args.quiet,
                       dpi=args.dpi, cases=cases, results=results)
    bad = [r["file"] for r in rows if not r["agree"]]
    if not args.quiet:
        print(f"wrote {len(rows)} figures, summary.md and summary.json to {args.out}")
    if bad:
        print("prediction and simulation DISAGREE for: " + ", ".join(bad), file=sys.stderr)
        return EXIT_DISAGREE
    return EXIT_OK


def _say(msg):
    """One line on stderr, prefixed by the program's name; never raises."""
    try:
        sys.stderr.write(f"lambdacirc: {msg}\n")
        sys.stderr.flush()
    except (OSError, ValueError):
        pass


def _os_error_text(exc, args):
    """An ``OSError`` as one line, "x.csv: No space left on device"; without a file name in
    the error (a failed flush), the output files of the command are named instead."""
    what = exc.strerror or str(exc) or type(exc).__name__
    if exc.filename is not None:
        return f"{exc.filename}: {what}"
    outputs = [f"{opt} {v}" for opt, v in (("--out", getattr(args, "out", None)),
                                            ("--json", getattr(args, "json", None)))
               if isinstance(v, str) and v]
    return f"{what} (writing {', '.join(outputs)})" if outputs else what


def main(argv=None):
    """Entry point of the ``lambdacirc`` console script; returns the exit code (see
    ``EXIT_CODES_EPILOG``): the one place where errors raised during a run are reported."""
    args = None
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        cmd = {"figures": _cmd_figures, "simulate": _cmd_simulate, "spectrum": _cmd_spectrum,
               "phase-map": _cmd_phase_map}[args.command]
        return cmd(parser.subparsers[args.command], args)
    except KeyboardInterrupt:
        try:
            if sys.stderr.isatty():
                sys.stderr.write("\n")  # end a progress bar's line
        except (OSError, ValueError):
            pass
        _say("interrupted")
        if argv is None and _worker_alive():
            # A worker still inside the core cannot be joined, and one that returns while the
            # interpreter finalizes is ended mid-call: as a program, leave without finalizing.
            for stream in (sys.stdout, sys.stderr):
                try:
                    stream.flush()
                except (OSError, ValueError):
                    pass
            os._exit(EXIT_INTERRUPTED)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `lambdacirc spectrum --json | head`
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return EXIT_OK
    except OSError as exc:
        _say(f"I/O error: {_os_error_text(exc, args)}")
        return EXIT_IO
    except MemoryError as exc:
        _say(f"out of memory{': ' + str(exc) if str(exc) else ''}; try a smaller run")
        return EXIT_MEMORY


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
