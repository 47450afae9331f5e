"""rsm design: the paper's 36 runs, and pydoe's standard designs with their documented sizes."""
import json

import numpy as np
import pandas as pd
import pytest

from rsm.designs import make_design, preset_design
from rsm.errors import RsmInputError
from rsm.factors import Factor, read_sidecar
from rsm.reference import read_table
from rsm.terms import model_matrix, model_terms

F = [Factor("a_deg", 0, 90), Factor("b_mm_s", 0, 10), Factor("c_rad_s", 0, 3.14)]


def test_bao2024_preset_is_table6_in_order():
    ours = preset_design("bao2024").table
    paper = read_table("table6_runs.csv")
    assert list(ours.columns) == ["run", "angle_deg", "pull_mm_s", "twist_rad_s"]
    assert len(ours) == 36
    np.testing.assert_array_equal(ours["run"], paper["order"])
    np.testing.assert_array_equal(ours[["angle_deg", "pull_mm_s", "twist_rad_s"]].to_numpy(),
                                  paper[["angle_deg", "pull_mm_s", "twist_rad_s"]].to_numpy())


def test_cli_preset_writes_csv_and_factor_sidecar(rsm_cli, tmp_path):
    out = tmp_path / "bao2024.csv"
    res = rsm_cli("design", "--preset", "bao2024", "-o", out)
    assert res.returncode == 0, res.stderr
    assert pd.read_csv(out).shape == (36, 4)
    assert [f.to_dict() for f in read_sidecar(out)] == [
        {"name": "angle_deg", "low": 0.0, "high": 90.0}, {"name": "pull_mm_s", "low": 0.0, "high": 10.0},
        {"name": "twist_rad_s", "low": 0.0, "high": 3.14}]


def test_cli_refuses_to_overwrite_without_force(rsm_cli, tmp_path):
    out = tmp_path / "d.csv"
    out.write_text("precious\n")
    res = rsm_cli("design", "--preset", "bao2024", "-o", out)
    assert res.returncode == 2 and "--force" in res.stderr
    assert out.read_text() == "precious\n"


def _coded(kind, factors=F, **kw):
    return make_design(kind, factors, **kw).coded


def test_full_factorial_has_levels_to_the_power_k_runs_and_even_levels():
    c = _coded("full-factorial", levels=3)
    assert c.shape == (27, 3)
    for j in range(3):
        assert sorted(set(np.round(c[:, j], 12))) == [-1.0, 0.0, 1.0]


def test_fractional_factorial_half_fraction_has_four_runs_and_two_levels():
    c = _coded("fractional-factorial", generator="a b ab")
    assert c.shape == (4, 3)
    assert set(np.unique(c)) == {-1.0, 1.0}
    np.testing.assert_array_equal(c[:, 2], c[:, 0] * c[:, 1])


def test_fractional_factorial_by_resolution():
    five = [Factor(f"x{i}", 0, 1) for i in range(5)]
    c = _coded("fractional-factorial", five, resolution=3)
    assert c.shape[1] == 5 and c.shape[0] in (8, 16)


@pytest.mark.parametrize("face,axial", [("circumscribed", 2 ** 0.75), ("inscribed", 1.0), ("faced", 1.0)])
def test_central_composite_has_2k_plus_2k_plus_centres_runs(face, axial):
    c = _coded("ccd", face=face, center=6)
    assert c.shape == (8 + 6 + 6, 3)
    assert np.abs(c).max() == pytest.approx(axial)
    assert np.sum(np.all(c == 0, axis=1)) == 6
    if face == "inscribed":  # factorial points shrink to 1/alpha
        assert sorted(set(np.round(np.abs(c[:8]).ravel(), 6))) == [round(2 ** -0.75, 6)]


def test_box_behnken_three_factors_has_twelve_edge_points_plus_centres():
    c = _coded("box-behnken", center=3)
    assert c.shape == (15, 3)
    assert np.all(np.sum(c[:12] == 0, axis=1) == 1)
    assert set(np.unique(c)) == {-1.0, 0.0, 1.0}


