"""Parameter sweeps and robustness studies of the die-cushion loop on Dask.

A sweep is a plan of closed-loop runs (a designed grid, Latin hypercube or Monte Carlo
sample over ``component.variable`` ranges, or explicit evaluator lines), run in chunks as
Dask tasks that each call the project's batch evaluator, and written as Parquet, one row
per run, resumably. ``python -m sweep --help`` is the command line; :func:`run_plan` is
the same from Python.
"""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from .engine import Outcome, SweepFailed, execute
from .evaluator import Evaluator, EvaluatorError, SweepError
from .plan import Plan, Run, lines_plan, sweep_plan
from . import report

__all__ = [
    "Evaluator",
    "EvaluatorError",
    "Outcome",
    "Plan",
    "Run",
    "SweepError",
    "SweepFailed",
    "execute",
    "finish",
    "lines_plan",
    "run_plan",
    "sweep_plan",
]


def finish(out: str | Path, plan: Plan, metric: str = "overshoot", axes: list[str] | None = None) -> pa.Table:
    """Assemble ``results.parquet`` and write ``summary.md``, ``summary.parquet`` and,
    when the design has a numeric column, ``<metric>.png``."""
    from .store import Store

    out = Path(out)
    store = Store(out, plan, "")
    table = store.assemble()
    summary = report.summarize(table)
    pq.write_table(summary, out / "summary.parquet")
    (out / "summary.md").write_text(report.markdown(summary))
    report.plot(table, axes if axes is not None else plan.design_columns, metric, out / f"{metric}.png")
    return table


def run_plan(plan: Plan, evaluator: Evaluator, out: str | Path, *, metric: str = "overshoot", axes=None, **options) -> tuple[Outcome, pa.Table]:
    """Run a plan (see :func:`sweep.engine.execute` for the options) and finish its
    output folder; returns what ran and the results table."""
    outcome = execute(plan, evaluator, out, **options)
    return outcome, finish(out, plan, metric, axes)
