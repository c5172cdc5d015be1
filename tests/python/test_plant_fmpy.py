"""The packaged plant FMU under fmpy: validation, standalone physics checks against
hand calculations from SPEC section 2, a hand-written FMU2Slave master, and the
FMU's refusal of illegal calls.

Every simulation passes ``output_interval`` explicitly: fmpy would otherwise enlarge
the communication step to keep at most 1000 output points.
"""

import contextlib
import subprocess
import sys
from ctypes import byref

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Error,
)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

from helpers import (
    BAR,
    PLANT,
    REPO,
    PLANT_OUTPUTS,
    RPM,
    SIGMA_P,
    SIGMA_X,
    equilibrium_pump_speed_rpm,
    ideal_build_time,
    piston_position,
    relief_steady_pressure_bar,
    ripple_factor,
    signals,
    steady_electrical_power,
    steady_motor_torque,
)

H = 1e-3  # communication step of every run here, s


def held_input(rpm):
    """pump_speed_cmd held at ``rpm`` for the whole run."""
    return signals([(0.0, rpm), (10.0, rpm)], ["pump_speed_cmd"])


def pump_stop_input(t_step=0.1, rpm=650.0, slide=0.02):
    """Both inputs for the external profile: slide at ``slide`` m/s, pump ``rpm`` then 0 from ``t_step``."""
    return signals(
        [(0.0, rpm, slide), (t_step, rpm, slide), (t_step, 0.0, slide), (10.0, 0.0, slide)],
        ["pump_speed_cmd", "slide_velocity"],
    )


def simulate(fmu, stop_time, input, start_values=None, output=PLANT_OUTPUTS):
    """simulate_fmu at a 1 ms output interval (= communication step)."""
    return simulate_fmu(
        fmu,
        stop_time=stop_time,
        output_interval=H,
        input=input,
        start_values=start_values or {},
        output=output,
    )


def crossing_time(t, y, level):
    """First time ``y`` reaches ``level``, linearly interpolated between samples."""
    i = int(np.argmax(y >= level))
    assert y[i] >= level, f"never reached {level}: max {y.max()}"
    return t[i - 1] + (level - y[i - 1]) / (y[i] - y[i - 1]) * (t[i] - t[i - 1])


@pytest.fixture(scope="module")
def held_run(plant_fmu):
    """Standalone run with every default (constant 20 mm/s profile, ripple and noise on),
    pump_speed_cmd held at 650 rpm for 0.5 s."""
    return simulate(plant_fmu, 0.5, held_input(650.0))


# --- Validation ------------------------------------------------------------------------


def test_validate_fmu_reports_no_problems(plant_fmu):
    """fmpy.validation.validate_fmu checks the XML against the schema, variable names,
    the ModelStructure, start values, causality/variability pairs and units; the
    expected result is an empty problem list."""
    assert validate_fmu(plant_fmu) == []


