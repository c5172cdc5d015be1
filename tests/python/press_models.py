"""Press-slide models "from another tool" and the masters that compose them with the
plant and the controller (test_press_composition.py).

Two press motions, each written once as a plain function of time that imports only
``math``: the same source is the body of a pythonfmu FMU (built at test time) and the
Python reference the tests compare the FMUs' outputs with. Both give the slide in the
press's own frame: ``z`` measured downward from the press's top dead centre (TDC), so
the cushion's frame (0 at the cushion's top, downward positive) is ``z - D`` with ``D``
the depth of the cushion's top below TDC.

The runners below (cosim, an fmpy FMU2Slave loop doing cosim's calls, libcosim, Ecos)
each return ``{"component.variable": values}`` in the layout of cosim's CSV, at t_0 ..
t_N (libcosim: t_1 .. t_N). The pythonfmu FMUs need the Python C API in the host:
libcosim, Ecos and fmpy load them into this interpreter, cosim gets libpython through
LD_PRELOAD.
"""

import inspect
import math
import os
import subprocess
import sys
import sysconfig
from ctypes.util import find_library
from pathlib import Path

import numpy as np


# --- The press motions (plain functions; their source goes into the FMUs) --------------


def servo_motion(t, delay, approach_speed, draw_start, draw_speed, bdc, dwell, return_speed, blend):
    """A servo press's slide, press frame: (z, v) at time t.

    At rest at TDC (z = 0) for ``delay`` s, then: fast approach at ``approach_speed``,
    slowing to ``draw_speed`` so as to reach it at ``draw_start``; the draw at that speed
    down to ``bdc``; a dwell of ``dwell`` s at BDC; the fast return at ``return_speed``
    back to TDC, where it stays. Each change of speed is a half-cosine blend of
    ``blend`` s, so the velocity is continuous (the position C1) and every segment's
    travel is exact: a blend from v0 to v1 travels blend (v0 + v1) / 2.
    """
    b = blend
    hold_approach = (draw_start - b * approach_speed / 2 - b * (approach_speed + draw_speed) / 2) / approach_speed
    hold_draw = (bdc - draw_start - b * draw_speed / 2) / draw_speed
    hold_return = (bdc - b * return_speed) / return_speed
    if min(hold_approach, hold_draw, hold_return) < 0:
        raise ValueError("servo_motion: the blends are longer than the travel they belong to")
    segments = [
        (delay, 0.0, 0.0),
        (b, 0.0, approach_speed),
        (hold_approach, approach_speed, approach_speed),
        (b, approach_speed, draw_speed),
        (hold_draw, draw_speed, draw_speed),
        (b, draw_speed, 0.0),
        (dwell, 0.0, 0.0),
        (b, 0.0, -return_speed),
        (hold_return, -return_speed, -return_speed),
        (b, -return_speed, 0.0),
    ]
    z, start = 0.0, 0.0
    for duration, v0, v1 in segments:
        tau = t - start
        if tau < duration:
            if v0 == v1:
                return z + v0 * tau, v0
            s = math.pi * tau / duration
            return (z + v0 * tau + (v1 - v0) / 2 * (tau - duration / math.pi * math.sin(s)),
                    v0 + (v1 - v0) * (1 - math.cos(s)) / 2)
        z += duration * (v0 + v1) / 2
        start += duration
    # Back at TDC: the travel down and the travel up are equal by construction.
    return 0.0, 0.0


def crank_motion(t, radius, rod_length, crank_speed, start_angle):
    """A slider-crank press's slide, press frame: (z, v) at time t.

    Crank angle theta = start_angle + omega t (degrees and rpm as given, 0 at TDC);
    z = r (1 - cos theta) + l - sqrt(l^2 - r^2 sin^2 theta), the exact slider-crank
    geometry, and v its time derivative.
    """
    omega = crank_speed * 2 * math.pi / 60
    theta = math.radians(start_angle) + omega * t
    s, c = math.sin(theta), math.cos(theta)
    root = math.sqrt(rod_length**2 - (radius * s) ** 2)
    z = radius * (1 - c) + rod_length - root
    v = omega * (radius * s + radius**2 * s * c / root)
    return z, v


