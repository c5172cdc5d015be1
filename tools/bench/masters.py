"""Times E1 under fmpy's and libcosim's masters for `cargo xtask bench`.

Started once by the bench with the packed E1 archive; after importing everything it
prints "ready <fmpy version> <libcosimpy version>", then runs one simulation per line read from stdin ("fmpy" or
"libcosim") and answers each with one line:

    result <master> <wall seconds> <steps> <final plant.pressure in bar>

or "error <master> <message>". The bench interleaves these requests with its runs of
our master, so all three are measured side by side. Each timed run goes from the
.ssp file to a finished run with its results in memory and the FMUs freed.
"""

import argparse
import sys
import time
from importlib.metadata import version

from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver


def bindings(ssp):
    """The SSD's parameter values as one `component.variable` ParameterSet.

    fmpy.ssp reads ssd:ParameterBindings but does not apply them; they go in as
    parameter_set. Values are converted here because fmpy's setter compares a Boolean
    with 0.0, which makes the string "false" true.
    """
    convert = {"Real": float, "Integer": int, "Boolean": lambda v: v in ("true", "1")}
    parameters = []
    for component in read_ssd(ssp).system.elements:
        for binding in component.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    parameters.append(Parameter(name=f"{component.name}.{p.name}", value=convert[p.type](p.value)))
    return ParameterSet(parameters=parameters)


def run_fmpy(args, parameters):
    start = time.perf_counter()
    # fmpy accumulates t += h while t < stop, which takes one step too many at a
    # stop time that is a whole number of steps: stop half a step early instead.
    result = simulate_ssp(args.ssp, stop_time=args.stop - args.step / 2, step_size=args.step,
                          parameter_set=parameters)
    wall = time.perf_counter() - start
    # One row per step, holding the values after it.
    return wall, len(result), float(result["plant.pressure"][-1])


def run_libcosim(args, _parameters):
    step_ns = round(args.step * 1e9)
    steps = round(args.stop / args.step)
    start = time.perf_counter()
    execution = CosimExecution.from_ssp_file(args.ssp)
    index = {name: execution.slave_index_from_instance_name(name) for name in ("plant", "controller")}
    variables = {name: {v.name.decode(): v for v in execution.slave_variables(i)} for name, i in index.items()}
    series = CosimObserver.create_time_series()
    last = CosimObserver.create_last_value()
    execution.add_observer(observer=series)
    execution.add_observer(observer=last)
    # Record what our master records, as a time series of every step.
    for signal in args.record.split(","):
        component, name = signal.split(".", 1)
        v = variables[component][name]
        series.start_time_series(index[component], v.reference, CosimVariableType(v.type))
    if not execution.simulate_until(target_time=steps * step_ns):
        raise RuntimeError(f"simulate_until failed: {execution.status()}")
    done = execution.status().current_time // step_ns
    pressure = last.last_real_values(index["plant"], [variables["plant"]["pressure"].reference])[0]
    del execution, series, last
    wall = time.perf_counter() - start
    return wall, done, pressure


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--ssp", required=True)
    parser.add_argument("--stop", type=float, required=True)
    parser.add_argument("--step", type=float, required=True)
    parser.add_argument("--record", required=True, help="comma-separated component.variable")
    args = parser.parse_args()
    log_output_level(CosimLogLevel.ERROR)
    parameters = bindings(args.ssp)
    masters = {"fmpy": run_fmpy, "libcosim": run_libcosim}
    print(f"ready {version('fmpy')} {version('libcosimpy')}", flush=True)
    for line in sys.stdin:
        name = line.strip()
        try:
            wall, steps, pressure = masters[name](args, parameters)
            print(f"result {name} {wall!r} {steps} {pressure!r}", flush=True)
        except Exception as e:  # reported to the bench, which shows it in the table
            print(f"error {name} {type(e).__name__}: {' '.join(str(e).split())}", flush=True)


if __name__ == "__main__":
    main()
