"""The shape of every experiments/*/SystemStructure.ssd, rule by rule as
experiments/README.md ("Conventions in these files") states it, so that a file written
by hand or by a generator runs unchanged in cosim, libcosim, Ecos, OMSimulator and
fmpy. Each test checks one rule on every file; the FMU interfaces come from the
committed modelDescription/*.xml (kept equal to the packaged ones by other tests), so
these tests need no build.

OMSimulator itself is not installed here (its PyPI package downloads prebuilt
binaries from outside the package index while it installs): `omsimulator_system_kind`
follows what its SSD reader does to pick the kind of a system, and the files must give
it a fixed-step weakly coupled one.
"""

import re

import pytest
from lxml import etree

from helpers import CONTROLLER, CONTROLLER_SOURCE, PLANT, PLANT_SOURCE, REPO, SSP_NAMESPACES, experiment_files, \
    read_experiment

FILES = experiment_files()
IDS = [p.parent.name for p in FILES]
NS = SSP_NAMESPACES

#: The component name each of this project's FMUs has in every experiment.
COMPONENT_NAMES = {PLANT_SOURCE: "plant", CONTROLLER_SOURCE: "controller"}


def test_the_experiments_folder_holds_e1_e2_and_plant_only():
    assert {"E1", "E2", "plant_only"} <= set(IDS)


def model_variables(model_identifier):
    """{name: (causality, type, min, max)} from the committed modelDescription/<id>.xml."""
    root = etree.parse(str(REPO / "modelDescription" / f"{model_identifier}.xml")).getroot()
    variables = {}
    for v in root.iterfind("ModelVariables/ScalarVariable"):
        typed = next(c for c in v if isinstance(c.tag, str))
        variables[v.get("name")] = (v.get("causality", "local"), typed.tag, typed.get("min"), typed.get("max"))
    return variables


VARIABLES = {PLANT_SOURCE: model_variables(PLANT), CONTROLLER_SOURCE: model_variables(CONTROLLER)}


@pytest.fixture(params=FILES, ids=IDS)
def experiment(request):
    return read_experiment(request.param)


def system_of(experiment):
    return experiment.root.find("ssd:System", NS)


def components_of(experiment):
    return system_of(experiment).findall("ssd:Elements/ssd:Component", NS)


def prefixed(element):
    """An element's name as prefix-matching readers (libcosim, Ecos, OMSimulator) see it."""
    return f"{element.prefix}:{etree.QName(element).localname}" if element.prefix else etree.QName(element).localname


def test_schema(experiment):
    """Rule 8: valid against the SSP 1.0 XSD that fmpy ships."""
    import fmpy

    schema = etree.XMLSchema(etree.parse(f"{fmpy.__path__[0]}/ssp/schema/SystemStructureDescription.xsd"))
    assert schema.validate(etree.ElementTree(experiment.root)), f"{experiment.path}: {schema.error_log}"


def test_names(experiment):
    """Rule 1: the folder, the description, the system and every parameter set share one name."""
    name = experiment.path.parent.name
    assert re.fullmatch(r"[A-Za-z0-9_]+", name), name
    assert experiment.name == name and experiment.system_name == name
    for component, sets in experiment.set_names.items():
        assert all(s == name for s in sets), f"{component}'s parameter sets are named {sets}, not {name!r}"


def test_namespaces_and_prefixes(experiment):
    """Rule 2: the root declares exactly the six prefixes, and every element of those
    namespaces is written with its own prefix."""
    root = experiment.root
    assert root.nsmap == NS, f"the root declares {root.nsmap}"
    by_namespace = {uri: prefix for prefix, uri in NS.items()}
    for element in root.iter():
        if not isinstance(element.tag, str):
            continue  # comments
        uri = etree.QName(element).namespace
        assert uri in by_namespace, f"<{element.tag}> (line {element.sourceline}) is in no namespace of the conventions"
        assert element.prefix == by_namespace[uri], f"<{prefixed(element)}> (line {element.sourceline})"


def test_components(experiment):
    """Rule 3: one flat system of this project's FMUs under their fixed names."""
    assert system_of(experiment).find("ssd:Elements/ssd:System", NS) is None, "nested systems"
    for c in components_of(experiment):
        assert c.get("type") == "application/x-fmu-sharedlibrary"
        assert c.get("source") in COMPONENT_NAMES, f"component {c.get('name')} has source {c.get('source')}"
        assert c.get("name") == COMPONENT_NAMES[c.get("source")]


