"""The solver validation (``rsm validate --json``) as typed objects read back from its JSON, with
its tables as DataFrames."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..format import finite

MOTIONS = ("pull_only", "twist_only")
VERIFICATION_TABLES = ("analytic", "summary", "runs")   # the keys of the JSON's "verification"


@dataclass(frozen=True)
class ValidationTarget:
    """One target: our value against the measured or simulated ``reference``, within ``tolerance``
    (a fraction; None for a target that is a location rather than a size)."""

    target: str
    ours: float | None
    reference: float | None
    unit: str
    relative_difference: float | None
    tolerance: float | None
    passed: bool | None

    @classmethod
    def from_dict(cls, d: dict) -> "ValidationTarget":
        return cls(str(d["target"]), finite(d.get("ours")), finite(d.get("reference")), str(d.get("unit") or ""),
                   finite(d.get("relative_difference")), finite(d.get("tolerance")),
                   None if d.get("pass") is None else bool(d["pass"]))

    def to_dict(self) -> dict:
        return {"target": self.target, "ours": self.ours, "reference": self.reference, "unit": self.unit,
                "relative_difference": self.relative_difference, "tolerance": self.tolerance, "pass": self.passed}


@dataclass(frozen=True)
class ForceAngleCurve:
    """Our force (N) and peak torque (N mm) against the angle (°) for one motion, at ``speed``
    (mm/s for pull only, rad/s for twist only)."""

    motion: str                # "pull_only" or "twist_only"
    speed_name: str            # "pull_mm_s" or "twist_rad_s"
    speed: float | None
    points: tuple[dict, ...]   # {angle_deg, status, force_N, time_s, peak_torque_Nmm, ...} as the solver gave them


@dataclass(frozen=True)
class SolverValidation:
    fidelity: str
    solver_version: str
    targets: tuple[ValidationTarget, ...]
    pure_pull: tuple[dict, ...]           # per angle: ours and the paper's values (lab, orchard, ANSYS)
    curves: tuple[ForceAngleCurve, ...]
    table6_source: str
    table6_summary: dict                  # response -> {n, rms, rms_relative, signed_at_max, max_at_order, ...}
    sensitivity: tuple[dict, ...]
    notes: tuple[str, ...]
    params: dict
    # analytic checks, and the runs and summary of mesh and step convergence (empty when skipped)
    verification: dict = field(default_factory=dict)
    document: dict = field(default_factory=dict, repr=False)   # the JSON as read (what to_dict gives back)

    @classmethod
    def from_dict(cls, d: dict) -> "SolverValidation":
        fa = d.get("force_angle") or {}
        curves = []
        for motion in MOTIONS:
            cur = fa.get(motion)
            if isinstance(cur, dict):
                speed_name = "pull_mm_s" if motion == "pull_only" else "twist_rad_s"
                curves.append(ForceAngleCurve(motion, speed_name, finite(cur.get(speed_name)),
                                              tuple(dict(p) for p in cur.get("ours") or ())))
        t6 = d.get("table6") or {}
        return cls(str(d.get("fidelity", "")), str(d.get("solver_version", "")),
                   tuple(ValidationTarget.from_dict(t) for t in d["targets"]),
                   tuple(dict(r) for r in d.get("pure_pull") or ()), tuple(curves), str(t6.get("source", "")),
                   {str(k): dict(v) for k, v in (t6.get("summary") or {}).items()},
                   tuple(dict(r) for r in d.get("sensitivity") or ()), tuple(str(n) for n in d.get("notes") or ()),
                   dict(d.get("params") or {}),
                   dict(d["verification"]) if isinstance(d.get("verification"), dict) else {}, dict(d))

    def to_dict(self) -> dict:
        return dict(self.document)

    TABLES = ("targets", "pure_pull", "table6", "sensitivity", *MOTIONS, *VERIFICATION_TABLES)

    def to_frame(self, table: str = "targets"):
        """``targets``, ``pure_pull``, ``table6`` (the summary per response), ``sensitivity``, a
        force-angle curve (``pull_only``, ``twist_only``), or the verification's ``analytic`` checks,
        convergence ``summary`` (per case and fidelity) and ``runs`` (every solve) as a DataFrame."""
        import pandas as pd

        if table in VERIFICATION_TABLES:
            rows = self.verification.get(table)
            return pd.DataFrame([dict(r) for r in rows] if isinstance(rows, list) else [])

        if table == "targets":
            return pd.DataFrame([t.to_dict() for t in self.targets])
        if table == "pure_pull":
            return pd.DataFrame(list(self.pure_pull))
        if table == "table6":
            return pd.DataFrame([{"response": r, **s} for r, s in self.table6_summary.items()])
        if table == "sensitivity":
            return pd.DataFrame(list(self.sensitivity))
        if table in MOTIONS:
            cur = next((c for c in self.curves if c.motion == table), None)
            return pd.DataFrame(list(cur.points) if cur is not None else [])
        raise ValueError(f"table must be one of {', '.join(self.TABLES)}, not {table!r}")
