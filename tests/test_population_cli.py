"""rsm run --population: apples through the store and executors, the same whatever the worker
count, reused on rerun, summarised per design point; bad input is one line and exit 2."""
import json

import pytest

from doubles.harness import FAKE, read_json, store_rows, write_design
from rsm.cli import main

ROWS = [(1, 0, 10, 0), (2, 45, 5, 1.57), (3, 90, 2, 0.5)]
POPULATION = """
[params.strength_N]
dist = "normal"
mean = 24.5
sd = 3.0
[params.stiffness_N_mm]
dist = "uniform"
low = 14.0
high = 17.0
"""


@pytest.fixture
def files(tmp_path):
    pop = tmp_path / "pop.toml"
    pop.write_text(POPULATION)
    return write_design(tmp_path / "design.csv", ROWS), pop


def rsm_pop(design, pop, out, *extra, samples=6, seed=11, workers=1, solver=FAKE):
    return main(["run", str(design), "-o", str(out), "--solver", solver, "--workers", str(workers),
                 "--population", str(pop), "--samples", str(samples), "--seed", str(seed), *map(str, extra)])


def test_same_seed_gives_the_same_apples_and_results_on_1_and_2_workers(files, tmp_path):
    design, pop = files
    one, two = tmp_path / "w1" / "r.csv", tmp_path / "w2" / "r.csv"
    assert rsm_pop(design, pop, one, workers=1) == 0
    assert rsm_pop(design, pop, two, workers=2) == 0
    assert one.with_name("r.apples.csv").read_text() == two.with_name("r.apples.csv").read_text()
    assert one.read_text() == two.read_text()
    assert len(one.with_name("r.apples.csv").read_text().splitlines()) == 1 + 3 * 6


def test_each_apple_is_one_run_whose_key_holds_its_sampled_parameters(files, tmp_path):
    design, pop = files
    out = tmp_path / "r.csv"
    rsm_pop(design, pop, out)
    rows = store_rows(tmp_path / "runs.sqlite")
    assert len(rows) == 18
    strengths = {json.loads(r["params_json"])["strength_N"] for r in rows}
    assert len(strengths) == 18


def test_a_rerun_and_a_larger_sample_reuse_the_apples_already_solved(files, tmp_path):
    design, pop = files
    out = tmp_path / "r.csv"
    rsm_pop(design, pop, out, "--json", tmp_path / "a.json", samples=4)
    rsm_pop(design, pop, out, "--json", tmp_path / "b.json", samples=6)
    a, b = read_json(tmp_path / "a.json"), read_json(tmp_path / "b.json")
    assert (a["solved"], b["solved"], b["reused"]) == (12, 6, 12)


def test_the_summary_counts_outcomes_and_gives_retention_with_its_interval(files, tmp_path):
    design, pop = files
    out = tmp_path / "r.csv"
    # the double's stalk breaks when the peak force exceeds stalk_strength_N
    assert rsm_pop(design, pop, out, "--param", "stalk_strength_N=26", "--json", tmp_path / "s.json", samples=12) == 0
    apples = [line.split(",") for line in out.with_name("r.apples.csv").read_text().splitlines()]
    head, body = apples[0], apples[1:]
    i_force, i_outcome = head.index("force_N"), head.index("outcome")
    for row in body:
        assert row[i_outcome] == ("stalk_broken" if float(row[i_force]) > 26 else "detached")
    points = read_json(tmp_path / "s.json")["population"]["points"]
    for k, point in enumerate(points):
        mine = body[12 * k:12 * (k + 1)]
        detached = sum(r[i_outcome] == "detached" for r in mine)
        assert point["retention_rate"] == pytest.approx(detached / 12)
        assert point["retention_low95"] <= point["retention_rate"] <= point["retention_high95"]
        assert point["share_detached"] + point["share_stalk_broken"] == pytest.approx(1.0)
    assert 0 < sum(p["share_stalk_broken"] for p in points) < 3    # some break, not all
    header = out.read_text().splitlines()[0].split(",")
    assert header[:4] == ["run", "angle_deg", "pull_mm_s", "twist_rad_s"] and "retention_rate" in header


@pytest.mark.parametrize("population, extra, message", [
    ("[params.strength_N]\ndist = 'gamma'\nmean = 1\n", (), "unknown distribution 'gamma'"),
    ("[params.strength_N]\ndist = 'normal'\nmean = 24\nsd = -3\n", (), "sd = -3 must be positive"),
    ("[params.strength_mpa]\ndist = 'normal'\nmean = 24\nsd = 3\n", (), "no parameter 'strength_mpa'"),
    (POPULATION, ("--samples", "0"), "--samples must be at least 1"),
    (POPULATION, ("--param", "strength_N=20"), "also drawn by the population"),
    ("[params.stiffness_N_mm]\ndist = 'normal'\nmean = 1\nsd = 3\n", ("--solver", "solver:simulate"),
     "no parameter 'stiffness_N_mm'"),
])
def test_bad_population_input_is_one_line_and_exit_2_before_any_solve(tmp_path, capsys, population, extra, message):
    design = write_design(tmp_path / "design.csv", ROWS)
    pop = tmp_path / "pop.toml"
    pop.write_text(population)
    log = tmp_path / "log"
    log.mkdir()
    args = ["run", str(design), "-o", str(tmp_path / "r.csv"), "--solver", FAKE, "--workers", "1",
            "--population", str(pop), "--samples", "3", "--param", f"log_dir={log}", *extra]
    if "--solver" in extra:
        args = [a for a in args if not a.startswith("log_dir")]
        args.remove("--param")
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not list(log.glob("*.log")) and not (tmp_path / "r.csv").exists()


