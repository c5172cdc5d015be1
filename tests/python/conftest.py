"""Shared fixtures of the importer tests: where the packaged FMUs are, and a few
helpers every test module uses.

The FMUs are looked up in the directory named by the environment variable
``FMU_DIR`` (``cargo xtask test`` sets it), or else in ``<repo>/target/fmu``, where
``cargo xtask dist`` puts them. A missing FMU is a failure, not a skip: a green run
that tested nothing would hide a broken build.

The closed-loop tests also run this workspace's master, the ``cosim`` binary: the
path in ``COSIM_BIN`` if set, else the newer of ``target/release/cosim`` and
``target/debug/cosim``. Missing, it is a failure too.

Ecos (the ``ecospy`` wheel) needs the system library ``libtbb12``, which ``cargo xtask
test`` installs from apt when it is missing, and its bundled command-line programs
made executable, which the ``ecospy`` fixture does (the wheel ships them without the
executable bit).
"""

import os
import shutil
import tempfile
from pathlib import Path

import pytest

from helpers import CONTROLLER, PLANT, REPO


def fmu_dir() -> Path:
    """The directory holding the packaged ``.fmu`` files."""
    return Path(os.environ.get("FMU_DIR", REPO / "target" / "fmu")).resolve()


def packaged_fmu(model_identifier: str) -> str:
    """Path of a packaged FMU in fmu_dir(); fails the test when it is missing."""
    path = fmu_dir() / f"{model_identifier}.fmu"
    if not path.is_file():
        pytest.fail(
            f"{path} does not exist. Build it with `cargo xtask dist` in {REPO}, "
            f"or point FMU_DIR at the directory that holds {model_identifier}.fmu "
            f"(FMU_DIR is {os.environ.get('FMU_DIR', 'not set')!r}).",
            pytrace=False,
        )
    return str(path)


@pytest.fixture(scope="session")
def fmu_directory() -> Path:
    """fmu_dir() as a fixture, for tests that hand the directory to a master."""
    return fmu_dir()


@pytest.fixture(scope="session")
def plant_fmu() -> str:
    """Path of the packaged plant FMU; fails the test when it is missing."""
    return packaged_fmu(PLANT)


@pytest.fixture(scope="session")
def controller_fmu() -> str:
    """Path of the packaged controller FMU; fails the test when it is missing."""
    return packaged_fmu(CONTROLLER)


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


@pytest.fixture(scope="session")
def controller_md(controller_fmu):
    """The controller's model description as fmpy reads it."""
    from fmpy import read_model_description

    return read_model_description(controller_fmu)


@pytest.fixture(scope="session")
def controller_unzipped(controller_fmu):
    """The controller FMU extracted once into a temporary directory (for FMU2Slave)."""
    from fmpy import extract

    directory = extract(controller_fmu, unzipdir=tempfile.mkdtemp(prefix="controller-fmu-"))
    yield directory
    shutil.rmtree(directory, ignore_errors=True)


@pytest.fixture(scope="session")
def cosim_exe() -> str:
    """Path of this workspace's master binary (see the module docstring); fails when missing.

    `cargo xtask test` builds the FMUs in release but runs `cargo test` in the dev
    profile, which leaves target/debug/cosim; a `cargo build --release -p cosim`
    leaves target/release/cosim. Either is the same master; the newer one is taken
    so that a stale build left lying around is not the one tested.
    """
    given = os.environ.get("COSIM_BIN")
    if given:
        if not Path(given).is_file():
            pytest.fail(f"COSIM_BIN={given!r} is not a file", pytrace=False)
        return given
    candidates = [REPO / "target" / profile / "cosim" for profile in ("release", "debug")]
    found = [p for p in candidates if p.is_file()]
    if not found:
        pytest.fail(
            f"the cosim master is not built: none of {', '.join(map(str, candidates))} exists. "
            f"Build it with `cargo build --release -p cosim` in {REPO}, or set COSIM_BIN.",
            pytrace=False,
        )
    return str(max(found, key=lambda p: p.stat().st_mtime))


@pytest.fixture(scope="session")
def ecospy():
    """The ecospy module, with its bundled ``ecos`` and ``proxyfmu`` programs executable."""
    import importlib.util
    import stat

    spec = importlib.util.find_spec("ecospy")
    if spec is None:
        pytest.fail("ecospy is not installed: it is pinned in tests/python/requirements.txt", pytrace=False)
    binaries = Path(spec.submodule_search_locations[0]) / "binaries"
    for program in ("ecos", "proxyfmu"):
        path = binaries / program
        mode = path.stat().st_mode
        if not mode & stat.S_IXUSR:
            path.chmod(mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    try:
        import ecospy as module
    except OSError as e:
        pytest.fail(f"ecospy cannot load its library ({e}); it needs libtbb12 (`apt-get install libtbb12`, "
                    f"which `cargo xtask test` does when it is missing)", pytrace=False)
    module.EcosLib.set_log_level("warn")
    return module


@pytest.fixture(scope="session")
def ecos_exe(ecospy) -> str:
    """The ``ecos`` command-line program that ships inside the ecospy wheel."""
    return str(Path(ecospy.__file__).parent / "binaries" / "ecos")
