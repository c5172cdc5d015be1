"""The FMI 3.0 pair against the FMI 2.0 pair under third-party importers: fmpy's
simulate_fmu, and a hand-written fmpy loop of FMU3Slave against the same loop of
FMU2Slave (experiment E1 in closed loop), and our master's run of E1 on the FMI 3.0
archives.

Both pairs wrap the same model code, and every value crosses the interface as the same
double (Float64 is FMI 2.0's Real, Int32 its Integer), so the same calls give the same
numbers: the comparisons are exact, and a difference names the signal and the sample.
(fmpy.validate_fmu on both FMI 3.0 archives is test_fmi3.py's first test.)

Needs the FMI 3.0 archives in ``FMU3_DIR`` (else ``<repo>/target/fmu/fmi3``), the FMI
2.0 ones where conftest finds them, and the ``cosim`` binary (conftest's cosim_exe).
"""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from conftest import packaged_fmu
from helpers import CONTROLLER, PLANT, REPO, read_csv

H = 1e-3  # communication step, s
STOP = 1.5  # s: half a second after E1's reference step
STEPS = 1500
E1 = REPO / "experiments" / "E1" / "SystemStructure.ssd"

#: E1's parameter values (its ParameterBindings), with strategy 3 (eso_mpc).
E1_PARAMETERS = {
    "plant": {
        "slide_profile": 2,  # constant
        "slide_speed": 0.02,
        "sensor_noise": True,
        "noise_seed": 1,
        "ripple": True,
        "initial_pressure": 10.0,
    },
    "controller": {
        "strategy": 3,
        "ref_profile": 2,  # step
        "ref_initial": 10.0,
        "ref_step_time": 1.0,
        "ref_step_value": 100.0,
    },
}

#: E1's connections: (from component, output, to component, input).
CONNECTIONS = [
    ("plant", "pressure_sensor", "controller", "pressure"),
    ("plant", "position_sensor", "controller", "position"),
    ("controller", "pump_speed_cmd", "plant", "pump_speed_cmd"),
    ("plant", "pump_speed", "controller", "pump_speed"),
]

#: What the loops record, named as cosim's CSV columns.
SIGNALS = [
    "plant.pressure",
    "plant.pressure_sensor",
    "plant.position",
    "plant.velocity",
    "plant.pump_speed",
    "plant.motor_torque",
    "controller.pump_speed_cmd",
    "controller.velocity_estimate",
    "controller.disturbance_estimate",
    "controller.pressure_reference",
]


def fmu3(model_identifier: str) -> str:
    """Path of an FMI 3.0 archive; fails the test when it is missing."""
    d = Path(os.environ.get("FMU3_DIR", REPO / "target" / "fmu" / "fmi3")).resolve()
    path = d / f"{model_identifier}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} does not exist: package the FMI 3.0 archives with `cargo xtask dist`", pytrace=False)
    return str(path)


def assert_identical(label, got, want):
    """Same keys, same lengths, bit-identical values; else the first difference."""
    assert sorted(got) == sorted(want), f"{label}: signals {sorted(got)} vs {sorted(want)}"
    for name in want:
        a, b = np.asarray(got[name], dtype=float), np.asarray(want[name], dtype=float)
        assert a.shape == b.shape, f"{label}: {name} has {a.shape} vs {b.shape} samples"
        differ = np.flatnonzero(a.view(np.int64) != b.view(np.int64))
        assert differ.size == 0, f"{label}: {name} first differs at sample {differ[0]}: {a[differ[0]]!r} vs {b[differ[0]]!r}"


