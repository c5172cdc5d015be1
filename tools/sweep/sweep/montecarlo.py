"""The Monte Carlo robustness study (``cargo run -p experiments --bin montecarlo``)
through the sweep: the same runs, drawn by the evaluator's own sampler, run as chunks on
Dask, and the same report, written by the evaluator from the result rows.

The study's plant variations come from its seeded PCG generator in Rust, so the design
is asked of the evaluator (``batch montecarlo-design``) rather than drawn again here:
the same ``--samples`` and ``--seed`` give the same runs as the in-process study, in its
order, and the report (``batch montecarlo-report``) is its markdown, computed from the
rows' checks.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from .api import finish
from .evaluator import Evaluator, SweepError
from .plan import Plan, lines_plan
from .store import list_checks

#: The report's file name in the output folder.
REPORT = "montecarlo.md"


def montecarlo_plan(evaluator: Evaluator, samples: int, seed: int, strategies: list[str]) -> Plan:
    if samples < 1:
        raise SweepError(f"--samples {samples}: at least 1")
    requests = evaluator.montecarlo_design(samples, seed, strategies)
    # The table's design columns are the schema's, in its order (the sample first,
    # then the factors as the study orders them), whatever order a line has.
    columns = [f["name"] for f in evaluator.schema()["design"]]
    for q in requests:
        q["design"] = {k: q["design"][k] for k in columns}
    about = {"kind": "montecarlo", "samples": samples, "seed": seed, "strategies": strategies}
    return lines_plan(evaluator, requests, about)


def run_montecarlo(
    evaluator: Evaluator,
    samples: int,
    seed: int,
    strategies: list[str],
    execute: Callable[[Plan], object],
    command: str,
) -> tuple[Plan, str]:
    """Run the study with ``execute(plan)`` (which writes the rows to the output folder
    ``execute`` knows), then write and return its report."""
    plan = montecarlo_plan(evaluator, samples, seed, strategies)
    outcome = execute(plan)
    out = Path(outcome.out)
    schema = evaluator.schema()
    plot = schema["montecarlo_plot"]
    table = finish(out, plan, plot["metric"], plot["axes"])
    failed = [r for r in table.select(["run", "status", "error"]).to_pylist() if r["status"] == "error"]
    if failed:
        raise SweepError(f"{len(failed)} runs of the study failed, e.g. run {failed[0]['run']}: {failed[0]['error']}")
    checks = [c for c in table.column_names if c.startswith("check_")]
    # The table joins a list check by commas; the report reads the list back.
    lists = list_checks(schema)
    rows = []
    for r in table.select(["sample", "scenario", "strategy", *checks]).to_pylist():
        c = {k[len("check_") :]: r[k] for k in checks}
        for name in lists:
            c[name] = [s for s in (c.get(name) or "").split(",") if s]
        rows.append({"sample": r["sample"], "scenario": r["scenario"], "strategy": r["strategy"], "checks": c})
    md = evaluator.montecarlo_report(rows, samples, seed, strategies, command)
    (out / REPORT).write_text(md)
    return plan, md
