"""tools/sweep on a LocalCluster of two worker processes: the sweep's rows are the batch
evaluator's rows, run serially; a worker killed in the middle loses no run; a restarted
sweep skips what it wrote and redoes the parts it cannot read; bad input fails before
anything is submitted; the Monte Carlo study through the sweep is the in-process one. And
on a scheduler and two workers started by Dask's command line without the package:
shipped files and the package reach them, a worker that joins later and restarted ones.
On a TLS scheduler and worker of Dask's command line, with certificates made here by
openssl: a sweep for a client of the cluster's CA, a refusal for one of another CA. No
scheduler, or one without workers: an error line, not a traceback or a wait forever.

Most sweeps run ``sweep_short``: E1 (20 mm/s, 10 -> 100 bar, ga_eso_mpc) with the step at
0.1 s and the stop at 0.5 s instead of 1 s and 3 s, made here from E1's committed SSD.
One run takes about 4 ms (pid: 2 ms) instead of E1's 10-20 ms, so 2,000 runs take a few
seconds on two cores. The package is imported from tools/sweep; the batch and Monte
Carlo binaries are built in release once per test run (a no-op when up to date).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from conftest import fmu_dir
from helpers import REPO

SWEEP = REPO / "tools" / "sweep"
sys.path.insert(0, str(SWEEP))

from distributed import Client, LocalCluster  # noqa: E402

import sweep  # noqa: E402
from sweep import design, engine, report, store  # noqa: E402
from sweep.evaluator import Evaluator, EvaluatorError, SweepError, run_batch  # noqa: E402
from sweep.plan import Plan, Run, lines_plan, sweep_plan  # noqa: E402
from sweep.task import run_chunk  # noqa: E402


@pytest.fixture(scope="session")
def binaries() -> dict:
    """The batch evaluator and the in-process Monte Carlo study, built in release."""
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "experiments", "--bin", "batch", "--bin", "montecarlo"],
        cwd=REPO,
        check=True,
    )
    release = REPO / "target" / "release"
    return {"batch": release / "batch", "montecarlo": release / "montecarlo"}


@pytest.fixture(scope="session")
def evaluator(binaries) -> Evaluator:
    return Evaluator.find(binaries["batch"], fmu_dir())


@pytest.fixture(scope="session")
def short_ssd(tmp_path_factory) -> str:
    """E1 with the step at 0.1 s and the stop at 0.5 s."""
    text = (REPO / "experiments" / "E1" / "SystemStructure.ssd").read_text()
    for old, new in [
        ('name="ref_step_time"><ssv:Real value="1.0"/>', 'name="ref_step_time"><ssv:Real value="0.1"/>'),
        ('stopTime="3.0"', 'stopTime="0.5"'),
    ]:
        assert text.count(old) == 1, f"E1's SSD no longer has {old}"
        text = text.replace(old, new)
    path = tmp_path_factory.mktemp("scenario") / "sweep_short.ssd"
    path.write_text(text)
    return str(path)


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of two single-threaded worker processes."""
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def serial_rows(evaluator: Evaluator, plan: Plan) -> list[dict]:
    """The plan run serially in one process of the batch evaluator, as result rows."""
    lines = [json.dumps(r.request(plan.scenario_files.get(r.scenario))) for r in plan.runs]
    outputs = evaluator.run_lines(lines)
    assert len(outputs) == len(plan.runs)
    by_id = {r.id: r for r in plan.runs}
    rows = [store.row(by_id[json.loads(line)["id"]], json.loads(line)) for line in outputs]
    # Through a table and back, as the sweep's rows are: same columns, same order.
    t = store.table(rows, store.Store("unused", plan, "", evaluator.schema()).columns())
    return t.to_pylist()


def short_plan(evaluator, short_ssd, points, strategies=("ga_eso_mpc",), seeds=(1,), kind="lhs") -> Plan:
    return sweep_plan(
        evaluator,
        [short_ssd],
        list(strategies),
        list(seeds),
        [design.parse_vary("plant.bulk_modulus=5.6e8:1.12e9"), design.parse_vary("controller.tuned_weight_q=100:400")],
        {},
        kind,
        points,
        5,
        1,
    )