def test_latin_hypercube_puts_one_sample_in_each_stratum_and_is_seeded():
    a = _coded("lhs", samples=20, seed=4)
    b = _coded("lhs", samples=20, seed=4)
    np.testing.assert_array_equal(a, b)
    for j in range(3):
        strata = np.floor((a[:, j] + 1) / 2 * 20).astype(int)
        assert sorted(strata) == list(range(20))


def test_replicates_and_seeded_run_order():
    plain = make_design("full-factorial", F, replicates=2).table
    shuffled = make_design("full-factorial", F, replicates=2, seed=1).table
    assert len(plain) == 16
    assert not np.array_equal(plain["a_deg"], shuffled["a_deg"]) or not np.array_equal(plain["b_mm_s"],
                                                                                      shuffled["b_mm_s"])
    key = lambda t: sorted(map(tuple, t[["a_deg", "b_mm_s", "c_rad_s"]].to_numpy()))  # noqa: E731
    assert key(plain) == key(shuffled)
    np.testing.assert_array_equal(shuffled["run"], np.arange(1, 17))


def test_make_design_takes_keyword_options_and_names_an_unknown_one():
    assert make_design("full-factorial", F, levels=3, seed=None).coded.shape == (27, 3)
    with pytest.raises(RsmInputError, match="unknown design option.*levles"):
        make_design("full-factorial", F, levles=3)


def test_design_values_are_actual_units():
    t = make_design("full-factorial", F).table
    assert sorted(set(t["a_deg"])) == [0.0, 90.0] and sorted(set(t["c_rad_s"])) == [0.0, 3.14]


def test_factors_come_from_toml(rsm_cli, tmp_path):
    toml = tmp_path / "f.toml"
    toml.write_text("[factors.angle_deg]\nlow = 0\nhigh = 90\n[factors.pull_mm_s]\nlow = 1\nhigh = 9\n")
    res = rsm_cli("design", "--type", "ccd", "--factors-file", toml, "--center", "2", "-o", tmp_path / "d.csv",
                  "--json", "-")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["runs"] == 4 + 4 + 2


def test_a_bad_factor_range_is_refused():
    with pytest.raises(RsmInputError, match="below high"):
        Factor("x", 2, 1)


# --- blocked CCDs, definitive screening, optimal designs and augmentation (issue 18) ---

from rsm.designs.optimal import candidate_grid, d_efficiency_percent, optimal_design  # noqa: E402
from rsm.terms import model_matrix, model_terms  # noqa: E402

F4 = F + [Factor("d_mm", 1, 2)]


@pytest.mark.parametrize("factors,blocks,center", [(F[:2], 2, 3), (F, 2, 2), (F, 3, 2), (F4, 2, 4), (F4, 3, 1)])
def test_blocked_ccd_blocks_are_orthogonal_to_every_quadratic_model_column(factors, blocks, center):
    d = make_design("ccd", factors, blocks=blocks, center=center, seed=3)
    X = model_matrix(d.coded, model_terms(len(factors), "quadratic"), with_intercept=False)
    b = d.table["block"].to_numpy()
    assert sorted(set(b)) == list(range(1, blocks + 1))
    for level in range(1, blocks + 1):
        z = (b == level) - np.mean(b == level)       # block indicator, centred
        assert np.max(np.abs(z @ X)) < 1e-12
    assert list(d.table["block"]) == sorted(d.table["block"])  # randomised within blocks, blocks in order


def test_blocked_ccd_rejects_a_face_centred_request_and_three_blocks_in_two_factors():
    with pytest.raises(RsmInputError, match="circumscribed"):
        make_design("ccd", F, blocks=2, face="faced")
    with pytest.raises(RsmInputError, match="at least 3 factors"):
        make_design("ccd", F[:2], blocks=3)


