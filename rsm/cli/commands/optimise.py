"""``rsm optimise``: Derringer–Suich desirability optimisation of the models in a fit JSON."""
from __future__ import annotations

import sys
from pathlib import Path

from ...errors import RsmInputError
from ...format import json_clean
from ...io import ensure_writable, make_parent, read_json, write_text_atomic
from ..argtypes import file_stem
from ..common import (ProgressBar, add_force_option, add_json_option, add_output_option, add_report_dir_option,
                      check_overwrite, command_line, json_path, json_to_stdout, provenance, starts_with,
                      warn_if_newer, write_json_output)

NAME = "optimise"
HELP = "find the settings with the highest overall desirability of the fitted models"
DESCRIPTION = """Derringer-Suich desirability optimisation (as Design-Expert defines it) of the models in a fit
JSON written by 'rsm fit --json'. Goals: NAME=min:LOW:HIGH, NAME=max:LOW:HIGH, NAME=in_range:LOW:HIGH or
NAME=target:LOW:TARGET:HIGH, on responses or factors; without LOW:HIGH (NAME=min, NAME=target:TARGET) the
limits are Design-Expert's defaults, a response's observed range in the fitted runs or a factor's fitted range.
NAME=equal:VALUE (factors only, Design-Expert's "is equal to") holds a factor at VALUE while the search moves the
others, e.g. the optimal motion for one stalk length; sweep it with NAME.value=START:STOP:STEPS. Factors without a
goal must stay within their bound (default: the fitted range). The search combines many seeded local starts with differential evolution and lists
the distinct solutions best first."""

def add_arguments(p):
    p.add_argument("fit_json", help="fit JSON written by 'rsm fit --json'")
    p.add_argument("--goal", action="append", default=[], metavar="NAME=GOAL:LOW:HIGH",
                   help="a goal, e.g. force_N=min:5:15, time_s=target:0.7:1.0:1.3, force_N=min (limits: the "
                        "observed range), or on a factor stalk_length_mm=equal:19.3 (held there) (repeatable)")
    p.add_argument("--bound", action="append", default=[], metavar="FACTOR=LOW:HIGH",
                   help="search range of a factor in its units (default: the fitted range; repeatable)")
    p.add_argument("--importance", action="append", default=[], metavar="NAME=I",
                   help="importance 1-5 of a goal (default 3; repeatable)")
    p.add_argument("--weight", action="append", default=[], metavar="NAME=R[:R2]",
                   help="shape weight 0.1-10 of a goal; R1:R2 below:above the target (default 1; repeatable)")
    p.add_argument("--constraint", action="append", default=[], metavar="EXPR",
                   help="linear inequality over factors, e.g. 'pull_mm_s + 3*twist_rad_s >= 0.5' (repeatable)")
    p.add_argument("--at", action="append", default=[], metavar="F1=V1,F2=V2,...",
                   help="also evaluate this point, e.g. a published optimum (repeatable)")
    p.add_argument("--sweep", action="append", default=[], metavar="NAME.PARAM=START:STOP:STEPS",
                   help="re-optimise over values of one goal parameter (lower, upper, target, weight, weight_low, "
                        "weight_high, importance; an equal goal's value), e.g. time_s.upper=1.0:1.6:7 or "
                        "stalk_length_mm.value=12:30:7 (repeatable)")
    p.add_argument("--allow-extrapolation", action="store_true",
                   help="allow bounds beyond the fitted factor ranges (a warning is printed)")
    p.add_argument("--design", metavar="CSV",
                   help="design points (CSV with the factor columns) for the convex-hull check "
                        "(default: the fit's data_path when it exists)")
    p.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
    p.add_argument("--solutions", type=int, default=10, help="at most this many distinct solutions (default 10)")
    p.add_argument("--plot-factors", metavar="A,B", help="factors of the D contour plot (default: the first two)")
    p.add_argument("--plot", metavar="PNG", help="path of the D contour plot")
    p.add_argument("--no-plot", action="store_true", help="write no contour plot")
    p.add_argument("--overlay", metavar="PNG",
                   help="also draw Design-Expert's overlay plot (graphical optimisation) over the plot factors: "
                        "each response goal's unacceptable region shaded, what meets every goal left white")
    p.add_argument("--factor-sd", action="append", default=[], metavar="FACTOR=SD",
                   help="also report the propagation of error at each solution and --at point: how much each "
                        "response varies when FACTOR is off its setting by a normal error of this sd in its units, "
                        "e.g. angle_deg=2 for a robot's angle tolerance (repeatable); a goal on RESPONSE.poe "
                        "(--goal force_N.poe=min:LOW:HIGH) then seeks the setting robust to those errors")
    p.add_argument("--next-design", metavar="CSV",
                   help="write the best --next-runs solutions as a design CSV for rsm run (confirmation runs at "
                        "the optimum), with the fitted factor ranges as its sidecar; replaced only with --force")
    p.add_argument("--next-runs", type=int, default=1, metavar="K",
                   help="how many of the best distinct solutions --next-design writes (default 1)")
    add_output_option(p, "write a Markdown report here (the plot beside it)", metavar="MD")
    add_report_dir_option(p, "NAME.md and NAME_desirability.png")
    p.add_argument("--name", type=file_stem, default="optimise", help="base name of report files (default optimise)")
    add_json_option(p, "the machine-readable result")
    add_force_option(p, "an existing --json or Markdown file that an earlier rsm optimise did not write")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print the tables")


