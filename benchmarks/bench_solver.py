"""Solver speed: this implementation against the previous one, measured in the same command.

The previous implementation is commit ``BASELINE_COMMIT`` (the numpy solver before issue 12),
checked out as a git worktree in a temporary directory and run with the same interpreter in a
subprocess whose PYTHONPATH points at it; this implementation runs in a second subprocess the
same way (PYTHONPATH at this checkout). Both are long-lived workers that take the same tasks in
alternation, so machine load hits both alike and the ratios are same-command ratios.

Measured: per-run medians (wall and CPU) at each fidelity for both bench cases, the serial
36-run Table 6 campaign at default fidelity (one process), the first-call cost (a fresh process:
import and first run, minus a warm run; for the compiled solver both with an empty compile cache
and with a warm one), and per-run time against model size (coarse, default, fine and a
bench-only level ``x4`` with 4x default's elements, section points and step limits, this
implementation only). Writes reports/bench_solver.md and prints it.

Environment: SOLVER_BENCH_REPEATS (default 3), SOLVER_BENCH_CAMPAIGN (default 1; 0 skips it),
SOLVER_BENCH_BASELINE (default 1; 0 measures this implementation only).
"""
from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import ExitStack
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from baseline_tree import BASELINE_COMMIT, baseline_worktree  # noqa: E402
CASES = [(60.0, 5.0, 0.0), (45.0, 5.0, 1.57)]
FIDELITIES = ("coarse", "default", "fine")
TARGET_RATIO = 20.0
TARGET_CAMPAIGN_S = 4.0
TARGET_FIRST_CALL_S = 3.0
# bench-only level: 4x default's elements per beam, section points and step limits
X4_LEVEL = dict(n_branch=16, n_stalk=32, refine=2, intorder=2, du_mm=0.05, dphi_rad=0.010, dd=0.025,
                travel_mm=0.125, turn_rad=0.025)

# ---------------------------------------------------------------------------- worker side

_WORKER = r'''
import json, sys, time, statistics
t0 = time.perf_counter()
from solver import LoadCase, load_params, simulate
import solver.model as model, solver.structure as structure
import_s = time.perf_counter() - t0

def run(case, fid):
    w, c = time.perf_counter(), time.process_time()
    r = simulate(LoadCase(*case), load_params(), fid)
    return time.perf_counter() - w, time.process_time() - c, r

out = sys.stdout
print(json.dumps({"ready": True, "import_s": import_s}), file=out, flush=True)
for line in sys.stdin:
    task = json.loads(line)
    kind = task["kind"]
    if kind == "first":
        wall, cpu, r = run(task["case"], task["fidelity"])
        wall2, cpu2, _ = run(task["case"], task["fidelity"])
        res = {"import_s": import_s, "first_s": wall, "warm_s": wall2}
    elif kind == "level":
        structure.FIDELITY[task["name"]] = task["level"]
        model.FIDELITIES = tuple(model.FIDELITIES) + (task["name"],)
        res = {}
    elif kind == "runs":
        walls, cpus, r = [], [], None
        for _ in range(task["repeats"]):
            wall, cpu, r = run(task["case"], task["fidelity"])
            walls.append(wall); cpus.append(cpu)
        res = {"wall_s": statistics.median(walls), "cpu_s": statistics.median(cpus), "status": r.status,
               "steps": r.info.get("steps"), "newton": r.info.get("newton_iterations"),
               "dofs": r.info.get("n_dofs"), "points": r.info.get("n_section_points"), "force_N": r.force_N}
    elif kind == "campaign":
        w, c = time.perf_counter(), time.process_time()
        st = [simulate(LoadCase(*case), load_params(), "default").status for case in task["cases"]]
        res = {"wall_s": time.perf_counter() - w, "cpu_s": time.process_time() - c, "ok": st.count("ok")}
    print(json.dumps(res), file=out, flush=True)
'''