def test_a_sweep_of_2000_runs_gives_the_serial_rows(client, evaluator, short_ssd, tmp_path):
    plan = short_plan(evaluator, short_ssd, 500, strategies=("ga_eso_mpc", "pid"), seeds=(1, 2))
    assert len(plan.runs) == 2000
    outcome, table = sweep.run_plan(plan, evaluator, tmp_path / "out", client=client, progress=False)
    assert (outcome.submitted, outcome.skipped) == (2000, 0)
    assert outcome.chunks == 20, "100 runs a chunk on two workers"
    swept = table.to_pylist()
    expected = serial_rows(evaluator, plan)
    assert [r["run"] for r in swept] == list(range(2000)), "every run once, in order"
    assert all(r["status"] == "ok" for r in swept)
    assert swept == expected, "the sweep's rows are the serial batch's, value for value"
    # The design's columns are the varied parameters, and they vary.
    assert table.column_names[:6] == ["run", "scenario", "strategy", "seed", "plant.bulk_modulus", "controller.tuned_weight_q"]
    q = table.column("controller.tuned_weight_q").to_pylist()
    assert 100 <= min(q) < 101 and 399 < max(q) <= 400
    # The summary: one row per strategy, 1000 runs each, none failed; and a PNG plot.
    summary = pq.read_table(tmp_path / "out" / "summary.parquet").to_pylist()
    assert [(s["strategy"], s["runs"], s["failed"]) for s in summary] == [("ga_eso_mpc", 1000, 0), ("pid", 1000, 0)]
    ga = [r for r in swept if r["strategy"] == "ga_eso_mpc"]
    assert summary[0]["overshoot_max"] == max(r["overshoot"] for r in ga)
    assert (tmp_path / "out" / "overshoot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "| pid | 1000 | 0 |" in (tmp_path / "out" / "summary.md").read_text()


def test_killing_a_worker_loses_no_run(client, evaluator, short_ssd, tmp_path):
    plan = short_plan(evaluator, short_ssd, 600)
    pids_before = client.run(os.getpid)
    killed = {}

    def kill_one(written: int, c: Client) -> None:
        if written != 4 or killed:
            return
        # A worker in the middle of a chunk: the chunk it holds must be run elsewhere.
        busy = [w for w, keys in c.processing().items() if keys]
        assert busy, "no worker is running a chunk"
        killed["worker"] = busy[0]
        killed["chunks"] = list(c.processing()[busy[0]])
        os.kill(pids_before[busy[0]], signal.SIGKILL)

    outcome = engine.execute(plan, evaluator, tmp_path / "out", client=client, chunk_size=20, progress=False, on_chunk=kill_one)
    assert killed, "the sweep finished before a worker could be killed"
    assert outcome.chunks == 30
    table = sweep.finish(tmp_path / "out", plan)
    runs = table.column("run").to_pylist()
    assert runs == list(range(600)), "every run once, none lost, none twice"
    assert len(list((tmp_path / "out" / "parts").glob("part-*.parquet"))) == 30
    assert table.to_pylist() == serial_rows(evaluator, plan)
    # The nanny started a new worker process in place of the killed one.
    deadline = time.monotonic() + 30
    while len(client.scheduler_info()["workers"]) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    pids_after = client.run(os.getpid)
    assert len(pids_after) == 2
    assert pids_before[killed["worker"]] not in pids_after.values()


def test_the_columns_are_the_evaluators_schema(evaluator, short_ssd, tmp_path):
    """The store lists no metric or check: its columns are ``batch --schema``'s names in
    its order, a result line writes exactly those, and an opened folder keeps the schema
    for a later reader."""
    schema = json.loads(subprocess.run([str(evaluator.batch), "--schema"], capture_output=True, text=True, check=True).stdout)
    assert evaluator.schema() == schema
    names = [f["name"] for f in schema["metrics"]]
    checks = [f["name"] for f in schema["checks"]]
    assert "overshoot" in names and "violations" in checks
    plan = short_plan(evaluator, short_ssd, 2)
    s = store.Store(tmp_path / "out", plan, "digest", schema)
    columns = s.columns()
    assert columns == store.BASE + plan.design_columns + store.STATUS + names + ["check_" + c for c in checks]
    # A real line's metrics and checks, in the order it writes them, are the schema's.
    line = json.loads(evaluator.run_lines([json.dumps(plan.runs[0].request(plan.scenario_files.get(plan.runs[0].scenario)))])[0])
    assert line["status"] == "ok", line
    assert list(line["metrics"]) == names
    assert list(line["checks"]) == checks
    assert list(store.row(plan.runs[0], line)) == columns
    # Opened, the folder keeps the schema; a store without one reads it from there.
    s.open()
    assert store.Store(tmp_path / "out", plan, "").columns() == columns
    with pytest.raises(SweepError, match="schema.json is missing"):
        store.Store(tmp_path / "elsewhere", plan, "").columns()
    # The summary's metrics are the schema's choice, and metrics of it; the list check
    # (written joined by commas) is the non-finite signals.
    assert store.Store(tmp_path / "out", plan, "").summary_metrics() == schema["summary"]
    assert schema["summary"] == ["overshoot", "build_time", "settling_time", "iae", "command_tv", "fallbacks", "min_contact", "fitness"]
    assert set(schema["summary"]) <= set(names)
    assert store.list_checks(schema) == {"non_finite"}
    one = store.table([store.row(plan.runs[0], line)], columns)
    summary = report.summarize(one, ["overshoot", "iae"]).to_pylist()[0]
    assert [k for k in summary if k.endswith("_mean")] == ["overshoot_mean", "iae_mean"]
    assert summary["iae_max"] == line["metrics"]["iae"]


def test_a_restarted_sweep_skips_what_it_wrote(client, evaluator, short_ssd, tmp_path):
    plan = short_plan(evaluator, short_ssd, 120)
    out = tmp_path / "out"

    def interrupt(written: int, c: Client) -> None:
        if written == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        engine.execute(plan, evaluator, out, client=client, chunk_size=10, progress=False, on_chunk=interrupt)
    assert len(store.Store(out, plan, "").done()) == 50
    with pytest.raises(SweepError, match="not in|have no row"):
        sweep.finish(out, plan)
    again = engine.execute(plan, evaluator, out, client=client, chunk_size=10, progress=False)
    assert (again.skipped, again.submitted, again.chunks) == (50, 70, 7)
    table = sweep.finish(out, plan)
    assert table.to_pylist() == serial_rows(evaluator, plan)
    third = engine.execute(plan, evaluator, out, client=client, progress=False)
    assert (third.skipped, third.submitted) == (120, 0)
    # The same folder with another design is refused, not mixed.
    other = short_plan(evaluator, short_ssd, 121)
    with pytest.raises(SweepError, match="holds another sweep"):
        engine.execute(other, evaluator, out, client=client, progress=False)


def test_a_resume_redoes_the_parts_it_cannot_read(client, evaluator, short_ssd, tmp_path):
    plan = short_plan(evaluator, short_ssd, 40)
    out = tmp_path / "out"
    engine.execute(plan, evaluator, out, client=client, chunk_size=10, progress=False)
    parts = sorted((out / "parts").glob("part-*.parquet"))
    assert [p.name[:14] for p in parts] == ["part-000000000", "part-000000010", "part-000000020", "part-000000030"]
    # What a power loss after an unflushed rename leaves, and a damaged file.
    parts[1].write_bytes(b"")
    parts[3].write_bytes(b"PAR1" + bytes(range(256)) * 4 + b"PAR1")
    with pytest.warns(store.UnreadablePart) as warned:
        again = engine.execute(plan, evaluator, out, client=client, chunk_size=10, progress=False)
    named = sorted(str(w.message).split(" cannot be read")[0] for w in warned if w.category is store.UnreadablePart)
    assert named == [str(parts[1]), str(parts[3])]
    assert (again.skipped, again.submitted, again.chunks) == (20, 20, 2), "exactly the two unreadable chunks"
    table = sweep.finish(out, plan)
    assert table.column("run").to_pylist() == list(range(40)), "every run once"
    assert table.to_pylist() == serial_rows(evaluator, plan)
    # The unreadable files are kept aside for a look, out of the parts.
    aside = sorted(p.name for p in (out / "parts").glob("*" + store.UNREADABLE))
    assert aside == [parts[1].name + store.UNREADABLE, parts[3].name + store.UNREADABLE]
    assert len(list((out / "parts").glob("part-*.parquet"))) == 4


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="names file descriptors through /proc")
def test_a_part_is_on_the_disk_before_its_name_is(evaluator, short_ssd, tmp_path, monkeypatch):
    plan = short_plan(evaluator, short_ssd, 2)
    s = store.Store(tmp_path / "out", plan, "digest", evaluator.schema())
    s.open()
    events = []
    fsync, replace = os.fsync, os.replace

    def recording_fsync(fd):
        events.append(("fsync", os.readlink(f"/proc/self/fd/{fd}")))
        fsync(fd)

    def recording_replace(a, b):
        events.append(("replace", str(a), str(b)))
        replace(a, b)

    monkeypatch.setattr(os, "fsync", recording_fsync)
    monkeypatch.setattr(os, "replace", recording_replace)
    path = s.write_part([store.row(r, {"status": "ok", "metrics": {"overshoot": 0.5}}) for r in plan.runs])
    monkeypatch.undo()
    tmp = events[0][1]
    assert Path(tmp).parent == path.parent and Path(tmp).name.startswith(f".{path.name}.")
    assert events == [("fsync", tmp), ("replace", tmp, str(path)), ("fsync", str(path.parent))]
    assert pq.read_table(path).column("overshoot").to_pylist() == [0.5, 0.5]