def _weights(specs):
    from ...optimise import parse_weight
    out = {}
    for s in specs:
        name, r1, r2 = parse_weight(s)
        if name in out:
            raise RsmInputError(f"two weights for {name}")
        out[name] = (r1, r2)
    return out


def _importances(specs):
    from ...optimise import parse_importance
    out = {}
    for s in specs:
        name, value = parse_importance(s)
        if name in out:
            raise RsmInputError(f"two importances for {name}")
        out[name] = value
    return out


def _design_points(args, factor_names):
    """(points or None, source or None)."""
    import numpy as np
    import pandas as pd

    from ...io import read_csv_table
    path = args.design
    if path is None:
        data = read_json(args.fit_json, "fit file")  # already checked by load_models
        path = data.get("data_path") if isinstance(data, dict) else None
        if not isinstance(path, str) or not path or not Path(path).is_file():
            return None, None
        explicit = False
    else:
        explicit = True
    try:
        df = read_csv_table(path, "design file")
    except RsmInputError:
        if explicit:
            raise
        return None, None
    missing = [n for n in factor_names if n not in df.columns]
    if missing:
        if explicit:
            raise RsmInputError(f"design file {path} lacks factor column(s) {', '.join(missing)}")
        return None, None
    pts = df[factor_names].apply(pd.to_numeric, errors="coerce").to_numpy(float)
    if not np.isfinite(pts).all():
        if explicit:
            raise RsmInputError(f"design file {path} has non-numeric or missing factor values")
        return None, None
    return pts, str(path)


def _plot_path(args) -> Path | None:
    if args.no_plot:
        return None
    if args.plot:
        return Path(args.plot)
    if args.report_dir:
        return Path(args.report_dir) / f"{args.name}_desirability.png"
    if args.output:
        out = Path(args.output)
        return out.with_name(out.stem + "_desirability.png")
    if args.json and not json_to_stdout(args):
        j = Path(args.json)
        return j.with_name(j.stem + "_desirability.png")
    return None


def files(args):
    """Inputs and outputs, for ``check_distinct_files``: the Markdown report and the contour plot
    go where ``-o``/``--report-dir`` and ``--plot`` say."""
    from ...factors import sidecar_path
    report = Path(args.report_dir) / f"{args.name}.md" if args.report_dir else None
    nxt = args.next_design
    return ({"FIT_JSON": args.fit_json, "--design": args.design},
            {"-o": args.output, "--report-dir's report": report,
             "--plot" if args.plot else "the contour plot": _plot_path(args), "--json": args.json,
             "--next-design": nxt, "the sidecar of --next-design": sidecar_path(nxt) if nxt else None,
             "--overlay": args.overlay})