#: Each press: its motion function and its parameters' values as the tests use them.
#: Servo: TDC to the cushion's top D = 0.180 m, approach at 0.3 m/s, draw at 40 mm/s
#: from 5 mm above the cushion to 40 mm into its stroke, 0.1 s dwell, return at 0.3 m/s.
#: Crank: 0.1 m radius, 0.4 m rod (ratio 0.25), 8 rpm from 90 deg; BDC at z = 0.2 m,
#: the cushion's top at D = 0.172 m, so the draw is 28 mm deep.
PRESSES = {
    "ServoPress": dict(
        motion=servo_motion,
        offset=0.180,
        parameters=dict(delay=0.1, approach_speed=0.3, draw_start=0.175, draw_speed=0.04, bdc=0.220, dwell=0.1,
                        return_speed=0.3, blend=0.08),
        description="Servo press slide: fast approach, 40 mm/s draw, dwell, fast return",
    ),
    "CrankPress": dict(
        motion=crank_motion,
        offset=0.172,
        parameters=dict(radius=0.1, rod_length=0.4, crank_speed=8.0, start_angle=90.0),
        description="Slider-crank press slide",
    ),
}

FMU_CLASS = '''

class {name}(Fmi2Slave):
    """{description}; outputs the slide in the press's frame (downward from TDC) less
    frame_offset."""

    author = "die-cushion tests"
    description = "{description}"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.t = 0.0
{assignments}
        self.frame_offset = 0.0
        for name in {names!r} + ["frame_offset"]:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        # Outputs are computed from the time on every read, so they are right in
        # initialization mode too (a master reads them there).
        self.register_variable(Real("position", causality=Fmi2Causality.output,
                                    getter=lambda: self.motion()[0] - self.frame_offset))
        self.register_variable(Real("velocity", causality=Fmi2Causality.output,
                                    getter=lambda: self.motion()[1]))

    def motion(self):
        return {function}(self.t, {arguments})

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.t = start_time

    def do_step(self, current_time, step_size):
        self.t = current_time + step_size
        return True
'''


def press_source(name):
    """The pythonfmu script of press ``name``: its motion function and an Fmi2Slave."""
    press = PRESSES[name]
    names = list(press["parameters"])
    body = FMU_CLASS.format(
        name=name,
        description=press["description"],
        assignments="\n".join(f"        self.{n} = {v!r}" for n, v in press["parameters"].items()),
        names=names,
        function=press["motion"].__name__,
        arguments=", ".join(f"self.{n}" for n in names),
    )
    header = "import math\n\nfrom pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real\n\n\n"
    return header + inspect.getsource(press["motion"]) + body


def build_press_fmu(name, directory):
    """``<directory>/fmu/<name>.fmu``, built by ``python -m pythonfmu build``."""
    directory = Path(directory)
    (directory / f"{name}.py").write_text(press_source(name))
    run = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", f"{name}.py", "-d", "fmu"],
                         cwd=directory, capture_output=True, text=True, timeout=120)
    fmu = directory / "fmu" / f"{name}.fmu"
    if run.returncode != 0 or not fmu.is_file():
        raise RuntimeError(f"pythonfmu build of {name} failed:\n{run.stdout}{run.stderr}")
    return fmu


def press_reference(name, times, frame_offset=0.0):
    """The press's (position, velocity) at ``times`` from its Python function."""
    press = PRESSES[name]
    zv = np.array([press["motion"](t, **press["parameters"]) for t in times])
    return zv[:, 0] - frame_offset, zv[:, 1]


def libpython():
    """The shared libpython of this interpreter, else the system's of the same version
    (None when there is neither); a non-Python host needs it preloaded for pythonfmu."""
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    names = [sysconfig.get_config_var("LDLIBRARY"), sysconfig.get_config_var("INSTSONAME")]
    for candidate in [Path(libdir) / n for n in names if n and ".so" in n]:
        if candidate.is_file():
            return str(candidate)
    return find_library(f"python{version}")


# --- The composed system as an SSP file -------------------------------------------------

NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
      'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" '
      'xmlns:cosim="urn:diecushion:cosim"')


def ssv(value):
    """One ``ssv`` value element; bool before int (bool is an int in Python)."""
    if isinstance(value, bool):
        return f'<ssv:Boolean value="{"true" if value else "false"}"/>'
    if isinstance(value, int):
        return f'<ssv:Integer value="{value}"/>'
    return f'<ssv:Real value="{value!r}"/>'


