"""What runs on a worker: the task that hands a chunk of runs to the batch evaluator, and
the plugin that puts shipped files in place. Kept apart from the rest of the package so
that a worker imports only this (json, subprocess and Dask's plugin class) before its
first chunk, not the designs' scipy or the store's pyarrow.
"""

from __future__ import annotations

import json
import os
import uuid
from dataclasses import dataclass
from pathlib import Path

from distributed import WorkerPlugin

from .evaluator import run_batch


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


COMPLETE = ".complete"


def shipped_root(local_directory: str, digest: str) -> Path:
    return Path(local_directory) / f"sweep-files-{digest[:16]}"


class ShipFiles(WorkerPlugin):
    """Writes the evaluator, the FMUs and the scenario files into the worker's local
    directory when the worker starts (or at once, on the workers already there)."""

    def __init__(self, digest: str, files: dict):
        self.digest = digest
        #: Relative path in the shipped folder → (content, executable).
        self.files = files

    def setup(self, worker) -> None:
        root = shipped_root(worker.local_directory, self.digest)
        if (root / COMPLETE).exists():
            return
        for rel, (data, executable) in self.files.items():
            path = root / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
            tmp.write_bytes(data)
            if executable:
                tmp.chmod(0o755)
            os.replace(tmp, path)
        (root / COMPLETE).touch()


def run_chunk(requests: list, files: Files) -> list:
    """The task: run a chunk of evaluator input lines on this worker."""
    batch, fmu_dir, scenarios = files.local()
    lines = [json.dumps({**q, "scenario": scenarios.get(q["scenario"], q["scenario"])}) for q in requests]
    return run_batch(batch, fmu_dir, lines)