class Worker:
    """A solver process: PYTHONPATH at ``tree``; answers one JSON task per line."""

    def __init__(self, tree: Path, env_extra: dict | None = None):
        env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
        env.update(env_extra or {})
        self.proc = subprocess.Popen([sys.executable, "-c", _WORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, env=env, cwd=tempfile.gettempdir())
        self.ready = self._read()

    def _read(self):
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("the solver worker died")
        return json.loads(line)

    def ask(self, **task):
        self.proc.stdin.write(json.dumps(task) + "\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self):
        self.proc.stdin.close()
        self.proc.wait(timeout=60)


def _first_call(tree: Path, cache_dir: str | None):
    """Import and first run in a fresh process (with NUMBA_CACHE_DIR = cache_dir when given)."""
    w = Worker(tree, {"NUMBA_CACHE_DIR": cache_dir} if cache_dir else None)
    try:
        return w.ask(kind="first", case=list(CASES[0]), fidelity="default")
    finally:
        w.close()


def _machine():
    def stat():
        with open("/proc/stat") as fh:
            cpu = fh.readline().split()[1:]
        return [int(x) for x in cpu]
    try:
        return {"loadavg": open("/proc/loadavg").read().split()[:3], "stat": stat()}
    except OSError:  # pragma: no cover - not Linux
        return {"loadavg": ["?"] * 3, "stat": None}


def _steal_share(before, after):
    if not before["stat"] or not after["stat"]:
        return None
    d = [b - a for a, b in zip(before["stat"], after["stat"])]
    total = sum(d[:8])
    return d[7] / total if total and len(d) > 7 else None


def _table6_cases():
    sys.path.insert(0, str(ROOT))
    from rsm.reference import read_table
    return [[float(r.angle_deg), float(r.pull_mm_s), float(r.twist_rad_s)] for r in read_table("table6_runs.csv").itertuples()]


def main() -> int:
    repeats = int(os.environ.get("SOLVER_BENCH_REPEATS", 3))
    campaign = int(os.environ.get("SOLVER_BENCH_CAMPAIGN", 1))
    with_base = int(os.environ.get("SOLVER_BENCH_BASELINE", 1))
    tmp = Path(tempfile.mkdtemp(prefix="bench_solver_"))
    before = _machine()
    started = time.perf_counter()
    workers = {}
    stack = ExitStack()   # the baseline worktree, removed after the workers that run in it close
    try:
        base_tree = stack.enter_context(baseline_worktree(tmp)) if with_base else None
        # first-call costs, each in a fresh process: the compiled solver with an empty compile cache,
        # then with the cache it just wrote; the previous solver has no compile step
        cold_cache = str(tmp / "numba-cache")
        first = {"new, empty compile cache": _first_call(ROOT, cold_cache),
                 "new, warm compile cache": _first_call(ROOT, cold_cache)}
        if base_tree:
            first["previous"] = _first_call(base_tree, None)
        print("first call:", json.dumps(first), flush=True)

        workers["new"] = Worker(ROOT, {"NUMBA_CACHE_DIR": cold_cache})
        if base_tree:
            workers["previous"] = Worker(base_tree)
        for w in workers.values():       # warm both (imports, compile-cache load, scikit-fem meshes)
            w.ask(kind="runs", case=list(CASES[0]), fidelity="coarse", repeats=1)
        runs = {}
        for case in CASES:
            for fid in FIDELITIES:
                for name, w in workers.items():
                    runs[(name, tuple(case), fid)] = r = w.ask(kind="runs", case=list(case), fidelity=fid,
                                                               repeats=repeats)
                    print(name, case, fid, json.dumps(r), flush=True)
        workers["new"].ask(kind="level", name="x4", level=X4_LEVEL)
        scaling = {}
        for case in CASES:
            scaling[tuple(case)] = workers["new"].ask(kind="runs", case=list(case), fidelity="x4",
                                                      repeats=max(1, repeats // 2))
            print("new", case, "x4", json.dumps(scaling[tuple(case)]), flush=True)
        camp = {}
        if campaign:
            cases = _table6_cases()
            for name, w in workers.items():
                camp[name] = w.ask(kind="campaign", cases=cases)
                print(name, "campaign", json.dumps(camp[name]), flush=True)
    finally:
        for w in workers.values():
            w.close()
        stack.close()
        shutil.rmtree(tmp, ignore_errors=True)
    after = _machine()
    lines = _report(first, runs, scaling, camp, repeats, before, after, time.perf_counter() - started, with_base)
    out = ROOT / "reports" / "bench_solver.md"
    out.parent.mkdir(exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {out}")
    return 0


def _report(first, runs, scaling, camp, repeats, before, after, elapsed, with_base):
    lines = ["# Solver benchmark", "",
             f"This implementation against the previous one (commit {BASELINE_COMMIT}, the numpy solver before "
             "issue 12), measured in the same command: each in its own worker process started with the same "
             f"interpreter, taking the same tasks in alternation. Medians over {repeats} repeats; wall and CPU "
             "time of the worker (CPU time is what the run itself used when the cores are shared).", "",
             "## Per run", "",
             "| case | fidelity | previous wall (s) | new wall (s) | ratio (wall) | previous CPU (s) | new CPU (s) "
             "| ratio (CPU) | steps new/prev | target |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for case in CASES:
        for fid in FIDELITIES:
            n = runs[("new", tuple(case), fid)]
            p = runs.get(("previous", tuple(case), fid))
            label = f"{case[0]:g} deg, {case[1]:g} mm/s, {case[2]:g} rad/s"
            if p:
                rw, rc = p["wall_s"] / n["wall_s"], p["cpu_s"] / n["cpu_s"]
                target = "" if fid != "default" else ("met" if min(rw, rc) >= TARGET_RATIO else
                                                      f"**missed** (>= {TARGET_RATIO:g}x)")
                lines.append(f"| {label} | {fid} | {p['wall_s']:.3f} | {n['wall_s']:.3f} | {rw:.1f}x | "
                             f"{p['cpu_s']:.3f} | {n['cpu_s']:.3f} | {rc:.1f}x | {n['steps']}/{p['steps']} | {target} |")
            else:
                lines.append(f"| {label} | {fid} | - | {n['wall_s']:.3f} | - | - | {n['cpu_s']:.3f} | - | "
                             f"{n['steps']} | |")
    if camp:
        lines += ["", "## The Table 6 campaign (36 runs, default fidelity, serial, one process)", "",
                  "| implementation | wall (s) | CPU (s) | ok runs | per run (s) |", "|---|---|---|---|---|"]
        for name, c in camp.items():
            lines.append(f"| {name} | {c['wall_s']:.1f} | {c['cpu_s']:.1f} | {c['ok']} | {c['wall_s'] / 36:.3f} |")
        if "previous" in camp:
            c, p = camp["new"], camp["previous"]
            met = "met" if c["wall_s"] <= TARGET_CAMPAIGN_S else f"**missed** (<= {TARGET_CAMPAIGN_S:g} s)"
            lines.append(f"| ratio | {p['wall_s'] / c['wall_s']:.1f}x | {p['cpu_s'] / c['cpu_s']:.1f}x | | {met} |")
    lines += ["", "## First call (a fresh process: import and the first default run, minus a warm run)", "",
              "| implementation | import (s) | first run (s) | warm run (s) | extra cost of the first call (s) | "
              f"target (<= {TARGET_FIRST_CALL_S:g} s) |", "|---|---|---|---|---|---|"]
    for name, f in first.items():
        extra = f["import_s"] + f["first_s"] - f["warm_s"]
        ok = "met" if extra <= TARGET_FIRST_CALL_S else "**missed**"
        lines.append(f"| {name} | {f['import_s']:.2f} | {f['first_s']:.2f} | {f['warm_s']:.3f} | {extra:.2f} | "
                     f"{ok if name.startswith('new') else ''} |")
    lines += ["", "`make setup` compiles the kernels once (`solver.kernels.warm_up()`), so on a fresh clone set up "
              "with it the first `rsm solve` pays the warm-cache cost; the cache lives in the user's cache "
              "directory (NUMBA_CACHE_DIR, default ~/.cache/rsm-apple/numba), never in the repository.", "",
              "## Per-run time against model size (this implementation, CPU time)", "",
              "| case | level | DOFs | section points | steps | Newton iterations | CPU (s) | "
              "us per (iteration x DOF) | us per (iteration x section point) |", "|---|---|---|---|---|---|---|---|---|"]
    for case in CASES:
        rows = [(fid, runs[("new", tuple(case), fid)]) for fid in FIDELITIES] + [("x4 (bench only)", scaling[tuple(case)])]
        for fid, r in rows:
            its = r["newton"] or 1
            lines.append(f"| {case[0]:g} deg, {case[1]:g} mm/s, {case[2]:g} rad/s | {fid} | {r['dofs']} | "
                         f"{r['points']} | {r['steps']} | {its} | {r['cpu_s']:.3f} | "
                         f"{1e6 * r['cpu_s'] / (its * r['dofs']):.2f} | {1e6 * r['cpu_s'] / (its * r['points']):.2f} |")
    lines += [""] + _growth(runs, scaling)
    steal = _steal_share(before, after)
    lines += ["", f"Machine: {os.cpu_count()} cores shared with other work; load average "
              f"{' '.join(before['loadavg'])} before, {' '.join(after['loadavg'])} after"
              + (f"; steal {steal:.1%} of CPU time over the {elapsed:.0f} s of the benchmark" if steal is not None else "")
              + "."]
    if not with_base:
        lines.append("The previous implementation was not measured (SOLVER_BENCH_BASELINE=0).")
    return lines


def _growth(runs, scaling):
    """How the per-run CPU time grows with the model: least-squares exponents over the four
    levels of CPU ~ (DOFs x Newton iterations)^p and CPU ~ DOFs^q."""
    import numpy as np
    out = []
    for case in CASES:
        rows = [runs[("new", tuple(case), fid)] for fid in FIDELITIES] + [scaling[tuple(case)]]
        cpu = np.log([r["cpu_s"] for r in rows])
        work = np.log([r["dofs"] * (r["newton"] or 1) for r in rows])
        dofs = np.log([r["dofs"] for r in rows])
        p = np.polyfit(work, cpu, 1)[0]
        q = np.polyfit(dofs, cpu, 1)[0]
        out.append(f"Growth, {case[0]:g} deg, {case[1]:g} mm/s, {case[2]:g} rad/s (coarse to x4, DOFs x{rows[-1]['dofs'] / rows[0]['dofs']:.1f}): "
                   f"CPU ~ (DOFs x iterations)^{p:.2f}, CPU ~ DOFs^{q:.2f} (the iterations grow with the finer step limits).")
    out += ["", "Near-linear in DOFs x Newton iterations: the band LU is O(n b^2) with a bandwidth b that does "
            "not grow with refinement (a tree of short beams), and the element work is linear in elements and "
            "section points."]
    return out


if __name__ == "__main__":
    sys.exit(main())
