"""``rsm run``: solve every row of a design with the FE solver, keeping each result in a store."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ...errors import RsmInputError
from ...factors import is_sidecar, read_sidecar, sidecar_path, write_sidecar
from ...io import ensure_writable, write_text_atomic
from ..argtypes import whole
from ..common import (CampaignProgress, add_force_option, add_json_option, add_output_option, check_overwrite,
                      json_path, provenance, say, write_json_output)

NAME = "run"
HELP = "solve a design with the FE solver (locally or on Dask), with a crash-safe result store"
DESCRIPTION = """\
Solve every row of DESIGN.csv with the solver and write the design columns plus the solver's
outputs (this project's solver: force_N, time_s), status, reason, run_key and outcome to -o. Each finished run is recorded at once in the SQLite
store (--store), keyed by a hash of its inputs, the solver parameters, the fidelity and the
solver version. Rerunning the same command reuses every run already solved (ok, no_separation,
no_load) and attempts again the runs that failed or timed out; after a crash, rerun the same
command to finish the campaign. A failed run has empty responses. An existing output of the kind
this command writes (an earlier rsm run's results; with --population its summary and its
apples) is replaced; any other existing file, a population summary under a plain run's -o too,
needs --force.

Populations: with --population FILE.toml, every design row is solved for --samples apples whose
solver parameters are drawn from the distributions the file declares (e.g. the shipped
rsm/data/bao2024/population_red_fuji.toml), seeded by --seed per (design row, sample index,
parameter): the same apples whatever the worker count, and a larger --samples keeps the first
apples. -o then gets one row per design row: retention_rate (detached among picked apples) with
its 95% Wilson interval, the share of each outcome and the mean and 5/50/95% quantiles of force_N
and time_s; every apple's run goes to OUTPUT.apples.csv beside it.
Designs over the apple: a design column named after a solver parameter (a key of
solver/params.toml or an effect's, e.g. stalk_length_mm) sets it for its row, over --params and
--setup (a --param of the same name is refused); an input the design does not vary is given once
with --input NAME=VALUE and written to the results as a column.
Exit status: 0 when every run has a result, 1 when some failed or timed out (unless
--allow-failures), 2 for bad input (reported before any run starts)."""


DEFAULT_TIMEOUT_S = 600.0  # 150x a fine-fidelity run (~4 s); stops a run that would never end


def _timeout(text: str) -> float | None:
    """``--timeout-s``: seconds > 0, or ``none`` for no limit (0 is refused: it reads like "no time")."""
    if text.strip().lower() == "none":
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds (or none for no limit)") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number of seconds (or none for no limit)")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from solver.interface import FIDELITIES

    from ...runs.campaign import MAX_RETRIES
    from ...runs.executors import MAX_WORKERS, WORKERS_WHY
    from ...runs.solvers import DEFAULT_SOLVER
    from ..params_options import add_params_options

    workers = whole(1, maximum=MAX_WORKERS, why=WORKERS_WHY)

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("design", metavar="DESIGN.csv", help="design: one column per solver input (this project's "
                        "solver: angle_deg, pull_mm_s, twist_rad_s; or --input), optionally run and block, "
                        "and columns of solver parameters set per row")
    add_output_option(parser, "results CSV to write", required=True, metavar="RESULTS.csv")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=workers, metavar="N",
                       help="local solver processes (default: one per core); 1 = serial, one run at a time")
    where.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler to use, e.g. tcp://HOST:8786")
    where.add_argument("--dask-local", type=workers, metavar="N",
                       help="start a Dask LocalCluster of N one-thread workers (threads of this process) on 127.0.0.1")
    parser.add_argument("--store", metavar="PATH", help="SQLite result store (default: runs.sqlite beside -o)")
    add_params_options(parser)
    parser.add_argument("--fidelity", choices=FIDELITIES, default="default", help="solver fidelity (default: default)")
    parser.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                        help="override a solver parameter (repeatable); a changed parameter is a new run")
    parser.add_argument("--input", action="append", default=[], metavar="NAME=VALUE",
                        help="a solver input the design has no column for, at VALUE in every run (repeatable; "
                             "e.g. --input twist_rad_s=0 for a design over angle_deg and pull_mm_s); written "
                             "to the results as a column")
    parser.add_argument("--timeout-s", type=_timeout, default=DEFAULT_TIMEOUT_S, metavar="T",
                        help=f"stop a run after T seconds of solving and record it as timeout (all executors; "
                             f"default {DEFAULT_TIMEOUT_S:g}; none: no limit)")
    parser.add_argument("--retries", type=whole(0, maximum=MAX_RETRIES, why="a solve is deterministic"), default=0,
                        metavar="K",
                        help=f"attempt failed or timed-out runs up to K (at most {MAX_RETRIES}) more times in this "
                             "command (default 0); "
                             "a rerun of the command attempts them again anyway")
    parser.add_argument("--allow-failures", action="store_true", help="exit 0 even if some runs failed")
    add_force_option(parser, "an existing -o that is not an rsm run result")
    add_json_option(parser)
    parser.add_argument("--population", metavar="FILE.toml",
                        help="draw --samples apples per design row from this population file and report retention; "
                             "its draws replace the --params/--setup values of the parameters it draws "
                             "(a --param of a drawn name is refused)")
    parser.add_argument("--samples", type=int, metavar="N", help="apples per design row with --population (default 200)")
    parser.add_argument("--seed", type=int, metavar="S", help="seed of the population's draws (default 0)")
    parser.add_argument("--solver", default=DEFAULT_SOLVER, metavar="MODULE:FUNCTION",
                        help=f"solver function (default: {DEFAULT_SOLVER}); its parameters come from "
                             "MODULE:load_params, its version from SOLVER_VERSION and its input and output names "
                             "from INPUT_NAMES and OUTPUT_NAMES (in MODULE or its package)")


# What an earlier rsm run wrote, told by its header: a campaign's results (one row per design row,
# with run_key and status), a population's summary (retention_rate per design row) or its apples
# (one row per apple: run_key, status and the apple's sample number). A rerun replaces only a file
# of the kind it writes: a plain campaign's -o over a population summary would lose the retention
# study and leave its .apples.csv describing a file that is no longer there.
KIND_TEXT = {"results": "an rsm run result", "population": "an rsm run --population summary",
             "apples": "an rsm run --population apples file"}


def result_kind(path: Path) -> str | None:
    """'results', 'population' or 'apples' for a CSV an earlier rsm run wrote (by its header), else None."""
    try:
        with path.open() as fh:
            header = fh.readline().strip().split(",")
    except (OSError, UnicodeDecodeError):
        return None
    if "retention_rate" in header:
        return "population"
    if "run_key" in header and "status" in header:
        return "apples" if "sample" in header else "results"
    return None


def _check_output(output: Path, force: bool, kind: str = "results") -> Path:
    return check_overwrite(output, force, lambda p: result_kind(p) == kind, KIND_TEXT[kind])


def _json_number(value):
    return None if isinstance(value, float) and value != value else value   # NaN (no picked apple) -> null


def apples_path(output: Path) -> Path:
    return output.with_name(output.stem + ".apples.csv")


def _population_args(args):
    """(population file, samples, seed), checked; None without --population."""
    if args.population is None:
        if args.samples is not None or args.seed is not None:
            raise RsmInputError("--samples and --seed need --population FILE.toml")
        return None
    samples = 200 if args.samples is None else args.samples
    if samples < 1:
        raise RsmInputError(f"--samples must be at least 1, got {samples}")
    seed = 0 if args.seed is None else args.seed
    if seed < 0:
        raise RsmInputError(f"--seed must not be negative, got {seed}")
    return args.population, samples, seed


def fixed_inputs(assignments) -> dict:
    """``--input NAME=VALUE`` options -> {name: value text}, each value a finite number; a name
    given twice is refused (which the design then must lack is read_design's check)."""
    from ...factors import parse_number

    fixed = {}
    for text in assignments:
        name, sep, value = (s.strip() for s in text.partition("="))
        if not sep or not name or not value:
            raise RsmInputError(f"--input {text!r} must be NAME=VALUE, e.g. twist_rad_s=0")
        if name in fixed:
            raise RsmInputError(f"--input {name} is given twice")
        parse_number(value, f"--input {name}")
        fixed[name] = value
    return fixed


def files(args):
    """Inputs and outputs, for ``check_distinct_files``: the store defaults to runs.sqlite beside
    -o, a population's apples go to NAME.apples.csv and a design's factor sidecar is copied."""
    from ...factors import sidecar_path
    out = Path(args.output)
    design_sidecar = sidecar_path(args.design)
    return ({"DESIGN": args.design, "the sidecar of DESIGN": design_sidecar, "--params": args.params,
             "--setups": args.setups, "--population": args.population},
            {"-o": args.output, "the apples of -o": apples_path(out) if args.population else None,
             "the sidecar of -o": sidecar_path(out) if os.path.exists(design_sidecar) else None, "--json": args.json,
             "--store": args.store or out.with_name("runs.sqlite")})


def run(args) -> int:
    from ...runs import CampaignConfig, RunStore, run_campaign
    from ...runs.design import read_design, results_csv
    from ...runs.executors import check_scheduler_address, make_executor
    from ...runs.solvers import build_params, design_row_params, load_callable, resolve_solver, solver_defaults
    from ..params_options import base_overrides

    # Everything that can be wrong with the input is checked before any run starts.
    pop_args = _population_args(args)
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
    ref = resolve_solver(args.solver)
    base, params_provenance = base_overrides(args, solver_defaults(ref), load_callable(ref.loader_spec))
    overrides, params = build_params(ref, args.param, base=base)
    design = read_design(args.design, ref.io, solver_defaults(ref), fixed_inputs(args.input))
    output = _check_output(Path(args.output), args.force, "results" if pop_args is None else "population")
    loader = load_callable(ref.loader_spec)
    explicit = {p.split("=", 1)[0].strip() for p in args.param}    # --params/--setup values yield to the design's
    population = row_params = None
    if pop_args is None:
        row_params = design_row_params(design, overrides, loader, explicit)
    else:
        from ...population import read_population
        from ...population.study import apple_params

        population = read_population(pop_args[0], params)
        drawn = apple_params(population, design, pop_args[1], pop_args[2], overrides, loader, explicit)
        _check_output(apples_path(output), args.force, "apples")
    factors = read_sidecar(design.path)
    if factors is not None:
        check_overwrite(sidecar_path(output), args.force, is_sidecar, "a factor sidecar rsm wrote")
    json_file = json_path(args)
    store_path = Path(args.store) if args.store else output.with_name("runs.sqlite")
    ensure_writable(store_path)

    config = CampaignConfig(solver=ref, params=params, overrides=overrides, fidelity=args.fidelity,
                            timeout_s=args.timeout_s, retries=args.retries)
    # The executor before the store: a scheduler that cannot be reached leaves no store behind.
    runs = len(design.inputs) * (1 if population is None else pop_args[1])
    executor = make_executor(workers=args.workers, scheduler=args.scheduler, dask_local=args.dask_local, runs=runs)
    try:
        store = RunStore(store_path)
    except BaseException:
        executor.shutdown(cancel=True)
        raise
    try:
        described = executor.describe()
        with CampaignProgress("rsm run") as progress:
            if population is None:
                summary = run_campaign(design, config, store, executor, progress, row_params=row_params)
            else:
                from ...population.study import run_population
                pop_runs = run_population(design, population, pop_args[1], pop_args[2], config, store, executor,
                                          loader, progress, drawn=drawn)
                summary = pop_runs.campaign
    finally:
        store.close()

    if population is None:
        written = [str(write_text_atomic(output, results_csv(design, list(summary.rows), ref.output_names)))]
    else:
        from ...population.study import apples_csv, summary_csv
        written = [str(write_text_atomic(output, summary_csv(pop_runs))),
                   str(write_text_atomic(apples_path(output), apples_csv(pop_runs, population.names)))]
    if factors is not None:
        written.append(str(write_sidecar(output, factors)))
    written.append(str(store_path))

    report = {
        **provenance(args),
        "design": str(design.path),
        "output": str(output),
        "store": str(store_path),
        "solver": ref.spec,
        "solver_version": ref.version,
        "fidelity": args.fidelity,
        "params_overrides": overrides,
        "design_parameters": list(design.parameter_columns),
        **params_provenance,
        "executor": described,
        "timeout_s": args.timeout_s,
        "retries": args.retries,
        "rows": len(design.inputs),
        "runs": summary.runs,
        "solved": summary.solved,
        "reused": summary.reused,
        "failed": summary.failed,
        "statuses": summary.statuses,
        "attempts": summary.attempts,
        "wall_s": summary.wall_s,
        "paths_written": written,
    }
    if population is not None:
        report["population"] = {
            "file": population.path, "name": population.name, "samples": pop_args[1], "seed": pop_args[2],
            "params": {n: {"dist": d.kind, **dict(d.args)} for n, d in population.params},
            "points": [{**dict(zip(design.columns, cells)), **{k: _json_number(v) for k, v in s.items()}}
                       for cells, s in zip(design.cells, pop_runs.summaries)],
        }
    if json_file is not None:
        report["paths_written"].append(str(json_file))
    write_json_output(args, report)
    # failed runs are among those solved now (a rerun attempts them again, never reuses them): said
    # apart, so that "solved" counts only the runs that gave a result
    repeats = len(summary.rows) - summary.runs   # rows that repeat another row's point (a design's centre runs)
    shared = (f" ({len(summary.rows)} design rows: {repeats} repeat{'s' if repeats == 1 else ''} another row's point "
              "and share its result)") if repeats > 0 else ""
    say(args, f"rsm run: {summary.runs} runs{shared}: {summary.solved - summary.failed} solved and {summary.failed} "
              f"failed now, {summary.reused} reused from the store ({summary.wall_s:.1f} s) -> {output}")
    if summary.failed and not args.allow_failures:
        print(f"rsm run: error: {summary.failed} of {summary.runs} runs failed or timed out "
              f"(status and reason in {output}); rerun to attempt them again", file=sys.stderr)
        return 1
    return 0
