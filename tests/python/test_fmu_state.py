"""FMU state under fmpy: serialize both FMUs of a running E1 loop mid-build, resume
from the bytes in a fresh Python process, and continue bit-identically."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

import state_loop


def test_capability_flags_are_declared(plant_md, controller_md):
    """Both FMUs declare what they implement."""
    for md in (plant_md, controller_md):
        assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


def test_serialized_states_resume_identically_in_a_fresh_process(plant_fmu, controller_fmu, tmp_path):
    """Run E1 to t = 1.05 s (50 ms into the pressure build), serialize both FMUs,
    continue 200 steps; a new process deserializes the bytes into new instances and
    runs the same 200 steps: the trajectories are the same to the bit (tolerance 0:
    the state holds every double the future depends on, and the calls are the same)."""
    plant, ctrl = state_loop.start_e1(plant_fmu, controller_fmu)
    state_loop.run(plant, ctrl, 0.0, 1050)
    for s, name in ((plant, "plant"), (ctrl, "controller")):
        state = s.fmu.getFMUstate()
        (tmp_path / f"{name}.state").write_bytes(s.fmu.serializeFMUstate(state))
        s.fmu.freeFMUstate(state)
    expected = state_loop.run(plant, ctrl, 1.05, 200)
    assert 20.0 < expected[0][0] < 97.5, "the snapshot is inside the build"

    script = Path(state_loop.__file__)
    out = subprocess.run([sys.executable, str(script), "resume", plant_fmu, controller_fmu, str(tmp_path), "1.05", "200"],
                         capture_output=True, text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == expected


def test_a_state_of_the_other_fmu_is_refused(plant_fmu, controller_fmu):
    """The controller's bytes handed to the plant: fmi2Error (fmpy raises with status 3;
    the GUID check is what refuses it, see fmi2/src/state.rs), and the plant goes on."""
    from fmpy.fmi1 import FMICallException

    plant, ctrl = state_loop.start_e1(plant_fmu, controller_fmu)
    state = ctrl.fmu.getFMUstate()
    foreign = ctrl.fmu.serializeFMUstate(state)
    with pytest.raises(FMICallException) as refused:
        plant.fmu.deSerializeFMUstate(foreign)
    assert refused.value.status == 3
    assert plant.real("pressure") == [10.0], "the plant is unchanged"
    trajectory = state_loop.run(plant, ctrl, 0.0, 5)
    assert all(9.0 < p < 11.0 for p, _ in trajectory), "and steps on normally"
