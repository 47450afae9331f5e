"""``rsm run``: solve every row of a design with the FE solver, keeping each result in a store."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ... import __version__
from ...errors import RsmInputError
from ...factors import read_sidecar, sidecar_path, write_sidecar
from ..io import command_line, ensure_writable, write_json_atomic, write_text_atomic

NAME = "run"
HELP = "solve a design with the FE solver (locally or on Dask), with a crash-safe result store"
DESCRIPTION = """\
Solve every row of DESIGN.csv with the solver and write the design columns plus force_N,
time_s, status, reason and run_key to -o. Each finished run is recorded at once in the SQLite
store (--store), keyed by a hash of its inputs, the solver parameters, the fidelity and the
solver version. Rerunning the same command reuses every run already solved (ok, no_separation,
no_load) and attempts again the runs that failed or timed out; after a crash, rerun the same
command to finish the campaign. A failed run has empty responses. An existing output that is
an earlier rsm run result is replaced; any other existing file needs --force.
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


def _count(minimum: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} must be at least {minimum}")
        return value
    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from solver.interface import FIDELITIES

    from ...runs.solvers import DEFAULT_SOLVER

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("design", metavar="DESIGN.csv", help="design: columns angle_deg, pull_mm_s, twist_rad_s "
                        "(and optionally run)")
    parser.add_argument("-o", "--output", required=True, metavar="RESULTS.csv", help="results CSV to write")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_count(1), metavar="N",
                       help="local solver processes (default: one per core); 1 = serial, one run at a time")
    where.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler to use, e.g. tcp://HOST:8786")
    where.add_argument("--dask-local", type=_count(1), metavar="N",
                       help="start a Dask LocalCluster of N one-thread workers (threads of this process) on 127.0.0.1")
    parser.add_argument("--store", metavar="PATH", help="SQLite result store (default: runs.sqlite beside -o)")
    parser.add_argument("--fidelity", choices=FIDELITIES, default="default", help="solver fidelity (default: default)")
    parser.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                        help="override a solver parameter (repeatable); a changed parameter is a new run")
    parser.add_argument("--timeout-s", type=_timeout, default=DEFAULT_TIMEOUT_S, metavar="T",
                        help=f"stop a run after T seconds of solving and record it as timeout (all executors; "
                             f"default {DEFAULT_TIMEOUT_S:g}; none: no limit)")
    parser.add_argument("--retries", type=_count(0), default=0, metavar="K",
                        help="attempt failed or timed-out runs up to K more times in this command (default 0); "
                             "a rerun of the command attempts them again anyway")
    parser.add_argument("--allow-failures", action="store_true", help="exit 0 even if some runs failed")
    parser.add_argument("--force", action="store_true",
                        help="allow -o to replace an existing file that is not an rsm run result")
    parser.add_argument("--json", metavar="PATH", help="write a JSON summary to PATH ('-' for stdout)")
    parser.add_argument("--solver", default=DEFAULT_SOLVER, metavar="MODULE:FUNCTION",
                        help=f"solver function (default: {DEFAULT_SOLVER}); its parameters come from "
                             "MODULE:load_params and its version from SOLVER_VERSION")


class _Progress:
    """tqdm bar on stderr: runs done / failed / reused, with ETA (from solved runs only)."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.counts = {"done": 0, "failed": 0, "reused": 0}
        self._bar = None

    def start(self, total: int, reused: int) -> None:
        self.counts["reused"] = reused
        if self.enabled:
            from tqdm import tqdm
            self._bar = tqdm(total=total, initial=reused, unit="run", file=sys.stderr, dynamic_ncols=True,
                             desc="rsm run", postfix=self.counts)

    def _show(self, n: int) -> None:
        if self._bar is not None:
            self._bar.set_postfix(self.counts, refresh=False)
            self._bar.update(n)

    def reuse(self, n: int) -> None:
        self.counts["reused"] += n
        self._show(n)

    def finish(self, status: str) -> None:
        self.counts["failed" if status in ("failed", "timeout") else "done"] += 1
        self._show(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _is_run_result(path: Path) -> bool:
    try:
        with path.open() as fh:
            header = fh.readline().strip().split(",")
    except (OSError, UnicodeDecodeError):
        return False
    return "run_key" in header and "status" in header


def _check_output(output: Path, design_path: Path, force: bool) -> Path:
    output = ensure_writable(output)
    if output.exists():
        if output.resolve() == design_path.resolve():
            raise RsmInputError(f"-o {output} is the design itself")
        if not force and not _is_run_result(output):
            raise RsmInputError(f"-o {output} exists and is not an rsm run result; use --force to replace it")
    return output


def run(args) -> int:
    from ...runs import CampaignConfig, RunStore, run_campaign
    from ...runs.design import read_design, results_csv
    from ...runs.executors import make_executor
    from ...runs.solvers import build_params, resolve_solver

    # Everything that can be wrong with the input is checked before any run starts.
    ref = resolve_solver(args.solver)
    overrides, params = build_params(ref, args.param)
    design = read_design(args.design)
    output = _check_output(Path(args.output), design.path, args.force)
    factors = read_sidecar(design.path)
    if factors is not None:
        ensure_writable(sidecar_path(output))
    json_path = None if args.json in (None, "-") else ensure_writable(args.json)
    store_path = Path(args.store) if args.store else output.with_name("runs.sqlite")
    ensure_writable(store_path)
    if store_path.resolve() in (output.resolve(), design.path.resolve()):
        raise RsmInputError(f"--store {store_path} must be a file of its own")

    config = CampaignConfig(solver=ref, params=params, overrides=overrides, fidelity=args.fidelity,
                            timeout_s=args.timeout_s, retries=args.retries)
    store = RunStore(store_path)
    try:
        executor = make_executor(workers=args.workers, scheduler=args.scheduler, dask_local=args.dask_local)
        described = executor.describe()
        quiet = args.json is not None or not sys.stderr.isatty()
        progress = _Progress(enabled=not quiet)
        summary = run_campaign(design, config, store, executor, progress)
    finally:
        store.close()

    written = [str(write_text_atomic(output, results_csv(design, list(summary.rows))))]
    if factors is not None:
        written.append(str(write_sidecar(output, factors)))
    written.append(str(store_path))

    report = {
        "command": command_line(args),
        "rsm_version": __version__,
        "design": str(design.path),
        "output": str(output),
        "store": str(store_path),
        "solver": ref.spec,
        "solver_version": ref.version,
        "fidelity": args.fidelity,
        "params_overrides": overrides,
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
    if json_path is not None:
        report["paths_written"].append(str(json_path))
        write_json_atomic(json_path, report)
    elif args.json == "-":
        print(json.dumps(report, indent=2))
    if args.json != "-":
        print(f"rsm run: {summary.runs} runs: solved {summary.solved}, reused {summary.reused}, "
              f"failed {summary.failed} ({summary.wall_s:.1f} s) -> {output}")
    if summary.failed and not args.allow_failures:
        print(f"rsm run: error: {summary.failed} of {summary.runs} runs failed or timed out "
              f"(status and reason in {output}); rerun to attempt them again", file=sys.stderr)
        return 1
    return 0
