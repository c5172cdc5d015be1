"""Running a plan on Dask: chunks of runs as tasks, each task one process of the batch
evaluator on a worker, the results written chunk by chunk as they arrive.

Where a worker finds the evaluator:

- **shared path** (the default): the batch binary, the FMU folder and the scenario files
  are at the same absolute paths on every worker as on the client (a shared file system,
  or the same checkout everywhere);
- **shipped** (``ship_files=True``, ``--ship``): the client reads them and a worker
  plugin writes them into each worker's local directory, also on workers that join or
  restart later; the tasks then name them relative to that directory.

The sweep package itself goes to a cluster of other machines with ``Client.upload_file``.

A task that fails is retried once; a worker that dies takes its task with it, and the
scheduler gives the task to another worker. The client writes each chunk once, when its
task's result arrives, so neither loses or duplicates a run.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
import time
import uuid
import zipfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

from distributed import Client, LocalCluster, as_completed

from .evaluator import Evaluator
from .plan import Plan, Run
from .store import Store, row
from . import shipping
from .shipping import ShipFiles
from .task import Files, run_chunk


class SweepFailed(RuntimeError):
    """A chunk could not be run even after its retries; the chunks written so far stay,
    and the same command resumes from them."""


def file_digest(paths: list[Path]) -> str:
    """A hash of the files' contents, in order."""
    h = hashlib.sha256()
    for p in paths:
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def scenario_source(path: str) -> Path:
    """The file to ship for a scenario path (a folder's SystemStructure.ssd)."""
    p = Path(path)
    return p / "SystemStructure.ssd" if p.is_dir() else p


def evaluator_files(evaluator: Evaluator, plan: Plan) -> list[Path]:
    """Every file the runs depend on: the binary, the FMUs, the scenario files."""
    fmus = sorted(evaluator.fmu_dir.glob("*.fmu"))
    return [evaluator.batch, *fmus, *[scenario_source(p) for p in plan.scenario_files.values()]]


def shared_files(evaluator: Evaluator, plan: Plan, digest: str) -> Files:
    return Files(False, str(evaluator.batch), str(evaluator.fmu_dir), dict(plan.scenario_files), digest)


def ship(client: Client, evaluator: Evaluator, plan: Plan, digest: str) -> Files:
    """Register the plugin that puts the evaluator's files on every worker, and upload
    this package, so that workers of another machine can import the tasks."""
    files = {"bin/batch": (evaluator.batch.read_bytes(), True)}
    for f in sorted(evaluator.fmu_dir.glob("*.fmu")):
        files[f"fmu/{f.name}"] = (f.read_bytes(), False)
    scenarios = {}
    for i, (name, path) in enumerate(sorted(plan.scenario_files.items())):
        src = scenario_source(path)
        rel = f"scenarios/{i}-{src.name}"
        files[rel] = (src.read_bytes(), False)
        scenarios[name] = rel
    upload_package(client)
    # By value: a worker that joins later unpickles the plugin before the upload is in place.
    import cloudpickle

    cloudpickle.register_pickle_by_value(shipping)
    try:
        client.register_plugin(ShipFiles(digest, files), name=f"sweep-files-{digest[:16]}")
    finally:
        cloudpickle.unregister_pickle_by_value(shipping)
    return Files(True, "bin/batch", "fmu", scenarios, digest)


def upload_package(client: Client) -> None:
    """Send this package to every worker as a zip on its import path."""
    package = Path(__file__).resolve().parent
    with tempfile.TemporaryDirectory(prefix="sweep-upload-") as tmp:
        archive = Path(tmp) / "sweep_package.zip"
        with zipfile.ZipFile(archive, "w") as z:
            for f in sorted(package.glob("*.py")):
                z.write(f, f"sweep/{f.name}")
        client.upload_file(str(archive))


def chunks(runs: list[Run], size: int) -> list[list[Run]]:
    return [runs[i : i + size] for i in range(0, len(runs), size)]


def default_chunk_size(runs: int, workers: int) -> int:
    """About four chunks per worker (so a slow chunk does not hold up the end), at most
    100 runs each (a lost worker costs at most one chunk), at least one run."""
    return max(1, min(100, math.ceil(runs / (4 * max(1, workers)))))


