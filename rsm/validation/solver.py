"""Validation of the solver against the paper's measurements and simulations.

Builds the validation table as plain data (``run_validation``) and writes it as JSON,
Markdown, CSV and PNG curves (``write_validation``). Reference values are read from the
package's copy of the paper's tables (rsm.reference); they enter only the comparison.
"""
from __future__ import annotations

import csv
import dataclasses
import io
from pathlib import Path

import numpy as np

from solver import SOLVER_VERSION, LoadCase, load_params, simulate

from ..format import finite, general, markdown_table

PULL_MM_S = 5.0          # the paper's pull speed for Sections 2.5 and 2.7.2
TWIST_ONLY_RAD_S = 1.57  # our twist-only curve: the centre level of the paper's design (Table 6)
FORCE_TOL, DISP_TOL = 0.10, 0.15
VISCOSITIES_S = (1e-5, 1e-4, 1e-3)
HARDENING_MPA = (5.0, 100.0)      # around the default 24.2 (plastic strain 0.1 to failure)
AZIMUTHS_DEG = (0.0,)             # the pull in the plane of the branch, against the default 90
TILTS = (0.0, 1.0)                # fruit tilt prescribed / free (the other one than the default is run)
# The first lines of the Markdown and CSV tables: how a rerun tells its earlier tables from a user's files.
MARKDOWN_TITLE = "# Solver validation ("
CSV_HEADER = "section,case,quantity,ours,reference,reference_source,relative_difference,pass"


def _reference():
    from ..reference import read_table
    meas = read_table("measurements.csv")
    sim = read_table("simulation_points.csv")
    t6 = read_table("table6_runs.csv")
    return meas, sim, t6


def _lab(meas, angle, quantity):
    rows = meas[(meas["test"].str.contains("(lab)", regex=False)) & (meas["angle_deg"].astype(str) == str(angle))
                & (meas["quantity"] == quantity)]
    return float(rows["value"].iloc[0]) if len(rows) else None


def _orchard_mean(meas, angle):
    rows = meas[(meas["test"].str.startswith("orchard")) & (meas["angle_deg"].astype(str) == str(angle))
                & (meas["quantity"] == "max_force")]
    return float(rows["value"].astype(float).mean()) if len(rows) else None


def _paper_sim(sim, case_word, quantity):
    rows = sim[sim["case"].str.contains(case_word, regex=False) & (sim["quantity"] == quantity)]
    return float(rows["value"].iloc[0]) if len(rows) else None


def _rel(ours, ref):
    if ours is None or ref is None or ref == 0:
        return None
    return (ours - ref) / ref


class _Runner:
    """Solves load cases once each (cached by inputs), with an optional progress callback."""

    def __init__(self, params, fidelity, progress=None):
        self.params, self.fidelity, self.progress = params, fidelity, progress
        self.cache = {}

    def __call__(self, case: LoadCase, params=None):
        key = (case, params)
        if key not in self.cache:
            self.cache[key] = simulate(case, params or self.params, self.fidelity)
            if self.progress:
                self.progress()
        return self.cache[key]


def _summary(res):
    return {"status": res.status, "force_N": res.force_N, "time_s": res.time_s,
            "peak_torque_Nmm": res.info.get("peak_torque_Nmm"),
            "displacement_at_peak_mm": res.info.get("displacement_at_peak_mm"),
            "specimen_displacement_at_peak_mm": res.info.get("specimen_displacement_at_peak_mm"),
            "failure_displacement_mm": (res.info.get("displacement_at_end_mm") if res.status == "ok" else None),
            "reason": res.reason}


def count_runs(angle_step_deg=10, table6_limit=None, runs=None, sensitivity=True, verification=True):
    """How many solver runs ``run_validation`` needs (for a progress bar)."""
    angles = len(np.arange(0, 90 + 1e-9, angle_step_deg))
    n = 2 * angles + 2
    if runs is None:
        n += 36 if table6_limit is None else min(table6_limit, 36)
    if sensitivity:
        n += 2 * (len(VISCOSITIES_S) - 1) + 2 * len(HARDENING_MPA) + 3 * len(AZIMUTHS_DEG) + 3
    if verification:
        from .verification import count_runs as verification_runs
        n += verification_runs()
    return n


