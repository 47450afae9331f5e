"""Force–angle curve data for the report's Figures 25/27 panel: ours from the solver validation
file written by ``rsm validate``, the paper's from the reference files (Section 2.5–2.7 values,
measured means, and Table 6's single-motion runs)."""
from __future__ import annotations

import pandas as pd

from .bao2024 import label, paper_table
from .load import JsonPiece, finite
from .table import fmt


def paper_points() -> list[dict]:
    """The paper's force–angle values (Section 2.5–2.7 ANSYS points, Section 2.6 orchard means)."""
    pts: list[dict] = []
    sim = paper_table("simulation_points.csv")
    if sim is not None:
        for _, r in sim.iterrows():
            q, unit = str(r["quantity"]), str(r["unit"])
            case = str(r["case"])
            angle = str(r["angle_deg"]) if not pd.isna(r["angle_deg"]) else ""
            value = str(r["value"])
            if q == "max_force" and unit == "N":
                pts.append({"label": case, "quantity": "force", "angle_deg": float(angle), "value": float(value)})
            elif q == "max_force_peak":
                pts.append({"label": case + " peak", "quantity": "force", "angle_deg": float(angle),
                            "value": float(value)})
            elif q == "torque_peak":
                pts.append({"label": case + " peak", "quantity": "torque", "angle_deg": float(angle),
                            "value": float(value)})
            elif q == "max_force_minimum_angle":
                pts.append({"label": case + ": force minimum near", "quantity": "force", "angle_deg": float(value),
                            "value": None})
            elif q == "torque_range" and "-" in angle and "-" in value:
                a0, a1 = (float(x) for x in angle.split("-"))
                v0, v1 = (float(x) for x in value.split("-"))
                pts.append({"label": case + " torque range", "quantity": "torque", "angle_lo": a0, "angle_hi": a1,
                            "lo": v0, "hi": v1})
    meas = paper_table("measurements.csv")
    if meas is not None:
        sel = meas[(meas["quantity"] == "max_force") & meas["angle_deg"].notna() & meas["pull_mm_s"].isna()
                   & meas["twist_rad_s"].notna()]
        for test, g in sel.groupby("test", sort=False):
            pts.append({"label": f"measured: {test}" + (" (mean of repeats)" if len(g) > 1 else ""),
                        "quantity": "force", "angle_deg": float(g["angle_deg"].iloc[0]),
                        "value": float(g["value"].mean()), "open": True})
    return pts


def our_curves(piece: JsonPiece | None) -> list[dict]:
    """Our force–angle curves from the validation JSON: any list of records with angle_deg and
    a force, grouped by a case/mode/curve field when there is one."""
    if piece is None:
        return []
    out: list[dict] = []

    def add(lbl, recs):
        recs = [x for x in recs if finite(x.get("angle_deg")) is not None and
                finite(x.get("force_N", x.get("peak_force_N"))) is not None]
        if len(recs) < 2:
            return
        recs.sort(key=lambda x: float(x["angle_deg"]))
        torque = [finite(x.get("torque_Nmm", x.get("peak_torque_Nmm"))) for x in recs]
        out.append({"label": lbl, "angle_deg": [float(x["angle_deg"]) for x in recs],
                    "force_N": [float(x.get("force_N", x.get("peak_force_N"))) for x in recs],
                    "torque_Nmm": torque if all(t is not None for t in torque) else None})

    def walk(node, path):
        if isinstance(node, dict):
            # {"angle_deg": [...], "force_N": [...]} column form
            if isinstance(node.get("angle_deg"), list) and isinstance(node.get("force_N", node.get("peak_force_N")), list):
                a = node["angle_deg"]
                f = node.get("force_N", node.get("peak_force_N"))
                t = node.get("torque_Nmm", node.get("peak_torque_Nmm"))
                recs = [{"angle_deg": a[i], "force_N": f[i], **({"torque_Nmm": t[i]} if isinstance(t, list) and
                                                                 len(t) == len(a) else {})}
                        for i in range(min(len(a), len(f)))]
                add(str(node.get("label", node.get("name", path))), recs)
                return
            for k, v in node.items():
                walk(v, f"{path}.{k}" if path else k)
        elif isinstance(node, list) and node and all(isinstance(x, dict) for x in node):
            if any("angle_deg" in x for x in node) and any(("force_N" in x or "peak_force_N" in x) for x in node):
                group_key = next((k for k in ("case", "mode", "curve", "motion", "load") if k in node[0]), None)
                if group_key:
                    groups: dict[str, list] = {}
                    for x in node:
                        groups.setdefault(str(x.get(group_key)), []).append(x)
                    for g, recs in groups.items():
                        add(g, recs)
                else:
                    add(path, node)
            else:
                for i, v in enumerate(node):
                    walk(v, f"{path}[{i}]")

    fa = piece.data.get("force_angle")
    if isinstance(fa, dict) and any(isinstance(v, dict) and isinstance(v.get("ours"), list) for v in fa.values()):
        # rsm validate's form: force_angle.{pull_only,twist_only}.ours = [{angle_deg, force_N, peak_torque_Nmm}]
        for key, cur in fa.items():
            if isinstance(cur, dict) and isinstance(cur.get("ours"), list):
                speed = next((f"{label(k)} {fmt(finite(cur[k]))}" for k in ("pull_mm_s", "twist_rad_s")
                              if finite(cur.get(k)) is not None), "")
                add(key.replace("_", " ") + (f" at {speed}" if speed else ""),
                    [r for r in cur["ours"] if isinstance(r, dict)])
        return out
    walk(piece.data, "")
    return out


def paper_table6_points() -> list[dict]:
    """Table 6's runs with one motion only (twist 0: pull only; pull 0: twist only), by speed."""
    t6 = paper_table("table6_runs.csv")
    pts = []
    if t6 is None:
        return pts
    for motion, zero, speed in (("pull only", "twist_rad_s", "pull_mm_s"), ("twist only", "pull_mm_s", "twist_rad_s")):
        sel = t6[(t6[zero] == 0) & (t6[speed] > 0)]
        for v, g in sel.groupby(speed):
            for _, r in g.iterrows():
                pts.append({"label": f"Table 6, {motion}, {label(speed)} {fmt(float(v))}", "quantity": "force",
                            "angle_deg": float(r["angle_deg"]), "value": float(r["force_N"]), "open": True})
    return pts
