"""Helpers for the rsm run tests: designs, the double's solver spec, CLI calls, store reads."""
from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
FAKE = "doubles.fake_solver:simulate"
HEADER = "run,angle_deg,pull_mm_s,twist_rad_s\n"


def write_design(path: Path, rows, header: str = HEADER) -> Path:
    path.write_text(header + "".join(",".join(str(v) for v in r) + "\n" for r in rows))
    return path


def grid_rows(n: int):
    """``n`` distinct, valid load cases (run, angle, pull, twist), deterministic."""
    return [(i + 1, 5 * i % 91, 2 + (3 * i) % 9, round(0.35 * (i % 10), 2)) for i in range(n)]


ROOT = TESTS.parent


def env() -> dict:
    """Environment for an ``rsm`` subprocess that imports this checkout's rsm and solver (first on
    PYTHONPATH: the venv's ``rsm`` script and ``python -c`` from another folder would otherwise
    import the editable install's, another checkout's code when a worktree shares the venv) and
    can import the doubles."""
    old = os.environ.get("PYTHONPATH", "")
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(TESTS)] + ([old] if old else [])))


def rsm_argv(*args) -> list[str]:
    return [str(Path(sys.executable).with_name("rsm")), *map(str, args)]


def run_rsm(*args, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(rsm_argv(*args), capture_output=True, text=True, env=env(), timeout=timeout)


def store_rows(path: Path) -> list[dict]:
    db = sqlite3.connect(str(path))
    db.row_factory = sqlite3.Row
    try:
        return [dict(r) for r in db.execute("SELECT * FROM runs")]
    finally:
        db.close()


def read_json(path: Path) -> dict:
    return json.loads(Path(path).read_text())
