"""Benchmark of ``rsm run``: the paper's 36-run campaign (bao2024 preset) with the real solver at
each fidelity, solved serially (``--workers 1``), by a 2-worker local pool (``--workers 2``) and
by a 2-worker Dask LocalCluster (``--dask-local 2``), with speed-up ratios against the serial
campaign measured in the same process. Medians over repeats where affordable.

Each campaign uses a fresh store (nothing reused). Campaign wall time includes starting the
solver hosts, not starting the LocalCluster, which is reported on its own. The machine's load
average is printed because the cores may be shared.

Also measured: the CPU the dispatching itself uses (a solver double that only sleeps), which a
hypervisor taking CPU from this virtual machine does not blur.

Knobs (environment): ``RSM_BENCH_RUN_OVERHEAD`` (0 to skip that), ``RSM_BENCH_RUN_FIDELITIES`` (comma list, default all),
``RSM_BENCH_RUN_REPEATS`` (rounds; default 5 coarse, 3 default, 2 fine), ``RSM_BENCH_RUN_BUDGET_S``
(default 3600: a fidelity gets only as many rounds as the time left allows, or none, and the
table says so).

The latest measurement of each fidelity is kept in ``reports/bench_run.json``, so on a machine
whose idle spells are shorter than the whole benchmark one fidelity can be measured at a time
(``RSM_BENCH_RUN_FIDELITIES=fine``); the report then shows every fidelity's latest rows with the
time each was measured. Rows measured with another solver version are dropped.
"""
from __future__ import annotations

import heapq
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IDLE_STEAL = 0.03  # a round is 'idle' when no campaign in it lost this share of CPU to other VMs
DEFAULT_ROUNDS = {"coarse": 5, "default": 3, "fine": 2}
EXECUTORS = (("1 worker", {"workers": 1}), ("2 workers", {"workers": 2}),
             ("Dask LocalCluster, 2 thread workers", {"dask_local": 2}))


def _cpu_ticks() -> tuple[int, int]:
    """(steal, total) jiffies of all CPUs from /proc/stat: time the hypervisor gave to others."""
    try:
        fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except (OSError, ValueError):
        return 0, 0
    return (fields[7] if len(fields) > 7 else 0), sum(fields[:8])


def _steal_share(before: tuple[int, int], after: tuple[int, int]) -> float:
    steal, total = (a - b for a, b in zip(after, before))
    return steal / total if total > 0 else 0.0


def list_schedule_speedup(run_walls_s, workers: int) -> float:
    """Speed-up two (or ``workers``) workers can reach at best on runs of these wall times handed out
    in this order, each to the first free worker: sum / makespan. Below ``workers`` only because
    runs are indivisible: a long run near the end leaves the other workers idle."""
    free_at = [0.0] * workers
    for wall in run_walls_s:
        heapq.heapreplace(free_at, free_at[0] + wall)
    return sum(run_walls_s) / max(free_at) if run_walls_s else float(workers)


def _design(tmp: Path):
    from rsm.designs import preset_design
    from rsm.runs.design import read_design

    return read_design(preset_design("bao2024").write(tmp / "bao2024.csv"))


def _campaign(design, config, executor_options: dict, tmp: Path, tag: str):
    """One fresh campaign: (campaign wall s, executor start-up s, results CSV text,
    (failed count, first failure's reason, the runs' solve times in design order, CPU share stolen))."""
    from rsm.runs import RunStore, run_campaign
    from rsm.runs.design import results_csv
    from rsm.runs.executors import make_executor

    store = RunStore(tmp / f"{tag}-{time.monotonic_ns()}.sqlite")
    ticks0 = _cpu_ticks()
    try:
        t0 = time.perf_counter()
        executor = make_executor(**executor_options)
        t1 = time.perf_counter()
        summary = run_campaign(design, config, store, executor)
        t2 = time.perf_counter()
    finally:
        store.close()
    steal = _steal_share(ticks0, _cpu_ticks())
    bad = [r for r in summary.rows if r["status"] in ("failed", "timeout")]
    reason = bad[0]["reason"] if bad else ""
    solve_s = [r["wall_s"] or 0.0 for r in summary.rows]
    return t2 - t1, t1 - t0, results_csv(design, list(summary.rows)), (summary.failed, reason, solve_s, steal)