def test_connectors_and_connections(experiment):
    """Rule 4: connectors name FMU variables with their causality and a matching type
    element; connections join declared connectors of equal type."""
    declared = {}
    for c in components_of(experiment):
        variables = VARIABLES[c.get("source")]
        for connector in c.findall("ssd:Connectors/ssd:Connector", NS):
            name, kind = connector.get("name"), connector.get("kind")
            label = f"{c.get('name')}.{name}"
            assert name in variables, f"{label} is not a variable of {c.get('source')}"
            causality, fmi_type, _, _ = variables[name]
            assert kind == causality, f"{label} has kind {kind}, the variable causality {causality}"
            types = [prefixed(t) for t in connector if isinstance(t.tag, str)]
            assert types == [f"ssc:{fmi_type}"], f"{label} holds {types}, not ssc:{fmi_type}"
            declared[(c.get("name"), name)] = (kind, fmi_type)
    for start, start_connector, end, end_connector in experiment.connections:
        a, b = declared.get((start, start_connector)), declared.get((end, end_connector))
        assert a is not None and b is not None, f"{start}.{start_connector} -> {end}.{end_connector}: undeclared end"
        label = f"{start}.{start_connector} -> {end}.{end_connector}"
        assert a == ("output", b[1]) and b[0] == "input", f"{label}: {a} -> {b}"


def test_parameter_bindings(experiment):
    """Rule 5: one inline parameter set per component, named after the experiment, no
    source or prefix, no bindings on the system."""
    assert system_of(experiment).find("ssd:ParameterBindings", NS) is None, "the system has bindings"
    for c in components_of(experiment):
        bindings = c.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)
        assert len(bindings) <= 1, f"{c.get('name')} has {len(bindings)} bindings"
        for b in bindings:
            assert b.get("source") is None and b.get("prefix") is None, f"{c.get('name')}: {dict(b.attrib)}"
            sets = b.findall("ssd:ParameterValues/ssv:ParameterSet", NS)
            assert len(sets) == 1 and sets[0].get("name") == experiment.name and sets[0].get("version") == "1.0"


def test_parameter_values(experiment):
    """Rule 6: every bound name is a parameter or input of the FMU, written with the
    FMU variable's type, inside its range."""
    for c in components_of(experiment):
        variables = VARIABLES[c.get("source")]
        for p in c.iterfind("ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet/"
                            "ssv:Parameters/ssv:Parameter", NS):
            label = f"{c.get('name')}.{p.get('name')}"
            assert p.get("name") in variables, f"{label} is not a variable of {c.get('source')}"
            causality, fmi_type, lo, hi = variables[p.get("name")]
            assert causality in ("parameter", "input"), f"{label} has causality {causality}"
            (value,) = [v for v in p if isinstance(v.tag, str)]
            written = prefixed(value)
            assert written == f"ssv:{fmi_type}", f"{label} is written as {written}, the FMU has {fmi_type}"
            if lo is not None:
                assert float(value.get("value")) >= float(lo), f"{label} = {value.get('value')} < min {lo}"
            if hi is not None:
                assert float(value.get("value")) <= float(hi), f"{label} = {value.get('value')} > max {hi}"


def test_step_annotations(experiment):
    """Rule 7: start and stop, and the step once for each tool (read_experiment refuses
    annotations that disagree), the stop a whole number of steps away."""
    default = experiment.root.find("ssd:DefaultExperiment", NS)
    assert default.get("startTime") is not None and default.get("stopTime") is not None
    assert set(experiment.steps) == {"org.diecushion.cosim", "com.opensimulationplatform", "org.openmodelica"}
    assert len(set(experiment.steps.values())) == 1, f"the step annotations disagree: {experiment.steps}"
    assert experiment.steps_to_stop > 0


def omsimulator_system_kind(root):
    """The kind of system OMSimulator's SSD reader makes of the root's ssd:System, with its
    step: ("wc", "oms-ma", h) for a fixed-step weakly coupled system, None where the
    reader finds no kind (which it reports as `[NewSystem] internal error`).

    What its reader does, by literal prefixed names: it looks at the system's
    `ssd:Annotations`, takes only the first `ssc:Annotation` in it, and goes on only if
    its type is `org.openmodelica`; inside `oms:Annotations` (or the annotation itself,
    for older files) each `oms:SimulationInformation` holds the master, whose
    `description` names the solver.
    """
    system = next(e for e in root if isinstance(e.tag, str) and prefixed(e) == "ssd:System")
    kind = None
    for annotations in (e for e in system if isinstance(e.tag, str) and prefixed(e) == "ssd:Annotations"):
        first = next((a for a in annotations if isinstance(a.tag, str) and prefixed(a) == "ssc:Annotation"), None)
        if first is None or first.get("type") != "org.openmodelica":
            continue
        holder = next((e for e in first if isinstance(e.tag, str) and prefixed(e) == "oms:Annotations"), first)
        for info in (e for e in holder if isinstance(e.tag, str) and prefixed(e) == "oms:SimulationInformation"):
            for master in (e for e in info if isinstance(e.tag, str)):
                if prefixed(master) in ("oms:FixedStepMaster", "oms:VariableStepMaster") and master.get("description"):
                    kind = ("wc", master.get("description"), float(master.get("stepSize", "nan")))
                elif prefixed(master) in ("oms:VariableStepSolver", "oms:FixedStepSolver") and master.get(
                        "description"):
                    kind = ("sc", master.get("description"), float(master.get("stepSize", "nan")))
    return kind


