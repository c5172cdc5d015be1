"""Press models "from another tool" composed with the plant and the controller (SPEC
section 6, external press models), under four masters.

Two press-slide FMUs are built by pythonfmu at test time (press_models.py): a servo
press (fast approach, 40 mm/s draw through the cushion's range, a short dwell, fast
return; a C1 position profile) and a crank press (exact slider-crank kinematics). Each
outputs its slide's position and velocity in its own frame, downward from top dead
centre; the cushion's frame is that less the depth D of the cushion's top below TDC.

The composed system (press_models.system_ssd): press.position -> plant.press_position
and -> controller.slide_position, each through an ssc:LinearTransformation with factor 1
and offset -D; press.velocity -> plant.slide_velocity; the plant's sensors, the pump
speed and the command between plant and controller as in experiments/E1. The plant runs
slide_profile = external with slide_input = position_and_velocity, the controller
stroke_mode = 1 with use_slide_position (the servo with preacceleration_ratio = 0; the
default pre-acceleration meets its slide too, test_servo_stroke_with_preacceleration_meets_the_slide).

What each master does with the LinearTransformation (each shown by a test below):
- cosim applies it (factor * value + offset) at every exchange, initialization
  included.
- Ecos (ecospy's SSP loader) applies it at the same exchange: its run of the archive
  agrees with cosim's.
- libcosim (libcosimpy's from_ssp_file) applies it too, as a function between the two
  slaves, and its run agrees with cosim's; but its observer reports the input behind
  the function one step late (at t_k the value of t_(k-1)), which the plant's own
  slide_position shows it did not get late.
- fmpy.ssp does not apply it: its reader looks for the element in the ssd namespace
  (ssd:LinearTransformation, where SSP puts it in ssc), and its simulation loop never
  reads a transformation. It also starts every connector at 0 instead of the
  initialized outputs (test_ssp_importers.py); the controller restarts its estimators
  at the jump that follows, so the stroke survives it
  (test_fmpy_ssp_stroke_survives_the_zero_start), but the first samples differ: on the
  archive without the transformation (the press applying the offset itself) its pump
  command differs from cosim's by tens of rpm. So fmpy's comparison is a hand-written FMU2Slave loop (press_models.Fmu2Loop) doing
  cosim's calls and applying the offset as the SSD says.
The archive without the transformation, the press FMU given the offset as its
parameter frame_offset instead, is what a master without SSP transformations would
run; libcosim runs it to the same result.

Agreement: every signal within 1e-9 of its range over the run (as the E1 tests do);
the FMUs are deterministic (the noise is seeded), so only the masters' clocks differ
(cosim computes t_k = k h, Ecos accumulates, libcosim counts nanoseconds).
"""

import zipfile
from types import SimpleNamespace

import numpy as np
import pytest
from fmpy import simulate_fmu

import press_models as pm
from helpers import CONTROLLER, PLANT, run_cosim, simulate_experiment

H = 1e-3  # communication step, s
STOP = 5.0  # s: both presses back above the cushion, the cushion back at standby after a 1 s lock
STEPS = round(STOP / H)
RELATIVE = 1e-9

#: The plant's slide_profile code for the external press (fmu-plant/src/codes.rs).
EXTERNAL = 1
#: slide_input = position_and_velocity.
POSITION_AND_VELOCITY = 1

#: The controller's default standby_position, m (SPEC section 6).
STANDBY_POSITION = 0.01

#: The phases of SPEC section 6's sequencer.
STANDBY, PREACCELERATION, DRAW, LOCK, RETURN = 1, 2, 3, 4, 5

#: The E1 connections between plant and controller: (from, output, to, input, offset).
LOOP = [
    ("plant", "pressure_sensor", "controller", "pressure", None),
    ("plant", "position_sensor", "controller", "position", None),
    ("controller", "pump_speed_cmd", "plant", "pump_speed_cmd", None),
    ("plant", "pump_speed", "controller", "pump_speed", None),
]

#: What every master records and the comparison covers (Integer: cycle_phase).
SIGNALS = [
    "press.position",
    "press.velocity",
    "plant.pressure",
    "plant.position",
    "plant.velocity",
    "plant.slide_position",
    "plant.contact_force",
    "plant.pump_speed",
    "controller.pump_speed_cmd",
    "controller.pressure_reference",
    "controller.cycle_phase",
]
TYPES = {"controller.cycle_phase": "Integer"}

