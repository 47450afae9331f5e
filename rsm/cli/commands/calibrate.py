"""``rsm calibrate``: find the physical effect the solver lacks in measured data, add it, report the error."""
from __future__ import annotations

import argparse
from pathlib import Path

from ... import __version__
from ...errors import RsmInputError
from ...io import ensure_writable, write_text_atomic
from ..argtypes import number, whole
from ..common import (CampaignProgress, add_force_option, add_json_option, add_report_dir_option, check_overwrite,
                      command_line, json_path, provenance, say, starts_with, write_json_output)

NAME = "calibrate"
HELP = "calibrate the solver on measurements: add the candidate effects the data support"
DESCRIPTION = """\
Run issue 13's loop on DATA.csv (the measurement format of rsm/calibrate/measurements.py; the
paper's are rsm/data/bao2024/bao2024_measured.csv and, as a model rather than a measurement,
bao2024_fe_model.csv): residuals of the solver at every measured condition; for each candidate
effect (solver/candidates), the bounded least-squares fit of its parameters and its held-out
(leave one group out) error; an effect is added when its drop in the weighted residual sum of
squares exceeds the chi-square quantile at alpha over the number of candidates and its held-out
error improves; repeated from the new model. Every solve goes through rsm.runs (--store), so a
rerun, or a calibration resumed after an interruption, reuses every finished solve. A data column
named after a solver parameter (e.g. stalk_diameter_mm) is each row's specimen value: its solves
take it over --params and the row's setup (an empty cell: not known for that row).

The candidates are the parameter maps of solver/candidates and the physics effects of
solver/effects (grip compliance, stalk eccentricity, fruit weight, layer area and rate, branch
clamp, ...). Each candidate costs about 2,000 coarse solves per step on the paper's data (a
two-parameter one more), so --effects auto solves tens of thousands of runs: start with
--fidelity coarse and a few effects. A setup wins over an effect: a candidate cannot change
what a row's setup names (--setups chooses the rigs' reading). A fitted value holds at the
fidelity it was fitted at: calibrate the --params-out file at the fidelity the study runs at
(rsm run's default is default); rsm solve, run and validate warn when it differs.
Exit status: 0 when the loop finished, 1 when solves failed, 2 for bad input (before any solve)."""


_probability = number(lambda v: 0 < v < 1, "be between 0 and 1")
_positive = number(lambda v: v > 0 and v != float("inf"), "be a positive number")
_fraction = number(lambda v: 0 < v <= 1, "be a fraction in (0, 1] (0.05 for 5%)")
_count = whole(1)


