"""The same campaign gives identical responses, bit for bit, whatever executes it."""
import json

import pytest

from doubles.harness import FAKE, grid_rows, store_rows, write_design
from rsm.cli import main


def _solve(tmp_path, name, design, *executor, solver=FAKE, fidelity="default"):
    out = tmp_path / name / "r.csv"
    code = main(["run", str(design), "-o", str(out), "--solver", solver, "--fidelity", fidelity,
                 "--json", str(tmp_path / name / "s.json"), *executor])
    assert code == 0
    summary = json.loads((tmp_path / name / "s.json").read_text())
    return out.read_text(), store_rows(out.parent / "runs.sqlite"), summary


def _histories(rows):
    return {r["run_key"]: r["history"] for r in rows}


@pytest.mark.slow
def test_serial_two_workers_and_a_dask_local_cluster_agree_bit_for_bit(tmp_path):
    design = write_design(tmp_path / "d.csv", grid_rows(8))
    serial, s_rows, s_sum = _solve(tmp_path, "serial", design, "--workers", "1")
    pool, p_rows, p_sum = _solve(tmp_path, "pool", design, "--workers", "2")
    dask, d_rows, d_sum = _solve(tmp_path, "dask", design, "--dask-local", "2")
    assert (s_sum["executor"]["kind"], p_sum["executor"]["kind"], d_sum["executor"]["kind"]) == \
        ("serial", "local-pool", "dask-local")
    assert serial == pool == dask  # the CSVs hold responses as shortest round-trip reprs
    assert _histories(s_rows) == _histories(p_rows) == _histories(d_rows)  # the whole force-time curves
    assert serial.count(",ok,") == 8


def test_a_dask_scheduler_address_that_does_not_answer_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("rsm.runs.executors.CONNECT_TIMEOUT_S", 1.0)
    design = write_design(tmp_path / "d.csv", grid_rows(2))
    code = main(["run", str(design), "-o", str(tmp_path / "r.csv"), "--solver", FAKE,
                 "--scheduler", "tcp://127.0.0.1:9"])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rsm run: error: could not connect to the Dask scheduler at tcp://127.0.0.1:9: ")
    assert "\n" not in err and not (tmp_path / "runs.sqlite").exists()


@pytest.mark.parametrize("address, message", [
    ("not-a-url", "missing port number"), ("http://host:8786", "unknown address scheme 'http'"),
    ("tcp://host", "missing port number"), ("tcp://host:99999", "PORT must be 1 to 65535"),
])
def test_a_scheduler_address_of_the_wrong_form_is_refused_before_the_store_is_created(
        tmp_path, capsys, address, message):
    design = write_design(tmp_path / "d.csv", grid_rows(2))
    code = main(["run", str(design), "-o", str(tmp_path / "lo.csv"), "--store", str(tmp_path / "lo.sqlite"),
                 "--solver", FAKE, "--scheduler", address])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"rsm run: error: --scheduler {address!r} is not a Dask scheduler address")
    assert message in err and "\n" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.csv"]


@pytest.fixture
def not_dask_server():
    """A TCP server on 127.0.0.1 that accepts, then sends REPLY (b"": never answers)."""
    import socket
    import threading

    servers = []

    def start(reply: bytes) -> str:
        sock = socket.socket()
        sock.bind(("127.0.0.1", 0))
        sock.listen(5)
        servers.append(sock)

        def serve():
            conns = []
            while True:
                try:
                    conn, _ = sock.accept()
                except OSError:
                    return
                conns.append(conn)
                if reply:
                    conn.sendall(reply)
        threading.Thread(target=serve, daemon=True).start()
        return f"tcp://127.0.0.1:{sock.getsockname()[1]}"
    yield start
    for sock in servers:
        sock.close()


@pytest.mark.parametrize("reply, reason", [
    (b"", "no answer within 3 s"),   # CONNECT_TIMEOUT_S (1 s here) and CONNECT_GRACE_S
    (b"HTTP/1.0 400 Bad Request\r\n\r\n", "its reply is not Dask's protocol (MemoryError: Unable to allocate"),
])
def test_a_server_that_never_answers_or_is_not_dask_is_one_line_within_the_connect_timeout(
        tmp_path, capsys, monkeypatch, not_dask_server, reply, reason):
    import time

    monkeypatch.setattr("rsm.runs.executors.CONNECT_TIMEOUT_S", 1.0)
    address = not_dask_server(reply)
    design = write_design(tmp_path / "d.csv", grid_rows(2))
    start = time.monotonic()
    code = main(["run", str(design), "-o", str(tmp_path / "r.csv"), "--solver", FAKE, "--scheduler", address])
    assert code == 2 and time.monotonic() - start < 8
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"rsm run: error: could not connect to the Dask scheduler at {address}: {reason}")
    assert "\n" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.csv"]


def _real_solver_available() -> bool:
    try:
        from solver import simulate  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.slow