@contextmanager
def connect(client: Client | None, scheduler: str | None, workers: int | None) -> Iterator[Client]:
    """The given client, a client of the scheduler at ``scheduler``, or a LocalCluster of
    ``workers`` single-threaded worker processes (default: one per core)."""
    if client is not None:
        yield client
        return
    if scheduler:
        c = Client(scheduler, timeout="30s")
        try:
            yield c
        finally:
            c.close()
        return
    cluster = LocalCluster(
        n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


@dataclass
class Outcome:
    """What a call of :func:`execute` did."""

    out: Path
    runs: int
    #: Runs that were already in the output folder and were not run again.
    skipped: int
    #: Runs submitted to the cluster.
    submitted: int
    chunks: int
    #: Wall time from the first submission to the last part written, s.
    compute_s: float
    #: Wall time of connecting to or starting the cluster (and shipping), s.
    startup_s: float


def execute(
    plan: Plan,
    evaluator: Evaluator,
    out: str | Path,
    *,
    client: Client | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    ship_files: bool = False,
    chunk_size: int | None = None,
    progress: bool = True,
    on_chunk: Callable[[int, Client], None] | None = None,
) -> Outcome:
    """Run the plan's runs that ``out`` does not hold yet and write their rows there.

    ``on_chunk(chunks_written, client)`` is called after each part file is written.
    """
    digest = file_digest(evaluator_files(evaluator, plan))
    store = Store(out, plan, digest)
    store.open()
    done = store.done()
    pending = [r for r in plan.runs if r.id not in done]
    by_id = {r.id: r for r in pending}
    outcome = Outcome(Path(out), len(plan.runs), len(plan.runs) - len(pending), len(pending), 0, 0.0, 0.0)
    if not pending:
        return outcome
    started = time.perf_counter()
    with connect(client, scheduler, workers) as c:
        files = ship(c, evaluator, plan, digest) if ship_files else shared_files(evaluator, plan, digest)
        if scheduler and not ship_files:
            upload_package(c)
        n_workers = max(1, sum(c.nthreads().values()))
        size = chunk_size or default_chunk_size(len(pending), n_workers)
        todo = chunks(pending, size)
        outcome.chunks = len(todo)
        outcome.startup_s = time.perf_counter() - started
        started = time.perf_counter()
        tag = uuid.uuid4().hex[:8]
        futures = [
            c.submit(run_chunk, [r.request() for r in ch], files, key=f"sweep-{tag}-{ch[0].id}", retries=1, pure=False)
            for ch in todo
        ]
        ids_of = {f.key: [r.id for r in ch] for f, ch in zip(futures, todo)}
        from tqdm import tqdm

        bar = tqdm(total=len(pending), unit="run", disable=not progress, smoothing=0.05, desc="sweep")
        written = 0
        try:
            for fut in as_completed(futures):
                try:
                    lines = fut.result()
                except Exception as e:
                    raise SweepFailed(
                        f"a chunk failed ({type(e).__name__}: {e}); {written} chunks were written to {out}: "
                        f"run the same command again to resume"
                    ) from e
                rows = chunk_rows(lines, ids_of[fut.key], by_id)
                store.write_part(rows)
                fut.release()
                written += 1
                bar.update(len(rows))
                if on_chunk is not None:
                    on_chunk(written, c)
        finally:
            bar.close()
            for f in futures:
                f.cancel()
        outcome.compute_s = time.perf_counter() - started
    return outcome


def chunk_rows(lines: list, ids: list[int], runs: dict[int, Run]) -> list[dict]:
    """The rows of one chunk: one per run of the chunk, whatever the evaluator wrote."""
    results = {}
    for line in lines:
        r = json.loads(line)
        if r.get("id") in runs and r["id"] not in results:
            results[r["id"]] = r
    rows = []
    for i in ids:
        result = results.get(i) or {"status": "error", "error": "the evaluator returned no line for this run"}
        rows.append(row(runs[i], result))
    return rows