#: Outputs declared as connectors besides the connected ones, for fmpy.ssp to record.
DECLARED = {"plant": {"pressure": "Real", "position": "Real", "slide_position": "Real", "contact_force": "Real"},
            "controller": {"cycle_phase": "Integer", "pressure_reference": "Real"}}


#: Each press's controller values besides stroke mode and the slide's position. The
#: servo runs without pre-acceleration: with it (preacceleration_ratio's default 0.7)
#: the cushion runs away from the slide and never meets it
#: (test_servo_stroke_with_preacceleration_meets_the_slide).
CONTROLLER_VALUES = {"ServoPress": {"preacceleration_ratio": 0.0}, "CrankPress": {}}


def connections(offset):
    """The composed system's connections; ``offset`` None leaves out the transformation
    (for a press that outputs the cushion's frame itself)."""
    return [
        ("press", "position", "plant", "press_position", offset),
        ("press", "position", "controller", "slide_position", offset),
        ("press", "velocity", "plant", "slide_velocity", None),
        *LOOP,
    ]


def parameters(name, frame_offset=None):
    """Every component's values: the press's motion (and its frame offset, when the
    master does not transform), the plant on the press, the controller in stroke mode
    with the slide's position (its other values at their defaults: ga_eso_mpc, one
    profile point of 100 bar, a 1 s lock, return at 30 mm/s).

    The cushion starts at rest where the controller's standby holds it
    (initial_position = standby_position's default, 10 mm), so the stroke starts
    settled. initial_gap > 0 selects the plant's at-rest start (SPEC section 6); its
    value is the press's, x_p(0) - press_position(0)."""
    press = pm.PRESSES[name]
    z0, _ = press["motion"](0.0, **press["parameters"])
    values = {
        "press": dict(press["parameters"]),
        "plant": {"slide_profile": EXTERNAL, "slide_input": POSITION_AND_VELOCITY, "initial_position": STANDBY_POSITION,
                  "initial_gap": STANDBY_POSITION + press["offset"] - z0},
        "controller": {"stroke_mode": 1, "use_slide_position": True, **CONTROLLER_VALUES[name]},
    }
    if frame_offset is not None:
        values["press"]["frame_offset"] = frame_offset
    return values


@pytest.fixture(scope="module")
def press_fmus(tmp_path_factory):
    """Both press FMUs, built by pythonfmu from press_models' sources: {name: path}."""
    work = tmp_path_factory.mktemp("press-fmus")
    return {name: pm.build_press_fmu(name, work) for name in pm.PRESSES}


@pytest.fixture(scope="module", params=list(pm.PRESSES))
def composed(request, press_fmus, plant_fmu, controller_fmu, cosim_exe, tmp_path_factory):
    """One press composed with plant and controller: the archive with the transformation
    (``ssp``), the one without it where the press applies the offset (``ssp_plain``,
    its parameter frame_offset = D), and cosim's run of ``ssp``."""
    name = request.param
    offset = pm.PRESSES[name]["offset"]
    work = tmp_path_factory.mktemp(name)
    fmus = [press_fmus[name], plant_fmu, controller_fmu]
    archives = {
        "ssp": pack(cosim_exe, work / "ssp", name, fmus, parameters(name), connections(-offset)),
        "ssp_plain": pack(cosim_exe, work / "ssp_plain", name, fmus, parameters(name, frame_offset=offset),
                          connections(None)),
    }
    master = pm.run_cosim_master(cosim_exe, archives["ssp"], work / "cosim.csv", SIGNALS)
    assert len(master["time"]) == STEPS + 1
    return SimpleNamespace(name=name, offset=offset,
                           fmus={"press": press_fmus[name], "plant": plant_fmu, "controller": controller_fmu},
                           master=master, work=work, **archives)


