"""Every experiment with a plant and a controller (E1, E2, and whatever joins them in
experiments/), packed by `cosim pack` and run from that archive as a user would: with
the values of its ssd:ParameterBindings and nothing passed by hand, under Ecos
(ecospy, its Python API and its command line), libcosim (libcosimpy) and fmpy
(through helpers.simulate_experiment), against this workspace's master running the
same archive.

How close the masters come follows from their clocks. All three exchange values the
same way (Jacobi, one exchange per step, the initialized outputs before the first
step) and the FMUs are deterministic, so only the communication points differ: cosim
computes t_k = k h, Ecos (and fmpy) accumulate t += h, libcosim counts integer
nanoseconds and passes h as the difference of two converted times. Where the plant
reads the time (E2's sine slide, the stroke experiments' servo and crank presses) or h
wobbles (libcosim), the last bits of the doubles differ and go round the loop.
Observed: Ecos equals cosim bit for bit on E1, and differs on E2 by at most 2.9e-11
of a signal's largest value over the run (the motor torque); libcosim stays within
1e-9 on every experiment. Asserted: 1e-9 of it, for every signal compared, plus the
allowance for an accumulated clock below; a wrong parameter, a missed value or a
one-step delay shows as a relative difference of 1e-3 or more.

An accumulated clock drifts from k h by more the longer the run: 1.6e-13 s after E2's
2.5 s, 1.0e-12 s after 7981 steps of 1 ms, 2.6e-11 s after strokes_10's 50 s. A
built-in press puts its slide where the time says, v_s times that offset (6.6e-12 m
at 0.3 m/s on strokes_10), and an impact at 5e7 N/m makes more of it than a steady
draw: Ecos on strokes_10 differs from cosim by 6.9e-9 of the motor torque's largest
value at the tenth contact (46.49 s). Ecos is therefore allowed 1e3 per second of the
accumulated clock's largest offset on top of the 1e-9 (observed: 1.8e2 per second on
E2, 2.7e2 on strokes_10); that adds 2.6e-8 on strokes_10 and under 4e-10 on every
run of at most 4.5 s. The FMUs must not be thrown off by such an offset either: a
controller sample or a sensor-noise sample chosen by comparing the importer's time
with k h to within 1e-12 s runs a controller sample a step early, or holds a noise
sample twice, once the offset passes 1e-12 s (on strokes_10 from step 7983 and from
11.621 s), which shows as whole bar.

fmpy drives every connector with 0 in its first step instead of the initialized
outputs, so it cannot match to 1e-9 (test_closed_loop.py shows that this start is the
whole difference on E1); here it shows that simulate_experiment applies the bindings,
and that the zero start does not send a stroke elsewhere.
"""

import subprocess
from types import SimpleNamespace

import numpy as np
import pytest

from helpers import CONTROLLER, CONTROLLER_SOURCE, PLANT, PLANT_SOURCE, closed_loop_experiments, read_csv, \
    read_experiment, run_cosim, simulate_experiment

EXPERIMENTS = closed_loop_experiments()

#: The signals compared with cosim, as its CSV names them.
SIGNALS = [
    "plant.pressure",
    "plant.position",
    "plant.velocity",
    "plant.pump_speed",
    "plant.motor_torque",
    "controller.pump_speed_cmd",
    "controller.velocity_estimate",
    "controller.pressure_estimate",
    "controller.pressure_reference",
]

#: The largest difference from cosim allowed, relative to a signal's largest absolute value.
RELATIVE = 1e-9

#: What a master on an accumulated clock may add to RELATIVE per second of its clock's
#: largest offset from k h (module docstring), 1/s.
CLOCK_SENSITIVITY = 1e3


def accumulated_clock_offset(experiment):
    """The largest |t_k - k h| over the run of a clock that adds the step to itself, as
    Ecos and fmpy do, s."""
    t, worst = experiment.start_time, 0.0
    for k in range(1, experiment.steps_to_stop + 1):
        t += experiment.step_size
        worst = max(worst, abs(t - (experiment.start_time + k * experiment.step_size)))
    return worst


def accumulated_clock_tolerance(experiment):
    """RELATIVE plus what the accumulated clock's offset may add (module docstring)."""
    return RELATIVE + CLOCK_SENSITIVITY * accumulated_clock_offset(experiment)