def test_fmpy_validate_command_exits_zero(plant_fmu):
    """`fmpy validate X.fmu` (run as `python -m fmpy validate`, the console script's
    entry point fmpy.cli:main) exits with the number of problems found: 0 expected."""
    run = subprocess.run([sys.executable, "-m", "fmpy", "validate", plant_fmu], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "No problems found" in run.stdout


def test_packaged_model_description_is_the_committed_one(plant_fmu):
    """The modelDescription.xml inside the archive must equal the committed
    modelDescription/DieCushionPlant.xml byte for byte (both are generated from the
    one variable table; a difference means one of them is stale)."""
    import zipfile

    committed = REPO / "modelDescription" / f"{PLANT}.xml"
    assert committed.is_file(), f"{committed} is missing: run `cargo xtask codegen`"
    with zipfile.ZipFile(plant_fmu) as z:
        packaged = z.read("modelDescription.xml")
    assert packaged == committed.read_bytes(), f"{committed} differs from the modelDescription.xml in {plant_fmu}"


def test_interface_names_units_and_causalities(plant_md):
    """The interface tables of SPEC sections 2 and 6 are the contract: names,
    causalities and units as listed there, and section 6's new parameters with their
    units, types and defaults (a stroke run that found the wrong default damping or
    slide input would silently be another experiment)."""
    expected = {
        "pump_speed_cmd": ("input", "rpm"),
        "slide_velocity": ("input", "m/s"),
        "press_position": ("input", "m"),  # SPEC section 6, read when slide_input = 1
        "pressure": ("output", "bar"),
        "pressure_sensor": ("output", "bar"),
        "position": ("output", "m"),
        "position_sensor": ("output", "m"),
        "velocity": ("output", "m/s"),
        "cushion_force": ("output", "N"),
        "pump_speed": ("output", "rpm"),
        "motor_torque": ("output", "N.m"),
        "motor_current": ("output", "A"),
        "pump_flow": ("output", "L/min"),
        "electrical_power": ("output", "W"),
        "contact_force": ("output", "N"),
        "slide_position": ("output", "m"),  # SPEC section 6 from here on
        "mechanical_work": ("output", "J"),
        "electrical_energy": ("output", "J"),
    }
    found = {v.name: (v.causality, v.unit) for v in plant_md.modelVariables if v.name in expected}
    assert found == expected
    inputs = sorted(v.name for v in plant_md.modelVariables if v.causality == "input")
    assert inputs == ["press_position", "pump_speed_cmd", "slide_velocity"]
    params = {v.name: v for v in plant_md.modelVariables if v.causality == "parameter"}
    for name in ["slide_profile", "slide_speed", "slide_amplitude", "slide_frequency", "ripple", "sensor_noise",
                 "noise_seed", "initial_pressure", "initial_position", "solver_step"]:
        assert name in params, f"parameter {name} missing"
    # SPEC section 6's parameters: (type, unit, start). The units are the
    # modelDescription's spelling of SPEC's (N.s/m for N·s/m).
    stroke_parameters = {
        "initial_gap": ("Real", "m", 0.0),
        "contact_damping": ("Real", "N.s/m", 5e4),
        "slide_input": ("Integer", None, 0),
        "crank_radius": ("Real", "m", None),
        "crank_speed": ("Real", "rpm", None),
        "crank_start_angle": ("Real", "deg", None),
        "servo_strokes_per_minute": ("Real", "1/min", None),
        "servo_top_position": ("Real", "m", None),
        "servo_approach_speed": ("Real", "m/s", None),
        "servo_acceleration": ("Real", "m/s2", None),
        "servo_draw_start": ("Real", "m", None),
        "servo_draw_speed": ("Real", "m/s", None),
        "servo_bdc_position": ("Real", "m", None),
        "servo_dwell_time": ("Real", "s", None),
        "servo_return_speed": ("Real", "m/s", None),
    }
    for name, (kind, unit, start) in stroke_parameters.items():
        assert name in params, f"SPEC section 6 parameter {name} missing"
        v = params[name]
        assert (v.type, v.unit) == (kind, unit), f"{name} is {v.type} in {v.unit}, expected {kind} in {unit}"
        if start is not None:
            assert float(v.start) == start, f"{name} starts at {v.start}, SPEC says {start}"
    # slide_input: 0 = velocity (the default), 1 = position_and_velocity, nothing else.
    assert (params["slide_input"].min, params["slide_input"].max) == ("0", "1")
    # A ranged Integer rather than an Enumeration: libcosim ignores Enumeration variables.
    profile = params["slide_profile"]
    assert (profile.type, profile.min, profile.max) == ("Integer", "1", "6")
    assert "1 = external, 2 = constant, 3 = sine, 4 = crank, 5 = servo, 6 = servo_stroke" in profile.description
    assert int(params["slide_profile"].start) == 2, "default profile must be constant (2)"
    assert float(params["slide_speed"].start) == 0.02
    assert float(params["initial_pressure"].start) == 10.0
    outputs = [u.variable.name for u in plant_md.outputs]
    assert sorted(outputs) == sorted(PLANT_OUTPUTS)
    # dependencies="" on every output: no direct feedthrough, so no algebraic loop.
    assert all(u.dependencies == [] for u in plant_md.outputs)


def test_physical_parameters_default_to_spec_table(plant_md):
    """SPEC section 2: every physical parameter is an FMU parameter whose start value
    is the table's, in the interface unit (bar, cm3, Hz for the loop bandwidths)."""
    table = {
        "piston_area": (3.436e-3, "m2"),
        "stroke": (0.20, "m"),
        "dead_volume": (1.0e-4, "m3"),
        "bulk_modulus": (0.8e9, "Pa"),
        "charge_pressure": (5.0, "bar"),
        "relief_pressure": (250.0, "bar"),
        "relief_gain": (2e-10, None),
        "check_valve_gain": (2e-10, None),
        "piston_count": (9, None),
        "pump_displacement": (6.3, "cm3"),
        "leakage_coefficient": (5e-13, None),
        "pole_pairs": (4, None),
        "flux_linkage": (0.25, "Wb"),
        "stator_resistance": (0.6, None),
        "q_inductance": (8e-3, "H"),
        "inertia": (4e-3, None),
        "shaft_damping": (2e-3, None),
        "current_limit": (42.0, "A"),
        "voltage_limit": (311.0, "V"),
        "speed_loop_bandwidth": (120.0, "Hz"),
        "speed_loop_damping": (0.7, None),
        "current_loop_bandwidth": (1000.0, "Hz"),
        "moving_mass": (300.0, "kg"),
        "gravity": (9.81, None),
        "contact_stiffness": (5e7, None),
        "viscous_damping": (3000.0, None),
        "end_stop_stiffness": (1e9, None),
        "end_stop_damping": (1e5, None),
        "coulomb_friction": (1200.0, "N"),
        "static_friction": (1500.0, "N"),
        "stribeck_velocity": (0.008, "m/s"),
        "stribeck_exponent": (2.0, None),
        "friction_smoothing_velocity": (1e-3, "m/s"),
        "pressure_noise": (0.3, "bar"),
        "position_noise": (5e-6, "m"),
    }
    params = {v.name: v for v in plant_md.modelVariables if v.causality == "parameter"}
    for name, (value, unit) in table.items():
        assert name in params, f"no parameter {name}"
        v = params[name]
        assert float(v.start) == pytest.approx(value, rel=1e-12), f"{name} starts at {v.start}, SPEC says {value}"
        if unit is not None:
            assert v.unit == unit, f"{name} in {v.unit}, expected {unit}"


# --- Standalone physics ----------------------------------------------------------------


def test_initial_outputs_are_the_spec_equilibrium(held_run):
    """At t = 0 the plant is in SPEC's equilibrium, all by hand from the table:
    p_L = 10 bar, x_p = 0, v_p = 20 mm/s, F = A_p p_L = 3436 N,
    pump speed 60 (A_p v - C_t p_L) / D_p = 649.714 rpm, mean pump flow A_p v - C_t p_L
    = 4.0932 L/min times the ripple factor at shaft angle 0, r(0) = 0.98982 (ripple is
    on by default), and the motor torque that balances the shaft:
    D omega - (D_p / 2 pi) p_L = 0.13607 - 1.00268 = -0.86662 N m."""
    r = held_run[0]
    n0 = equilibrium_pump_speed_rpm()
    assert r["pressure"] == pytest.approx(10.0, abs=1e-9)
    assert r["position"] == pytest.approx(0.0, abs=1e-12)
    assert r["velocity"] == pytest.approx(0.02, rel=1e-9)
    assert r["cushion_force"] == pytest.approx(3436.0, rel=1e-9)
    assert n0 == pytest.approx(649.714, abs=1e-3)
    assert r["pump_speed"] == pytest.approx(n0, rel=1e-9)
    assert ripple_factor(0.0) == pytest.approx(0.98982, abs=1e-5)
    assert r["pump_flow"] == pytest.approx(n0 * 6.3e-3 * ripple_factor(0.0), rel=1e-9)  # rpm * 6.3 cm3 = L/min
    assert r["motor_torque"] == pytest.approx(steady_motor_torque(10 * BAR, n0 * RPM), rel=1e-9)
    assert r["motor_current"] == pytest.approx(r["motor_torque"] / 1.5, rel=1e-9)


def test_holding_650_rpm_keeps_10_bar(held_run):
    """Defaults (constant 20 mm/s, ripple on), pump held at 650 rpm for 0.5 s.
    The command is 0.29 rpm above the equilibrium 649.71 rpm, i.e. 3.0e-8 m^3/s more
    flow out, so p_L drifts down at beta_e / V_1 * 3.0e-8 = 0.31 bar/s: <= 0.16 bar in
    0.5 s. The 9-piston ripple (1.5 % peak-to-peak flow at 195 Hz) adds a few
    hundredths of a bar. Tolerance: |p - 10| < 0.3 bar at every sample, and the
    speed loop holds 650 rpm within 0.5 rpm after 20 ms (it settles in ~10 ms)."""
    t, p, n = held_run["time"], held_run["pressure"], held_run["pump_speed"]
    assert len(t) == 501
    assert np.abs(p - 10.0).max() < 0.3, f"pressure left 10 +- 0.3 bar: {p.min():.3f} .. {p.max():.3f}"
    assert 9.84 < p[-1] < 10.0, f"drift after 0.5 s: {p[-1]:.3f} bar"
    settled = t >= 0.02
    assert np.abs(n[settled] - 650.0).max() < 0.5, f"pump speed {n[settled].min():.3f} .. {n[settled].max():.3f} rpm"
    v = held_run["velocity"]
    assert np.abs(v - 0.02).max() < 1e-4, "the cushion must follow the 20 mm/s slide"
    assert held_run["position"][-1] == pytest.approx(0.010, rel=1e-3), "0.5 s at 20 mm/s = 10 mm"


def test_pump_stop_builds_100_bar_in_spec_time(plant_fmu):
    """External profile (slide_profile = 1), slide_velocity 20 mm/s and pump_speed_cmd
    650 -> 0 rpm at t = 0.1 s, both as input signals. Expected: pressure rises
    monotonically after the step; it reaches 100 bar after the time of
    helpers.ideal_build_time (pump stopped at once, contact compliance and leakage
    included: 0.1657 s) plus the ~3 ms the drive needs to stop the pump. Tolerance:
    -2 ms .. +8 ms around the ideal time, and SPEC's "~0.17 s" within 10 ms."""
    r = simulate(plant_fmu, 0.4, pump_stop_input(), start_values={"slide_profile": 1})
    t, p = r["time"], r["pressure"]
    # The result has the requested grid: 0, 1 ms, ..., 0.4 s.
    assert len(t) == 401
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.4, abs=1e-12)
    np.testing.assert_allclose(np.diff(t), H, rtol=0, atol=1e-12)
    # Before the step the pump holds ~10 bar.
    before = t <= 0.1 + 1e-12
    assert np.abs(p[before] - 10.0).max() < 0.3
    # After it, the pressure rises at every sample.
    after = t >= 0.1 - 1e-12
    rises = np.diff(p[after])
    assert rises.min() > 0, f"pressure fell by {-rises.min():.4f} bar at t = {t[after][1:][np.argmin(rises)]:.3f} s"
    build = crossing_time(t, p, 100.0) - 0.1
    ideal = ideal_build_time()
    assert ideal == pytest.approx(0.1657, abs=5e-4)
    assert ideal - 0.002 < build < ideal + 0.008, f"10 -> 100 bar took {build:.4f} s, ideal {ideal:.4f} s"
    assert abs(build - 0.17) < 0.01
    # The pump actually stopped (within 5 rpm of rest) 30 ms after the command.
    late = t >= 0.13
    assert np.abs(r["pump_speed"][late]).max() < 5.0


