"""The packaged plant FMU under libcosim (Open Simulation Platform's C++ master,
through libcosimpy), compared with fmpy's run of the same scenario.

Both masters call the same fmi2DoStep sequence at 1 ms, so the trajectories must
agree to rounding. The one difference is time: libcosim counts integer nanoseconds
and hands the FMU t = k * 1e6 ns converted to seconds, fmpy hands it k * 1e-3 s;
the two doubles can differ in the last bit, which moves the FMU's last RK4 sub-step
by ~1e-19 s. Observed differences are ~1e-14 relative; the tolerance is 1e-12.

libcosim sets inputs through an override manipulator. An override set before a
`simulate_until` call is applied when the next step commences, i.e. before the
fmi2DoStep that starts at the current time, and never during initialization (that is
what `real_initial_value` is for). fmpy applies its input signal at the start of each
step too, and in initialization mode; the scenarios below line the two up.

libcosim (libcosimpy 0.0.6) ignores FMI 2.0 Enumeration variables, which is why the
FMUs declare `slide_profile` and `strategy` as ranged Integers; these runs use the
default constant 20 mm/s profile.
"""

import numpy as np
import pytest
from fmpy import simulate_fmu
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from helpers import signals

STEP_NS = 1_000_000  # 1 ms
STOP_NS = 300_000_000  # 0.3 s
N_STEPS = STOP_NS // STEP_NS
OBSERVED = ["pressure", "pump_speed", "position", "motor_torque"]
RTOL = 1e-12

# Only errors are shown: libcosim is chatty at its default level.
log_output_level(CosimLogLevel.ERROR)


class Run:
    """One libcosim execution at 1 ms with an override manipulator and two observers
    (last value, and time series of OBSERVED) on every plant instance added."""

    def __init__(self, fmu, instances):
        self.execution = CosimExecution.from_step_size(step_size=STEP_NS)
        self.index = {}
        for name in instances:
            i = self.execution.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name=name))
            assert i >= 0, f"libcosim could not load {fmu}"
            self.index[name] = i
        first = next(iter(self.index.values()))
        self.vr = {v.name.decode(): v.reference for v in self.execution.slave_variables(first)}
        self.override = CosimManipulator.create_override()
        assert self.execution.add_manipulator(manipulator=self.override)
        self.last = CosimObserver.create_last_value()
        assert self.execution.add_observer(observer=self.last)
        self.series = CosimObserver.create_time_series()
        assert self.execution.add_observer(observer=self.series)
        for i in self.index.values():
            for name in OBSERVED:
                assert self.series.start_time_series(i, self.vr[name], CosimVariableType.REAL)

    def set_command(self, instance, rpm):
        """Override pump_speed_cmd from the next step on."""
        assert self.override.slave_real_values(self.index[instance], [self.vr["pump_speed_cmd"]], [rpm])

    def simulate_until(self, t_ns):
        assert self.execution.simulate_until(target_time=t_ns), self.execution.status()
        assert self.execution.status().current_time == t_ns

    def samples(self, instance, name):
        """Values after steps 1 .. N_STEPS, i.e. at t = 1 ms .. 0.3 s.

        Steps are read from 1 on: libcosimpy 0.0.6 trims its sample arrays by counting
        zero step numbers, so a read from step 0 silently drops the last sample.
        """
        times, steps, values = self.series.time_series_real_samples(
            self.index[instance], self.vr[name], from_step=1, sample_count=N_STEPS
        )
        assert list(steps) == list(range(1, N_STEPS + 1)), f"{name}: steps {steps[:3]} .. {steps[-3:]}"
        assert list(times) == [k * STEP_NS for k in range(1, N_STEPS + 1)]
        return np.array(values)

    def last_value(self, instance, name):
        return self.last.last_real_values(self.index[instance], [self.vr[name]])[0]


def fmpy_run(fmu, input):
    """fmpy's run of the same scenario, 0.3 s at a 1 ms output interval."""
    r = simulate_fmu(fmu, stop_time=STOP_NS * 1e-9, output_interval=STEP_NS * 1e-9, input=input, output=OBSERVED)
    assert len(r) == N_STEPS + 1
    return r


