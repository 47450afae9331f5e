"""Markdown report and JSON document of a diagnosis (one or more responses)."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..format import general as _f
from ..format import markdown_table
from .optimum import OptimumComparison
from .result import Diagnosis


# A transform is kept when it lowers the cross-validated RMSE on the normalised Box-Cox scale
# (rsm.diagnose.select.cv_normalised_rmse): in the response's units the untransformed fit wins under
# multiplicative noise by construction, so the errors reported there may rise with the transform.
TRANSFORM_NOTE = ("the transform was kept for its lower cross-validated RMSE on the normalised Box-Cox scale, "
                  "where fits on different scales compare; the errors in the response's units may rise with it")


def transform_added(d) -> bool:
    """Whether the diagnosis ``d`` added a Box-Cox transform."""
    return any(e.kind == "transform" for e in d.effects)


def _table(columns, rows) -> list[str]:
    return markdown_table(rows, columns).splitlines()


def json_document(diags: list[Diagnosis], command: list[str], version: str, optimum=None, plots=None,
                  inputs: dict | None = None) -> dict:
    """The ``--json`` document: for one response its fields at the top level (tests, effects,
    ambiguous, error_before, error_after, ...); for several, one such object per response under
    ``responses``. ``inputs`` (data path, factors with their coding ranges, base model order, order
    column, excluded columns) lets a later command such as ``rsm augment`` rebuild the problem."""
    per = {}
    for d in diags:
        body = d.to_dict()
        if plots and d.response in plots:
            body["plot"] = str(plots[d.response])
        per[d.response] = body
    if len(diags) == 1:
        doc = dict(per[diags[0].response])
    else:
        doc = {"responses": per}
    doc["command"] = list(command)
    doc["rsm_version"] = version
    if inputs is not None:
        doc["inputs"] = dict(inputs)
    if optimum is not None:
        doc["optimum"] = optimum.to_dict()
    return doc


@dataclass(frozen=True)
class DiagnoseDocument:
    """The ``rsm diagnose --json`` document read back: one :class:`Diagnosis` per response, the
    optimum comparison when goals were given, the residual plots (response -> path), the inputs
    and the provenance."""

    diagnoses: tuple[Diagnosis, ...]
    optimum: OptimumComparison | None = None
    plots: dict = field(default_factory=dict)
    inputs: dict | None = None
    command: tuple[str, ...] = ()
    rsm_version: str = ""

    @classmethod
    def from_dict(cls, doc: dict) -> "DiagnoseDocument":
        bodies = list(doc["responses"].values()) if isinstance(doc.get("responses"), dict) else [doc]
        opt = doc.get("optimum")
        return cls(tuple(Diagnosis.from_dict(b) for b in bodies),
                   OptimumComparison.from_dict(opt) if isinstance(opt, dict) else None,
                   {b["response"]: b["plot"] for b in bodies if isinstance(b.get("plot"), str)},
                   doc.get("inputs"), tuple(str(c) for c in doc.get("command") or ()), str(doc.get("rsm_version", "")))

    def to_dict(self) -> dict:
        return json_document(list(self.diagnoses), list(self.command), self.rsm_version, self.optimum, self.plots or None,
                             self.inputs)

    def diagnosis(self, response: str) -> Diagnosis:
        return next(d for d in self.diagnoses if d.response == response)


def markdown(diags: list[Diagnosis], data_path: str, command: list[str], plots=None, optimum=None) -> str:
    lines = ["# rsm diagnose", "", f"Data: `{data_path}`  ", f"Command: `{' '.join(command)}`", ""]
    for d in diags:
        lines += [f"## {d.response}", "", f"Base: {d.base_label}; {d.n_runs} runs; alpha {d.alpha:g}; "
                  f"selection repeated in {d.cv_repeats} x {d.cv_folds}-fold cross-validation.", "",
                  f"**Finding:** {d.conclusion}", ""]
        lines += ["### Detection tests on the base model (one Holm family)", "",
                  "Omnibus tests on the residuals, a partial F test of each candidate outside the factor space "
                  "added to the base model, and one test per run of its externally studentised residual "
                  "(the `outlier` row shows the largest), all Holm-adjusted together.", ""]
        lines += _table(["test", "statistic", "df", "p", "p (Holm)", "note"],
                        [[t.name, _f(t.statistic), t.df, _f(t.p, 3), _f(t.p_adjusted, 3), t.note] for t in d.tests])
        lines += ["", "### Outlying runs", ""]
        if d.outliers:
            lines += [f"Left out of the search ({d.n_runs - len(d.outliers)} of {d.n_runs} runs used); "
                      "their residuals below are predictions of the fit without them.", ""]
            lines += _table(["run (row in the data)", "externally studentised residual", "p (adjusted, family)",
                             "tested with"],
                            [[o.run, _f(o.studentized_residual), _f(o.p_adjusted, 3),
                              ("base + " + o.note + " (Bonferroni)") if o.note else "base model (Holm)"]
                             for o in d.outliers])
            lines.append("")
        else:
            lines += ["None.", ""]
        lines += ["### Effects added (in order)", ""]
        if d.effects:
            rows = []
            for e in d.effects:
                if e.coefficients:
                    est = "; ".join(_f(c.estimate) for c in e.coefficients)
                    ci = "; ".join(f"[{_f(c.ci_low)}, {_f(c.ci_high)}]" for c in e.coefficients)
                else:
                    est, ci = "(transform)", "-"
                rows.append([e.kind, e.label, _f(e.p_adjusted, 3), _f(e.selection_frequency, 2), est, ci])
            lines += _table(["kind", "effect", "p (Holm)", "selected in folds", "estimate", "95% CI (post-selection)"],
                            rows)
            if any(e.correlated for e in d.effects):
                lines.append("")
            for e in d.effects:
                for c in e.correlated:
                    lines.append(f"- {e.label} is correlated with {c.kind} {c.label} (canonical correlation "
                                 f"{_f(c.correlation, 3)} after the model): p of {e.label} given it "
                                 f"{_f(c.p_effect_given_other, 3)}, p of it given {e.label} "
                                 f"{_f(c.p_other_given_effect, 3)}" + (f" ({c.note})." if c.note else "."))
            scale = next((e.label for e in d.effects if e.kind == "transform"), None)
            lines += ["", "Term estimates are in coded units (factors on [-1, +1]); covariates, blocks and run "
                      "order per unit of their column" + (f"; all on the transformed scale ({scale})" if scale else "")
                      + ". Intervals are computed after selection on the same data and are optimistic "
                      "(post-selection).", ""]
        else:
            lines += ["None.", ""]
        if d.ambiguous:
            lines += ["### Ambiguous (the design cannot tell these apart)", ""]
            for g in d.ambiguous:
                lines.append("- " + " / ".join(f"{e.kind} {e.label}" for e in g) + (f" ({g[0].note})" if g[0].note else ""))
            lines.append("")
        if d.rejected:
            lines += ["### Significant on the full data but rejected by the cross-validation checks", ""]
            for e in d.rejected:
                lines.append(f"- {e.kind} {e.label}: p (Holm) {_f(e.p_adjusted, 3)}; {e.note}")
            lines.append("")
        confounded = [e for e in d.scores if e.kind == "run_order" and e.vif == e.vif and e.vif > 10]
        for e in confounded:
            lines += [f"Run order is confounded with the factors: {e.label} has VIF {e.vif:.3g} against the base "
                      "model's columns, so drift cannot be told apart from factor effects on this run order "
                      "(was the run order randomised?).", ""]
        eb, ea = d.error_before, d.error_after
        errors = [("base", eb), ("final", ea)]
        if d.error_before_all_runs is not None:
            errors.append(("base, every run (outlying ones included)", d.error_before_all_runs))
        lines += ["### Error before and after (response units)", ""]
        lines += _table(["model", "RMSE", "cross-validated RMSE", "PRESS"],
                        [[name, _f(e.rmse), _f(e.cv_rmse), _f(e.press)] for name, e in errors]) + [""]
        if transform_added(d):
            lines += [TRANSFORM_NOTE[0].upper() + TRANSFORM_NOTE[1:] + ".", ""]
        if d.error_before_all_runs is not None:
            lines += [f"Base and final rows are on the {d.n_runs - len(d.outliers)} runs used.", ""]
        lines += ["### First-step scores of the candidates", ""]
        lines += _table(["kind", "candidate", "statistic", "p", "p (Holm)", "VIF"],
                        [[e.kind, e.label, _f(e.statistic), _f(e.p, 3), _f(e.p_adjusted, 3), _f(e.vif, 3)]
                         for e in sorted(d.scores, key=lambda e: e.p)])
        if d.skipped:
            lines += ["", "Skipped candidates:", ""]
            for s in d.skipped:
                lines.append(f"- {s.kind} {s.label}: {s.reason}")
        if plots and d.response in plots:
            lines += ["", f"![residuals]({plots[d.response].name})"]
        lines.append("")
    if optimum is not None:
        lines += ["## Optimum: base models vs corrected models", ""]
        rows = [("optimum, base models", optimum.base), ("optimum, corrected models", optimum.corrected)]
        for pt in optimum.points:
            rows.append(("given point (--at), base models", {"factors": pt["factors"], "predicted": pt["predicted_base"]}))
            rows.append(("given point (--at), corrected models",
                         {"factors": pt["factors"], "predicted": pt["predicted_corrected"]}))
        lines += _table(["models", *optimum.base["factors"], *(f"predicted {r}" for r in optimum.base["predicted"]), "D"],
                        [[label, *(_f(v, 5) for v in o["factors"].values()),
                          *(_f(o.get("predicted", {}).get(r), 4) for r in optimum.base["predicted"]),
                          _f(o.get("desirability"), 3)] for label, o in rows])
        lines.append("")
        for n in optimum.notes:
            lines.append(f"- {n}")
        for d in diags:
            if d.outliers:
                lines.append(f"- {d.response}: base and corrected models are both fitted to the "
                             f"{d.n_runs - len(d.outliers)} runs used (outlying run(s) "
                             f"{', '.join(str(o.run) for o in d.outliers)} left out).")
        lines.append("")
    return "\n".join(lines)
