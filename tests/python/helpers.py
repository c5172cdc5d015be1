"""Numbers and small hand calculations the tests compare the FMU against.

The constants are SPEC section 2's parameter table, in SI units, written out here on
purpose rather than read from the modelDescription: a wrong default in the FMU must
make a test fail, not move the expectation with it.
"""

import csv
import math
import subprocess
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
    "contact_force",
    "pump_speed",
    "motor_torque",
    "motor_current",
    "pump_flow",
    "electrical_power",
    "slide_position", "mechanical_work", "electrical_energy",  # SPEC section 6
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


def run_cosim(exe, *args):
    """Run this workspace's ``cosim`` binary; a non-zero exit fails with its output."""
    run = subprocess.run([exe, *map(str, args)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, f"cosim {' '.join(map(str, args))} exited {run.returncode}:\n{run.stdout}{run.stderr}"
    return run


# --- The experiments' SSP files ----------------------------------------------------------

#: The folder of the SSP system descriptions, one ``<name>/SystemStructure.ssd`` each.
EXPERIMENTS_DIR = REPO / "experiments"

#: The prefixes the experiments must use, with their namespaces (experiments/README.md,
#: "Conventions in these files": libcosim, Ecos and OMSimulator match prefixes literally).
SSP_NAMESPACES = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "cosim": "urn:diecushion:cosim",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}

#: The FMU archive each of this project's components comes from.
PLANT_SOURCE = f"resources/{PLANT}.fmu"
CONTROLLER_SOURCE = f"resources/{CONTROLLER}.fmu"


def experiment_files():
    """Every ``experiments/<name>/SystemStructure.ssd``, sorted by name."""
    return sorted(EXPERIMENTS_DIR.glob("*/SystemStructure.ssd"))


def closed_loop_experiments():
    """The experiments whose system holds both the plant and the controller."""
    found = []
    for path in experiment_files():
        sources = set(read_experiment(path).sources.values())
        if {PLANT_SOURCE, CONTROLLER_SOURCE} <= sources:
            found.append(path)
    return found


def ssv_value(element):
    """The Python value of an ``ssv:Real``, ``ssv:Integer`` or ``ssv:Boolean`` element."""
    kind = element.tag.rpartition("}")[2]
    text = element.get("value")
    if kind == "Real":
        return float(text)
    if kind == "Integer":
        return int(text)
    if kind == "Boolean":
        if text not in ("true", "false", "1", "0"):
            raise ValueError(f"ssv:Boolean value {text!r} is neither true nor false")
        return text in ("true", "1")
    raise ValueError(f"ssv:{kind} values are not supported here (line {element.sourceline})")


class Experiment:
    """What an SSD says about one run: its components, their parameter values (as the
    bindings give them, ``prefix`` applied, ``.ssv`` files read), start, stop and step.

    ``path`` is a ``.ssd`` file or a ``.ssp`` archive. ``root`` is the parsed SSD
    (lxml), for the checks of the file's shape.
    """

    def __init__(self, path):
        import zipfile

        from lxml import etree

        self.path = Path(path)
        if zipfile.is_zipfile(self.path):
            with zipfile.ZipFile(self.path) as archive:
                files = {name: archive.read(name) for name in archive.namelist() if not name.endswith(".fmu")}
            read = files.__getitem__
            ssd = read("SystemStructure.ssd")
        else:
            base = self.path.parent

            def read(name):
                return (base / name).read_bytes()

            ssd = self.path.read_bytes()
        self.root = etree.fromstring(ssd)
        ns = SSP_NAMESPACES
        self.name = self.root.get("name")
        system = self.root.find("ssd:System", ns)
        self.system_name = system.get("name")
        self.sources = {c.get("name"): c.get("source") for c in system.findall("ssd:Elements/ssd:Component", ns)}

        #: {component: {variable: value}}, and the names of the sets each component has.
        self.parameters = {name: {} for name in self.sources}
        self.set_names = {name: [] for name in self.sources}

        def sets(element):
            for binding in element.findall("ssd:ParameterBindings/ssd:ParameterBinding", ns):
                prefix = binding.get("prefix", "")
                if binding.get("source") is not None:
                    found = [etree.fromstring(read(binding.get("source")))]
                else:
                    found = binding.findall("ssd:ParameterValues/ssv:ParameterSet", ns)
                for parameter_set in found:
                    values = {
                        prefix + p.get("name"): ssv_value(next(c for c in p if isinstance(c.tag, str)))
                        for p in parameter_set.findall("ssv:Parameters/ssv:Parameter", ns)
                    }
                    yield parameter_set.get("name"), values

        # Values bound on the system name their variables "component.variable".
        for _, values in sets(system):
            for qualified, value in values.items():
                component, _, variable = qualified.partition(".")
                self.parameters[component][variable] = value
        for component in system.findall("ssd:Elements/ssd:Component", ns):
            name = component.get("name")
            for set_name, values in sets(component):
                self.set_names[name].append(set_name)
                self.parameters[name].update(values)

        self.connections = [
            (c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
            for c in system.findall("ssd:Connections/ssd:Connection", ns)
        ]
        default = self.root.find("ssd:DefaultExperiment", ns)
        self.start_time = float(default.get("startTime", "0"))
        self.stop_time = float(default.get("stopTime"))
        #: The communication step as each tool's annotation gives it: {annotation type: step}.
        self.steps = {}
        for location, annotation_type, attribute in [
            ("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation[@type='org.diecushion.cosim']/cosim:FixedStepMaster",
             "org.diecushion.cosim", "stepSize"),
            ("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation[@type='com.opensimulationplatform']"
             "/osp:Algorithm/osp:FixedStepAlgorithm", "com.opensimulationplatform", "baseStepSize"),
            ("ssd:System/ssd:Annotations/ssc:Annotation[@type='org.openmodelica']"
             "/oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", "org.openmodelica", "stepSize"),
        ]:
            element = self.root.find(location, ns)
            if element is not None:
                self.steps[annotation_type] = float(element.get(attribute))

    @property
    def step_size(self):
        """The communication step; an error unless the step annotations agree on one."""
        distinct = set(self.steps.values())
        if len(distinct) != 1:
            raise ValueError(f"{self.path}: the step annotations give {self.steps or 'no step'}")
        return distinct.pop()

    @property
    def steps_to_stop(self):
        """The number of communication steps from start to stop."""
        n = round((self.stop_time - self.start_time) / self.step_size)
        assert abs(n * self.step_size - (self.stop_time - self.start_time)) < 1e-9, "stop time is not on the step grid"
        return n


def read_experiment(path):
    """The :class:`Experiment` of a ``.ssd`` file or a ``.ssp`` archive."""
    return Experiment(path)


def simulate_experiment(ssp, **options):
    """Run a packed experiment under fmpy with its ``ssd:ParameterBindings`` applied.

    ``fmpy.ssp.simulation.simulate_ssp`` ignores the bindings (and the step
    annotations), so on its own it runs the FMUs' defaults. This reads the values of
    every binding, the start and stop time and the communication step from the
    archive and hands them to ``simulate_ssp``; ``options`` override any of its
    arguments (``stop_time=1.0``, ``parameter_set=...``).
    """
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    experiment = read_experiment(ssp)
    values = [
        Parameter(name=f"{component}.{name}", value=value)
        for component, parameters in experiment.parameters.items()
        for name, value in parameters.items()
    ]
    arguments = dict(
        start_time=experiment.start_time,
        stop_time=experiment.stop_time,
        step_size=experiment.step_size,
        parameter_set=ParameterSet(name=experiment.name, parameters=values),
    )
    arguments.update(options)
    return simulate_ssp(str(ssp), **arguments)