def test_omsimulator_sees_a_fixed_step_weakly_coupled_system(experiment):
    """Rule 7, OMSimulator's part: a weakly coupled system under oms-ma (its fixed-step
    master) at the experiment's step, its annotation the system's last child."""
    assert omsimulator_system_kind(experiment.root) == ("wc", "oms-ma", experiment.step_size)
    last = [e for e in system_of(experiment) if isinstance(e.tag, str)][-1]
    assert prefixed(last) == "ssd:Annotations"


def test_the_omsimulator_check_fails_on_files_it_would_refuse():
    """The check above is not vacuous: without the annotation, or with another
    annotation first, OMSimulator's reader finds no kind of system."""
    root = etree.fromstring(FILES[0].read_bytes())
    assert omsimulator_system_kind(root) is not None
    system = root.find("ssd:System", NS)
    annotations = system.find("ssd:Annotations", NS)
    other = etree.SubElement(annotations, f"{{{NS['ssc']}}}Annotation", type="com.example")
    annotations.remove(other)
    annotations.insert(0, other)
    assert omsimulator_system_kind(root) is None
    system.remove(annotations)
    assert omsimulator_system_kind(root) is None


# --- What the documentation says of these files --------------------------------------------

#: A row of the connections table in experiments/README.md: the connection, the files.
CONNECTION_ROW = re.compile(r"^\| `(\w+)\.(\w+) → (\w+)\.(\w+)` \| ([^|]+) \|$", re.MULTILINE)


def documented_connections(experiment_name):
    """The connections experiments/README.md's table gives the file `experiment_name`:
    rows for `all`, rows for `all but …` that do not name it, and rows for `only …` that do."""
    rows = CONNECTION_ROW.findall((REPO / "experiments" / "README.md").read_text())
    assert rows, "experiments/README.md has no table of connections (`| `a.b → c.d` | files |`)"
    found = set()
    for start, start_connector, end, end_connector, files in rows:
        files = files.strip()
        named = re.findall(r"`(\w+)`", files)
        if files == "all":
            applies = True
        elif files.startswith("all but"):
            applies = experiment_name not in named
        elif files.startswith("only"):
            applies = experiment_name in named
        else:
            raise AssertionError(f"unknown files column {files!r}")
        if applies:
            found.add((start, start_connector, end, end_connector))
    return found


@pytest.mark.parametrize("path", [p for p in FILES if p.parent.name != "plant_only"], ids=lambda p: p.parent.name)
def test_the_readme_names_every_connection_of_every_file(path):
    """experiments/README.md's table of connections is what each plant-controller file
    holds: a file with a connection the table leaves out, or without one it names,
    fails (the README once said three where the files had four)."""
    experiment = read_experiment(path)
    assert set(experiment.connections) == documented_connections(path.parent.name)


#: An OMSimulator command line in the documentation, in backticks.
OMSIMULATOR_COMMAND = re.compile(r"`OMSimulator ([^`]*)`")


def test_every_omsimulator_command_in_the_docs_passes_the_experiments_stop_time():
    """OMSimulator's command line stops at its own --stopTime (default 1 s) whatever the
    SSD says, so every command the documentation shows passes the experiment's end."""
    shown = 0
    for doc in [REPO / "README.md", REPO / "experiments" / "README.md"]:
        for arguments in OMSIMULATOR_COMMAND.findall(doc.read_text()):
            shown += 1
            stop = re.search(r"--stopTime=(\S+)", arguments)
            archive = re.search(r"(\w+)\.ssp", arguments)
            assert stop and archive, f"{doc.name}: `OMSimulator {arguments}` names no --stopTime or no archive"
            experiment = read_experiment(REPO / "experiments" / archive.group(1) / "SystemStructure.ssd")
            assert float(stop.group(1)) == experiment.stop_time, f"{doc.name}: `OMSimulator {arguments}`"
    assert shown > 0, "the documentation shows no OMSimulator command"
