"""Parameter sweeps and robustness studies of the die-cushion loop on Dask.

A sweep is a plan of closed-loop runs (a designed grid, Latin hypercube or Monte Carlo
sample over ``component.variable`` ranges, or explicit evaluator lines), run in chunks as
Dask tasks that each call the project's batch evaluator, and written as Parquet, one row
per run, resumably. ``python -m sweep --help`` is the command line; :func:`run_plan` is
the same from Python.
"""

from __future__ import annotations

#: The public names, imported on first use: a worker that only runs tasks
#: (``sweep.task``) does not pay for pyarrow and scipy.
_EXPORTS = {
    "Evaluator": "evaluator",
    "EvaluatorError": "evaluator",
    "SweepError": "evaluator",
    "Outcome": "engine",
    "SweepFailed": "engine",
    "execute": "engine",
    "Plan": "plan",
    "Run": "plan",
    "lines_plan": "plan",
    "sweep_plan": "plan",
    "finish": "api",
    "run_plan": "api",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'sweep' has no attribute {name!r}")
