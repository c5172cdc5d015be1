"""What runs on a worker: the task that hands a chunk of runs to the batch evaluator.
Kept apart from the rest of the package so that a worker imports only this (json and
subprocess) before its first chunk, not the designs' scipy or the store's pyarrow.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

from .evaluator import run_batch
from .shipping import COMPLETE, shipped_root


@dataclass(frozen=True)
class Files:
    """Where a worker finds the evaluator, the FMUs and the scenario files."""

    shipped: bool
    #: The batch binary: an absolute path, or (shipped) a name in the shipped folder.
    batch: str
    #: The FMU folder: an absolute path, or (shipped) a name in the shipped folder.
    fmu_dir: str
    #: Scenario files by the name the runs give them: paths, or names when shipped.
    scenarios: dict
    #: Names the shipped folder of each worker.
    digest: str

    def local(self) -> tuple[str, str, dict]:
        """The paths on the worker this runs on."""
        if not self.shipped:
            return self.batch, self.fmu_dir, self.scenarios
        from distributed import get_worker

        root = shipped_root(get_worker().local_directory, self.digest)
        if not (root / COMPLETE).exists():
            raise RuntimeError(f"the sweep's files are not on this worker ({root}): the shipping plugin did not run here")
        return str(root / self.batch), str(root / self.fmu_dir), {k: str(root / v) for k, v in self.scenarios.items()}


def run_chunk(requests: list, files: Files) -> list:
    """The task: run a chunk of evaluator input lines on this worker."""
    batch, fmu_dir, scenarios = files.local()
    lines = [json.dumps({**q, "scenario": scenarios.get(q["scenario"], q["scenario"])}) for q in requests]
    return run_batch(batch, fmu_dir, lines)
