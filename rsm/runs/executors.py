"""Executors: where runs are solved, behind one ``concurrent.futures``-style interface.

Each has ``submit(fn, *args) -> concurrent.futures.Future``, ``shutdown(cancel=False)``,
``slots`` (how many runs it solves at once), ``window`` (how many runs the campaign keeps in
flight: ``slots``, or twice that on Dask so a worker has its next run queued while a result
travels back) and ``describe()``. The campaign loop is the same
for all three; only where ``rsm.runs.task.execute`` runs differs.

- ``SerialExecutor`` (``--workers 1``): runs each task in the calling thread.
- ``LocalPoolExecutor`` (``--workers N``): N dispatcher threads, each driving its own solver
  host process, i.e. a pool of N solver processes. Unlike ``ProcessPoolExecutor`` it can kill
  and replace the one process whose run exceeded ``--timeout-s``.
- ``DaskExecutor`` (``--scheduler ADDRESS`` / ``--dask-local N``): Dask distributed's
  ``Client.get_executor``; each Dask worker thread drives its own solver host.

``--dask-local N`` starts a LocalCluster of N one-thread workers that run as threads of this
process (``processes=False``) and talk to their scheduler over TCP on 127.0.0.1. Worker processes
would add nothing here: every run is already solved in its own solver-host process. Measured with
a solver double that only sleeps (36 runs, 2 workers), the dispatch machinery used 38% of a core
with worker processes and Dask's default monitors, 7% with thread workers and ``LOCAL_CLUSTER_CONFIG``,
and the local pool 2%; on a 2-core machine that CPU comes straight out of the solves.
"""
from __future__ import annotations

import contextlib
import logging
import os
import threading
from concurrent.futures import Future, ThreadPoolExecutor

from ..errors import RsmInputError
from . import host

CONNECT_TIMEOUT_S = 10.0  # for --scheduler: how long connecting and Dask's handshake may take in all
# ... and a little more, so that where Dask's Client times out itself (a closed port, retried for
# CONNECT_TIMEOUT_S), its reason is the one told rather than "no answer"
CONNECT_GRACE_S = 2.0

# --workers / --dask-local: each worker drives its own solver host process (~190 MB: 36 hosts took
# 6.9 GB), and a LocalCluster starts all its workers before the first run; more than this is a
# typing error on any machine this runs on (--workers 10000 started a host per run, --dask-local
# 10000 never finished starting).
MAX_WORKERS = 256
WORKERS_WHY = "each worker drives a solver process of ~190 MB"

# Dask's monitors, tuned for a LocalCluster whose tasks wait minutes on a solver process: the
# statistical profiler samples every worker thread 100 times a second and the event-loop, memory
# and system monitors tick every 20-500 ms; none of it is needed to dispatch solver runs.
LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.system-monitor.disk": False,
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.scheduler.active-memory-manager.start": False,
    "distributed.client.scheduler-info-interval": "10s",
}