def test_external_profile_follows_slide_velocity(plant_fmu):
    """External profile with slide_velocity = 25 mm/s (not the 20 mm/s of the built-in
    profile, so a plant that ignored the input would fail; and above the ~16 mm/s
    below which the Stribeck friction makes the steady slide unstable): the initial
    equilibrium takes the input set in initialization mode, so the pump starts at
    60 (A_p * 0.025 - C_t * 10 bar) / D_p = 813.33 rpm; holding that command keeps
    10 bar (+-0.3 bar) and the piston moves 0.3 s * 25 mm/s = 7.5 mm (+-20 um)."""
    n_eq = equilibrium_pump_speed_rpm(v=0.025)
    assert n_eq == pytest.approx(813.33, abs=0.01)
    inputs = signals([(0.0, n_eq, 0.025), (1.0, n_eq, 0.025)], ["pump_speed_cmd", "slide_velocity"])
    r = simulate(plant_fmu, 0.3, inputs, start_values={"slide_profile": 1})
    assert r["pump_speed"][0] == pytest.approx(n_eq, rel=1e-9)
    assert r["velocity"][0] == pytest.approx(0.025, rel=1e-9)
    assert np.abs(r["pressure"] - 10.0).max() < 0.3
    assert r["position"][-1] == pytest.approx(0.0075, abs=2e-5)