def test_definitive_screening_main_effects_are_orthogonal_to_squares_and_interactions():
    c = _coded("dsd", F4)
    assert c.shape[0] == 9 and set(np.unique(c)) == {-1.0, 0.0, 1.0}
    main = c
    second = model_matrix(c, model_terms(4, "quadratic")[4:], with_intercept=False)
    np.testing.assert_allclose(main.T @ second, 0.0, atol=1e-12)
    np.testing.assert_allclose(main.T @ main, np.diag(np.diag(main.T @ main)), atol=1e-12)


def _logdet(coded, terms):
    return np.linalg.slogdet(model_matrix(coded, terms).T @ model_matrix(coded, terms))[1]


@pytest.mark.parametrize("k,n_runs,order", [(2, 8, "quadratic"), (3, 12, "quadratic"), (3, 24, "cubic")])
def test_d_optimal_is_within_one_percent_of_the_best_of_20_random_restarts(k, n_runs, order):
    terms = model_terms(k, order)
    p = len(terms) + 1
    d = make_design("optimal", (F4)[:k], runs=n_runs, model=order, criterion="D")
    ours = _logdet(d.coded, terms)
    cands = candidate_grid(k, 5)
    best = max(optimal_design(cands, terms, n_runs, "D", starts=1, seed=1000 + s).log_det for s in range(20))
    assert np.exp((ours - best) / p) >= 0.99  # det^(1/p): the scale D-efficiency is on
    assert d.info["d_efficiency_percent"] == pytest.approx(d_efficiency_percent(model_matrix(d.coded, terms)))
    assert 0 < d.info["d_efficiency_percent"] <= 100


def test_two_level_main_effects_d_optimal_is_the_orthogonal_factorial():
    d = make_design("optimal", F, runs=8, model="linear", candidate_levels=3)
    assert d.info["d_efficiency_percent"] == pytest.approx(100.0)


def test_i_optimal_has_lower_average_variance_than_the_d_optimal_and_respects_the_constraint():
    kw = dict(runs=12, model="quadratic", constraint=["a_deg + 9*b_mm_s <= 120"])
    dd = make_design("optimal", F, criterion="D", **kw)
    di = make_design("optimal", F, criterion="I", **kw)
    assert di.info["average_prediction_variance"] < dd.info["average_prediction_variance"]
    for d in (dd, di):
        assert np.all(d.table["a_deg"] + 9 * d.table["b_mm_s"] <= 120 + 1e-9)


def test_an_infeasible_candidate_region_is_refused_in_one_line(rsm_cli, tmp_path):
    res = rsm_cli("design", "--type", "optimal", "--runs", "10", "--factor", "a:0:1", "--factor", "b:0:1",
                  "--constraint", "a + b >= 3", "-o", tmp_path / "d.csv")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "candidate region is empty" in res.stderr
    assert not (tmp_path / "d.csv").exists()


def test_augmentation_keeps_every_existing_run_and_adds_d_optimal_runs_for_the_bigger_model(rsm_cli, tmp_path):
    base = tmp_path / "ccd.csv"
    assert rsm_cli("design", "--type", "ccd", "--factor", "a:0:10", "--factor", "b:1:2", "--factor", "c:5:6",
                   "--center", "3", "--seed", "2", "-o", base).returncode == 0
    out = tmp_path / "aug.csv"
    res = rsm_cli("design", "--type", "optimal", "--augment", base, "--runs", "6", "--model", "cubic", "-o", out,
                  "--json", "-")
    assert res.returncode == 0, res.stderr
    old, new = pd.read_csv(base), pd.read_csv(out)
    assert len(new) == len(old) + 6
    pd.testing.assert_frame_equal(new.iloc[: len(old)][list(old.columns)].reset_index(drop=True), old,
                                  check_dtype=False, rtol=0, atol=0)
    info = json.loads(res.stdout)
    assert info["existing_runs"] == len(old) and info["new_runs"] == 6
    # the CCD alone cannot estimate the full cubic; with the added runs it can
    fs = read_sidecar(out)
    coded = np.column_stack([f.code(new[f.name]) for f in fs])
    terms = model_terms(3, "cubic")
    assert np.linalg.matrix_rank(model_matrix(coded[: len(old)], terms)) < len(terms) + 1
    assert np.linalg.matrix_rank(model_matrix(coded, terms)) == len(terms) + 1
    assert np.all(np.abs(coded[len(old):]) <= 1 + 1e-12)


