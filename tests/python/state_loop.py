"""A plant + controller loop over fmpy's FMU2Slave that can save its FMU states and
resume from saved ones, for the fresh-process test of test_fmu_state.py.

Run as a script (`python state_loop.py resume <plant.fmu> <controller.fmu> <dir> <t0> <steps>`)
it deserializes `plant.state` and `controller.state` from <dir> into new instances in
this new process, runs <steps> steps from <t0> and prints the trajectory as JSON.
"""

import json
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

H = 1e-3


class Slave:
    def __init__(self, path, name):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()

    def real(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def set(self, **values):
        self.fmu.setReal([self.vr[n] for n in values], list(values.values()))


def start_e1(plant_path, controller_path):
    """E1 (strategy eso_mpc, seed 1), initialized as our master does."""
    plant, ctrl = Slave(plant_path, "plant"), Slave(controller_path, "controller")
    for s in (plant, ctrl):
        s.fmu.setupExperiment(startTime=0.0)
    ctrl.fmu.setInteger([ctrl.vr["strategy"]], [3])
    ctrl.set(initial_command=649.714)
    for s in (plant, ctrl):
        s.fmu.enterInitializationMode()
    exchange(plant, ctrl)
    for s in (plant, ctrl):
        s.fmu.exitInitializationMode()
    return plant, ctrl


def exchange(plant, ctrl):
    p, x = plant.real("pressure_sensor", "position_sensor")
    (u,) = ctrl.real("pump_speed_cmd")
    ctrl.set(pressure=p, position=x)
    plant.set(pump_speed_cmd=u)


def run(plant, ctrl, t0, steps):
    """Steps from t0 (time k·h); the true pressure and the command after each."""
    k0 = round(t0 / H)
    out = []
    for k in range(k0, k0 + steps):
        exchange(plant, ctrl)
        for s in (plant, ctrl):
            s.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        out.append([plant.real("pressure")[0], ctrl.real("pump_speed_cmd")[0]])
    return out


def resume(plant_path, controller_path, directory, t0, steps):
    plant, ctrl = Slave(plant_path, "plant"), Slave(controller_path, "controller")
    for s, name in ((plant, "plant"), (ctrl, "controller")):
        with open(f"{directory}/{name}.state", "rb") as f:
            state = s.fmu.deSerializeFMUstate(f.read())
        s.fmu.setFMUstate(state)
        s.fmu.freeFMUstate(state)
    return run(plant, ctrl, t0, steps)


if __name__ == "__main__":
    _, command, plant_path, controller_path, directory, t0, steps = sys.argv
    assert command == "resume"
    print(json.dumps(resume(plant_path, controller_path, directory, float(t0), int(steps))))