def test_sine_profile_moves_the_slide_at_slide_frequency_hz(plant_fmu):
    """Built-in sine profile (slide_profile = 3), slide_amplitude 30 mm/s,
    slide_frequency 0.2 Hz, pump stopped: the slide travels
    x_s(t) = A / (2 pi f) (1 - cos(2 pi f t)), 16.50 mm at 1 s (a frequency read as
    0.2 rad/s would give 2.99 mm). The piston lags it by the contact compression
    A_p (p_L - 10 bar) / K (helpers.piston_position). What else loads the spring sets
    the tolerance: friction up to F_j = 1.5 kN, and the inertia of the piston's
    stick-slip oscillation on the contact spring (below ~16 mm/s the Stribeck slope,
    down to -32 kN s/m, outweighs B_p = 3 kN s/m; 300 kg at ~65 Hz and +-10 mm/s is
    ~3 kN), together ~4.5 kN or 90 um of spring: tolerance 150 um."""
    r = simulate(plant_fmu, 1.0, held_input(0.0), start_values={"slide_profile": 3, "slide_amplitude": 0.03,
                                                               "slide_frequency": 0.2})
    t, p, x = r["time"], r["pressure"], r["position"]
    w = 2 * np.pi * 0.2
    x_slide = 0.03 / w * (1 - np.cos(w * t))
    assert x_slide[-1] == pytest.approx(0.01650, abs=1e-5)
    expected = x_slide + piston_position(0.0, p, v=0.0)  # x_s - A_p (p_L - p_L(0)) / K
    worst = np.abs(x - expected).max()
    assert worst < 1.5e-4, f"piston off the sine slide by {worst * 1e6:.1f} um"
    assert r["velocity"][0] == pytest.approx(0.0, abs=1e-9)