def short_cli_args(short_ssd: str, out: Path, binaries: dict) -> list[str]:
    """The CLI's run of ``short_plan(evaluator, short_ssd, 4)``."""
    return [
        "run", "--scenario", short_ssd, "--vary", "plant.bulk_modulus=5.6e8:1.12e9", "--vary", "controller.tuned_weight_q=100:400",
        "--design", "lhs", "--points", "4", "--out", str(out), "--batch", str(binaries["batch"]), "--fmu-dir", str(fmu_dir()), "--no-progress",
    ]


def assert_error_line(proc: subprocess.CompletedProcess, message: str) -> None:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("sweep: error: ")]
    assert len(errors) == 1 and message in errors[0], proc.stderr


def test_an_unreachable_scheduler_is_an_error_line(binaries, short_ssd, tmp_path):
    # Port 1 on loopback: nothing listens, every connection is refused.
    proc = run_cli(*short_cli_args(short_ssd, tmp_path / "out", binaries), "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1")
    assert_error_line(proc, "no answer from the scheduler at tcp://127.0.0.1:1 within 1 s (--connect-timeout)")


def test_a_scheduler_without_workers_is_an_error_line_after_the_wait(binaries, short_ssd, tmp_path):
    # Its HTTP server on a free loopback port, not Dask's usual 8787, which may be taken.
    with LocalCluster(n_workers=0, host="127.0.0.1", dashboard_address="127.0.0.1:0", scheduler_kwargs={"dashboard": False}) as bare:
        address = bare.scheduler_address
        proc = run_cli(*short_cli_args(short_ssd, tmp_path / "out", binaries), "--scheduler", address, "--worker-wait", "1.5")
    assert_error_line(proc, f"the scheduler at {address} has had no worker for 1.5 s (--worker-wait)")
    assert not list((tmp_path / "out" / "parts").glob("part-*")), "nothing ran"


