"""The runs of a sweep, checked against what the scenarios offer before anything runs.

A plan is the list of runs (each one input line of the batch evaluator plus the design's
columns for its result row) and the scenario files they need. Every check happens here,
on the client, with the evaluator's ``describe``: an unknown parameter, a value outside
its variable's range, a scenario file that does not parse, an unknown strategy. So bad
input is a SweepError before a cluster is even contacted.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from typing import Any

from . import design
from .evaluator import Evaluator, SweepError

#: The variable kinds a range can vary.
NUMERIC = ("Real", "Integer", "Enumeration")


@dataclass
class Run:
    """One closed-loop run: what the evaluator gets, and the design's columns."""

    id: int
    scenario: str
    strategy: str
    seed: int
    parameters: dict[str, Any]
    columns: dict[str, Any]

    def request(self, scenario_path: str | None = None) -> dict:
        """The evaluator's input line, with the scenario given as ``scenario_path`` when
        the scenario is a file that lives elsewhere on the machine that runs it."""
        return {
            "id": self.id,
            "scenario": scenario_path or self.scenario,
            "strategy": self.strategy,
            "seed": self.seed,
            "parameters": self.parameters,
        }


@dataclass
class Plan:
    """The runs of a sweep and the files they need."""

    runs: list[Run]
    #: Scenario files by the name the runs give them (absolute paths on this machine);
    #: suite scenarios are built into the evaluator and need none.
    scenario_files: dict[str, str]
    #: The design's columns, in order (the varied parameters, or a study's own columns).
    design_columns: list[str]
    #: What produced the plan, for the output folder's manifest.
    about: dict = field(default_factory=dict)

    def digest(self) -> str:
        """A hash of every run: two plans with the same digest run the same lines."""
        h = hashlib.sha256()
        for r in self.runs:
            h.update(json.dumps([r.request(), r.columns], sort_keys=True).encode())
        return h.hexdigest()


class Catalog:
    """The settable variables of each scenario, from the evaluator's ``describe``."""

    def __init__(self, evaluator: Evaluator):
        self.evaluator = evaluator
        self._described: dict[str, dict] = {}

    def describe(self, scenario: str) -> dict:
        if scenario not in self._described:
            self._described[scenario] = self.evaluator.describe(scenario)
        return self._described[scenario]

    def file_of(self, scenario: str) -> str | None:
        """The absolute path of a file scenario, None for a suite name."""
        return None if self.describe(scenario)["suite"] else os.path.abspath(scenario)

    def variable(self, scenario: str, path: str) -> dict:
        """The variable ``component.variable`` of a scenario, or a SweepError that says
        which names come close."""
        d = self.describe(scenario)
        components = {c["name"]: c for c in d["components"]}
        matches = [c for c in components if path.startswith(c + ".")]
        if not matches:
            raise SweepError(
                f"unknown parameter {path!r} in scenario {scenario}: it must start with a component name "
                f"({', '.join(components)}) and a dot"
            )
        component = max(matches, key=len)
        name = path[len(component) + 1 :]
        variables = {v["name"]: v for v in components[component]["variables"]}
        if name not in variables:
            close = difflib.get_close_matches(name, variables, n=3)
            hint = f"; did you mean {', '.join(component + '.' + c for c in close)}?" if close else ""
            raise SweepError(f"unknown parameter {path!r} in scenario {scenario}: {component} has no parameter or input {name!r}{hint}")
        return variables[name]

    def check_value(self, scenario: str, path: str, value: Any) -> None:
        """A value its variable accepts: the right type, finite, within min and max."""
        v = self.variable(scenario, path)
        kind = v["kind"]
        if kind == "Boolean":
            if not isinstance(value, bool):
                raise SweepError(f"{path} is a Boolean; {value!r} is not true or false")
            return
        if kind == "String":
            return
        if kind == "Enumeration" and isinstance(value, str):
            return
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SweepError(f"{path} is a {kind}; {value!r} is not a number")
        if kind in ("Integer", "Enumeration") and not float(value).is_integer():
            raise SweepError(f"{path} is an {kind}; {value!r} is not a whole number")
        if kind in ("Integer", "Enumeration") and not -(2**31) <= value < 2**31:
            raise SweepError(f"{path} = {value!r} is outside the 32-bit range of an FMI Integer")
        if not math.isfinite(value):
            raise SweepError(f"{path} = {value!r} is not finite")
        if v["min"] is not None and value < v["min"]:
            raise SweepError(f"{path} = {value!r} is below its minimum {v['min']:g} ({scenario})")
        if v["max"] is not None and value > v["max"]:
            raise SweepError(f"{path} = {value!r} is above its maximum {v['max']:g} ({scenario})")

    def check_range(self, scenario: str, r: design.Range) -> bool:
        """A range its variable can take; returns whether the variable is an integer."""
        v = self.variable(scenario, r.path)
        if v["kind"] not in NUMERIC:
            raise SweepError(f"--vary {r.path}: a {v['kind']} cannot be varied over a range")
        for bound, name in ((r.lo, "lo"), (r.hi, "hi")):
            if v["min"] is not None and bound < v["min"]:
                raise SweepError(f"--vary {r.path}: {name} = {bound:g} is below the variable's minimum {v['min']:g}")
            if v["max"] is not None and bound > v["max"]:
                raise SweepError(f"--vary {r.path}: {name} = {bound:g} is above the variable's maximum {v['max']:g}")
        return v["kind"] != "Real"


