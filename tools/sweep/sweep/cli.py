"""Parameter sweeps and robustness studies of the die-cushion loop on Dask: designs over
component.variable ranges run in chunks by the batch evaluator, results as Parquet (one
row per run), a summary table and a plot; rerun with the same --out to resume."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import warnings
from pathlib import Path

from . import design as designs
from . import engine
from .api import finish
from .engine import SweepFailed, execute, tls_security
from .evaluator import Evaluator, SweepError
from .plan import Plan, lines_plan, sweep_plan
from .store import UnreadablePart

EXAMPLE = """\
examples:
  python -m sweep run --scenario E1 --vary plant.bulk_modulus=5.6e8:1.12e9 \\
      --vary controller.tuned_weight_q=100:400 --design lhs --points 200 --out out/q_beta
  python -m sweep run --scenario crank --strategy pid --strategy ga_eso_mpc --seeds 1,2,3 \\
      --vary plant.moving_mass=210:390 --design grid --levels 7 --out out/crank_mass
  python -m sweep montecarlo --samples 200 --seed 1 --out out/montecarlo
  python -m sweep run ... --scheduler tls://10.0.0.5:8786 --ship \\
      --tls-ca-file ca.pem --tls-cert client.pem --tls-key client-key.pem
"""


def _evaluator_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("evaluator and cluster")
    g.add_argument("--batch", help="the batch evaluator binary (default: $SWEEP_BATCH, else target/release/batch)")
    g.add_argument("--fmu-dir", help="the folder of the packaged FMUs (default: $FMU_DIR, else target/fmu)")
    g.add_argument(
        "--scheduler",
        help="address of a running Dask scheduler, tls://host:8786 with the --tls-* files on a shared network, "
        "or tcp://host:8786 (default: a LocalCluster here)",
    )
    g.add_argument("--tls-ca-file", help="the CA certificate that signed the scheduler's and the workers' (PEM), for a tls:// scheduler")
    g.add_argument("--tls-cert", help="this client's certificate, signed by that CA (PEM), for a tls:// scheduler")
    g.add_argument("--tls-key", help="the key of --tls-cert (PEM; not needed when the certificate file holds it)")
    g.add_argument(
        "--connect-timeout",
        type=float,
        default=engine.CONNECT_TIMEOUT,
        metavar="SECONDS",
        help=f"how long to try to reach the scheduler (default {engine.CONNECT_TIMEOUT:g})",
    )
    g.add_argument(
        "--worker-wait",
        type=float,
        default=engine.WORKER_WAIT,
        metavar="SECONDS",
        help=f"how long to wait for the scheduler's first worker before giving up (default {engine.WORKER_WAIT:g})",
    )
    g.add_argument("--workers", type=int, help="worker processes of the LocalCluster (default: one per core)")
    g.add_argument(
        "--ship",
        action="store_true",
        help="send the evaluator, the FMUs and the scenario files to the workers instead of "
        "relying on the same paths existing there",
    )
    g.add_argument("--chunk-size", type=int, help="runs per task (default: about four tasks per worker, at most 100 runs)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    g.add_argument("--timings", help="write the sweep's wall times (JSON) to this file")


def _design_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", action="append", default=[], help="a suite scenario name or an SSP file (repeatable)")
    p.add_argument("--strategy", action="append", default=[], help="a controller strategy (repeatable; default: the evaluator's default strategy)")
    p.add_argument("--seeds", default="1", help="noise seeds, comma-separated (default 1)")
    p.add_argument("--vary", action="append", default=[], metavar="C.V=LO:HI[:log]", help="a varied parameter (repeatable)")
    p.add_argument("--set", action="append", default=[], metavar="C.V=VALUE", help="a parameter fixed for every run (repeatable)")
    p.add_argument("--design", default="lhs", choices=designs.KINDS, help="full grid, Latin hypercube or Monte Carlo (default lhs)")
    p.add_argument("--points", type=int, help="design points of lhs and mc")
    p.add_argument("--levels", type=int, default=5, help="levels per parameter of a grid (default 5)")
    p.add_argument("--design-seed", type=int, default=1, help="seed of lhs and mc (default 1)")
    p.add_argument("--design-file", help="evaluator input lines to run instead of a design (JSON lines)")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m sweep", description=__doc__, epilog=EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a designed sweep and write its Parquet results", epilog=EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter)
    _design_options(run)
    run.add_argument("--out", required=True, help="output folder (rerun with the same folder to resume)")
    run.add_argument("--plot-metric", default="overshoot", help="the metric of the plot (default overshoot)")
    _evaluator_options(run)
    show = sub.add_parser("design", help="print the design's evaluator input lines without running them")
    _design_options(show)
    show.add_argument("--batch")
    show.add_argument("--fmu-dir")
    mc = sub.add_parser("montecarlo", help="the Monte Carlo robustness study (as --bin montecarlo) through the sweep")
    mc.add_argument("--samples", type=int, default=40)
    mc.add_argument("--seed", type=int, default=1)
    mc.add_argument("--strategies", default="ga_eso_mpc,pid")
    mc.add_argument("--out", required=True, help="output folder; the report is montecarlo.md in it")
    _evaluator_options(mc)
    return p


def _seeds(text: str) -> list[int]:
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise SweepError(f"--seeds {text!r}: expected integers separated by commas") from None
    if not seeds:
        raise SweepError("--seeds: at least one seed")
    return seeds


def build_plan(args: argparse.Namespace, evaluator: Evaluator) -> Plan:
    """The plan of a `run` or `design` command, checked."""
    if args.design_file:
        if args.vary or args.scenario:
            raise SweepError("--design-file replaces --scenario and --vary: give one or the other")
        path = Path(args.design_file)
        if not path.is_file():
            raise SweepError(f"--design-file {path}: no such file")
        requests = []
        for k, line in enumerate(path.read_text().splitlines()):
            if line.strip():
                try:
                    requests.append(json.loads(line))
                except ValueError as e:
                    raise SweepError(f"{path}, line {k + 1}: not JSON ({e})") from None
        return lines_plan(evaluator, requests, {"kind": "lines", "file": str(path.resolve()), "runs": len(requests)})
    ranges = [designs.parse_vary(v) for v in args.vary]
    fixed = dict(designs.parse_set(s) for s in args.set)
    return sweep_plan(
        evaluator,
        args.scenario,
        args.strategy or [evaluator.schema()["defaults"]["strategy"]],
        _seeds(args.seeds),
        ranges,
        fixed,
        args.design,
        args.points,
        args.levels,
        args.design_seed,
    )


def _execute(args, plan: Plan, evaluator: Evaluator):
    if args.workers is not None and args.workers < 1:
        raise SweepError(f"--workers {args.workers}: at least 1")
    if args.chunk_size is not None and args.chunk_size < 1:
        raise SweepError(f"--chunk-size {args.chunk_size}: at least 1")
    for name, value in [("--connect-timeout", args.connect_timeout), ("--worker-wait", args.worker_wait)]:
        if not value > 0:
            raise SweepError(f"{name} {value:g}: must be more than 0 seconds")
    security = tls_security(args.scheduler, args.tls_ca_file, args.tls_cert, args.tls_key)
    outcome = execute(
        plan,
        evaluator,
        args.out,
        scheduler=args.scheduler,
        workers=args.workers,
        ship_files=args.ship,
        chunk_size=args.chunk_size,
        progress=not args.no_progress,
        security=security,
        connect_timeout=args.connect_timeout,
        worker_wait=args.worker_wait,
    )
    return outcome


def _write_timings(args, outcome, failed: int) -> None:
    """The sweep's wall times and counts, for the bench."""
    if args.timings:
        timings = {
            "runs": outcome.runs,
            "submitted": outcome.submitted,
            "skipped": outcome.skipped,
            "chunks": outcome.chunks,
            "failed": failed,
            "compute_s": outcome.compute_s,
            "startup_s": outcome.startup_s,
            "workers": args.workers,
        }
        Path(args.timings).write_text(json.dumps(timings))


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """The sweep's own warnings as one line each; others as Python shows them."""
    if issubclass(category, UnreadablePart):
        print(f"sweep: warning: {message}", file=file or sys.stderr)
    else:
        _python_showwarning(message, category, filename, lineno, file, line)