def default_workers() -> int:
    """One worker per core available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


class SerialExecutor:
    slots = window = 1

    def submit(self, fn, *args) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args))
        except Exception as exc:  # the campaign records it as a failed run
            future.set_exception(exc)
        return future

    def shutdown(self, cancel: bool = False) -> None:
        host.close_all(kill=cancel)

    def describe(self) -> dict:
        return {"kind": "serial", "workers": 1}


def check_scheduler_address(address: str) -> None:
    """One-line RsmInputError unless ``address`` has the form Dask connects to (``tcp://HOST:PORT``
    or another scheme Dask knows, or ``HOST:PORT``); checked before the store is created, so a
    refused command leaves nothing behind. ``inproc://`` names a scheduler inside one process."""
    from distributed.comm import registry
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme == "inproc":
            raise ValueError("an inproc:// scheduler lives inside another process")
        registry.get_backend(scheme)
        host_name, port = parse_host_port(location)
        if not host_name or not 0 < port < 65536:
            raise ValueError("HOST must not be empty and PORT must be 1 to 65535")
    except (ValueError, TypeError) as exc:
        raise RsmInputError(f"--scheduler {address!r} is not a Dask scheduler address such as tcp://HOST:8786: "
                            f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None


def _reason(exc: BaseException) -> str:
    """Why a connection failed, in one line; an error that is not the network's means the server
    answered something other than Dask (its bytes read as a frame length: 'Unable to allocate 3 EiB')."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if isinstance(exc, (OSError, TimeoutError)):
        return text or type(exc).__name__
    return f"its reply is not Dask's protocol ({type(exc).__name__}: {text})" if text else \
        f"its reply is not Dask's protocol ({type(exc).__name__})"


def connect_client(address: str, timeout_s: float):
    """A Dask ``Client`` of the scheduler at ``address``, connected within ``timeout_s`` in all.

    Why a thread: Client's own timeout covers opening the connection, not every step of Dask's
    handshake, so a server that accepts and never answers hung the command for good; the thread is
    abandoned after ``timeout_s`` (a daemon, it does not keep the process alive; a client it makes
    later is closed). Whatever Client raises (a server speaking HTTP made it try to allocate
    3 EiB) is one line: could not connect ..."""
    from distributed import Client

    done, lock, box = threading.Event(), threading.Lock(), {}

    def connect():
        try:
            client = Client(address, timeout=f"{timeout_s}s")
        except BaseException as exc:       # MemoryError included: the reply was not Dask's
            box["error"] = exc
        else:
            with lock:
                abandoned = box.setdefault("client", client) is not client
            if abandoned:
                client.close()
        finally:
            done.set()

    threading.Thread(target=connect, name="rsm-dask-connect", daemon=True).start()
    done.wait(timeout_s + CONNECT_GRACE_S)
    with lock:
        client = box.setdefault("client", None)   # from here on, a late client is closed by the thread
    if client is not None:
        return client
    reason = _reason(box["error"]) if "error" in box else f"no answer within {timeout_s + CONNECT_GRACE_S:g} s"
    raise RsmInputError(f"could not connect to the Dask scheduler at {address}: {reason}")


def check_workers(option: str, n: int) -> None:
    if not 1 <= n <= MAX_WORKERS:
        raise RsmInputError(f"{option} must be from 1 to {MAX_WORKERS} ({WORKERS_WHY}), got {n}")


class LocalPoolExecutor:
    def __init__(self, workers: int):
        check_workers("--workers", workers)
        self.slots = self.window = workers
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="rsm-run")

    def submit(self, fn, *args) -> Future:
        return self._pool.submit(fn, *args)

    def shutdown(self, cancel: bool = False) -> None:
        if cancel:  # stop queued runs, kill running solver hosts so their threads return at once
            self._pool.shutdown(wait=False, cancel_futures=True)
            host.close_all(kill=True)
        self._pool.shutdown(wait=True)
        host.close_all(kill=cancel)

    def describe(self) -> dict:
        return {"kind": "local-pool", "workers": self.slots}


class DaskExecutor:
    def __init__(self, scheduler: str | None = None, local_workers: int | None = None):
        try:
            from distributed.utils import silence_logging_cmgr
        except ImportError:  # pragma: no cover - dask[distributed] is a dependency
            raise RsmInputError("Dask distributed is not installed (pip install 'dask[distributed]')") from None

        if local_workers is not None:
            check_workers("--dask-local", local_workers)
        self._cluster = None
        self.address = scheduler
        # Dask logs routine events at INFO, some with a traceback (a comm closing while the
        # cluster shuts down, 1 campaign in 15 here); quiet from start-up until the last of its
        # threads has stopped, so a user sees only our summary and real warnings or errors.
        self._quiet = contextlib.ExitStack()
        self._quiet.enter_context(silence_logging_cmgr(logging.ERROR if local_workers else logging.WARNING))
        try:
            self._connect(scheduler, local_workers)
        except BaseException:
            self._quiet.close()
            raise

    def _connect(self, scheduler: str | None, local_workers: int | None) -> None:
        from distributed import Client, LocalCluster

        if local_workers is not None:
            import dask

            # One thread per worker, each driving one solver host; see the module docstring.
            with dask.config.set(LOCAL_CLUSTER_CONFIG):
                self._cluster = LocalCluster(n_workers=local_workers, threads_per_worker=1, processes=False,
                                             protocol="tcp", host="127.0.0.1", dashboard_address=None,
                                             silence_logs=logging.ERROR)
                self._client = Client(self._cluster)
            self.address = self._cluster.scheduler_address
        else:
            check_scheduler_address(scheduler)
            self._client = connect_client(scheduler, CONNECT_TIMEOUT_S)
        # pure=False: a retried run must be computed again, not served from Dask's cache.
        self._executor = self._client.get_executor(pure=False)
        workers = self._client.scheduler_info().get("workers", {})
        threads = sum(int(w.get("nthreads", 1)) for w in workers.values())
        self.slots = max(1, threads)
        self.window = 2 * self.slots
        self.workers = len(workers)

    def submit(self, fn, *args) -> Future:
        return self._executor.submit(fn, *args)

    def shutdown(self, cancel: bool = False) -> None:
        try:
            if cancel and self._cluster is not None:  # this process's hosts: stop running runs now
                host.close_all(kill=True)
            self._executor.shutdown(wait=not cancel)
        finally:
            try:
                self._client.close()
                if self._cluster is not None:
                    self._cluster.close()  # returns once its event-loop thread has stopped
                    host.close_all(kill=cancel)  # the local workers' solver hosts live in this process
            finally:
                self._quiet.close()

    def describe(self) -> dict:
        kind = "dask-local" if self._cluster is not None else "dask"
        return {"kind": kind, "workers": self.workers, "threads": self.slots, "scheduler": self.address}


def make_executor(workers: int | None = None, scheduler: str | None = None, dask_local: int | None = None,
                  runs: int | None = None):
    """The executor the options ask for (default: a local pool with one worker per core); with
    ``runs`` (how many runs the campaign has), never more local workers than that: an idle
    worker is a thread (and for Dask a worker started up front) that can only cost."""
    def fewer(n: int) -> int:
        return n if runs is None else max(1, min(n, runs))

    if dask_local is not None:
        check_workers("--dask-local", dask_local)
        return DaskExecutor(local_workers=fewer(dask_local))
    if scheduler is not None:
        return DaskExecutor(scheduler=scheduler)
    workers = default_workers() if workers is None else workers
    check_workers("--workers", workers)
    workers = fewer(workers)
    return SerialExecutor() if workers == 1 else LocalPoolExecutor(workers)
