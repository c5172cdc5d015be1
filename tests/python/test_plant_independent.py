"""An independent check of the packaged plant FMU: SPEC sections 2 and 6 written out
again here, in plain Python, from the specification's equations alone (no code shared
with the Rust model), integrated by a hand-written fixed-step RK4 at 5 us, and run open
loop against the FMU through fmpy.

Three runs, each compared at every 1 ms communication point within 0.05 bar (1/6 of
the pressure sensor's noise) and 1 um (1/5 of the position sensor's):

(a) E1-like: the slide at a constant 20 mm/s in contact from t = 0, the pump at the
    speed that passes the displaced flow, stopped from t = 0.1 s; the pressure builds
    through 100 bar until the relief valve opens at 250 bar on p_1.
(b) an impact: the cushion at rest at 50 mm and 10 bar, the slide coming down from
    10 mm above at 40 mm/s, the pump held at 0 rpm. The damped contact's force jumps to
    c_c * 40 mm/s = 2 kN at the touch.
(c) a return stroke: the slide gone upward, the pump turned backwards at -600 rpm
    lifts the cushion from 12 mm into the top end stop, where the pressure builds; then
    the pump runs forward at 1500 rpm and drains the chamber until the check valve
    holds it at the charge pressure while the cushion falls.

Ripple and sensor noise are off, which makes the pump flow D_p w / 2 pi exactly and the
shaft angle irrelevant; friction, both valves, both end stops, the drive's limits and
its anti-windup stay in. The reference integrates the whole communication step with the
inputs held, as the FMU does (fmpy applies a change of pump_speed_cmd from the
communication point at which it is listed).

Every run passes ``output_interval`` explicitly (fmpy would otherwise enlarge the step).
"""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from helpers import signals

# --- SPEC section 2's parameters, SI, written out again on purpose -----------------
A_P = 3.436e-3
L = 0.20
V_D = 1.0e-4
BETA = 0.8e9
P_C = 5e5
P_RELIEF = 250e5
K_R = 2e-10
K_CV = 2e-10
D_P = 6.3e-6
C_T = 5e-13
P_N = 4
PSI_F = 0.25
K_T = 1.5 * P_N * PSI_F
R_S = 0.6
L_Q = 8e-3
J = 4e-3
D_SHAFT = 2e-3
I_MAX = 42.0
U_MAX = 311.0
W_N = 2 * math.pi * 120.0
ZETA = 0.7
W_C = 2 * math.pi * 1000.0
M_T = 300.0
G = 9.81
K_C = 5e7
B_P = 3000.0
K_ES = 1e9
C_ES = 1e5
F_K = 1200.0
F_J = 1500.0
V_S = 0.008
TAU_F = 2.0
V_EPS = 1e-3
# --- SPEC section 6 ----------------------------------------------------------------
C_C = 5e4

# The drive's gains by the pole placement SPEC section 2 gives.
KP_W = 2 * ZETA * W_N * J / K_T
KI_W = W_N**2 * J / K_T
KP_I = L_Q * W_C
KI_I = R_S * W_C

BAR = 1e5
RPM = math.pi / 30.0
H_COMM = 1e-3
H_RK4 = 5e-6
P_TOL_BAR = 0.05
X_TOL = 1e-6


def pi_law(kp, ki, integral, error, limit):
    """Saturated PI with conditional integration: the integrator holds while the output
    is clamped and the error pushes further into the clamp. Returns (output, rate)."""
    u = kp * error + integral
    clamped_high = u > limit and error > 0.0
    clamped_low = u < -limit and error < 0.0
    rate = 0.0 if (clamped_high or clamped_low) else ki * error
    return min(max(u, -limit), limit), rate


def friction(v):
    """Smoothed Stribeck friction, N."""
    magnitude = F_K + (F_J - F_K) * math.exp(-((abs(v) / V_S) ** TAU_F))
    return magnitude * math.tanh(v / V_EPS)


def end_stop(x, v):
    """End-stop force pushing the piston back into the stroke, N (positive = up)."""
    if x > L:
        return max(0.0, K_ES * (x - L) + C_ES * v)
    if x < 0.0:
        return min(0.0, K_ES * x + C_ES * v)
    return 0.0


