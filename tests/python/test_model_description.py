"""The packaged modelDescription.xml of both FMUs as checkers and strict importers read
it: fmutool's schema and semantic checks (FMUComplianceChecker is not on any package
index), a DefaultExperiment tolerance, a generation tool and date, and InitialUnknowns
whose dependencies leave no algebraic loop between plant and controller at
initialization in any experiment, with the input dependencies they leave out checked
against the FMUs' binaries."""

import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from helpers import CONTROLLER_SOURCE, PLANT_SOURCE, closed_loop_experiments, experiment_files, read_experiment

FMUTOOL = Path(sys.executable).parent / "fmutool"


@pytest.fixture(scope="module")
def packaged(plant_fmu, controller_fmu):
    """{source as the experiments write it: (path of the .fmu, its model description)}."""
    return {source: (path, read_model_description(path)) for source, path in
            [(PLANT_SOURCE, plant_fmu), (CONTROLLER_SOURCE, controller_fmu)]}


def fmutool_check(fmu):
    """fmutool -check on an FMU: (exit code, the problems it reports, its whole output)."""
    run = subprocess.run([str(FMUTOOL), "-input", str(fmu), "-check"], capture_output=True, text=True, timeout=120)
    output = run.stdout + run.stderr
    problems = [line for line in output.splitlines() if re.match(r"\s*(ERROR|WARNING)", line)]
    return run.returncode, problems, output


@pytest.mark.parametrize("source", [PLANT_SOURCE, CONTROLLER_SOURCE])
def test_fmpy_sees_the_three_desktop_platforms(packaged, source):
    """What fmpy offers to run the FMU on, read from the archive as it decides."""
    from fmpy import supported_platforms
    assert sorted(supported_platforms(str(packaged[source][0]))) == ["darwin64", "linux64", "win64"]


@pytest.mark.parametrize("source", [PLANT_SOURCE, CONTROLLER_SOURCE])
def test_fmutool_check_finds_no_problem(packaged, source):
    """fmu-manipulation-toolbox's checks: the XSD of FMI 2.0, then the rules the XSD cannot
    express (causality/variability/initial combinations, start values, Outputs and the
    indices of every dependency)."""
    code, problems, output = fmutool_check(packaged[source][0])
    assert code == 0 and not problems, output
    assert "seems to be compliant with FMI-2.0" in output and "No semantic error" in output, output


def test_fmutool_check_reports_a_broken_dependency_kind(packaged, tmp_path):
    """The check above can fail: the same plant with a dependenciesKind that FMI 2.0
    does not define is reported, and fmutool exits non-zero."""
    original = Path(packaged[PLANT_SOURCE][0])
    broken = tmp_path / original.name
    with zipfile.ZipFile(original) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                assert b'dependenciesKind="dependent ' in data
                data = data.replace(b'dependenciesKind="dependent ', b'dependenciesKind="sometimes ', 1)
            dst.writestr(item, data)
    code, problems, output = fmutool_check(broken)
    assert code != 0 and any("sometimes" in p for p in problems), output


@pytest.mark.parametrize("source", [PLANT_SOURCE, CONTROLLER_SOURCE])
def test_header_has_tolerance_and_generation_tool_and_date(packaged, source):
    """FMUComplianceChecker warns without a DefaultExperiment tolerance. The generation
    tool names the layer's version and the date is fixed by the build (both FMUs come
    from the same layer, so they carry the same ones)."""
    md = packaged[source][1]
    assert float(md.defaultExperiment.tolerance) == 1e-4
    assert re.fullmatch(r"die-cushion fmi2 export layer \d+\.\d+\.\d+", md.generationTool), md.generationTool
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", md.generationDateAndTime), md.generationDateAndTime
    other = packaged[CONTROLLER_SOURCE if source == PLANT_SOURCE else PLANT_SOURCE][1]
    assert (md.generationTool, md.generationDateAndTime) == (other.generationTool, other.generationDateAndTime)


@pytest.mark.parametrize("source", [PLANT_SOURCE, CONTROLLER_SOURCE])
def test_every_initial_unknown_has_exact_dependencies(packaged, source):
    """Every InitialUnknown lists its knowns (no missing attribute, which would mean
    "depends on everything"), each with the kind "dependent", and only knowns of
    Initialization Mode: inputs and parameters."""
    md = packaged[source][1]
    assert md.initialUnknowns
    for unknown in md.initialUnknowns:
        name = unknown.variable.name
        assert unknown.dependencies is not None, f"{name}: no dependencies attribute"
        assert unknown.dependenciesKind == ["dependent"] * len(unknown.dependencies), name
        for known in unknown.dependencies:
            is_known = known.causality == "input" or (known.causality == "parameter" and known.initial == "exact")
            assert is_known, f"{name} lists {known.name}, which is not a known of Initialization Mode"
        # Every parameter is listed: the initial state is computed from all of them.
        parameters = {v.name for v in md.modelVariables if v.causality == "parameter"}
        assert parameters <= {k.name for k in unknown.dependencies}, name


