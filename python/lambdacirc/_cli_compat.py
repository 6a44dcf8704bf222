"""Names that ``lambdacirc.cli`` held before the paper's experiment, the phase map and the
text helpers moved to their own modules: each still resolves from ``lambdacirc.cli`` for one
release, with a DeprecationWarning naming its new home."""

from __future__ import annotations

import importlib
import warnings

# old name in lambdacirc.cli → (module, name there)
_MOVED = {
    "FORMATIONS": ("lambdacirc.phase_map", "FORMATIONS"),
    "PAPER_LAMBDA_VALUES": ("lambdacirc.figures", "PAPER_LAMBDA_VALUES"),
    "FIGURES_MAX_STEPS": ("lambdacirc.figures", "MAX_STEPS"),
    "paper_cases": ("lambdacirc.figures", "paper_cases"),
    "check_case": ("lambdacirc.figures", "check_case"),
    "figures_numerics": ("lambdacirc.figures", "compute"),
    "run_figures": ("lambdacirc._cli_compat", "run_figures"),
    "phase_map_data": ("lambdacirc._cli_compat", "phase_map_data"),
    "plot_phase_map": ("lambdacirc._cli_compat", "plot_phase_map"),
    "PHASE_MAP_FIGSIZE": ("lambdacirc.plot", "PHASE_MAP_FIGSIZE"),
    "MAX_NUMBER_CHARS": ("lambdacirc._parse", "MAX_NUMBER_CHARS"),
}
# where the wrappers below point users to
_NEW_HOME = {
    "run_figures": "lambdacirc.figures.run (or compute + write)",
    "phase_map_data": "lambdacirc.phase_map.compute",
    "plot_phase_map": "lambdacirc.plot.phase_map",
}


def moved(name):
    """The object the old ``lambdacirc.cli.<name>`` now is, with a DeprecationWarning;
    AttributeError for a name that never existed."""
    if name not in _MOVED:
        raise AttributeError(f"module 'lambdacirc.cli' has no attribute {name!r}")
    module, new = _MOVED[name]
    where = _NEW_HOME.get(name, f"{module}.{new}")
    warnings.warn(f"lambdacirc.cli.{name} is deprecated; use {where}", DeprecationWarning,
                  stacklevel=3)
    return getattr(importlib.import_module(module), new)


def run_figures(out, n=7, seed=0, fmt="png", quiet=False, dpi=100, cases=None, results=None):
    """The old ``cli.run_figures``: :func:`lambdacirc.figures.write` of ``results`` (default
    :func:`lambdacirc.figures.compute` of ``cases``); a bar unless ``quiet``."""
    from . import _progress, figures

    cases = figures.paper_cases() if cases is None else cases
    with _progress.bar(len(cases), "figures", quiet=quiet) as bar:
        if results is None:
            results = figures.compute(cases, n=n, seed=seed)
        return figures.write(out, results, n=n, seed=seed, fmt=fmt, dpi=dpi, progress=bar)


def phase_map_data(preset, n, alpha, re_min, re_max, im_min, im_max, res, quiet=False):
    """The old ``cli.phase_map_data``: :func:`lambdacirc.phase_map.compute` with a bar unless
    ``quiet``."""
    from . import _progress, phase_map

    with _progress.bar(res[1], "phase map", quiet=quiet) as bar:
        return phase_map.compute(preset, n, alpha, re_min, re_max, im_min, im_max, res,
                                 progress=bar)


def plot_phase_map(data, path, dpi=100):
    """The old ``cli.plot_phase_map``: :func:`lambdacirc.plot.phase_map` shaded by
    :func:`lambdacirc.phase_map.shade` with the paper's λ marked."""
    from . import figures, phase_map, plot

    return plot.phase_map(data, path, dpi=dpi, shade=phase_map.shade(data["rate"]),
                          marks=figures.FIGURE_LAMBDAS)