def run_validation(fidelity="default", angle_step_deg=10, table6_limit=None, runs=None,
                   sensitivity=True, params=None, progress=None, verification=True) -> dict:
    """The validation table as a dict (see module docstring); ``verification``: with the mesh and
    step convergence, energy balance and analytic checks of ``rsm.validation.verification``.

    ``runs``: a DataFrame of earlier results (columns angle_deg, pull_mm_s, twist_rad_s,
    force_N, time_s, status) used for the Table 6 comparison instead of solving again.
    """
    meas, sim, t6 = _reference()
    p = params or load_params()
    solve = _Runner(p, fidelity, progress)
    targets = []

    # --- pure pull at 0 and 90 degrees -------------------------------------------------
    pure = []
    for angle, word in ((0, "normal"), (90, "tangential")):
        res = solve(LoadCase(angle, PULL_MM_S, 0.0))
        row = {"angle_deg": angle, "pull_mm_s": PULL_MM_S, **_summary(res),
               "lab_force_N": _lab(meas, angle, "max_force"),
               "lab_failure_displacement_mm": _lab(meas, angle, "failure_displacement"),
               "orchard_mean_force_N": _orchard_mean(meas, angle),
               "paper_sim_force_N": _paper_sim(sim, word, "max_force"),
               "paper_sim_failure_displacement_mm": _paper_sim(sim, word, "failure_displacement")}
        pure.append(row)
        for name, ours, ref, tol, unit in (
                ("peak force", row["force_N"], row["lab_force_N"], FORCE_TOL, "N"),
                ("failure displacement (stalk end relative to the branch face, at the peak)",
                 row["specimen_displacement_at_peak_mm"], row["lab_failure_displacement_mm"], DISP_TOL, "mm")):
            rel = _rel(ours, ref)
            targets.append({"target": f"{name} at {angle} deg within {tol:.0%} of the lab mean",
                            "ours": ours, "reference": ref, "unit": unit, "relative_difference": rel,
                            "tolerance": tol, "pass": bool(rel is not None and abs(rel) <= tol)})

    # --- force-angle curves -------------------------------------------------------------
    angles = [float(a) for a in np.arange(0, 90 + 1e-9, angle_step_deg)]
    pull_curve = [{"angle_deg": a, **_summary(solve(LoadCase(a, PULL_MM_S, 0.0)))} for a in angles]
    twist_curve = [{"angle_deg": a, **_summary(solve(LoadCase(a, 0.0, TWIST_ONLY_RAD_S)))} for a in angles]
    ok = [r for r in pull_curve if r["force_N"] is not None]
    a_min = min(ok, key=lambda r: r["force_N"])["angle_deg"] if ok else None
    targets.append({"target": "minimum of the pull-only force-angle curve between 50 and 70 deg",
                    "ours": a_min, "reference": _paper_sim(sim, "pull only", "max_force_minimum_angle"),
                    "unit": "deg", "relative_difference": None, "tolerance": None,
                    "pass": bool(a_min is not None and 50 <= a_min <= 70)})
    paper_pull = [{"angle_deg": float(r.angle_deg), "pull_mm_s": float(r.pull_mm_s), "force_N": float(r.force_N)}
                  for r in t6.itertuples() if r.twist_rad_s == 0]
    paper_twist = [{"angle_deg": float(r.angle_deg), "twist_rad_s": float(r.twist_rad_s), "force_N": float(r.force_N)}
                   for r in t6.itertuples() if r.pull_mm_s == 0]
    torques = [r["peak_torque_Nmm"] for r in pull_curve if r["angle_deg"] >= 20 and r["status"] == "ok"]
    curves = {"pull_only": {"pull_mm_s": PULL_MM_S, "ours": pull_curve, "paper_table6": paper_pull,
                            "paper_minimum_angle_deg": _paper_sim(sim, "pull only", "max_force_minimum_angle"),
                            "paper_torque_range_20_90_Nmm": "47.29-52.74",
                            "ours_torque_range_20_90_Nmm": [min(torques), max(torques)] if torques else None},
              "twist_only": {"twist_rad_s": TWIST_ONLY_RAD_S, "ours": twist_curve, "paper_table6": paper_twist,
                             "paper_peak": {"angle_deg": 60, "force_N": _paper_sim(sim, "twist only", "max_force_peak"),
                                            "torque_Nmm": _paper_sim(sim, "twist only", "torque_peak")}}}

    # --- Table 6 ------------------------------------------------------------------------
    rows = []
    source = "solved here"
    lookup = None
    if runs is not None:
        source = "rsm run results"
        lookup = {(float(r.angle_deg), float(r.pull_mm_s), float(r.twist_rad_s)): r for r in runs.itertuples()}
    for r in t6.itertuples():
        if table6_limit is not None and len(rows) >= table6_limit:
            break
        key = (float(r.angle_deg), float(r.pull_mm_s), float(r.twist_rad_s))
        if lookup is not None:
            got = lookup.get(key)
            ours = {"status": getattr(got, "status", "missing") if got is not None else "missing",
                    "force_N": finite(getattr(got, "force_N", None)) if got is not None else None,
                    "time_s": finite(getattr(got, "time_s", None)) if got is not None else None}
        else:
            ours = _summary(solve(LoadCase(*key)))
        rows.append({"order": int(r.order), "angle_deg": key[0], "pull_mm_s": key[1], "twist_rad_s": key[2],
                     "paper_force_N": float(r.force_N), "ours_force_N": ours["force_N"],
                     "paper_time_s": float(r.time_s), "ours_time_s": ours["time_s"], "status": ours["status"]})
    table6 = {"source": source, "rows": rows, "summary": {
        "force_N": _diff_summary(rows, "paper_force_N", "ours_force_N"),
        "time_s": _diff_summary(rows, "paper_time_s", "ours_time_s")}}

    # --- uncertain parameter: the viscosity eta -----------------------------------------
    sens = []
    if sensitivity:
        for angle in (0, 90):
            for eta in VISCOSITIES_S:
                pe = dataclasses.replace(p, viscosity_s=eta)
                res = solve(LoadCase(angle, PULL_MM_S, 0.0), None if eta == p.viscosity_s else pe)
                sens.append({"parameter": "viscosity_s", "value": eta, "angle_deg": angle, **_summary(res)})
        tilts = tuple(t for t in TILTS if t != p.fruit_tilt_free)
        for name, values in (("stalk_hardening_modulus_MPa", HARDENING_MPA), ("azimuth_deg", AZIMUTHS_DEG),
                             ("fruit_tilt_free", tilts)):
            for value in values:
                pa = dataclasses.replace(p, **{name: value})
                for angle in (0, 90) if name == "stalk_hardening_modulus_MPa" else (30, 60, 90):
                    res = solve(LoadCase(angle, PULL_MM_S, 0.0), None if value == getattr(p, name) else pa)
                    sens.append({"parameter": name, "value": value, "angle_deg": angle, **_summary(res)})

    checks = None
    if verification:
        from .verification import run_verification
        checks = run_verification(p, fidelity, progress)

    return {"solver_version": SOLVER_VERSION, "fidelity": fidelity, "params": dataclasses.asdict(p),
            "targets": targets, "pure_pull": pure, "force_angle": curves, "table6": table6,
            "sensitivity": sens, **({"verification": checks} if checks is not None else {}),
            "notes": _notes(targets, pure, curves, table6, p)}