def test_relief_valve_caps_pressure(plant_fmu):
    """Defaults (20 mm/s), pump_speed_cmd = 0 for 2 s: the pressure rises to the relief.
    The relief acts on p_1 = p_L + p_c; at steady state it passes the displaced flow
    minus leakage: helpers.relief_steady_pressure_bar() = 247.82 bar of p_L. The
    valve's time constant V_1 / (beta_e K_r) ~ 4 ms is far shorter than the rise, so
    the overshoot is tiny. Tolerances: end value within 0.2 bar of 247.82 (a relief on
    p_L instead of p_1 would give 252.8), maximum within 1 bar above it and inside
    the brief's (240, 255) bar. The piston lags the slide by the contact spring's
    compression (helpers.piston_position), within 20 um."""
    r = simulate(plant_fmu, 2.0, held_input(0.0), output=["pressure", "position"])
    p = r["pressure"]
    expected = relief_steady_pressure_bar()
    assert expected == pytest.approx(247.82, abs=0.01)
    assert 240.0 < p.max() < 255.0
    assert p.max() - expected < 1.0, f"max {p.max():.3f} bar overshoots the steady {expected:.3f} bar"
    assert p[-1] == pytest.approx(expected, abs=0.2)
    # 2 s at 20 mm/s = 40 mm of slide travel, less the contact spring's extra
    # compression A_p (247.8 - 10) bar / K = 1.63 mm.
    assert r["position"][-1] == pytest.approx(piston_position(2.0, p[-1]), abs=2e-5)


def test_held_pressure_regenerates(plant_fmu, held_run):
    """Pump held at 650 rpm, pressure held near 10 bar: the pushed cushion drives the
    pump, so the motor brakes and regenerates. Steady state (ripple and noise off,
    after 0.1 s): K_t i_q = D omega - (D_p / 2 pi) p_L and
    P_el = 1.5 U_q i_q = tau omega + 1.5 R_s i_q^2, evaluated on the FMU's own p_L and
    omega at each sample (tolerances 1e-3 N m, 0.05 W: what is left of the drive's
    transient); at 10 bar and 650 rpm these are -0.8666 N m and -58.69 W (+-3 % for
    the 0.1 bar drift). With the defaults (ripple on) torque and power stay negative
    at every sample too."""
    r = simulate(plant_fmu, 0.5, held_input(650.0), start_values={"ripple": False, "sensor_noise": False})
    steady = r["time"] >= 0.1
    omega = r["pump_speed"][steady] * RPM
    tau = r["motor_torque"][steady]
    power = r["electrical_power"][steady]
    assert tau.max() < 0 and power.max() < 0
    np.testing.assert_allclose(tau, steady_motor_torque(r["pressure"][steady] * BAR, omega), rtol=0, atol=1e-3)
    np.testing.assert_allclose(power, steady_electrical_power(tau, omega), rtol=0, atol=0.05)
    assert tau.mean() == pytest.approx(steady_motor_torque(10 * BAR, 650 * RPM), rel=0.03)
    assert power.mean() == pytest.approx(-58.69, rel=0.03)
    assert held_run["motor_torque"].max() < 0
    assert held_run["electrical_power"].max() < 0


# --- Sensor noise ----------------------------------------------------------------------


def noise_run(fmu, seed, stop_time=0.5, output_interval=H):
    return simulate_fmu(
        fmu,
        stop_time=stop_time,
        output_interval=output_interval,
        input=held_input(650.0),
        start_values={"sensor_noise": True, "noise_seed": seed},
        output=["pressure", "pressure_sensor", "position", "position_sensor"],
    )