_python_showwarning = warnings.showwarning


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    warnings.showwarning = _show_warning
    try:
        # Every check runs before a cluster is contacted: bad input costs nothing.
        evaluator = Evaluator.find(args.batch, args.fmu_dir)
        if args.command == "design":
            for r in build_plan(args, evaluator).runs:
                print(json.dumps(r.request()))
            return 0
        if args.command == "run":
            plan = build_plan(args, evaluator)
            outcome = _execute(args, plan, evaluator)
            table = finish(args.out, plan, args.plot_metric)
            failed = sum(1 for s in table.column("status").to_pylist() if s != "ok")
            _write_timings(args, outcome, failed)
            print(
                f"sweep: {outcome.runs} runs ({outcome.skipped} already done, {outcome.submitted} run now in "
                f"{outcome.chunks} chunks, {outcome.compute_s:.1f} s), {failed} failed; wrote {Path(args.out) / 'results.parquet'}",
                file=sys.stderr,
            )
            print((Path(args.out) / "summary.md").read_text(), end="")
            return 0
        if args.command == "montecarlo":
            from .montecarlo import run_montecarlo

            strategies = [s for s in args.strategies.split(",") if s]
            command = "python -m sweep " + " ".join(shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
            _, md = run_montecarlo(evaluator, args.samples, args.seed, strategies, lambda plan: _execute(args, plan, evaluator), command)
            print(md, end="")
            return 0
    except SweepError as e:
        print(f"sweep: error: {e}", file=sys.stderr)
        return 2
    except SweepFailed as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 1
    return 2