def openssl(*args, cwd: Path) -> None:
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True)


def make_certificates(folder: Path, ca: str, names: list[str]) -> None:
    """A CA and certificates it signs, made as the README makes them: ``{ca}.pem`` and
    ``{name}.pem`` with ``{name}-key.pem``."""
    folder.mkdir(parents=True, exist_ok=True)
    ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    openssl("req", "-x509", *ec, "-days", "2", "-subj", f"/CN={ca}", "-keyout", f"{ca}-key.pem", "-out", f"{ca}.pem", cwd=folder)
    for name in names:
        openssl("req", "-new", *ec, "-subj", f"/CN={name}", "-keyout", f"{name}-key.pem", "-out", f"{name}.csr", cwd=folder)
        openssl("x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem", "-CAkey", f"{ca}-key.pem", "-CAcreateserial", "-days", "2", "-out", f"{name}.pem", cwd=folder)


@pytest.mark.skipif(shutil.which("openssl") is None, reason="makes its certificates with openssl")
def test_a_sweep_over_tls_and_a_client_the_cluster_does_not_know(evaluator, binaries, short_ssd, tmp_path):
    certs = tmp_path / "certs"
    make_certificates(certs, "ca", ["scheduler", "worker", "client"])
    # A certificate of the same name from a CA the cluster does not trust.
    make_certificates(certs / "other", "ca", ["client"])
    home = tmp_path / "cluster"
    home.mkdir()
    cluster = OutsideCluster(home)

    def tls(name: str, ca: Path = certs) -> list:
        return ["--tls-ca-file", certs / "ca.pem", "--tls-cert", ca / f"{name}.pem", "--tls-key", ca / f"{name}-key.pem"]

    try:
        cluster.start(
            "scheduler", "--protocol", "tls", "--host", "127.0.0.1", "--port", "0", "--scheduler-file", cluster.address_file, "--no-dashboard", *tls("scheduler")
        )
        wait_for_file(cluster.address_file)
        address = json.loads(cluster.address_file.read_text())["address"]
        assert address.startswith("tls://127.0.0.1:")
        cluster.start("worker", address, "--nworkers", "1", "--nthreads", "1", "--local-directory", home / "workers", "--no-dashboard", *tls("worker"))
        proc = run_cli(*short_cli_args(short_ssd, tmp_path / "out", binaries), "--scheduler", address, *map(str, tls("client")))
        assert proc.returncode == 0, proc.stderr
        plan = short_plan(evaluator, short_ssd, 4)
        assert pq.read_table(tmp_path / "out" / "results.parquet").to_pylist() == serial_rows(evaluator, plan)
        # The right CA but a certificate it did not sign: the scheduler refuses the client.
        proc = run_cli(
            *short_cli_args(short_ssd, tmp_path / "refused", binaries), "--scheduler", address, "--connect-timeout", "3", *map(str, tls("client", certs / "other"))
        )
        assert_error_line(proc, f"the scheduler at {address} closed the connection")
        assert "--tls-cert must be signed by the CA the cluster trusts" in proc.stderr
        assert not list((tmp_path / "refused" / "parts").glob("part-*")), "nothing ran"
        # The TLS files with a plain TCP address are refused before any contact.
        plain = address.replace("tls://", "tcp://")
        with pytest.raises(SweepError, match=f"--tls-ca-file, --tls-cert, --tls-key given, but the scheduler address '{plain}' is not tls://"):
            engine.tls_security(plain, *map(str, tls("client")[1::2]))
    finally:
        cluster.stop()