def _diff_summary(rows, ref, ours):
    pairs = [(r[ref], r[ours], r["order"]) for r in rows if r[ours] is not None]
    if not pairs:
        return {"n": 0, "rms": None, "max_abs": None, "max_at_order": None, "rms_relative": None}
    d = np.array([o - p for p, o, _ in pairs])
    rel = np.array([(o - p) / p for p, o, _ in pairs])
    i = int(np.argmax(np.abs(d)))
    return {"n": len(pairs), "n_missing": len(rows) - len(pairs), "rms": float(np.sqrt(np.mean(d ** 2))),
            "max_abs": float(np.abs(d)[i]), "max_at_order": pairs[i][2], "signed_at_max": float(d[i]),
            "rms_relative": float(np.sqrt(np.mean(rel ** 2))), "mean_difference": float(d.mean())}


def _notes(targets, pure, curves, table6, params):
    notes = []
    by = {t["target"]: t for t in targets}
    for t in targets:
        if not t["pass"]:
            notes.append(f"MISS: {t['target']} (ours {_fmt(t['ours'])} vs {_fmt(t['reference'])} {t['unit']}).")
    notes.append("Failure displacement: the lab value is the crosshead travel of a branch-layer-stalk specimen "
                 "held in grips, so the target compares the travel of the stalk's lower end relative to the "
                 "branch face at the force peak (stalk and layer deformation, no branch bending). The fruit's "
                 "own travel (column 'fruit travel') also includes the bending of 2 x 30 mm of branch with the "
                 "paper's radial modulus; the paper's Table 6 times (0.58 s at 10 mm/s at 0 deg) imply a "
                 "similar fruit travel of about 6 mm. The specimens' stalk length is not reported; ours is "
                 "Table 1's mean, 19.3 mm.")
    tilt_free = bool(params.fruit_tilt_free)
    if not by.get("minimum of the pull-only force-angle curve between 50 and 70 deg", {}).get("pass", True):
        notes.append("Force-angle minimum: " + (
            "with the fruit free to tilt in the gripper, fruit and stalk swing towards the pull and the layer "
            "ends in tension plus a bending moment that grows with the angle, so the force falls steadily "
            "from 0 to 90 deg; nothing in the model raises it again beyond 60 deg." if tilt_free else
            "with the gripped fruit's rotation prescribed, the stalk cannot swing into line with a steep pull "
            "before the bending moment at the joint breaks the layer, so the force keeps falling towards 90 deg."))
    notes.append("Torque: a layer with the stalk's section carries at most about (4/3) r^3 sigma_n = 14 N mm in "
                 "bending, while the paper reports 47-53 N mm on its layer for 20-90 deg: the paper's layer must "
                 "have been larger than the stalk's section (Table 3's specimen areas are 22-25 mm2 against the "
                 "stalk's 5.7 mm2).")
    notes.append("Fruit tilt: " + ("free (default; see the sensitivity table for prescribed tilt, which gives "
                                   "much lower oblique forces)." if tilt_free else "prescribed."))
    notes.append("Twist-only: the paper's twist is a 5 mm/s tangential displacement in a cylindrical system; ours "
                 "is a rigid rotation of the fruit about the end-effector axis, so times and forces differ in kind.")
    return notes