def system_ssd(name, sources, parameters, connections, stop_time, step, outputs=None):
    """An SSD of one flat system.

    ``sources``: {component: FMU file name}; ``parameters``: {component: {variable:
    value}}, one inline ParameterSet per component, named ``name`` (Ecos applies sets
    by name); ``connections``: (from, output, to, input, offset or None), where an
    offset becomes an ``ssc:LinearTransformation`` with factor 1; ``outputs``: {component:
    {output: "Real" or "Integer"}} declared besides (fmpy.ssp records only declared
    connectors). Every connection's ends are declared connectors (libcosim requires
    it); the prefixes are the standard ones (libcosim and Ecos match prefixes
    literally)."""
    kinds = {c: {} for c in sources}
    for a, out, b, inp, _ in connections:
        kinds[a][out] = ("output", "Real")
        kinds[b][inp] = ("input", "Real")
    for component, declared in (outputs or {}).items():
        for n, kind in declared.items():
            kinds[component].setdefault(n, ("output", kind))
    elements = []
    for component, source in sources.items():
        connectors = "".join(f'<ssd:Connector name="{n}" kind="{k}"><ssc:{kind}/></ssd:Connector>'
                             for n, (k, kind) in kinds[component].items())
        values = "".join(f'<ssv:Parameter name="{n}">{ssv(v)}</ssv:Parameter>'
                         for n, v in parameters.get(component, {}).items())
        bindings = (f'<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
                    f'<ssv:ParameterSet version="1.0" name="{name}"><ssv:Parameters>{values}</ssv:Parameters>'
                    f'</ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>'
                    if values else "")
        elements.append(f'<ssd:Component name="{component}" type="application/x-fmu-sharedlibrary" '
                        f'source="resources/{source}"><ssd:Connectors>{connectors}</ssd:Connectors>{bindings}'
                        f'</ssd:Component>')
    links = []
    for a, out, b, inp, offset in connections:
        transform = f'<ssc:LinearTransformation factor="1.0" offset="{offset!r}"/>' if offset is not None else ""
        links.append(f'<ssd:Connection startElement="{a}" startConnector="{out}" endElement="{b}" '
                     f'endConnector="{inp}">{transform}</ssd:Connection>')
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription {NS} version="1.0" '
            f'name="{name}"><ssd:System name="{name}"><ssd:Elements>{"".join(elements)}</ssd:Elements>'
            f'<ssd:Connections>{"".join(links)}</ssd:Connections></ssd:System>'
            f'<ssd:DefaultExperiment startTime="0.0" stopTime="{stop_time!r}"><ssd:Annotations>'
            f'<ssc:Annotation type="org.diecushion.cosim"><cosim:FixedStepMaster stepSize="{step!r}"/></ssc:Annotation>'
            f'<ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm>'
            f'<osp:FixedStepAlgorithm baseStepSize="{step!r}"/></osp:Algorithm></ssc:Annotation>'
            f'</ssd:Annotations></ssd:DefaultExperiment></ssd:SystemStructureDescription>\n')


# --- Masters ---------------------------------------------------------------------------


def typed_set(fmu, variable, value):
    """Set one variable of an FMU2Slave by its model-description type."""
    if variable.type == "Real":
        fmu.setReal([variable.valueReference], [float(value)])
    elif variable.type == "Boolean":
        fmu.setBoolean([variable.valueReference], [bool(value)])
    else:
        fmu.setInteger([variable.valueReference], [int(value)])


def typed_get(fmu, variable):
    """Read one variable of an FMU2Slave as a float."""
    if variable.type == "Real":
        return fmu.getReal([variable.valueReference])[0]
    if variable.type == "Boolean":
        return float(fmu.getBoolean([variable.valueReference])[0])
    return float(fmu.getInteger([variable.valueReference])[0])


