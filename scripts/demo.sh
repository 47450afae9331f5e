#!/usr/bin/env bash
# The paper's whole study, end to end: design -> solver validation -> runs -> fits -> optimum
# -> diagnosis, on today's solver and again on the solver calibrated against the paper's
# measurements; then the stalk-retention study over a population of apples; then the report.
# Writes into designs/, results/ and reports/. Safe to rerun: finished solver runs are reused
# from results/runs.sqlite and results/calibrate.sqlite.
set -euo pipefail
cd "$(dirname "$0")/.."
RSM=.venv/bin/rsm
PAPER=rsm/data/bao2024/bao2024_table6_runs.csv
FACTORS=angle_deg,pull_mm_s,twist_rad_s
GOALS=(--goal force_N=min:5:15 --goal time_s=min:0.7:1.3)
BOUNDS=(--bound angle_deg=0:90 --bound pull_mm_s=0:10)
PAPER_POINT=angle_deg=58.402,pull_mm_s=3,twist_rad_s=2.115   # Table 10, evaluated for comparison only
PRINTED_TWIST=(--bound twist_rad_s=0:1.57)                    # Table 9 as printed (the runs go to 3.14)
MEASURED=rsm/data/bao2024/bao2024_measured.csv                 # lab, orchard and chuck measurements
# The calibration's candidate effect: the fruit slipping in the chuck's jaws (calib13's
# recommendation, reports/calibrate_bao2024_runs.md; ~1,600 solves, ~2 min). Not fruit_weight:
# every row's setup names the fruit's mass (0 on the tensile machine, Table 1's mean in the
# orchard and the chuck), so it can change no prediction.
CAL_EFFECTS=grip_slip
# Every solve of the calibrated solver, the calibration's own included, at one fidelity: a fitted
# value absorbs its fidelity's discretisation error (the slip torque is 97.0 N mm at coarse, 105.1
# at default), and the validation's verification table shows coarse 20% from fine in a combined
# pull and twist against 3% for default.
CAL_FIDELITY=default
CALIBRATED=results/bao2024_calibrated.toml
POPULATION=rsm/data/bao2024/population_red_fuji_strengths.toml
APPLES=200                                                     # apples per design point
RESULTS_TEXT=(--exclude run_key status reason outcome run)     # the results CSV's non-factor columns
PY=.venv/bin/python
mkdir -p designs results reports

step() { printf '\n== %s\n' "$*"; }

step "1. design: the paper's 36 runs (Table 6)"
$RSM design --preset bao2024 -o designs/bao2024.csv --force

step "2. run the 36 runs through the FE solver"
$RSM run designs/bao2024.csv -o results/bao2024.csv --store results/runs.sqlite --json reports/run.json --allow-failures

step "3. solver validation table (pure pull, force-angle curves, our 36 runs beside Table 6)"
$RSM validate -o reports/solver_validation.json --runs results/bao2024.csv

step "4. fit quadratic models: our runs, and the paper's Table 6"
$RSM fit results/bao2024.csv --factors $FACTORS --response force_N --response time_s \
    --fit-summary --json reports/fit.json --report-dir reports --name fit -q
$RSM fit $PAPER --factors $FACTORS --response force_N --response time_s --range twist_rad_s=0:3.14 \
    --fit-summary --json reports/paper_fit.json --report-dir reports --name paper_fit --compare bao2024 -q

step "5. desirability optimum (Table 9 goals), twist 0-3.14 rad/s, with Table 10's point evaluated"
# --factor-sd: how much force and time vary when the robot's angle errs by a normal error of sd 5 deg
# (the half-width of the paper's 55-65 deg window, as an illustration), at each solution and Table 10's point
$RSM optimise reports/fit.json "${GOALS[@]}" "${BOUNDS[@]}" --bound twist_rad_s=0:3.14 \
    --at $PAPER_POINT --factor-sd angle_deg=5 --json reports/optimise.json --report-dir reports --name optimise
$RSM optimise reports/paper_fit.json "${GOALS[@]}" "${BOUNDS[@]}" --bound twist_rad_s=0:3.14 \
    --at $PAPER_POINT --factor-sd angle_deg=5 --overlay reports/paper_optimise_overlay.png \
    --json reports/paper_optimise.json --report-dir reports --name paper_optimise

step "6. closed loop: what do the paper's models lack?"
$RSM diagnose $PAPER --factors $FACTORS --response force_N --response time_s --order-column order \
    --range twist_rad_s=0:3.14 --seed 1 "${GOALS[@]}" "${BOUNDS[@]}" --bound twist_rad_s=0:1.57 \
    --at $PAPER_POINT --json reports/diagnose.json --report-dir reports --name diagnose

step "7. calibrate the solver on the measurements (the calibration sees only measurements)"
$RSM calibrate $MEASURED --effects $CAL_EFFECTS --fidelity $CAL_FIDELITY --workers 2 --store results/calibrate.sqlite \
    --design-setup chuck --params-out $CALIBRATED --json reports/calibrate.json --report-dir reports/calibrate

step "8. the 36 runs on the calibrated solver: fit, diagnose, optimise (twist 0-3.14 and 0-1.57)"
$RSM run designs/bao2024.csv --params $CALIBRATED --fidelity $CAL_FIDELITY -o results/bao2024_calibrated.csv --store results/runs.sqlite \
    --json reports/calibrated_run.json --allow-failures