def test_augmenting_a_blocked_design_keeps_its_blocks_and_adds_the_new_runs_as_a_new_block(rsm_cli, tmp_path):
    base = tmp_path / "ccd.csv"
    assert rsm_cli("design", "--type", "ccd", "--blocks", "2", "--factor", "a:0:10", "--factor", "b:1:2",
                   "--factor", "c:5:6", "--center", "2", "--seed", "2", "-o", base).returncode == 0
    out = tmp_path / "aug.csv"
    res = rsm_cli("design", "--type", "optimal", "--augment", base, "--runs", "6", "-o", out, "--json", "-")
    assert res.returncode == 0, res.stderr
    old, new = pd.read_csv(base), pd.read_csv(out)
    pd.testing.assert_frame_equal(new.iloc[: len(old)][list(old.columns)].reset_index(drop=True), old,
                                  check_dtype=False, rtol=0, atol=0)
    assert list(new["block"].iloc[len(old):]) == [3] * 6
    info = json.loads(res.stdout)
    assert info["new_block"] == 3 and info["blocks"] == 3


@pytest.mark.parametrize("blocks,center,runs,order", [(2, 2, 6, "quadratic"), (2, 1, 4, "quadratic"),
                                                      (2, 2, 10, "cubic")])
def test_runs_chosen_for_the_blocked_model_are_better_for_it_than_runs_chosen_ignoring_the_blocks(
        blocks, center, runs, order):
    """The new runs are run later: a shift between the old runs and the new must be estimable, so
    the D-criterion is that of the model with block effects."""
    from rsm.designs.optimal import block_indicators
    existing = make_design("ccd", F, blocks=blocks, center=center, seed=2)
    labels = tuple(existing.table["block"])
    terms, cands = model_terms(3, order), candidate_grid(3, 5)
    aware = optimal_design(cands, terms, runs, "D", existing.coded, fixed_blocks=labels)
    blind = optimal_design(cands, terms, runs, "D", existing.coded)
    fixed_cols, new_cols = block_indicators(labels, runs)
    F_blind = np.hstack([model_matrix(blind.coded, terms), np.vstack([fixed_cols, new_cols])])
    assert aware.log_det > np.linalg.slogdet(F_blind.T @ F_blind)[1] + 1e-6
    F_aware = np.hstack([model_matrix(aware.coded, terms), np.vstack([fixed_cols, new_cols])])
    assert aware.log_det == pytest.approx(np.linalg.slogdet(F_aware.T @ F_aware)[1], rel=1e-12)


def test_new_block_labels_an_unblocked_design_and_refuses_a_label_it_already_has(rsm_cli, tmp_path):
    base = tmp_path / "ccd.csv"
    assert rsm_cli("design", "--type", "ccd", "--factor", "a:0:10", "--factor", "b:1:2", "--center", "1",
                   "-o", base).returncode == 0
    out = tmp_path / "aug.csv"
    assert rsm_cli("design", "--type", "optimal", "--augment", base, "--runs", "4", "--new-block", "day2",
                   "-o", out).returncode == 0
    new = pd.read_csv(out)
    assert list(new["block"].astype(str)) == ["1"] * 9 + ["day2"] * 4
    for extra, message in [(["--augment", base, "--new-block", "1"], "already has a block 1"),
                           (["--factor", "a:0:1", "--factor", "b:0:1"], "--new-block applies to --augment")]:
        res = rsm_cli("design", "--type", "optimal", "--runs", "6", *extra, *([] if "--new-block" in extra
                      else ["--new-block", "2"]), "-o", tmp_path / "x.csv")
        assert res.returncode == 2 and res.stderr.count("\n") == 1 and message in res.stderr, res.stderr
        assert not (tmp_path / "x.csv").exists()