def initial_input_dependencies(md):
    """{output: {inputs it depends on at initialization}} from a model description."""
    return {u.variable.name: {k.name for k in u.dependencies if k.causality == "input"} for u in md.initialUnknowns}


def find_loop(edges):
    """A cycle of a directed graph {node: {successors}} as a list of nodes, or None."""
    visiting, done = [], set()

    def visit(node):
        if node in done:
            return None
        if node in visiting:
            return visiting[visiting.index(node):] + [node]
        visiting.append(node)
        for successor in sorted(edges.get(node, ())):
            loop = visit(successor)
            if loop:
                return loop
        visiting.pop()
        done.add(node)
        return None

    for node in sorted(edges):
        loop = visit(node)
        if loop:
            return loop
    return None


@pytest.mark.parametrize("ssd", closed_loop_experiments(), ids=lambda p: p.parent.name)
def test_no_algebraic_loop_at_initialization(packaged, ssd):
    """The graph an importer builds at initialization: an edge from each input to every
    output of the same FMU that lists it, and from each connected output to the input
    it feeds. It has no cycle, so a strict master can order the exchange; with the
    standard's default for a missing list (every output depends on every input) the
    same connections do make one. (Within a step no output depends on an input at all:
    dependencies="" under Outputs.)"""
    experiment = read_experiment(ssd)

    def graph(dependencies_of):
        edges = {}
        for component, source in experiment.sources.items():
            for output, inputs in dependencies_of(packaged[source][1]).items():
                for i in inputs:
                    edges.setdefault((component, i), set()).add((component, output))
        for start, start_connector, end, end_connector in experiment.connections:
            edges.setdefault((start, start_connector), set()).add((end, end_connector))
        return edges

    def everything(md):
        inputs = {v.name for v in md.modelVariables if v.causality == "input"}
        return {u.variable.name: inputs for u in md.initialUnknowns}

    for source in set(experiment.sources.values()):
        assert all(u.dependencies == [] for u in packaged[source][1].outputs)
    loop = find_loop(graph(initial_input_dependencies))
    assert loop is None, "algebraic loop at initialization: " + " -> ".join(".".join(n) for n in loop)
    assert find_loop(graph(everything)) is not None


def initial_values(path, md, unzipdir, parameters, changed_input=None):
    """The initial unknowns of an FMU in Initialization Mode after setting ``parameters``
    (and, if given, one input to a new value): {name: value}."""
    var = {v.name: v for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="probe")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        for name, value in parameters.items():
            vr = [var[name].valueReference]
            if isinstance(value, bool):
                fmu.setBoolean(vr, [value])
            elif isinstance(value, int):
                fmu.setInteger(vr, [value])
            else:
                fmu.setReal(vr, [value])
        fmu.enterInitializationMode()
        if changed_input is not None:
            name, value = changed_input
            fmu.setReal([var[name].valueReference], [value])
        unknowns = [u.variable for u in md.initialUnknowns]
        values = {}
        for v in unknowns:
            get = {"Real": fmu.getReal, "Integer": fmu.getInteger, "Boolean": fmu.getBoolean}[v.type]
            values[v.name] = get([v.valueReference])[0]
        fmu.exitInitializationMode()
        fmu.terminate()
        return values
    finally:
        fmu.freeInstance()


@pytest.mark.parametrize("source", [PLANT_SOURCE, CONTROLLER_SOURCE])
def test_inputs_left_out_of_a_dependency_list_do_not_move_the_unknown(packaged, source, plant_unzipped,
                                                                      controller_unzipped):
    """What the layer leaves out of a list, checked on the packaged binary: setting an
    input in Initialization Mode moves none of the unknowns that do not list it. Tried
    from the FMU's defaults and from the parameter values of every experiment that
    uses the FMU, each input at three other values."""
    path, md = packaged[source]
    unzipdir = plant_unzipped if source == PLANT_SOURCE else controller_unzipped
    listed = initial_input_dependencies(md)
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    settings = [{}]
    for ssd in experiment_files():
        e = read_experiment(ssd)
        settings += [e.parameters[c] for c, s in e.sources.items() if s == source]
    moved_somewhere = set()
    for parameters in settings:
        reference = initial_values(path, md, unzipdir, parameters)
        for i in inputs:
            start = float(i.start)
            for value in (start + 1.0 + abs(start), start - 1.0 - abs(start) / 2, 10.0 * (abs(start) + 1.0)):
                changed = initial_values(path, md, unzipdir, parameters, (i.name, value))
                for name, before in reference.items():
                    if changed[name] != before:
                        assert i.name in listed[name], f"{name} moves with {i.name} = {value} but does not list it"
                        moved_somewhere.add((name, i.name))
    # Not vacuous: some listed dependencies do show in these runs.
    assert moved_somewhere