def _fmt(v):
    return general(v, missing="none")


# ----------------------------------------------------------------------------- output

def _table(columns, rows) -> str:
    return markdown_table(rows, columns) + "\n"


def markdown(report: dict) -> str:
    out = io.StringIO()
    w = out.write
    w(f"{MARKDOWN_TITLE}fidelity `{report['fidelity']}`, solver {report['solver_version']})\n\n")
    w("## Targets\n\n")
    w(_table(["target", "ours", "reference", "difference", "result"],
             [[t["target"], f"{_fmt(t['ours'])} {t['unit']}", f"{_fmt(t['reference'])} {t['unit']}",
               "" if t["relative_difference"] is None else f"{t['relative_difference']:+.1%}",
               "pass" if t["pass"] else "**miss**"] for t in report["targets"]]))
    w("\n## Pure pull at 5 mm/s\n\n")
    w(_table(["angle", "ours force (N)", "lab (N)", "orchard mean (N)", "paper FE (N)",
              "ours stalk-end travel at peak (mm)", "lab (mm)", "paper FE (mm)",
              "ours fruit travel at peak / at separation (mm)", "ours time (s)"],
             [[r["angle_deg"], _fmt(r["force_N"]), _fmt(r["lab_force_N"]), _fmt(r["orchard_mean_force_N"]),
               _fmt(r["paper_sim_force_N"]), _fmt(r["specimen_displacement_at_peak_mm"]),
               _fmt(r["lab_failure_displacement_mm"]), _fmt(r["paper_sim_failure_displacement_mm"]),
               f"{_fmt(r['displacement_at_peak_mm'])} / {_fmt(r['failure_displacement_mm'])}", _fmt(r["time_s"])]
              for r in report["pure_pull"]]))
    fa = report["force_angle"]
    w(f"\n## Force-angle curves\n\nPull only at {fa['pull_only']['pull_mm_s']:g} mm/s (paper: minimum near "
      f"{_fmt(fa['pull_only']['paper_minimum_angle_deg'])} deg, torque 47.29-52.74 N mm for 20-90 deg; ours "
      f"{_fmt_range(fa['pull_only']['ours_torque_range_20_90_Nmm'])} N mm); twist only at "
      f"{fa['twist_only']['twist_rad_s']:g} rad/s (paper: peak {_fmt(fa['twist_only']['paper_peak']['force_N'])} N "
      f"and {_fmt(fa['twist_only']['paper_peak']['torque_Nmm'])} N mm at 60 deg).\n\n")
    w(_table(["angle", "pull: force (N)", "pull: time (s)", "pull: peak torque (N mm)", "twist: force (N)",
              "twist: time (s)", "twist: peak torque (N mm)"],
             [[f"{a['angle_deg']:g}", _fmt(a["force_N"]), _fmt(a["time_s"]), _fmt(a["peak_torque_Nmm"]),
               _fmt(b["force_N"]), _fmt(b["time_s"]), _fmt(b["peak_torque_Nmm"])]
              for a, b in zip(fa["pull_only"]["ours"], fa["twist_only"]["ours"])]))
    t6 = report["table6"]
    w(f"\n## Table 6 (36 runs), ours ({t6['source']}) beside the paper's\n\n")
    for name in ("force_N", "time_s"):
        s = t6["summary"][name]
        if s["n"]:
            w(f"- {name}: RMS difference {s['rms']:.3g} (relative {s['rms_relative']:.1%}), mean difference "
              f"{s['mean_difference']:+.3g}, largest {s['signed_at_max']:+.3g} at run {s['max_at_order']} "
              f"({s['n']} runs compared, {s['n_missing']} without a result)\n")
    w("\n")
    w(_table(["run", "angle", "pull", "twist", "paper force", "ours force", "paper time", "ours time", "status"],
             [[r["order"], f"{r['angle_deg']:g}", f"{r['pull_mm_s']:g}", f"{r['twist_rad_s']:g}",
               f"{r['paper_force_N']:g}", _fmt(r["ours_force_N"]), f"{r['paper_time_s']:g}", _fmt(r["ours_time_s"]),
               r["status"]] for r in t6["rows"]]))
    if report["sensitivity"]:
        w("\n## Uncertain parameters (pure pull, 5 mm/s)\n\n")
        w(_table(["parameter", "value", "angle", "force (N)", "time (s)", "status"],
                 [[r["parameter"], f"{r['value']:g}", r["angle_deg"], _fmt(r["force_N"]), _fmt(r["time_s"]),
                   r["status"]] for r in report["sensitivity"]]))
    if report.get("verification"):
        w(verification_markdown(report["verification"]))
    w("\n## Notes\n\n")
    for n in report["notes"]:
        w(f"- {n}\n")
    return out.getvalue()