def pack(cosim_exe, directory, name, fmus, values, conns):
    """``<directory>/<name>.ssp``: the composed system's SSD packed with its three FMUs
    (press, plant, controller) by `cosim pack`."""
    directory.mkdir()
    ssd = directory / "SystemStructure.ssd"
    sources = {"press": f"{name}.fmu", "plant": f"{PLANT}.fmu", "controller": f"{CONTROLLER}.fmu"}
    ssd.write_text(pm.system_ssd(name, sources, values, conns, STOP, H, outputs=DECLARED))
    ssp = directory / f"{name}.ssp"
    run_cosim(cosim_exe, "pack", ssd, *[a for f in fmus for a in ("--fmu", f)], "--output", ssp)
    return ssp


def summary(what, name, worst, got, want):
    """One line for the log: the largest relative difference and the command's in rpm."""
    signal = max(worst, key=worst.get)
    cmd = float(np.abs(np.asarray(got["controller.pump_speed_cmd"]) - np.asarray(want["controller.pump_speed_cmd"])).max())
    return (f"{what} vs cosim, {name}: largest relative difference {worst[signal]:.3e} ({signal}); "
            f"pump_speed_cmd {cmd:.3e} rpm")


def assert_agrees(signal, got, want, what):
    """|got - want| <= RELATIVE * (the signal's range over cosim's run) at every sample;
    an Integer signal exactly. Returns the largest difference relative to the range."""
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    assert got.shape == want.shape, f"{signal}: {got.shape} samples from {what} vs {want.shape} from cosim"
    d = np.abs(got - want)
    k = int(np.argmax(d))
    if TYPES.get(signal) == "Integer":
        assert d[k] == 0, f"{signal}: {what} has {got[k]} at sample {k}, cosim {want[k]}"
        return 0.0
    scale = float(np.ptp(want)) or float(np.abs(want).max()) or 1.0
    assert d[k] <= RELATIVE * scale, (f"{signal}: {what} and cosim differ by {d[k]:.3e} at sample {k} "
                                      f"({got[k]!r} vs {want[k]!r}), more than {RELATIVE:g} of the range {scale:.6g}")
    return d[k] / scale


# --- The press FMUs on their own -------------------------------------------------------


@pytest.mark.parametrize("name", list(pm.PRESSES))
def test_press_fmu_outputs_its_motion(press_fmus, name):
    """Each press FMU under fmpy's simulate_fmu to 5 s at 1 ms gives exactly its Python
    function's position and velocity (the same source), and the motion is what its
    press does. Servo: from TDC down to BDC 0.220 m and back to TDC by the end; the
    velocity is continuous (a change of at most 6 mm/s per ms: C1 position); through
    the cushion's range (z >= D) at most 40 mm/s. Crank: z = r (1 - cos theta) + ...
    reaches BDC 2 r = 0.2 m at theta = 180 deg, i.e. at t = 90 deg / 48 deg/s = 1.875 s,
    and the velocity is the position's derivative (central differences within 1e-6)."""
    r = simulate_fmu(str(press_fmus[name]), stop_time=STOP, step_size=H, output_interval=H)
    t = r["time"]
    assert len(t) == STEPS + 1
    z, v = pm.press_reference(name, t)
    np.testing.assert_array_equal(r["position"], z)
    np.testing.assert_array_equal(r["velocity"], v)
    offset = pm.PRESSES[name]["offset"]
    central = (z[2:] - z[:-2]) / (2 * H)
    if name == "ServoPress":
        assert z.max() == pytest.approx(0.220, abs=1e-12) and z[-1] == 0.0 and z[0] == 0.0
        assert np.abs(np.diff(v)).max() < 6e-3
        assert v[z >= offset].max() <= 0.04 + 1e-12
        assert np.abs(central - v[1:-1]).max() < 2e-3  # the blends' acceleration, 5.9 m/s^2, over 1 ms
    else:
        k = int(np.argmax(z))
        assert z[k] == pytest.approx(0.2, abs=1e-9) and t[k] == pytest.approx(1.875, abs=H)
        assert np.abs(central - v[1:-1]).max() < 1e-6
    assert z.min() >= 0.0 and (z >= offset).any() and z[-1] < offset


# --- cosim --------------------------------------------------------------------------------