def _pilot(design, config, tmp: Path) -> float:
    """Serial wall time of the design's first run alone (also warms the file cache)."""
    from rsm.runs.design import DesignFile

    one = DesignFile(design.path, design.columns, design.cells[:1], design.inputs[:1])
    wall, _, _, (failed, reason, _, _) = _campaign(one, config, {"workers": 1}, tmp, "pilot")
    if failed:
        raise RuntimeError(f"the pilot run failed: {reason}")
    return wall


def _cpu_s() -> float:
    """CPU seconds used so far by this process and its reaped children (solver hosts, workers)."""
    import resource

    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def dispatch_overhead(design, tmp: Path, sleep_s: float = 1.0, repeats: int = 3) -> list[str]:
    """What the dispatching itself costs: the 36 runs solved by a test double that only sleeps,
    so every CPU second measured (minus the two hosts' start-up, the same for both) is the
    executor's. Robust to a shared machine: it counts CPU used, not wall time. Median of repeats."""
    sys.path.insert(0, str(ROOT / "tests"))
    from rsm.runs import CampaignConfig
    from rsm.runs.solvers import build_params, resolve_solver

    ref = resolve_solver("doubles.fake_solver:simulate")
    overrides, params = build_params(ref, [f"sleep_s={sleep_s}"])
    config = CampaignConfig(solver=ref, params=params, overrides=overrides, fidelity="coarse")
    out = ["", f"Dispatch overhead: the same 36 runs on a solver double that sleeps {sleep_s:g} s per run and "
               "computes almost nothing, so the CPU used is the executor's own, including its start-up and "
               "shut-down (for Dask, the LocalCluster's) and two solver-host start-ups. "
               f"Median of {repeats}; CPU share = CPU s / campaign wall s, in cores.", "",
           "| executor | campaign wall s | CPU s | CPU share |", "|---|---|---|---|"]
    for name, options in EXECUTORS[1:]:
        walls, cpus = [], []
        for r in range(repeats):
            c0 = _cpu_s()
            wall, start, _, _ = _campaign(design, config, options, tmp, f"overhead-{r}")
            cpus.append(_cpu_s() - c0)
            walls.append(wall)
        w, c = statistics.median(walls), statistics.median(cpus)
        out.append(f"| {name} | {w:.2f} | {c:.2f} | {100 * c / w:.1f}% |")
        print(out[-1], flush=True)
    return out


