"""The result store and run keys, without solving anything."""
import sqlite3
import subprocess
import sys

import pytest

from rsm.errors import RsmInputError
from rsm.runs.keys import run_key
from rsm.runs.store import SCHEMA_VERSION, RunMeta, RunStore

INPUTS = {"angle_deg": 45, "pull_mm_s": 5, "twist_rad_s": 1.57}
PARAMS = {"viscosity_s": 1e-4, "mesh": "disk"}


def _key(**changes):
    args = dict(inputs=INPUTS, params=PARAMS, fidelity="default", solver="solver:simulate", solver_version="1")
    args.update(changes)
    return run_key(**args)


def _meta(key="k1"):
    return RunMeta(key, '{"angle_deg":45.0}', "{}", "default", "solver:simulate", "1")


def _ok(force=12.5, time_s=0.8):
    return {"status": "ok", "reason": "", "outputs": {"force_N": force, "time_s": time_s}, "wall_s": 0.1,
            "t_s": [0.0, 0.5], "force_history_N": [0.0, force], "torque_history_Nmm": [0.0, 1.0]}


def test_run_key_is_sha256_hex():
    key = _key()
    assert len(key) == 64 and int(key, 16) >= 0


def test_run_key_does_not_depend_on_int_or_float_spelling_or_key_order():
    assert _key(inputs={"twist_rad_s": 1.57, "pull_mm_s": 5.0, "angle_deg": 45.0}) == _key()
    assert _key(params={"mesh": "disk", "viscosity_s": 1e-4}) == _key()


@pytest.mark.parametrize("change", [dict(params={"viscosity_s": 2e-4, "mesh": "disk"}), dict(fidelity="coarse"),
                                    dict(solver_version="2"), dict(solver="doubles.fake_solver:simulate"),
                                    dict(inputs={**INPUTS, "pull_mm_s": 5.000001})])
def test_run_key_changes_with_what_determines_the_result(change):
    assert _key(**change) != _key()


def test_store_is_in_wal_mode_with_a_schema_version(tmp_path):
    RunStore(tmp_path / "s.sqlite").close()
    db = sqlite3.connect(tmp_path / "s.sqlite")
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION


def test_store_written_by_a_newer_schema_is_refused(tmp_path):
    RunStore(tmp_path / "s.sqlite").close()
    db = sqlite3.connect(tmp_path / "s.sqlite")
    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    db.commit()
    db.close()
    with pytest.raises(RsmInputError, match="schema version"):
        RunStore(tmp_path / "s.sqlite")


def test_a_file_that_is_not_sqlite_is_a_one_line_error(tmp_path):
    (tmp_path / "s.sqlite").write_text("not a database\n" * 100)
    with pytest.raises(RsmInputError, match="cannot open store"):
        RunStore(tmp_path / "s.sqlite")


def test_record_keeps_responses_history_and_counts(tmp_path):
    store = RunStore(tmp_path / "s.sqlite")
    row = store.record(_meta(), _ok())
    assert (row["status"], row["force_N"], row["time_s"], row["attempts"], row["solves"]) == ("ok", 12.5, 0.8, 1, 1)
    assert store.history("k1") == {"t_s": [0.0, 0.5], "force_history_N": [0.0, 12.5], "torque_history_Nmm": [0.0, 1.0]}
    assert [a["status"] for a in store.attempts("k1")] == ["ok"]


def test_a_failure_then_a_success_is_one_row_with_two_attempts_and_one_solve(tmp_path):
    store = RunStore(tmp_path / "s.sqlite")
    store.record(_meta(), {"status": "failed", "reason": "RuntimeError: boom"})
    row = store.record(_meta(), _ok())
    assert (row["status"], row["reason"], row["attempts"], row["solves"]) == ("ok", "", 2, 1)
    assert len(store.all_runs()) == 1


def test_a_failure_never_replaces_a_reusable_result(tmp_path):
    store = RunStore(tmp_path / "s.sqlite")
    store.record(_meta(), _ok(force=3.0))
    row = store.record(_meta(), {"status": "timeout", "reason": "exceeded"})
    assert (row["status"], row["force_N"], row["attempts"], row["solves"]) == ("ok", 3.0, 2, 1)


def test_a_claim_by_another_live_process_is_busy(tmp_path):
    a, b = RunStore(tmp_path / "s.sqlite"), RunStore(tmp_path / "s.sqlite")
    assert a.claim("k1") == "claimed"
    assert b.claim("k1") == "busy"
    a.record(_meta(), _ok())
    assert b.claim("k1") == "done"


def test_a_claim_by_a_dead_process_is_free_at_once(tmp_path):
    a, b = RunStore(tmp_path / "s.sqlite"), RunStore(tmp_path / "s.sqlite")
    assert a.claim("k1") == "claimed"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    a._db.execute("UPDATE claims SET pid = ?", (int(dead.stdout),))
    assert b.claim_is_free("k1")
    assert b.claim("k1") == "claimed"


def test_an_expired_claim_is_free(tmp_path):
    a, b = RunStore(tmp_path / "s.sqlite"), RunStore(tmp_path / "s.sqlite")
    a.claim("k1", lease_s=-1.0)
    a._db.execute("UPDATE claims SET host = 'elsewhere'")  # liveness by pid only on the same host
    assert b.claim("k1") == "claimed"


def test_a_version_1_store_without_outcomes_is_upgraded_and_its_runs_stay_readable(tmp_path):
    path = tmp_path / "old.sqlite"
    store = RunStore(path)
    store.record(_meta("k1"), _ok())
    store.close()
    db = sqlite3.connect(path)   # make it what a version-1 rsm wrote: no outcome or outputs columns
    db.execute("ALTER TABLE runs DROP COLUMN outcome")
    db.execute("ALTER TABLE runs DROP COLUMN outputs_json")
    db.execute("PRAGMA user_version = 1")
    db.commit()
    db.close()
    store = RunStore(path)
    row = store.get("k1")
    assert (row["status"], row["force_N"], row["outcome"]) == ("ok", 12.5, "")
    assert row["outputs"] == {"force_N": 12.5, "time_s": 0.8}   # an old row's outputs are its response columns
    store.record(_meta("k2"), {**_ok(), "outcome": "stalk_broken"})
    assert store.get("k2")["outcome"] == "stalk_broken"
    store.close()
    assert sqlite3.connect(path).execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