class Fmu2Loop:
    """A hand-written fmpy FMU2Slave master doing what cosim does (tools/cosim master.rs):
    values set after instantiation, setupExperiment(0, stop), initialization mode with
    the connections propagated until they settle (at most once per component plus one),
    then at each t_k = k h (computed, not accumulated): read every connected output, set
    every input (through the connection's offset), record, doStep(t_k, h).

    ``functions`` are components that are not FMUs: {name: f(t) -> {output: value}},
    read at each communication point like an FMU's outputs (a press written in Python)."""

    def __init__(self, fmus, parameters, connections, functions=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.components = {}
        for name, path in fmus.items():
            md = read_model_description(str(path), validate=False)
            unzipdir = extract(str(path))
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                            modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
            self.components[name] = (fmu, {v.name: v for v in md.modelVariables}, unzipdir)
        self.parameters = parameters
        self.connections = connections
        self.functions = functions or {}
        self.t = 0.0

    def variable(self, path):
        component, _, name = path.partition(".")
        fmu, variables, _ = self.components[component]
        return fmu, variables[name]

    def get(self, path):
        """The value of ``component.variable`` now, from an FMU or a function."""
        component, _, name = path.partition(".")
        if component in self.functions:
            return float(self.functions[component](self.t)[name])
        return typed_get(*self.variable(path))

    def propagate(self):
        values = [self.get(f"{a}.{out}") for a, out, _, _, _ in self.connections]
        for (_, _, b, inp, offset), value in zip(self.connections, values):
            typed_set(*self.variable(f"{b}.{inp}"), value + offset if offset is not None else value)
        return values

    def run(self, stop_time, step, record):
        import shutil

        steps = round(stop_time / step)
        for name, (fmu, variables, _) in self.components.items():
            fmu.instantiate()
            for n, v in self.parameters.get(name, {}).items():
                typed_set(fmu, variables[n], v)
            fmu.setupExperiment(startTime=0.0, stopTime=stop_time)
            fmu.enterInitializationMode()
        settled = None
        for _ in range(len(self.components) + 1):
            values = self.propagate()
            if values == settled:
                break
            settled = values
        for fmu, _, _ in self.components.values():
            fmu.exitInitializationMode()
        rows = []
        for k in range(steps + 1):
            t = self.t = k * step
            self.propagate()
            rows.append([t] + [self.get(p) for p in record])
            if k == steps:
                break
            for fmu, _, _ in self.components.values():
                fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        for fmu, _, unzipdir in self.components.values():
            fmu.terminate()
            fmu.freeInstance()
            shutil.rmtree(unzipdir, ignore_errors=True)
        rows = np.array(rows)
        return {"time": rows[:, 0], **{p: rows[:, j + 1] for j, p in enumerate(record)}}


def run_cosim_master(exe, ssp, out, record):
    """cosim run of an archive recording ``record``, with LD_PRELOAD of libpython (the
    pythonfmu press needs the Python C API in a non-Python host); returns its CSV as
    {column: values at t_0 .. t_N}."""
    from helpers import read_csv

    lib = libpython()
    if lib is None:
        raise AssertionError(f"no shared libpython{sys.version_info.major}.{sys.version_info.minor} to preload "
                             f"(Py_ENABLE_SHARED = {sysconfig.get_config_var('Py_ENABLE_SHARED')}): cosim cannot "
                             f"load a pythonfmu FMU without it")
    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    env["LD_PRELOAD"] = lib
    run = subprocess.run([exe, "run", str(ssp), "--output", str(out), "--record", ",".join(record)],
                         capture_output=True, text=True, timeout=300, env=env)
    if run.returncode != 0:
        raise AssertionError(f"cosim run {ssp} exited {run.returncode}:\n{run.stdout}{run.stderr}")
    return read_csv(out)


def run_libcosim(ssp, stop_time, step, record):
    """libcosimpy's CosimExecution.from_ssp_file on the archive, every ``record`` signal
    observed as a time series; returns t_1 .. t_N (libcosimpy 0.0.6 drops the last
    sample of a read that starts at step 0)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    step_ns = round(step * 1e9)
    n = round(stop_time / step)
    execution = CosimExecution.from_ssp_file(str(ssp))
    components = {p.partition(".")[0] for p in record}
    index = {c: execution.slave_index_from_instance_name(c) for c in components}
    variables = {c: {v.name.decode(): v for v in execution.slave_variables(i)} for c, i in index.items()}
    series = CosimObserver.create_time_series()
    assert execution.add_observer(observer=series)
    kinds = {}
    for p in record:
        c, _, name = p.partition(".")
        v = variables[c][name]
        kind = CosimVariableType(v.type)
        kinds[p] = kind
        assert series.start_time_series(index[c], v.reference, kind), p
    assert execution.simulate_until(target_time=n * step_ns), execution.status()
    result = {"time": np.arange(1, n + 1) * step}
    for p in record:
        c, _, name = p.partition(".")
        read = (series.time_series_real_samples if kinds[p] == CosimVariableType.REAL
                else series.time_series_integer_samples)
        _, steps, values = read(index[c], variables[c][name].reference, from_step=1, sample_count=n)
        assert list(steps) == list(range(1, n + 1)), p
        result[p] = np.asarray(values, dtype=float)
    return result


def run_ecos(ecospy, ssp, parameter_set, stop_time, step, record, types):
    """ecospy's EcosSimulation on the archive, initialized with the parameter set
    ``parameter_set``, stepped to the stop time; returns t_0 .. t_N."""
    sim = ecospy.EcosSimulation(ssp_path=str(ssp), step_size=step)
    n = round(stop_time / step)
    getters = {p: (sim.get_integer if types.get(p) == "Integer" else sim.get_real) for p in record}
    identifiers = {p: p.replace(".", "::", 1) for p in record}
    try:
        sim.init(parameter_set=parameter_set)
        rows = [[float(getters[p](identifiers[p])) for p in record]]
        for _ in range(n):
            sim.step(1)
            rows.append([float(getters[p](identifiers[p])) for p in record])
        sim.terminate()
    finally:
        sim.free()
    rows = np.array(rows)
    return {"time": np.arange(n + 1) * step, **{p: rows[:, j] for j, p in enumerate(record)}}
