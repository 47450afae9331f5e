"""What ``rsm run --json`` wrote about a campaign, read back: the counts of the campaign
(:class:`~rsm.runs.campaign.CampaignSummary`'s) and the settings it ran with."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..format import number

# written by every command, not part of the campaign's own summary
PROVENANCE_KEYS = ("rsm_version", "command", "paths_written")


@dataclass(frozen=True)
class RunSummary:
    runs: int                     # distinct runs
    solved: int
    reused: int
    failed: int
    statuses: dict                # final status -> number of distinct runs
    wall_s: float | None
    document: dict = field(default_factory=dict, repr=False)   # the JSON as read (what to_dict gives back)

    @classmethod
    def from_dict(cls, d: dict) -> "RunSummary":
        wall = d.get("wall_s")
        return cls(int(d["runs"]), int(d["solved"]), int(d["reused"]), int(d["failed"]),
                   {str(k): int(v) for k, v in (d.get("statuses") or {}).items()},
                   None if wall is None else float(wall), dict(d))

    def to_dict(self) -> dict:
        return dict(self.document)

    def to_frame(self):
        """Every setting and count of the campaign as (field, value) rows, in the file's order; a
        flat mapping (statuses, executor) as one 'key: value, ...' value; lists left out."""
        import pandas as pd

        rows = []
        for k, v in self.document.items():
            if k in PROVENANCE_KEYS:
                continue
            if isinstance(v, dict) and all(not isinstance(x, (dict, list)) for x in v.values()):
                v = ", ".join(f"{a}: {b if isinstance(b, str) else number(b)}" for a, b in v.items())
            if not isinstance(v, (dict, list)):
                rows.append({"field": k, "value": v})
        return pd.DataFrame(rows, columns=["field", "value"])
