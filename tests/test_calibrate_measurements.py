"""The measurement file format: the shipped data load, and every malformed file is one clear line."""
import csv

import pytest

from rsm.calibrate.measurements import load_measurements, parse_measurements
from rsm.errors import RsmInputError
from rsm.reference import reference_path
from rsm.runs.paramfiles import Setup

HEADER = "source,group,setup,angle_deg,pull_mm_s,twist_rad_s,quantity,value,sd,n"
GOOD = "lab,g1,chuck,60,3,2.115,force_N,8.92,0.5,3"
SETUPS = {"chuck": Setup("chuck", "", (("fruit_tilt_free", 0.0),))}


def parse(*lines, header=HEADER):
    return parse_measurements("\n".join([header, *lines]) + "\n", "m.csv", SETUPS)


def test_a_good_row_becomes_a_typed_measurement_with_its_standard_error():
    (row,) = parse(GOOD).rows
    assert (row.condition.angle_deg, row.condition.pull_mm_s, row.condition.twist_rad_s) == (60, 3, 2.115)
    assert row.condition.setup == "chuck" and row.quantity == "force_N" and row.value == 8.92
    assert row.standard_error == pytest.approx(0.5 / 3 ** 0.5)
    with pytest.raises(AttributeError):
        row.value = 1.0  # frozen


@pytest.mark.parametrize("line, header, message", [
    ("lab,g1,chuck,60,3,2.115,force_kN,8.92,,", HEADER, "unknown quantity 'force_kN'"),
    ("lab,g1,claw,60,3,2.115,force_N,8.92,,", HEADER, "unknown setup 'claw'"),
    ("lab,g1,chuck,60,3,2.115,force_N,,,", HEADER, "the value is missing"),
    ("lab,g1,chuck,60,3,2.115,force_N,8.92,-1,", HEADER, "sd = -1 is negative"),
    ("lab,g1,chuck,60,3,2.115,force_N,8.92,0,", HEADER, "sd = 0"),
    ("lab,g1,chuck,60,3,2.115,force_N,nan,,", HEADER, "'nan' is not a finite number"),
    ("lab,g1,chuck,60,inf,2.115,force_N,8.9,,", HEADER, "pull_mm_s: 'inf' is not a finite number"),
    ("lab,g1,chuck,60,3,2.115,force_N,8.9,,2.5", HEADER, "whole number"),
    ("lab,g1,chuck,,3,2.115,force_N,8.9,,", HEADER, "angle_deg is missing"),
    ("lab,g1,chuck,60,3,2.115,force_argmin_angle_deg,50,,", HEADER, "leave angle_deg empty"),
    ("lab,g1,chuck,200,3,2.115,force_N,8.9,,", HEADER, "outside 0-180"),
    ("lab,g1,chuck,60,3,2.115,force_N,-8.9,,", HEADER, "force_N = -8.9 is negative"),
    ("lab,g1,chuck,60,3,2.115,time_s,-1,,", HEADER, "time_s = -1 is negative"),
    ("lab,g1,chuck,,3,2.115,force_argmin_angle_deg,120,,", HEADER, "120 is outside the sweep's angles 0-90"),
    ("lab,g1,chuck,60,0,0,force_N,8.9,,", HEADER, "applies no load"),
    ("lab,,chuck,60,3,2.115,force_N,8.9,,", HEADER, "group is missing"),
    ("lab,g1,chuck,60,3,2.115,force_N,8.9,,,", HEADER, "has 11 fields"),
    ("lab,g1,chuck,60,3,2.115,force_N,8.9,,,N", HEADER + ",value", "column 'value' is given twice"),
    ("lab,g1,chuck,60,3,2.115,force_N,8.9,,,x", HEADER + ",colour", "unknown column 'colour'"),
    ("lab,g1,chuck,60,3,2.115,force_N,8.9,,,kN", HEADER + ",unit", "unit 'kN' is not force_N's unit 'N'"),
    ("lab,chuck,60,3,2.115,force_N,8.9", "source,setup,angle_deg,pull_mm_s,twist_rad_s,quantity,value",
     "lack the column 'group'"),
])
def test_a_malformed_row_is_one_line_naming_the_file_line_and_fault(line, header, message):
    with pytest.raises(RsmInputError) as err:
        parse(line, header=header)
    text = str(err.value)
    assert message in text and "\n" not in text and "m.csv" in text