def test_the_clock_allowance_stays_far_below_a_one_step_delay():
    """The allowance for an accumulated clock is 2.6e-8 on the longest run (strokes_10,
    50 000 steps) and below 4e-10 on runs of at most 4.5 s: four decades below the
    1e-3 of a wrong value or a one-step delay, and each value is what the drift of
    t += 1e-3 gives (2.58e-11 s after 50 s, 3.30e-13 s after 4.5 s)."""
    for experiment in map(read_experiment, EXPERIMENTS):
        allowed = accumulated_clock_tolerance(experiment) - RELATIVE
        assert allowed < 3e-8, f"{experiment.name}: {allowed:.3g}"
        if experiment.stop_time <= 4.5:
            assert allowed < 4e-10, f"{experiment.name}: {allowed:.3g}"
    ten = SimpleNamespace(start_time=0.0, stop_time=50.0, step_size=1e-3, steps_to_stop=50000)
    assert accumulated_clock_offset(ten) == pytest.approx(2.58e-11, rel=1e-2)


def test_e1_and_e2_are_among_the_closed_loop_experiments():
    """The loop below covers at least the two experiments of SPEC section 4."""
    assert {"E1", "E2"} <= {p.parent.name for p in EXPERIMENTS}


@pytest.fixture(scope="module", params=EXPERIMENTS, ids=[p.parent.name for p in EXPERIMENTS])
def packed(request, cosim_exe, fmu_directory, tmp_path_factory):
    """One experiment: what its SSD says, its archive from `cosim pack`, and cosim's run of
    that archive to the stop time (the CSV, as {column: values at t_0 .. t_N})."""
    experiment = read_experiment(request.param)
    directory = tmp_path_factory.mktemp(experiment.name)
    ssp = directory / f"{experiment.name}.ssp"
    run_cosim(cosim_exe, "pack", request.param, "--fmu", fmu_directory / f"{PLANT}.fmu",
              "--fmu", fmu_directory / f"{CONTROLLER}.fmu", "--output", ssp)
    out = directory / "cosim.csv"
    run_cosim(cosim_exe, "run", ssp, "--output", out)
    master = read_csv(out)
    assert len(master["time"]) == experiment.steps_to_stop + 1
    return SimpleNamespace(experiment=experiment, ssp=ssp, master=master, directory=directory)


@pytest.fixture(scope="module")
def start_values(plant_md, controller_md):
    """Each component's start values from the packaged model descriptions, typed like ssv_value."""
    def typed(v):
        if v.type == "Real":
            return float(v.start)
        if v.type == "Boolean":
            return v.start == "true"
        return int(v.start)

    by_source = {PLANT_SOURCE: plant_md, CONTROLLER_SOURCE: controller_md}
    return {source: {v.name: typed(v) for v in md.modelVariables if v.start is not None}
            for source, md in by_source.items()}


def assert_matches_master(name, got, want, what, relative=RELATIVE):
    """|got - want| <= relative * max|want| at every sample, naming the worst one when not."""
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    assert got.shape == want.shape, f"{name}: {got.shape} samples from {what} vs {want.shape} from cosim"
    d = np.abs(got - want)
    k = int(np.argmax(d))
    scale = np.abs(want).max()
    assert d[k] <= relative * scale, (f"{name}: {what} and cosim differ by {d[k]:.3e} at sample {k} "
                                      f"({got[k]!r} vs {want[k]!r}), more than {relative:.3g} of {scale:.6g}")


def bound_values(experiment):
    """Every (component, variable, value) the experiment's bindings set."""
    return [(c, n, v) for c, values in experiment.parameters.items() for n, v in values.items()]


# --- Ecos -------------------------------------------------------------------------------


def ecos_read(sim, component, name, like):
    """The value of ``component.name`` in an Ecos simulation, read as the type of ``like``."""
    identifier = f"{component}::{name}"
    if isinstance(like, bool):
        return sim.get_bool(identifier)
    if isinstance(like, int):
        return sim.get_integer(identifier)
    return sim.get_real(identifier)


