"""The paper's experiment: every figure of Oggier & Bruckstein, *On cyclic and nearly cyclic
multiagent interactions in the plane*, with the spectral prediction checked against the
simulation.

Each of the 14 cases (:func:`paper_cases`: 7 generalised-Darboux runs and 7 centroid-gathering
runs, N agents from one random polygon) is checked by :func:`check_case`: the formation and
rate that ``lc.asymptotics`` predicts from the spectrum against those measured on the
simulated trajectory. :func:`run` does everything the ``lambdacirc figures`` command does —
the checks (:func:`compute`), then one three-panel figure per case and ``summary.md`` /
``summary.json`` (:func:`write`) — and returns the summary rows::

    import lambdacirc.figures
    rows = lambdacirc.figures.run("figures", progress=True)
    assert all(r["agree"] for r in rows)

Plotting needs matplotlib (``pip install lambdacirc[plot]``); :func:`paper_cases`,
:func:`check_case`, :func:`compute` and :func:`summary_markdown` do not.
"""

from __future__ import annotations

import cmath
import json
import math
import os

import numpy as np

import lambdacirc as lc

from ._format import complex_pair, complex_text, jsonable
from ._progress import stepping
from .scenario import make_operator, random_polygon
from .shapes import last_shapes

__all__ = [
    "FIGURE_LAMBDAS",
    "MAX_STEPS",
    "PAPER_LAMBDA_VALUES",
    "check_case",
    "compute",
    "paper_cases",
    "run",
    "summary_markdown",
    "write",
]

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
# The λ of the generalised-Darboux figures (the centroid figures use 0.5 instead of 0.1).
PAPER_LAMBDA_VALUES = [v for v, *_ in _PAPER_LAMBDAS]
# Every λ of the paper's figures (the stars of the phase map).
FIGURE_LAMBDAS = PAPER_LAMBDA_VALUES + [0.5]


def paper_cases(alpha=0.1):
    """The 14 cases of the paper's figures: 7 generalised-Darboux runs (100 iterations) and
    7 centroid-gathering runs with α = ``alpha`` (λ = 0.5 with 1000 iterations, else 100).

    Each case is a dict: ``preset`` (a :mod:`lambdacirc.presets` name), ``lam`` (complex),
    ``lam_text`` / ``lam_tex`` (λ as plain text / mathtext), ``alpha`` (None for Darboux),
    ``iterations`` (the figure's steps) and ``name`` (the figure's file name without
    extension)."""
    cases = []
    for v, txt, tex, tok in _PAPER_LAMBDAS:
        cases.append(dict(preset="darboux", lam=complex(v), lam_text=txt, lam_tex=tex,
                          alpha=None, iterations=100, name=f"darboux_lambda_{tok}"))
    cent = [_PAPER_LAMBDAS[0], (0.5, "0.5", r"0.5", "0.5")] + _PAPER_LAMBDAS[2:]
    for v, txt, tex, tok in cent:
        cases.append(dict(preset="centroid_gathering", lam=complex(v), lam_text=txt, lam_tex=tex,
                          alpha=alpha, iterations=1000 if txt == "0.5" else 100,
                          name=f"centroid_alpha{alpha:g}_lambda_{tok}"))
    return cases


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


# The most steps check_case simulates (it bounds the memory of one case).
MAX_STEPS = 200_000