$RSM fit results/bao2024_calibrated.csv --factors $FACTORS --response force_N --response time_s \
    --fit-summary --json reports/calibrated_fit.json --report-dir reports --name calibrated_fit -q
$RSM diagnose results/bao2024_calibrated.csv --factors $FACTORS --response force_N --response time_s \
    "${RESULTS_TEXT[@]}" --seed 1 "${GOALS[@]}" "${BOUNDS[@]}" --bound twist_rad_s=0:3.14 --at $PAPER_POINT \
    --json reports/calibrated_diagnose.json --report-dir reports --name calibrated_diagnose
$RSM optimise reports/calibrated_fit.json "${GOALS[@]}" "${BOUNDS[@]}" --bound twist_rad_s=0:3.14 \
    --at $PAPER_POINT --json reports/calibrated_optimise.json --report-dir reports --name calibrated_optimise -q
$RSM optimise reports/calibrated_fit.json "${GOALS[@]}" "${BOUNDS[@]}" "${PRINTED_TWIST[@]}" \
    --at $PAPER_POINT --json reports/calibrated_optimise_printed.json --report-dir reports \
    --name calibrated_optimise_printed -q

step "8b. confirmation: the lab's 60° test (a mean of 3) against each fitted model"
for FIT in paper_fit fit calibrated_fit; do
  $RSM confirm reports/$FIT.json --data rsm/data/bao2024/bao2024_confirmation.csv \
      --json reports/${FIT%fit}confirm.json -o reports/${FIT%fit}confirm.md > /dev/null
done

step "9. stalk retention: $APPLES apples per point of a 16-point D-optimal design, on the calibrated solver"
# 16 points, not Table 6's 36: the logit-scale quadratic has 10 coefficients, which 16 D-optimal
# points estimate with 6 residual df. The region is Table 6's (pull/10 + twist/3.14 >= 1/2: the
# smallest motions Table 6 uses are 5 mm/s or 1.57 rad/s alone) with a pull of at least 2.5 mm/s
# (half Table 6's smallest): on the calibrated solver the fruit slips in the jaws under a twist
# alone and the layer does not separate at 50-90 deg (5 of step 8's 36 runs), so a point
# without a pull picks no apple and has no retention rate.
RETENTION_PULL=(--bound pull_mm_s=2.5:10)
$RSM design --type optimal --criterion D --runs 16 --model quadratic --factor angle_deg:0:90 \
    --factor pull_mm_s:2.5:10 --factor twist_rad_s:0:3.14 --constraint '3.14*pull_mm_s + 10*twist_rad_s >= 15.7' \
    --seed 0 -o designs/retention.csv --force --json reports/retention_design.json
$RSM run designs/retention.csv --population $POPULATION --samples $APPLES --seed 0 --fidelity $CAL_FIDELITY \
    --params $CALIBRATED -o results/retention.csv --store results/runs.sqlite --json reports/retention_run.json \
    --allow-failures
RETENTION_OPTIMUM=()
if $RSM fit results/retention.csv --factors $FACTORS --response retention_rate --response time_s_mean \
    --fit-summary --json reports/retention_fit.json --report-dir reports --name retention_fit -q; then
  $RSM optimise reports/retention_fit.json --goal retention_rate=max:0.9:1 --goal time_s_mean=min:0.7:1.3 \
      --bound angle_deg=0:90 "${RETENTION_PULL[@]}" --bound twist_rad_s=0:3.14 --constraint '3.14*pull_mm_s + 10*twist_rad_s >= 15.7' \
      --at $PAPER_POINT --json reports/retention_optimise.json --report-dir reports --name retention_optimise -q
  RETENTION_OPTIMUM=(--optimum retention_optimum=reports/retention_optimise.json)
else  # e.g. every point kept every stalk: a constant response has no model (the report says so)
  echo "   no retention model (see above); the report shows the per-point rates without a fit"
  rm -f reports/retention_fit.json reports/retention_optimise.json
fi

step "10. retention at the postures compared with Table 11 (simulated, $APPLES apples each; not a fit)"
# Point-to-point (Section 3.3): the arm goes straight to the fruit ignoring its attitude and pulls
# directly: no twist, the angle to the fruit's axis uncontrolled (uniform over 0-90 deg: six strata
# of 15 deg, 34 apples each), at 5 mm/s, the slowest pure pull of Table 6 and inside the fitted region.
$PY scripts/posture_design.py -o designs/retention_postures.csv \
    "${RETENTION_OPTIMUM[@]}" --optimum calibrated_optimum=reports/calibrated_optimise.json --point table10=58.402,3,2.115
$RSM run designs/retention_postures.csv --population $POPULATION --samples $APPLES --seed 1 --fidelity $CAL_FIDELITY \
    --params $CALIBRATED -o results/retention_postures.csv --store results/runs.sqlite \
    --json reports/retention_postures_run.json --allow-failures
$PY scripts/posture_design.py -o designs/retention_point_to_point.csv \
    $(for a in 7.5 22.5 37.5 52.5 67.5 82.5; do printf -- '--point p2p_%s=%s,5,0 ' "$a" "$a"; done)
$RSM run designs/retention_point_to_point.csv --population $POPULATION --samples 34 --seed 2 --fidelity $CAL_FIDELITY \
    --params $CALIBRATED -o results/retention_point_to_point.csv --store results/runs.sqlite \
    --json reports/retention_point_to_point_run.json --allow-failures

step "11. the study report"
$RSM report --study . -o reports/index.html
printf '\nDone: open reports/index.html\n'