def _workers(text: str) -> int:
    from ...runs.executors import MAX_WORKERS, WORKERS_WHY
    return whole(1, maximum=MAX_WORKERS, why=WORKERS_WHY)(text)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from solver.interface import FIDELITIES

    from ...runs.solvers import DEFAULT_SOLVER

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("data", metavar="DATA.csv", help="measurements, one row per measured quantity")
    parser.add_argument("--effects", default="auto", metavar="auto|NAME,...",
                        help="candidate effects: all registered (auto, default) or a comma-separated list")
    parser.add_argument("--fidelity", choices=FIDELITIES, default="coarse", help="solver fidelity (default coarse)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_workers, metavar="N", help="local solver processes (default 1)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://HOST:8786")
    where.add_argument("--dask-local", type=_workers, metavar="N", help="a Dask LocalCluster of N one-thread workers")
    parser.add_argument("--store", metavar="PATH", default="calibrate.sqlite",
                        help="SQLite result store of the solves (default calibrate.sqlite)")
    parser.add_argument("--params", metavar="FILE.toml", help="starting parameters (format of solver/params.toml)")
    parser.add_argument("--setups", metavar="FILE.toml",
                        help="setups named by the data's setup column (default: rsm/data/bao2024/bao2024_setups.toml)")
    parser.add_argument("--alpha", type=_probability, default=0.05, help="significance level of the rule (0.05)")
    parser.add_argument("--relative-noise", type=_fraction, metavar="R",
                        help="relative sd of rows without sd (default: estimated from the data's replicates)")
    parser.add_argument("--max-effects", type=_count, metavar="K", help="add at most K effects")
    parser.add_argument("--timeout-s", type=_positive, metavar="T", help="stop a solve after T seconds")
    add_json_option(parser, "the result")
    add_report_dir_option(parser, "calibrate.md and residual figures")
    add_force_option(parser, "an existing --json or --params-out file that an earlier rsm calibrate did not write")
    parser.add_argument("--params-out", metavar="FILE.toml",
                        help="write the calibrated parameters as a parameter file (for --params)")
    parser.add_argument("--design-setup", metavar="NAME",
                        help="fold this setup's parameters into --params-out's defaults (e.g. chuck, the rig "
                             "that imitates the robot's claw)")
    parser.add_argument("--solver", default=DEFAULT_SOLVER, metavar="MODULE:FUNCTION", help=argparse.SUPPRESS)


def _candidates(spec: str):
    from solver.candidates import registry

    from ...calibrate.effects import from_solver_effect

    known = registry()
    if spec == "auto":
        names = list(known)
    else:
        names = [n.strip() for n in spec.split(",")]
        if not all(names):
            raise RsmInputError(f"--effects {spec!r}: an empty name")
        unknown = [n for n in names if n not in known]
        if unknown:
            raise RsmInputError(f"--effects: unknown effect {unknown[0]!r} (known: {', '.join(known)})")
        if len(set(names)) != len(names):
            raise RsmInputError("--effects: an effect is named twice")
    return tuple(from_solver_effect(known[n]) for n in names)


def _check_conditions(data, ref) -> None:
    """Every measured condition is one the solver takes (its own check of its inputs, e.g. a pull
    above its speed limit), so that a bad row is refused here and not after hours of solving."""
    from ...calibrate.quantities import SWEEP_ANGLES_DEG

    for row in data.rows:
        c = row.condition
        for angle in ((c.angle_deg,) if c.angle_deg is not None else SWEEP_ANGLES_DEG):
            try:
                ref.io.make_inputs(angle_deg=angle, pull_mm_s=c.pull_mm_s, twist_rad_s=c.twist_rad_s)
            except (ValueError, TypeError) as exc:  # SolverInputError is a ValueError
                raise RsmInputError(f"measurements {data.path} line {row.line}: {exc}") from None


def files(args):
    """Inputs and outputs, for ``check_distinct_files`` (the store is written as well as read)."""
    report = Path(args.report_dir) / "calibrate.md" if args.report_dir else None
    return ({"DATA": args.data, "--params": args.params, "--setups": args.setups},
            {"--json": args.json, "--params-out": args.params_out, "--store": args.store,
             "--report-dir's calibrate.md": report})


def run(args) -> int:
    from ...calibrate.loop import Settings, calibrate, require_groups
    from ...calibrate.measurements import load_measurements
    from ...calibrate.noise import noise_model
    from ...calibrate.predict import predictable
    from ...calibrate.report import markdown, plot_residuals
    from ...calibrate.solver_backend import SolverPredictor
    from ...runs import RunStore
    from ...runs.executors import check_scheduler_address, make_executor
    from ...runs.paramfiles import CALIBRATED_BY, params_toml, read_params_file, resolve_setup
    from ...runs.solvers import build_params, resolve_solver, solver_defaults

    # Everything that can be wrong with the input is checked before any solve.
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
    ref = resolve_solver(args.solver)
    defaults = solver_defaults(ref)
    base = read_params_file(args.params, defaults) if args.params else {}
    build_params(ref, [], base=base)
    data = load_measurements(args.data, args.setups, defaults)
    _check_conditions(data, ref)
    for s in data.setups:
        build_params(ref, [], base={**base, **s.as_dict()})
    checked = set()
    for row in data.rows:   # a specimen's own values, over its setup: the solver's check, one line naming the row
        c = row.condition
        if c.params and (c.setup, c.params) not in checked:
            checked.add((c.setup, c.params))
            setup = data.setup(c.setup).as_dict() if c.setup else {}
            try:
                build_params(ref, [], base={**base, **setup, **c.parameters()})
            except RsmInputError as exc:
                raise RsmInputError(f"measurements {data.path} line {row.line}: "
                                    f"{str(exc).removeprefix('--param: ')}") from None
    candidates = _candidates(args.effects)
    used, _ = predictable(data, SolverPredictor.quantities)
    if not used.rows:
        raise RsmInputError(f"{args.data}: no row measures a quantity the solver predicts "
                            f"({', '.join(sorted(SolverPredictor.quantities))})")
    noise_model(used, args.relative_noise)
    require_groups(used, candidates)  # as the loop will see the data
    design_setup = resolve_setup(args.design_setup, args.setups, defaults, "--design-setup") if args.design_setup else None
    if args.design_setup and args.params_out is None:
        raise RsmInputError("--design-setup needs --params-out")
    json_file = json_path(args)
    params_out = None
    if args.params_out:
        params_out = check_overwrite(args.params_out, args.force, starts_with(CALIBRATED_BY),
                                     "a parameter file rsm calibrate wrote")
    report_dir = Path(args.report_dir) if args.report_dir else None
    if report_dir is not None:
        ensure_writable(report_dir / "calibrate.md")
    store_path = ensure_writable(args.store)

    settings = Settings(alpha=args.alpha, relative_noise=args.relative_noise, max_effects=args.max_effects)
    workers = args.workers if (args.workers or args.scheduler or args.dask_local) else 1

    def executor():
        return make_executor(workers=workers, scheduler=args.scheduler, dask_local=args.dask_local)

    # Local workers start at the first solve (a calibration whose solves are all in the store starts
    # none); a remote scheduler is connected to before the store is made, so one that cannot be
    # reached leaves no store behind.
    remote = executor() if args.scheduler is not None else None
    try:
        store = RunStore(store_path)
    except BaseException:
        if remote is not None:
            remote.shutdown(cancel=True)
        raise
    try:
        with CampaignProgress("rsm calibrate", "solve", done="solved") as progress, \
                SolverPredictor(store, executor if remote is None else (lambda: remote),
                                solver=ref.spec, fidelity=args.fidelity, timeout_s=args.timeout_s,
                                progress=progress) as predictor:
            result = calibrate(data, predictor, candidates, base, settings)
            solved, reused, campaigns = predictor.solved, predictor.reused, predictor.campaigns
    finally:
        store.close()

    out = {**provenance(args), "solver": ref.spec,
           "solver_version": ref.version, "fidelity": args.fidelity, "data": str(args.data),
           "model": f"solver parameters {'from ' + args.params if args.params else 'as in solver/params.toml'}",
           "candidates": [c.name for c in candidates], "store": str(store_path),
           "solves": {"solved": solved, "reused": reused, "campaigns": campaigns, "failed": progress.counts["failed"]},
           **result.to_json()}
    written = []
    if params_out is not None:
        calibrated = {**base, **result.parameters, **(design_setup.as_dict() if design_setup else {})}
        comment = (f"Written by {' '.join(command_line(args))}\nrsm {__version__}, solver {ref.version}, "
                   f"fidelity {args.fidelity}\nEffects added: {', '.join(a['effect'] for a in result.effects_added) or 'none'}"
                   + (f"\nDefaults include setup {design_setup.name}: {design_setup.description}" if design_setup else ""))
        written.append(str(write_text_atomic(params_out, params_toml(calibrated, comment))))
    if report_dir is not None:
        written.append(str(write_text_atomic(report_dir / "calibrate.md", markdown(out, f"rsm calibrate {args.data}"))))
        written += [str(p) for p in plot_residuals(out, report_dir)]
    out["paths_written"] = written + ([str(json_file)] if json_file else [])
    write_json_output(args, out)
    names = ", ".join(a["effect"] for a in result.effects_added) or "none"
    say(args, f"rsm calibrate: effects added: {names}; ambiguous: {result.ambiguous or 'none'}; "
              f"held-out weighted RMSE {result.heldout_rmse['before']:.3g} -> {result.heldout_rmse['after']:.3g}; "
              f"{solved} solved, {reused} reused")
    return 1 if progress.counts["failed"] else 0