def test_a_plain_run_does_not_replace_a_population_summary_nor_a_population_run_plain_results(files, tmp_path,
                                                                                              capsys):
    design, pop = files
    summary, plain = tmp_path / "retention.csv", tmp_path / "runs.csv"
    assert rsm_pop(design, pop, summary) == 0
    kept, apples = summary.read_text(), summary.with_name("retention.apples.csv").read_text()
    plain_run = ["run", str(design), "-o", str(summary), "--solver", FAKE, "--workers", "1"]
    assert main(plain_run) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("retention.csv exists and is not an rsm run result; pass --force to replace it")
    assert len(err.splitlines()) == 1
    assert summary.read_text() == kept and summary.with_name("retention.apples.csv").read_text() == apples
    assert main(["run", str(design), "-o", str(plain), "--solver", FAKE, "--workers", "1"]) == 0
    results = plain.read_text()
    assert rsm_pop(design, pop, plain) == 2
    assert "runs.csv exists and is not an rsm run --population summary" in capsys.readouterr().err
    assert plain.read_text() == results and not plain.with_name("runs.apples.csv").exists()
    assert rsm_pop(design, pop, summary) == 0 and main(plain_run + ["--force"]) == 0   # its own kind; asked
    assert "retention_rate" not in summary.read_text()


def test_samples_without_a_population_is_an_error(tmp_path, capsys):
    design = write_design(tmp_path / "design.csv", ROWS)
    assert main(["run", str(design), "-o", str(tmp_path / "r.csv"), "--solver", FAKE, "--samples", "5"]) == 2
    assert "need --population" in capsys.readouterr().err


def test_the_real_solver_breaks_weak_stalks_of_a_population_and_detaches_strong_ones(tmp_path):
    # coarse, one pure pull, six apples whose stalk failure stress straddles the layer's 4.283 MPa
    design = write_design(tmp_path / "design.csv", [(1, 0, 5, 0)])
    pop = tmp_path / "pop.toml"
    pop.write_text("[params.stalk_failure_stress_MPa]\ndist = 'uniform'\nlow = 1.5\nhigh = 8.0\n")
    out = tmp_path / "r.csv"
    assert rsm_pop(design, pop, out, "--param", "stalk_yield_stress_MPa=1.0", "--fidelity", "coarse",
                   "--json", tmp_path / "s.json", samples=6, seed=2, workers=2, solver="solver:simulate") == 0
    lines = [line.split(",") for line in out.with_name("r.apples.csv").read_text().splitlines()]
    head, body = lines[0], lines[1:]
    strength = [float(r[head.index("stalk_failure_stress_MPa")]) for r in body]
    outcome = [r[head.index("outcome")] for r in body]
    assert all(o == ("stalk_broken" if s < 4.283 else "detached") for s, o in zip(strength, outcome)
               if abs(s - 4.283) > 0.5), list(zip(strength, outcome))
    assert set(outcome) == {"stalk_broken", "detached"}     # this seed draws both sides
    point = read_json(tmp_path / "s.json")["population"]["points"][0]
    assert point["retention_rate"] == pytest.approx(outcome.count("detached") / 6)


def test_a_parameter_files_value_yields_to_the_populations_draws(files, tmp_path):
    """A --params file (e.g. the calibrated solver with the chuck's mean fruit mass) states one
    apple; the population varies it, so its draws replace the file's value (a --param still clashes)."""
    design, pop = files
    params = tmp_path / "calibrated.toml"
    params.write_text("[calibrated]\nstrength_N = 99.0\nstiffness_N_mm = 15.5\n")
    out = tmp_path / "r.csv"
    assert rsm_pop(design, pop, out, "--params", params) == 0
    strengths = {json.loads(r["params_json"])["strength_N"] for r in store_rows(tmp_path / "runs.sqlite")}
    assert len(strengths) == 18 and 99.0 not in strengths


def test_run_help_says_the_population_replaces_the_params_and_setup_values_it_draws(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "its draws replace the --params/--setup values of the parameters it draws" in help_text


@pytest.mark.parametrize("samples, message", [
    ("33334", "--samples 33,334 x 3 design rows would be 100,002 runs; at most 100,000 are solved"),
    ("99999999999999999999", "would be 3e+20 runs; at most 100,000 are solved"),
])
def test_samples_times_design_rows_beyond_the_design_run_limit_is_refused_before_any_draw(
        files, tmp_path, capsys, monkeypatch, samples, message):
    import rsm.population.study as study

    def no_draw(*args):
        raise AssertionError("drew apples")
    monkeypatch.setattr(study, "sample_apples", no_draw)
    design, pop = files
    assert rsm_pop(design, pop, tmp_path / "r.csv", samples=samples) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["design.csv", "pop.toml"]