def run(args) -> int:
    # heavy imports stay out of `rsm --help`
    from ...fit.model import load_models
    from ...optimise import (GoalSpec, SearchSettings, build_optimisation_problem, evaluate_at, optimise, parse_bound,
                             parse_goal, parse_point)
    from ...optimise.markdown import markdown_report, terminal_text
    from ...optimise.plot import choose_factors, plot_desirability
    from ...optimise.sweep import parse_sweep, run_sweep, swept_problem

    if args.solutions < 1:
        raise RsmInputError("--solutions must be at least 1")
    if not 0 <= args.seed < 2**32:  # the search seeds numpy's legacy generator, which takes 32 bits
        raise RsmInputError(f"--seed must be a whole number from 0 to {2**32 - 1}, got {args.seed}")
    if args.output and args.report_dir:
        raise RsmInputError("give either -o or --report-dir, not both")
    md_path = Path(args.output) if args.output else (
        Path(args.report_dir) / f"{args.name}.md" if args.report_dir else None)
    plot_path = _plot_path(args)
    # fail on unwritable outputs before any work
    json_path(args)
    if md_path:
        from ...optimise.markdown import TITLE
        check_overwrite(md_path, args.force, starts_with(TITLE), "an earlier rsm optimise report")
    if plot_path:
        ensure_writable(plot_path)
    if args.overlay:
        if not str(args.overlay).lower().endswith(".png"):
            raise RsmInputError(f"--overlay {args.overlay} must end in .png")
        ensure_writable(args.overlay)
    _check_next_design(args)

    models = load_models(args.fit_json)
    warn_if_newer(read_json(args.fit_json, "fit file"), args.fit_json, "optimise")
    goals = [GoalSpec(*parse_goal(s)) for s in args.goal]
    if not goals:
        raise RsmInputError("give at least one --goal, e.g. --goal force_N=min:5:15")
    bounds = [parse_bound(s) for s in args.bound]
    factor_names = list(next(iter(models.values())).factor_names) if models else []
    design, design_source = _design_points(args, factor_names)
    factor_sd = _factor_sds(args.factor_sd, factor_names)
    problem = build_optimisation_problem(models, goals, bounds=bounds, weights=_weights(args.weight),
                            importances=_importances(args.importance), constraints=args.constraint,
                            allow_extrapolation=args.allow_extrapolation, design_points=design,
                            factor_sd=factor_sd)
    points = [parse_point(s, problem.factor_names) for s in args.at]
    sweeps = [parse_sweep(s) for s in args.sweep]
    for sw in sweeps:  # check every swept value before searching anything
        for v in sw.values:
            swept_problem(problem, sw, float(v))
    held, notes = problem.fixed_factors, []
    if plot_path and not (args.plot or args.plot_factors) and len(problem.free_factor_names) < 2:
        # the plot was only implied by -o/--report-dir/--json: say why there is none instead of failing
        notes.append(f"note: no contour plot: fewer than two factors are free ({', '.join(held)} held by "
                     "equal goals)")
        plot_path = None
    plot_factors = choose_factors(problem.factor_names, args.plot_factors, held) if plot_path else None

    settings = SearchSettings(seed=args.seed, max_solutions=args.solutions)
    import numpy as np
    # Models or bounds far out (a hostile fit file, --allow-extrapolation to 1e15) can overflow the
    # predictions; that is checked below as one line instead of printing numpy's warnings.
    with np.errstate(all="ignore"):
        result = optimise(problem, settings)
        _check_finite([s.overall for s in result.solutions], "the search")
        at = [(f"at {i + 1}" if len(points) > 1 else "at", evaluate_at(problem, pt)) for i, pt in enumerate(points)]
    for w in (*problem.warnings, *notes):  # after the checks, so that an error stays the only line on stderr
        print(f"rsm optimise: {w}", file=sys.stderr)
    for label, s in at:
        if s.outside_fitted_range and not args.allow_extrapolation:
            print(f"rsm optimise: warning: point {label} lies outside the fitted range of "
                  f"{', '.join(s.outside_fitted_range)}; its predictions are extrapolations", file=sys.stderr)

    sweep_results = []
    total = sum(sw.steps for sw in sweeps)
    with ProgressBar("sweep", "point", total, leave=False) as bar:
        for sw in sweeps:
            with np.errstate(all="ignore"):
                sweep_results.append(run_sweep(problem, sw, settings, progress=bar.update))
            _check_finite([p.best.overall for p in sweep_results[-1].points], f"the sweep {sw.label}")

    poe = _propagated(models, result, at, factor_sd) if factor_sd else []
    command = command_line(args)
    written_plot = None
    if plot_path:
        written_plot = plot_desirability(result, make_parent(plot_path), plot_factors)
    overlay = None
    if args.overlay:
        from ...optimise.plot import plot_overlay
        overlay = plot_overlay(result, make_parent(Path(args.overlay)),
                               choose_factors(problem.factor_names, args.plot_factors, held))
    if md_path:
        rel = None
        if written_plot:
            try:
                rel = str(Path(written_plot).resolve().relative_to(md_path.resolve().parent))
            except ValueError:
                rel = str(Path(written_plot).resolve())
        text = markdown_report(result, at, sweep_results, command, rel)
        if poe:
            from ...optimise.markdown import poe_rows
            text = text.rstrip("\n") + "\n\n## Propagation of error\n\n" + "\n".join(poe_rows(poe, factor_sd)) + "\n"
        write_text_atomic(md_path, text)
    if args.json:
        data = {
            **provenance(args),
            "fit_path": str(args.fit_json),
            **result.to_dict(),
            "design_points_source": design_source,
            "at": [{"label": label, "point": s.factors, **s.to_dict(),
                    "difference_from_best": s.overall - result.best.overall} for label, s in at],
            "sweep": [sw.to_dict() for sw in sweep_results],
            "plot": str(written_plot) if written_plot else None,
            "plot_factors": list(plot_factors) if plot_factors else None,
            "report": str(md_path) if md_path else None,
            **({"propagation_of_error": {"factor_sd": factor_sd, "rows": poe}} if factor_sd else {}),
            **({"overlay": str(overlay[0]), "overlay_goals_met_percent": overlay[1]} if overlay else {}),
        }
        write_json_output(args, json_clean(data))
    if not args.quiet and not json_to_stdout(args):
        sys.stdout.write(terminal_text(result, at, sweep_results))
        if poe:
            from ...optimise.markdown import poe_rows
            sys.stdout.write("\n" + "\n".join(poe_rows(poe, factor_sd)) + "\n")
    if args.next_design:
        _write_next_design(args, problem, result)
    if result.no_desirable_point:
        print("rsm optimise: warning: no point gives D > 0; the goals cannot all be met within the bounds",
              file=sys.stderr)
    return 0


