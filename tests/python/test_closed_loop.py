"""The plant and the controller in closed loop (SPEC sections 3 and 4, experiment E1)
under four masters: this workspace's `cosim`, a hand-written fmpy FMU2Slave loop,
libcosim (through libcosimpy, from a packed .ssp) and fmpy.ssp; and composed with a
third-party FMU built by pythonfmu.

The system throughout is E1 as experiments/E1/SystemStructure.ssd describes it (slide
at a constant 20 mm/s, sensor noise seed 1, reference 10 -> 100 bar at t = 1 s, the
plant's measured pump speed fed back to the controller, which starts bumpless from it)
with the controller's strategy set to 3 (eso_mpc), run to 1.5 s at 1 ms.

How exactly two masters agree follows from what they hand the FMUs: both FMUs are
deterministic (the noise is seeded), so the same FMI calls with the same doubles give
the same doubles back. Where a master's calls differ, each test below reproduces that
master's calls in an FMU2Slave loop, shows the reproduction bit for bit, and so names
the difference instead of hiding it under a tolerance.
"""

import os
import subprocess
import sys
import sysconfig
from ctypes.util import find_library
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from helpers import BAR, CONTROLLER, PLANT, REPO, ideal_build_time, piston_position, read_csv

H = 1e-3  # communication step, s
STEP_NS = 1_000_000  # the same step in libcosim's integer nanoseconds
STOP = 1.5  # s: half a second after the reference step, enough to see the build
STEPS = 1500
E1 = REPO / "experiments" / "E1" / "SystemStructure.ssd"

#: E1's parameter values (its ParameterBindings), with strategy 3 instead of the SSD's 4.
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
        "strategy": 3,  # eso_mpc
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
    "plant.position_sensor",
    "plant.velocity",
    "plant.pump_speed",
    "plant.motor_torque",
    "controller.pump_speed_cmd",
    "controller.velocity_estimate",
    "controller.disturbance_estimate",
    "controller.pressure_estimate",
    "controller.pressure_reference",
]


def cosim(exe, *args, env=None, check=True):
    """Run the cosim binary; with ``check``, a non-zero exit fails the test with its output."""
    run = subprocess.run([exe, *map(str, args)], capture_output=True, text=True, timeout=120, env=env)
    if check:
        assert run.returncode == 0, f"cosim {' '.join(map(str, args))} exited {run.returncode}:\n{run.stdout}{run.stderr}"
    return run


def first_difference(a, b):
    """Index and size of the largest difference of two arrays, for failure messages."""
    d = np.abs(np.asarray(a) - np.asarray(b))
    k = int(np.argmax(d))
    return k, float(d[k])