def assert_same(name, libcosim, fmpy_values):
    """Compare libcosim's samples at 1 .. 300 ms with fmpy's rows 1 .. 300."""
    want = fmpy_values[1:]
    scale = np.abs(want).max()
    worst = np.abs(libcosim - want)
    k = int(np.argmax(worst))
    assert worst[k] <= RTOL * scale, (
        f"{name}: libcosim and fmpy differ by {worst[k]:.3e} at t = {(k + 1) * 1e-3:.3f} s "
        f"({float(libcosim[k])!r} vs {float(want[k])!r}; tolerance {RTOL * scale:.3e})"
    )


@pytest.fixture(scope="module")
def fmpy_pump_stopped(plant_fmu):
    """fmpy: defaults, pump_speed_cmd = 0 for 0.3 s (the pump stops, the pressure builds)."""
    return fmpy_run(plant_fmu, signals([(0.0, 0.0), (1.0, 0.0)], ["pump_speed_cmd"]))


@pytest.fixture(scope="module")
def fmpy_pump_held(plant_fmu):
    """fmpy: defaults, pump_speed_cmd = 650 rpm for 0.3 s (pressure held near 10 bar)."""
    return fmpy_run(plant_fmu, signals([(0.0, 650.0), (1.0, 650.0)], ["pump_speed_cmd"]))


def test_libcosim_matches_fmpy_with_pump_stopped(plant_fmu, fmpy_pump_stopped):
    """Constant pump command 0 for 0.3 s at 1 ms, set in libcosim by a real override
    (equal to the start value, so initialization is identical in both masters).
    Expected: fmpy's trajectory at every one of the 300 points, to 1e-12 relative
    (module docstring); the end pressure is ~168 bar (10 bar + 0.2 s of the ~560
    bar/s stopped-pump build, see test_plant_fmpy), so the run is not trivial."""
    run = Run(plant_fmu, ["plant"])
    run.set_command("plant", 0.0)
    run.simulate_until(STOP_NS)
    for name in OBSERVED:
        assert_same(name, run.samples("plant", name), fmpy_pump_stopped[name])
    p_end = run.last_value("plant", "pressure")
    assert p_end == pytest.approx(fmpy_pump_stopped["pressure"][-1], rel=RTOL)
    assert 150.0 < p_end < 185.0
    assert run.last_value("plant", "pump_speed_cmd") == 0.0


def test_libcosim_override_takes_effect_at_the_next_step(plant_fmu):
    """pump_speed_cmd = 650 rpm (initial value, and override) until 0.1 s, then an
    override to 0 set between two simulate_until calls. libcosim applies it to the
    step that starts at 0.1 s, as fmpy applies a signal that steps at 0.1 s: the two
    trajectories must agree to 1e-12 relative at every point. Were the override a step
    late, the pressure would differ by ~0.5 bar (one millisecond of the build) from
    0.101 s on."""
    run = Run(plant_fmu, ["plant"])
    assert run.execution.real_initial_value(run.index["plant"], run.vr["pump_speed_cmd"], 650.0)
    run.set_command("plant", 650.0)
    run.simulate_until(100_000_000)
    run.set_command("plant", 0.0)
    run.simulate_until(STOP_NS)
    step = signals([(0.0, 650.0), (0.1, 650.0), (0.1, 0.0), (1.0, 0.0)], ["pump_speed_cmd"])
    expected = fmpy_run(plant_fmu, step)
    for name in OBSERVED:
        assert_same(name, run.samples("plant", name), expected[name])
    assert 100.0 < run.last_value("plant", "pressure") < 140.0  # 0.2 s of build, 0.1 s later start


def test_libcosim_parallel_instances_stay_independent(plant_fmu, fmpy_pump_stopped, fmpy_pump_held):
    """Two plant instances in one execution (libcosim steps slaves in parallel
    threads), one with the pump stopped and one held at 650 rpm. Each must match its
    own single-instance fmpy run to 1e-12 relative: any state shared between
    instances would mix the ~168 bar and ~10 bar trajectories."""
    run = Run(plant_fmu, ["stopped", "held"])
    assert run.execution.real_initial_value(run.index["held"], run.vr["pump_speed_cmd"], 650.0)
    run.set_command("stopped", 0.0)
    run.set_command("held", 650.0)
    run.simulate_until(STOP_NS)
    for name in OBSERVED:
        assert_same(f"stopped/{name}", run.samples("stopped", name), fmpy_pump_stopped[name])
        assert_same(f"held/{name}", run.samples("held", name), fmpy_pump_held[name])
    assert abs(run.last_value("held", "pressure") - 10.0) < 0.3