def test_sensor_noise_statistics_and_seed(plant_fmu):
    """sensor_noise on, 0.5 s at 1 ms: 501 samples of pressure_sensor - pressure and
    position_sensor - position. SPEC: sigma_p = 0.3 bar, sigma_x = 5 um. The sample
    standard deviation of n = 501 Gaussian draws has a standard error of
    sigma / sqrt(2 (n - 1)) = 3.2 %, the mean sigma / sqrt(n) = 4.5 % of sigma;
    tolerance 4 standard errors (13 % on the std, 0.18 sigma on the mean). The same
    seed must reproduce bit for bit; another seed must give other draws, and the
    noise must not feed back into the true pressure."""
    a, b, c = noise_run(plant_fmu, 1), noise_run(plant_fmu, 1), noise_run(plant_fmu, 2)
    for r in (a, c):
        dp = r["pressure_sensor"] - r["pressure"]
        dx = r["position_sensor"] - r["position"]
        assert len(dp) == 501
        assert abs(dp.std(ddof=1) - SIGMA_P) < 0.13 * SIGMA_P, f"pressure noise std {dp.std(ddof=1):.4f} bar"
        assert abs(dp.mean()) < 0.18 * SIGMA_P
        assert abs(dx.std(ddof=1) - SIGMA_X) < 0.13 * SIGMA_X, f"position noise std {dx.std(ddof=1):.3e} m"
        assert abs(dx.mean()) < 0.18 * SIGMA_X
    for name in ["pressure_sensor", "position_sensor"]:
        np.testing.assert_array_equal(a[name], b[name], err_msg=f"{name}: same seed, different noise")
    dpa, dpc = a["pressure_sensor"] - a["pressure"], c["pressure_sensor"] - c["pressure"]
    assert np.mean(dpa != dpc) > 0.99, "seeds 1 and 2 share draws"
    assert abs(np.corrcoef(dpa, dpc)[0, 1]) < 0.2, "seeds 1 and 2 give correlated noise"
    np.testing.assert_array_equal(a["pressure"], c["pressure"], err_msg="the noise seed changed the true pressure")


def test_sensor_noise_is_sampled_every_ms(plant_fmu):
    """SPEC: the sensor noise is sampled every 1 ms. At a 0.5 ms output interval the
    samples at k ms and k ms + 0.5 ms carry the same draw, and consecutive
    milliseconds carry different ones."""
    r = noise_run(plant_fmu, 3, stop_time=0.05, output_interval=H / 2)
    assert len(r) == 101
    d = r["pressure_sensor"] - r["pressure"]
    np.testing.assert_allclose(d[0:-1:2], d[1::2], rtol=0, atol=1e-9)
    assert np.all(np.diff(d[::2]) != 0)


# --- A hand-written FMU2Slave master ---------------------------------------------------


@contextlib.contextmanager
def slave(unzipdir, md, name="plant", logger=None, logging_on=False, fmi_call_logger=None):
    """An instantiated FMU2Slave whose FMU log messages go to ``logger(status, category, message)``
    (through fmpy's logger proxy, which formats the variadic message); freed on exit."""
    callbacks = None
    if logger is not None:
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: logger(inst, status, cat, msg))
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(callbacks))
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
        fmiCallLogger=fmi_call_logger,
    )
    fmu.instantiate(callbacks=callbacks, loggingOn=logging_on)
    try:
        yield fmu
    finally:
        fmu.freeInstance()