def assert_identical(name, got, want, what):
    """Bit-for-bit equality of two trajectories, naming the worst sample when not."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape, f"{name}: {got.shape} samples vs {want.shape} ({what})"
    if not np.array_equal(got, want):
        k, d = first_difference(got, want)
        first = int(np.argmax(got != want))
        raise AssertionError(f"{name}: {what} differ, first at sample {first}, largest {d:.3e} at sample {k} "
                             f"({got[k]!r} vs {want[k]!r})")


def build_time(t, p, level=97.5, t_step=1.0):
    """Time from the reference step until ``p`` first reaches ``level`` (at a sample)."""
    after = t >= t_step - 1e-9
    reached = p[after] >= level
    assert reached.any(), f"the pressure never reached {level} bar after the step (max {p[after].max():.2f} bar)"
    return float(t[after][np.argmax(reached)] - t_step)


def assert_builds_like_e1(t, p, label, settle=0.0):
    """SPEC section 4's E1 in physical terms, on the true pressure:

    - before the step it holds 10 bar within 0.75 bar (the 0.3 bar sensor noise goes
      round the loop), up to 30 ms before the step: the MPC previews the built-in
      reference over its 30-sample horizon and starts slowing the pump a few
      milliseconds early (from ``settle`` on, for a master that starts the loop from
      zero inputs);
    - it reaches 0.975 * 100 = 97.5 bar within 0.4 s of the step (observed 0.157 s),
      but not faster than the stopped pump allows: helpers.ideal_build_time gives
      0.150 s from 10 to 97.5 bar at 20 mm/s from the 20 mm the piston has travelled
      by t = 1 s;
    - it never exceeds the hard bound 1.075 * 100 = 107.5 bar (observed max 100.43 bar);
    - over the last 0.2 s it stays in the soft band 97.5 .. 102.5 bar (observed
      99.17 .. 100.43 bar).
    """
    t, p = np.asarray(t), np.asarray(p)
    before = (t >= settle) & (t < 1.0 - 0.03 - 1e-9)
    assert np.abs(p[before] - 10.0).max() < 0.75, f"{label}: {p[before].min():.2f} .. {p[before].max():.2f} bar before the step"
    floor = ideal_build_time(p_to=97.5 * BAR, x0=0.02)
    assert floor == pytest.approx(0.150, abs=1e-3)
    build = build_time(t, p)
    assert floor < build <= 0.4, f"{label}: 10 -> 97.5 bar in {build:.3f} s (floor {floor:.3f} s, limit 0.4 s)"
    assert p.max() <= 107.5, f"{label}: pressure peaked at {p.max():.2f} bar at t = {t[np.argmax(p)]:.3f} s"
    late = t >= STOP - 0.2 - 1e-9
    assert 97.5 <= p[late].min() and p[late].max() <= 102.5, f"{label}: {p[late].min():.2f} .. {p[late].max():.2f} bar at the end"


# --- A hand-written FMU2Slave master ----------------------------------------------------


class Component:
    """One FMU2Slave instance with its variables by name."""

    def __init__(self, name, unzipdir, md):
        self.name = name
        self.var = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)

    def set_parameters(self, values):
        """Start values through the typed setter of each variable."""
        for name, value in values.items():
            v = self.var[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                raise ValueError(f"{self.name}.{name} is a {v.type}")

    def get(self, names):
        return self.fmu.getReal([self.var[n].valueReference for n in names])

    def set(self, names, values):
        self.fmu.setReal([self.var[n].valueReference for n in names], list(values))


def time_grid(kind, steps):
    """Communication points t_0 .. t_steps and step sizes h_0 .. h_{steps-1} of a master.

    - "cosim": t_k = k h computed, h_k = h (tools/cosim/src/master.rs);
    - "libcosim": time is integer nanoseconds, converted as t_k = (k * 1e6 ns) / 1e9
      and h_k = t_{k+1} - t_k (libcosim's to_double_duration: the difference of the
      two converted end points, not the converted step), so h_k wobbles by 1e-16 s;
    - "accumulated": t_{k+1} = t_k + h, h_k = h (fmpy.ssp.simulate_ssp).
    """
    if kind == "cosim":
        t = [k * H for k in range(steps + 1)]
        return t, [H] * steps
    if kind == "libcosim":
        t = [(k * STEP_NS) / 1e9 for k in range(steps + 1)]
        return t, [t[k + 1] - t[k] for k in range(steps)]
    if kind == "accumulated":
        t = [0.0]
        for _ in range(steps):
            t.append(t[-1] + H)
        return t, [H] * steps
    raise ValueError(kind)


def closed_loop(dirs, mds, steps=STEPS, grid="cosim", init_exchange=True, zero_first_inputs=False, stop_time=STOP):
    """E1 under a hand-written Jacobi master; ``{signal: values at t_0 .. t_steps}`` plus "time".

    The default arguments make cosim's calls in cosim's order: instantiate both,
    setupExperiment(0, stop_time), the E1 parameter values, enterInitializationMode
    both, one exchange of every connection (cosim repeats it until the values settle;
    in E1 the second pass sets the same values again, which changes nothing),
    exitInitializationMode both; then at each
    t_k: read every connected output (plant, then controller), set every connected
    input (plant, then controller), record, doStep(t_k, h_k) on the plant and then
    the controller. Every instance sees values from t_k only, so the two doSteps
    commute. (cosim sets the parameter values just before setupExperiment rather
    than just after; both are before initialization, where the FMUs take them alike.)

    The other arguments reproduce the other masters' choices: ``grid`` (see
    time_grid), ``init_exchange=False`` (no exchange in initialization mode),
    ``zero_first_inputs=True`` (the first step gets 0.0 on every connected input
    instead of the initialized outputs), ``stop_time=None`` (no stop time given to
    setupExperiment).
    """
    components = {name: Component(name, dirs[name], mds[name]) for name in ("plant", "controller")}
    outputs = {name: [c[1] for c in CONNECTIONS if c[0] == name] for name in components}
    inputs = {name: [c[3] for c in CONNECTIONS if c[2] == name] for name in components}
    source = {(c[2], c[3]): (c[0], c[1]) for c in CONNECTIONS}
    recorded = {name: [s.split(".", 1)[1] for s in SIGNALS if s.startswith(name + ".")] for name in components}

    def exchange(zeros=False):
        values = {}
        for name, c in components.items():
            values.update({(name, n): 0.0 if zeros else v for n, v in zip(outputs[name], c.get(outputs[name]))})
        for name, c in components.items():
            c.set(inputs[name], [values[source[(name, n)]] for n in inputs[name]])

    t, h = time_grid(grid, steps)
    rows = []
    for c in components.values():
        c.fmu.instantiate()
    try:
        for name, c in components.items():
            c.fmu.setupExperiment(startTime=0.0, stopTime=stop_time)
            c.set_parameters(E1_PARAMETERS[name])
        for c in components.values():
            c.fmu.enterInitializationMode()
        if init_exchange:
            exchange()
        for c in components.values():
            c.fmu.exitInitializationMode()
        for k in range(steps + 1):
            exchange(zeros=zero_first_inputs and k == 0)
            rows.append([t[k]] + [x for name, c in components.items() for x in c.get(recorded[name])])
            if k == steps:
                break
            for c in components.values():
                c.fmu.doStep(currentCommunicationPoint=t[k], communicationStepSize=h[k])
        for c in components.values():
            c.fmu.terminate()
    finally:
        for c in components.values():
            c.fmu.freeInstance()
    rows = np.array(rows)
    names = ["time"] + [f"{name}.{n}" for name in components for n in recorded[name]]
    return {n: rows[:, j] for j, n in enumerate(names)}


@pytest.fixture(scope="module")
def fmus(plant_unzipped, controller_unzipped, plant_md, controller_md):
    """Unpacked directories and model descriptions, by component name."""
    return (
        {"plant": plant_unzipped, "controller": controller_unzipped},
        {"plant": plant_md, "controller": controller_md},
    )


@pytest.fixture(scope="module")
def master_e1(cosim_exe, fmu_directory, tmp_path_factory):
    """cosim's run of E1 with strategy 3 to 1.5 s: its CSV, as {column: values}."""
    out = tmp_path_factory.mktemp("e1") / "e1.csv"
    cosim(cosim_exe, "run", E1, "--fmu-dir", fmu_directory, "--stop", STOP, "--set", "controller.strategy=3",
          "--output", out)
    result = read_csv(out)
    assert len(result["time"]) == STEPS + 1
    return result