def check_runs(catalog: Catalog, runs: list[Run]) -> dict[str, str]:
    """Check every run's scenario, strategy, seed and parameter values; returns the
    scenario files by name."""
    files: dict[str, str] = {}
    checked: set[tuple] = set()
    for r in runs:
        d = catalog.describe(r.scenario)
        if r.strategy not in d["strategies"]:
            raise SweepError(f"unknown strategy {r.strategy!r} (known: {', '.join(d['strategies'])})")
        path = catalog.file_of(r.scenario)
        if path is not None:
            files[r.scenario] = path
        for p, value in [("plant.noise_seed", r.seed), *r.parameters.items()]:
            key = (r.scenario, p, repr(value))
            if key not in checked:
                catalog.check_value(r.scenario, p, value)
                checked.add(key)
    return files


def sweep_plan(
    evaluator: Evaluator,
    scenarios: list[str],
    strategies: list[str],
    seeds: list[int],
    vary: list[design.Range],
    fixed: dict[str, Any],
    kind: str,
    points: int | None,
    levels: int,
    design_seed: int,
) -> Plan:
    """The runs of a designed sweep: every design point × scenario × strategy × seed, in
    that order (the design point slowest)."""
    if not scenarios:
        raise SweepError("no --scenario given")
    if len({r.path for r in vary}) != len(vary):
        raise SweepError("a parameter is varied twice")
    if overlap := {r.path for r in vary} & set(fixed):
        raise SweepError(f"{', '.join(sorted(overlap))} is both varied and set")
    catalog = Catalog(evaluator)
    integer = [False] * len(vary)
    for s in scenarios:
        catalog.describe(s)
        for i, r in enumerate(vary):
            integer[i] = catalog.check_range(s, r)
    points_ = design.scale(design.unit_design(kind, len(vary), points, levels, design_seed), vary, integer)
    runs = []
    for point in points_:
        for s in scenarios:
            for st in strategies:
                for seed in seeds:
                    runs.append(Run(len(runs), s, st, seed, {**fixed, **point}, dict(point)))
    files = check_runs(catalog, runs)
    about = {
        "kind": kind,
        "points": len(points_),
        "levels": levels if kind == "grid" else None,
        "design_seed": design_seed,
        "vary": [[r.path, r.lo, r.hi, r.log] for r in vary],
        "set": fixed,
        "scenarios": scenarios,
        "strategies": strategies,
        "seeds": seeds,
    }
    return Plan(runs, files, [r.path for r in vary], about)


def lines_plan(evaluator: Evaluator, requests: list[dict], about: dict | None = None) -> Plan:
    """The runs of explicit evaluator input lines (``--design-file``), each optionally
    with its own design columns under ``design``; the parameters become columns too."""
    runs = []
    columns: list[str] = []
    ids = set()
    # A line without a strategy or seed runs the evaluator's defaults; the rows name them.
    defaults = evaluator.schema()["defaults"]
    for k, q in enumerate(requests):
        if not isinstance(q, dict) or "scenario" not in q:
            raise SweepError(f"design line {k + 1}: not an object with a `scenario`")
        unknown = set(q) - {"id", "scenario", "strategy", "seed", "parameters", "design"}
        if unknown:
            raise SweepError(f"design line {k + 1}: unknown field(s) {', '.join(sorted(unknown))}")
        run_id = q.get("id", k)
        if not isinstance(run_id, int) or isinstance(run_id, bool) or run_id in ids:
            raise SweepError(f"design line {k + 1}: the id {run_id!r} is not a unique integer")
        ids.add(run_id)
        params = q.get("parameters") or {}
        if not isinstance(params, dict):
            raise SweepError(f"design line {k + 1}: `parameters` must be an object")
        own = q.get("design") or {}
        row_columns = {**own, **params}
        for c in row_columns:
            if c not in columns:
                columns.append(c)
        runs.append(Run(run_id, q["scenario"], q.get("strategy", defaults["strategy"]), q.get("seed", defaults["seed"]), params, row_columns))
    files = check_runs(Catalog(evaluator), runs)
    return Plan(runs, files, columns, about or {"kind": "lines", "runs": len(runs)})
