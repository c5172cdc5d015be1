"""Numbers and small hand calculations the tests compare the FMU against.

The constants are SPEC section 2's parameter table, in SI units, written out here on
purpose rather than read from the modelDescription: a wrong default in the FMU must
make a test fail, not move the expectation with it.
"""

import csv
import math
from pathlib import Path

import numpy as np

#: The repository root: this file sits in ``<repo>/tests/python``.
REPO = Path(__file__).resolve().parents[2]

#: The plant's modelIdentifier, which is also the archive name.
PLANT = "DieCushionPlant"

#: The controller's modelIdentifier, which is also the archive name.
CONTROLLER = "DieCushionController"

# --- SPEC section 2, parameter table (SI) -------------------------------------------
A_P = 3.436e-3  # piston area, m^2
STROKE = 0.20  # m
V_DEAD = 1.0e-4  # m^3
BETA_E = 0.8e9  # Pa
P_CHARGE = 5e5  # Pa
P_RELIEF = 250e5  # Pa (on p_1)
K_RELIEF = 2e-10  # m^3/(s Pa)
D_P = 6.3e-6  # m^3/rev
C_T = 5e-13  # m^3/(s Pa)
R_S = 0.6  # Ohm
K_T = 1.5  # N m / A (1.5 p_n psi_f)
DAMPING = 2e-3  # N m s / rad
K_CONTACT = 5e7  # N/m
SIGMA_P = 0.3  # bar
SIGMA_X = 5e-6  # m

# --- Defaults of the plant's set-up parameters ---------------------------------------
SLIDE_SPEED = 0.02  # m/s, constant profile
P_INITIAL = 10e5  # Pa

BAR = 1e5
RPM = math.pi / 30.0  # rad/s per rpm

#: Every output of the plant, as SPEC section 2 names them.
PLANT_OUTPUTS = [
    "pressure",
    "pressure_sensor",
    "position",
    "position_sensor",
    "velocity",
    "cushion_force",
    "pump_speed",
    "motor_torque",
    "motor_current",
    "pump_flow",
    "electrical_power",
]


def signals(rows, names):
    """A structured array for ``simulate_fmu(input=...)``: column ``time``, then ``names``.

    Two rows with the same time make a step: fmpy applies the second row's value from
    that time on (``after_event``).
    """
    dtype = [("time", np.float64)] + [(n, np.float64) for n in names]
    return np.array([tuple(float(x) for x in row) for row in rows], dtype=dtype)


def equilibrium_pump_speed_rpm(v=SLIDE_SPEED, p_l=P_INITIAL):
    """Pump speed that passes the displaced flow minus the leakage: 60 (A_p v - C_t p_L) / D_p.

    At 20 mm/s and 10 bar: 60 * (6.872e-5 - 5e-7) / 6.3e-6 = 649.714 rpm.
    """
    return 60.0 * (A_P * v - C_T * p_l) / D_P


def ripple_factor(theta, n=9):
    """SPEC's flow ripple r(theta) = (pi / N) sum_i max(0, sin(theta + 2 pi i / N)), mean 1.

    At theta = 0 with N = 9: (pi / 9) (0 + 0.643 + 0.985 + 0.866 + 0.342) = 0.98982.
    """
    return math.pi / n * sum(max(0.0, math.sin(theta + 2 * math.pi * i / n)) for i in range(n))


def piston_position(t, p_l_bar, v=SLIDE_SPEED, p0_bar=P_INITIAL / BAR):
    """x_p of a piston that starts at 0 and follows the slide at ``v`` except for the
    contact spring, compressed by A_p p_L / K: x_p = v t - A_p (p_L - p_L(0)) / K."""
    return v * t - A_P * (p_l_bar - p0_bar) * BAR / K_CONTACT


def steady_motor_torque(p_l_pa, omega):
    """Shaft balance with omega_dot = 0: K_t i_q = D omega - (D_p / 2 pi) p_L."""
    return DAMPING * omega - D_P / (2 * math.pi) * p_l_pa


def steady_electrical_power(torque, omega):
    """1.5 U_q i_q with di_q/dt = 0, U_q = R_s i_q + p_n omega psi_f: tau omega + 1.5 R_s i_q^2."""
    i_q = torque / K_T
    return torque * omega + 1.5 * R_S * i_q**2


def relief_steady_pressure_bar(v=SLIDE_SPEED):
    """p_L at which the relief valve passes all the displaced flow (pump stopped).

    Flow balance A_p v = C_t (p_1 - p_c) + K_r (p_1 - p_relief), solved for p_1:
    p_1 = (A_p v + C_t p_c + K_r p_relief) / (K_r + C_t); at 20 mm/s p_L = 247.82 bar.
    """
    p_1 = (A_P * v + C_T * P_CHARGE + K_RELIEF * P_RELIEF) / (K_RELIEF + C_T)
    return (p_1 - P_CHARGE) / BAR


def ideal_build_time(p_from=P_INITIAL, p_to=100 * BAR, v=SLIDE_SPEED, x0=0.0, dt=1e-5):
    """Time for p_L to rise from ``p_from`` to ``p_to`` with the pump stopped at once.

    Reduced model: the piston follows the slide except for the contact spring's
    compression F/K, so x_p' = v - A_p p_L' / K, and
    p_L' = beta_e / V_1(x_p) (A_p x_p' - C_t p_L). Solved for p_L':
    p_L' = beta_e (A_p v - C_t p_L) / (V_1 + beta_e A_p^2 / K), integrated by Euler at
    ``dt``, from the piston position ``x0``. From 10 to 100 bar at 20 mm/s: 0.1657 s
    from x0 = 0, 0.154 s from x0 = 20 mm (where E1's step finds it: the smaller
    chamber builds faster). The full plant adds the few
    milliseconds the drive needs to stop the pump (42 A limit: 63 N m on 4e-3 kg m^2
    stops 68 rad/s in ~5 ms, during which it still passes about half its flow).
    """
    p, x, t = p_from, x0, 0.0
    while p < p_to:
        v1 = V_DEAD + A_P * (STROKE - x)
        dp = BETA_E * (A_P * v - C_T * p) / (v1 + BETA_E * A_P**2 / K_CONTACT)
        x += (v - A_P * dp / K_CONTACT) * dt
        p += dp * dt
        t += dt
    return t


def read_csv(path):
    """A result CSV in fmpy's layout (cosim's ``--output``): ``{column name: float array}``.

    cosim writes every double in its shortest round-trip form, so parsing gives back
    the very doubles the FMUs returned; comparisons against it can be exact.
    """
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, values = rows[0], np.array(rows[1:], dtype=np.float64)
    return {name: values[:, j] for j, name in enumerate(header)}
