"""What runs on a worker: the task that hands a chunk of runs to the batch evaluator.
Kept apart from the rest of the package so that a worker imports only this (json and
subprocess) before its first chunk, not the designs' scipy or the store's pyarrow.
"""

from __future__ import annotations

import json
import os
import stat
from dataclasses import dataclass
from pathlib import Path

from .evaluator import run_batch


def shipped_name(digest: str) -> str:
    """The name of the folder that ``--ship`` uploads for one set of files."""
    return f"sweep-files-{digest[:16]}"


def shipped_root(worker_directory: str, digest: str) -> Path:
    """Where a worker finds the shipped folder. Dask's ``UploadDirectory`` unpacks it in
    the nanny's directory, which is the parent of each of its workers' own directories
    (both are made from the same ``--local-directory``)."""
    return Path(worker_directory).parent / shipped_name(digest)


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
        batch = root / self.batch
        if not batch.is_file():
            raise RuntimeError(
                f"the sweep's files are not on this worker (no {batch}): --ship needs workers "
                f"started with a nanny, the default of `dask worker`"
            )
        # A zip archive does not keep the executable bit, and Dask's upload is one: give
        # it back (every worker may do so at once; the result is the same).
        mode = batch.stat().st_mode
        if not mode & stat.S_IXUSR:
            os.chmod(batch, mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
        return str(batch), str(root / self.fmu_dir), {k: str(root / v) for k, v in self.scenarios.items()}


def run_chunk(requests: list, files: Files) -> list:
    """The task: run a chunk of evaluator input lines on this worker."""
    batch, fmu_dir, scenarios = files.local()
    lines = [json.dumps({**q, "scenario": scenarios.get(q["scenario"], q["scenario"])}) for q in requests]
    return run_batch(batch, fmu_dir, lines)