def test_rsm_run_reads_a_blocked_design_and_carries_its_block_column(tmp_path):
    from rsm.runs.design import read_design
    factors = [Factor("angle_deg", 30, 60), Factor("pull_mm_s", 3, 7), Factor("twist_rad_s", 1, 2)]
    path = make_design("ccd", factors, blocks=2, center=2).write(
        tmp_path / "blocked.csv")
    design = read_design(path)
    assert design.columns == ("run", "angle_deg", "pull_mm_s", "twist_rad_s", "block")
    assert {c[-1] for c in design.cells} == {"1", "2"}


@pytest.mark.parametrize("criterion", ["D", "I"])
def test_no_single_exchange_improves_the_optimal_design(criterion):
    """The exchange's rank-one updates are checked against brute force: swapping any run for any
    candidate, with the criterion recomputed from scratch, does not improve the design found."""
    from rsm.designs.optimal import moment_matrix
    terms = model_terms(2, "quadratic")
    cands = candidate_grid(2, 5)
    res = optimal_design(cands, terms, 8, criterion, starts=3, seed=7)
    F_c = model_matrix(cands, terms)
    W = moment_matrix(F_c)

    def value(coded):
        M = model_matrix(coded, terms).T @ model_matrix(coded, terms)
        return np.linalg.slogdet(M)[1] if criterion == "D" else -np.trace(W @ np.linalg.inv(M))

    best = value(res.coded)
    for i in range(len(res.coded)):
        for c in cands:
            trial = res.coded.copy()
            trial[i] = c
            if np.linalg.matrix_rank(model_matrix(trial, terms)) == len(terms) + 1:
                assert value(trial) <= best + 1e-9 * max(1.0, abs(best))


# --- a design type is one new file: its own options, and what a malformed one is told ---

FOLDOVER_TYPE = '''
"""A two-level screening type with an option of its own (the registry tests' fixture)."""
import numpy as np

NAME = "screen-foldover"
HELP = "four runs of a two-level screen; --foldover adds their mirror image"


def add_arguments(group):
    group.add_argument("--foldover", action="store_true", help="screen-foldover: add the mirror-image runs")


def coded(n_factors, options):
    runs = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)[:, :n_factors]
    return np.vstack([runs, -runs]) if options.foldover else runs
'''