def test_hand_written_loop_matches_simulate_fmu(plant_fmu, plant_unzipped, plant_md, plant_vr):
    """A master written against fmpy.fmi2.FMU2Slave, with the same call sequence and
    communication points as simulate_fmu (setupExperiment with the stop time, start
    values before initialization, inputs in initialization mode, then for each step
    t_k = k h: set inputs, doStep(t_k, t_{k+1} - t_k), getReal by the value references
    of the model description). Same FMU code, same doubles in, so the trajectories
    must agree to rounding: 1e-12 relative to each signal's range."""
    stop = 0.3
    expected = simulate(plant_fmu, stop, pump_stop_input(), start_values={"slide_profile": 1})

    vr = plant_vr
    out_vrs = [vr[n] for n in PLANT_OUTPUTS]
    rows = []
    with slave(plant_unzipped, plant_md) as fmu:
        fmu.setupExperiment(startTime=0.0, stopTime=stop)
        fmu.setInteger([vr["slide_profile"]], [1])
        fmu.enterInitializationMode()
        fmu.setReal([vr["pump_speed_cmd"], vr["slide_velocity"]], [650.0, 0.02])
        fmu.exitInitializationMode()
        rows.append([0.0] + fmu.getReal(out_vrs))
        t, k = 0.0, 0
        while t < stop - H / 2:
            cmd = 650.0 if t < 0.1 - 1e-9 else 0.0
            fmu.setReal([vr["pump_speed_cmd"], vr["slide_velocity"]], [cmd, 0.02])
            t_next = (k + 1) * H
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=t_next - t)
            t, k = t_next, k + 1
            rows.append([t] + fmu.getReal(out_vrs))
        fmu.terminate()
    rows = np.array(rows)

    assert rows.shape == (len(expected), 1 + len(PLANT_OUTPUTS))
    np.testing.assert_allclose(rows[:, 0], expected["time"], rtol=0, atol=1e-12)
    for j, name in enumerate(PLANT_OUTPUTS, start=1):
        want = expected[name]
        scale = max(np.abs(want).max(), 1e-300)
        worst = np.abs(rows[:, j] - want).max()
        assert worst <= 1e-12 * scale, f"{name}: largest difference {worst:.3e} (scale {scale:.3e})"


def test_outputs_have_no_direct_feedthrough(plant_unzipped, plant_md, plant_vr):
    """dependencies="" promises that no output depends on an input within a step: in
    step mode, setting both inputs must leave every output unchanged until the next
    doStep, which then moves them (pump stopped: pressure rises)."""
    vr = plant_vr
    out_vrs = [vr[n] for n in PLANT_OUTPUTS]
    with slave(plant_unzipped, plant_md) as fmu:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["pump_speed_cmd"]], [650.0])
        fmu.exitInitializationMode()
        fmu.doStep(0.0, H)
        before = fmu.getReal(out_vrs)
        fmu.setReal([vr["pump_speed_cmd"], vr["slide_velocity"]], [0.0, 0.5])
        assert fmu.getReal(out_vrs) == before
        fmu.doStep(H, H)
        after = dict(zip(PLANT_OUTPUTS, fmu.getReal(out_vrs)))
        assert after["pressure"] > before[0]
        fmu.terminate()


# --- Refused calls and the logger ------------------------------------------------------


class LogSink:
    """Collects the FMU's log messages as (instance name, status, category, message) strings."""

    def __init__(self):
        self.messages = []

    def __call__(self, instance, status, category, message):
        self.messages.append((instance.decode(), status, category.decode(), message.decode()))

    def errors(self):
        return [m for m in self.messages if m[1] == fmi2Error]


def initialized(fmu, stop_time=None):
    fmu.setupExperiment(startTime=0.0, stopTime=stop_time)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()


def test_unknown_value_reference_is_refused_and_logged(plant_unzipped, plant_md, plant_vr):
    """fmi2SetReal / fmi2GetReal with a value reference the FMU does not have must
    return fmi2Error (fmpy raises FMICallException with status 3) and log an error,
    under the instance name given, that names the wrong reference. The name contains
    '%' on purpose: the FMU must copy it, not format it."""
    log = LogSink()
    calls = []
    with slave(plant_unzipped, plant_md, name="press%1", logger=log, fmi_call_logger=calls.append) as fmu:
        initialized(fmu)
        with pytest.raises(FMICallException) as e:
            fmu.setReal([99999], [1.0])
        assert e.value.status == fmi2Error and e.value.function == "fmi2SetReal"
        assert calls[-1].startswith("fmi2SetReal(") and calls[-1].endswith("-> ERROR")
        errors = log.errors()
        assert len(errors) == 1, log.messages
        assert errors[0][0] == "press%1"
        assert "99999" in errors[0][3], errors[0]
        with pytest.raises(FMICallException) as e:
            fmu.getReal([99999])
        assert e.value.status == fmi2Error
        assert len(log.errors()) == 2 and "99999" in log.errors()[1][3]


