"""The batch evaluator (``cargo run --release -p experiments --bin batch``) seen from
Python: where the binary and the FMUs are, what a scenario offers (``describe``), and
running JSON lines through it so that every line gets its result line, even when the
process dies on one of them.
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
from dataclasses import dataclass
from pathlib import Path

#: The repository root, when this package runs from a checkout (tools/sweep/sweep/).
REPO = Path(__file__).resolve().parents[3]

#: The FMU archives the evaluator needs in its FMU folder.
FMUS = ("DieCushionPlant.fmu", "DieCushionController.fmu")


class SweepError(Exception):
    """Bad input (a parameter, a range, a scenario, a missing file), found before any
    run is submitted; the message says what is wrong and with which value."""


class EvaluatorError(RuntimeError):
    """The evaluator could not start at all (its files are missing or unusable)."""


def default_batch() -> Path:
    """``$SWEEP_BATCH``, else the checkout's release build of the batch binary."""
    return Path(os.environ.get("SWEEP_BATCH", REPO / "target" / "release" / "batch"))


def default_fmu_dir() -> Path:
    """``$FMU_DIR``, else the checkout's ``target/fmu``."""
    return Path(os.environ.get("FMU_DIR", REPO / "target" / "fmu"))


@dataclass(frozen=True)
class Evaluator:
    """A batch binary and the folder of FMUs it runs, both on this machine."""

    batch: Path
    fmu_dir: Path

    @classmethod
    def find(cls, batch: str | Path | None = None, fmu_dir: str | Path | None = None) -> "Evaluator":
        """The evaluator at the given paths (or the defaults), checked to exist."""
        e = cls(Path(batch or default_batch()).resolve(), Path(fmu_dir or default_fmu_dir()).resolve())
        if not e.batch.is_file() or not os.access(e.batch, os.X_OK):
            raise SweepError(
                f"the batch evaluator {e.batch} is not an executable file: build it with "
                f"`cargo build --release -p experiments --bin batch`, or pass --batch"
            )
        for name in FMUS:
            if not (e.fmu_dir / name).is_file():
                raise SweepError(f"no {e.fmu_dir / name}: run `cargo xtask dist`, or pass --fmu-dir")
        return e

    def _call(self, *args: str, stdin: str | None = None) -> str:
        proc = subprocess.run(
            [str(self.batch), "--fmu-dir", str(self.fmu_dir), *args],
            input=stdin,
            capture_output=True,
            text=True,
        )
        if proc.returncode != 0:
            raise SweepError(proc.stderr.strip() or f"{self.batch} {' '.join(args)} exited with {proc.returncode}")
        return proc.stdout

    def schema(self) -> dict:
        """The names and JSON types of a result line's ``metrics`` and ``checks``, in the
        order the line writes them (``batch --schema``): the columns of the results."""
        return _schema(self.batch)

    def describe(self, scenario: str) -> dict:
        """The scenario's components and settable variables (``batch describe``); a
        scenario that is neither a suite name nor a readable SSP system is a SweepError."""
        try:
            return json.loads(self._call("describe", scenario))
        except SweepError as e:
            raise SweepError(f"scenario {scenario}: {str(e).removeprefix('batch: ')}") from None

    def montecarlo_design(self, samples: int, seed: int, strategies: list[str]) -> list[dict]:
        """The Monte Carlo robustness study's runs, as the in-process study orders them."""
        text = self._call("montecarlo-design", "--samples", str(samples), "--seed", str(seed), "--strategies", ",".join(strategies))
        return [json.loads(line) for line in text.splitlines() if line.strip()]

    def montecarlo_report(self, rows: list[dict], samples: int, seed: int, strategies: list[str], command: str) -> str:
        """The study's markdown report from its result rows (``batch montecarlo-report``)."""
        text = "".join(json.dumps(r) + "\n" for r in rows)
        args = ["montecarlo-report", "--samples", str(samples), "--seed", str(seed), "--strategies", ",".join(strategies)]
        return self._call(*args, "--command", command, stdin=text)

    def run_lines(self, lines: list[str]) -> list[str]:
        """Run input lines serially in one process of this evaluator."""
        return run_batch(self.batch, self.fmu_dir, lines)


@functools.lru_cache(maxsize=None)
def _schema(batch: Path) -> dict:
    """``batch --schema``, asked once per binary and process."""
    proc = subprocess.run([str(batch), "--schema"], capture_output=True, text=True)
    if proc.returncode != 0:
        raise EvaluatorError(f"{batch} --schema exited with {proc.returncode}: {proc.stderr.strip()}")
    return json.loads(proc.stdout)


def _error_line(line: str, message: str) -> str:
    """A result line for an input line whose run produced none."""
    try:
        request = json.loads(line)
    except ValueError:
        request = {}
    if not isinstance(request, dict):
        request = {}
    return json.dumps(
        {
            "id": request.get("id"),
            "scenario": request.get("scenario"),
            "strategy": request.get("strategy"),
            "seed": request.get("seed"),
            "status": "error",
            "error": message,
            "metrics": None,
            "checks": None,
        }
    )


def run_batch(batch: str | Path, fmu_dir: str | Path, lines: list[str]) -> list[str]:
    """One result line per input line, in order.

    The evaluator writes and flushes one line per run, so when its process dies (an FMU
    that crashes the process, a signal), the lines it wrote are kept, the line it died on
    gets an error line, and a new process takes the rest. A process that cannot start at
    all (exit status 2 before any line, the evaluator's own "cannot start" status) raises
    EvaluatorError instead of turning every line into an error.
    """
    results: list[str] = []
    remaining = list(lines)
    while remaining:
        proc = subprocess.run(
            [str(batch), "--fmu-dir", str(fmu_dir)],
            input="".join(line + "\n" for line in remaining),
            capture_output=True,
            text=True,
        )
        got = []
        for out in proc.stdout.splitlines():
            if not out.strip():
                continue
            try:
                json.loads(out)
            except ValueError:
                break  # a line cut off by the process's death: that run is redone below
            got.append(out)
        got = got[: len(remaining)]
        if proc.returncode == 2 and not got:
            raise EvaluatorError(f"{batch} could not start: {proc.stderr.strip()}")
        results.extend(got)
        if len(got) == len(remaining):
            break
        died_on = remaining[len(got)]
        tail = proc.stderr.strip().splitlines()[-3:]
        results.append(_error_line(died_on, f"the evaluator died on this run (exit status {proc.returncode}): {' | '.join(tail)}"))
        remaining = remaining[len(got) + 1 :]
    return results