def _type_module(tmp_path, source, name="screen_foldover"):
    """A design type module loaded from its own file (as discovery would import it)."""
    import importlib.util

    path = tmp_path / f"{name}.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location(f"rsm_test_types.{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture()
def with_type(monkeypatch):
    """Register a design type module for one test, as if it were a file in rsm/designs/types/."""
    import rsm.cli.commands.design as command
    import rsm.designs as designs

    def add(module):
        monkeypatch.setitem(designs.DESIGN_TYPES, module.NAME, module)
        options = designs._type_options()
        monkeypatch.setattr(designs, "DESIGN_OPTIONS", options)
        monkeypatch.setattr(command, "DESIGN_OPTIONS", options)
        monkeypatch.setattr(command, "TYPE_OPTIONS", {})
    return add


def test_an_option_a_design_type_declares_in_its_own_file_is_a_keyword_and_a_cli_option(tmp_path, with_type, capsys):
    from rsm.cli import main

    with_type(_type_module(tmp_path, FOLDOVER_TYPE))
    assert len(make_design("screen-foldover", F).table) == 4
    assert len(make_design("screen-foldover", F, foldover=True).table) == 8
    out = tmp_path / "d.csv"
    assert main(["design", "--type", "screen-foldover", *sum((["--factor", f"{f.name}:0:1"] for f in F), []),
                 "--foldover", "-o", str(out)]) == 0
    assert len(pd.read_csv(out)) == 8
    assert main(["design", "--type", "ccd", "--factor", "a:0:1", "--factor", "b:0:1", "--foldover",
                 "-o", str(tmp_path / "c.csv")]) == 2
    assert "--foldover is an option of --type screen-foldover, not of --type ccd" in capsys.readouterr().err


def test_a_design_type_reusing_another_types_option_is_refused_naming_both(tmp_path, with_type):
    from rsm.errors import ExtensionError

    source = FOLDOVER_TYPE.replace('"--foldover", action="store_true"', '"--runs", type=int')
    with pytest.raises(ExtensionError, match=r"design type .*clash\.py declares --runs, which design type optimal "
                                             r"declares too"):
        with_type(_type_module(tmp_path, source, "clash"))


def test_a_design_type_returning_the_wrong_number_of_columns_is_told_so(tmp_path, with_type):
    from rsm.errors import ExtensionError

    with_type(_type_module(tmp_path, FOLDOVER_TYPE.replace("[:, :n_factors]", ""), "three_always"))
    with pytest.raises(ExtensionError, match=r"three_always\.py returned coded runs of shape 4x3; it must return "
                                             r"finite \(runs, 2\) values"):
        make_design("screen-foldover", F[:2])


def test_a_design_type_module_lacking_a_required_name_is_refused_in_one_line_naming_its_file(tmp_path, monkeypatch):
    import importlib

    from rsm.designs import _TYPE_NEEDS
    from rsm.errors import ExtensionError
    from rsm.registry import discover

    package = tmp_path / "plugin_types"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "no_runs.py").write_text(FOLDOVER_TYPE.replace("def coded(", "def codd("))
    monkeypatch.syspath_prepend(str(tmp_path))
    types = importlib.import_module("plugin_types")
    with pytest.raises(ExtensionError) as err:
        discover(types, "design type", _TYPE_NEEDS, key="NAME")
    assert str(err.value) == (f"design type {package / 'no_runs.py'} defines no coded(n_factors, options) or "
                              "generate(factors, options)")
    (package / "no_runs.py").unlink()
    (package / "typo.py").write_text("NAME = 'x'\nHELP = 'y'\ndef coded(n, o):\n    return [[0] * n\n")
    with pytest.raises(ExtensionError, match=r"^design type .*typo\.py cannot be imported \(line \d\): SyntaxError"):
        discover(types, "design type", _TYPE_NEEDS, key="NAME")