DASK = Path(sys.executable).with_name("dask")


def wait_for_file(path: Path, seconds: float = 60) -> None:
    """Until a Dask process writes its scheduler file (bounded, not a measured time)."""
    deadline = time.monotonic() + seconds
    while not path.exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert path.exists(), f"no {path} after {seconds} s"


class OutsideCluster:
    """A scheduler and worker processes started by Dask's command line."""

    def __init__(self, home: Path):
        self.home = home
        self.address_file = home / "scheduler.json"
        # Without this package on their import path: only what the client sends runs.
        self.env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        self.procs: list[subprocess.Popen] = []
        self.client: Client | None = None

    def start(self, *args) -> None:
        self.procs.append(subprocess.Popen([DASK, *args], cwd=self.home, env=self.env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))

    def add_workers(self, n: int, local_directory: Path) -> None:
        self.start("worker", "--scheduler-file", self.address_file, "--nworkers", str(n), "--nthreads", "1", "--local-directory", local_directory, "--no-dashboard")

    def stop(self) -> None:
        if self.client is not None:
            self.client.close()
        for p in reversed(self.procs):
            p.terminate()
            p.wait(timeout=30)


@pytest.fixture
def outside_cluster(tmp_path):
    """A scheduler and two worker processes started as a cluster of other machines would
    be, by Dask's command line, in a folder of their own and without this package on
    their import path: only what the client sends them can run there."""
    import cloudpickle

    # The probes below are defined in this module, which the workers cannot import.
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    home = tmp_path / "cluster"
    home.mkdir()
    cluster = OutsideCluster(home)
    try:
        cluster.start("scheduler", "--host", "127.0.0.1", "--port", "0", "--scheduler-file", cluster.address_file, "--no-dashboard")
        wait_for_file(cluster.address_file)
        cluster.add_workers(2, home / "workers")
        cluster.client = Client(scheduler_file=str(cluster.address_file), timeout="60s")
        cluster.client.wait_for_workers(2, timeout=60)
        yield cluster
    finally:
        cluster.stop()
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


def can_import_sweep() -> bool:
    import importlib.util

    return importlib.util.find_spec("sweep") is not None


def shipped(dask_worker) -> list:
    """The files shipped for this worker, relative to the shipped folder, which Dask's
    upload puts in the directory of the worker's nanny."""
    from pathlib import Path as P

    root = P(dask_worker.local_directory).parent
    return sorted(p.relative_to(root).as_posix().split("/", 1)[1] for p in root.glob("sweep-files-*/*/*"))