def _factor_sds(specs, factor_names) -> dict[str, float]:
    """--factor-sd FACTOR=SD, each factor once, SD a finite number >= 0 in the factor's units."""
    import math

    from ...optimise.goals import parse_number
    out = {}
    for spec in specs:
        name, sep, value = spec.partition("=")
        name = name.strip()
        if not sep or not name:
            raise RsmInputError(f"--factor-sd {spec!r} must be FACTOR=SD, e.g. angle_deg=2")
        if name not in factor_names:
            raise RsmInputError(f"--factor-sd {name}: not a factor of the fit ({', '.join(factor_names)})")
        if name in out:
            raise RsmInputError(f"--factor-sd {name} is given twice")
        sd = parse_number(value, f"--factor-sd {name}")
        if not (math.isfinite(sd) and sd >= 0):
            raise RsmInputError(f"--factor-sd {name}={value.strip()}: an sd is a number >= 0")
        from ...factors import check_magnitude
        check_magnitude(f"--factor-sd {name}={value.strip()}", sd, hint="no factor's range can reach there")
        out[name] = sd
    return out


def _propagated(models, result, at, factor_sd) -> list[dict]:
    """The POE of every response fitted on its own scale, at each solution and --at point."""
    from ...fit.poe import propagate
    rows = []
    points = [(str(i + 1), s) for i, s in enumerate(result.solutions)] + [(label, s) for label, s in at]
    for label, sol in points:
        for name, model in models.items():
            if model.scale != "identity":   # a share: its spread is a binomial count's, not a transmitted one
                continue
            x = [sol.factors[f.name] for f in model.factors]
            p = propagate(model, x, factor_sd)
            rows.append({"label": label, "factors": dict(sol.factors), "response": name,
                         "mean": sol.responses[name].mean, "poe": p.poe, "from_factors_sd": p.from_factors_sd,
                         "residual_sd": p.residual_sd, "first_order_share": p.first_order_share,
                         "curvature_share": p.curvature_share})
    return rows


def _check_next_design(args) -> None:
    """--next-runs needs --next-design; the design (and its sidecar) is replaced only with --force."""
    from ..common import check_design_output
    if args.next_runs < 1:
        raise RsmInputError("--next-runs must be at least 1")
    if args.next_runs != 1 and not args.next_design:
        raise RsmInputError("--next-runs says how many solutions --next-design writes; give --next-design CSV")
    if args.next_design:
        check_design_output(args.next_design, args.force, "--next-design")


def _write_next_design(args, problem, result) -> None:
    """The best --next-runs solutions as the next design: run them, then rsm confirm the fit with them."""
    from ...designs import Design
    chosen = list(result.solutions[:args.next_runs])
    design = Design.of_points(problem.factors, [s.factors for s in chosen], "desirability optimum",
                              {"overall_desirability": [s.overall for s in chosen]})
    design.write(args.next_design)
    fewer = (f" (only {len(chosen)} distinct solution{'s' if len(chosen) != 1 else ''} found)"
             if len(chosen) < args.next_runs else "")
    print(f"wrote {args.next_design} ({len(chosen)} run{'s' if len(chosen) != 1 else ''} at the best "
          f"solution{'s' if len(chosen) != 1 else ''}{fewer}: run {'it' if len(chosen) == 1 else 'them'} with rsm run, "
          f"then compare with rsm confirm "
          f"{args.fit_json} --data RESULTS.csv)", file=sys.stderr if json_to_stdout(args) else sys.stdout)


def _check_finite(values, where: str) -> None:
    import math
    if not all(math.isfinite(v) for v in values):
        raise RsmInputError(f"{where} met predictions that overflow floating point (D is not a number); check the "
                            f"fit file's coefficients and the bounds")