def test_rows_without_a_setup_need_no_setups_file(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text(HEADER + "\nlab,g1,,0,5,0,force_N,23,,\n")
    data = load_measurements(path, defaults={"fruit_tilt_free": 1.0})
    assert data.rows[0].condition.setup is None and data.setups == ()


def test_a_setup_naming_an_unknown_solver_parameter_is_refused(tmp_path):
    setups = tmp_path / "s.toml"
    setups.write_text('[chuck]\nparams = { grip_stiffness = 3.0 }\n')
    path = tmp_path / "m.csv"
    path.write_text(HEADER + "\n" + GOOD + "\n")
    with pytest.raises(RsmInputError, match="no parameter 'grip_stiffness'"):
        load_measurements(path, setups_path=setups)


def test_the_shipped_lab_and_orchard_measurements_load_with_their_rigs():
    data = load_measurements(reference_path("measured.csv"))
    assert {s.name for s in data.setups} == {"tensile_machine", "orchard_rope", "chuck"}
    chuck = data.select(groups={"chuck_60deg"})
    assert {(r.quantity, r.value) for r in chuck.rows} == {("force_N", 8.92), ("time_s", 1.04)}
    assert all(r.condition.setup == "chuck" and r.condition.twist_rad_s == 2.115 for r in chuck.rows)
    lab = data.select(groups={"lab_tensile_normal"}).rows
    assert all(r.condition.pull_mm_s == pytest.approx(5 / 60) for r in lab)  # 5 mm/min
    orchard = [r.value for r in data.rows if r.group == "orchard_tangential"]
    assert orchard == [12.63, 14.31, 12.28]


def test_the_lab_specimens_carry_no_fruit_weight_and_swing_into_the_pull_in_the_shipped_reading():
    # Section 2.3.1, Figure 12: the specimen is branch, layer and stalk, without the fruit, so a
    # fitted fruit weight must not load it; the alternative file differs only in the stalk's attitude
    # (shipped: free, from Section 2.5's "the fruit stalk became tightened"; alternative: left to the loop).
    shipped = {s.name: s.as_dict() for s in load_measurements(reference_path("measured.csv")).setups}
    open_ = {s.name: s.as_dict() for s in load_measurements(
        reference_path("measured.csv"), reference_path("setups_tensile_tilt_open.toml")).setups}
    assert shipped["tensile_machine"]["fruit_mass_kg"] == 0.0 == open_["tensile_machine"]["fruit_mass_kg"]
    # nor anything else a fruit brings: its flesh and cushions, a stalk's end off its axis
    for fruit_only in ("grip_axial_compliance_mm_N", "grip_torsional_compliance_rad_Nmm",
                       "stalk_base_rocking_compliance_rad_Nmm", "stalk_eccentricity_mm"):
        assert shipped["tensile_machine"][fruit_only] == 0.0 == open_["tensile_machine"][fruit_only]
    assert shipped["tensile_machine"]["fruit_tilt_free"] == 1.0
    assert "fruit_tilt_free" not in open_["tensile_machine"]
    assert {k: v for k, v in open_.items() if k != "tensile_machine"} == \
        {k: v for k, v in shipped.items() if k != "tensile_machine"}


def test_the_shipped_fe_model_file_is_labelled_the_papers_model_and_holds_table6():
    data = load_measurements(reference_path("fe_model.csv"))
    assert all(r.source.startswith("paper FE model") for r in data.rows)
    with open(reference_path("table6_runs.csv")) as fh:
        table6 = list(csv.DictReader(fh))
    t6 = [r for r in data.rows if r.source == "paper FE model: table 6"]
    assert len(t6) == 2 * len(table6) == 72
    text = {(r.condition.angle_deg, r.quantity): r.value for r in data.rows if "table 6" not in r.source}
    assert text[(0.0, "force_N")] == 25.05 and text[(90.0, "force_N")] == 13.19


# ---- specimen columns: a solver parameter measured on each specimen
DEFAULTS = {"stalk_diameter_mm": 2.7, "fruit_tilt_free": 1.0, "mixed_mode_law": "power"}


def test_a_column_named_after_a_solver_parameter_is_the_rows_specimen_value():
    text = (HEADER + ",stalk_diameter_mm\n" + GOOD + ",2.9\n" + GOOD + ",\n")
    rows = parse_measurements(text, "m.csv", SETUPS, DEFAULTS).rows
    assert rows[0].condition.parameters() == {"stalk_diameter_mm": 2.9}
    assert rows[1].condition.parameters() == {}          # empty: not known for that specimen


@pytest.mark.parametrize("column, cell, message", [
    ("stalk_diameter_mm", "thick", "line 2 stalk_diameter_mm: 'thick' is not a number"),
    ("stalk_diametre_mm", "2.9", "unknown column 'stalk_diametre_mm' (did you mean 'stalk_diameter_mm'?)"),
])
def test_a_bad_specimen_column_is_one_line(column, cell, message):
    with pytest.raises(RsmInputError, match=message.replace("(", r"\(").replace(")", r"\)").replace("?", r"\?")):
        parse_measurements(f"{HEADER},{column}\n{GOOD},{cell}\n", "m.csv", SETUPS, DEFAULTS)


def test_without_the_solvers_parameters_a_specimen_column_is_unknown():
    with pytest.raises(RsmInputError, match="unknown column 'stalk_diameter_mm'"):
        parse_measurements(f"{HEADER},stalk_diameter_mm\n{GOOD},2.9\n", "m.csv", SETUPS)


def test_the_specimens_value_wins_over_the_setup_and_the_fitted_state_for_its_row_only():
    from rsm.calibrate.predict import Evaluator, PointwisePredictor

    setups = {"chuck": Setup("chuck", "", (("fruit_tilt_free", 0.0), ("stalk_diameter_mm", 3.0)))}
    text = HEADER + ",stalk_diameter_mm\n" + GOOD + ",2.9\n" + GOOD.replace("g1", "g2") + ",\n"
    data = parse_measurements(text, "m.csv", setups, DEFAULTS)
    seen = []

    def model(params, inputs):
        seen.append(params)
        return {"force_N": params.get("stalk_diameter_mm", 0.0)}

    ev = Evaluator(data, PointwisePredictor(model), base={"stalk_diameter_mm": 2.5})
    predicted = ev.predict([{"stalk_diameter_mm": 2.6}])[0]
    assert list(predicted) == [2.9, 3.0]     # the specimen's own; the setup's where the specimen's is unknown
    assert all(p["fruit_tilt_free"] == 0.0 for p in seen)