def test_shipped_files_reach_every_worker(outside_cluster, evaluator, short_ssd, tmp_path):
    client = outside_cluster.client
    assert list(client.run(can_import_sweep).values()) == [False, False], "the workers start without the package"
    # A copy of the evaluator, the FMUs and the scenario that only the client reads: the
    # workers get them through the plugin and name them relative to their own folder.
    src = tmp_path / "client-only"
    (src / "fmu").mkdir(parents=True)
    shutil.copy2(evaluator.batch, src / "batch")
    for f in evaluator.fmu_dir.glob("*.fmu"):
        shutil.copy2(f, src / "fmu" / f.name)
    shutil.copy2(short_ssd, src / "short.ssd")
    copy = Evaluator.find(src / "batch", src / "fmu")
    plan = short_plan(copy, str(src / "short.ssd"), 40)
    outcome, table = sweep.run_plan(plan, copy, tmp_path / "out", client=client, ship_files=True, chunk_size=10, progress=False)
    assert outcome.submitted == 40
    assert table.to_pylist() == serial_rows(copy, plan)
    expected = ["bin/batch", "fmu/DieCushionController.fmu", "fmu/DieCushionPlant.fmu", "scenarios/0-short.ssd"]
    assert list(client.run(shipped).values()) == [expected, expected]
    assert list(client.run(can_import_sweep).values()) == [True, True], "the package was uploaded"
    # A worker that joins later, with a folder of its own, gets the files and the
    # package too, and runs a chunk from them (the binary made executable again).
    before = set(client.scheduler_info()["workers"])
    outside_cluster.add_workers(1, outside_cluster.home / "late")
    client.wait_for_workers(3, timeout=60)
    (late,) = set(client.scheduler_info()["workers"]) - before
    assert client.run(shipped, workers=[late]) == {late: expected}
    assert client.run(can_import_sweep, workers=[late]) == {late: True}
    digest = engine.file_digest(engine.evaluator_files(copy, plan))
    files = engine.ship(client, copy, plan, digest)
    assert files.shipped and files.scenarios == {str(src / "short.ssd"): "scenarios/0-short.ssd"}
    runs = plan.runs[:3]
    lines = client.submit(run_chunk, [r.request() for r in runs], files, workers=[late], pure=False).result()
    serial = copy.run_lines([json.dumps(r.request(plan.scenario_files.get(r.scenario))) for r in runs])
    # As the sweep keeps them: the echoed scenario (a path on that worker) aside.
    assert [store.row(r, json.loads(line)) for r, line in zip(runs, lines)] == [store.row(r, json.loads(line)) for r, line in zip(runs, serial)]
    assert all(json.loads(line)["status"] == "ok" for line in lines)
    # Restarted workers keep their nanny's copy and get the package again. The package
    # comes back through Dask's upload plugin as each new worker process registers, which
    # a loaded machine showed can trail `restart()`'s return for one of three workers: the
    # check waits for it, up to 30 s.
    client.restart()
    assert list(client.run(shipped).values()) == [expected] * 3
    deadline = time.monotonic() + 30
    while list(client.run(can_import_sweep).values()) != [True] * 3 and time.monotonic() < deadline:
        time.sleep(0.5)
    assert list(client.run(can_import_sweep).values()) == [True] * 3


def test_a_failing_run_is_a_row_with_its_error(client, evaluator, short_ssd, tmp_path):
    # The FMU declares min = 0 for the bulk modulus and refuses 0 itself at
    # initialization (it must be > 0): that run is an error row, the others run.
    plan = sweep_plan(evaluator, [short_ssd], ["pid"], [1], [design.parse_vary("plant.bulk_modulus=0:1.2e9")], {}, "grid", None, 4, 1)
    _, table = sweep.run_plan(plan, evaluator, tmp_path / "out", client=client, progress=False)
    rows = table.to_pylist()
    assert [r["plant.bulk_modulus"] for r in rows] == [0.0, 4e8, 8e8, 1.2e9]
    assert [r["status"] for r in rows] == ["error", "ok", "ok", "ok"]
    assert "bulk_modulus must be finite and > 0" in rows[0]["error"]
    assert rows[0]["overshoot"] is None and rows[1]["overshoot"] is not None
    summary = pq.read_table(tmp_path / "out" / "summary.parquet").to_pylist()
    assert (summary[0]["runs"], summary[0]["failed"]) == (4, 1)


def test_a_range_below_a_declared_minimum_is_refused_before_any_run(evaluator, short_ssd):
    # Every bound the FMU enforces is declared in its XML, so the plan can refuse a
    # range the FMU would refuse, before anything runs.
    for vary, minimum in [("plant.bulk_modulus=-4e8:8e8", "0"), ("plant.leakage_coefficient=-1e-12:1e-12", "0")]:
        with pytest.raises(SweepError, match=f"below the variable's minimum {minimum}"):
            sweep_plan(evaluator, [short_ssd], ["pid"], [1], [design.parse_vary(vary)], {}, "grid", None, 3, 1)


