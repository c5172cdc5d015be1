"""Running a plan on Dask: chunks of runs as tasks, each task one process of the batch
evaluator on a worker, the results written chunk by chunk as they arrive.

Where a worker finds the evaluator:

- **shared path** (the default): the batch binary, the FMU folder and the scenario files
  are at the same absolute paths on every worker as on the client (a shared file system,
  or the same checkout everywhere);
- **shipped** (``ship_files=True``, ``--ship``): the client gathers them in one folder
  and Dask's ``UploadDirectory`` plugin unpacks it on every nanny, also on those that
  join later (a restarted worker process keeps its nanny's copy); the tasks then name
  them relative to that folder.

The sweep package itself goes to a cluster of other machines with ``Client.upload_file``.
A scheduler address may be ``tls://`` with the CA and this client's certificate
(:func:`tls_security`), the way to run on a network that others share.

A task that fails is retried once; a worker that dies takes its task with it, and the
scheduler gives the task to another worker. The client writes each chunk once, when its
task's result arrives, so neither loses or duplicates a run.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import ssl
import tempfile
import time
import uuid
import zipfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

from distributed import Client, LocalCluster, Security, as_completed
from distributed.diagnostics.plugin import UploadDirectory

from .evaluator import Evaluator, SweepError
from .plan import Plan, Run
from .store import Store, row
from .task import Files, run_chunk, shipped_name

#: Seconds to wait for the scheduler to answer, and for its first worker.
CONNECT_TIMEOUT = 10.0
WORKER_WAIT = 60.0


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
    """Put the evaluator's files on every worker, with Dask's own ``UploadDirectory``,
    and upload this package, so that workers of another machine can import the tasks.

    ``UploadDirectory`` is a scheduler plugin: the scheduler keeps it and gives its
    nanny plugin to every nanny that registers later, which unpacks the folder before it
    starts its worker. What it leaves to us, done in :meth:`Files.local`: the folder
    lands in the nanny's directory (the parent of the worker's), and the zip it travels
    in drops the binary's executable bit. Workers started without a nanny get nothing.
    """
    scenarios = {}
    with tempfile.TemporaryDirectory(prefix="sweep-ship-") as tmp:
        root = Path(tmp) / shipped_name(digest)
        (root / "bin").mkdir(parents=True)
        (root / "fmu").mkdir()
        (root / "scenarios").mkdir()
        shutil.copyfile(evaluator.batch, root / "bin" / "batch")
        for f in sorted(evaluator.fmu_dir.glob("*.fmu")):
            shutil.copyfile(f, root / "fmu" / f.name)
        for i, (name, path) in enumerate(sorted(plan.scenario_files.items())):
            src = scenario_source(path)
            rel = f"scenarios/{i}-{src.name}"
            shutil.copyfile(src, root / rel)
            scenarios[name] = rel
        # No skipped names: the defaults leave out any file under a folder named
        # "tests" or "docs", anywhere in the temporary folder's absolute path too.
        upload = UploadDirectory(str(root), skip_words=(), skip=())
        # The folder's name is the files' digest: a cluster that has it already is not
        # sent it again, which would rewrite a binary that another sweep's tasks run.
        upload.idempotent = True
        client.register_plugin(upload)
    upload_package(client)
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


def tls_security(scheduler: str | None, ca_file: str | None, cert: str | None, key: str | None) -> Security | None:
    """The ``distributed.Security`` of a ``tls://`` scheduler address (encryption
    required, this client known by its certificate), or None for a plain one; checked
    before any contact."""
    given = {"--tls-ca-file": ca_file, "--tls-cert": cert, "--tls-key": key}
    tls = bool(scheduler) and scheduler.startswith("tls://")
    if not tls:
        if any(given.values()):
            names = ", ".join(k for k, v in given.items() if v)
            raise SweepError(f"{names} given, but the scheduler address {scheduler!r} is not tls://HOST:PORT")
        return None
    missing = [k for k in ("--tls-ca-file", "--tls-cert") if not given[k]]
    if missing:
        raise SweepError(f"the scheduler {scheduler} is tls://: give {' and '.join(missing)} (and --tls-key, unless the certificate file holds the key)")
    for k, v in given.items():
        if v and not Path(v).is_file():
            raise SweepError(f"{k} {v}: no such file")
    return Security(tls_ca_file=ca_file, tls_client_cert=cert, tls_client_key=key, require_encryption=True)


def connect_failure(scheduler: str, timeout: float, e: BaseException) -> str:
    """What went wrong when ``Client(scheduler)`` raised ``e``."""
    if isinstance(e, TimeoutError) or str(e).startswith("Timed out"):
        # Dask retries until the timeout and then says only that; the last attempt's
        # error (refused, unreachable) is its cause, when that attempt had one to say.
        last = e.__cause__
        cause = f" (last: {type(last).__name__}: {last})" if last is not None and str(last) else ""
        return (
            f"no answer from the scheduler at {scheduler} within {timeout:g} s (--connect-timeout): {e}{cause}; "
            f"check that it runs and that the address is right"
        )
    # The connection was made and then closed: most often TLS, a client certificate
    # that the cluster's CA did not sign, or plain TCP to a tls:// scheduler.
    return (
        f"the scheduler at {scheduler} closed the connection ({type(e).__name__}: {e}): for a tls:// scheduler, "
        f"--tls-cert must be signed by the CA the cluster trusts; a tcp:// address must not be a tls:// scheduler's"
    )


@contextmanager
def connect(
    client: Client | None,
    scheduler: str | None,
    workers: int | None,
    *,
    security: Security | None = None,
    connect_timeout: float = CONNECT_TIMEOUT,
) -> Iterator[Client]:
    """The given client, a client of the scheduler at ``scheduler``, or a LocalCluster of
    ``workers`` single-threaded worker processes (default: one per core)."""
    if client is not None:
        yield client
        return
    if scheduler:
        try:
            c = Client(scheduler, timeout=connect_timeout, security=security)
        except ssl.SSLError as e:
            raise SweepError(f"the TLS files for {scheduler} cannot be used: {e}") from None
        except (OSError, TimeoutError) as e:
            raise SweepError(connect_failure(scheduler, connect_timeout, e)) from None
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


def wait_for_a_worker(client: Client, seconds: float) -> None:
    """Return once the cluster has a worker; a SweepError after ``seconds`` without one
    (a scheduler alone would otherwise hold the sweep at 0 runs without a word)."""
    try:
        client.wait_for_workers(1, timeout=seconds)
    except TimeoutError:
        raise SweepError(
            f"the scheduler at {client.scheduler.address} has had no worker for {seconds:g} s (--worker-wait): "
            f"start workers with `dask worker {client.scheduler.address}`, or wait longer"
        ) from None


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
    security: Security | None = None,
    connect_timeout: float = CONNECT_TIMEOUT,
    worker_wait: float = WORKER_WAIT,
) -> Outcome:
    """Run the plan's runs that ``out`` does not hold yet and write their rows there.

    ``on_chunk(chunks_written, client)`` is called after each part file is written.
    ``security`` is that of a ``tls://`` scheduler (:func:`tls_security`);
    ``connect_timeout`` bounds the wait for the scheduler's answer and ``worker_wait``
    that for its first worker, in seconds.
    """
    digest = file_digest(evaluator_files(evaluator, plan))
    store = Store(out, plan, digest, evaluator.schema())
    store.open()
    done = store.done()
    pending = [r for r in plan.runs if r.id not in done]
    by_id = {r.id: r for r in pending}
    outcome = Outcome(Path(out), len(plan.runs), len(plan.runs) - len(pending), len(pending), 0, 0.0, 0.0)
    if not pending:
        return outcome
    started = time.perf_counter()
    with connect(client, scheduler, workers, security=security, connect_timeout=connect_timeout) as c:
        wait_for_a_worker(c, worker_wait)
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
