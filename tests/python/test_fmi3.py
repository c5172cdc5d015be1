"""The FMI 3.0 archives: fmpy's schema and checks accept them, and the FMI 3.0 plant
computes bit for bit what the FMI 2.0 plant computes, since both are built from the
same model crate and variable table.

Needs the FMI 3.0 archives ``DieCushionPlant.fmu`` and ``DieCushionController.fmu``
in the directory named by ``FMU3_DIR``, else ``<repo>/target/fmu/fmi3`` (where the
packaging puts them), and the FMI 2.0 plant where conftest finds it. A missing
archive is a failure, as in conftest: a green run that tested nothing would hide a
broken build.
"""

import os
import shutil
import struct
import tempfile
import zipfile
from pathlib import Path

import pytest
from lxml import etree
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from helpers import CONTROLLER, PLANT, REPO

#: The plant parameters of experiment E1 (experiments/E1/SystemStructure.ssd), by name.
E1_PLANT = {
    "slide_profile": 2,  # constant
    "slide_speed": 0.02,
    "sensor_noise": True,
    "noise_seed": 1,
    "ripple": True,
    "initial_pressure": 10.0,
}

#: A pump speed command schedule in place of the controller: (from time in s, rpm).
#: It holds, speeds up and reverses, so pressure, speed and torque all move.
SCHEDULE = [(0.0, 650.0), (0.15, 1500.0), (0.3, -400.0), (0.4, 900.0)]

STEP = 1e-3
STEPS = 500  # 0.5 s


def fmu3_dir() -> Path:
    """The directory holding the FMI 3.0 archives."""
    return Path(os.environ.get("FMU3_DIR", REPO / "target" / "fmu" / "fmi3")).resolve()


def fmu3(model_identifier: str) -> str:
    """Path of an FMI 3.0 archive; fails the test when it is missing."""
    path = fmu3_dir() / f"{model_identifier}.fmu"
    if not path.is_file():
        pytest.fail(
            f"{path} does not exist: package the FMI 3.0 archives into {fmu3_dir()} "
            f"or point FMU3_DIR at the directory that holds {model_identifier}.fmu",
            pytrace=False,
        )
    return str(path)


@pytest.fixture(scope="module")
def unzipped():
    """Extract archives once per module; yields a function path -> directory."""
    root = tempfile.mkdtemp()
    cache = {}

    def get(path):
        if path not in cache:
            cache[path] = extract(path, unzipdir=os.path.join(root, str(len(cache))))
        return cache[path]

    yield get
    shutil.rmtree(root, ignore_errors=True)


@pytest.mark.parametrize("model_identifier", [PLANT, CONTROLLER])
def test_fmpy_accepts_the_fmi3_archive(model_identifier):
    path = fmu3(model_identifier)
    assert validate_fmu(path) == []
    md = read_model_description(path)
    assert md.fmiVersion == "3.0"
    assert md.coSimulation.modelIdentifier == model_identifier
    # The capability flags as written (fmpy's object model spells some FMI 2.0-style).
    with zipfile.ZipFile(path) as z:
        cs = etree.fromstring(z.read("modelDescription.xml")).find("CoSimulation").attrib
    assert cs["canGetAndSetFMUState"] == cs["canSerializeFMUState"] == "true"
    assert cs["canHandleVariableCommunicationStepSize"] == "true"
    assert cs["hasEventMode"] == cs["providesIntermediateUpdate"] == "false"


@pytest.mark.parametrize("model_identifier", [PLANT, CONTROLLER])
def test_the_archive_carries_documentation_and_valid_terminals(model_identifier, unzipped):
    import fmpy

    d = Path(unzipped(fmu3(model_identifier)))
    assert (d / "documentation" / "index.html").read_text().startswith("<!DOCTYPE html>")
    schema_dir = Path(fmpy.__file__).parent / "schema" / "fmi3"
    schema = etree.XMLSchema(etree.parse(str(schema_dir / "fmi3TerminalsAndIcons.xsd")))
    terminals = etree.parse(str(d / "terminalsAndIcons" / "terminalsAndIcons.xml"))
    assert schema.validate(terminals), schema.error_log
    names = {v.name for v in read_model_description(str(d)).modelVariables}
    members = terminals.findall(".//TerminalMemberVariable")
    # The loop's four signals on both sides, each naming a variable the FMU has.
    assert {"pressure", "position", "pump_speed", "pump_speed_cmd"} <= {m.get("memberName") for m in members}
    assert all(m.get("variableName") in names for m in members)


def _set(fmu, md_vars, name, value):
    v = md_vars[name]
    if isinstance(value, bool):
        fmu.setBoolean([v.valueReference], [value])
    elif v.type in ("Real", "Float64"):
        fmu.setReal([v.valueReference], [value]) if v.type == "Real" else fmu.setFloat64([v.valueReference], [value])
    else:
        fmu.setInteger([v.valueReference], [value]) if v.type == "Integer" else fmu.setInt32([v.valueReference], [value])