def test_the_montecarlo_study_through_the_sweep_is_the_in_process_one(client, evaluator, binaries, tmp_path):
    from sweep.montecarlo import run_montecarlo

    in_process = tmp_path / "in_process.md"
    subprocess.run(
        [binaries["montecarlo"], "--samples", "3", "--seed", "4", "--fmu-dir", fmu_dir(), "--out", in_process, "--threads", "2"],
        check=True,
        capture_output=True,
    )
    out = tmp_path / "mc"
    _, md = run_montecarlo(
        evaluator,
        3,
        4,
        ["ga_eso_mpc", "pid"],
        lambda plan: engine.execute(plan, evaluator, out, client=client, chunk_size=3, progress=False),
        command="python -m sweep montecarlo --samples 3 --seed 4",
    )
    expected = in_process.read_text().splitlines()
    got = md.splitlines()
    # Line 3 names the command that produced the report; every other line is the same.
    assert got[2] == "Produced by `python -m sweep montecarlo --samples 3 --seed 4`."
    assert expected[2].startswith("Produced by `cargo run --release -p experiments --bin montecarlo")
    assert got[:2] + got[3:] == expected[:2] + expected[3:]
    assert any(line.startswith("| E2 | pid | 3 |") for line in got)
    assert (out / "montecarlo.md").read_text() == md
    t = pq.read_table(out / "results.parquet")
    assert t.num_rows == 12
    assert t.column_names[4:10] == ["sample", "bulk_modulus_factor", "leakage_factor", "friction_factor", "mass_factor", "noise_factor"]
    # The design columns and the plot are the schema's.
    assert t.column_names[4:10] == [f["name"] for f in evaluator.schema()["design"]]
    assert evaluator.schema()["montecarlo_plot"] == {"metric": "step_overshoot", "axes": ["bulk_modulus_factor", "leakage_factor"]}
    assert (out / "step_overshoot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def run_cli(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(SWEEP)}
    # Bounded: a sweep that waited forever would fail here rather than hang the suite.
    return subprocess.run([sys.executable, "-m", "sweep", *args], capture_output=True, text=True, env=env, timeout=300)


@pytest.mark.parametrize(
    "case, args, message",
    [
        (
            "unknown parameter",
            ["--scenario", "E1", "--vary", "plant.bulk_modulis=5e8:9e8"],
            "unknown parameter 'plant.bulk_modulis' in scenario E1: plant has no parameter or input 'bulk_modulis'; did you mean plant.bulk_modulus",
        ),
        ("lo above hi", ["--scenario", "E1", "--vary", "plant.bulk_modulus=9e8:5e8"], "lo = 9e+08 is greater than hi = 5e+08"),
        ("an SSP file that does not parse", ["--scenario", "BAD_SSD", "--vary", "plant.bulk_modulus=5e8:9e8"], "bad.ssd: XML ends inside <Elements>"),
    ],
    ids=["unknown parameter", "lo above hi", "SSP file that does not parse"],
)
def test_bad_input_fails_before_anything_is_submitted(binaries, tmp_path, case, args, message):
    bad = tmp_path / "bad.ssd"
    bad.write_text(
        '<?xml version="1.0"?><ssd:SystemStructureDescription version="1.0" name="cut" '
        'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"><ssd:System name="cut"><ssd:Elements>'
    )
    args = [str(bad) if a == "BAD_SSD" else a for a in args]
    out = tmp_path / "out"
    # A scheduler address where nothing listens: the error must come before any contact.
    proc = run_cli(
        "run", *args, "--points", "4", "--out", str(out), "--scheduler", "tcp://127.0.0.1:9",
        "--batch", str(binaries["batch"]), "--fmu-dir", str(fmu_dir()),
    )
    assert proc.returncode == 2, f"{case}: {proc.stderr}"
    assert proc.stderr.startswith("sweep: error: "), proc.stderr
    assert message in proc.stderr, proc.stderr
    assert not out.exists(), "nothing was written"


def test_more_bad_input_is_refused_with_the_value(evaluator, short_ssd):
    def plan(vary=(), fixed=None, strategies=("ga_eso_mpc",), seeds=(1,), scenarios=("E1",)):
        return sweep_plan(evaluator, list(scenarios), list(strategies), list(seeds), [design.parse_vary(v) for v in vary], fixed or {}, "lhs", 4, 5, 1)

    with pytest.raises(SweepError, match=r"plant.solver_step: hi = 0.01 is above the variable's maximum 0.001"):
        plan(["plant.solver_step=1e-4:1e-2"])
    with pytest.raises(SweepError, match="unknown strategy 'pdi'"):
        plan(strategies=["pdi"])
    with pytest.raises(SweepError, match="a Boolean cannot be varied"):
        plan(["plant.ripple=0:1"])
    with pytest.raises(SweepError, match="plant.ripple is a Boolean; 3 is not true or false"):
        plan(fixed={"plant.ripple": 3})
    with pytest.raises(SweepError, match="plant.noise_seed = 2147483648 is outside the 32-bit range"):
        plan(seeds=[2**31])
    with pytest.raises(SweepError, match="neither a suite scenario"):
        plan(scenarios=["no_such_scenario"])
    with pytest.raises(SweepError, match="both varied and set"):
        plan(["plant.moving_mass=200:400"], {"plant.moving_mass": 300.0})
    for text, match in [
        ("plant.moving_mass", "expected component.variable=lo:hi"),
        ("plant.moving_mass=1:x", "must both be numbers"),
        ("plant.moving_mass=0:5:log", "a log range needs lo > 0"),
        ("plant.moving_mass=1:2:3", "lo:hi or lo:hi:log"),
    ]:
        with pytest.raises(SweepError, match=match):
            design.parse_vary(text)
    with pytest.raises(SweepError, match="id 0 is not a unique integer"):
        lines_plan(evaluator, [{"id": 0, "scenario": "E1"}, {"id": 0, "scenario": "E1"}])
    with pytest.raises(SweepError, match="is not an executable file"):
        Evaluator.find(Path(short_ssd), fmu_dir())
    with pytest.raises(SweepError, match=r"the scheduler tls://10.0.0.5:8786 is tls://: give --tls-ca-file and --tls-cert"):
        engine.tls_security("tls://10.0.0.5:8786", None, None, None)
    with pytest.raises(SweepError, match=r"--tls-cert /no/such.pem: no such file"):
        engine.tls_security("tls://10.0.0.5:8786", short_ssd, "/no/such.pem", None)


def test_designs_are_seeded_and_shaped(evaluator):
    ranges = [design.parse_vary("plant.moving_mass=200:400"), design.parse_vary("plant.leakage_coefficient=2.5e-13:1.5e-12:log")]

    def points(kind, n=None, seed=1, levels=3):
        return sweep_plan(evaluator, ["E1"], ["pid"], [1], ranges, {}, kind, n, levels, seed)

    assert points("lhs", 50).digest() == points("lhs", 50).digest(), "the same command, the same design"
    assert points("lhs", 50).digest() != points("lhs", 50, seed=2).digest()
    assert points("mc", 50).digest() == points("mc", 50).digest()
    # A Latin hypercube has one point in each of n equal slices of every range (for the
    # log range, slices of the logarithm).
    import math

    lhs = [r.parameters for r in points("lhs", 50).runs]
    for key, f, (lo, hi) in [
        ("plant.moving_mass", lambda x: x, (200.0, 400.0)),
        ("plant.leakage_coefficient", math.log, (math.log(2.5e-13), math.log(1.5e-12))),
    ]:
        bins = sorted(min(49, int((f(p[key]) - lo) / (hi - lo) * 50)) for p in lhs)
        assert bins == list(range(50)), key
    grid = [r.parameters for r in points("grid").runs]
    assert len(grid) == 9
    assert [p["plant.moving_mass"] for p in grid[:4]] == [200.0, 200.0, 200.0, 300.0]
    assert grid[1]["plant.leakage_coefficient"] == pytest.approx(math.sqrt(2.5e-13 * 1.5e-12))
    # Integer variables are rounded: a varied horizon stays a whole number.
    horizons = sweep_plan(evaluator, ["E1"], ["pid"], [1], [design.parse_vary("controller.control_horizon=2:8")], {}, "mc", 20, 5, 3)
    values = [r.parameters["controller.control_horizon"] for r in horizons.runs]
    assert all(isinstance(v, int) and 2 <= v <= 8 for v in values) and len(set(values)) > 2


def test_the_evaluator_dying_on_a_run_costs_only_that_run(tmp_path):
    # A stand-in evaluator that answers each line and dies by SIGKILL on the one whose
    # id is 3, as a crashing FMU would take its process down.
    fake = tmp_path / "fake_batch"
    fake.write_text(
        f"#!{sys.executable}\n"
        "import json, os, signal, sys\n"
        "for line in sys.stdin:\n"
        "    q = json.loads(line)\n"
        "    if q['id'] == 3:\n"
        "        os.kill(os.getpid(), signal.SIGKILL)\n"
        "    print(json.dumps({'id': q['id'], 'status': 'ok', 'metrics': {'x': q['id']}}), flush=True)\n"
    )
    fake.chmod(0o755)
    lines = [json.dumps({"id": i, "scenario": "E1"}) for i in range(6)]
    out = [json.loads(line) for line in run_batch(fake, tmp_path, lines)]
    assert [o["id"] for o in out] == list(range(6))
    assert [o["status"] for o in out] == ["ok", "ok", "ok", "error", "ok", "ok"]
    assert "the evaluator died on this run (exit status -9)" in out[3]["error"]
    # One that cannot start at all is an error of the whole chunk, not six error rows.
    broken = tmp_path / "broken"
    broken.write_text("#!/bin/sh\necho 'batch: no FMUs' >&2\nexit 2\n")
    broken.chmod(0o755)
    with pytest.raises(EvaluatorError, match="no FMUs"):
        run_batch(broken, tmp_path, lines)


def test_a_line_without_strategy_or_seed_is_planned_as_the_evaluator_runs_it(evaluator, short_ssd):
    # The plan's rows name the strategy and seed; for a line that names neither they
    # come from the evaluator's schema, so they are what the batch itself runs.
    plan = lines_plan(evaluator, [{"id": 0, "scenario": str(short_ssd)}])
    answer = json.loads(run_batch(evaluator.batch, fmu_dir(), [json.dumps({"id": 0, "scenario": str(short_ssd)})])[0])
    assert (plan.runs[0].strategy, plan.runs[0].seed) == (answer["strategy"], answer["seed"])