def contact(x_s, x_p, v_s, v_p):
    """Kelvin-Voigt contact that cannot pull, N."""
    delta = x_s - x_p
    if delta <= 0.0:
        return 0.0
    return max(0.0, K_C * delta + C_C * (v_s - v_p))


def voltage_and_rates(y, w_ref):
    """The drive: U_q and the two integrator rates."""
    _, _, _, _, w, i_q, i_w, i_i, _, _ = y
    i_ref, di_w = pi_law(KP_W, KI_W, i_w, w_ref - w, I_MAX)
    u_q, di_i = pi_law(KP_I, KI_I, i_i, i_ref - i_q, U_MAX)
    return u_q, di_w, di_i


def rhs(y, w_ref, v_s):
    """d/dt of (x_s, x_p, v_p, p_1, w, i_q, I_w, I_i, W_mech, E_el)."""
    x_s, x_p, v_p, p_1, w, i_q, _, _, _, _ = y
    p_l = p_1 - P_C
    f_c = contact(x_s, x_p, v_s, v_p)
    acc = (f_c - A_P * p_l - B_P * v_p - friction(v_p) + M_T * G - end_stop(x_p, v_p)) / M_T
    volume = V_D + A_P * (L - x_p)
    q_pump = D_P * w / (2 * math.pi)
    q_relief = K_R * max(0.0, p_1 - P_RELIEF)
    q_check = K_CV * max(0.0, P_C - p_1)
    dp = BETA / volume * (A_P * v_p - q_pump - C_T * p_l - q_relief + q_check)
    u_q, di_w, di_i = voltage_and_rates(y, w_ref)
    dw = (K_T * i_q + D_P / (2 * math.pi) * p_l - D_SHAFT * w) / J
    di = (u_q - R_S * i_q - P_N * w * PSI_F) / L_Q
    return (v_s, v_p, acc, dp, dw, di, di_w, di_i, f_c * v_s, 1.5 * u_q * i_q)


def rk4(y, w_ref, v_s, h):
    k1 = rhs(y, w_ref, v_s)
    k2 = rhs(tuple(a + 0.5 * h * b for a, b in zip(y, k1)), w_ref, v_s)
    k3 = rhs(tuple(a + 0.5 * h * b for a, b in zip(y, k2)), w_ref, v_s)
    k4 = rhs(tuple(a + h * b for a, b in zip(y, k3)), w_ref, v_s)
    return tuple(a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(y, k1, k2, k3, k4))


def balanced_drive(v, p_l):
    """Pump speed, current and drive integrators that hold (v, p_L) steady: the pump
    passes the displaced flow less the leakage, the shaft and motor are in balance, both
    PI errors are zero so each output is its integrator."""
    w = 2 * math.pi * (A_P * v - C_T * p_l) / D_P
    i_q = (D_SHAFT * w - D_P / (2 * math.pi) * p_l) / K_T
    u_q = R_S * i_q + P_N * w * PSI_F
    return w, i_q, u_q


def start_in_contact(v, p_l, x_p):
    """SPEC section 2's start: in contact, moving at v in balance (x_p inside the stroke)."""
    f_c = A_P * p_l + B_P * v + friction(v) - M_T * G
    w, i_q, u_q = balanced_drive(v, p_l)
    return (x_p + max(0.0, f_c / K_C), x_p, v, p_l + P_C, w, i_q, i_q, u_q, 0.0, 0.0)


def start_at_rest(p_l, x_p, gap):
    """SPEC section 6's start from a gap: the cushion at rest, the slide gap above it."""
    w, i_q, u_q = balanced_drive(0.0, p_l)
    return (x_p - gap, x_p, 0.0, p_l + P_C, w, i_q, i_q, u_q, 0.0, 0.0)