def test_ecos_runs_the_packed_experiment_like_cosim(packed, ecospy):
    """ecospy's EcosSimulation on the archive, initialized with the parameter set named
    after the experiment (the one name every component's set carries), stepped to the
    stop time at the published step. Every bound value is read back from the instances,
    then every signal is compared with cosim at t_0 .. t_N, within RELATIVE plus the
    allowance for Ecos's accumulated clock."""
    e = packed.experiment
    sim = ecospy.EcosSimulation(ssp_path=str(packed.ssp), step_size=e.step_size)
    try:
        sim.init(parameter_set=e.name)
        for component, name, value in bound_values(e):
            assert ecos_read(sim, component, name, value) == value, f"Ecos did not apply {component}.{name} = {value}"
        identifiers = [s.replace(".", "::") for s in SIGNALS]
        rows = [[sim.get_real(i) for i in identifiers]]
        for _ in range(e.steps_to_stop):
            sim.step(1)
            rows.append([sim.get_real(i) for i in identifiers])
        assert abs(sim.get_time() - e.stop_time) < 1e-9
        sim.terminate()
    finally:
        sim.free()
    rows = np.array(rows)
    for j, signal in enumerate(SIGNALS):
        assert_matches_master(signal, rows[:, j], packed.master[signal], f"Ecos on {e.name}",
                              accumulated_clock_tolerance(e))


def test_ecos_applies_no_values_without_the_set_name(packed, ecospy, start_values):
    """Why every set carries the experiment's name: Ecos applies the sets of the name it
    is given and nothing else; initialized without a name, every instance keeps its
    start values. Where a bound value differs from its start value, the experiment
    would silently be another one (E1 and cold_start now bind only start values, so
    they have nothing to show here)."""
    e = packed.experiment
    if all(v == start_values[e.sources[c]][n] for c, n, v in bound_values(e)):
        pytest.skip(f"{e.name} binds only values equal to the FMUs' start values: nothing to tell apart")
    sim = ecospy.EcosSimulation(ssp_path=str(packed.ssp), step_size=e.step_size)
    try:
        sim.init()
        read = {(c, n): ecos_read(sim, c, n, v) for c, n, v in bound_values(e)}
        sim.terminate()
    finally:
        sim.free()
    for (component, name), value in read.items():
        assert value == start_values[e.sources[component]][name], f"{component}.{name}"


