"""The output folder of a sweep: one Parquet file per finished chunk, assembled into
``results.parquet``, and a manifest that ties the folder to one plan.

Each chunk's rows are written to a temporary name, flushed to the disk and renamed into
``parts/``, so a part file is either whole or absent, whatever interrupts the sweep. A
restarted sweep reads the run ids of the parts already there and submits only the
others; a part it cannot read (cut short by a disk or a machine that failed anyway) is
moved aside with a warning and its runs are run again. The assembled table holds every
run once (``assemble`` refuses duplicates rather than hide them).
"""

from __future__ import annotations

import json
import math
import os
import uuid
import warnings
from collections import Counter
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .evaluator import SweepError
from .plan import Plan, Run

#: The columns every row starts with, before the design's.
BASE = ["run", "scenario", "strategy", "seed"]
#: The columns after the design's, before the metrics.
STATUS = ["status", "error"]

MANIFEST = "sweep.json"
#: The evaluator's schema of the metrics and checks, kept beside the results.
SCHEMA = "schema.json"
RESULTS = "results.parquet"
#: The suffix of a part that could not be read, moved aside.
UNREADABLE = ".unreadable"


class UnreadablePart(UserWarning):
    """A part file that cannot be read; its runs are run again."""


def write_durably(path: Path, write) -> None:
    """``write(file)`` to a temporary name beside ``path``, flushed to the disk, then
    renamed to ``path`` and the rename itself flushed (the folder, on POSIX): after a
    power loss the file is whole or absent, never empty."""
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    with open(tmp, "wb") as f:
        write(f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    if os.name == "posix":
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def schema_columns(schema: dict) -> list[str]:
    """The metric and check columns of the evaluator's schema (``batch --schema``), in
    its order: the metrics by name, the checks prefixed ``check_``."""
    return [f["name"] for f in schema["metrics"]] + ["check_" + f["name"] for f in schema["checks"]]


def list_checks(schema: dict) -> set[str]:
    """The checks of the evaluator's schema that are lists (written joined by commas)."""
    return {f["name"] for f in schema["checks"] if f["type"] == "list"}


def row(run: Run, result: dict) -> dict[str, Any]:
    """The result row of a run: its id, scenario, strategy and seed, the design's
    columns, the status, the metrics, and the checks prefixed ``check_`` (the list of
    non-finite signals joined by commas), each in the order of the result line."""
    r: dict[str, Any] = {"run": run.id, "scenario": run.scenario, "strategy": run.strategy, "seed": run.seed}
    r.update(run.columns)
    r["status"] = result.get("status")
    r["error"] = result.get("error")
    r.update(result.get("metrics") or {})
    for k, v in (result.get("checks") or {}).items():
        r["check_" + k] = ",".join(v) if isinstance(v, list) else v
    return r


def table(rows: list[dict[str, Any]], order: list[str] | None = None) -> pa.Table:
    """Rows as a table with the union of their keys (the first rows may be failures
    without metrics), in ``order`` first and then as first seen."""
    keys: list[str] = list(order or [])
    seen = set(keys)
    for r in rows:
        for k in r:
            if k not in seen:
                keys.append(k)
                seen.add(k)
    return pa.table({k: pa.array([r.get(k) for r in rows]) for k in keys})


class Store:
    """The output folder of one plan."""

    def __init__(self, out: str | Path, plan: Plan, evaluator_digest: str, schema: dict | None = None):
        """``schema`` is the evaluator's (``Evaluator.schema``); without it, the one that
        :meth:`open` kept in the folder is read."""
        self.out = Path(out)
        self.schema = schema
        self.parts = self.out / "parts"
        self.plan = plan
        self.manifest = {
            "plan": plan.digest(),
            "evaluator": evaluator_digest,
            "runs": len(plan.runs),
            "design_columns": plan.design_columns,
            "about": plan.about,
        }

    def open(self) -> None:
        """Create the folder, or check that it holds this same plan run by the same
        evaluator (a folder of another sweep is never mixed into)."""
        path = self.out / MANIFEST
        if path.exists():
            old = json.loads(path.read_text())
            if old.get("plan") != self.manifest["plan"]:
                raise SweepError(f"{self.out} holds another sweep (a different design): choose another --out, or delete it")
            if old.get("evaluator") != self.manifest["evaluator"]:
                raise SweepError(
                    f"{self.out} was started with another evaluator build or other FMUs: its rows would not be "
                    f"comparable; choose another --out, or delete it"
                )
        self.parts.mkdir(parents=True, exist_ok=True)
        self._write_atomic(path, json.dumps(self.manifest, indent=2).encode())
        if self.schema is not None:
            self._write_atomic(self.out / SCHEMA, json.dumps(self.schema, indent=2).encode())

    def _write_atomic(self, path: Path, data: bytes) -> None:
        write_durably(path, lambda f: f.write(data))

    def evaluator_schema(self) -> dict:
        """The evaluator's schema: the one given, or else the one kept in the folder."""
        if self.schema is None:
            path = self.out / SCHEMA
            if not path.is_file():
                raise SweepError(f"{path} is missing: the folder was not opened with the evaluator's schema")
            self.schema = json.loads(path.read_text())
        return self.schema

    def columns(self) -> list[str]:
        """The known columns, in the order a row has them: the metrics and checks in the
        order of the evaluator's schema."""
        return BASE + self.plan.design_columns + STATUS + schema_columns(self.evaluator_schema())

    def summary_metrics(self) -> list[str]:
        """The metrics the summary reports, as the evaluator's schema chooses them."""
        schema = self.evaluator_schema()
        if "summary" not in schema:
            raise SweepError(f"{self.out / SCHEMA} has no summary list: it was written by an older evaluator")
        return schema["summary"]

    def part_files(self) -> list[Path]:
        return sorted(self.parts.glob("part-*.parquet")) if self.parts.exists() else []

    def done(self) -> set[int]:
        """The run ids already written. A part that cannot be read is renamed with the
        suffix ``.unreadable`` (kept for a look, no longer a part) and its runs count as
        not done, with a warning naming it."""
        ids: set[int] = set()
        for f in self.part_files():
            try:
                # The whole table, not only its run column: a part whose other columns
                # are damaged would otherwise pass here and fail at assembly.
                runs = pq.read_table(f).column("run").to_pylist()
            except (pa.ArrowException, OSError, KeyError) as e:
                aside = f.with_name(f.name + UNREADABLE)
                os.replace(f, aside)
                warnings.warn(
                    f"{f} cannot be read ({type(e).__name__}: {e}); moved to {aside.name}, its runs are run again",
                    UnreadablePart,
                    stacklevel=2,
                )
                continue
            ids.update(runs)
        return ids

    def write_part(self, rows: list[dict[str, Any]]) -> Path:
        """Write one chunk's rows as a new part file, whole or not at all."""
        first = min(r["run"] for r in rows)
        path = self.parts / f"part-{first:09d}-{uuid.uuid4().hex[:8]}.parquet"
        t = table(rows, self.columns())
        write_durably(path, lambda f: pq.write_table(t, f))
        return path

    def assemble(self) -> pa.Table:
        """Every part as one table sorted by run, written to ``results.parquet``; fails
        when a run is missing or appears twice."""
        tables = [pq.read_table(f) for f in self.part_files()]
        if not tables:
            raise SweepError(f"{self.parts} has no results")
        t = pa.concat_tables(tables, promote_options="permissive")
        order = [c for c in self.columns() if c in t.column_names]
        t = t.select(order + [c for c in t.column_names if c not in order])
        t = t.sort_by("run")
        runs = t.column("run").to_pylist()
        if len(set(runs)) != len(runs):
            dup = sorted(r for r, n in Counter(runs).items() if n > 1)[:5]
            raise SweepError(f"{self.out}: runs {dup} appear more than once")
        missing = {r.id for r in self.plan.runs} - set(runs)
        if missing:
            raise SweepError(f"{self.out}: {len(missing)} runs have no row yet (for instance {sorted(missing)[:5]})")
        write_durably(self.out / RESULTS, lambda f: pq.write_table(t, f))
        return t


def rows_equal(a: list[dict], b: list[dict]) -> bool:
    """Row lists equal value for value, with NaN equal to NaN and null to null."""
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if x.keys() != y.keys():
            return False
        for k in x:
            u, v = x[k], y[k]
            if isinstance(u, float) and isinstance(v, float) and math.isnan(u) and math.isnan(v):
                continue
            if u != v:
                return False
    return True