def _run(slave_class, path, unzipped):
    """The plant-only run: E1's parameters, the command schedule, every Real and
    Integer output after every step, as raw bits."""
    md = read_model_description(path)
    names = {v.name: v for v in md.modelVariables}
    kw = dict(guid=md.guid, unzipDirectory=unzipped(path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="p")
    fmu = slave_class(**kw)
    fmu.instantiate()
    fmi3 = slave_class is FMU3Slave
    if not fmi3:
        fmu.setupExperiment(startTime=0.0)
    for name, value in E1_PLANT.items():
        _set(fmu, names, name, value)
    fmu.enterInitializationMode(**({"startTime": 0.0} if fmi3 else {}))
    fmu.exitInitializationMode()
    outputs = sorted(v.name for v in md.modelVariables if v.causality == "output")
    reals = [names[n].valueReference for n in outputs if names[n].type in ("Real", "Float64")]
    ints = [names[n].valueReference for n in outputs if names[n].type in ("Integer", "Int32")]
    cmd = names["pump_speed_cmd"].valueReference
    rows = []
    t = 0.0
    for k in range(STEPS):
        rpm = [r for (t0, r) in SCHEDULE if t0 <= k * STEP + 1e-12][-1]
        (fmu.setFloat64 if fmi3 else fmu.setReal)([cmd], [rpm])
        result = fmu.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
        if fmi3:
            event, terminate, early, last = result
            assert (event, terminate, early) == (False, False, False)
            assert last == t + STEP
        t += STEP
        values = (fmu.getFloat64 if fmi3 else fmu.getReal)(reals)
        counts = (fmu.getInt32 if fmi3 else fmu.getInteger)(ints) if ints else []
        rows.append((tuple(struct.pack("<d", x) for x in values), tuple(counts)))
    fmu.terminate()
    fmu.freeInstance()
    return outputs, rows


def test_the_fmi3_plant_is_bit_identical_to_the_fmi2_plant(plant_fmu, unzipped):
    outputs2, rows2 = _run(FMU2Slave, plant_fmu, unzipped)
    outputs3, rows3 = _run(FMU3Slave, fmu3(PLANT), unzipped)
    assert outputs2 == outputs3
    assert len(rows3) == STEPS
    for k, (a, b) in enumerate(zip(rows2, rows3)):
        assert a == b, f"step {k + 1}: the FMI 3.0 plant differs from the FMI 2.0 plant"
    # The run moved: the pressure is not what it started at.
    pressure = outputs3.index("pressure")
    first, last = (struct.unpack("<d", rows3[i][0][pressure])[0] for i in (0, -1))
    assert abs(last - first) > 1.0


def test_an_fmi3_state_resumes_identically_after_serialization(unzipped):
    path = fmu3(PLANT)
    md = read_model_description(path)
    names = {v.name: v for v in md.modelVariables}
    kw = dict(guid=md.guid, unzipDirectory=unzipped(path), modelIdentifier=PLANT)
    p_vr = names["pressure"].valueReference
    a = FMU3Slave(instanceName="a", **kw)
    a.instantiate()
    a.enterInitializationMode(startTime=0.0)
    a.exitInitializationMode()
    a.setFloat64([names["pump_speed_cmd"].valueReference], [1200.0])
    for k in range(50):
        a.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
    blob = a.serializeFMUState(a.getFMUState())
    ahead = []
    for k in range(50, 80):
        a.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
        ahead.append(a.getFloat64([p_vr])[0])
    b = FMU3Slave(instanceName="b", **kw)
    b.instantiate()
    b.setFMUState(b.deserializeFMUState(blob))
    again = []
    for k in range(50, 80):
        b.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
        again.append(b.getFloat64([p_vr])[0])
    assert again == ahead
    a.freeInstance()
    b.freeInstance()


def test_eventmode_is_refused_at_instantiation(unzipped):
    path = fmu3(PLANT)
    md = read_model_description(path)
    messages = []

    def log(env, status, category, message):
        messages.append((status, message.decode()))

    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped(path), modelIdentifier=PLANT, instanceName="e")
    with pytest.raises(Exception):
        fmu.instantiate(eventModeUsed=True, logMessage=log)
    assert any("eventModeUsed" in m for _, m in messages), messages


def test_the_controller_profile_is_an_array_sized_by_a_structural_parameter():
    md = read_model_description(fmu3(CONTROLLER))
    names = {v.name: v for v in md.modelVariables}
    size = names["profile_points"]
    assert (size.type, size.causality, size.variability) == ("UInt64", "structuralParameter", "fixed")
    for array in ("profile_stroke", "profile_pressure"):
        v = names[array]
        assert v.type == "Float64"
        assert [d.valueReference for d in v.dimensions] == [size.valueReference]
        assert not any(n.startswith(array + "_") for n in names)


def test_the_profile_arrays_follow_profile_points_set_in_configuration_mode(unzipped):
    path = fmu3(CONTROLLER)
    md = read_model_description(path)
    names = {v.name: v for v in md.modelVariables}
    assert "profile_points" in names, "the controller has its stroke profile"
    n_vr = names["profile_points"].valueReference
    s_vr = names["profile_stroke"].valueReference
    p_vr = names["profile_pressure"].valueReference
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped(path), modelIdentifier=CONTROLLER, instanceName="c")
    fmu.instantiate()
    fmu.enterConfigurationMode()
    fmu.setUInt64([n_vr], [3])
    assert fmu.getUInt64([n_vr]) == [3]
    fmu.exitConfigurationMode()
    # Three points now: both arrays transfer three values, in the declared units.
    fmu.setFloat64([s_vr, p_vr], [0.0, 0.02, 0.05, 80.0, 120.0, 150.0])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    assert fmu.getFloat64([s_vr, p_vr], nValues=6) == [0.0, 0.02, 0.05, 80.0, 120.0, 150.0]
    assert fmu.getFloat64([p_vr], nValues=3) == [80.0, 120.0, 150.0]
    fmu.terminate()
    fmu.freeInstance()