def _percent(v):
    return "—" if v is None else f"{v:.2%}"


def verification_markdown(ver: dict) -> str:
    """The verification section: the analytic checks, then mesh and step convergence per case."""
    out = io.StringIO()
    w = out.write
    w("\n## Verification: analytic checks, energy balance, mesh and step convergence\n\n")
    w(_table(["check", "ours", "bounds", "unit", "result"],
             [[c["check"], _fmt(c["ours"]), f"{_fmt(c['low'])} to {_fmt(c['high'])}", c["unit"],
               "pass" if c["pass"] else "**miss**"] for c in ver["analytic"]]))
    scales = ", ".join(f"{s:g}" for s in ver["step_scales"])
    w(f"\nEach case at every fidelity and step scale ({scales} x the parameters' step_scale). "
      "Step change: s = 1 against the finest step; mesh change: each fidelity against `fine`, both at the "
      "finest step; balance: the largest |energy balance error| / external work over the step scales.\n\n")
    w(_table(["angle", "pull", "twist", "fidelity", "force (N)", "time (s)", "step change: force", "time",
              "mesh change: force", "time", "balance"],
             [[f"{r['angle_deg']:g}", f"{r['pull_mm_s']:g}", f"{r['twist_rad_s']:g}", r["fidelity"],
               _fmt(r["force_N"]), _fmt(r["time_s"]), _percent(r["step_change_force"]),
               _percent(r["step_change_time"]), *(("reference",) * 2 if r["fidelity"] == ver["fidelities"][-1] else
                                                  (_percent(r["mesh_change_force"]), _percent(r["mesh_change_time"]))),
               _percent(r["max_relative_balance_error"])] for r in ver["summary"]]))
    return out.getvalue()