def test_ecos_command_line_runs_the_packed_experiment(packed, ecos_exe):
    """The command a user types: `ecos simulate --path E1.ssp --stepSize 0.001
    --stopTime 3 --parameterSet E1`. Ecos writes <name>.csv into the working directory
    with six decimals, so the pressure is compared with cosim to half a unit of the
    sixth decimal, plus what the Python API's run is allowed."""
    e = packed.experiment
    workdir = packed.directory / "ecos-cli"
    workdir.mkdir()
    run = subprocess.run([ecos_exe, "simulate", "--path", str(packed.ssp), "--stepSize", repr(e.step_size),
                          "--stopTime", repr(e.stop_time), "--parameterSet", e.name, "--logLevel", "warn"],
                         cwd=workdir, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, f"ecos exited {run.returncode}:\n{run.stdout}{run.stderr}"
    with open(workdir / f"{e.name}.csv") as f:
        header = [h.strip() for h in f.readline().split(",")]
        values = np.loadtxt(f, delimiter=",")
    column = {name: values[:, j] for j, name in enumerate(header)}
    np.testing.assert_allclose(column["time"], packed.master["time"], rtol=0, atol=1e-9)
    got, want = column["plant::pressure[REAL]"], packed.master["plant.pressure"]
    k = int(np.argmax(np.abs(got - want)))
    assert abs(got[k] - want[k]) <= 5e-7 + accumulated_clock_tolerance(e) * np.abs(want).max(), \
        f"plant.pressure: the ecos CSV has {got[k]} at t = {column['time'][k]}, cosim {want[k]}"


# --- libcosim ---------------------------------------------------------------------------


def test_libcosim_runs_the_packed_experiment_like_cosim(packed):
    """CosimExecution.from_ssp_file on the archive: libcosim applies each component's
    parameter set and takes the step from the osp annotation; nothing is set by hand.
    Every bound value is read back from the instances after the run, then every signal
    is compared with cosim at t_1 .. t_N (libcosimpy 0.0.6 drops the last sample of a
    read that starts at step 0, see test_plant_libcosim)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    e = packed.experiment
    step_ns = round(e.step_size * 1e9)
    n = e.steps_to_stop
    execution = CosimExecution.from_ssp_file(str(packed.ssp))
    index = {name: execution.slave_index_from_instance_name(name) for name in e.sources}
    vr = {name: {v.name.decode(): v.reference for v in execution.slave_variables(i)} for name, i in index.items()}
    series = CosimObserver.create_time_series(buffer_size=n + 1)
    last = CosimObserver.create_last_value()
    assert execution.add_observer(observer=series) and execution.add_observer(observer=last)
    for signal in SIGNALS:
        component, name = signal.split(".")
        assert series.start_time_series(index[component], vr[component][name], CosimVariableType.REAL)
    assert execution.simulate_until(target_time=n * step_ns), execution.status()

    for component, name, value in bound_values(e):
        i, refs = index[component], [vr[component][name]]
        if isinstance(value, bool):
            got = last.last_boolean_values(i, refs)
        elif isinstance(value, int):
            got = last.last_integer_values(i, refs)
        else:
            got = last.last_real_values(i, refs)
        assert got == [value], f"libcosim holds {component}.{name} = {got}, the experiment binds {value}"
    for signal in SIGNALS:
        component, name = signal.split(".")
        times, steps, values = series.time_series_real_samples(index[component], vr[component][name], from_step=1,
                                                               sample_count=n)
        assert list(steps) == list(range(1, n + 1))
        assert_matches_master(signal, values, packed.master[signal][1:], f"libcosim on {e.name}")


# --- fmpy -------------------------------------------------------------------------------


def test_fmpy_runs_the_packed_experiment_with_simulate_experiment(packed):
    """helpers.simulate_experiment(ssp): fmpy.ssp with the bindings, stop time and step
    read from the archive. fmpy feeds 0.0 to every input on the first step, the measured
    pump speed included, so a controller with the pump speed fed back starts as from a
    stopped pump (like cold_start) and differs from cosim's bumpless start by several
    bar in the first tens of milliseconds; asserted within 1 bar from 0.3 s on, when
    the loop has forgotten its start. In stroke mode the zero start (pressure and
    position read as 0 for one sample) must not look like contact or a jump that
    changes the stroke: every cycle_phase equals cosim's (observed on the stroke
    experiments: at most 0.13 bar in the first 50 ms, under 0.03 bar from 0.3 s on).
    The same archive under plain simulate_ssp runs the FMUs' defaults, which differ
    from the bindings by more than 0.5 bar somewhere (the suite's E1-like scenarios
    differ from the defaults in a few values only)."""
    from fmpy.ssp.simulation import simulate_ssp

    e = packed.experiment
    result = simulate_experiment(packed.ssp)
    # fmpy loops while t < stop on an accumulated clock and stamps a row with the start
    # time of the step whose results it holds: row k is cosim's sample k + 1.
    t = 0.0
    for _ in range(e.steps_to_stop):
        t += e.step_size
    assert len(result) == e.steps_to_stop + (1 if t < e.stop_time else 0)
    times = packed.master["time"][1:]
    if "controller.cycle_phase" in result.dtype.names:
        got_phase = result["controller.cycle_phase"][: e.steps_to_stop]
        want_phase = packed.master["controller.cycle_phase"][1:]
        differ = np.nonzero(got_phase != want_phase)[0]
        assert len(differ) == 0, (f"cycle_phase: fmpy has {got_phase[differ[0]]} at t = {times[differ[0]]:.3f} s, "
                                  f"cosim {want_phase[differ[0]]:g} ({len(differ)} samples differ)")
    want = packed.master["plant.pressure"][1:]
    got = result["plant.pressure"][: e.steps_to_stop]
    settled = times >= 0.3
    d = np.abs(got - want)[settled].max()
    assert d < 1.0, f"plant.pressure: fmpy with the bindings differs from cosim by {d:.3f} bar from 0.3 s on"

    defaults = simulate_ssp(str(packed.ssp), stop_time=e.stop_time, step_size=e.step_size)
    d = np.abs(defaults["plant.pressure"][: e.steps_to_stop] - want).max()
    assert d > 0.5, f"fmpy without the bindings is within {d:.3f} bar of the experiment"