class Component:
    """One fmpy slave (FMI 2.0 or 3.0) with its variables by name."""

    def __init__(self, name, path, tmp):
        md = read_model_description(path)
        self.version = md.fmiVersion
        self.var = {v.name: v for v in md.modelVariables}
        unzipdir = extract(path, unzipdir=str(tmp / f"{name}-{md.fmiVersion}"))
        mi = md.coSimulation.modelIdentifier
        if self.version == "3.0":
            self.fmu = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzipdir, modelIdentifier=mi,
                                 instanceName=name)
        else:
            self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=mi, instanceName=name)

    def set_parameters(self, values):
        """Start values through the typed setter of each variable."""
        for name, value in values.items():
            v = self.var[name]
            vr = [v.valueReference]
            if v.type in ("Real", "Float64"):
                (self.fmu.setFloat64 if self.version == "3.0" else self.fmu.setReal)(vr, [float(value)])
            elif v.type in ("Integer", "Int32", "Enumeration"):
                (self.fmu.setInt32 if self.version == "3.0" else self.fmu.setInteger)(vr, [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            else:
                raise ValueError(f"{name} is a {v.type}")

    def get(self, names):
        vrs = [self.var[n].valueReference for n in names]
        return self.fmu.getFloat64(vrs) if self.version == "3.0" else self.fmu.getReal(vrs)

    def set(self, names, values):
        vrs = [self.var[n].valueReference for n in names]
        (self.fmu.setFloat64 if self.version == "3.0" else self.fmu.setReal)(vrs, list(values))


def closed_loop(paths, tmp):
    """E1 under a hand-written Jacobi master with cosim's calls in cosim's order (see
    test_closed_loop.closed_loop); ``{signal: values at t_0 .. t_STEPS}`` plus "time".
    FMI 3.0 passes the experiment to enterInitializationMode, FMI 2.0 to setupExperiment."""
    components = {name: Component(name, paths[name], tmp) for name in ("plant", "controller")}
    outputs = {name: [c[1] for c in CONNECTIONS if c[0] == name] for name in components}
    inputs = {name: [c[3] for c in CONNECTIONS if c[2] == name] for name in components}
    source = {(c[2], c[3]): (c[0], c[1]) for c in CONNECTIONS}
    recorded = {name: [s.split(".", 1)[1] for s in SIGNALS if s.startswith(name + ".")] for name in components}

    def exchange():
        values = {}
        for name, c in components.items():
            values.update({(name, n): v for n, v in zip(outputs[name], c.get(outputs[name]))})
        for name, c in components.items():
            c.set(inputs[name], [values[source[(name, n)]] for n in inputs[name]])

    rows = []
    for c in components.values():
        c.fmu.instantiate()
    try:
        for name, c in components.items():
            if c.version == "2.0":
                c.fmu.setupExperiment(startTime=0.0, stopTime=STOP)
            c.set_parameters(E1_PARAMETERS[name])
        for c in components.values():
            if c.version == "3.0":
                c.fmu.enterInitializationMode(startTime=0.0, stopTime=STOP)
            else:
                c.fmu.enterInitializationMode()
        exchange()
        for c in components.values():
            c.fmu.exitInitializationMode()
        for k in range(STEPS + 1):
            exchange()
            rows.append([k * H] + [x for name, c in components.items() for x in c.get(recorded[name])])
            if k == STEPS:
                break
            for c in components.values():
                c.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        for c in components.values():
            c.fmu.terminate()
    finally:
        for c in components.values():
            c.fmu.freeInstance()
    rows = np.array(rows)
    names = ["time"] + [f"{name}.{n}" for name in components for n in recorded[name]]
    return {n: rows[:, j] for j, n in enumerate(names)}


@pytest.fixture(scope="module")
def fmi2_loop(tmp_path_factory):
    """The FMU2Slave loop on the FMI 2.0 pair."""
    paths = {"plant": packaged_fmu(PLANT), "controller": packaged_fmu(CONTROLLER)}
    return closed_loop(paths, tmp_path_factory.mktemp("fmi2"))


@pytest.fixture(scope="module")
def fmi3_loop(tmp_path_factory):
    """The FMU3Slave loop on the FMI 3.0 pair."""
    paths = {"plant": fmu3(PLANT), "controller": fmu3(CONTROLLER)}
    return closed_loop(paths, tmp_path_factory.mktemp("fmi3"))


def test_fmu3slave_e1_loop_is_bit_identical_to_the_fmu2slave_loop(fmi2_loop, fmi3_loop):
    # The loop did close: the pressure follows the step from 10 to 100 bar.
    p = fmi3_loop["plant.pressure"]
    assert abs(p[0] - 10.0) < 1e-9 and p[-1] > 95.0, f"{p[0]} .. {p[-1]} bar"
    assert_identical("FMU3Slave vs FMU2Slave", fmi3_loop, fmi2_loop)


def test_cosim_on_the_fmi3_pair_equals_the_fmu3slave_loop(cosim_exe, fmi3_loop, tmp_path):
    fmu3_dir = Path(fmu3(PLANT)).parent
    out = tmp_path / "e1.csv"
    subprocess.run([cosim_exe, "run", str(E1), "--fmu-dir", str(fmu3_dir), "--stop", str(STOP),
                    "--set", "controller.strategy=3", "--output", str(out)], check=True, capture_output=True)
    result = read_csv(out)
    assert_identical("cosim (FMI 3.0) vs FMU3Slave", {k: result[k] for k in fmi3_loop}, fmi3_loop)


#: One stand-alone run per FMU for simulate_fmu: start values that make it move.
STANDALONE = {
    PLANT: {"pump_speed_cmd": 1200.0, "slide_speed": 0.02, "sensor_noise": True, "noise_seed": 2},
    CONTROLLER: {"strategy": 3, "ref_profile": 2, "ref_step_time": 0.1, "ref_step_value": 100.0, "pressure": 20.0},
}


@pytest.mark.parametrize("model_identifier", [PLANT, CONTROLLER])
def test_simulate_fmu_gives_the_same_result_for_both_versions(model_identifier):
    start = STANDALONE[model_identifier]
    runs = {}
    for version, path in (("2.0", packaged_fmu(model_identifier)), ("3.0", fmu3(model_identifier))):
        # output_interval explicitly: fmpy enlarges the step beyond 1000 output points.
        runs[version] = simulate_fmu(path, fmi_type="CoSimulation", stop_time=0.5, step_size=H, output_interval=H,
                                     start_values=start)
    fmi2, fmi3 = runs["2.0"], runs["3.0"]
    assert fmi2.dtype.names == fmi3.dtype.names, f"{fmi2.dtype.names} vs {fmi3.dtype.names}"
    assert len(fmi2) == 501
    moving = [n for n in fmi2.dtype.names if n != "time" and np.ptp(fmi2[n]) > 0]
    assert moving, f"{model_identifier}: no output moved"
    assert_identical(f"{model_identifier} simulate_fmu", {n: fmi3[n] for n in fmi3.dtype.names},
                     {n: fmi2[n] for n in fmi2.dtype.names})