@pytest.fixture(scope="module")
def hand_written_e1(fmus):
    """The FMU2Slave loop with cosim's calls (closed_loop's defaults)."""
    return closed_loop(*fmus)


# --- Validation -------------------------------------------------------------------------


def test_controller_validate_fmu_reports_no_problems(controller_fmu):
    """fmpy.validation.validate_fmu on the controller (schema, names, ModelStructure
    with Outputs and InitialUnknowns, start values, causality/variability pairs,
    units): the expected result is an empty problem list."""
    assert validate_fmu(controller_fmu) == []


def test_controller_fmpy_validate_command_exits_zero(controller_fmu):
    """`python -m fmpy validate` (the `fmpy validate` console script) exits with the
    number of problems found: 0 expected."""
    run = subprocess.run([sys.executable, "-m", "fmpy", "validate", controller_fmu], capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "No problems found" in run.stdout


def test_packaged_controller_model_description_is_the_committed_one(controller_fmu):
    """The controller archive's modelDescription.xml equals the committed
    modelDescription/DieCushionController.xml byte for byte."""
    import zipfile

    committed = REPO / "modelDescription" / f"{CONTROLLER}.xml"
    with zipfile.ZipFile(controller_fmu) as z:
        assert z.read("modelDescription.xml") == committed.read_bytes(), f"{committed} is stale"


# --- cosim and a hand-written FMU2Slave loop ----------------------------------------------


def test_hand_written_loop_matches_cosim_exactly(hand_written_e1, master_e1):
    """The FMU2Slave loop makes cosim's FMI calls in cosim's order with the same
    doubles (closed_loop's docstring), so every recorded signal of both FMUs must be
    bit for bit equal at all 1501 communication points: tolerance 0. (Observed: equal.
    The parameters are set after setupExperiment here and before it in cosim; the
    equality shows that the FMUs do not care.)"""
    assert_identical("time", hand_written_e1["time"], master_e1["time"], "communication points")
    for name in SIGNALS:
        assert_identical(name, hand_written_e1[name], master_e1[name], "the FMU2Slave loop and cosim")
    # Not a trivial run: the reference stepped and the pressure followed.
    assert master_e1["controller.pressure_reference"][-1] == 100.0
    assert master_e1["plant.pressure"][-1] > 97.5


def test_e1_builds_pressure_within_spec(master_e1):
    """cosim's E1 run in physical terms (assert_builds_like_e1), plus: the reference
    output steps from 10 to 100 bar at the 1000th sample; the QP solved at every sample
    (solver_status 0); the command stays within SPEC's 0 .. 1500 rpm and moves at most
    100 rpm per sample; and it starts bumpless at the plant's measured pump speed
    (the equilibrium 649.714 rpm at 20 mm/s and 10 bar), which cosim passes to the
    controller during initialization."""
    t, p = master_e1["time"], master_e1["plant.pressure"]
    assert_builds_like_e1(t, p, "cosim")
    ref = master_e1["controller.pressure_reference"]
    assert set(ref[t < 1.0 - 1e-9]) == {10.0} and set(ref[t > 1.0 + 1e-9]) == {100.0}
    assert set(master_e1["controller.solver_status"]) == {0.0}
    u = master_e1["controller.pump_speed_cmd"]
    assert u[0] == master_e1["plant.pump_speed"][0]
    assert u[0] == pytest.approx(649.714, abs=1e-3)
    assert 0.0 <= u.min() and u.max() <= 1500.0
    assert np.abs(np.diff(u)).max() <= 100.0 + 1e-9


# --- libcosim ---------------------------------------------------------------------------


def test_libcosim_runs_the_packed_e1_like_cosim(cosim_exe, fmu_directory, fmus, master_e1, tmp_path):
    """E1 packed by `cosim pack` into an .ssp, loaded by libcosim's SSP reader
    (CosimExecution.from_ssp_file; the 1 ms step from the osp annotation), strategy
    set to 3 by integer_initial_value, run to 1.5 s.

    libcosim exchanges values like cosim (Jacobi: outputs after step k become inputs
    of step k+1, one exchange per step) and sets the SSD's parameter values before
    initialization. It differs in one thing: time. It counts integer nanoseconds and
    passes the step as the difference of the two converted end points, so only 8 of
    the 1500 steps are exactly 0.001 s; the others are off by a few ulps of t, up to
    1.1e-16 s.
    That changes the plant's last RK4 sub-step in the last bits, first visible in
    the plant's position and torque after step 9. Hence two assertions:
    - libcosim equals, bit for bit, the FMU2Slave loop on libcosim's time grid
      (closed_loop(grid="libcosim")): tolerance 0, so nothing else differs (neither
      the parallel stepping nor libcosim's repeated exchange during initialization);
    - libcosim and cosim agree within 1e-9 bar at every point. The rounding-level
      perturbations go round the loop (noise, MPC, the friction's stick-slip) and grow
      to 3.3e-11 bar by 1.5 s (observed); a one-step delay anywhere would show as
      ~0.5 bar during the build, a wrong parameter as far more.
    The strategy and the fed-back pump speed are read back from the controller
    instance, so the run is known to be the intended one."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ssp = tmp_path / "E1.ssp"
    cosim(cosim_exe, "pack", E1, "--fmu", fmu_directory / f"{PLANT}.fmu", "--fmu", fmu_directory / f"{CONTROLLER}.fmu",
          "-o", ssp)

    execution = CosimExecution.from_ssp_file(str(ssp))
    assert execution.num_slaves() == 2
    index = {name: execution.slave_index_from_instance_name(name) for name in ("plant", "controller")}
    vr = {name: {v.name.decode(): v.reference for v in execution.slave_variables(i)} for name, i in index.items()}
    assert execution.integer_initial_value(index["controller"], vr["controller"]["strategy"], 3)
    series = CosimObserver.create_time_series()
    last = CosimObserver.create_last_value()
    assert execution.add_observer(observer=series) and execution.add_observer(observer=last)
    observed = ["plant.pressure", "plant.position", "plant.motor_torque", "controller.pump_speed_cmd",
                "controller.pressure_estimate"]
    for signal in observed:
        name, var = signal.split(".")
        assert series.start_time_series(index[name], vr[name][var], CosimVariableType.REAL)
    assert execution.simulate_until(target_time=STEPS * STEP_NS), execution.status()
    assert execution.status().current_time == STEPS * STEP_NS

    c, cv = index["controller"], vr["controller"]
    assert last.last_integer_values(c, [cv["strategy"]]) == [3]
    p_index, pv = index["plant"], vr["plant"]
    # The input holds the plant's pump speed of the last exchange, one step before the
    # plant's own last value: connected (not the -1 start value) and within a step of it.
    fed, measured = last.last_real_values(c, [cv["pump_speed"]])[0], last.last_real_values(p_index, [pv["pump_speed"]])[0]
    assert fed > 0 and abs(fed - measured) < 20.0, f"controller.pump_speed {fed} against plant.pump_speed {measured}"

    # Samples after steps 1 .. 1500 (libcosimpy 0.0.6 drops the last sample of a read
    # that starts at step 0, see test_plant_libcosim).
    samples = {}
    for signal in observed:
        name, var = signal.split(".")
        times, steps, values = series.time_series_real_samples(index[name], vr[name][var], from_step=1,
                                                               sample_count=STEPS)
        assert list(steps) == list(range(1, STEPS + 1)) and list(times) == [k * STEP_NS for k in range(1, STEPS + 1)]
        samples[signal] = np.array(values)

    _, h = time_grid("libcosim", STEPS)
    assert sum(x == H for x in h) == 8 and max(abs(x - H) for x in h) < 1e-15
    replica = closed_loop(*fmus, grid="libcosim")
    for signal in observed:
        assert_identical(signal, samples[signal], replica[signal][1:], "libcosim and the FMU2Slave loop on its time grid")
    k, d = first_difference(samples["plant.pressure"], master_e1["plant.pressure"][1:])
    assert d <= 1e-9, f"plant.pressure: libcosim and cosim differ by {d:.3e} bar at t = {(k + 1) * H:.3f} s"
    assert_builds_like_e1(master_e1["time"][1:], samples["plant.pressure"], "libcosim")


# --- fmpy.ssp ---------------------------------------------------------------------------


def test_fmpy_ssp_runs_e1_with_its_own_start(cosim_exe, fmu_directory, fmus, master_e1, tmp_path):
    """fmpy.ssp.simulate_ssp does run the two-FMU loop (Jacobi: each component gets
    the connector values, steps, and publishes its outputs; then the connections are
    applied), but with its own start and clock:
    - it ignores ssd:ParameterBindings: the E1 values go in as parameter_set (an
      ssv ParameterSet of `component.variable` names), set after setupExperiment;
    - it calls setupExperiment without a stop time and never exchanges values in
      initialization mode: each FMU initializes from its own start values;
    - every connector starts at 0.0, so the first step hands the plant 0 rpm and the
      controller 0 bar and 0 m (its first sample then cuts the command at the 100 rpm
      rate limit: 549.714, 449.714 rpm);
    - it accumulates t += h and loops while t < stop: 1500 additions of 0.001 reach
      1.4999999999999456 < 1.5, so it takes a 1501st step, to about 1.501 s;
    - a result row is stamped with a step's start time but holds the values after it.
    Assertions: simulate_ssp equals bit for bit the FMU2Slave loop with exactly those
    choices (tolerance 0); the same loop with only the zero start and the missing
    initialization exchange undone (keeping the accumulated clock and the missing
    stop time) equals cosim bit for bit, so those two are the whole difference. The
    zero start includes the measured pump speed, so the controller starts as from a
    stopped pump while the plant's turns at 650 rpm: the difference peaks at 6.7 bar in
    the first tens of milliseconds and is 0.054 bar at most after the step (observed;
    the closed loop forgets its start slowly): asserted 0.1 .. 10 bar overall and below
    0.1 bar after the step; and the fmpy.ssp run itself builds pressure as E1 must
    from 0.3 s on."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    ssp = tmp_path / "E1.ssp"
    cosim(cosim_exe, "pack", E1, "--fmu", fmu_directory / f"{PLANT}.fmu", "--fmu", fmu_directory / f"{CONTROLLER}.fmu",
          "-o", ssp)
    parameters = ParameterSet(parameters=[Parameter(name=f"{component}.{name}", value=value)
                                          for component, values in E1_PARAMETERS.items()
                                          for name, value in values.items()])
    result = simulate_ssp(str(ssp), stop_time=STOP, step_size=H, parameter_set=parameters)

    t, _ = time_grid("accumulated", STEPS)
    assert t[STEPS] == 1.4999999999999456 < STOP
    assert len(result) == STEPS + 1
    np.testing.assert_array_equal(result["time"], time_grid("accumulated", STEPS + 1)[0][:-1])

    replica = closed_loop(*fmus, steps=STEPS + 1, grid="accumulated", init_exchange=False, zero_first_inputs=True,
                          stop_time=None)
    for signal in ["plant.pressure", "plant.position", "plant.pump_speed", "controller.pump_speed_cmd",
                   "controller.pressure_estimate"]:
        assert_identical(signal, result[signal], replica[signal][1:], "fmpy.ssp and the FMU2Slave loop of its calls")
    # The connector values fed back are the other component's outputs after each step.
    np.testing.assert_array_equal(result["plant.pump_speed_cmd"], result["controller.pump_speed_cmd"])
    np.testing.assert_array_equal(result["controller.pressure"], result["plant.pressure_sensor"])
    # Fed 0 rpm as the measured pump speed and 0 bar at the start (far below the 10 bar
    # reference), the controller starts as from a stopped pump; it moves by at most the
    # 100 rpm rate limit per sample.
    first = result["controller.pump_speed_cmd"][:2]
    assert np.all(first >= 0) and np.all(np.abs(np.diff(np.concatenate([[0.0], first]))) <= 100 + 1e-9), f"first commands {first}"

    undone = closed_loop(*fmus, grid="accumulated", stop_time=None)
    for signal in SIGNALS:
        assert_identical(signal, undone[signal], master_e1[signal], "cosim and the fmpy.ssp loop with cosim's start")

    p_ssp, p_master = result["plant.pressure"][:STEPS], master_e1["plant.pressure"][1:]
    _, d_all = first_difference(p_ssp, p_master)
    after = master_e1["time"][1:] >= 1.0
    _, d_after = first_difference(p_ssp[after], p_master[after])
    assert 0.1 < d_all < 10.0 and d_after < 0.1, f"fmpy.ssp vs cosim: {d_all:.3f} bar overall, {d_after:.4f} after the step"
    assert_builds_like_e1(master_e1["time"][1:], p_ssp, "fmpy.ssp", settle=0.3)


# --- Composition with a third-party FMU (pythonfmu) -------------------------------------

PRESS_SLIDE = '''\
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class PressSlide(Fmi2Slave):
    """A press slide coming down at a constant speed (m/s, downward positive)."""

    author = "die-cushion tests"
    description = "Press slide moving down at a constant speed"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.speed = 0.02
        self.velocity = 0.02
        self.register_variable(Real("speed", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable, description="slide speed, m/s"))
        self.register_variable(Real("velocity", causality=Fmi2Causality.output,
                                    description="slide velocity, m/s"))

    def do_step(self, current_time, step_size):
        self.velocity = self.speed
        return True
'''

#: E1 with the slide as its own component: PressSlide.velocity -> plant.slide_velocity.
COMPOSED_SSD = """\
<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:cosim="urn:diecushion:cosim"
    version="1.0" name="E1_press_slide">
  <ssd:System name="E1_press_slide">
    <ssd:Elements>
      <ssd:Component name="slide" type="application/x-fmu-sharedlibrary" source="resources/PressSlide.fmu">
        <ssd:Connectors>
          <ssd:Connector name="velocity" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="plant" type="application/x-fmu-sharedlibrary" source="resources/DieCushionPlant.fmu">
        <ssd:Connectors>
          <ssd:Connector name="pump_speed_cmd" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="slide_velocity" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="pressure" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="pressure_sensor" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="position_sensor" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="pump_speed" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="plant"><ssv:Parameters>
            <ssv:Parameter name="slide_profile"><ssv:Integer value="1"/></ssv:Parameter>
            <ssv:Parameter name="slide_speed"><ssv:Real value="0.03"/></ssv:Parameter>
            <ssv:Parameter name="sensor_noise"><ssv:Boolean value="true"/></ssv:Parameter>
            <ssv:Parameter name="noise_seed"><ssv:Integer value="1"/></ssv:Parameter>
            <ssv:Parameter name="ripple"><ssv:Boolean value="true"/></ssv:Parameter>
            <ssv:Parameter name="initial_pressure"><ssv:Real value="10.0"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="controller" type="application/x-fmu-sharedlibrary" source="resources/DieCushionController.fmu">
        <ssd:Connectors>
          <ssd:Connector name="pressure" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="position" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="pump_speed" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="pump_speed_cmd" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="controller"><ssv:Parameters>
            <ssv:Parameter name="strategy"><ssv:Integer value="3"/></ssv:Parameter>
            <ssv:Parameter name="ref_profile"><ssv:Integer value="2"/></ssv:Parameter>
            <ssv:Parameter name="ref_initial"><ssv:Real value="10.0"/></ssv:Parameter>
            <ssv:Parameter name="ref_step_time"><ssv:Real value="1.0"/></ssv:Parameter>
            <ssv:Parameter name="ref_step_value"><ssv:Real value="100.0"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="slide" startConnector="velocity" endElement="plant" endConnector="slide_velocity"/>
      <ssd:Connection startElement="plant" startConnector="pressure_sensor" endElement="controller" endConnector="pressure"/>
      <ssd:Connection startElement="plant" startConnector="position_sensor" endElement="controller" endConnector="position"/>
      <ssd:Connection startElement="controller" startConnector="pump_speed_cmd" endElement="plant" endConnector="pump_speed_cmd"/>
      <ssd:Connection startElement="plant" startConnector="pump_speed" endElement="controller" endConnector="pump_speed"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="1.5">
    <ssd:Annotations>
      <ssc:Annotation type="org.diecushion.cosim"><cosim:FixedStepMaster stepSize="0.001"/></ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def libpython():
    """The shared libpython of this interpreter (sysconfig LIBDIR/LDLIBRARY, or its
    INSTSONAME), else the system's libpython of the same version; fails the test
    when neither exists (a statically linked interpreter and no libpython package)."""
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    names = [sysconfig.get_config_var("LDLIBRARY"), sysconfig.get_config_var("INSTSONAME")]
    candidates = [Path(libdir) / n for n in names if n and ".so" in n]
    system = find_library(f"python{version}")
    for candidate in candidates:
        if candidate.is_file():
            return str(candidate)
    if system:
        return system
    pytest.fail(f"no shared libpython{version}: tried {', '.join(map(str, candidates))} and the system's "
                f"(Py_ENABLE_SHARED = {sysconfig.get_config_var('Py_ENABLE_SHARED')}); install libpython{version}",
                pytrace=False)


@pytest.fixture(scope="module")
def press_slide_fmu(tmp_path_factory):
    """PressSlide.fmu, built by `python -m pythonfmu build` from PRESS_SLIDE.

    pythonfmu 0.7.0 ships its FMI wrapper prebuilt (binaries/linux64, C++ against the
    Python C API, not linked to any libpython): no compiler is involved."""
    work = tmp_path_factory.mktemp("press-slide")
    (work / "PressSlide.py").write_text(PRESS_SLIDE)
    run = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", "PressSlide.py", "-d", "fmu"], cwd=work,
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    fmu = work / "fmu" / "PressSlide.fmu"
    assert fmu.is_file(), run.stdout + run.stderr
    return fmu


def test_press_slide_fmu_as_pythonfmu_builds_it(press_slide_fmu):
    """What a pythonfmu FMU looks like to fmpy: the one validation problem DESIGN.md
    names (no ModelStructure/InitialUnknowns for its output), and a standalone run
    that outputs the 0.02 m/s it was written with (so the composition below tests
    the coupling, not the slide)."""
    from fmpy import simulate_fmu

    assert validate_fmu(str(press_slide_fmu)) == [
        "ModelStructure/InitialUnknowns does not contain the expected set of variables. "
        "Expected {velocity} but was {}."
    ]
    r = simulate_fmu(str(press_slide_fmu), stop_time=0.01, output_interval=H)
    assert len(r) == 11 and set(r["velocity"]) == {0.02}


def test_cosim_composes_pythonfmu_press_slide_with_plant_and_controller(cosim_exe, fmu_directory, press_slide_fmu,
                                                                        master_e1, tmp_path):
    """E1 with the slide as a third-party component: PressSlide (pythonfmu, 0.02 m/s)
    -> plant.slide_velocity with slide_profile = 1 (external), run by cosim to 1.5 s.
    The plant's own slide_speed is set to a decoy 0.03 m/s, so a plant that ignored
    its input would move 50 % faster.

    cosim is a non-Python host: the pythonfmu binary needs the Python C API already
    loaded. Without it, loading the FMU fails (undefined symbol _Py...) and cosim
    says so and exits 1; with LD_PRELOAD of this interpreter's libpython the run works.

    Expected: slide.velocity is 0.02 at every point; the plant follows it: mean piston
    velocity over 0.5 .. 1.0 s within 2e-4 of 0.02 m/s (observed 0.019996; the
    decoy would give 0.03), and the piston position within 30 um of the slide's
    travel 0.02 t less the contact spring's compression (helpers.piston_position;
    30 um is the friction's 1.5 kN on the 5e7 N/m spring; observed within 16 um).
    And the pressure is E1's bit for bit: the external input is held at exactly
    0.02 over every step, which is what the RK4 sees from the constant profile, and
    the initial equilibrium takes the 0.02 propagated in initialization mode; so
    tolerance 0 against cosim's E1 run (observed: equal)."""
    ssd = tmp_path / "SystemStructure.ssd"
    ssd.write_text(COMPOSED_SSD)
    out = tmp_path / "composed.csv"
    args = ["run", ssd, "--fmu-dir", fmu_directory, "--fmu-dir", press_slide_fmu.parent, "--output", out]

    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    without = cosim(cosim_exe, *args, env=env, check=False)
    assert without.returncode == 1 and "undefined symbol: _Py" in without.stderr, without.stdout + without.stderr

    lib = libpython()
    run = cosim(cosim_exe, *args, env={**env, "LD_PRELOAD": lib})
    assert "3 components" in run.stdout, run.stdout
    r = read_csv(out)
    t = r["time"]
    assert len(t) == STEPS + 1 and t[-1] == STOP
    assert set(r["slide.velocity"]) == {0.02}
    v = r["plant.velocity"]
    window = (t >= 0.5) & (t <= 1.0)
    assert abs(v[window].mean() - 0.02) < 2e-4, f"mean piston velocity {v[window].mean():.6f} m/s"
    gap = r["plant.position"] - piston_position(t, r["plant.pressure"])
    assert np.abs(gap).max() < 3e-5, f"piston {gap.max() * 1e6:.1f} / {gap.min() * 1e6:.1f} um off the slide"
    for name in ["plant.pressure", "plant.position", "controller.pump_speed_cmd"]:
        assert_identical(name, r[name], master_e1[name], "the composed system and E1")
    assert_builds_like_e1(t, r["plant.pressure"], "E1 with PressSlide")