def test_cosim_drives_the_plant_with_the_press_less_its_offset(composed):
    """cosim applies the LinearTransformation: the plant's slide is the press's position
    less D. The plant sets its slide to press_position at each communication point and
    moves it on by slide_velocity within the step, so its slide_position output at
    t_(k+1) is press.position(t_k) - D + press.velocity(t_k) h (asserted to 1e-15 m)
    and at t_0 press.position(0) - D exactly; and it never drifts from the press:
    within 0.5 a h^2 (a < 6 m/s^2: 3 um) of press.position(t_k) - D at every point.

    And physically: contact happens where the slide reaches the cushion (the contact
    force first positive within 5 ms of plant.slide_position reaching plant.position),
    the pressure rises above 50 bar in the draw, and the stroke returns: at the end the
    slide is above the cushion, the contact force 0, the pressure below 30 bar, and
    cycle_phase has gone standby, pre-acceleration (crank; the servo runs without),
    draw, lock, return, standby, once each, the cushion back within 0.5 mm of
    standby_position. (Where the draw starts:
    test_stroke_controller_starts_the_draw_at_contact.)"""
    m, D = composed.master, composed.offset
    t = m["time"]
    z, s = m["press.position"], m["plant.slide_position"]
    # The press computes its time as the step's start plus its size, t_(k-1) + h.
    zt, _ = pm.press_reference(composed.name, np.concatenate([[0.0], t[:-1] + H]))
    np.testing.assert_array_equal(z, zt)
    assert s[0] == z[0] - D
    assert np.abs(s[1:] - (z[:-1] - D + m["press.velocity"][:-1] * H)).max() < 1e-15
    assert np.abs(s - (z - D)).max() < 3e-6

    f, p = m["plant.contact_force"], m["plant.pressure"]
    first = int(np.argmax(f > 0))
    crossing = int(np.argmax(s >= m["plant.position"]))
    assert f.any() and abs(t[first] - t[crossing]) <= 5e-3, \
        f"contact at {t[first]} s, the slide at the cushion at {t[crossing]} s"
    assert p.max() > 50.0, f"the pressure peaks at {p.max():.1f} bar"
    assert s[-1] < m["plant.position"][-1] and f[-1] == 0.0 and p[-1] < 30.0, \
        f"at the end: slide {s[-1]:.4f} m, cushion {m['plant.position'][-1]:.4f} m, {f[-1]:.0f} N, {p[-1]:.1f} bar"
    phase = m["controller.cycle_phase"].astype(int)
    assert phases_visited(phase) == expected_phases(composed.name), phase_report(t, phase)
    assert abs(m["plant.position"][-1] - STANDBY_POSITION) < 5e-4


def expected_phases(name):
    """SPEC section 6's cycle, with pre-acceleration where the press's controller has it."""
    preacceleration = CONTROLLER_VALUES[name].get("preacceleration_ratio", 0.7) > 0
    return [STANDBY] + [PREACCELERATION] * preacceleration + [DRAW, LOCK, RETURN, STANDBY]


def test_stroke_controller_starts_the_draw_at_contact(composed):
    """SPEC section 6: the draw begins at contact. With the slide's position given, the
    draw (cycle_phase 3) starts within 5 ms of the contact force first rising; at
    contact the cushion moves down at 0.6 to 1.0 of the slide's speed after a
    pre-acceleration (preacceleration_ratio's default is 0.7: crank; observed 0.79),
    and waits at rest (below 5 mm/s) without one (servo)."""
    m = composed.master
    t, phase, f = m["time"], m["controller.cycle_phase"].astype(int), m["plant.contact_force"]
    assert f.any()
    first = int(np.argmax(f > 0))
    draw = int(np.argmax(phase == DRAW))
    assert abs(t[draw] - t[first]) <= 5e-3, f"contact at {t[first]:.3f} s; {phase_report(t, phase)}"
    ratio = m["plant.velocity"][first] / m["press.velocity"][first]
    if PREACCELERATION in expected_phases(composed.name):
        assert 0.6 <= ratio <= 1.0, f"at contact the cushion moves at {ratio:.2f} of the slide's speed"
    else:
        assert abs(m["plant.velocity"][first]) < 5e-3, f"at contact the cushion moves at {ratio:.2f} of the slide's speed"