def reference(y0, v_s, command_rpm, stop):
    """The independent model at every communication point: (t, p_L bar, x_p, F_c, P_el)."""
    steps = round(H_COMM / H_RK4)
    rows = []
    y = y0

    def row(t, y, w_ref):
        u_q, _, _ = voltage_and_rates(y, w_ref)
        return (t, (y[3] - P_C) / BAR, y[1], contact(y[0], y[1], v_s, y[2]), 1.5 * u_q * y[5], y[8], y[9])

    n = round(stop / H_COMM)
    rows.append(row(0.0, y, command_rpm(0.0) * RPM))
    for k in range(n):
        t = k * H_COMM
        w_ref = command_rpm(t) * RPM
        for _ in range(steps):
            y = rk4(y, w_ref, v_s, H_RK4)
        rows.append(row((k + 1) * H_COMM, y, w_ref))
    return np.array(rows)


OUTPUTS = ["pressure", "position", "contact_force", "electrical_power", "mechanical_work", "electrical_energy"]


def run_fmu(plant_fmu, start_values, command_rows, stop):
    """The packaged FMU under fmpy's simulate_fmu with the pump command as an input."""
    values = {"ripple": False, "sensor_noise": False, **start_values}
    return simulate_fmu(
        plant_fmu,
        stop_time=stop,
        step_size=H_COMM,
        output_interval=H_COMM,
        start_values=values,
        input=signals(command_rows, ["pump_speed_cmd"]),
        output=OUTPUTS,
    )


def compare(result, ref, label):
    """Largest |delta p_L| (bar) and |delta x_p| (m) over the run; asserts the tolerances."""
    assert len(result) == len(ref), f"{label}: {len(result)} FMU rows, {len(ref)} reference rows"
    np.testing.assert_allclose(result["time"], ref[:, 0], rtol=0, atol=1e-9)
    dp = np.abs(result["pressure"] - ref[:, 1])
    dx = np.abs(result["position"] - ref[:, 2])
    worst_p, worst_x = dp.max(), dx.max()
    print(f"{label}: max |dp| {worst_p:.2e} bar at t = {ref[dp.argmax(), 0]:.3f} s, "
          f"max |dx| {worst_x:.2e} m at t = {ref[dx.argmax(), 0]:.3f} s")
    assert worst_p <= P_TOL_BAR, f"{label}: pressure differs by {worst_p:.3e} bar at t = {ref[dp.argmax(), 0]:.3f} s"
    assert worst_x <= X_TOL, f"{label}: position differs by {worst_x:.3e} m at t = {ref[dx.argmax(), 0]:.3f} s"
    return worst_p, worst_x


def test_e1_pressure_build_into_the_relief_valve(plant_fmu):
    """(a) 20 mm/s in contact, the pump stopped from 0.1 s: 10 bar through 100 bar to the
    relief valve's 250 bar on p_1 (245 bar of p_L), where it takes the displaced flow."""
    v, stop = 0.02, 0.8
    w0, _, _ = balanced_drive(v, 10 * BAR)
    rpm0 = w0 / RPM
    command = lambda t: rpm0 if t < 0.1 - 1e-9 else 0.0  # noqa: E731
    ref = reference(start_in_contact(v, 10 * BAR, 0.0), v, command, stop)
    result = run_fmu(plant_fmu, {"slide_speed": v},
                     [(0.0, rpm0), (0.1, rpm0), (0.1, 0.0), (stop + 1, 0.0)], stop)
    compare(result, ref, "E1 pressure build")
    # What the run is meant to exercise: the build through 100 bar, the relief opening.
    assert ref[:, 1].max() > (P_RELIEF - P_C) / BAR
    t_100 = ref[np.argmax(ref[:, 1] > 100.0), 0]
    assert 0.25 < t_100 < 0.29, t_100  # 0.1 s + the SPEC's ~0.17 s
    # The energies the FMU integrates as states, against the reference's. The slide's
    # work agrees to a part in a thousand. The electrical energy takes the drive's fast
    # current transient when the pump stops (the current loop at 1 kHz under the default
    # 250 us step, whose i_q error the accuracy test bounds by 1 A): about 0.3 J of a
    # -8 J braking pulse there; at a 25 us solver step the two models agree within 2 mJ,
    # so the difference is the default step's, not the model's.
    np.testing.assert_allclose(result["mechanical_work"], ref[:, 5], rtol=1e-3, atol=1e-3)
    d_e = np.abs(result["electrical_energy"] - ref[:, 6])
    print(f"E1: W_mech {result['mechanical_work'][-1]:.3f} J (reference {ref[-1, 5]:.3f}), "
          f"E_el {result['electrical_energy'][-1]:.3f} J (reference {ref[-1, 6]:.3f}), "
          f"max |dE_el| {d_e.max():.3f} J at t = {ref[d_e.argmax(), 0]:.3f} s")
    assert d_e.max() < 0.5
    fine = run_fmu(plant_fmu, {"slide_speed": v, "solver_step": 25e-6},
                   [(0.0, rpm0), (0.1, rpm0), (0.1, 0.0), (stop + 1, 0.0)], stop)
    d_fine = np.abs(fine["electrical_energy"] - ref[:, 6]).max()
    print(f"E1 at a 25 us solver step: max |dE_el| {d_fine:.2e} J")
    assert d_fine < 2e-3


