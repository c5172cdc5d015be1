"""The summary table and the plot of a finished sweep."""

from __future__ import annotations

import math
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc

def is_numeric(t: pa.Table, column: str) -> bool:
    """Whether the table has the column and it holds numbers."""
    if column not in t.column_names:
        return False
    kind = t.schema.field(column).type
    return pa.types.is_floating(kind) or pa.types.is_integer(kind)


def summarize(t: pa.Table, summary_metrics: list[str]) -> pa.Table:
    """One row per (scenario, strategy): the number of runs, of failed runs (status
    other than ok), and the mean, smallest and largest of each of ``summary_metrics``
    (the schema's ``summary``) that the table holds as numbers, over the runs that
    finished."""
    keys = ["scenario", "strategy"]
    counts = t.group_by(keys, use_threads=False).aggregate([("run", "count")]).rename_columns(keys + ["runs"])
    failed = pc.not_equal(t.column("status"), "ok")
    failures = (
        t.append_column("failed", pc.cast(failed, pa.int64()))
        .group_by(keys, use_threads=False)
        .aggregate([("failed", "sum")])
        .rename_columns(keys + ["failed"])
    )
    ok = t.filter(pc.equal(t.column("status"), "ok"))
    metrics = [m for m in summary_metrics if is_numeric(t, m)]
    aggregations = [(m, f) for m in metrics for f in ("mean", "min", "max")]
    stats = ok.group_by(keys, use_threads=False).aggregate(aggregations) if aggregations else None
    summary = counts.join(failures, keys)
    if stats is not None and stats.num_rows:
        summary = summary.join(stats, keys)
    return summary.sort_by([("scenario", "ascending"), ("strategy", "ascending")])


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def markdown(summary: pa.Table) -> str:
    """The summary as a markdown table."""
    cols = summary.column_names
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in summary.to_pylist():
        lines.append("| " + " | ".join(_cell(r[c]) for c in cols) + " |")
    return "\n".join(lines) + "\n"


def plot(t: pa.Table, axes: list[str], metric: str, path: Path) -> bool:
    """The metric over the first two design columns (a scatter coloured by the metric),
    or over the only one, one panel per (scenario, strategy); False when there is no
    numeric design column or no such metric to plot."""
    numeric = [a for a in axes if is_numeric(t, a)]
    if not numeric or metric not in t.column_names:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = t.filter(pc.equal(t.column("status"), "ok"))
    groups = sorted({(r["scenario"], r["strategy"]) for r in ok.select(["scenario", "strategy"]).to_pylist()})[:6]
    if not groups:
        return False
    cols = min(3, len(groups))
    rows = math.ceil(len(groups) / cols)
    fig, panels = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.8 * rows), squeeze=False)
    for ax, (scenario, strategy) in zip(panels.ravel(), groups):
        mask = pc.and_(pc.equal(ok.column("scenario"), scenario), pc.equal(ok.column("strategy"), strategy))
        g = ok.filter(mask)
        x = g.column(numeric[0]).to_numpy(zero_copy_only=False)
        y = g.column(metric).to_numpy(zero_copy_only=False)
        if len(numeric) >= 2:
            z = g.column(numeric[1]).to_numpy(zero_copy_only=False)
            sc = ax.scatter(x, z, c=y, s=14, cmap="viridis")
            fig.colorbar(sc, ax=ax, label=metric)
            ax.set_ylabel(numeric[1])
        else:
            ax.plot(x, y, ".", ms=4)
            ax.set_ylabel(metric)
        ax.set_xlabel(numeric[0])
        ax.set_title(f"{Path(scenario).name}, {strategy}", fontsize=10)
    for ax in panels.ravel()[len(groups) :]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