def _fmt_range(r):
    return "none" if not r else f"{r[0]:.3g}-{r[1]:.3g}"


def table_csv(report: dict) -> str:
    out = io.StringIO()
    wr = csv.writer(out, lineterminator="\n")
    wr.writerow(CSV_HEADER.split(","))
    for t in report["targets"]:
        wr.writerow(["target", t["target"], t["unit"], t["ours"], t["reference"], "lab mean / paper",
                     t["relative_difference"], t["pass"]])
    for r in report["force_angle"]["pull_only"]["ours"]:
        wr.writerow(["pull_only", f"angle {r['angle_deg']:g}", "force_N", r["force_N"], "", "", "", ""])
    for r in report["force_angle"]["twist_only"]["ours"]:
        wr.writerow(["twist_only", f"angle {r['angle_deg']:g}", "force_N", r["force_N"], "", "", "", ""])
    for r in report["table6"]["rows"]:
        for q in ("force_N", "time_s"):
            ours, ref = r[f"ours_{q}"], r[f"paper_{q}"]
            wr.writerow(["table6", f"run {r['order']}", q, ours, ref, "paper Table 6", _rel(ours, ref), ""])
    return out.getvalue()


def force_angle_figures(report: dict) -> dict:
    """The pull-only and twist-only force-angle curves, ours against Table 6's, as matplotlib
    Figures by curve name."""
    from ..figures import new_figure

    figures = {}
    for key, title, speed_key in (("pull_only", "pull only", "pull_mm_s"), ("twist_only", "twist only", "twist_rad_s")):
        cur = report["force_angle"][key]
        fig = new_figure(figsize=(6, 3.8))
        ax = fig.subplots()
        a = [r["angle_deg"] for r in cur["ours"] if r["force_N"] is not None]
        f = [r["force_N"] for r in cur["ours"] if r["force_N"] is not None]
        unit = "mm/s" if speed_key == "pull_mm_s" else "rad/s"
        ax.plot(a, f, "o-", label=f"ours ({cur[speed_key]:g} {unit})")
        speeds = sorted({r[speed_key] for r in cur["paper_table6"]})
        for i, s in enumerate(speeds):
            pts = sorted((r["angle_deg"], r["force_N"]) for r in cur["paper_table6"] if r[speed_key] == s)
            ax.plot(*zip(*pts), "s--", color=f"C{i + 1}", alpha=0.7, label=f"paper Table 6 ({s:g} {unit})")
        ax.set_xlabel("angle to the fruit axis (deg)")
        ax.set_ylabel("abscission force (N)")
        ax.set_title(f"Force-angle curve, {title}", fontsize=10)
        ax.legend(fontsize=8)
        fig.tight_layout()
        figures[key] = fig
    return figures


def plot_curves(report: dict, folder: Path) -> list[Path]:
    """Write ``force_angle_figures`` as PNGs in ``folder``."""
    from ..figures import save_figure

    return [save_figure(fig, Path(folder) / f"solver_force_angle_{key}.png", dpi=120)
            for key, fig in force_angle_figures(report).items()]