def test_a_circumscribed_ccd_says_its_axial_runs_lie_beyond_the_factor_ranges(tmp_path, capsys):
    # a range may be a physical limit (a pull speed below 0 is refused by rsm run): say so when writing
    from rsm.cli import main

    out = tmp_path / "d.csv"
    assert main(["design", "--type", "ccd", "--blocks", "2", "--factor", "pull_mm_s:2:8", "--factor", "angle_deg:30:75",
                 "-o", str(out), "--json", str(tmp_path / "d.json")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].startswith("note: runs lie beyond the factor ranges: pull_mm_s 0.7574 to 9.243 (range 2 to 8); "
                               "angle_deg 20.68 to 84.32 (range 30 to 75); orthogonal blocking needs")
    beyond = json.loads((tmp_path / "d.json").read_text())["beyond_ranges"]
    assert beyond["pull_mm_s"] == pytest.approx([5 - 3 * 2 ** 0.5, 5 + 3 * 2 ** 0.5])


def test_a_design_inside_its_ranges_has_no_note(tmp_path, capsys):
    from rsm.cli import main

    out = tmp_path / "d.csv"
    assert main(["design", "--type", "ccd", "--face", "faced", "--factor", "a:0:1", "--factor", "b:0:1",
                 "--center", "1", "-o", str(out), "--json", str(tmp_path / "d.json")]) == 0
    assert "note:" not in capsys.readouterr().out
    assert json.loads((tmp_path / "d.json").read_text())["beyond_ranges"] == {}


@pytest.mark.parametrize("kind,extra", [("box-behnken", {}), ("ccd", {}), ("ccd", {"blocks": 2}),
                                        ("ccd", {"face": "faced"})])
def test_box_behnken_and_ccd_get_pydoes_default_centre_runs_and_estimate_the_quadratic(kind, extra):
    from pydoe import bbdesign, block_ccdesign, ccdesign

    design = make_design(kind, F, **extra)
    centre = int(np.sum(np.all(design.coded == 0, axis=1)))
    if kind == "box-behnken":
        pydoe_default = bbdesign(3)
    elif "blocks" in extra:
        pydoe_default = block_ccdesign(3)[0]
    else:
        pydoe_default = ccdesign(3, face="ccf" if extra else "ccc", alpha="rotatable")
    assert centre == int(np.sum(np.all(np.asarray(pydoe_default) == 0, axis=1))) == design.info["centre_points"]
    assert design.info["model"] == "quadratic" and "aliased" not in design.info
    terms = model_terms(3, "quadratic")
    assert np.linalg.matrix_rank(model_matrix(design.coded, terms)) == len(terms) + 1


def test_a_box_behnken_without_centre_runs_is_written_with_a_warning_naming_what_it_cannot_estimate(rsm_cli, tmp_path):
    out = tmp_path / "bb.csv"
    res = rsm_cli("design", "--type", "box-behnken", "--center", "0", "--factor", "a:0:1", "--factor", "b:0:1",
                  "--factor", "c:0:1", "-o", out, "--json", tmp_path / "bb.json")
    assert res.returncode == 0 and len(pd.read_csv(out)) == 12
    assert res.stderr.strip() == ("rsm design: warning: this design cannot estimate the quadratic model: intercept, "
                                  "a^2, b^2, c^2 are linearly dependent on its runs; add centre runs (--center)")
    summary = json.loads((tmp_path / "bb.json").read_text())
    assert summary["centre_points"] == 0 and summary["aliased"] == ["intercept", "a^2", "b^2", "c^2"]


def test_rsm_fit_names_the_terms_a_design_cannot_tell_apart(rsm_cli, tmp_path):
    design = make_design("box-behnken", F, center=0).table
    x = design[[f.name for f in F]].to_numpy()
    design["y"] = 1.0 + x @ np.array([1.0, -2.0, 0.5]) + 0.3 * x[:, 0] ** 2
    data = tmp_path / "bb.csv"
    design.to_csv(data, index=False)
    res = rsm_cli("fit", data, "--factors", ",".join(f.name for f in F), "--response", "y",
                  "--json", tmp_path / "fit.json")
    names = [f.name for f in F]
    assert res.returncode == 2 and res.stderr.count("\n") == 1
    assert (f"y: the design cannot estimate every term of the model: intercept, {names[0]}^2, {names[1]}^2, "
            f"{names[2]}^2 are linearly dependent on these runs; a Box-Behnken or central composite design needs "
            "centre runs") in res.stderr
    assert not (tmp_path / "fit.json").exists()


def test_replicated_centre_runs_are_noted_as_identical_for_a_deterministic_solver(rsm_cli, tmp_path):
    res = rsm_cli("design", "--type", "box-behnken", "--factor", "a:0:1", "--factor", "b:0:1", "--factor", "c:0:1",
                  "-o", tmp_path / "bb.csv")
    assert res.returncode == 0 and "(15 runs, box-behnken; centre_points 3)" in res.stdout
    assert "note: the 3 centre runs are replicates" in res.stdout and "(--center 1)" in res.stdout


def test_the_readme_tour_names_every_registered_design_type():
    from pathlib import Path

    from rsm.designs import DESIGN_TYPES

    row = next(line for line in (Path(__file__).parents[1] / "README.md").read_text().splitlines()
               if line.startswith("| design |"))
    assert [name for name in DESIGN_TYPES if f"--type {name}" not in row and f"|{name}" not in row
            and f"\\|{name}" not in row] == []
