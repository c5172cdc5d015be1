"""Shared fixtures of the importer tests: where the packaged FMUs are, and a few
helpers every test module uses.

The FMUs are looked up in the directory named by the environment variable
``FMU_DIR`` (``cargo xtask test`` sets it), or else in ``<repo>/target/fmu``, where
``cargo xtask dist`` puts them. A missing FMU is a failure, not a skip: a green run
that tested nothing would hide a broken build.
"""

import os
import shutil
import tempfile
from pathlib import Path

import pytest

from helpers import PLANT, REPO


def fmu_dir() -> Path:
    """The directory holding the packaged ``.fmu`` files."""
    return Path(os.environ.get("FMU_DIR", REPO / "target" / "fmu")).resolve()


@pytest.fixture(scope="session")
def plant_fmu() -> str:
    """Path of the packaged plant FMU; fails the test when it is missing."""
    path = fmu_dir() / f"{PLANT}.fmu"
    if not path.is_file():
        pytest.fail(
            f"{path} does not exist. Build it with `cargo xtask dist` in {REPO}, "
            f"or point FMU_DIR at the directory that holds {PLANT}.fmu "
            f"(FMU_DIR is {os.environ.get('FMU_DIR', 'not set')!r}).",
            pytrace=False,
        )
    return str(path)


@pytest.fixture(scope="session")
def plant_md(plant_fmu):
    """The plant's model description as fmpy reads it."""
    from fmpy import read_model_description

    return read_model_description(plant_fmu)


@pytest.fixture(scope="session")
def plant_vr(plant_md) -> dict:
    """Value reference of every plant variable, by name, from the model description."""
    return {v.name: v.valueReference for v in plant_md.modelVariables}


@pytest.fixture(scope="session")
def plant_unzipped(plant_fmu):
    """The plant FMU extracted once into a temporary directory (for FMU2Slave)."""
    from fmpy import extract

    directory = extract(plant_fmu, unzipdir=tempfile.mkdtemp(prefix="plant-fmu-"))
    yield directory
    shutil.rmtree(directory, ignore_errors=True)
