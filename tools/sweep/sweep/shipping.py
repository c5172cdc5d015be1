"""The worker plugin that writes shipped files (the evaluator, the FMUs, the scenario
files) into each worker's local directory.

A worker that joins or restarts receives the cluster's plugins while it registers, all
at once, so this plugin may be unpickled before the uploaded package is on that worker's
import path. It therefore imports nothing of this package, and the client sends it by
value (``cloudpickle.register_pickle_by_value``): a worker needs only Python and Dask.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

from distributed import WorkerPlugin

#: The file that marks a shipped folder as complete.
COMPLETE = ".complete"


def shipped_root(local_directory: str, digest: str) -> Path:
    """The shipped folder of one set of files in a worker's local directory."""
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