def measure_fidelity(design, config, fidelity: str, wanted: int, left_s: float, tmp: Path) -> dict:
    """Interleaved rounds of the three campaigns at one fidelity: the summary rows, the per-round
    rows and the notes as Markdown, with when it was measured and how much CPU the hypervisor took."""
    measured_at = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    ticks0, load = _cpu_ticks(), os.getloadavg()[0]
    entry = {"measured_at": measured_at, "load_before": load, "rows": [], "rounds": [], "notes": []}
    pilot = _pilot(design, config, tmp)
    # a round: serial + two 2-worker campaigns, ~36 pilot runs serially, ~half that on two workers
    per_round = pilot * len(design.inputs) * 2.0
    repeats = max(1, min(wanted, int(left_s // per_round)))
    projected = per_round * repeats
    if repeats < wanted:
        entry["notes"].append(f"{fidelity}: {repeats} round(s) instead of {wanted} (a round is projected at "
                              f"{per_round:.0f} s, budget left {left_s:.0f} s)")
    if projected > left_s:
        entry["notes"].append(f"{fidelity}: not measured: one run takes {pilot:.1f} s, the three campaigns "
                              f"about {projected:.0f} s, more than the {left_s:.0f} s left of RSM_BENCH_RUN_BUDGET_S")
        entry["rows"].append(f"| {fidelity} | (not measured: projected {projected:.0f} s) | | | | | | | | | |")
        print(entry["notes"][-1], flush=True)
        entry["steal"] = _steal_share(ticks0, _cpu_ticks())
        return entry
    # Interleaved rounds (serial, pool, Dask, serial, ...): a slow spell of a shared machine
    # then hits every executor of a round alike; the speed-up is the median over rounds of
    # serial wall / this wall, measured back to back.
    walls = {name: [] for name, _ in EXECUTORS}
    starts = {name: [] for name, _ in EXECUTORS}
    busy = {name: [] for name, _ in EXECUTORS}
    same = {name: True for name, _ in EXECUTORS}
    failed = {name: (0, "") for name, _ in EXECUTORS}
    serial_text = None
    round_steal: dict[int, float] = {}
    bound: dict[int, float] = {}  # round -> list-scheduling bound of its serial run times
    for r in range(repeats):
        for name, options in EXECUTORS:
            wall, start, text, (n_bad, why, solve_s, steal) = _campaign(design, config, options, tmp,
                                                                        f"{fidelity}-{r}")
            round_steal[r] = max(round_steal.get(r, 0.0), steal)
            if n_bad:
                failed[name] = (failed[name][0] + n_bad, failed[name][1] or why)
            busy[name].append(sum(solve_s) / (wall * (1 if options.get("workers") == 1 else 2)))
            if options.get("workers") == 1:
                bound[r] = list_schedule_speedup(solve_s, 2)
            walls[name].append(wall)
            starts[name].append(start)
            serial_text = text if serial_text is None else serial_text
            same[name] = same[name] and text == serial_text
            print(f"{fidelity:8s} round {r + 1}/{repeats} {name:36s}: {wall:8.2f} s "
                  f"(stolen {100 * steal:.0f}%)", flush=True)
        entry["rounds"].append(f"| {fidelity} | {r + 1} | {100 * round_steal[r]:.1f}% | "
                               + " | ".join(f"{walls[name][-1]:.2f}" for name, _ in EXECUTORS) + " |")
    serial_walls = walls[EXECUTORS[0][0]]
    for name, _ in EXECUTORS:
        median = statistics.median(walls[name])
        n_bad, why = failed[name]
        if n_bad:  # a campaign with failed runs measures nothing worth a ratio
            entry["notes"].append(f"{fidelity}, {name}: {n_bad} runs failed ({why}); no speed-up reported")
            entry["rows"].append(f"| {fidelity} | {name} | {repeats} | {median:.2f} | | INVALID | | | | | {n_bad} |")
            continue
        ratios = [s_ / w for s_, w in zip(serial_walls, walls[name])]
        spread = f" ({min(ratios):.2f}-{max(ratios):.2f})" if repeats > 1 else ""
        idle = [q for r, q in enumerate(ratios) if round_steal[r] < IDLE_STEAL]
        idle_text = f"{statistics.median(idle):.2f}x ({len(idle)})" if idle else "none idle"
        bound_text = "" if name == EXECUTORS[0][0] else f"{statistics.median(bound.values()):.2f}x"
        entry["rows"].append(f"| {fidelity} | {name} | {repeats} | {median:.2f} ({min(walls[name]):.2f}-"
                             f"{max(walls[name]):.2f}) | {statistics.median(starts[name]):.2f} | "
                             f"{statistics.median(ratios):.2f}x{spread} | {idle_text} | {bound_text} | "
                             f"{100 * statistics.median(busy[name]):.0f}% | "
                             f"{'yes' if same[name] else 'NO'} | 0 |")
    entry["steal"] = _steal_share(ticks0, _cpu_ticks())
    return entry


def render(solver: str, fidelities: list[str], entries: dict, overhead: list[str]) -> str:
    """The Markdown report from the measured fidelities (in ``fidelities`` order)."""
    lines = [
        "# rsm run: the 36-run bao2024 campaign",
        "",
        f"Solver {solver}; {os.cpu_count()} cores. The executors run in interleaved "
        "rounds (serial, pool, Dask, serial, ...). "
        "Wall times in seconds, median (min-max) over the rounds; speed-up = median over rounds of serial "
        "wall / this wall in the same round (min-max in brackets), also over the idle rounds only (the "
        "issue's target is for idle cores; this virtual machine's hypervisor takes CPU at times); bound in "
        "design order = the best speed-up two workers can reach on the serial "
        "campaign's own run times handed out in design order (sum / makespan of list scheduling, median over "
        "rounds): runs are indivisible, so a long run late in the design leaves the other worker idle; "
        "workers busy = sum of the runs' solve times / (workers x campaign wall), how well the dispatcher "
        "keeps the workers fed; 'same' = results CSV identical, bit for bit, to the serial one.",
        "",
        "| fidelity | executor | rounds | campaign wall s | start-up s | speed-up | speed-up, idle rounds (n) | "
        "bound in design order | workers busy | same as serial | failed runs |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    order = [f for f in fidelities if f in entries]
    for f in order:
        lines += entries[f]["rows"]
    lines += ["", "Target: speed-up >= 1.8x with 2 workers on 2 idle cores. Measured (each fidelity can be "
                  "measured on its own, `RSM_BENCH_RUN_FIDELITIES=fine`; the report keeps the other fidelities' "
                  "latest rows for the same solver version):", ""]
    lines += [f"- {f}: {entries[f]['measured_at']}, load average before {entries[f]['load_before']:.2f}, "
              f"CPU stolen by the hypervisor meanwhile {100 * entries[f]['steal']:.1f}%" for f in order]
    lines += ["", f"Each round, back to back (a round counts as idle when no campaign in it lost {100 * IDLE_STEAL:.0f}% "
                  "or more of the CPU to the hypervisor, read from /proc/stat's steal time):", "",
              "| fidelity | round | CPU stolen (worst campaign) | " + " | ".join(f"{n} s" for n, _ in EXECUTORS) + " |",
              "|---|---|---|" + "---|" * len(EXECUTORS)]
    for f in order:
        lines += entries[f]["rounds"]
    lines += overhead
    notes = [n for f in order for n in entries[f]["notes"]]
    if notes:
        lines += [""] + [f"- {n}" for n in notes]
    return "\n".join(lines) + "\n"


def main() -> int:
    from solver.interface import FIDELITIES

    from rsm.runs import CampaignConfig
    from rsm.runs.solvers import build_params, resolve_solver

    fidelities = [f for f in os.environ.get("RSM_BENCH_RUN_FIDELITIES", ",".join(FIDELITIES)).split(",")
                  if f and f != "none"]  # "none": only the dispatch overhead
    budget_s = float(os.environ.get("RSM_BENCH_RUN_BUDGET_S", "3600"))
    repeats_env = os.environ.get("RSM_BENCH_RUN_REPEATS")
    ref = resolve_solver("solver:simulate")
    overrides, params = build_params(ref, [])
    started = time.perf_counter()
    # The latest measurement of every fidelity, kept beside the report: a fidelity measured on its
    # own replaces only its rows; rows of another solver version are dropped, not mixed in.
    kept_path = ROOT / "reports" / "bench_run.json"
    try:
        kept = json.loads(kept_path.read_text())
    except (OSError, ValueError):
        kept = {}
    if kept.get("solver_version") != ref.version:
        kept = {"solver_version": ref.version, "fidelities": {}, "overhead": []}
    entries = dict(kept["fidelities"])
    overhead = kept.get("overhead", [])
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        design = _design(tmp)
        for fidelity in fidelities:
            config = CampaignConfig(solver=ref, params=params, overrides=overrides, fidelity=fidelity)
            wanted = int(repeats_env) if repeats_env else DEFAULT_ROUNDS.get(fidelity, 1)
            left = budget_s - (time.perf_counter() - started)
            entries[fidelity] = measure_fidelity(design, config, fidelity, wanted, left, tmp)
        if os.environ.get("RSM_BENCH_RUN_OVERHEAD", "1") == "1":
            overhead = dispatch_overhead(design, tmp)
    kept.update(fidelities=entries, overhead=overhead)
    table = render(f"{ref.spec} version {ref.version}", list(FIDELITIES), entries, overhead)
    print(table)
    out = ROOT / "reports" / "bench_run.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(table)
    kept_path.write_text(json.dumps(kept, indent=1) + "\n")
    print(f"wrote {out} and {kept_path.name} ({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
