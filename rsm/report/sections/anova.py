"""ANOVA and fit statistics of both fits next to the paper's Tables 7 and 8 (a study of its own: its
fits' ANOVA alone), and each fit's Fit Summary when ``rsm fit --fit-summary`` made one."""
from __future__ import annotations

from .. import compare, own
from ..blocks import Section
from ..context import ReportStudy

ORDER = 30


def build(study: ReportStudy) -> Section:
    files = study.files
    blocks: list = []
    if not study.paper:
        blocks += study.missing("fit", "the fit of our runs")
        sources = study.fit_sources()
        for r in own.responses_of(sources):
            for src in sources:
                if src.response(r) is not None:
                    blocks += study.safe(own.fit_summary_blocks, src, r, what=f"fit summary {r}", default=[])
                    for fn in (own.anova_table, own.fit_statistics_table):
                        t = study.safe(fn, src, r, what=f"ANOVA {r}")
                        if t is not None:
                            blocks.append(t)
        return Section("anova", "ANOVA and fit statistics", tuple(blocks))
    blocks += study.missing("paper_fit", "the refit of the paper's Table 6")
    blocks += study.missing("fit", "the fit of our runs")
    for r in compare.responses_of(files):
        for t in (study.safe(compare.anova_table, files, r, "ss", what=f"ANOVA {r}"),
                  study.safe(compare.anova_table, files, r, "fp", what=f"ANOVA {r}"),
                  study.safe(compare.fit_statistics_table, files, r, what=f"fit statistics {r}")):
            if t is not None:
                blocks.append(t)
        for src in study.fit_sources():   # after the comparison: the paper prints no fit summary
            if src.response(r) is not None:
                blocks += study.safe(own.fit_summary_blocks, src, r, what=f"fit summary {r}", default=[])
    return Section("anova", study.title("ANOVA and fit statistics", "Tables 7 and 8"), tuple(blocks))