def check_case(op, p0, iterations, settle=1e-8, last=10, max_steps=MAX_STEPS):
    """Compare the spectral prediction with the simulated trajectory (discrete time).

    Prediction: ``a = lc.asymptotics(op, p0=p0, time="discrete")``; when ``a.arrival`` exists (a fixed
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

    Returns ``(row, extras)``: ``row`` is the JSON-able summary, ``extras`` holds the arrays
    of the figure: ``traj`` (the paper's iterations), ``limit`` (the fixed limit or None),
    ``deviations`` (the last 5 D(t) by modal evolution, or None), ``shapes`` (panel 3: those
    steps divided by ``rate**t``, :func:`lambdacirc.shapes.last_shapes`), ``rate`` (the
    compared rate |μ_dominant|, of the arrival when there is one), ``reference`` (what D is taken
    about: "limit point" or "origin") and ``formation`` (the predicted formation compared).
    """
    n = op.n
    a = lc.asymptotics(op, p0=p0, time="discrete")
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
        limit_point = complex_pair(L[0]) if np.allclose(L, L[0], rtol=0, atol=1e-12 * max(1, abs(L[0]))) else None

    row = {
        "predicted": {
            "dominant_modes": list(a.dominant_modes),
            "dominant_eigenvalues": [complex_pair(m) for m in a.dominant_eigenvalues],
            "rate": float(a.rate),
            "rotation": float(a.rotation),
            "gap": None if a.gap is None else float(a.gap),
            "convergence": a.convergence,
            "formation_of_limit": a.formation,
            "fixed_limit": fixed,
            "limit_point": limit_point,
            "limit": [complex_pair(z) for z in L] if fixed else None,
            "arrival": None if not fixed else {
                "dominant_modes": list(pred.dominant_modes),
                "dominant_eigenvalues": [complex_pair(m) for m in pred.dominant_eigenvalues],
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
            "fit": jsonable(dict(fit_obs)),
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
    limit = L if fixed else None
    # panel 3 divides by rate^t, not each step by its own spread: with dominant modes of equal
    # modulus (a tie, λ = −1) the spread beats while the limiting curve stays fixed
    shapes = last_shapes(traj, limit=limit, last=k, deviations=devs_fig, rate=rate_pred)
    return row, {"traj": traj, "deviations": devs_fig, "limit": limit, "shapes": shapes,
                 "rate": rate_pred, "reference": "limit point" if fixed else "origin",
                 "formation": pred.formation}


def _case_title(case, n, iterations):
    """The suptitle of a case's figure."""
    if case["preset"] == "darboux":
        head = "Generalised Darboux / cyclic pursuit"
        par = rf"$\lambda = {case['lam_tex']}$"
    else:
        head = "Centroid gathering"
        par = rf"$\alpha = {case['alpha']:g}$, $\lambda = {case['lam_tex']}$"
    return f"{head}: {par}, N = {n}, {iterations} iterations"


def summary_markdown(rows, meta):
    """``summary.md``: how prediction and observation are made, then one table row per case
    (``rows`` as :func:`write` returns them; ``meta`` with ``n`` and ``seed``) and the count of
    cases that agree."""
    lines = [
        "# lambdacirc figures: spectral prediction vs simulation",
        "",
        f"N = {meta['n']}, p0 = x + i·y with x, y standard normal "
        f"(numpy default_rng(seed={meta['seed']}), x drawn first). Discrete time.",
        "",
        "* **Predicted**: `lc.asymptotics(op, p0=p0, time=\"discrete\")`. When it has a fixed limit "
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
            lim = (complex_text(complex(*lp), 4) if lp else "fixed (non-constant)")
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


def compute(cases=None, n=7, seed=0, progress=None):
    """The numerical part of :func:`run`: ``[(case, row, extras)]`` from :func:`check_case` for
    each case (default :func:`paper_cases`), for ``n`` agents starting from
    ``random_polygon(n, seed)``. Raises the core's ValueError (e.g. when a trajectory
    overflows) naming the case. ``progress``: None/False, no bar; True, a bar; or a tqdm bar to
    advance by one step per case."""
    cases = paper_cases() if cases is None else cases
    p0 = random_polygon(n, seed)
    out = []
    with stepping(progress, len(cases), "figures") as bar:
        for case in cases:
            bar.set_postfix_str(case["name"])
            op = make_operator(case["preset"], n, lam=case["lam"], alpha=case["alpha"] or 0.0)
            try:
                row, ex = check_case(op, p0, case["iterations"], max_steps=MAX_STEPS)
            except (ValueError, OverflowError) as exc:
                raise type(exc)(f"case {case['name']} ({case['iterations']} iterations): {exc}") from exc
            out.append((case, row, ex))
            bar.update(1)
    return out


def write(out, results, n=7, seed=0, fmt="png", dpi=100, progress=None):
    """Write one figure per case (``<name>.<fmt>``, at ``dpi``) and ``summary.json`` /
    ``summary.md`` into the directory ``out`` (created if needed), from ``results`` =
    :func:`compute` ``(cases, n, seed)``; returns the summary rows (the check's row of each case
    with ``file``, ``preset``, ``lambda``, ``lambda_text``, ``alpha``, ``n``, ``iterations``,
    ``seed``). ``progress``: as in :func:`compute`, one step per figure."""
    from . import plot

    p0 = random_polygon(n, seed)
    os.makedirs(out, exist_ok=True)
    rows = []
    with stepping(progress, len(results), "figures") as bar:
        for case, row, ex in results:
            bar.set_postfix_str(case["name"])
            fname = f"{case['name']}.{fmt}"
            fig = plot.three_panel(ex["traj"], title=_case_title(case, n, case["iterations"]),
                                   shapes=ex["shapes"], reference=ex["reference"],
                                   formation=ex.get("formation"),
                                   rate=ex["rate"])
            plot.save_figure(fig, os.path.join(out, fname), dpi=dpi)
            rows.append({
                "file": fname, "preset": case["preset"], "lambda": complex_pair(case["lam"]),
                "lambda_text": case["lam_text"], "alpha": case["alpha"], "n": n,
                "iterations": case["iterations"], "seed": seed, **row,
            })
            bar.update(1)
    meta = {"n": n, "seed": seed, "p0": [complex_pair(z) for z in p0], "format": fmt}
    with open(os.path.join(out, "summary.json"), "w") as fh:
        json.dump(jsonable({"meta": meta, "rows": rows}), fh, indent=1)
    with open(os.path.join(out, "summary.md"), "w") as fh:
        fh.write(summary_markdown(rows, meta))
    return rows


def run(out="figures", n=7, seed=0, alpha=0.1, fmt="png", dpi=100, cases=None, progress=None):
    """Regenerate the paper's figures: :func:`compute` then :func:`write` into ``out``, for
    ``cases`` (default ``paper_cases(alpha)``); returns the summary rows (every row's
    ``agree`` is True when the predictions hold). ``progress``: None/False, no bar; True, one
    bar over the checks and the figures; or a tqdm bar of ``2 * len(cases)`` steps."""
    cases = paper_cases(alpha) if cases is None else cases
    with stepping(progress, 2 * len(cases), "figures") as bar:
        results = compute(cases, n=n, seed=seed, progress=bar)
        return write(out, results, n=n, seed=seed, fmt=fmt, dpi=dpi, progress=bar)