def test_impact_from_a_gap(plant_fmu):
    """(b) the slide from 10 mm above at 40 mm/s onto the cushion at rest, pump held."""
    v, stop = 0.04, 0.4
    ref = reference(start_at_rest(10 * BAR, 0.05, 0.01), v, lambda t: 0.0, stop)
    result = run_fmu(
        plant_fmu,
        {"slide_speed": v, "initial_gap": 0.01, "initial_position": 0.05},
        [(0.0, 0.0), (stop + 1, 0.0)],
        stop,
    )
    compare(result, ref, "impact from a 10 mm gap")
    # No force before the slide arrives (10 mm at 40 mm/s: 0.25 s), an impact spike of
    # about v sqrt(K m) = 4.9 kN after it, the same in both models within 1 %.
    before = ref[:, 0] < 0.249
    assert np.all(result["contact_force"][before] == 0.0)
    window = (ref[:, 0] > 0.249) & (ref[:, 0] < 0.256)
    peak_fmu, peak_ref = result["contact_force"][window].max(), ref[window, 3].max()
    print(f"impact peak: FMU {peak_fmu:.2f} N, reference {peak_ref:.2f} N")
    assert 4000 < peak_ref < 6000
    assert abs(peak_fmu - peak_ref) < 0.01 * peak_ref


def test_return_stroke_into_the_top_stop_and_back(plant_fmu):
    """(c) the slide gone, the pump at -600 rpm lifts the cushion (the motor drives,
    P_el > 0) into the top end stop, where the pressure builds; then 1500 rpm forward
    drains the chamber down to the check valve while the cushion falls."""
    v, stop, t_switch = -0.05, 1.1, 0.9
    command = lambda t: -600.0 if t < t_switch - 1e-9 else 1500.0  # noqa: E731
    ref = reference(start_at_rest(10 * BAR, 0.012, 0.01), v, command, stop)
    result = run_fmu(
        plant_fmu,
        # The slide rises away: an external press (a built-in profile whose slide never
        # reaches the cushion is refused at initialization).
        {"slide_profile": 1, "slide_velocity": v, "initial_gap": 0.01, "initial_position": 0.012},
        [(0.0, -600.0), (t_switch, -600.0), (t_switch, 1500.0), (stop + 1, 1500.0)],
        stop,
    )
    compare(result, ref, "return stroke")
    lifting = (ref[:, 0] > 0.05) & (ref[:, 0] < 0.5)
    assert np.all(result["electrical_power"][lifting] > 0.0), "the motor should drive while lifting"
    assert np.all(result["contact_force"] == 0.0)
    assert ref[:, 2].min() < 0.0, "never reached the top end stop"
    assert ref[ref[:, 0] < t_switch, 1].max() > 50.0, "no pressure built against the stop"
    assert ref[:, 1].min() < 0.0, "the check valve never opened (p_1 below p_c)"


if __name__ == "__main__":
    pytest.main([__file__, "-q", "-s"])