def test_fixed_parameter_is_refused_after_initialization(plant_unzipped, plant_md, plant_vr):
    """`stroke` is a fixed parameter: after fmi2ExitInitializationMode fmi2SetReal on it
    must fail (fmi2Error, logged, naming the variable) and leave the value at 0.2 m.
    Controls: the tunable `slide_speed` and the input `pump_speed_cmd` are accepted."""
    variability = {v.name: v.variability for v in plant_md.modelVariables}
    assert variability["stroke"] == "fixed" and variability["slide_speed"] == "tunable"
    vr = plant_vr
    log = LogSink()
    with slave(plant_unzipped, plant_md, logger=log) as fmu:
        initialized(fmu)
        fmu.setReal([vr["slide_speed"]], [0.025])
        fmu.setReal([vr["pump_speed_cmd"]], [600.0])
        assert log.errors() == []
        with pytest.raises(FMICallException) as e:
            fmu.setReal([vr["stroke"]], [0.3])
        assert e.value.status == fmi2Error
        assert len(log.errors()) == 1 and "stroke" in log.errors()[0][3], log.messages
        assert fmu.getReal([vr["stroke"]]) == [pytest.approx(0.2)]


def test_wrong_communication_point_is_refused(plant_unzipped, plant_md, plant_vr):
    """fmi2DoStep must refuse a currentCommunicationPoint that is not the FMU's time
    (0.5 s when the FMU is at 0; 0 again after one step), and a step size <= 0, each
    with fmi2Error and a logged message that carries the wrong value. A master that
    accumulates t += h (rounding drift ~1e-16 s) must still be accepted: 300 steps
    reach x_p = 0.3 s * 20 mm/s less the contact compression (helpers.piston_position)."""
    vr = plant_vr
    for current, step, shown in [(0.5, H, "0.5"), (None, H, None), (0.0, -H, "-0.001"), (0.0, 0.0, "0")]:
        log = LogSink()
        with slave(plant_unzipped, plant_md, logger=log) as fmu:
            initialized(fmu)
            if current is None:  # a second step from 0 after the first one
                fmu.doStep(0.0, H)
                current, shown = 0.0, "0"
            with pytest.raises(FMICallException) as e:
                fmu.doStep(current, step)
            assert e.value.status == fmi2Error
            errors = log.errors()
            assert len(errors) == 1, log.messages
            assert shown in errors[0][3], errors[0]
    with slave(plant_unzipped, plant_md) as fmu:
        initialized(fmu)
        t = 0.0
        for _ in range(300):
            fmu.doStep(t, 0.001)
            t += 0.001
        assert t != 0.3  # the drift is there
        x, p = fmu.getReal([vr["position"], vr["pressure"]])
        assert x == pytest.approx(piston_position(0.3, p), abs=2e-5)


def test_step_past_stop_time_is_refused(plant_unzipped, plant_md, plant_vr):
    """With stopTime = 10 ms in fmi2SetupExperiment, ten 1 ms steps reach it and the
    eleventh must be refused with fmi2Error and a logged message."""
    log = LogSink()
    with slave(plant_unzipped, plant_md, logger=log) as fmu:
        initialized(fmu, stop_time=0.01)
        for k in range(10):
            fmu.doStep(k * H, H)
        with pytest.raises(FMICallException) as e:
            fmu.doStep(10 * H, H)
        assert e.value.status == fmi2Error
        assert len(log.errors()) == 1, log.messages


def test_percent_in_a_message_reaches_the_logger_intact(plant_unzipped, plant_md):
    """Importers treat the logged message as a printf format (fmpy's logger proxy runs
    it through vsnprintf), so the FMU must escape '%'. An unknown debug-logging
    category named '100%s_bogus' is refused with fmi2Error, and its message must show
    the name as written."""
    log = LogSink()
    with slave(plant_unzipped, plant_md, logger=log) as fmu:
        with pytest.raises(FMICallException) as e:
            fmu.setDebugLogging(True, ["100%s_bogus"])
        assert e.value.status == fmi2Error
        errors = log.errors()
        assert len(errors) == 1, log.messages
        assert "100%s_bogus" in errors[0][3], errors[0]


def test_debug_logging_reaches_simulate_fmu_logger(plant_unzipped):
    """simulate_fmu(debug_logging=True, logger=...) passes the callback to the FMU; a
    refused start value (initial_pressure = 500 bar, above its 400 bar maximum) must
    make the run fail and reach that logger as an fmi2Error message naming the
    variable. (The extracted directory is simulated, so fmpy leaves no temporary copy
    behind when the run raises.)"""
    messages = []

    def logger(env, instance, status, category, message):
        messages.append((status, message.decode()))

    with pytest.raises(FMICallException):
        simulate_fmu(
            plant_unzipped,
            stop_time=0.01,
            output_interval=H,
            start_values={"initial_pressure": 500.0},
            validate=False,
            debug_logging=True,
            logger=logger,
        )
    assert any(s == fmi2Error and "initial_pressure" in m for s, m in messages), messages