def test_servo_stroke_with_preacceleration_meets_the_slide(press_fmus, plant_fmu, controller_fmu, cosim_exe, tmp_path):
    """The servo composition with the controller's default preacceleration_ratio (0.7)
    under cosim: the slide meets the cushion (the contact force rises, the pressure
    above 50 bar), the cycle goes standby, pre-acceleration, draw, lock, return,
    standby, and the cushion ends at standby. (A finding once: the pre-acceleration,
    sized from the slide's 300 mm/s approach, ran away from a slide that slowed to its
    draw speed and never met it; it is now re-planned every sample from the gap and the
    slide's speed and deceleration.)"""
    name = "ServoPress"
    values = parameters(name)
    del values["controller"]["preacceleration_ratio"]
    ssp = pack(cosim_exe, tmp_path / "ssp", name, [press_fmus[name], plant_fmu, controller_fmu], values,
               connections(-pm.PRESSES[name]["offset"]))
    m = pm.run_cosim_master(cosim_exe, ssp, tmp_path / "cosim.csv", SIGNALS)
    t, phase = m["time"], m["controller.cycle_phase"].astype(int)
    assert m["plant.contact_force"].any() and m["plant.pressure"].max() > 50.0, phase_report(t, phase)
    assert phases_visited(phase) == [STANDBY, PREACCELERATION, DRAW, LOCK, RETURN, STANDBY], phase_report(t, phase)
    assert abs(m["plant.position"][-1] - STANDBY_POSITION) < 5e-4


def phases_visited(phase):
    """The cycle phases in the order visited, each run of equal samples once."""
    return [int(p) for k, p in enumerate(phase) if k == 0 or p != phase[k - 1]]


def phase_report(t, phase):
    """When each phase began."""
    changes = [0] + [k for k in range(1, len(phase)) if phase[k] != phase[k - 1]]
    return "cycle_phase: " + ", ".join(f"{phase[k]} from {t[k]:.3f} s" for k in changes)


# --- fmpy ---------------------------------------------------------------------------------


def test_fmpy_loop_runs_the_composition_like_cosim(composed):
    """press_models.Fmu2Loop (fmpy's FMU2Slave, cosim's calls, the offset applied on the
    two transformed connections as the SSD says) agrees with cosim to 1e-9 of every
    signal's range, and in fact bit for bit: the FMUs are deterministic and the loop
    makes cosim's calls with cosim's doubles (t_k = k h computed, the exchange in
    initialization mode until it settles)."""
    loop = pm.Fmu2Loop(composed.fmus, parameters(composed.name), connections(-composed.offset))
    r = loop.run(STOP, H, SIGNALS)
    worst = {s: assert_agrees(s, r[s], composed.master[s], "the fmpy loop") for s in SIGNALS}
    print(summary("fmpy loop", composed.name, worst, r, composed.master))
    # The same calls with the same doubles: observed equal bit for bit.
    for s in SIGNALS:
        np.testing.assert_array_equal(r[s], composed.master[s], err_msg=s)