@pytest.mark.skipif(not _real_solver_available(), reason="solver.simulate is not there yet")
def test_the_real_solver_at_coarse_fidelity_agrees_bit_for_bit_serial_and_pool(tmp_path):
    design = write_design(tmp_path / "d.csv", [(1, 0, 10, 0), (2, 60, 5, 1.57), (3, 90, 0, 3.14)])
    serial, s_rows, _ = _solve(tmp_path, "serial", design, "--workers", "1", solver="solver:simulate",
                               fidelity="coarse")
    pool, p_rows, _ = _solve(tmp_path, "pool", design, "--workers", "2", solver="solver:simulate",
                             fidelity="coarse")
    assert serial == pool
    assert _histories(s_rows) == _histories(p_rows)


@pytest.mark.slow
def test_a_scheduler_address_runs_the_campaign_on_that_cluster_with_timeouts(tmp_path):
    from distributed import LocalCluster

    design = write_design(tmp_path / "d.csv", grid_rows(6))
    hang = ["--param", f"hang_at_angle_deg={grid_rows(6)[2][1]}", "--timeout-s", "2", "--allow-failures"]
    serial, _, _ = _solve(tmp_path, "serial", design, "--workers", "1", *hang)
    # one worker process with two threads: each thread drives its own solver host
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        remote, _, summary = _solve(tmp_path, "remote", design, "--scheduler", cluster.scheduler_address, *hang)
    assert summary["executor"] == {"kind": "dask", "workers": 1, "threads": 2, "scheduler": cluster.scheduler_address}
    assert remote == serial
    assert remote.count(",timeout,") == 1 and remote.count(",ok,") == 5


def test_a_local_cluster_records_a_timeout_and_leaves_no_solver_process_behind(tmp_path):
    import psutil

    design = write_design(tmp_path / "d.csv", grid_rows(4))
    hang = ["--param", f"hang_at_angle_deg={grid_rows(4)[1][1]}", "--timeout-s", "2", "--allow-failures"]
    text, _, summary = _solve(tmp_path, "local", design, "--dask-local", "2", *hang)
    assert summary["executor"]["kind"] == "dask-local"
    assert text.count(",timeout,") == 1 and text.count(",ok,") == 3
    # --dask-local's workers are threads of this process, so their solver hosts are its children
    hosts = [p for p in psutil.Process().children(recursive=True) if "rsm.runs.host_main" in " ".join(p.cmdline())]
    assert hosts == []


# Run in a fresh interpreter: there, as under `rsm run`, Dask's logging writes to stderr itself
# (under pytest the root logger has pytest's handler and Dask's configuration stands aside).
_LATE_LOG_SCRIPT = """
import logging
from rsm.runs.executors import DaskExecutor

late = logging.getLogger("distributed.batched")
executor = DaskExecutor(local_workers=1)
late.info("while running")
cluster_close = executor._cluster.close

def close_and_log(*args, **kwargs):  # what Dask does at times: a comm closing during shut-down
    cluster_close(*args, **kwargs)
    try:
        raise ConnectionError("comm closed")
    except ConnectionError:
        late.info("Batched Comm Closed", exc_info=True)

executor._cluster.close = close_and_log
executor.shutdown()
late.info("after shutdown")
"""


def test_dask_info_logs_and_their_tracebacks_stay_off_the_terminal_until_the_local_cluster_has_stopped():
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    done = subprocess.run([sys.executable, "-c", _LATE_LOG_SCRIPT], cwd=root, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert "while running" not in done.stderr
    assert "Batched Comm Closed" not in done.stderr and "Traceback" not in done.stderr
    assert "after shutdown" in done.stderr  # Dask's logging is put back as it was


@pytest.mark.parametrize("option, value, bound", [
    ("--workers", "10000", "256"), ("--dask-local", "10000", "256"), ("--retries", "1000000000", "100"),
])
def test_workers_dask_local_and_retries_beyond_their_bound_are_refused_before_anything_starts(
        tmp_path, capsys, option, value, bound):
    design = write_design(tmp_path / "d.csv", grid_rows(2))
    with pytest.raises(SystemExit) as stop:
        main(["run", str(design), "-o", str(tmp_path / "r.csv"), "--solver", FAKE, option, value])
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith(f"rsm run: error: argument {option}: {value!r} must be at most {bound} (")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.csv"]


def test_an_executor_never_starts_more_local_workers_than_the_campaign_has_runs(monkeypatch):
    from rsm.runs import executors

    assert executors.make_executor(workers=8, runs=3).describe() == {"kind": "local-pool", "workers": 3}
    assert executors.make_executor(workers=8, runs=1).describe() == {"kind": "serial", "workers": 1}
    asked = {}
    monkeypatch.setattr(executors, "DaskExecutor", lambda **kw: asked.update(kw))
    executors.make_executor(dask_local=200, runs=5)
    assert asked == {"local_workers": 5}
    with pytest.raises(executors.RsmInputError, match="--workers must be from 1 to 256"):
        executors.make_executor(workers=257, runs=3)
