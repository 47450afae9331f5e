"""Bad input to rsm fit ends with one line naming the problem, exit 2, and no output file."""
import pytest

from rsm.reference import read_table

GOOD = read_table("table6_runs.csv")


def _case(tmp_path, name, frame=None, text=None):
    path = tmp_path / f"{name}.csv"
    if text is not None:
        path.write_text(text)
    else:
        frame.to_csv(path, index=False)
    return path


def _nan_cell(df):
    df = df.copy()
    df["force_N"] = df["force_N"].astype(object)
    df.loc[4, "force_N"] = None
    return df


def _text_cell(df):
    df = df.copy().astype(object)
    df.loc[2, "angle_deg"] = "ten"
    return df


CASES = {
    "misspelt_factor": (dict(frame=GOOD), ["--factors", "angle_deg,pul_mm_s,twist_rad_s"], "pul_mm_s"),
    "missing_response": (dict(frame=GOOD.drop(columns=["time_s"])), [], "time_s"),
    "nan_cell": (dict(frame=_nan_cell(GOOD)), [], "row 5"),
    "text_cell": (dict(frame=_text_cell(GOOD)), [], "'ten'"),
    "too_few_runs": (dict(frame=GOOD.head(9)), [], "9 runs"),
    "constant_factor": (dict(frame=GOOD.assign(pull_mm_s=5.0)), [], "never varies"),
    "empty_file": (dict(text=""), [], "empty"),
    "header_only": (dict(text="angle_deg,pull_mm_s,twist_rad_s,force_N,time_s\n"), [], "no rows"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_gives_one_line_exit_2_and_no_output(rsm_cli, tmp_path, name):
    source, extra, expected = CASES[name]
    data = _case(tmp_path, name, **source)
    factors = extra or ["--factors", "angle_deg,pull_mm_s,twist_rad_s"]
    out = tmp_path / "out" / "fit.json"
    res = rsm_cli("fit", data, *factors, "--response", "force_N", "--response", "time_s",
                  "--json", out, "--report-dir", tmp_path / "rep", "-q")
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr and expected in lines[0], lines[0]
    assert not out.exists()
    assert not (tmp_path / "rep" / "fit.md").exists()


def test_missing_data_file_is_named(rsm_cli, tmp_path):
    res = rsm_cli("fit", tmp_path / "nope.csv", "--factors", "a", "--response", "y")
    assert res.returncode == 2 and "nope.csv" in res.stderr and "Traceback" not in res.stderr


def test_runs_that_did_not_finish_are_left_out_of_the_fit_and_recorded(rsm_cli, tmp_path):
    import json

    df = GOOD.rename(columns={"order": "run"}).astype({"force_N": object, "time_s": object})
    df["status"], df["reason"] = "ok", ""
    df.loc[3, ["force_N", "time_s", "status", "reason"]] = [None, None, "failed", "no convergence"]
    data = _case(tmp_path, "results", df)
    out = tmp_path / "fit.json"
    res = rsm_cli("fit", data, "--factors", "angle_deg,pull_mm_s,twist_rad_s", "--response", "force_N",
                  "--json", out, "-q")
    assert res.returncode == 0, res.stderr
    assert "leaving out 1 run" in res.stderr
    fit = json.loads(out.read_text())
    assert fit["left_out_runs"] == [{"run": 4, "status": "failed", "reason": "no convergence"}]
    assert fit["responses"]["force_N"]["anova"][-1]["df"] == 34  # Cor Total over 35 runs
    assert oct(out.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask():
    import os
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_comma_separated_responses_are_several_as_comma_separated_factors_are(rsm_cli, tmp_path):
    import json

    data = _case(tmp_path, "table6", GOOD)
    out = tmp_path / "fit.json"
    res = rsm_cli("fit", data, "--factors", "angle_deg,pull_mm_s,twist_rad_s", "--response", "force_N,time_s",
                  "--response", "force_N", "--json", out, "-q")
    assert res.returncode == 0, res.stderr
    assert list(json.loads(out.read_text())["responses"]) == ["force_N", "time_s"]
    res = rsm_cli("fit", data, "--factors", "angle_deg,pull_mm_s,twist_rad_s", "--response", "force_N,",
                  "--json", tmp_path / "f2.json", "-q")
    assert res.returncode == 2 and res.stderr.strip() == "rsm fit: error: --response has an empty name: 'force_N,'"


def test_without_factors_the_fit_takes_them_from_the_datas_sidecar(rsm_cli, tmp_path):
    import json

    from rsm.factors import Factor, write_sidecar

    data = _case(tmp_path, "table6", GOOD)
    out = tmp_path / "fit.json"
    res = rsm_cli("fit", data, "--response", "force_N", "--json", out, "-q")
    assert res.returncode == 2 and res.stderr.strip() == (
        "rsm fit: error: give --factors: " f"{data} has no factor sidecar table6.factors.json to take them from")
    write_sidecar(data, [Factor("angle_deg", 0, 90), Factor("pull_mm_s", 0, 10), Factor("twist_rad_s", 0, 3.14)])
    res = rsm_cli("fit", data, "--response", "force_N", "--json", out, "-q")
    assert res.returncode == 0, res.stderr
    assert [f["name"] for f in json.loads(out.read_text())["factors"]] == ["angle_deg", "pull_mm_s", "twist_rad_s"]