def test_fmpy_ssp_does_not_apply_the_linear_transformation(composed):
    """fmpy.ssp on the archive with the transformation, 20 ms: its reader finds no
    transformation (it looks for ssd:LinearTransformation), so plant.press_position is
    handed the press's own position, not that less D. Shown on the connector values
    fmpy.ssp records (each row after the step and the connections): plant.press_position
    equals press.position exactly."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(composed.ssp))
    assert all(not hasattr(c, "linearTransformation") for c in ssd.system.connections)
    with zipfile.ZipFile(composed.ssp) as archive:
        assert b"ssc:LinearTransformation" in archive.read("SystemStructure.ssd")
    r = simulate_ssp(str(composed.ssp), stop_time=0.02, step_size=H)
    np.testing.assert_array_equal(r["plant.press_position"], r["press.position"])
    assert r["press.position"][0] == pm.press_reference(composed.name, [H])[0][0]


@pytest.fixture(scope="module")
def fmpy_ssp_run(composed):
    """fmpy.ssp (with the bindings, helpers.simulate_experiment) on the archive without
    the transformation, the press applying the offset itself."""
    return simulate_experiment(composed.ssp_plain)


def test_fmpy_ssp_runs_the_press_offset_archive_but_not_like_cosim(composed, fmpy_ssp_run):
    """fmpy.ssp on the archive without the transformation, the press applying the
    offset itself: the plant gets the cushion's frame (plant.press_position = the
    press's output = its motion less D; a row holds the connectors after the step and
    the connections). But fmpy.ssp hands every input 0 in the first step: the stroke
    survives it (test_fmpy_ssp_stroke_survives_the_zero_start; before the controller
    restarted its estimators at the jump, the pump command differed from cosim's by
    2600 rpm), yet the pump command still differs from cosim's by more than 10 rpm
    (observed 60 rpm). This is why fmpy's comparison is the FMU2Slave loop."""
    r = fmpy_ssp_run
    n = min(len(r), STEPS)
    z, _ = pm.press_reference(composed.name, r["time"][:n] + H, frame_offset=composed.offset)
    np.testing.assert_allclose(r["press.position"][:n], z, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(r["plant.press_position"], r["press.position"])
    d = np.abs(r["controller.pump_speed_cmd"][:n] - composed.master["controller.pump_speed_cmd"][1: n + 1]).max()
    assert d > 10.0, f"fmpy.ssp's pump command within {d:.1f} rpm of cosim's"


def test_fmpy_ssp_stroke_survives_the_zero_start(composed, fmpy_ssp_run):
    """A master may hand the FMUs their inputs' values only from the first step on,
    and fmpy.ssp hands 0 there: the stroke is still one stroke, cycle_phase going
    through SPEC section 6's phases once, the pressure above 90 bar in the draw, the
    cushion back at standby. (A finding once: the slide at 0 read as contact at t = 0
    and its jump to the true position as BDC; a jump no press can make now restarts the
    controller's estimators instead.)"""
    r = fmpy_ssp_run
    phase = r["controller.cycle_phase"].astype(int)
    assert phases_visited(phase) == expected_phases(composed.name), phase_report(r["time"], phase)
    assert r["plant.pressure"].max() > 90.0
    assert abs(r["plant.position"][-1] - STANDBY_POSITION) < 5e-4


# --- libcosim ---------------------------------------------------------------------------------


def test_libcosim_runs_the_composition_like_cosim(composed):
    """libcosim (from_ssp_file) on the archive with the transformation: every signal at
    t_1 .. t_N agrees with cosim to 1e-9 of its range, so the plant and the controller
    get press.position - D at the same exchange as under cosim."""
    r = pm.run_libcosim(composed.ssp, STOP, H, SIGNALS)
    want = {s: composed.master[s][1:] for s in SIGNALS}
    worst = {s: assert_agrees(s, r[s], want[s], "libcosim") for s in SIGNALS}
    print(summary("libcosim", composed.name, worst, r, want))


def test_libcosim_observes_a_transformed_input_a_step_late(composed):
    """What libcosim's observer reports for an input behind a LinearTransformation
    (libcosim makes the transformation a function between the two slaves): at t_k it
    shows press.position(t_(k-1)) - D, the value of the step before, for
    plant.press_position and controller.slide_position alike, over 0.2 s (the servo
    leaves TDC at 0.1 s) -- while the plant's own slide_position shows that it had
    press.position(t_k) - D when it stepped from t_k: slide_position(t_(k+1)) =
    press.position(t_k) - D + press.velocity(t_k) h. So a reader of libcosim's time
    series sees the input lag a step that the coupling does not have."""
    n = 200
    targets = ["plant.press_position", "controller.slide_position"]
    r = pm.run_libcosim(composed.ssp, n * H, H, ["press.position", "press.velocity", "plant.slide_position", *targets])
    z, v, D = r["press.position"], r["press.velocity"], composed.offset
    for target in targets:
        assert np.abs(r[target][1:] - (z[:-1] - D)).max() < 1e-15, target
    moving = np.abs(np.diff(z)) > 1e-6
    assert moving.sum() > 50
    assert np.abs(r["plant.press_position"][1:] - (z[1:] - D))[moving].min() > 1e-6
    assert np.abs(r["plant.slide_position"][1:] - (z[:-1] - D + v[:-1] * H)).max() < 1e-15


def test_libcosim_runs_the_press_with_its_own_offset_like_cosim(composed):
    """The same system without the transformation, the press outputting the cushion's
    frame itself (its parameter frame_offset = D), as a master that does not apply SSP
    transformations would need it: under libcosim every signal agrees with cosim's run
    of the transformed archive to 1e-9 of its range (press.position with cosim's
    less D)."""
    r = pm.run_libcosim(composed.ssp_plain, STOP, H, SIGNALS)
    want = {s: composed.master[s][1:] for s in SIGNALS}
    want["press.position"] = want["press.position"] - composed.offset
    worst = {s: assert_agrees(s, r[s], want[s], "libcosim, press offset") for s in SIGNALS}
    print(summary("libcosim, press offset", composed.name, worst, r, want))


# --- Ecos ---------------------------------------------------------------------------------


def test_ecos_runs_the_composition_like_cosim(composed, ecospy):
    """Ecos on the archive with the transformation, the parameter set named after the
    system: it applies the offset at the same exchange as cosim, and every signal at
    t_0 .. t_N agrees with cosim to 1e-9 of its range."""
    r = pm.run_ecos(ecospy, composed.ssp, composed.name, STOP, H, SIGNALS, TYPES)
    worst = {s: assert_agrees(s, r[s], composed.master[s], "Ecos") for s in SIGNALS}
    print(summary("Ecos", composed.name, worst, r, composed.master))


# --- The new user's first stroke ----------------------------------------------------------

#: The new user's own crank press, in Python: 0.1 m crank, 0.4 m rod, 6 rpm from TDC
#: (one revolution in 10 s), the cushion's top 0.18 m below TDC, so the slide meets
#: the cushion at standby (10 mm) at 24 mm/s, 10 mm before BDC. (At 10 rpm it would
#: arrive at 60 to 90 mm/s, faster than the pump at speed_max can let the cushion give
#: way, 1500 rpm * 6.3 cm3 / 3436 mm2 = 46 mm/s: the pressure then goes to the relief
#: valve whatever the controller does.)
USER_CRANK = dict(radius=0.1, rod_length=0.4, crank_speed=6.0, start_angle=0.0)
USER_OFFSET = 0.18
USER_STOP = 7.0  # s: BDC at 5 s, 1 s lock, the return to standby by 6.5 s

#: What the user's loop records.
USER_RECORD = ["press.position", "press.velocity", "plant.pressure", "plant.position", "plant.velocity",
               "plant.slide_position", "plant.contact_force", "plant.pump_speed", "plant.motor_current",
               "controller.pump_speed_cmd", "controller.pressure_reference", "controller.cycle_phase"]


def user_crank(t):
    """The user's crank slide at t, in the cushion's frame."""
    z, v = pm.crank_motion(t, **USER_CRANK)
    return {"position": z - USER_OFFSET, "velocity": v}


@pytest.mark.parametrize("plant_values", [
    pytest.param({}, id="defaults"),
    pytest.param({"initial_position": STANDBY_POSITION}, id="cushion_starting_at_standby"),
])
def test_new_user_crank_stroke(plant_fmu, controller_fmu, controller_md, plant_values):
    """What a new user does first: plant and controller in fmpy's FMU2Slave (a
    hand-written loop, press_models.Fmu2Loop), a crank slide of their own written in
    Python feeding plant.slide_velocity and plant.press_position (slide_profile =
    external, slide_input = position_and_velocity) and the controller's slide_position,
    controller stroke_mode = 1; every other value at its default (``defaults``: the
    cushion starts at the plant's initial_position 0 and the standby moves it to the
    controller's standby_position, 10 mm), or with the cushion starting there
    (``cushion_starting_at_standby``). 7 s at 1 ms.

    A sensible stroke: no NaN anywhere; the pressure never below 0 bar; the pump
    command within the stroke mode's limits (-speed_max .. speed_max, speed_min = 0
    being positive) and the rate_limit per sample; the cycle goes standby -> draw ->
    lock -> return -> standby, once each (no pre-acceleration without
    use_slide_position); the draw starts within 10 ms of the contact, which starts
    where the slide reaches the cushion; from 100 ms after contact to the end of the
    draw the pressure within 10 % of the controller's reference (the default profile:
    one point, 100 bar); at the end the slide above the cushion, the contact force 0,
    the cushion back within 0.5 mm of standby."""
    loop = pm.Fmu2Loop(
        {"plant": plant_fmu, "controller": controller_fmu},
        {"plant": {"slide_profile": EXTERNAL, "slide_input": POSITION_AND_VELOCITY, **plant_values},
         "controller": {"stroke_mode": 1}},
        [("press", "position", "plant", "press_position", None),
         ("press", "velocity", "plant", "slide_velocity", None),
         ("press", "position", "controller", "slide_position", None),
         *LOOP],
        functions={"press": user_crank},
    )
    r = loop.run(USER_STOP, H, USER_RECORD)
    t = r["time"]
    report = user_stroke_report(r)
    print(report)
    for name in USER_RECORD:
        assert np.isfinite(r[name]).all(), f"{name} is not finite from t = {t[~np.isfinite(r[name])][0]} s\n{report}"

    defaults = {v.name: float(v.start) for v in controller_md.modelVariables if v.start is not None and v.type == "Real"}
    cmd = r["controller.pump_speed_cmd"]
    # In stroke mode the lowest speed is speed_min when negative, else -speed_max (SPEC
    # section 6: the return runs the pump backwards).
    lowest = defaults["speed_min"] if defaults["speed_min"] < 0 else -defaults["speed_max"]
    assert cmd.min() >= lowest - 1e-9 and cmd.max() <= defaults["speed_max"] + 1e-9, report
    assert np.abs(np.diff(cmd)).max() <= defaults["rate_limit"] + 1e-9, report

    phase = r["controller.cycle_phase"].astype(int)
    assert phases_visited(phase) == [STANDBY, DRAW, LOCK, RETURN, STANDBY], report
    f, p, ref = r["plant.contact_force"], r["plant.pressure"], r["controller.pressure_reference"]
    assert p.min() > 0.0, report
    contact = int(np.argmax(f > 0))
    crossing = int(np.argmax(r["plant.slide_position"] >= r["plant.position"]))
    assert f.any() and abs(t[contact] - t[crossing]) <= 5e-3, report
    assert abs(t[int(np.argmax(phase == DRAW))] - t[contact]) <= 1e-2, report
    draw = (phase == DRAW) & (t >= t[contact] + 0.1)
    assert draw.sum() > 500, report
    error = np.abs(p[draw] - ref[draw]) / ref[draw]
    assert error.max() < 0.10, report
    assert r["plant.slide_position"][-1] < r["plant.position"][-1] and f[-1] == 0.0, report
    assert abs(r["plant.position"][-1] - STANDBY_POSITION) < 5e-4, report


def user_stroke_report(r):
    """The numbers of the user's stroke, for the failure message and the lead."""
    t, phase = r["time"], r["controller.cycle_phase"].astype(int)
    lines = [phase_report(t, phase)]
    f = r["plant.contact_force"]
    if f.any():
        k = int(np.argmax(f > 0))
        lines.append(f"contact from {t[k]:.3f} s at slide {r['press.velocity'][k] * 1e3:.1f} mm/s")
    p, ref = r["plant.pressure"], r["controller.pressure_reference"]
    lines.append(f"pressure {np.nanmin(p):.2f} .. {np.nanmax(p):.2f} bar (min at {t[np.nanargmin(p)]:.3f} s, "
                 f"max at {t[np.nanargmax(p)]:.3f} s), "
                 f"reference {np.nanmin(ref):.2f} .. {np.nanmax(ref):.2f} bar")
    draw = phase == DRAW
    if draw.any():
        e = np.abs(p[draw] - ref[draw]) / np.maximum(np.abs(ref[draw]), 1e-9)
        lines.append(f"in the draw: |p - p_ref| / p_ref mean {np.nanmean(e) * 100:.1f} %, max {np.nanmax(e) * 100:.1f} %")
    cmd = r["controller.pump_speed_cmd"]
    lines.append(f"pump command {np.nanmin(cmd):.0f} .. {np.nanmax(cmd):.0f} rpm, current "
                 f"{np.nanmin(r['plant.motor_current']):.1f} .. {np.nanmax(r['plant.motor_current']):.1f} A")
    x = r["plant.position"]
    lines.append(f"cushion {np.nanmin(x) * 1e3:.1f} .. {np.nanmax(x) * 1e3:.1f} mm, end {x[-1] * 1e3:.1f} mm; "
                 f"slide end {r['plant.slide_position'][-1] * 1e3:.1f} mm")
    return "\n".join(lines)
