"""Finishing a sweep's output folder, and running a plan from start to finish."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from . import report
from .engine import Outcome, execute
from .evaluator import Evaluator
from .plan import Plan
from .store import Store


def finish(out: str | Path, plan: Plan, metric: str = "overshoot", axes: list[str] | None = None) -> pa.Table:
    """Assemble ``results.parquet`` and write ``summary.md``, ``summary.parquet`` and,
    when the design has a numeric column, ``<metric>.png``."""
    out = Path(out)
    store = Store(out, plan, "")
    table = store.assemble()
    summary = report.summarize(table, store.summary_metrics())
    pq.write_table(summary, out / "summary.parquet")
    (out / "summary.md").write_text(report.markdown(summary))
    report.plot(table, axes if axes is not None else plan.design_columns, metric, out / f"{metric}.png")
    return table


def run_plan(plan: Plan, evaluator: Evaluator, out: str | Path, *, metric: str = "overshoot", axes=None, **options) -> tuple[Outcome, pa.Table]:
    """Run a plan (see :func:`sweep.engine.execute` for the options) and finish its
    output folder; returns what ran and the results table."""
    outcome = execute(plan, evaluator, out, **options)
    return outcome, finish(out, plan, metric, axes)
